//! The paper's scale filter (paper §3.2, spec §5.2): points in the box, median `loc`,
//! distance `d`, metric size `(D_w, D_h)` (Eq. 1) and `p_scale` (Eq. 2).

use std::fmt;

use ardet_core::nalgebra::{Matrix3, Point2, Point3, Vector3};
use ardet_core::{
    ArFrame, BBox, DepthView, Detection, Error, Geometry, Intrinsics, ScaleAssessment,
    ScaleContext, ScaleFilter, ScaleRange, StageKind, UprightView,
};

use crate::db::ScaleDb;
use crate::error::ScaleError;
use crate::grid::ProjectedPoints;
use crate::size::{GeometrySource, SizeEstimator, estimate_size};

/// Eq. 2: `p_scale = 1` if `min_w ≤ D_w ≤ max_w` and `min_h ≤ D_h ≤ max_h` (bounds inclusive),
/// else `penalty` (the paper's 0.5). A NaN size is never in range.
///
/// ```
/// use ardet_core::ScaleRange;
/// use ardet_scale::p_scale;
/// let chair = ScaleRange::new([0.25, 1.3], [0.35, 1.5])?;
/// assert_eq!(p_scale(&chair, [0.5, 0.9], 0.5), 1.0);
/// assert_eq!(p_scale(&chair, [0.5, 5.0], 0.5), 0.5); // a 5 m tall chair
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[inline]
pub fn p_scale(range: &ScaleRange, size_m: [f64; 2], penalty: f64) -> f64 {
    if range.contains(size_m) { 1.0 } else { penalty }
}

/// Eq. 1: `D_w = w / f'x · d`, `D_h = h / f'y · d`, with `(w, h)` the box size in the pixels of
/// the camera `intrinsics` describes (the virtual upright camera's `K'` when orientation
/// correction is on) and `d` the distance to the object in metres. Returns `[D_w, D_h]`.
///
/// ```
/// use ardet_core::{BBox, Intrinsics};
/// use ardet_scale::metric_size;
/// let k = Intrinsics::new(500.0, 400.0, 320.0, 240.0, 640, 480)?;
/// // A 100x80 px box seen 2 m away: 100/500·2 = 0.4 m wide, 80/400·2 = 0.4 m tall.
/// let size = metric_size(&BBox::new(10.0, 20.0, 110.0, 100.0)?, &k, 2.0);
/// assert_eq!(size, [0.4, 0.4]);
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[inline]
pub fn metric_size(bbox: &BBox, intrinsics: &Intrinsics, distance_m: f64) -> [f64; 2] {
    [
        bbox.width() / intrinsics.fx * distance_m,
        bbox.height() / intrinsics.fy * distance_m,
    ]
}

/// The median of `values`, reordering them: the middle value for an odd count, the mean of the
/// two middle values for an even count, `None` when empty. O(n) (a selection, not a sort).
/// NaNs are ordered by `f64::total_cmp` (the filter never passes any).
///
/// ```
/// use ardet_scale::median_in_place;
/// assert_eq!(median_in_place(&mut [3.0, 1.0, 2.0]), Some(2.0));
/// assert_eq!(median_in_place(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
/// assert_eq!(median_in_place(&mut []), None);
/// ```
pub fn median_in_place(values: &mut [f64]) -> Option<f64> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let k = n / 2;
    let (below, &mut upper, _) = values.select_nth_unstable_by(k, f64::total_cmp);
    if n % 2 == 1 {
        return Some(upper);
    }
    // Every element before `k` is ≤ the k-th: the lower middle value is their maximum.
    // (`below` holds k ≥ 1 elements here, so the fallback is never taken.)
    let lower = below
        .iter()
        .copied()
        .max_by(f64::total_cmp)
        .unwrap_or(upper);
    Some(0.5 * (lower + upper))
}

/// The key of `x` in `f64::total_cmp`'s order: `total_key(a) < total_key(b)` exactly when
/// `a.total_cmp(&b)` is `Less`. An involution on the bits: [`from_total_key`] undoes it.
#[inline]
fn total_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    // Negative values (sign bit set): flip the magnitude bits, so that larger magnitudes
    // order lower; positive values keep their bits (the same transform as `total_cmp`).
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// The value whose [`total_key`] is `key`.
#[inline]
fn from_total_key(key: i64) -> f64 {
    f64::from_bits((key ^ (((key >> 63) as u64) >> 1) as i64) as u64)
}

/// At most this many keys, [`select_key_pair`] hands over to the standard library's selection
/// (measured: 12 to 24 are equally fast on the scale benchmark).
const SMALL_SELECT: usize = 24;

/// The median of `a`, `b`, `c`.
#[inline]
fn median_of_3(a: i64, b: i64, c: i64) -> i64 {
    a.max(b).min(a.min(b).max(c))
}

/// Partitions `keys` into `dst` (of the same length) around `pivot`: the keys `< pivot` to the
/// front, in order, the others to the back; returns how many are `< pivot`.
///
/// Out of place, and without a branch on the data: each key is written at both cursors and
/// only the cursor of its side moves. Unlike an in-place partition, no store feeds a later
/// load, so consecutive keys do not wait on each other.
#[inline]
fn partition_into(keys: impl ExactSizeIterator<Item = i64>, dst: &mut [i64], pivot: i64) -> usize {
    let n = dst.len();
    assert_eq!(keys.len(), n, "partition_into: lengths differ");
    // Before the `j`-th key (from 0), `lower` keys went to the front and `j − lower` to the
    // back, whose next free slot is `upper_slot = n − 1 − (j − lower)`: so
    // `lower ≤ upper_slot ≤ n − 1`, both cursors index `dst`. Only after the last key can
    // `upper_slot` wrap below 0, and it is not used then.
    let (mut lower, mut upper_slot) = (0usize, n.wrapping_sub(1));
    for key in keys {
        debug_assert!(lower <= upper_slot && upper_slot < n);
        // SAFETY: `lower ≤ upper_slot < n = dst.len()` (above), for each of the `n` keys the
        // iterator yields (`ExactSizeIterator`, checked against `n`). Measured: with the two
        // bounds checks the scale benchmark's frame (10 boxes, 1,000 points) took 13.3 µs
        // instead of 11.9 µs.
        unsafe {
            *dst.get_unchecked_mut(lower) = key;
            *dst.get_unchecked_mut(upper_slot) = key;
        }
        let less = key < pivot;
        lower += less as usize;
        upper_slot = upper_slot.wrapping_sub(!less as usize);
    }
    lower
}

/// The `k`-th smallest (from 0) of `keys` and, if `with_lower` and `k ≥ 1`, the `(k − 1)`-th
/// (else a copy of the `k`-th); clobbers `keys` and `scratch` (at least as long).
///
/// A quickselect partitioning out of place ([`partition_into`]), from `keys` to `scratch` and
/// back in turn, around the median of the first, middle and last keys (under 40 keys), else
/// the median of three such medians of nine keys spread over the range (Tukey's ninther,
/// measured 0.4 µs faster per frame on the scale benchmark). Short ranges, and the
/// rare range whose pivot is its minimum (nothing is `<` it), go to `select_nth_unstable`.
/// The `(k − 1)`-th is the largest key below the `k`-th in the last range, or else the
/// largest of the last lower part set aside (still intact: later partitions only write the
/// ranges above it).
#[inline(always)]
fn select_key_pair(
    keys: &mut [i64],
    scratch: &mut [i64],
    k: usize,
    with_lower: bool,
) -> (i64, i64) {
    let n = keys.len();
    let (mut src, mut dst) = (keys, &mut scratch[..n]);
    let mut k = k;
    let mut set_aside: &[i64] = &[];
    loop {
        let n = src.len();
        let pivot = if n >= 40 {
            let e = n / 8;
            median_of_3(
                median_of_3(src[0], src[e], src[2 * e]),
                median_of_3(src[3 * e], src[n / 2], src[5 * e]),
                median_of_3(src[6 * e], src[7 * e], src[n - 1]),
            )
        } else {
            median_of_3(src[0], src[n / 2], src[n - 1])
        };
        let lower = if n <= SMALL_SELECT {
            0
        } else {
            partition_into(src.iter().copied(), dst, pivot)
        };
        if lower == 0 {
            // A short range, or the pivot is the minimum: `src` is intact (only `dst` was
            // written).
            let (below, &mut kth, _) = src.select_nth_unstable(k);
            if !with_lower {
                return (kth, kth);
            }
            let below_max = below.iter().chain(set_aside).copied().max().unwrap_or(kth);
            return (kth, below_max);
        }
        let (dst_lower, dst_upper) = dst.split_at_mut(lower);
        let (src_lower, src_upper) = src.split_at_mut(lower);
        if k < lower {
            (src, dst) = (dst_lower, src_lower);
        } else {
            k -= lower;
            set_aside = dst_lower;
            (src, dst) = (dst_upper, src_upper);
        }
    }
}

/// The median of `values` (not reordered), as [`median_in_place`] computes it, using the
/// scratch buffers `keys` and `scratch` (grown to `values.len()`, never shrunk). It selects
/// integer [`total_key`]s, in `f64::total_cmp`'s order: the same median bit for bit, faster.
#[inline(always)]
fn median_by_keys(values: &[f64], keys: &mut Vec<i64>, scratch: &mut Vec<i64>) -> Option<f64> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    for buf in [&mut *keys, &mut *scratch] {
        if buf.len() < n {
            buf.resize(n, 0);
        }
    }
    let (keys, scratch) = (&mut keys[..n], &mut scratch[..n]);
    for (key, &x) in keys.iter_mut().zip(values) {
        *key = total_key(x);
    }
    let (upper, lower) = select_key_pair(keys, scratch, n / 2, n % 2 == 0);
    Some(if n % 2 == 1 {
        from_total_key(upper)
    } else {
        0.5 * (from_total_key(lower) + from_total_key(upper))
    })
}

/// The component-wise median of `points` (spec §5.2's `loc`), `None` when empty.
///
/// Allocates one scratch buffer; [`PaperScaleFilter`] computes the same median (bit for bit)
/// in buffers it keeps instead.
///
/// ```
/// use ardet_scale::median_point;
/// use nalgebra::Point3;
/// let points = [Point3::new(0.0, 5.0, 1.0), Point3::new(1.0, 3.0, 9.0), Point3::new(9.0, 4.0, 2.0)];
/// assert_eq!(median_point(&points), Some(Point3::new(1.0, 4.0, 2.0)));
/// ```
pub fn median_point(points: &[Point3<f64>]) -> Option<Point3<f64>> {
    let mut scratch = Vec::with_capacity(points.len());
    let mut axis = |i: usize| {
        scratch.clear();
        scratch.extend(points.iter().map(|p| p[i]));
        median_in_place(&mut scratch)
    };
    Some(Point3::new(axis(0)?, axis(1)?, axis(2)?))
}

/// Configuration of [`PaperScaleFilter`] (spec §5.2's defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ScaleFilterConfig {
    /// A box with fewer points inside has no geometry and gets `no_geometry_p_scale`
    /// (default 3; 0 acts as 1, since the median of no points is undefined).
    pub min_points: usize,
    /// `p_scale` of a detection without geometry (spec §5.2: 1.0, configurable); in `[0, 1]`.
    pub no_geometry_p_scale: f64,
    /// `p_scale` of an implausible size (Eq. 2's 0.5); in `[0, 1]`.
    pub penalty: f64,
    /// Points with depth `z ≤ z_min_m` in the virtual camera are ignored (default 0.05 m);
    /// finite and `≥ 0`.
    pub z_min_m: f64,
    /// `false` measures geometry (for the map) but always gives `p_scale = 1`: the ablation
    /// rows with the map but without the scale filter.
    pub apply_penalty: bool,
    /// How `(D_w, D_h)` is computed (default: the paper's Eq. 1).
    pub size_estimator: SizeEstimator,
    /// Where `loc` comes from (default: the sparse points, as in the paper).
    pub geometry: GeometrySource,
}

impl Default for ScaleFilterConfig {
    fn default() -> Self {
        ScaleFilterConfig {
            min_points: 3,
            no_geometry_p_scale: 1.0,
            penalty: 0.5,
            z_min_m: 0.05,
            apply_penalty: true,
            size_estimator: SizeEstimator::Paper,
            geometry: GeometrySource::Points,
        }
    }
}

impl ScaleFilterConfig {
    /// Checks `penalty ∈ [0, 1]` and `z_min_m` finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), ScaleError> {
        if !(0.0..=1.0).contains(&self.penalty) {
            return Err(ScaleError::InvalidConfig {
                field: "penalty",
                expected: "in [0, 1]",
                value: self.penalty,
            });
        }
        if !(0.0..=1.0).contains(&self.no_geometry_p_scale) {
            return Err(ScaleError::InvalidConfig {
                field: "no_geometry_p_scale",
                expected: "in [0, 1]",
                value: self.no_geometry_p_scale,
            });
        }
        if !(self.z_min_m.is_finite() && self.z_min_m >= 0.0) {
            return Err(ScaleError::InvalidConfig {
                field: "z_min_m",
                expected: "finite and >= 0",
                value: self.z_min_m,
            });
        }
        Ok(())
    }
}

/// The paper's scale filter (paper §3.2, spec §5.2), an [`ardet_core::ScaleFilter`].
///
/// Per frame it projects every world point once into the camera the boxes live in
/// (`ctx.upright`: `world_from_camera` and `K'`), ignoring points at depth `z ≤ z_min_m` and
/// points with NaN or infinite coordinates. Per detection it selects the projections `(u, v)`
/// inside the box, borders included; with fewer than `min_points` it reports no geometry and
/// `p_scale = 1`.
/// Otherwise:
///
/// - `loc` = component-wise median of the selected 3D points (even count: mean of the two
///   middle values);
/// - `d = ‖loc − c‖`, `c` the camera centre;
/// - `(D_w, D_h)` by Eq. 1 ([`metric_size`]) from the box size in the virtual frame's pixels
///   (or by another [`SizeEstimator`], `config.size_estimator`: see [`crate::size`]);
/// - `p_scale` by Eq. 2 ([`p_scale`]) against the database range of the detection's label.
///
/// **Depth as the geometry source** (`config.geometry = GeometrySource::Depth`, the paper's
/// future work): `loc` comes from the frame's depth image ([`ardet_core::DepthView`]) instead
/// of the points. The statistic is the **median depth of the valid depth pixels whose centres
/// fall inside the box's central region** (the box shrunk to half its width and height about
/// its centre), and `loc` is the point at that depth on the ray through the box centre. Why:
/// background lies behind the object and shows through at the box's margins (around a
/// chair's legs, beside a lamp, above a low table), so a median over the whole box reads the
/// background once the object covers less than half of it, and a low percentile reads
/// whatever is nearest — a foreground occluder, the floor in front, the object's near edge.
/// The central region is mostly object for any box a detector draws around one. When fewer
/// than `min_points` valid pixels fall inside the central region (a small box on a coarse
/// depth image), the whole box is used; with fewer still there is no geometry. `n_points`
/// then counts depth pixels. A frame without a depth image is an error (a silent fall-back to
/// points would mislabel a measurement).
///
/// Choices where the paper is silent:
///
/// - **Median frame.** A component-wise median depends on the axes it is taken along, and the
///   AR world's axes are arbitrary (ARCore's yaw and origin are wherever tracking started). The
///   median is therefore taken along the axes of the virtual upright camera (x horizontal, y
///   down the image, z the optical axis) and mapped to the world: `loc = world_from_camera ·
///   median(points in camera)`. The result moves rigidly with the scene: moving the world
///   points and the camera by one rigid transform moves `loc` by it and leaves `d`, `D_w`,
///   `D_h` and `p_scale` unchanged. `d` is computed as `‖median in camera‖`, which equals
///   `‖loc − c‖`.
/// - The box is not clipped to the canvas and points are not required to project inside the
///   canvas: only "inside the box" selects.
/// - The database is consulted only when the penalty applies (`apply_penalty`); then every
///   detection's label must be in it, checked before any work so that an error leaves `out`
///   untouched. A missing label is [`ScaleError::NotInDatabase`] wrapped as
///   `ardet_core::Error::Stage { stage: ScaleFilter, .. }`.
///
/// Cost: one projection of every point per frame, bucketed by a counting sort (of point
/// indices) into a 16 x 16 grid of image cells; per box, a branch-free scan of the points in
/// the cells it overlaps (not of the whole frame) and three O(n) selections for the median,
/// on integer keys that order like `f64::total_cmp` (so the median is [`median_in_place`]'s,
/// bit for bit), by an out-of-place quickselect. On x86-64 CPUs with AVX2 (detected at run
/// time) the projection and the per-box work run in an AVX2 build of the same code, without
/// FMA, so the results do not depend on the CPU. Every buffer is kept in the filter, so
/// nothing is allocated per frame once the largest frame has been seen. About 10.5 µs for
/// 10 boxes and 1,000 points on the development machine (`bench_scale`).
#[derive(Clone)]
pub struct PaperScaleFilter {
    db: ScaleDb,
    config: ScaleFilterConfig,
    /// This frame's points, projected once and bucketed by image cell.
    points: ProjectedPoints,
    /// Per-box selection: camera-frame coordinates of the points inside the box.
    selected: [Vec<f64>; 3],
    /// One axis of the selection as [`total_key`]s, for the median.
    keys: Vec<i64>,
    /// Scratch of the median's selection.
    scratch: Vec<i64>,
    /// Depth values selected in one box (depth geometry source).
    depths: Vec<f64>,
}

impl fmt::Debug for PaperScaleFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PaperScaleFilter")
            .field("db", &self.db.origin())
            .field("config", &self.config)
            .field("points_this_frame", &self.points.len())
            .finish()
    }
}

impl Default for PaperScaleFilter {
    /// The shipped database with the default configuration.
    fn default() -> Self {
        PaperScaleFilter {
            db: ScaleDb::shipped(),
            config: ScaleFilterConfig::default(),
            points: ProjectedPoints::default(),
            selected: Default::default(),
            keys: Vec::new(),
            scratch: Vec::new(),
            depths: Vec::new(),
        }
    }
}

impl PaperScaleFilter {
    /// A filter judging sizes against `db`; fails on an invalid `config`.
    pub fn new(db: ScaleDb, config: ScaleFilterConfig) -> Result<Self, ScaleError> {
        config.validate()?;
        Ok(PaperScaleFilter {
            db,
            config,
            ..Self::default()
        })
    }

    /// The database in use.
    pub fn db(&self) -> &ScaleDb {
        &self.db
    }

    /// The configuration in use.
    pub fn config(&self) -> &ScaleFilterConfig {
        &self.config
    }

    /// `loc` of one box in the camera of `upright`, and how many points (or depth pixels) it
    /// rests on; `None` under `min_points`.
    #[inline(always)]
    fn locate(&mut self, bbox: &BBox, frame: &FrameGeometry<'_>) -> Option<(Point3<f64>, usize)> {
        let min_points = self.config.min_points.max(1);
        if let Some(depth) = &frame.depth {
            return self.locate_in_depth(bbox, depth, &frame.upright.intrinsics, min_points);
        }
        let count = self.points.select_in_box(bbox, &mut self.selected);
        if count < min_points {
            return None;
        }
        let (keys, scratch) = (&mut self.keys, &mut self.scratch);
        let [sx, sy, sz] = &self.selected;
        let median_in_camera = Point3::new(
            median_by_keys(&sx[..count], keys, scratch)?,
            median_by_keys(&sy[..count], keys, scratch)?,
            median_by_keys(&sz[..count], keys, scratch)?,
        );
        Some((median_in_camera, count))
    }

    /// The depth-image `loc` of one box (see the type's docs): the median depth of the box's
    /// central region, else of the whole box, on the ray through the box centre.
    fn locate_in_depth(
        &mut self,
        bbox: &BBox,
        depth: &DepthGeometry<'_>,
        k: &Intrinsics,
        min_points: usize,
    ) -> Option<(Point3<f64>, usize)> {
        let (x0, y0, x1, y1) = (bbox.x0, bbox.y0, bbox.x1, bbox.y1);
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
            return None;
        }
        let (cu, cv) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let (hw, hh) = (0.5 * (x1 - x0), 0.5 * (y1 - y0));
        let central = [cu - 0.5 * hw, cv - 0.5 * hh, cu + 0.5 * hw, cv + 0.5 * hh];
        let mut n = depth.select(central, &mut self.depths);
        if n < min_points {
            n = depth.select([x0, y0, x1, y1], &mut self.depths);
        }
        if n < min_points {
            return None;
        }
        let z = median_by_keys(&self.depths[..n], &mut self.keys, &mut self.scratch)?;
        Some((
            Point3::new((cu - k.cx) / k.fx * z, (cv - k.cy) / k.fy * z, z),
            n,
        ))
    }

    /// Geometry of one box from the current frame's projections or depth image (`None`
    /// under `min_points`).
    #[inline(always)]
    fn measure(&mut self, bbox: &BBox, frame: &FrameGeometry<'_>) -> Option<Geometry> {
        let (loc_in_camera, n_points) = self.locate(bbox, frame)?;
        let upright = frame.upright;
        Some(Geometry {
            loc: upright.world_from_virtual * loc_in_camera,
            distance_m: loc_in_camera.coords.norm(),
            size_m: estimate_size(
                self.config.size_estimator,
                bbox,
                &upright.intrinsics,
                &loc_in_camera,
                &frame.up,
            ),
            n_points,
        })
    }
}

/// What the per-box work needs of the frame.
struct FrameGeometry<'f> {
    upright: &'f UprightView,
    /// The unit up vector (against gravity) in the camera of `upright`; only the
    /// gravity-aware estimator reads it (zero otherwise).
    up: Vector3<f64>,
    /// The depth image, when it is the geometry source.
    depth: Option<DepthGeometry<'f>>,
}

impl<'f> FrameGeometry<'f> {
    fn new(
        frame: &'f ArFrame<'_>,
        upright: &'f UprightView,
        config: &ScaleFilterConfig,
    ) -> ardet_core::Result<Self> {
        let up = if config.size_estimator == SizeEstimator::Gravity {
            let g_world = frame.gravity.in_world(&frame.world_from_camera)?;
            -upright
                .world_from_virtual
                .rotation
                .inverse_transform_vector(&g_world)
        } else {
            Vector3::zeros()
        };
        let depth = match config.geometry {
            GeometrySource::Points => None,
            GeometrySource::Depth => {
                let view = frame.depth.ok_or_else(|| {
                    Error::stage(
                        StageKind::ScaleFilter,
                        ScaleError::NoDepth { frame: frame.index },
                    )
                })?;
                Some(DepthGeometry::new(view, &frame.intrinsics, upright))
            }
        };
        Ok(FrameGeometry { upright, up, depth })
    }
}

/// A depth image and the affine map from its pixels to the boxes' (upright) pixels.
struct DepthGeometry<'a> {
    view: DepthView<'a>,
    /// Depth pixel → box pixel (homogeneous, affine).
    box_from_depth: Matrix3<f64>,
    /// Box pixel → depth pixel.
    depth_from_box: Matrix3<f64>,
}

impl<'a> DepthGeometry<'a> {
    /// The depth camera shares the colour camera's pose, so a colour pixel maps to a depth
    /// pixel by `K_d · K⁻¹`, and a box pixel to a colour pixel by `A⁻¹`.
    fn new(view: DepthView<'a>, k: &Intrinsics, upright: &UprightView) -> Self {
        let depth_from_original = view.intrinsics().matrix() * k.inverse_matrix();
        let depth_from_box = depth_from_original * upright.original_from_upright.matrix();
        let original_from_depth = k.matrix() * view.intrinsics().inverse_matrix();
        let box_from_depth = upright.upright_from_original.matrix() * original_from_depth;
        DepthGeometry {
            view,
            box_from_depth,
            depth_from_box,
        }
    }

    /// The valid depths (metres) of the depth pixels whose centres map inside `rect`
    /// (`[x0, y0, x1, y1]` in box pixels, borders included), into `out` (grown as needed);
    /// returns how many.
    fn select(&self, rect: [f64; 4], out: &mut Vec<f64>) -> usize {
        let [x0, y0, x1, y1] = rect;
        let (w, h) = (self.view.width(), self.view.height());
        // The depth pixels to visit: the bounding rectangle of the rect's mapped corners.
        let (mut lo, mut hi) = (
            Point2::new(f64::MAX, f64::MAX),
            Point2::new(f64::MIN, f64::MIN),
        );
        for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
            let p = self.depth_from_box.transform_point(&Point2::new(x, y));
            lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        // Pixel `i` has its centre at `i + 0.5`; clamp before converting (no overflow).
        let first = |a: f64, n: u32| (a - 0.5).ceil().clamp(0.0, n as f64) as u32;
        let last = |b: f64, n: u32| (b - 0.5).floor().clamp(-1.0, n as f64 - 1.0) as i64;
        let (cx0, cy0) = (first(lo.x, w), first(lo.y, h));
        let (cx1, cy1) = (last(hi.x, w), last(hi.y, h));
        let mut n = 0;
        for y in cy0 as i64..=cy1 {
            for x in cx0 as i64..=cx1 {
                let (x, y) = (x as u32, y as u32);
                let Some(z) = self.view.at(x, y) else {
                    continue;
                };
                let p = self
                    .box_from_depth
                    .transform_point(&Point2::new(x as f64 + 0.5, y as f64 + 0.5));
                if p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1 {
                    if n == out.len() {
                        out.push(0.0);
                    }
                    out[n] = z as f64;
                    n += 1;
                }
            }
        }
        n
    }
}

impl ScaleFilter for PaperScaleFilter {
    fn assess(
        &mut self,
        ctx: &ScaleContext<'_, '_>,
        detections: &[Detection],
        out: &mut Vec<ScaleAssessment>,
    ) -> ardet_core::Result<()> {
        if detections.is_empty() {
            return Ok(());
        }
        if self.config.apply_penalty {
            for d in detections {
                self.db
                    .range(d.label)
                    .map_err(|e| Error::stage(StageKind::ScaleFilter, e))?;
            }
        }
        let frame = FrameGeometry::new(ctx.frame, ctx.upright, &self.config)?;
        if frame.depth.is_none() {
            self.points
                .project(ctx.frame.points_in_world, ctx.upright, self.config.z_min_m);
        }
        let n = self.points.len();
        for axis in &mut self.selected {
            if axis.len() < n {
                axis.resize(n, 0.0);
            }
        }
        for buf in [&mut self.keys, &mut self.scratch] {
            if buf.len() < n {
                buf.resize(n, 0);
            }
        }
        out.reserve(detections.len());
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (detected just above), all `measure_all_avx2` requires.
            return unsafe { self.measure_all_avx2(detections, &frame, out) };
        }
        self.measure_all(detections, &frame, out)
    }
}

impl PaperScaleFilter {
    /// [`Self::measure_all`] compiled for AVX2 (wider integer and float vectors; no FMA, so
    /// the results are bit for bit those of [`Self::measure_all`]). Measured: 0.4 µs of the
    /// scale benchmark's 10.8 µs (10 boxes, 1,000 points).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn measure_all_avx2(
        &mut self,
        detections: &[Detection],
        frame: &FrameGeometry<'_>,
        out: &mut Vec<ScaleAssessment>,
    ) -> ardet_core::Result<()> {
        self.measure_all(detections, frame, out)
    }

    /// Geometry and `p_scale` of every detection, appended to `out`, once the frame's points
    /// are projected and the buffers grown.
    #[inline(always)]
    fn measure_all(
        &mut self,
        detections: &[Detection],
        frame: &FrameGeometry<'_>,
        out: &mut Vec<ScaleAssessment>,
    ) -> ardet_core::Result<()> {
        for d in detections {
            let geometry = self.measure(&d.bbox, frame);
            let p = match (&geometry, self.config.apply_penalty) {
                (Some(g), true) => {
                    let range = self
                        .db
                        .range(d.label)
                        .map_err(|e| Error::stage(StageKind::ScaleFilter, e))?;
                    p_scale(range, g.size_m, self.config.penalty)
                }
                (None, true) => self.config.no_geometry_p_scale,
                (_, false) => 1.0,
            };
            out.push(ScaleAssessment {
                p_scale: p,
                geometry,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
