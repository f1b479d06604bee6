//! Safe extraction of zip archives (`.fmu`, `.ssp`) into a private temporary folder.
//!
//! An FMU is a zip file from an arbitrary source, and it contains a shared library we are
//! about to run, so extraction must never be the weak point: every entry name is checked
//! *before* anything is written (no absolute paths, no `..`, no backslashes, no links or
//! special files, no duplicates), the number of entries and the total size are bounded,
//! and sizes are counted while inflating because a zip bomb's header can claim anything.
//! The folder is created with mode 0700 and removed when the [`ExtractedArchive`] drops.

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

use zip::ZipArchive;
use zip::result::ZipError;

use crate::error::{EntryProblem, Error};

/// Default cap on the bytes an archive may extract to: far above any real FMU, far
/// below what would fill a disk.
pub const DEFAULT_MAX_TOTAL_SIZE: u64 = 1 << 30;

/// Default cap on the number of entries.
pub const DEFAULT_MAX_ENTRIES: usize = 100_000;

const S_IFMT: u32 = 0o170_000;
const S_IFREG: u32 = 0o100_000;
const S_IFDIR: u32 = 0o040_000;
const S_IFLNK: u32 = 0o120_000;

/// Limits and placement of an extraction. The defaults suit any real FMU; tests lower the
/// limits to exercise them with small archives.
#[derive(Debug, Clone)]
pub struct ExtractOptions {
    /// Total uncompressed bytes allowed, counted while inflating.
    pub max_total_size: u64,
    /// Number of entries allowed (directories included).
    pub max_entries: usize,
    /// Where the private temporary folder is created; the system temp dir when `None`.
    pub temp_parent: Option<PathBuf>,
}

impl Default for ExtractOptions {
    fn default() -> Self {
        ExtractOptions {
            max_total_size: DEFAULT_MAX_TOTAL_SIZE,
            max_entries: DEFAULT_MAX_ENTRIES,
            temp_parent: None,
        }
    }
}

/// An archive extracted into a private temporary folder, removed when this value drops.
#[derive(Debug)]
pub struct ExtractedArchive {
    dir: tempfile::TempDir,
    archive: PathBuf,
}

impl ExtractedArchive {
    /// The folder holding the extracted entries.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// The archive this was extracted from.
    pub fn archive(&self) -> &Path {
        &self.archive
    }
}

/// One entry that passed validation, with the relative path it will be written to.
struct Planned {
    index: usize,
    name: String,
    relative: PathBuf,
    is_dir: bool,
    executable: bool,
    declared_size: u64,
}

/// Extracts `archive` with the default limits into a new private temporary folder.
pub fn extract(archive: &Path) -> Result<ExtractedArchive, Error> {
    extract_with(archive, &ExtractOptions::default())
}

/// Extracts `archive` into a new private temporary folder, within `options`' limits.
///
/// All entries are validated before the first byte is written, so a refused archive
/// leaves nothing behind; an archive that fails while inflating (bad data, size limit)
/// has its partial folder removed before the error is returned.
pub fn extract_with(archive: &Path, options: &ExtractOptions) -> Result<ExtractedArchive, Error> {
    let file = File::open(archive).map_err(|source| Error::Io {
        action: "open",
        path: archive.to_path_buf(),
        source,
    })?;
    let mut zip = ZipArchive::new(io::BufReader::new(file)).map_err(|e| match e {
        ZipError::Io(source) if source.kind() != io::ErrorKind::UnexpectedEof => Error::Io {
            action: "read",
            path: archive.to_path_buf(),
            source,
        },
        other => Error::NotAZip {
            archive: archive.to_path_buf(),
            reason: other.to_string(),
        },
    })?;

    // The zip reader keys entries by name, so a second entry of the same name silently
    // replaces the first; different tools would then disagree on the archive's content.
    // Walk the central directory ourselves to see every name.
    let directory_start = zip.central_directory_start();
    let listing = File::open(archive).and_then(|mut f| {
        central_directory_names(
            &mut f,
            directory_start,
            options.max_entries.saturating_add(1),
        )
    });
    if let Ok(names) = listing {
        if names.len() > options.max_entries {
            return Err(Error::TooManyEntries {
                archive: archive.to_path_buf(),
                count: names.len().max(zip.len()),
                limit: options.max_entries,
            });
        }
        let mut seen = HashSet::new();
        if let Some(name) = names.into_iter().find(|n| !seen.insert(n.clone())) {
            return Err(Error::UnsafeEntry {
                archive: archive.to_path_buf(),
                entry: name,
                problem: EntryProblem::Duplicate,
            });
        }
    }

    let plan = plan_entries(&mut zip, archive, options)?;

    let parent = match &options.temp_parent {
        Some(p) => p.clone(),
        None => std::env::temp_dir(),
    };
    let dir = tempfile::Builder::new()
        .prefix("cosim-")
        .tempdir_in(&parent)
        .map_err(|source| Error::Io {
            action: "create a temporary folder in",
            path: parent.clone(),
            source,
        })?;
    fs::set_permissions(dir.path(), fs::Permissions::from_mode(0o700)).map_err(|source| {
        Error::Io {
            action: "set permissions of",
            path: dir.path().to_path_buf(),
            source,
        }
    })?;

    // On error `dir` drops here and takes the partial extraction with it.
    write_entries(&mut zip, archive, dir.path(), &plan, options.max_total_size)?;

    Ok(ExtractedArchive {
        dir,
        archive: archive.to_path_buf(),
    })
}

/// The raw names of the central directory headers starting at `start`, at most `limit`
/// of them. Stops at the first record that is not a central directory header.
fn central_directory_names(file: &mut File, start: u64, limit: usize) -> io::Result<Vec<String>> {
    use std::io::{Seek, SeekFrom};
    let mut reader = io::BufReader::new(file);
    reader.seek(SeekFrom::Start(start))?;
    let mut names = Vec::new();
    let mut header = [0u8; 46];
    while names.len() < limit {
        if reader.read_exact(&mut header).is_err() || header[..4] != *b"PK\x01\x02" {
            break;
        }
        let field = |at: usize| u16::from_le_bytes([header[at], header[at + 1]]);
        let (name_len, extra_len, comment_len) = (field(28), field(30), field(32));
        let mut name = vec![0u8; usize::from(name_len)];
        reader.read_exact(&mut name)?;
        reader.seek_relative(i64::from(extra_len) + i64::from(comment_len))?;
        names.push(String::from_utf8_lossy(&name).into_owned());
    }
    Ok(names)
}

/// Validates every entry and returns what to write; writes nothing.
fn plan_entries<R: Read + io::Seek>(
    zip: &mut ZipArchive<R>,
    archive: &Path,
    options: &ExtractOptions,
) -> Result<Vec<Planned>, Error> {
    if zip.len() > options.max_entries {
        return Err(Error::TooManyEntries {
            archive: archive.to_path_buf(),
            count: zip.len(),
            limit: options.max_entries,
        });
    }
    let mut seen = HashSet::new();
    let mut plan = Vec::with_capacity(zip.len());
    let mut declared_total: u64 = 0;
    for index in 0..zip.len() {
        let entry = zip.by_index_raw(index).map_err(|e| Error::NotAZip {
            archive: archive.to_path_buf(),
            reason: format!("entry #{index}: {e}"),
        })?;
        let name = entry.name().to_owned();
        let refuse = |problem| Error::UnsafeEntry {
            archive: archive.to_path_buf(),
            entry: name.clone(),
            problem,
        };
        let relative = validate_name(&name).map_err(refuse)?;
        let mode = entry.unix_mode();
        let file_type = mode.map(|m| m & S_IFMT).filter(|&t| t != 0);
        match file_type {
            None | Some(S_IFREG) | Some(S_IFDIR) => {}
            Some(S_IFLNK) => return Err(refuse(EntryProblem::Symlink)),
            Some(t) => return Err(refuse(EntryProblem::SpecialFile { file_type: t })),
        }
        if entry.encrypted() {
            return Err(refuse(EntryProblem::Encrypted));
        }
        let is_dir = name.ends_with('/') || file_type == Some(S_IFDIR);
        if relative.as_os_str().is_empty() {
            // "./" and the like: the root itself, which exists already.
            if is_dir {
                continue;
            }
            return Err(refuse(EntryProblem::EmptyName));
        }
        if !seen.insert(relative.clone()) {
            return Err(refuse(EntryProblem::Duplicate));
        }
        let declared_size = entry.size();
        declared_total = declared_total.saturating_add(declared_size);
        if declared_total > options.max_total_size {
            return Err(Error::TooLarge {
                archive: archive.to_path_buf(),
                entry: name,
                limit: options.max_total_size,
            });
        }
        plan.push(Planned {
            index,
            executable: mode.is_some_and(|m| m & 0o111 != 0),
            name,
            relative,
            is_dir,
            declared_size,
        });
    }
    Ok(plan)
}

/// Checks an entry name and turns it into a relative path made only of normal
/// components. An empty result means the archive root.
fn validate_name(name: &str) -> Result<PathBuf, EntryProblem> {
    if name.is_empty() {
        return Err(EntryProblem::EmptyName);
    }
    if name.contains('\0') {
        return Err(EntryProblem::NulByte);
    }
    if name.contains('\\') {
        return Err(EntryProblem::Backslash);
    }
    let bytes = name.as_bytes();
    if name.starts_with('/')
        || (bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':')
    {
        return Err(EntryProblem::AbsolutePath);
    }
    let mut relative = PathBuf::new();
    for component in name.split('/') {
        match component {
            "" | "." => {}
            ".." => return Err(EntryProblem::ParentDirectory),
            normal => relative.push(normal),
        }
    }
    Ok(relative)
}

/// Writes the validated entries below `root`, counting inflated bytes.
fn write_entries<R: Read + io::Seek>(
    zip: &mut ZipArchive<R>,
    archive: &Path,
    root: &Path,
    plan: &[Planned],
    max_total_size: u64,
) -> Result<(), Error> {
    let mut total: u64 = 0;
    let mut buffer = vec![0u8; 64 * 1024];
    for planned in plan {
        let target = root.join(&planned.relative);
        let io_error = |action, path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::Io {
                action,
                path,
                source,
            }
        };
        if planned.is_dir {
            fs::create_dir_all(&target).map_err(io_error("create directory", &target))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(io_error("create directory", parent))?;
        }
        let corrupt = |reason: String| Error::CorruptEntry {
            archive: archive.to_path_buf(),
            entry: planned.name.clone(),
            reason,
        };
        let mut entry = zip
            .by_index(planned.index)
            .map_err(|e| corrupt(e.to_string()))?;
        // create_new: never follow or overwrite anything already there.
        let mut out = OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(if planned.executable { 0o700 } else { 0o600 })
            .open(&target)
            .map_err(io_error("create", &target))?;
        let mut written: u64 = 0;
        loop {
            let n = match entry.read(&mut buffer) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(corrupt(e.to_string())),
            };
            written += n as u64;
            total += n as u64;
            if written > planned.declared_size {
                return Err(Error::EntryLargerThanDeclared {
                    archive: archive.to_path_buf(),
                    entry: planned.name.clone(),
                    declared: planned.declared_size,
                });
            }
            if total > max_total_size {
                return Err(Error::TooLarge {
                    archive: archive.to_path_buf(),
                    entry: planned.name.clone(),
                    limit: max_total_size,
                });
            }
            out.write_all(&buffer[..n])
                .map_err(io_error("write", &target))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_validated() {
        assert_eq!(validate_name("a/b.txt"), Ok(PathBuf::from("a/b.txt")));
        assert_eq!(validate_name("./a//b"), Ok(PathBuf::from("a/b")));
        assert_eq!(validate_name("./"), Ok(PathBuf::new()));
        assert_eq!(validate_name(""), Err(EntryProblem::EmptyName));
        assert_eq!(validate_name("/etc/x"), Err(EntryProblem::AbsolutePath));
        assert_eq!(validate_name("C:/x"), Err(EntryProblem::AbsolutePath));
        assert_eq!(
            validate_name("a/../../x"),
            Err(EntryProblem::ParentDirectory)
        );
        assert_eq!(validate_name(".."), Err(EntryProblem::ParentDirectory));
        assert_eq!(validate_name("a\\b"), Err(EntryProblem::Backslash));
        assert_eq!(validate_name("a\0b"), Err(EntryProblem::NulByte));
        // `..` inside a name is just a name.
        assert_eq!(validate_name("a..b/c.."), Ok(PathBuf::from("a..b/c..")));
    }
}
