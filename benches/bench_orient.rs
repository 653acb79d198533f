//! Orientation correction at the paper workload (spec §8): a 640x480 RGB frame warped into a
//! 300x300 detector input in one pass, the upright view, and the roll from gravity.
//!
//! `cargo bench -p ardet-benches --bench bench_orient -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use ardet_benches::workloads::orient::{H, OUT, W, frame_pixels, intrinsics, ssd_spec, stretched};
use ardet_core::{ArFrame, Gravity, ImageView, Orientation};
use ardet_orient::{
    Canvas, GravityOrientation, Layout, Letterbox, LetterboxRounding, PixelRect, Placement, Warper,
    roll_from_gravity, upright_view,
};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Isometry3, Vector3};

fn bench_orient(c: &mut Criterion) {
    let pixels = frame_pixels();
    let image = ImageView::rgb8(&pixels, W, H).expect("valid image");
    let k = intrinsics();
    let pose = Isometry3::identity();
    let mut warper = Warper::new();
    let mut tensor = vec![0.0f32; (3 * OUT * OUT) as usize];
    let mut rgb = vec![0u8; (3 * OUT * OUT) as usize];

    let mut group = c.benchmark_group("orient");
    group.throughput(Throughput::Elements((OUT * OUT) as u64));
    for roll_deg in [0.0f64, 30.0, 90.0] {
        let view = upright_view(&k, &pose, roll_deg.to_radians(), Canvas::Crop).expect("view");
        let a = stretched(&view);
        let full = PixelRect::full(OUT, OUT);
        let nchw = ssd_spec(Layout::Nchw);
        group.bench_function(
            BenchmarkId::new(
                "tensor_nchw_f32_crop_stretch",
                format!("roll_{roll_deg}deg"),
            ),
            |b| {
                b.iter(|| {
                    warper
                        .warp_into_tensor(&image, black_box(&a), full, &nchw, &mut tensor)
                        .expect("warp");
                    black_box(&tensor);
                })
            },
        );
        let nhwc = ssd_spec(Layout::Nhwc);
        group.bench_function(
            BenchmarkId::new(
                "tensor_nhwc_f32_crop_stretch",
                format!("roll_{roll_deg}deg"),
            ),
            |b| {
                b.iter(|| {
                    warper
                        .warp_into_tensor(&image, black_box(&a), full, &nhwc, &mut tensor)
                        .expect("warp");
                    black_box(&tensor);
                })
            },
        );
        group.bench_function(
            BenchmarkId::new("rgb8_crop_stretch", format!("roll_{roll_deg}deg")),
            |b| {
                b.iter(|| {
                    warper
                        .warp_into_rgb8(&image, black_box(&a), OUT, OUT, [0; 3], &mut rgb)
                        .expect("warp");
                    black_box(&rgb);
                })
            },
        );
    }
    // The pipeline's call: Expand canvas at 30°, letterboxed (corners and bars are pad).
    let view = upright_view(&k, &pose, 30f64.to_radians(), Canvas::Expand).expect("view");
    let nchw = ssd_spec(Layout::Nchw);
    group.bench_function(
        BenchmarkId::new("tensor_nchw_f32_expand_letterbox", "roll_30deg"),
        |b| {
            b.iter(|| {
                let lb: Letterbox = warper
                    .warp_upright_into_tensor(
                        &image,
                        black_box(&view),
                        &nchw,
                        Placement::Centered,
                        LetterboxRounding::Round,
                        &mut tensor,
                    )
                    .expect("warp");
                black_box((&tensor, lb));
            })
        },
    );

    group.throughput(Throughput::Elements(1));
    group.bench_function("upright_view_expand", |b| {
        b.iter(|| upright_view(&k, black_box(&pose), black_box(0.52), Canvas::Expand))
    });
    let g = Vector3::new(0.5, 0.8, 0.33);
    group.bench_function("roll_from_gravity", |b| {
        b.iter(|| roll_from_gravity(black_box(&g), black_box(10.0)))
    });
    let mut stage = GravityOrientation::default();
    let frame = ArFrame::new(k, pose, Gravity::InCamera(g));
    group.bench_function("gravity_orientation_upright", |b| {
        b.iter(|| stage.upright(black_box(&frame)).expect("upright"))
    });
    group.finish();
}

criterion_group!(benches, bench_orient);
criterion_main!(benches);
