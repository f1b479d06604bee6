//! The files of an FMU archive that come from the variable table:
//! modelDescription.xml and documentation/index.html. Each model crate has a
//! tiny `describe` binary that calls [`write_files`], so the packager never
//! links two models (their C symbols would clash) and the archive is written
//! from exactly the table the binary serves.

use crate::model::Model;
use crate::table::{Causality, ModelInfo, VarType};
use std::path::Path;

/// Write `modelDescription.xml` and `documentation/index.html` of `M` into `dir`.
pub fn write_files<M: Model>(dir: &Path, equations_html: &str) -> Result<(), String> {
    let info = M::info();
    let doc_dir = dir.join("documentation");
    std::fs::create_dir_all(&doc_dir)
        .map_err(|e| format!("cannot create {}: {e}", doc_dir.display()))?;
    let write = |path: &Path, text: String| {
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    write(
        &dir.join("modelDescription.xml"),
        info.model_description_xml(),
    )?;
    write(
        &doc_dir.join("index.html"),
        documentation(info, equations_html),
    )
}

/// Write FMI 3.0's `modelDescription.xml` and `documentation/index.html` of `M` into `dir`.
pub fn write_files_fmi3<M: Model>(dir: &Path, equations_html: &str) -> Result<(), String> {
    let info = M::info();
    let doc_dir = dir.join("documentation");
    std::fs::create_dir_all(&doc_dir)
        .map_err(|e| format!("cannot create {}: {e}", doc_dir.display()))?;
    let write = |path: &Path, text: String| {
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    let xml = match M::structure() {
        Some(_) => crate::structural::structural_description::<M>().to_xml(),
        None => info.model_description_fmi3_xml(),
    };
    write(&dir.join("modelDescription.xml"), xml)?;
    write(
        &doc_dir.join("index.html"),
        documentation(info, equations_html),
    )
}

/// `describe [--fmi-version 2|3] DIR`: the main function of a model crate's describe binary.
pub fn describe_main<M: Model>(equations_html: &str) {
    let args: Vec<String> = std::env::args().collect();
    let usage = || -> ! {
        eprintln!(
            "usage: {} [--fmi-version 2|3] DIR  (writes DIR/modelDescription.xml and DIR/documentation/index.html; default FMI 2.0)",
            args[0]
        );
        std::process::exit(2);
    };
    let (version, dir) = match args.as_slice() {
        [_, dir] => ("2", dir),
        [_, flag, v, dir] if flag == "--fmi-version" => (v.as_str(), dir),
        _ => usage(),
    };
    let result = match version {
        "2" => write_files::<M>(Path::new(dir), equations_html),
        "3" => write_files_fmi3::<M>(Path::new(dir), equations_html),
        _ => usage(),
    };
    if let Err(e) = result {
        eprintln!("{e}");
        std::process::exit(1);
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// documentation/index.html: what the model is, its equations, its variables.
pub fn documentation(info: &ModelInfo, equations: &str) -> String {
    let mut rows = String::new();
    for (vr, v) in info.variables.iter().enumerate() {
        let ty = match &v.ty {
            VarType::Real => "Real".to_string(),
            VarType::Integer => "Integer".to_string(),
            VarType::Boolean => "Boolean".to_string(),
            VarType::Enumeration(t) => format!("Enumeration {t}"),
        };
        let start = match (&v.ty, v.start) {
            (VarType::Enumeration(t), Some(s)) => info
                .enumerations
                .iter()
                .find(|e| e.name == *t)
                .and_then(|e| e.items.get(s as usize - 1))
                .map(|(name, _)| name.to_string())
                .unwrap_or_default(),
            (_, Some(s)) => s.to_string(),
            (_, None) => String::new(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{:?}</td><td>{ty}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&v.name),
            format!("{:?}", v.causality).to_lowercase(),
            v.variability,
            v.unit.unwrap_or(""),
            escape(&start),
            escape(&v.description)
        ));
    }
    let inputs: Vec<&str> = info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name.as_str())
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{name}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head>
<body>
<h1>{name}</h1>
<p>{description}</p>
<p>FMI 2.0 Co-Simulation, binaries <code>binaries/&lt;platform&gt;/{id}</code> with the platform&apos;s library suffix (<code>linux64/{id}.so</code>, <code>win64/{id}.dll</code>: see the archive&apos;s <code>binaries/</code> folder), GUID <code>{guid}</code>.
Built by rise-fmu from the same Rust variable table that serves fmi2Get/fmi2Set.
Inputs ({n_inputs}) are held over each communication step.</p>
{equations}
<h2>Variables</h2>
<table>
<tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>
</body>
</html>
"#,
        name = info.model_name,
        description = escape(&info.description),
        id = info.model_identifier,
        guid = info.guid(),
        n_inputs = inputs.len(),
    )
}
