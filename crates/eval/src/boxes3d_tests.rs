use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, SQRT_2};

use ardet_core::nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

use super::*;

fn cube(center: [f64; 3]) -> GravityBox {
    GravityBox {
        center,
        size: [1.0, 1.0, 1.0],
        yaw: 0.0,
    }
}

fn close(got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "got {got}, want {want} (±{tol})");
}

// ---- the box ------------------------------------------------------------------------------

#[test]
fn axes_are_nalgebra_rotation_about_y() {
    for yaw in [0.0, 0.3, FRAC_PI_2, -2.0, PI] {
        let r = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw);
        let b = GravityBox {
            center: [1.0, 2.0, 3.0],
            size: [2.0, 4.0, 6.0],
            yaw,
        };
        let c = b.corners();
        let signs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        for (i, (sx, sz)) in signs.into_iter().enumerate() {
            for (k, sy) in [(0, -1.0), (4, 1.0)] {
                let local = Vector3::new(sx * 1.0, sy * 2.0, sz * 3.0);
                let want = Vector3::new(1.0, 2.0, 3.0) + r * local;
                for d in 0..3 {
                    close(c[i + k][d], want[d], 1e-12);
                }
            }
        }
        // own x = (cos, 0, −sin), own z = (sin, 0, cos)
        let x = r * Vector3::x();
        let z = r * Vector3::z();
        close(x[0], yaw.cos(), 1e-15);
        close(x[2], -yaw.sin(), 1e-15);
        close(z[0], yaw.sin(), 1e-15);
        close(z[2], yaw.cos(), 1e-15);
    }
    // yaw = +90°: x → −z
    let b = GravityBox {
        center: [0.0; 3],
        size: [2.0, 1.0, 0.0001],
        yaw: FRAC_PI_2,
    };
    let c = b.corners();
    close(c[1][0], 0.0, 1e-4);
    close(c[1][2], -1.0, 1e-4);
}

#[test]
fn footprint_is_counter_clockwise_and_volume() {
    let b = GravityBox {
        center: [0.5, 0.0, -1.0],
        size: [2.0, 3.0, 0.5],
        yaw: 1.1,
    };
    let f = b.footprint([0.0, 0.0]);
    let mut twice = 0.0;
    for i in 0..4 {
        twice += cross(f[i], f[(i + 1) % 4]);
    }
    close(twice / 2.0, 1.0, 1e-12);
    assert_eq!(b.volume(), 3.0);
}

#[test]
fn validate_names_the_field() {
    let good = cube([0.0; 3]);
    good.validate("b").unwrap();
    let cases = [
        (
            GravityBox {
                center: [f64::NAN, 0.0, 0.0],
                ..good
            },
            "b.center",
        ),
        (
            GravityBox {
                center: [0.0, 1e8, 0.0],
                ..good
            },
            "b.center",
        ),
        (
            GravityBox {
                size: [1.0, 0.0, 1.0],
                ..good
            },
            "b.size",
        ),
        (
            GravityBox {
                size: [1.0, -1.0, 1.0],
                ..good
            },
            "b.size",
        ),
        (
            GravityBox {
                size: [f64::INFINITY, 1.0, 1.0],
                ..good
            },
            "b.size",
        ),
        (
            GravityBox {
                yaw: f64::NAN,
                ..good
            },
            "b.yaw",
        ),
    ];
    for (b, field) in cases {
        let err = b.validate("b").unwrap_err();
        assert!(
            matches!(&err, Error::Boxes3d { field: f, .. } if f == field),
            "{err}"
        );
    }
}

// ---- IoU by hand ----------------------------------------------------------------------------

#[test]
fn identical_boxes() {
    let b = GravityBox {
        center: [3.0, 1.0, -2.0],
        size: [0.7, 1.3, 2.1],
        yaw: 0.4,
    };
    close(iou_3d(&b, &b), 1.0, 1e-12);
    let far = GravityBox {
        center: [1e6, 5.0, -1e6],
        ..b
    };
    close(iou_3d(&far, &far), 1.0, 1e-12);
}

#[test]
fn disjoint_boxes() {
    assert_eq!(iou_3d(&cube([0.0; 3]), &cube([3.0, 0.0, 0.0])), 0.0);
    assert_eq!(iou_3d(&cube([0.0; 3]), &cube([0.0, 0.0, -1.5])), 0.0);
    assert_eq!(iou_3d(&cube([0.0; 3]), &cube([0.0, 2.0, 0.0])), 0.0);
    // Footprints disjoint while the bounding circles overlap.
    let turned = GravityBox {
        yaw: FRAC_PI_4,
        ..cube([0.95, 0.0, 0.95])
    };
    assert_eq!(iou_3d(&cube([0.0; 3]), &turned), 0.0);
}

#[test]
fn unit_cubes_offset_half_along_x() {
    // ∩ = 0.5 · 1 · 1, ∪ = 1 + 1 − 0.5 = 1.5.
    close(
        iou_3d(&cube([0.0; 3]), &cube([0.5, 0.0, 0.0])),
        1.0 / 3.0,
        1e-12,
    );
    // Same along z, both turned by the same yaw and moved along their own x: still 1/3.
    let yaw = 0.7;
    let a = GravityBox {
        yaw,
        ..cube([0.0; 3])
    };
    let b = GravityBox {
        yaw,
        ..cube([0.5 * yaw.cos(), 0.0, -0.5 * yaw.sin()])
    };
    close(iou_3d(&a, &b), 1.0 / 3.0, 1e-12);
}

#[test]
fn unit_cube_and_its_45_degree_turn() {
    // The footprints are a unit square and the same square turned by 45° about its centre:
    // their intersection is the regular octagon of inradius 1/2, area
    // 8·(1/2)²·tan(π/8) = 2(√2 − 1). Height 1, so ∩ = 2(√2 − 1), ∪ = 2 − 2(√2 − 1) = 4 − 2√2,
    // IoU = 2(√2 − 1) / (2√2(√2 − 1)) = 1/√2.
    let a = cube([0.0; 3]);
    let b = GravityBox {
        yaw: FRAC_PI_4,
        ..a
    };
    close(intersection_volume(&a, &b), 2.0 * (SQRT_2 - 1.0), 1e-12);
    close(iou_3d(&a, &b), 1.0 / SQRT_2, 1e-12);
    close(iou_3d(&b, &a), 1.0 / SQRT_2, 1e-12);
}

#[test]
fn nested_boxes_give_the_volume_ratio() {
    let outer = GravityBox {
        center: [0.0; 3],
        size: [2.0, 2.0, 2.0],
        yaw: 0.3,
    };
    let inner = GravityBox {
        center: [0.1, -0.2, 0.1],
        size: [0.5, 1.0, 0.8],
        yaw: -1.2,
    };
    close(iou_3d(&outer, &inner), 0.4 / 8.0, 1e-12);
    close(iou_3d(&inner, &outer), 0.4 / 8.0, 1e-12);
    // Nested with a shared face: still the ratio.
    let flush = GravityBox {
        center: [0.0, -0.5, 0.0],
        size: [2.0, 1.0, 2.0],
        yaw: 0.3,
    };
    close(iou_3d(&outer, &flush), 0.5, 1e-12);
}

#[test]
fn yaw_quarter_turn_with_width_and_depth_swapped_is_the_same_box() {
    let a = GravityBox {
        center: [1.0, 0.5, 2.0],
        size: [2.0, 1.0, 0.5],
        yaw: 0.0,
    };
    // Own x = (0, 0, −1) carries width 0.5 along world z, own z = (1, 0, 0) depth 2 along x.
    let b = GravityBox {
        size: [0.5, 1.0, 2.0],
        yaw: FRAC_PI_2,
        ..a
    };
    close(iou_3d(&a, &b), 1.0, 1e-12);
    // And yaw + π is the same box.
    let c = GravityBox { yaw: PI, ..a };
    close(iou_3d(&a, &c), 1.0, 1e-12);
}

#[test]
fn touching_faces_give_zero() {
    let a = cube([0.0; 3]);
    assert!(iou_3d(&a, &cube([1.0, 0.0, 0.0])) < 1e-12);
    assert!(iou_3d(&a, &cube([0.0, 0.0, -1.0])) < 1e-12);
    assert_eq!(iou_3d(&a, &cube([0.0, 1.0, 0.0])), 0.0);
    // Touching along a turned face, and at a single corner.
    let yaw = 0.9;
    let t = GravityBox { yaw, ..a };
    let beside = GravityBox {
        yaw,
        ..cube([yaw.cos(), 0.0, -yaw.sin()])
    };
    assert!(iou_3d(&t, &beside) < 1e-12);
    assert!(iou_3d(&a, &cube([1.0, 0.0, 1.0])) < 1e-12);
}

#[test]
fn vertical_offset_only() {
    // ∩ = 1 · 1 · 0.75, ∪ = 2 − 0.75 = 1.25.
    close(iou_3d(&cube([0.0; 3]), &cube([0.0, 0.25, 0.0])), 0.6, 1e-12);
    // A turned pair offset vertically: footprint IoU 1, so IoU = height ratio.
    let a = GravityBox {
        yaw: 2.0,
        ..cube([5.0, 0.0, 5.0])
    };
    let b = GravityBox {
        center: [5.0, 0.9, 5.0],
        ..a
    };
    close(iou_3d(&a, &b), 0.1 / 1.9, 1e-12);
}

#[test]
fn improper_boxes_overlap_nothing() {
    let a = cube([0.0; 3]);
    let nan = GravityBox { yaw: f64::NAN, ..a };
    let flat = GravityBox {
        size: [1.0, 0.0, 1.0],
        ..a
    };
    let negative = GravityBox {
        size: [-1.0, 1.0, 1.0],
        ..a
    };
    for b in [nan, flat, negative] {
        assert_eq!(iou_3d(&a, &b), 0.0);
        assert_eq!(iou_3d(&b, &a), 0.0);
        assert_eq!(iou_3d(&b, &b), 0.0);
    }
}

// ---- IoU properties -------------------------------------------------------------------------

fn any_box() -> impl Strategy<Value = GravityBox> {
    (
        prop::array::uniform3(-2.0..2.0f64),
        prop::array::uniform3(0.05..2.5f64),
        -PI..PI,
    )
        .prop_map(|(center, size, yaw)| GravityBox { center, size, yaw })
}

/// A pair likely to overlap: `b`'s centre within ±1.2 m of `a`'s.
fn near_pair() -> impl Strategy<Value = (GravityBox, GravityBox)> {
    (any_box(), prop::array::uniform3(-1.2..1.2f64), any_box()).prop_map(|(a, offset, b)| {
        let center = [
            a.center[0] + offset[0],
            a.center[1] + offset[1],
            a.center[2] + offset[2],
        ];
        (a, GravityBox { center, ..b })
    })
}

/// `b` turned by `phi` about the world's +y axis through the origin, then moved by `t`.
fn moved(b: &GravityBox, phi: f64, t: [f64; 3]) -> GravityBox {
    let (s, c) = phi.sin_cos();
    let [x, y, z] = b.center;
    GravityBox {
        center: [c * x + s * z + t[0], y + t[1], -s * x + c * z + t[2]],
        yaw: b.yaw + phi,
        ..*b
    }
}

/// SplitMix64, a seeded uniform source for the Monte-Carlo check.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn contains(b: &GravityBox, p: [f64; 3]) -> bool {
    let (s, c) = b.yaw.sin_cos();
    let d = [p[0] - b.center[0], p[1] - b.center[1], p[2] - b.center[2]];
    let lx = c * d[0] - s * d[2]; // d · (cos, 0, −sin)
    let lz = s * d[0] + c * d[2]; // d · (sin, 0, cos)
    lx.abs() <= b.size[0] / 2.0 && d[1].abs() <= b.size[1] / 2.0 && lz.abs() <= b.size[2] / 2.0
}

proptest! {
    #[test]
    fn iou_is_symmetric_bounded_and_one_with_itself((a, b) in near_pair()) {
        let ab = iou_3d(&a, &b);
        let ba = iou_3d(&b, &a);
        prop_assert!((0.0..=1.0).contains(&ab), "{ab}");
        prop_assert!((ab - ba).abs() <= 1e-12, "{ab} vs {ba}");
        prop_assert!((iou_3d(&a, &a) - 1.0).abs() <= 1e-12);
        prop_assert!(intersection_volume(&a, &b) <= a.volume().min(b.volume()));
    }

    #[test]
    fn iou_is_invariant_to_a_common_motion(
        (a, b) in near_pair(),
        phi in -PI..PI,
        t in prop::array::uniform3(-50.0..50.0f64),
    ) {
        let before = iou_3d(&a, &b);
        let after = iou_3d(&moved(&a, phi, t), &moved(&b, phi, t));
        prop_assert!((before - after).abs() <= 1e-9, "{before} vs {after}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn intersection_agrees_with_monte_carlo((a, b) in near_pair(), seed in any::<u64>()) {
        const N: usize = 200_000;
        let corners: Vec<[f64; 3]> = a.corners().into_iter().chain(b.corners()).collect();
        let lo: [f64; 3] =
            std::array::from_fn(|d| corners.iter().map(|c| c[d]).fold(f64::INFINITY, f64::min));
        let hi: [f64; 3] =
            std::array::from_fn(|d| corners.iter().map(|c| c[d]).fold(f64::NEG_INFINITY, f64::max));
        let bbox_volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
        let mut rng = SplitMix64(seed);
        let mut inside = 0usize;
        for _ in 0..N {
            let p: [f64; 3] = std::array::from_fn(|d| lo[d] + (hi[d] - lo[d]) * rng.next_f64());
            if contains(&a, p) && contains(&b, p) {
                inside += 1;
            }
        }
        let exact = intersection_volume(&a, &b);
        let estimate = bbox_volume * inside as f64 / N as f64;
        // Binomial: σ(estimate) = V·√(p(1−p)/N), p the exact fraction; 5σ, and at least the
        // width of one sample so that p = 0 still allows a boundary hit.
        let p = exact / bbox_volume;
        let sigma = bbox_volume * (p * (1.0 - p) / N as f64).sqrt();
        let tolerance = 5.0 * sigma + bbox_volume / N as f64;
        prop_assert!(
            (exact - estimate).abs() <= tolerance,
            "exact {exact}, Monte-Carlo {estimate} ± {tolerance}"
        );
        let union = a.volume() + b.volume() - exact;
        prop_assert!((iou_3d(&a, &b) - exact / union).abs() <= 1e-12);
    }
}

// ---- AP -------------------------------------------------------------------------------------

fn pred(scene: u64, category: u32, score: f64, bbox: GravityBox) -> Prediction3d {
    Prediction3d {
        scene,
        category,
        score,
        bbox,
    }
}

fn gt(scene: u64, category: u32, bbox: GravityBox) -> Truth3d {
    Truth3d {
        scene,
        category,
        bbox,
    }
}

#[test]
fn perfect_predictions_give_one() {
    let truth = [
        gt(1, 3, cube([0.0; 3])),
        gt(1, 3, cube([5.0, 0.0, 0.0])),
        gt(2, 4, cube([0.0; 3])),
    ];
    let predictions: Vec<_> = truth
        .iter()
        .map(|t| pred(t.scene, t.category, 0.8, t.bbox))
        .collect();
    for thr in SCANNET_IOU_THRESHOLDS {
        let ap = average_precision_3d(&predictions, &truth, thr).unwrap();
        assert_eq!(ap.per_category, vec![(3, 1.0), (4, 1.0)]);
        assert_eq!(ap.recall, vec![(3, 1.0), (4, 1.0)]);
        assert_eq!((ap.mean, ap.mean_recall), (1.0, 1.0));
        assert!(ap.categories_without_truth.is_empty());
        assert_eq!(ap.iou_threshold, thr);
    }
}

#[test]
fn tp_fp_tp_with_three_truths() {
    // Scores 0.9 TP, 0.8 FP, 0.7 TP; npos = 3.
    // rec  = [1/3, 1/3, 2/3], prec = [1, 1/2, 2/3]
    // mrec = [0, 1/3, 1/3, 2/3, 1], mpre = [0, 1, 1/2, 2/3, 0]
    // envelope: mpre = [1, 1, 2/3, 2/3, 0]
    // recall changes at i = 0, 2, 3: 1/3·1 + 1/3·2/3 + 1/3·0 = 5/9.
    let truth = [
        gt(0, 1, cube([0.0; 3])),
        gt(0, 1, cube([3.0, 0.0, 0.0])),
        gt(0, 1, cube([6.0, 0.0, 0.0])),
    ];
    let predictions = [
        pred(0, 1, 0.7, cube([3.0, 0.0, 0.0])),
        pred(0, 1, 0.9, cube([0.0; 3])),
        pred(0, 1, 0.8, cube([20.0, 0.0, 0.0])),
    ];
    let ap = average_precision_3d(&predictions, &truth, 0.25).unwrap();
    close(ap.mean, 5.0 / 9.0, 1e-15);
    close(ap.recall[0].1, 2.0 / 3.0, 1e-15);
    assert_eq!(
        match_3d(&predictions, &truth, 0.25).unwrap(),
        vec![Some(1), Some(0), None]
    );
}

#[test]
fn duplicates_are_false_positives() {
    // Two truths A, B; 0.9 on A (TP), 0.8 on A again (FP), 0.7 on B (TP); npos = 2.
    // rec = [1/2, 1/2, 1], prec = [1, 1/2, 2/3]; envelope [1, 1, 2/3, 2/3, 0]
    // AP = 1/2·1 + 1/2·2/3 = 5/6.
    let a = cube([0.0; 3]);
    let b = cube([4.0, 0.0, 0.0]);
    let truth = [gt(0, 1, a), gt(0, 1, b)];
    let predictions = [
        pred(0, 1, 0.9, a),
        pred(0, 1, 0.8, cube([0.1, 0.0, 0.0])),
        pred(0, 1, 0.7, b),
    ];
    assert_eq!(
        match_3d(&predictions, &truth, 0.25).unwrap(),
        vec![Some(0), None, Some(1)]
    );
    let ap = average_precision_3d(&predictions, &truth, 0.25).unwrap();
    close(ap.mean, 5.0 / 6.0, 1e-15);
}

#[test]
fn a_prediction_whose_best_truth_is_taken_is_a_false_positive() {
    // VoteNet's rule: only the max-IoU truth is a candidate, even when a second one would pass.
    let a = cube([0.0; 3]);
    let b = cube([0.4, 0.0, 0.0]);
    let truth = [gt(0, 1, a), gt(0, 1, b)];
    let second = cube([0.15, 0.0, 0.0]); // IoU 0.85/1.15 with a, 0.75/1.25 with b
    assert!(iou_3d(&second, &a) > iou_3d(&second, &b));
    assert!(iou_3d(&second, &b) > 0.5);
    let predictions = [pred(0, 1, 0.9, a), pred(0, 1, 0.8, second)];
    assert_eq!(
        match_3d(&predictions, &truth, 0.5).unwrap(),
        vec![Some(0), None]
    );
}

#[test]
fn another_scene_never_matches() {
    let truth = [gt(1, 1, cube([0.0; 3]))];
    let predictions = [pred(2, 1, 0.9, cube([0.0; 3]))];
    assert_eq!(match_3d(&predictions, &truth, 0.25).unwrap(), vec![None]);
    let ap = average_precision_3d(&predictions, &truth, 0.25).unwrap();
    assert_eq!(ap.per_category, vec![(1, 0.0)]);
    assert_eq!(ap.recall, vec![(1, 0.0)]);
    // Nor another category.
    let other = [pred(1, 2, 0.9, cube([0.0; 3]))];
    assert_eq!(match_3d(&other, &truth, 0.25).unwrap(), vec![None]);
}

#[test]
fn threshold_is_strict() {
    // Half the cube's height at the same centre: IoU = 0.5 exactly, which does not pass 0.5.
    let truth = [gt(0, 1, cube([0.0; 3]))];
    let half = GravityBox {
        size: [1.0, 0.5, 1.0],
        ..cube([0.0; 3])
    };
    assert_eq!(iou_3d(&half, &truth[0].bbox), 0.5);
    let predictions = [pred(0, 1, 0.5, half)];
    assert_eq!(match_3d(&predictions, &truth, 0.5).unwrap(), vec![None]);
    assert_eq!(
        match_3d(&predictions, &truth, 0.4999).unwrap(),
        vec![Some(0)]
    );
    let identical = [pred(0, 1, 0.5, cube([0.0; 3]))];
    assert_eq!(match_3d(&identical, &truth, 1.0).unwrap(), vec![None]);
}

#[test]
fn ties_keep_input_order() {
    let truth = [gt(0, 1, cube([0.0; 3]))];
    let predictions = [
        pred(0, 1, 0.5, cube([0.1, 0.0, 0.0])),
        pred(0, 1, 0.5, cube([0.0; 3])),
    ];
    assert_eq!(
        match_3d(&predictions, &truth, 0.25).unwrap(),
        vec![Some(0), None]
    );
}

#[test]
fn categories_without_truth_or_predictions() {
    let truth = [gt(0, 1, cube([0.0; 3])), gt(0, 2, cube([5.0, 0.0, 0.0]))];
    let predictions = [
        pred(0, 1, 0.9, cube([0.0; 3])),
        pred(0, 9, 0.9, cube([0.0; 3])),
    ];
    let ap = average_precision_3d(&predictions, &truth, 0.25).unwrap();
    // Category 2 has truth and no prediction: AP 0, counted; category 9 is left out.
    assert_eq!(ap.per_category, vec![(1, 1.0), (2, 0.0)]);
    assert_eq!(ap.mean, 0.5);
    assert_eq!(ap.mean_recall, 0.5);
    assert_eq!(ap.categories_without_truth, vec![9]);

    let none = average_precision_3d(&predictions, &[], 0.25).unwrap();
    assert!(none.per_category.is_empty());
    assert_eq!((none.mean, none.mean_recall), (-1.0, -1.0));
    assert_eq!(none.categories_without_truth, vec![1, 9]);
    let empty = average_precision_3d(&[], &[], 0.5).unwrap();
    assert_eq!(empty.mean, -1.0);
}

#[test]
fn voc_ap_matches_votenet_on_edge_cases() {
    // No predictions: mrec = [0, 1], mpre = [0, 0] → 0.
    assert_eq!(voc_ap(&[], 2), (0.0, 0.0));
    // All false positives → 0.
    assert_eq!(voc_ap(&[false, false], 1), (0.0, 0.0));
    // FP then TP with one truth: rec [0, 1], prec [0, 1/2] → envelope 1/2 → AP 1/2.
    assert_eq!(voc_ap(&[false, true], 1), (0.5, 1.0));
}

#[test]
fn bad_inputs_name_the_field() {
    let ok = cube([0.0; 3]);
    let bad_size = GravityBox {
        size: [1.0, -1.0, 1.0],
        ..ok
    };
    let predictions = [
        pred(0, 1, 0.5, ok),
        pred(0, 1, 0.5, ok),
        pred(0, 1, 0.5, ok),
        pred(0, 1, 0.5, bad_size),
    ];
    let err = average_precision_3d(&predictions, &[], 0.25).unwrap_err();
    assert!(
        err.to_string().contains("predictions[3].bbox.size"),
        "{err}"
    );

    for score in [1.5, -0.1, f64::NAN] {
        let err = match_3d(&[pred(0, 1, score, ok)], &[], 0.25).unwrap_err();
        assert!(err.to_string().contains("predictions[0].score"), "{err}");
    }
    let nan_yaw = GravityBox {
        yaw: f64::INFINITY,
        ..ok
    };
    let err = match_3d(&[], &[gt(0, 1, ok), gt(0, 1, nan_yaw)], 0.25).unwrap_err();
    assert!(err.to_string().contains("truth[1].bbox.yaw"), "{err}");
    for thr in [f64::NAN, -0.1, 1.1] {
        let err = average_precision_3d(&[], &[], thr).unwrap_err();
        assert!(err.to_string().contains("iou_threshold"), "{err}");
    }
}
