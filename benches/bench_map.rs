//! The online semantic map (spec §5.3, §8): one frame of 10 detections against a map of 2,000
//! superpoints (the paper workload), and the per-detection cost from 1e3 to 1e6 superpoints at
//! constant spatial density (spec §8: it must stay flat).
//!
//! `cargo bench -p ardet-benches --bench bench_map -- --warm-up-time 1 --measurement-time 3`
//!
//! Workload: superpoints on a cubic lattice of 0.5 m pitch (one per 0.125 m³), built through
//! `observe_frame` itself with the chair range of spec §5.2's example (minScale 0.35 m,
//! maxScale 1.3 m: ~70 superpoints in each `S_in`). Queries are jittered lattice points, each
//! seen from about 2 m along +z: every query lands within minScale of a superpoint and comes
//! within a few degrees of its view at the same scale, so the map keeps its size and shape while
//! the benchmark runs (scores grow, nothing is appended). `per_detection` moves the queries by a random walk of 0.5 m steps within
//! the same 2 m block in the middle of the map at every size, as a handheld camera's detections
//! stay near each other: the same queries against a bigger map, which is what "the per-query
//! cost does not grow with the map" claims. `per_detection_scattered` draws them independently
//! over the whole map instead, so at 1e6 superpoints (~180 MB) it measures DRAM latency more
//! than the index.

use std::hint::black_box;

use ardet_benches::workloads::Rng;
use ardet_benches::workloads::map::{
    CAMERA_OFFSET, Queries, frame_camera, lattice_map, observation, paper_frames,
};
use ardet_core::{MapContext, MapObservation};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Point3, Vector3};

fn bench_map(c: &mut Criterion) {
    let mut group = c.benchmark_group("map");

    // The paper workload: one frame of 10 detections, 2,000 superpoints.
    let (mut map, frames) = paper_frames(1024);
    let mut p_map = Vec::with_capacity(10);
    let mut k = 0;
    group.throughput(Throughput::Elements(10));
    group.bench_function("frame_10_detections_2000_superpoints", |b| {
        b.iter(|| {
            let frame = &frames[k % frames.len()];
            k += 1;
            p_map.clear();
            // All ten seen from the first one's camera.
            let camera = frame_camera(frame);
            map.observe_frame(&MapContext::new(0, camera), black_box(frame), &mut p_map)
                .expect("valid frame");
            black_box(&p_map);
        })
    });

    // Per-detection cost against the size of the map, at constant density.
    group.throughput(Throughput::Elements(1));
    for (n, (name, pattern)) in [1_000, 10_000, 100_000, 1_000_000]
        .into_iter()
        .flat_map(|n| {
            [
                (n, ("per_detection", Queries::Walk)),
                (n, ("per_detection_scattered", Queries::Scattered)),
            ]
        })
    {
        let (mut map, queries) = lattice_map(n, 4096, pattern);
        let observations: Vec<[MapObservation; 1]> =
            queries.iter().map(|&q| [observation(q, 0.7)]).collect();
        // Cameras 2 m behind each query, moved sideways by up to 0.2 m: views a few degrees off
        // the stored ones (the angles are computed, none reaches 45°, nothing is appended).
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let cameras: Vec<Point3<f64>> = queries
            .iter()
            .map(|&q| {
                let side = Vector3::new(rng.unit() - 0.5, rng.unit() - 0.5, 0.0) * 0.4;
                q + CAMERA_OFFSET + side
            })
            .collect();
        let mut k = 0;
        group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
            b.iter(|| {
                let i = k % queries.len();
                k += 1;
                p_map.clear();
                map.observe_frame(
                    &MapContext::new(0, cameras[i]),
                    black_box(&observations[i]),
                    &mut p_map,
                )
                .expect("valid observation");
                black_box(&p_map);
            })
        });
        assert_eq!(map.len(), n, "the benchmark must not grow the map");
    }
    group.finish();
}

criterion_group!(benches, bench_map);
criterion_main!(benches);
