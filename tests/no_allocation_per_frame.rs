//! The hot path allocates nothing per frame after warm-up (issue 3, item 8): the paper
//! pipeline with all stages on — orientation, the fused warp into a 300x300 tensor, the scale
//! filter, the semantic map and the fuser — run through `Pipeline::run_into` on a 30°-rolled
//! 640x480 frame, counted by a global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use ardet::core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ardet::core::{
    ArFrame, BBox, Category, Detection, FrameOutput, Gravity, ImageView, Intrinsics,
};
use ardet::paper::{PaperConfig, paper_pipeline};
use ardet_benches::PreprocessOnly;

/// Counts every allocation and reallocation made by this test binary.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_paper_pipeline_allocates_nothing_per_frame_after_warm_up() {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap();
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, -1.5, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -30f64.to_radians()),
    );
    let image: Vec<u8> = (0..640 * 480 * 3).map(|i| (i * 7 % 251) as u8).collect();
    // 10 clusters of 30 points in front of the camera; boxes around them in the upright frame.
    let centres: Vec<Point3<f64>> = (0..10)
        .map(|i| Point3::new(-1.0 + 0.22 * i as f64, 0.0, 2.5))
        .collect();
    let points: Vec<Point3<f64>> = centres
        .iter()
        .flat_map(|c| {
            (0..30).map(move |j| {
                let o = Vector3::new(
                    (j % 5) as f64 * 0.04 - 0.08,
                    (j / 5) as f64 * 0.06 - 0.15,
                    0.0,
                );
                pose * (c + o)
            })
        })
        .collect();
    let chair = Category::from_name("chair").unwrap();
    let mut detector = PreprocessOnly::new(300, Vec::new());
    let gravity = Gravity::InWorld(Vector3::new(0.0, 1.0, 0.0));
    let frame_at = |index| {
        ArFrame::new(k, pose, gravity)
            .with_points(&points)
            .with_image(ImageView::rgb8(&image, 640, 480).unwrap())
            .with_index(index)
    };
    // Boxes: each cluster projected into the upright view the pipeline will choose.
    let g = pose
        .rotation
        .inverse_transform_vector(&Vector3::new(0.0, 1.0, 0.0));
    let upright =
        ardet::orient::upright_view(&k, &pose, g.x.atan2(g.y), ardet::orient::Canvas::Expand)
            .unwrap();
    for (i, c) in centres.iter().enumerate() {
        let p = upright
            .intrinsics
            .project(&(upright.world_from_virtual.inverse() * (pose * c)))
            .unwrap();
        detector.boxes.push(Detection {
            bbox: BBox::new(p.x - 25.0, p.y - 40.0, p.x + 25.0, p.y + 40.0).unwrap(),
            label: chair,
            p_l: 0.4 + 0.05 * i as f64,
        });
    }
    let mut pipeline = paper_pipeline(detector, PaperConfig::default()).unwrap();
    let mut output = FrameOutput::default();
    // Warm-up: buffers reach their size, the map creates its superpoints.
    for index in 0..3 {
        pipeline.run_into(&frame_at(index), &mut output).unwrap();
    }
    assert_eq!(output.detections.len(), 10);
    assert!(
        output.detections.iter().all(|d| d.geometry.is_some()),
        "every box must hold points, or the scale filter and map are not exercised"
    );
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for index in 3..20 {
        pipeline.run_into(&frame_at(index), &mut output).unwrap();
    }
    let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(allocations, 0, "{allocations} allocations in 17 frames");
}
