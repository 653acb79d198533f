//! The tiny committed models (`fixtures/onnx/`, made by `make_tiny_models.py`) return constant
//! tensors, so every decoded box below is computed by hand: each decoder layout, the automatic
//! choice from actual output shapes (one model declares a wrong shape), letterbox and stretch
//! mapping back into the image, the detector inside a `Pipeline` with a rotated upright view,
//! and the error paths (no fitting decoder, corrupt or missing model, missing library).
#![cfg(feature = "onnx")]

mod common;

use anyhow::Result;
use ardet_core::{ArFrame, BBox, Category, Detection, Gravity, ImageView, Intrinsics, Pipeline};
use ardet_detect::{
    ElementType, Error, Nms, OnnxDetector, OptimizationLevel, OutputLayout, Postprocess,
};
use nalgebra::{Isometry3, Vector3};

fn tiny(name: &str) -> std::path::PathBuf {
    common::fixtures().join(format!("{name}.onnx"))
}

fn gray(w: u32, h: u32) -> Vec<u8> {
    vec![128u8; (3 * w * h) as usize]
}

fn assert_detection(d: &Detection, label: &str, p: f64, bbox: [f64; 4]) {
    let want = BBox::new(bbox[0], bbox[1], bbox[2], bbox[3]).expect("a valid box");
    assert_eq!(
        d.label,
        Category::from_name(label).expect("a COCO name"),
        "{d:?}"
    );
    assert!((d.p_l - p).abs() < 1e-6, "score {d:?} vs {p}");
    for (got, want) in [
        (d.bbox.x0, want.x0),
        (d.bbox.y0, want.y0),
        (d.bbox.x1, want.x1),
        (d.bbox.y1, want.y1),
    ] {
        assert!((got - want).abs() < 1e-4, "box {:?} vs {want:?}", d.bbox);
    }
}

#[test]
fn ultralytics_layout_decodes_exactly_through_a_centred_letterbox() -> Result<()> {
    let mut detector = OnnxDetector::builder()
        .with_intra_threads(2)?
        .with_optimization_level(OptimizationLevel::Basic)?
        .commit_from_file(tiny("tiny_ultralytics"))?;
    assert_eq!(detector.layout(), OutputLayout::Ultralytics);
    // 64x32 into 32x32: r = 0.5, content 32x16 centred at top = round(8 − 0.1) = 8, so
    // image = ((x, y − 8))·2. Tensor boxes: chair (6, 9, 14, 15), cup (18, 18, 22, 22); the
    // second chair (IoU 0.78 > 0.7) is suppressed, the 0.2 person is below 0.25.
    let pixels = gray(64, 32);
    let mut dets = Vec::new();
    detector.detect_image(&ImageView::rgb8(&pixels, 64, 32)?, &mut dets)?;
    assert_eq!(dets.len(), 2, "{dets:?}");
    assert_detection(&dets[0], "chair", 0.9, [12.0, 2.0, 28.0, 14.0]);
    assert_detection(&dets[1], "cup", 0.5, [36.0, 20.0, 44.0, 28.0]);

    // Without NMS both chairs survive; top-K 2 keeps the two best.
    detector.set_postprocess(Postprocess {
        score_threshold: 0.1,
        nms: None,
        top_k: 2,
    })?;
    dets.clear();
    detector.detect_image(&ImageView::rgb8(&pixels, 64, 32)?, &mut dets)?;
    assert_eq!(dets.len(), 2);
    assert_detection(&dets[1], "chair", 0.8, [14.0, 2.0, 30.0, 14.0]);
    Ok(())
}

#[test]
fn yolox_layout_is_chosen_from_the_actual_shape_not_the_declared_one() -> Result<()> {
    // The file declares [1, 85, 21]; the tensor it returns is [1, 21, 85].
    let mut detector = OnnxDetector::from_file(tiny("tiny_yolox"))?;
    assert_eq!(detector.layout(), OutputLayout::YOLOX);
    assert_eq!(
        detector.input_spec().tensor.channel_order,
        ardet_orient::ChannelOrder::Bgr
    );
    // 64x64 into 32x32 top-left: image = tensor · 2. Cell 5 (stride 8): tv (4, 8, 20, 16),
    // 0.9 · 0.8; cell 19 (stride 16): laptop (8, 8, 24, 24), 0.5 · 0.6; cell 20 below 0.1.
    let pixels = gray(64, 64);
    let mut dets = Vec::new();
    detector.detect_image(&ImageView::rgb8(&pixels, 64, 64)?, &mut dets)?;
    assert_eq!(dets.len(), 2, "{dets:?}");
    assert_detection(
        &dets[0],
        "tv",
        (0.9f32 * 0.8f32) as f64,
        [8.0, 16.0, 40.0, 32.0],
    );
    assert_detection(
        &dets[1],
        "laptop",
        (0.5f32 * 0.6f32) as f64,
        [16.0, 16.0, 48.0, 48.0],
    );

    // Class-agnostic NMS at IoU 0.3 now removes the laptop (IoU 96/288 = 0.33).
    detector.set_postprocess(Postprocess {
        score_threshold: 0.1,
        nms: Some(Nms {
            iou_threshold: 0.3,
            class_agnostic: true,
        }),
        top_k: 10,
    })?;
    dets.clear();
    detector.detect_image(&ImageView::rgb8(&pixels, 64, 64)?, &mut dets)?;
    assert_eq!(dets.len(), 1);
    // Class-aware, the two classes do not suppress each other.
    detector.set_postprocess(Postprocess {
        score_threshold: 0.1,
        nms: Some(Nms {
            iou_threshold: 0.3,
            class_agnostic: false,
        }),
        top_k: 10,
    })?;
    dets.clear();
    detector.detect_image(&ImageView::rgb8(&pixels, 64, 64)?, &mut dets)?;
    assert_eq!(dets.len(), 2);
    Ok(())
}

#[test]
fn tf_ssd_layout_decodes_normalised_boxes_and_coco_ids() -> Result<()> {
    // uint8 NHWC input with dynamic size: 300x300 by default, stretched.
    for builder in [
        OnnxDetector::builder(),
        OnnxDetector::builder().with_input_size(200, 100)?,
    ] {
        let mut detector = builder.commit_from_file(tiny("tiny_ssd"))?;
        assert_eq!(detector.layout(), OutputLayout::TfSsd);
        assert_eq!(detector.input_spec().element, ElementType::U8);
        let pixels = gray(600, 300);
        let mut dets = Vec::new();
        detector.detect_image(&ImageView::rgb8(&pixels, 600, 300)?, &mut dets)?;
        // Row 0: (ymin .1, xmin .2, ymax .5, xmax .6) → (120, 30, 360, 150) in the 600x300
        // image; row 1 → (300, 150, 600, 300); row 2 is COCO id 12 (not a detection
        // category): skipped; row 3 lies beyond num_detections = 3.
        assert_eq!(dets.len(), 2, "{dets:?}");
        assert_detection(
            &dets[0],
            "chair",
            0.9f32 as f64,
            [120.0, 30.0, 360.0, 150.0],
        );
        assert_detection(
            &dets[1],
            "person",
            0.6f32 as f64,
            [300.0, 150.0, 600.0, 300.0],
        );
    }
    Ok(())
}

#[test]
fn detector_runs_in_a_pipeline_with_a_rotated_upright_view() -> Result<()> {
    let detector = OnnxDetector::from_file(tiny("tiny_ultralytics"))?;
    let (w, h) = (64u32, 32u32);
    let pixels = gray(w, h);
    let k = Intrinsics::new(50.0, 50.0, 32.0, 16.0, w, h)?;
    // Gravity along the image's +x: the upright canvas is the 90°-rotated 32x64.
    let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::x()))
        .with_image(ImageView::rgb8(&pixels, w, h)?);
    let mut pipeline = Pipeline::new()
        .with_orientation(ardet_orient::GravityOrientation::default())
        .with_detector(detector);
    let out = pipeline.run(&frame)?;
    let upright = out.upright.expect("orientation ran");
    assert_eq!(
        (upright.intrinsics.width, upright.intrinsics.height),
        (32, 64)
    );
    // 32x64 into 32x32: r = 0.5, content 16x32 at left = round(8 − 0.1) = 8, so
    // upright = ((x − 8), y)·2, clamped to 32x64: chair (6, 9, 14, 15) → (−4, 18, 12, 30)
    // → (0, 18, 12, 30); cup (18, 18, 22, 22) → (20, 36, 28, 44).
    assert_eq!(out.detections.len(), 2);
    let boxes: Vec<[f64; 4]> = out
        .detections
        .iter()
        .map(|d| [d.bbox.x0, d.bbox.y0, d.bbox.x1, d.bbox.y1])
        .collect();
    for (got, want) in boxes
        .iter()
        .zip([[0.0, 18.0, 12.0, 30.0], [20.0, 36.0, 28.0, 44.0]])
    {
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{boxes:?}");
        }
    }
    // A frame without pixels is a detector error, not a panic.
    let blind = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::y()));
    let err = pipeline.run(&blind).expect_err("no image");
    assert!(err.to_string().contains("has no image"), "{err}");
    Ok(())
}

#[test]
fn outputs_that_fit_no_decoder_are_a_clear_error() {
    let err = OnnxDetector::from_file(tiny("tiny_unsupported")).expect_err("no decoder fits");
    let msg = err.to_string();
    assert!(matches!(err, Error::UnsupportedOutputs { .. }), "{msg}");
    assert!(msg.contains("logits [1, 7, 9]"), "{msg}");
    assert!(
        msg.contains("ultralytics needs an output [1, 84, N]"),
        "{msg}"
    );
}

#[test]
fn a_layout_override_that_does_not_fit_is_rejected() -> Result<()> {
    let err = OnnxDetector::builder()
        .with_layout(OutputLayout::YOLOX)?
        .commit_from_file(tiny("tiny_ultralytics"))
        .expect_err("an Ultralytics output is not YOLOX");
    assert!(
        err.to_string()
            .contains("yolox needs an output [1, 21, 85]"),
        "{err}"
    );
    Ok(())
}

#[test]
fn corrupt_truncated_and_missing_models_are_clear_errors() -> Result<()> {
    let dir = tempfile::tempdir()?;
    let bytes = std::fs::read(tiny("tiny_yolox"))?;
    let truncated = dir.path().join("truncated.onnx");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2])?;
    let garbage = dir.path().join("garbage.onnx");
    std::fs::write(&garbage, b"this is not a protobuf")?;
    let missing = dir.path().join("missing.onnx");
    for path in [&truncated, &garbage, &missing] {
        let err = OnnxDetector::from_file(path).expect_err("not a model");
        let msg = err.to_string();
        assert!(matches!(err, Error::ModelLoad { .. }), "{msg}");
        assert!(msg.contains(&path.display().to_string()), "{msg}");
    }
    Ok(())
}

#[test]
fn a_missing_runtime_library_says_how_to_install_it() {
    let err = OnnxDetector::builder()
        .with_dylib_path("/nonexistent/libonnxruntime.so.1.31.1")
        .commit_from_file(tiny("tiny_yolox"))
        .expect_err("no library there");
    let msg = err.to_string();
    assert!(matches!(err, Error::RuntimeNotFound { .. }), "{msg}");
    assert!(msg.contains("pip install onnxruntime==1.31.1"), "{msg}");
    assert!(msg.contains("ORT_DYLIB_PATH"), "{msg}");
}

#[test]
fn invalid_options_are_rejected() {
    assert!(matches!(
        OnnxDetector::builder().with_intra_threads(0),
        Err(Error::InvalidConfig { .. })
    ));
    assert!(matches!(
        OnnxDetector::builder().with_score_threshold(f32::NAN),
        Err(Error::InvalidConfig { .. })
    ));
    assert!(matches!(
        OnnxDetector::builder().with_input_size(0, 10),
        Err(Error::InvalidConfig { .. })
    ));
}
