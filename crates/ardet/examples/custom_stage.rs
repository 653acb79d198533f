//! A consumer writes their own `ScaleFilter` — a minimum-box-area rule — and plugs it into a
//! `Pipeline` with `()` for the orientation, map and fuser stages, then runs it on a
//! hand-built frame.
//!
//! Run with `cargo run -p ardet --example custom_stage`.

use ardet::core::nalgebra::{Isometry3, Point3};
use ardet::core::{
    ArFrame, BBox, Category, DetectContext, Detection, Detector, Gravity, Intrinsics, Pipeline,
    ScaleAssessment, ScaleContext, ScaleFilter,
};

/// Penalises boxes smaller than `min_area_px` square pixels: tiny boxes of big categories are
/// usually false positives.
struct MinBoxArea {
    min_area_px: f64,
    penalty: f64,
}

impl ScaleFilter for MinBoxArea {
    fn assess(
        &mut self,
        _ctx: &ScaleContext<'_, '_>,
        detections: &[Detection],
        out: &mut Vec<ScaleAssessment>,
    ) -> ardet::core::Result<()> {
        out.extend(detections.iter().map(|d| ScaleAssessment {
            p_scale: if d.bbox.area() < self.min_area_px {
                self.penalty
            } else {
                1.0
            },
            geometry: None,
        }));
        Ok(())
    }
}

/// Stands in for a real DNN: the same two detections on every frame.
struct Canned(Vec<Detection>);

impl Detector for Canned {
    fn detect(
        &mut self,
        _ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet::core::Result<()> {
        out.extend_from_slice(&self.0);
        Ok(())
    }
}

fn main() -> anyhow::Result<()> {
    let intrinsics = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
    let points = [Point3::new(0.0, 0.0, 2.0), Point3::new(0.1, 0.2, 2.1)];
    let frame = ArFrame::new(intrinsics, Isometry3::identity(), Gravity::arcore_world())
        .with_points(&points);

    let detector = Canned(vec![
        Detection {
            bbox: BBox::new(100.0, 80.0, 300.0, 400.0)?,
            label: Category::from_name("chair")?,
            p_l: 0.7,
        },
        Detection {
            bbox: BBox::new(400.0, 200.0, 420.0, 215.0)?,
            label: Category::from_name("couch")?,
            p_l: 0.6,
        },
    ]);
    // `()` is the no-op for orientation, map and fuser: the fuser `()` returns p = p_l, so use
    // a product fuser to see the filter act.
    let mut pipeline = Pipeline::new()
        .with_detector(detector)
        .with_scale_filter(MinBoxArea {
            min_area_px: 1000.0,
            penalty: 0.5,
        })
        .with_fuser(Product);

    let output = pipeline.run(&frame)?;
    for d in &output.detections {
        println!(
            "{:<8} p_l={:.2} p_scale={:.2} p={:.2}",
            d.label.name(),
            d.p_l,
            d.p_scale,
            d.p
        );
    }
    assert_eq!(output.detections[0].p_scale, 1.0);
    assert_eq!(output.detections[1].p_scale, 0.5);
    Ok(())
}

/// `p = p_l · p_scale · p_map`.
struct Product;

impl ardet::core::Fuser for Product {
    fn fuse(&self, _detection: &Detection, factors: &ardet::core::Factors) -> f64 {
        factors.p_l * factors.p_scale * factors.p_map
    }
}
