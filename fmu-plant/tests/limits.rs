//! Hostile values through the export layer (issue 12, findings 5 and 8): absurd masses and
//! lengths are refused at fmi2ExitInitializationMode naming the parameter in short numbers,
//! and a serialised FMU state patched to hold a value that initialisation would refuse is
//! refused by fmi2DeSerializeFMUstate, naming it, with the instance unchanged and usable.
//! (The same through the binary's C API, with fmi2Error: `tests/fmi_api.rs` at the root.)

use fmi_export::conformance::MemoryLog as Log;
use fmi_export::{Instance, MachineState, Snapshot, Status};
use fmu_plant::{PendulumPlant, vars};

const H: f64 = 1e-3;

fn initialised(log: &Log) -> Instance<PendulumPlant> {
    let mut p = Instance::<PendulumPlant>::new("p", Box::new(log.clone()), false);
    assert_eq!(p.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(p.enter_initialization_mode(), Status::Ok);
    assert_eq!(p.exit_initialization_mode(), Status::Ok);
    p
}

fn step(p: &mut Instance<PendulumPlant>, k: usize) {
    let t = k as f64 * H;
    let u: Vec<u32> = vars().inputs.u.iter().map(|&v| v as u32).collect();
    assert_eq!(p.set_real(&u, &[(2.0 * t).sin(), 0.3, -0.2]), Status::Ok);
    assert_eq!(p.do_step(t, H), Status::Ok, "step {k}");
}

fn q(p: &mut Instance<PendulumPlant>) -> Vec<u64> {
    let vrs: Vec<u32> = vars().outputs.q.iter().map(|&v| v as u32).collect();
    let mut out = [0.0; 3];
    assert_eq!(p.get_real(&vrs, &mut out), Status::Ok);
    out.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn absurd_masses_and_lengths_are_refused_at_initialisation_in_short_numbers() {
    let w = vars();
    for (vr, value, words) in [
        (
            w.params.m[0],
            1e-308,
            "m[1] = 1e-308 must be in [1e-6, 1e6]",
        ),
        (w.params.m[0], 1e308, "m[1] = 1e308 must be in [1e-6, 1e6]"),
        (
            w.params.m[1],
            5e-324,
            "m[2] = 5e-324 must be in [1e-6, 1e6]",
        ),
        (
            w.params.m0[2],
            1e-310,
            "m0[3] = 1e-310 must be 0 or in [1e-6, 1e6]",
        ),
        (w.params.l[1], 1e308, "l[2] = 1e308 must be in [1e-6, 1e6]"),
        (
            w.params.l0[0],
            -1e-300,
            "l0[1] = -1e-300 must be non-negative",
        ),
        (w.params.x_r, 1e300, "x_R = 1e300 must be in [1e-6, 1e6]"),
        (w.params.l_l0, 1e-20, "l_L0 = 1e-20 must be in [1e-6, 1e6]"),
        (w.params.m[2], -1.0, "m[3] = -1 must be positive"),
    ] {
        let log = Log::default();
        let mut p = Instance::<PendulumPlant>::new("p", Box::new(log.clone()), false);
        assert_eq!(p.set_real(&[vr as u32], &[value]), Status::Ok);
        assert_eq!(p.enter_initialization_mode(), Status::Ok);
        assert_eq!(p.exit_initialization_mode(), Status::Error, "{words}");
        assert_eq!(p.state(), MachineState::InitializationMode);
        let last = log.last();
        assert!(last.contains(words), "{words}: {last}");
        assert!(last.len() < 120, "a short message: {last}");
    }
}

/// Offsets in the serialised layout of `fmi-export/src/snapshot.rs`.
fn value_offset(bytes: &[u8], vr: usize) -> usize {
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    16 + guid_len + 1 + 4 * 8 + 4 + 8 * vr
}

fn model_state_offset(bytes: &[u8], index: usize) -> usize {
    let values = 16 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize + 1 + 32;
    let n = u32::from_le_bytes(bytes[values..values + 4].try_into().unwrap()) as usize;
    values + 4 + 8 * n + 4 + 8 * index
}

fn patched(bytes: &[u8], at: usize, value: f64) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at..at + 8].copy_from_slice(&value.to_le_bytes());
    b
}

#[test]
fn a_serialised_state_with_a_refused_value_is_refused_by_name_and_changes_nothing() {
    let w = vars();
    let log = Log::default();
    let mut p = initialised(&log);
    for k in 0..20 {
        step(&mut p, k);
    }
    let bytes = p.snapshot().serialize();
    assert_eq!(
        f64::from_le_bytes(
            bytes[value_offset(&bytes, w.params.m[0])..][..8]
                .try_into()
                .unwrap()
        ),
        0.1,
        "the layout: m[1] of Table I"
    );
    // The reference: the same run, untouched.
    let mut reference = initialised(&Log::default());
    for k in 0..20 {
        step(&mut reference, k);
    }
    // The plant's state: x = (q, qdot), the step-size suggestion, the tolerance.
    for (what, b, words) in [
        (
            "m[1] = -1",
            patched(&bytes, value_offset(&bytes, w.params.m[0]), -1.0),
            "m[1] = -1 must be positive",
        ),
        (
            "m[1] = 1e-308",
            patched(&bytes, value_offset(&bytes, w.params.m[0]), 1e-308),
            "m[1] = 1e-308",
        ),
        (
            "the tolerance parameter 0",
            patched(&bytes, value_offset(&bytes, w.settings.tolerance), 0.0),
            "tolerance = 0",
        ),
        (
            "x_L inside the springs' reach",
            patched(&bytes, value_offset(&bytes, w.params.x_l), 0.5),
            "x_L = 0.5",
        ),
        (
            "q[2] = NaN in the continuous state",
            patched(&bytes, model_state_offset(&bytes, 1), f64::NAN),
            "x[2] = NaN",
        ),
        (
            "the integrator's tolerance 0",
            patched(&bytes, model_state_offset(&bytes, 7), 0.0),
            "tolerance 0",
        ),
        (
            "a negative step-size suggestion",
            patched(&bytes, model_state_offset(&bytes, 6), -1.0),
            "step-size suggestion -1",
        ),
    ] {
        let err = match Snapshot::<PendulumPlant>::deserialize(&b) {
            Ok(_) => panic!("a state with {what} was accepted"),
            Err(e) => e,
        };
        assert!(
            err.contains("the state is refused") && err.contains(words),
            "{what}: {err}"
        );
    }
    // Nothing was changed: the instance steps on exactly as the untouched run.
    for k in 20..40 {
        step(&mut p, k);
        step(&mut reference, k);
    }
    assert_eq!(q(&mut p), q(&mut reference));
    // And the unpatched bytes still restore.
    let back = Snapshot::<PendulumPlant>::deserialize(&bytes).expect("the valid state");
    assert_eq!(p.restore(&back), Status::Ok);
}

#[test]
fn a_state_saved_before_initialisation_may_hold_values_checked_later() {
    // In Initialization Mode a value is not checked until fmi2ExitInitializationMode, so a
    // state saved there with m[1] = -1 restores, and the exit refuses it as in any run.
    let w = vars();
    let log = Log::default();
    let mut p = Instance::<PendulumPlant>::new("p", Box::new(log.clone()), false);
    assert_eq!(p.enter_initialization_mode(), Status::Ok);
    assert_eq!(p.set_real(&[w.params.m[0] as u32], &[-1.0]), Status::Ok);
    let bytes = p.snapshot().serialize();
    let back = Snapshot::<PendulumPlant>::deserialize(&bytes).expect("a state in initialisation");
    let mut other = Instance::<PendulumPlant>::new("o", Box::new(log.clone()), false);
    assert_eq!(other.restore(&back), Status::Ok);
    assert_eq!(other.exit_initialization_mode(), Status::Error);
    assert!(log.last().contains("m[1] = -1"), "{}", log.last());
}
