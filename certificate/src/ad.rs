//! Forward-mode automatic differentiation with nested dual numbers, and the potential `U(q)`
//! of Section IV written a second time, generically, exactly as the paper prints it
//! (`L11`, `L12`, `L21`, `L22`).
//!
//! Why a second implementation: the plant's analytic `g`, `G` and `∂G/∂q`
//! ([`fmu_plant::physics::PlantParams::gravity_hessian`]) are derived by hand through the
//! spring geometry. Differentiating the paper's own formula mechanically, with no hand
//! algebra in between, is an independent check of all three (the tests compare them), and a
//! check that the plant's vector form is the paper's `U`. `Dual<Dual<Dual<f64>>>` seeded with
//! three unit directions gives one third partial derivative per evaluation: exact to rounding,
//! unlike a difference quotient, but ~100× slower than the analytic tensor, so the
//! maximisations use the analytic one.

use fmu_plant::physics::PlantParams;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The operations the potential needs.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    fn constant(x: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn sqrt(self) -> Self;
}

impl Scalar for f64 {
    fn constant(x: f64) -> Self {
        x
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// `re + eps·ε` with `ε² = 0`; nesting (`Dual<Dual<f64>>`, ...) gives higher derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T> {
    pub re: T,
    pub eps: T,
}

impl<T: Scalar> Dual<T> {
    /// A variable with value `re` moving with speed `eps` along the infinitesimal.
    pub fn new(re: T, eps: T) -> Self {
        Dual { re, eps }
    }
}

impl<T: Scalar> Add for Dual<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual::new(self.re + o.re, self.eps + o.eps)
    }
}
impl<T: Scalar> Sub for Dual<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Dual::new(self.re - o.re, self.eps - o.eps)
    }
}
impl<T: Scalar> Mul for Dual<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Dual::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}
impl<T: Scalar> Div for Dual<T> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = T::constant(1.0) / o.re;
        Dual::new(
            self.re * inv,
            (self.eps * o.re - self.re * o.eps) * inv * inv,
        )
    }
}
impl<T: Scalar> Neg for Dual<T> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual::new(-self.re, -self.eps)
    }
}

impl<T: Scalar> Scalar for Dual<T> {
    fn constant(x: f64) -> Self {
        Dual::new(T::constant(x), T::constant(0.0))
    }
    fn sin(self) -> Self {
        Dual::new(self.re.sin(), self.eps * self.re.cos())
    }
    fn cos(self) -> Self {
        Dual::new(self.re.cos(), -(self.eps * self.re.sin()))
    }
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Dual::new(r, self.eps / (T::constant(2.0) * r))
    }
}

/// `U(q)` as printed in Section IV, for any scalar type.
pub fn potential<T: Scalar>(p: &PlantParams, q: [T; 3]) -> T {
    let c = T::constant;
    let h = p.h();
    let (s1, s2, s3) = (q[0].sin(), q[1].sin(), q[2].sin());
    let (c1, c2, c3) = (q[0].cos(), q[1].cos(), q[2].cos());
    let sq = |x: T| x * x;
    let l11 = sq(c(p.x_l) - c(p.l_l1) * s1 + c(p.l_l2) * s2);
    let l12 = sq(c(p.l_l1) * c1 - c(p.l_l2) * c2);
    let l21 = sq(c(p.x_r) - c(p.l_r2) * s2 + c(p.l_r3) * s3);
    let l22 = sq(c(p.l_r3) * c3 - c(p.l_r2) * c2);
    c(h[0]) * c1
        + c(h[1]) * c2
        + c(h[2]) * c3
        + c(p.k_l / 2.0) * sq((l11 + l12).sqrt() - c(p.l_l0))
        + c(p.k_r / 2.0) * sq((l21 + l22).sqrt() - c(p.l_r0))
}

fn unit(k: usize, j: usize) -> f64 {
    if k == j { 1.0 } else { 0.0 }
}

/// `g(q) = ∂U/∂q` by one-level duals.
pub fn gradient(p: &PlantParams, q: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| potential(p, std::array::from_fn(|k| Dual::new(q[k], unit(k, j)))).eps)
}

/// `G(q) = ∂²U/∂q²` by two-level duals.
pub fn hessian(p: &PlantParams, q: &[f64; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let x = std::array::from_fn(|k| {
                Dual::new(Dual::new(q[k], unit(k, j)), Dual::new(unit(k, i), 0.0))
            });
            potential(p, x).eps.eps
        })
    })
}

/// `∂³U/∂q_i∂q_j∂q_k` by three-level duals (one evaluation per entry).
pub fn third(p: &PlantParams, q: &[f64; 3]) -> [[[f64; 3]; 3]; 3] {
    let entry = |i: usize, j: usize, l: usize| {
        let x: [Dual<Dual<Dual<f64>>>; 3] = std::array::from_fn(|k| {
            // ((q_k + δ_kl ε1) + δ_kj ε2) + δ_ki ε3: the ε1ε2ε3 coefficient is the entry.
            let inner = Dual::new(Dual::new(q[k], unit(k, l)), Dual::new(unit(k, j), 0.0));
            let e3 = Dual::new(Dual::new(unit(k, i), 0.0), Dual::new(0.0, 0.0));
            Dual::new(inner, e3)
        });
        potential(p, x).eps.eps.eps
    };
    std::array::from_fn(|i| std::array::from_fn(|j| std::array::from_fn(|l| entry(i, j, l))))
}
