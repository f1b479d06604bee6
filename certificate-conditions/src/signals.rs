//! Norms of the reference and disturbance signals, and of `f(t)` of (16).
//!
//! `‖x‖_1M = max_t Σ_i |x_i(t)|` is not the sum of the amplitudes in general: for one
//! sinusoid per joint, `Σ_i a_i |sin(ω_i t + φ_i)|` reaches `Σ a_i` only if the phases can
//! line up. When the frequencies are commensurate (`ω_i = n_i ω_0`, integers `n_i`, as in
//! the paper: 1, 2, 3 and 2, 3, 1) the signal is periodic with `T = 2π/ω_0` and the true
//! supremum is found by dense sampling over one period plus golden-section refinement of the
//! best samples (a maximum of a sum of `|·|` is never at a kink, where a `|·|` has a
//! V-shaped minimum, so the function is smooth near it). When they are not commensurate
//! (ratios not within 1e-9 of fractions with denominators ≤ 1000), the phases come
//! arbitrarily close to any alignment (Kronecker) if the frequencies are rationally
//! independent, and the supremum is `Σ_i a_i`: that value is then returned, which is an upper
//! bound in every case, so the certificate stays valid.
//!
//! Plant-free: `f(t)` of (16) and its true maxima, which need the plant's `g(q)`, are in
//! `certificate::signals`.

use std::f64::consts::{FRAC_PI_2, PI};

/// `x_i(t) = amp_i sin(omega_i t + phase_i)` per joint (`N` joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoids<const N: usize = 3> {
    pub amp: [f64; N],
    pub omega: [f64; N],
    pub phase: [f64; N],
}

impl Sinusoids {
    /// The paper's reference of Section IV: `sin t`, `0.5 sin 2t`, `0.3 sin 3t`.
    pub fn paper_reference() -> Self {
        Sinusoids::paper_reference_cycled()
    }
}

impl<const N: usize> Sinusoids<N> {
    /// The paper's reference for `N` joints: joint `i` takes the paper's joint
    /// `((i − 1) mod 3) + 1` (`sin t`, `0.5 sin 2t`, `0.3 sin 3t`, `sin t`, …); for `N = 3` it
    /// is [`Sinusoids::paper_reference`].
    pub fn paper_reference_cycled() -> Self {
        const AMP: [f64; 3] = [1.0, 0.5, 0.3];
        const OMEGA: [f64; 3] = [1.0, 2.0, 3.0];
        Sinusoids {
            amp: std::array::from_fn(|i| AMP[i % 3]),
            omega: std::array::from_fn(|i| OMEGA[i % 3]),
            phase: [0.0; N],
        }
    }

    /// All amplitudes and frequencies zero: `x = 0`.
    pub fn zero() -> Self {
        Sinusoids {
            amp: [0.0; N],
            omega: [0.0; N],
            phase: [0.0; N],
        }
    }

    /// `d^k x/dt^k (t) = a ω^k sin(ω t + φ + kπ/2)`.
    pub fn derivative(&self, order: u32, t: f64) -> [f64; N] {
        std::array::from_fn(|i| {
            self.amp[i]
                * self.omega[i].powi(order as i32)
                * (self.omega[i] * t + self.phase[i] + order as f64 * FRAC_PI_2).sin()
        })
    }

    /// The sinusoid that `derivative(order, ·)` is.
    fn derived(&self, order: u32) -> Sinusoids<N> {
        Sinusoids {
            amp: std::array::from_fn(|i| self.amp[i] * self.omega[i].powi(order as i32)),
            omega: self.omega,
            phase: std::array::from_fn(|i| self.phase[i] + order as f64 * FRAC_PI_2),
        }
    }

    /// `‖d^k x/dt^k‖_1M`, exact (see the module's doc).
    pub fn one_norm_max(&self, order: u32) -> f64 {
        let s = self.derived(order);
        sup_over_time(
            |t| s.derivative(0, t).iter().map(|x| x.abs()).sum(),
            &s.active(),
            s.amp.iter().map(|a| a.abs()).sum(),
        )
    }

    /// `‖d^k x/dt^k‖_M = max_t ‖·‖₂`.
    pub fn euclid_max(&self, order: u32) -> f64 {
        let s = self.derived(order);
        let bound = s.amp.iter().map(|a| a * a).sum::<f64>().sqrt();
        sup_over_time(
            |t| s.derivative(0, t).iter().map(|x| x * x).sum::<f64>().sqrt(),
            &s.active(),
            bound,
        )
    }

    /// Frequencies of the components that move.
    pub fn active(&self) -> Vec<f64> {
        (0..N)
            .filter(|&i| self.amp[i] != 0.0 && self.omega[i] != 0.0)
            .map(|i| self.omega[i].abs())
            .collect()
    }
}

/// `p/q` with `q ≤ max_den` within `tol` of `x > 0`, by continued fractions.
fn rational(x: f64, max_den: u64, tol: f64) -> Option<(u64, u64)> {
    let (mut h0, mut h1, mut k0, mut k1) = (0u64, 1u64, 1u64, 0u64);
    let mut y = x;
    for _ in 0..40 {
        let a = y.floor();
        if a > 1e12 {
            break;
        }
        let a = a as u64;
        let (h2, k2) = (a * h1 + h0, a * k1 + k0);
        if k2 > max_den {
            break;
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        if ((h1 as f64 / k1 as f64) - x).abs() <= tol * x {
            return Some((h1, k1));
        }
        let frac = y - a as f64;
        if frac < 1e-15 {
            break;
        }
        y = 1.0 / frac;
    }
    None
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The common period of sinusoids with these (positive) frequencies, if they are
/// commensurate; `Some(∞)`-free: an empty list (constant signal) gives `Some(0)`.
pub fn common_period(freqs: &[f64]) -> Option<f64> {
    let Some(&w_ref) = freqs.first() else {
        return Some(0.0);
    };
    // ω_i = ω_ref p_i/q_i = (ω_ref/L) n_i with L = lcm(q_i), n_i = p_i L/q_i; the period is
    // 2π L/(ω_ref gcd(n_i)).
    let mut fracs = Vec::new();
    for &w in freqs {
        fracs.push(rational(w / w_ref, 1000, 1e-9)?);
    }
    let l = fracs.iter().fold(1u64, |l, &(_, q)| l / gcd(l, q) * q);
    if l > 1_000_000 {
        return None;
    }
    let g = fracs.iter().fold(0u64, |g, &(p, q)| gcd(g, p * (l / q)));
    Some(2.0 * PI * l as f64 / (w_ref * g as f64))
}

/// `sup_t f(t)` for a signal made of sinusoids of frequencies `freqs`; `fallback` (an upper
/// bound) when they are not commensurate. Dense sampling over one period (at least 400
/// samples per period of the fastest component) and golden-section refinement of the best
/// samples.
pub fn sup_over_time(f: impl Fn(f64) -> f64, freqs: &[f64], fallback: f64) -> f64 {
    match common_period(freqs) {
        Some(0.0) => f(0.0),
        Some(period) => sup_periodic(&f, period, freqs.iter().copied().fold(0.0, f64::max)).1,
        None => fallback,
    }
}

/// `(t*, max)` of `f` over `[0, period)`.
pub fn sup_periodic(f: &impl Fn(f64) -> f64, period: f64, w_max: f64) -> (f64, f64) {
    let fastest = 2.0 * PI / w_max;
    let n = ((period / fastest) * 400.0).clamp(2_000.0, 2_000_000.0) as usize;
    let dt = period / n as f64;
    let samples: Vec<f64> = (0..n).map(|k| f(k as f64 * dt)).collect();
    // Local maxima of the samples, best first.
    let mut peaks: Vec<usize> = (0..n)
        .filter(|&k| samples[k] >= samples[(k + n - 1) % n] && samples[k] >= samples[(k + 1) % n])
        .collect();
    peaks.sort_by(|&a, &b| samples[b].total_cmp(&samples[a]));
    let mut best = (0.0, f64::NEG_INFINITY);
    for &k in peaks.iter().take(8) {
        let (t, v) = golden(f, (k as f64 - 1.0) * dt, (k as f64 + 1.0) * dt);
        let (t, v) = if v >= samples[k] {
            (t, v)
        } else {
            (k as f64 * dt, samples[k])
        };
        if v > best.1 {
            best = (t, v);
        }
    }
    best
}

/// Golden-section search for a maximum of a unimodal `f` on `[a, b]`.
fn golden(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    if fc > fd { (c, fc) } else { (d, fd) }
}

/// The reference: `q_d = 0` (stabilisation) or sinusoids (tracking), for `N` joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference<const N: usize = 3> {
    Zero,
    Sinusoid(Sinusoids<N>),
}

impl<const N: usize> Reference<N> {
    /// The reference as sinusoids (all amplitudes zero for [`Reference::Zero`]).
    pub fn sinusoids(&self) -> Sinusoids<N> {
        match self {
            Reference::Zero => Sinusoids::zero(),
            Reference::Sinusoid(s) => *s,
        }
    }

    /// The box `|q_i| ≤ max_t |q_d,i(t)|` the reference sweeps.
    pub fn extent(&self) -> f64 {
        self.sinusoids()
            .amp
            .iter()
            .map(|a| a.abs())
            .fold(0.0, f64::max)
    }
}

/// The signal norms that enter (48), (49) and `k̄_g2`: the reference's, and the disturbance's
/// derivative bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalNorms {
    /// `‖q̇_d‖_M` (Euclidean).
    pub qd_dot_m: f64,
    /// `‖q_d^{(k)}‖_1M`, `k = 0..=4`.
    pub qd_1m: [f64; 5],
    /// `‖ḋ‖_1M`, in (48).
    pub d_dot_1m: f64,
    /// `‖d̈‖_1M`, in (49).
    pub d_ddot_1m: f64,
}

impl SignalNorms {
    /// The norms of the reference and of a sinusoidal disturbance `d_i = amp_i sin(ω_i t + φ_i)`.
    pub fn new<const N: usize>(reference: &Reference<N>, disturbance: &Sinusoids<N>) -> Self {
        Self::with_disturbance_bounds(
            reference,
            disturbance.one_norm_max(1),
            disturbance.one_norm_max(2),
        )
    }

    /// The reference's norms, with the disturbance given by its bounds `‖ḋ‖_1M`, `‖d̈‖_1M`
    /// (the controller FMU's `cert_dist_d1`, `cert_dist_d2`).
    pub fn with_disturbance_bounds<const N: usize>(
        reference: &Reference<N>,
        d_dot_1m: f64,
        d_ddot_1m: f64,
    ) -> Self {
        let r = reference.sinusoids();
        SignalNorms {
            qd_dot_m: r.euclid_max(1),
            qd_1m: std::array::from_fn(|k| r.one_norm_max(k as u32)),
            d_dot_1m,
            d_ddot_1m,
        }
    }
}
