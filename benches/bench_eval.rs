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

use ardet_benches::workloads::eval::synthetic_set;
use ardet_eval::{CocoInstances, evaluate, results_from_json_str, results_to_json_string};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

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
