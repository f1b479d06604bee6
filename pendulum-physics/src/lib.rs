//! Pure physics of the plant: three inverted pendulums coupled by two springs
//! (the paper's Section IV, eq. (52), parameters of Table I).
//!
//! `J_i θ̈_i + D_i θ̇_i + g_i(q) = u_i + d_i`, `g = ∂U/∂q`, with
//!
//! ```text
//! U(q) = h1 cos θ1 + h2 cos θ2 + h3 cos θ3
//!      + k_L/2 (sqrt(L11 + L12) − l_L0)² + k_R/2 (sqrt(L21 + L22) − l_R0)²
//! L11 = (x_L − l_L1 sin θ1 + l_L2 sin θ2)²,  L12 = (l_L1 cos θ1 − l_L2 cos θ2)²
//! L21 = (x_R − l_R2 sin θ2 + l_R3 sin θ3)²,  L22 = (l_R3 cos θ3 − l_R2 cos θ2)²
//! h_i = m_i g l_i/2 + m_i0 g l_i0,           J_i = m_i l_i²/3 + m_i0 l_i0²
//! ```
//!
//! Geometry behind the formulas (used for the doc comments and an independent test): the
//! `y` axis points up, base 1 is the origin, base 2 is at `(x_L, 0)`, base 3 at
//! `(x_L + x_R, 0)`; pendulum `i` points along `(sin θ_i, cos θ_i)` from its base, so `θ = 0`
//! is upright, `h_i cos θ_i` is its gravitational energy (rod centre at `l_i/2`, point mass at
//! `l_i0`), and each spring joins the points at distances `l_L1`/`l_L2` (left) and
//! `l_R2`/`l_R3` (right) from the bases of the two pendulums it couples. `sqrt(L11 + L12)` is
//! the distance between the two ends of the left spring.
//!
//! Everything here is a plain function of its arguments (no state, no allocation), so the FMU
//! layer, the tests, the benchmark and a later stability certificate all use the same model.

use fmi_export::{Check, Num};

/// The masses the plant accepts, kg: from a milligram to a thousand tonnes (a point mass may
/// also be 0). Within these and [`LENGTH_RANGE`], `J_i = m_i l_i²/3 + m_i0 l_i0²` lies in
/// about 3e-19..2e18 kg·m² and the gravity and spring terms stay normal doubles, far from the
/// subnormals (a 1e-308 mass made `1/J` overflow) and from overflow (a 1e308 mass made `h_i`
/// infinite): the run is refused at initialisation, naming the parameter, instead of failing
/// later with a non-finite state.
pub const MASS_RANGE: (f64, f64) = (1e-6, 1e6);
/// The lengths and distances the plant accepts, m: from a micrometre to a thousand
/// kilometres (distances from a base may also be 0).
pub const LENGTH_RANGE: (f64, f64) = (1e-6, 1e6);

const MASS: Check = Check::Range(MASS_RANGE.0, MASS_RANGE.1);
const MASS_OR_NONE: Check = Check::ZeroOrRange(MASS_RANGE.0, MASS_RANGE.1);
const LENGTH: Check = Check::Range(LENGTH_RANGE.0, LENGTH_RANGE.1);
const LENGTH_OR_ZERO: Check = Check::ZeroOrRange(LENGTH_RANGE.0, LENGTH_RANGE.1);

fmi_export::variables! {
    /// Physical parameters of the plant, named as in the paper and in the FMU's variable table
    /// (index `i` of an array is the FMU's `[i + 1]`); `Default` is the paper's Table I.
    /// Each field is declared once, with its FMU variable: name, unit, start (Table I), check.
    #[derive(Clone, Debug, PartialEq)]
    pub struct PlantParams / PlantParamsVrs {
        /// Pendulum (rod) masses `m[1..3]`, kg.
        pub m: [f64; 3] = [0.1, 0.2, 0.3] => "m" parameter {
            unit: "kg", check: MASS, describe: "Mass of the pendulum rod (Table I)"
        },
        /// Point masses `m0[1..3]` (the paper's `m_i0`), kg.
        pub m0: [f64; 3] = [0.6, 0.7, 0.8] => "m0" parameter {
            unit: "kg", check: MASS_OR_NONE, describe: "Point mass on the pendulum (Table I)"
        },
        /// Pendulum lengths `l[1..3]`, m.
        pub l: [f64; 3] = [0.75; 3] => "l" parameter {
            unit: "m", check: LENGTH, describe: "Length of the pendulum (Table I)"
        },
        /// Distances from the bases to the point masses `l0[1..3]` (the paper's `l_i0`), m.
        pub l0: [f64; 3] = [0.375; 3] => "l0" parameter {
            unit: "m", check: LENGTH_OR_ZERO,
            describe: "Distance from the pendulum base to the point mass (Table I)"
        },
        /// Viscous friction coefficients `D[1..3]` of the joints, N·m·s/rad.
        pub d: [f64; 3] = [1e-3; 3] => "D" parameter {
            unit: "N.m.s/rad", non_negative,
            describe: "Viscous friction coefficient of the joint (Table I)"
        },
        /// Left spring constant `k_L`, N/m.
        pub k_l: f64 = 20.0 => "k_L" parameter {
            unit: "N/m", non_negative, describe: "Stiffness of the left spring (Table I)"
        },
        /// Right spring constant `k_R`, N/m.
        pub k_r: f64 = 20.0 => "k_R" parameter {
            unit: "N/m", non_negative, describe: "Stiffness of the right spring (Table I)"
        },
        /// Rest length of the left spring `l_L0`, m.
        pub l_l0: f64 = 1.0 => "l_L0" parameter {
            unit: "m", check: LENGTH, describe: "Rest length of the left spring (Table I)"
        },
        /// Rest length of the right spring `l_R0`, m.
        pub l_r0: f64 = 1.0 => "l_R0" parameter {
            unit: "m", check: LENGTH, describe: "Rest length of the right spring (Table I)"
        },
        /// Distance from base 1 to the left spring's end on pendulum 1, `l_L1`, m.
        pub l_l1: f64 = 0.40 => "l_L1" parameter {
            unit: "m", check: LENGTH_OR_ZERO,
            describe: "Left spring: attachment distance from base 1 (Table I)"
        },
        /// Distance from base 2 to the left spring's end on pendulum 2, `l_L2`, m.
        pub l_l2: f64 = 0.40 => "l_L2" parameter {
            unit: "m", check: LENGTH_OR_ZERO,
            describe: "Left spring: attachment distance from base 2 (Table I)"
        },
        /// Distance from base 2 to the right spring's end on pendulum 2, `l_R2`, m.
        pub l_r2: f64 = 0.40 => "l_R2" parameter {
            unit: "m", check: LENGTH_OR_ZERO,
            describe: "Right spring: attachment distance from base 2 (Table I)"
        },
        /// Distance from base 3 to the right spring's end on pendulum 3, `l_R3`, m.
        pub l_r3: f64 = 0.40 => "l_R3" parameter {
            unit: "m", check: LENGTH_OR_ZERO,
            describe: "Right spring: attachment distance from base 3 (Table I)"
        },
        /// Distance between bases 1 and 2, `x_L`, m.
        pub x_l: f64 = 1.0 => "x_L" parameter {
            unit: "m", check: LENGTH, describe: "Distance between the bases 1 and 2 (Table I)"
        },
        /// Distance between bases 2 and 3, `x_R`, m.
        pub x_r: f64 = 1.0 => "x_R" parameter {
            unit: "m", check: LENGTH, describe: "Distance between the bases 2 and 3 (Table I)"
        },
        /// Gravity acceleration `g`, m/s².
        pub g: f64 = 9.81 => "g" parameter {
            unit: "m/s2", non_negative, describe: "Gravity acceleration (Table I)"
        },
    }
}

/// The vector between the two ends of one spring and its first and second derivatives with
/// respect to the angles `θ_a`, `θ_b` of the two pendulums it joins.
///
/// End `a` sits at `r_a (sin θ_a, cos θ_a)` from its base, end `b` at
/// `(x, 0) + r_b (sin θ_b, cos θ_b)`; `v = end_b − end_a`. For the right spring
/// `v = (√L21, √L22)` up to sign, for the left spring `v = (√L11, −√L12)`: only squares enter
/// `U`, so the sign is immaterial. Each end depends on one angle only, so the mixed second
/// derivative of `v` vanishes and `∂²v/∂θ_a²`, `∂²v/∂θ_b²` are all that is needed.
///
/// Public, with the spring functions below, so that `fmu-chain` (the paper's class for any
/// number of pendulums) computes each of its springs with exactly this arithmetic.
pub struct SpringGeometry {
    v: [f64; 2],
    /// `∂v/∂θ_a`, `∂v/∂θ_b`
    w: [[f64; 2]; 2],
    /// `∂²v/∂θ_a²`, `∂²v/∂θ_b²`
    dw: [[f64; 2]; 2],
}

impl SpringGeometry {
    /// The spring between base `a` and base `b = a + (x, 0)`, attached at distances `r_a`, `r_b`
    /// from them, for `(sin θ_a, cos θ_a)` and `(sin θ_b, cos θ_b)`.
    pub fn new(x: f64, r_a: f64, r_b: f64, (sa, ca): (f64, f64), (sb, cb): (f64, f64)) -> Self {
        SpringGeometry {
            v: [x + r_b * sb - r_a * sa, r_b * cb - r_a * ca],
            w: [[-r_a * ca, r_a * sa], [r_b * cb, -r_b * sb]],
            dw: [[r_a * sa, r_a * ca], [-r_b * sb, -r_b * cb]],
        }
    }

    /// `|v|`. Plain `sqrt(v·v)` rather than `hypot`, which is several times slower and only
    /// guards against overflow beyond 1e154 m.
    pub fn length(&self) -> f64 {
        dot2(&self.v, &self.v).sqrt()
    }
}

fn dot2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Spring energy `k/2 (ℓ − ℓ0)²`, `ℓ = |v|`.
pub fn spring_energy(k: f64, rest: f64, s: &SpringGeometry) -> f64 {
    let stretch = s.length() - rest;
    0.5 * k * stretch * stretch
}

/// Gradient of the spring energy with respect to `(θ_a, θ_b)`:
/// `∂E/∂θ_j = k (ℓ − ℓ0) ∂ℓ/∂θ_j = k (ℓ − ℓ0)/ℓ · v·w_j` (chain rule through `ℓ = |v|`).
/// `ℓ > 0` for every `q` once [`PlantParams::validate`] has passed.
pub fn spring_gradient(k: f64, rest: f64, s: &SpringGeometry) -> [f64; 2] {
    let len = s.length();
    let f = k * (len - rest) / len;
    [f * dot2(&s.v, &s.w[0]), f * dot2(&s.v, &s.w[1])]
}

/// Hessian of the spring energy with respect to `(θ_a, θ_b)`. With `F = k(ℓ − ℓ0)/ℓ =
/// k − k ℓ0/ℓ`, `∂F/∂θ_j = k ℓ0/ℓ² · ∂ℓ/∂θ_j = k ℓ0/ℓ³ · v·w_j`, hence
/// `∂²E/∂θ_i∂θ_j = k ℓ0/ℓ³ (v·w_i)(v·w_j) + F (w_i·w_j + δ_ij v·∂w_i/∂θ_i)`.
pub fn spring_hessian(k: f64, rest: f64, s: &SpringGeometry) -> [[f64; 2]; 2] {
    let len = s.length();
    let f = k * (len - rest) / len;
    let c = k * rest / (len * len * len);
    let p = [dot2(&s.v, &s.w[0]), dot2(&s.v, &s.w[1])];
    let mut hess = [[0.0; 2]; 2];
    for (i, row) in hess.iter_mut().enumerate() {
        for (j, entry) in row.iter_mut().enumerate() {
            let curvature = if i == j { dot2(&s.v, &s.dw[i]) } else { 0.0 };
            *entry = c * p[i] * p[j] + f * (dot2(&s.w[i], &s.w[j]) + curvature);
        }
    }
    hess
}

/// Third derivatives of the spring energy with respect to `(θ_a, θ_b)`, `T[i][j][k] =
/// ∂³E/∂θ_i∂θ_j∂θ_k`, analytic: differentiating the Hessian `c p_i p_j + F S_ij` (see
/// `spring_hessian`, `p_i = v·w_i`, `S_ij = w_i·w_j + δ_ij v·∂w_i/∂θ_i`) once more with
/// `∂_k c = −3c p_k/ℓ²`, `∂_k p_i = S_ik`, `∂_k F = c p_k` and
/// `∂_k S_ij = δ_ik ∂w_i·w_j + δ_jk w_i·∂w_j + δ_ij (w_k·∂w_i + δ_ik v·∂²w_i)`, where each end moves
/// on a circle so `∂²w_i/∂θ_i² = −w_i`. Needed for the constant `k_g2` of the paper's eq. (8)
/// and for `g̈` along a reference (the stability certificate); not used by the ODE.
pub fn spring_third(k: f64, rest: f64, s: &SpringGeometry) -> [[[f64; 2]; 2]; 2] {
    let len = s.length();
    let f = k * (len - rest) / len;
    let c = k * rest / (len * len * len);
    let p = [dot2(&s.v, &s.w[0]), dot2(&s.v, &s.w[1])];
    let big_s = |i: usize, j: usize| {
        dot2(&s.w[i], &s.w[j]) + if i == j { dot2(&s.v, &s.dw[i]) } else { 0.0 }
    };
    let d_s = |i: usize, j: usize, k: usize| {
        let mut out = 0.0;
        if i == k {
            out += dot2(&s.dw[i], &s.w[j]);
        }
        if j == k {
            out += dot2(&s.w[i], &s.dw[j]);
        }
        if i == j {
            out += dot2(&s.w[k], &s.dw[i]);
            if i == k {
                out -= dot2(&s.v, &s.w[i]);
            }
        }
        out
    };
    let mut t = [[[0.0; 2]; 2]; 2];
    for (i, ti) in t.iter_mut().enumerate() {
        for (j, tij) in ti.iter_mut().enumerate() {
            for (kk, entry) in tij.iter_mut().enumerate() {
                *entry = -3.0 * c / (len * len) * p[i] * p[j] * p[kk]
                    + c * (big_s(i, kk) * p[j] + big_s(j, kk) * p[i] + big_s(i, j) * p[kk])
                    + f * d_s(i, j, kk);
            }
        }
    }
    t
}

/// Refuse a non-finite value; `what` tells what the value must be in the message.
fn check(name: &str, value: f64, ok: bool, what: &str) -> Result<(), String> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(format!("{name} = {} is invalid: {what}", Num(value)))
    }
}

impl PlantParams {
    /// Moments of inertia about the joints, `J_i = m_i l_i²/3 + m_i0 l_i0²` (uniform rod
    /// pivoted at one end plus a point mass), kg·m².
    pub fn inertia(&self) -> [f64; 3] {
        std::array::from_fn(|i| {
            self.m[i] * self.l[i] * self.l[i] / 3.0 + self.m0[i] * self.l0[i] * self.l0[i]
        })
    }

    /// Gravity coefficients `h_i = m_i g l_i/2 + m_i0 g l_i0`, N·m: the gravitational energy of
    /// pendulum `i` is `h_i cos θ_i`.
    pub fn h(&self) -> [f64; 3] {
        std::array::from_fn(|i| {
            self.m[i] * self.g * self.l[i] / 2.0 + self.m0[i] * self.g * self.l0[i]
        })
    }

    /// `(sin θ_i, cos θ_i)` and the geometry of both springs: the only transcendental work of
    /// a gravity evaluation, done once and shared by the gravity and spring terms.
    fn springs(&self, q: &[f64; 3]) -> ([(f64, f64); 3], SpringGeometry, SpringGeometry) {
        let sc: [(f64, f64); 3] = std::array::from_fn(|i| q[i].sin_cos());
        (
            sc,
            SpringGeometry::new(self.x_l, self.l_l1, self.l_l2, sc[0], sc[1]),
            SpringGeometry::new(self.x_r, self.l_r2, self.l_r3, sc[1], sc[2]),
        )
    }

    /// Potential energy `U(q)`, J (gravity plus both springs).
    pub fn potential(&self, q: &[f64; 3]) -> f64 {
        let h = self.h();
        let (sc, left, right) = self.springs(q);
        h[0] * sc[0].1
            + h[1] * sc[1].1
            + h[2] * sc[2].1
            + spring_energy(self.k_l, self.l_l0, &left)
            + spring_energy(self.k_r, self.l_r0, &right)
    }

    /// Vector of gravitational and elastic torques `g(q) = ∂U/∂q`, N·m.
    ///
    /// Analytic (chain rule through the spring lengths, see `spring_gradient`): this is the
    /// inner loop of the ODE right-hand side, and a difference quotient would cost four extra
    /// potential evaluations per component and lose half the digits.
    pub fn gravity(&self, q: &[f64; 3]) -> [f64; 3] {
        let h = self.h();
        let (sc, left, right) = self.springs(q);
        let gl = spring_gradient(self.k_l, self.l_l0, &left);
        let gr = spring_gradient(self.k_r, self.l_r0, &right);
        [
            -h[0] * sc[0].0 + gl[0],
            -h[1] * sc[1].0 + gl[1] + gr[0],
            -h[2] * sc[2].0 + gr[1],
        ]
    }

    /// Jacobian `G(q) = ∂g/∂q` (the Hessian of `U`, symmetric), N·m/rad, analytic.
    /// `G[i][j] = ∂g_i/∂q_j`. Pendulums 1 and 3 are not coupled directly, so
    /// `G[0][2] = G[2][0] = 0`.
    pub fn gravity_jacobian(&self, q: &[f64; 3]) -> [[f64; 3]; 3] {
        let h = self.h();
        let (sc, left, right) = self.springs(q);
        let hl = spring_hessian(self.k_l, self.l_l0, &left);
        let hr = spring_hessian(self.k_r, self.l_r0, &right);
        let mut jac = [[0.0; 3]; 3];
        for i in 0..3 {
            jac[i][i] = -h[i] * sc[i].1;
        }
        for a in 0..2 {
            for b in 0..2 {
                jac[a][b] += hl[a][b];
                jac[a + 1][b + 1] += hr[a][b];
            }
        }
        jac
    }

    /// Second derivatives of `g` (third derivatives of `U`), `T[i][j][k] = ∂²g_i/∂q_j∂q_k`,
    /// N·m/rad², analytic and fully symmetric in `(i, j, k)`. The gravity part contributes
    /// `∂³(h_i cos θ_i)/∂θ_i³ = h_i sin θ_i` on the diagonal, each spring the tensor of
    /// `spring_third` on its two angles; entries that couple pendulums 1 and 3 vanish.
    pub fn gravity_hessian(&self, q: &[f64; 3]) -> [[[f64; 3]; 3]; 3] {
        let h = self.h();
        let (sc, left, right) = self.springs(q);
        let tl = spring_third(self.k_l, self.l_l0, &left);
        let tr = spring_third(self.k_r, self.l_r0, &right);
        let mut t = [[[0.0; 3]; 3]; 3];
        for i in 0..3 {
            t[i][i][i] = h[i] * sc[i].0;
        }
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    t[a][b][c] += tl[a][b][c];
                    t[a + 1][b + 1][c + 1] += tr[a][b][c];
                }
            }
        }
        t
    }

    /// Kinetic energy `Σ J_i θ̇_i²/2`, J (the inertia matrix is diagonal).
    pub fn kinetic_energy(&self, qdot: &[f64; 3]) -> f64 {
        let j = self.inertia();
        (0..3).map(|i| 0.5 * j[i] * qdot[i] * qdot[i]).sum()
    }

    /// Total mechanical energy `E = Σ J_i θ̇_i²/2 + U(q)`, J: kinetic plus potential (gravity
    /// and both springs). Constant along a trajectory with `D = 0`, `u = 0` and no disturbance.
    pub fn energy(&self, q: &[f64; 3], qdot: &[f64; 3]) -> f64 {
        self.kinetic_energy(qdot) + self.potential(q)
    }

    /// Angular accelerations from eq. (52): `θ̈_i = (torque_i − D_i θ̇_i − g_i(q)) / J_i`, where
    /// `torque = u + d` is the total applied torque.
    pub fn acceleration(&self, q: &[f64; 3], qdot: &[f64; 3], torque: &[f64; 3]) -> [f64; 3] {
        let j = self.inertia();
        let g = self.gravity(q);
        std::array::from_fn(|i| (torque[i] - self.d[i] * qdot[i] - g[i]) / j[i])
    }

    /// The plant's first-order ODE `dx = f(t, x)`, state `x = [θ1, θ2, θ3, θ̇1, θ̇2, θ̇3]`, with
    /// the input `u` and the extra torque `d_ext` held and the sinusoidal disturbance in
    /// continuous time; `j` is [`PlantParams::inertia`]. The one right-hand side of both the
    /// FMU and `fmu_plant::Plant`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn derivative(
        &self,
        dist: &Disturbance,
        j: &[f64; 3],
        u: &[f64; 3],
        d_ext: &[f64; 3],
        t: f64,
        x: &[f64; 6],
        dx: &mut [f64; 6],
    ) {
        let q = [x[0], x[1], x[2]];
        let g = self.gravity(&q);
        let d = dist.eval(t);
        for i in 0..3 {
            dx[i] = x[3 + i];
            dx[3 + i] = (u[i] + d[i] + d_ext[i] - self.d[i] * x[3 + i] - g[i]) / j[i];
        }
    }

    /// [`PlantParams::derivative`] as a closure `f(t, x)` for one communication step, to pass
    /// to `ode::integrate`.
    pub fn rhs<'a>(
        &'a self,
        dist: &'a Disturbance,
        u: [f64; 3],
        d_ext: [f64; 3],
    ) -> impl Fn(f64, &[f64; 6]) -> [f64; 6] + 'a {
        let j = self.inertia();
        move |t, x| {
            let mut dx = [0.0; 6];
            self.derivative(dist, &j, &u, &d_ext, t, x, &mut dx);
            dx
        }
    }

    /// Refuse physically meaningless values, naming the variable as the FMU calls it
    /// (`"m[2]"`, `"l0[1]"`, `"D[3]"`, `"k_L"`, `"l_L0"`, `"x_R"`, `"g"`, ...). NaN and ±inf are
    /// refused everywhere.
    ///
    /// - Every mass within [`MASS_RANGE`] and every length within [`LENGTH_RANGE`]
    ///   (1e-6..1e6 kg, m): subnormal, tiny and absurdly large magnitudes are refused.
    /// - `m[i] > 0`, `l[i] > 0`: a massless or zero-length rod has no inertia of its own.
    /// - `m0[i] ≥ 0`, `l0[i] ≥ 0`: no point mass, or a point mass on the pivot, is a valid
    ///   pendulum; `J_i > 0` still holds from the rod. Both are checked once more through
    ///   `J_i > 0` and finite (an overflow of `m l²` is refused too).
    /// - `D[i] ≥ 0`, `k_L, k_R ≥ 0`: negative friction or stiffness feed energy into the system.
    /// - `g ≥ 0`: it is the magnitude of the gravity acceleration (`θ = 0` is upright).
    /// - `l_L0, l_R0 > 0`: the paper's springs have a rest length; a zero one would be another
    ///   idealisation, and the contract refuses zero lengths.
    /// - `l_L1, l_L2, l_R2, l_R3 ≥ 0`: zero attaches the spring at the pivot, which is harmless.
    /// - `x_L > l_L1 + l_L2` and `x_R > l_R2 + l_R3`: by the triangle inequality the left spring's
    ///   length is `sqrt(L11 + L12) ≥ x_L − l_L1 − l_L2`, so this keeps it away from zero for
    ///   *every* `q`. At zero length the spring force keeps its magnitude `k ℓ0` but has no
    ///   direction: `g(q)` would be discontinuous there (and divide by zero), and the two rods
    ///   would pass through each other. With Table I the bound is `1 − 0.8 = 0.2 m`.
    pub fn validate(&self) -> Result<(), String> {
        // Masses and lengths: the same ranges as the FMU's declared checks (MASS_RANGE,
        // LENGTH_RANGE), for the callers that use the physics without the FMU.
        for i in 0..3 {
            let n = i + 1;
            MASS.check(&format!("m[{n}]"), self.m[i])?;
            MASS_OR_NONE.check(&format!("m0[{n}]"), self.m0[i])?;
            LENGTH.check(&format!("l[{n}]"), self.l[i])?;
            LENGTH_OR_ZERO.check(&format!("l0[{n}]"), self.l0[i])?;
            check(
                &format!("D[{n}]"),
                self.d[i],
                self.d[i] >= 0.0,
                "the viscous friction must be non-negative",
            )?;
        }
        check(
            "k_L",
            self.k_l,
            self.k_l >= 0.0,
            "the spring constant must be non-negative",
        )?;
        check(
            "k_R",
            self.k_r,
            self.k_r >= 0.0,
            "the spring constant must be non-negative",
        )?;
        LENGTH.check("l_L0", self.l_l0)?;
        LENGTH.check("l_R0", self.l_r0)?;
        LENGTH_OR_ZERO.check("l_L1", self.l_l1)?;
        LENGTH_OR_ZERO.check("l_L2", self.l_l2)?;
        LENGTH_OR_ZERO.check("l_R2", self.l_r2)?;
        LENGTH_OR_ZERO.check("l_R3", self.l_r3)?;
        check(
            "g",
            self.g,
            self.g >= 0.0,
            "the gravity acceleration must be non-negative",
        )?;
        for (name, x, ra, rb, ra_name, rb_name) in [
            ("x_L", self.x_l, self.l_l1, self.l_l2, "l_L1", "l_L2"),
            ("x_R", self.x_r, self.l_r2, self.l_r3, "l_R2", "l_R3"),
        ] {
            LENGTH.check(name, x)?;
            check(
                name,
                x,
                x > ra + rb,
                &format!(
                    "it must exceed {ra_name} + {rb_name} = {} so that the spring's length can never \
                     reach zero (where its force has no direction)",
                    Num(ra + rb)
                ),
            )?;
        }
        let (j, h) = (self.inertia(), self.h());
        for i in 0..3 {
            let n = i + 1;
            check(
                &format!("J[{n}] (from m[{n}], m0[{n}], l[{n}], l0[{n}])"),
                j[i],
                j[i] > 0.0,
                "the moment of inertia must be positive and finite",
            )?;
            check(
                &format!("h[{n}] (from m[{n}], m0[{n}], l[{n}], l0[{n}], g)"),
                h[i],
                true,
                "the gravity coefficient must be finite",
            )?;
        }
        Ok(())
    }
}

fmi_export::variables! {
    /// Sinusoidal external disturbance `d_i(t) = amp_i sin(omega_i t + phase_i)` of Section IV
    /// (the FMU adds its input `d_ext` on top). `Default`: the paper's `d1 = 6 sin(2t)`,
    /// `d2 = 4 sin(3t + 0.1)`, `d3 = 8 sin(t + 0.3)`.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Disturbance / DisturbanceVrs {
        /// `dist_amp[1..3]`, N·m.
        pub amp: [f64; 3] = [6.0, 4.0, 8.0] => "dist_amp" parameter {
            unit: "N.m", finite, describe: "Amplitude of the sinusoidal disturbance"
        },
        /// `dist_omega[1..3]`, rad/s.
        pub omega: [f64; 3] = [2.0, 3.0, 1.0] => "dist_omega" parameter {
            unit: "rad/s", finite, describe: "Angular frequency of the sinusoidal disturbance"
        },
        /// `dist_phase[1..3]`, rad.
        pub phase: [f64; 3] = [0.0, 0.1, 0.3] => "dist_phase" parameter {
            unit: "rad", finite, describe: "Phase of the sinusoidal disturbance"
        },
    }
}

impl Disturbance {
    /// `d(t)`, N·m.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        std::array::from_fn(|i| self.amp[i] * (self.omega[i] * t + self.phase[i]).sin())
    }

    /// Every value must be finite (any sign is meaningful); names as in the FMU
    /// (`"dist_amp[1]"`, `"dist_omega[2]"`, `"dist_phase[3]"`).
    pub fn validate(&self) -> Result<(), String> {
        for i in 0..3 {
            let n = i + 1;
            for (name, value) in [
                ("dist_amp", self.amp[i]),
                ("dist_omega", self.omega[i]),
                ("dist_phase", self.phase[i]),
            ] {
                check(&format!("{name}[{n}]"), value, true, "it must be finite")?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn table_one_inertia_and_gravity_coefficients() {
        let p = PlantParams::default();
        // By hand: J1 = 0.1·0.5625/3 + 0.6·0.140625 = 0.01875 + 0.084375.
        let j = p.inertia();
        assert!(close(j[0], 0.103125, 1e-15), "{j:?}");
        assert!(close(j[1], 0.0375 + 0.0984375, 1e-15), "{j:?}");
        assert!(close(j[2], 0.05625 + 0.1125, 1e-15), "{j:?}");
        // h1 = 9.81 (0.1·0.375 + 0.6·0.375)
        let h = p.h();
        assert!(close(h[0], 9.81 * 0.2625, 1e-13), "{h:?}");
        assert!(close(h[1], 9.81 * (0.075 + 0.2625), 1e-13), "{h:?}");
        assert!(close(h[2], 9.81 * (0.1125 + 0.3), 1e-13), "{h:?}");
        assert!(p.validate().is_ok());
        assert!(Disturbance::default().validate().is_ok());
    }

    #[test]
    fn upright_is_an_equilibrium_with_relaxed_springs() {
        // At q = 0 both springs are horizontal with length x = 1 = rest length.
        let p = PlantParams::default();
        let g = p.gravity(&[0.0; 3]);
        assert!(g.iter().all(|v| v.abs() < 1e-15), "{g:?}");
        assert!(close(p.potential(&[0.0; 3]), p.h().iter().sum(), 1e-14));
    }

    #[test]
    fn jacobian_is_symmetric_and_has_no_direct_1_3_coupling() {
        let p = PlantParams {
            l_l1: 0.3,
            l_r3: 0.2,
            ..PlantParams::default()
        };
        let jac = p.gravity_jacobian(&[0.3, -1.1, 2.0]);
        for i in 0..3 {
            for k in 0..3 {
                assert!(close(jac[i][k], jac[k][i], 1e-13), "{jac:?}");
            }
        }
        assert_eq!(jac[0][2], 0.0);
    }

    #[test]
    fn gravity_hessian_matches_differences_of_the_jacobian() {
        let p = PlantParams {
            l_l1: 0.3,
            l_r3: 0.2,
            ..PlantParams::default()
        };
        for q in [
            [0.3, -1.1, 2.0],
            [-1.5, 1.5, -1.5],
            [0.0; 3],
            [2.9, 0.2, -0.7],
        ] {
            let t = p.gravity_hessian(&q);
            let eps = 1e-5;
            for k in 0..3 {
                let (mut qp, mut qm) = (q, q);
                qp[k] += eps;
                qm[k] -= eps;
                let (jp, jm) = (p.gravity_jacobian(&qp), p.gravity_jacobian(&qm));
                for i in 0..3 {
                    for j in 0..3 {
                        let fd = (jp[i][j] - jm[i][j]) / (2.0 * eps);
                        assert!(
                            close(t[i][j][k], fd, 1e-6 * (1.0 + fd.abs())),
                            "q = {q:?} T[{i}][{j}][{k}] = {} vs {fd}",
                            t[i][j][k]
                        );
                        assert!(close(t[i][j][k], t[j][k][i], 1e-12));
                    }
                }
            }
            assert_eq!(t[0][0][2], 0.0);
            assert_eq!(t[0][1][2], 0.0);
        }
    }

    #[test]
    fn spring_pulls_ends_together_when_stretched() {
        // Tilt pendulum 1 away from pendulum 2 (θ1 < 0): the left spring is stretched, so its
        // torque −g_1 must drive θ1 back up (g_1 < 0) and pull pendulum 2 towards pendulum 1,
        // i.e. towards negative θ2 (g_2 > 0).
        let p = PlantParams {
            g: 0.0,
            k_r: 0.0,
            ..PlantParams::default()
        };
        let g = p.gravity(&[-0.5, 0.0, 0.0]);
        assert!(g[0] < 0.0 && g[1] > 0.0, "{g:?}");
    }

    #[test]
    fn acceleration_balances_torques() {
        let p = PlantParams::default();
        let (q, qd, tau) = ([0.2, -0.1, 0.4], [1.0, -2.0, 0.5], [0.3, 0.7, -1.2]);
        let a = p.acceleration(&q, &qd, &tau);
        let (j, g) = (p.inertia(), p.gravity(&q));
        for i in 0..3 {
            assert!(close(j[i] * a[i] + p.d[i] * qd[i] + g[i], tau[i], 1e-13));
        }
    }

    #[test]
    fn disturbance_matches_paper() {
        let d = Disturbance::default().eval(0.7);
        assert!(close(d[0], 6.0 * (1.4f64).sin(), 1e-15));
        assert!(close(d[1], 4.0 * (2.1f64 + 0.1).sin(), 1e-15));
        assert!(close(d[2], 8.0 * (0.7f64 + 0.3).sin(), 1e-15));
    }

    #[test]
    fn validate_names_the_spring_geometry() {
        let p = PlantParams {
            x_l: 0.8,
            ..PlantParams::default()
        };
        let e = p.validate().unwrap_err();
        assert!(e.starts_with("x_L = 0.8"), "{e}");
        let p = PlantParams {
            l_r3: 0.7,
            ..PlantParams::default()
        };
        let e = p.validate().unwrap_err();
        assert!(e.starts_with("x_R = 1"), "{e}");
        // The bound is strict but not stricter: 0.81 > 0.8 is accepted.
        assert!(
            PlantParams {
                x_l: 0.81,
                ..PlantParams::default()
            }
            .validate()
            .is_ok()
        );
    }

    #[test]
    fn validate_refuses_absurd_masses_and_lengths_before_the_inertia_overflows() {
        let p = PlantParams {
            m: [1e306, 0.2, 0.3],
            l: [1e2, 0.75, 0.75],
            ..PlantParams::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e, "m[1] = 1e306 must be in [1e-6, 1e6]");
        for (p, name) in [
            (
                PlantParams {
                    m: [1e-308, 0.2, 0.3],
                    ..PlantParams::default()
                },
                "m[1] = 1e-308",
            ),
            (
                PlantParams {
                    m0: [0.6, 5e-324, 0.8],
                    ..PlantParams::default()
                },
                "m0[2] = 5e-324",
            ),
            (
                PlantParams {
                    l: [0.75, 0.75, 1e308],
                    ..PlantParams::default()
                },
                "l[3] = 1e308",
            ),
            (
                PlantParams {
                    l0: [1e-300, 0.375, 0.375],
                    ..PlantParams::default()
                },
                "l0[1] = 1e-300",
            ),
            (
                PlantParams {
                    x_l: 1e7,
                    ..PlantParams::default()
                },
                "x_L = 1e7",
            ),
            (
                PlantParams {
                    l_r0: 1e-9,
                    ..PlantParams::default()
                },
                "l_R0 = 1e-9",
            ),
        ] {
            let e = p.validate().unwrap_err();
            assert!(e.starts_with(name) && e.len() < 60, "{name}: {e}");
        }
        // Within the ranges, zero point masses and attachments at the pivot are plants.
        let p = PlantParams {
            m: [1e-6, 1e6, 0.3],
            m0: [0.0, 0.0, 1e6],
            l: [1e-6, 1e6, 0.75],
            l0: [0.0, 1e6, 0.375],
            l_l1: 0.0,
            ..PlantParams::default()
        };
        assert_eq!(p.validate(), Ok(()));
    }
}
