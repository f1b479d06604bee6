//! Pure physics of the chain: `n` inverted pendulums in a row, each joined to its neighbour
//! by a spring — the paper's plant (Section IV, eq. (52)) for any `n`:
//!
//! ```text
//! J_i θ̈_i + D_i θ̇_i + g_i(q) = u_i + d_i,   g = ∂U/∂q,   i = 1..n
//! U(q) = Σ_i h_i cos θ_i + Σ_j k_s,j/2 (ℓ_j(θ_j, θ_j+1) − l_s0,j)²,   j = 1..n−1
//! h_i = m_i g l_i/2 + m0_i g l0_i,   J_i = m_i l_i²/3 + m0_i l0_i²
//! ```
//!
//! Spring `j` joins pendulum `j` (attached at `l_s1[j]` from its base) and pendulum `j + 1`
//! (at `l_s2[j]` from its base); the bases are `x_s[j]` apart; `ℓ_j` is the distance between
//! the two attachment points. With `n = 3` this is exactly the paper's plant, and its names map
//! onto Table I's as follows (the FMU's `[j]` is 1-based):
//!
//! | chain | `k_s[1]` | `k_s[2]` | `l_s0[1]` | `l_s0[2]` | `l_s1[1]` | `l_s2[1]` | `l_s1[2]` | `l_s2[2]` | `x_s[1]` | `x_s[2]` |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | Table I | `k_L` | `k_R` | `l_L0` | `l_R0` | `l_L1` | `l_L2` | `l_R2` | `l_R3` | `x_L` | `x_R` |
//!
//! Every spring is computed by `pendulum_physics`'s own spring functions, and every sum is
//! taken in the plant's order, so the chain with `n = 3` and Table I gives the plant's numbers
//! bit for bit (the tests check the trajectory, `U`, `g`, `∂g/∂q` and `∂²g/∂q²`).
//!
//! **Defaults for any `n`** ([`ChainParams::table_one`], [`ChainDisturbance::table_one`],
//! [`q0_table_one`]): pendulum `i` takes Table I's values of pendulum `((i − 1) mod 3) + 1`
//! (masses, lengths, friction), its disturbance `dist_*[((i − 1) mod 3) + 1]` of the paper
//! and its initial angle `q0[((i − 1) mod 3) + 1]` = 0.6, 0.4, −0.2; spring `j` takes Table
//! I's left spring (`k_L`, `l_L0`, `l_L1`, `l_L2`, `x_L`) for odd `j` and its right spring
//! (`k_R`, `l_R0`, `l_R2`, `l_R3`, `x_R`) for even `j`. So `n = 3` is Table I, and `n = 6`
//! is two Table I plants side by side, joined by a third spring.

use fmi_export::{Check, Num};
use pendulum_physics::{
    Disturbance, LENGTH_RANGE, MASS_RANGE, PlantParams, SpringGeometry, spring_energy,
    spring_gradient, spring_hessian, spring_third,
};

/// As the plant's: a rod mass in [`MASS_RANGE`], a point mass 0 or in it.
pub const MASS: Check = Check::Range(MASS_RANGE.0, MASS_RANGE.1);
pub const MASS_OR_NONE: Check = Check::ZeroOrRange(MASS_RANGE.0, MASS_RANGE.1);
/// As the plant's: a length in [`LENGTH_RANGE`], a distance from a base 0 or in it.
pub const LENGTH: Check = Check::Range(LENGTH_RANGE.0, LENGTH_RANGE.1);
pub const LENGTH_OR_ZERO: Check = Check::ZeroOrRange(LENGTH_RANGE.0, LENGTH_RANGE.1);

/// The parameters of a chain of `n` pendulums (the `m.len()`); per pendulum `i` (0-based
/// here, `[i + 1]` in the FMU) and per spring `j` (joining pendulums `j` and `j + 1`).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainParams {
    /// Rod masses `m[i]`, kg.
    pub m: Vec<f64>,
    /// Point masses `m0[i]`, kg.
    pub m0: Vec<f64>,
    /// Pendulum lengths `l[i]`, m.
    pub l: Vec<f64>,
    /// Distances from the bases to the point masses `l0[i]`, m.
    pub l0: Vec<f64>,
    /// Viscous friction `D[i]`, N·m·s/rad.
    pub d: Vec<f64>,
    /// Spring stiffness `k_s[j]`, N/m (`n − 1` springs).
    pub k_s: Vec<f64>,
    /// Spring rest length `l_s0[j]`, m.
    pub l_s0: Vec<f64>,
    /// Attachment distance of spring `j` from the base of pendulum `j`, `l_s1[j]`, m.
    pub l_s1: Vec<f64>,
    /// Attachment distance of spring `j` from the base of pendulum `j + 1`, `l_s2[j]`, m.
    pub l_s2: Vec<f64>,
    /// Distance between the bases of pendulums `j` and `j + 1`, `x_s[j]`, m.
    pub x_s: Vec<f64>,
    /// Gravity acceleration `g`, m/s².
    pub g: f64,
}

/// Pendulum `i`'s (0-based) value of Table I's three.
fn cycle(three: &[f64; 3], n: usize) -> Vec<f64> {
    (0..n).map(|i| three[i % 3]).collect()
}

/// Spring `j`'s (0-based) value: Table I's left spring for even `j`, right for odd `j`.
fn alternate(left: f64, right: f64, n: usize) -> Vec<f64> {
    (0..n.saturating_sub(1))
        .map(|j| if j % 2 == 0 { left } else { right })
        .collect()
}

/// The default initial angles for `n` pendulums: the paper's `q0 = (0.6, 0.4, −0.2)`, cycled.
pub fn q0_table_one(n: usize) -> Vec<f64> {
    cycle(&[0.6, 0.4, -0.2], n)
}

impl ChainParams {
    /// The module's rule for `n` pendulums (see the module documentation); `n = 3` is Table I.
    pub fn table_one(n: usize) -> Self {
        Self::from_plant_cycled(&PlantParams::default(), n)
    }

    /// The plant's parameters as a chain of 3 (the mapping of the module documentation).
    pub fn from_plant(p: &PlantParams) -> Self {
        Self::from_plant_cycled(p, 3)
    }

    fn from_plant_cycled(p: &PlantParams, n: usize) -> Self {
        ChainParams {
            m: cycle(&p.m, n),
            m0: cycle(&p.m0, n),
            l: cycle(&p.l, n),
            l0: cycle(&p.l0, n),
            d: cycle(&p.d, n),
            k_s: alternate(p.k_l, p.k_r, n),
            l_s0: alternate(p.l_l0, p.l_r0, n),
            l_s1: alternate(p.l_l1, p.l_r2, n),
            l_s2: alternate(p.l_l2, p.l_r3, n),
            x_s: alternate(p.x_l, p.x_r, n),
            g: p.g,
        }
    }

    /// A chain of 3 as the plant's parameters; `None` for another `n`.
    pub fn to_plant(&self) -> Option<PlantParams> {
        if self.n() != 3 {
            return None;
        }
        let a3 = |v: &[f64]| [v[0], v[1], v[2]];
        Some(PlantParams {
            m: a3(&self.m),
            m0: a3(&self.m0),
            l: a3(&self.l),
            l0: a3(&self.l0),
            d: a3(&self.d),
            k_l: self.k_s[0],
            k_r: self.k_s[1],
            l_l0: self.l_s0[0],
            l_r0: self.l_s0[1],
            l_l1: self.l_s1[0],
            l_l2: self.l_s2[0],
            l_r2: self.l_s1[1],
            l_r3: self.l_s2[1],
            x_l: self.x_s[0],
            x_r: self.x_s[1],
            g: self.g,
        })
    }

    /// The number of pendulums.
    pub fn n(&self) -> usize {
        self.m.len()
    }

    /// Set the parameter the FMU calls `name` (`"m[2]"`, `"k_s[1]"`, `"g"`, ...); false when
    /// no parameter of this chain has that name (an index beyond `n` or `n − 1` included).
    pub fn set_by_name(&mut self, name: &str, value: f64) -> bool {
        if name == "g" {
            self.g = value;
            return true;
        }
        let Some((base, rest)) = name.split_once('[') else {
            return false;
        };
        let Some(i) = rest
            .strip_suffix(']')
            .and_then(|i| i.parse::<usize>().ok())
            .filter(|&i| i >= 1)
        else {
            return false;
        };
        let v = match base {
            "m" => &mut self.m,
            "m0" => &mut self.m0,
            "l" => &mut self.l,
            "l0" => &mut self.l0,
            "D" => &mut self.d,
            "k_s" => &mut self.k_s,
            "l_s0" => &mut self.l_s0,
            "l_s1" => &mut self.l_s1,
            "l_s2" => &mut self.l_s2,
            "x_s" => &mut self.x_s,
            _ => return false,
        };
        match v.get_mut(i - 1) {
            Some(x) => {
                *x = value;
                true
            }
            None => false,
        }
    }

    /// Moments of inertia `J_i = m_i l_i²/3 + m0_i l0_i²`, kg·m² (as the plant computes them).
    pub fn inertia(&self) -> Vec<f64> {
        (0..self.n())
            .map(|i| self.m[i] * self.l[i] * self.l[i] / 3.0 + self.m0[i] * self.l0[i] * self.l0[i])
            .collect()
    }

    /// Gravity coefficients `h_i = m_i g l_i/2 + m0_i g l0_i`, N·m (as the plant computes them).
    pub fn h(&self) -> Vec<f64> {
        (0..self.n())
            .map(|i| self.m[i] * self.g * self.l[i] / 2.0 + self.m0[i] * self.g * self.l0[i])
            .collect()
    }

    /// Refuse physically meaningless values, naming the variable as the FMU calls it, with
    /// the plant's rules (see `pendulum_physics::PlantParams::validate`): masses and lengths
    /// within the plant's ranges, non-negative friction, stiffness and gravity, positive rest
    /// lengths, and `x_s[j] > l_s1[j] + l_s2[j]` so that no spring's length can reach zero.
    /// Also that every per-pendulum list has `n ≥ 1` entries and every per-spring list `n − 1`.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.n();
        if n == 0 {
            return Err("a chain needs at least one pendulum".to_string());
        }
        for (name, len, want) in [
            ("m0", self.m0.len(), n),
            ("l", self.l.len(), n),
            ("l0", self.l0.len(), n),
            ("D", self.d.len(), n),
            ("k_s", self.k_s.len(), n - 1),
            ("l_s0", self.l_s0.len(), n - 1),
            ("l_s1", self.l_s1.len(), n - 1),
            ("l_s2", self.l_s2.len(), n - 1),
            ("x_s", self.x_s.len(), n - 1),
        ] {
            if len != want {
                return Err(format!(
                    "{name} has {len} values, a chain of {n} pendulums needs {want}"
                ));
            }
        }
        for i in 0..n {
            let k = i + 1;
            MASS.check(&format!("m[{k}]"), self.m[i])?;
            MASS_OR_NONE.check(&format!("m0[{k}]"), self.m0[i])?;
            LENGTH.check(&format!("l[{k}]"), self.l[i])?;
            LENGTH_OR_ZERO.check(&format!("l0[{k}]"), self.l0[i])?;
            Check::NonNegative.check(&format!("D[{k}]"), self.d[i])?;
        }
        for j in 0..n - 1 {
            let k = j + 1;
            Check::NonNegative.check(&format!("k_s[{k}]"), self.k_s[j])?;
            LENGTH.check(&format!("l_s0[{k}]"), self.l_s0[j])?;
            LENGTH_OR_ZERO.check(&format!("l_s1[{k}]"), self.l_s1[j])?;
            LENGTH_OR_ZERO.check(&format!("l_s2[{k}]"), self.l_s2[j])?;
            LENGTH.check(&format!("x_s[{k}]"), self.x_s[j])?;
            let reach = self.l_s1[j] + self.l_s2[j];
            if self.x_s[j] <= reach {
                return Err(format!(
                    "x_s[{k}] = {} is invalid: it must exceed l_s1[{k}] + l_s2[{k}] = {} so that \
                     the spring's length can never reach zero (where its force has no direction)",
                    Num(self.x_s[j]),
                    Num(reach)
                ));
            }
        }
        Check::NonNegative.check("g", self.g)?;
        let (j, h) = (self.inertia(), self.h());
        for i in 0..n {
            let k = i + 1;
            if !(j[i].is_finite() && j[i] > 0.0) {
                return Err(format!(
                    "J[{k}] (from m[{k}], m0[{k}], l[{k}], l0[{k}]) = {} is invalid: the moment \
                     of inertia must be positive and finite",
                    Num(j[i])
                ));
            }
            if !h[i].is_finite() {
                return Err(format!(
                    "h[{k}] (from m[{k}], m0[{k}], l[{k}], l0[{k}], g) = {} is invalid: the \
                     gravity coefficient must be finite",
                    Num(h[i])
                ));
            }
        }
        Ok(())
    }

    /// The chain with its per-run constants (`h`, `J`) computed once.
    pub fn prepare(self) -> Chain {
        Chain {
            h: self.h(),
            j: self.inertia(),
            p: self,
        }
    }
}

/// The sinusoidal disturbance `d_i(t) = amp_i sin(omega_i t + phase_i)` of each joint.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainDisturbance {
    pub amp: Vec<f64>,
    pub omega: Vec<f64>,
    pub phase: Vec<f64>,
}

impl ChainDisturbance {
    /// The paper's disturbance of joint `((i − 1) mod 3) + 1` on joint `i`.
    pub fn table_one(n: usize) -> Self {
        let d = Disturbance::default();
        ChainDisturbance {
            amp: cycle(&d.amp, n),
            omega: cycle(&d.omega, n),
            phase: cycle(&d.phase, n),
        }
    }

    /// `d_i(t)` of joint `i` (0-based), N·m, as the plant evaluates it.
    #[inline]
    pub fn eval(&self, i: usize, t: f64) -> f64 {
        self.amp[i] * (self.omega[i] * t + self.phase[i]).sin()
    }

    /// Set `dist_amp[i]`, `dist_omega[i]` or `dist_phase[i]` by its FMU name; false when this
    /// chain has no such variable.
    pub fn set_by_name(&mut self, name: &str, value: f64) -> bool {
        let Some((base, rest)) = name.split_once('[') else {
            return false;
        };
        let v = match base {
            "dist_amp" => &mut self.amp,
            "dist_omega" => &mut self.omega,
            "dist_phase" => &mut self.phase,
            _ => return false,
        };
        match rest
            .strip_suffix(']')
            .and_then(|i| i.parse::<usize>().ok())
            .filter(|&i| i >= 1)
            .and_then(|i| v.get_mut(i - 1))
        {
            Some(x) => {
                *x = value;
                true
            }
            None => false,
        }
    }

    /// The disturbance of a chain of 3 as the plant's; `None` for another `n`.
    pub fn to_plant(&self) -> Option<Disturbance> {
        if self.amp.len() != 3 {
            return None;
        }
        let a3 = |v: &[f64]| [v[0], v[1], v[2]];
        Some(Disturbance {
            amp: a3(&self.amp),
            omega: a3(&self.omega),
            phase: a3(&self.phase),
        })
    }

    /// Every value finite, named as the FMU names it (`"dist_amp[1]"`, ...).
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("dist_amp", &self.amp),
            ("dist_omega", &self.omega),
            ("dist_phase", &self.phase),
        ] {
            for (i, x) in v.iter().enumerate() {
                Check::Finite.check(&format!("{name}[{}]", i + 1), *x)?;
            }
        }
        Ok(())
    }
}

/// A validated chain with `h` and `J` computed: the model the FMU, the tests and the
/// certificate evaluate. Nothing here allocates except the certificate's derivatives
/// ([`Chain::gravity_jacobian`], [`Chain::gravity_hessian`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    p: ChainParams,
    h: Vec<f64>,
    j: Vec<f64>,
}

impl Chain {
    pub fn params(&self) -> &ChainParams {
        &self.p
    }

    pub fn n(&self) -> usize {
        self.p.n()
    }

    /// `J_i`, kg·m²: `M = diag J` (constant, Property 1).
    pub fn inertia(&self) -> &[f64] {
        &self.j
    }

    fn geometry(&self, j: usize, a: (f64, f64), b: (f64, f64)) -> SpringGeometry {
        SpringGeometry::new(self.p.x_s[j], self.p.l_s1[j], self.p.l_s2[j], a, b)
    }

    /// Potential energy `U(q)`, J: the gravity terms in order, then the springs in order
    /// (the plant's order of summation).
    pub fn potential(&self, q: &[f64]) -> f64 {
        let n = self.n();
        let mut u = self.h[0] * q[0].cos();
        for (h, qi) in self.h.iter().zip(q).take(n).skip(1) {
            u += h * qi.cos();
        }
        let mut prev = q[0].sin_cos();
        for j in 0..n - 1 {
            let next = q[j + 1].sin_cos();
            u += spring_energy(self.p.k_s[j], self.p.l_s0[j], &self.geometry(j, prev, next));
            prev = next;
        }
        u
    }

    /// Kinetic energy `Σ J_i θ̇_i²/2`, J.
    pub fn kinetic_energy(&self, qdot: &[f64]) -> f64 {
        (0..self.n())
            .map(|i| 0.5 * self.j[i] * qdot[i] * qdot[i])
            .sum()
    }

    /// Total mechanical energy `E = Σ J_i θ̇_i²/2 + U(q)`, J.
    pub fn energy(&self, q: &[f64], qdot: &[f64]) -> f64 {
        self.kinetic_energy(qdot) + self.potential(q)
    }

    /// `g(q) = ∂U/∂q` into `out` (length `n`), N·m, analytic; no allocation. Each spring
    /// adds its gradient to its two pendulums after their gravity term, left spring first.
    pub fn gravity_into(&self, q: &[f64], out: &mut [f64]) {
        let mut prev = (0.0, 0.0);
        for i in 0..self.n() {
            let sc = q[i].sin_cos();
            out[i] = -self.h[i] * sc.0;
            if i > 0 {
                let j = i - 1;
                let gs =
                    spring_gradient(self.p.k_s[j], self.p.l_s0[j], &self.geometry(j, prev, sc));
                out[j] += gs[0];
                out[i] += gs[1];
            }
            prev = sc;
        }
    }

    /// `g(q)` as a new vector.
    pub fn gravity(&self, q: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.n()];
        self.gravity_into(q, &mut g);
        g
    }

    fn all_geometry(&self, q: &[f64]) -> (Vec<(f64, f64)>, Vec<SpringGeometry>) {
        let sc: Vec<(f64, f64)> = q.iter().map(|x| x.sin_cos()).collect();
        let springs = (0..self.n() - 1)
            .map(|j| self.geometry(j, sc[j], sc[j + 1]))
            .collect();
        (sc, springs)
    }

    /// `G(q) = ∂g/∂q` (symmetric, tridiagonal), N·m/rad, row-major `n × n` into `out`.
    /// Summed in the plant's order: the gravity diagonal, then for each entry `(a, b)` of a
    /// spring's 2×2 Hessian, the springs in order.
    pub fn gravity_jacobian_into(&self, q: &[f64], out: &mut [f64]) {
        let n = self.n();
        let (sc, springs) = self.all_geometry(q);
        let hs: Vec<[[f64; 2]; 2]> = springs
            .iter()
            .enumerate()
            .map(|(j, s)| spring_hessian(self.p.k_s[j], self.p.l_s0[j], s))
            .collect();
        out[..n * n].fill(0.0);
        for i in 0..n {
            out[i * n + i] = -self.h[i] * sc[i].1;
        }
        for a in 0..2 {
            for b in 0..2 {
                for (j, hj) in hs.iter().enumerate() {
                    out[(j + a) * n + j + b] += hj[a][b];
                }
            }
        }
    }

    /// `G(q)` as rows.
    pub fn gravity_jacobian(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let n = self.n();
        let mut flat = vec![0.0; n * n];
        self.gravity_jacobian_into(q, &mut flat);
        flat.chunks(n).map(<[f64]>::to_vec).collect()
    }

    /// `T[i][j][k] = ∂²g_i/∂q_j∂q_k` (fully symmetric), N·m/rad², `n³` entries, index
    /// `(i n + j) n + k`, into `out`; in the plant's order of summation.
    pub fn gravity_hessian_into(&self, q: &[f64], out: &mut [f64]) {
        let n = self.n();
        let (sc, springs) = self.all_geometry(q);
        let ts: Vec<[[[f64; 2]; 2]; 2]> = springs
            .iter()
            .enumerate()
            .map(|(j, s)| spring_third(self.p.k_s[j], self.p.l_s0[j], s))
            .collect();
        out[..n * n * n].fill(0.0);
        for i in 0..n {
            out[(i * n + i) * n + i] = self.h[i] * sc[i].0;
        }
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    for (j, tj) in ts.iter().enumerate() {
                        out[((j + a) * n + j + b) * n + j + c] += tj[a][b][c];
                    }
                }
            }
        }
    }

    /// The first-order ODE `dx = f(t, x)`, `x = [θ_1..θ_n, θ̇_1..θ̇_n]`, with `u` and `d_ext`
    /// held and the disturbance in continuous time; no allocation (`g` is computed into the
    /// second half of `dx` first). The one right-hand side of every `PendulumChain_n*` FMU.
    #[inline]
    pub fn derivative(
        &self,
        dist: &ChainDisturbance,
        u: &[f64],
        d_ext: &[f64],
        t: f64,
        x: &[f64],
        dx: &mut [f64],
    ) {
        let n = self.n();
        let (q, qdot) = x.split_at(n);
        let (dq, dqdot) = dx.split_at_mut(n);
        self.gravity_into(q, dqdot);
        for i in 0..n {
            dq[i] = qdot[i];
            let g = dqdot[i];
            dqdot[i] = (u[i] + dist.eval(i, t) + d_ext[i] - self.p.d[i] * qdot[i] - g) / self.j[i];
        }
    }
}
