//! COCO bbox evaluation (spec §7) of a 2,000-image synthetic set.
//!
//! `cargo bench -p ardet-benches --bench bench_eval -- --warm-up-time 1 --measurement-time 3`
//!
//! The set has the statistics of `tests/reference/coco_speed.py write` (which times
//! pycocotools and faster-coco-eval on its files): 80 COCO categories, 0–15 GT per image
//! (small, medium and large, 3 % crowds), 0–2 jittered detections per GT and 20–60 false
//! positives per image (150 on 5 % of the images), scores to 3 decimals (ties).
//!
//! - group `coco_eval`, `evaluate/2000`: one `ardet_eval::evaluate` call (evaluate +
//!   accumulate + summarize, rayon over categories); throughput in detections.
//! - group `coco_eval`, `parse/2000`: parsing the two JSON documents (`ardet eval` does both).

use std::hint::black_box;

use ardet_eval::{
    CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances, evaluate,
    results_from_json_str, results_to_json_string,
};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

/// xorshift64*: a deterministic workload.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

fn synthetic_set(n_images: usize) -> (CocoInstances, Vec<CocoDetection>) {
    let mut rng = Rng(0x00c0_ffee_1234_5678);
    let categories = CocoCategory::coco80();
    let cat_ids: Vec<i64> = categories.iter().map(|c| c.id).collect();
    let sizes = [12.0, 48.0, 160.0];
    let mut images = Vec::with_capacity(n_images);
    let mut annotations = Vec::new();
    let mut dets = Vec::new();
    let mut ann_id = 1;
    for img in 1..=n_images as i64 {
        images.push(CocoImage {
            id: img,
            width: Some(640),
            height: Some(480),
            file_name: None,
        });
        for _ in 0..rng.below(16) {
            let cat = cat_ids[rng.below(cat_ids.len())];
            let size = sizes[rng.below(3)];
            let (w, h) = (size * rng.range(0.5, 1.6), size * rng.range(0.5, 1.6));
            let (x, y) = (rng.range(0.0, 600.0), rng.range(0.0, 440.0));
            annotations.push(CocoAnnotation {
                id: ann_id,
                image_id: img,
                category_id: cat,
                bbox: [round2(x), round2(y), round2(w), round2(h)],
                area: round2(w * h),
                iscrowd: rng.unit() < 0.03,
            });
            ann_id += 1;
            for _ in 0..rng.below(3) {
                let j = [
                    rng.range(-0.15, 0.15),
                    rng.range(-0.15, 0.15),
                    rng.range(-0.15, 0.15),
                    rng.range(-0.15, 0.15),
                ];
                dets.push(CocoDetection {
                    image_id: img,
                    category_id: cat,
                    bbox: [
                        round2(x + j[0] * w),
                        round2(y + j[1] * h),
                        round2(w * (1.0 + j[2])),
                        round2(h * (1.0 + j[3])),
                    ],
                    score: (rng.unit() * 1000.0).round() / 1000.0,
                });
            }
        }
        let n_fp = if rng.unit() > 0.05 {
            20 + rng.below(40)
        } else {
            150
        };
        for _ in 0..n_fp {
            let size = sizes[rng.below(3)];
            dets.push(CocoDetection {
                image_id: img,
                category_id: cat_ids[rng.below(cat_ids.len())],
                bbox: [
                    round2(rng.range(0.0, 600.0)),
                    round2(rng.range(0.0, 440.0)),
                    round2(size * rng.range(0.5, 1.6)),
                    round2(size * rng.range(0.5, 1.6)),
                ],
                score: (rng.unit() * 600.0).round() / 1000.0,
            });
        }
    }
    (
        CocoInstances {
            images,
            annotations,
            categories,
        },
        dets,
    )
}

fn bench_eval(c: &mut Criterion) {
    let n = 2000;
    let (gt, dets) = synthetic_set(n);
    let gt_json = gt.to_json_string();
    let dt_json = results_to_json_string(&dets);
    let mut group = c.benchmark_group("coco_eval");
    group.sample_size(10);
    group.throughput(Throughput::Elements(dets.len() as u64));
    group.bench_with_input(
        BenchmarkId::new("evaluate", n),
        &(gt, dets),
        |b, (gt, dets)| {
            b.iter(|| {
                evaluate(black_box(gt), black_box(dets))
                    .map(|e| e.summary())
                    .expect("valid set")
            });
        },
    );
    group.bench_with_input(
        BenchmarkId::new("parse", n),
        &(gt_json, dt_json),
        |b, (g, d)| {
            b.iter(|| {
                let gt = CocoInstances::from_json_str("gt", black_box(g)).expect("valid gt");
                let dt = results_from_json_str("dt", black_box(d)).expect("valid dt");
                (gt.annotations.len(), dt.len())
            });
        },
    );
    group.finish();
}

criterion_group!(benches, bench_eval);
criterion_main!(benches);
