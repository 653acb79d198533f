//! Hand-computed cases of the three size estimators.
//!
//! The scene: a camera 1.5 m above the floor, pitched 45° down (camera frame: up =
//! (0, −cos φ, −sin φ), the optical axis made horizontal f = (0, −sin φ, cos φ)), K: f = 500,
//! principal point (320, 240). A point `a` m to the right, `b` m above the camera and `D` m
//! ahead (horizontally) is `a·x̂ + b·up + D·f`.

use super::*;
use crate::metric_size;
use std::f64::consts::FRAC_1_SQRT_2;

fn k() -> Intrinsics {
    Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap()
}

fn up() -> Vector3<f64> {
    Vector3::new(0.0, -FRAC_1_SQRT_2, -FRAC_1_SQRT_2)
}

fn at(a: f64, b: f64, d: f64) -> Point3<f64> {
    let f = Vector3::new(0.0, -FRAC_1_SQRT_2, FRAC_1_SQRT_2);
    Point3::from(Vector3::x() * a + up() * b + f * d)
}

/// The box of the projections of `corners`.
fn box_of(corners: &[Point3<f64>]) -> BBox {
    let px: Vec<_> = corners.iter().map(|p| k().project(p).unwrap()).collect();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in &px {
        (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
    }
    BBox::new(x0, y0, x1, y1).unwrap()
}

fn close(got: [f64; 2], want: [f64; 2], tol: f64) {
    assert!(
        (got[0] - want[0]).abs() < tol && (got[1] - want[1]).abs() < tol,
        "got {got:?}, want {want:?}"
    );
}

/// A board 1 m wide from the floor to 0.75 m, 2 m ahead: box [191.4351, 12.7273, 448.5649,
/// 168.5714] (top corners at z = 2.75/√2 = 1.94454, bottom ones at 3.5/√2 = 2.47487);
/// `loc` = the board's centre, at camera depth z = 3.125/√2 = 2.20971 and distance
/// ‖loc‖ = √(2² + 1.125²) = 2.29469.
#[test]
fn a_vertical_board_seen_from_above() {
    let corners = [-0.5, 0.5].map(|a| [-1.5, -0.75].map(|b| at(a, b, 2.0)));
    let bbox = box_of(corners.as_flattened());
    close(
        [bbox.x0, bbox.y0, bbox.x1, bbox.y1][..2]
            .try_into()
            .unwrap(),
        [191.4351, 12.7273],
        1e-4,
    );
    let loc = at(0.0, -1.125, 2.0);
    assert!((loc.z - 2.20971).abs() < 1e-5 && (loc.coords.norm() - 2.29469).abs() < 1e-5);
    // Paper: 257.1298/500 · 2.29469 = 1.18007 and 155.8441/500 · 2.29469 = 0.71523 — the
    // board is foreshortened by the pitch, so Eq. 1 reads it 5 % too short.
    let paper = estimate_size(SizeEstimator::Paper, &bbox, &k(), &loc, &up());
    close(paper, [1.18007, 0.71523], 1e-4);
    assert_eq!(paper, metric_size(&bbox, &k(), loc.coords.norm()));
    // Depth: the same pixels at z = 2.20971: 1.13636 x 0.68874.
    let depth = estimate_size(SizeEstimator::Depth, &bbox, &k(), &loc, &up());
    close(depth, [1.13636, 0.68874], 1e-4);
    // Gravity-aware: exact.
    let gravity = estimate_size(SizeEstimator::Gravity, &bbox, &k(), &loc, &up());
    close(gravity, [1.0, 0.75], 1e-9);
}

/// A table 1.2 m wide, 0.8 m deep, 0.75 m high, its front face 2 m ahead, seen from 1.5 m
/// with 45° pitch: the box runs from the top's far edge (v = −48.73) to the front legs' feet
/// (v = 168.57), so it also spans the top surface. `loc` = the middle of the top's front edge
/// (z = 1.94454, ‖loc‖ = 2.13600).
#[test]
fn a_low_table_seen_from_above() {
    let mut corners = Vec::new();
    for a in [-0.6, 0.6] {
        for b in [-1.5, -0.75] {
            for d in [2.0, 2.8] {
                corners.push(at(a, b, d));
            }
        }
    }
    let bbox = box_of(&corners);
    assert!((bbox.y0 + 48.7324).abs() < 1e-4 && (bbox.y1 - 168.5714).abs() < 1e-4);
    let loc = at(0.0, -0.75, 2.0);
    // Paper: 308.5556/500 · 2.136 = 1.31815 x 217.3038/500 · 2.136 = 0.92832 (true 1.2 x 0.75).
    let paper = estimate_size(SizeEstimator::Paper, &bbox, &k(), &loc, &up());
    close(paper, [1.31815, 0.92832], 1e-4);
    // Depth: at z = 1.94454: 1.2 x 0.84511.
    let depth = estimate_size(SizeEstimator::Depth, &bbox, &k(), &loc, &up());
    close(depth, [1.2, 0.84511], 1e-4);
    // Gravity-aware, plane D = 2: the top ray (through the far edge at D = 2.8, 0.75 m below
    // the eye) meets it 0.75 · 2/2.8 = 0.53571 m below the eye, the bottom ray at the feet,
    // 1.5 m below: D_h = 0.96429. The top surface still adds to the height (the plane model
    // does not know the object is deep); the width is read on the top row, 1.10649.
    let gravity = estimate_size(SizeEstimator::Gravity, &bbox, &k(), &loc, &up());
    close(gravity, [1.10649, 0.96429], 1e-4);
}

#[test]
fn a_level_camera_makes_gravity_and_depth_agree_on_axis() {
    // Level camera, object straight ahead: the plane is z = z(loc), so the gravity-aware
    // estimate is Eq. 1 with d = z.
    let up = -Vector3::y();
    let bbox = BBox::new(270.0, 190.0, 370.0, 290.0).unwrap();
    let loc = Point3::new(0.0, 0.0, 3.0);
    let gravity = estimate_size(SizeEstimator::Gravity, &bbox, &k(), &loc, &up);
    close(gravity, [0.6, 0.6], 1e-12);
    close(
        estimate_size(SizeEstimator::Depth, &bbox, &k(), &loc, &up),
        [0.6, 0.6],
        1e-12,
    );
}

#[test]
fn undefined_planes_fall_back_to_the_paper() {
    let bbox = BBox::new(270.0, 190.0, 370.0, 290.0).unwrap();
    let loc = Point3::new(0.1, 0.2, 3.0);
    let paper = metric_size(&bbox, &k(), loc.coords.norm());
    // Looking straight down: no vertical plane faces the camera.
    let down = Vector3::new(0.0, 0.0, -1.0);
    assert_eq!(gravity_aware_size(&bbox, &k(), &loc, &down), [None, None]);
    assert_eq!(
        estimate_size(SizeEstimator::Gravity, &bbox, &k(), &loc, &down),
        paper
    );
    // Looking steeply down at 80°: rays through the bottom of a box reaching far below the
    // image run backwards under the camera (r·f < 0 below v = 240 + 500·cot 80° = 328).
    let (s, c) = 80f64.to_radians().sin_cos();
    let up = Vector3::new(0.0, -c, -s);
    let high = BBox::new(270.0, 190.0, 370.0, 2000.0).unwrap();
    // Both dimensions need a ray through the bottom row: both fall back to Eq. 1.
    assert_eq!(gravity_aware_size(&high, &k(), &loc, &up), [None, None]);
    let est = estimate_size(SizeEstimator::Gravity, &high, &k(), &loc, &up);
    assert_eq!(est, metric_size(&high, &k(), loc.coords.norm()));
    // A box high in the same image is measured.
    let top = BBox::new(270.0, 100.0, 370.0, 300.0).unwrap();
    assert!(
        gravity_aware_size(&top, &k(), &loc, &up)
            .iter()
            .all(Option::is_some)
    );
    // A NaN up vector never produces a size.
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(gravity_aware_size(&bbox, &k(), &loc, &nan), [None, None]);
}

#[test]
fn names_parse_and_print() {
    for e in SizeEstimator::ALL {
        assert_eq!(e.name().parse::<SizeEstimator>(), Ok(e));
        assert_eq!(e.to_string(), e.name());
    }
    for g in GeometrySource::ALL {
        assert_eq!(g.name().parse::<GeometrySource>(), Ok(g));
    }
    assert!(
        "euclid"
            .parse::<SizeEstimator>()
            .unwrap_err()
            .contains("paper")
    );
    assert_eq!(SizeEstimator::default(), SizeEstimator::Paper);
    assert_eq!(GeometrySource::default(), GeometrySource::Points);
}
