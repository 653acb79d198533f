//! Hand-computed tests of the fused warp.

use super::*;
use crate::{Canvas, letterbox, upright_view};
use ardet_core::Intrinsics;
use nalgebra::{Isometry3, Matrix3};

fn affine(m: [f64; 6]) -> Affine2<f64> {
    Affine2::from_matrix_unchecked(Matrix3::new(
        m[0], m[1], m[2], m[3], m[4], m[5], 0.0, 0.0, 1.0,
    ))
}

/// A `w x h` image whose pixel `(x, y)` channel `c` is `(7x + 13y + 50c) mod 256`.
fn pattern(w: u32, h: u32) -> Vec<u8> {
    let mut v = Vec::new();
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                v.push(((7 * x + 13 * y + 50 * c) % 256) as u8);
            }
        }
    }
    v
}

fn rgb8(src: &ImageView<'_>, a: &Affine2<f64>, w: u32, h: u32, pad: [u8; 3]) -> Vec<u8> {
    let mut out = vec![0u8; (3 * w * h) as usize];
    Warper::new()
        .warp_into_rgb8(src, a, w, h, pad, &mut out)
        .unwrap();
    out
}

#[test]
fn identity_reproduces_the_image() {
    let data = pattern(7, 5);
    let src = ImageView::rgb8(&data, 7, 5).unwrap();
    assert_eq!(rgb8(&src, &Affine2::identity(), 7, 5, [1, 2, 3]), data);
}

#[test]
fn quarter_turn_is_a_pixel_permutation() {
    let (w, h) = (6u32, 4u32);
    let data = pattern(w, h);
    let src = ImageView::rgb8(&data, w, h).unwrap();
    let k = Intrinsics::new(5.0, 5.0, 3.0, 2.0, w, h).unwrap();
    let view = upright_view(&k, &Isometry3::identity(), 1.4, Canvas::Snap90).unwrap();
    let out = rgb8(&src, &view.upright_from_original, h, w, [0; 3]);
    // (u, v) -> (h − v, u): upright pixel (h − 1 − y, x) shows original pixel (x, y).
    for y in 0..h as usize {
        for x in 0..w as usize {
            let (xu, yu) = (h as usize - 1 - y, x);
            let o = 3 * (yu * h as usize + xu);
            let i = 3 * (y * w as usize + x);
            assert_eq!(out[o..o + 3], data[i..i + 3], "pixel ({x}, {y})");
        }
    }
}

#[test]
fn upscale_by_two_clamps_the_border_band() {
    // A 2x1 image [0, 100] (grey) into 4x1: centres at x = 0.25, 0.75, 1.25, 1.75, i.e.
    // index −0.25 (clamped to 0), 0.25, 0.75, 1.25 (clamped to 1).
    let data = [0, 0, 0, 100, 100, 100];
    let src = ImageView::rgb8(&data, 2, 1).unwrap();
    let out = rgb8(&src, &affine([2.0, 0.0, 0.0, 0.0, 1.0, 0.0]), 4, 1, [9; 3]);
    let grey: Vec<u8> = out.chunks(3).map(|p| p[0]).collect();
    assert_eq!(grey, [0, 25, 75, 100]);
}

#[test]
fn downscale_by_two_averages_pairs() {
    let data = [10, 0, 0, 20, 0, 0, 30, 0, 0, 41, 0, 0];
    let src = ImageView::rgb8(&data, 4, 1).unwrap();
    let out = rgb8(&src, &affine([0.5, 0.0, 0.0, 0.0, 1.0, 0.0]), 2, 1, [9; 3]);
    // Index 0.5 and 2.5: (10 + 20)/2 = 15, (30 + 41)/2 = 35.5 -> 36 (round half up).
    assert_eq!([out[0], out[3]], [15, 36]);
}

#[test]
fn samples_outside_the_source_are_pad() {
    let data = pattern(4, 4);
    let src = ImageView::rgb8(&data, 4, 4).unwrap();
    // Shift right by 2.5 px: output columns 0, 1 sample at x = −2, −1 (outside); column 2
    // samples at x = 0 (the image edge, inside, clamped to pixel 0).
    let out = rgb8(
        &src,
        &affine([1.0, 0.0, 2.5, 0.0, 1.0, 0.0]),
        6,
        4,
        [1, 2, 3],
    );
    for y in 0..4 {
        let row = &out[y * 18..(y + 1) * 18];
        assert_eq!(row[0..6], [1, 2, 3, 1, 2, 3]);
        assert_eq!(row[6..9], data[y * 12..y * 12 + 3]);
    }
    // Entirely outside.
    let out = rgb8(
        &src,
        &affine([1.0, 0.0, 100.0, 0.0, 1.0, 0.0]),
        3,
        2,
        [5, 6, 7],
    );
    assert!(out.chunks(3).all(|p| p == [5, 6, 7]));
}

#[test]
fn content_rect_limits_the_samples() {
    let data = vec![200u8; 3 * 8 * 8];
    let src = ImageView::rgb8(&data, 8, 8).unwrap();
    let spec = TensorSpec::raw(4, 4);
    let content = PixelRect {
        x0: 1,
        y0: 0,
        x1: 3,
        y1: 2,
    };
    let mut out = vec![-1.0; 48];
    Warper::new()
        .warp_into_tensor(
            &src,
            &affine([0.5, 0.0, 0.0, 0.0, 0.5, 0.0]),
            content,
            &spec,
            &mut out,
        )
        .unwrap();
    for c in 0..3 {
        for y in 0..4 {
            for x in 0..4 {
                let v = out[c * 16 + y * 4 + x];
                let inside = (1..3).contains(&x) && y < 2;
                assert_eq!(v, if inside { 200.0 } else { 0.0 }, "({c}, {x}, {y})");
            }
        }
    }
}

#[test]
fn layouts_orders_and_normalisation_agree_with_rgb8() {
    let (w, h) = (20u32, 15u32);
    let data = pattern(w, h);
    let src = ImageView::rgb8(&data, w, h).unwrap();
    let k = Intrinsics::new(18.0, 20.0, 10.0, 7.5, w, h).unwrap();
    let view = upright_view(&k, &Isometry3::identity(), 0.6, Canvas::Expand).unwrap();
    let mut warper = Warper::new();
    for (order, layout) in [
        (ChannelOrder::Rgb, Layout::Nchw),
        (ChannelOrder::Bgr, Layout::Nchw),
        (ChannelOrder::Rgb, Layout::Nhwc),
        (ChannelOrder::Bgr, Layout::Nhwc),
    ] {
        let spec = TensorSpec {
            channel_order: order,
            layout,
            scale: 1.0 / 255.0,
            mean: [0.4, 0.5, 0.6],
            std: [0.2, 0.25, 0.3],
            pad_value: 114,
            ..TensorSpec::raw(13, 11)
        };
        let lb = letterbox(
            view.intrinsics.width,
            view.intrinsics.height,
            &spec,
            Placement::Centered,
            LetterboxRounding::Round,
        );
        let a = lb.tensor_from_original(&view);
        let mut tensor = vec![0.0; 3 * 13 * 11];
        warper
            .warp_into_tensor(&src, &a, lb.content, &spec, &mut tensor)
            .unwrap();
        // The same warp into RGB8, with the pad only outside the source; then the content
        // rectangle and the normalisation by hand.
        let pixels = rgb8(&src, &a, 13, 11, [114; 3]);
        for y in 0..11usize {
            for x in 0..13usize {
                let inside = (lb.content.x0 as usize..lb.content.x1 as usize).contains(&x)
                    && (lb.content.y0 as usize..lb.content.y1 as usize).contains(&y);
                for c in 0..3 {
                    let raw = if inside {
                        pixels[3 * (y * 13 + x) + c]
                    } else {
                        114
                    };
                    let tc = order.tensor_channel(c);
                    let expected = (raw as f32 * spec.scale - spec.mean[tc]) / spec.std[tc];
                    let index = match layout {
                        Layout::Nchw => tc * 143 + y * 13 + x,
                        Layout::Nhwc => 3 * (y * 13 + x) + tc,
                    };
                    assert_eq!(
                        tensor[index], expected,
                        "{order:?} {layout:?} ({x}, {y}, {c})"
                    );
                }
            }
        }
    }
}

#[test]
fn strided_sources_are_read_correctly() {
    let (w, h) = (5u32, 3u32);
    let packed = pattern(w, h);
    let stride = 3 * w as usize + 4;
    let mut strided = vec![255u8; stride * h as usize];
    for y in 0..h as usize {
        strided[y * stride..y * stride + 15].copy_from_slice(&packed[y * 15..(y + 1) * 15]);
    }
    let a = affine([0.8, 0.3, 0.2, -0.2, 0.9, 1.0]);
    let packed_view = ImageView::rgb8(&packed, w, h).unwrap();
    let strided_view = ImageView::rgb8_with_stride(&strided, w, h, stride).unwrap();
    assert_eq!(
        rgb8(&packed_view, &a, 6, 4, [0; 3]),
        rgb8(&strided_view, &a, 6, 4, [0; 3])
    );
}

#[test]
fn single_pixel_sources_work() {
    let data = [10, 20, 30];
    let src = ImageView::rgb8(&data, 1, 1).unwrap();
    let out = rgb8(&src, &affine([3.0, 0.0, 0.0, 0.0, 2.0, 0.0]), 3, 2, [0; 3]);
    assert!(out.chunks(3).all(|p| p == [10, 20, 30]));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let data = pattern(4, 4);
    let src = ImageView::rgb8(&data, 4, 4).unwrap();
    let spec = TensorSpec::raw(3, 3);
    let full = PixelRect::full(3, 3);
    let mut warper = Warper::new();
    let mut out = vec![0.0; 27];
    let id = Affine2::identity();
    assert!(matches!(
        warper.warp_into_tensor(&src, &id, full, &spec, &mut out[..26]),
        Err(OrientError::BufferSize {
            expected: 27,
            got: 26,
            ..
        })
    ));
    assert!(matches!(
        warper.warp_into_tensor(
            &src,
            &affine([1.0, 2.0, 0.0, 2.0, 4.0, 0.0]),
            full,
            &spec,
            &mut out
        ),
        Err(OrientError::NotInvertible { .. })
    ));
    assert!(matches!(
        warper.warp_into_tensor(&src, &affine([1.0, 0.0, f64::NAN, 0.0, 1.0, 0.0]), full, &spec, &mut out),
        Err(OrientError::NonFinite { ref field, .. }) if field == "dst_from_src[0][2]"
    ));
    assert!(matches!(
        warper.warp_into_tensor(
            &src,
            &affine([1e-9, 0.0, 0.0, 0.0, 1.0, 0.0]),
            full,
            &spec,
            &mut out
        ),
        Err(OrientError::NotInvertible { .. })
    ));
    let projective =
        Affine2::from_matrix_unchecked(Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.1, 0.0, 1.0));
    assert!(matches!(
        warper.warp_into_tensor(&src, &projective, full, &spec, &mut out),
        Err(OrientError::NotInvertible { .. })
    ));
    assert!(matches!(
        warper.warp_into_tensor(&src, &id, full, &TensorSpec::raw(0, 3), &mut []),
        Err(OrientError::EmptySize { .. })
    ));
    let outside = PixelRect {
        x0: 0,
        y0: 0,
        x1: 4,
        y1: 3,
    };
    assert!(matches!(
        warper.warp_into_tensor(&src, &id, outside, &spec, &mut out),
        Err(OrientError::InvalidRect { .. })
    ));
    let inverted = PixelRect {
        x0: 2,
        y0: 0,
        x1: 1,
        y1: 3,
    };
    assert!(matches!(
        warper.warp_into_tensor(&src, &id, inverted, &spec, &mut out),
        Err(OrientError::InvalidRect { .. })
    ));
    // A degenerate letterbox (zero-size source) is rejected by the warp, not a panic.
    let lb = letterbox(0, 4, &spec, Placement::TopLeft, LetterboxRounding::Floor);
    assert!(matches!(
        warper.warp_into_tensor(&src, &lb.tensor_from_src, lb.content, &spec, &mut out),
        Err(OrientError::NotInvertible { .. })
    ));
    let mut bytes = vec![0u8; 12];
    assert!(matches!(
        warper.warp_into_rgb8(&src, &id, 2, 2, [0; 3], &mut bytes[..11]),
        Err(OrientError::BufferSize { .. })
    ));
    assert!(matches!(
        warper.warp_into_rgb8(&src, &id, 0, 2, [0; 3], &mut bytes),
        Err(OrientError::EmptySize { .. })
    ));
    // Huge translations are legal: everything is pad.
    warper
        .warp_into_rgb8(
            &src,
            &affine([1.0, 0.0, 1e300, 0.0, 1.0, -1e300]),
            2,
            2,
            [7; 3],
            &mut bytes,
        )
        .unwrap();
    assert!(bytes.iter().all(|&b| b == 7));
}

#[test]
fn lut_follows_the_spec() {
    let data = vec![100u8; 3 * 4 * 4];
    let src = ImageView::rgb8(&data, 4, 4).unwrap();
    let mut warper = Warper::new();
    let mut out = vec![0.0; 3 * 4 * 4];
    let spec = TensorSpec::raw(4, 4);
    warper
        .warp_into_tensor(
            &src,
            &Affine2::identity(),
            PixelRect::full(4, 4),
            &spec,
            &mut out,
        )
        .unwrap();
    assert!(out.iter().all(|&v| v == 100.0));
    let spec = TensorSpec { scale: 0.5, ..spec };
    warper
        .warp_into_tensor(
            &src,
            &Affine2::identity(),
            PixelRect::full(4, 4),
            &spec,
            &mut out,
        )
        .unwrap();
    assert!(out.iter().all(|&v| v == 50.0));
}

#[test]
fn fixed_intervals_are_exact() {
    // x + k·d in [lo, hi] for k in [0, n).
    assert_eq!(fixed_interval(0, 10, 5, 35, 100), (1, 3));
    assert_eq!(fixed_interval(0, -10, -35, -5, 100), (1, 3));
    assert_eq!(fixed_interval(7, 0, 5, 35, 4), (0, 3));
    assert!(fixed_interval(0, 0, 5, 35, 4).0 > fixed_interval(0, 0, 5, 35, 4).1);
    assert_eq!(fixed_interval(-100, 1, 0, 1_000, 50), (1, 0));
    assert_eq!(fixed_interval(i64::MAX / 2, -(1 << 40), 0, 10, 3), (1, 0));
}

#[test]
fn dispatched_kernel_equals_the_portable_one() {
    // On x86_64 `Span::fill` runs the SSE2 kernel; it must equal the scalar kernel bit for
    // bit (elsewhere both are the scalar kernel).
    let (w, h) = (37u32, 29u32);
    let mut data = Vec::new();
    let mut state = 12345u32;
    for _ in 0..3 * w * h {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        data.push((state >> 24) as u8);
    }
    let src = ImageView::rgb8(&data, w, h).unwrap();
    for (angle, scale) in [(0.0f64, 1.0), (0.3, 0.7), (2.0, 1.9), (-1.2, 0.4)] {
        let (s, c) = angle.sin_cos();
        // Source centre (18.5, 14.5) onto output centre (25, 20).
        let tx = 25.0 - scale * (c * 18.5 - s * 14.5);
        let ty = 20.0 - scale * (s * 18.5 + c * 14.5);
        let a = affine([scale * c, -scale * s, tx, scale * s, scale * c, ty]);
        let geometry = Geometry::new(&src, &a).unwrap();
        let (out_w, out_h) = (50usize, 40usize);
        let mut compared = 0;
        for j in 0..out_h {
            let Some(plan) = geometry.plan_row(j, PixelRect::full(out_w as u32, out_h as u32))
            else {
                continue;
            };
            if plan.safe.is_empty() {
                continue;
            }
            let (x, y) = geometry.at(&plan, plan.safe.start);
            let span = Span {
                data: geometry.data,
                stride: geometry.stride,
                x,
                y,
                step_x: geometry.step_x,
                step_y: geometry.step_y,
            };
            let (mut fast, mut portable) = (vec![0u8; 3 * out_w], vec![0u8; 3 * out_w]);
            span.fill(
                plan.safe.clone(),
                &mut Rgb8 {
                    row: &mut fast,
                    pad: [0; 3],
                },
            );
            span.fill_scalar(
                plan.safe.clone(),
                &mut Rgb8 {
                    row: &mut portable,
                    pad: [0; 3],
                },
            );
            assert_eq!(fast, portable, "angle {angle}, row {j}");
            compared += plan.safe.len();
        }
        assert!(compared > 100, "{compared}");
    }
}
