//! Both shared models on every shared photo match the Python reference
//! (`shared/models/reference_detections.json`): same class, IoU ≥ 0.9, score within 0.05,
//! every reference matched, nothing extra above the reference threshold + 0.05.
//!
//! The photos are decoded by libjpeg-turbo (Pillow), pixel-identical to the reference's
//! OpenCV, so the test measures the detector (preprocessing, inference, decoding, NMS, box
//! mapping) and not the JPEG decoder. With the pure-Rust decoder of the `image` crate (up to
//! 4 grey levels off libjpeg-turbo) the int8 YOLO11n moves its scores by up to 0.08 on a few
//! boxes; the float YOLOX-Nano passes the same rule either way
//! (`yolox_matches_with_the_pure_rust_jpeg_decoder`).
#![cfg(feature = "onnx")]

mod common;

use anyhow::Result;
use ardet_core::ImageView;
use ardet_detect::{OnnxDetector, OutputLayout};

fn detector(model: &str, threshold: f64) -> Result<OnnxDetector> {
    let path = common::shared().join(format!("models/{model}.onnx"));
    // Decode down to 0.05 below the reference's threshold, so a reference detection that
    // scores a little lower here still appears (and is judged by the score tolerance).
    let detector = OnnxDetector::builder()
        .with_top_k(100)?
        .with_score_threshold((threshold - 0.05) as f32)?
        .commit_from_file(&path)?;
    let expected = if model.starts_with("yolox") {
        OutputLayout::YOLOX
    } else {
        OutputLayout::Ultralytics
    };
    assert_eq!(detector.layout(), expected, "{model}");
    Ok(detector)
}

fn check(
    model: &str,
    threshold: f64,
    photos: &[std::path::PathBuf],
    images: &[(Vec<u8>, u32, u32)],
) -> Result<Vec<String>> {
    let mut detector = detector(model, threshold)?;
    let mut failures = Vec::new();
    for (photo, (pixels, w, h)) in photos.iter().zip(images) {
        let name = photo
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        let image = ImageView::rgb8(pixels, *w, *h)?;
        let mut dets = Vec::new();
        detector.detect_image(&image, &mut dets)?;
        let refs = common::references(model, name)?;
        assert!(!refs.is_empty(), "{model} / {name}: empty reference");
        for problem in common::compare(&refs, &dets, threshold) {
            failures.push(format!("{model} / {name}: {problem}"));
        }
    }
    Ok(failures)
}

#[test]
fn shared_models_match_the_python_reference_on_every_photo() -> Result<()> {
    let photos = common::photos()?;
    let images = common::load_rgb_libjpeg(&photos)?;
    let mut failures = Vec::new();
    for (model, threshold) in common::MODELS {
        failures.extend(check(model, threshold, &photos, &images)?);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    Ok(())
}

#[test]
fn yolox_matches_with_the_pure_rust_jpeg_decoder() -> Result<()> {
    let photos = common::photos()?;
    let images = photos
        .iter()
        .map(|p| common::load_rgb(p))
        .collect::<Result<Vec<_>>>()?;
    let (model, threshold) = common::MODELS[0];
    let failures = check(model, threshold, &photos, &images)?;
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    Ok(())
}
