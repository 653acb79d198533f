//! The fused warp from the layouts phones deliver (spec §5.1.7), into RGB8, against packed
//! RGB8 from the same geometry: a 30° rotation about the image centre, scaled onto the whole
//! output (`dst = s·R(30°)·(p − c) + c_out`, `s = out / max(w, h)`).
//!
//! The frames are formulas `scripts/compare-yuv-opencv` reproduces in numpy, so that OpenCV's
//! `cvtColor` + `warpAffine` runs on identical input and geometry:
//! `Y(x, y) = (7x + 13y + (x·y mod 17)) mod 256`, `U(i, j) = (5i + 3j + 60) mod 256`,
//! `V(i, j) = (11i + 7j + 100) mod 256` (chroma sample `(i, j)`), RGB from the BT.601
//! video-range conversion of those.
//!
//! `cargo bench -p ardet-benches --bench bench_formats`

use std::hint::black_box;

use ardet_core::{ImageView, YuvColor};
use ardet_orient::Warper;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Affine2, Matrix3};

/// NV12 planes of the formula frame (tightly packed).
fn nv12(w: usize, h: usize) -> (Vec<u8>, Vec<u8>) {
    let y = (0..h)
        .flat_map(|r| (0..w).map(move |c| ((7 * c + 13 * r + (c * r) % 17) % 256) as u8))
        .collect();
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
    let uv = (0..ch)
        .flat_map(|j| {
            (0..cw).flat_map(move |i| {
                [
                    ((5 * i + 3 * j + 60) % 256) as u8,
                    ((11 * i + 7 * j + 100) % 256) as u8,
                ]
            })
        })
        .collect();
    (y, uv)
}

/// The geometry of the module docs.
fn geometry(w: u32, h: u32, out: u32) -> Affine2<f64> {
    let (s, t) = (out as f64 / w.max(h) as f64, 30f64.to_radians());
    let (cx, cy, co) = (w as f64 / 2.0, h as f64 / 2.0, out as f64 / 2.0);
    let (a, b) = (s * t.cos(), s * t.sin());
    Affine2::from_matrix_unchecked(Matrix3::new(
        a,
        -b,
        co - (a * cx - b * cy),
        b,
        a,
        co - (b * cx + a * cy),
        0.0,
        0.0,
        1.0,
    ))
}

fn bench_formats(c: &mut Criterion) {
    let mut group = c.benchmark_group("formats");
    let mut warper = Warper::new();
    for (w, h, out) in [(640u32, 480u32, 300u32), (1920, 1440, 640)] {
        let (y, uv) = nv12(w as usize, h as usize);
        let yuv = ImageView::nv12(
            &y,
            w as usize,
            &uv,
            2 * w.div_ceil(2) as usize,
            w,
            h,
            YuvColor::BT601_VIDEO,
        )
        .expect("valid frame");
        let mut converted = Vec::with_capacity(3 * (w * h) as usize);
        for r in 0..h {
            for col in 0..w {
                converted.extend(yuv.rgb_at(col, r));
            }
        }
        let bgra: Vec<u8> = converted
            .chunks(3)
            .flat_map(|p| [p[2], p[1], p[0], 255])
            .collect();
        let packed = ImageView::rgb8(&converted, w, h).expect("rgb");
        let bgra = ImageView::bgra8(&bgra, w, h, 4 * w as usize).expect("bgra");
        let a = geometry(w, h, out);
        let mut dst = vec![0u8; (3 * out * out) as usize];
        group.throughput(Throughput::Elements((out * out) as u64));
        let size = format!("{w}x{h}_to_{out}");
        for (name, image) in [("rgb8", &packed), ("nv12", &yuv), ("bgra8", &bgra)] {
            group.bench_function(BenchmarkId::new(format!("{name}_to_rgb8"), &size), |b| {
                b.iter(|| {
                    warper
                        .warp_into_rgb8(image, black_box(&a), out, out, [0; 3], &mut dst)
                        .expect("warp");
                    black_box(&dst);
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_formats);
criterion_main!(benches);
