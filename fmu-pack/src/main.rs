//! `fmu-pack OUT_DIR STAGING_DIR`: zip the staged FMU folders of every model in [`MODELS`]:
//! the FMI 2.0 folder `STAGING_DIR/<modelIdentifier>` into `OUT_DIR/<modelIdentifier>.fmu`
//! and, when it was staged, the FMI 3.0 folder `STAGING_DIR/fmi3/<modelIdentifier>` into
//! `OUT_DIR/fmi3/<modelIdentifier>.fmu`, and the systems of [`LOOPS`] from the FMI 3.0
//! archives in SSP 2.0 (the version that names FMI 3.0 components): `OUT_DIR/fmi3/ClosedLoop.ssp`,
//! `fmi3/ArmLoop.ssp`, `fmi3/Chain6Loop.ssp`; then write the systems of [`LOOPS`] from the
//! FMI 2.0 archives in SSP 1.0: `OUT_DIR/ClosedLoop.ssp`
//! (PendulumPlant and RiseController), `OUT_DIR/ArmLoop.ssp` (TwoLinkArm and
//! RiseController_n2) and `OUT_DIR/Chain6Loop.ssp` (PendulumChain_n6 and RiseController_n6).
//! Each folder holds modelDescription.xml, documentation/ and
//! `binaries/<platform>/<id>.<ext>` for the platforms of [`PLATFORMS`] that were built, under
//! that FMI version's folder names. `fmu-pack models` prints [`MODELS`], one model a line, and
//! `fmu-pack platforms` prints [`PLATFORMS`], for scripts/build-fmus.sh: the list of the
//! project's FMUs and the list of the platforms they are built for live here and nowhere else.
//!
//! The staged modelDescription.xml files are written by each model crate's
//! `describe-*` binary from the table its FMU binary serves (`--fmi-version 3 DIR` for FMI
//! 3.0); this tool reads them back like any FMI tool would (and refuses a folder whose binary
//! does not match its modelIdentifier). One modelDescription.xml serves every platform.
//! Archives are reproducible: entries sorted, fixed timestamps and permissions, so two
//! builds are byte-identical.
//!
//! No archive carries `sources/buildDescription.xml`: FMI 3.0 defines it to describe how to
//! build the FMU from the C sources in `sources/`, and we ship no sources (the binaries are
//! built from Rust crates), so writing one would be false.

use model_description::{Causality, ModelDescription, VariableKind};
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// One FMU of the project: how scripts/build-fmus.sh builds and stages it.
struct ModelCrate {
    /// The cargo package (built with feature `<package>/export`).
    package: &'static str,
    /// The library name: cargo writes `<prefix><lib>.<ext>` (see [`Platform`]).
    lib: &'static str,
    /// The modelIdentifier: the archive is `<id>.fmu`, the binaries `binaries/<platform>/<id>.<ext>`.
    id: &'static str,
    /// The binary of the package that writes modelDescription.xml and documentation/.
    describe: &'static str,
    /// Cargo features of the package besides `export`, comma-separated, for a package that
    /// builds several FMUs (fmu-chain, fmu-controller: the size); `""` for none (`-` in `fmu-pack models`).
    features: &'static str,
    /// The FMI versions of its archives: `"2,3"`, `"2"` (fmu-chain's fixed sizes: their FMI 3.0
    /// FMU is `PendulumChain` with structural n) or `"3"` (`PendulumChain`: FMI 2.0 has no
    /// structural parameters). The sixth column of `fmu-pack models`. Two rows may share a
    /// modelIdentifier when their versions are disjoint (RiseController: `"2"` for the n = 3
    /// build, `"3"` for the structural one); [`rows_are_distinct`] checks it.
    fmi: &'static str,
}

/// Every FMU the project builds. To add a model, add its line here (see ARCHITECTURE.md,
/// "How to add a model").
const MODELS: &[ModelCrate] = &[
    ModelCrate {
        package: "fmu-plant",
        lib: "fmu_plant",
        id: "PendulumPlant",
        describe: "describe-plant",
        features: "",
        fmi: "2,3",
    },
    // RiseController: two rows, one modelIdentifier, disjoint FMI versions: the FMI 2.0
    // archive is the n = 3 build, the FMI 3.0 one the structural build (n = 2..=10).
    ModelCrate {
        package: "fmu-controller",
        lib: "fmu_controller",
        id: "RiseController",
        describe: "describe-controller",
        features: "",
        fmi: "2",
    },
    ModelCrate {
        package: "fmu-controller",
        lib: "fmu_controller",
        id: "RiseController",
        describe: "describe-controller",
        features: "structural",
        fmi: "3",
    },
    ModelCrate {
        package: "fmu-controller",
        lib: "fmu_controller",
        id: "RiseController_n2",
        describe: "describe-controller",
        features: "n2",
        fmi: "2",
    },
    ModelCrate {
        package: "fmu-controller",
        lib: "fmu_controller",
        id: "RiseController_n6",
        describe: "describe-controller",
        features: "n6",
        fmi: "2",
    },
    ModelCrate {
        package: "fmu-dahlquist",
        lib: "fmu_dahlquist",
        id: "Dahlquist",
        describe: "describe-dahlquist",
        features: "",
        fmi: "2,3",
    },
    ModelCrate {
        package: "fmu-chain",
        lib: "fmu_chain",
        id: "PendulumChain_n2",
        describe: "describe-chain",
        features: "n2",
        fmi: "2",
    },
    ModelCrate {
        package: "fmu-chain",
        lib: "fmu_chain",
        id: "PendulumChain_n3",
        describe: "describe-chain",
        features: "n3",
        fmi: "2",
    },
    ModelCrate {
        package: "fmu-chain",
        lib: "fmu_chain",
        id: "PendulumChain_n6",
        describe: "describe-chain",
        features: "n6",
        fmi: "2",
    },
    ModelCrate {
        package: "fmu-chain",
        lib: "fmu_chain",
        id: "PendulumChain",
        describe: "describe-chain",
        features: "structural",
        fmi: "3",
    },
    ModelCrate {
        package: "fmu-arm",
        lib: "fmu_arm",
        id: "TwoLinkArm",
        describe: "describe-arm",
        features: "",
        fmi: "2,3",
    },
];

/// One platform the FMU binaries are built for.
struct Platform {
    /// The folder under `binaries/` as FMI 2.0 (section 2.1.13) names it; `None` where FMI
    /// 2.0 has no name for the platform (its FMI 2.0 archives then carry no binary for it).
    fmi2: Option<&'static str>,
    /// The folder under `binaries/` as FMI 3.0 (section 2.5.1.1, `<arch>-<sys>`) names it.
    fmi3: &'static str,
    /// The Rust target triple. The build host's own target is built natively (no
    /// `--target`, into target/release); any other is cross-compiled into target/<triple>/.
    target: &'static str,
    /// cargo writes the cdylib as `<prefix><lib>.<ext>`; the FMU's binary is `<id>.<ext>`.
    prefix: &'static str,
    ext: &'static str,
    /// The linker a cross build needs, as `.cargo/config.toml` sets it for the target
    /// (with the flags that make it reproducible and stripped); `None` for the default.
    linker: Option<&'static str>,
    /// The Debian package that provides `linker`; build-fmus.sh installs it when missing.
    apt: Option<&'static str>,
}

/// Every platform the FMUs are built for, in the order scripts/build-fmus.sh builds them.
/// To add one, add its line here and, for a cross build, its `[target.<triple>]` section
/// in `.cargo/config.toml` (README, "How to add another platform").
const PLATFORMS: &[Platform] = &[
    Platform {
        fmi2: Some("linux64"),
        fmi3: "x86_64-linux",
        target: "x86_64-unknown-linux-gnu",
        prefix: "lib",
        ext: "so",
        linker: None,
        apt: None,
    },
    Platform {
        fmi2: Some("win64"),
        fmi3: "x86_64-windows",
        target: "x86_64-pc-windows-gnu",
        prefix: "",
        ext: "dll",
        linker: Some("x86_64-w64-mingw32-gcc"),
        apt: Some("gcc-mingw-w64-x86-64-win32"),
    },
    Platform {
        fmi2: None,
        fmi3: "aarch64-linux",
        target: "aarch64-unknown-linux-gnu",
        prefix: "lib",
        ext: "so",
        linker: Some("aarch64-linux-gnu-gcc"),
        apt: Some("gcc-aarch64-linux-gnu"),
    },
];

/// The FMI version of an archive: it decides the platform folders' names and the reader of
/// its modelDescription.xml.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fmi {
    V2,
    V3,
}

impl Fmi {
    /// The folder of platform `p` under `binaries/` in this version, if it names one.
    fn folder(self, p: &Platform) -> Option<&'static str> {
        match self {
            Fmi::V2 => p.fmi2,
            Fmi::V3 => Some(p.fmi3),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Fmi::V2 => "FMI 2.0",
            Fmi::V3 => "FMI 3.0",
        }
    }
}

/// One closed loop fmu-pack writes as an SSP 1.0 system `OUT_DIR/<name>.ssp`: the plant and
/// the controller of `joints` joints as components `plant` and `controller`, plant q, qdot →
/// controller q, qdot, controller u → plant u.
struct Loop {
    /// The system's name and file name.
    name: &'static str,
    /// The plant's modelIdentifier (a row of [`MODELS`]).
    plant: &'static str,
    /// The controller's modelIdentifier (a row of [`MODELS`]).
    controller: &'static str,
    joints: usize,
    /// `ssd:System`'s description.
    description: &'static str,
    /// The FMI 3.0 plant and controller of `fmi3/<name>.ssp` (SSP 2.0, [`write_ssp2`]).
    plant3: &'static str,
    controller3: &'static str,
    /// The value `fmi3/<name>.ssp` binds to the structural parameter `n` of each component
    /// that has one, their arrays then sized by it (`<ssc:Dimension sizeConnector="n"/>`);
    /// `None`: no binding, the arrays with their fixed sizes (ClosedLoop).
    n: Option<usize>,
}

/// The paper's loop (FMI 2.0 and, with the same SystemStructure.ssd, FMI 3.0).
const CLOSED_LOOP: Loop = Loop {
    name: "ClosedLoop",
    plant: "PendulumPlant",
    controller: "RiseController",
    joints: 3,
    description: "Three coupled inverted pendulums under RISE control (Fig. 4 of the paper with the default parameters)",
    plant3: "PendulumPlant",
    controller3: "RiseController",
    n: None,
};

/// Every system fmu-pack writes, from the FMI 2.0 archives (SSP 1.0) and from the FMI 3.0
/// ones (SSP 2.0, `fmi3/`) (design §10: ArmLoop, Chain6Loop).
const LOOPS: &[Loop] = &[
    CLOSED_LOOP,
    Loop {
        name: "ArmLoop",
        plant: "TwoLinkArm",
        controller: "RiseController_n2",
        joints: 2,
        description: "A two-link arm in a vertical plane (TwoLinkArm, M(q) and Coriolis forces; outside Proposition 1) \
                      under RISE control of two joints (scenario arm-tracking: sinusoidal tracking)",
        plant3: "TwoLinkArm",
        controller3: "RiseController",
        n: Some(2),
    },
    Loop {
        name: "Chain6Loop",
        plant: "PendulumChain_n6",
        controller: "RiseController_n6",
        joints: 6,
        description: "Six inverted pendulums in a row coupled by springs (PendulumChain_n6, the paper's class) \
                      under RISE control of six joints (scenario chain6-rise: stabilisation)",
        plant3: "PendulumChain",
        controller3: "RiseController",
        n: Some(6),
    },
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.as_slice() {
        [_, cmd] if cmd == "models" => {
            for m in MODELS {
                let features = if m.features.is_empty() {
                    "-"
                } else {
                    m.features
                };
                println!(
                    "{} {} {} {} {features} {}",
                    m.package, m.lib, m.id, m.describe, m.fmi
                );
            }
        }
        [_, cmd] if cmd == "platforms" => {
            // One platform a line, `-` for an empty field:
            // fmi2-folder fmi3-folder target prefix ext linker apt.
            let field = |s: Option<&str>| s.filter(|s| !s.is_empty()).unwrap_or("-").to_string();
            for p in PLATFORMS {
                println!(
                    "{} {} {} {} {} {} {}",
                    field(p.fmi2),
                    p.fmi3,
                    p.target,
                    field(Some(p.prefix)),
                    p.ext,
                    field(p.linker),
                    field(p.apt)
                );
            }
        }
        [_, out, staging] => {
            if let Err(e) = run(Path::new(out), Path::new(staging)) {
                eprintln!("fmu-pack: {e}");
                std::process::exit(1);
            }
        }
        _ => {
            eprintln!(
                "usage: fmu-pack OUT_DIR STAGING_DIR | fmu-pack models | fmu-pack platforms\n\
                 (STAGING_DIR/<id>: the FMI 2.0 folders; STAGING_DIR/fmi3/<id>: the FMI 3.0 ones)"
            );
            std::process::exit(2);
        }
    }
}

/// The models to pack: every one of [`MODELS`], or those whose modelIdentifiers the
/// environment variable `RISE_FMU_ONLY` lists (space-separated; scripts/build-fmus.sh's partial
/// build for a test, which stages only those).
fn selected() -> Result<Vec<&'static ModelCrate>, String> {
    let Ok(only) = std::env::var("RISE_FMU_ONLY") else {
        return Ok(MODELS.iter().collect());
    };
    let ids: Vec<&str> = only.split_whitespace().collect();
    if let Some(bad) = ids.iter().find(|id| !MODELS.iter().any(|m| m.id == **id)) {
        let known: Vec<&str> = MODELS.iter().map(|m| m.id).collect();
        return Err(format!(
            "RISE_FMU_ONLY names `{bad}`, which is not in fmu-pack's MODELS ({})",
            known.join(", ")
        ));
    }
    Ok(MODELS.iter().filter(|m| ids.contains(&m.id)).collect())
}

/// Every (modelIdentifier, FMI version) pair is one row of [`MODELS`]: two rows of one
/// modelIdentifier must have disjoint `fmi` versions (each archive is built by one row).
fn rows_are_distinct(models: &[ModelCrate]) -> Result<(), String> {
    for (k, a) in models.iter().enumerate() {
        for b in &models[k + 1..] {
            let shared = a.fmi.split(',').find(|v| b.fmi.split(',').any(|w| w == *v));
            if let (true, Some(v)) = (a.id == b.id, shared) {
                return Err(format!(
                    "fmu-pack's MODELS has two rows of {} with FMI version {v} (features `{}` and `{}`): \
                     one archive per modelIdentifier and version",
                    a.id, a.features, b.features
                ));
            }
        }
    }
    Ok(())
}

fn run(out: &Path, staging: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    rows_are_distinct(MODELS)?;
    let models = selected()?;
    let mut packed = Vec::new();
    for &m in models.iter().filter(|m| m.fmi.contains('2')) {
        let (md, fmu) = pack_fmi2(out, &staging.join(m.id))?;
        let id = md
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str())
            .unwrap_or_default();
        if id != m.id {
            return Err(format!(
                "{}: modelIdentifier {id}, expected {}",
                staging.join(m.id).display(),
                m.id
            ));
        }
        packed.push((m.id, md, fmu));
    }
    let find = |system: &str, id: &str| {
        packed
            .iter()
            .find(|(i, _, _)| *i == id)
            .map(|(_, md, fmu)| (md, fmu.as_path()))
            .ok_or_else(|| format!("{system}.ssp needs {id}, which is not in fmu-pack's MODELS"))
    };
    // A partial build (RISE_FMU_ONLY) writes the systems all of whose models it packed.
    let in_build = |id: &str| models.iter().any(|m| m.id == id);
    for system in LOOPS
        .iter()
        .filter(|l| in_build(l.plant) && in_build(l.controller))
    {
        write_ssp(
            &out.join(format!("{}.ssp", system.name)),
            system,
            find(system.name, system.plant)?,
            find(system.name, system.controller)?,
        )?;
    }
    // ClosedLoop.ssp is always written: its two models must be in a partial build too.
    find(CLOSED_LOOP.name, CLOSED_LOOP.plant)?;
    find(CLOSED_LOOP.name, CLOSED_LOOP.controller)?;
    // FMI 3.0, after the FMI 2.0 archives and the SSP are complete: every model whose folder
    // was staged (build-fmus.sh has warned about the others).
    let out3 = out.join("fmi3");
    for &m in models.iter().filter(|m| m.fmi.contains('3')) {
        let dir = staging.join("fmi3").join(m.id);
        let path = out3.join(format!("{}.fmu", m.id));
        if dir.is_dir() {
            std::fs::create_dir_all(&out3)
                .map_err(|e| format!("cannot create {}: {e}", out3.display()))?;
            pack_fmi3(&out3, &dir, m.id)?;
        } else if path.exists() {
            // An archive of an earlier build would not match this build's FMI 2.0 one.
            std::fs::remove_file(&path)
                .map_err(|e| format!("cannot remove the stale {}: {e}", path.display()))?;
            println!(
                "removed the stale {} (no FMI 3.0 folder staged)",
                path.display()
            );
        }
    }
    // The same loops of the FMI 3.0 archives in SSP 2.0 (write_ssp2), their connectors from
    // the staged FMI 3.0 descriptions.
    for system in LOOPS {
        let ssp3 = out3.join(format!("{}.ssp", system.name));
        let (plant3, controller3) = (
            out3.join(format!("{}.fmu", system.plant3)),
            out3.join(format!("{}.fmu", system.controller3)),
        );
        // As for the FMI 2.0 systems, a partial build writes the systems all of whose models
        // it packed (and ClosedLoop always), and leaves the others alone.
        if system.name != CLOSED_LOOP.name
            && !(in_build(system.plant3) && in_build(system.controller3))
        {
            continue;
        }
        if plant3.is_file() && controller3.is_file() {
            let md3 = |id: &str| {
                let file = staging.join("fmi3").join(id).join("modelDescription.xml");
                model_description::fmi3::ModelDescription::from_file(&file)
                    .map_err(|e| format!("{}: {e}", file.display()))
            };
            write_ssp2(
                &ssp3,
                system,
                (&md3(system.plant3)?, &plant3),
                (&md3(system.controller3)?, &controller3),
            )?;
        } else if ssp3.exists() {
            std::fs::remove_file(&ssp3)
                .map_err(|e| format!("cannot remove the stale {}: {e}", ssp3.display()))?;
            println!(
                "removed the stale {} (an FMI 3.0 archive is missing)",
                ssp3.display()
            );
        }
    }
    Ok(())
}

/// Entry options: deflated, but an FMU inside an SSP is stored as it is: it is a zip
/// already (deflating it again saves 0.4 %), and an importer would inflate all of it to
/// reach the files inside, which is most of a cold start (docs/benchmarks.md).
fn options(name: &str) -> SimpleFileOptions {
    let method = if name.ends_with(".fmu") {
        zip::CompressionMethod::Stored
    } else {
        zip::CompressionMethod::Deflated
    };
    SimpleFileOptions::default()
        .compression_method(method)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644)
}

fn zip_file(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let tmp = path.with_extension("part");
    let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, data) in entries {
        zip.start_file(name.as_str(), options(name))
            .map_err(|e| err(&e))?;
        zip.write_all(data).map_err(|e| err(&e))?;
    }
    zip.finish().map_err(|e| err(&e))?;
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}

/// Every file below `dir`, as (archive name, bytes), sorted by name.
fn files(dir: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) -> Result<(), String> {
        let entries =
            std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
        for entry in entries {
            let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
            if path.is_dir() {
                walk(root, &path, out)?;
            } else {
                let name = path
                    .strip_prefix(root)
                    .map_err(|e| e.to_string())?
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                let data = std::fs::read(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                out.push((name, data));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Packs the FMI 2.0 folder `dir` into `out/<id>.fmu`, the id being its CoSimulation
/// modelIdentifier; returns its model description for ClosedLoop.ssp.
fn pack_fmi2(out: &Path, dir: &Path) -> Result<(ModelDescription, PathBuf), String> {
    let md = ModelDescription::from_file(&dir.join("modelDescription.xml"))
        .map_err(|e| e.to_string())?;
    let id = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.clone())
        .ok_or_else(|| {
            format!(
                "{}: modelDescription.xml has no CoSimulation element",
                dir.display()
            )
        })?;
    if let Some(me) = &md.model_exchange
        && me.model_identifier != id
    {
        return Err(format!(
            "{}: ModelExchange modelIdentifier {} differs from CoSimulation's {id}",
            dir.display(),
            me.model_identifier
        ));
    }
    let path = write_archive(out, dir, &id, Fmi::V2)?;
    Ok((md, path))
}

/// Packs the FMI 3.0 folder `dir` of model `id` into `out/<id>.fmu`, after checking that its
/// modelDescription.xml is FMI 3.0 and that every interface it declares names `id`.
fn pack_fmi3(out: &Path, dir: &Path, id: &str) -> Result<PathBuf, String> {
    let file = dir.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&file)
        .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let interfaces = fmi3_interfaces(&xml).map_err(|e| format!("{}: {e}", file.display()))?;
    for (element, model_identifier) in &interfaces {
        if model_identifier != id {
            return Err(format!(
                "{}: <{element}> modelIdentifier {model_identifier}, expected {id}",
                file.display()
            ));
        }
    }
    write_archive(out, dir, id, Fmi::V3)
}

/// The interfaces an FMI 3.0 modelDescription.xml declares, as (element, modelIdentifier):
/// `<ModelExchange>`, `<CoSimulation>` and `<ScheduledExecution>`, read with
/// `model_description::fmi3` (which refuses a document that is not FMI 3.0). An error when
/// the document does not parse or declares no interface.
fn fmi3_interfaces(xml: &str) -> Result<Vec<(String, String)>, String> {
    let md = model_description::fmi3::ModelDescription::from_xml(xml).map_err(|e| e.to_string())?;
    let found: Vec<(String, String)> = [
        (
            "ModelExchange",
            md.model_exchange.map(|i| i.model_identifier),
        ),
        ("CoSimulation", md.co_simulation.map(|i| i.model_identifier)),
        (
            "ScheduledExecution",
            md.scheduled_execution.map(|i| i.model_identifier),
        ),
    ]
    .into_iter()
    .filter_map(|(element, id)| id.map(|id| (element.to_string(), id)))
    .collect();
    if found.is_empty() {
        return Err("neither <ModelExchange> nor <CoSimulation> is declared".into());
    }
    Ok(found)
}

/// Zips every file of the staged folder `dir` into `out/<id>.fmu` after checking its
/// binaries against [`PLATFORMS`] under `version`'s folder names.
fn write_archive(out: &Path, dir: &Path, id: &str, version: Fmi) -> Result<PathBuf, String> {
    let entries = files(dir)?;
    let platforms = check_binaries(id, entries.iter().map(|(name, _)| name.as_str()), version)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = out.join(format!("{id}.fmu"));
    zip_file(&path, &entries)?;
    println!(
        "wrote {} ({}: {})",
        path.display(),
        version.name(),
        platforms.join(", ")
    );
    Ok(path)
}

/// The platforms of the archive entries under `binaries/`: each must be a platform of
/// [`PLATFORMS`] (by `version`'s folder name) holding exactly `<id>.<ext>`, and there must
/// be at least one.
fn check_binaries<'a>(
    id: &str,
    names: impl Iterator<Item = &'a str>,
    version: Fmi,
) -> Result<Vec<&'static str>, String> {
    let mut found = Vec::new();
    for name in names {
        let Some(rest) = name.strip_prefix("binaries/") else {
            continue;
        };
        let (folder, file) = rest.split_once('/').unwrap_or((rest, ""));
        let (platform, folder) = PLATFORMS
            .iter()
            .find_map(|p| version.folder(p).filter(|f| *f == folder).map(|f| (p, f)))
            .ok_or_else(|| {
                format!(
                    "binaries/{folder}: not a {} platform of fmu-pack's PLATFORMS",
                    version.name()
                )
            })?;
        let expected = format!("{id}.{}", platform.ext);
        if file != expected {
            return Err(format!("{name}: binaries/{folder}/ holds only {expected}"));
        }
        found.push(folder);
    }
    if found.is_empty() {
        let expected: Vec<String> = PLATFORMS
            .iter()
            .filter_map(|p| {
                version
                    .folder(p)
                    .map(|f| format!("binaries/{f}/{id}.{}", p.ext))
            })
            .collect();
        return Err(format!(
            "no binary: expected one of {}",
            expected.join(", ")
        ));
    }
    // In the order of PLATFORMS.
    found.sort_by_key(|f| PLATFORMS.iter().position(|p| version.folder(p) == Some(*f)));
    Ok(found)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The SSP connectors of a component: exactly the variables its connections use.
///
/// Declaring every input and parameter as a connector looks generous but breaks other
/// tools: libcosim aborts on Enumeration connectors ("Don't know how to handle
/// Enumeration type!") and fmpy's SSP runner pairs unconnected inputs with outputs. Each
/// FMU's full interface stays available in its own modelDescription.xml.
fn connectors(md: &ModelDescription, used: &[&str]) -> Result<String, String> {
    let mut s = String::new();
    for v in md
        .model_variables
        .iter()
        .filter(|v| used.contains(&v.name.as_str()))
    {
        let kind = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
            _ => continue,
        };
        let ty = match &v.kind {
            VariableKind::Real(_) => "<ssc:Real/>",
            VariableKind::Integer(_) => "<ssc:Integer/>",
            VariableKind::Boolean(_) => "<ssc:Boolean/>",
            VariableKind::String(_) => "<ssc:String/>",
            VariableKind::Enumeration(_) => {
                return Err(format!(
                    "{}: enumeration connectors are not portable across SSP tools",
                    v.name
                ));
            }
        };
        s.push_str(&format!(
            "          <ssd:Connector name=\"{}\" kind=\"{kind}\">{ty}</ssd:Connector>\n",
            escape(&v.name)
        ));
    }
    Ok(s)
}

/// OMSimulator's annotation namespace. OMSimulator 3.0 takes a system's type only from an
/// `org.openmodelica` annotation on `ssd:System` (it refuses a system without one: "[NewSystem]
/// internal error") and warns about a `ssd:DefaultExperiment` without its own; SSP 1.0 allows
/// any tool's annotations there and every other tool ignores them (design §6).
const OMS_NS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";

/// The system `system` (ClosedLoop.ssp, ...) at `path`: SSP 1.0, the two FMUs as components
/// `plant` and `controller`; plant q, qdot → controller q, qdot; controller u → plant u, for
/// each of its joints; OMSimulator's fixed-step master annotation (step 1 ms) on the system
/// and the experiment. The connectors come from the FMI 2.0 descriptions; the archives may be
/// FMI 2.0 or FMI 3.0 (whose array elements have the same names in an importer that names
/// them as FMI 2.0 does).
fn write_ssp(
    path: &Path,
    system: &Loop,
    (plant, plant_fmu): (&ModelDescription, &Path),
    (controller, controller_fmu): (&ModelDescription, &Path),
) -> Result<(), String> {
    let mut connections = String::new();
    let mut used_plant: Vec<String> = Vec::new();
    let mut used_controller: Vec<String> = Vec::new();
    for i in 1..=system.joints {
        for (from, fv, to, tv) in [
            ("plant", format!("q[{i}]"), "controller", format!("q[{i}]")),
            (
                "plant",
                format!("qdot[{i}]"),
                "controller",
                format!("qdot[{i}]"),
            ),
            ("controller", format!("u[{i}]"), "plant", format!("u[{i}]")),
        ] {
            for (element, name) in [(from, &fv), (to, &tv)] {
                let (md, used) = if element == "plant" {
                    (plant, &mut used_plant)
                } else {
                    (controller, &mut used_controller)
                };
                if md.variable(name).is_none() {
                    return Err(format!("{element} has no variable {name} to connect"));
                }
                used.push(name.clone());
            }
            connections.push_str(&format!(
                "      <ssd:Connection startElement=\"{from}\" startConnector=\"{fv}\" endElement=\"{to}\" endConnector=\"{tv}\"/>\n"
            ));
        }
    }
    let id = |md: &ModelDescription| {
        md.co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .unwrap_or_default()
    };
    let component = |md: &ModelDescription, used: &[String]| -> Result<Component, String> {
        let used: Vec<&str> = used.iter().map(String::as_str).collect();
        Ok(Component {
            id: id(md),
            inner: format!(
                "        <ssd:Connectors>\n{}        </ssd:Connectors>\n",
                connectors(md, &used)?
            ),
        })
    };
    write_system(
        path,
        Ssd {
            version: "1.0",
            name: system.name,
            description: escape(system.description),
            plant: (component(plant, &used_plant)?, plant_fmu),
            controller: (component(controller, &used_controller)?, controller_fmu),
            connections,
        },
    )
}

/// One component of [`write_system`]: its modelIdentifier (the archive is
/// `resources/<id>.fmu`) and the XML inside `ssd:Component` (connectors, bindings).
struct Component {
    id: String,
    inner: String,
}

/// What [`write_ssp`] and [`write_ssp2`] differ in.
struct Ssd<'a> {
    version: &'static str,
    name: &'a str,
    /// Escaped.
    description: String,
    plant: (Component, &'a Path),
    controller: (Component, &'a Path),
    connections: String,
}

/// Writes the system `ssd` at `path`: SystemStructure.ssd (SSP 1.0's namespaces, which SSP
/// 2.0 keeps; components `plant` and `controller`; OMSimulator's fixed-step master
/// annotation, step 1 ms, on the system and the experiment 0..20 s) and the two archives.
fn write_system(path: &Path, ssd: Ssd<'_>) -> Result<(), String> {
    let Ssd {
        version,
        name,
        description,
        plant: (plant, plant_fmu),
        controller: (controller, controller_fmu),
        connections,
    } = ssd;
    let (plant_id, controller_id) = (&plant.id, &controller.id);
    let text = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="{version}" name="{name}" generationTool="rise-fmu fmu-pack">
  <ssd:System name="{name}" description="{description}">
    <ssd:Elements>
      <ssd:Component name="plant" type="application/x-fmu-sharedlibrary" source="resources/{plant_id}.fmu">
{plant_inner}      </ssd:Component>
      <ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="resources/{controller_id}.fmu">
{controller_inner}      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
{connections}    </ssd:Connections>
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations xmlns:oms="{OMS_NS}">
          <oms:SimulationInformation>
            <oms:FixedStepMaster description="oms-ma" stepSize="0.001" relativeTolerance="0.0001"/>
          </oms:SimulationInformation>
        </oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="20">
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations xmlns:oms="{OMS_NS}">
          <oms:SimulationInformation resultFile="{name}_res.mat" loggingInterval="0" bufferSize="10" signalFilter=".*"/>
        </oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#,
        plant_inner = plant.inner,
        controller_inner = controller.inner,
    );
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    let entries = vec![
        ("SystemStructure.ssd".to_string(), text.into_bytes()),
        (format!("resources/{plant_id}.fmu"), read(plant_fmu)?),
        (
            format!("resources/{controller_id}.fmu"),
            read(controller_fmu)?,
        ),
    ];
    zip_file(path, &entries)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// `fmi3/<name>.ssp` at `path`: the loop of [`write_ssp`] in SSP 2.0 (`version="2.0"`;
/// SSP 2.0 keeps SSP 1.0's namespaces), which names FMI 3.0 components as they are: each
/// connector is an FMI 3.0 variable (`q`, `qdot`, `u`: `<ssc:Float64>` arrays with their
/// `<ssc:Dimension>`s), and one connection per array (SSP 2.0 connects array connectors
/// element by element). Without a bound `n` (ClosedLoop) every dimension is its size
/// (`size="3"`); with one (`Loop::n`), each component with a structural parameter `n` gets
/// a `structuralParameter` connector `n`, a ParameterBinding of it, and its arrays sized
/// by it (`sizeConnector="n"`), so that a value given to `n` when the system is loaded
/// resizes them. The components' `implementation` is left to the importer ("any"); the
/// annotations and experiment are [`write_ssp`]'s.
fn write_ssp2(
    path: &Path,
    system: &Loop,
    (plant, plant_fmu): (&model_description::fmi3::ModelDescription, &Path),
    (controller, controller_fmu): (&model_description::fmi3::ModelDescription, &Path),
) -> Result<(), String> {
    use model_description::fmi3;
    let arrays = [
        ("plant", "q", "controller", "q"),
        ("plant", "qdot", "controller", "qdot"),
        ("controller", "u", "plant", "u"),
    ];
    // The structural parameter `n` of a component, when the loop binds it.
    let bound = |md: &fmi3::ModelDescription| -> Option<(u32, usize)> {
        let n = system.n?;
        let v = md.variable("n")?;
        (v.causality == fmi3::Causality::StructuralParameter).then_some((v.value_reference, n))
    };
    let mut connectors = [String::new(), String::new()];
    for (md, out) in [plant, controller].into_iter().zip(connectors.iter_mut()) {
        if bound(md).is_some() {
            out.push_str(
                "          <ssd:Connector name=\"n\" kind=\"structuralParameter\"><ssc:UInt64/></ssd:Connector>\n",
            );
        }
    }
    let mut connections = String::new();
    for (from, fv, to, tv) in arrays {
        for (element, name) in [(from, fv), (to, tv)] {
            let (md, out) = if element == "plant" {
                (plant, &mut connectors[0])
            } else {
                (controller, &mut connectors[1])
            };
            let v = md
                .variable(name)
                .ok_or_else(|| format!("{element} has no variable {name} to connect"))?;
            let kind = match v.causality {
                fmi3::Causality::Input => "input",
                fmi3::Causality::Output => "output",
                other => return Err(format!("{element}.{name} has causality {other:?}")),
            };
            // Unbound, a structural dimension (the FMI 3.0 RiseController's `n`) is the
            // structural parameter's start value: the size the component has unless the
            // system sets it.
            let shape = md
                .resolved_shape(v)
                .map_err(|e| format!("{element}.{name}: {e}"))?;
            let dims: String = shape
                .iter()
                .zip(&v.dimensions)
                .map(|(n, d)| match (d, bound(md)) {
                    (fmi3::Dimension::Variable(vr), Some((n_vr, _))) if *vr == n_vr => {
                        "<ssc:Dimension sizeConnector=\"n\"/>".to_owned()
                    }
                    _ => format!("<ssc:Dimension size=\"{n}\"/>"),
                })
                .collect();
            out.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/>{dims}</ssd:Connector>\n",
                escape(name),
                v.variable_type().as_str()
            ));
        }
        connections.push_str(&format!(
            "      <ssd:Connection startElement=\"{from}\" startConnector=\"{fv}\" endElement=\"{to}\" endConnector=\"{tv}\"/>\n"
        ));
    }
    let id = |md: &fmi3::ModelDescription| {
        md.co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .unwrap_or_default()
    };
    let [plant_connectors, controller_connectors] = connectors;
    let component = |md: &fmi3::ModelDescription, connectors: String| {
        let mut inner =
            format!("        <ssd:Connectors>\n{connectors}        </ssd:Connectors>\n");
        if let Some((_, n)) = bound(md) {
            inner.push_str(&format!(
                r#"        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="2.0" name="structure">
                <ssv:Parameters>
                  <ssv:Parameter name="n"><ssv:UInt64 value="{n}"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
"#
            ));
        }
        Component { id: id(md), inner }
    };
    write_system(
        path,
        Ssd {
            version: "2.0",
            name: system.name,
            description: escape(&format!("{}, FMI 3.0", system.description)),
            plant: (component(plant, plant_connectors), plant_fmu),
            controller: (component(controller, controller_connectors), controller_fmu),
            connections,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_of_one_model_identifier_have_disjoint_fmi_versions() {
        rows_are_distinct(MODELS).unwrap();
        let row = |features, fmi| ModelCrate {
            package: "fmu-controller",
            lib: "fmu_controller",
            id: "RiseController",
            describe: "describe-controller",
            features,
            fmi,
        };
        let err = rows_are_distinct(&[row("", "2,3"), row("structural", "3")]).unwrap_err();
        assert!(
            err.contains("two rows of RiseController with FMI version 3"),
            "{err}"
        );
    }

    #[test]
    fn binaries_are_checked_against_the_platform_table() {
        let ok = check_binaries(
            "M",
            [
                "binaries/win64/M.dll",
                "binaries/linux64/M.so",
                "modelDescription.xml",
            ]
            .into_iter(),
            Fmi::V2,
        );
        assert_eq!(ok, Ok(vec!["linux64", "win64"]));
        for (names, why) in [
            (&["modelDescription.xml"][..], "no binary"),
            (
                &["binaries/win32/M.dll"][..],
                "win32: not a FMI 2.0 platform",
            ),
            (&["binaries/win64/M.so"][..], "holds only M.dll"),
            (
                &["binaries/linux64/bcryptprimitives.so"][..],
                "holds only M.so",
            ),
            // FMI 3.0 names are not FMI 2.0 folders, and aarch64 has no FMI 2.0 name.
            (
                &["binaries/x86_64-linux/M.so"][..],
                "x86_64-linux: not a FMI 2.0 platform",
            ),
            (
                &["binaries/aarch64-linux/M.so"][..],
                "aarch64-linux: not a FMI 2.0 platform",
            ),
        ] {
            let e = check_binaries("M", names.iter().copied(), Fmi::V2).unwrap_err();
            assert!(e.contains(why), "{names:?}: {e}");
        }
        let e = check_binaries("M", std::iter::empty(), Fmi::V2).unwrap_err();
        assert!(!e.contains("aarch64"), "{e}");
    }

    #[test]
    fn fmi3_binaries_use_the_fmi3_folder_names() {
        let ok = check_binaries(
            "M",
            [
                "binaries/aarch64-linux/M.so",
                "binaries/x86_64-windows/M.dll",
                "binaries/x86_64-linux/M.so",
                "documentation/index.html",
            ]
            .into_iter(),
            Fmi::V3,
        );
        assert_eq!(
            ok,
            Ok(vec!["x86_64-linux", "x86_64-windows", "aarch64-linux"])
        );
        for (names, why) in [
            (
                &["binaries/linux64/M.so"][..],
                "linux64: not a FMI 3.0 platform",
            ),
            (
                &["binaries/win64/M.dll"][..],
                "win64: not a FMI 3.0 platform",
            ),
            (&["binaries/aarch64-linux/M.dll"][..], "holds only M.so"),
            (&["binaries/x86_64-windows/N.dll"][..], "holds only M.dll"),
        ] {
            let e = check_binaries("M", names.iter().copied(), Fmi::V3).unwrap_err();
            assert!(e.contains(why), "{names:?}: {e}");
        }
        let e = check_binaries("M", std::iter::empty(), Fmi::V3).unwrap_err();
        assert!(
            e.contains("binaries/x86_64-linux/M.so")
                && e.contains("binaries/x86_64-windows/M.dll")
                && e.contains("binaries/aarch64-linux/M.so"),
            "{e}"
        );
    }

    fn fmi3_xml(version: &str, interfaces: &str) -> String {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{version}" modelName="M" instantiationToken="{{x}}">
  {interfaces}
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
"#
        )
    }

    #[test]
    fn fmi3_interfaces_are_read_with_the_fmi3_reader() {
        let xml = fmi3_xml(
            "3.0",
            r#"<ModelExchange modelIdentifier="M"/><CoSimulation modelIdentifier="M" canGetAndSetFMUState="true"><SourceFiles/></CoSimulation>"#,
        );
        assert_eq!(
            fmi3_interfaces(&xml),
            Ok(vec![
                ("ModelExchange".to_string(), "M".to_string()),
                ("CoSimulation".to_string(), "M".to_string())
            ])
        );
        for (xml, why) in [
            (
                fmi3_xml("2.0", r#"<CoSimulation modelIdentifier="M"/>"#),
                "fmiVersion=\"2.0\" is not FMI 3.0",
            ),
            (
                fmi3_xml("3.0", ""),
                "neither <ModelExchange> nor <CoSimulation>",
            ),
            (
                fmi3_xml("3.0", "<CoSimulation/>"),
                "<CoSimulation>: missing required attribute modelIdentifier",
            ),
            (
                "<fmiModelDescription fmiVersion=\"3.0\">".to_string(),
                "<fmiModelDescription> is not closed",
            ),
            (
                "<ssd:System/>".to_string(),
                "expected <fmiModelDescription>",
            ),
            (String::new(), "no root element"),
        ] {
            let e = fmi3_interfaces(&xml).unwrap_err();
            assert!(e.contains(why), "{xml}: {e}");
        }
    }

    /// A fresh folder under the system's temporary directory, removed when dropped.
    struct TempDir(PathBuf);
    impl TempDir {
        fn new(name: &str) -> TempDir {
            let dir = std::env::temp_dir().join(format!("fmu-pack-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }
    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn stage_fmi3(dir: &Path, cs_id: &str) {
        let write = |rel: &str, data: &[u8]| {
            let path = dir.join(rel);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, data).unwrap();
        };
        write(
            "modelDescription.xml",
            fmi3_xml(
                "3.0",
                &format!(
                    r#"<ModelExchange modelIdentifier="M"/><CoSimulation modelIdentifier="{cs_id}"/>"#
                ),
            )
            .as_bytes(),
        );
        write("binaries/x86_64-linux/M.so", b"\x7fELF x86_64");
        write("binaries/aarch64-linux/M.so", b"\x7fELF aarch64");
        write("documentation/index.html", b"<html></html>");
    }

    #[test]
    fn an_fmi3_folder_packs_reproducibly_and_a_wrong_identifier_is_refused() {
        let tmp = TempDir::new("fmi3");
        let (dir, out) = (tmp.0.join("M"), tmp.0.join("out"));
        stage_fmi3(&dir, "M");
        std::fs::create_dir_all(&out).unwrap();
        let path = pack_fmi3(&out, &dir, "M").unwrap();
        assert_eq!(path, out.join("M.fmu"));
        let first = std::fs::read(&path).unwrap();
        // Rebuilt from a copy whose files were written in another order and at another time:
        // the same bytes.
        let again = tmp.0.join("again").join("M");
        std::fs::create_dir_all(again.join("documentation")).unwrap();
        std::fs::write(again.join("documentation/index.html"), b"<html></html>").unwrap();
        for (rel, src) in [
            ("binaries/aarch64-linux/M.so", "binaries/aarch64-linux/M.so"),
            ("binaries/x86_64-linux/M.so", "binaries/x86_64-linux/M.so"),
            ("modelDescription.xml", "modelDescription.xml"),
        ] {
            std::fs::create_dir_all(again.join(rel).parent().unwrap()).unwrap();
            std::fs::copy(dir.join(src), again.join(rel)).unwrap();
        }
        let out2 = tmp.0.join("out2");
        std::fs::create_dir_all(&out2).unwrap();
        let second = std::fs::read(pack_fmi3(&out2, &again, "M").unwrap()).unwrap();
        assert_eq!(first, second, "two packs of the same folder differ");

        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(first)).unwrap();
        let names: Vec<String> = (0..zip.len())
            .map(|i| zip.by_index(i).unwrap().name().to_string())
            .collect();
        assert_eq!(
            names,
            [
                "binaries/aarch64-linux/M.so",
                "binaries/x86_64-linux/M.so",
                "documentation/index.html",
                "modelDescription.xml"
            ]
        );
        assert!(!names.iter().any(|n| n.starts_with("sources/")));

        let bad = tmp.0.join("bad");
        stage_fmi3(&bad, "N");
        let e = pack_fmi3(&out, &bad, "M").unwrap_err();
        assert!(
            e.contains("<CoSimulation> modelIdentifier N, expected M"),
            "{e}"
        );
    }

    /// Every cross platform's linker is the one `.cargo/config.toml` gives cargo for its
    /// target, with the flags that strip the binary (and, for a PE/DLL target, zero its link
    /// time stamp), so the table and cargo cannot disagree.
    #[test]
    fn cargo_config_sets_each_cross_linker() {
        let config = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../.cargo/config.toml"),
        )
        .expect(".cargo/config.toml");
        for p in PLATFORMS {
            let Some(linker) = p.linker else { continue };
            let section = format!("[target.{}]", p.target);
            let start = config
                .find(&section)
                .unwrap_or_else(|| panic!(".cargo/config.toml has no {section}"));
            let body = &config[start + section.len()..];
            let body = &body[..body.find("\n[").unwrap_or(body.len())];
            assert!(
                body.contains(&format!("linker = \"{linker}\"")),
                "{section} does not set linker = \"{linker}\""
            );
            assert!(
                body.contains(r#""-C", "strip=symbols""#),
                "{section} does not strip (\"-C\", \"strip=symbols\")"
            );
            if p.ext == "dll" {
                assert!(
                    body.contains("--no-insert-timestamp"),
                    "{section}: a DLL needs --no-insert-timestamp to be reproducible"
                );
            }
            assert!(
                p.apt.is_some(),
                "{}: say which package has {linker}",
                p.fmi3
            );
        }
        for version in [Fmi::V2, Fmi::V3] {
            let names: Vec<&str> = PLATFORMS.iter().filter_map(|p| version.folder(p)).collect();
            let mut unique = names.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), names.len(), "{names:?}");
        }
    }

    /// The folder names are the standards': FMI 2.0's fixed list, FMI 3.0's `<arch>-<sys>`
    /// with the architecture of the Rust target.
    #[test]
    fn platform_folders_follow_the_standards() {
        for p in PLATFORMS {
            if let Some(f) = p.fmi2 {
                assert!(
                    [
                        "win32", "win64", "linux32", "linux64", "darwin32", "darwin64"
                    ]
                    .contains(&f),
                    "{f} is not an FMI 2.0 platform"
                );
            }
            let (arch, sys) = p.fmi3.split_once('-').expect("<arch>-<sys>");
            assert!(
                ["aarch32", "aarch64", "riscv32", "riscv64", "x86", "x86_64"].contains(&arch),
                "{}",
                p.fmi3
            );
            assert!(["darwin", "linux", "windows"].contains(&sys), "{}", p.fmi3);
            assert!(p.target.starts_with(&format!("{arch}-")), "{}", p.target);
            let target_sys = if sys == "darwin" { "apple" } else { sys };
            assert!(p.target.contains(target_sys), "{} vs {}", p.fmi3, p.target);
        }
    }
}
