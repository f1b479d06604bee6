//! fmi2Instantiate's `fmuResourceLocation`: the `file:` URI of the unzipped FMU's
//! `resources` folder, turned into a path of the platform the FMU runs on.
//!
//! Masters write this URI in several forms, all of which are accepted:
//!
//! | URI | Windows path | POSIX path |
//! |---|---|---|
//! | `file:///C:/Users/a%20b/resources` (RFC 8089) | `C:\Users\a b\resources` | `/C:/Users/a b/resources` |
//! | `file:/C:/x` (one slash, older tools) | `C:\x` | `/C:/x` |
//! | `file://localhost/C:/x` | `C:\x` | `/C:/x` |
//! | `file:///C|/x` (legacy drive form) | `C:\x` | `/C|/x` |
//! | `file://server/share/x` (UNC) | `\\server\share\x` | (error) |
//! | `file:////server/share/x` (UNC, four slashes) | `\\server\share\x` | `//server/share/x` |
//! | `file:///tmp/a%20b` | `\tmp\a b` | `/tmp/a b` |
//! | `file://localhost/tmp/x`, `file:/tmp/x` | `\tmp\x` | `/tmp/x` |
//!
//! The scheme and `localhost` are case-insensitive; `%XX` escapes are decoded (a `%` not
//! followed by two hex digits is kept as it is, as lenient readers do with paths that a
//! master forgot to encode); a query or fragment is dropped; the decoded path must be UTF-8.
//! The parser is plain string code, so both styles are unit-tested on every platform.

use std::path::PathBuf;

/// Which platform's paths to produce.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathStyle {
    /// Drive letters and UNC shares, `\` separators.
    Windows,
    /// `/` separators, no host.
    Posix,
}

impl PathStyle {
    /// The style of the platform this binary was built for.
    pub const NATIVE: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Posix
    };
}

/// Decode `%XX` escapes; a `%` without two hex digits after it stays literal.
fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%'
            && i + 2 < bytes.len()
            && let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8(out).map_err(|_| "its percent-decoded path is not UTF-8".to_string())
}

/// `X:` or `X|` at the start of `s` (a drive letter), with what follows it.
fn drive(s: &str) -> Option<(char, &str)> {
    let mut chars = s.chars();
    let letter = chars.next().filter(char::is_ascii_alphabetic)?;
    match chars.next() {
        Some(':' | '|') => {
            let rest = chars.as_str();
            (rest.is_empty() || rest.starts_with('/')).then_some((letter, rest))
        }
        _ => None,
    }
}

/// The path that the `file:` URI `uri` names, in `style`; the error says why there is none.
pub fn file_uri_to_path(uri: &str, style: PathStyle) -> Result<String, String> {
    let scheme_end = uri
        .find(':')
        .ok_or_else(|| format!("`{uri}` is not a URI (no scheme)"))?;
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return Err(format!(
            "`{uri}`: only file: URIs name a local folder (scheme `{}`)",
            &uri[..scheme_end]
        ));
    }
    let mut rest = &uri[scheme_end + 1..];
    if let Some(end) = rest.find(['?', '#']) {
        rest = &rest[..end];
    }
    // (host, path): the path keeps its leading '/'.
    let (host, path) = if let Some(after) = rest.strip_prefix("//") {
        if after.starts_with("//") {
            // file:////server/share: a UNC path written as an empty authority + "//server/share".
            ("", after)
        } else {
            match after.find('/') {
                Some(slash) => (&after[..slash], &after[slash..]),
                None => (after, ""),
            }
        }
    } else if rest.starts_with('/') {
        ("", rest)
    } else {
        return Err(format!("`{uri}`: a file: URI needs an absolute path"));
    };
    let host = percent_decode(host).map_err(|e| format!("`{uri}`: {e}"))?;
    let path = percent_decode(path).map_err(|e| format!("`{uri}`: {e}"))?;
    let local = host.is_empty() || host.eq_ignore_ascii_case("localhost");
    match style {
        PathStyle::Posix => {
            if !local {
                return Err(format!(
                    "`{uri}` names host `{host}`: a POSIX path cannot reach another host"
                ));
            }
            if path.is_empty() {
                return Err(format!("`{uri}` has an empty path"));
            }
            Ok(path)
        }
        PathStyle::Windows => {
            let windows = |p: &str| p.replace('/', "\\");
            if !local {
                // file://server/share/x: a UNC path.
                return Ok(format!("\\\\{host}{}", windows(&path)));
            }
            if path.is_empty() {
                return Err(format!("`{uri}` has an empty path"));
            }
            if let Some(unc) = path.strip_prefix("//") {
                return Ok(format!("\\\\{}", windows(unc)));
            }
            match drive(&path[1..]) {
                Some((letter, tail)) => {
                    let tail = if tail.is_empty() { "/" } else { tail };
                    Ok(format!("{}:{}", letter.to_ascii_uppercase(), windows(tail)))
                }
                // A rooted path without a drive: the current drive's root, as Windows reads it.
                None => Ok(windows(&path)),
            }
        }
    }
}

/// [`file_uri_to_path`] in this platform's style, as a [`PathBuf`].
pub fn resource_path(uri: &str) -> Result<PathBuf, String> {
    file_uri_to_path(uri, PathStyle::NATIVE).map(PathBuf::from)
}

#[cfg(test)]
mod tests {
    use super::*;
    use PathStyle::{Posix, Windows};

    fn win(uri: &str) -> String {
        file_uri_to_path(uri, Windows).unwrap_or_else(|e| panic!("{uri}: {e}"))
    }

    fn posix(uri: &str) -> String {
        file_uri_to_path(uri, Posix).unwrap_or_else(|e| panic!("{uri}: {e}"))
    }

    #[test]
    fn windows_drive_paths() {
        assert_eq!(
            win("file:///C:/Users/a%20b/resources"),
            r"C:\Users\a b\resources"
        );
        assert_eq!(win("file:/C:/x/y"), r"C:\x\y");
        assert_eq!(win("file://localhost/c:/x"), r"C:\x");
        assert_eq!(win("file://LOCALHOST/D:/x/"), r"D:\x\");
        assert_eq!(win("FILE:///C|/x"), r"C:\x");
        assert_eq!(win("file:///C%3A/x"), r"C:\x");
        assert_eq!(win("file:///Z:"), r"Z:\");
        assert_eq!(
            win("file:///C:/Program%20Files/%C3%BC%25/res?x=1#frag"),
            r"C:\Program Files\ü%\res"
        );
        // A rooted path without a drive (wine maps / to Z:, Windows to the current drive).
        assert_eq!(win("file:///tmp/fmu/resources"), r"\tmp\fmu\resources");
    }

    #[test]
    fn windows_unc_paths() {
        assert_eq!(
            win("file://server/share/dir%20x/resources"),
            r"\\server\share\dir x\resources"
        );
        assert_eq!(win("file:////server/share/dir"), r"\\server\share\dir");
        assert_eq!(win("file://server"), r"\\server");
    }

    #[test]
    fn posix_paths() {
        assert_eq!(
            posix("file:///tmp/a%20b/%25x/%C3%BC/resources"),
            "/tmp/a b/%x/ü/resources"
        );
        assert_eq!(posix("file://localhost/tmp/x"), "/tmp/x");
        assert_eq!(posix("file:/tmp/x"), "/tmp/x");
        assert_eq!(posix("file:////server/share"), "//server/share");
        // `C:` is an ordinary directory name on POSIX.
        assert_eq!(posix("file:///C:/x"), "/C:/x");
        // Unencoded characters and a stray '%' are read as they are.
        assert_eq!(posix("file:///tmp/100% done"), "/tmp/100% done");
        assert_eq!(posix("file:///tmp/%4"), "/tmp/%4");
        assert_eq!(posix("file:///tmp/%"), "/tmp/%");
    }

    #[test]
    fn the_same_uri_reads_back_what_the_master_encoded() {
        // What cosim::fmu::file_uri writes for a POSIX path.
        assert_eq!(
            posix("file:///tmp/rise%20fmu/%25x/%C3%BC/resources"),
            "/tmp/rise fmu/%x/ü/resources"
        );
    }

    #[test]
    fn refusals_say_why() {
        for (uri, style, why) in [
            ("http://example.com/x", Windows, "scheme `http`"),
            ("no-scheme", Posix, "no scheme"),
            ("file:relative/path", Posix, "absolute path"),
            ("file://server/share", Posix, "host `server`"),
            ("file:///tmp/%FF", Posix, "not UTF-8"),
            ("file://", Windows, "empty path"),
            ("file://localhost", Posix, "empty path"),
        ] {
            let e = file_uri_to_path(uri, style).expect_err(uri);
            assert!(e.contains(why), "{uri}: {e}");
        }
    }

    /// Every short URI over the characters that matter either parses or is refused: no panic
    /// (the parser runs inside fmi2Instantiate).
    #[test]
    fn no_uri_makes_it_panic() {
        let alphabet = ["/", ":", "%", "C", "|", "?", "#", "é", "2", "F", "h"];
        let mut count = 0;
        for prefix in [
            "file:",
            "file:/",
            "file://",
            "file:///",
            "FILE://localhost",
            "x",
        ] {
            for a in alphabet {
                for b in alphabet {
                    for c in alphabet {
                        for style in [Windows, Posix] {
                            let _ = file_uri_to_path(&format!("{prefix}{a}{b}{c}"), style);
                            count += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(count, 6 * 11 * 11 * 11 * 2);
    }

    #[test]
    fn native_style_matches_the_target() {
        assert_eq!(PathStyle::NATIVE == Windows, cfg!(windows));
        let p = resource_path(if cfg!(windows) {
            "file:///C:/a%20b"
        } else {
            "file:///a%20b"
        })
        .unwrap();
        assert!(p.is_absolute(), "{}", p.display());
    }
}
