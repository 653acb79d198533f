//! The ONNX detector per frame (preprocessing + inference + decoding + NMS) for each shared
//! model at 1 and 2 intra-op threads, on a real 500x370 photo; and the same with a 30° roll
//! corrected inside the warp (the general fused warp instead of the axis-aligned resize).
//! Compare with the Python figures in `../shared/models/README.md` (onnxruntime 1.31.1, one
//! thread: ~14 ms YOLOX-Nano, ~22 ms YOLO11n).
//!
//! `cargo bench -p ardet-benches --bench bench_detect -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::path::Path;

use ardet_core::{ImageView, Intrinsics};
use ardet_detect::OnnxDetector;
use ardet_orient::{Canvas, upright_view};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Isometry3;

const MODELS: [&str; 2] = ["yolox_nano_416", "yolo11n_int8_320"];

fn shared() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared"))
}

fn photo() -> (Vec<u8>, u32, u32) {
    let path = shared().join("images/jetson-inference_desk.jpg");
    let img = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    (img.into_raw(), w, h)
}

fn detector(model: &str, threads: usize) -> OnnxDetector {
    let path = shared().join(format!("models/{model}.onnx"));
    OnnxDetector::builder()
        .with_intra_threads(threads)
        .and_then(|b| b.commit_from_file(&path))
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn bench_detect(c: &mut Criterion) {
    let (pixels, w, h) = photo();
    let image = ImageView::rgb8(&pixels, w, h).expect("photo buffer");
    let mut group = c.benchmark_group("detect");
    group.throughput(Throughput::Elements(1));
    for model in MODELS {
        for threads in [1usize, 2] {
            let mut det = detector(model, threads);
            let mut out = Vec::with_capacity(16);
            group.bench_with_input(
                BenchmarkId::new(model, format!("{threads}t")),
                &(),
                |b, ()| {
                    b.iter(|| {
                        out.clear();
                        det.detect_image(black_box(&image), &mut out)
                            .expect("detect");
                        black_box(out.len())
                    })
                },
            );
        }
    }
    group.finish();

    let f = w.max(h) as f64;
    let k = Intrinsics::new(f, f, w as f64 / 2.0, h as f64 / 2.0, w, h).expect("intrinsics");
    let rolled = upright_view(
        &k,
        &Isometry3::identity(),
        30f64.to_radians(),
        Canvas::Expand,
    )
    .expect("upright view");
    let mut group = c.benchmark_group("detect_roll30");
    group.throughput(Throughput::Elements(1));
    for model in MODELS {
        let mut det = detector(model, 1);
        let mut out = Vec::with_capacity(16);
        group.bench_with_input(BenchmarkId::new(model, "1t"), &(), |b, ()| {
            b.iter(|| {
                out.clear();
                det.detect_in_view(black_box(&image), &rolled, &mut out)
                    .expect("detect");
                black_box(out.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_detect);
criterion_main!(benches);
