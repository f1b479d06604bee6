//! The project's own archives (`target/fmu/<modelIdentifier>.fmu` for every model fmu-pack
//! lists, and the systems `target/fmu/ClosedLoop.ssp`, `ArmLoop.ssp`, `Chain6Loop.ssp`), built by `scripts/build-fmus.sh` when one is
//! missing or older than the sources it is made from: the one helper every test uses, so no
//! test runs against stale FMUs after a model edit. The build runs at most once per test process (`OnceLock`) and under an
//! exclusive `flock` on `target/fmu-build.lock`, so parallel tests and test binaries never
//! race on the archives.
//!
//! Include it with `#[path = "support/project_fmus.rs"] mod project_fmus;`.
#![allow(dead_code)]

use std::fs;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::SystemTime;

/// The crates and files whose changes change the FMU archives (besides every `fmu-*`
/// model crate, found by [`sources`]): what the model crates and fmu-pack link (`cargo tree
/// -e normal` of each), not the certificate crate, which only generates the controller's
/// committed `cert_defaults*.rs` files.
const SOURCES: &[&str] = &[
    "fmi-export",
    "fmi2-abi",
    "fmi3-abi",
    "fmu-pack",
    "modelDescription",
    "ode",
    "pendulum-physics",
    "certificate-conditions",
    "scripts/build-fmus.sh",
    "Cargo.lock",
];

/// The models of fmu-pack's list (read from its source, where the list lives) with the FMI
/// versions of their archives (`"2,3"`, `"2"`, `"3"`).
fn models() -> Vec<(String, String)> {
    let pack = fs::read_to_string(root().join("fmu-pack/src/main.rs")).unwrap_or_default();
    let field = |l: &str, key: &str| {
        l.trim()
            .strip_prefix(key)
            .and_then(|l| l.strip_suffix("\","))
            .map(str::to_owned)
    };
    let mut out = Vec::new();
    let mut id = None;
    for l in pack.lines() {
        if let Some(i) = field(l, "id: \"") {
            id = Some(i);
        } else if let Some(v) = field(l, "fmi: \"")
            && let Some(i) = id.take()
        {
            out.push((i, v));
        }
    }
    assert!(!out.is_empty(), "no model found in fmu-pack/src/main.rs");
    out
}

/// Every FMI 2.0 archive the build writes: one per model of fmu-pack's list with an FMI 2.0
/// archive, and the SSP.
pub fn archives() -> Vec<String> {
    let mut out: Vec<String> = models()
        .into_iter()
        .filter(|(_, v)| v.contains('2'))
        .map(|(id, _)| format!("{id}.fmu"))
        .collect();
    out.push("ClosedLoop.ssp".to_owned());
    out
}

/// The systems fmu-pack writes from the FMI 2.0 archives only (its `LOOPS` besides
/// ClosedLoop.ssp, which has an FMI 3.0 twin).
pub const FMI2_SYSTEMS: &[&str] = &["ArmLoop.ssp", "Chain6Loop.ssp"];

/// The SSP 2.0 systems fmu-pack writes from the FMI 3.0 archives (its `LOOPS`).
pub const FMI3_SYSTEMS: &[&str] = &[
    "fmi3/ClosedLoop.ssp",
    "fmi3/ArmLoop.ssp",
    "fmi3/Chain6Loop.ssp",
];

/// [`archives`] and the FMI 3.0 ones (`fmi3/<id>.fmu` of every model with an FMI 3.0 archive,
/// [`FMI3_SYSTEMS`]), and [`FMI2_SYSTEMS`]: everything the build writes, which must all be
/// newer than the sources.
pub fn all_archives() -> Vec<String> {
    let fmi3 = models()
        .into_iter()
        .filter(|(_, v)| v.contains('3'))
        .map(|(id, _)| format!("fmi3/{id}.fmu"))
        .chain(FMI3_SYSTEMS.iter().map(|s| s.to_string()));
    archives()
        .into_iter()
        .chain(fmi3)
        .chain(FMI2_SYSTEMS.iter().map(|s| s.to_string()))
        .collect()
}

fn sources() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = SOURCES.iter().map(|s| root().join(s)).collect();
    if let Ok(entries) = fs::read_dir(root()) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with("fmu-") {
                out.push(e.path());
            }
        }
    }
    out
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The folder holding the built archives.
pub fn fmu_dir() -> PathBuf {
    root().join("target/fmu")
}

/// Every archive, built first if one is missing or stale. Panics with the build's output
/// when the build fails.
fn built() {
    static BUILT: OnceLock<Result<(), String>> = OnceLock::new();
    if let Err(message) = BUILT.get_or_init(ensure_built) {
        panic!("{message}");
    }
}

/// The archive of `model_identifier`, built first if needed. Panics with the build's output
/// when the build fails.
pub fn fmu_path(model_identifier: &str) -> PathBuf {
    built();
    let path = fmu_dir().join(format!("{model_identifier}.fmu"));
    assert!(path.is_file(), "{} was not built", path.display());
    path
}

/// The FMI 3.0 archive `target/fmu/fmi3/<model_identifier>.fmu`, built first if needed.
pub fn fmu3_path(model_identifier: &str) -> PathBuf {
    built();
    let path = fmu_dir().join(format!("fmi3/{model_identifier}.fmu"));
    assert!(path.is_file(), "{} was not built", path.display());
    path
}

/// `target/fmu/fmi3/ClosedLoop.ssp` (the loop of the FMI 3.0 archives), built first if
/// needed.
pub fn ssp3_path() -> PathBuf {
    fmu_path("PendulumPlant");
    fmu_dir().join("fmi3/ClosedLoop.ssp")
}

/// `target/fmu/<name>.ssp` (`ClosedLoop`, `ArmLoop`, `Chain6Loop`), built first if needed.
pub fn system_path(name: &str) -> PathBuf {
    fmu_path("PendulumPlant");
    let path = fmu_dir().join(format!("{name}.ssp"));
    assert!(path.is_file(), "{} was not built", path.display());
    path
}

/// `target/fmu/fmi3/<name>.ssp` (`ClosedLoop`, `ArmLoop`, `Chain6Loop`: SSP 2.0 over the FMI
/// 3.0 archives), built first if needed.
pub fn system3_path(name: &str) -> PathBuf {
    fmu_path("PendulumPlant");
    let path = fmu_dir().join(format!("fmi3/{name}.ssp"));
    assert!(path.is_file(), "{} was not built", path.display());
    path
}

/// `target/fmu/ClosedLoop.ssp`, built first if needed.
pub fn ssp_path() -> PathBuf {
    fmu_path("PendulumPlant");
    fmu_dir().join("ClosedLoop.ssp")
}

fn newest_source() -> Option<SystemTime> {
    fn walk(path: &Path, newest: &mut Option<SystemTime>) {
        let Ok(meta) = fs::metadata(path) else { return };
        if meta.is_dir() {
            if path.file_name().is_some_and(|n| n == "target") {
                return;
            }
            if let Ok(entries) = fs::read_dir(path) {
                for entry in entries.flatten() {
                    walk(&entry.path(), newest);
                }
            }
        } else if let Ok(modified) = meta.modified() {
            *newest = Some(newest.map_or(modified, |n| n.max(modified)));
        }
    }
    let mut newest = None;
    for source in sources() {
        walk(&source, &mut newest);
    }
    newest
}

fn up_to_date() -> bool {
    let newest = newest_source();
    all_archives().iter().all(|name| {
        let built = fs::metadata(fmu_dir().join(name))
            .and_then(|m| m.modified())
            .ok();
        match (built, newest) {
            (Some(built), Some(newest)) => built >= newest,
            (Some(_), None) => true,
            (None, _) => false,
        }
    })
}

fn ensure_built() -> Result<(), String> {
    if up_to_date() {
        return Ok(());
    }
    let target = root().join("target");
    fs::create_dir_all(&target).map_err(|e| format!("create {}: {e}", target.display()))?;
    let lock_path = target.join("fmu-build.lock");
    let lock = fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(|e| format!("open {}: {e}", lock_path.display()))?;
    // SAFETY: flock on a file descriptor we own and keep open for the whole build; the
    // lock is released when `lock` is closed at the end of this function.
    if unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX) } != 0 {
        return Err(format!(
            "flock {}: {}",
            lock_path.display(),
            std::io::Error::last_os_error()
        ));
    }
    // Another process may have built them while we waited for the lock.
    if up_to_date() {
        return Ok(());
    }
    eprintln!("note: building the FMUs with scripts/build-fmus.sh");
    let output = Command::new("bash")
        .arg(root().join("scripts/build-fmus.sh"))
        .current_dir(root())
        .output()
        .map_err(|e| format!("cannot run scripts/build-fmus.sh: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "scripts/build-fmus.sh failed ({}):\n{}\n{}",
            output.status,
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    drop(lock);
    Ok(())
}
