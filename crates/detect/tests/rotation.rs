//! Orientation correction on a real detector (the paper's Fig. 1 a → b): photos rolled by a
//! quarter turn and a half turn lose almost every detection, and the gravity-driven upright
//! warp brings them back. The full table is `examples/rotation_experiment.rs`.
#![cfg(feature = "onnx")]

mod common;

use anyhow::{Context, Result};
use ardet_core::{ArFrame, BBox, Detection, Gravity, ImageView, Intrinsics, Pipeline};
use ardet_detect::OnnxDetector;
use ardet_orient::{Canvas, GravityOrientation, Warper, upright_view};
use nalgebra::{Isometry3, Rotation3, Vector3};

/// References found (same class, IoU ≥ 0.5, one-to-one).
fn found(refs: &[common::Reference], boxes: &[BBox], dets: &[Detection]) -> usize {
    let mut used = vec![false; dets.len()];
    let mut n = 0;
    for (r, b) in refs.iter().zip(boxes) {
        if let Some(i) = (0..dets.len())
            .find(|&i| !used[i] && dets[i].label == r.label && dets[i].bbox.iou(b) >= 0.5)
        {
            used[i] = true;
            n += 1;
        }
    }
    n
}

#[test]
fn gravity_correction_recovers_detections_on_rolled_photos() -> Result<()> {
    let (model, threshold) = common::MODELS[0];
    let mut detector = OnnxDetector::builder()
        .with_score_threshold(threshold as f32)?
        .with_top_k(100)?
        .commit_from_file(common::shared().join(format!("models/{model}.onnx")))?;
    let photos = common::photos()?;
    let mut warper = Warper::new();
    for angle_deg in [90.0f64, 180.0] {
        let (mut total, mut raw, mut corrected) = (0, 0, 0);
        for photo in &photos {
            let name = photo
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default();
            let (pixels, w, h) = common::load_rgb(photo)?;
            let f = w.max(h) as f64;
            let k = Intrinsics::new(f, f, w as f64 / 2.0, h as f64 / 2.0, w, h)?;
            let alpha = angle_deg.to_radians();
            let rolled = upright_view(&k, &Isometry3::identity(), alpha, Canvas::Expand)?;
            let (rw, rh) = (rolled.intrinsics.width, rolled.intrinsics.height);
            let mut rolled_pixels = vec![0u8; 3 * rw as usize * rh as usize];
            warper.warp_into_rgb8(
                &ImageView::rgb8(&pixels, w, h)?,
                &rolled.upright_from_original,
                rw,
                rh,
                [114; 3],
                &mut rolled_pixels,
            )?;
            let image = ImageView::rgb8(&rolled_pixels, rw, rh)?;
            let refs = common::references(model, name)?;
            let boxes: Vec<BBox> = refs
                .iter()
                .map(|r| r.bbox.mapped(&rolled.upright_from_original))
                .collect();
            total += refs.len();

            let mut dets = Vec::new();
            detector.detect_image(&image, &mut dets)?;
            raw += found(&refs, &boxes, &dets);

            let gravity = Rotation3::from_axis_angle(&Vector3::z_axis(), alpha) * Vector3::y();
            let frame = ArFrame::new(
                rolled.intrinsics,
                Isometry3::identity(),
                Gravity::InCamera(gravity),
            )
            .with_image(image);
            let out = Pipeline::new()
                .with_orientation(GravityOrientation::default())
                .with_detector(&mut detector)
                .run(&frame)?;
            let upright = out.upright.context("no upright view")?;
            assert!(
                (upright.roll_rad.abs() - alpha).abs() < 1e-9,
                "roll {} for {angle_deg}°",
                upright.roll_rad
            );
            let back: Vec<Detection> = out
                .detections
                .iter()
                .map(|d| Detection {
                    bbox: d.bbox_in_original(&upright),
                    label: d.label,
                    p_l: d.p_l,
                })
                .collect();
            corrected += found(&refs, &boxes, &back);
        }
        // Measured: 29 references; raw finds 1 (90°) and 2 (180°), corrected 29 and 29.
        assert!(raw * 5 <= total, "{angle_deg}°: raw found {raw} of {total}");
        assert!(
            corrected * 10 >= total * 9,
            "{angle_deg}°: corrected found {corrected} of {total}"
        );
    }
    Ok(())
}
