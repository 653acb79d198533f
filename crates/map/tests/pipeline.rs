//! The map as stage 4 of `ardet_core::Pipeline`: generic and boxed, one `p_map` per detection.

mod common;

use ardet_core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use ardet_core::{
    ArFrame, BBox, DetectContext, Detection, Detector, Factors, Fuser, Geometry, Gravity,
    Intrinsics, Pipeline, Result, ScaleAssessment, ScaleContext, ScaleFilter,
};
use common::*;

/// A chair box and a cup box every frame.
struct TwoBoxes;
impl Detector for TwoBoxes {
    fn detect(&mut self, _: &DetectContext<'_, '_>, out: &mut Vec<Detection>) -> Result<()> {
        out.push(Detection {
            bbox: BBox::new(100.0, 100.0, 200.0, 200.0)?,
            label: category(0),
            p_l: 0.8,
        });
        out.push(Detection {
            bbox: BBox::new(300.0, 100.0, 320.0, 120.0)?,
            label: category(2),
            p_l: 0.6,
        });
        Ok(())
    }
}

/// The chair is at a fixed world location; the cup has no geometry.
struct KnownLoc;
impl ScaleFilter for KnownLoc {
    fn assess(
        &mut self,
        ctx: &ScaleContext<'_, '_>,
        detections: &[Detection],
        out: &mut Vec<ScaleAssessment>,
    ) -> Result<()> {
        let loc = Point3::new(0.0, 0.0, 2.0);
        for (i, _) in detections.iter().enumerate() {
            out.push(ScaleAssessment {
                p_scale: 1.0,
                geometry: (i == 0).then(|| Geometry {
                    loc,
                    distance_m: (loc - ctx.frame.camera_center()).norm(),
                    size_m: [0.5, 0.9],
                    n_points: 10,
                }),
            });
        }
        Ok(())
    }
}

struct Product;
impl Fuser for Product {
    fn fuse(&self, _: &Detection, f: &Factors) -> f64 {
        f.p_scale * f.p_map * f.p_l
    }
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

#[test]
fn map_runs_as_a_pipeline_stage_generic_and_boxed() {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap();
    // Frame 0 from the origin looking +z; frame 1 from (2, 0, 2) looking −x (90° away).
    let look_x = UnitQuaternion::from_axis_angle(
        &ardet_core::nalgebra::Vector3::y_axis(),
        -std::f64::consts::FRAC_PI_2,
    );
    let poses = [
        Isometry3::identity(),
        Isometry3::from_parts(Translation3::new(2.0, 0.0, 2.0), look_x),
    ];
    let mut generic = Pipeline::new()
        .with_detector(TwoBoxes)
        .with_scale_filter(KnownLoc)
        .with_map(new_map(2.0))
        .with_fuser(Product);
    let mut boxed = Pipeline::new()
        .with_detector(TwoBoxes)
        .with_scale_filter(KnownLoc)
        .with_map(new_map(2.0))
        .with_fuser(Product)
        .boxed();
    let mut p_maps = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        let frame = ArFrame::new(k, *pose, Gravity::arcore_world()).with_index(i as u64);
        let a = generic.run(&frame).unwrap();
        let b = boxed.run(&frame).unwrap();
        assert_eq!(a.detections, b.detections);
        assert_eq!(a.detections.len(), 2);
        assert_eq!(a.detections[1].p_map, 0.5, "no geometry: bypass");
        p_maps.push(a.detections[0].p_map);
        assert_eq!(a.detections[0].p, 1.0 * a.detections[0].p_map * 0.8);
    }
    // First sight: E_in = 0.8. Then from 90° away at the same distance: w_v = 1, w_s = 0,
    // E_in = 0.4 plus the reward: 0.8 + 1.4.
    assert_eq!(p_maps[0], sigmoid(0.8));
    assert!(
        (p_maps[1] - sigmoid(0.8 + (0.4 + 1.0))).abs() < 1e-15,
        "{}",
        p_maps[1]
    );
}
