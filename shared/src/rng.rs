//! The project's seeded random numbers: SplitMix64 for bits, Box-Muller (with `libm`, so the same
//! bits on every platform) for normal draws, and [`derive_seed`] to give every sub-stream (an
//! update, an episode, a query) a seed of its own. Everything random anywhere (a scene's resets
//! and disturbances, network initialisation, minibatches, the GP's restarts, the GA) is drawn
//! from here, so one seed fixes a whole run on every platform.

/// A seeded generator; the same seed gives the same sequence everywhere.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    state: u64,
    /// A second normal draw kept from the last Box-Muller pair.
    spare: Option<u64>,
}

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Rng {
            state: seed,
            spare: None,
        }
    }

    /// 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`, 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// A standard normal draw.
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(bits) = self.spare.take() {
            return f64::from_bits(bits);
        }
        // 1 - unit() is in (0, 1]: the log is finite.
        let r = libm::sqrt(-2.0 * libm::log(1.0 - self.unit()));
        let t = 2.0 * core::f64::consts::PI * self.unit();
        self.spare = Some((r * libm::sin(t)).to_bits());
        r * libm::cos(t)
    }

    /// A normal draw with mean `mean` and standard deviation `sigma`.
    pub fn normal(&mut self, mean: f64, sigma: f64) -> f64 {
        mean + sigma * self.standard_normal()
    }

    /// An independent generator for a sub-stream (e.g. one per episode), derived from this one.
    pub fn fork(&mut self) -> Rng {
        Rng::new(self.next_u64())
    }
}

/// Mixes a seed with an update index and a stream index into a new seed (the SplitMix64
/// finaliser): independent streams from one run seed, without drawing from a shared generator.
pub fn derive_seed(seed: u64, update: u64, stream: u64) -> u64 {
    let mut z = seed
        ^ update.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use std::vec::Vec;

    use super::*;

    #[test]
    fn normal_draws_have_the_right_moments() {
        let mut r = Rng::new(3);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal(1.0, 2.0)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!((mean - 1.0).abs() < 0.02, "{mean}");
        assert!((var - 4.0).abs() < 0.06, "{var}");
    }

    #[test]
    fn same_seed_same_sequence() {
        let (mut a, mut b) = (Rng::new(9), Rng::new(9));
        for _ in 0..100 {
            assert_eq!(a.normal(0.0, 1.0).to_bits(), b.normal(0.0, 1.0).to_bits());
        }
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
    }

    #[test]
    fn derived_seeds_are_pinned_and_differ_by_stream() {
        // Pinned: every run's bits depend on these values.
        assert_eq!(derive_seed(0, 0, 0), 0);
        assert_eq!(derive_seed(7, 1, 2), derive_seed(7, 1, 2));
        assert_ne!(derive_seed(7, 1, 2), derive_seed(7, 2, 1));
        assert_ne!(derive_seed(7, 1, 2), derive_seed(8, 1, 2));
    }
}
