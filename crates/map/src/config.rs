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
    /// How many superpoints the map may hold. The paper is silent (its map grows without
    /// bound); the default [`MapCapacity::Unbounded`] is the paper's Alg. 1 exactly.
    pub capacity: MapCapacity,
}

/// The smallest grid cell, metres: 1 mm.
pub const MIN_CELL_SIZE_M: f64 = 1e-3;

/// The largest budget [`MapCapacity::Bounded`] accepts: 10⁸ superpoints. A superpoint takes
/// at least ~150 bytes in memory (about 100 in a map file), so a map this large is ≥ 15 GB,
/// beyond any device ardet runs on; for no limit at all use [`MapCapacity::Unbounded`].
pub const MAX_SUPERPOINTS: usize = 100_000_000;

/// The capacity policy of [`crate::OnlineSemanticMap`] (spec §5.3, *Capacity*).
///
/// With no limit the map grows with every new place it sees: a static room replayed for 10⁵
/// frames reaches ~15k superpoints, a corridor of new objects adds ~2.5 superpoints a frame
/// (an hour at 30 fps is 108,000 frames), and the per-frame cost grows with the local density.
/// A bounded map forgets the superpoints it has not seen for longest.
///
/// **Policy when bounded.** Each superpoint records `last_seen`: the frame index at which it
/// was last created or updated (was in some detection's `S_in`). Precisely, `last_seen` is the
/// map's frame clock, the highest [`ardet_core::MapContext::frame_index`] it has observed so
/// far: that is the frame's own index whenever frame indices never decrease (the normal
/// case), and it keeps a new session that restarts its numbering without [`clear`] from
/// looking older than the superpoints it follows. After a frame's updates, while
/// `len() > max_superpoints`, the superpoint with the smallest `(last_seen, id)` — the least
/// recently seen, ties going to the oldest (lowest creation order) — is evicted. Inside a frame
/// the map may exceed the budget; after [`observe_frame`] returns it never does. An evicted
/// superpoint is gone: its scores, views and scales are forgotten, and a detection at its place
/// later creates a new superpoint (with a new id). Superpoints are never merged (see spec
/// §5.3).
///
/// **Cost.** Eviction is `O(log n)` amortised per evicted superpoint: a min-heap of
/// `(last_seen, id)`, cleaned lazily (a stale entry is dropped when popped; the heap is rebuilt
/// in `O(n)` when it holds more than twice `n` + 64 entries), and a binary search by id.
/// Evicted superpoints are tombstones in the map's list and in the spatial grid (queries skip
/// them) until a compaction, in `O(n)`, once the tombstones outnumber `max(n, 64)`: amortised
/// `O(1)` per eviction. A bounded map's per-frame cost is the unbounded map's plus, per
/// superpoint of `S_in` seen for the first time in the frame, one heap push (`O(1)`: its key is
/// the largest). Nothing is ever scanned per frame.
///
/// Deterministic: the same configuration and frames give the same map, bit for bit. A bounded
/// map whose budget is never exceeded is exactly the unbounded map.
///
/// [`clear`]: crate::OnlineSemanticMap::clear
/// [`observe_frame`]: crate::OnlineSemanticMap::observe_frame
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum MapCapacity {
    /// No limit: the paper's Alg. 1 exactly.
    #[default]
    Unbounded,
    /// At most `max_superpoints` superpoints after every frame, the least recently seen evicted
    /// first.
    Bounded {
        /// The budget: `1 ..=` [`MAX_SUPERPOINTS`].
        max_superpoints: usize,
    },
}

impl MapCapacity {
    /// The budget, or `None` when unbounded.
    pub fn max_superpoints(self) -> Option<usize> {
        match self {
            MapCapacity::Unbounded => None,
            MapCapacity::Bounded { max_superpoints } => Some(max_superpoints),
        }
    }
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            k_s: DEFAULT_K_S,
            no_geometry_p_map: 0.5,
            scales: ScaleTable::new(),
            cell_size_m: 2.0,
            capacity: MapCapacity::Unbounded,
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
        if let MapCapacity::Bounded { max_superpoints } = self.capacity
            && !(1..=MAX_SUPERPOINTS).contains(&max_superpoints)
        {
            return Err(invalid(
                "capacity.max_superpoints",
                "must lie in [1, 1e8] (MAX_SUPERPOINTS)",
                max_superpoints as f64,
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
