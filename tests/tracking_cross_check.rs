//! ardet-eval's tracking metrics equal py-motmetrics 1.4.0 (CLEAR MOT, identity) and
//! TrackEval 1.3.0 (HOTA) to 1e-9, every count exactly, on seeded random sequences and a few
//! hand-built edge cases.
//!
//! The random cases have 1–3 sequences of 5–40 frames: tracks of two categories that appear,
//! disappear and reappear (occlusion), hypotheses that jitter, miss runs of frames (fragments),
//! change id, swap ids with another track, reuse the id of an ended track, take the wrong
//! category, linger while their object is occluded, or come twice (a shifted duplicate under a
//! fresh id); false positives (some with ids that recur), frames without ground truth and
//! frames without hypotheses, boxes in shuffled order. Half the sequences are crowded (tracks
//! start close together and cross), so that boxes overlap and every matching rule matters.
//! All cases are written to one JSON file and `tests/reference/tracking_reference.py` runs
//! once over them (the packages are pinned in `scripts/requirements.txt` and
//! `scripts/requirements-nodeps.txt`); a missing interpreter or package fails the test.

use std::process::Command;

use ardet_eval::tracking::{
    HOTA_ALPHAS, TrackedBox, TrackingConfig, TrackingFrame, TrackingMetrics, evaluate_tracking,
};
use ardet_tests::{Rng, python};
use serde_json::{Value, json};

const RANDOM_CASES: u64 = 32;

struct Case {
    name: String,
    iou_threshold: f64,
    sequences: Vec<Vec<TrackingFrame>>,
}

/// One ground-truth track of a generated sequence.
struct Track {
    gt_id: u64,
    category: u32,
    start: usize,
    end: usize,
    /// Frames `[occluded.0, occluded.1)` without the ground truth.
    occluded: (usize, usize),
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    vx: f64,
    vy: f64,
    /// Relative box noise of the hypotheses.
    jitter: f64,
    miss_p: f64,
    hyp_id: u64,
    /// Frames left in a run of missed detections.
    missing: usize,
}

fn random_sequence(rng: &mut Rng) -> Vec<TrackingFrame> {
    let n_frames = 5 + rng.below(36);
    let n_tracks = 1 + rng.below(8);
    let gt_base = 10 * rng.below(1000) as u64;
    let mut next_hyp_id = 1 + rng.below(50) as u64;
    // Half the sequences are crowded: tracks start near one point and cross each other, so
    // that boxes overlap and the assignment has choices to make.
    let crowd = rng
        .chance(0.5)
        .then(|| (rng.range(40.0, 500.0), rng.range(40.0, 360.0)));
    let mut tracks: Vec<Track> = (0..n_tracks)
        .map(|k| {
            let start = rng.below(n_frames);
            let end = start + 1 + rng.below(n_frames - start);
            let occ_start = start + rng.below(end - start);
            let occ_len = if rng.chance(0.4) { 1 + rng.below(4) } else { 0 };
            let hyp_id = next_hyp_id;
            next_hyp_id += 1 + rng.below(3) as u64;
            Track {
                gt_id: gt_base + 3 * k as u64,
                category: rng.below(2) as u32,
                start,
                end,
                occluded: (occ_start, occ_start + occ_len),
                x: crowd.map_or(rng.range(0.0, 560.0), |c| c.0 + rng.range(-40.0, 40.0)),
                y: crowd.map_or(rng.range(0.0, 400.0), |c| c.1 + rng.range(-30.0, 30.0)),
                w: rng.range(15.0, 80.0),
                h: rng.range(15.0, 80.0),
                vx: rng.range(-6.0, 6.0),
                vy: rng.range(-4.0, 4.0),
                jitter: if rng.chance(0.15) {
                    0.0
                } else {
                    rng.range(0.02, 0.35)
                },
                miss_p: rng.range(0.0, 0.25),
                hyp_id,
                missing: 0,
            }
        })
        .collect();
    let fp_ids: Vec<u64> = (0..3).map(|k| 900_000 + k).collect();
    let mut free_ids: Vec<u64> = Vec::new();
    let mut next_fp_id = 1_000_000;
    let mut frames = Vec::with_capacity(n_frames);
    for t in 0..n_frames {
        // Ids of tracks that ended become free for the tracker to reuse.
        for tr in tracks.iter().filter(|tr| tr.end == t) {
            free_ids.push(tr.hyp_id);
        }
        for tr in tracks.iter_mut().filter(|tr| tr.start == t && t > 0) {
            if !free_ids.is_empty() && rng.chance(0.3) {
                tr.hyp_id = free_ids.swap_remove(rng.below(free_ids.len()));
            }
        }
        let active: Vec<usize> = (0..tracks.len())
            .filter(|&k| tracks[k].start <= t && t < tracks[k].end)
            .collect();
        // Two tracks swap their hypothesis ids.
        if active.len() >= 2 && rng.chance(0.06) {
            let a = active[rng.below(active.len())];
            let b = active[rng.below(active.len())];
            let (ia, ib) = (tracks[a].hyp_id, tracks[b].hyp_id);
            tracks[a].hyp_id = ib;
            tracks[b].hyp_id = ia;
        }
        let mut frame = TrackingFrame::default();
        for &k in &active {
            let tr = &mut tracks[k];
            // A new id for the rest of the track.
            if rng.chance(0.04) {
                free_ids.push(tr.hyp_id);
                tr.hyp_id = next_hyp_id;
                next_hyp_id += 1;
            }
            let dt = (t - tr.start) as f64;
            let (x, y) = (tr.x + tr.vx * dt, tr.y + tr.vy * dt);
            let gt_box = [x, y, x + tr.w, y + tr.h];
            let occluded = tr.occluded.0 <= t && t < tr.occluded.1;
            if !occluded {
                frame.gt.push(TrackedBox {
                    id: tr.gt_id,
                    category: tr.category,
                    bbox: gt_box,
                });
            }
            if tr.missing > 0 {
                tr.missing -= 1;
                continue;
            }
            if rng.chance(0.06) {
                tr.missing = rng.below(4);
                continue;
            }
            if rng.chance(tr.miss_p) || (occluded && !rng.chance(0.3)) {
                continue;
            }
            let j = tr.jitter;
            let (dw, dh) = (tr.w * j, tr.h * j);
            let mut bbox = [
                gt_box[0] + rng.range(-dw, dw),
                gt_box[1] + rng.range(-dh, dh),
                gt_box[2] + rng.range(-dw, dw),
                gt_box[3] + rng.range(-dh, dh),
            ];
            if bbox[2] < bbox[0] {
                bbox.swap(0, 2);
            }
            if bbox[3] < bbox[1] {
                bbox.swap(1, 3);
            }
            let category = if rng.chance(0.05) {
                1 - tr.category
            } else {
                tr.category
            };
            frame.hyp.push(TrackedBox {
                id: tr.hyp_id,
                category,
                bbox,
            });
            // A second, shifted detection of the same object under a fresh id.
            if rng.chance(0.06) {
                let (sx, sy) = (rng.range(-0.3, 0.3) * tr.w, rng.range(-0.3, 0.3) * tr.h);
                frame.hyp.push(TrackedBox {
                    id: next_hyp_id,
                    category: tr.category,
                    bbox: [
                        gt_box[0] + sx,
                        gt_box[1] + sy,
                        gt_box[2] + sx,
                        gt_box[3] + sy,
                    ],
                });
                next_hyp_id += 1;
            }
        }
        // False positives: some with recurring ids, some new.
        let mut used_fp = Vec::new();
        if rng.chance(0.4) {
            for _ in 0..1 + rng.below(3) {
                let id = if rng.chance(0.5) {
                    let id = fp_ids[rng.below(fp_ids.len())];
                    if used_fp.contains(&id) {
                        continue;
                    }
                    id
                } else {
                    next_fp_id += 1;
                    next_fp_id
                };
                used_fp.push(id);
                let (x, y) = (rng.range(0.0, 600.0), rng.range(0.0, 440.0));
                frame.hyp.push(TrackedBox {
                    id,
                    category: rng.below(2) as u32,
                    bbox: [x, y, x + rng.range(10.0, 70.0), y + rng.range(10.0, 70.0)],
                });
            }
        }
        if rng.chance(0.07) {
            frame.gt.clear();
        } else if rng.chance(0.07) {
            frame.hyp.clear();
        }
        rng.shuffle(&mut frame.gt);
        rng.shuffle(&mut frame.hyp);
        frames.push(frame);
    }
    frames
}

fn random_case(seed: u64) -> Case {
    let mut rng = Rng(0x7AC4_0000 + seed);
    let n = 1 + rng.below(3);
    Case {
        name: format!("random {seed}"),
        iou_threshold: [0.5, 0.5, 0.3, 0.7][seed as usize % 4],
        sequences: (0..n).map(|_| random_sequence(&mut rng)).collect(),
    }
}

fn bx(id: u64, category: u32, bbox: [f64; 4]) -> TrackedBox {
    TrackedBox { id, category, bbox }
}

fn edge_cases() -> Vec<Case> {
    let f = |gt: Vec<TrackedBox>, hyp: Vec<TrackedBox>| TrackingFrame { gt, hyp };
    let moving = |id: u64, t: usize| bx(id, 0, [t as f64, 0.0, t as f64 + 10.0, 10.0]);
    let case = |name: &str, t: f64, sequences| Case {
        name: name.into(),
        iou_threshold: t,
        sequences,
    };
    vec![
        case(
            "all empty",
            0.5,
            vec![vec![TrackingFrame::default(); 3], vec![]],
        ),
        case(
            "no hyp at all",
            0.5,
            vec![
                (0..6)
                    .map(|t| f(vec![moving(1, t), moving(2, 30 + t)], vec![]))
                    .collect(),
            ],
        ),
        case(
            "no gt at all",
            0.5,
            vec![(0..6).map(|t| f(vec![], vec![moving(4, t)])).collect()],
        ),
        case(
            "one sequence without a match",
            0.5,
            vec![
                vec![f(vec![moving(1, 0)], vec![])],
                (0..4)
                    .map(|t| f(vec![moving(1, t)], vec![moving(9, t)]))
                    .collect(),
            ],
        ),
        case(
            "one id switch",
            0.5,
            vec![
                (0..4)
                    .map(|t| {
                        f(
                            vec![moving(1, 0)],
                            vec![moving(if t < 2 { 10 } else { 20 }, 0)],
                        )
                    })
                    .collect(),
            ],
        ),
        case(
            "exact boxes at threshold 1",
            1.0,
            vec![
                (0..5)
                    .map(|t| {
                        f(
                            vec![moving(1, t), moving(2, 50)],
                            vec![moving(5, t), moving(6, 51)],
                        )
                    })
                    .collect(),
            ],
        ),
        case(
            "zero-area and cross-category boxes",
            0.5,
            vec![
                (0..4)
                    .map(|t| {
                        let x = t as f64;
                        f(
                            vec![
                                bx(1, 0, [x, 0.0, x, 10.0]),
                                bx(2, 1, [20.0, 20.0, 40.0, 40.0]),
                                bx(3, 0, [50.0, 50.0, 60.0, 60.0]),
                            ],
                            vec![
                                bx(7, 0, [x, 0.0, x, 10.0]),
                                bx(8, 0, [20.0, 20.0, 40.0, 40.0]),
                                bx(9, 0, [50.0, 50.0, 60.0, 60.5]),
                            ],
                        )
                    })
                    .collect(),
            ],
        ),
    ]
}

fn boxes_json(boxes: &[TrackedBox]) -> Value {
    boxes
        .iter()
        .map(|b| json!([b.id, b.category, b.bbox[0], b.bbox[1], b.bbox[2], b.bbox[3]]))
        .collect()
}

fn case_json(c: &Case) -> Value {
    let sequences: Vec<Value> = c
        .sequences
        .iter()
        .map(|frames| {
            frames
                .iter()
                .map(|f| json!({"gt": boxes_json(&f.gt), "hyp": boxes_json(&f.hyp)}))
                .collect()
        })
        .collect();
    json!({"name": c.name, "iou_threshold": c.iou_threshold, "sequences": sequences})
}

/// A reference number: JSON numbers, or "nan" / "inf" / "-inf".
fn reference_number(v: &Value, what: &str) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().expect("f64"),
        Value::String(s) if s == "nan" => f64::NAN,
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        _ => panic!("{what}: not a number in the reference output: {v}"),
    }
}

/// Compares everything of one case, returning the largest absolute difference.
fn compare(case: &str, got: &TrackingMetrics, reference: &Value) -> f64 {
    let mut max_diff: f64 = 0.0;
    let mut close = |what: &str, ours: f64, theirs: &Value| {
        let theirs = reference_number(theirs, what);
        let same_special =
            (ours.is_nan() && theirs.is_nan()) || (ours.is_infinite() && ours == theirs);
        if same_special {
            return;
        }
        let diff = (ours - theirs).abs();
        assert!(
            diff <= 1e-9,
            "{case}: {what}: ardet {ours}, reference {theirs}"
        );
        max_diff = max_diff.max(diff);
    };
    let mot = &reference["mot"];
    for (what, ours, key) in [
        ("MOTA", got.mota, "mota"),
        ("MOTP", got.motp, "motp"),
        ("IDF1", got.idf1, "idf1"),
        ("IDP", got.idp, "idp"),
        ("IDR", got.idr, "idr"),
        ("precision", got.precision, "precision"),
        ("recall", got.recall, "recall"),
    ] {
        close(what, ours, &mot[key]);
    }
    let h = &reference["hota"];
    for (what, ours, key) in [
        ("HOTA", got.hota, "HOTA_mean"),
        ("DetA", got.deta, "DetA_mean"),
        ("AssA", got.assa, "AssA_mean"),
        ("LocA", got.loca, "LocA_mean"),
        ("DetRe", got.det_re, "DetRe_mean"),
        ("DetPr", got.det_pr, "DetPr_mean"),
        ("AssRe", got.ass_re, "AssRe_mean"),
        ("AssPr", got.ass_pr, "AssPr_mean"),
        ("OWTA", got.owta, "OWTA_mean"),
        ("HOTA(0)", got.hota_0, "HOTA(0)"),
        ("LocA(0)", got.loca_0, "LocA(0)"),
    ] {
        close(what, ours, &h[key]);
    }
    let c = &got.hota_curves;
    for (key, curve) in [
        ("HOTA", &c.hota),
        ("DetA", &c.deta),
        ("AssA", &c.assa),
        ("DetRe", &c.det_re),
        ("DetPr", &c.det_pr),
        ("AssRe", &c.ass_re),
        ("AssPr", &c.ass_pr),
        ("LocA", &c.loca),
        ("OWTA", &c.owta),
    ] {
        for (a, ours) in curve.iter().enumerate() {
            close(&format!("{key}[{a}]"), *ours, &h[key][a]);
        }
    }
    let count = |what: &str, ours: u64, theirs: &Value| {
        let theirs = reference_number(theirs, what);
        assert_eq!(ours as f64, theirs, "{case}: {what}");
    };
    for (key, curve) in [
        ("HOTA_TP", &c.true_positives),
        ("HOTA_FN", &c.false_negatives),
        ("HOTA_FP", &c.false_positives),
    ] {
        for (a, ours) in curve.iter().enumerate() {
            count(&format!("{key}[{a}]"), *ours, &h[key][a]);
        }
    }
    for (what, ours, key) in [
        ("id switches", got.id_switches, "num_switches"),
        ("fragmentations", got.fragmentations, "num_fragmentations"),
        ("gt boxes", got.num_gt, "num_objects"),
        ("hyp boxes", got.num_hyp, "num_predictions"),
        ("matches", got.matches, "num_detections"),
        ("MATCH events", got.matches - got.id_switches, "num_matches"),
        (
            "false positives",
            got.false_positives,
            "num_false_positives",
        ),
        ("misses", got.misses, "num_misses"),
        ("gt tracks", got.num_gt_tracks, "num_unique_objects"),
        ("mostly tracked", got.mostly_tracked, "mostly_tracked"),
        (
            "partially tracked",
            got.partially_tracked,
            "partially_tracked",
        ),
        ("mostly lost", got.mostly_lost, "mostly_lost"),
        ("frames", got.num_frames, "num_frames"),
        ("IDTP", got.idtp, "idtp"),
        ("IDFP", got.idfp, "idfp"),
        ("IDFN", got.idfn, "idfn"),
        ("transfers", got.num_transfer, "num_transfer"),
        ("ascends", got.num_ascend, "num_ascend"),
        ("migrates", got.num_migrate, "num_migrate"),
    ] {
        count(what, ours, &mot[key]);
    }
    // The α grid, bit for bit.
    let alphas: Vec<f64> = h["alphas"]
        .as_array()
        .expect("alphas")
        .iter()
        .map(|v| reference_number(v, "alpha"))
        .collect();
    assert_eq!(alphas, HOTA_ALPHAS, "{case}: alphas");
    max_diff
}

#[test]
fn tracking_metrics_equal_motmetrics_and_trackeval() {
    let mut cases: Vec<Case> = (0..RANDOM_CASES).map(random_case).collect();
    cases.extend(edge_cases());
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("cases.json");
    let input: Vec<Value> = cases.iter().map(case_json).collect();
    std::fs::write(&path, serde_json::to_vec(&input).expect("JSON")).expect("write cases");

    let interpreter = python();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference/tracking_reference.py"
    );
    let output = Command::new(&interpreter)
        .arg(script)
        .arg(&path)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {} (set ARDET_PYTHON or run `bash scripts/python-env`): {e}",
                interpreter.display()
            )
        });
    assert!(
        output.status.success(),
        "tracking_reference.py failed (motmetrics 1.4.0 and trackeval 1.3.0 are needed: run \
         `bash scripts/python-env`):\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let reference: Vec<Value> = serde_json::from_slice(&output.stdout).expect("reference JSON");
    assert_eq!(reference.len(), cases.len());

    let config = |c: &Case| TrackingConfig {
        iou_threshold: c.iou_threshold,
    };
    let mut max_diff: f64 = 0.0;
    let mut seen = [0u64; 8];
    let (mut frames, mut sequences) = (0, 0);
    for (case, want) in cases.iter().zip(&reference) {
        assert_eq!(want["name"], case.name.as_str());
        let got = evaluate_tracking(&case.sequences, &config(case))
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        max_diff = max_diff.max(compare(&case.name, &got, want));
        if case.name.starts_with("random") {
            for (s, n) in seen.iter_mut().zip([
                got.id_switches,
                got.fragmentations,
                got.num_transfer,
                got.num_ascend,
                got.num_migrate,
                got.false_positives,
                got.misses,
                got.partially_tracked,
            ]) {
                *s += n;
            }
            frames += got.num_frames;
            sequences += case.sequences.len();
        }
    }
    // The random cases exercise every event kind.
    assert!(
        seen.iter().all(|&n| n > 0),
        "switches, fragmentations, transfers, ascends, migrates, FP, misses, partially \
         tracked: {seen:?}"
    );
    eprintln!(
        "{} cases ({RANDOM_CASES} random: {sequences} sequences, {frames} frames; events \
         {seen:?}): max |ardet − reference| = {max_diff:e}",
        cases.len()
    );
}
