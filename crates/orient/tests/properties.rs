//! Property tests of `ardet-orient` (issue 3, item 7): roll recovery, the fused warp against
//! a rotate-then-resize reference, box round trips, and θ never NaN.

use std::f64::consts::PI;

use ardet_core::{ArFrame, BBox, Gravity, ImageView, Intrinsics, Orientation};
use ardet_orient::{
    Canvas, GravityOrientation, LetterboxRounding, OrientConfig, Placement, TensorSpec, Warper,
    roll_from_gravity, upright_view,
};
use nalgebra::{Isometry3, Point2, Rotation3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// Shared strategies.
mod strategies {
    use super::*;

    pub fn canvas() -> impl Strategy<Value = Canvas> {
        prop_oneof![
            Just(Canvas::Expand),
            Just(Canvas::Crop),
            Just(Canvas::Snap90)
        ]
    }

    pub fn placement() -> impl Strategy<Value = (Placement, LetterboxRounding)> {
        prop_oneof![
            Just((Placement::TopLeft, LetterboxRounding::Floor)),
            Just((Placement::Centered, LetterboxRounding::Round)),
        ]
    }

    /// Intrinsics of a `w x h` image with a focal length near `w` and up to 15% anisotropy.
    pub fn intrinsics(
        w: impl Strategy<Value = u32>,
        h: impl Strategy<Value = u32>,
    ) -> impl Strategy<Value = Intrinsics> {
        (w, h, 0.6f64..1.4, 0.85f64..1.15, -0.1f64..0.1, -0.1f64..0.1).prop_map(
            |(w, h, f, aspect, dx, dy)| {
                let (wf, hf) = (w as f64, h as f64);
                Intrinsics::new(
                    f * wf,
                    f * wf * aspect,
                    wf * (0.5 + dx),
                    hf * (0.5 + dy),
                    w,
                    h,
                )
                .expect("valid intrinsics")
            },
        )
    }

    /// Any pose.
    pub fn pose() -> impl Strategy<Value = Isometry3<f64>> {
        (
            -PI..PI,
            -1.5f64..1.5,
            -PI..PI,
            -5.0f64..5.0,
            -5.0f64..5.0,
            -5.0f64..5.0,
        )
            .prop_map(|(r, p, y, tx, ty, tz)| {
                Isometry3::from_parts(
                    Translation3::new(tx, ty, tz),
                    UnitQuaternion::from_euler_angles(r, p, y),
                )
            })
    }

    /// Any f64, NaN and infinities included, with special values over-represented.
    pub fn any_component() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1e-300),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MAX),
            -2.0f64..2.0,
            proptest::num::f64::ANY,
        ]
    }
}

/// A smooth RGB8 image: per channel `128 + 60·sin(2π(fx·x + fy·y) + φ)`, wavelengths ≥ 64 px.
fn smooth_image(w: u32, h: u32, phases: [f64; 3], freq: [(f64, f64); 3]) -> Vec<u8> {
    let mut v = Vec::with_capacity((3 * w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let (fx, fy) = freq[c];
                let t = 2.0 * PI * (fx * (x as f64 + 0.5) + fy * (y as f64 + 0.5)) + phases[c];
                v.push((128.0 + 60.0 * t.sin()).round() as u8);
            }
        }
    }
    v
}

/// Bilinear f64 sample at continuous coordinates `(x, y)` of a `w x h` 3-channel image, with
/// the taps clamped to the image; `None` outside `[0, w] × [0, h]`.
fn sample_f64(img: &[f64], w: usize, h: usize, x: f64, y: f64) -> Option<[f64; 3]> {
    if !(0.0..=w as f64).contains(&x) || !(0.0..=h as f64).contains(&y) {
        return None;
    }
    let axis = |s: f64, n: usize| {
        let s = s - 0.5;
        let i = s.floor();
        if i < 0.0 {
            (0, 0, 0.0)
        } else if i as usize >= n - 1 {
            (n - 1, n - 1, 0.0)
        } else {
            (i as usize, i as usize + 1, s - i)
        }
    };
    let (x0, x1, fx) = axis(x, w);
    let (y0, y1, fy) = axis(y, h);
    let at = |xi: usize, yi: usize, c: usize| img[3 * (yi * w + xi) + c];
    Some([0, 1, 2].map(|c| {
        let top = at(x0, y0, c) * (1.0 - fx) + at(x1, y0, c) * fx;
        let bottom = at(x0, y1, c) * (1.0 - fx) + at(x1, y1, c) * fx;
        top * (1.0 - fy) + bottom * fy
    }))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// A device rolled by φ about its optical axis yields θ that undoes φ: gravity in the
    /// virtual camera points along +y.
    #[test]
    fn roll_recovery(
        phi in -PI..PI,
        pitch in -1.3f64..1.3,
        yaw in -PI..PI,
        k in strategies::intrinsics(64u32..1000, 64u32..1000),
        canvas in prop_oneof![Just(Canvas::Expand), Just(Canvas::Crop)],
        // Any previous state: the roll is defined here, so it must not matter.
        previous in proptest::option::of(-PI..PI),
    ) {
        // An upright OpenCV camera in a y-up world looks along −z with its y axis down:
        // world_from_upright = diag(1, −1, −1); then pitch about its x axis, yaw about the
        // world's vertical, and finally the device roll φ about the optical axis.
        let level = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)));
        let rotation = Rotation3::from_axis_angle(&Vector3::y_axis(), yaw)
            * level
            * Rotation3::from_axis_angle(&Vector3::x_axis(), pitch)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), phi);
        let pose = Isometry3::from_parts(Translation3::new(1.0, 1.5, -2.0), UnitQuaternion::from_rotation_matrix(&rotation));
        let frame = ArFrame::new(k, pose, Gravity::arcore_world());
        let mut stage = GravityOrientation::new(OrientConfig { canvas, ..OrientConfig::default() });
        if let Some(theta) = previous {
            stage.roll_rad(&Vector3::new(theta.sin(), theta.cos(), 0.0)).unwrap();
        }
        let view = stage.upright(&frame).unwrap();
        let diff = (view.roll_rad - phi + PI).rem_euclid(2.0 * PI) - PI;
        prop_assert!(diff.abs() < 1e-9, "θ = {}, φ = {phi}", view.roll_rad);
        let g = view.world_from_virtual.rotation.inverse_transform_vector(&Vector3::new(0.0, -1.0, 0.0));
        prop_assert!(g.x.abs() < 1e-9, "{g:?}");
        prop_assert!(g.y > 0.0, "{g:?}");
    }

    /// θ is never NaN, for any gravity vector and any history.
    #[test]
    fn theta_is_never_nan(
        gravities in proptest::collection::vec(
            (strategies::any_component(), strategies::any_component(), strategies::any_component()),
            1..8,
        ),
        min_tilt_deg in prop_oneof![Just(0.0), Just(10.0), Just(90.0), 0.0f64..90.0],
    ) {
        let mut stage = GravityOrientation::new(OrientConfig { min_tilt_deg, ..OrientConfig::default() });
        let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap();
        for (x, y, z) in gravities {
            let g = Vector3::new(x, y, z);
            if let Some(theta) = roll_from_gravity(&g, min_tilt_deg) {
                prop_assert!(theta.is_finite() && theta > -PI - 1e-12 && theta <= PI);
            }
            let theta = stage.roll_rad(&g).unwrap();
            prop_assert!(theta.is_finite());
            // Through the stage: invalid gravity is an error, valid gravity a finite view.
            let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(g));
            match stage.upright(&frame) {
                Ok(view) => {
                    prop_assert!(view.roll_rad.is_finite());
                    prop_assert!(view.upright_from_original.matrix().iter().all(|v| v.is_finite()));
                }
                Err(_) => prop_assert!(frame.validate().is_err()),
            }
        }
    }

    /// A box mapped to the upright frame and back contains the original.
    #[test]
    fn box_round_trip_contains_the_original(
        k in strategies::intrinsics(32u32..2000, 32u32..2000),
        pose in strategies::pose(),
        roll in -4.0f64..4.0,
        canvas in strategies::canvas(),
        corners in (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
    ) {
        let (w, h) = k.size();
        let (a, b, c, d) = corners;
        let bbox = BBox::new(w * a.min(b), h * c.min(d), w * a.max(b), h * c.max(d)).unwrap();
        let view = upright_view(&k, &pose, roll, canvas).unwrap();
        let up = bbox.mapped(&view.upright_from_original);
        let back = up.mapped(&view.original_from_upright);
        let eps = 1e-9 * (w + h);
        prop_assert!(back.x0 <= bbox.x0 + eps && back.y0 <= bbox.y0 + eps);
        prop_assert!(back.x1 >= bbox.x1 - eps && back.y1 >= bbox.y1 - eps);
        // With Expand and Snap90 nothing is cropped: the upright box lies on the canvas.
        if canvas != Canvas::Crop {
            let (cw, ch) = view.intrinsics.size();
            prop_assert!(up.x0 >= -eps && up.y0 >= -eps && up.x1 <= cw + eps && up.y1 <= ch + eps, "{up:?} on {cw}x{ch}");
        }
    }

    /// The fused one-pass warp agrees with a rotate-then-resize f64 reference (rounded to whole
    /// grey levels at the end) within one grey level on smooth images.
    #[test]
    fn warp_matches_rotate_then_resize(
        k in strategies::intrinsics(48u32..160, 48u32..160),
        roll in -PI..PI,
        canvas in strategies::canvas(),
        (placement, rounding) in strategies::placement(),
        tensor_w in 24u32..120,
        tensor_h in 24u32..120,
        phases in [0.0f64..6.3, 0.0f64..6.3, 0.0f64..6.3],
        freq in proptest::array::uniform3((-1.0f64 / 64.0..1.0 / 64.0, -1.0f64 / 64.0..1.0 / 64.0)),
    ) {
        let (w, h) = (k.width, k.height);
        let pixels = smooth_image(w, h, phases, freq);
        let src = ImageView::rgb8(&pixels, w, h).unwrap();
        let view = upright_view(&k, &Isometry3::identity(), roll, canvas).unwrap();
        let spec = TensorSpec { width: tensor_w, height: tensor_h, ..TensorSpec::raw(1, 1) };
        let mut tensor = vec![0.0f32; (3 * tensor_w * tensor_h) as usize];
        let lb = Warper::new()
            .warp_upright_into_tensor(&src, &view, &spec, placement, rounding, &mut tensor)
            .unwrap();

        // Pass 1: rotate into the upright canvas (f64, with a validity mask).
        let source: Vec<f64> = pixels.iter().map(|&v| v as f64).collect();
        let (uw, uh) = (view.intrinsics.width as usize, view.intrinsics.height as usize);
        let mut upright = vec![0.0; 3 * uw * uh];
        let mut valid = vec![false; uw * uh];
        for j in 0..uh {
            for i in 0..uw {
                let p = view.original_from_upright.transform_point(&Point2::new(i as f64 + 0.5, j as f64 + 0.5));
                if let Some(rgb) = sample_f64(&source, w as usize, h as usize, p.x, p.y) {
                    upright[3 * (j * uw + i)..3 * (j * uw + i) + 3].copy_from_slice(&rgb);
                    valid[j * uw + i] = true;
                }
            }
        }
        // Pass 2: resize the upright image into the letterbox content, where all four taps
        // are valid upright pixels and the composed sample is well inside the source.
        let upright_from_tensor = lb.src_from_tensor().unwrap();
        let original_from_tensor = view.original_from_upright * upright_from_tensor;
        let mut compared = 0;
        for j in lb.content.y0..lb.content.y1 {
            for i in lb.content.x0..lb.content.x1 {
                let centre = Point2::new(i as f64 + 0.5, j as f64 + 0.5);
                let o = original_from_tensor.transform_point(&centre);
                if o.x < 1.5 || o.y < 1.5 || o.x > w as f64 - 1.5 || o.y > h as f64 - 1.5 {
                    continue;
                }
                let u = upright_from_tensor.transform_point(&centre);
                let (ux, uy) = ((u.x - 0.5).floor(), (u.y - 0.5).floor());
                if ux < 0.0 || uy < 0.0 || ux as usize + 1 >= uw || uy as usize + 1 >= uh {
                    continue;
                }
                let (ux, uy) = (ux as usize, uy as usize);
                if !(valid[uy * uw + ux] && valid[uy * uw + ux + 1] && valid[(uy + 1) * uw + ux] && valid[(uy + 1) * uw + ux + 1]) {
                    continue;
                }
                // The reference image has whole grey levels, like any 8-bit rotate-then-resize.
                let reference = sample_f64(&upright, uw, uh, u.x, u.y).unwrap().map(f64::round);
                for (c, expected) in reference.iter().enumerate() {
                    let got = tensor[(c as u32 * tensor_w * tensor_h + j * tensor_w + i) as usize] as f64;
                    prop_assert!((got - expected).abs() <= 1.0, "pixel ({i}, {j}) channel {c}: {got} vs {expected}");
                }
                compared += 1;
            }
        }
        // The check must not pass vacuously: most of the content is comparable.
        prop_assert!(compared * 4 >= lb.content.width() * lb.content.height(), "{compared} compared");
    }

    /// The fused warp equals an exact f64 single-pass bilinear warp, pad decisions included,
    /// for any invertible affine (rotation, anisotropic scale, shear, translation) and any
    /// image whose neighbouring pixels differ by at most 16 grey levels: the spans, the
    /// fixed-point coordinates and the border rule are right everywhere, not only inside.
    #[test]
    fn warp_matches_exact_single_pass(
        w in 1u32..70,
        h in 1u32..70,
        out_w in 1u32..90,
        out_h in 1u32..90,
        angle in -PI..PI,
        scale in (0.2f64..3.0, 0.2f64..3.0),
        shear in -0.5f64..0.5,
        shift in (-40.0f64..40.0, -40.0f64..40.0),
        slopes in (0u32..8, 0u32..8),
        pad in proptest::array::uniform3(0u8..=255),
    ) {
        let mut pixels = Vec::with_capacity((3 * w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                for c in 0..3u32 {
                    // A triangle wave of a ramp: neighbours differ by at most 8 + 8 levels.
                    let t = (slopes.0 * x + slopes.1 * y + 40 * c) % 510;
                    pixels.push(if t > 255 { 510 - t } else { t } as u8);
                }
            }
        }
        let src = ImageView::rgb8(&pixels, w, h).unwrap();
        let (s, c) = angle.sin_cos();
        let m = nalgebra::Matrix3::new(
            scale.0 * c, -scale.1 * s + shear, shift.0,
            scale.0 * s, scale.1 * c, shift.1,
            0.0, 0.0, 1.0,
        );
        prop_assume!(m.determinant().abs() > 1e-3);
        let dst_from_src = nalgebra::Affine2::from_matrix_unchecked(m);
        let mut out = vec![0u8; (3 * out_w * out_h) as usize];
        Warper::new().warp_into_rgb8(&src, &dst_from_src, out_w, out_h, pad, &mut out).unwrap();
        let src_from_dst = dst_from_src.inverse();
        let source: Vec<f64> = pixels.iter().map(|&v| v as f64).collect();
        let (wf, hf) = (w as f64, h as f64);
        for j in 0..out_h {
            for i in 0..out_w {
                let p = src_from_dst.transform_point(&Point2::new(i as f64 + 0.5, j as f64 + 0.5));
                let near_border = |v: f64, n: f64| v.abs() < 1e-5 || (v - n).abs() < 1e-5;
                if near_border(p.x, wf) || near_border(p.y, hf) {
                    continue;
                }
                let got = &out[(3 * (j * out_w + i)) as usize..(3 * (j * out_w + i) + 3) as usize];
                match sample_f64(&source, w as usize, h as usize, p.x, p.y) {
                    None => prop_assert_eq!(got, &pad[..], "({}, {}) samples {:?}", i, j, p),
                    Some(expected) => {
                        for c in 0..3 {
                            prop_assert!(
                                (got[c] as f64 - expected[c]).abs() <= 1.0,
                                "({i}, {j}) channel {c}: {} vs {} at {p:?}", got[c], expected[c]
                            );
                        }
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any planes, strides and sizes: `ImageView::yuv_420_888` either refuses them with an
    /// error naming a plane, or the view's warp runs (no panic, no out-of-bounds read) and
    /// agrees with its own per-pixel conversion at the identity.
    #[test]
    fn arbitrary_yuv_planes_are_refused_or_warped(
        w in 1u32..40,
        h in 1u32..30,
        lens in proptest::array::uniform3(0usize..4000),
        rows in proptest::array::uniform3(0usize..160),
        pixels in proptest::array::uniform3(0usize..4),
        angle in -3.2f64..3.2,
        scale in 0.1f64..3.0,
    ) {
        use ardet_core::{Plane, YuvColor};
        let bufs: Vec<Vec<u8>> =
            lens.iter().map(|&n| (0..n).map(|i| (i * 37 % 251) as u8).collect()).collect();
        let plane = |i: usize| Plane::new(&bufs[i], rows[i], pixels[i]);
        match ImageView::yuv_420_888(plane(0), plane(1), plane(2), w, h, YuvColor::BT709_VIDEO) {
            Err(e) => prop_assert!(e.to_string().contains("image plane"), "{}", e),
            Ok(view) => {
                let (s, c) = angle.sin_cos();
                let a = nalgebra::Affine2::from_matrix_unchecked(nalgebra::Matrix3::new(
                    scale * c, -scale * s, 11.0, scale * s, scale * c, 8.0, 0.0, 0.0, 1.0,
                ));
                let mut out = vec![0u8; 3 * 23 * 17];
                prop_assert!(Warper::new().warp_into_rgb8(&view, &a, 23, 17, [0; 3], &mut out).is_ok());
                let mut same = vec![0u8; (3 * w * h) as usize];
                Warper::new()
                    .warp_into_rgb8(&view, &nalgebra::Affine2::identity(), w, h, [0; 3], &mut same)
                    .unwrap();
                for (i, px) in same.chunks(3).enumerate() {
                    let (x, y) = (i as u32 % w, i as u32 / w);
                    prop_assert_eq!(px, &view.rgb_at(x, y)[..]);
                }
            }
        }
    }
}
