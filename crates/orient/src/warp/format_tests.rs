//! The layouts other than RGB8: each must equal the RGB8 warp of the same frame converted
//! first ([`ImageView::rgb_at`]), bit for bit, into every sink and at every strides.

use super::*;
use crate::{Canvas, letterbox, upright_view};
use ardet_core::{Intrinsics, Plane, YuvColor};
use nalgebra::Isometry3;

/// Deterministic bytes: a smooth ramp plus a hash, so both flat areas and edges occur.
fn bytes(n: usize, seed: u64) -> Vec<u8> {
    (0..n as u64)
        .map(|i| {
            let h = ardet_core::hash::mix64(i ^ (seed << 40));
            ((i * 3 / 7) as u8).wrapping_add((h % 48) as u8)
        })
        .collect()
}

/// The frame converted to packed RGB8 pixel by pixel.
fn converted(src: &ImageView<'_>) -> Vec<u8> {
    let mut out = Vec::new();
    for y in 0..src.height() {
        for x in 0..src.width() {
            out.extend(src.rgb_at(x, y));
        }
    }
    out
}

/// Warps of `src` (an upright view at 30°, a downscale, an upscale with pad) into RGB8 and
/// into an NCHW BGR tensor, each equal to those of its RGB8 conversion.
fn assert_equals_converted(src: &ImageView<'_>, what: &str) {
    let (w, h) = (src.width(), src.height());
    let rgb = converted(src);
    let reference = ImageView::rgb8(&rgb, w, h).unwrap();
    let k = Intrinsics::new(
        0.9 * w as f64,
        0.9 * w as f64,
        w as f64 / 2.0,
        h as f64 / 2.0,
        w,
        h,
    )
    .unwrap();
    let upright = upright_view(&k, &Isometry3::identity(), 0.52, Canvas::Expand).unwrap();
    let affines = [
        upright.upright_from_original,
        Affine2::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.37, 0.0, 0.0, 0.0, 0.41, 0.0, 0.0, 0.0, 1.0,
        )),
        Affine2::from_matrix_unchecked(nalgebra::Matrix3::new(
            1.7, -0.4, 3.0, 0.3, 1.9, -2.0, 0.0, 0.0, 1.0,
        )),
    ];
    let mut warper = Warper::new();
    for (n, a) in affines.iter().enumerate() {
        let (ow, oh) = (w + 5, h + 3);
        let mut got = vec![0u8; (3 * ow * oh) as usize];
        let mut want = got.clone();
        warper
            .warp_into_rgb8(src, a, ow, oh, [1, 2, 3], &mut got)
            .unwrap();
        warper
            .warp_into_rgb8(&reference, a, ow, oh, [1, 2, 3], &mut want)
            .unwrap();
        assert!(got == want, "{what}: RGB8 warp {n} differs");
    }
    let spec = TensorSpec::yolox(32);
    let lb = letterbox(
        w,
        h,
        &spec,
        crate::Placement::Centered,
        crate::LetterboxRounding::Round,
    );
    let tensor_from_original = lb.tensor_from_src * upright.upright_from_original;
    let mut got = vec![0f32; 3 * 32 * 32];
    let mut want = got.clone();
    warper
        .warp_into_tensor(src, &tensor_from_original, lb.content, &spec, &mut got)
        .unwrap();
    warper
        .warp_into_tensor(
            &reference,
            &tensor_from_original,
            lb.content,
            &spec,
            &mut want,
        )
        .unwrap();
    assert!(
        got.iter()
            .zip(&want)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "{what}: tensor differs"
    );
}

#[test]
fn packed_rgba_and_bgra_equal_rgb8() {
    for (w, h) in [(1u32, 1u32), (2, 3), (17, 9), (40, 31)] {
        let stride = 4 * w as usize + 5;
        let data = bytes(stride * h as usize, 7);
        let rgba = ImageView::rgba8(&data, w, h, stride).unwrap();
        let bgra = ImageView::bgra8(&data, w, h, stride).unwrap();
        assert_equals_converted(&rgba, &format!("rgba {w}x{h}"));
        assert_equals_converted(&bgra, &format!("bgra {w}x{h}"));
        assert_eq!(rgba.rgb_at(0, 0), [data[0], data[1], data[2]]);
        assert_eq!(bgra.rgb_at(0, 0), [data[2], data[1], data[0]]);
    }
}

#[test]
fn yuv_layouts_equal_their_conversion() {
    let colors = [
        YuvColor::BT601_VIDEO,
        YuvColor::BT601_FULL,
        YuvColor::BT709_VIDEO,
        YuvColor::BT709_FULL,
    ];
    for (n, (w, h)) in [(1u32, 1u32), (2, 2), (5, 3), (16, 9), (33, 20)]
        .into_iter()
        .enumerate()
    {
        let color = colors[n % colors.len()];
        let (cw, ch) = (w.div_ceil(2) as usize, h.div_ceil(2) as usize);
        let y_stride = w as usize + 3;
        let y = bytes(y_stride * h as usize, 1);
        // Interleaved chroma with padding at the end of each row.
        let uv_stride = 2 * cw + 4;
        let uv = bytes(uv_stride * ch, 2);
        let nv12 = ImageView::nv12(&y, y_stride, &uv, uv_stride, w, h, color).unwrap();
        assert_equals_converted(&nv12, &format!("nv12 {w}x{h}"));
        let nv21 = ImageView::nv21(&y, y_stride, &uv, uv_stride, w, h, color).unwrap();
        assert_equals_converted(&nv21, &format!("nv21 {w}x{h}"));
        // NV12 and NV21 of one buffer swap U and V.
        assert_eq!(
            nv21.rgb_at(0, 0),
            color.to_rgb(y[0], uv[1], uv[0]),
            "nv21 reads V first"
        );
        let (u, v) = (bytes(cw * ch + 2, 3), bytes(cw * ch + 1, 4));
        let i420 = ImageView::i420(&y, y_stride, &u, cw, &v, cw, w, h, color).unwrap();
        assert_equals_converted(&i420, &format!("i420 {w}x{h}"));
        // YUV_420_888 with a pixel stride of 3 (no phone does this; the strides are general).
        let wide = bytes(3 * cw * ch + 8, 5);
        let general = ImageView::yuv_420_888(
            Plane::new(&y, y_stride, 1),
            Plane::new(&wide, 3 * cw, 3),
            Plane::new(&wide[2..], 3 * cw, 3),
            w,
            h,
            color,
        )
        .unwrap();
        assert_equals_converted(&general, &format!("yuv_420_888 {w}x{h}"));
    }
}

/// Runs `row(geometry, plan, portable, vector)` on every row of a 40x30 output of `src` under
/// four maps (rotations and scales about the centre) and asserts the two RGB8 rows equal:
/// `row` fills `portable` with the portable tap loop and `vector` with a vector kernel.
#[cfg(target_arch = "x86_64")]
fn assert_kernel_equals_portable(
    src: &ImageView<'_>,
    row: impl Fn(&super::plan::Geometry<'_>, &super::plan::RowPlan, &mut [u8], &mut [u8]),
) {
    use super::plan::Geometry;
    use crate::PixelRect;
    let (cx, cy) = (src.width() as f64 / 2.0, src.height() as f64 / 2.0);
    let (ow, oh) = (40usize, 30usize);
    for (angle, scale) in [(0.0f64, 1.0f64), (0.52, 0.7), (1.9, 1.6), (-0.8, 0.45)] {
        let (s, c) = angle.sin_cos();
        let a = Affine2::from_matrix_unchecked(nalgebra::Matrix3::new(
            scale * c,
            -scale * s,
            20.0 - scale * (c * cx - s * cy),
            scale * s,
            scale * c,
            15.0 - scale * (s * cx + c * cy),
            0.0,
            0.0,
            1.0,
        ));
        let geometry = Geometry::new(src, &a).unwrap();
        for j in 0..oh {
            let Some(plan) = geometry.plan_row(j, PixelRect::full(ow as u32, oh as u32)) else {
                continue;
            };
            let (mut portable, mut vector) = (vec![0u8; 3 * ow], vec![0u8; 3 * ow]);
            row(&geometry, &plan, &mut portable, &mut vector);
            assert_eq!(
                portable,
                vector,
                "{:?} row {j}, angle {angle}",
                src.format()
            );
        }
    }
}

/// The SSE2 YUV kernel equals the portable tap loop on every column of every row.
#[cfg(target_arch = "x86_64")]
#[test]
fn yuv_sse2_kernel_equals_the_portable_loop() {
    use super::sink::Rgb8;
    use super::taps::SourceTaps;
    let (w, h) = (37u32, 23u32);
    let (cw, ch) = (w.div_ceil(2) as usize, h.div_ceil(2) as usize);
    let y = bytes(w as usize * h as usize, 8);
    let uv = bytes(2 * cw * ch, 9);
    for color in [YuvColor::BT601_VIDEO, YuvColor::BT709_FULL] {
        let src = ImageView::nv12(&y, w as usize, &uv, 2 * cw, w, h, color).unwrap();
        let SourceTaps::Yuv(taps) = SourceTaps::of(src.pixels()) else {
            panic!("a YUV source");
        };
        assert_kernel_equals_portable(&src, |geometry, plan, portable, vector| {
            let valid = plan.valid.clone();
            let sink = |row| Rgb8 { row, pad: [0; 3] };
            geometry.fill_with(&taps, plan, valid.clone(), &mut sink(portable));
            // SAFETY: SSE2 is part of the x86_64 baseline.
            unsafe { geometry.fill_yuv_sse2(&taps, plan, valid, &mut sink(vector)) };
        });
    }
}

/// The SSE2 kernel of 4-byte packed pixels equals the portable tap loop, RGBA and BGRA, on
/// every column of every row (including the image's last column and row).
#[cfg(target_arch = "x86_64")]
#[test]
fn packed4_sse2_kernel_equals_the_portable_loop() {
    use super::sink::Rgb8;
    use super::taps::SourceTaps;
    let (w, h) = (29u32, 19u32);
    let data = bytes(4 * (w * h) as usize, 10);
    for src in [
        ImageView::rgba8(&data, w, h, 4 * w as usize).unwrap(),
        ImageView::bgra8(&data, w, h, 4 * w as usize).unwrap(),
    ] {
        let SourceTaps::Packed(taps) = SourceTaps::of(src.pixels()) else {
            panic!("a packed source");
        };
        assert_kernel_equals_portable(&src, |geometry, plan, portable, vector| {
            let valid = plan.valid.clone();
            let sink = |row| Rgb8 { row, pad: [0; 3] };
            geometry.fill_with(&taps, plan, valid.clone(), &mut sink(portable));
            // SAFETY: SSE2 is part of the x86_64 baseline.
            unsafe { geometry.fill_packed4_sse2(&taps, plan, valid, &mut sink(vector)) };
        });
    }
}
