//! HOTA with TrackEval 1.3.0's semantics: `trackeval.metrics.HOTA.eval_sequence` per sequence,
//! `combine_sequences` over them (see the module docs of [`super`]).

use std::collections::{BTreeMap, HashMap};

use super::{AssignmentSolver, HOTA_ALPHAS, HotaCurves, NUM_ALPHAS, Sequence};
use crate::error::Result;

/// TrackEval's `np.finfo('float').eps`.
const EPS: f64 = f64::EPSILON;

type Curve = [f64; NUM_ALPHAS];

/// One sequence's result: the fields `combine_sequences` reads.
#[derive(Debug, Clone, Copy)]
pub(super) struct SequenceHota {
    tp: Curve,
    fn_: Curve,
    fp: Curve,
    ass_a: Curve,
    ass_re: Curve,
    ass_pr: Curve,
    loca: Curve,
}

impl SequenceHota {
    fn empty() -> Self {
        SequenceHota {
            tp: [0.0; NUM_ALPHAS],
            fn_: [0.0; NUM_ALPHAS],
            fp: [0.0; NUM_ALPHAS],
            ass_a: [0.0; NUM_ALPHAS],
            ass_re: [0.0; NUM_ALPHAS],
            ass_pr: [0.0; NUM_ALPHAS],
            loca: [0.0; NUM_ALPHAS],
        }
    }
}

/// `HOTA().eval_sequence(data)` with the IoUs of `seq` as `similarity_scores`.
pub(super) fn evaluate_sequence(
    seq: &Sequence,
    solver: &mut AssignmentSolver,
) -> Result<SequenceHota> {
    let mut res = SequenceHota::empty();
    let num_gt_dets: usize = seq.frames.iter().map(|f| f.gt.len()).sum();
    let num_tracker_dets: usize = seq.frames.iter().map(|f| f.hyp.len()).sum();
    // TrackEval's early returns (tracker first): LocA is 1, everything else 0.
    if num_tracker_dets == 0 {
        res.fn_ = [num_gt_dets as f64; NUM_ALPHAS];
        res.loca = [1.0; NUM_ALPHAS];
        return Ok(res);
    }
    if num_gt_dets == 0 {
        res.fp = [num_tracker_dets as f64; NUM_ALPHAS];
        res.loca = [1.0; NUM_ALPHAS];
        return Ok(res);
    }

    // Pass 1: the global alignment score between ids. `potential` holds the non-zero entries
    // of TrackEval's `potential_matches_count`, each summed in frame order as numpy does.
    let mut potential: HashMap<(usize, usize), f64> = HashMap::new();
    let mut gt_count = vec![0.0; seq.num_gt_ids];
    let mut tracker_count = vec![0.0; seq.num_hyp_ids];
    let (mut row_sum, mut col_sum) = (Vec::new(), Vec::new());
    for frame in &seq.frames {
        let (ng, nt) = (frame.gt.len(), frame.hyp.len());
        row_sum.clear();
        row_sum.extend((0..ng).map(|i| (0..nt).map(|j| frame.iou(i, j)).sum::<f64>()));
        col_sum.clear();
        col_sum.extend((0..nt).map(|j| (0..ng).map(|i| frame.iou(i, j)).sum::<f64>()));
        for (i, &rs) in row_sum.iter().enumerate() {
            for (j, &cs) in col_sum.iter().enumerate() {
                let sim = frame.iou(i, j);
                let denom = cs + rs - sim;
                if denom > EPS {
                    let sim_iou = sim / denom;
                    if sim_iou != 0.0 {
                        *potential.entry((frame.gt[i], frame.hyp[j])).or_default() += sim_iou;
                    }
                }
            }
        }
        for &g in &frame.gt {
            gt_count[g] += 1.0;
        }
        for &t in &frame.hyp {
            tracker_count[t] += 1.0;
        }
    }
    let alignment: HashMap<(usize, usize), f64> = potential
        .iter()
        .map(|(&(g, t), &p)| ((g, t), p / (gt_count[g] + tracker_count[t] - p)))
        .collect();

    // Pass 2: per frame, the assignment maximising alignment × IoU, then the counts per α.
    // `matches` holds the non-zero entries of TrackEval's `matches_counts`, in row-major order.
    let mut matches: BTreeMap<(usize, usize), [u32; NUM_ALPHAS]> = BTreeMap::new();
    let mut loca_sum = [0.0; NUM_ALPHAS];
    let mut cost = Vec::new();
    for frame in &seq.frames {
        let (ng, nt) = (frame.gt.len(), frame.hyp.len());
        if ng == 0 {
            res.fp.iter_mut().for_each(|v| *v += nt as f64);
            continue;
        }
        if nt == 0 {
            res.fn_.iter_mut().for_each(|v| *v += ng as f64);
            continue;
        }
        cost.clear();
        for i in 0..ng {
            for j in 0..nt {
                let score = alignment
                    .get(&(frame.gt[i], frame.hyp[j]))
                    .copied()
                    .unwrap_or(0.0);
                cost.push(-(score * frame.iou(i, j)));
            }
        }
        let pairs = solver.solve(ng, nt, &cost)?;
        for (a, alpha) in HOTA_ALPHAS.iter().enumerate() {
            let mut num_matches = 0usize;
            let mut sim_sum = 0.0;
            for &(i, j) in pairs {
                let sim = frame.iou(i, j);
                if sim >= alpha - EPS {
                    num_matches += 1;
                    sim_sum += sim;
                    matches
                        .entry((frame.gt[i], frame.hyp[j]))
                        .or_insert([0; NUM_ALPHAS])[a] += 1;
                }
            }
            res.tp[a] += num_matches as f64;
            res.fn_[a] += (ng - num_matches) as f64;
            res.fp[a] += (nt - num_matches) as f64;
            if num_matches > 0 {
                loca_sum[a] += sim_sum;
            }
        }
    }

    // Association scores, averaged over the true positives.
    for a in 0..NUM_ALPHAS {
        let (mut ass_a, mut ass_re, mut ass_pr) = (0.0, 0.0, 0.0);
        for (&(g, t), counts) in &matches {
            let mc = counts[a] as f64;
            let (gc, tc) = (gt_count[g], tracker_count[t]);
            ass_a += mc * (mc / f64::max(1.0, gc + tc - mc));
            ass_re += mc * (mc / f64::max(1.0, gc));
            ass_pr += mc * (mc / f64::max(1.0, tc));
        }
        let tp = f64::max(1.0, res.tp[a]);
        res.ass_a[a] = ass_a / tp;
        res.ass_re[a] = ass_re / tp;
        res.ass_pr[a] = ass_pr / tp;
        res.loca[a] = f64::max(1e-10, loca_sum[a]) / f64::max(1e-10, res.tp[a]);
    }
    Ok(res)
}

/// `HOTA().combine_sequences`, then `_compute_final_fields`.
pub(super) fn combine(sequences: &[SequenceHota]) -> HotaCurves {
    let zero = [0.0; NUM_ALPHAS];
    let (mut tp, mut fn_, mut fp) = (zero, zero, zero);
    let (mut ass_a, mut ass_re, mut ass_pr, mut loca) = (zero, zero, zero, zero);
    for s in sequences {
        for a in 0..NUM_ALPHAS {
            tp[a] += s.tp[a];
            fn_[a] += s.fn_[a];
            fp[a] += s.fp[a];
            ass_a[a] += s.ass_a[a] * s.tp[a];
            ass_re[a] += s.ass_re[a] * s.tp[a];
            ass_pr[a] += s.ass_pr[a] * s.tp[a];
            loca[a] += s.loca[a] * s.tp[a];
        }
    }
    let mut out = HotaCurves {
        hota: zero,
        deta: zero,
        assa: zero,
        det_re: zero,
        det_pr: zero,
        ass_re: zero,
        ass_pr: zero,
        loca: zero,
        owta: zero,
        true_positives: [0; NUM_ALPHAS],
        false_negatives: [0; NUM_ALPHAS],
        false_positives: [0; NUM_ALPHAS],
    };
    for a in 0..NUM_ALPHAS {
        let weight = f64::max(1.0, tp[a]);
        out.assa[a] = ass_a[a] / weight;
        out.ass_re[a] = ass_re[a] / weight;
        out.ass_pr[a] = ass_pr[a] / weight;
        out.loca[a] = f64::max(1e-10, loca[a]) / f64::max(1e-10, tp[a]);
        out.det_re[a] = tp[a] / f64::max(1.0, tp[a] + fn_[a]);
        out.det_pr[a] = tp[a] / f64::max(1.0, tp[a] + fp[a]);
        out.deta[a] = tp[a] / f64::max(1.0, tp[a] + fn_[a] + fp[a]);
        out.hota[a] = (out.deta[a] * out.assa[a]).sqrt();
        out.owta[a] = (out.det_re[a] * out.assa[a]).sqrt();
        // Counts of boxes: exact integers in f64.
        out.true_positives[a] = tp[a] as u64;
        out.false_negatives[a] = fn_[a] as u64;
        out.false_positives[a] = fp[a] as u64;
    }
    out
}
