//! Loading and unloading our FMUs again and again costs no memory (issue 12, finding 2).
//!
//! Hosts such as fmpy (a new `FMU2Slave` per run), parameter studies and tools that reload
//! the FMU on each run `dlopen` / instantiate / free / `dlclose` the binary many times. Before
//! this test the export layer built each model's variable table and description on the heap
//! at the first instantiate and kept them in a static: after `dlclose` that memory was
//! unreachable, about 43 kB per load of the plant. Here each project FMU goes through
//! [`CYCLES`] such cycles and its resident set must stay flat, measured as the ratio of the
//! RSS after the cycles to the RSS after a few warm-up cycles (never a timing). Each cycle
//! checks that the binary really left the process (`dlopen(RTLD_NOLOAD)` finds it no more),
//! so nothing (a loader cache, a thread-local destructor pinning the library) hides a leak.

#[path = "support/project_fmus.rs"]
mod project_fmus;

use std::ffi::CString;
use std::io::Read;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};

use cosim::fmi2::{FMI2_CO_SIMULATION, Instance, InstantiateArgs, Library, null_sink};

/// Load / instantiate / initialise / step / free / unload cycles per FMU.
const CYCLES: usize = 1000;
/// Cycles before the first RSS reading: the allocator's and the loader's first-use costs.
const WARM_UP: usize = 20;
/// The largest RSS growth accepted over [`CYCLES`] cycles, as a ratio end / start. Before the
/// fix the plant grew by about 43 MB over 1000 cycles on a start of about 10 MB (ratio > 4).
const MAX_RATIO: f64 = 1.10;

/// The resident set size of this process, in bytes (`/proc/self/statm`, pages × page size).
fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("read /proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("resident pages in /proc/self/statm");
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    pages * page as u64
}

/// Whether the shared library at `path` is mapped in this process.
fn is_loaded(path: &Path) -> bool {
    let c = CString::new(path.as_os_str().as_bytes()).expect("path without NUL");
    // SAFETY: RTLD_NOLOAD only looks the library up; a handle it returns holds one more
    // reference, released at once.
    unsafe {
        let handle = libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD);
        if handle.is_null() {
            false
        } else {
            libc::dlclose(handle);
            true
        }
    }
}

/// The linux64 binary of `archive`, extracted into `dir`, and the archive's GUID.
fn extract_binary(archive: &Path, dir: &Path) -> (PathBuf, String) {
    let md = cosim::fmu::read_model_description(archive)
        .unwrap_or_else(|e| panic!("{}: {e}", archive.display()));
    let id = md
        .co_simulation
        .as_ref()
        .expect("a CoSimulation element")
        .model_identifier
        .clone();
    let file = std::fs::File::open(archive).expect("open the archive");
    let mut zip = zip::ZipArchive::new(file).expect("a zip archive");
    let mut entry = zip
        .by_name(&format!("binaries/linux64/{id}.so"))
        .expect("binaries/linux64/<id>.so in the archive");
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).expect("read the binary");
    let path = dir.join(format!("{id}.so"));
    std::fs::write(&path, bytes).expect("write the binary");
    (path, md.guid)
}

/// One cycle: dlopen, fmi2Instantiate, initialise, one step, fmi2FreeInstance, dlclose.
fn cycle(binary: &Path, guid: &str, resources: &str) {
    let library = Library::load(binary, None).expect("dlopen");
    {
        let mut instance = Instance::instantiate(
            &library,
            InstantiateArgs {
                instance_name: "reload",
                fmu_type: FMI2_CO_SIMULATION,
                guid,
                resource_location: resources,
                visible: false,
                logging_on: false,
                log_sink: null_sink(),
            },
        )
        .expect("fmi2Instantiate");
        instance.setup_experiment(None, 0.0, None).expect("setup");
        instance.enter_initialization_mode().expect("enter init");
        instance.exit_initialization_mode().expect("exit init");
        instance.do_step(0.0, 1e-3, true).expect("fmi2DoStep");
        instance.terminate().expect("fmi2Terminate");
    }
    drop(library);
    assert!(
        !is_loaded(binary),
        "{} is still mapped after its last dlclose: the test would not see a leak per load",
        binary.display()
    );
}

/// The environment variable naming the FMU that [`one_fmu_in_this_process`] reloads.
const FMU_VAR: &str = "RISE_RELOAD_FMU";

/// Each FMU is measured in a process of its own (this test binary again, running
/// [`one_fmu_in_this_process`]), so one FMU's memory never hides or inflates another's.
#[test]
fn reloading_each_fmu_keeps_memory_flat() {
    let archives: Vec<String> = project_fmus::archives()
        .into_iter()
        .filter(|a| a.ends_with(".fmu"))
        .collect();
    assert!(archives.len() >= 3, "the project's FMUs: {archives:?}");
    let mut failures = Vec::new();
    for name in &archives {
        let id = name.trim_end_matches(".fmu");
        // Built (if needed) here, once, not by the children.
        project_fmus::fmu_path(id);
        let out = std::process::Command::new(std::env::current_exe().expect("this test binary"))
            .args([
                "one_fmu_in_this_process",
                "--exact",
                "--ignored",
                "--nocapture",
            ])
            .args(["--test-threads", "1"])
            .env(FMU_VAR, id)
            .output()
            .expect("run this test binary again");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let line = stderr
            .lines()
            .find(|l| l.starts_with(&format!("{id}: RSS")))
            .unwrap_or("(no measurement)")
            .to_owned();
        eprintln!("{line}");
        if !out.status.success() {
            let detail = if line.starts_with('(') {
                stderr.as_ref()
            } else {
                ""
            };
            failures.push(format!("{id} ({}): {line}{detail}", out.status));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The measurement of one FMU, run by [`reloading_each_fmu_keeps_memory_flat`] in a process
/// of its own (ignored when run directly: it needs the FMU's name in `RISE_RELOAD_FMU`).
#[test]
#[ignore = "run by reloading_each_fmu_keeps_memory_flat, one process per FMU"]
fn one_fmu_in_this_process() {
    let id = std::env::var(FMU_VAR).expect("RISE_RELOAD_FMU names the FMU to reload");
    let dir = tempfile::tempdir().expect("temporary folder");
    let resources = format!("file://{}/resources", dir.path().display());
    let (binary, guid) = extract_binary(&project_fmus::fmu_path(&id), dir.path());
    for _ in 0..WARM_UP {
        cycle(&binary, &guid, &resources);
    }
    let start = rss_bytes();
    for _ in 0..CYCLES {
        cycle(&binary, &guid, &resources);
    }
    let end = rss_bytes();
    let ratio = end as f64 / start as f64;
    let line = format!(
        "{id}: RSS {:.2} MB after {WARM_UP} warm-up cycles, {:.2} MB after {CYCLES} more \
         (ratio {ratio:.3}, {:.0} bytes per cycle)",
        start as f64 / 1e6,
        end as f64 / 1e6,
        (end as f64 - start as f64) / CYCLES as f64
    );
    eprintln!("{line}");
    assert!(
        ratio <= MAX_RATIO,
        "reloading {id} grows the resident set beyond {MAX_RATIO}x: {line}"
    );
}
