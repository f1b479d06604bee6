//! Shared helpers of the loader tests: zip archives built in the test, and a small C FMU
//! (`fake_fmu.c`) compiled with the system C compiler.
#![allow(dead_code)]

use std::collections::HashMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use cosim::archive::ExtractOptions;
use zip::write::SimpleFileOptions;

/// The GUID `fake_fmu.c` accepts.
pub const FAKE_GUID: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}";
/// What the fake FMU finds in `resources/data.txt` and reports when instantiated.
pub const RESOURCE_TEXT: &str = "hello from resources";

/// One entry of a test archive.
pub enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Dir(&'a str),
    Symlink(&'a str, &'a str),
}

/// Writes a zip archive with deflated entries.
pub fn write_zip(path: &Path, entries: &[Entry<'_>]) {
    let file = fs::File::create(path).expect("create test archive");
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for entry in entries {
        match entry {
            Entry::File(name, data) => {
                zip.start_file(*name, options).expect("start entry");
                zip.write_all(data).expect("write entry");
            }
            Entry::Dir(name) => zip.add_directory(*name, options).expect("add directory"),
            Entry::Symlink(name, target) => zip
                .add_symlink(*name, *target, options)
                .expect("add symlink"),
        }
    }
    zip.finish().expect("finish archive");
}

/// The model description of the fake FMU, with a chosen version, identifier and GUID.
pub fn fake_model_description(fmi_version: &str, identifier: &str, guid: &str) -> String {
    include_str!("fake_fmu.xml")
        .replace("{fmi_version}", fmi_version)
        .replace("{identifier}", identifier)
        .replace("{guid}", guid)
}

/// The fake FMU's shared library with the named FMI symbols left out (renamed by the
/// preprocessor), compiled once per variant and process into cargo's test temp dir.
pub fn fake_library(hidden: &[&str]) -> PathBuf {
    static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);
    let key = hidden.join(",");
    let mut guard = BUILT.lock().unwrap_or_else(|p| p.into_inner());
    let map = guard.get_or_insert_with(HashMap::new);
    if let Some(path) = map.get(&key) {
        return path.clone();
    }
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/fake_fmu.c");
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fake-fmu");
    fs::create_dir_all(&out_dir).expect("create fake FMU build folder");
    let variant = if hidden.is_empty() {
        "full".to_owned()
    } else {
        hidden.join("-")
    };
    let output = out_dir.join(format!("fake-{}-{variant}.so", std::process::id()));
    let mut command = Command::new("cc");
    command.args([
        "-shared", "-fPIC", "-O1", "-Wall", "-Wextra", "-Werror", "-o",
    ]);
    command.arg(&output).arg(&source);
    for symbol in hidden {
        command.arg(format!("-D{symbol}=hidden_{symbol}"));
    }
    let status = command.status().expect("run the C compiler (cc)");
    assert!(status.success(), "cc failed to build {}", source.display());
    map.insert(key, output.clone());
    output
}

/// The files of a complete fake FMU: model description, binary, resources.
pub fn fake_fmu_files(model_description: &str, library: Option<&Path>) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![
        (
            "modelDescription.xml".to_owned(),
            model_description.as_bytes().to_vec(),
        ),
        (
            "resources/data.txt".to_owned(),
            format!("{RESOURCE_TEXT}\n").into_bytes(),
        ),
    ];
    if let Some(library) = library {
        files.push((
            "binaries/linux64/Fake.so".to_owned(),
            fs::read(library).expect("read fake library"),
        ));
    }
    files
}

/// Writes `files` as a zip archive.
pub fn write_files_zip(path: &Path, files: &[(String, Vec<u8>)]) {
    let entries: Vec<Entry<'_>> = files
        .iter()
        .map(|(name, data)| Entry::File(name, data))
        .collect();
    write_zip(path, &entries);
}

/// Writes `files` below `dir`.
pub fn write_files_dir(dir: &Path, files: &[(String, Vec<u8>)]) {
    for (name, data) in files {
        let path = dir.join(name);
        fs::create_dir_all(path.parent().expect("parent")).expect("create folder");
        fs::write(path, data).expect("write file");
    }
}

/// A complete, working fake FMU archive at `dir/Fake.fmu`.
pub fn fake_fmu(dir: &Path) -> PathBuf {
    let path = dir.join("Fake.fmu");
    let md = fake_model_description("2.0", "Fake", FAKE_GUID);
    write_files_zip(&path, &fake_fmu_files(&md, Some(&fake_library(&[]))));
    path
}

/// A scratch folder for one test: the archive goes in it, extraction goes to its
/// `extract/` subfolder, so the test can see everything that was written.
pub struct Scratch {
    pub dir: tempfile::TempDir,
}

impl Scratch {
    pub fn new() -> Scratch {
        let dir = tempfile::tempdir().expect("create scratch folder");
        fs::create_dir(dir.path().join("extract")).expect("create extract folder");
        Scratch { dir }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    pub fn extract_dir(&self) -> PathBuf {
        self.dir.path().join("extract")
    }

    /// Options that extract below `extract/`, with test-sized limits.
    pub fn options(&self, max_total_size: u64, max_entries: usize) -> ExtractOptions {
        ExtractOptions {
            max_total_size,
            max_entries,
            temp_parent: Some(self.extract_dir()),
            cache: None,
        }
    }

    /// Everything below the scratch folder, relative, sorted.
    pub fn listing(&self) -> Vec<String> {
        let mut out = Vec::new();
        list(self.path(), self.path(), &mut out);
        out.sort();
        out
    }
}

fn list(root: &Path, dir: &Path, out: &mut Vec<String>) {
    for entry in fs::read_dir(dir).expect("read folder") {
        let entry = entry.expect("folder entry");
        let path = entry.path();
        out.push(
            path.strip_prefix(root)
                .expect("below root")
                .display()
                .to_string(),
        );
        if entry.file_type().expect("file type").is_dir() {
            list(root, &path, out);
        }
    }
}

/// Compiles `tests/support/<source>` into a shared library, once per process, into cargo's
/// test temp dir.
pub fn c_library(source: &str) -> PathBuf {
    static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);
    let mut guard = BUILT.lock().unwrap_or_else(|p| p.into_inner());
    let map = guard.get_or_insert_with(HashMap::new);
    if let Some(path) = map.get(source) {
        return path.clone();
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/support")
        .join(source);
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("c-fmus");
    fs::create_dir_all(&out_dir).expect("create C FMU build folder");
    let stem = source.trim_end_matches(".c");
    let output = out_dir.join(format!("{stem}-{}.so", std::process::id()));
    let status = Command::new("cc")
        .args([
            "-shared", "-fPIC", "-O1", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&output)
        .arg(&path)
        .status()
        .expect("run the C compiler (cc)");
    assert!(status.success(), "cc failed to build {}", path.display());
    map.insert(source.to_owned(), output.clone());
    output
}

/// `dir/MeBall.fmu`: the FMI 2.0 Model Exchange test FMU (`me_ball.c`, `me_ball.xml`).
pub fn me_ball_fmu(dir: &Path) -> PathBuf {
    let path = dir.join("MeBall.fmu");
    let library = c_library("me_ball.c");
    let files = vec![
        (
            "modelDescription.xml".to_owned(),
            include_bytes!("me_ball.xml").to_vec(),
        ),
        (
            "binaries/linux64/MeBall.so".to_owned(),
            fs::read(library).expect("read the MeBall library"),
        ),
    ];
    write_files_zip(&path, &files);
    path
}

/// `dir/MeBall3.fmu`: MeBall in FMI 3.0, Model Exchange only (`fmi3_ball.c`, which
/// includes `me_ball.c`, and `fmi3_ball.xml`).
pub fn me_ball3_fmu(dir: &Path) -> PathBuf {
    let library = c_library("fmi3_ball.c");
    let path = dir.join("MeBall3.fmu");
    write_files_zip(
        &path,
        &[
            (
                "modelDescription.xml".to_owned(),
                include_bytes!("fmi3_ball.xml").to_vec(),
            ),
            (
                format!("binaries/{}/MeBall.so", cosim::fmu::PLATFORM3),
                fs::read(library).expect("read the MeBall3 library"),
            ),
        ],
    );
    path
}

/// `dir/Inputs.fmu`: the FMI 2.0 Co-Simulation test FMU with Real, Integer and Boolean
/// inputs (`in_fmu.c`, `in_fmu.xml`).
pub fn inputs_fmu(dir: &Path) -> PathBuf {
    let path = dir.join("Inputs.fmu");
    let library = c_library("in_fmu.c");
    let files = vec![
        (
            "modelDescription.xml".to_owned(),
            include_bytes!("in_fmu.xml").to_vec(),
        ),
        (
            "binaries/linux64/Inputs.so".to_owned(),
            fs::read(library).expect("read the Inputs library"),
        ),
    ];
    write_files_zip(&path, &files);
    path
}
