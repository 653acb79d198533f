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

use ardet_core::{Category, Geometry, MapContext, MapObservation, ScaleRange, ScaleTable};
use ardet_map::{MapConfig, OnlineSemanticMap};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Point3, Vector3};

const PITCH_M: f64 = 0.5;
/// Lattice steps between the walk and the lattice's faces: 3 · 0.5 m > maxScale 1.3 m.
const MARGIN: usize = 3;
const CAMERA_OFFSET: Vector3<f64> = Vector3::new(0.0, 0.0, -2.0);

fn chair() -> Category {
    Category::from_name("chair").expect("COCO has chairs")
}

fn config() -> MapConfig {
    let mut scales = ScaleTable::new();
    scales.insert(
        chair(),
        ScaleRange::new([0.35, 1.0], [0.6, 1.3]).expect("valid range"),
    );
    MapConfig::with_scales(scales)
}

fn observation(loc: Point3<f64>, p_l: f64) -> MapObservation {
    MapObservation {
        label: chair(),
        p_l,
        geometry: Some(Geometry {
            loc,
            distance_m: 2.0,
            size_m: [0.5, 0.9],
            n_points: 20,
        }),
    }
}

/// xorshift64*: deterministic query positions.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// How the queries move through the map.
#[derive(Clone, Copy)]
enum Queries {
    /// Independent positions anywhere in the map: the worst case for caches.
    Scattered,
    /// A random walk with 0.3 m steps, as a handheld camera's detections move: the locality a
    /// session has.
    Walk,
}

/// A map of `n` superpoints on the lattice (side `ceil(n^(1/3))`), and `count` query positions.
fn lattice_map(n: usize, count: usize, queries: Queries) -> (OnlineSemanticMap, Vec<Point3<f64>>) {
    let side = (n as f64).cbrt().ceil() as usize;
    let mut map = OnlineSemanticMap::new(config()).expect("valid config");
    let mut p_map = Vec::new();
    'build: for x in 0..side {
        for y in 0..side {
            for z in 0..side {
                if map.len() == n {
                    break 'build;
                }
                let loc = Point3::new(x as f64, y as f64, z as f64) * PITCH_M;
                p_map.clear();
                map.observe_frame(
                    &MapContext::new(0, loc + CAMERA_OFFSET),
                    &[observation(loc, 0.8)],
                    &mut p_map,
                )
                .expect("valid observation");
            }
        }
    }
    assert_eq!(map.len(), n);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    // The lattice index of the walk's current position.
    let full_planes = n / (side * side); // x planes filled completely
    assert!(
        full_planes > 2 * MARGIN + 1,
        "lattice too small for the walk"
    );
    let mut at = [full_planes / 2, side / 2, side / 2];
    let queries = (0..count)
        .map(|_| {
            let [x, y, z] = match queries {
                Queries::Scattered => {
                    let i = (rng.unit() * n as f64) as usize;
                    [i / (side * side), (i / side) % side, i % side]
                }
                Queries::Walk => {
                    // One lattice step (0.5 m) along a random axis, inside the same 4x4x4 block
                    // of sites (2 m wide) in the middle of the lattice at every map size: the
                    // same work and working set, so only the size of the map differs. The block
                    // is MARGIN steps (> maxScale) from the faces: every S_in is a full ball.
                    let axis = (rng.unit() * 3.0) as usize % 3;
                    let limit = if axis == 0 { full_planes } else { side };
                    let (lo, hi) = (limit / 2 - 2, limit / 2 + 1);
                    assert!(lo >= MARGIN && hi + MARGIN < limit, "lattice too small");
                    let up = rng.unit() < 0.5;
                    at[axis] = match (up, at[axis]) {
                        (true, a) if a < hi => a + 1,
                        (false, a) if a > lo => a - 1,
                        (_, a) if a < hi => a + 1,
                        (_, a) => a - 1,
                    };
                    at
                }
            };
            // Jittered by < 0.15 m per axis: always within minScale of that superpoint.
            let jitter = Vector3::new(rng.unit(), rng.unit(), rng.unit()).map(|u| 0.3 * u - 0.15);
            Point3::new(x as f64, y as f64, z as f64) * PITCH_M + jitter
        })
        .collect();
    (map, queries)
}

fn bench_map(c: &mut Criterion) {
    let mut group = c.benchmark_group("map");

    // The paper workload: one frame of 10 detections, 2,000 superpoints.
    let (mut map, queries) = lattice_map(2_000, 10 * 1024, Queries::Walk);
    let frames: Vec<Vec<MapObservation>> = queries
        .chunks(10)
        .map(|q| {
            q.iter()
                .enumerate()
                .map(|(j, &loc)| observation(loc, 0.9 - 0.05 * j as f64))
                .collect()
        })
        .collect();
    let mut p_map = Vec::with_capacity(10);
    let mut k = 0;
    group.throughput(Throughput::Elements(10));
    group.bench_function("frame_10_detections_2000_superpoints", |b| {
        b.iter(|| {
            let frame = &frames[k % frames.len()];
            k += 1;
            p_map.clear();
            // All ten seen from the first one's camera.
            let camera = frame[0].geometry.map_or(Point3::origin(), |g| g.loc) + CAMERA_OFFSET;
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
