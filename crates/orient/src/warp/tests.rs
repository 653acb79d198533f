//! Hand-computed tests of the fused warp.

use super::plan::{Geometry, Span, fixed_interval};
use super::sink::{InterleavedF32, PlanarF32, Rgb8, RowSink};
use super::*;
use crate::{Canvas, letterbox, upright_view};
use ardet_core::Intrinsics;
use nalgebra::{Isometry3, Matrix3};
use std::ops::Range;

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

/// Every vector kernel (and the dispatch) against the portable one, bit for bit, into each
/// sink: RGB8, NCHW planes (normalised in registers) and NHWC (column by column). The source
/// has no row padding, so spans that reach the last row near the right edge take the
/// per-group portable fallback; the test checks that this happened.
#[test]
fn vector_kernels_equal_the_portable_one() {
    let (w, h) = (37u32, 29u32);
    let mut data = Vec::new();
    let mut state = 12345u32;
    for _ in 0..3 * w * h {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        data.push((state >> 24) as u8);
    }
    let src = ImageView::rgb8(&data, w, h).unwrap();
    // Odd normalisation constants, so the register evaluation must match the tables exactly.
    let spec = TensorSpec {
        scale: 1.0 / 255.0,
        mean: [0.485, 0.456, 0.406],
        std: [0.229, 0.224, 0.225],
        channel_order: ChannelOrder::Bgr,
        ..TensorSpec::raw(50, 40)
    };
    let mut warper = Warper::new();
    warper.update_lut(&spec);
    let norm = Norm::of(&spec);
    let (out_w, out_h) = (50usize, 40usize);
    let (mut compared, mut near_end) = (0, 0);
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
    let mut avx2_rows = 0usize;
    for (angle, scale) in [
        (0.0f64, 1.0),
        (0.3, 0.7),
        (2.0, 1.9),
        (-1.2, 0.4),
        (0.5, 1.3),
    ] {
        let (s, c) = angle.sin_cos();
        // Source centre (18.5, 14.5) onto output centre (25, 20).
        let tx = 25.0 - scale * (c * 18.5 - s * 14.5);
        let ty = 20.0 - scale * (s * 18.5 + c * 14.5);
        let a = affine([scale * c, -scale * s, tx, scale * s, scale * c, ty]);
        let geometry = Geometry::new(&src, &a).unwrap();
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
            let cols = plan.safe.clone();
            // One output row of each kind, through `fill` as `kernel` picks it.
            let run = |kernel: Kernel| {
                let mut rgb = vec![0u8; 3 * out_w];
                let mut planes = vec![0.0f32; 3 * out_w];
                let mut nhwc = vec![0.0f32; 3 * out_w];
                each_sink(&span, cols.clone(), kernel, &mut |sinks| match sinks {
                    Sinks::Rgb8(f) => f(&mut Rgb8 {
                        row: &mut rgb,
                        pad: [0; 3],
                    }),
                    Sinks::Planar(f) => {
                        let (r, rest) = planes.split_at_mut(out_w);
                        let (g, b) = rest.split_at_mut(out_w);
                        f(&mut PlanarF32 {
                            r,
                            g,
                            b,
                            lut: &warper.lut,
                            norm: &norm,
                            pad: [0.0; 3],
                        })
                    }
                    Sinks::Nhwc(f) => f(&mut InterleavedF32 {
                        row: &mut nhwc,
                        position: [2, 1, 0],
                        lut: &warper.lut,
                        pad: [0.0; 3],
                    }),
                });
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                (rgb, bits(&planes), bits(&nhwc))
            };
            let portable = run(Kernel::Scalar);
            let dispatched = run(Kernel::Fill);
            assert_eq!(dispatched, portable, "dispatch: angle {angle}, row {j}");
            #[cfg(target_endian = "little")]
            {
                let simd = run(Kernel::Simd);
                assert_eq!(simd, portable, "portable SIMD: angle {angle}, row {j}");
            }
            #[cfg(target_arch = "x86_64")]
            {
                let sse2 = run(Kernel::Sse2);
                assert_eq!(sse2, portable, "SSE2: angle {angle}, row {j}");
                if std::arch::is_x86_feature_detected!("ssse3") {
                    let ssse3 = run(Kernel::Ssse3);
                    assert_eq!(ssse3, portable, "SSSE3: angle {angle}, row {j}");
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    let avx2 = run(Kernel::Avx2);
                    assert_eq!(avx2, portable, "AVX2: angle {angle}, row {j}");
                    avx2_rows += usize::from(plan.safe.len() >= 8);
                }
            }
            compared += plan.safe.len();
            let mut tap = (x, y);
            for _ in plan.safe.clone() {
                let o = span.tap(tap.0, tap.1).0;
                near_end += usize::from(o + span.stride + 3 + 8 > data.len());
                tap = (tap.0 + span.step_x, tap.1 + span.step_y);
            }
        }
    }
    assert!(compared > 1000, "{compared}");
    assert!(near_end > 0, "no column reached the end of the image");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        assert!(
            avx2_rows > 100,
            "only {avx2_rows} rows of 8+ columns took the AVX2 groups"
        );
    }
}

/// Which kernel [`each_sink`] runs.
#[derive(Clone, Copy)]
enum Kernel {
    Scalar,
    Fill,
    #[cfg(target_endian = "little")]
    Simd,
    #[cfg(target_arch = "x86_64")]
    Sse2,
    #[cfg(target_arch = "x86_64")]
    Ssse3,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

/// A kernel call for each sink type (the sinks are generic, so one closure per type).
enum Sinks<'f> {
    Rgb8(&'f mut dyn FnMut(&mut Rgb8<'_>)),
    Planar(&'f mut dyn FnMut(&mut PlanarF32<'_>)),
    Nhwc(&'f mut dyn FnMut(&mut InterleavedF32<'_>)),
}

fn each_sink(
    span: &Span<'_>,
    cols: Range<usize>,
    kernel: Kernel,
    sinks: &mut dyn FnMut(Sinks<'_>),
) {
    fn call<S: RowSink>(span: &Span<'_>, cols: Range<usize>, kernel: Kernel, sink: &mut S) {
        match kernel {
            Kernel::Scalar => span.fill_scalar(cols, sink),
            Kernel::Fill => span.fill(cols, sink),
            #[cfg(target_endian = "little")]
            Kernel::Simd => span.fill_simd(cols, sink),
            // SAFETY: SSE2 is part of the x86_64 baseline.
            #[cfg(target_arch = "x86_64")]
            Kernel::Sse2 => unsafe { span.fill_sse2(cols, sink) },
            // SAFETY: the caller checked that the CPU has SSSE3.
            #[cfg(target_arch = "x86_64")]
            Kernel::Ssse3 => unsafe { span.fill_ssse3(cols, sink) },
            // SAFETY: the caller checked that the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => unsafe { span.fill_avx2(cols, sink) },
        }
    }
    sinks(Sinks::Rgb8(&mut |sink| {
        call(span, cols.clone(), kernel, sink)
    }));
    sinks(Sinks::Planar(&mut |sink| {
        call(span, cols.clone(), kernel, sink)
    }));
    sinks(Sinks::Nhwc(&mut |sink| {
        call(span, cols.clone(), kernel, sink)
    }));
}

/// The division-free [`fixed_interval`] against the exact `i128` division formula, on
/// random and extreme inputs.
#[test]
fn fixed_interval_equals_the_division_formula() {
    fn by_division(x: i64, d: i64, lo: i64, hi: i64, n: i64) -> (i64, i64) {
        let (x, d, lo, hi) = (x as i128, d as i128, lo as i128, hi as i128);
        let ceil_div = |a: i128, b: i128| -(-a).div_euclid(b);
        let (k0, k1) = if d == 0 {
            if lo <= x && x <= hi {
                (0, n as i128 - 1)
            } else {
                (1, 0)
            }
        } else if d > 0 {
            (ceil_div(lo - x, d), (hi - x).div_euclid(d))
        } else {
            (ceil_div(x - hi, -d), (x - lo).div_euclid(-d))
        };
        let (k0, k1) = (k0.max(0), k1.min(n as i128 - 1));
        if k0 > k1 {
            (1, 0)
        } else {
            (k0 as i64, k1 as i64)
        }
    }
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let extremes = [i64::MIN, i64::MIN / 2, -1, 0, 1, i64::MAX / 2, i64::MAX];
    for case in 0..200_000u32 {
        let pick = |r: u64, bits: u32| {
            if r % 8 == 0 {
                extremes[(r >> 3) as usize % extremes.len()]
            } else {
                (r as i64) >> (64 - bits)
            }
        };
        // Mostly warp-like magnitudes (coordinates ~2^44, steps ~2^33), some anything.
        let wide = case % 5 == 0;
        let (cb, db) = if wide { (64, 64) } else { (46, 35) };
        let x = pick(next(), cb);
        let d = pick(next(), db);
        let (a, b) = (pick(next(), cb), pick(next(), cb));
        let (lo, hi) = (a.min(b), a.max(b));
        let n = (next() % 700) as i64;
        assert_eq!(
            fixed_interval(x, d, lo, hi, n),
            by_division(x, d, lo, hi, n),
            "x {x}, d {d}, lo {lo}, hi {hi}, n {n}"
        );
        // Exactly on a boundary.
        let k = (next() % 700) as i64;
        if let Some(at) = d.checked_mul(k).and_then(|v| v.checked_add(x)) {
            for (lo, hi) in [(at, at), (at, i64::MAX), (i64::MIN, at)] {
                assert_eq!(
                    fixed_interval(x, d, lo, hi, n),
                    by_division(x, d, lo, hi, n),
                    "boundary: x {x}, d {d}, lo {lo}, hi {hi}, n {n}"
                );
            }
        }
    }
}
