//! Metric size estimators and geometry sources: how `(D_w, D_h)` is computed from a box and
//! the measured object location, and where that location comes from.
//!
//! All three estimators take the box in the pixels of the camera the boxes live in (the
//! virtual upright camera `K'` when orientation correction is on) and `loc` in that camera's
//! frame (x right, y down, z forward):
//!
//! - [`SizeEstimator::Paper`], the paper's Eq. 1 with `d = ‖loc − c‖` (the default, bit for
//!   bit what ardet computed before the other estimators existed);
//! - [`SizeEstimator::Depth`], Eq. 1 with `d = z(loc)`, the depth of `loc` along the optical
//!   axis — the perspective-correct distance for a surface facing the camera, where the
//!   Euclidean distance of an off-axis object reads too large (`‖loc‖ > z`);
//! - [`SizeEstimator::Gravity`], [`gravity_aware_size`]: the rays through the box edges
//!   intersected with the vertical plane through `loc`, which removes the pitch bias of
//!   looking down (or up) at an object.

use ardet_core::nalgebra::{Point3, Vector3};
use ardet_core::{BBox, Intrinsics};

/// How [`crate::PaperScaleFilter`] turns a box and `loc` into a metric size `(D_w, D_h)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SizeEstimator {
    /// The paper's Eq. 1, `D_w = w/f'x · d`, `D_h = h/f'y · d`, `d = ‖loc − c‖`.
    #[default]
    Paper,
    /// Eq. 1 with the camera-frame depth of `loc`: `D_w = w/f'x · z`, `D_h = h/f'y · z`.
    Depth,
    /// Gravity-aware: [`gravity_aware_size`] (falls back to [`SizeEstimator::Paper`] for a
    /// dimension whose rays do not meet the plane).
    Gravity,
}

impl SizeEstimator {
    /// Every estimator, in the order the reports list them.
    pub const ALL: [SizeEstimator; 3] = [
        SizeEstimator::Paper,
        SizeEstimator::Depth,
        SizeEstimator::Gravity,
    ];

    /// `paper`, `depth` or `gravity` (the CLI's and the JSON reports' name).
    pub fn name(self) -> &'static str {
        match self {
            SizeEstimator::Paper => "paper",
            SizeEstimator::Depth => "depth",
            SizeEstimator::Gravity => "gravity",
        }
    }
}

impl std::str::FromStr for SizeEstimator {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SizeEstimator::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| format!("expected `paper`, `depth` or `gravity`, got {s:?}"))
    }
}

impl SizeEstimator {
    /// A comma-separated list of estimators in the order given (`gravity,paper`), or `all`
    /// for [`SizeEstimator::ALL`]; an estimator listed twice is an error.
    ///
    /// ```
    /// use ardet_scale::SizeEstimator::{self, *};
    /// assert_eq!(SizeEstimator::parse_list("gravity, paper"), Ok(vec![Gravity, Paper]));
    /// assert_eq!(SizeEstimator::parse_list("all"), Ok(vec![Paper, Depth, Gravity]));
    /// assert!(SizeEstimator::parse_list("paper,paper").is_err());
    /// assert!(SizeEstimator::parse_list("euclid").unwrap_err().contains("gravity"));
    /// ```
    pub fn parse_list(s: &str) -> Result<Vec<SizeEstimator>, String> {
        if s == "all" {
            return Ok(SizeEstimator::ALL.to_vec());
        }
        let mut list = Vec::new();
        for part in s.split(',') {
            let e: SizeEstimator = part.trim().parse()?;
            if list.contains(&e) {
                return Err(format!("{e} is listed twice in {s:?}"));
            }
            list.push(e);
        }
        Ok(list)
    }
}

impl std::fmt::Display for SizeEstimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Where [`crate::PaperScaleFilter`] takes an object's location `loc` from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum GeometrySource {
    /// The AR framework's sparse points inside the box (the paper): `loc` = their
    /// component-wise median.
    #[default]
    Points,
    /// The frame's metric depth image ([`ardet_core::DepthView`]; ARCore Depth API, LiDAR):
    /// see [`crate::PaperScaleFilter`] for the statistic.
    Depth,
}

impl GeometrySource {
    /// Both sources, in the order the reports list them.
    pub const ALL: [GeometrySource; 2] = [GeometrySource::Points, GeometrySource::Depth];

    /// `points` or `depth` (the CLI's name).
    pub fn name(self) -> &'static str {
        match self {
            GeometrySource::Points => "points",
            GeometrySource::Depth => "depth",
        }
    }
}

impl std::str::FromStr for GeometrySource {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        GeometrySource::ALL
            .into_iter()
            .find(|g| g.name() == s)
            .ok_or_else(|| format!("expected `points` or `depth`, got {s:?}"))
    }
}

impl std::fmt::Display for GeometrySource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Below this, the optical axis is treated as vertical (the camera looks straight up or
/// down, |pitch| > 89.4°) and no vertical plane "facing the camera" is defined.
const MIN_HORIZONTAL: f64 = 1e-2;

/// The gravity-aware metric size `[D_w, D_h]` of a box, each `None` where it is undefined.
///
/// `bbox` is in the pixels of the camera `intrinsics` describes, `loc` and `up` (unit, against
/// gravity) in that camera's frame. The object is modelled as lying in the vertical plane
/// `Π` through `loc` that faces the camera: its normal is the optical axis made horizontal,
/// `f = normalize(ẑ − (ẑ·up)·up)`, so `Π` contains `up` and the horizontal axis
/// `h = f × up` (pointing right in the image). A pixel's ray `r(u, v) = K⁻¹·(u, v, 1)` meets
/// `Π` at `X(u, v) = (loc·f)/(r·f) · r`. Then
///
/// - `D_h = |(X(u_c, y0) − X(u_c, y1)) · up|`, `u_c = (x0 + x1)/2`: the vertical distance
///   between the rays through the top and bottom edges, where they cross `Π`;
/// - `D_w = min_y X(x1, y)·h − max_y X(x0, y)·h` over the box's two rows `y ∈ {y0, y1}`: the
///   horizontal distance between the rays through the left and right edges, each read on the
///   row where it lies innermost.
///
/// Why: with roll removed (the upright camera, whose x axis is horizontal), every horizontal
/// line of `Π` is parallel to the camera's x axis, so it projects onto one image row. A
/// vertical rectangle in `Π` therefore has its top and bottom edges on the box's top and
/// bottom rows, exactly. Its vertical edges converge towards gravity's vanishing point, so
/// the box's left edge touches the rectangle's left edge on one of the two rows and passes
/// outside it on the other (where the ray meets `Π` further left): the innermost crossing is
/// the rectangle's edge, and likewise on the right. So the estimate is exact for such a
/// rectangle at any pitch and any place in the image — where Eq. 1 under-reads a rectangle
/// seen from above or below. It is a plane model: the top surface of a low, deep object seen
/// from above still adds to its box (and so to `D_h`), less than to Eq. 1's.
///
/// A dimension is `None` when a ray it needs is parallel to or points away from `Π`
/// (`r·f ≤ 0`, or an intersection behind the camera), and both are `None` when the camera
/// looks (almost) straight up or down or `loc` is not in front of `Π`'s normal (`loc·f ≤ 0`).
///
/// ```
/// use ardet_core::{BBox, Intrinsics};
/// use ardet_scale::gravity_aware_size;
/// use nalgebra::{Point3, Vector3};
/// // A level camera (up = −y): a 1 m x 0.5 m board 2 m ahead spans 250 x 125 px.
/// let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
/// let bbox = BBox::new(195.0, 177.5, 445.0, 302.5)?;
/// let [w, h] = gravity_aware_size(&bbox, &k, &Point3::new(0.0, 0.0, 2.0), &-Vector3::y());
/// assert!((w.unwrap() - 1.0).abs() < 1e-12 && (h.unwrap() - 0.5).abs() < 1e-12);
/// # Ok::<(), ardet_core::Error>(())
/// ```
pub fn gravity_aware_size(
    bbox: &BBox,
    intrinsics: &Intrinsics,
    loc: &Point3<f64>,
    up: &Vector3<f64>,
) -> [Option<f64>; 2] {
    let z = Vector3::z();
    let forward = z - up * z.dot(up);
    let norm = forward.norm();
    // NaN components (a corrupt `up`) fail this too.
    if norm.is_nan() || norm <= MIN_HORIZONTAL {
        return [None, None];
    }
    let forward = forward / norm;
    let plane_offset = loc.coords.dot(&forward);
    if plane_offset.is_nan() || plane_offset <= 0.0 {
        return [None, None];
    }
    let horizontal = forward.cross(up);
    let hit = |u: f64, v: f64| -> Option<Vector3<f64>> {
        let ray = Vector3::new(
            (u - intrinsics.cx) / intrinsics.fx,
            (v - intrinsics.cy) / intrinsics.fy,
            1.0,
        );
        let along = ray.dot(&forward);
        let t = plane_offset / along;
        (along > 0.0 && t.is_finite() && t > 0.0).then(|| ray * t)
    };
    let u_c = 0.5 * (bbox.x0 + bbox.x1);
    let height = match (hit(u_c, bbox.y0), hit(u_c, bbox.y1)) {
        (Some(top), Some(bottom)) => Some((top - bottom).dot(up).abs()),
        _ => None,
    };
    let along = |u: f64, v: f64| hit(u, v).map(|x| x.dot(&horizontal));
    let width = match (
        along(bbox.x0, bbox.y0),
        along(bbox.x0, bbox.y1),
        along(bbox.x1, bbox.y0),
        along(bbox.x1, bbox.y1),
    ) {
        (Some(l0), Some(l1), Some(r0), Some(r1)) => Some((r0.min(r1) - l0.max(l1)).abs()),
        _ => None,
    };
    [width, height]
}

/// `(D_w, D_h)` of `bbox` by `estimator`, from `loc` in the camera of `intrinsics` and `up`
/// in that camera (only the gravity-aware estimator reads it).
///
/// [`SizeEstimator::Paper`] is exactly [`crate::metric_size`]`(bbox, intrinsics, ‖loc‖)`.
/// [`SizeEstimator::Gravity`] falls back to it for a dimension [`gravity_aware_size`] leaves
/// undefined.
#[inline]
pub fn estimate_size(
    estimator: SizeEstimator,
    bbox: &BBox,
    intrinsics: &Intrinsics,
    loc: &Point3<f64>,
    up: &Vector3<f64>,
) -> [f64; 2] {
    match estimator {
        SizeEstimator::Paper => crate::metric_size(bbox, intrinsics, loc.coords.norm()),
        SizeEstimator::Depth => crate::metric_size(bbox, intrinsics, loc.z),
        SizeEstimator::Gravity => {
            let paper = crate::metric_size(bbox, intrinsics, loc.coords.norm());
            let [w, h] = gravity_aware_size(bbox, intrinsics, loc, up);
            [w.unwrap_or(paper[0]), h.unwrap_or(paper[1])]
        }
    }
}

#[cfg(test)]
mod tests;
