//! [`MapConfig`]: the map's parameters.

use ardet_core::ScaleTable;

use crate::equations::DEFAULT_K_S;
use crate::error::MapError;

/// Parameters of [`crate::OnlineSemanticMap`].
///
/// `scales` provides `minScale(l)` and `maxScale(l)` ([`ardet_core::ScaleRange::min_scale`],
/// [`ardet_core::ScaleRange::max_scale`]), the two radii of Alg. 1. The map takes the table
/// rather than depending on `ardet-scale` (stage crates do not depend on each other): pass
/// `ardet_scale::ScaleDb::table()` or build one by hand. [`Default`] has an empty table, so every
/// observation with geometry fails until it is filled.
#[derive(Debug, Clone, PartialEq)]
pub struct MapConfig {
    /// `k_s` of Eq. 6 (paper: 0.2). Must be finite and `≥ 0`.
    pub k_s: f64,
    /// `p_map` of an observation without geometry, which bypasses the map (spec §5.2:
    /// 0.5). Must lie in `[0, 1]`.
    pub no_geometry_p_map: f64,
    /// Per-category metric ranges, the source of `minScale(l)` and `maxScale(l)`.
    pub scales: ScaleTable,
    /// Edge of a cell of the spatial hash grid, metres. the paper is silent; the default 2 m is of
    /// the order of `2·maxScale` for indoor furniture, so a query of `S_in` visits 8 to 27 cells.
    /// Only speed depends on it, never results. Must lie in [`MIN_CELL_SIZE_M`] ..=
    /// [`ardet_core::limits::MAX_OBJECT_SIZE_M`] (so that every cell key of a coordinate within
    /// ±[`ardet_core::limits::MAX_COORDINATE_M`] fits in 34 bits).
    pub cell_size_m: f64,
}

/// The smallest grid cell, metres: 1 mm.
pub const MIN_CELL_SIZE_M: f64 = 1e-3;

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            k_s: DEFAULT_K_S,
            no_geometry_p_map: 0.5,
            scales: ScaleTable::new(),
            cell_size_m: 2.0,
        }
    }
}

impl MapConfig {
    /// the spec's defaults with the given scale table.
    pub fn with_scales(scales: ScaleTable) -> Self {
        MapConfig {
            scales,
            ..Self::default()
        }
    }

    /// Checks every field's domain, naming the field.
    pub fn validate(&self) -> Result<(), MapError> {
        let invalid = |field: &str, reason, value| MapError::InvalidConfig {
            field: field.to_owned(),
            reason,
            value,
        };
        if !(self.k_s.is_finite() && self.k_s >= 0.0) {
            return Err(invalid("k_s", "must be finite and >= 0", self.k_s));
        }
        if !(0.0..=1.0).contains(&self.no_geometry_p_map) {
            return Err(invalid(
                "no_geometry_p_map",
                "must lie in [0, 1]",
                self.no_geometry_p_map,
            ));
        }
        if !(MIN_CELL_SIZE_M..=ardet_core::limits::MAX_OBJECT_SIZE_M).contains(&self.cell_size_m) {
            return Err(invalid(
                "cell_size_m",
                "must lie in [1e-3, 1e4] m (MIN_CELL_SIZE_M, ardet_core::limits::MAX_OBJECT_SIZE_M)",
                self.cell_size_m,
            ));
        }
        for (category, range) in self.scales.iter() {
            for (axis, v) in [
                ("width_m[0]", range.width_m[0]),
                ("width_m[1]", range.width_m[1]),
                ("height_m[0]", range.height_m[0]),
                ("height_m[1]", range.height_m[1]),
            ] {
                if !(0.0..=ardet_core::limits::MAX_OBJECT_SIZE_M).contains(&v) {
                    return Err(invalid(
                        &format!("scales[{}].{axis}", category.name()),
                        "must lie in [0, 1e4] m (ardet_core::limits::MAX_OBJECT_SIZE_M)",
                        v,
                    ));
                }
            }
            if range.width_m[0] > range.width_m[1] || range.height_m[0] > range.height_m[1] {
                return Err(invalid(
                    &format!("scales[{}]", category.name()),
                    "has min > max",
                    range.min_scale(),
                ));
            }
        }
        Ok(())
    }
}
