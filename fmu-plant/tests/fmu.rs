//! The plant through the export layer (no C ABI): generated description and parameter checks.

use fmi_export::conformance::MemoryLog as Log;
use fmi_export::{Instance, Model, Status};
use fmu_plant::{PendulumPlant, Plant, vars};

#[test]
fn description_is_valid() {
    let md = PendulumPlant::info().model_description();
    assert_eq!(md.validate(), Vec::<String>::new());
    let w = vars();
    for o in &md.model_structure.outputs {
        let deps = o.dependencies.clone().unwrap();
        let vr = o.index as usize - 1;
        if w.outputs.d.contains(&vr) {
            assert_eq!(deps.len(), 1, "d[i] depends on d_ext[i] only");
        } else {
            assert!(deps.is_empty(), "q and qdot have no direct feedthrough");
        }
    }
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let w = vars();
    for (vr, value, name) in [
        (w.params.m[0], -1.0, "m[1]"),
        (w.params.l[1], 0.0, "l[2]"),
        (w.params.d[2], f64::NAN, "D[3]"),
        (w.params.g, f64::INFINITY, "g"),
        (w.start.q0[0], f64::NAN, "q0[1]"),
        (w.params.x_l, 0.5, "x_L"),
        (w.settings.tolerance, 0.0, "tolerance"),
    ] {
        let log = Log::default();
        let mut p = Instance::<PendulumPlant>::new("p", Box::new(log.clone()), false);
        assert_eq!(p.set_real(&[vr as u32], &[value]), Status::Ok);
        p.enter_initialization_mode();
        assert_eq!(p.exit_initialization_mode(), Status::Error, "{name}");
        let last = log.0.lock().unwrap().last().cloned().unwrap();
        assert!(last.contains(name), "{name}: {last}");
    }
}

#[test]
fn fmu_steps_like_the_plant_called_directly() {
    let w = vars();
    let mut p = Instance::<PendulumPlant>::new("p", Box::new(Log::default()), false);
    p.enter_initialization_mode();
    p.exit_initialization_mode();
    let mut direct = Plant::new(
        Default::default(),
        Default::default(),
        [0.6, 0.4, -0.2],
        [0.0; 3],
        fmu_plant::ode::DEFAULT_TOLERANCE,
    );
    let h = 1e-3;
    for k in 0..500 {
        let t = k as f64 * h;
        let u = [-(t * 2.0).sin(), 0.5, -1.0];
        let u_vr: Vec<u32> = w.inputs.u.iter().map(|&v| v as u32).collect();
        p.set_real(&u_vr, &u);
        assert_eq!(p.do_step(t, h), Status::Ok);
        direct.step(t, h, &u, &[0.0; 3]).unwrap();
    }
    let mut q = [0.0; 3];
    let q_vr: Vec<u32> = w.outputs.q.iter().map(|&v| v as u32).collect();
    p.get_real(&q_vr, &mut q);
    assert_eq!(q, direct.q(), "bit-identical");
}
