//! The plant's constants of Properties 1 and 2: `λ{M}`, `λ{D}`, and `k_g1` (7), `k_g2` (8) as
//! maxima over a box `|q_i| ≤ R` of the analytic first and second derivatives of `g`.
//!
//! Method (reproducible, no randomness): every unique entry of `G = ∂g/∂q` (6 of them) and of
//! `∂²g/∂q∂q` (10) is sampled on the same dense grid of the box; from the best few grid points
//! of each entry a compass (pattern) search, projected onto the box, climbs `|entry|` until
//! its step is below 1e-10 rad. Each entry is smooth wherever it is non-zero, so the climb
//! converges to a local maximum, and it only ever accepts improvements, so the result is never
//! below the grid's best sample. The maximum over entries is taken last (maximising the
//! non-smooth `max_ij |G_ij|` directly would stall on the ridges where two entries tie).
//!
//! A box with `R ≥ π` is the whole torus (the functions are 2π-periodic): "global" in the
//! sense of the paper's (5), "for all q".

use certificate_conditions::PlantConstants;
use fmu_plant::physics::PlantParams;
use std::f64::consts::PI;

/// Number of generalised coordinates, the paper's `n`.
pub const N: usize = 3;

/// How densely the box is sampled before refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridOptions {
    /// Grid points per axis (the grid includes both ends of `[−R, R]`).
    pub points: usize,
    /// Grid points per entry from which the local search starts.
    pub starts: usize,
}

impl Default for GridOptions {
    /// 41 points per axis: a spacing of 0.157 rad over the torus. The narrowest feature is
    /// the nearly compressed spring (length ≥ 0.2 m with Table I), about 0.5 rad wide in each
    /// angle, so every peak has several grid points on its slopes; the random-search test
    /// checks it.
    fn default() -> Self {
        GridOptions {
            points: 41,
            starts: 4,
        }
    }
}

impl GridOptions {
    /// 31 points per axis (0.21 rad over the torus): for Table I it finds the same maxima
    /// as 41 and 61 points to 1e-12 in a fifth of the time; for the many plants of a sweep
    /// (`rise-cosim sweep --certificate`), where each run's plant gets its own bounds.
    pub fn coarse() -> Self {
        GridOptions {
            points: 31,
            starts: 4,
        }
    }
}

/// Where a maximum of `|entry|` was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Extremum {
    /// The maximum of `|∂g_i/∂q_j|` (or `|∂²g_i/∂q_j∂q_k|`), before the factor `n` (or `n²`).
    pub value: f64,
    /// The maximising configuration.
    pub q: [f64; 3],
    /// The entry's indices, 0-based (`[i, j]` or `[i, j, k]`).
    pub index: Vec<usize>,
    /// The largest grid sample, for the record (`value ≥ grid_value`).
    pub grid_value: f64,
}

/// The unique entries (i ≤ j) of the symmetric Jacobian `G`.
const G_ENTRIES: [[usize; 2]; 6] = [[0, 0], [0, 1], [0, 2], [1, 1], [1, 2], [2, 2]];
/// The unique entries (i ≤ j ≤ k) of the symmetric tensor `∂²g/∂q∂q`.
const T_ENTRIES: [[usize; 3]; 10] = [
    [0, 0, 0],
    [0, 0, 1],
    [0, 0, 2],
    [0, 1, 1],
    [0, 1, 2],
    [0, 2, 2],
    [1, 1, 1],
    [1, 1, 2],
    [1, 2, 2],
    [2, 2, 2],
];

fn g_entries(p: &PlantParams, q: &[f64; 3]) -> [f64; 6] {
    let g = p.gravity_jacobian(q);
    G_ENTRIES.map(|[i, j]| g[i][j])
}

fn t_entries(p: &PlantParams, q: &[f64; 3]) -> [f64; 10] {
    let t = p.gravity_hessian(q);
    T_ENTRIES.map(|[i, j, k]| t[i][j][k])
}

/// Grid-and-refine maximum of `max_e |f(q)[e]|` over `|q_i| ≤ r`.
fn maximise<const E: usize>(
    f: impl Fn(&[f64; 3]) -> [f64; E],
    r: f64,
    opts: GridOptions,
) -> (f64, [f64; 3], usize, f64) {
    let r = r.clamp(0.0, PI);
    let n = if r == 0.0 { 1 } else { opts.points.max(2) };
    let starts = opts.starts.max(1);
    let coord = |i: usize| {
        if n == 1 {
            0.0
        } else {
            -r + 2.0 * r * i as f64 / (n - 1) as f64
        }
    };
    // Best `starts` samples per entry, kept sorted by decreasing |value|.
    let mut best: Vec<Vec<(f64, [f64; 3])>> = vec![Vec::with_capacity(starts + 1); E];
    for a in 0..n {
        for b in 0..n {
            for c in 0..n {
                let q = [coord(a), coord(b), coord(c)];
                let v = f(&q);
                for e in 0..E {
                    let list = &mut best[e];
                    let x = v[e].abs();
                    if list.len() < starts || x > list[list.len() - 1].0 {
                        let pos = list.partition_point(|&(y, _)| y >= x);
                        list.insert(pos, (x, q));
                        list.truncate(starts);
                    }
                }
            }
        }
    }
    let grid_value = best
        .iter()
        .filter_map(|l| l.first().map(|x| x.0))
        .fold(0.0, f64::max);
    let spacing = if n == 1 {
        0.0
    } else {
        2.0 * r / (n - 1) as f64
    };
    let mut out = (0.0, [0.0; 3], 0usize, grid_value);
    for (e, list) in best.iter().enumerate() {
        for &(v0, q0) in list {
            let (v, q) = climb(|q| f(q)[e].abs(), q0, v0, spacing, r);
            if v > out.0 {
                out = (v, q, e, grid_value);
            }
        }
    }
    out
}

/// Compass search for a local maximum of `h` in the box, from `q` with value `v`.
fn climb(
    h: impl Fn(&[f64; 3]) -> f64,
    mut q: [f64; 3],
    mut v: f64,
    step0: f64,
    r: f64,
) -> (f64, [f64; 3]) {
    let mut step = step0;
    let mut evals = 0;
    while step > 1e-10 && evals < 20_000 {
        let mut improved = false;
        for k in 0..3 {
            for dir in [1.0, -1.0] {
                let mut t = q;
                t[k] = (t[k] + dir * step).clamp(-r, r);
                let w = h(&t);
                evals += 1;
                if w > v {
                    v = w;
                    q = t;
                    improved = true;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    (v, q)
}

/// `max_{i,j,|q|≤R} |∂g_i/∂q_j|`, before the factor `n` of (7).
pub fn max_jacobian_entry(p: &PlantParams, r: f64, opts: GridOptions) -> Extremum {
    let (value, q, e, grid_value) = maximise(|q| g_entries(p, q), r, opts);
    Extremum {
        value,
        q,
        index: G_ENTRIES[e].to_vec(),
        grid_value,
    }
}

/// `max_{i,j,k,|q|≤R} |∂²g_i/∂q_j∂q_k|`, before the factor `n²` of (8).
pub fn max_hessian_entry(p: &PlantParams, r: f64, opts: GridOptions) -> Extremum {
    let (value, q, e, grid_value) = maximise(|q| t_entries(p, q), r, opts);
    Extremum {
        value,
        q,
        index: T_ENTRIES[e].to_vec(),
        grid_value,
    }
}

/// The plant's constants for the certificate, over the box `|q_i| ≤ q_box`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantBounds {
    /// `J_i`: `M = diag J` (Property 1).
    pub inertia: [f64; 3],
    /// `D_i`: `D = diag D_i`.
    pub friction: [f64; 3],
    pub lambda_min_m: f64,
    pub lambda_max_m: f64,
    pub lambda_min_d: f64,
    pub lambda_max_d: f64,
    /// Half-width of the box the `k_g` hold in (π: the whole torus).
    pub q_box: f64,
    pub g1: Extremum,
    pub g2: Extremum,
    /// `n · max |∂g_i/∂q_j|`, (7).
    pub k_g1: f64,
    /// `n² · max |∂²g_i/∂q_j∂q_k|`, (8).
    pub k_g2: f64,
}

fn min3(x: &[f64; 3]) -> f64 {
    x.iter().copied().fold(f64::INFINITY, f64::min)
}
fn max3(x: &[f64; 3]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

impl PlantBounds {
    /// `M` and `D` are diagonal for this plant, so their eigenvalues are their diagonals.
    pub fn new(p: &PlantParams, q_box: f64, opts: GridOptions) -> Self {
        let q_box = q_box.clamp(0.0, PI);
        let inertia = p.inertia();
        let g1 = max_jacobian_entry(p, q_box, opts);
        let g2 = max_hessian_entry(p, q_box, opts);
        PlantBounds {
            inertia,
            friction: p.d,
            lambda_min_m: min3(&inertia),
            lambda_max_m: max3(&inertia),
            lambda_min_d: min3(&p.d),
            lambda_max_d: max3(&p.d),
            q_box,
            k_g1: N as f64 * g1.value,
            k_g2: (N * N) as f64 * g2.value,
            g1,
            g2,
        }
    }
    /// The constants the conditions need.
    pub fn constants(&self) -> PlantConstants {
        PlantConstants {
            inertia: self.inertia,
            friction: self.friction,
            k_g1: self.k_g1,
            k_g2: self.k_g2,
        }
    }
}

/// The half-width `R` of the box over which `k_g1(R) = target` (bisection; `k_g1` grows with
/// `R`). `None` when even `q = 0` exceeds the target; `Some(π)` when the whole torus stays
/// below it.
pub fn box_for_k_g1(p: &PlantParams, target: f64, opts: GridOptions) -> Option<f64> {
    let k = |r: f64| N as f64 * max_jacobian_entry(p, r, opts).value;
    if k(0.0) > target {
        return None;
    }
    if k(PI) <= target {
        return Some(PI);
    }
    let (mut lo, mut hi) = (0.0, PI);
    while hi - lo > 1e-6 {
        let mid = 0.5 * (lo + hi);
        if k(mid) <= target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// As [`box_for_k_g1`] for `k_g2`.
pub fn box_for_k_g2(p: &PlantParams, target: f64, opts: GridOptions) -> Option<f64> {
    let k = |r: f64| (N * N) as f64 * max_hessian_entry(p, r, opts).value;
    if k(0.0) > target {
        return None;
    }
    if k(PI) <= target {
        return Some(PI);
    }
    let (mut lo, mut hi) = (0.0, PI);
    while hi - lo > 1e-6 {
        let mid = 0.5 * (lo + hi);
        if k(mid) <= target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}
