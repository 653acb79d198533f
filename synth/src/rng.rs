//! A small, stable, seeded random number generator (SplitMix64).
//!
//! The synthetic data must be byte-identical across platforms, thread counts and dependency
//! upgrades, so the generator is implemented here (SplitMix64, Steele et al. 2014) instead of
//! depending on a crate whose stream may change between versions. Streams for independent
//! parts of a session are derived with [`SynthRng::derive`], so adding draws to one part never
//! shifts another.

/// A SplitMix64 generator.
#[derive(Debug, Clone)]
pub struct SynthRng {
    state: u64,
}

pub use ardet_core::hash::mix64;

impl SynthRng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SynthRng {
            state: mix64(seed ^ 0x5EED_A7DE_75E7_0001),
        }
    }

    /// An independent generator for the named sub-stream `stream` of `seed`.
    pub fn derive(seed: u64, stream: u64) -> Self {
        SynthRng::new(mix64(
            seed.wrapping_add(mix64(stream.wrapping_add(0x9E37_79B9_7F4A_7C15))),
        ))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.state)
    }

    /// Uniform in `[0, 1)` with 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in `[0, n)` (`0` when `n == 0`).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            return 0;
        }
        ((self.next_u64() >> 11) % n as u64) as usize
    }

    /// Uniform integer in `[lo, hi]`.
    pub fn int_in(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.below(hi.saturating_sub(lo) + 1)
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    /// Standard normal (Box–Muller, one value per call).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Normal with mean `mean` and standard deviation `sd`, truncated to `mean ± 2 sd`.
    pub fn normal_clamped(&mut self, mean: f64, sd: f64) -> f64 {
        mean + sd * self.normal().clamp(-2.0, 2.0)
    }

    /// An index drawn with probability proportional to `weights` (all ≥ 0, some > 0).
    pub fn weighted(&mut self, weights: &[f64]) -> usize {
        let total: f64 = weights.iter().sum();
        let mut x = self.uniform() * total;
        for (i, w) in weights.iter().enumerate() {
            if x < *w {
                return i;
            }
            x -= w;
        }
        weights.len().saturating_sub(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_is_stable_and_seed_dependent() {
        let a: Vec<u64> = (0..3)
            .map({
                let mut r = SynthRng::new(7);
                move |_| r.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..3)
            .map({
                let mut r = SynthRng::new(7);
                move |_| r.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(SynthRng::new(8).next_u64(), a[0]);
        assert_ne!(
            SynthRng::derive(7, 1).next_u64(),
            SynthRng::derive(7, 2).next_u64()
        );
    }

    #[test]
    fn moments_are_right() {
        let mut r = SynthRng::new(1);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
        let u: f64 = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        assert!((u - 0.5).abs() < 0.01);
        assert!((0..1000).all(|_| r.below(3) < 3));
        assert_eq!(r.below(0), 0);
    }
}
