//! The virtual upright camera: `K'`, `world_from_virtual` and `A = K'·Rz(θ)·K⁻¹`
//! (spec §5.1).

use std::f64::consts::{FRAC_PI_2, PI};

use ardet_core::conventions::validate_isometry;
use ardet_core::{Intrinsics, UprightView};
use nalgebra::{Affine2, Isometry3, Matrix3, UnitQuaternion, Vector3};

use crate::error::{OrientError, check_finite};

/// Largest canvas side [`upright_view`] produces (and the largest source side the warp
/// accepts): 2^20 pixels.
pub const MAX_SIDE: u32 = 1 << 20;

/// Slack when rounding the expanded canvas up: a hull of width `480 + 1e-13` (a quarter turn
/// through `cos(π/2) ≈ 6e-17`) is a 480-pixel canvas, not 481.
const CANVAS_EPS: f64 = 1e-6;

/// How the upright canvas is sized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Canvas {
    /// The canvas holds the whole rotated original, nothing cropped: the smallest integer
    /// canvas that contains the rotated image rectangle, with the rotated rectangle centred in
    /// it (spec §5.1's default). A quarter turn of 640x480 is 480x640; 45° is 792x792.
    #[default]
    Expand,
    /// The canvas has the original's size; the image is turned about its centre (the
    /// original's centre lands on the canvas centre) and the corners that leave it are lost.
    Crop,
    /// `θ` rounded to the nearest multiple of 90° (halves away from zero), so the upright image
    /// is a lossless permutation of the original's pixels; width and height swap at ±90°.
    Snap90,
}

/// The upright virtual camera for roll `roll_rad` (pure; spec §5.1).
///
/// Convention: `virtual_from_camera = Rz(θ)` (a rotation about the optical axis), so
/// `ray_virtual = Rz(θ)·ray_camera`, `world_from_virtual = world_from_camera · Rz(θ)⁻¹` and
/// pixels map original → upright through `A = K'·Rz(θ)·K⁻¹`, which is affine because `Rz`
/// keeps z. `A` is exact for any `K` (`fx ≠ fy` included): a 3D point projected by the
/// original camera and mapped by `A` lands where the virtual camera projects it.
///
/// Choice of `K'` (the paper is silent):
/// - [`Canvas::Expand`], [`Canvas::Crop`]: square pixels, `f'x = f'y = √(fx·fy)`, so `A` is a
///   rotation and `|det A| = 1` (area preserving). For `fx = fy` that is `f` itself; for
///   `fx ≠ fy` even `θ = 0` resamples to square pixels. The principal point places the image
///   as each policy says (centred hull, or centre on centre).
/// - [`Canvas::Snap90`]: `K' = (fx, fy)` at 0° and 180° and `(fy, fx)` at ±90°, so `A` is an
///   exact pixel permutation even for `fx ≠ fy`; the quarter-turn cosines and sines are
///   exact (not `cos(π/2) ≈ 6e-17`). `roll_rad` of the result is the snapped angle.
///
/// `roll_rad` of the result lies in `(−π, π]` for `Snap90` and is `roll_rad` itself
/// otherwise. Fails on invalid intrinsics or pose, a non-finite roll, or a canvas side above
/// [`MAX_SIDE`].
///
/// ```
/// use ardet_core::Intrinsics;
/// use ardet_orient::{Canvas, upright_view};
/// use nalgebra::{Isometry3, Point2};
/// let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
/// let view = upright_view(&k, &Isometry3::identity(), std::f64::consts::FRAC_PI_2, Canvas::Expand)?;
/// assert_eq!((view.intrinsics.width, view.intrinsics.height), (480, 640));
/// // The top-left corner of the original becomes the top-right corner of the upright image.
/// let p = view.upright_from_original.transform_point(&Point2::new(0.0, 0.0));
/// assert!((p - Point2::new(480.0, 0.0)).norm() < 1e-9);
/// # Ok::<(), ardet_orient::OrientError>(())
/// ```
pub fn upright_view(
    intrinsics: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
    roll_rad: f64,
    canvas: Canvas,
) -> Result<UprightView, OrientError> {
    intrinsics.validate()?;
    validate_isometry("world_from_camera", world_from_camera)?;
    check_finite(|| "roll_rad".into(), roll_rad)?;
    let k = intrinsics;

    // θ, its cosine and sine, and the focal lengths of K'.
    let (theta, cos, sin, fx_v, fy_v) = match canvas {
        Canvas::Snap90 => {
            let quarter = (roll_rad / FRAC_PI_2).round().rem_euclid(4.0);
            // `quarter` is an exact small integer (or 4.0 after rounding −0.0-ish values).
            match quarter as i64 {
                1 => (FRAC_PI_2, 0.0, 1.0, k.fy, k.fx),
                2 => (PI, -1.0, 0.0, k.fx, k.fy),
                3 => (-FRAC_PI_2, 0.0, -1.0, k.fy, k.fx),
                _ => (0.0, 1.0, 0.0, k.fx, k.fy),
            }
        }
        Canvas::Expand | Canvas::Crop => {
            let (sin, cos) = roll_rad.sin_cos();
            let f = (k.fx * k.fy).sqrt();
            (roll_rad, cos, sin, f, f)
        }
    };

    // Linear part L = diag(f'x, f'y)·R2(θ)·diag(1/fx, 1/fy) and A0 = L·(p − c): A with c' = 0.
    let l = [
        [fx_v * cos / k.fx, -fx_v * sin / k.fy],
        [fy_v * sin / k.fx, fy_v * cos / k.fy],
    ];
    let a0 = |u: f64, v: f64| {
        let (du, dv) = (u - k.cx, v - k.cy);
        (l[0][0] * du + l[0][1] * dv, l[1][0] * du + l[1][1] * dv)
    };
    let (w, h) = k.size();
    let (width, height, cx_v, cy_v) = match canvas {
        Canvas::Expand | Canvas::Snap90 => {
            let corners = [a0(0.0, 0.0), a0(w, 0.0), a0(w, h), a0(0.0, h)];
            let (mut x_min, mut x_max) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
            for (x, y) in corners {
                x_min = x_min.min(x);
                x_max = x_max.max(x);
                y_min = y_min.min(y);
                y_max = y_max.max(y);
            }
            let (extent_x, extent_y) = (x_max - x_min, y_max - y_min);
            let width = canvas_side("canvas width", extent_x, extent_y)?;
            let height = canvas_side("canvas height", extent_y, extent_x)?;
            // Centre the rotated rectangle in the integer canvas.
            let cx_v = -x_min + 0.5 * (width as f64 - extent_x);
            let cy_v = -y_min + 0.5 * (height as f64 - extent_y);
            (width, height, cx_v, cy_v)
        }
        Canvas::Crop => {
            let (x, y) = a0(0.5 * w, 0.5 * h);
            (k.width, k.height, 0.5 * w - x, 0.5 * h - y)
        }
    };
    let intrinsics_v = Intrinsics::new(fx_v, fy_v, cx_v, cy_v, width, height)?;

    // A = K'·Rz(θ)·K⁻¹ and A⁻¹ = K·Rz(−θ)·K'⁻¹, each from its own product so that both are
    // as exact as the quarter-turn case allows.
    let rz = Matrix3::new(cos, -sin, 0.0, sin, cos, 0.0, 0.0, 0.0, 1.0);
    let upright_from_original = intrinsics_v.matrix() * rz * k.inverse_matrix();
    let original_from_upright = k.matrix() * rz.transpose() * intrinsics_v.inverse_matrix();
    let virtual_from_camera = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
    Ok(UprightView {
        roll_rad: theta,
        intrinsics: intrinsics_v,
        world_from_virtual: world_from_camera * virtual_from_camera.inverse(),
        upright_from_original: Affine2::from_matrix_unchecked(upright_from_original),
        original_from_upright: Affine2::from_matrix_unchecked(original_from_upright),
    })
}

/// The integer side holding `extent` pixels, checked against [`MAX_SIDE`].
fn canvas_side(field: &str, extent: f64, other: f64) -> Result<u32, OrientError> {
    let side = (extent - CANVAS_EPS).ceil().max(1.0);
    if side > MAX_SIDE as f64 {
        return Err(OrientError::TooLarge {
            field: field.into(),
            width: extent.ceil() as u64,
            height: other.ceil() as u64,
            max: MAX_SIDE as u64,
        });
    }
    Ok(side as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_core::BBox;
    use nalgebra::{Point2, Point3, Translation3};

    fn k() -> Intrinsics {
        Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap()
    }

    fn assert_close(p: Point2<f64>, x: f64, y: f64) {
        assert!(
            (p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9,
            "{p:?} != ({x}, {y})"
        );
    }

    #[test]
    fn quarter_turn_maps_corners_as_hand_computed() {
        // θ = 90°: Rz maps camera x to virtual y, so original (u, v) -> (480 − v, u).
        for canvas in [Canvas::Expand, Canvas::Snap90] {
            let view = upright_view(&k(), &Isometry3::identity(), FRAC_PI_2, canvas).unwrap();
            assert_eq!((view.intrinsics.width, view.intrinsics.height), (480, 640));
            let a = &view.upright_from_original;
            assert_close(a.transform_point(&Point2::new(0.0, 0.0)), 480.0, 0.0);
            assert_close(a.transform_point(&Point2::new(640.0, 0.0)), 480.0, 640.0);
            assert_close(a.transform_point(&Point2::new(640.0, 480.0)), 0.0, 640.0);
            assert_close(a.transform_point(&Point2::new(0.0, 480.0)), 0.0, 0.0);
            // Pixel centres land on pixel centres.
            assert_close(a.transform_point(&Point2::new(0.5, 0.5)), 479.5, 0.5);
            // K': same focal length, principal point (480 − cy, cx).
            assert_eq!(view.intrinsics.fx, 500.0);
            assert!((view.intrinsics.cx - 240.0).abs() < 1e-9);
            assert!((view.intrinsics.cy - 320.0).abs() < 1e-9);
        }
        // Snap90 is exact, not merely close.
        let view = upright_view(&k(), &Isometry3::identity(), 1.5, Canvas::Snap90).unwrap();
        assert_eq!(view.roll_rad, FRAC_PI_2);
        let m = view.upright_from_original.matrix();
        assert_eq!(
            *m,
            Matrix3::new(0.0, -1.0, 480.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        );
    }

    #[test]
    fn minus_quarter_turn_and_half_turn() {
        let view = upright_view(&k(), &Isometry3::identity(), -FRAC_PI_2, Canvas::Expand).unwrap();
        // (u, v) -> (v, 640 − u).
        assert_close(
            view.upright_from_original
                .transform_point(&Point2::new(0.0, 0.0)),
            0.0,
            640.0,
        );
        let view = upright_view(&k(), &Isometry3::identity(), PI, Canvas::Expand).unwrap();
        assert_eq!((view.intrinsics.width, view.intrinsics.height), (640, 480));
        // (u, v) -> (640 − u, 480 − v).
        assert_close(
            view.upright_from_original
                .transform_point(&Point2::new(10.0, 20.0)),
            630.0,
            460.0,
        );
    }

    #[test]
    fn expand_canvas_sizes() {
        let view = upright_view(&k(), &Isometry3::identity(), 0.0, Canvas::Expand).unwrap();
        assert_eq!((view.intrinsics.width, view.intrinsics.height), (640, 480));
        assert_eq!(*view.upright_from_original.matrix(), Matrix3::identity());
        // 45°: both sides are (640 + 480)·cos 45° = 791.96 -> 792.
        let view = upright_view(&k(), &Isometry3::identity(), PI / 4.0, Canvas::Expand).unwrap();
        assert_eq!((view.intrinsics.width, view.intrinsics.height), (792, 792));
        // Every original corner is inside the canvas; the hull is centred.
        let b = BBox::new(0.0, 0.0, 640.0, 480.0)
            .unwrap()
            .mapped(&view.upright_from_original);
        let slack = 0.5 * (792.0 - 1120.0 * std::f64::consts::FRAC_1_SQRT_2);
        assert!(
            (b.x0 - slack).abs() < 1e-9 && (b.y0 - slack).abs() < 1e-9,
            "{b:?}"
        );
        assert!((b.x1 - (792.0 - slack)).abs() < 1e-9, "{b:?}");
    }

    #[test]
    fn crop_keeps_the_size_and_the_centre() {
        let view = upright_view(&k(), &Isometry3::identity(), 0.7, Canvas::Crop).unwrap();
        assert_eq!((view.intrinsics.width, view.intrinsics.height), (640, 480));
        assert_close(
            view.upright_from_original
                .transform_point(&Point2::new(320.0, 240.0)),
            320.0,
            240.0,
        );
    }

    #[test]
    fn snap90_rounds_and_swaps_sizes() {
        let cases = [
            (0.2, 0.0, (640, 480)),
            (1.2, FRAC_PI_2, (480, 640)),
            (-1.0, -FRAC_PI_2, (480, 640)),
            (3.0, PI, (640, 480)),
            (-3.0, PI, (640, 480)),
            (7.0, 0.0, (640, 480)),
        ];
        for (roll, snapped, size) in cases {
            let view = upright_view(&k(), &Isometry3::identity(), roll, Canvas::Snap90).unwrap();
            assert_eq!(view.roll_rad, snapped, "roll {roll}");
            assert_eq!((view.intrinsics.width, view.intrinsics.height), size);
        }
    }

    #[test]
    fn exact_for_anisotropic_focal_lengths() {
        // fx ≠ fy: a 3D point projected by the original camera and mapped by A is where the
        // virtual camera projects it.
        let k = Intrinsics::new(520.0, 480.0, 300.0, 250.0, 640, 480).unwrap();
        let pose = Isometry3::from_parts(
            Translation3::new(0.3, -1.2, 2.0),
            UnitQuaternion::from_euler_angles(0.1, -0.4, 0.9),
        );
        let points = [
            Point3::new(0.5, -1.0, 5.0),
            Point3::new(-1.0, 0.2, 4.0),
            Point3::new(2.0, 1.0, 9.0),
        ];
        for canvas in [Canvas::Expand, Canvas::Crop, Canvas::Snap90] {
            for roll in [0.0, 0.4, FRAC_PI_2, -2.5, PI] {
                let view = upright_view(&k, &pose, roll, canvas).unwrap();
                for p_world in &points {
                    let p_cam = pose.inverse_transform_point(p_world);
                    let p_virtual = view.world_from_virtual.inverse_transform_point(p_world);
                    let Some(orig) = k.project(&p_cam) else {
                        continue;
                    };
                    let expected = view.intrinsics.project(&p_virtual).unwrap();
                    let mapped = view.upright_from_original.transform_point(&orig);
                    assert!(
                        (mapped - expected).norm() < 1e-9,
                        "{canvas:?} {roll}: {mapped:?} vs {expected:?}"
                    );
                    let back = view.original_from_upright.transform_point(&mapped);
                    assert!((back - orig).norm() < 1e-9);
                }
            }
        }
        // Snap90 at a quarter turn swaps the focal lengths and is an exact permutation.
        let view = upright_view(&k, &pose, FRAC_PI_2, Canvas::Snap90).unwrap();
        assert_eq!((view.intrinsics.fx, view.intrinsics.fy), (480.0, 520.0));
        assert_eq!(
            *view.upright_from_original.matrix(),
            Matrix3::new(0.0, -1.0, 480.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        );
        // Expand uses square pixels of the geometric-mean focal length.
        let view = upright_view(&k, &pose, 0.3, Canvas::Expand).unwrap();
        let f = (520.0f64 * 480.0).sqrt();
        assert_eq!((view.intrinsics.fx, view.intrinsics.fy), (f, f));
        assert!((view.upright_from_original.matrix().determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn world_from_virtual_keeps_the_centre() {
        let pose = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1),
        );
        let view = upright_view(&k(), &pose, 1.0, Canvas::Expand).unwrap();
        assert_eq!(
            view.world_from_virtual.translation.vector,
            pose.translation.vector
        );
        // The optical axis is unchanged.
        let z = pose.rotation * Vector3::z();
        let z_v = view.world_from_virtual.rotation * Vector3::z();
        assert!((z - z_v).norm() < 1e-12);
    }

    #[test]
    fn boxes_map_both_ways() {
        let view = upright_view(&k(), &Isometry3::identity(), FRAC_PI_2, Canvas::Expand).unwrap();
        let b = BBox::new(10.0, 20.0, 110.0, 70.0).unwrap();
        let up = b.mapped(&view.upright_from_original);
        assert!((up.x0 - 410.0).abs() < 1e-9 && (up.y0 - 10.0).abs() < 1e-9);
        assert!((up.x1 - 460.0).abs() < 1e-9 && (up.y1 - 110.0).abs() < 1e-9);
        let back = up.mapped(&view.original_from_upright);
        assert!((back.x0 - b.x0).abs() < 1e-9 && (back.y1 - b.y1).abs() < 1e-9);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let pose = Isometry3::identity();
        assert!(matches!(
            upright_view(&k(), &pose, f64::NAN, Canvas::Expand),
            Err(OrientError::NonFinite { ref field, .. }) if field == "roll_rad"
        ));
        let mut bad = k();
        bad.fx = 0.0;
        assert!(matches!(
            upright_view(&bad, &pose, 0.0, Canvas::Expand),
            Err(OrientError::Core(ardet_core::Error::NotPositive { .. }))
        ));
        let nan_pose = Isometry3::from_parts(
            Translation3::new(f64::NAN, 0.0, 0.0),
            UnitQuaternion::identity(),
        );
        assert!(matches!(
            upright_view(&k(), &nan_pose, 0.0, Canvas::Crop),
            Err(OrientError::Core(_))
        ));
        // An absurd anisotropy would need a canvas beyond MAX_SIDE.
        let wide = Intrinsics::new(1.0, 1e7, 320.0, 240.0, 640, 480).unwrap();
        assert!(matches!(
            upright_view(&wide, &pose, 0.5, Canvas::Expand),
            Err(OrientError::TooLarge { .. })
        ));
    }
}
