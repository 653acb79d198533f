//! Hand-computed cases of the tracking metrics and the assignment solver against brute force.

use super::*;

fn b(id: u64, x: f64) -> TrackedBox {
    TrackedBox {
        id,
        category: 0,
        bbox: [x, 0.0, x + 10.0, 10.0],
    }
}

fn frame(gt: Vec<TrackedBox>, hyp: Vec<TrackedBox>) -> TrackingFrame {
    TrackingFrame { gt, hyp }
}

fn eval(sequences: &[Vec<TrackingFrame>]) -> TrackingMetrics {
    evaluate_tracking(sequences, &TrackingConfig::default()).expect("valid input")
}

#[test]
fn alphas_are_numpys_arange() {
    // `np.arange(0.05, 0.99, 0.05).tolist()` printed by numpy 2.2.6.
    let numpy = [
        0.05,
        0.1,
        0.15000000000000002,
        0.2,
        0.25,
        0.3,
        0.35000000000000003,
        0.4,
        0.45,
        0.5,
        0.55,
        0.6000000000000001,
        0.6500000000000001,
        0.7000000000000001,
        0.7500000000000001,
        0.8,
        0.8500000000000001,
        0.9000000000000001,
        0.9500000000000001,
    ];
    assert_eq!(HOTA_ALPHAS, numpy);
}

#[test]
fn perfect_tracker_scores_one() {
    // Two objects over five frames, one leaving after frame 2; the tracker has other ids and
    // jittered boxes that still overlap well.
    let frames: Vec<TrackingFrame> = (0..5)
        .map(|t| {
            let x = t as f64 * 3.0;
            let mut gt = vec![b(1, x), b(2, 50.0 + x)];
            let mut hyp = vec![b(100, x + 0.5), b(200, 50.0 + x)];
            if t > 2 {
                gt.pop();
                hyp.pop();
            }
            frame(gt, hyp)
        })
        .collect();
    let m = eval(&[frames]);
    assert_eq!(m.mota, 1.0);
    assert_eq!(m.idf1, 1.0);
    assert_eq!((m.idp, m.idr), (1.0, 1.0));
    assert_eq!((m.num_gt, m.num_hyp, m.matches), (8, 8, 8));
    assert_eq!((m.id_switches, m.fragmentations, m.misses), (0, 0, 0));
    assert_eq!((m.num_gt_tracks, m.mostly_tracked), (2, 2));
    // Jittered boxes: IoU 9.5/10.5 for the 5 boxes of track 1, 1 for the others.
    let iou = 95.0 / 105.0;
    let motp = 5.0 * (1.0 - iou) / 8.0;
    assert!((m.motp - motp).abs() < 1e-15, "{}", m.motp);
    // HOTA is 1 at every α ≤ IoU; above, the shifted boxes stop counting.
    assert!(m.hota < 1.0);
    for (a, alpha) in HOTA_ALPHAS.iter().enumerate() {
        if *alpha <= iou {
            assert_eq!(m.hota_curves.hota[a], 1.0, "alpha {alpha}");
        }
    }

    // Exact boxes: HOTA, DetA, AssA, LocA are 1 and MOTP 0.
    let exact: Vec<TrackingFrame> = (0..4)
        .map(|t| frame(vec![b(1, t as f64)], vec![b(9, t as f64)]))
        .collect();
    let m = eval(&[exact]);
    assert_eq!((m.mota, m.idf1, m.motp), (1.0, 1.0, 0.0));
    assert_eq!((m.hota, m.deta, m.assa, m.loca), (1.0, 1.0, 1.0, 1.0));
}

#[test]
fn one_id_switch_worked_out() {
    // One object (gt id 1) over four frames, covered exactly (IoU 1) by hypothesis 10 in
    // frames 0–1 and by hypothesis 20 in frames 2–3.
    //
    // CLEAR MOT: frame 2 finds 10 gone, matches 20, and 1 was last matched to 10: a SWITCH
    // (and an ASCEND: 20 was never matched). 4 gt, 4 matched, 0 FP, 0 misses:
    //   MOTA = 1 − (0 + 1 + 0)/4 = 0.75, MOTP = 0.
    // Identity: pairs (1,10) and (1,20) are matchable in 2 frames each; one gt id takes one
    // hyp id: IDTP = 2, IDFN = 4 − 2 = 2, IDFP = 4 − 2 = 2,
    //   IDF1 = 2·2/(4 + 4) = 0.5, IDP = IDR = 0.5.
    // HOTA: every frame has one pair of IoU 1, matched at every α: TP = 4, DetA = 1, LocA = 1.
    //   Matches per id pair: 2 and 2; gt count 4, tracker counts 2 and 2:
    //   AssA = (2·2/(4+2−2) + 2·2/(4+2−2))/4 = 0.5, HOTA = √0.5,
    //   AssRe = (2·2/4 + 2·2/4)/4 = 0.5, AssPr = (2·2/2 + 2·2/2)/4 = 1.
    let frames: Vec<TrackingFrame> = (0..4)
        .map(|t| frame(vec![b(1, 0.0)], vec![b(if t < 2 { 10 } else { 20 }, 0.0)]))
        .collect();
    let m = eval(&[frames]);
    assert_eq!(m.id_switches, 1);
    assert_eq!((m.num_ascend, m.num_transfer, m.num_migrate), (1, 0, 0));
    assert_eq!((m.matches, m.misses, m.false_positives), (4, 0, 0));
    assert_eq!(m.mota, 0.75);
    assert_eq!(m.motp, 0.0);
    assert_eq!((m.idtp, m.idfn, m.idfp), (2, 2, 2));
    assert_eq!((m.idf1, m.idp, m.idr), (0.5, 0.5, 0.5));
    assert_eq!((m.deta, m.loca), (1.0, 1.0));
    assert_eq!(m.assa, 0.5);
    assert_eq!(m.ass_re, 0.5);
    assert_eq!(m.ass_pr, 1.0);
    assert!((m.hota - 0.5f64.sqrt()).abs() < 1e-15);
    assert_eq!(m.fragmentations, 0);
}

#[test]
fn fragmentations_count_gaps_between_tracked_frames() {
    // Tracked pattern of gt 1: M T M T M M T M (trailing and leading misses do not count):
    // two gaps closed by a later tracked frame.
    let pattern = [false, true, false, true, false, false, true, false];
    let frames: Vec<TrackingFrame> = pattern
        .iter()
        .map(|&tracked| {
            frame(
                vec![b(1, 0.0)],
                if tracked { vec![b(5, 0.0)] } else { vec![] },
            )
        })
        .collect();
    let m = eval(&[frames]);
    assert_eq!(m.fragmentations, 2);
    assert_eq!((m.matches, m.misses), (3, 5));
    // Tracked in 3 of 8 frames: partially tracked.
    assert_eq!(
        (m.mostly_tracked, m.partially_tracked, m.mostly_lost),
        (0, 1, 0)
    );
}

#[test]
fn previous_match_is_kept_over_a_better_one() {
    // Frame 0: gt 1 matches hyp 7 (IoU 1). Frame 1: hyp 7 overlaps gt 1 at IoU 8/12 and hyp 8
    // covers it exactly, but motmetrics keeps 7 (still matchable): no switch; 8 is a FP.
    let frames = vec![
        frame(vec![b(1, 0.0)], vec![b(7, 0.0)]),
        frame(vec![b(1, 0.0)], vec![b(7, 2.0), b(8, 0.0)]),
    ];
    let m = eval(&[frames]);
    assert_eq!((m.id_switches, m.false_positives, m.matches), (0, 1, 2));
    let d = 1.0 - 80.0 / 120.0;
    assert!((m.motp - d / 2.0).abs() < 1e-15);
}

#[test]
fn categories_never_match() {
    let mut h = b(7, 0.0);
    h.category = 3;
    let m = eval(&[vec![frame(vec![b(1, 0.0)], vec![h])]]);
    assert_eq!((m.matches, m.misses, m.false_positives), (0, 1, 1));
    assert_eq!(m.mota, -1.0);
    assert_eq!((m.idf1, m.hota), (0.0, 0.0));
}

#[test]
fn empty_inputs_follow_the_references() {
    // No box at all: motmetrics' ratios are 0/0, TrackEval's HOTA 0 with LocA 1.
    for sequences in [
        vec![],
        vec![vec![]],
        vec![vec![TrackingFrame::default(); 3]],
    ] {
        let m = eval(&sequences);
        assert!(m.mota.is_nan() && m.motp.is_nan() && m.idf1.is_nan());
        assert_eq!((m.hota, m.deta, m.assa, m.loca), (0.0, 0.0, 0.0, 1.0));
        assert_eq!(m.num_gt + m.num_hyp, 0);
    }
    // Hypotheses only: MOTA is −∞ (motmetrics' 1 − FP/0), IDF1 0.
    let m = eval(&[vec![frame(vec![], vec![b(1, 0.0)])]]);
    assert_eq!(m.mota, f64::NEG_INFINITY);
    assert_eq!(m.idf1, 0.0);
    // MOTP of two sequences, one without a match: NaN, as motmetrics' OVERALL row.
    let m = eval(&[
        vec![frame(vec![b(1, 0.0)], vec![])],
        vec![frame(vec![b(1, 0.0)], vec![b(2, 0.0)])],
    ]);
    assert!(m.motp.is_nan());
    assert_eq!(m.mota, 0.5);
}

#[test]
fn ids_are_per_sequence() {
    let seq = vec![frame(vec![b(1, 0.0)], vec![b(1, 0.0)])];
    let m = eval(&[seq.clone(), seq]);
    assert_eq!((m.num_gt_tracks, m.id_switches, m.idtp), (2, 0, 2));
    assert_eq!(m.idf1, 1.0);
}

#[test]
fn bad_input_is_named() {
    let cfg = TrackingConfig::default();
    let mut bad = b(1, 0.0);
    bad.bbox[2] = -1.0;
    let good = vec![frame(vec![b(1, 0.0)], vec![])];
    let err = evaluate_tracking(
        &[good.clone(), vec![frame(vec![], vec![b(3, 0.0), bad])]],
        &cfg,
    )
    .expect_err("x1 < x0");
    assert_eq!(
        err.to_string(),
        "tracking: sequences[1].frames[0].hyp[1].bbox: x1 = -1 < x0 = 0"
    );
    bad.bbox = [0.0, f64::NAN, 1.0, 1.0];
    let err = evaluate_tracking(&[vec![frame(vec![bad], vec![])]], &cfg).expect_err("NaN");
    assert!(
        err.to_string()
            .contains("frames[0].gt[0].bbox: a coordinate is not finite")
    );
    bad.bbox = [-1e300, 0.0, 1e300, 1e300];
    let err = evaluate_tracking(&[vec![frame(vec![bad], vec![])]], &cfg).expect_err("overflow");
    assert!(err.to_string().contains("the area overflows"), "{err}");
    let dup = vec![
        good[0].clone(),
        frame(vec![b(4, 0.0), b(5, 20.0), b(4, 40.0)], vec![]),
    ];
    let err = evaluate_tracking(&[dup], &cfg).expect_err("duplicate");
    assert_eq!(
        err.to_string(),
        "tracking: sequences[0].frames[1].gt[2].id: id 4 is already used by \
         sequences[0].frames[1].gt[0] in this frame"
    );
    for t in [0.0, -0.5, 1.5, f64::NAN] {
        let cfg = TrackingConfig { iou_threshold: t };
        let err = evaluate_tracking(&[], &cfg).expect_err("threshold");
        assert!(
            err.to_string()
                .starts_with("tracking: config.iou_threshold: ")
        );
    }
}

/// Minimum total cost over all assignments of min(rows, cols) pairs, by enumeration.
fn brute_force(rows: usize, cols: usize, cost: &[f64]) -> f64 {
    fn go(r: usize, rows: usize, cols: usize, cost: &[f64], used: &mut [bool], left: usize) -> f64 {
        if left == 0 {
            return 0.0;
        }
        if rows - r < left {
            return f64::INFINITY;
        }
        // Row `r` unassigned (only possible when rows > cols) ...
        let mut best = go(r + 1, rows, cols, cost, used, left);
        // ... or assigned to a free column.
        for c in 0..cols {
            if !used[c] {
                used[c] = true;
                best = best.min(cost[r * cols + c] + go(r + 1, rows, cols, cost, used, left - 1));
                used[c] = false;
            }
        }
        best
    }
    go(0, rows, cols, cost, &mut vec![false; cols], rows.min(cols))
}

#[test]
fn assignment_is_optimal_on_random_matrices() {
    let mut state = 0x5EED_u64;
    let mut next = || {
        // SplitMix64.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut solver = AssignmentSolver::default();
    for case in 0..600 {
        let rows = (next() % 7) as usize;
        let cols = (next() % 7) as usize;
        // Some matrices with small integer costs (many ties), some negative, some uniform.
        let cost: Vec<f64> = (0..rows * cols)
            .map(|_| match case % 3 {
                0 => (next() % 4) as f64,
                1 => (next() >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0,
                _ => -((next() >> 11) as f64 / (1u64 << 53) as f64),
            })
            .collect();
        let pairs = solver.solve(rows, cols, &cost).expect("finite").to_vec();
        assert_eq!(pairs.len(), rows.min(cols), "case {case}");
        assert!(
            pairs.windows(2).all(|w| w[0].0 < w[1].0),
            "rows sorted, distinct"
        );
        let mut seen = vec![false; cols];
        for &(_, c) in &pairs {
            assert!(!std::mem::replace(&mut seen[c], true), "column used twice");
        }
        let total: f64 = pairs.iter().map(|&(r, c)| cost[r * cols + c]).sum();
        let best = brute_force(rows, cols, &cost);
        assert!(
            (total - best).abs() < 1e-9,
            "case {case}: {total} vs {best}"
        );
    }
}

#[test]
fn assignment_ties_resolve_as_scipy() {
    // scipy returns the identity for a constant matrix (its issue #11602), and for a tall one
    // the first columns' rows.
    let pairs = linear_sum_assignment(3, 3, &[1.0; 9]).expect("finite");
    assert_eq!(pairs, vec![(0, 0), (1, 1), (2, 2)]);
    let pairs = linear_sum_assignment(3, 2, &[0.0; 6]).expect("finite");
    assert_eq!(pairs, vec![(0, 0), (1, 1)]);
    assert!(linear_sum_assignment(0, 4, &[]).expect("empty").is_empty());
    assert!(linear_sum_assignment(2, 2, &[0.0, f64::NAN, 1.0, 1.0]).is_err());
    assert!(linear_sum_assignment(2, 2, &[0.0; 3]).is_err());
}
