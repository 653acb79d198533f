//! The paper's Fig. 1 (a → b) effect measured on real detectors: how many reference objects a
//! COCO detector still finds when the photo is rolled, without and with orientation
//! correction.
//!
//! For each shared model and photo and each roll α ∈ {0°, 30°, 60°, 90°, 180°}:
//! 1. The rolled photo is the view of the virtual camera `Rz(α)` of the (upright) photo,
//!    rendered with `ardet-orient`'s warp on an `Expand` canvas (nothing cropped, padding
//!    grey 114); its camera-frame gravity is `Rz(α)·(0, 1, 0)`.
//! 2. Raw: the detector runs on the rolled photo as it is.
//! 3. Corrected: `GravityOrientation` (from that gravity) rotates the rolled photo back
//!    upright inside the detector's own warp, and the boxes come back into the rolled photo
//!    (`FusedDetection::bbox_in_original`).
//! 4. A reference detection (`reference_detections.json`, the model's own, made upright) is
//!    found when a detection of the same class scoring at least the reference threshold has
//!    IoU ≥ 0.5 with the reference box mapped into the rolled photo (the axis-aligned hull of
//!    its rotated corners); one detection matches at most one reference.
//!
//! Run: `cargo run --release -p ardet-detect --features onnx --example rotation_experiment`
//! (optionally `-- SHARED_DIR`; default `../shared` beside the repository). Prints a markdown
//! table.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ardet_core::{ArFrame, BBox, Category, Detection, Gravity, ImageView, Intrinsics, Pipeline};
use ardet_detect::OnnxDetector;
use ardet_orient::{Canvas, GravityOrientation, Warper, upright_view};
use nalgebra::{Isometry3, Rotation3, Vector3};

const ANGLES_DEG: [f64; 5] = [0.0, 30.0, 60.0, 90.0, 180.0];
const MODELS: [(&str, f64); 2] = [("yolox_nano_416", 0.3), ("yolo11n_int8_320", 0.25)];

struct Reference {
    label: Category,
    bbox: BBox,
}

fn references(json: &serde_json::Value, model: &str, image: &str) -> Result<Vec<Reference>> {
    json[model][image]
        .as_array()
        .with_context(|| format!("no reference for {model} / {image}"))?
        .iter()
        .map(|d| {
            let index = d["class_id"].as_u64().context("class_id")? as usize;
            let b = d["box_xyxy"].as_array().context("box_xyxy")?;
            let v = |i: usize| b.get(i).and_then(|x| x.as_f64()).context("box value");
            Ok(Reference {
                label: Category::from_index(index).context("class_id out of range")?,
                bbox: BBox::new(v(0)?, v(1)?, v(2)?, v(3)?)?,
            })
        })
        .collect()
}

/// References found by `detections` (same class, IoU ≥ 0.5, one-to-one, greedy).
fn found(refs: &[BBox], labels: &[Category], detections: &[Detection]) -> usize {
    let mut used = vec![false; detections.len()];
    let mut n = 0;
    for (r, l) in refs.iter().zip(labels) {
        let best = detections
            .iter()
            .enumerate()
            .filter(|(i, d)| !used[*i] && d.label == *l && d.bbox.iou(r) >= 0.5)
            .max_by(|a, b| a.1.bbox.iou(r).total_cmp(&b.1.bbox.iou(r)));
        if let Some((i, _)) = best {
            used[i] = true;
            n += 1;
        }
    }
    n
}

fn main() -> Result<()> {
    let shared = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")).to_path_buf()
        });
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(shared.join("models/reference_detections.json"))
            .context("reading reference_detections.json")?,
    )?;
    let mut photos: Vec<PathBuf> = std::fs::read_dir(shared.join("images"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .collect();
    photos.sort();
    if photos.is_empty() {
        bail!("no photos in {}", shared.join("images").display());
    }
    let mut warper = Warper::new();
    println!("| model | roll | reference objects | found, raw | found, orientation-corrected |");
    println!("|---|---:|---:|---:|---:|");
    for (model, threshold) in MODELS {
        let mut detector = OnnxDetector::builder()
            .with_score_threshold(threshold as f32)?
            .with_top_k(100)?
            .commit_from_file(shared.join(format!("models/{model}.onnx")))?;
        for angle_deg in ANGLES_DEG {
            let (mut total, mut raw, mut corrected) = (0, 0, 0);
            for photo in &photos {
                let name = photo
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or_default();
                let rgb = image::open(photo)?.to_rgb8();
                let (w, h) = rgb.dimensions();
                let original = ImageView::rgb8(rgb.as_raw(), w, h)?;
                let f = w.max(h) as f64;
                let k = Intrinsics::new(f, f, w as f64 / 2.0, h as f64 / 2.0, w, h)?;
                // The rolled camera Rz(α) and its photo.
                let alpha = angle_deg.to_radians();
                let rolled = upright_view(&k, &Isometry3::identity(), alpha, Canvas::Expand)?;
                let (rw, rh) = (rolled.intrinsics.width, rolled.intrinsics.height);
                let mut pixels = vec![0u8; 3 * rw as usize * rh as usize];
                warper.warp_into_rgb8(
                    &original,
                    &rolled.upright_from_original,
                    rw,
                    rh,
                    [114; 3],
                    &mut pixels,
                )?;
                let gravity = Rotation3::from_axis_angle(&Vector3::z_axis(), alpha) * Vector3::y();
                let frame = ArFrame::new(
                    rolled.intrinsics,
                    Isometry3::identity(),
                    Gravity::InCamera(gravity),
                )
                .with_image(ImageView::rgb8(&pixels, rw, rh)?);

                let refs = references(&json, model, name)?;
                let boxes: Vec<BBox> = refs
                    .iter()
                    .map(|r| r.bbox.mapped(&rolled.upright_from_original))
                    .collect();
                let labels: Vec<Category> = refs.iter().map(|r| r.label).collect();
                total += refs.len();

                let mut dets = Vec::new();
                detector.detect_image(&ImageView::rgb8(&pixels, rw, rh)?, &mut dets)?;
                raw += found(&boxes, &labels, &dets);

                let mut pipeline = Pipeline::new()
                    .with_orientation(GravityOrientation::default())
                    .with_detector(&mut detector);
                let out = pipeline.run(&frame)?;
                let upright = out.upright.context("no upright view")?;
                let back: Vec<Detection> = out
                    .detections
                    .iter()
                    .map(|d| Detection {
                        bbox: d.bbox_in_original(&upright).clamp(rw as f64, rh as f64),
                        label: d.label,
                        p_l: d.p_l,
                    })
                    .collect();
                corrected += found(&boxes, &labels, &back);
            }
            println!("| {model} | {angle_deg}° | {total} | {raw} | {corrected} |");
        }
    }
    Ok(())
}
