//! Safe extraction of zip archives (`.fmu`, `.ssp`) into a private temporary folder.
//!
//! An FMU is a zip file from an arbitrary source, and it contains a shared library we are
//! about to run, so extraction must never be the weak point: every entry name is checked
//! *before* anything is written (no absolute paths, no `..`, no backslashes, no links or
//! special files, no duplicates), the number of entries and the total size are bounded,
//! and sizes are counted while inflating because a zip bomb's header can claim anything.
//! The entry count is read from the end-of-central-directory record (zip64 included) and
//! refused before the zip reader loads the central directory into memory.
//! The folder is created with mode 0700 and removed when the [`ExtractedArchive`] drops.
//!
//! # The extraction cache
//!
//! With [`ExtractOptions::cache`] (the default when a per-user cache folder can be found:
//! `$COSIM_CACHE_DIR`, else `$XDG_CACHE_HOME/cosim`, else `~/.cache/cosim`), an archive is
//! extracted once per content and reused by every later open, in this process and in
//! others: inflating a 760 kB FMU binary costs more than a thousand communication steps of
//! the paper's closed loop. The key is a SHA-256 of the archive's validated listing (each
//! entry's name, size and CRC-32, as the central directory declares them), so the same
//! content under another file name hits and any change misses. A cached folder is filled in
//! a private temporary folder beside it and published by one `rename`, so a reader never
//! sees half of one; and it is verified on every reuse (every planned file present, with the
//! declared size and CRC-32), else extracted again. The cache folder is mode 0700 and must
//! belong to the user; otherwise the archive goes to a temporary folder as without a cache.
//! Hashing the listing and reading the files back is most of a warm start-up, so a stat
//! index (see `index` below) first checks the archive's and the cached files' (device,
//! inode, size, mtime, ctime) against those recorded at the last extraction: all equal, the
//! folder is used without reading the archive; anything else takes the full path above.
//!
//! An FMU's archive is opened with [`Selection::Platforms`]: every entry is validated, but
//! only this platform's binaries folder is written (another platform's DLLs stay in the
//! archive, never inflated).
//! Cached folders are never removed behind the user's back: [`clear_cache`] does that.
//!
//! # Nothing left behind
//!
//! Every temporary folder this module makes is named with the pid of its process: the
//! cache's staging folders `.tmp-<pid>-*` (and `.probe-<pid>-*`, `.stale-<key>-<pid>`), and
//! without a cache `cosim-<pid>-*` in the system's temporary folder. A normal end, an error
//! and a signal that stops the run remove them; an FMU crash too (they are registered with
//! [`crate::os`]'s crash path). What a SIGKILL leaves is removed by the next extraction in
//! the same place: entries whose pid is no longer alive (or, when that cannot be told, older
//! than ten minutes), never those of a live process.

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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
    /// The content-addressed cache folder to extract into and reuse (see the module
    /// documentation); `None`: a private temporary folder, removed on drop.
    pub cache: Option<PathBuf>,
}

impl Default for ExtractOptions {
    fn default() -> Self {
        ExtractOptions {
            max_total_size: DEFAULT_MAX_TOTAL_SIZE,
            max_entries: DEFAULT_MAX_ENTRIES,
            temp_parent: None,
            cache: default_cache_dir(),
        }
    }
}

/// The per-user cache folder: `$COSIM_CACHE_DIR`, else `$XDG_CACHE_HOME/cosim`, else
/// `$HOME/.cache/cosim`; `None` when none of them is set (or `COSIM_CACHE_DIR` is empty,
/// which turns the cache off).
pub fn default_cache_dir() -> Option<PathBuf> {
    let set = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(dir) = std::env::var_os("COSIM_CACHE_DIR") {
        return (!dir.is_empty()).then(|| PathBuf::from(dir));
    }
    set("XDG_CACHE_HOME")
        .map(|d| PathBuf::from(d).join("cosim"))
        .or_else(|| set("HOME").map(|h| PathBuf::from(h).join(".cache").join("cosim")))
}

pub mod source;

/// The cached folders in `cache` (one per archive content), with their sizes in bytes.
pub fn cache_entries(cache: &Path) -> io::Result<Vec<(PathBuf, u64)>> {
    let mut out = Vec::new();
    let entries = match fs::read_dir(cache) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(e),
    };
    for e in entries {
        let e = e?;
        let name = e.file_name();
        if e.file_type()?.is_dir() && name.to_string_lossy().len() == 64 {
            out.push((e.path(), folder_size(&e.path())));
        }
    }
    out.sort();
    Ok(out)
}

fn folder_size(dir: &Path) -> u64 {
    let mut total = 0;
    if let Ok(entries) = fs::read_dir(dir) {
        for e in entries.flatten() {
            match e.file_type() {
                Ok(t) if t.is_dir() => total += folder_size(&e.path()),
                Ok(_) => total += e.metadata().map_or(0, |m| m.len()),
                Err(_) => {}
            }
        }
    }
    total
}

/// Removes every cached folder (and leftover temporary folders) from `cache`; returns how
/// many folders were removed. A folder in use by a running process stays valid for it
/// (its open files and mapped libraries live on).
pub fn clear_cache(cache: &Path) -> io::Result<usize> {
    let mut removed = 0;
    let entries = match fs::read_dir(cache) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    for e in entries {
        let e = e?;
        if e.file_type()?.is_dir() {
            fs::remove_dir_all(e.path())?;
            removed += 1;
        } else if e.file_name().to_string_lossy().ends_with(".source") {
            // A folder's origin ([`source`]), beside it.
            fs::remove_file(e.path())?;
        }
    }
    Ok(removed)
}

/// Where an archive's entries are.
#[derive(Debug)]
enum Folder {
    /// A private temporary folder, removed on drop.
    Temporary(tempfile::TempDir),
    /// A folder of the cache, shared by every open of the same content; never removed here.
    Cached(PathBuf),
}

/// An archive extracted into a private temporary folder (removed when this value drops) or
/// into the extraction cache.
#[derive(Debug)]
pub struct ExtractedArchive {
    dir: Folder,
    archive: PathBuf,
    /// Found through the stat index, without reading the archive.
    by_stat: bool,
    /// Entries left in the archive ([`Selection::LeavingStoredFmus`]), relative paths.
    left: Vec<PathBuf>,
}

impl ExtractedArchive {
    /// The folder holding the extracted entries.
    pub fn path(&self) -> &Path {
        match &self.dir {
            Folder::Temporary(t) => t.path(),
            Folder::Cached(p) => p,
        }
    }

    /// Whether the entries are in the cache (shared; reused across runs).
    pub fn is_cached(&self) -> bool {
        matches!(self.dir, Folder::Cached(_))
    }

    /// The archive this was extracted from.
    pub fn archive(&self) -> &Path {
        &self.archive
    }

    /// Whether the cached folder was found through the stat index (the archive's device,
    /// inode, size, mtime and ctime as recorded at its last extraction), without reading
    /// the archive; see the module documentation.
    pub fn found_by_stat(&self) -> bool {
        self.by_stat
    }

    /// The entries not written out but left in the archive, to be read there
    /// ([`Selection::LeavingStoredFmus`], [`extract_entry`]).
    pub fn left_in_archive(&self) -> &[PathBuf] {
        &self.left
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
    crc32: u32,
    /// Stored deflated: inflated by [`inflate`], else read through the zip reader.
    deflated: bool,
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
    extract_selected(archive, options, Selection::All)
}

/// Which entries of an archive are written out. Every entry is validated either way (a
/// refused name anywhere refuses the archive); the others stay in the archive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection<'a> {
    /// Every entry.
    All,
    /// Every entry except those below `binaries/<p>/` for a `<p>` not listed: an FMU's
    /// binaries for other platforms are never inflated ([`crate::fmu::platform_folders`]).
    Platforms(&'a [&'a str]),
    /// Every entry except the `.fmu` archives stored without compression (an SSP's
    /// components, as fmu-pack writes them): those are read in place by [`extract_entry`]
    /// instead of being copied out first ([`ExtractedArchive::left_in_archive`]).
    LeavingStoredFmus,
}

impl Selection<'_> {
    /// Whether the validated relative path `relative` is written.
    fn keeps(&self, relative: &Path) -> bool {
        let Selection::Platforms(keep) = self else {
            return true;
        };
        let mut parts = relative.components();
        match (parts.next(), parts.next()) {
            (Some(first), Some(second)) if first.as_os_str() == "binaries" => {
                keep.iter().any(|p| second.as_os_str() == *p)
            }
            _ => true,
        }
    }

    /// Its part of the cache keys: a folder holding one selection is not another's.
    fn tag(&self) -> String {
        match self {
            Selection::All => "all".to_owned(),
            Selection::Platforms(keep) => format!("binaries:{}", keep.join("/")),
            Selection::LeavingStoredFmus => "leaving-stored-fmus".to_owned(),
        }
    }

    /// Whether the validated entry `p` stays in the archive, to be read there.
    fn leaves(&self, p: &Planned) -> bool {
        *self == Selection::LeavingStoredFmus
            && !p.is_dir
            && !p.deflated
            && p.relative
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
            // Found again by that name ([`extract_entry`]): not one spelt otherwise in the
            // archive (`./resources/X.fmu`), which is copied out as before.
            && p.relative.to_str() == Some(p.name.as_str())
    }
}

/// What an extraction reads: an archive file, or an archive stored (not compressed) as
/// entry `entry` of the archive file `outer` (an FMU inside an SSP), read in place.
#[derive(Debug, Clone, Copy)]
enum Source<'a> {
    File(&'a Path),
    Entry { outer: &'a Path, entry: &'a Path },
}

impl Source<'_> {
    /// The file whose stamp stands for the archive.
    fn file(&self) -> &Path {
        match self {
            Source::File(p) | Source::Entry { outer: p, .. } => p,
        }
    }

    /// How messages name the archive: its path, or `outer/entry`.
    fn label(&self) -> PathBuf {
        match self {
            Source::File(p) => p.to_path_buf(),
            Source::Entry { outer, entry } => outer.join(entry),
        }
    }

    /// Its part of the stat index's key, beside the file's device and inode.
    fn entry(&self) -> Option<&Path> {
        match self {
            Source::File(_) => None,
            Source::Entry { entry, .. } => Some(entry),
        }
    }

    /// The archive's bytes, as a reader of its own (offsets from its first byte).
    fn open(&self) -> Result<Window, Error> {
        let io = |source| Error::Io {
            action: "open",
            path: self.label(),
            source,
        };
        match self {
            Source::File(p) => {
                let file = File::open(p).map_err(io)?;
                let len = file.metadata().map_err(io)?.len();
                Ok(Window::new(file, 0, len))
            }
            Source::Entry { outer, entry } => {
                let file = File::open(outer).map_err(|source| Error::Io {
                    action: "open",
                    path: outer.to_path_buf(),
                    source,
                })?;
                let not_in_place = |reason: String| Error::NotAZip {
                    archive: self.label(),
                    reason,
                };
                let name = entry
                    .to_str()
                    .ok_or_else(|| not_in_place("a name that is not UTF-8".to_owned()))?;
                let mut zip = ZipArchive::new(io::BufReader::new(&file))
                    .map_err(|e| not_in_place(e.to_string()))?;
                let index = zip
                    .index_for_name(name)
                    .ok_or_else(|| not_in_place(format!("it has no entry {name}")))?;
                let stored = zip
                    .by_index_raw(index)
                    .map_err(|e| not_in_place(e.to_string()))?;
                if stored.compression() != zip::CompressionMethod::Stored {
                    return Err(not_in_place(
                        "it is compressed inside its archive, so it cannot be read in place"
                            .to_owned(),
                    ));
                }
                let (start, len) = (stored.data_start(), stored.compressed_size());
                drop(stored);
                drop(zip);
                Ok(Window::new(file, start, len))
            }
        }
    }
}

/// `len` bytes of `file` from `start`, read with `pread` as a file of their own.
#[derive(Debug)]
struct Window {
    file: File,
    start: u64,
    len: u64,
    pos: u64,
}

impl Window {
    fn new(file: File, start: u64, len: u64) -> Window {
        Window {
            file,
            start,
            len,
            pos: 0,
        }
    }

    fn metadata(&self) -> io::Result<fs::Metadata> {
        self.file.metadata()
    }

    /// A second reader of the same bytes (its own position; the file is shared, and read
    /// with `pread`, so neither moves the other).
    fn reopen(&self) -> io::Result<Window> {
        Ok(Window::new(self.file.try_clone()?, self.start, self.len))
    }
}

impl Read for Window {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        use std::os::unix::fs::FileExt;
        let left = self.len.saturating_sub(self.pos);
        let n = buf.len().min(usize::try_from(left).unwrap_or(usize::MAX));
        if n == 0 {
            return Ok(0);
        }
        let got = self.file.read_at(&mut buf[..n], self.start + self.pos)?;
        self.pos += got as u64;
        Ok(got)
    }
}

impl io::Seek for Window {
    fn seek(&mut self, to: io::SeekFrom) -> io::Result<u64> {
        let target = match to {
            io::SeekFrom::Start(n) => Some(n),
            io::SeekFrom::End(d) => self.len.checked_add_signed(d),
            io::SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        match target {
            Some(n) => {
                self.pos = n;
                Ok(n)
            }
            None => Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "seek before the start of the archive",
            )),
        }
    }
}

/// As [`extract_with`], writing only the entries `selection` keeps.
pub fn extract_selected(
    archive: &Path,
    options: &ExtractOptions,
    selection: Selection<'_>,
) -> Result<ExtractedArchive, Error> {
    extract_source(Source::File(archive), options, selection)
}

/// As [`extract_selected`] for the archive stored without compression as entry `entry` (a
/// relative path, as [`ExtractedArchive::left_in_archive`] gives it) of the archive file
/// `outer`: read in place, never copied out. Messages name it `outer/entry`; the stat index
/// keys it by `outer`'s stamp and the entry's name, and its cache folder is the one the
/// same archive extracted from a file of its own has.
pub fn extract_entry(
    outer: &Path,
    entry: &Path,
    options: &ExtractOptions,
    selection: Selection<'_>,
) -> Result<ExtractedArchive, Error> {
    extract_source(Source::Entry { outer, entry }, options, selection)
}

fn extract_source(
    source: Source<'_>,
    options: &ExtractOptions,
    selection: Selection<'_>,
) -> Result<ExtractedArchive, Error> {
    let archive = source.label();
    // With a cache, first the stat index: an archive whose (device, inode, size, mtime,
    // ctime) match what was recorded when it was last extracted is not read at all.
    let cache = options.cache.as_deref().filter(|c| usable_cache(c));
    if let Some(cache) = cache {
        sweep_cache_once(cache);
    }
    if let Some(cache) = cache
        && let Some((folder, left)) = index::lookup(cache, source, options, selection)
    {
        return Ok(ExtractedArchive {
            dir: Folder::Cached(folder),
            archive,
            by_stat: true,
            left,
        });
    }
    let mut file = source.open()?;
    let stamp_before = file.metadata().ok().map(|m| index::Stamp::of(&m));
    let second = file.reopen();
    // The zip reader parses the whole central directory into memory first (10^6 entries:
    // 592 MB), so the declared count is read from the end record and refused before that.
    let declared = declared_entries(&mut file).map_err(|e| match e {
        Declared::Io(source) => Error::Io {
            action: "read",
            path: archive.clone(),
            source,
        },
        Declared::Invalid(reason) => Error::NotAZip {
            archive: archive.clone(),
            reason: reason.to_owned(),
        },
    })?;
    if declared > options.max_entries as u64 {
        return Err(Error::TooManyEntries {
            archive,
            count: usize::try_from(declared).unwrap_or(usize::MAX),
            limit: options.max_entries,
        });
    }
    let mut zip = ZipArchive::new(io::BufReader::new(file)).map_err(|e| match e {
        ZipError::Io(source) if source.kind() != io::ErrorKind::UnexpectedEof => Error::Io {
            action: "read",
            path: archive.clone(),
            source,
        },
        other => Error::NotAZip {
            archive: archive.clone(),
            reason: other.to_string(),
        },
    })?;

    // The zip reader keys entries by name, so a second entry of the same name silently
    // replaces the first; different tools would then disagree on the archive's content.
    // Walk the central directory ourselves to see every name.
    let directory_start = zip.central_directory_start();
    let listing = second.and_then(|mut f| {
        central_directory_names(
            &mut f,
            directory_start,
            options.max_entries.saturating_add(1),
        )
    });
    if let Ok(names) = listing {
        if names.len() > options.max_entries {
            return Err(Error::TooManyEntries {
                archive,
                count: names.len().max(zip.len()),
                limit: options.max_entries,
            });
        }
        let mut seen = HashSet::new();
        if let Some(name) = names.into_iter().find(|n| !seen.insert(n.clone())) {
            return Err(Error::UnsafeEntry {
                archive,
                entry: name,
                problem: EntryProblem::Duplicate,
            });
        }
    }

    let mut plan = plan_entries(&mut zip, &archive, options)?;
    plan.retain(|p| selection.keeps(&p.relative));
    let left: Vec<PathBuf> = plan
        .iter()
        .filter(|p| selection.leaves(p))
        .map(|p| p.relative.clone())
        .collect();
    plan.retain(|p| !selection.leaves(p));

    if let Some(cache) = cache {
        let key = content_key(&plan, selection);
        let folder = cache.join(&key);
        // Records the archive's stamp for the next open, unless it changed while read.
        let remember = |folder: &Path| {
            let after = fs::metadata(source.file())
                .ok()
                .map(|m| index::Stamp::of(&m));
            if let Some(stamp) = stamp_before.filter(|s| Some(*s) == after) {
                index::store(
                    cache, stamp, source, options, selection, folder, &plan, &left,
                );
            }
        };
        if verified(&folder, &plan) {
            remember(&folder);
            return Ok(ExtractedArchive {
                dir: Folder::Cached(folder),
                archive,
                by_stat: false,
                left,
            });
        }
        if folder.exists() {
            // A damaged or foreign folder under our key: move it aside, then rebuild.
            let aside = cache.join(format!(".stale-{key}-{}", std::process::id()));
            if fs::rename(&folder, &aside).is_ok() {
                let _ = fs::remove_dir_all(&aside);
            }
        }
        let staging = private_folder(cache)?;
        write_entries(
            &mut zip,
            &archive,
            staging.path(),
            &plan,
            options.max_total_size,
        )?;
        let staged = staging.keep();
        match fs::rename(&staged, &folder) {
            Ok(()) => source::record_cache_source(&folder, &archive),
            // Another process published the same content first: use theirs.
            Err(_) if verified(&folder, &plan) => {
                let _ = fs::remove_dir_all(&staged);
            }
            Err(source) => {
                let _ = fs::remove_dir_all(&staged);
                return Err(Error::Io {
                    action: "move the extracted archive into the cache folder",
                    path: folder,
                    source,
                });
            }
        }
        remember(&folder);
        return Ok(ExtractedArchive {
            dir: Folder::Cached(folder),
            archive,
            by_stat: false,
            left,
        });
    }

    let parent = match &options.temp_parent {
        Some(p) => p.clone(),
        None => std::env::temp_dir(),
    };
    let prefix = format!("cosim-{}-", std::process::id());
    let dir = tempfile::Builder::new()
        .prefix(&prefix)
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

    // The system's temporary folder is shared: remove only our own user's leftovers.
    {
        use std::os::unix::fs::MetadataExt;
        let uid = fs::metadata(dir.path()).map(|m| m.uid()).ok();
        remove_stale_temporaries(&parent, TEMPORARY_PREFIXES_TMP, uid);
    }
    // Removed by the crash path too (an FMU crash ends the process without drops).
    crate::os::register_temporary(dir.path().to_path_buf());
    let extracted = ExtractedArchive {
        dir: Folder::Temporary(dir),
        archive: archive.clone(),
        by_stat: false,
        left,
    };
    // On error `extracted` drops here and takes the partial extraction with it.
    write_entries(
        &mut zip,
        &archive,
        extracted.path(),
        &plan,
        options.max_total_size,
    )?;
    Ok(extracted)
}

/// [`remove_stale_temporaries`] of the cache folder `cache`, the first time this process
/// opens an archive through it: a system's archives share one listing of the folder.
fn sweep_cache_once(cache: &Path) {
    static SWEPT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    let mut swept = SWEPT.lock().unwrap_or_else(|p| p.into_inner());
    if !swept.iter().any(|c| c == cache) {
        remove_stale_temporaries(cache, TEMPORARY_PREFIXES_CACHE, None);
        swept.push(cache.to_path_buf());
    }
}

/// Name prefixes of the temporary entries this module makes in the cache folder, each
/// followed by the pid of the process that made it (`.stale-<key>-<pid>` ends with it).
const TEMPORARY_PREFIXES_CACHE: &[&str] = &[".tmp-", ".probe-", ".stale-", ".cosim-"];
/// The same in the system's temporary folder (the extraction without a cache).
const TEMPORARY_PREFIXES_TMP: &[&str] = &["cosim-"];
/// A temporary entry whose maker cannot be told alive or dead is removed after this long;
/// one whose pid is alive (maybe reused by another process), after a day.
const STALE_UNKNOWN: std::time::Duration = std::time::Duration::from_secs(10 * 60);
const STALE_ALWAYS: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// Removes the temporary folders in `dir` left by processes that were killed (SIGKILL, a
/// power cut) while extracting or running: entries named with one of `prefixes` and a pid
/// that is no longer alive, or very old ones. Entries of this process and of live ones
/// stay; with `uid`, only folders of that owner are touched.
fn remove_stale_temporaries(dir: &Path, prefixes: &[&str], uid: Option<u32>) {
    use std::os::unix::fs::MetadataExt;
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(prefix) = prefixes.iter().find(|p| name.starts_with(**p)) else {
            continue;
        };
        let Ok(meta) = fs::symlink_metadata(e.path()) else {
            continue;
        };
        if !meta.is_dir() || uid.is_some_and(|u| u != meta.uid()) {
            continue;
        }
        let rest = &name[prefix.len()..];
        let pid = if *prefix == ".stale-" {
            rest.rsplit('-').next()
        } else {
            rest.split('-').next()
        }
        .and_then(|p| p.parse::<u32>().ok());
        let age = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .unwrap_or_default();
        let stale = match pid.map(|p| (p, crate::os::process_alive(p))) {
            Some((p, _)) if p == me => false,
            Some((_, Some(false))) => true,
            Some((_, Some(true))) => age > STALE_ALWAYS,
            _ => age > STALE_UNKNOWN,
        };
        if stale {
            let _ = fs::remove_dir_all(e.path());
        }
    }
}

impl Drop for ExtractedArchive {
    fn drop(&mut self) {
        if let Folder::Temporary(t) = &self.dir {
            crate::os::unregister_temporary(t.path());
        }
    }
}

/// A cache folder we may use: it exists or can be made, is a real folder (no link), mode
/// 0700, and belongs to whoever runs this (checked against a folder we create in it).
fn usable_cache(cache: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if fs::create_dir_all(cache).is_err() {
        return false;
    }
    let Ok(meta) = fs::symlink_metadata(cache) else {
        return false;
    };
    if !meta.is_dir() {
        return false;
    }
    if meta.mode() & 0o077 != 0
        && fs::set_permissions(cache, fs::Permissions::from_mode(0o700)).is_err()
    {
        return false;
    }
    // Linux: /proc/self belongs to the process's effective user, so one stat tells the
    // owner; elsewhere a folder we create in it tells.
    if fs::metadata("/proc/self").is_ok_and(|me| me.uid() == meta.uid()) {
        return true;
    }
    let prefix = format!(".probe-{}-", std::process::id());
    match tempfile::Builder::new().prefix(&prefix).tempdir_in(cache) {
        Ok(probe) => fs::metadata(probe.path()).is_ok_and(|m| m.uid() == meta.uid()),
        Err(_) => false,
    }
}

/// A new private (0700) temporary folder in `parent`.
fn private_folder(parent: &Path) -> Result<tempfile::TempDir, Error> {
    let prefix = format!(".tmp-{}-", std::process::id());
    let dir = tempfile::Builder::new()
        .prefix(&prefix)
        .tempdir_in(parent)
        .map_err(|source| Error::Io {
            action: "create a temporary folder in",
            path: parent.to_path_buf(),
            source,
        })?;
    fs::set_permissions(dir.path(), fs::Permissions::from_mode(0o700)).map_err(|source| {
        Error::Io {
            action: "set permissions of",
            path: dir.path().to_path_buf(),
            source,
        }
    })?;
    Ok(dir)
}

/// The cache key of an archive's content: SHA-256 over each planned entry's name, kind,
/// executable bit, size and CRC-32.
fn content_key(plan: &[Planned], selection: Selection<'_>) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(b"cosim extraction cache 1\0");
    if selection != Selection::All {
        h.update(selection.tag().as_bytes());
        h.update([0]);
    }
    for p in plan {
        h.update(p.name.as_bytes());
        h.update([0, u8::from(p.is_dir), u8::from(p.executable)]);
        h.update(p.declared_size.to_le_bytes());
        h.update(p.crc32.to_le_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Whether `folder` holds exactly what `plan` says: every directory, and every file with its
/// declared size and CRC-32.
fn verified(folder: &Path, plan: &[Planned]) -> bool {
    if !fs::symlink_metadata(folder).is_ok_and(|m| m.is_dir()) {
        return false;
    }
    plan.iter().all(|p| {
        let path = folder.join(&p.relative);
        let Ok(meta) = fs::symlink_metadata(&path) else {
            return false;
        };
        if p.is_dir {
            return meta.is_dir();
        }
        if !meta.is_file() || meta.len() != p.declared_size {
            return false;
        }
        fs::read(&path).is_ok_and(|bytes| crc32fast::hash(&bytes) == p.crc32)
    })
}

/// The stat index of the cache: which cached folder an archive file was last extracted to.
///
/// Hashing an archive's listing means reading and parsing its central directory, and
/// verifying a cached folder means reading every file back for its CRC-32: most of a warm
/// start-up. The index skips both when nothing can have changed. Its entries are files
/// `index/<k>` of the cache (not a dot name: those are temporaries), `k` a SHA-256 of the archive's device and inode, the
/// [`Selection`] and the limits, holding the archive's [`Stamp`] (device, inode, size,
/// mtime and ctime, to the nanosecond) when it was read, the content key of its folder, and
/// the stamp of every file of that folder as published. An open whose archive and files
/// all have the recorded stamps uses the folder without opening the archive; any difference
/// (or no entry) takes the full path, which hashes the listing and verifies the folder, and
/// then records the entry anew.
///
/// Why this is safe against a changed archive: rewriting a file changes its ctime, and
/// nothing but the kernel sets ctime: restoring the mtime (`touch -d`, `utimensat`) sets
/// ctime to the present, as does a rename or a chmod. A file replaced by another under the
/// same path has another inode, or, if the inode is reused, a new ctime. So an archive with
/// the recorded (inode, ctime) is the file that was read, and not rewritten since. One gap
/// remains on file systems with whole-second timestamps (a rewrite in the second of the
/// recorded ctime keeps it): there, as git does for its index, an archive whose stamps have
/// no sub-second part is only recorded once its ctime is two seconds old. The same stamps
/// on the cached files catch a damaged folder (a write changes the file's ctime) without
/// reading it. The index lives in the private 0700 cache folder, as the folders do.
mod index {
    use std::fs;
    use std::io::Write;
    use std::os::unix::fs::MetadataExt;
    use std::path::{Path, PathBuf};

    use super::{ExtractOptions, Planned, Selection, Source};

    /// A file's identity and last change, as `stat(2)` gives them.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub(super) struct Stamp {
        dev: u64,
        ino: u64,
        size: u64,
        mtime: (i64, i64),
        ctime: (i64, i64),
    }

    impl Stamp {
        pub(super) fn of(m: &fs::Metadata) -> Stamp {
            Stamp {
                dev: m.dev(),
                ino: m.ino(),
                size: m.size(),
                mtime: (m.mtime(), m.mtime_nsec()),
                ctime: (m.ctime(), m.ctime_nsec()),
            }
        }

        fn line(&self) -> String {
            format!(
                "{} {} {} {} {} {} {}",
                self.dev,
                self.ino,
                self.size,
                self.mtime.0,
                self.mtime.1,
                self.ctime.0,
                self.ctime.1
            )
        }

        fn parse(fields: &mut std::str::SplitAsciiWhitespace<'_>) -> Option<Stamp> {
            let mut n = || fields.next()?.parse::<i64>().ok();
            let (dev, ino, size) = (n()?, n()?, n()?);
            Some(Stamp {
                dev: dev as u64,
                ino: ino as u64,
                size: size as u64,
                mtime: (n()?, n()?),
                ctime: (n()?, n()?),
            })
        }

        /// Whether a change in the same timestamp tick could go unseen: whole-second
        /// timestamps and a ctime less than two seconds old.
        fn racy(&self) -> bool {
            if self.mtime.1 != 0 || self.ctime.1 != 0 {
                return false;
            }
            let now = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(i64::MAX, |d| d.as_secs() as i64);
            now.saturating_sub(self.ctime.0) < 2
        }
    }

    const MAGIC: &str = "cosim extraction index 1";

    fn entry_path(
        cache: &Path,
        dev: u64,
        ino: u64,
        entry: Option<&Path>,
        o: &ExtractOptions,
        s: Selection<'_>,
    ) -> PathBuf {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        h.update(MAGIC.as_bytes());
        h.update(format!(
            "\0{dev}\0{ino}\0{}\0{}\0{}",
            o.max_total_size,
            o.max_entries,
            s.tag()
        ));
        if let Some(entry) = entry {
            // An archive inside the file: its name inside it too.
            h.update(b"\0entry\0");
            h.update(hex(entry).as_bytes());
        }
        let name: String = h.finalize()[..16]
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        cache.join("index").join(name)
    }

    /// The relative path as hex (names may hold spaces or line breaks).
    fn hex(path: &Path) -> String {
        use std::os::unix::ffi::OsStrExt;
        path.as_os_str()
            .as_bytes()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    fn unhex(text: &str) -> Option<PathBuf> {
        use std::os::unix::ffi::OsStringExt;
        if !text.len().is_multiple_of(2) {
            return None;
        }
        let bytes = (0..text.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(text.get(i..i + 2)?, 16).ok())
            .collect::<Option<Vec<u8>>>()?;
        Some(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
    }

    /// The cached folder of `source` (and the entries it left in the archive) if the index
    /// has it with the archive's present stamp and every file of the folder has its
    /// recorded stamp.
    pub(super) fn lookup(
        cache: &Path,
        source: Source<'_>,
        options: &ExtractOptions,
        selection: Selection<'_>,
    ) -> Option<(PathBuf, Vec<PathBuf>)> {
        let now = Stamp::of(&fs::metadata(source.file()).ok()?);
        let index = entry_path(cache, now.dev, now.ino, source.entry(), options, selection);
        let text = fs::read_to_string(index).ok()?;
        let mut lines = text.lines();
        if lines.next()? != MAGIC {
            return None;
        }
        let mut archive_line = lines.next()?.split_ascii_whitespace();
        if archive_line.next()? != "archive" || Stamp::parse(&mut archive_line)? != now {
            return None;
        }
        let key = lines.next()?.strip_prefix("folder ")?;
        if key.len() != 64 || !key.bytes().all(|b| b.is_ascii_hexdigit()) {
            return None;
        }
        let folder = cache.join(key);
        if !fs::symlink_metadata(&folder).is_ok_and(|m| m.is_dir()) {
            return None;
        }
        let mut complete = false;
        let mut left = Vec::new();
        for line in lines {
            if line == "end" {
                complete = true;
                break;
            }
            let mut fields = line.split_ascii_whitespace();
            let kind = fields.next()?;
            let relative = unhex(fields.next()?)?;
            if relative.is_absolute()
                || relative
                    .components()
                    .any(|c| !matches!(c, std::path::Component::Normal(_)))
            {
                return None;
            }
            if kind == "l" {
                // Left in the archive, whose stamp is checked above.
                left.push(relative);
                continue;
            }
            let meta = fs::symlink_metadata(folder.join(&relative)).ok()?;
            match kind {
                "d" if meta.is_dir() => {}
                "f" if meta.is_file() => {
                    let mut f = fields;
                    if Stamp::parse(&mut f)? != Stamp::of(&meta) {
                        return None;
                    }
                }
                _ => return None,
            }
        }
        complete.then_some((folder, left))
    }

    /// Records that the archive of stamp `archive` is extracted, as `plan`, in `folder`
    /// (just verified or published). Best effort: without an entry the next open takes the
    /// full path.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn store(
        cache: &Path,
        archive: Stamp,
        source: Source<'_>,
        options: &ExtractOptions,
        selection: Selection<'_>,
        folder: &Path,
        plan: &[Planned],
        left: &[PathBuf],
    ) {
        if archive.racy() {
            return;
        }
        let Some(key) = folder.file_name().and_then(|k| k.to_str()) else {
            return;
        };
        let mut text = format!("{MAGIC}\narchive {}\nfolder {key}\n", archive.line());
        for p in plan {
            if p.is_dir {
                text.push_str(&format!("d {}\n", hex(&p.relative)));
                continue;
            }
            let Ok(meta) = fs::symlink_metadata(folder.join(&p.relative)) else {
                return;
            };
            let stamp = Stamp::of(&meta);
            if stamp.racy() {
                return;
            }
            text.push_str(&format!("f {} {}\n", hex(&p.relative), stamp.line()));
        }
        for relative in left {
            text.push_str(&format!("l {}\n", hex(relative)));
        }
        text.push_str("end\n");
        let dir = cache.join("index");
        if fs::create_dir_all(&dir).is_err() {
            return;
        }
        let Ok(mut tmp) = tempfile::Builder::new()
            .prefix(&format!(".tmp-{}-", std::process::id()))
            .tempfile_in(&dir)
        else {
            return;
        };
        if tmp.write_all(text.as_bytes()).is_ok() {
            let _ = tmp.persist(entry_path(
                cache,
                archive.dev,
                archive.ino,
                source.entry(),
                options,
                selection,
            ));
        }
    }
}

/// Why [`declared_entries`] found no count.
#[derive(Debug)]
enum Declared {
    Io(io::Error),
    Invalid(&'static str),
}

impl From<io::Error> for Declared {
    fn from(e: io::Error) -> Self {
        Declared::Io(e)
    }
}

const EOCD_SIGNATURE: &[u8; 4] = b"PK\x05\x06";
const EOCD_LEN: usize = 22;
const ZIP64_LOCATOR_SIGNATURE: &[u8; 4] = b"PK\x06\x07";
const ZIP64_LOCATOR_LEN: u64 = 20;
const ZIP64_EOCD_SIGNATURE: &[u8; 4] = b"PK\x06\x06";
const ZIP64_EOCD_LEN: usize = 56;

/// The number of entries the archive's end-of-central-directory record declares (the
/// zip64 record's when the classic one says so), read from the end of the file without
/// touching the central directory itself. The record must be within the last 64 KiB + 22
/// bytes (its comment is at most 65535 bytes), as zip readers look for it there; every
/// signature found there counts, and the largest declaration wins, so a decoy record in
/// the comment cannot hide the real one's count.
fn declared_entries<R: Read + io::Seek>(file: &mut R) -> Result<u64, Declared> {
    use std::io::SeekFrom;
    let len = file.seek(SeekFrom::End(0))?;
    let tail_len = len.min((EOCD_LEN + usize::from(u16::MAX)) as u64);
    let tail_start = len - tail_len;
    let mut tail = vec![0u8; usize::try_from(tail_len).unwrap_or(0)];
    file.seek(SeekFrom::Start(tail_start))?;
    file.read_exact(&mut tail)?;
    let u16_at = |b: &[u8], at: usize| u16::from_le_bytes([b[at], b[at + 1]]);
    let u32_at = |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().expect("4"));
    let mut found = None;
    for at in (0..tail.len().saturating_sub(EOCD_LEN - 1)).rev() {
        if tail[at..at + 4] != *EOCD_SIGNATURE {
            continue;
        }
        let record = &tail[at..at + EOCD_LEN];
        let (on_disk, total) = (u16_at(record, 8), u16_at(record, 10));
        let mut count = u64::from(on_disk.max(total));
        let may_be_zip64 =
            on_disk == u16::MAX || total == u16::MAX || u32_at(record, 16) == u32::MAX;
        let position = tail_start + at as u64;
        if may_be_zip64 && position >= ZIP64_LOCATOR_LEN {
            let locator_position = position - ZIP64_LOCATOR_LEN;
            let mut locator = [0u8; ZIP64_LOCATOR_LEN as usize];
            file.seek(SeekFrom::Start(locator_position))?;
            file.read_exact(&mut locator)?;
            if locator[..4] == *ZIP64_LOCATOR_SIGNATURE {
                count = count.max(zip64_entries(file, locator_position)?);
            }
        }
        found = Some(found.map_or(count, |c: u64| c.max(count)));
    }
    found.ok_or(Declared::Invalid(
        "no end-of-central-directory record in its last 65557 bytes",
    ))
}

/// The entry count of the zip64 end-of-central-directory record that ends at the locator
/// at `locator_position` (the record may carry up to 64 KiB of extensible data).
fn zip64_entries<R: Read + io::Seek>(file: &mut R, locator_position: u64) -> Result<u64, Declared> {
    use std::io::SeekFrom;
    let window_len = locator_position.min(ZIP64_EOCD_LEN as u64 + u64::from(u16::MAX));
    let window_start = locator_position - window_len;
    let mut window = vec![0u8; usize::try_from(window_len).unwrap_or(0)];
    file.seek(SeekFrom::Start(window_start))?;
    file.read_exact(&mut window)?;
    let mut count = None;
    for at in (0..window.len().saturating_sub(ZIP64_EOCD_LEN - 1)).rev() {
        if window[at..at + 4] != *ZIP64_EOCD_SIGNATURE {
            continue;
        }
        let record = &window[at..at + ZIP64_EOCD_LEN];
        let field = |i: usize| u64::from_le_bytes(record[i..i + 8].try_into().expect("8"));
        // The record's size field counts from after itself (12 bytes in).
        if field(4).checked_add(12) != Some(window_len - at as u64) {
            continue;
        }
        let declared = field(24).max(field(32));
        count = Some(count.map_or(declared, |c: u64| c.max(declared)));
    }
    count.ok_or(Declared::Invalid(
        "a zip64 locator without its zip64 end-of-central-directory record",
    ))
}

/// The raw names of the central directory headers starting at `start`, at most `limit`
/// of them. Stops at the first record that is not a central directory header.
fn central_directory_names<R: Read + io::Seek>(
    file: &mut R,
    start: u64,
    limit: usize,
) -> io::Result<Vec<String>> {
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
            crc32: entry.crc32(),
            deflated: entry.compression() == zip::CompressionMethod::Deflated,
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
        // create_new: never follow or overwrite anything already there.
        let mut out = OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(if planned.executable { 0o700 } else { 0o600 })
            .open(&target)
            .map_err(io_error("create", &target))?;
        let mut written: u64 = 0;
        let mut sink = |chunk: &[u8]| -> Result<(), Error> {
            written += chunk.len() as u64;
            total += chunk.len() as u64;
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
            out.write_all(chunk).map_err(io_error("write", &target))
        };
        if planned.deflated {
            let mut raw = zip
                .by_index_raw(planned.index)
                .map_err(|e| corrupt(e.to_string()))?;
            inflate(&mut raw, &mut buffer, planned.crc32, &mut sink).map_err(|p| match p {
                InflateProblem::Sink(e) => e,
                InflateProblem::Data(reason) => corrupt(reason),
            })?;
        } else {
            let mut entry = zip
                .by_index(planned.index)
                .map_err(|e| corrupt(e.to_string()))?;
            loop {
                let n = match entry.read(&mut buffer) {
                    Ok(0) => break,
                    Ok(n) => n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => return Err(corrupt(e.to_string())),
                };
                sink(&buffer[..n])?;
            }
        }
    }
    Ok(())
}

/// Inflates one deflated entry, read raw from `raw`, chunk by chunk into `sink` (which
/// counts and bounds the sizes), and checks the declared CRC-32 at the end: as the zip
/// reader does, but with zlib-rs rather than the zip crate's miniz_oxide: a cold start of
/// the paper's loop (inflating both binaries) took ~3 ms less CPU (docs/benchmarks.md).
/// A `sink` error is passed through
/// untouched; a problem of the data is `Err(reason)` for [`Error::CorruptEntry`].
fn inflate(
    raw: &mut impl Read,
    buffer: &mut [u8],
    crc: u32,
    sink: &mut impl FnMut(&[u8]) -> Result<(), Error>,
) -> Result<(), InflateProblem> {
    let mut stream = zlib_rs::Inflate::new(false, 15);
    let mut input = vec![0u8; 64 * 1024];
    let (mut start, mut end) = (0usize, 0usize);
    let mut hasher = crc32fast::Hasher::new();
    let mut at_eof = false;
    loop {
        if start == end && !at_eof {
            end = match raw.read(&mut input) {
                Ok(n) => n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(InflateProblem::Data(e.to_string())),
            };
            start = 0;
            at_eof = end == 0;
        }
        let (in_before, out_before) = (stream.total_in(), stream.total_out());
        let flush = if at_eof {
            zlib_rs::InflateFlush::Finish
        } else {
            zlib_rs::InflateFlush::NoFlush
        };
        let status = stream
            .decompress(&input[start..end], buffer, flush)
            .map_err(|e| InflateProblem::Data(format!("invalid deflate data: {}", e.as_str())))?;
        let used = usize::try_from(stream.total_in() - in_before).unwrap_or(usize::MAX);
        let made = usize::try_from(stream.total_out() - out_before).unwrap_or(usize::MAX);
        start += used.min(end - start);
        hasher.update(&buffer[..made]);
        sink(&buffer[..made]).map_err(InflateProblem::Sink)?;
        if status == zlib_rs::Status::StreamEnd {
            break;
        }
        // No progress with input left (or none to come) and room for output: the data
        // is cut short (or never ends its last block).
        if used == 0 && made == 0 && (at_eof || start < end) {
            return Err(InflateProblem::Data(
                "the deflate data ends before its last block".to_owned(),
            ));
        }
    }
    if hasher.finalize() != crc {
        return Err(InflateProblem::Data("invalid checksum".to_owned()));
    }
    Ok(())
}

/// Why [`inflate`] stopped: the sink's error, or the data's problem.
enum InflateProblem {
    Sink(Error),
    Data(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `data` as a raw deflate stream (no zlib header), as a zip entry holds it.
    fn deflated(data: &[u8]) -> Vec<u8> {
        let mut out = vec![0u8; data.len() + 1024];
        let config = zlib_rs::DeflateConfig {
            window_bits: -15,
            ..Default::default()
        };
        let (packed, code) = zlib_rs::compress_slice(&mut out, data, config);
        assert_eq!(code, zlib_rs::ReturnCode::Ok);
        packed.to_vec()
    }

    /// Runs [`inflate`] over `packed` (read 1000 bytes at a time) with a 4 kB buffer; the
    /// bytes it handed out, or the reason it stopped.
    fn run_inflate(packed: &[u8], crc: u32) -> Result<Vec<u8>, String> {
        struct Slow<'a>(&'a [u8]);
        impl Read for Slow<'_> {
            fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
                let n = buf.len().min(1000).min(self.0.len());
                buf[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let mut out = Vec::new();
        let mut buffer = vec![0u8; 4096];
        let mut sink = |chunk: &[u8]| -> Result<(), Error> {
            out.extend_from_slice(chunk);
            Ok(())
        };
        match inflate(&mut Slow(packed), &mut buffer, crc, &mut sink) {
            Ok(()) => Ok(out),
            Err(InflateProblem::Data(reason)) => Err(reason),
            Err(InflateProblem::Sink(e)) => Err(format!("sink: {e}")),
        }
    }

    #[test]
    fn inflate_gives_the_data_back_and_checks_its_crc() {
        let data: Vec<u8> = (0..300_000u32)
            .flat_map(|i| (i % 977).to_le_bytes())
            .collect();
        let packed = deflated(&data);
        assert!(packed.len() < data.len() / 2);
        let crc = crc32fast::hash(&data);
        assert_eq!(run_inflate(&packed, crc).as_deref(), Ok(&data[..]));
        assert_eq!(
            run_inflate(&packed, crc ^ 1).unwrap_err(),
            "invalid checksum",
            "a wrong CRC-32 is refused"
        );
        assert!(
            run_inflate(&deflated(b""), crc32fast::hash(b""))
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn inflate_refuses_a_cut_or_garbled_stream() {
        let data: Vec<u8> = (0..50_000u32).flat_map(|i| (i * 7).to_le_bytes()).collect();
        let packed = deflated(&data);
        let crc = crc32fast::hash(&data);
        let cut = run_inflate(&packed[..packed.len() / 2], crc).unwrap_err();
        assert_eq!(cut, "the deflate data ends before its last block");
        let mut garbled = packed.clone();
        for b in &mut garbled[10..40] {
            *b ^= 0xa5;
        }
        let reason = run_inflate(&garbled, crc).unwrap_err();
        assert!(
            reason.starts_with("invalid deflate data") || reason == "invalid checksum",
            "{reason}"
        );
    }

    #[test]
    fn inflate_passes_the_sinks_error_through() {
        let packed = deflated(&[1u8; 10_000]);
        let mut buffer = vec![0u8; 1024];
        let mut sink = |_: &[u8]| -> Result<(), Error> {
            Err(Error::TooLarge {
                archive: PathBuf::from("a.fmu"),
                entry: "big".to_owned(),
                limit: 1,
            })
        };
        let outcome = inflate(&mut &packed[..], &mut buffer, 0, &mut sink);
        assert!(matches!(
            outcome,
            Err(InflateProblem::Sink(Error::TooLarge { .. }))
        ));
    }

    /// A classic end record declaring `on_disk` / `total` entries, with a comment.
    fn eocd(on_disk: u16, total: u16, cd_offset: u32, comment: &[u8]) -> Vec<u8> {
        let mut r = EOCD_SIGNATURE.to_vec();
        r.extend([0, 0, 0, 0]); // disk numbers
        r.extend(on_disk.to_le_bytes());
        r.extend(total.to_le_bytes());
        r.extend(0u32.to_le_bytes()); // directory size
        r.extend(cd_offset.to_le_bytes());
        r.extend(u16::try_from(comment.len()).unwrap().to_le_bytes());
        r.extend(comment);
        r
    }

    /// A zip64 end record (at offset `at`) declaring `entries`, followed by its locator.
    fn zip64(at: u64, entries: u64) -> Vec<u8> {
        let mut r = ZIP64_EOCD_SIGNATURE.to_vec();
        r.extend(44u64.to_le_bytes()); // size of the rest of the record
        r.extend([45, 0, 45, 0, 0, 0, 0, 0, 0, 0, 0, 0]); // versions, disk numbers
        r.extend(entries.to_le_bytes());
        r.extend(entries.to_le_bytes());
        r.extend(0u64.to_le_bytes()); // directory size
        r.extend(0u64.to_le_bytes()); // directory offset
        assert_eq!(r.len(), ZIP64_EOCD_LEN);
        r.extend(ZIP64_LOCATOR_SIGNATURE);
        r.extend(0u32.to_le_bytes());
        r.extend(at.to_le_bytes());
        r.extend(1u32.to_le_bytes());
        r
    }

    fn declared(bytes: Vec<u8>) -> Result<u64, Declared> {
        declared_entries(&mut io::Cursor::new(bytes))
    }

    #[test]
    fn the_entry_count_is_read_from_the_end_record() {
        // A real archive, as the zip crate writes it.
        let mut out = io::Cursor::new(Vec::new());
        let mut w = zip::ZipWriter::new(&mut out);
        for i in 0..7 {
            w.start_file(format!("f{i}"), zip::write::SimpleFileOptions::default())
                .unwrap();
        }
        w.finish().unwrap();
        assert_eq!(declared(out.into_inner()).unwrap(), 7);

        let mut junk = vec![0u8; 1000];
        junk.extend(eocd(3, 3, 0, b"a comment"));
        assert_eq!(declared(junk).unwrap(), 3);
        // The larger of the two counts, and of a decoy record in the comment.
        assert_eq!(declared(eocd(9, 2, 0, b"")).unwrap(), 9);
        let decoy = eocd(60_000, 60_000, 0, b"");
        assert_eq!(declared(eocd(1, 1, 0, &decoy)).unwrap(), 60_000);
    }

    #[test]
    fn a_zip64_count_is_read_from_the_zip64_record() {
        let mut bytes = vec![0u8; 100];
        bytes.extend(zip64(100, 1_000_000));
        bytes.extend(eocd(u16::MAX, u16::MAX, u32::MAX, b""));
        assert_eq!(declared(bytes).unwrap(), 1_000_000);
        // A locator whose record is missing is refused, not guessed.
        let mut broken = zip64(0, 5);
        broken[..4].copy_from_slice(b"XXXX");
        broken.extend(eocd(u16::MAX, u16::MAX, u32::MAX, b""));
        assert!(matches!(declared(broken), Err(Declared::Invalid(_))));
        // Without the 0xFFFF marks the locator is not consulted (as zip readers do).
        let mut plain = zip64(0, 1_000_000);
        plain.extend(eocd(4, 4, 0, b""));
        assert_eq!(declared(plain).unwrap(), 4);
    }

    #[test]
    fn no_end_record_is_not_a_zip() {
        for bytes in [
            Vec::new(),
            b"plain text, not a zip".to_vec(),
            eocd(1, 1, 0, b"")[..21].to_vec(),
        ] {
            assert!(matches!(declared(bytes), Err(Declared::Invalid(_))));
        }
        // The record must lie within the last 64 KiB + 22 bytes.
        let mut far = eocd(1, 1, 0, b"");
        far.extend(vec![0u8; 70_000]);
        assert!(matches!(declared(far), Err(Declared::Invalid(_))));
    }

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
