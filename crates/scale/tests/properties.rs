//! Property tests of the scale filter: Eq. 2 only ever yields `penalty` or 1, and the filter is
//! invariant when the world points and the camera move by one rigid transform.

use ardet_core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ardet_core::{
    ArFrame, BBox, Category, Detection, Gravity, Intrinsics, ScaleAssessment, ScaleContext,
    ScaleFilter, ScaleRange, UprightView,
};
use ardet_scale::{PaperScaleFilter, ScaleDb, ScaleFilterConfig, p_scale};
use proptest::prelude::*;

fn k() -> Intrinsics {
    Intrinsics::new(520.0, 510.0, 319.5, 241.0, 640, 480).expect("valid intrinsics")
}

fn isometry() -> impl Strategy<Value = Isometry3<f64>> {
    (
        prop::array::uniform3(-20.0..20.0f64),
        prop::array::uniform3(-1.0..1.0f64),
        0.0..std::f64::consts::PI,
    )
        .prop_map(|(t, axis, angle)| {
            let axis = Vector3::from(axis);
            let rotation = match nalgebra_unit(axis) {
                Some(axis) => UnitQuaternion::from_axis_angle(&axis, angle),
                None => UnitQuaternion::identity(),
            };
            Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rotation)
        })
}

fn nalgebra_unit(v: Vector3<f64>) -> Option<ardet_core::nalgebra::Unit<Vector3<f64>>> {
    ardet_core::nalgebra::Unit::try_new(v, 1e-6)
}

/// Points in the camera frame, some behind the camera or too close.
fn points_in_camera() -> impl Strategy<Value = Vec<Point3<f64>>> {
    prop::collection::vec(
        (-3.0..3.0f64, -3.0..3.0f64, -1.0..8.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z)),
        0..200,
    )
}

fn detections() -> impl Strategy<Value = Vec<Detection>> {
    prop::collection::vec(
        (
            -100.0..700.0f64,
            -100.0..560.0f64,
            0.0..400.0f64,
            0.0..400.0f64,
            0usize..Category::COUNT,
        )
            .prop_map(|(x, y, w, h, label)| Detection {
                bbox: BBox::new(x, y, x + w, y + h).expect("w, h >= 0"),
                label: Category::from_index(label).expect("index < 80"),
                p_l: 0.5,
            }),
        0..10,
    )
}

fn run(
    filter: &mut PaperScaleFilter,
    world_from_camera: Isometry3<f64>,
    points_in_world: &[Point3<f64>],
    dets: &[Detection],
) -> Vec<ScaleAssessment> {
    let frame =
        ArFrame::new(k(), world_from_camera, Gravity::arcore_world()).with_points(points_in_world);
    let upright = UprightView::identity(&frame);
    let mut out = Vec::new();
    filter
        .assess(&ScaleContext::new(&frame, &upright), dets, &mut out)
        .expect("the shipped database has every category");
    out
}

proptest! {
    #[test]
    fn eq2_yields_penalty_or_one(
        lo_w in 0.0..5.0f64, span_w in 0.0..5.0f64,
        lo_h in 0.0..5.0f64, span_h in 0.0..5.0f64,
        size in prop::array::uniform2(prop_oneof![0.0..20.0f64, Just(f64::NAN), Just(f64::INFINITY)]),
        penalty in 0.0..=1.0f64,
    ) {
        let range = ScaleRange::new([lo_w, lo_w + span_w], [lo_h, lo_h + span_h]).unwrap();
        let p = p_scale(&range, size, penalty);
        prop_assert!(p == 1.0 || p == penalty);
        prop_assert_eq!(p, if range.contains(size) { 1.0 } else { penalty });
    }

    #[test]
    fn filter_p_scale_is_half_or_one(
        pose in isometry(),
        points in points_in_camera(),
        dets in detections(),
    ) {
        let world: Vec<_> = points.iter().map(|p| pose * p).collect();
        let mut filter = PaperScaleFilter::default();
        let out = run(&mut filter, pose, &world, &dets);
        prop_assert_eq!(out.len(), dets.len());
        for a in &out {
            prop_assert!(a.p_scale == 0.5 || a.p_scale == 1.0);
            if a.geometry.is_none() {
                prop_assert_eq!(a.p_scale, 1.0);
            }
        }
    }

    #[test]
    fn rigid_motion_of_scene_and_camera_changes_nothing_but_loc(
        pose in isometry(),
        moved_by in isometry(),
        points in points_in_camera(),
        dets in detections(),
    ) {
        let world: Vec<_> = points.iter().map(|p| pose * p).collect();
        let moved: Vec<_> = world.iter().map(|p| moved_by * p).collect();
        let mut filter = PaperScaleFilter::new(ScaleDb::shipped(), ScaleFilterConfig::default()).unwrap();
        let before = run(&mut filter, pose, &world, &dets);
        let after = run(&mut filter, moved_by * pose, &moved, &dets);
        for (i, (a, b)) in before.iter().zip(&after).enumerate() {
            prop_assert_eq!(a.p_scale, b.p_scale, "detection {}", i);
            match (&a.geometry, &b.geometry) {
                (None, None) => {}
                (Some(ga), Some(gb)) => {
                    prop_assert_eq!(ga.n_points, gb.n_points);
                    prop_assert!((moved_by * ga.loc - gb.loc).norm() < 1e-9,
                        "loc {:?} moved {:?} vs {:?}", ga.loc, moved_by * ga.loc, gb.loc);
                    prop_assert!((ga.distance_m - gb.distance_m).abs() < 1e-9);
                    prop_assert!((ga.size_m[0] - gb.size_m[0]).abs() < 1e-9);
                    prop_assert!((ga.size_m[1] - gb.size_m[1]).abs() < 1e-9);
                }
                _ => prop_assert!(false, "detection {}: geometry appeared or vanished", i),
            }
        }
    }
}
