//! 3D evaluation of gravity-aligned boxes: exact 3D IoU and ScanNet-style average precision at
//! a 3D IoU threshold (0.25 and 0.5 in the ScanNet tables, [`SCANNET_IOU_THRESHOLDS`]).
//!
//! - [`GravityBox`] is a box that can only turn about the vertical: ardet's world frame is in
//!   metres, right-handed, **+y up** (gravity is −y, spec §3).
//! - [`iou_3d`] is exact: the footprints are intersected as convex polygons in the x–z plane
//!   and multiplied by the vertical overlap.
//! - [`average_precision_3d`] follows `eval_det` / `eval_det_cls` of VoteNet's
//!   `utils/eval_det.py` (which mmdetection3d's `indoor_eval` copies) with
//!   `use_07_metric=False`; [`match_3d`] exposes its matching. Every point where this module
//!   departs from VoteNet is listed in [`average_precision_3d`]'s documentation.
//!
//! ```
//! use ardet_eval::boxes3d::{GravityBox, Prediction3d, Truth3d, average_precision_3d, iou_3d};
//!
//! let cube = GravityBox { center: [0.0, 0.5, 0.0], size: [1.0, 1.0, 1.0], yaw: 0.0 };
//! let moved = GravityBox { center: [0.5, 0.5, 0.0], ..cube };
//! assert!((iou_3d(&cube, &moved) - 1.0 / 3.0).abs() < 1e-12);
//!
//! let truth = [Truth3d { scene: 7, category: 62, bbox: cube }];
//! let predictions = [Prediction3d { scene: 7, category: 62, score: 0.9, bbox: moved }];
//! let at_25 = average_precision_3d(&predictions, &truth, 0.25)?;
//! let at_50 = average_precision_3d(&predictions, &truth, 0.5)?;
//! assert_eq!((at_25.mean, at_50.mean), (1.0, 0.0));
//! # Ok::<(), ardet_eval::Error>(())
//! ```

use std::cmp::Ordering;
use std::collections::{BTreeMap, HashMap};

use ardet_core::limits::{MAX_COORDINATE_M, MAX_OBJECT_SIZE_M};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::numpy;

/// The two 3D IoU thresholds of the ScanNet / SUN RGB-D tables (`AP@0.25`, `AP@0.5`).
pub const SCANNET_IOU_THRESHOLDS: [f64; 2] = [0.25, 0.5];

/// A box aligned with gravity: upright, turned by `yaw` about the world's +y axis.
///
/// The box's own axes in the world are those of the rotation
/// `R = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw)` (nalgebra, right-handed):
///
/// - own x = `R·x̂` = `(cos yaw, 0, −sin yaw)` (so `yaw = +90°` turns x onto −z),
/// - own y = world +y,
/// - own z = `R·ẑ` = `(sin yaw, 0, cos yaw)`.
///
/// A point of the box is `center + R·(lx, ly, lz)` with `|lx| ≤ size[0]/2`, `|ly| ≤ size[1]/2`,
/// `|lz| ≤ size[2]/2`. Yaw and `yaw + π` describe the same box, as does a yaw of 90° with
/// width and depth swapped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GravityBox {
    /// Centre of the box in the world, metres.
    pub center: [f64; 3],
    /// `[width, height, depth]`, metres: width along the box's own x, height along world y,
    /// depth along the box's own z.
    pub size: [f64; 3],
    /// Rotation about world +y, radians (right-handed: x → −z for `yaw = +π/2`).
    pub yaw: f64,
}

impl GravityBox {
    /// The eight corners in the world: the bottom face (`y = center.y − height/2`) first, then
    /// the top face, each in the box's own `(x, z)` order `(−, −)`, `(+, −)`, `(+, +)`,
    /// `(−, +)`; corner `i + 4` is corner `i` lifted by the height. Seen as points `(x, z)`,
    /// each face runs counter-clockwise (positive shoelace area `Σ x_i·z_{i+1} − x_{i+1}·z_i`).
    pub fn corners(&self) -> [[f64; 3]; 8] {
        let footprint = self.footprint([0.0, 0.0]);
        let half_h = self.size[1] / 2.0;
        let mut out = [[0.0; 3]; 8];
        for (i, [x, z]) in footprint.into_iter().enumerate() {
            out[i] = [x, self.center[1] - half_h, z];
            out[i + 4] = [x, self.center[1] + half_h, z];
        }
        out
    }

    /// `width · height · depth`, cubic metres.
    pub fn volume(&self) -> f64 {
        self.size[0] * self.size[1] * self.size[2]
    }

    /// Checks the box: `center` finite and within ±[`MAX_COORDINATE_M`], every `size` finite,
    /// `> 0` and at most [`MAX_OBJECT_SIZE_M`], `yaw` finite. `field` names the box in the
    /// error, e.g. `predictions[3].bbox` gives `predictions[3].bbox.size: …`.
    pub fn validate(&self, field: &str) -> Result<()> {
        if !self.center.iter().all(|c| c.is_finite()) {
            return Err(Error::boxes3d(format!("{field}.center"), "not finite"));
        }
        if self.center.iter().any(|c| c.abs() > MAX_COORDINATE_M) {
            return Err(Error::boxes3d(
                format!("{field}.center"),
                format!("beyond ±{MAX_COORDINATE_M} m"),
            ));
        }
        if !self.size.iter().all(|s| s.is_finite()) {
            return Err(Error::boxes3d(format!("{field}.size"), "not finite"));
        }
        if !self.size.iter().all(|&s| s > 0.0) {
            return Err(Error::boxes3d(
                format!("{field}.size"),
                "every extent must be > 0",
            ));
        }
        if self.size.iter().any(|&s| s > MAX_OBJECT_SIZE_M) {
            return Err(Error::boxes3d(
                format!("{field}.size"),
                format!("larger than {MAX_OBJECT_SIZE_M} m"),
            ));
        }
        if !self.yaw.is_finite() {
            return Err(Error::boxes3d(format!("{field}.yaw"), "not finite"));
        }
        Ok(())
    }

    /// Finite with positive sizes: the boxes [`iou_3d`] computes an overlap for.
    fn is_proper(&self) -> bool {
        self.center.iter().all(|c| c.is_finite())
            && self.size.iter().all(|&s| s.is_finite() && s > 0.0)
            && self.yaw.is_finite()
    }

    /// The footprint `(x − origin.x, z − origin.z)`, counter-clockwise, in [`Self::corners`]'
    /// order.
    fn footprint(&self, origin: [f64; 2]) -> [[f64; 2]; 4] {
        let (sin, cos) = self.yaw.sin_cos();
        let (hx, hz) = (self.size[0] / 2.0, self.size[2] / 2.0);
        let (cx, cz) = (self.center[0] - origin[0], self.center[2] - origin[1]);
        [(-hx, -hz), (hx, -hz), (hx, hz), (-hx, hz)]
            .map(|(lx, lz)| [cx + cos * lx + sin * lz, cz - sin * lx + cos * lz])
    }

    /// Half the footprint's diagonal: no point of the footprint is farther from the centre.
    fn footprint_radius(&self) -> f64 {
        self.size[0].hypot(self.size[2]) / 2.0
    }
}

/// Exact 3D IoU of two gravity-aligned boxes, in `[0, 1]`, never NaN.
///
/// The intersection is the area of the two footprints' intersection in the x–z plane
/// (Sutherland–Hodgman: one footprint clipped by the four edges of the other, both convex and
/// counter-clockwise; parallel, identical, touching and nested footprints need no special case)
/// times the overlap of the vertical extents; `IoU = ∩ / (V_a + V_b − ∩)`. Both footprints are
/// expressed relative to `a`'s centre first, so large world coordinates lose no precision.
///
/// Boxes with touching faces give 0 up to rounding (an area of the order of 1e-16 m²). A box
/// that is not finite or has a size ≤ 0 overlaps nothing: the IoU is 0 (use
/// [`GravityBox::validate`] to reject such boxes instead).
pub fn iou_3d(a: &GravityBox, b: &GravityBox) -> f64 {
    let intersection = intersection_volume(a, b);
    if intersection <= 0.0 {
        return 0.0;
    }
    let union = a.volume() + b.volume() - intersection;
    let iou = intersection / union;
    if iou.is_finite() {
        iou.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The volume `a` and `b` share, in `[0, min(V_a, V_b)]`; 0 unless both are proper boxes.
pub(crate) fn intersection_volume(a: &GravityBox, b: &GravityBox) -> f64 {
    if !a.is_proper() || !b.is_proper() {
        return 0.0;
    }
    let top = (a.center[1] + a.size[1] / 2.0).min(b.center[1] + b.size[1] / 2.0);
    let bottom = (a.center[1] - a.size[1] / 2.0).max(b.center[1] - b.size[1] / 2.0);
    let height = top - bottom;
    if height.is_nan() || height <= 0.0 {
        return 0.0;
    }
    let origin = [a.center[0], a.center[2]];
    let (dx, dz) = (b.center[0] - origin[0], b.center[2] - origin[1]);
    if dx.hypot(dz) >= a.footprint_radius() + b.footprint_radius() {
        return 0.0;
    }
    let area = convex_intersection_area(&a.footprint(origin), &b.footprint(origin));
    let volume = area * height;
    if volume.is_finite() {
        volume.clamp(0.0, a.volume().min(b.volume()))
    } else {
        0.0
    }
}

/// `u × v`, the z component of the cross product of two plane vectors.
fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

/// Area of the intersection of two convex, counter-clockwise polygons (Sutherland–Hodgman).
fn convex_intersection_area(subject: &[[f64; 2]], clip: &[[f64; 2]]) -> f64 {
    let mut polygon: Vec<[f64; 2]> = subject.to_vec();
    let mut clipped: Vec<[f64; 2]> = Vec::with_capacity(subject.len() + clip.len());
    for (i, &p) in clip.iter().enumerate() {
        let q = clip[(i + 1) % clip.len()];
        let edge = [q[0] - p[0], q[1] - p[1]];
        // Signed distance (times |edge|) of a point to the left of p → q: ≥ 0 is inside.
        let side = |v: [f64; 2]| cross(edge, [v[0] - p[0], v[1] - p[1]]);
        clipped.clear();
        let mut prev = polygon[polygon.len() - 1];
        let mut prev_side = side(prev);
        for &cur in &polygon {
            let cur_side = side(cur);
            if (cur_side >= 0.0) != (prev_side >= 0.0) {
                // One side is ≥ 0 and the other < 0, so the denominator is > 0.
                let t = prev_side / (prev_side - cur_side);
                clipped.push([
                    prev[0] + (cur[0] - prev[0]) * t,
                    prev[1] + (cur[1] - prev[1]) * t,
                ]);
            }
            if cur_side >= 0.0 {
                clipped.push(cur);
            }
            prev = cur;
            prev_side = cur_side;
        }
        std::mem::swap(&mut polygon, &mut clipped);
        if polygon.len() < 3 {
            return 0.0;
        }
    }
    let mut twice_area = 0.0;
    for (i, &v) in polygon.iter().enumerate() {
        twice_area += cross(v, polygon[(i + 1) % polygon.len()]);
    }
    (twice_area / 2.0).max(0.0)
}

/// A detected 3D box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prediction3d {
    /// The scene (scan, session) the box belongs to; boxes of different scenes never match.
    pub scene: u64,
    /// Category id.
    pub category: u32,
    /// Confidence in `[0, 1]`.
    pub score: f64,
    /// The box.
    pub bbox: GravityBox,
}

/// A ground-truth 3D box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Truth3d {
    /// The scene (scan, session) the box belongs to.
    pub scene: u64,
    /// Category id.
    pub category: u32,
    /// The box.
    pub bbox: GravityBox,
}

/// Average precision at one 3D IoU threshold, per category and averaged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ap3d {
    /// The threshold: a match needs `IoU > iou_threshold` (strictly, as VoteNet).
    pub iou_threshold: f64,
    /// `(category, AP)` for every category with ground truth, ascending category id. A
    /// category with ground truth and no prediction has AP 0.
    pub per_category: Vec<(u32, f64)>,
    /// Mean of `per_category`'s APs (numpy's `np.mean`, bit for bit); `-1` when no category
    /// has ground truth (undefined, as pycocotools' `-1.000`).
    pub mean: f64,
    /// `(category, recall)` over all predictions (VoteNet's `rec[-1]`: true positives / ground
    /// truth), the same categories in the same order as `per_category`; 0 without predictions.
    pub recall: Vec<(u32, f64)>,
    /// Mean of `recall` (VoteNet's `AR`); `-1` when no category has ground truth.
    pub mean_recall: f64,
    /// Categories that have predictions but no ground truth, ascending: left out of
    /// `per_category`, `recall` and both means (VoteNet would give them AP NaN, see
    /// [`average_precision_3d`]).
    pub categories_without_truth: Vec<u32>,
}

/// Which ground truth each prediction matches at `iou_threshold`: `result[i]` is
/// `Some(j)` when `predictions[i]` is a true positive matching `truth[j]`, `None` when it is a
/// false positive.
///
/// VoteNet's greedy rule (`eval_det_cls`): the predictions of each category are taken by
/// descending score (ties in input order); a prediction's candidate is the ground truth of the
/// same scene and category with the largest IoU (the first such in `truth` order on a tie); it
/// is a true positive when that IoU is `> iou_threshold` and the candidate is not matched yet,
/// otherwise a false positive — also when the candidate is taken and another ground truth would
/// have been over the threshold (a duplicate of a matched object counts as a false positive).
///
/// Precision and recall at a confidence `c` follow: the true positives are the `Some` among the
/// predictions with `score ≥ c`, since a prediction's match never depends on lower scores.
///
/// # Errors
/// [`Error::Boxes3d`] naming the field (`predictions[3].bbox.size`, `truth[0].bbox.yaw`,
/// `predictions[1].score`, `iou_threshold`) when a box fails [`GravityBox::validate`], a score
/// is not in `[0, 1]` or the threshold is not in `[0, 1]`.
pub fn match_3d(
    predictions: &[Prediction3d],
    truth: &[Truth3d],
    iou_threshold: f64,
) -> Result<Vec<Option<usize>>> {
    validate_inputs(predictions, truth, iou_threshold)?;
    Ok(greedy_matches(
        predictions,
        truth,
        iou_threshold,
        &by_descending_score(predictions),
    ))
}

/// VoteNet's ScanNet / SUN RGB-D average precision at one 3D IoU threshold (use
/// [`SCANNET_IOU_THRESHOLDS`] for the usual two).
///
/// Per category, the predictions are matched as in [`match_3d`]; with `tp`, `fp` the running
/// counts in descending score order and `npos` the category's ground truth, `rec = tp / npos`,
/// `prec = tp / max(tp + fp, ε)`, and the AP is VOC's all-point area (`voc_ap` with
/// `use_07_metric=False`): with sentinels `mrec = [0, rec…, 1]`, `mpre = [0, prec…, 0]`, the
/// precision envelope `mpre[i−1] = max(mpre[i−1], mpre[i])` from the end, then
/// `Σ (mrec[i+1] − mrec[i])·mpre[i+1]` over the `i` where the recall changes. The mean is
/// `np.mean` over the categories with ground truth.
///
/// Where this departs from VoteNet's `eval_det` (`eval_det_multiprocessing`, as its
/// `ap_helper.py` calls it):
///
/// - **Ties in score** keep input order (a stable sort); VoteNet's `np.argsort(-confidence)`
///   is quicksort, whose tie order is unspecified.
/// - **A category with predictions but no ground truth** is left out (listed in
///   [`Ap3d::categories_without_truth`]). VoteNet evaluates it with `npos = 0`, so
///   `rec = 0/0 = NaN`, its AP is NaN and so is its `mAP`; mmdetection3d's `indoor_eval` does
///   the same. Leaving it out gives the number VoteNet prints whenever it prints one.
/// - **No ground truth at all**: `mean` and `mean_recall` are `-1` (VoteNet: NaN or an
///   empty mean).
/// - The final `Σ` adds left to right where numpy's `np.sum` adds pairwise: the AP may
///   differ from VoteNet's in the last bits when a category has more than 8 recall steps.
/// - The IoU is [`iou_3d`]. VoteNet's `get_iou_obb` (`box3d_iou` of corner boxes: the
///   footprint polygons' intersection times the vertical overlap) is the same quantity;
///   ScanNet's boxes there are axis-aligned, which is `yaw = 0` here.
///
/// # Errors
/// As [`match_3d`].
pub fn average_precision_3d(
    predictions: &[Prediction3d],
    truth: &[Truth3d],
    iou_threshold: f64,
) -> Result<Ap3d> {
    validate_inputs(predictions, truth, iou_threshold)?;
    let order = by_descending_score(predictions);
    let matches = greedy_matches(predictions, truth, iou_threshold, &order);

    let mut npos: BTreeMap<u32, usize> = BTreeMap::new();
    for t in truth {
        *npos.entry(t.category).or_default() += 1;
    }
    // Per category, true positive or not, in descending score order.
    let mut hits: BTreeMap<u32, Vec<bool>> = BTreeMap::new();
    for &i in &order {
        hits.entry(predictions[i].category)
            .or_default()
            .push(matches[i].is_some());
    }

    let mut per_category = Vec::with_capacity(npos.len());
    let mut recall = Vec::with_capacity(npos.len());
    for (&category, &n) in &npos {
        let category_hits = hits.get(&category).map_or(&[][..], Vec::as_slice);
        let (ap, rec) = voc_ap(category_hits, n);
        per_category.push((category, ap));
        recall.push((category, rec));
    }
    let categories_without_truth = hits
        .keys()
        .copied()
        .filter(|c| !npos.contains_key(c))
        .collect();
    let aps: Vec<f64> = per_category.iter().map(|&(_, ap)| ap).collect();
    let recalls: Vec<f64> = recall.iter().map(|&(_, r)| r).collect();
    Ok(Ap3d {
        iou_threshold,
        mean: numpy::mean(&aps).unwrap_or(-1.0),
        mean_recall: numpy::mean(&recalls).unwrap_or(-1.0),
        per_category,
        recall,
        categories_without_truth,
    })
}

/// VOC all-point AP (`voc_ap(rec, prec, use_07_metric=False)`) of one category's predictions
/// in descending score order (`true` = true positive) against `npos ≥ 1` ground truth, and the
/// final recall (0 without predictions).
fn voc_ap(hits: &[bool], npos: usize) -> (f64, f64) {
    let npos = npos as f64;
    let mut mrec = Vec::with_capacity(hits.len() + 2);
    let mut mpre = Vec::with_capacity(hits.len() + 2);
    mrec.push(0.0);
    mpre.push(0.0);
    let (mut tp, mut fp) = (0.0_f64, 0.0_f64);
    for &hit in hits {
        if hit {
            tp += 1.0;
        } else {
            fp += 1.0;
        }
        mrec.push(tp / npos);
        mpre.push(tp / (tp + fp).max(f64::EPSILON));
    }
    let final_recall = tp / npos;
    mrec.push(1.0);
    mpre.push(0.0);
    for i in (1..mpre.len()).rev() {
        mpre[i - 1] = mpre[i - 1].max(mpre[i]);
    }
    let mut ap = 0.0;
    for i in 0..mrec.len() - 1 {
        if mrec[i + 1] != mrec[i] {
            ap += (mrec[i + 1] - mrec[i]) * mpre[i + 1];
        }
    }
    (ap, final_recall)
}

/// Indices of `predictions` by descending score, ties in input order.
fn by_descending_score(predictions: &[Prediction3d]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..predictions.len()).collect();
    // Scores are validated finite, so `partial_cmp` is total here (and −0 ties with +0).
    order.sort_by(|&i, &j| {
        predictions[j]
            .score
            .partial_cmp(&predictions[i].score)
            .unwrap_or(Ordering::Equal)
    });
    order
}

/// VoteNet's greedy matching in `order`: per prediction (input index) the matched truth.
fn greedy_matches(
    predictions: &[Prediction3d],
    truth: &[Truth3d],
    iou_threshold: f64,
    order: &[usize],
) -> Vec<Option<usize>> {
    let mut candidates: HashMap<(u64, u32), Vec<usize>> = HashMap::new();
    for (j, t) in truth.iter().enumerate() {
        candidates.entry((t.scene, t.category)).or_default().push(j);
    }
    let mut matches = vec![None; predictions.len()];
    let mut detected = vec![false; truth.len()];
    for &i in order {
        let p = &predictions[i];
        let Some(js) = candidates.get(&(p.scene, p.category)) else {
            continue;
        };
        // `ovmax = -inf; if iou > ovmax: ovmax, jmax = iou, j`: the first of the largest.
        let mut best: Option<(f64, usize)> = None;
        for &j in js {
            let iou = iou_3d(&p.bbox, &truth[j].bbox);
            if best.is_none_or(|(max, _)| iou > max) {
                best = Some((iou, j));
            }
        }
        if let Some((iou, j)) = best
            && iou > iou_threshold
            && !detected[j]
        {
            detected[j] = true;
            matches[i] = Some(j);
        }
    }
    matches
}

/// Every box valid, every score and the threshold in `[0, 1]`.
fn validate_inputs(
    predictions: &[Prediction3d],
    truth: &[Truth3d],
    iou_threshold: f64,
) -> Result<()> {
    if !(0.0..=1.0).contains(&iou_threshold) {
        return Err(Error::boxes3d(
            "iou_threshold",
            format!("{iou_threshold} is not in [0, 1]"),
        ));
    }
    for (i, p) in predictions.iter().enumerate() {
        if !(0.0..=1.0).contains(&p.score) {
            return Err(Error::boxes3d(
                format!("predictions[{i}].score"),
                format!("{} is not in [0, 1]", p.score),
            ));
        }
        p.bbox.validate(&format!("predictions[{i}].bbox"))?;
    }
    for (j, t) in truth.iter().enumerate() {
        t.bbox.validate(&format!("truth[{j}].bbox"))?;
    }
    Ok(())
}

#[cfg(test)]
#[path = "boxes3d_tests.rs"]
mod tests;
