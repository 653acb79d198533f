//! # ardet-fuse
//!
//! The last stage (paper §3.4, spec §5.4): combine the detector's probability `p_l`, the
//! scale filter's `p_scale` (Eq. 2) and the semantic map's `p_map` into the final `p`. Labels
//! and boxes stay the detector's, and the pipeline keeps every factor in its
//! `FusedDetection`; a fuser only decides `p`.
//!
//! - [`PaperFuser`]: the paper's final equation (Eq. 9),
//!   `p = p_scale · p_map · p_l`.
//! - [`WeightedFuser`]: `p = p_l · p_scale^a · p_map^b`, to weaken, strengthen or drop a factor.
//! - [`MapBoostFuser`]: turns the map's support into a boost of `p_l` instead of a discount.
//!
//! ```
//! use ardet_core::{BBox, Category, Detection, Factors, Fuser};
//! use ardet_fuse::{MapBoostFuser, PaperFuser, WeightedFuser};
//!
//! let det = Detection { bbox: BBox::new(0.0, 0.0, 50.0, 80.0)?, label: Category::from_name("chair")?, p_l: 0.8 };
//! // A plausible size (p_scale = 1), moderate multi-view support (p_map = 0.75).
//! let f = Factors::new(0.8, 1.0, 0.75);
//! assert!((PaperFuser.fuse(&det, &f) - 0.6).abs() < 1e-12);        // 1 · 0.75 · 0.8
//! assert_eq!(WeightedFuser::new(1.0, 0.0)?.fuse(&det, &f), 0.8);   // map ignored
//! // Evidence c = 2·0.75 − 1 = 0.5 lifts p_l halfway to 1 (gain 1): 0.8 + 0.5 · 0.2 = 0.9.
//! assert!((MapBoostFuser::new(1.0)?.fuse(&det, &f) - 0.9).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Where the paper is silent: the [`ardet_core::Fuser`] protocol requires `p ∈ [0, 1]` but the
//! trait cannot fail, so every fuser here clamps its result to `[0, 1]` and maps NaN to 0 (a
//! detection with an undefined score is dropped at any threshold). With factors in `[0, 1]`,
//! as the pipeline's stages produce them, the clamp never changes a value.
#![deny(missing_docs)]

use ardet_core::{Detection, Factors, Fuser};

/// Everything that can go wrong in `ardet-fuse`: an invalid fuser parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FuseError {
    /// A parameter outside its domain.
    #[error("{field} must be {expected} (got {value})")]
    InvalidParameter {
        /// The parameter, e.g. `WeightedFuser.map_exponent`.
        field: &'static str,
        /// Its domain.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
}

/// `x` as a probability: clamped to `[0, 1]`, NaN → 0.
#[inline]
fn probability(x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}

/// The paper's fuser (paper §3.4, Eq. 9): `p = p_scale · p_map · p_l`.
///
/// With the paper's stages `p_scale ∈ {0.5, 1}` and `p_map ∈ [0.5, 1)`, so `p ≤ p_l`: the scale
/// filter and the map can only lower a score, by at most a factor of 4.
///
/// ```
/// use ardet_core::{BBox, Category, Detection, Factors, Fuser};
/// use ardet_fuse::PaperFuser;
/// let det = Detection { bbox: BBox::new(0.0, 0.0, 1.0, 1.0)?, label: Category::from_name("cup")?, p_l: 0.6 };
/// assert_eq!(PaperFuser.fuse(&det, &Factors::new(0.6, 0.5, 0.5)), 0.15);
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PaperFuser;

impl Fuser for PaperFuser {
    #[inline]
    fn fuse(&self, _detection: &Detection, factors: &Factors) -> f64 {
        probability(factors.p_scale * factors.p_map * factors.p_l)
    }
}

/// `p = p_l · p_scale^a · p_map^b`, `a, b ≥ 0` finite.
///
/// What it changes against [`PaperFuser`]: how strongly each stage's evidence counts, with the
/// same direction (each factor still only lowers `p` when ≤ 1). `a = b = 1` is the paper;
/// `a = 0` (or `b = 0`) removes the scale filter's (or the map's) influence without rerunning
/// the stage, the ablation rows as a fuser; `0 < a < 1` softens the fixed 0.5 penalty of a
/// noisy scale estimate (`0.5^0.5 ≈ 0.71`), `a > 1` sharpens it. `0^0` counts as 1, so a zero
/// factor with a zero exponent is ignored like any other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightedFuser {
    scale_exponent: f64,
    map_exponent: f64,
}

impl Default for WeightedFuser {
    /// `a = b = 1`: the paper's product.
    fn default() -> Self {
        WeightedFuser {
            scale_exponent: 1.0,
            map_exponent: 1.0,
        }
    }
}

impl WeightedFuser {
    /// Exponent `a` on `p_scale` and `b` on `p_map`; each must be finite and `≥ 0`.
    pub fn new(scale_exponent: f64, map_exponent: f64) -> Result<Self, FuseError> {
        for (field, value) in [
            ("WeightedFuser.scale_exponent", scale_exponent),
            ("WeightedFuser.map_exponent", map_exponent),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FuseError::InvalidParameter {
                    field,
                    expected: "finite and >= 0",
                    value,
                });
            }
        }
        Ok(WeightedFuser {
            scale_exponent,
            map_exponent,
        })
    }

    /// The exponent `a` on `p_scale`.
    pub fn scale_exponent(&self) -> f64 {
        self.scale_exponent
    }

    /// The exponent `b` on `p_map`.
    pub fn map_exponent(&self) -> f64 {
        self.map_exponent
    }
}

impl Fuser for WeightedFuser {
    #[inline]
    fn fuse(&self, _detection: &Detection, factors: &Factors) -> f64 {
        probability(
            factors.p_l
                * factors.p_scale.powf(self.scale_exponent)
                * factors.p_map.powf(self.map_exponent),
        )
    }
}

/// `p = p_scale · (p_l + g · c · (1 − p_l))` with the map's evidence `c = max(0, 2·p_map − 1)`
/// and a gain `g ∈ [0, 1]`.
///
/// What it changes against [`PaperFuser`]: the map can only *raise* a score. The paper's map
/// gives `p_map = σ(E_l − E_o) ∈ [0.5, 1)` when label `l` leads its neighbourhood and 0.5
/// otherwise (also without geometry), and multiplying by it lowers every detection, the
/// unsupported ones most. Here `c` rescales that to `[0, 1)` — 0 for no or contrary evidence,
/// towards 1 for overwhelming multi-view support — and moves `p_l` that fraction (times `g`)
/// of the way towards 1. Unsupported detections keep `p_l`, supported ones rise, so a fixed
/// confidence threshold keeps more objects confirmed from several views; the order within a
/// frame changes as with the paper wherever the map's support differs. The scale penalty is
/// applied as in the paper. `g = 0` gives `p = p_scale · p_l` (the map ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapBoostFuser {
    gain: f64,
}

impl Default for MapBoostFuser {
    /// Gain 1.
    fn default() -> Self {
        MapBoostFuser { gain: 1.0 }
    }
}

impl MapBoostFuser {
    /// A boost with gain `g ∈ [0, 1]`.
    pub fn new(gain: f64) -> Result<Self, FuseError> {
        if !(0.0..=1.0).contains(&gain) {
            return Err(FuseError::InvalidParameter {
                field: "MapBoostFuser.gain",
                expected: "in [0, 1]",
                value: gain,
            });
        }
        Ok(MapBoostFuser { gain })
    }

    /// The gain `g`.
    pub fn gain(&self) -> f64 {
        self.gain
    }
}

impl Fuser for MapBoostFuser {
    #[inline]
    fn fuse(&self, _detection: &Detection, factors: &Factors) -> f64 {
        let evidence = (2.0 * factors.p_map - 1.0).max(0.0);
        let boosted = factors.p_l + self.gain * evidence * (1.0 - factors.p_l);
        probability(factors.p_scale * boosted)
    }
}

#[cfg(test)]
mod tests;
