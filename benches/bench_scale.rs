//! The scale filter (spec §5.2, §8) and the fuser (spec §5.4) at the paper workload.
//!
//! `cargo bench -p ardet-benches --bench bench_scale -- --warm-up-time 1 --measurement-time 3`
//!
//! - group `scale`: one frame (640x480, fx = fy = 500) of 10 detection boxes of 60–260 px
//!   spread over the image, with 300 and with 1,000 world points (90 % in front of the camera
//!   at 0.5–6 m, projecting anywhere in the image; 10 % behind it), camera at a non-trivial
//!   pose. Each iteration is one `ScaleFilter::assess` call: the projection of every point and
//!   the 10 boxes' selection, median, Eq. 1 and Eq. 2. Goal (issue 3): ≤ 10 µs for 10 boxes
//!   and 1,000 points.
//! - group `fuse`: one frame's 10 detections through each fuser.

use std::hint::black_box;

use ardet_benches::workloads::scale;
use ardet_core::{
    ArFrame, Detection, Factors, Fuser, Gravity, ScaleAssessment, ScaleContext, ScaleFilter,
    UprightView,
};
use ardet_fuse::{MapBoostFuser, PaperFuser, WeightedFuser};
use ardet_scale::PaperScaleFilter;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

fn bench_scale(c: &mut Criterion) {
    let mut group = c.benchmark_group("scale");
    for n_points in [300usize, 1000] {
        let (world, dets) = scale::frame(n_points);
        let frame = ArFrame::new(scale::intrinsics(), scale::pose(), Gravity::arcore_world())
            .with_points(&world);
        let upright = UprightView::identity(&frame);
        let ctx = ScaleContext::new(&frame, &upright);
        let mut filter = PaperScaleFilter::default();
        let mut out: Vec<ScaleAssessment> = Vec::with_capacity(dets.len());
        // Warm-up run: buffers reach their size; also checks the workload is meaningful.
        filter
            .assess(&ctx, &dets, &mut out)
            .expect("shipped DB covers all labels");
        let measured = out.iter().filter(|a| a.geometry.is_some()).count();
        assert!(measured >= 8, "only {measured} of 10 boxes have geometry");
        group.throughput(Throughput::Elements(dets.len() as u64));
        group.bench_with_input(
            BenchmarkId::new("10_boxes", format!("{n_points}_points")),
            &dets,
            |b, dets| {
                b.iter(|| {
                    out.clear();
                    filter
                        .assess(black_box(&ctx), black_box(dets), &mut out)
                        .expect("shipped DB covers all labels");
                    black_box(&out);
                })
            },
        );
    }
    group.finish();
}

fn fuse_all(fuser: &impl Fuser, dets: &[Detection], factors: &[Factors]) -> f64 {
    dets.iter()
        .zip(factors)
        .map(|(d, f)| fuser.fuse(black_box(d), black_box(f)))
        .sum()
}

fn bench_fuse(c: &mut Criterion) {
    let (dets, factors) = scale::fuse_inputs();
    let mut group = c.benchmark_group("fuse");
    group.throughput(Throughput::Elements(dets.len() as u64));
    let weighted = WeightedFuser::new(0.5, 2.0).expect("valid exponents");
    let boost = MapBoostFuser::default();
    group.bench_function("paper/10_detections", |b| {
        b.iter(|| fuse_all(&PaperFuser, &dets, &factors))
    });
    group.bench_function("weighted/10_detections", |b| {
        b.iter(|| fuse_all(&weighted, &dets, &factors))
    });
    group.bench_function("map_boost/10_detections", |b| {
        b.iter(|| fuse_all(&boost, &dets, &factors))
    });
    group.finish();
}

criterion_group!(benches, bench_scale, bench_fuse);
criterion_main!(benches);
