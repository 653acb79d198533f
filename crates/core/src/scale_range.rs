//! Per-category metric size ranges: the shape of the scale database (spec §5.2), shared by
//! the scale filter (which judges sizes) and the semantic map (which takes its neighbourhood
//! radii `minScale(l)` and `maxScale(l)` from it) without either depending on the other.

use crate::category::Category;
use crate::error::{Error, Result, check_finite};

/// Plausible metric extent of one category: `width = [min_w, max_w]`, `height = [min_h, max_h]`,
/// metres. Horizontal ranges cover both the narrowest and widest footprint of the object.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ScaleRange {
    /// `[min_w, max_w]`, metres.
    pub width_m: [f64; 2],
    /// `[min_h, max_h]`, metres.
    pub height_m: [f64; 2],
}

impl ScaleRange {
    /// A validated range: finite, non-negative, `min ≤ max ≤`
    /// [`crate::limits::MAX_OBJECT_SIZE_M`].
    pub fn new(width_m: [f64; 2], height_m: [f64; 2]) -> Result<Self> {
        let r = ScaleRange { width_m, height_m };
        r.validate("scale range")?;
        Ok(r)
    }

    /// Checks finiteness, non-negativity and `min ≤ max ≤` [`crate::limits::MAX_OBJECT_SIZE_M`],
    /// naming `field` in the error.
    pub fn validate(&self, field: &str) -> Result<()> {
        for (axis, [lo, hi]) in [("width", self.width_m), ("height", self.height_m)] {
            check_finite(|| format!("{field}.{axis}[0]"), lo)?;
            check_finite(|| format!("{field}.{axis}[1]"), hi)?;
            if lo < 0.0 {
                return Err(Error::NotPositive {
                    field: format!("{field}.{axis}[0]"),
                    value: lo,
                });
            }
            if hi > crate::limits::MAX_OBJECT_SIZE_M {
                crate::limits::check_object_size(&format!("{field}.{axis}[1]"), hi)?;
            }
            if hi < lo {
                return Err(Error::InvalidBox {
                    field: format!("{field}.{axis} (min > max)"),
                    x0: lo,
                    y0: lo,
                    x1: hi,
                    y1: hi,
                });
            }
        }
        Ok(())
    }

    /// `minScale(l) = min(min_w, min_h)`: the radius within which the map rewards and scores.
    pub fn min_scale(&self) -> f64 {
        self.width_m[0].min(self.height_m[0])
    }

    /// `maxScale(l) = max(max_w, max_h)`: the radius within which the map gathers `S_in`.
    pub fn max_scale(&self) -> f64 {
        self.width_m[1].max(self.height_m[1])
    }

    /// Whether `min_w ≤ D_w ≤ max_w` and `min_h ≤ D_h ≤ max_h` (the condition of Eq. 2).
    #[inline]
    pub fn contains(&self, size_m: [f64; 2]) -> bool {
        let [w, h] = size_m;
        w >= self.width_m[0]
            && w <= self.width_m[1]
            && h >= self.height_m[0]
            && h <= self.height_m[1]
    }
}

/// A [`ScaleRange`] for any subset of the 80 categories, indexed in O(1).
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleTable {
    ranges: [Option<ScaleRange>; Category::COUNT],
}

impl Default for ScaleTable {
    fn default() -> Self {
        ScaleTable {
            ranges: [None; Category::COUNT],
        }
    }
}

impl ScaleTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the range of `category`, returning the previous one.
    pub fn insert(&mut self, category: Category, range: ScaleRange) -> Option<ScaleRange> {
        self.ranges[category.index()].replace(range)
    }

    /// The range of `category`, if the table has one.
    #[inline]
    pub fn get(&self, category: Category) -> Option<&ScaleRange> {
        self.ranges[category.index()].as_ref()
    }

    /// The range of `category`, or an error naming the category.
    pub fn require(&self, category: Category) -> Result<&ScaleRange> {
        self.get(category).ok_or_else(|| Error::UnknownCategory {
            what: format!(
                "{:?} (id {}): not in the scale database",
                category.name(),
                category.coco_id()
            ),
        })
    }

    /// Number of categories with a range.
    pub fn len(&self) -> usize {
        self.ranges.iter().filter(|r| r.is_some()).count()
    }

    /// Whether no category has a range.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(category, range)` for every category present, in index order.
    pub fn iter(&self) -> impl Iterator<Item = (Category, &ScaleRange)> {
        Category::all()
            .zip(self.ranges.iter())
            .filter_map(|(c, r)| r.as_ref().map(|r| (c, r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_and_max_scale_follow_design() {
        // The paper's chair row: width [0.8, 1.7], height [0.3, 1.0].
        let r = ScaleRange::new([0.8, 1.7], [0.3, 1.0]).unwrap();
        assert_eq!(r.min_scale(), 0.3);
        assert_eq!(r.max_scale(), 1.7);
        assert!(r.contains([0.8, 1.0]));
        assert!(!r.contains([0.79, 0.5]));
        assert!(!r.contains([1.0, 1.01]));
    }

    #[test]
    fn rejects_inverted_negative_and_nan_ranges() {
        assert!(ScaleRange::new([1.0, 0.5], [0.1, 0.2]).is_err());
        assert!(ScaleRange::new([-0.1, 0.5], [0.1, 0.2]).is_err());
        assert!(ScaleRange::new([0.1, 0.5], [0.1, f64::NAN]).is_err());
    }

    #[test]
    fn table_require_names_the_missing_category() {
        let mut t = ScaleTable::new();
        let chair = Category::from_name("chair").unwrap();
        t.insert(chair, ScaleRange::new([0.35, 1.0], [0.6, 1.3]).unwrap());
        assert_eq!(t.len(), 1);
        assert!(t.require(chair).is_ok());
        let err = t
            .require(Category::from_name("couch").unwrap())
            .unwrap_err();
        assert!(err.to_string().contains("couch"), "{err}");
    }
}
