//! The whole per-frame cost of the paper's pipeline except the DNN itself (spec §8): the
//! orientation stage, the fused warp of a 640x480 RGB frame into a 300x300 detector tensor, the
//! scale filter on 10 detections and 300 points, the semantic map with 2,000 superpoints, and
//! the fuser — at the paper's workload, on a frame rolled by 30°.
//!
//! `cargo bench -p ardet-benches --bench bench_pipeline -- --warm-up-time 1 --measurement-time 3`
//! then `bash scripts/check-budget` compares the means with `benches/budget.toml`.

use std::hint::black_box;

use ardet::orient::upright_view;
use ardet::paper::{PaperConfig, paper_pipeline};
use ardet_benches::PreprocessOnly;
use ardet_core::{
    ArFrame, BBox, Category, Detection, FrameOutput, Geometry, Gravity, ImageView, Intrinsics,
    MapContext, MapObservation,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const ROLL_RAD: f64 = 30.0 * std::f64::consts::PI / 180.0;

/// xorshift64*.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn bench_pipeline(c: &mut Criterion) {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).expect("valid intrinsics");
    // A camera rolled by 30° about its optical axis, 1.5 m above the floor, looking along +z.
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, -1.5, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -ROLL_RAD),
    );
    let gravity = Gravity::InWorld(Vector3::new(0.0, 1.0, 0.0)); // world y down in this bench
    let image: Vec<u8> = (0..640 * 480 * 3).map(|i| (i * 7 % 251) as u8).collect();

    // 10 chair-sized clusters of 30 points each, 2–4 m away: 300 points.
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let centres: Vec<Point3<f64>> = (0..10)
        .map(|i| {
            Point3::new(
                -1.2 + 0.27 * i as f64,
                -0.2 + 0.04 * i as f64,
                2.0 + 0.2 * i as f64,
            )
        })
        .collect();
    let points_in_world: Vec<Point3<f64>> = centres
        .iter()
        .flat_map(|c| {
            (0..30)
                .map(|_| {
                    pose * (c + Vector3::new(0.5, 0.9, 0.5).component_mul(&Vector3::new(
                        rng.unit() - 0.5,
                        rng.unit() - 0.5,
                        rng.unit() - 0.5,
                    )))
                })
                .collect::<Vec<_>>()
        })
        .collect();

    // The detections: each cluster's box in the upright frame the pipeline will choose.
    let g_cam = pose
        .rotation
        .inverse_transform_vector(&Vector3::new(0.0, 1.0, 0.0));
    let upright = upright_view(
        &k,
        &pose,
        g_cam.x.atan2(g_cam.y),
        ardet::orient::Canvas::Expand,
    )
    .expect("upright view");
    let chair = Category::from_name("chair").expect("COCO has chairs");
    let boxes: Vec<Detection> = centres
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let p = upright
                .intrinsics
                .project(&(upright.world_from_virtual.inverse() * (pose * c)))
                .expect("in front");
            let half = 0.3 * upright.intrinsics.fx / c.z;
            Detection {
                bbox: BBox::new(p.x - half, p.y - 1.6 * half, p.x + half, p.y + 1.6 * half)
                    .expect("finite box"),
                label: chair,
                p_l: 0.3 + 0.05 * i as f64,
            }
        })
        .collect();

    let detector = PreprocessOnly::new(300, boxes);
    let mut pipeline = paper_pipeline(detector, PaperConfig::default()).expect("paper preset");

    // 2,000 superpoints elsewhere in the room (a 0.8 m lattice behind the camera), plus the
    // ones the benchmark frame itself creates on its first run.
    let mut p_map = Vec::new();
    let map = pipeline
        .map
        .as_mut()
        .expect("the paper preset runs the map");
    for i in 0..2000 {
        let loc = Point3::new(
            (i % 20) as f64 * 0.8 - 8.0,
            ((i / 20) % 10) as f64 * 0.8 - 4.0,
            -2.0 - (i / 200) as f64 * 0.8,
        );
        let observation = MapObservation {
            label: chair,
            p_l: 0.6,
            geometry: Some(Geometry {
                loc,
                distance_m: 2.0,
                size_m: [0.5, 0.9],
                n_points: 20,
            }),
        };
        map.observe_frame(
            &MapContext::new(0, loc + Vector3::new(0.0, 0.0, 2.0)),
            &[observation],
            &mut p_map,
        )
        .expect("valid observation");
    }

    let view = ImageView::rgb8(&image, 640, 480).expect("valid image");
    let frame = ArFrame::new(k, pose, gravity)
        .with_points(&points_in_world)
        .with_image(view);
    let mut output = FrameOutput::default();
    pipeline
        .run_into(&frame, &mut output)
        .expect("pipeline runs");
    assert_eq!(output.detections.len(), 10);
    assert!(
        output.detections.iter().all(|d| d.geometry.is_some()),
        "every box holds points"
    );
    assert!(pipeline.map.as_ref().is_some_and(|m| m.len() >= 2000));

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
