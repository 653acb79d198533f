//! A counter-based random stream: every draw is a pure function of its key
//! `(session_seed, frame_index, subject, purpose)` and its position in the stream, so results
//! never depend on call order, threads, or which other objects are in view.
//!
//! The mixer is SplitMix64's finaliser (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014), used both to hash the key into a starting state and to turn the
//! Weyl sequence `state += γ` into outputs.

/// SplitMix64's increment γ (the golden ratio in 64-bit fixed point).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Frame index used for draws that must not depend on the frame (per-object, per-side facts).
pub(crate) const NO_FRAME: u64 = u64::MAX;

/// Subjects above this value are background false-positive slots, not objects.
const BACKGROUND_SUBJECT: u64 = 1 << 32;

pub(crate) use ardet_core::hash::mix64;

/// What a stream is used for; part of its key, so that independent decisions use independent
/// draws and changing one parameter never shifts another decision's random numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub(crate) enum Purpose {
    /// Whether a visible object is detected.
    Detect = 1,
    /// Which label a detected object gets.
    Label = 2,
    /// Box jitter of a detected object.
    Jitter = 3,
    /// Score of a detected object.
    Score = 4,
    /// Whether one side of an object is confused, and into what (keyed with [`NO_FRAME`]).
    Side = 5,
    /// The per-object angular offset of the sector boundaries (keyed with [`NO_FRAME`]).
    SectorOffset = 6,
    /// A false positive anchored to an object's box.
    AnchoredFalsePositive = 7,
    /// How many background false positives a frame has.
    BackgroundCount = 8,
    /// One background false-positive slot.
    BackgroundFalsePositive = 9,
}

/// The subject of a stream: an object id, or a background false-positive slot.
pub(crate) fn object_subject(object_id: u32) -> u64 {
    u64::from(object_id)
}

/// The subject of background false-positive slot `slot` (never equal to an object subject).
pub(crate) fn background_subject(slot: u32) -> u64 {
    BACKGROUND_SUBJECT | u64::from(slot)
}

/// A SplitMix64 stream whose starting state is a hash of its key.
#[derive(Debug, Clone)]
pub(crate) struct Stream {
    state: u64,
}

impl Stream {
    /// The stream keyed by `(session_seed, frame_index, subject, purpose)`.
    pub(crate) fn new(session_seed: u64, frame_index: u64, subject: u64, purpose: Purpose) -> Self {
        let mut h = 0x243F_6A88_85A3_08D3_u64; // π's fractional bits: any odd constant works
        for key in [session_seed, frame_index, subject, purpose as u64] {
            h = mix64(h ^ mix64(key.wrapping_add(GAMMA)));
        }
        Stream { state: h }
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix64(self.state)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform index in `0..n` (`0` when `n == 0`); the modulo bias is below 2⁻³² for the
    /// list lengths used here.
    pub(crate) fn index(&mut self, n: usize) -> usize {
        if n == 0 {
            return 0;
        }
        (self.next_u64() % n as u64) as usize
    }

    /// Standard normal by Box–Muller (one of the pair; the other is discarded so that each call
    /// consumes exactly two draws).
    pub(crate) fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]: ln is finite
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Poisson(`mean`) by Knuth's product method, capped at `max` (so the loop is bounded
    /// whatever the mean). `mean` must be finite and ≥ 0.
    pub(crate) fn poisson(&mut self, mean: f64, max: u32) -> u32 {
        let limit = (-mean).exp();
        let mut product = self.uniform();
        let mut k = 0;
        while product > limit && k < max {
            k += 1;
            product *= self.uniform();
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix64_matches_splitmix64_reference() {
        // SplitMix64 seeded with 0 yields mix64(γ) first: 0xE220A8397B1DCDAF (reference
        // output of Vigna's splitmix64.c with x = 0).
        assert_eq!(mix64(GAMMA), 0xE220_A839_7B1D_CDAF);
        let mut s = Stream { state: 0 };
        assert_eq!(s.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(s.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn streams_are_pure_functions_of_their_key() {
        let a: Vec<u64> = {
            let mut s = Stream::new(7, 3, 11, Purpose::Detect);
            (0..4).map(|_| s.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut s = Stream::new(7, 3, 11, Purpose::Detect);
            (0..4).map(|_| s.next_u64()).collect()
        };
        assert_eq!(a, b);
        for other in [
            Stream::new(8, 3, 11, Purpose::Detect),
            Stream::new(7, 4, 11, Purpose::Detect),
            Stream::new(7, 3, 12, Purpose::Detect),
            Stream::new(7, 3, 11, Purpose::Label),
        ] {
            let mut other = other;
            assert_ne!(other.next_u64(), a[0]);
        }
        assert_ne!(object_subject(5), background_subject(5));
    }

    #[test]
    fn uniform_normal_and_poisson_have_the_right_moments() {
        let mut s = Stream::new(1, 2, 3, Purpose::Score);
        let n = 20_000;
        let (mut sum_u, mut sum_z, mut sum_z2, mut sum_k) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = s.uniform();
            assert!((0.0..1.0).contains(&u));
            sum_u += u;
            let z = s.normal();
            assert!(z.is_finite());
            sum_z += z;
            sum_z2 += z * z;
            sum_k += f64::from(s.poisson(2.5, 100));
        }
        let n = n as f64;
        // Fixed seed: the tolerances are 5+ standard errors wide and the values are fixed.
        assert!((sum_u / n - 0.5).abs() < 0.01);
        assert!((sum_z / n).abs() < 0.04);
        assert!((sum_z2 / n - 1.0).abs() < 0.05);
        assert!((sum_k / n - 2.5).abs() < 0.06);
        assert_eq!(s.poisson(1e9, 7), 7);
        assert_eq!(s.poisson(0.0, 7), 0);
        assert_eq!(s.index(0), 0);
        assert!(s.index(3) < 3);
    }
}
