//! The control laws of the paper, eqs. (11)-(13) and (53), sampled as the
//! contract defines (design.md §3), in plain Rust.
//!
//! At a communication point t_k the controller reads q, q̇ and the reference
//! q_d(t_k), q̇_d(t_k). Its integrator takes the elapsed step h_{k−1} with the
//! current sample (backward Euler, as discrete PI controllers do):
//!
//! ```text
//! q̃_k = q_k − q_d(t_k),   s_k = q̃̇_k + α q̃_k
//! z_k = z_{k−1} + h_{k−1}·(K_I s_k + K3 q̃_k + K_ρ sign(s_k)),   z_0 = 0
//! u_k = −K1 s_k − K2 q̃_k − z_k                    (RISE; PID when K_ρ = 0)
//! u_k = −K1 s_k − K_ρ sign(s_k)                   (sliding mode, eq. (53))
//! ```
//!
//! so `u` responds to new inputs at once (direct feedthrough) and the step
//! that ends at t_{k+1} commits z_k. Forward Euler (z_k from the previous
//! sample) lags one step and is 6-7× less accurate at 1 ms for this loop.

/// Which law: an FMI Enumeration (item values 1, 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// Eqs. (11)-(12); the linear PID controller when K_ρ = 0.
    Rise = 1,
    /// Eq. (53).
    SlidingMode = 2,
}

impl Law {
    pub fn from_item(value: i32) -> Option<Self> {
        match value {
            1 => Some(Law::Rise),
            2 => Some(Law::SlidingMode),
            _ => None,
        }
    }
}

/// Where q_d comes from: an FMI Enumeration (item values 1, 2, 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    /// q_d = 0: stabilisation (Figs. 2 and 3).
    Zero = 1,
    /// q_d = amp·sin(ω t + φ) (Fig. 4).
    Sinusoid = 2,
    /// q_d and q̇_d read from the inputs `q_d`, `qdot_d`.
    External = 3,
}

impl Reference {
    pub fn from_item(value: i32) -> Option<Self> {
        match value {
            1 => Some(Reference::Zero),
            2 => Some(Reference::Sinusoid),
            3 => Some(Reference::External),
            _ => None,
        }
    }
}

/// The diagonal gains and α of Proposition 1 (defaults: Section IV with K_ρ = 120, Fig. 4);
/// one type shared with the certificate that checks them.
pub use certificate_conditions::Gains;

/// q_d(t) = amp·sin(ω t + φ) per joint (`N` joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid<const N: usize = 3> {
    pub amp: [f64; N],
    pub omega: [f64; N],
    pub phase: [f64; N],
}

impl<const N: usize> Default for Sinusoid<N> {
    /// Section IV: sin t, 0.5 sin 2t, 0.3 sin 3t; for `N` joints joint i takes the paper's
    /// joint ((i − 1) mod 3) + 1 (the rule of every per-joint default, as PendulumChain's).
    fn default() -> Self {
        const AMP: [f64; 3] = [1.0, 0.5, 0.3];
        const OMEGA: [f64; 3] = [1.0, 2.0, 3.0];
        Sinusoid {
            amp: std::array::from_fn(|i| AMP[i % 3]),
            omega: std::array::from_fn(|i| OMEGA[i % 3]),
            phase: [0.0; N],
        }
    }
}

impl<const N: usize> Sinusoid<N> {
    /// (q_d(t), q̇_d(t)).
    pub fn eval(&self, t: f64) -> ([f64; N], [f64; N]) {
        let arg = |i: usize| self.omega[i] * t + self.phase[i];
        (
            std::array::from_fn(|i| self.amp[i] * arg(i).sin()),
            std::array::from_fn(|i| self.amp[i] * self.omega[i] * arg(i).cos()),
        )
    }
}

/// sign of eq. (13): sign(0) = 0.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// What the controller outputs at a sample (`N` joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<const N: usize = 3> {
    pub u: [f64; N],
    /// q̃ = q − q_d.
    pub e: [f64; N],
    pub s: [f64; N],
    /// The integrator state z_k (zero for sliding mode, which has none).
    pub z: [f64; N],
}

impl<const N: usize> Default for Output<N> {
    fn default() -> Self {
        Output {
            u: [0.0; N],
            e: [0.0; N],
            s: [0.0; N],
            z: [0.0; N],
        }
    }
}

/// The controller's memory between samples (`N` joints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<const N: usize = 3> {
    /// z_{k−1}: the integrator value committed by the last step.
    pub z: [f64; N],
    /// h_{k−1}: the length of the step that led to the current sample (0 at t_0).
    pub h_prev: f64,
}

impl<const N: usize> Default for Controller<N> {
    fn default() -> Self {
        Controller {
            z: [0.0; N],
            h_prev: 0.0,
        }
    }
}

impl<const N: usize> Controller<N> {
    /// The outputs at the current sample. Pure: commits nothing.
    pub fn output(
        &self,
        law: Law,
        gains: &Gains<N>,
        q: &[f64; N],
        qdot: &[f64; N],
        q_d: &[f64; N],
        qdot_d: &[f64; N],
    ) -> Output<N> {
        let mut out = Output::default();
        for i in 0..N {
            let e = q[i] - q_d[i];
            let s = (qdot[i] - qdot_d[i]) + gains.alpha * e;
            out.e[i] = e;
            out.s[i] = s;
            match law {
                Law::Rise => {
                    let zdot = gains.k_i[i] * s + gains.k3[i] * e + gains.k_rho[i] * sign(s);
                    let z = self.z[i] + self.h_prev * zdot;
                    out.z[i] = z;
                    out.u[i] = -gains.k1[i] * s - gains.k2[i] * e - z;
                }
                Law::SlidingMode => {
                    out.u[i] = -gains.k1[i] * s - gains.k_rho[i] * sign(s);
                }
            }
        }
        out
    }

    /// Commit the sample's integrator value at the end of a step of length `h`.
    pub fn commit(&mut self, out: &Output<N>, h: f64) {
        self.z = out.z;
        self.h_prev = h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const Q: [f64; 3] = [0.6, 0.4, -0.2];
    const QDOT: [f64; 3] = [0.1, -0.3, 0.0];
    const ZERO: [f64; 3] = [0.0; 3];

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(1e-300), 1.0);
        assert_eq!(sign(-2.0), -1.0);
    }

    #[test]
    fn rise_at_t0_by_hand() {
        // joint 1: e = 0.6, s = 0.1 + 10*0.6 = 6.1, z_0 = 0 (h_prev = 0),
        // u = -10*6.1 - 10*0.6 - 0 = -67.
        let c = Controller::default();
        let out = c.output(Law::Rise, &Gains::default(), &Q, &QDOT, &ZERO, &ZERO);
        assert_eq!(out.e[0], 0.6);
        assert!((out.s[0] - 6.1).abs() < 1e-15);
        assert_eq!(out.z, [0.0; 3]);
        assert!((out.u[0] + 67.0).abs() < 1e-12, "{}", out.u[0]);
        // joint 3: e = -0.2, s = -2.0, u = 20 + 2 = 22.
        assert!((out.u[2] - 22.0).abs() < 1e-12, "{}", out.u[2]);
    }

    #[test]
    fn backward_euler_update_with_varying_steps() {
        let g = Gains::default();
        let mut c = Controller::default();
        let out0 = c.output(Law::Rise, &g, &Q, &QDOT, &ZERO, &ZERO);
        c.commit(&out0, 1e-3);
        // Next sample (new inputs): z_1 = 0 + 1e-3 (30 s + 25 e + 120 sign s).
        let q1 = [0.5, 0.41, -0.21];
        let qd1 = [0.2, 0.0, 0.1];
        let out1 = c.output(Law::Rise, &g, &q1, &qd1, &ZERO, &ZERO);
        let s1 = 0.2 + 10.0 * 0.5;
        let z1 = 1e-3 * (30.0 * s1 + 25.0 * 0.5 + 120.0);
        assert!((out1.z[0] - z1).abs() < 1e-15);
        assert!((out1.u[0] - (-10.0 * s1 - 10.0 * 0.5 - z1)).abs() < 1e-12);
        // A longer step next: the elapsed step is the one that led here.
        c.commit(&out1, 5e-3);
        let out2 = c.output(Law::Rise, &g, &q1, &qd1, &ZERO, &ZERO);
        let z2 = z1 + 5e-3 * (30.0 * s1 + 25.0 * 0.5 + 120.0);
        assert!((out2.z[0] - z2).abs() < 1e-15);
        // output() is pure: asking twice gives the same.
        assert_eq!(out2, c.output(Law::Rise, &g, &q1, &qd1, &ZERO, &ZERO));
    }

    #[test]
    fn pid_is_rise_with_zero_k_rho() {
        let pid = Gains {
            k_rho: [0.0; 3],
            ..Gains::default()
        };
        let mut c = Controller::default();
        let o = c.output(Law::Rise, &pid, &Q, &QDOT, &ZERO, &ZERO);
        c.commit(&o, 1e-3);
        let o = c.output(Law::Rise, &pid, &Q, &QDOT, &ZERO, &ZERO);
        for i in 0..3 {
            let e = Q[i];
            let s = QDOT[i] + 10.0 * e;
            let z = 1e-3 * (30.0 * s + 25.0 * e);
            assert!((o.u[i] - (-10.0 * s - 10.0 * e - z)).abs() < 1e-12);
        }
    }

    #[test]
    fn sliding_mode_by_hand() {
        let g = Gains {
            k_rho: [50.0; 3],
            ..Gains::default()
        };
        let c = Controller {
            z: [5.0; 3],
            h_prev: 1e-3,
        };
        let o = c.output(Law::SlidingMode, &g, &Q, &QDOT, &ZERO, &ZERO);
        // joint 1: s = 6.1 > 0 → u = -61 - 50; the RISE integrator plays no part.
        assert!((o.u[0] + 111.0).abs() < 1e-12);
        assert_eq!(o.z, [0.0; 3]);
        // s = 0 exactly → only -K1 s = 0.
        let o = c.output(Law::SlidingMode, &g, &[0.0; 3], &ZERO, &ZERO, &ZERO);
        assert_eq!(o.u, [0.0; 3]);
    }

    #[test]
    fn tracking_error_uses_the_reference() {
        let r = Sinusoid::default();
        let (qd, qdotd) = r.eval(0.5);
        assert!((qd[1] - 0.5 * 1.0f64.sin()).abs() < 1e-15);
        assert!((qdotd[2] - 0.9 * 1.5f64.cos()).abs() < 1e-15);
        let o =
            Controller::default().output(Law::Rise, &Gains::default(), &qd, &qdotd, &qd, &qdotd);
        assert_eq!(o.e, [0.0; 3]);
        assert_eq!(o.u, [0.0; 3]);
    }
}
