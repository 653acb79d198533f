//! Axis-aligned boxes `[x0, y0, x1, y1]` in the pixels of a named image frame.

use nalgebra::{Affine2, Point2};

use crate::error::{Error, Result, check_finite};

/// An axis-aligned box in pixels, `x0 ≤ x1`, `y0 ≤ y1`. COCO's `[x, y, w, h]` converts with
/// [`BBox::from_xywh`] / [`BBox::to_xywh`].
///
/// ```
/// use ardet_core::BBox;
/// let a = BBox::new(0.0, 0.0, 10.0, 10.0)?;
/// let b = BBox::new(5.0, 0.0, 15.0, 10.0)?;
/// assert_eq!(a.area(), 100.0);
/// assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BBox {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y1: f64,
}

impl BBox {
    /// A validated box: every coordinate finite, `x0 ≤ x1`, `y0 ≤ y1`.
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Result<Self> {
        let b = BBox { x0, y0, x1, y1 };
        b.validate("bbox")?;
        Ok(b)
    }

    /// A box from COCO's `[x, y, w, h]`.
    pub fn from_xywh(x: f64, y: f64, w: f64, h: f64) -> Result<Self> {
        Self::new(x, y, x + w, y + h)
    }

    /// COCO's `[x, y, w, h]`.
    pub fn to_xywh(&self) -> [f64; 4] {
        [self.x0, self.y0, self.width(), self.height()]
    }

    /// Checks finiteness and corner order, naming `field` in the error.
    pub fn validate(&self, field: &str) -> Result<()> {
        for (name, v) in [
            ("x0", self.x0),
            ("y0", self.y0),
            ("x1", self.x1),
            ("y1", self.y1),
        ] {
            check_finite(|| format!("{field}.{name}"), v)?;
        }
        if self.x1 < self.x0 || self.y1 < self.y0 {
            return Err(Error::InvalidBox {
                field: field.to_owned(),
                x0: self.x0,
                y0: self.y0,
                x1: self.x1,
                y1: self.y1,
            });
        }
        Ok(())
    }

    /// Width `x1 − x0`.
    #[inline]
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height `y1 − y0`.
    #[inline]
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// Area in square pixels.
    #[inline]
    pub fn area(&self) -> f64 {
        self.width() * self.height()
    }

    /// Centre point.
    pub fn center(&self) -> Point2<f64> {
        Point2::new(0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))
    }

    /// Whether `(u, v)` lies inside or on the border (inclusive, as the scale filter needs).
    #[inline]
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u >= self.x0 && u <= self.x1 && v >= self.y0 && v <= self.y1
    }

    /// Intersection, or `None` when the boxes do not overlap with positive area.
    pub fn intersection(&self, other: &BBox) -> Option<BBox> {
        let b = BBox {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (b.x1 > b.x0 && b.y1 > b.y0).then_some(b)
    }

    /// Intersection over union; 0 when both are empty.
    pub fn iou(&self, other: &BBox) -> f64 {
        let inter = self.intersection(other).map_or(0.0, |b| b.area());
        let union = self.area() + other.area() - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }

    /// The box clamped to an image of `width x height` pixels (may become empty).
    pub fn clamp(&self, width: f64, height: f64) -> BBox {
        let x0 = self.x0.clamp(0.0, width);
        let y0 = self.y0.clamp(0.0, height);
        BBox {
            x0,
            y0,
            x1: self.x1.clamp(x0, width),
            y1: self.y1.clamp(y0, height),
        }
    }

    /// The four corners, clockwise from top-left.
    pub fn corners(&self) -> [Point2<f64>; 4] {
        [
            Point2::new(self.x0, self.y0),
            Point2::new(self.x1, self.y0),
            Point2::new(self.x1, self.y1),
            Point2::new(self.x0, self.y1),
        ]
    }

    /// The axis-aligned hull of the box's corners mapped through `b_from_a` (spec §5.1:
    /// boxes map between the original and upright frames this way).
    pub fn mapped(&self, b_from_a: &Affine2<f64>) -> BBox {
        let mut hull = BBox {
            x0: f64::INFINITY,
            y0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y1: f64::NEG_INFINITY,
        };
        for corner in self.corners() {
            let p = b_from_a.transform_point(&corner);
            hull.x0 = hull.x0.min(p.x);
            hull.y0 = hull.y0.min(p.y);
            hull.x1 = hull.x1.max(p.x);
            hull.y1 = hull.y1.max(p.y);
        }
        hull
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn rejects_bad_boxes() {
        assert!(matches!(
            BBox::new(1.0, 0.0, 0.0, 1.0),
            Err(Error::InvalidBox { .. })
        ));
        assert!(
            matches!(BBox::new(0.0, f64::NAN, 1.0, 1.0), Err(Error::NonFinite { ref field, .. }) if field == "bbox.y0")
        );
    }

    #[test]
    fn iou_hand_computed() {
        let a = BBox::new(0.0, 0.0, 2.0, 2.0).unwrap();
        let b = BBox::new(1.0, 1.0, 3.0, 3.0).unwrap();
        assert!((a.iou(&b) - 1.0 / 7.0).abs() < 1e-15);
        assert_eq!(a.iou(&a), 1.0);
        let far = BBox::new(10.0, 10.0, 11.0, 11.0).unwrap();
        assert_eq!(a.iou(&far), 0.0);
        let empty = BBox::new(0.0, 0.0, 0.0, 0.0).unwrap();
        assert_eq!(empty.iou(&empty), 0.0);
    }

    #[test]
    fn clamp_keeps_order_for_boxes_outside() {
        let b = BBox::new(-50.0, 700.0, -10.0, 900.0)
            .unwrap()
            .clamp(640.0, 480.0);
        assert_eq!(
            b,
            BBox {
                x0: 0.0,
                y0: 480.0,
                x1: 0.0,
                y1: 480.0
            }
        );
        assert_eq!(b.area(), 0.0);
    }

    #[test]
    fn mapping_through_a_quarter_turn_swaps_sides() {
        // (u, v) -> (h - v, u) for h = 100: a 90° rotation of a 100-high image.
        let m = Affine2::from_matrix_unchecked(Matrix3::new(
            0.0, -1.0, 100.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ));
        let b = BBox::new(10.0, 20.0, 40.0, 30.0).unwrap().mapped(&m);
        assert_eq!(
            b,
            BBox {
                x0: 70.0,
                y0: 10.0,
                x1: 80.0,
                y1: 40.0
            }
        );
    }

    #[test]
    fn xywh_round_trip() {
        let b = BBox::from_xywh(1.0, 2.0, 3.0, 4.0).unwrap();
        assert_eq!(b.to_xywh(), [1.0, 2.0, 3.0, 4.0]);
    }
}
