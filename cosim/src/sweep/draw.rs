//! Keyed random draws: the value of a sampled variable depends only on (seed, sample,
//! variable name), never on the order runs are made in, the number of workers, the shard or
//! the machine.
//!
//! Each draw seeds its own ChaCha8 generator ([`rand_chacha::ChaCha8Rng`], portable and
//! reproducible by its specification) with the SHA-256 digest of a version tag, the seed,
//! the sample index and the variable's name (lengths included, so no two keys share a
//! byte string), then takes one value from the distribution (`rand_distr`). SHA-256 rather
//! than std's hasher: std's `DefaultHasher` may change between Rust releases.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Normal, Uniform};
use sha2::{Digest, Sha256};

use super::spec::Distribution;

/// The generator of one draw.
pub fn keyed_rng(seed: u64, sample: u64, name: &str) -> ChaCha8Rng {
    let mut h = Sha256::new();
    h.update(b"cosim.sweep.draw.v1\0");
    h.update(seed.to_le_bytes());
    h.update(sample.to_le_bytes());
    h.update((name.len() as u64).to_le_bytes());
    h.update(name.as_bytes());
    ChaCha8Rng::from_seed(h.finalize().into())
}

/// The value of variable `name` in sample `sample`; `nominal` is the value the run would
/// otherwise use (the base of `scale`).
pub fn draw(seed: u64, sample: u64, name: &str, distribution: &Distribution, nominal: f64) -> f64 {
    let mut rng = keyed_rng(seed, sample, name);
    match *distribution {
        Distribution::Uniform { low, high } => uniform(low, high, &mut rng),
        Distribution::Normal { mean, sd } => match Normal::new(mean, sd) {
            Ok(n) => n.sample(&mut rng),
            // Refused when the spec was read (sd < 0 or not finite); unreachable.
            Err(_) => f64::NAN,
        },
        Distribution::Scale { low, high } => nominal * uniform(low, high, &mut rng),
    }
}

fn uniform(low: f64, high: f64, rng: &mut ChaCha8Rng) -> f64 {
    match Uniform::new(low, high) {
        Ok(u) => u.sample(rng),
        // Refused when the spec was read (low ≥ high); unreachable.
        Err(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_draw_depends_only_on_its_key() {
        let u = Distribution::Uniform {
            low: 0.5,
            high: 1.5,
        };
        let a = draw(7, 3, "plant.m[1]", &u, 0.0);
        assert_eq!(a.to_bits(), draw(7, 3, "plant.m[1]", &u, 0.0).to_bits());
        assert!((0.5..1.5).contains(&a));
        assert_ne!(a, draw(8, 3, "plant.m[1]", &u, 0.0));
        assert_ne!(a, draw(7, 4, "plant.m[1]", &u, 0.0));
        assert_ne!(a, draw(7, 3, "plant.m[2]", &u, 0.0));
        // scale is the nominal value times the same uniform draw.
        let s = Distribution::Scale {
            low: 0.5,
            high: 1.5,
        };
        assert_eq!(draw(7, 3, "plant.m[1]", &s, 2.0), 2.0 * a);
    }

    #[test]
    fn normal_draws_have_their_moments() {
        let n = Distribution::Normal {
            mean: 20.0,
            sd: 2.0,
        };
        let xs: Vec<f64> = (0..20_000)
            .map(|s| draw(1, s, "plant.k_L", &n, 0.0))
            .collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!((mean - 20.0).abs() < 0.05, "{mean}");
        assert!((var.sqrt() - 2.0).abs() < 0.05, "{}", var.sqrt());
    }
}
