//! CLEAR MOT and the identity metrics with py-motmetrics 1.4.0's semantics: its
//! `MOTAccumulator.update` event rules per frame, its metric functions per sequence and their
//! `*_m` merges for the `OVERALL` row (see the module docs of [`super`]).

use std::collections::HashMap;

use super::{AssignmentSolver, Sequence};
use crate::error::Result;

/// Counts of one sequence, or summed over sequences (every one of them merges by addition).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Counts {
    pub frames: u64,
    pub num_gt: u64,
    pub num_hyp: u64,
    /// `MATCH` events (switches not included).
    pub matches: u64,
    pub switches: u64,
    pub false_positives: u64,
    pub misses: u64,
    pub transfer: u64,
    pub ascend: u64,
    pub migrate: u64,
    pub gt_tracks: u64,
    pub mostly_tracked: u64,
    pub partially_tracked: u64,
    pub mostly_lost: u64,
    pub fragmentations: u64,
    pub idtp: u64,
}

impl Counts {
    /// motmetrics' `num_detections`: matched ground truths, switches included.
    fn detections(&self) -> u64 {
        self.matches + self.switches
    }

    fn add(&mut self, o: &Counts) {
        self.frames += o.frames;
        self.num_gt += o.num_gt;
        self.num_hyp += o.num_hyp;
        self.matches += o.matches;
        self.switches += o.switches;
        self.false_positives += o.false_positives;
        self.misses += o.misses;
        self.transfer += o.transfer;
        self.ascend += o.ascend;
        self.migrate += o.migrate;
        self.gt_tracks += o.gt_tracks;
        self.mostly_tracked += o.mostly_tracked;
        self.partially_tracked += o.partially_tracked;
        self.mostly_lost += o.mostly_lost;
        self.fragmentations += o.fragmentations;
        self.idtp += o.idtp;
    }
}

/// One sequence's row of `compute_many`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Partial {
    pub counts: Counts,
    /// `Σ d / num_detections`, NaN (0/0) without a match.
    pub motp: f64,
}

/// The `OVERALL` row.
#[derive(Debug, Clone, Copy)]
pub(super) struct Overall {
    pub counts: Counts,
    pub mota: f64,
    pub motp: f64,
    pub idf1: f64,
    pub idp: f64,
    pub idr: f64,
    pub precision: f64,
    pub recall: f64,
}

/// What motmetrics' `num_fragmentations` and `track_ratios` need of one ground-truth track.
#[derive(Debug, Clone, Copy, Default)]
struct Track {
    /// Frames where it is present.
    present: u64,
    /// Frames where it is matched (`MATCH` or `SWITCH`).
    tracked: u64,
    /// It has been tracked at least once.
    started: bool,
    /// It is in a run of misses that followed a tracked frame.
    in_gap: bool,
    /// Gaps closed by a later tracked frame: the tracked → missed transitions between its
    /// first and last tracked frame.
    fragmentations: u64,
}

impl Track {
    fn observe(&mut self, tracked: bool) {
        self.present += 1;
        if tracked {
            self.tracked += 1;
            if self.in_gap {
                self.fragmentations += 1;
                self.in_gap = false;
            }
            self.started = true;
        } else if self.started {
            self.in_gap = true;
        }
    }
}

/// Runs motmetrics' accumulator over one sequence and computes its per-sequence metrics.
///
/// `max_distance` is motmetrics' `max_iou`: a pair is matchable when `1 − IoU ≤ max_distance`.
pub(super) fn evaluate_sequence(
    seq: &Sequence,
    max_distance: f64,
    solver: &mut AssignmentSolver,
) -> Result<Partial> {
    // The accumulator's state, by dense id: `m` (the hypothesis a ground truth was last
    // matched to), `res_m` (the ground truth a hypothesis was last matched to in step 2),
    // the keys of `last_match` and of `hypHistory` (matched at least once).
    let mut last_hyp: Vec<Option<usize>> = vec![None; seq.num_gt_ids];
    let mut last_gt: Vec<Option<usize>> = vec![None; seq.num_hyp_ids];
    let mut gt_ever_matched = vec![false; seq.num_gt_ids];
    let mut hyp_ever_matched = vec![false; seq.num_hyp_ids];
    let mut tracks = vec![Track::default(); seq.num_gt_ids];
    // Frames in which a (gt, hyp) pair is matchable: the identity metrics' true positives.
    let mut pair_frames: HashMap<(usize, usize), u64> = HashMap::new();
    let mut c = Counts::default();
    let mut sum_distance = 0.0;
    let (mut dist, mut cost) = (Vec::new(), Vec::new());
    let (mut gt_done, mut hyp_done) = (Vec::new(), Vec::new());
    let mut accepted: Vec<(usize, usize)> = Vec::new();
    for frame in &seq.frames {
        let (no, nh) = (frame.gt.len(), frame.hyp.len());
        c.frames += 1;
        c.num_gt += no as u64;
        c.num_hyp += nh as u64;
        // The distance matrix as the reference builds it: NaN = do not pair.
        dist.clear();
        dist.extend(frame.iou.iter().map(|&iou| {
            let d = 1.0 - iou;
            if d > max_distance { f64::NAN } else { d }
        }));
        for (k, d) in dist.iter().enumerate() {
            if !d.is_nan() {
                *pair_frames
                    .entry((frame.gt[k / nh], frame.hyp[k % nh]))
                    .or_default() += 1;
            }
        }
        gt_done.clear();
        gt_done.resize(no, false);
        hyp_done.clear();
        hyp_done.resize(nh, false);
        if no > 0 && nh > 0 {
            // 1. Keep the previous frame's matches that are still matchable.
            for i in 0..no {
                let o = frame.gt[i];
                let Some(prev) = last_hyp[o] else { continue };
                let Some(j) = (0..nh).find(|&j| !hyp_done[j] && frame.hyp[j] == prev) else {
                    continue;
                };
                let d = dist[i * nh + j];
                if !d.is_nan() {
                    gt_done[i] = true;
                    hyp_done[j] = true;
                    c.matches += 1;
                    sum_distance += d;
                    gt_ever_matched[o] = true;
                    hyp_ever_matched[prev] = true;
                }
            }
            // 2. Min-cost assignment of the rest.
            let valid = |k: usize| !dist[k].is_nan() && !gt_done[k / nh] && !hyp_done[k % nh];
            accepted.clear();
            if let Some(pairs) = assign_rest(no, nh, &dist, valid, &mut cost, solver)? {
                accepted.extend(pairs.iter().copied().filter(|&(i, j)| valid(i * nh + j)));
            }
            for &(i, j) in &accepted {
                let k = i * nh + j;
                let (o, h, d) = (frame.gt[i], frame.hyp[j], dist[k]);
                let switch = last_hyp[o].is_some_and(|p| p != h);
                if switch && !hyp_ever_matched[h] {
                    c.ascend += 1;
                }
                if last_gt[h].is_some_and(|p| p != o) {
                    if !gt_ever_matched[o] {
                        c.migrate += 1;
                    }
                    c.transfer += 1;
                }
                hyp_ever_matched[h] = true;
                gt_ever_matched[o] = true;
                if switch {
                    c.switches += 1;
                } else {
                    c.matches += 1;
                }
                sum_distance += d;
                last_hyp[o] = Some(h);
                last_gt[h] = Some(o);
                gt_done[i] = true;
                hyp_done[j] = true;
            }
        }
        // 3. and 4.: misses and false positives.
        c.misses += gt_done.iter().filter(|&&m| !m).count() as u64;
        c.false_positives += hyp_done.iter().filter(|&&m| !m).count() as u64;
        for (&o, &tracked) in frame.gt.iter().zip(&gt_done) {
            tracks[o].observe(tracked);
        }
    }
    for t in &tracks {
        let ratio = t.tracked as f64 / t.present as f64;
        if ratio >= 0.8 {
            c.mostly_tracked += 1;
        } else if ratio >= 0.2 {
            c.partially_tracked += 1;
        } else {
            c.mostly_lost += 1;
        }
        c.fragmentations += t.fragmentations;
    }
    c.gt_tracks = seq.num_gt_ids as u64;
    c.idtp = best_identity_matching(&pair_frames, solver)?;
    Ok(Partial {
        motp: sum_distance / c.detections() as f64,
        counts: c,
    })
}

/// Step 2 of `MOTAccumulator.update`: motmetrics' `lsa_solve_scipy` on the `no × nh` distances
/// with the pairs of step 1 masked. `valid(k)` says whether entry `k` may be paired. As
/// motmetrics' `add_expensive_edges`, the others cost `2·r·c + 1` (`r = min(no, nh)`,
/// `c = max |valid| + 1`), which makes the solver maximise the number of valid pairs first;
/// the caller drops the invalid pairs. `None` when nothing is valid (motmetrics then pairs
/// nothing either).
fn assign_rest<'s>(
    no: usize,
    nh: usize,
    dist: &[f64],
    valid: impl Fn(usize) -> bool,
    cost: &mut Vec<f64>,
    solver: &'s mut AssignmentSolver,
) -> Result<Option<&'s [(usize, usize)]>> {
    let mut max_abs: Option<f64> = None;
    let mut all_valid = true;
    for (k, d) in dist.iter().enumerate() {
        if valid(k) {
            max_abs = Some(max_abs.map_or(d.abs(), |m| m.max(d.abs())));
        } else {
            all_valid = false;
        }
    }
    let Some(max_abs) = max_abs else {
        return Ok(None);
    };
    cost.clear();
    if all_valid {
        cost.extend_from_slice(dist);
    } else {
        let large = (2 * no.min(nh)) as f64 * (max_abs + 1.0) + 1.0;
        cost.extend((0..dist.len()).map(|k| if valid(k) { dist[k] } else { large }));
    }
    Ok(Some(solver.solve(no, nh, cost)?))
}

/// A (gt id, hyp id) pair and the number of frames in which it is matchable.
type PairFrames = ((usize, usize), u64);

/// IDTP of one sequence: the largest total number of matchable frames over one-to-one
/// pairings of ground-truth and hypothesis ids — the optimum of motmetrics'
/// `id_global_assignment`, whose cost `Σ(fp + fn)` is `#gt + #hyp − 2·Σ tp` for any pairing.
///
/// The pairs split into connected components (ids linked by a matchable frame), solved one by
/// one; ids without any matchable frame contribute nothing and are left out.
fn best_identity_matching(
    pair_frames: &HashMap<(usize, usize), u64>,
    solver: &mut AssignmentSolver,
) -> Result<u64> {
    if pair_frames.is_empty() {
        return Ok(0);
    }
    // Sorted, so that the result never depends on the hash map's order.
    let mut pairs: Vec<PairFrames> = pair_frames.iter().map(|(&k, &v)| (k, v)).collect();
    pairs.sort_unstable();
    // Union-find over gt ids (as `g`) and hyp ids (as `num_gt + h`).
    let num_gt = pairs.iter().map(|p| p.0.0).max().map_or(0, |g| g + 1);
    let num_hyp = pairs.iter().map(|p| p.0.1).max().map_or(0, |h| h + 1);
    let mut parent: Vec<usize> = (0..num_gt + num_hyp).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for &((g, h), _) in &pairs {
        let (a, b) = (root(&mut parent, g), root(&mut parent, num_gt + h));
        if a != b {
            parent[a] = b;
        }
    }
    let mut components: HashMap<usize, Vec<PairFrames>> = HashMap::new();
    for &p in &pairs {
        let r = root(&mut parent, p.0.0);
        components.entry(r).or_default().push(p);
    }
    let mut total = 0;
    let mut cost = Vec::new();
    for members in components.values() {
        let mut rows: Vec<usize> = members.iter().map(|p| p.0.0).collect();
        let mut cols: Vec<usize> = members.iter().map(|p| p.0.1).collect();
        rows.sort_unstable();
        rows.dedup();
        cols.sort_unstable();
        cols.dedup();
        cost.clear();
        cost.resize(rows.len() * cols.len(), 0.0);
        for &((g, h), n) in members {
            if let (Ok(r), Ok(c)) = (rows.binary_search(&g), cols.binary_search(&h)) {
                cost[r * cols.len() + c] = -(n as f64);
            }
        }
        for &(r, c) in solver.solve(rows.len(), cols.len(), &cost)? {
            // Integer-valued costs: the sum is exact.
            total += (-cost[r * cols.len() + c]) as u64;
        }
    }
    Ok(total)
}

/// `compute_many(..., generate_overall=True)`'s `OVERALL` row.
pub(super) fn combine(partials: &[Partial]) -> Overall {
    let mut c = Counts::default();
    for p in partials {
        c.add(&p.counts);
    }
    // motp_m: Σ motp_s · num_detections_s / Σ num_detections_s (NaN if any motp_s is).
    let mut weighted = 0.0;
    for p in partials {
        weighted += p.motp * p.counts.detections() as f64;
    }
    let det = c.detections() as f64;
    let idtp = c.idtp as f64;
    let idfp = c.num_hyp.saturating_sub(c.idtp) as f64;
    let idfn = c.num_gt.saturating_sub(c.idtp) as f64;
    Overall {
        mota: 1.0 - (c.misses + c.switches + c.false_positives) as f64 / c.num_gt as f64,
        motp: weighted / det,
        idf1: 2.0 * idtp / (c.num_gt + c.num_hyp) as f64,
        idp: idtp / (idtp + idfp),
        idr: idtp / (idtp + idfn),
        precision: det / (c.false_positives as f64 + det),
        recall: det / c.num_gt as f64,
        counts: c,
    }
}
