//! The spatial index: a uniform hash grid over superpoint locations.
//!
//! A ball query visits the cells its bounding box overlaps, so its cost depends on the radius,
//! the cell size and the local density, not on how many superpoints the map holds. Each cell
//! keeps `(index, loc)` pairs inline, so the distance test reads contiguous memory and touches a
//! superpoint's own data only once it is known to be inside the ball. The grid only
//! pre-selects: the caller applies the exact test `‖sp.loc − loc‖ ≤ r` and sorts the survivors
//! by index, so results are those of a brute-force scan in index order, bit for bit.
//!
//! Entries are superpoint positions in the map's list. An evicted superpoint (a bounded map,
//! [`crate::MapCapacity`]) keeps its entry as a tombstone, which the map's queries skip, until
//! the map compacts its list and calls [`Grid::rebuild`] with the new positions.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use nalgebra::Point3;

/// Integer coordinates of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct CellKey {
    x: i64,
    y: i64,
    z: i64,
}

/// A small, fast, deterministic hasher for [`CellKey`] (a multiply–rotate mix with a final
/// avalanche). Never iterated, so its order cannot leak into results.
#[derive(Debug, Default, Clone, Copy)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(26) ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }

    #[inline]
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }

    #[inline]
    fn finish(&self) -> u64 {
        // murmur3's fmix64: spreads every input bit over the low bits hashbrown indexes with.
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
}

/// One superpoint's entry in a cell.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Entry {
    pub(crate) index: usize,
    pub(crate) loc: Point3<f64>,
}

/// A uniform hash grid of cell edge `cell_m`.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    cell_m: f64,
    cells: HashMap<CellKey, Vec<Entry>, BuildHasherDefault<CellHasher>>,
}

impl Grid {
    /// An empty grid; `cell_m` must be finite and positive (checked by the config).
    pub(crate) fn new(cell_m: f64) -> Self {
        Grid {
            cell_m,
            cells: HashMap::default(),
        }
    }

    #[inline]
    fn coord(&self, x: f64) -> i64 {
        // `as` saturates for coordinates beyond ±2⁶³ cells; correctness does not depend on the
        // key (the caller's exact test decides), only speed.
        (x / self.cell_m).floor() as i64
    }

    #[inline]
    fn key(&self, p: &Point3<f64>) -> CellKey {
        CellKey {
            x: self.coord(p.x),
            y: self.coord(p.y),
            z: self.coord(p.z),
        }
    }

    /// Adds superpoint `index` at `loc`.
    pub(crate) fn insert(&mut self, index: usize, loc: Point3<f64>) {
        let key = self.key(&loc);
        self.cells
            .entry(key)
            .or_default()
            .push(Entry { index, loc });
    }

    /// Replaces every entry by `entries` (`(index, loc)`), keeping the cells that stay occupied
    /// (and their memory) and dropping the others: `O(entries + cells)`.
    pub(crate) fn rebuild(&mut self, entries: impl Iterator<Item = (usize, Point3<f64>)>) {
        for cell in self.cells.values_mut() {
            cell.clear();
        }
        for (index, loc) in entries {
            self.insert(index, loc);
        }
        self.cells.retain(|_, cell| !cell.is_empty());
    }

    /// Calls `visit` on every entry whose cell overlaps the axis-aligned box around the ball of
    /// radius `radius_m` at `center` — a superset of the ball's members — or returns `false`
    /// without visiting anything when the box spans more cells than `max_cells` (the caller
    /// then scans every superpoint, which is cheaper).
    pub(crate) fn for_each_candidate(
        &self,
        center: &Point3<f64>,
        radius_m: f64,
        max_cells: u64,
        mut visit: impl FnMut(&Entry),
    ) -> bool {
        // A margin far above the few ulps by which the rounded distance test and the rounded
        // box edges can disagree, and far below any cell.
        let margin = 1e-9 * (center.coords.amax() + radius_m) + f64::MIN_POSITIVE;
        let r = radius_m + margin;
        let lo = self.key(&(center - nalgebra::Vector3::repeat(r)));
        let hi = self.key(&(center + nalgebra::Vector3::repeat(r)));
        // Each span ≤ 2⁶⁴, so the product of three can overflow u128 (and used to wrap to 0,
        // walking 2¹²⁸ cells): saturate instead, which sends such a box to the bounded scan.
        let span = |a: i64, b: i64| (b as i128 - a as i128 + 1).max(0) as u128;
        let n_cells = span(lo.x, hi.x)
            .saturating_mul(span(lo.y, hi.y))
            .saturating_mul(span(lo.z, hi.z));
        if n_cells > u128::from(max_cells) {
            return false;
        }
        for x in lo.x..=hi.x {
            for y in lo.y..=hi.y {
                for z in lo.z..=hi.z {
                    if let Some(cell) = self.cells.get(&CellKey { x, y, z }) {
                        cell.iter().for_each(&mut visit);
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_cover_the_ball_including_cell_boundaries() {
        let mut g = Grid::new(1.0);
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0), // exactly on a cell boundary, at distance r
            Point3::new(-1.0, 0.0, 0.0), // exactly at distance r on the negative side
            Point3::new(2.5, 0.0, 0.0), // outside
            Point3::new(0.0, -0.999, 0.0),
        ];
        for (i, p) in pts.iter().enumerate() {
            g.insert(i, *p);
        }
        let mut seen = Vec::new();
        assert!(g.for_each_candidate(&Point3::origin(), 1.0, 1000, |e| seen.push(e.index)));
        seen.sort_unstable();
        assert!(seen.starts_with(&[0, 1, 2]), "{seen:?}");
        assert!(seen.contains(&4));
    }

    /// Issue 16: a query 1e29 m from the origin spans 2⁶⁴ cells along y and z; their product
    /// wrapped to 0 and the loop walked them all (a hang). It must refuse and let the caller
    /// scan.
    #[test]
    fn a_query_far_from_the_origin_does_not_walk_two_to_the_128_cells() {
        let mut g = Grid::new(2.0);
        g.insert(0, Point3::new(1e29, 0.0, 2.0));
        assert!(!g.for_each_candidate(&Point3::new(1e29, 0.0, 2.0), 0.5, 1000, |_| {}));
        // A box whose key range saturates on one axis only is counted correctly too.
        assert!(!g.for_each_candidate(&Point3::origin(), 1e300, u64::MAX, |_| {}));
    }

    #[test]
    fn refuses_huge_boxes() {
        let mut g = Grid::new(0.1);
        g.insert(0, Point3::origin());
        assert!(!g.for_each_candidate(&Point3::origin(), 100.0, 1000, |_| {}));
        assert!(g.for_each_candidate(&Point3::origin(), 0.1, 1000, |_| {}));
    }
}
