//! COCO bbox evaluation with the semantics of pycocotools' `COCOeval` (version 2.0.11,
//! `iouType='bbox'`, default `Params`), number for number.
//!
//! What is reproduced, with the line of `cocoeval.py` it comes from:
//! - `imgIds` / `catIds`: the sorted, de-duplicated ids of the GT `images` and `categories`;
//!   GT annotations and detections of other images or categories are not evaluated
//!   (`getAnnIds(imgIds=…, catIds=…)`). A detection on an image absent from the GT is an
//!   error (`loadRes` asserts it).
//! - `ignore = iscrowd` for every GT (`_prepare` overwrites any `ignore` field); a GT outside
//!   the area range is ignored too (`evaluateImg`), decided on its `area` field; the area
//!   ranges are `[0, 1e10]`, `[0, 32²]`, `[32², 96²]`, `[96², 1e10]` with both bounds inside.
//! - detections sorted by descending score with a stable sort (`np.argsort(-score,
//!   kind='mergesort')`), cut to 100 per image and category *before* matching; their area is
//!   `w·h` (`loadRes`).
//! - IoU: `maskApi.c::bbIou` operation for operation; against a crowd GT the union is the
//!   detection's area.
//! - greedy matching per IoU threshold `t` (`np.linspace(.5, .95, 10)`, so the 9th is
//!   `0.8999999999999999`): GT ordered non-ignored first (stable), best IoU `>= min(t, 1-1e-10)`
//!   wins, a crowd GT can absorb several detections, a detection that already has a regular
//!   match stops at the first ignored GT; a detection matched to an ignored GT is ignored, an
//!   unmatched detection outside the area range is ignored.
//! - "matched" means the matched GT's id is non-zero, as pycocotools tests `dtm` for truth (a
//!   GT with id 0 is therefore never a true positive, as there).
//! - accumulation per category, area range and `maxDets ∈ {1, 10, 100}`: the first `maxDet`
//!   detections of every image, stable-sorted by score across images in image-id order;
//!   `rc = tp / npig`, `pr = tp / (fp + tp + ε)` with `ε = np.spacing(1) = 2⁻⁵²`; the precision
//!   envelope; `np.searchsorted(rc, recThrs, side='left')` over the 101 recall thresholds
//!   (`np.linspace(0, 1, 101)`), precision 0 beyond the last detection; `-1` where the category
//!   has no GT and no detection on any image, or no non-ignored GT.
//! - `summarize()`: the mean of the entries `> -1` (numpy's pairwise summation, bit for bit),
//!   `-1` when there is none; AP50/AP75 select the threshold by exact equality.
//!
//! Where pycocotools crashes, this evaluates: an empty results list gives AP 0 (pycocotools
//! raises `IndexError` in `loadRes`).
//!
//! Speed: categories are evaluated in parallel with rayon; each category is computed by one
//! thread in a fixed order, so the numbers are bit-identical whatever the thread count.

use std::cmp::Ordering;

use rayon::prelude::*;
use serde::Serialize;

use crate::coco::{CocoDetection, CocoInstances};
use crate::error::{Error, Result};
use crate::numpy;

/// Number of IoU thresholds (T).
pub const NUM_IOU_THRESHOLDS: usize = 10;
/// Number of recall thresholds (R).
pub const NUM_RECALL_THRESHOLDS: usize = 101;
/// The `maxDets` settings (M = 3), ascending.
pub const MAX_DETS: [usize; 3] = [1, 10, 100];
/// Detections kept per image and category before matching (`maxDets[-1]`).
const MAX_DET_PER_IMAGE: usize = 100;
/// `np.spacing(1)`.
const EPS: f64 = f64::EPSILON;

/// `np.linspace(.5, 0.95, 10)`: the IoU thresholds, exactly as pycocotools holds them.
pub fn iou_thresholds() -> [f64; NUM_IOU_THRESHOLDS] {
    numpy::linspace(0.5, 0.95)
}

/// `np.linspace(.0, 1.00, 101)`: the recall thresholds.
pub fn recall_thresholds() -> [f64; NUM_RECALL_THRESHOLDS] {
    numpy::linspace(0.0, 1.0)
}

/// COCO's object-size ranges, on the GT `area` field (A = 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AreaRange {
    /// `[0, 1e10]`.
    All,
    /// `[0, 32²]`.
    Small,
    /// `[32², 96²]`.
    Medium,
    /// `[96², 1e10]`.
    Large,
}

impl AreaRange {
    /// The four ranges in pycocotools' order.
    pub const ALL: [AreaRange; 4] = [
        AreaRange::All,
        AreaRange::Small,
        AreaRange::Medium,
        AreaRange::Large,
    ];

    /// `[lo, hi]` in px², both inclusive.
    pub fn bounds(self) -> [f64; 2] {
        match self {
            AreaRange::All => [0.0, 1e10],
            AreaRange::Small => [0.0, 1024.0],
            AreaRange::Medium => [1024.0, 9216.0],
            AreaRange::Large => [9216.0, 1e10],
        }
    }

    /// pycocotools' label (`areaRngLbl`).
    pub fn label(self) -> &'static str {
        match self {
            AreaRange::All => "all",
            AreaRange::Small => "small",
            AreaRange::Medium => "medium",
            AreaRange::Large => "large",
        }
    }

    /// Position in [`AreaRange::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    fn outside(self, area: f64) -> bool {
        let [lo, hi] = self.bounds();
        area < lo || area > hi
    }
}

/// The 12 numbers of `COCOeval.summarize()` (`stats[0..12]`), `-1` where undefined.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct CocoSummary {
    /// AP @[IoU=0.50:0.95 | area=all | maxDets=100].
    #[serde(rename = "AP")]
    pub ap: f64,
    /// AP @[IoU=0.50 | area=all | maxDets=100].
    #[serde(rename = "AP50")]
    pub ap50: f64,
    /// AP @[IoU=0.75 | area=all | maxDets=100].
    #[serde(rename = "AP75")]
    pub ap75: f64,
    /// AP @[IoU=0.50:0.95 | area=small | maxDets=100].
    #[serde(rename = "APs")]
    pub ap_small: f64,
    /// AP @[IoU=0.50:0.95 | area=medium | maxDets=100].
    #[serde(rename = "APm")]
    pub ap_medium: f64,
    /// AP @[IoU=0.50:0.95 | area=large | maxDets=100].
    #[serde(rename = "APl")]
    pub ap_large: f64,
    /// AR @[IoU=0.50:0.95 | area=all | maxDets=1].
    #[serde(rename = "AR1")]
    pub ar1: f64,
    /// AR @[IoU=0.50:0.95 | area=all | maxDets=10].
    #[serde(rename = "AR10")]
    pub ar10: f64,
    /// AR @[IoU=0.50:0.95 | area=all | maxDets=100].
    #[serde(rename = "AR100")]
    pub ar100: f64,
    /// AR @[IoU=0.50:0.95 | area=small | maxDets=100].
    #[serde(rename = "ARs")]
    pub ar_small: f64,
    /// AR @[IoU=0.50:0.95 | area=medium | maxDets=100].
    #[serde(rename = "ARm")]
    pub ar_medium: f64,
    /// AR @[IoU=0.50:0.95 | area=large | maxDets=100].
    #[serde(rename = "ARl")]
    pub ar_large: f64,
}

/// The summary's rows: (is AP, IoU threshold or `None` for .50:.95, area, maxDets, JSON key).
const SUMMARY_ROWS: [(bool, Option<f64>, AreaRange, usize, &str); 12] = [
    (true, None, AreaRange::All, 100, "AP"),
    (true, Some(0.5), AreaRange::All, 100, "AP50"),
    (true, Some(0.75), AreaRange::All, 100, "AP75"),
    (true, None, AreaRange::Small, 100, "APs"),
    (true, None, AreaRange::Medium, 100, "APm"),
    (true, None, AreaRange::Large, 100, "APl"),
    (false, None, AreaRange::All, 1, "AR1"),
    (false, None, AreaRange::All, 10, "AR10"),
    (false, None, AreaRange::All, 100, "AR100"),
    (false, None, AreaRange::Small, 100, "ARs"),
    (false, None, AreaRange::Medium, 100, "ARm"),
    (false, None, AreaRange::Large, 100, "ARl"),
];

impl CocoSummary {
    /// The JSON keys, in `stats` order: `AP, AP50, AP75, APs, APm, APl, AR1, AR10, AR100, ARs,
    /// ARm, ARl`.
    pub const KEYS: [&'static str; 12] = [
        "AP", "AP50", "AP75", "APs", "APm", "APl", "AR1", "AR10", "AR100", "ARs", "ARm", "ARl",
    ];

    /// `stats` as an array, in [`CocoSummary::KEYS`] order.
    pub fn to_array(&self) -> [f64; 12] {
        [
            self.ap,
            self.ap50,
            self.ap75,
            self.ap_small,
            self.ap_medium,
            self.ap_large,
            self.ar1,
            self.ar10,
            self.ar100,
            self.ar_small,
            self.ar_medium,
            self.ar_large,
        ]
    }

    /// From `stats` in [`CocoSummary::KEYS`] order.
    pub fn from_array(s: [f64; 12]) -> Self {
        CocoSummary {
            ap: s[0],
            ap50: s[1],
            ap75: s[2],
            ap_small: s[3],
            ap_medium: s[4],
            ap_large: s[5],
            ar1: s[6],
            ar10: s[7],
            ar100: s[8],
            ar_small: s[9],
            ar_medium: s[10],
            ar_large: s[11],
        }
    }

    /// The value for a key of [`CocoSummary::KEYS`].
    pub fn get(&self, key: &str) -> Option<f64> {
        let i = Self::KEYS.iter().position(|k| *k == key)?;
        Some(self.to_array()[i])
    }

    /// The 12 lines exactly as `COCOeval.summarize()` prints them, each ending in `\n`:
    /// `' {:<18} {} @[ IoU={:<9} | area={:>6s} | maxDets={:>3d} ] = {:0.3f}'`.
    pub fn to_pycocotools_text(&self) -> String {
        let mut out = String::new();
        for ((is_ap, iou, area, max_det, _), value) in SUMMARY_ROWS.iter().zip(self.to_array()) {
            let (title, kind) = if *is_ap {
                ("Average Precision", "(AP)")
            } else {
                ("Average Recall", "(AR)")
            };
            let iou_text = match iou {
                Some(t) => format!("{t:.2}"),
                None => "0.50:0.95".to_owned(),
            };
            out.push_str(&format!(
                " {title:<18} {kind} @[ IoU={iou_text:<9} | area={:>6} | maxDets={max_det:>3} ] = {value:.3}\n",
                area.label()
            ));
        }
        out
    }

    /// `{"AP":…,…,"ARl":…}` with every digit needed to round-trip the doubles.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// Mean precision over categories at the 101 recall thresholds (area all, maxDets 100, one
/// IoU threshold): the curve plotted as "precision–recall at IoU .5".
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrCurve {
    /// The IoU threshold.
    pub iou_threshold: f64,
    /// The recall thresholds (x).
    pub recall: Vec<f64>,
    /// Mean over the categories that have GT (entries `> -1`) at each recall threshold (y);
    /// empty when no category has GT.
    pub precision: Vec<f64>,
}

/// The result of [`evaluate`]: pycocotools' `eval['precision']`, `eval['recall']` and the
/// summary.
#[derive(Debug, Clone)]
pub struct CocoEval {
    cat_ids: Vec<i64>,
    num_images: usize,
    /// `[T][R][K][A][M]`, C order, like numpy's.
    precision: Vec<f64>,
    /// `[T][K][A][M]`.
    recall: Vec<f64>,
    summary: CocoSummary,
}

impl CocoEval {
    /// The 12 summary numbers.
    pub fn summary(&self) -> CocoSummary {
        self.summary
    }

    /// The evaluated category ids, ascending (index `k` of the arrays).
    pub fn category_ids(&self) -> &[i64] {
        &self.cat_ids
    }

    /// How many images were evaluated.
    pub fn num_images(&self) -> usize {
        self.num_images
    }

    /// `[T, R, K, A, M]`.
    pub fn precision_shape(&self) -> [usize; 5] {
        [
            NUM_IOU_THRESHOLDS,
            NUM_RECALL_THRESHOLDS,
            self.cat_ids.len(),
            4,
            MAX_DETS.len(),
        ]
    }

    /// `eval['precision']` flattened in C order of [`CocoEval::precision_shape`].
    pub fn precision_array(&self) -> &[f64] {
        &self.precision
    }

    /// `eval['recall']` flattened in C order of `[T, K, A, M]`.
    pub fn recall_array(&self) -> &[f64] {
        &self.recall
    }

    fn p_index(&self, t: usize, r: usize, k: usize, a: usize, m: usize) -> usize {
        (((t * NUM_RECALL_THRESHOLDS + r) * self.cat_ids.len() + k) * 4 + a) * MAX_DETS.len() + m
    }

    fn r_index(&self, t: usize, k: usize, a: usize, m: usize) -> usize {
        ((t * self.cat_ids.len() + k) * 4 + a) * MAX_DETS.len() + m
    }

    /// Interpolated precision at the 101 recall thresholds for IoU threshold index `t`,
    /// category index `k`, an area range and `maxDets` index `m` (all `-1` for a category
    /// without GT). `None` when an index is out of range.
    pub fn precision_curve(
        &self,
        t: usize,
        k: usize,
        area: AreaRange,
        m: usize,
    ) -> Option<Vec<f64>> {
        if t >= NUM_IOU_THRESHOLDS || k >= self.cat_ids.len() || m >= MAX_DETS.len() {
            return None;
        }
        Some(
            (0..NUM_RECALL_THRESHOLDS)
                .map(|r| self.precision[self.p_index(t, r, k, area.index(), m)])
                .collect(),
        )
    }

    /// Maximum recall for IoU threshold index `t`, category index `k`, an area range and
    /// `maxDets` index `m` (`-1` for a category without GT).
    pub fn recall_at(&self, t: usize, k: usize, area: AreaRange, m: usize) -> Option<f64> {
        if t >= NUM_IOU_THRESHOLDS || k >= self.cat_ids.len() || m >= MAX_DETS.len() {
            return None;
        }
        Some(self.recall[self.r_index(t, k, area.index(), m)])
    }

    /// AP@[.50:.95] of one category (area all, maxDets 100); `None` when it has no GT.
    pub fn category_ap(&self, k: usize) -> Option<f64> {
        if k >= self.cat_ids.len() {
            return None;
        }
        let mut vals = Vec::with_capacity(NUM_IOU_THRESHOLDS * NUM_RECALL_THRESHOLDS);
        for t in 0..NUM_IOU_THRESHOLDS {
            for r in 0..NUM_RECALL_THRESHOLDS {
                let v = self.precision[self.p_index(t, r, k, 0, 2)];
                if v > -1.0 {
                    vals.push(v);
                }
            }
        }
        numpy::mean(&vals)
    }

    /// The category-mean precision–recall curve at IoU threshold index `t` (0 is IoU .5),
    /// area all, maxDets 100.
    pub fn pr_curve(&self, t: usize) -> PrCurve {
        let rec = recall_thresholds();
        let iou_threshold = iou_thresholds()[t.min(NUM_IOU_THRESHOLDS - 1)];
        let mut precision = Vec::with_capacity(NUM_RECALL_THRESHOLDS);
        let mut vals = Vec::with_capacity(self.cat_ids.len());
        if t < NUM_IOU_THRESHOLDS {
            for r in 0..NUM_RECALL_THRESHOLDS {
                vals.clear();
                vals.extend(
                    (0..self.cat_ids.len())
                        .map(|k| self.precision[self.p_index(t, r, k, 0, 2)])
                        .filter(|v| *v > -1.0),
                );
                match numpy::mean(&vals) {
                    Some(v) => precision.push(v),
                    None => {
                        precision.clear();
                        break;
                    }
                }
            }
        }
        PrCurve {
            iou_threshold,
            recall: rec.to_vec(),
            precision,
        }
    }

    /// [`CocoEval::pr_curve`] at IoU .5.
    pub fn pr_curve_iou50(&self) -> PrCurve {
        self.pr_curve(0)
    }

    /// `_summarize(ap, iouThr, areaRng, maxDets)`.
    fn summarize_one(&self, is_ap: bool, iou: Option<f64>, area: AreaRange, max_det: usize) -> f64 {
        let thresholds = iou_thresholds();
        let ts: Vec<usize> = match iou {
            None => (0..NUM_IOU_THRESHOLDS).collect(),
            // `np.where(iouThr == p.iouThrs)`: exact equality.
            Some(x) => (0..NUM_IOU_THRESHOLDS)
                .filter(|&t| thresholds[t] == x)
                .collect(),
        };
        let ms: Vec<usize> = (0..MAX_DETS.len())
            .filter(|&m| MAX_DETS[m] == max_det)
            .collect();
        let a = area.index();
        let k_count = self.cat_ids.len();
        let per_t = if is_ap {
            NUM_RECALL_THRESHOLDS * k_count
        } else {
            k_count
        };
        let mut vals = Vec::with_capacity(ts.len() * per_t * ms.len());
        // C order of s[t][:, :, aind, mind] (AP) or s[t][:, aind, mind] (AR).
        for &t in &ts {
            if is_ap {
                for r in 0..NUM_RECALL_THRESHOLDS {
                    for k in 0..k_count {
                        for &m in &ms {
                            vals.push(self.precision[self.p_index(t, r, k, a, m)]);
                        }
                    }
                }
            } else {
                for k in 0..k_count {
                    for &m in &ms {
                        vals.push(self.recall[self.r_index(t, k, a, m)]);
                    }
                }
            }
        }
        vals.retain(|v| *v > -1.0);
        numpy::mean(&vals).unwrap_or(-1.0)
    }
}

#[derive(Debug, Clone, Copy)]
struct GtBox {
    img: u32,
    bbox: [f64; 4],
    area: f64,
    crowd: bool,
    /// pycocotools stores the matched GT id in `dtm` and tests it for truth.
    id_nonzero: bool,
}

#[derive(Debug, Clone, Copy)]
struct DtBox {
    img: u32,
    bbox: [f64; 4],
    score: f64,
    /// `loadRes`: `area = w * h`.
    area: f64,
}

/// Descending score, ties equal (a stable sort keeps the input order, like numpy's mergesort
/// on `-score`; `0.0` and `-0.0` tie there too).
fn by_score_desc(a: f64, b: f64) -> Ordering {
    b.partial_cmp(&a).unwrap_or(Ordering::Equal)
}

/// `maskApi.c::bbIou` for one pair, `[x, y, w, h]` boxes.
pub(crate) fn bb_iou(d: &[f64; 4], g: &[f64; 4], crowd: bool) -> f64 {
    let w = (d[2] + d[0]).min(g[2] + g[0]) - d[0].max(g[0]);
    if w <= 0.0 {
        return 0.0;
    }
    let h = (d[3] + d[1]).min(g[3] + g[1]) - d[1].max(g[1]);
    if h <= 0.0 {
        return 0.0;
    }
    let da = d[2] * d[3];
    let i = w * h;
    let u = if crowd { da } else { da + g[2] * g[3] - i };
    i / u
}

/// Per-category matches of every (image, area range), then the accumulation.
#[derive(Debug, Default)]
struct Scratch {
    // per category: detections kept (≤ 100 per image), image by image, best first
    scores: Vec<f64>,
    image_start: Vec<usize>,
    /// bit t: matched to a GT with non-zero id at threshold t; one Vec per area range
    matched: [Vec<u16>; 4],
    /// bit t: ignored at threshold t
    ignored: [Vec<u16>; 4],
    npig: [usize; 4],
    // per image
    dt_order: Vec<usize>,
    iou: Vec<f64>,
    gt_order: Vec<usize>,
    gt_ignore: Vec<bool>,
    gt_taken: Vec<bool>,
    /// rank of each kept detection within its image (< 100)
    rank: Vec<u8>,
    // accumulation
    sorted: Vec<(f64, u32)>,
    order: Vec<u32>,
    /// recall and precision at the true positives, one list per IoU threshold
    rc: [Vec<f64>; NUM_IOU_THRESHOLDS],
    pr: [Vec<f64>; NUM_IOU_THRESHOLDS],
}

/// Precision `[T][R][A][M]` and recall `[T][A][M]` of one category.
struct CategoryResult {
    precision: Vec<f64>,
    recall: Vec<f64>,
}

fn eval_category(gts: &[GtBox], dts: &[DtBox], s: &mut Scratch) -> CategoryResult {
    const T: usize = NUM_IOU_THRESHOLDS;
    const R: usize = NUM_RECALL_THRESHOLDS;
    const M: usize = MAX_DETS.len();
    let mut precision = vec![-1.0; T * R * 4 * M];
    let mut recall = vec![-1.0; T * 4 * M];
    let thresholds = iou_thresholds();
    let rec_thrs = recall_thresholds();
    let mut q = [[0.0; R]; T];
    let mut rec_t = [0.0; T];

    s.scores.clear();
    s.rank.clear();
    s.image_start.clear();
    for a in 0..4 {
        s.matched[a].clear();
        s.ignored[a].clear();
    }
    s.npig = [0; 4];

    // ---- evaluateImg for every image that has a GT or a detection of this category
    let (mut gi, mut di) = (0, 0);
    while gi < gts.len() || di < dts.len() {
        let img = match (gts.get(gi), dts.get(di)) {
            (Some(g), Some(d)) => g.img.min(d.img),
            (Some(g), None) => g.img,
            (None, Some(d)) => d.img,
            (None, None) => break,
        };
        let g0 = gi;
        while gi < gts.len() && gts[gi].img == img {
            gi += 1;
        }
        let d0 = di;
        while di < dts.len() && dts[di].img == img {
            di += 1;
        }
        let image_gts = &gts[g0..gi];
        s.dt_order.clear();
        s.dt_order.extend(d0..di);
        s.dt_order
            .sort_by(|&x, &y| by_score_desc(dts[x].score, dts[y].score));
        s.dt_order.truncate(MAX_DET_PER_IMAGE);
        let n_d = s.dt_order.len();
        let n_g = image_gts.len();
        s.image_start.push(s.scores.len());
        s.scores.extend(s.dt_order.iter().map(|&x| dts[x].score));
        s.rank.extend(0..n_d as u8);

        // computeIoU, rows = detections (sorted, cut), columns = GT in file order
        s.iou.clear();
        for &x in &s.dt_order {
            let d = &dts[x];
            s.iou
                .extend(image_gts.iter().map(|g| bb_iou(&d.bbox, &g.bbox, g.crowd)));
        }

        for area in AreaRange::ALL {
            let a = area.index();
            s.gt_ignore.clear();
            s.gt_ignore
                .extend(image_gts.iter().map(|g| g.crowd || area.outside(g.area)));
            // gt sorted ignore-last, stable
            s.gt_order.clear();
            s.gt_order.extend((0..n_g).filter(|&g| !s.gt_ignore[g]));
            s.npig[a] += s.gt_order.len();
            s.gt_order.extend((0..n_g).filter(|&g| s.gt_ignore[g]));

            let base = s.matched[a].len();
            s.matched[a].resize(base + n_d, 0);
            s.ignored[a].resize(base + n_d, 0);
            if n_d > 0 && n_g > 0 {
                for (t, &thr) in thresholds.iter().enumerate() {
                    let bit = 1u16 << t;
                    s.gt_taken.clear();
                    s.gt_taken.resize(n_g, false);
                    for d in 0..n_d {
                        let mut best = thr.min(1.0 - 1e-10);
                        let mut m: Option<usize> = None;
                        for (pos, &g) in s.gt_order.iter().enumerate() {
                            if s.gt_taken[pos] && !image_gts[g].crowd {
                                continue;
                            }
                            if let Some(mp) = m {
                                if !s.gt_ignore[s.gt_order[mp]] && s.gt_ignore[g] {
                                    break;
                                }
                            }
                            let v = s.iou[d * n_g + g];
                            if v < best {
                                continue;
                            }
                            best = v;
                            m = Some(pos);
                        }
                        if let Some(mp) = m {
                            let g = s.gt_order[mp];
                            if s.gt_ignore[g] {
                                s.ignored[a][base + d] |= bit;
                            }
                            if image_gts[g].id_nonzero {
                                s.matched[a][base + d] |= bit;
                            }
                            s.gt_taken[mp] = true;
                        }
                    }
                }
            }
            // unmatched detections outside the area range are ignored
            for (d, &x) in s.dt_order.iter().enumerate() {
                if area.outside(dts[x].area) {
                    let unmatched = !s.matched[a][base + d];
                    s.ignored[a][base + d] |= unmatched & ((1u16 << T) - 1);
                }
            }
        }
    }
    let num_images = s.image_start.len();
    if num_images == 0 {
        return CategoryResult { precision, recall };
    }
    s.image_start.push(s.scores.len());

    // ---- accumulate
    // All detections (≤ 100 per image) stable-sorted by score once: the stable sort of the
    // first `maxDet` of each image is this order filtered, as a stable sort is the sort by
    // (score descending, position in the concatenation) and filtering keeps that order.
    s.sorted.clear();
    s.sorted
        .extend(s.scores.iter().enumerate().map(|(x, &v)| (v, x as u32)));
    s.sorted.sort_by(|x, y| by_score_desc(x.0, y.0));
    for (m, &max_det) in MAX_DETS.iter().enumerate() {
        s.order.clear();
        let rank = &s.rank;
        s.order.extend(
            s.sorted
                .iter()
                .map(|&(_, x)| x)
                .filter(|&x| (rank[x as usize] as usize) < max_det),
        );
        for a in 0..4 {
            let npig = s.npig[a];
            if npig == 0 {
                continue;
            }
            interpolated_precisions(
                &s.order,
                &s.matched[a],
                &s.ignored[a],
                npig,
                &rec_thrs,
                (&mut s.rc, &mut s.pr),
                &mut q,
                &mut rec_t,
            );
            for t in 0..T {
                recall[(t * 4 + a) * M + m] = rec_t[t];
                for (r, &v) in q[t].iter().enumerate() {
                    precision[((t * R + r) * 4 + a) * M + m] = v;
                }
            }
        }
    }
    CategoryResult { precision, recall }
}

/// The curves of `accumulate()` for one (category, area range, maxDet), all IoU thresholds:
/// detections `order` (sorted by score, all images of the category, the first `maxDet` of
/// each), their match/ignore bits (bit t for threshold t), `npig` non-ignored GT. Fills the
/// 101 interpolated precisions `q[t]` and the recalls `recall[t]` (`rc[-1]`, 0 without
/// detections).
///
/// Equal, bit for bit, to pycocotools' loop over every detection
/// (`rc = tp/npig`, `pr = tp/(fp+tp+ε)`, envelope, `searchsorted(rc, recThrs, 'left')`), but
/// only the true positives are stored: `rc` rises only there, so `searchsorted` (for a
/// threshold > 0) always lands on one; a false positive or ignored detection has a precision
/// no higher than the true positive before it (same `tp`, no smaller `fp`) or 0 before the
/// first one, so it never raises the envelope; and at recall threshold 0, index 0 holds the
/// envelope's maximum, which is the first true positive's. One pass over the detections
/// serves the 10 thresholds.
#[allow(clippy::too_many_arguments)]
fn interpolated_precisions(
    order: &[u32],
    matched: &[u16],
    ignored: &[u16],
    npig: usize,
    rec_thrs: &[f64; NUM_RECALL_THRESHOLDS],
    (rc, pr): (
        &mut [Vec<f64>; NUM_IOU_THRESHOLDS],
        &mut [Vec<f64>; NUM_IOU_THRESHOLDS],
    ),
    q: &mut [[f64; NUM_RECALL_THRESHOLDS]; NUM_IOU_THRESHOLDS],
    recall: &mut [f64; NUM_IOU_THRESHOLDS],
) {
    const T: usize = NUM_IOU_THRESHOLDS;
    let npig_f = npig as f64;
    for t in 0..T {
        rc[t].clear();
        pr[t].clear();
    }
    // The false positives at threshold t so far are the detections seen that are neither a
    // true positive nor ignored there: `fp[t] = seen − tp[t] − ignored[t]`. A detection
    // ignored at every threshold (unmatched and outside the area range: the common case)
    // counts once in `ignored_everywhere`; only the others loop over the thresholds.
    const EVERY: u16 = (1 << T) - 1;
    let mut tp = [0u32; T];
    let mut n_ignored = [0u32; T];
    let (mut seen, mut ignored_everywhere) = (0u32, 0u32);
    for &x in order {
        let x = x as usize;
        let (Some(&mat), Some(&ign)) = (matched.get(x), ignored.get(x)) else {
            continue;
        };
        seen += 1;
        if ign & EVERY == EVERY {
            ignored_everywhere += 1;
            continue;
        }
        if ign != 0 {
            for (t, n) in n_ignored.iter_mut().enumerate() {
                *n += u32::from((ign >> t) & 1);
            }
        }
        let tp_bits = mat & !ign;
        if tp_bits != 0 {
            for t in 0..T {
                if (tp_bits >> t) & 1 != 0 {
                    tp[t] += 1;
                    let fp = seen - tp[t] - n_ignored[t] - ignored_everywhere;
                    let (tp_f, fp_f) = (tp[t] as f64, fp as f64);
                    rc[t].push(tp_f / npig_f);
                    pr[t].push(tp_f / (fp_f + tp_f + EPS));
                }
            }
        }
    }
    for t in 0..T {
        recall[t] = if order.is_empty() {
            0.0
        } else {
            tp[t] as f64 / npig_f
        };
        let (rc, pr) = (&rc[t], &mut pr[t]);
        // precision envelope
        for i in (1..pr.len()).rev() {
            if pr[i] > pr[i - 1] {
                pr[i - 1] = pr[i];
            }
        }
        // searchsorted(rc, recThrs, side='left'); 0 past the last true positive
        let n = rc.len();
        let mut pi = 0;
        for (qr, &thr) in q[t].iter_mut().zip(rec_thrs) {
            while pi < n && rc[pi] < thr {
                pi += 1;
            }
            *qr = if pi < n { pr[pi] } else { 0.0 };
        }
    }
}

/// Positions of sorted, distinct ids: a table over `[min, max]` where the ids are that dense
/// (COCO's image and category ids usually are), else binary search (which mispredicts its
/// way through ~11 branches per lookup: 300,000 lookups of the 2,000-image set took 15 ms).
struct IdIndex {
    ids: Vec<i64>,
    min: i64,
    /// `table[id − min]`: the position of `id`, or `u32::MAX`.
    table: Vec<u32>,
}

impl IdIndex {
    fn new(ids: Vec<i64>) -> Self {
        let (min, max) = match (ids.first(), ids.last()) {
            (Some(&min), Some(&max)) => (min, max),
            _ => {
                return IdIndex {
                    ids,
                    min: 0,
                    table: Vec::new(),
                };
            }
        };
        let span = max.abs_diff(min);
        let dense = span < 4 * ids.len() as u64 + 1024 && ids.len() < u32::MAX as usize;
        let mut table = Vec::new();
        if dense {
            table = vec![u32::MAX; span as usize + 1];
            for (i, &id) in ids.iter().enumerate() {
                table[id.abs_diff(min) as usize] = i as u32;
            }
        }
        IdIndex { ids, min, table }
    }

    /// The position of `id` among the ids.
    #[inline]
    fn get(&self, id: i64) -> Option<usize> {
        if self.table.is_empty() {
            return self.ids.binary_search(&id).ok();
        }
        let at = id
            .checked_sub(self.min)
            .and_then(|d| usize::try_from(d).ok())?;
        match *self.table.get(at)? {
            u32::MAX => None,
            i => Some(i as usize),
        }
    }
}

/// Evaluates detections against a ground truth, as `COCOeval(gt, gt.loadRes(dt), 'bbox')`
/// followed by `evaluate()`, `accumulate()` and `summarize()`.
///
/// Fails when a detection names an image that the ground truth does not have.
pub fn evaluate(gt: &CocoInstances, dets: &[CocoDetection]) -> Result<CocoEval> {
    let mut img_ids: Vec<i64> = gt.images.iter().map(|i| i.id).collect();
    img_ids.sort_unstable();
    img_ids.dedup();
    let mut cat_ids: Vec<i64> = gt.categories.iter().map(|c| c.id).collect();
    cat_ids.sort_unstable();
    cat_ids.dedup();
    let (images, categories) = (IdIndex::new(img_ids), IdIndex::new(cat_ids));

    let k_count = categories.ids.len();

    // The boxes of each category in file order (two passes: count, then push into vectors
    // of the exact size, so that every box is written once, sequentially in its category).
    let mut gt_count = vec![0usize; k_count];
    for a in &gt.annotations {
        if let (Some(k), Some(_)) = (categories.get(a.category_id), images.get(a.image_id)) {
            gt_count[k] += 1;
        }
    }
    let mut gt_boxes: Vec<Vec<GtBox>> = gt_count.iter().map(|&n| Vec::with_capacity(n)).collect();
    for a in &gt.annotations {
        if let (Some(k), Some(img)) = (categories.get(a.category_id), images.get(a.image_id)) {
            gt_boxes[k].push(GtBox {
                img: img as u32,
                bbox: a.bbox,
                area: a.area,
                crowd: a.iscrowd,
                id_nonzero: a.id != 0,
            });
        }
    }
    // The first detection of an unknown image is the error.
    let mut dt_count = vec![0usize; k_count];
    for (index, d) in dets.iter().enumerate() {
        if images.get(d.image_id).is_none() {
            return Err(Error::UnknownResultImage {
                index,
                image_id: d.image_id,
            });
        }
        if let Some(k) = categories.get(d.category_id) {
            dt_count[k] += 1;
        }
    }
    let mut dt_boxes: Vec<Vec<DtBox>> = dt_count.iter().map(|&n| Vec::with_capacity(n)).collect();
    for d in dets {
        if let (Some(k), Some(img)) = (categories.get(d.category_id), images.get(d.image_id)) {
            dt_boxes[k].push(DtBox {
                img: img as u32,
                bbox: d.bbox,
                score: d.score,
                area: d.bbox[2] * d.bbox[3],
            });
        }
    }

    // Per category, in parallel: its boxes sorted by image, stably (file order within an
    // image: the (category, image, file) order), then evaluated.
    let per_category: Vec<CategoryResult> = gt_boxes
        .into_par_iter()
        .zip(dt_boxes)
        .map_init(Scratch::default, |s, (mut gts, mut dts)| {
            gts.sort_by_key(|g| g.img);
            dts.sort_by_key(|d| d.img);
            eval_category(&gts, &dts, s)
        })
        .collect();

    // pycocotools' layouts, written in order: for each (t, r, k) the category's 4 x M run.
    const T: usize = NUM_IOU_THRESHOLDS;
    const R: usize = NUM_RECALL_THRESHOLDS;
    const M: usize = MAX_DETS.len();
    let mut precision = Vec::with_capacity(T * R * k_count * 4 * M);
    let mut recall = Vec::with_capacity(T * k_count * 4 * M);
    for t in 0..T {
        for r in 0..R {
            for res in &per_category {
                let run = (t * R + r) * 4 * M;
                precision.extend_from_slice(&res.precision[run..run + 4 * M]);
            }
        }
        for res in &per_category {
            recall.extend_from_slice(&res.recall[t * 4 * M..(t + 1) * 4 * M]);
        }
    }
    drop(per_category);
    let mut out = CocoEval {
        cat_ids: categories.ids,
        num_images: images.ids.len(),
        precision,
        recall,
        summary: CocoSummary::from_array([-1.0; 12]),
    };
    let mut stats = [0.0; 12];
    for (s, (is_ap, iou, area, max_det, _)) in stats.iter_mut().zip(SUMMARY_ROWS) {
        *s = out.summarize_one(is_ap, iou, area, max_det);
    }
    out.summary = CocoSummary::from_array(stats);
    Ok(out)
}

#[cfg(test)]
mod tests;
