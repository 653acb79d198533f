//! TIDE: where a detector's errors go (Bolya et al., "TIDE: A General Toolbox for Identifying
//! Object Detection Errors", ECCV 2020), number for number as the reference implementation
//! (`tidecv` 1.0.1, bbox mode, its defaults: foreground IoU 0.5, background IoU 0.1, 100
//! detections per image).
//!
//! Every detection that is not a true positive at IoU `t_f = 0.5` gets exactly one error type,
//! tested in this order (IoU with ground truth of the same class "cls", of another class
//! "other", of any class "any"):
//!
//! 1. **Bkg** when the image has no ground truth;
//! 2. **Loc**: `t_b ≤ max IoU_cls ≤ t_f` (right class, box off);
//! 3. **Cls**: `max IoU_other ≥ t_f` (right box, wrong class);
//! 4. **Dupe**: `max IoU_cls ≥ t_f` over ground truth already matched by a higher-scored
//!    detection;
//! 5. **Bkg**: `max IoU_any ≤ t_b` (nothing there);
//! 6. **Both**: anything else (wrong class and box off).
//!
//! A ground-truth object no detection matched is **Miss** unless a Loc or Cls error on it
//! could have been its match. Each error type's weight is `dAP`: the AP@50 gained by fixing
//! only that type (Cls/Loc: the best-scored such error on a free object becomes its true
//! positive, the others are removed; Dupe, Bkg, Both: removed; Miss: the object is removed
//! from the ground truth), and the two special errors: **FalsePos** (every false positive
//! scored 0) and **FalseNeg** (every missed object removed). AP here is TIDE's own: per class
//! a 101-point interpolated AP at IoU 0.5, averaged over the classes with ground truth or
//! detections — not COCOeval's AP50 (which ignores classes without ground truth), though close.
//!
//! Ties keep input order, as the reference's stable sorts do; crowd annotations are TIDE's
//! ignore regions (a detection inside one, crowd IoU > `t_f` and same class, counts for
//! nothing).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::cocoeval::bb_iou;
use crate::{CocoDetection, CocoInstances};

/// TIDE's main error types, in its report order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum TideError {
    /// Classification: right box, wrong class.
    Cls,
    /// Localisation: right class, IoU in `[t_b, t_f]`.
    Loc,
    /// Both wrong.
    Both,
    /// Duplicate of a matched object.
    Dupe,
    /// Background: no object there.
    Bkg,
    /// A missed object.
    Miss,
}

impl TideError {
    /// In report order.
    pub const ALL: [TideError; 6] = [
        TideError::Cls,
        TideError::Loc,
        TideError::Both,
        TideError::Dupe,
        TideError::Bkg,
        TideError::Miss,
    ];

    /// TIDE's short name (`Cls`, `Loc`, `Both`, `Dupe`, `Bkg`, `Miss`).
    pub fn name(self) -> &'static str {
        match self {
            TideError::Cls => "Cls",
            TideError::Loc => "Loc",
            TideError::Both => "Both",
            TideError::Dupe => "Dupe",
            TideError::Bkg => "Bkg",
            TideError::Miss => "Miss",
        }
    }
}

/// Thresholds of [`tide`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TideConfig {
    /// Foreground IoU `t_f` (default 0.5).
    pub pos_threshold: f64,
    /// Background IoU `t_b` (default 0.1).
    pub background_threshold: f64,
    /// Detections kept per image, best first (default 100).
    pub max_dets: usize,
}

impl Default for TideConfig {
    fn default() -> Self {
        TideConfig {
            pos_threshold: 0.5,
            background_threshold: 0.1,
            max_dets: 100,
        }
    }
}

/// What happened to one detection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DetectionOutcome {
    /// Matched a ground-truth object at `t_f`.
    TruePositive,
    /// Not a true positive, for this reason.
    Error(TideError),
    /// Inside a crowd region of its class: counts for nothing.
    Ignored,
    /// Beyond `max_dets` on its image, or on an image without ground truth entry.
    NotEvaluated,
}

/// The result of [`tide`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TideReport {
    /// TIDE's AP at `t_f`, percent.
    pub ap: f64,
    /// `dAP` per main error type (percent, clamped at 0 as the reference does).
    pub main: BTreeMap<TideError, f64>,
    /// `dAP` of fixing every false positive (`FalsePos`), percent.
    pub false_pos: f64,
    /// `dAP` of fixing every false negative (`FalseNeg`), percent.
    pub false_neg: f64,
    /// Number of errors of each type.
    pub counts: BTreeMap<TideError, usize>,
    /// Per detection, in input order.
    pub outcomes: Vec<DetectionOutcome>,
}

/// A data point of the AP computation: score, true positive.
type Point = (f64, bool);

/// Per-class AP data in first-touched class order (the reference's `defaultdict`).
#[derive(Debug, Clone, Default)]
struct ApData {
    classes: Vec<i64>,
    per_class: Vec<ClassAp>,
}

#[derive(Debug, Clone, Default)]
struct ClassAp {
    /// Data points by detection id, in insertion order (a Python dict: re-pushing an id
    /// replaces its value in place).
    points: Vec<(usize, Point)>,
    /// Where each id sits in `points`.
    slot: std::collections::HashMap<usize, usize>,
    num_gt: i64,
}

impl ApData {
    fn class(&mut self, class: i64) -> &mut ClassAp {
        let i = match self.classes.iter().position(|&c| c == class) {
            Some(i) => i,
            None => {
                self.classes.push(class);
                self.per_class.push(ClassAp::default());
                self.classes.len() - 1
            }
        };
        &mut self.per_class[i]
    }

    fn push(&mut self, class: i64, id: usize, point: Point) {
        let c = self.class(class);
        match c.slot.get(&id) {
            Some(&k) => c.points[k].1 = point,
            None => {
                c.slot.insert(id, c.points.len());
                c.points.push((id, point));
            }
        }
    }

    fn map(&self) -> f64 {
        let aps: Vec<f64> = self
            .per_class
            .iter()
            .filter(|c| !(c.points.is_empty() && c.num_gt == 0))
            .map(ClassAp::ap)
            .collect();
        if aps.is_empty() {
            return 0.0;
        }
        aps.iter().sum::<f64>() / aps.len() as f64
    }
}

impl ClassAp {
    /// `APDataObject.get_ap`: 101-point interpolated AP, percent.
    fn ap(&self) -> f64 {
        if self.num_gt == 0 {
            return 0.0;
        }
        let mut points: Vec<Point> = self.points.iter().map(|(_, p)| *p).collect();
        // Python's stable sort by `-score`.
        points.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap_or(std::cmp::Ordering::Equal));
        let (mut tp, mut fp) = (0usize, 0usize);
        let mut precisions = Vec::with_capacity(points.len());
        let mut recalls = Vec::with_capacity(points.len());
        for (_, correct) in &points {
            if *correct {
                tp += 1;
            } else {
                fp += 1;
            }
            precisions.push(tp as f64 / (tp + fp) as f64);
            recalls.push(tp as f64 / self.num_gt as f64);
        }
        for i in (1..precisions.len()).rev() {
            if precisions[i] > precisions[i - 1] {
                precisions[i - 1] = precisions[i];
            }
        }
        let mut sum = 0.0;
        for bar in 0..=100 {
            let x = bar as f64 / 100.0;
            // `np.searchsorted(recalls, x, side='left')`.
            let i = recalls.partition_point(|&r| r < x);
            sum += precisions.get(i).copied().unwrap_or(0.0);
        }
        sum / 101.0 * 100.0
    }
}

/// One recorded error, with what fixing it does.
#[derive(Debug, Clone)]
struct Recorded {
    kind: TideError,
    /// The detection id (`None` for Miss).
    det: Option<usize>,
    /// `(class, point)` before the fix (`None`: not in the AP data: an ignored detection or
    /// a Miss).
    original: Option<(i64, Point)>,
    /// What the fix pushes: `Some((class, Some(point)))`, `Some((class, None))` to remove it,
    /// or for Miss the class whose ground-truth count drops by one.
    fixed: Fix,
}

#[derive(Debug, Clone)]
enum Fix {
    /// Push this point instead.
    Push(i64, Point),
    /// Remove the data point.
    Remove,
    /// One ground-truth object of this class fewer.
    DropGt(i64),
}

/// A Loc or Cls error that may become its object's true positive.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    error: usize,
    gt: usize,
    /// The class the fixed point goes to.
    class: i64,
}

/// TIDE on COCO ground truth and results (see the module docs). Detections on images the
/// ground truth does not list are not evaluated (as in the reference, which iterates the
/// ground truth's images).
pub fn tide(gt: &CocoInstances, detections: &[CocoDetection], config: TideConfig) -> TideReport {
    let (t_f, t_b) = (config.pos_threshold, config.background_threshold);
    let mut outcomes = vec![DetectionOutcome::NotEvaluated; detections.len()];
    let mut by_image: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, d) in detections.iter().enumerate() {
        by_image.entry(d.image_id).or_default().push(i);
    }
    let mut gt_by_image: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, a) in gt.annotations.iter().enumerate() {
        gt_by_image.entry(a.image_id).or_default().push(i);
    }
    // The reference iterates its images in insertion order: the `images` list first, then
    // images only annotations name.
    let mut image_order: Vec<i64> = Vec::new();
    let mut listed = std::collections::HashSet::new();
    for id in gt
        .images
        .iter()
        .map(|i| i.id)
        .chain(gt.annotations.iter().map(|a| a.image_id))
    {
        if listed.insert(id) {
            image_order.push(id);
        }
    }

    let mut ap = ApData::default();
    let mut errors: Vec<Recorded> = Vec::new();
    let mut candidates: Vec<Candidate> = Vec::new();
    // Per ground-truth annotation (global index): used, usable, best candidate (score, det).
    let mut gt_used = vec![false; gt.annotations.len()];
    let mut gt_usable = vec![false; gt.annotations.len()];
    let mut gt_best: Vec<Option<(f64, usize)>> = vec![None; gt.annotations.len()];
    let mut false_negatives: BTreeMap<i64, i64> = BTreeMap::new();

    for image in image_order {
        let anns = gt_by_image.get(&image).map_or(&[][..], Vec::as_slice);
        let objects: Vec<usize> = anns
            .iter()
            .copied()
            .filter(|&g| !gt.annotations[g].iscrowd)
            .collect();
        let crowds: Vec<usize> = anns
            .iter()
            .copied()
            .filter(|&g| gt.annotations[g].iscrowd)
            .collect();
        for &g in &objects {
            ap.class(gt.annotations[g].category_id).num_gt += 1;
        }
        let mut preds: Vec<usize> = by_image.get(&image).cloned().unwrap_or_default();
        if preds.is_empty() {
            for &g in &objects {
                *false_negatives
                    .entry(gt.annotations[g].category_id)
                    .or_default() += 1;
                errors.push(Recorded {
                    kind: TideError::Miss,
                    det: None,
                    original: None,
                    fixed: Fix::DropGt(gt.annotations[g].category_id),
                });
            }
            continue;
        }
        preds.sort_by(|&a, &b| {
            detections[b]
                .score
                .partial_cmp(&detections[a].score)
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        preds.truncate(config.max_dets);
        let iou: Vec<Vec<f64>> = preds
            .iter()
            .map(|&p| {
                objects
                    .iter()
                    .map(|&g| bb_iou(&detections[p].bbox, &gt.annotations[g].bbox, false))
                    .collect()
            })
            .collect();
        let same = |p: usize, j: usize| {
            detections[preds[p]].category_id == gt.annotations[objects[j]].category_id
        };
        // Matching, best score first: the first column of maximal same-class IoU.
        let mut used: Vec<Option<bool>> = vec![Some(false); preds.len()];
        let mut matched_gt = vec![false; objects.len()];
        {
            let mut buffer: Vec<Vec<f64>> = (0..preds.len())
                .map(|p| {
                    (0..objects.len())
                        .map(|j| if same(p, j) { iou[p][j] } else { 0.0 })
                        .collect()
                })
                .collect();
            for p in 0..preds.len() {
                if objects.is_empty() {
                    break;
                }
                let j = argmax(&buffer[p]);
                if buffer[p][j] >= t_f {
                    used[p] = Some(true);
                    matched_gt[j] = true;
                    for row in &mut buffer {
                        row[j] = 0.0;
                    }
                }
            }
        }
        for &c in &crowds {
            let region = &gt.annotations[c];
            for (p, &d) in preds.iter().enumerate() {
                if used[p] == Some(false)
                    && bb_iou(&detections[d].bbox, &region.bbox, true) > t_f
                    && region.category_id == detections[d].category_id
                {
                    used[p] = None;
                }
            }
        }
        for (j, &g) in objects.iter().enumerate() {
            gt_used[g] = matched_gt[j];
        }
        let masked = |p: usize, keep: &dyn Fn(usize) -> bool| -> Vec<f64> {
            (0..objects.len())
                .map(|j| if keep(j) { iou[p][j] } else { 0.0 })
                .collect()
        };
        for (p, &d) in preds.iter().enumerate() {
            let det = &detections[d];
            let point = (det.score, used[p] == Some(true));
            match used[p] {
                Some(true) => {
                    ap.push(det.category_id, d, point);
                    outcomes[d] = DetectionOutcome::TruePositive;
                    continue;
                }
                Some(false) => ap.push(det.category_id, d, point),
                None => outcomes[d] = DetectionOutcome::Ignored,
            }
            let original = used[p].map(|_| (det.category_id, (det.score, false)));
            // The error type, and for Loc/Cls the object it could have matched with the class
            // its fixed point would go to.
            let (kind, object) = if objects.is_empty() {
                (TideError::Bkg, None)
            } else {
                let cls = masked(p, &|j| same(p, j));
                let other = masked(p, &|j| !same(p, j));
                let dupe = masked(p, &|j| gt_used[objects[j]] && same(p, j));
                let (jc, jo, jd, ja) =
                    (argmax(&cls), argmax(&other), argmax(&dupe), argmax(&iou[p]));
                if t_b <= cls[jc] && cls[jc] <= t_f {
                    (TideError::Loc, Some((objects[jc], det.category_id)))
                } else if other[jo] >= t_f {
                    let g = objects[jo];
                    (TideError::Cls, Some((g, gt.annotations[g].category_id)))
                } else if dupe[jd] >= t_f {
                    (TideError::Dupe, None)
                } else if iou[p][ja] <= t_b {
                    (TideError::Bkg, None)
                } else {
                    (TideError::Both, None)
                }
            };
            // BestGTMatch: a free object remembers its best-scored candidate.
            if let Some((g, class)) = object
                && !gt_used[g]
            {
                candidates.push(Candidate {
                    error: errors.len(),
                    gt: g,
                    class,
                });
                offer(&mut gt_usable, &mut gt_best, g, det.score, d);
            }
            if used[p].is_some() {
                outcomes[d] = DetectionOutcome::Error(kind);
            }
            errors.push(Recorded {
                kind,
                det: Some(d),
                original,
                fixed: Fix::Remove,
            });
        }
        for &g in &objects {
            if !gt_used[g] {
                *false_negatives
                    .entry(gt.annotations[g].category_id)
                    .or_default() += 1;
                if !gt_usable[g] {
                    errors.push(Recorded {
                        kind: TideError::Miss,
                        det: None,
                        original: None,
                        fixed: Fix::DropGt(gt.annotations[g].category_id),
                    });
                }
            }
        }
    }
    // A Loc/Cls error becomes a true positive only when it is its object's best candidate.
    for c in &candidates {
        if let (Some((score, det)), Some(own)) = (gt_best[c.gt], errors[c.error].det)
            && det == own
        {
            errors[c.error].fixed = Fix::Push(c.class, (score, true));
        }
    }

    let base = ap.map();
    let fixed_map = |fix: &dyn Fn(&Recorded) -> bool,
                     transform: Option<&dyn Fn(Point) -> Point>,
                     drop_fn: Option<&BTreeMap<i64, i64>>| {
        let mut gt_pos: Vec<(i64, i64)> = ap
            .classes
            .iter()
            .zip(&ap.per_class)
            .map(|(&k, c)| (k, c.num_gt))
            .collect();
        let mut out = ApData::default();
        for e in &errors {
            // A Miss has no detection id; it never pushes a point.
            let id = e.det.unwrap_or(usize::MAX);
            let mut point = e.original;
            if fix(e) {
                point = match e.fixed {
                    Fix::Push(class, p) => Some((class, p)),
                    Fix::Remove => None,
                    Fix::DropGt(class) => {
                        if let Some(slot) = gt_pos.iter_mut().find(|(k, _)| *k == class) {
                            slot.1 -= 1;
                        }
                        None
                    }
                };
            }
            if let Some((class, p)) = point {
                let p = transform.map_or(p, |t| t(p));
                out.push(class, id, p);
            }
        }
        for (k, c) in ap.classes.iter().zip(&ap.per_class) {
            for &(id, p) in &c.points {
                if p.1 {
                    let p = transform.map_or(p, |t| t(p));
                    out.push(*k, id, p);
                }
            }
        }
        for (k, mut v) in gt_pos {
            if let Some(drop) = drop_fn.and_then(|m| m.get(&k)) {
                v -= drop;
            }
            out.class(k).num_gt += v;
        }
        out.map()
    };
    let mut main = BTreeMap::new();
    let mut counts = BTreeMap::new();
    for kind in TideError::ALL {
        let fixed = fixed_map(&|e: &Recorded| e.kind == kind, None, None);
        main.insert(kind, (fixed - base).max(0.0));
        counts.insert(kind, errors.iter().filter(|e| e.kind == kind).count());
    }
    let false_pos = fixed_map(
        &|_| false,
        Some(&|(_, correct): Point| if correct { (1.0, true) } else { (0.0, false) }),
        None,
    ) - base;
    let false_neg = fixed_map(&|_| false, None, Some(&false_negatives)) - base;
    TideReport {
        ap: base,
        main,
        false_pos,
        false_neg,
        counts,
        outcomes,
    }
}

/// `np.argmax`: the first index of the maximum (0 for an empty or all-NaN row).
fn argmax(row: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in row.iter().enumerate() {
        if v > row[best] {
            best = i;
        }
    }
    best
}

/// `BestGTMatch.__init__` on a free object: mark it usable, keep the best-scored candidate
/// (strictly higher score replaces).
fn offer(
    usable: &mut [bool],
    best: &mut [Option<(f64, usize)>],
    gt: usize,
    score: f64,
    det: usize,
) {
    usable[gt] = true;
    let current = best[gt].map_or(-1.0, |(s, _)| s);
    if current < score {
        best[gt] = Some((score, det));
    }
}
