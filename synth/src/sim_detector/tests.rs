//! Unit tests of the simulated detector. Every statistical test runs on fixed seeds, so its
//! outcome is fixed; the tolerances are wide (several standard errors) so that a legitimate
//! change of the random streams would not break them either.

use std::f64::consts::{FRAC_PI_2, PI};

use ardet_core::{BBox, Category, Detection};

use super::params::DEFAULT_CONFUSERS;
use super::*;

fn cat(name: &str) -> Category {
    Category::from_name(name).expect("test category names are valid")
}

fn cats(names: &[&str]) -> Vec<Category> {
    names.iter().map(|n| cat(n)).collect()
}

/// A fully visible instance with a `w x h` box centred at `(cx, cy)`.
fn instance(object_id: u32, category: &str, cx: f64, cy: f64, w: f64, h: f64) -> GtInstance {
    GtInstance {
        object_id,
        category: cat(category),
        bbox: BBox::new(cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0)
            .expect("test boxes are valid"),
        area_px: w * h,
        visible_fraction: 1.0,
        truncated: false,
        view_azimuth_rad: 0.3,
        distance_m: 2.0,
        extent_m: [0.5, 0.5, 0.9],
    }
}

fn input(seed: u64, frame: u64, roll_rad: f64, instances: &[GtInstance]) -> SimFrameInput<'_> {
    SimFrameInput {
        session_seed: seed,
        frame_index: frame,
        image_roll_rad: roll_rad,
        width: 640,
        height: 480,
        instances,
    }
}

fn detector(params: SimDetectorParams) -> SimDetector {
    SimDetector::new(params).expect("test parameters are valid")
}

fn run(det: &mut SimDetector, input: &SimFrameInput<'_>) -> Vec<Detection> {
    let mut out = Vec::new();
    det.detect(input, &mut out);
    out
}

/// A varied scene: furniture and small objects, some occluded or truncated.
fn scene() -> Vec<GtInstance> {
    let mut v = vec![
        instance(1, "chair", 120.0, 300.0, 140.0, 220.0),
        instance(2, "couch", 400.0, 320.0, 380.0, 200.0),
        instance(3, "dining table", 300.0, 380.0, 260.0, 120.0),
        instance(4, "cup", 310.0, 310.0, 30.0, 34.0),
        instance(5, "tv", 500.0, 120.0, 160.0, 100.0),
        instance(6, "book", 250.0, 300.0, 40.0, 20.0),
    ];
    v[1].visible_fraction = 0.6;
    v[4].truncated = true;
    v
}

// ---------------------------------------------------------------------------------------------
// Hand-computed model functions

#[test]
fn roll_severity_is_piecewise_linear_through_its_anchors() {
    let mut params = SimDetectorParams::default();
    params.roll.tolerance_deg = 10.0;
    params.roll.severity_at_180 = 0.6;
    let d = detector(params);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(d.roll_severity(0.0), 0.0));
    assert!(close(d.roll_severity(10f64.to_radians()), 0.0));
    assert!(close(d.roll_severity(50f64.to_radians()), 0.5)); // (50 − 10) / (90 − 10)
    assert!(close(d.roll_severity(FRAC_PI_2), 1.0));
    assert!(close(d.roll_severity(-FRAC_PI_2), 1.0));
    assert!(close(d.roll_severity(3.0 * FRAC_PI_2), 1.0)); // 270° = −90°
    assert!(close(d.roll_severity(135f64.to_radians()), 0.8)); // 1 + (0.6 − 1)·45/90
    assert!(close(d.roll_severity(PI), 0.6));
    assert!(close(d.roll_severity(-PI), 0.6));
    assert!(close(d.roll_severity(2.0 * PI + 0.05), 0.0));
    assert_eq!(d.roll_severity(f64::NAN), 1.0);
    assert_eq!(d.roll_severity(f64::INFINITY), 1.0);
}

#[test]
fn quality_and_detection_probability_follow_the_recall_model() {
    let params = SimDetectorParams {
        recall: RecallParams {
            base: 0.8,
            size_half_px: 50.0,
            size_exponent: 2.0,
            occlusion_exponent: 1.0,
            truncated_factor: 0.5,
        },
        roll: RollParams {
            recall_factor: 0.25,
            ..RollParams::default()
        },
        ..SimDetectorParams::default()
    };
    let d = detector(params);
    let mut i = instance(1, "chair", 100.0, 100.0, 50.0, 50.0); // √area = s50
    assert!((d.quality(&i) - 0.5).abs() < 1e-12);
    i.area_px = 100.0 * 100.0; // f_size = 1e4 / (1e4 + 2500) = 0.8
    assert!((d.quality(&i) - 0.8).abs() < 1e-12);
    i.visible_fraction = 0.5;
    i.truncated = true; // 0.8 · 0.5 · 0.5
    assert!((d.quality(&i) - 0.2).abs() < 1e-12);
    // p = base · q · (1 − σ(1 − 0.25))
    assert!((d.detection_probability(&i, 0.0) - 0.16).abs() < 1e-12);
    assert!((d.detection_probability(&i, 1.0) - 0.04).abs() < 1e-12);
    assert!((d.detection_probability(&i, 0.5) - 0.8 * 0.2 * 0.625).abs() < 1e-12);
    i.area_px = 0.0;
    assert_eq!(d.quality(&i), 0.0);
}

#[test]
fn sigmoid_and_box_finishing() {
    assert!((super::sigmoid(0.0) - 0.5).abs() < 1e-15);
    assert!((super::sigmoid(2.0) - 1.0 / (1.0 + (-2.0f64).exp())).abs() < 1e-15);
    assert!(super::sigmoid(40.0) <= 1.0);
    let image = (640.0, 480.0);
    let b = super::finished_box(700.0, -5.0, 600.0, 100.0, image, 1.0).expect("box survives");
    assert_eq!(b, BBox::new(600.0, 0.0, 640.0, 100.0).expect("valid"));
    assert!(super::finished_box(10.0, 10.0, 12.0, 40.0, image, 4.0).is_none());
    assert!(super::finished_box(f64::NAN, 10.0, 50.0, 40.0, image, 1.0).is_none());
    assert!(super::finished_box(700.0, 10.0, 800.0, 40.0, image, 1.0).is_none());
}

// ---------------------------------------------------------------------------------------------
// Output invariants

#[test]
fn output_is_capped_sorted_valid_and_inside_the_image() {
    let mut params = SimDetectorParams::default();
    params.false_positives.background_per_frame = 4.0;
    let mut d = detector(params);
    let many: Vec<GtInstance> = (0..40)
        .map(|k| {
            let x = 60.0 + f64::from(k % 8) * 70.0;
            let y = 80.0 + f64::from(k / 8) * 80.0;
            instance(k, "chair", x, y, 150.0, 150.0)
        })
        .collect();
    let mut capped = 0;
    for frame in 0..200 {
        let roll = f64::from(frame as u32) * 0.37;
        let out = run(&mut d, &input(11, frame, roll, &many));
        assert!(out.len() <= 10, "frame {frame}: {} detections", out.len());
        capped += usize::from(out.len() == 10);
        for det in &out {
            assert!(det.p_l > 0.0 && det.p_l <= 1.0, "score {}", det.p_l);
            assert!(det.p_l >= d.params().score.min_score);
            det.validate("det").expect("valid detection");
            let b = &det.bbox;
            assert!(b.x0 >= 0.0 && b.y0 >= 0.0 && b.x1 <= 640.0 && b.y1 <= 480.0);
            assert!(b.width() >= 1.0 && b.height() >= 1.0);
        }
        assert!(
            out.windows(2).all(|w| w[0].p_l >= w[1].p_l),
            "descending scores"
        );
    }
    assert!(
        capped > 150,
        "40 large objects fill the top 10 in most frames ({capped})"
    );

    let mut few = SimDetectorParams::default();
    few.score.max_detections = 3;
    let mut d = detector(few);
    for frame in 0..50 {
        assert!(run(&mut d, &input(11, frame, 0.0, &many)).len() <= 3);
    }
}

#[test]
fn bad_input_never_panics_and_is_ignored() {
    let mut d = detector(SimDetectorParams::default());
    let mut bad = instance(1, "chair", 100.0, 100.0, 80.0, 80.0);
    bad.bbox.x1 = f64::NAN;
    let mut inverted = instance(2, "chair", 100.0, 100.0, 80.0, 80.0);
    std::mem::swap(&mut inverted.bbox.x0, &mut inverted.bbox.x1);
    let mut nan_area = instance(3, "chair", 100.0, 100.0, 80.0, 80.0);
    nan_area.area_px = f64::NAN;
    let mut weird = instance(4, "chair", 300.0, 200.0, 200.0, 200.0);
    weird.visible_fraction = 7.0;
    weird.view_azimuth_rad = f64::NAN;
    weird.extent_m = [f64::NAN, -1.0, f64::INFINITY];
    weird.distance_m = f64::NAN;
    let instances = [bad, inverted, nan_area, weird];
    let mut params = SimDetectorParams::default();
    params.false_positives.background_per_frame = 0.0;
    params.false_positives.object_prob = 0.0;
    let mut clean = detector(params);
    for frame in 0..100 {
        for roll in [f64::NAN, f64::NEG_INFINITY, 1e300, 0.0] {
            for det in run(&mut d, &input(3, frame, roll, &instances)) {
                det.validate("det").expect("valid detection");
            }
        }
        // Only instance 4 is usable: every detection comes from it.
        for det in run(&mut clean, &input(3, frame, 0.0, &instances)) {
            assert!(det.bbox.x0 >= 150.0 && det.bbox.y0 >= 50.0, "{det:?}");
        }
    }
    let mut empty = input(3, 0, 0.0, &instances);
    empty.width = 0;
    assert!(run(&mut d, &empty).is_empty());
}

// ---------------------------------------------------------------------------------------------
// Determinism

#[test]
fn same_input_same_output_whatever_the_order_history_or_instance() {
    let scene = scene();
    let mut a = detector(SimDetectorParams::default());
    let mut b = detector(SimDetectorParams::default());
    let mut reversed = scene.clone();
    reversed.reverse();
    let mut out = Vec::new();
    for frame in 0..100 {
        let roll = f64::from(frame as u32) * 0.21;
        let first = run(&mut a, &input(99, frame, roll, &scene));
        // The same detector again, another detector, the reverse instance order, and a reused
        // buffer holding the previous frame's output.
        assert_eq!(first, run(&mut a, &input(99, frame, roll, &scene)));
        assert_eq!(first, run(&mut b, &input(99, frame, roll, &scene)));
        assert_eq!(first, run(&mut b, &input(99, frame, roll, &reversed)));
        a.detect(&input(99, frame, roll, &scene), &mut out);
        assert_eq!(first, out);
    }
    // Different seeds give different results.
    let differ = (0..50)
        .filter(|&f| {
            run(&mut a, &input(1, f, 0.0, &scene)) != run(&mut a, &input(2, f, 0.0, &scene))
        })
        .count();
    assert!(differ > 40, "{differ}");
}

#[test]
fn an_objects_detections_do_not_depend_on_the_other_objects_in_view() {
    let mut params = SimDetectorParams::default();
    params.score.max_detections = 1000; // no top-k coupling
    let mut d = detector(params);
    let scene = scene();
    let alone = &scene[..2];
    for frame in 0..200 {
        let with_all = run(&mut d, &input(5, frame, 1.0, &scene));
        let mut remaining = with_all.clone();
        for det in run(&mut d, &input(5, frame, 1.0, alone)) {
            let at = remaining.iter().position(|x| *x == det);
            assert!(
                at.is_some(),
                "frame {frame}: {det:?} vanished with more objects"
            );
            if let Some(at) = at {
                remaining.swap_remove(at);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Failure modes

/// Fraction of `instances` (over `frames` frames at `roll_rad`) with no detection of IoU ≥ 0.5,
/// and the fraction of matched ones whose best match has a wrong label.
fn miss_and_confusion(
    d: &mut SimDetector,
    instances: &[GtInstance],
    frames: u64,
    roll_rad: f64,
) -> (f64, f64) {
    let (mut missed, mut total, mut wrong, mut matched) = (0, 0, 0, 0);
    for frame in 0..frames {
        let out = run(d, &input(2024, frame, roll_rad, instances));
        for gt in instances {
            total += 1;
            let best = out
                .iter()
                .filter(|det| det.bbox.iou(&gt.bbox) >= 0.5)
                .max_by(|x, y| x.p_l.total_cmp(&y.p_l));
            match best {
                None => missed += 1,
                Some(det) => {
                    matched += 1;
                    wrong += usize::from(det.label != gt.category);
                }
            }
        }
    }
    (
        missed as f64 / total as f64,
        wrong as f64 / matched.max(1) as f64,
    )
}

#[test]
fn misses_and_confusion_grow_with_roll() {
    let mut params = SimDetectorParams::default();
    params.false_positives.object_prob = 0.0;
    params.false_positives.background_per_frame = 0.0;
    params.view.confusion_prob = 0.0; // isolate the roll-induced confusion
    // Two large, clear objects apart from each other: q ≈ 0.99.
    let objects = [
        instance(1, "chair", 160.0, 240.0, 200.0, 260.0),
        instance(2, "tv", 480.0, 200.0, 220.0, 150.0),
    ];

    // A strongly roll-sensitive detector shows the mechanism plainly.
    let mut strong = params.clone();
    strong.roll.recall_factor = 0.35;
    strong.roll.confusion_prob = 0.35;
    strong.roll.jitter_gain = 1.0;
    let mut d = detector(strong);
    let (miss_0, wrong_0) = miss_and_confusion(&mut d, &objects, 2000, 0.0);
    let (miss_5, _) = miss_and_confusion(&mut d, &objects, 2000, 5f64.to_radians());
    let (miss_90, wrong_90) = miss_and_confusion(&mut d, &objects, 2000, FRAC_PI_2);
    let (miss_180, _) = miss_and_confusion(&mut d, &objects, 2000, PI);
    let (miss_m90, _) = miss_and_confusion(&mut d, &objects, 2000, -FRAC_PI_2);
    // Expected detection rates: 0.95·q ≈ 0.94 at 0°; 0.95·q·0.35 ≈ 0.33 at 90° (the jitter
    // adds a few IoU < 0.5 misses, more at 90° where it is doubled).
    assert!(miss_0 < 0.15, "miss rate at 0°: {miss_0}");
    assert!(miss_90 > 0.6, "miss rate at 90°: {miss_90}");
    assert!(miss_180 > miss_0 + 0.45, "{miss_180} vs {miss_0}");
    assert!(
        (miss_m90 - miss_90).abs() < 0.05,
        "±90° alike: {miss_m90} vs {miss_90}"
    );
    assert!(
        (miss_5 - miss_0).abs() < 0.03,
        "inside the tolerance: {miss_5} vs {miss_0}"
    );
    assert!(
        wrong_0 == 0.0 && wrong_90 > 0.15,
        "confusion {wrong_90} vs {wrong_0}"
    );

    // The calibrated defaults (a milder penalty: the paper's OC gain bounds it) still miss
    // several times more often at 90° and confuse more.
    let mut d = detector(params.clone());
    let (miss_0, wrong_0) = miss_and_confusion(&mut d, &objects, 2000, 0.0);
    let (miss_90, wrong_90) = miss_and_confusion(&mut d, &objects, 2000, FRAC_PI_2);
    assert!(
        miss_90 > 2.5 * miss_0 && miss_90 > miss_0 + 0.1,
        "{miss_90} vs {miss_0}"
    );
    assert!(
        wrong_90 > wrong_0 + 0.05,
        "confusion {wrong_90} vs {wrong_0}"
    );

    // A small object is mostly missed even upright; occlusion and truncation cost recall.
    let small = [instance(3, "cup", 320.0, 240.0, 18.0, 18.0)];
    let (miss_small, _) = miss_and_confusion(&mut d, &small, 2000, 0.0);
    assert!(miss_small > 0.85, "small objects: {miss_small}");
    let mut hidden = objects;
    for h in &mut hidden {
        h.visible_fraction = 0.4;
        h.truncated = true;
    }
    let (miss_hidden, _) = miss_and_confusion(&mut d, &hidden, 2000, 0.0);
    assert!(
        miss_hidden > miss_0 + 0.3,
        "occluded+truncated: {miss_hidden} vs {miss_0}"
    );
}

#[test]
fn side_confusion_is_consistent_for_the_same_object_and_side() {
    let mut params = SimDetectorParams::default();
    params.false_positives.object_prob = 0.0;
    params.false_positives.background_per_frame = 0.0;
    params.recall.base = 1.0;
    params.score.min_score = 1e-9;
    params.confusion.true_label_prob = 0.0; // the top box then carries the side's label
    params.view.confusion_prob = 0.3;
    let mut d = detector(params.clone());
    let sectors = f64::from(params.view.sectors);
    let (mut sides, mut confusing_sides, mut mixed_frames) = (0, 0, 0);
    for object_id in 0..60u32 {
        let name = ["chair", "couch", "tv", "cup"][object_id as usize % 4];
        for side in 0..params.view.sectors {
            // One azimuth per nominal sector (the detector's sides are offset per object).
            let azimuth = (f64::from(side) + 0.5) / sectors * std::f64::consts::TAU - PI;
            let mut gt = instance(object_id, name, 320.0, 240.0, 260.0, 260.0);
            gt.view_azimuth_rad = azimuth;
            let expected = d.side_confuser(77, object_id, gt.category, azimuth);
            // The side's answer is a pure function of (seed, object, side).
            assert_eq!(
                expected,
                d.side_confuser(77, object_id, gt.category, azimuth)
            );
            sides += 1;
            confusing_sides += usize::from(expected.is_some());
            let mut wrong_labels = Vec::new();
            let mut confused_frames = 0;
            for frame in 0..40 {
                let out = run(&mut d, &input(77, frame, 0.0, std::slice::from_ref(&gt)));
                let Some(top) = out.iter().find(|x| x.bbox.iou(&gt.bbox) >= 0.5) else {
                    continue;
                };
                if let Some(best_wrong) = out
                    .iter()
                    .filter(|x| x.label != gt.category && x.bbox.iou(&gt.bbox) >= 0.5)
                    .map(|x| x.label)
                    .next()
                {
                    wrong_labels.push(best_wrong);
                }
                confused_frames += usize::from(top.label != gt.category);
            }
            wrong_labels.dedup();
            match expected {
                // A confusing side shows its one confuser, in most frames (consistency 0.9).
                Some(confuser) => {
                    assert_eq!(
                        wrong_labels,
                        vec![confuser],
                        "object {object_id} side {side}"
                    );
                    assert!(confused_frames >= 26, "{confused_frames}/40");
                }
                // Upright and not confusing: always the true label.
                None => assert!(wrong_labels.is_empty(), "{wrong_labels:?}"),
            }
            mixed_frames += usize::from(expected.is_some() && confused_frames < 40);
        }
    }
    // About view.confusion_prob = 0.3 of the sides are confusing; not all frames of them
    // (consistency 0.9 < 1).
    let rate = confusing_sides as f64 / sides as f64;
    assert!((0.18..0.42).contains(&rate), "{rate}");
    assert!(mixed_frames > 0);

    // The same side seen from slightly different azimuths in one side answers the same; most
    // objects are confused from some side and not from others.
    let mut both = 0;
    for object_id in 0..60u32 {
        let answers: Vec<Option<Category>> = (0..64)
            .map(|k| {
                let azimuth = f64::from(k) / 64.0 * std::f64::consts::TAU;
                d.side_confuser(77, object_id, cat("chair"), azimuth)
            })
            .collect();
        both += usize::from(answers.iter().any(Option::is_some) && answers.contains(&None));
        let changes = answers.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(changes <= params.view.sectors as usize, "{changes} changes");
    }
    assert!(both > 30, "{both}");
    // Categories without confusers are never side-confused.
    assert!((0..100).all(|id| d.side_confuser(77, id, cat("person"), 0.5).is_none()));
}

/// Conservative `[min_w, max_w, min_h, max_h]` (metres) for the labels of the implausibility
/// test, in the spirit of the paper's Table 1.
const SIZE_TABLE: &[(&str, [f64; 4])] = &[
    ("chair", [0.35, 1.0, 0.6, 1.3]),
    ("couch", [0.7, 3.2, 0.5, 1.2]),
    ("bed", [0.8, 2.6, 0.3, 1.4]),
    ("dining table", [0.6, 3.0, 0.5, 1.1]),
    ("tv", [0.05, 2.0, 0.2, 1.3]), // a flat panel seen edge-on is a few cm wide
    ("laptop", [0.2, 0.5, 0.15, 0.4]),
    ("cup", [0.04, 0.2, 0.05, 0.2]),
    ("vase", [0.05, 0.5, 0.1, 0.8]),
    ("book", [0.1, 0.5, 0.02, 0.4]),
    ("cell phone", [0.05, 0.2, 0.05, 0.2]),
    ("car", [1.5, 5.5, 1.2, 2.5]),
    ("elephant", [2.0, 7.0, 2.0, 4.0]),
    ("person", [0.3, 1.2, 1.0, 2.1]),
];

#[test]
fn false_positives_have_implausible_metric_sizes_more_often_than_true_positives() {
    let focal_px = 500.0;
    let wall_m = 3.5; // distance of the background the test scene puts behind the objects
    let mut params = SimDetectorParams::default();
    params.false_positives.small_labels = cats(&["cup", "book", "cell phone"]);
    params.false_positives.large_labels = cats(&["car", "elephant", "person"]);
    params.confusers = [
        ("chair", "couch"),
        ("couch", "chair"),
        ("bed", "dining table"),
        ("dining table", "bed"),
        ("tv", "laptop"),
        ("cup", "vase"),
    ]
    .iter()
    .map(|(c, into)| ConfuserEntry {
        category: cat(c),
        into: vec![cat(into)],
    })
    .collect();
    params.score.min_score = 0.05;
    let mut d = detector(params);

    // (category, [width, depth, height]) of realistic objects.
    let kinds: [(&str, [f64; 3]); 7] = [
        ("chair", [0.5, 0.5, 0.9]),
        ("couch", [2.0, 0.9, 0.85]),
        ("bed", [1.6, 2.0, 0.6]),
        ("dining table", [1.6, 0.9, 0.75]),
        ("tv", [1.0, 0.1, 0.6]),
        ("cup", [0.09, 0.09, 0.1]),
        ("book", [0.15, 0.22, 0.04]),
    ];
    let size_of = |label: Category| -> [f64; 4] {
        SIZE_TABLE
            .iter()
            .find(|(n, _)| *n == label.name())
            .map(|(_, r)| *r)
            .unwrap_or_else(|| panic!("the test table lacks {}", label.name()))
    };
    let (mut tp, mut tp_bad, mut fp, mut fp_bad) = (0, 0, 0, 0);
    for frame in 0..400u64 {
        // Three objects per frame, projected with focal_px.
        let scene: Vec<GtInstance> = (0..3)
            .map(|k| {
                let id = (frame * 3 + k) as u32;
                let (name, extent) = kinds[(id as usize * 5 + frame as usize) % kinds.len()];
                let azimuth = 0.7 * id as f64;
                let w_m = extent[0] * azimuth.cos().abs() + extent[1] * azimuth.sin().abs();
                // 1.5–3.3 m, or farther where the object would not fit its 200x300 px slot.
                let distance = (1.5 + 0.6 * (k as f64) + 0.01 * (frame % 30) as f64)
                    .max(w_m * focal_px / 200.0)
                    .max(extent[2] * focal_px / 300.0);
                let (w, h) = (w_m / distance * focal_px, extent[2] / distance * focal_px);
                let cx = 110.0 + 210.0 * k as f64;
                let mut gt = instance(id, name, cx, 300.0, w, h);
                gt.distance_m = distance;
                gt.extent_m = extent;
                gt.view_azimuth_rad = azimuth;
                gt
            })
            .collect();
        for det in run(&mut d, &input(8, frame, 0.0, &scene)) {
            let is_tp = scene
                .iter()
                .any(|g| g.category == det.label && g.bbox.iou(&det.bbox) >= 0.5);
            // The scale filter's distance: the object covering most of the box, else the wall.
            let d_m = scene
                .iter()
                .filter_map(|g| {
                    let inter = g.bbox.intersection(&det.bbox)?.area();
                    (inter >= 0.5 * det.bbox.area()).then_some((inter, g.distance_m))
                })
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map_or(wall_m, |(_, dist)| dist);
            // Eq. 1: D_w = w / f_x · d, D_h = h / f_y · d.
            let (dw, dh) = (
                det.bbox.width() / focal_px * d_m,
                det.bbox.height() / focal_px * d_m,
            );
            let [min_w, max_w, min_h, max_h] = size_of(det.label);
            let plausible = (min_w..=max_w).contains(&dw) && (min_h..=max_h).contains(&dh);
            if is_tp {
                tp += 1;
                tp_bad += usize::from(!plausible);
            } else {
                fp += 1;
                fp_bad += usize::from(!plausible);
            }
        }
    }
    let tp_rate = tp_bad as f64 / tp as f64;
    let fp_rate = fp_bad as f64 / fp as f64;
    assert!(tp > 300 && fp > 300, "{tp} true and {fp} false positives");
    assert!(tp_rate < 0.1, "implausible true positives: {tp_rate}");
    assert!(fp_rate > 0.7, "implausible false positives: {fp_rate}");
    assert!(fp_rate > tp_rate + 0.6, "{fp_rate} vs {tp_rate}");
}

#[test]
fn true_positives_score_higher_than_false_positives_on_average_but_overlap() {
    let mut d = detector(SimDetectorParams::default());
    let scene = scene();
    // True positives; wrong labels on a true box (confusions); boxes on no object.
    let (mut tp, mut confused, mut fp) = (Vec::new(), Vec::new(), Vec::new());
    for frame in 0..600 {
        for det in run(&mut d, &input(31, frame, 0.0, &scene)) {
            let on = |g: &&GtInstance| g.bbox.iou(&det.bbox) >= 0.5;
            let class = if scene.iter().filter(on).any(|g| g.category == det.label) {
                &mut tp
            } else if scene.iter().any(|g| on(&g)) {
                &mut confused
            } else {
                &mut fp
            };
            class.push(det.p_l);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (n_tp, n_confused, n_fp) = (tp.len(), confused.len(), fp.len());
    assert!(
        n_tp > 500 && n_confused > 50 && n_fp > 500,
        "{n_tp} {n_confused} {n_fp}"
    );
    let (m_tp, m_confused, m_fp) = (mean(&tp), mean(&confused), mean(&fp));
    assert!(m_tp > m_fp + 0.01, "true {m_tp} vs false {m_fp}");
    assert!(m_tp > m_confused, "true {m_tp} vs confused {m_confused}");
    let fp_max = fp.iter().copied().fold(0.0, f64::max);
    let tp_min = tp.iter().copied().fold(1.0, f64::min);
    assert!(
        fp_max > 0.9 && tp_min < 0.5,
        "overlap: fp max {fp_max}, tp min {tp_min}"
    );
}

#[test]
fn jitter_is_proportional_to_box_size() {
    let mut params = SimDetectorParams::default();
    params.false_positives.object_prob = 0.0;
    params.false_positives.background_per_frame = 0.0;
    params.recall.base = 1.0;
    params.boxes.jitter_frac = 0.05;
    let mut d = detector(params);
    let mut mean_abs_error = |w: f64, h: f64| {
        let gt = [instance(1, "chair", 320.0, 240.0, w, h)];
        let (mut sum, mut n) = (0.0, 0.0);
        for frame in 0..800 {
            for det in run(&mut d, &input(4, frame, 0.0, &gt)) {
                sum += (det.bbox.x0 - gt[0].bbox.x0).abs() / w;
                sum += (det.bbox.y1 - gt[0].bbox.y1).abs() / h;
                n += 2.0;
            }
        }
        sum / n
    };
    // E|N(0, σ²)| = σ·√(2/π) ≈ 0.0399 for σ = 0.05 of the size, whatever the size.
    let big = mean_abs_error(300.0, 300.0);
    let small = mean_abs_error(100.0, 60.0);
    let expected = 0.05 * (2.0 / PI).sqrt();
    assert!((big - expected).abs() < 0.006, "{big}");
    assert!((small - expected).abs() < 0.006, "{small}");
}

// ---------------------------------------------------------------------------------------------
// Parameters and TOML

#[test]
fn shipped_toml_equals_default() {
    let shipped = SimDetectorParams::shipped().expect("the shipped TOML parses");
    assert_eq!(shipped, SimDetectorParams::default());
    // Every default name resolved (names() drops nothing).
    let default = SimDetectorParams::default();
    assert_eq!(default.confusers.len(), DEFAULT_CONFUSERS.len());
    for (entry, (name, into)) in default.confusers.iter().zip(DEFAULT_CONFUSERS) {
        assert_eq!(entry.category.name(), *name);
        assert_eq!(entry.into.len(), into.len());
    }
    assert_eq!(default.roll.confusion_labels.len(), 17);
    assert_eq!(default.false_positives.small_labels.len(), 9);
    assert_eq!(default.false_positives.large_labels.len(), 6);
    default.validate().expect("defaults are valid");
}

#[test]
fn toml_round_trips_through_strings_and_files() {
    let mut params = SimDetectorParams::default();
    params.recall.base = 0.5;
    params.roll.confusion_labels = cats(&["dining table", "person"]);
    params.view.sectors = 5;
    params.score.max_detections = 7;
    params.confusers.truncate(3);
    let text = params.to_toml_string().expect("serialises");
    assert!(text.contains("\"dining table\""), "names, not ids:\n{text}");
    assert_eq!(
        SimDetectorParams::from_toml_str(&text, "test").expect("parses"),
        params
    );
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sim.toml");
    params.save(&path).expect("saves");
    assert_eq!(SimDetectorParams::load(&path).expect("loads"), params);
    // Ids are accepted as well as names; missing fields take their defaults.
    let partial = "[recall]\nbase = 0.4\n\n[[confuser]]\ncategory = 62\ninto = [63, \"bed\"]\n";
    let p = SimDetectorParams::from_toml_str(partial, "partial").expect("parses");
    assert_eq!(p.recall.base, 0.4);
    assert_eq!(p.recall.size_half_px, RecallParams::default().size_half_px);
    assert_eq!(p.score, ScoreParams::default());
    assert_eq!(p.confusers.len(), 1);
    assert_eq!(p.confusers[0].into, cats(&["couch", "bed"]));
}

/// The error of parsing `text`, as a string.
fn parse_error(text: &str) -> String {
    match SimDetectorParams::from_toml_str(text, "bad.toml") {
        Ok(p) => panic!("{text:?} parsed: {p:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_parameters_are_rejected_with_the_field_named() {
    for (text, field) in [
        (
            "[false_positives]\nbackground_per_frame = -1.0",
            "false_positives.background_per_frame",
        ),
        (
            "[false_positives]\nobject_prob = -0.1",
            "false_positives.object_prob",
        ),
        ("[view]\nconfusion_prob = 1.5", "view.confusion_prob"),
        ("[recall]\nbase = 1.01", "recall.base"),
        ("[score]\ntp_logit_mean = nan", "score.tp_logit_mean"),
        ("[roll]\nrecall_factor = nan", "roll.recall_factor"),
        ("[boxes]\njitter_frac = inf", "boxes.jitter_frac"),
        ("[roll]\ntolerance_deg = 90.0", "roll.tolerance_deg"),
        ("[score]\nmin_score = 0.0", "score.min_score"),
        ("[score]\nmax_detections = 0", "score.max_detections"),
        ("[view]\nsectors = 0", "view.sectors"),
        (
            "[false_positives]\ncover_min = 0.9\ncover_max = 0.5",
            "false_positives.cover_max",
        ),
        (
            "[false_positives]\nsmall_labels = []",
            "false_positives.small_labels",
        ),
        (
            "[[confuser]]\ncategory = \"cup\"\ninto = []",
            "confuser[0] (cup)",
        ),
        (
            "[[confuser]]\ncategory = \"cup\"\ninto = [\"cup\"]",
            "confuser[0] (cup)",
        ),
        (
            "[[confuser]]\ncategory = \"cup\"\ninto = [\"vase\"]\n[[confuser]]\ncategory = \"cup\"\ninto = [\"bowl\"]",
            "confuser[1] (cup)",
        ),
    ] {
        let message = parse_error(text);
        assert!(message.contains(field), "{text:?}: {message}");
        assert!(message.contains("bad.toml"), "{text:?}: {message}");
    }
    // Schema errors name the key.
    assert!(parse_error("[recall]\nbsae = 0.5").contains("bsae"));
    assert!(parse_error("[recall]\nbase = \"high\"").contains("base"));
    assert!(parse_error("[roll]\nconfusion_labels = [\"sofa\"]").contains("sofa"));
    assert!(parse_error("[[confuser]]\ncategory = 12\ninto = [\"cup\"]").contains("12"));
    assert!(parse_error("recall = 3").contains("recall"));

    // The constructor and the writer validate too.
    let mut params = SimDetectorParams::default();
    params.confusion.true_label_prob = 2.0;
    let err = SimDetector::new(params.clone()).expect_err("invalid");
    assert!(matches!(
        err,
        SimDetectorError::InvalidParam { ref field, .. } if field == "confusion.true_label_prob"
    ));
    assert!(params.to_toml_string().is_err());

    let missing = std::path::Path::new("/nonexistent/ardet/sim_detector.toml");
    let err = SimDetectorParams::load(missing).expect_err("missing file");
    assert!(matches!(err, SimDetectorError::Io { .. }));
    assert!(
        err.to_string()
            .contains("/nonexistent/ardet/sim_detector.toml")
    );
}
