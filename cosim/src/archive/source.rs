//! Where a cached extraction came from, for `rise-cosim cache`: a small text file
//! `<key>.source` beside the cache folder `<key>`, written when the folder is created
//! ([`record_cache_source`]) and read by the listing ([`read_cache_source`]). It is
//! informative only: the cache never trusts it (entries are verified against the archive
//! itself), a missing or damaged one just leaves the origin unknown, and [`super::clear_cache`]
//! removes it with its folder.
//!
//! Format, one `key=value` per line: `archive=` the archive's absolute path, `size=` its size
//! in bytes, `modified=` its modification time, `extracted=` when the folder was made (both
//! in seconds since the Unix epoch, UTC).

use std::fs;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The origin of a cached folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CacheSource {
    /// The archive extracted into it (absolute when it could be made so).
    pub archive: PathBuf,
    /// The archive's size in bytes, then.
    pub size: Option<u64>,
    /// The archive's modification time, then (seconds since the epoch).
    pub modified: Option<u64>,
    /// When the folder was made (seconds since the epoch).
    pub extracted: Option<u64>,
}

/// For a path that does not exist but goes through a file (an archive entry's path
/// `outer.ssp/resources/X.fmu`): that file and the rest of the path.
pub fn split_at_file(path: &Path) -> Option<(&Path, &Path)> {
    if path.exists() {
        return None;
    }
    let outer = path.ancestors().skip(1).find(|a| a.is_file())?;
    Some((outer, path.strip_prefix(outer).ok()?))
}

/// The metadata file of cache folder `folder`: `<folder>.source`, beside it.
pub fn source_file(folder: &Path) -> PathBuf {
    let mut name = folder.file_name().unwrap_or_default().to_os_string();
    name.push(".source");
    folder.with_file_name(name)
}

fn seconds(t: SystemTime) -> Option<u64> {
    t.duration_since(UNIX_EPOCH).ok().map(|d| d.as_secs())
}

/// Records that `folder` was extracted from `archive` (best effort: an error is ignored, the
/// origin then shows as unknown). A path with a line break is not recorded.
/// An archive read in place inside another (`outer.ssp/resources/X.fmu`) is recorded as
/// that path, with the outer archive's part made absolute, and without size or time.
pub fn record_cache_source(folder: &Path, archive: &Path) {
    let absolute = fs::canonicalize(archive)
        .or_else(|e| {
            let (outer, inner) = split_at_file(archive).ok_or(e)?;
            fs::canonicalize(outer).map(|o| o.join(inner))
        })
        .unwrap_or_else(|_| archive.to_path_buf());
    let Some(path) = absolute.to_str().filter(|p| !p.contains(['\n', '\r'])) else {
        return;
    };
    let meta = fs::metadata(archive).ok();
    let mut text = format!("archive={path}\n");
    if let Some(m) = &meta {
        text.push_str(&format!("size={}\n", m.len()));
        if let Some(s) = m.modified().ok().and_then(seconds) {
            text.push_str(&format!("modified={s}\n"));
        }
    }
    if let Some(s) = seconds(SystemTime::now()) {
        text.push_str(&format!("extracted={s}\n"));
    }
    let _ = fs::write(source_file(folder), text);
}

/// The recorded origin of cache folder `folder`, if any.
pub fn read_cache_source(folder: &Path) -> Option<CacheSource> {
    let text = fs::read_to_string(source_file(folder)).ok()?;
    let field = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key)?.strip_prefix('='))
            .map(str::to_owned)
    };
    let number = |key: &str| field(key).and_then(|v| v.parse().ok());
    Some(CacheSource {
        archive: PathBuf::from(field("archive").filter(|a| !a.is_empty())?),
        size: number("size"),
        modified: number("modified"),
        extracted: number("extracted"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recorded_source_reads_back() {
        let dir = tempfile::tempdir().expect("tempdir");
        let archive = dir.path().join("A.fmu");
        fs::write(&archive, b"12345").expect("write");
        let folder = dir.path().join("ab".repeat(32));
        fs::create_dir(&folder).expect("mkdir");
        assert_eq!(read_cache_source(&folder), None);
        record_cache_source(&folder, &archive);
        assert_eq!(
            source_file(&folder),
            dir.path().join(format!("{}.source", "ab".repeat(32)))
        );
        let s = read_cache_source(&folder).expect("recorded");
        assert_eq!(s.archive, fs::canonicalize(&archive).expect("canonical"));
        assert_eq!(s.size, Some(5));
        assert!(s.modified.is_some() && s.extracted.is_some(), "{s:?}");
        fs::write(source_file(&folder), "garbage").expect("write");
        assert_eq!(read_cache_source(&folder), None);
    }
}
