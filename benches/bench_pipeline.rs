//! The whole per-frame cost of the paper's pipeline except the DNN itself (spec §8): the
//! orientation stage, the fused warp of a 640x480 RGB frame into a 300x300 detector tensor, the
//! scale filter on 10 detections and 300 points, the semantic map with 2,000 superpoints, and
//! the fuser — at the paper's workload, on a frame rolled by 30°.
//!
//! `cargo bench -p ardet-benches --bench bench_pipeline -- --warm-up-time 1 --measurement-time 3`
//! then `bash scripts/check-budget` compares the means with `benches/budget.toml`.

use std::hint::black_box;

use ardet_benches::workloads::pipeline;
use ardet_core::FrameOutput;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn bench_pipeline(c: &mut Criterion) {
    let inputs = pipeline::inputs();
    let frame = inputs.frame();
    let mut output = FrameOutput::default();
    let mut pipeline = inputs.warm_pipeline(&mut output);

    let mut group = c.benchmark_group("pipeline");
    group.throughput(Throughput::Elements(1));
    group.bench_function("paper_workload_without_dnn", |b| {
        b.iter(|| {
            pipeline
                .run_into(black_box(&frame), &mut output)
                .expect("pipeline runs");
            black_box(&output);
        })
    });
    group.finish();
}

criterion_group!(benches, bench_pipeline);
criterion_main!(benches);
