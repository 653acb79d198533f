//! 2D multi-object tracking metrics: CLEAR MOT and the identity metrics as py-motmetrics 1.4.0
//! computes them, HOTA as TrackEval 1.3.0 does, over one or several sequences at once.
//!
//! The workspace test `tracking_cross_check` runs both references (pinned in
//! `scripts/requirements.txt` and `scripts/requirements-nodeps.txt`) on randomised sequences
//! and asserts every number of [`TrackingMetrics`] equal to theirs to 1e-9, every count exactly.
//!
//! # Similarity
//! A ground-truth box and a hypothesis box are compared by their IoU in continuous pixel
//! coordinates, `inter / (area_gt + area_hyp − inter)` (no `+1`), which is **0 when their
//! categories differ** — so one combined evaluation is class-aware — and 0 when they do not
//! overlap (a zero-area box never overlaps). See [`box_iou`].
//!
//! # CLEAR MOT and identity (py-motmetrics 1.4.0)
//! One `MOTAccumulator` per sequence; per frame the distance is `d = 1 − IoU`, and a pair is
//! matchable when `d ≤ 1 − iou_threshold` (motmetrics' `iou_matrix(..., max_iou)` sets NaN
//! where `d > max_iou`, both sides computed in `f64` as written). Per frame, as
//! `MOTAccumulator.update`:
//! 1. every ground truth whose last matched hypothesis is present, unmatched and still
//!    matchable keeps it (a `MATCH`), in the frame's order of ground truths;
//! 2. the rest are matched by a minimum-cost assignment on the distances (motmetrics' scipy
//!    solver: not-matchable pairs cost `2·r·c + 1` with `r = min(#gt, #hyp)`, `c = max|d| + 1`,
//!    and are dropped afterwards), a match whose ground truth was last matched to another
//!    hypothesis being a `SWITCH` (an id switch);
//! 3. unmatched ground truths are misses, unmatched hypotheses false positives.
//!
//! MOTA = 1 − (misses + switches + false positives) / #gt boxes. **MOTP is motmetrics' mean
//! distance** `Σ (1 − IoU) / #matches` over matched pairs — lower is better, 0 for a perfect
//! localisation — not the IoU. Fragmentations are motmetrics' `num_fragmentations`: per ground
//! truth track, the number of times it goes from tracked to missed between its first and last
//! tracked frame (frames where it is absent do not count). A track is mostly tracked when
//! matched in ≥ 80 % of the frames where it is present.
//!
//! IDF1, IDP, IDR: motmetrics' global min-cost assignment of ground-truth ids to hypothesis
//! ids, where a pair's count is the number of frames in which the two are matchable (whether
//! or not they were matched); IDTP is the best total, IDFN = #gt − IDTP, IDFP = #hyp − IDTP.
//!
//! Several sequences (ids are per sequence) combine as `compute_many(...,
//! generate_overall=True)`'s `OVERALL` row: counts add up and the ratios are recomputed from
//! them, except MOTP, which motmetrics merges as `Σ motp_s · matches_s / Σ matches_s` — so
//! **MOTP is NaN as soon as one sequence has no match** (its `motp_s` is 0/0). Ratios with a
//! zero denominator are IEEE `0/0 = NaN`, `x/0 = ±∞` as in motmetrics' `quiet_divide`: MOTA is
//! NaN without any box, −∞ with hypotheses but no ground truth.
//!
//! # HOTA (TrackEval 1.3.0)
//! `HOTA().eval_sequence` per sequence, then `combine_sequences`: for each
//! α ∈ [`HOTA_ALPHAS`] (0.05 … 0.95), per frame the Hungarian assignment maximises
//! `global_alignment_score × IoU` and a pair counts as a true positive when
//! `IoU ≥ α − ε` (`ε = f64::EPSILON`); DetA, AssA, LocA and HOTA = √(DetA·AssA) follow with
//! TrackEval's denominators (`max(1, …)`, LocA's `max(1e-10, …)`, so LocA is 1 without any
//! true positive). The scalar `hota`, `deta`, `assa`, `loca` are the means over the 19 α, as
//! TrackEval's summary reports them; [`HotaCurves`] holds the per-α values.
//!
//! ```
//! use ardet_eval::tracking::{TrackedBox, TrackingConfig, TrackingFrame, evaluate_tracking};
//!
//! let b = |id, x: f64| TrackedBox { id, category: 0, bbox: [x, 0.0, x + 10.0, 10.0] };
//! // One sequence of three frames; the tracker follows the object perfectly.
//! let frames: Vec<TrackingFrame> = (0..3)
//!     .map(|t| TrackingFrame { gt: vec![b(1, t as f64)], hyp: vec![b(7, t as f64)] })
//!     .collect();
//! let m = evaluate_tracking(&[frames], &TrackingConfig::default())?;
//! assert_eq!((m.mota, m.idf1, m.hota, m.motp), (1.0, 1.0, 1.0, 0.0));
//! assert_eq!((m.num_gt, m.matches, m.id_switches), (3, 3, 0));
//! # Ok::<(), ardet_eval::Error>(())
//! ```

mod assignment;
mod clear;
mod hota;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use assignment::{AssignmentSolver, MAX_COST, linear_sum_assignment};

/// One box of a frame: a ground-truth object or a tracker hypothesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackedBox {
    /// Track id, unique within a frame (per side); ids are per sequence.
    pub id: u64,
    /// Category: boxes of different categories never match.
    pub category: u32,
    /// `[x0, y0, x1, y1]` in pixels, `x0 ≤ x1`, `y0 ≤ y1`.
    pub bbox: [f64; 4],
}

/// The ground truth and the tracker's output of one frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackingFrame {
    /// Ground-truth boxes, in any order (the order is the one motmetrics sees).
    pub gt: Vec<TrackedBox>,
    /// Hypotheses.
    pub hyp: Vec<TrackedBox>,
}

/// Parameters of [`evaluate_tracking`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingConfig {
    /// IoU at which a pair becomes matchable for CLEAR MOT and the identity metrics (HOTA uses
    /// its own α range): `0 < iou_threshold ≤ 1`, default 0.5.
    pub iou_threshold: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        TrackingConfig { iou_threshold: 0.5 }
    }
}

/// Number of localisation thresholds α of HOTA.
pub const NUM_ALPHAS: usize = 19;

/// HOTA's α: `np.arange(0.05, 0.99, 0.05)` bit for bit (numpy fills `start + i·step`).
pub const HOTA_ALPHAS: [f64; NUM_ALPHAS] = {
    let mut a = [0.0; NUM_ALPHAS];
    let mut i = 0;
    while i < NUM_ALPHAS {
        a[i] = 0.05 + i as f64 * 0.05;
        i += 1;
    }
    a
};

/// HOTA's sub-metrics at each α of [`HOTA_ALPHAS`] (TrackEval's array fields, combined over
/// the sequences).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HotaCurves {
    /// HOTA = √(DetA·AssA).
    pub hota: [f64; NUM_ALPHAS],
    /// DetA = TP / max(1, TP + FN + FP).
    pub deta: [f64; NUM_ALPHAS],
    /// AssA: association Jaccard of the matched track pairs, averaged over true positives.
    pub assa: [f64; NUM_ALPHAS],
    /// DetRe = TP / max(1, TP + FN).
    pub det_re: [f64; NUM_ALPHAS],
    /// DetPr = TP / max(1, TP + FP).
    pub det_pr: [f64; NUM_ALPHAS],
    /// AssRe.
    pub ass_re: [f64; NUM_ALPHAS],
    /// AssPr.
    pub ass_pr: [f64; NUM_ALPHAS],
    /// LocA: mean IoU of the true positives (1 without any).
    pub loca: [f64; NUM_ALPHAS],
    /// OWTA = √(DetRe·AssA).
    pub owta: [f64; NUM_ALPHAS],
    /// True positives.
    pub true_positives: [u64; NUM_ALPHAS],
    /// False negatives.
    pub false_negatives: [u64; NUM_ALPHAS],
    /// False positives.
    pub false_positives: [u64; NUM_ALPHAS],
}

/// Every metric of [`evaluate_tracking`]; see the [module docs](self) for their definitions.
///
/// The CLEAR MOT and identity fields are py-motmetrics' `OVERALL` row (its names in brackets),
/// the HOTA fields TrackEval's combined sequences.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackingMetrics {
    /// MOTA (`mota`).
    pub mota: f64,
    /// MOTP as motmetrics reports it: mean distance 1 − IoU of the matches (`motp`).
    pub motp: f64,
    /// IDF1 = 2·IDTP / (#gt + #hyp) (`idf1`).
    pub idf1: f64,
    /// IDP = IDTP / (IDTP + IDFP) (`idp`).
    pub idp: f64,
    /// IDR = IDTP / (IDTP + IDFN) (`idr`).
    pub idr: f64,
    /// Detection precision, matches / (matches + false positives) (`precision`).
    pub precision: f64,
    /// Detection recall, matches / #gt (`recall`).
    pub recall: f64,
    /// HOTA, mean over α.
    pub hota: f64,
    /// DetA, mean over α.
    pub deta: f64,
    /// AssA, mean over α.
    pub assa: f64,
    /// LocA, mean over α.
    pub loca: f64,
    /// DetRe, mean over α.
    pub det_re: f64,
    /// DetPr, mean over α.
    pub det_pr: f64,
    /// AssRe, mean over α.
    pub ass_re: f64,
    /// AssPr, mean over α.
    pub ass_pr: f64,
    /// OWTA, mean over α.
    pub owta: f64,
    /// HOTA at α = 0.05 (TrackEval's `HOTA(0)`).
    pub hota_0: f64,
    /// LocA at α = 0.05 (`LocA(0)`).
    pub loca_0: f64,
    /// Per-α HOTA values.
    pub hota_curves: HotaCurves,
    /// Identity switches (`num_switches`).
    pub id_switches: u64,
    /// Fragmentations (`num_fragmentations`).
    pub fragmentations: u64,
    /// Ground-truth boxes (`num_objects`).
    pub num_gt: u64,
    /// Hypothesis boxes (`num_predictions`).
    pub num_hyp: u64,
    /// Matched ground-truth boxes, id switches included (`num_detections` =
    /// `num_matches + num_switches`), so `matches + misses = num_gt`.
    pub matches: u64,
    /// Unmatched hypotheses (`num_false_positives`).
    pub false_positives: u64,
    /// Unmatched ground-truth boxes (`num_misses`).
    pub misses: u64,
    /// Ground-truth tracks, summed over sequences (`num_unique_objects`).
    pub num_gt_tracks: u64,
    /// Tracks matched in ≥ 80 % of their frames (`mostly_tracked`).
    pub mostly_tracked: u64,
    /// Tracks matched in ≥ 20 % and < 80 % of their frames (`partially_tracked`).
    pub partially_tracked: u64,
    /// Tracks matched in < 20 % of their frames (`mostly_lost`).
    pub mostly_lost: u64,
    /// Frames, summed over sequences (`num_frames`).
    pub num_frames: u64,
    /// Identity true positives (`idtp`).
    pub idtp: u64,
    /// Identity false positives (`idfp`).
    pub idfp: u64,
    /// Identity false negatives (`idfn`).
    pub idfn: u64,
    /// Matches whose hypothesis was last matched to another ground truth (`num_transfer`).
    pub num_transfer: u64,
    /// Switches to a hypothesis never matched before (`num_ascend`).
    pub num_ascend: u64,
    /// Transfers of a ground truth never matched before (`num_migrate`).
    pub num_migrate: u64,
}

/// IoU of a ground-truth and a hypothesis box in continuous coordinates; 0 when the
/// categories differ or the boxes do not overlap. Both boxes are assumed valid (finite,
/// `x0 ≤ x1`, `y0 ≤ y1`), as [`evaluate_tracking`] checks.
///
/// ```
/// use ardet_eval::tracking::{TrackedBox, box_iou};
///
/// let a = TrackedBox { id: 1, category: 0, bbox: [0.0, 0.0, 10.0, 10.0] };
/// let b = TrackedBox { id: 2, category: 0, bbox: [5.0, 0.0, 15.0, 10.0] };
/// assert_eq!(box_iou(&a, &b), 50.0 / 150.0);
/// assert_eq!(box_iou(&a, &TrackedBox { category: 1, ..b }), 0.0);
/// ```
pub fn box_iou(gt: &TrackedBox, hyp: &TrackedBox) -> f64 {
    if gt.category != hyp.category {
        return 0.0;
    }
    let [gx0, gy0, gx1, gy1] = gt.bbox;
    let [hx0, hy0, hx1, hy1] = hyp.bbox;
    // The reference's numpy expressions, operation for operation, so that the IoUs are
    // bit-identical.
    let iw = (gx1.min(hx1) - gx0.max(hx0)).max(0.0);
    let ih = (gy1.min(hy1) - gy0.max(hy0)).max(0.0);
    let inter = iw * ih;
    if inter.is_nan() || inter <= 0.0 {
        return 0.0;
    }
    let area_gt = (gx1 - gx0) * (gy1 - gy0);
    let area_hyp = (hx1 - hx0) * (hy1 - hy0);
    inter / ((area_gt + area_hyp) - inter)
}

/// CLEAR MOT, identity and HOTA metrics of a tracker over `sequences` (each a list of frames).
///
/// Ids are per sequence: the same id in two sequences is two tracks. An empty slice, or
/// sequences without frames, evaluate like frames without boxes.
///
/// # Errors
/// [`Error::Tracking`], naming the sequence, the frame and the field, for a box with a
/// non-finite coordinate, `x1 < x0` or `y1 < y0`, or an area that overflows; an id used twice
/// by the ground truth (or by the hypotheses) of one frame; `iou_threshold` not in `(0, 1]`.
pub fn evaluate_tracking(
    sequences: &[Vec<TrackingFrame>],
    config: &TrackingConfig,
) -> Result<TrackingMetrics> {
    let t = config.iou_threshold;
    if !(t > 0.0 && t <= 1.0) {
        return Err(invalid(
            "config.iou_threshold".into(),
            format!("{t} is not in (0, 1]"),
        ));
    }
    // motmetrics' `max_iou`: a pair is matchable when `1 − IoU ≤ max_distance`.
    let max_distance = 1.0 - t;
    let mut solver = AssignmentSolver::default();
    let mut mot = Vec::with_capacity(sequences.len());
    let mut hota = Vec::with_capacity(sequences.len());
    for (s, frames) in sequences.iter().enumerate() {
        let seq = Sequence::new(s, frames)?;
        mot.push(clear::evaluate_sequence(&seq, max_distance, &mut solver)?);
        hota.push(hota::evaluate_sequence(&seq, &mut solver)?);
    }
    let m = clear::combine(&mot);
    let h = hota::combine(&hota);
    let mean = |a: &[f64; NUM_ALPHAS]| a.iter().sum::<f64>() / NUM_ALPHAS as f64;
    Ok(TrackingMetrics {
        mota: m.mota,
        motp: m.motp,
        idf1: m.idf1,
        idp: m.idp,
        idr: m.idr,
        precision: m.precision,
        recall: m.recall,
        hota: mean(&h.hota),
        deta: mean(&h.deta),
        assa: mean(&h.assa),
        loca: mean(&h.loca),
        det_re: mean(&h.det_re),
        det_pr: mean(&h.det_pr),
        ass_re: mean(&h.ass_re),
        ass_pr: mean(&h.ass_pr),
        owta: mean(&h.owta),
        hota_0: h.hota[0],
        loca_0: h.loca[0],
        hota_curves: h,
        id_switches: m.counts.switches,
        fragmentations: m.counts.fragmentations,
        num_gt: m.counts.num_gt,
        num_hyp: m.counts.num_hyp,
        matches: m.counts.matches + m.counts.switches,
        false_positives: m.counts.false_positives,
        misses: m.counts.misses,
        num_gt_tracks: m.counts.gt_tracks,
        mostly_tracked: m.counts.mostly_tracked,
        partially_tracked: m.counts.partially_tracked,
        mostly_lost: m.counts.mostly_lost,
        num_frames: m.counts.frames,
        idtp: m.counts.idtp,
        // IDTP ≤ both box counts (each box is in at most one matched id pair).
        idfp: m.counts.num_hyp.saturating_sub(m.counts.idtp),
        idfn: m.counts.num_gt.saturating_sub(m.counts.idtp),
        num_transfer: m.counts.transfer,
        num_ascend: m.counts.ascend,
        num_migrate: m.counts.migrate,
    })
}

fn invalid(field: String, message: String) -> Error {
    Error::Tracking { field, message }
}

/// One validated frame: dense track indices (per sequence, in order of first appearance) and
/// the IoU of every pair.
#[derive(Debug)]
struct Frame {
    gt: Vec<usize>,
    hyp: Vec<usize>,
    /// `gt.len() × hyp.len()`, row-major.
    iou: Vec<f64>,
}

impl Frame {
    fn iou(&self, i: usize, j: usize) -> f64 {
        self.iou[i * self.hyp.len() + j]
    }
}

/// One validated sequence.
#[derive(Debug)]
struct Sequence {
    frames: Vec<Frame>,
    /// Distinct ground-truth ids.
    num_gt_ids: usize,
    /// Distinct hypothesis ids.
    num_hyp_ids: usize,
}

impl Sequence {
    /// Checks sequence `s` and computes its IoUs.
    fn new(s: usize, frames: &[TrackingFrame]) -> Result<Self> {
        let mut gt_index = HashMap::new();
        let mut hyp_index = HashMap::new();
        let mut out = Vec::with_capacity(frames.len());
        for (f, frame) in frames.iter().enumerate() {
            let at = |side: &str, k: usize| format!("sequences[{s}].frames[{f}].{side}[{k}]");
            let gt = dense_ids(&frame.gt, &mut gt_index, |k| at("gt", k))?;
            let hyp = dense_ids(&frame.hyp, &mut hyp_index, |k| at("hyp", k))?;
            let iou = frame
                .gt
                .iter()
                .flat_map(|g| frame.hyp.iter().map(move |h| box_iou(g, h)))
                .collect();
            out.push(Frame { gt, hyp, iou });
        }
        Ok(Sequence {
            frames: out,
            num_gt_ids: gt_index.len(),
            num_hyp_ids: hyp_index.len(),
        })
    }
}

/// Validates the boxes of one side of a frame and maps their ids to dense indices.
fn dense_ids(
    boxes: &[TrackedBox],
    index: &mut HashMap<u64, usize>,
    at: impl Fn(usize) -> String,
) -> Result<Vec<usize>> {
    let mut out: Vec<usize> = Vec::with_capacity(boxes.len());
    for (k, b) in boxes.iter().enumerate() {
        let [x0, y0, x1, y1] = b.bbox;
        let problem = if b.bbox.iter().any(|v| !v.is_finite()) {
            Some("a coordinate is not finite".to_owned())
        } else if x1 < x0 {
            Some(format!("x1 = {x1} < x0 = {x0}"))
        } else if y1 < y0 {
            Some(format!("y1 = {y1} < y0 = {y0}"))
        } else if !((x1 - x0) * (y1 - y0)).is_finite() {
            Some("the area overflows".to_owned())
        } else {
            None
        };
        if let Some(message) = problem {
            return Err(invalid(format!("{}.bbox", at(k)), message));
        }
        let next = index.len();
        let dense = *index.entry(b.id).or_insert(next);
        if let Some(first) = out.iter().position(|&d| d == dense) {
            return Err(invalid(
                format!("{}.id", at(k)),
                format!("id {} is already used by {} in this frame", b.id, at(first)),
            ));
        }
        out.push(dense);
    }
    Ok(out)
}
