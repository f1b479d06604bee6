//! Bit-identity guard: 20 000 steps of 1 ms of the plant, called directly and through the
//! export layer, hashed bit for bit (FNV-1a over the f64 bits of q, qdot and d at every
//! communication point). The digests were produced by the code before the integrator moved
//! into the export layer; any change of the plant's floating-point arithmetic changes them.

use fmi_export::{Instance, LogSink, Model, Status};
use fmu_plant::{PendulumPlant, Plant};

struct Quiet;
impl LogSink for Quiet {
    fn log(&self, _: &str, _: Status, _: &str, _: &str) {}
}

fn fnv(h: &mut u64, xs: &[f64]) {
    for x in xs {
        for b in x.to_bits().to_le_bytes() {
            *h = (*h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// A feedback-like input that depends on the state, so the trajectory is sensitive to every bit.
fn input(t: f64, q: &[f64; 3], qdot: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| -10.0 * (qdot[i] + 10.0 * q[i]) + (3.0 * t).sin())
}

const STEPS: u32 = 20_000;
const H: f64 = 1e-3;

#[test]
fn plant_called_directly_is_bit_identical() {
    let mut p = Plant::new(
        Default::default(),
        Default::default(),
        [0.6, 0.4, -0.2],
        [0.0; 3],
        fmu_plant::ode::DEFAULT_TOLERANCE,
    );
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let d_ext = [0.1, -0.2, 0.05];
    for k in 0..STEPS {
        let t = f64::from(k) * H;
        let u = input(t, &p.q(), &p.qdot());
        p.step(t, H, &u, &d_ext).unwrap();
        fnv(&mut h, &p.q());
        fnv(&mut h, &p.qdot());
        fnv(&mut h, &p.d(t + H, &d_ext));
    }
    println!("direct digest {h:#018x}, stats {:?}", p.stats);
    assert_eq!(h, DIRECT_DIGEST, "direct digest {h:#018x}");
}

#[test]
fn plant_through_the_layer_is_bit_identical() {
    let info = PendulumPlant::info();
    let vr = |n: &str| info.vr(n).unwrap() as u32;
    let names = |base: &str| -> Vec<u32> { (1..=3).map(|i| vr(&format!("{base}[{i}]"))).collect() };
    let (u_vr, dext_vr) = (names("u"), names("d_ext"));
    let (q_vr, qdot_vr, d_vr) = (names("q"), names("qdot"), names("d"));
    let mut p = Instance::<PendulumPlant>::new("p", Box::new(Quiet), false);
    assert_eq!(p.set_real(&dext_vr, &[0.1, -0.2, 0.05]), Status::Ok);
    p.enter_initialization_mode();
    assert_eq!(p.exit_initialization_mode(), Status::Ok);
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let (mut q, mut qdot, mut d) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    p.get_real(&q_vr, &mut q);
    p.get_real(&qdot_vr, &mut qdot);
    for k in 0..STEPS {
        let t = f64::from(k) * H;
        let u = input(t, &q, &qdot);
        assert_eq!(p.set_real(&u_vr, &u), Status::Ok);
        assert_eq!(p.do_step(t, H), Status::Ok);
        p.get_real(&q_vr, &mut q);
        p.get_real(&qdot_vr, &mut qdot);
        p.get_real(&d_vr, &mut d);
        fnv(&mut h, &q);
        fnv(&mut h, &qdot);
        fnv(&mut h, &d);
    }
    println!("layer digest {h:#018x}");
    assert_eq!(h, LAYER_DIGEST, "layer digest {h:#018x}");
}

/// Long communication steps (50 ms): several adaptive steps per call, with the step-size
/// memory carried across calls.
#[test]
fn long_steps_are_bit_identical() {
    let mut p = Plant::new(
        Default::default(),
        Default::default(),
        [0.6, 0.4, -0.2],
        [0.0; 3],
        1e-9,
    );
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for k in 0..400 {
        let t = f64::from(k) * 0.05;
        let u = input(t, &p.q(), &p.qdot());
        p.step(t, 0.05, &u, &[0.0; 3]).unwrap();
        fnv(&mut h, &p.q());
        fnv(&mut h, &p.qdot());
    }
    println!("long-step digest {h:#018x}, stats {:?}", p.stats);
    assert_eq!(h, LONG_DIGEST, "long-step digest {h:#018x}");
}

const DIRECT_DIGEST: u64 = 0x1f88_6caa_0859_9067;
const LAYER_DIGEST: u64 = 0x1f88_6caa_0859_9067;
const LONG_DIGEST: u64 = 0x3f55_bf4a_54dd_d71f;
