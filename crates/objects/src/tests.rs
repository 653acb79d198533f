//! Unit tests of the object stage: the box fit on hand-built views, association, the life
//! cycle, capacity, re-scoring and the section bytes.

use ardet_core::{
    ArFrame, BBox, Category, FusedDetection, Geometry, Gravity, Intrinsics, ObjectId, ScaleRange,
    ScaleTable, UprightView,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

use crate::object::{ViewSample, fit_box, wrap_half_turn};
use crate::{ObjectBox, ObjectConfig, ObjectError, ObjectState, ObjectTracker, UpFrame};

fn chair() -> Category {
    Category::from_name("chair").expect("COCO")
}

fn config() -> ObjectConfig {
    let mut scales = ScaleTable::new();
    scales.insert(
        chair(),
        ScaleRange::new([0.35, 1.0], [0.6, 1.3]).expect("valid"),
    );
    scales.insert(
        Category::from_name("couch").expect("COCO"),
        ScaleRange::new([1.0, 3.0], [0.6, 1.2]).expect("valid"),
    );
    ObjectConfig::with_scales(scales)
}

fn intrinsics() -> Intrinsics {
    Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).expect("valid")
}

/// A level camera (OpenCV axes, +y-up world) at `eye`, looking horizontally at `target`.
fn camera_looking_at(eye: Point3<f64>, target: Point3<f64>) -> Isometry3<f64> {
    let forward = Vector3::new(target.x - eye.x, 0.0, target.z - eye.z)
        .try_normalize(1e-12)
        .expect("the target is not straight above or below");
    let down = -Vector3::y();
    let right = down.cross(&forward);
    let r = nalgebra::Matrix3::from_columns(&[right, down, forward]);
    let rotation = UnitQuaternion::from_matrix(&r);
    Isometry3::from_parts(Translation3::from(eye.coords), rotation)
}

/// What a perfect detector and scale filter report for `truth` seen from `pose`: the hull of
/// the projected corners, `loc` on the face towards the camera at mid-height, `D_w` of Eq. 1.
fn sighting(truth: &ObjectBox, pose: &Isometry3<f64>, label: Category, p: f64) -> FusedDetection {
    let frame = UpFrame::y_up();
    let k = intrinsics();
    let inv = pose.inverse();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for c in truth.corners(&frame) {
        let q = inv * c;
        let (u, v) = (k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy);
        x0 = x0.min(u);
        y0 = y0.min(v);
        x1 = x1.max(u);
        y1 = y1.max(v);
    }
    let eye = Point3::from(pose.translation.vector);
    let vh = frame
        .horizontal(&(truth.center - eye))
        .try_normalize(1e-12)
        .expect("the camera is not above the box");
    let phi = frame.azimuth(&vh);
    let (s, c) = (phi - truth.yaw).sin_cos();
    let along = truth.size[0] * c.abs() + truth.size[2] * s.abs();
    let loc = truth.center - vh * (0.5 * along);
    let d = (loc - eye).norm();
    FusedDetection {
        bbox: BBox::new(x0, y0, x1, y1).expect("finite"),
        label,
        p,
        p_l: p,
        p_scale: 1.0,
        p_map: 1.0,
        geometry: Some(Geometry {
            loc,
            distance_m: d,
            size_m: [(x1 - x0) / k.fx * d, (y1 - y0) / k.fy * d],
            n_points: 20,
        }),
        object: None,
    }
}

fn view(pose: Isometry3<f64>) -> UprightView {
    UprightView::identity(&ArFrame::new(intrinsics(), pose, Gravity::arcore_world()))
}

fn truth_box() -> ObjectBox {
    ObjectBox {
        center: Point3::new(0.5, 0.45, -1.0),
        size: [0.6, 0.9, 0.5],
        yaw: 30f64.to_radians(),
    }
}

/// A level camera circling `target` at radius `r`, at azimuth `deg` around it.
fn orbit(target: Point3<f64>, r: f64, deg: f64) -> Isometry3<f64> {
    let a = deg.to_radians();
    let eye = Point3::new(target.x + r * a.cos(), target.y, target.z + r * a.sin());
    camera_looking_at(eye, target)
}

#[test]
fn half_turn_wrap() {
    let pi = std::f64::consts::PI;
    assert_eq!(wrap_half_turn(0.0), 0.0);
    assert!((wrap_half_turn(pi) - 0.0).abs() < 1e-12);
    assert!((wrap_half_turn(0.75 * pi) + 0.25 * pi).abs() < 1e-12);
    assert!((wrap_half_turn(-0.5 * pi) + 0.5 * pi).abs() < 1e-12);
    assert!((wrap_half_turn(0.5 * pi) + 0.5 * pi).abs() < 1e-12);
}

/// Level camera 3 m from a 0.9 m tall box whose front face is 2.75 m away: the edge rays of a
/// box from v = 240 − 500·0.45/2.75 to 240 + 500·0.45/2.75 (rows 158.18 … 321.82) meet the
/// plane through `loc` at heights 0.9 and 0.0 (camera at 0.45 m).
#[test]
fn edge_rays_give_the_heights_by_hand() {
    let frame = UpFrame::y_up();
    let pose = camera_looking_at(Point3::new(0.0, 0.45, 3.0), Point3::new(0.0, 0.45, 0.0));
    let v = view(pose);
    let half = 500.0 * 0.45 / 2.75;
    let bbox = BBox::new(300.0, 240.0 - half, 340.0, 240.0 + half).expect("finite");
    let s = ViewSample::measure(&frame, &v, &bbox, &Point3::new(0.0, 0.45, 0.25), 0.6)
        .expect("a level view");
    // Level camera: the top ray rises, the bottom ray falls; both meet the near side.
    let (top, bottom) = s.heights(0.5);
    assert!((top - 0.9).abs() < 1e-12, "{top}");
    assert!(bottom.abs() < 1e-12, "{bottom}");
    // From 1.5 m up (looking down at a 0.9 m box), the top edge of the image is the far top
    // edge: the top ray falls and is cut 0.5 m further away.
    let high = ViewSample {
        eye_height: 1.5,
        top_slope: (0.9 - 1.5) / 3.25,
        bottom_slope: -1.5 / 2.75,
        range: 2.75,
        ..s
    };
    let (top, bottom) = high.heights(0.5);
    assert!(
        (top - 0.9).abs() < 1e-12 && bottom.abs() < 1e-12,
        "{top} {bottom}"
    );
    // The camera looks along −z: azimuth of direction (0, 0, −1) = +90° (cos φ·x − sin φ·z).
    assert!((s.azimuth - 90f64.to_radians()).abs() < 1e-12);
}

#[test]
fn box_fit_recovers_a_box_seen_from_around() {
    let truth = truth_box();
    let frame = UpFrame::y_up();
    let samples: Vec<ViewSample> = (0..12)
        .map(|i| {
            let pose = orbit(truth.center, 3.0, 15.0 * i as f64);
            let d = sighting(&truth, &pose, chair(), 0.9);
            let g = d.geometry.expect("geometry");
            ViewSample::measure(&frame, &view(pose), &d.bbox, &g.loc, g.size_m[0]).expect("view")
        })
        .collect();
    let fitted = fit_box(&frame, &samples, 2.0);
    // The hull of a box's projection is wider than the box's silhouette at `loc`'s depth, so
    // the fit is close, not exact: within 12 cm per side, 4° of yaw, 10 cm of centre.
    for (got, want) in fitted.size.iter().zip(truth.size) {
        assert!(
            (got - want).abs() < 0.12,
            "{:?} vs {:?}",
            fitted.size,
            truth.size
        );
    }
    let dyaw = wrap_half_turn(fitted.yaw - truth.yaw).abs();
    assert!(
        dyaw < 4f64.to_radians(),
        "yaw {} vs {}",
        fitted.yaw,
        truth.yaw
    );
    assert!(
        (fitted.center - truth.center).norm() < 0.10,
        "{}",
        fitted.center
    );
}

#[test]
fn one_side_only_gives_a_box_facing_the_camera() {
    let truth = ObjectBox {
        yaw: 0.0,
        ..truth_box()
    };
    let frame = UpFrame::y_up();
    let pose = orbit(truth.center, 3.0, 90.0);
    let d = sighting(&truth, &pose, chair(), 0.9);
    let g = d.geometry.expect("geometry");
    let s = ViewSample::measure(&frame, &view(pose), &d.bbox, &g.loc, g.size_m[0]).expect("view");
    let fitted = fit_box(&frame, &[s, s], 2.0);
    assert_eq!(fitted.size[0], fitted.size[2]);
    // Seen along −z (azimuth 90°), the box's width axis is x: yaw 0.
    assert!(wrap_half_turn(fitted.yaw).abs() < 1e-9, "{}", fitted.yaw);
}

fn run(
    tracker: &mut ObjectTracker,
    index: u64,
    pose: Isometry3<f64>,
    dets: &mut [FusedDetection],
) -> Result<(), ObjectError> {
    tracker.observe_frame(index, Vector3::y(), &view(pose), dets)
}

#[test]
fn the_same_chair_keeps_its_id_and_two_chairs_get_two() {
    let mut tracker = ObjectTracker::new(config()).expect("valid");
    let a = truth_box();
    let b = ObjectBox {
        center: Point3::new(-1.5, 0.45, -1.0),
        ..truth_box()
    };
    for i in 0..20 {
        let pose = orbit(Point3::new(-0.5, 0.45, -1.0), 4.0, 60.0 + 2.0 * i as f64);
        let mut dets = [
            sighting(&a, &pose, chair(), 0.8),
            sighting(&b, &pose, chair(), 0.7),
        ];
        run(&mut tracker, i, pose, &mut dets).expect("valid");
        assert_eq!(dets[0].object, Some(ObjectId(0)), "frame {i}");
        assert_eq!(dets[1].object, Some(ObjectId(1)), "frame {i}");
    }
    assert_eq!(tracker.len(), 2);
    let o = tracker.objects().next().expect("an object");
    assert_eq!(
        (o.state(), o.views(), o.first_seen(), o.last_seen()),
        (ObjectState::Confirmed, 20, 0, 19)
    );
    assert_eq!(o.label().0, chair());
    assert!((o.label().1 - 20.0 * 0.8).abs() < 1e-9);
}

#[test]
fn another_label_does_not_join_and_weak_detections_start_nothing() {
    let mut tracker = ObjectTracker::new(config()).expect("valid");
    let couch = Category::from_name("couch").expect("COCO");
    let pose = orbit(truth_box().center, 3.0, 90.0);
    let mut dets = [sighting(&truth_box(), &pose, chair(), 0.8)];
    run(&mut tracker, 0, pose, &mut dets).expect("valid");
    let mut dets = [
        sighting(&truth_box(), &pose, couch, 0.8),
        sighting(&truth_box(), &pose, chair(), 0.1),
    ];
    // The chair detection (weak, but matching) joins object 0; the couch starts object 1.
    run(&mut tracker, 1, pose, &mut dets).expect("valid");
    assert_eq!(dets[0].object, Some(ObjectId(1)));
    assert_eq!(dets[1].object, Some(ObjectId(0)));
    let mut weak = [sighting(
        &ObjectBox {
            center: Point3::new(3.0, 0.45, -4.0),
            ..truth_box()
        },
        &pose,
        chair(),
        0.1,
    )];
    run(&mut tracker, 2, pose, &mut weak).expect("valid");
    assert_eq!(weak[0].object, None, "p < min_start_p starts no object");
}

#[test]
fn life_cycle_confirm_lose_and_find_again_and_ids_are_never_reused() {
    let mut config = config();
    config.lost_after_frames = 5;
    config.tentative_timeout_frames = 3;
    let mut tracker = ObjectTracker::new(config).expect("valid");
    let pose = orbit(truth_box().center, 3.0, 90.0);
    for i in 0..2 {
        let mut dets = [sighting(&truth_box(), &pose, chair(), 0.8)];
        run(&mut tracker, i, pose, &mut dets).expect("valid");
        assert_eq!(
            tracker.objects().next().expect("an object").state(),
            ObjectState::Tentative
        );
    }
    // Unseen for 3 frames: the tentative object is deleted.
    for i in 2..5 {
        run(&mut tracker, i, pose, &mut []).expect("valid");
    }
    assert!(tracker.is_empty());
    // Seen again: a new object, id 1 (0 is never reused), confirmed at the third sighting.
    for i in 5..8 {
        let mut dets = [sighting(&truth_box(), &pose, chair(), 0.8)];
        run(&mut tracker, i, pose, &mut dets).expect("valid");
        assert_eq!(dets[0].object, Some(ObjectId(1)));
    }
    assert_eq!(
        tracker.objects().next().expect("an object").state(),
        ObjectState::Confirmed
    );
    // In view and unseen for 5 frames: lost.
    for i in 8..13 {
        run(&mut tracker, i, pose, &mut []).expect("valid");
    }
    assert_eq!(
        tracker.objects().next().expect("an object").state(),
        ObjectState::Lost
    );
    // Out of view (camera turned away), unseen frames do not count.
    let mut config2 = tracker.config().clone();
    config2.lost_after_frames = 1;
    let mut fresh = ObjectTracker::new(config2).expect("valid");
    for i in 0..3 {
        let mut dets = [sighting(&truth_box(), &pose, chair(), 0.8)];
        run(&mut fresh, i, pose, &mut dets).expect("valid");
    }
    let away = camera_looking_at(Point3::new(0.5, 0.45, 2.0), Point3::new(0.5, 0.45, 10.0));
    run(&mut fresh, 3, away, &mut []).expect("valid");
    assert_eq!(
        fresh.objects().next().expect("an object").state(),
        ObjectState::Confirmed
    );
    // Found again: confirmed, same id.
    let mut dets = [sighting(&truth_box(), &pose, chair(), 0.8)];
    run(&mut tracker, 13, pose, &mut dets).expect("valid");
    assert_eq!(dets[0].object, Some(ObjectId(1)));
    assert_eq!(
        tracker.objects().next().expect("an object").state(),
        ObjectState::Confirmed
    );
}

/// Frame `i` sees one new chair at x = `x0 + i` metres, from 3 m in front of it;
/// `after_each` checks the tracker after every frame.
fn chairs_in_a_row(
    tracker: &mut ObjectTracker,
    x0: f64,
    n: u64,
    after_each: impl Fn(&ObjectTracker),
) {
    for i in 0..n {
        let b = ObjectBox {
            center: Point3::new(x0 + i as f64, 0.45, -1.0),
            ..truth_box()
        };
        let pose = camera_looking_at(
            Point3::new(b.center.x, 0.45, 2.0),
            Point3::new(b.center.x, 0.45, -1.0),
        );
        let mut dets = [sighting(&b, &pose, chair(), 0.8)];
        run(tracker, i, pose, &mut dets).expect("valid");
        after_each(tracker);
    }
}

#[test]
fn capacity_evicts_the_least_recently_seen() {
    let mut config = config();
    config.max_objects = Some(3);
    let mut tracker = ObjectTracker::new(config).expect("valid");
    chairs_in_a_row(&mut tracker, -2.5, 6, |t| assert!(t.len() <= 3));
    let ids: Vec<u64> = tracker.objects().map(|o| o.id().0).collect();
    assert_eq!(ids, vec![3, 4, 5]);

    // A budget of 16: the 17th object triggers one pass down to 14 (7/8), the oldest going.
    let mut larger = super::tests::config();
    larger.max_objects = Some(16);
    larger.tentative_timeout_frames = 1000;
    let mut tracker = ObjectTracker::new(larger).expect("valid");
    chairs_in_a_row(&mut tracker, -8.0, 17, |_| ());
    let ids: Vec<u64> = tracker.objects().map(|o| o.id().0).collect();
    assert_eq!(ids, (3..17).collect::<Vec<_>>());
}

#[test]
fn rescoring_multiplies_by_the_sigmoid_of_the_evidence_margin() {
    let mut config = config();
    config.rescore = true;
    let mut tracker = ObjectTracker::new(config).expect("valid");
    let pose = orbit(truth_box().center, 3.0, 90.0);
    let mut dets = [sighting(&truth_box(), &pose, chair(), 0.8)];
    run(&mut tracker, 0, pose, &mut dets).expect("valid");
    // E_l = 0.8 (this detection), E_o = 0: p = 0.8 · σ(0.8).
    let want = 0.8 / (1.0 + (-0.8f64).exp());
    assert!((dets[0].p - want).abs() < 1e-12, "{}", dets[0].p);
    let mut none = [FusedDetection {
        geometry: None,
        ..sighting(&truth_box(), &pose, chair(), 0.6)
    }];
    run(&mut tracker, 1, pose, &mut none).expect("valid");
    assert_eq!((none[0].object, none[0].p), (None, 0.3));
}

#[test]
fn unknown_category_and_non_finite_geometry_are_errors_that_change_nothing() {
    let mut tracker = ObjectTracker::new(config()).expect("valid");
    let pose = orbit(truth_box().center, 3.0, 90.0);
    let cup = Category::from_name("cup").expect("COCO");
    let mut dets = [sighting(&truth_box(), &pose, cup, 0.8)];
    let e = run(&mut tracker, 0, pose, &mut dets).expect_err("cup is not in the table");
    assert!(e.to_string().contains("\"cup\""), "{e}");
    let mut bad = sighting(&truth_box(), &pose, chair(), 0.8);
    if let Some(g) = bad.geometry.as_mut() {
        g.loc.x = f64::NAN;
    }
    let e = run(&mut tracker, 0, pose, &mut [bad]).expect_err("NaN");
    assert!(e.to_string().contains("detections[0].geometry"), "{e}");
    assert!(tracker.is_empty());
    let mut c = config();
    c.min_iou = 1.5;
    assert!(ObjectTracker::new(c).is_err());
}

fn busy_tracker() -> ObjectTracker {
    let mut tracker = ObjectTracker::new(config()).expect("valid");
    for i in 0..8 {
        let pose = orbit(truth_box().center, 3.0, 70.0 + 5.0 * i as f64);
        let mut dets = [
            sighting(&truth_box(), &pose, chair(), 0.8),
            sighting(
                &ObjectBox {
                    center: Point3::new(-0.6, 0.45, -1.2),
                    ..truth_box()
                },
                &pose,
                Category::from_name("couch").expect("COCO"),
                0.5,
            ),
        ];
        run(&mut tracker, i, pose, &mut dets).expect("valid");
    }
    tracker
}

#[test]
fn state_round_trips_through_bytes_exactly() {
    let tracker = busy_tracker();
    let bytes = tracker.to_bytes();
    let back = ObjectTracker::from_bytes(&bytes).expect("round trip");
    assert_eq!(back, tracker);
    assert_eq!(back.to_bytes(), bytes);
}

#[test]
fn every_truncation_and_trailing_byte_is_an_error_not_a_panic() {
    let bytes = busy_tracker().to_bytes();
    for n in 0..bytes.len() {
        assert!(
            ObjectTracker::from_bytes(&bytes[..n]).is_err(),
            "prefix {n}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    let e = ObjectTracker::from_bytes(&longer).expect_err("trailing byte");
    assert!(e.to_string().contains("follow the last object"), "{e}");
    let mut future = bytes;
    future[0] = 9;
    let e = ObjectTracker::from_bytes(&future).expect_err("version 9");
    assert!(e.to_string().contains("version 9"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random bytes never panic the decoder.
    #[test]
    fn decoding_garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = ObjectTracker::from_bytes(&bytes);
    }

    /// Flipping any byte of a valid state is refused or decodes to a valid state; never panics.
    #[test]
    fn corrupted_state_never_panics(pos in 0usize..4000, value in any::<u8>()) {
        let mut bytes = busy_tracker().to_bytes();
        let pos = pos % bytes.len();
        bytes[pos] = value;
        let _ = ObjectTracker::from_bytes(&bytes);
    }

    /// Random sightings: no panic, ids strictly increase in creation order, `p` untouched
    /// without re-scoring, each object joined by at most one detection per frame.
    #[test]
    fn random_frames_keep_the_invariants(
        frames in proptest::collection::vec(
            proptest::collection::vec((-3.0f64..3.0, -3.0f64..0.0, 0.05f64..1.0, 0u8..2), 0..6),
            1..12,
        ),
    ) {
        let mut tracker = ObjectTracker::new(config()).expect("valid");
        let pose = camera_looking_at(Point3::new(0.0, 0.45, 3.0), Point3::new(0.0, 0.45, 0.0));
        for (i, dets) in frames.iter().enumerate() {
            let mut fused: Vec<FusedDetection> = dets
                .iter()
                .map(|&(x, z, p, l)| {
                    let b = ObjectBox { center: Point3::new(x, 0.45, z), ..truth_box() };
                    let label = if l == 0 { chair() } else { Category::from_name("couch").expect("COCO") };
                    sighting(&b, &pose, label, p)
                })
                .collect();
            let before: Vec<f64> = fused.iter().map(|d| d.p).collect();
            run(&mut tracker, i as u64, pose, &mut fused).expect("valid");
            prop_assert_eq!(before, fused.iter().map(|d| d.p).collect::<Vec<_>>());
            let mut ids: Vec<u64> = fused.iter().filter_map(|d| d.object.map(|o| o.0)).collect();
            ids.sort_unstable();
            let n = ids.len();
            ids.dedup();
            prop_assert_eq!(n, ids.len(), "two detections joined one object in a frame");
            let ids: Vec<_> = tracker.objects().map(|o| o.id()).collect();
            prop_assert!(ids.windows(2).all(|w| w[0] < w[1]));
        }
    }
}
