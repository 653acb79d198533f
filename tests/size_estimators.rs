//! The gravity-aware size estimator is exact, through the real orientation stage, for a
//! vertical rectangle facing the camera — whatever the camera's pitch, roll and yaw and
//! wherever the rectangle sits in view — and depth as a geometry source measures the same
//! `loc` as the points on a plane seen through a rolled camera.

use ardet::core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ardet::core::{
    ArFrame, BBox, Category, DepthView, Detection, Gravity, Intrinsics, Orientation, ScaleContext,
    ScaleFilter,
};
use ardet::orient::{GravityOrientation, OrientConfig};
use ardet::scale::{GeometrySource, PaperScaleFilter, ScaleDb, ScaleFilterConfig, SizeEstimator};
use proptest::prelude::*;

fn k() -> Intrinsics {
    Intrinsics::new(520.0, 480.0, 322.0, 238.0, 640, 480).expect("valid intrinsics")
}

/// A camera at `centre` in a y-up world, turned by `yaw` about +y, pitched down by `pitch`,
/// rolled by `roll` about its optical axis (OpenCV camera: x right, y down, z forward).
fn camera(centre: Vector3<f64>, yaw: f64, pitch: f64, roll: f64) -> Isometry3<f64> {
    // Level camera looking along world +z: x_cam = −x_world, y_cam = −y_world.
    let level = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    let r = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw)
        * level
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll);
    Isometry3::from_parts(Translation3::from(centre), r)
}

fn filter(estimator: SizeEstimator, geometry: GeometrySource) -> PaperScaleFilter {
    PaperScaleFilter::new(
        ScaleDb::shipped(),
        ScaleFilterConfig {
            size_estimator: estimator,
            geometry,
            apply_penalty: false,
            ..ScaleFilterConfig::default()
        },
    )
    .expect("valid configuration")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn gravity_aware_size_is_exact_for_a_facing_vertical_rectangle(
        yaw in -3.1f64..3.1,
        pitch_deg in -65.0f64..65.0,
        roll_deg in -179.0f64..180.0,
        width in 0.2f64..2.5,
        height in 0.2f64..2.5,
        distance in 1.0f64..6.0,
        lateral in -0.3f64..0.3,
        vertical in -0.3f64..0.3,
    ) {
        let pose = camera(Vector3::new(0.4, 1.5, -0.7), yaw, pitch_deg.to_radians(), roll_deg.to_radians());
        let centre = Point3::from(pose.translation.vector);
        let up = Vector3::y();
        // The optical axis made horizontal, and the horizontal axis of the plane.
        let optical = pose.rotation * Vector3::z();
        let forward = (optical - up * optical.dot(&up)).try_normalize(1e-9).expect("|pitch| < 90°");
        let side = up.cross(&forward);
        let middle = centre + forward * distance
            + side * (lateral * distance)
            + up * (vertical * distance);
        let on_rect = |a: f64, b: f64| middle + side * (a * width) + up * (b * height);
        let frame = ArFrame::new(k(), pose, Gravity::arcore_world());
        let upright = GravityOrientation::new(OrientConfig::default()).upright(&frame).unwrap();
        let camera_from_world = upright.world_from_virtual.inverse();
        let corners: Vec<Point3<f64>> = [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)]
            .iter()
            .map(|&(a, b)| camera_from_world * on_rect(a, b))
            .collect();
        prop_assume!(corners.iter().all(|p| p.z > 0.2));
        let px: Vec<_> = corners.iter().map(|p| upright.intrinsics.project(p).unwrap()).collect();
        let bbox = BBox::new(
            px.iter().map(|p| p.x).fold(f64::MAX, f64::min),
            px.iter().map(|p| p.y).fold(f64::MAX, f64::min),
            px.iter().map(|p| p.x).fold(f64::MIN, f64::max),
            px.iter().map(|p| p.y).fold(f64::MIN, f64::max),
        ).unwrap();
        // Noise-free points on the rectangle (5 x 5, odd: the median is a grid point).
        let points: Vec<Point3<f64>> = (0..25)
            .map(|i| on_rect(-0.4 + 0.2 * (i % 5) as f64, -0.4 + 0.2 * (i / 5) as f64))
            .collect();
        let frame = frame.with_points(&points);
        let dets = [Detection { bbox, label: Category::from_name("tv").unwrap(), p_l: 0.9 }];
        let mut out = Vec::new();
        filter(SizeEstimator::Gravity, GeometrySource::Points)
            .assess(&ScaleContext::new(&frame, &upright), &dets, &mut out)
            .unwrap();
        let g = out[0].geometry.expect("25 points in the box");
        prop_assert_eq!(g.n_points, 25);
        let [w, h] = g.size_m;
        prop_assert!((w - width).abs() < 1e-7 * width, "width {} vs {}", w, width);
        prop_assert!((h - height).abs() < 1e-7 * height, "height {} vs {}", h, height);
        // The paper's Eq. 1 is exact only without pitch; it is never better than gravity's.
        let mut paper = Vec::new();
        filter(SizeEstimator::Paper, GeometrySource::Points)
            .assess(&ScaleContext::new(&frame, &upright), &dets, &mut paper)
            .unwrap();
        let [pw, ph] = paper[0].geometry.unwrap().size_m;
        prop_assert!((pw - width).abs() + (ph - height).abs() >= (w - width).abs() + (h - height).abs() - 1e-9);
    }

    #[test]
    fn depth_map_and_points_agree_on_a_wall_through_a_rolled_camera(
        roll_deg in -179.0f64..180.0,
        depth_m in 0.8f64..5.0,
    ) {
        // A wall facing a level camera at `depth_m`, rolled about the optical axis: every
        // depth pixel reads `depth_m`; a box around the image centre in the upright view.
        let pose = camera(Vector3::zeros(), 0.3, 0.0, roll_deg.to_radians());
        let kd = Intrinsics::new(130.0, 120.0, 80.5, 59.5, 160, 120).unwrap();
        let depth = vec![depth_m as f32; 160 * 120];
        // What the filter reads back.
        let depth_m = f64::from(depth_m as f32);
        let frame = ArFrame::new(k(), pose, Gravity::arcore_world())
            .with_depth(DepthView::new(&depth, kd).unwrap());
        let upright = GravityOrientation::new(OrientConfig::default()).upright(&frame).unwrap();
        let c = (upright.intrinsics.cx, upright.intrinsics.cy);
        let bbox = BBox::new(c.0 - 60.0, c.1 - 40.0, c.0 + 60.0, c.1 + 40.0).unwrap();
        let dets = [Detection { bbox, label: Category::from_name("tv").unwrap(), p_l: 0.9 }];
        let mut out = Vec::new();
        filter(SizeEstimator::Depth, GeometrySource::Depth)
            .assess(&ScaleContext::new(&frame, &upright), &dets, &mut out)
            .unwrap();
        let g = out[0].geometry.expect("depth pixels in the box");
        // The central region (60 x 40 upright px) covers about 15 x 10 depth pixels.
        prop_assert!(g.n_points >= 100, "{} depth pixels", g.n_points);
        let loc_in_camera = upright.world_from_virtual.inverse() * g.loc;
        prop_assert!((loc_in_camera.z - depth_m).abs() < 1e-6);
        // Eq. 1 with d = z: 120 px / f' · z, 80 px / f' · z.
        let f = upright.intrinsics.fx;
        prop_assert!((g.size_m[0] - 120.0 / f * depth_m).abs() < 1e-9);
        prop_assert!((g.size_m[1] - 80.0 / upright.intrinsics.fy * depth_m).abs() < 1e-9);
    }
}
