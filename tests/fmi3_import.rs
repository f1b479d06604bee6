//! FMI 3.0 import: our three models' FMI 3.0 archives (`target/fmu/fmi3/<id>.fmu`, the same
//! binary code behind both APIs) run by `rise-cosim simulate` give the FMI 2.0 archives'
//! CSV byte for byte, in Co-Simulation and in Model Exchange; the closed loop built from
//! the FMI 3.0 archives (an SSP 1.0 SystemStructure.ssd, as ClosedLoop.ssp's, and fmu-pack's
//! SSP 2.0 `fmi3/ClosedLoop.ssp` with its array connectors) gives the FMI 2.0 loop's bytes on
//! fig4-tracking; SSP 2.0's `implementation` and array parameter values reach the run; and
//! the library presents the arrays as scalars named `q[1]`, `q[2]`, ....

#[path = "support/cli.rs"]
mod cli;
#[path = "support/project_fmus.rs"]
mod project_fmus;
mod support;

use std::path::{Path, PathBuf};

use cosim::fmu::FmiVersion;
use cosim::{Fmu, System};

const MODELS: [&str; 3] = ["PendulumPlant", "RiseController", "Dahlquist"];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fmi3_import-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create the scratch folder");
    dir
}

/// Runs `rise-cosim simulate SYSTEM -o OUT ARGS` and returns the CSV's bytes.
fn simulate(system: &Path, out: &Path, args: &[&str]) -> Vec<u8> {
    let mut all = vec![
        "simulate".to_owned(),
        system.display().to_string(),
        "-o".to_owned(),
        out.display().to_string(),
        "-q".to_owned(),
    ];
    all.extend(args.iter().map(|s| (*s).to_owned()));
    simulate_with_stderr(&all, out).0
}

/// Runs `rise-cosim ARGS` (writing `out`); the CSV's bytes and standard error.
fn simulate_with_stderr(all: &[String], out: &Path) -> (Vec<u8>, String) {
    let o = cli::rise_cosim(all, out.parent().expect("a folder"));
    assert_eq!(
        cli::code(&o),
        0,
        "rise-cosim {all:?} failed:\n{}",
        cli::stderr(&o)
    );
    (std::fs::read(out).expect("read the CSV"), cli::stderr(&o))
}

/// The first line (header) and the number of rows, for messages.
fn shape(csv: &[u8]) -> (String, usize) {
    let text = String::from_utf8_lossy(csv);
    let header = text.lines().next().unwrap_or_default().to_owned();
    (header, text.lines().count().saturating_sub(1))
}

fn assert_same_bytes(fmi2: &[u8], fmi3: &[u8], what: &str) {
    let (h2, n2) = shape(fmi2);
    let (h3, n3) = shape(fmi3);
    assert_eq!(h2, h3, "{what}: the headers differ");
    assert_eq!(n2, n3, "{what}: the row counts differ");
    assert!(n2 > 10, "{what}: only {n2} rows");
    if fmi2 != fmi3 {
        let a = String::from_utf8_lossy(fmi2);
        let b = String::from_utf8_lossy(fmi3);
        let (i, (x, y)) = a
            .lines()
            .zip(b.lines())
            .enumerate()
            .find(|(_, (x, y))| x != y)
            .expect("a differing line");
        panic!(
            "{what}: line {} differs:\nFMI 2.0: {x}\nFMI 3.0: {y}",
            i + 1
        );
    }
}

#[test]
fn the_fmi3_archives_open_with_arrays_as_scalars() {
    let fmu = Fmu::open(project_fmus::fmu3_path("PendulumPlant")).expect("open");
    assert_eq!(fmu.fmi_version(), FmiVersion::Fmi3);
    assert!(fmu.library().is_none());
    assert_eq!(fmu.library3().expect("an FMI 3.0 binary").version(), "3.0");
    assert!(
        fmu.library_path()
            .ends_with("binaries/x86_64-linux/PendulumPlant.so"),
        "{:?}",
        fmu.library_path()
    );
    let md = fmu.model_description();
    let names: Vec<&str> = md.model_variables.iter().map(|v| v.name.as_str()).collect();
    for name in ["q[1]", "q[2]", "q[3]", "qdot[3]", "u[1]", "u[3]"] {
        assert!(names.contains(&name), "{name} missing from {names:?}");
    }
    assert!(!names.contains(&"q"), "the array itself is no scalar");
    // Synthetic value references: the position in the flat list.
    for (i, v) in md.model_variables.iter().enumerate() {
        assert_eq!(v.value_reference as usize, i, "{}", v.name);
    }
    let flat = fmu.flat().expect("FMI 3.0 scalars");
    let q = fmu.value_reference("q[2]").expect("q[2]");
    let e = flat.element(q).expect("an element");
    assert_eq!((e.index, e.count), (1, 3));
    assert_eq!(
        flat.fmi3
            .variable_by_vr(e.value_reference)
            .map(|v| v.name.as_str()),
        Some("q")
    );
    // Outputs lifted to elements; the FMI 2.0 archive's ModelStructure has as many.
    let fmi2 = Fmu::open(project_fmus::fmu_path("PendulumPlant")).expect("open FMI 2.0");
    assert_eq!(
        md.model_structure.outputs.len(),
        fmi2.model_description().model_structure.outputs.len()
    );
    assert_eq!(
        md.model_structure.derivatives.len(),
        fmi2.model_description().model_structure.derivatives.len()
    );
    // The FMI 2.0 binding is refused, naming the version.
    let err = fmu
        .library_for(cosim::Interface::CoSimulation)
        .expect_err("no FMI 2.0 binary");
    assert!(err.to_string().contains("FMI 3.0"), "{err}");
}

#[test]
fn co_simulation_equals_fmi2_byte_for_byte() {
    let dir = scratch("cs");
    for id in MODELS {
        let fmi2 = simulate(
            &project_fmus::fmu_path(id),
            &dir.join(format!("{id}-2.csv")),
            &["--stop-time", "2"],
        );
        let fmi3 = simulate(
            &project_fmus::fmu3_path(id),
            &dir.join(format!("{id}-3.csv")),
            &["--stop-time", "2"],
        );
        assert_same_bytes(&fmi2, &fmi3, &format!("{id} (Co-Simulation)"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn model_exchange_equals_fmi2_byte_for_byte() {
    let dir = scratch("me");
    for id in MODELS {
        let args = ["--stop-time", "1", "--interface", "me"];
        let fmi2 = simulate(
            &project_fmus::fmu_path(id),
            &dir.join(format!("{id}-2.csv")),
            &args,
        );
        let fmi3 = simulate(
            &project_fmus::fmu3_path(id),
            &dir.join(format!("{id}-3.csv")),
            &args,
        );
        assert_same_bytes(&fmi2, &fmi3, &format!("{id} (Model Exchange)"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// ClosedLoop.ssp's SystemStructure.ssd with the FMI 3.0 archives as its resources.
fn fmi3_closed_loop(dir: &Path) -> PathBuf {
    let ssp = project_fmus::ssp_path();
    let file = std::fs::File::open(&ssp).expect("open ClosedLoop.ssp");
    let mut zip = zip::ZipArchive::new(file).expect("read ClosedLoop.ssp");
    let mut ssd = String::new();
    std::io::Read::read_to_string(
        &mut zip.by_name("SystemStructure.ssd").expect("its SSD"),
        &mut ssd,
    )
    .expect("read its SSD");
    assert!(
        ssd.contains("source=\"resources/PendulumPlant.fmu\""),
        "{ssd}"
    );
    assert!(
        ssd.contains("source=\"resources/RiseController.fmu\""),
        "{ssd}"
    );
    std::fs::create_dir_all(dir.join("resources")).expect("resources/");
    for id in ["PendulumPlant", "RiseController"] {
        std::fs::copy(
            project_fmus::fmu3_path(id),
            dir.join(format!("resources/{id}.fmu")),
        )
        .expect("copy the FMI 3.0 archive");
    }
    let path = dir.join("SystemStructure.ssd");
    std::fs::write(&path, ssd).expect("write the SSD");
    path
}

#[test]
fn the_fmi3_closed_loop_gives_the_fmi2_loops_bits() {
    let dir = scratch("loop");
    let ssd = fmi3_closed_loop(&dir.join("fmi3"));
    let args = ["--scenario", "fig4-tracking", "--stop-time", "3"];
    let fmi2 = simulate(&project_fmus::ssp_path(), &dir.join("fmi2.csv"), &args);
    let fmi3 = simulate(&ssd, &dir.join("fmi3.csv"), &args);
    assert_same_bytes(&fmi2, &fmi3, "ClosedLoop, fig4-tracking");
    // fmu-pack's target/fmu/fmi3/ClosedLoop.ssp is that system too.
    let packed = simulate(&project_fmus::ssp3_path(), &dir.join("packed.csv"), &args);
    assert_same_bytes(&fmi2, &packed, "fmi3/ClosedLoop.ssp, fig4-tracking");
    // The Model Exchange plant in the loop, FMI 3.0 as FMI 2.0.
    let me = [
        "--scenario",
        "fig4-tracking",
        "--stop-time",
        "1",
        "--interface",
        "plant=me",
    ];
    let fmi2 = simulate(&project_fmus::ssp_path(), &dir.join("fmi2-me.csv"), &me);
    let fmi3 = simulate(&ssd, &dir.join("fmi3-me.csv"), &me);
    assert_same_bytes(&fmi2, &fmi3, "ClosedLoop, fig4-tracking, plant=me");
    // The library sees the FMI 3.0 components through the same System.
    let system = System::load(&ssd).expect("load the FMI 3.0 loop");
    let columns = system
        .columns(&["plant.q[1]".to_owned(), "controller.u[3]".to_owned()])
        .expect("the element columns");
    assert_eq!(columns.len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The SystemStructure.ssd of fmu-pack's `target/fmu/fmi3/ClosedLoop.ssp`.
fn packed_ssd3() -> String {
    let file = std::fs::File::open(project_fmus::ssp3_path()).expect("open fmi3/ClosedLoop.ssp");
    let mut zip = zip::ZipArchive::new(file).expect("read fmi3/ClosedLoop.ssp");
    let mut ssd = String::new();
    std::io::Read::read_to_string(
        &mut zip.by_name("SystemStructure.ssd").expect("its SSD"),
        &mut ssd,
    )
    .expect("read its SSD");
    ssd
}

/// `dir/SystemStructure.ssd` with this text and the FMI 3.0 archives in `dir/resources/`.
fn ssd_over_fmi3_archives(dir: &Path, ssd: &str) -> PathBuf {
    std::fs::create_dir_all(dir.join("resources")).expect("resources/");
    for id in ["PendulumPlant", "RiseController"] {
        std::fs::copy(
            project_fmus::fmu3_path(id),
            dir.join(format!("resources/{id}.fmu")),
        )
        .expect("copy the FMI 3.0 archive");
    }
    let path = dir.join("SystemStructure.ssd");
    std::fs::write(&path, ssd).expect("write the SSD");
    path
}

#[test]
fn the_ssp2_loop_names_the_fmi3_arrays_and_its_implementation_and_array_values_reach_the_run() {
    let dir = scratch("ssp2");
    // fmu-pack writes SSP 2.0: whole-array connectors of the FMI 3.0 variables, one
    // connection per array (its bits against the FMI 2.0 loop: the test above).
    let ssd = packed_ssd3();
    for expected in [
        "version=\"2.0\"",
        "<ssd:Connector name=\"q\" kind=\"output\"><ssc:Float64/><ssc:Dimension size=\"3\"/></ssd:Connector>",
        "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Float64/><ssc:Dimension size=\"3\"/></ssd:Connector>",
        "startElement=\"controller\" startConnector=\"u\" endElement=\"plant\" endConnector=\"u\"",
    ] {
        assert!(ssd.contains(expected), "{expected} missing:\n{ssd}");
    }
    assert!(!ssd.contains("q[1]"), "{ssd}");
    // implementation="ModelExchange" on the plant, and the controller's K_rho as one SSP 2.0
    // array value, give the run of --interface plant=me with the three elements set.
    let plant = "<ssd:Component name=\"plant\" type=\"application/x-fmu-sharedlibrary\"";
    let controller_end = "</ssd:Connectors>\n      </ssd:Component>\n    </ssd:Elements>";
    assert!(ssd.contains(plant) && ssd.contains(controller_end), "{ssd}");
    let variant = ssd
        .replace(plant, &format!("{plant} implementation=\"ModelExchange\""))
        .replace(
            controller_end,
            "</ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"2.0\" name=\"gains\">
                <ssv:Parameters>
                  <ssv:Parameter name=\"K_rho\"><ssv:Float64 value=\"90 100 110\"/><ssc:Dimension size=\"3\"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>",
        );
    let system = ssd_over_fmi3_archives(&dir.join("variant"), &variant);
    // No scenario: a scenario's settings come after the SSD's bindings and would replace them.
    let args = ["--stop-time", "0.5"];
    let from_ssd = simulate(&system, &dir.join("variant.csv"), &args);
    let mut flags = args.to_vec();
    flags.extend([
        "--interface",
        "plant=me",
        "--set",
        "controller.K_rho[1]=90",
        "--set",
        "controller.K_rho[2]=100",
        "--set",
        "controller.K_rho[3]=110",
    ]);
    let from_flags = simulate(&project_fmus::ssp_path(), &dir.join("flags.csv"), &flags);
    assert_same_bytes(
        &from_flags,
        &from_ssd,
        "SSP 2.0 implementation and array value",
    );
    let cs = simulate(&project_fmus::ssp3_path(), &dir.join("cs.csv"), &args);
    assert!(cs != from_ssd, "the array value changed nothing");
    // The ME plant gives the CS plant's bits (tests/closed_loop_me.rs), so the interface
    // shows in the calls: the SSD's implementation, unless a per-instance --interface names
    // the plant.
    for (extra, me) in [(&[][..], true), (&["--interface", "plant=cs"][..], false)] {
        let mut all: Vec<String> = ["simulate", &system.display().to_string(), "-q", "-o"]
            .iter()
            .map(|s| (*s).to_owned())
            .collect();
        let out = dir.join("traced.csv");
        all.push(out.display().to_string());
        all.extend(extra.iter().map(|s| (*s).to_owned()));
        all.extend([
            "--stop-time".to_owned(),
            "0.01".to_owned(),
            "--log-fmi-calls".to_owned(),
        ]);
        let (_, trace) = simulate_with_stderr(&all, &out);
        assert_eq!(
            trace.contains("[plant] fmi3EnterContinuousTimeMode()"),
            me,
            "{extra:?}: {}",
            trace.lines().take(5).collect::<Vec<_>>().join("\n")
        );
        assert!(
            trace.contains("[controller] fmi3DoStep("),
            "the CS controller"
        );
    }
    // What does not fit is refused, naming the SSD's line.
    for (from, to, message) in [
        (
            "<ssd:Connector name=\"qdot\" kind=\"output\"><ssc:Float64/><ssc:Dimension size=\"3\"/>",
            "<ssd:Connector name=\"qdot\" kind=\"output\"><ssc:Float64/><ssc:Dimension size=\"2\"/>",
            "connector `plant.qdot`: its dimensions [\"2\"] are not those of the FMU's array `qdot`, [3]",
        ),
        (
            "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Float64/><ssc:Dimension size=\"3\"/>",
            "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Float32/><ssc:Dimension size=\"3\"/>",
            "connector `plant.u` is declared Float32 but the FMU variable is Float64",
        ),
        (
            "endConnector=\"u\"/>",
            "endConnector=\"u\" endIndices=\"1\"/>",
            "endIndices=\"1\" is not supported",
        ),
        (
            "version=\"2.0\"",
            "version=\"3.0\"",
            "SSP version \"3.0\" is not supported",
        ),
    ] {
        assert!(ssd.contains(from), "{from}");
        let bad = ssd_over_fmi3_archives(&dir.join("bad"), &ssd.replacen(from, to, 1));
        let e = System::load(&bad).expect_err(message).to_string();
        assert!(e.contains(message), "{message:?} not in: {e}");
        assert!(e.contains("SystemStructure.ssd:"), "no line in: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_partial_array_set_keeps_the_other_elements() {
    // One element of the controller's K_rho set (as the scenarios do): the others keep
    // their start values, in FMI 3.0 as in FMI 2.0.
    let dir = scratch("partial");
    let args = [
        "--stop-time",
        "0.5",
        "--set",
        "RiseController.K_rho[2]=7",
        "--set",
        "RiseController.law=SlidingMode",
    ];
    let fmi2 = simulate(
        &project_fmus::fmu_path("RiseController"),
        &dir.join("2.csv"),
        &args,
    );
    let fmi3 = simulate(
        &project_fmus::fmu3_path("RiseController"),
        &dir.join("3.csv"),
        &args,
    );
    assert_same_bytes(&fmi2, &fmi3, "RiseController with K_rho[2] and law set");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `dir/Types3.fmu`: the FMI 3.0 Co-Simulation test FMU (`tests/support/fmi3_types.c` and
/// `.xml`): most FMI 3.0 types, arrays, an Enumeration, terminateSimulation at `t_end`.
fn types3_fmu(dir: &Path) -> PathBuf {
    types3_fmu_with(dir, "Types3.fmu", include_str!("support/fmi3_types.xml"))
}

/// [`types3_fmu`] with another modelDescription.xml, as `dir/name`.
fn types3_fmu_with(dir: &Path, name: &str, xml: &str) -> PathBuf {
    let library = support::c_library("fmi3_types.c");
    let path = dir.join(name);
    support::write_files_zip(
        &path,
        &[
            ("modelDescription.xml".to_owned(), xml.as_bytes().to_vec()),
            (
                format!("binaries/{}/Types3.so", cosim::fmu::PLATFORM3),
                std::fs::read(library).expect("read the Types3 library"),
            ),
        ],
    );
    path
}

#[test]
fn the_types_reach_the_fmu_and_terminate_simulation_ends_the_run() {
    let dir = scratch("types");
    let fmu = types3_fmu(&dir);
    let out = dir.join("t.csv");
    let mut args: Vec<String> = vec![
        "simulate".into(),
        fmu.display().to_string(),
        "-o".into(),
        out.display().to_string(),
    ];
    args.extend(
        [
            "--step",
            "0.1",
            "--stop-time",
            "1",
            "--set",
            "Types3.f32_in=1.5",
            "--set",
            "Types3.i16_in[2]=10",
            "--set",
            "Types3.flag=true",
            "--set",
            "Types3.mode=Low",
            "--set",
            "Types3.label=hello",
            "--set",
            "Types3.t_end=0.55",
        ]
        .map(String::from),
    );
    let (csv, stderr) = simulate_with_stderr(&args, &out);
    assert!(
        stderr.contains(
            "instance `Types3` ended the simulation at t = 0.55 (its step from t = 0.5 \
             returned terminateSimulation = true)"
        ),
        "{stderr}"
    );
    let text = String::from_utf8(csv).expect("UTF-8");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(
        header,
        [
            "time",
            "Types3.f32_in",
            "Types3.f32_out",
            "Types3.i8_in",
            "Types3.i16_in[1]",
            "Types3.i16_in[2]",
            "Types3.i16_in[3]",
            "Types3.steps",
            "Types3.sum",
            "Types3.flag",
            "Types3.not_flag",
            "Types3.mode_out",
            "Types3.x[1]",
            "Types3.x[2]",
            "Types3.u8_big",
        ]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    // Ended by the FMU at t_end (terminateSimulation, lastSuccessfulTime), not at 1 s.
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times.len(), 7, "{times:?}");
    assert_eq!(times[6], 0.55);
    for r in &rows {
        // f32_out = 2 f32_in (Float32), i16_in[2] set alone (the others keep their starts),
        // sum = i8_in + Σ i16_in, not_flag = !flag, mode_out = 10 mode (Low = 1),
        // x = [time, strlen("hello")], u8_big = 200 (an UInt8 beyond Int8).
        assert_eq!(&r[1..7], &[1.5, 3.0, -5.0, 1.0, 10.0, 3.0], "{r:?}");
        assert_eq!(&r[8..12], &[9.0, 1.0, 0.0, 10.0], "{r:?}");
        assert_eq!(r[12], r[0], "x[1] is the FMU's time");
        assert_eq!(&r[13..], &[5.0, 200.0]);
    }
    let steps: Vec<f64> = rows.iter().map(|r| r[7]).collect();
    assert_eq!(
        steps,
        [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        "a UInt64 output"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_binding_refuses_what_does_not_fit_and_restores_fmu_state() {
    use cosim::fmi2::null_sink;
    let dir = scratch("binding");
    let fmu = Fmu::open(types3_fmu(&dir)).expect("open Types3");
    let mut inst = fmu
        .instantiate3(cosim::Interface::CoSimulation, "t", false, null_sink())
        .expect("instantiate");
    let vr = |name: &str| fmu.value_reference(name).expect(name);
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    // 300 does not fit the Int8: refused naming the variable, nothing sent.
    let err = inst.set_integer(&[vr("i8_in")], &[300]).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("`i8_in`") && text.contains("300"), "{text}");
    // An array element that does not fit its Int16 is refused, and a later set of another
    // element sends the other elements' last accepted values (the start values here).
    let err = inst.set_integer(&[vr("i16_in[2]")], &[40_000]).unwrap_err();
    assert!(err.to_string().contains("`i16_in`"), "{err}");
    inst.set_integer(&[vr("i16_in[1]")], &[7]).unwrap();
    let mut sum = [0];
    inst.get_integer(&[vr("sum")], &mut sum).unwrap();
    assert_eq!(sum, [-5 + 7 + 2 + 3]);
    // A Real value reference is not an Integer one.
    let err = inst.set_integer(&[vr("x[1]")], &[1]).unwrap_err();
    assert!(
        err.to_string().contains("names no variable of this type"),
        "{err}"
    );
    // The FMU's own refusal comes back as fmi3Error with its message.
    let err = inst.set_integer(&[vr("mode")], &[3]).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("fmi3SetInt64")
            && text.contains("fmi3Error")
            && text.contains("mode out of range"),
        "{text}"
    );
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.1, true).unwrap();
    let state = inst.get_fmu_state().expect("get the FMU state");
    inst.do_step(0.1, 0.1, true).unwrap();
    let mut steps = [0];
    inst.get_integer(&[vr("steps")], &mut steps).unwrap();
    assert_eq!(steps, [2]);
    inst.set_fmu_state(&state).unwrap();
    inst.get_integer(&[vr("steps")], &mut steps).unwrap();
    assert_eq!(steps, [1], "the state after one step is back");
    inst.free_fmu_state(state).unwrap();
    // Strings and whole arrays read back through the scalars.
    assert_eq!(inst.get_string(&[vr("label")]).unwrap(), ["hi"]);
    let mut x = [0.0; 2];
    inst.get_real(&[vr("x[2]"), vr("x[1]")], &mut x).unwrap();
    assert_eq!(x, [2.0, 0.1]);
    // The step that reaches t_end reports the termination as FMI 2.0's Discard + Terminated.
    let err = inst.do_step(0.1, 0.5, true).unwrap_err();
    assert_eq!(err.status(), Some(cosim::Status::Discard));
    assert_eq!(
        inst.get_boolean_status(cosim::fmi2::StatusKind::Terminated),
        Ok(true)
    );
    assert_eq!(
        inst.get_real_status(cosim::fmi2::StatusKind::LastSuccessfulTime),
        Ok(0.5)
    );
    inst.terminate().unwrap();
    drop(inst);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_of_the_fmi3_loop_gives_the_fmi2_loops_table() {
    let dir = scratch("sweep");
    let mut tables = Vec::new();
    for (tag, ssp) in [
        ("2", project_fmus::ssp_path()),
        ("3", project_fmus::ssp3_path()),
    ] {
        let spec = dir.join(format!("spec{tag}.toml"));
        std::fs::write(
            &spec,
            format!(
                r#"system = "{}"
scenario = "fig4-tracking"
stop_time = 0.3
samples = 2
seed = 11

[set]
"controller.K_rho[1]" = 100

[grid]
"controller.law" = ["RISE", "SlidingMode"]

[sample]
"plant.m[1]" = {{ uniform = [0.09, 0.11] }}
"plant.dist_amp[1]" = {{ scale = [0.8, 1.2] }}
"#,
                ssp.display()
            ),
        )
        .expect("write the spec");
        // Co-Simulation, then the Model Exchange plant in worker processes (`--isolate`).
        for (variant, extra) in [
            ("cs", &[][..]),
            ("me", &["--interface", "plant=me", "--isolate"][..]),
        ] {
            let out = dir.join(format!("table{tag}-{variant}.csv"));
            let mut args = vec![
                "sweep".to_owned(),
                spec.display().to_string(),
                "--output".to_owned(),
                out.display().to_string(),
            ];
            args.extend(extra.iter().map(|s| (*s).to_owned()));
            let o = cli::rise_cosim(&args, &dir);
            assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
            tables.push(std::fs::read_to_string(&out).expect("read the table"));
        }
    }
    for table in &tables {
        assert_eq!(table.lines().count(), 5, "{table}");
        assert!(table.lines().skip(1).all(|l| l.contains(",ok,")), "{table}");
    }
    assert_eq!(tables[0], tables[2], "the FMI 3.0 loop's sweep table");
    assert_eq!(
        tables[1], tables[3],
        "the FMI 3.0 loop's sweep table, the ME plant isolated"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn info_describes_an_fmi3_archive_as_imported() {
    let dir = scratch("info");
    let path = project_fmus::fmu3_path("PendulumPlant");
    let o = cli::rise_cosim(&["info".to_owned(), path.display().to_string()], &dir);
    let out = cli::stdout(&o);
    assert_eq!(cli::code(&o), 0, "{}", cli::stderr(&o));
    for expected in [
        "fmiVersion: 3.0",
        "instantiationToken: ",
        "canGetAndSetFMUState: true",
        "needsCompletedIntegratorStep: ",
        " q[1] ",
        " u[3] ",
    ] {
        assert!(out.contains(expected), "{expected:?} missing:\n{out}");
    }
    for absent in ["guid:", "canInterpolateInputs", "maxOutputDerivativeOrder"] {
        assert!(!out.contains(absent), "{absent:?} shown:\n{out}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmi3_model_exchange_events_and_terminate_simulation_equal_fmi2() {
    // The bouncing ball's state events, its time event and its terminateSimulation, through
    // fmi3UpdateDiscreteStates and the same stepper: the FMI 2.0 build's CSV byte for byte,
    // with the tolerance reaching fmi3EnterInitializationMode.
    let dir = scratch("ball");
    for args in [&[][..], &["--tolerance", "1e-8"][..]] {
        let fmi2 = simulate(&support::me_ball_fmu(&dir), &dir.join("b2.csv"), args);
        let fmi3 = simulate(&support::me_ball3_fmu(&dir), &dir.join("b3.csv"), args);
        assert_same_bytes(&fmi2, &fmi3, &format!("MeBall {args:?}"));
        let text = String::from_utf8(fmi3).expect("UTF-8");
        let last = text.lines().last().expect("a last row");
        assert!(
            last.starts_with("2.345,"),
            "ended by the FMU at t_stop: {last}"
        );
        let tolerance = if args.is_empty() { "1e-10" } else { "1e-8" };
        assert!(
            last.ends_with(&format!(",{tolerance},5.0,0.0")),
            "tolerance seen, 5 bounces and the input a = 0: {last}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn optional_functions_follow_the_capability_flags() {
    use cosim::fmi2::{FmiErrorKind, null_sink};
    let dir = scratch("flags");
    // canGetAndSetFMUState="false": the state functions are not looked up, and asking for
    // one names the flag.
    let xml = include_str!("support/fmi3_types.xml").replace(
        r#"canGetAndSetFMUState="true""#,
        r#"canGetAndSetFMUState="false""#,
    );
    let fmu = Fmu::open(types3_fmu_with(&dir, "NoState.fmu", &xml)).expect("open");
    let functions = fmu.library3().expect("FMI 3.0").functions();
    assert!(functions.get_fmu_state.is_none() && functions.do_step.is_some());
    let mut inst = fmu
        .instantiate3(cosim::Interface::CoSimulation, "t", false, null_sink())
        .expect("instantiate");
    let err = inst.get_fmu_state().expect_err("not provided");
    assert_eq!(
        err.kind,
        FmiErrorKind::NotProvided {
            flag: "canGetAndSetFMUState"
        }
    );
    assert!(err.to_string().contains("fmi3GetFMUState"), "{err}");
    // An interface the description declares needs its functions: Model Exchange on this
    // Co-Simulation binary is refused at open, naming the first missing one.
    let xml = include_str!("support/fmi3_types.xml").replace(
        "<CoSimulation ",
        r#"<ModelExchange modelIdentifier="Types3"/>
  <CoSimulation "#,
    );
    let lean = dir.join("Types3-lean.so");
    let status = std::process::Command::new("cc")
        .args([
            "-shared",
            "-fPIC",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-DTYPES3_ONLY_DECLARED",
            "-o",
        ])
        .arg(&lean)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/fmi3_types.c"))
        .status()
        .expect("run cc");
    assert!(status.success(), "cc failed");
    let path = dir.join("Me.fmu");
    support::write_files_zip(
        &path,
        &[
            ("modelDescription.xml".to_owned(), xml.into_bytes()),
            (
                format!("binaries/{}/Types3.so", cosim::fmu::PLATFORM3),
                std::fs::read(&lean).expect("read the lean library"),
            ),
        ],
    );
    let fmu = Fmu::open(&path).expect("opens for CS");
    let err = fmu
        .library3_for(cosim::Interface::ModelExchange)
        .expect_err("no ME functions");
    assert!(
        err.to_string().contains("fmi3InstantiateModelExchange"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The FMI 3.0 PendulumChain with structural n: rise-cosim runs it with the default n = 3,
/// the arrays sized by n's start value, and gives PendulumChain_n3's CSV byte for byte; with
/// `--set PendulumChain.n=6` the arrays are sized by 6 when the system is loaded (FMI 3.0 sets
/// structural parameters before initialisation) and the CSV is PendulumChain_n6's byte for
/// byte; a size the FMU does not have is its own refusal, naming the instance and `n`.
#[test]
fn the_structural_chain_runs_at_the_n_it_is_given() {
    let dir = scratch("structural");
    let args = ["--stop-time", "0.5"];
    // The same columns under the instance's name (the modelIdentifier).
    let fmi2 = |n: usize| {
        let id = format!("PendulumChain_n{n}");
        String::from_utf8(simulate(
            &project_fmus::fmu_path(&id),
            &dir.join(format!("n{n}.csv")),
            &args,
        ))
        .expect("UTF-8")
        .replace(&format!("{id}."), "PendulumChain.")
        .into_bytes()
    };
    let structural = project_fmus::fmu3_path("PendulumChain");
    let fmi3 = simulate(&structural, &dir.join("s.csv"), &args);
    let n3 = fmi2(3);
    assert_same_bytes(
        &n3,
        &fmi3,
        "PendulumChain (default n) against PendulumChain_n3",
    );
    let same = simulate(
        &structural,
        &dir.join("s3.csv"),
        &["--stop-time", "0.5", "--set", "PendulumChain.n=3"],
    );
    assert_same_bytes(&n3, &same, "PendulumChain with n = 3 set");
    let six = simulate(
        &structural,
        &dir.join("s6.csv"),
        &["--stop-time", "0.5", "--set", "PendulumChain.n=6"],
    );
    assert_same_bytes(&fmi2(6), &six, "PendulumChain with n = 6 set");
    let out = dir.join("s11.csv");
    let o = cli::rise_cosim(
        &[
            "simulate".to_owned(),
            structural.display().to_string(),
            "--set".to_owned(),
            "PendulumChain.n=11".to_owned(),
            "-o".to_owned(),
            out.display().to_string(),
        ],
        &dir,
    );
    let e = cli::stderr(&o);
    assert_eq!(cli::code(&o), 3, "{e}");
    assert!(
        e.contains("instance `PendulumChain`")
            && e.contains("`n` = 11")
            && e.contains("declared sizes 2..=10"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
