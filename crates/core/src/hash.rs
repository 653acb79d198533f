//! The one integer hash of the project: SplitMix64's output function (Steele, Lea and Flood,
//! "Fast splittable pseudorandom number generators", OOPSLA 2014). Every deterministic seed
//! derivation, random stream and per-category colour goes through it, so all of them agree.

/// SplitMix64's output function: a bijective 64-bit mixer
/// (`z ^= z >> 30; z *= 0xBF58476D1CE4E5B9; z ^= z >> 27; z *= 0x94D049BB133111EB; z ^ z >> 31`).
///
/// ```
/// // The first output of SplitMix64 seeded with 0 is mix64(0x9E3779B97F4A7C15).
/// assert_eq!(ardet_core::hash::mix64(0x9E37_79B9_7F4A_7C15), 0xE220_A839_7B1D_CDAF);
/// ```
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
