//! `fmu-pack OUT_DIR STAGING_DIR`: zip the staged FMU folders `STAGING_DIR/<modelIdentifier>`
//! (modelDescription.xml, binaries/linux64/<id>.so, documentation/) of every model in
//! [`MODELS`] into `OUT_DIR/<modelIdentifier>.fmu` and write `OUT_DIR/ClosedLoop.ssp` (plant
//! and controller only). `fmu-pack models` prints [`MODELS`], one model a line, for
//! scripts/build-fmus.sh: the list of the project's FMUs lives here and nowhere else.
//!
//! The staged modelDescription.xml files are written by each model crate's
//! `describe-*` binary from the table its FMU binary serves; this tool reads
//! them back like any FMI tool would (and refuses a folder whose binary does
//! not match its modelIdentifier). Archives are reproducible: entries sorted,
//! fixed timestamps and permissions, so two builds are byte-identical.

use model_description::{Causality, ModelDescription, VariableKind};
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// One FMU of the project: how scripts/build-fmus.sh builds and stages it.
struct ModelCrate {
    /// The cargo package (built with feature `<package>/export`).
    package: &'static str,
    /// The library name: the cdylib is `lib<lib>.so`.
    lib: &'static str,
    /// The modelIdentifier: the archive is `<id>.fmu`, the binary `binaries/linux64/<id>.so`.
    id: &'static str,
    /// The binary of the package that writes modelDescription.xml and documentation/.
    describe: &'static str,
}

/// Every FMU the project builds. To add a model, add its line here (see ARCHITECTURE.md,
/// "How to add a model").
const MODELS: &[ModelCrate] = &[
    ModelCrate {
        package: "fmu-plant",
        lib: "fmu_plant",
        id: "PendulumPlant",
        describe: "describe-plant",
    },
    ModelCrate {
        package: "fmu-controller",
        lib: "fmu_controller",
        id: "RiseController",
        describe: "describe-controller",
    },
    ModelCrate {
        package: "fmu-dahlquist",
        lib: "fmu_dahlquist",
        id: "Dahlquist",
        describe: "describe-dahlquist",
    },
];

/// The components of ClosedLoop.ssp: (component name, modelIdentifier).
const PLANT: &str = "PendulumPlant";
const CONTROLLER: &str = "RiseController";

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.as_slice() {
        [_, cmd] if cmd == "models" => {
            for m in MODELS {
                println!("{} {} {} {}", m.package, m.lib, m.id, m.describe);
            }
        }
        [_, out, staging] => {
            if let Err(e) = run(Path::new(out), Path::new(staging)) {
                eprintln!("fmu-pack: {e}");
                std::process::exit(1);
            }
        }
        _ => {
            eprintln!("usage: fmu-pack OUT_DIR STAGING_DIR | fmu-pack models");
            std::process::exit(2);
        }
    }
}

fn run(out: &Path, staging: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut packed = Vec::new();
    for m in MODELS {
        let (md, fmu) = pack_fmu(out, &staging.join(m.id))?;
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
    let find = |id: &str| {
        packed
            .iter()
            .find(|(i, _, _)| *i == id)
            .map(|(_, md, fmu)| (md, fmu.as_path()))
            .ok_or_else(|| format!("ClosedLoop.ssp needs {id}, which is not in fmu-pack's MODELS"))
    };
    write_ssp(out, find(PLANT)?, find(CONTROLLER)?)
}

fn options() -> SimpleFileOptions {
    SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644)
}

fn zip_file(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let tmp = path.with_extension("part");
    let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, data) in entries {
        zip.start_file(name.as_str(), options())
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

fn pack_fmu(out: &Path, dir: &Path) -> Result<(ModelDescription, PathBuf), String> {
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
    let binary = dir.join("binaries/linux64").join(format!("{id}.so"));
    if !binary.is_file() {
        return Err(format!(
            "{}: missing binary {}",
            dir.display(),
            binary.display()
        ));
    }
    let path = out.join(format!("{id}.fmu"));
    zip_file(&path, &files(dir)?)?;
    println!("wrote {}", path.display());
    Ok((md, path))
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

/// ClosedLoop.ssp: SSP 1.0, the two FMUs as components `plant` and
/// `controller`; plant q, qdot → controller q, qdot; controller u → plant u; OMSimulator's
/// fixed-step master annotation (step 1 ms) on the system and the experiment.
fn write_ssp(
    out: &Path,
    (plant, plant_fmu): (&ModelDescription, &Path),
    (controller, controller_fmu): (&ModelDescription, &Path),
) -> Result<(), String> {
    let mut connections = String::new();
    let mut used_plant: Vec<String> = Vec::new();
    let mut used_controller: Vec<String> = Vec::new();
    for i in 1..=3 {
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
    let (plant_id, controller_id) = (id(plant), id(controller));
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="ClosedLoop" generationTool="rise-fmu fmu-pack">
  <ssd:System name="ClosedLoop" description="Three coupled inverted pendulums under RISE control (Fig. 4 of the paper with the default parameters)">
    <ssd:Elements>
      <ssd:Component name="plant" type="application/x-fmu-sharedlibrary" source="resources/{plant_id}.fmu">
        <ssd:Connectors>
{plant_connectors}        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="resources/{controller_id}.fmu">
        <ssd:Connectors>
{controller_connectors}        </ssd:Connectors>
      </ssd:Component>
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
          <oms:SimulationInformation resultFile="ClosedLoop_res.mat" loggingInterval="0" bufferSize="10" signalFilter=".*"/>
        </oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#,
        plant_connectors = connectors(
            plant,
            &used_plant.iter().map(String::as_str).collect::<Vec<_>>()
        )?,
        controller_connectors = connectors(
            controller,
            &used_controller
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>()
        )?,
    );
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    let entries = vec![
        ("SystemStructure.ssd".to_string(), ssd.into_bytes()),
        (format!("resources/{plant_id}.fmu"), read(plant_fmu)?),
        (
            format!("resources/{controller_id}.fmu"),
            read(controller_fmu)?,
        ),
    ];
    let path = out.join("ClosedLoop.ssp");
    zip_file(&path, &entries)?;
    println!("wrote {}", path.display());
    Ok(())
}
