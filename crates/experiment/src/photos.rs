//! The detector on still photos (`ardet detect`): a photo with an optional gravity vector
//! goes through the orientation stage and an ONNX detector; boxes come back in the original
//! photo's pixels, as a table, JSON lines or an overlay.

use std::path::Path;

use anyhow::{Context, Result};
use ardet::orient::GravityOrientation;
use ardet_core::nalgebra::{Isometry3, Vector3};
use ardet_core::{ArFrame, BBox, Category, Gravity, ImageView, Intrinsics, Pipeline};
use ardet_detect::{OnnxDetector, OutputLayout};
use ardet_session::RgbImage;
use ardet_session::draw::draw_box;

use crate::rerun_log::Recorder;

/// One detection as `ardet detect` reports it.
#[derive(Debug, Clone, Copy)]
pub struct Reported {
    /// The category.
    pub label: Category,
    /// The final score (the detector's p_l: no scale filter or map on a lone photo).
    pub p: f64,
    /// In the original photo's pixels.
    pub bbox: BBox,
}

/// Builds the detector the options describe (`ardet ablation --detector onnx:M.onnx` uses
/// the same constructor).
pub fn detector(
    model: &Path,
    threads: usize,
    score_threshold: Option<f32>,
    top_k: usize,
    layout: Option<OutputLayout>,
) -> Result<OnnxDetector> {
    let mut builder = OnnxDetector::builder()
        .with_intra_threads(threads)?
        .with_top_k(top_k)?;
    if let Some(t) = score_threshold {
        builder = builder.with_score_threshold(t)?;
    }
    if let Some(l) = layout {
        builder = builder.with_layout(l)?;
    }
    builder
        .commit_from_file(model)
        .with_context(|| format!("loading detector {}", model.display()))
}

/// The nominal camera of a photo with no calibration: principal point at the centre and a
/// focal length of the longer side (about 53° across it). Only the roll taken from gravity
/// matters for the upright view; `K` just sets the pixel geometry of the virtual camera.
pub fn nominal_intrinsics(w: u32, h: u32) -> Result<Intrinsics> {
    let f = w.max(h) as f64;
    Ok(Intrinsics::new(f, f, w as f64 / 2.0, h as f64 / 2.0, w, h)?)
}

/// Runs the orientation stage (when `gravity` is given) and the detector on one photo;
/// returns the roll θ (degrees) and the detections in the original photo.
pub fn detect_photo(
    detector: &mut OnnxDetector,
    pixels: &[u8],
    w: u32,
    h: u32,
    gravity: Option<Vector3<f64>>,
) -> Result<(f64, Vec<Reported>)> {
    detect_photo_logged(detector, pixels, w, h, gravity, None)
}

/// [`detect_photo`], also logging the photo as frame `index` of `recorder`
/// (`ardet detect --rerun`).
pub fn detect_photo_logged(
    detector: &mut OnnxDetector,
    pixels: &[u8],
    w: u32,
    h: u32,
    gravity: Option<Vector3<f64>>,
    recorder: Option<(&Recorder, u64)>,
) -> Result<(f64, Vec<Reported>)> {
    let image = ImageView::rgb8(pixels, w, h)?;
    let k = nominal_intrinsics(w, h)?;
    let g = gravity.unwrap_or_else(Vector3::y);
    let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(g)).with_image(image);
    let orientation = gravity.map(|_| GravityOrientation::default());
    let mut pipeline = Pipeline::new()
        .with_orientation(orientation)
        .with_detector(&mut *detector);
    let output = pipeline.run(&frame)?;
    let upright = output
        .upright
        .context("the pipeline returned no upright view")?;
    if let Some((r, index)) = recorder {
        let photo = RgbImage {
            width: w,
            height: h,
            data: pixels.to_vec(),
        };
        r.log_photo(index, &frame, &photo, &output)?;
    }
    let reported = output
        .detections
        .iter()
        .map(|d| Reported {
            label: d.label,
            p: d.p,
            bbox: d.bbox_in_original(&upright).clamp(w as f64, h as f64),
        })
        .collect();
    Ok((upright.roll_rad.to_degrees(), reported))
}

/// Draws boxes and `name score%` labels on a copy of the photo.
pub fn overlay(pixels: &[u8], w: u32, h: u32, detections: &[Reported]) -> RgbImage {
    let mut img = RgbImage {
        width: w,
        height: h,
        data: pixels.to_vec(),
    };
    for d in detections {
        let label = format!("{} {}", d.label.name(), (d.p * 100.0).round() as i64);
        draw_box(&mut img, &d.bbox, d.label, &label);
    }
    img
}

/// The text lines of one photo: `PATH (WxH, roll θ deg): N detections`, then one line per
/// detection (label, score, box in the photo's pixels).
pub fn table_text(image: &Path, (w, h): (u32, u32), roll_deg: f64, dets: &[Reported]) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "{} ({w}x{h}, roll {roll_deg:.1} deg): {} detections\n",
        image.display(),
        dets.len()
    );
    for d in dets {
        let _ = writeln!(
            s,
            "  {:<14} {:.3}  [{:.1}, {:.1}, {:.1}, {:.1}]",
            d.label.name(),
            d.p,
            d.bbox.x0,
            d.bbox.y0,
            d.bbox.x1,
            d.bbox.y1
        );
    }
    s
}

/// Writes [`overlay`] of the photo as a PNG at `out`.
pub fn write_overlay(
    out: &Path,
    pixels: &[u8],
    (w, h): (u32, u32),
    dets: &[Reported],
) -> Result<()> {
    let img = overlay(pixels, w, h, dets);
    image::RgbImage::from_raw(img.width, img.height, img.data)
        .context("overlay buffer size")?
        .save(out)
        .with_context(|| format!("writing {}", out.display()))
}

/// The `--json` line of one photo.
pub fn json_line(image: &Path, roll_deg: f64, dets: &[Reported]) -> String {
    let items: Vec<String> = dets
        .iter()
        .map(|d| {
            format!(
                "{{\"label\":\"{}\",\"coco_id\":{},\"p\":{},\"bbox\":[{},{},{},{}]}}",
                d.label.name(),
                d.label.coco_id(),
                d.p,
                d.bbox.x0,
                d.bbox.y0,
                d.bbox.x1,
                d.bbox.y1
            )
        })
        .collect();
    format!(
        "{{\"image\":{},\"roll_deg\":{},\"detections\":[{}]}}\n",
        serde_json::Value::String(image.display().to_string()),
        roll_deg,
        items.join(",")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_session::draw::category_colour;
    use std::path::PathBuf;

    #[test]
    fn overlay_draws_in_the_category_colour() {
        let pixels = vec![0u8; 3 * 40 * 30];
        let chair = Category::from_name("chair").unwrap();
        let d = Reported {
            label: chair,
            p: 0.5,
            bbox: BBox::new(10.0, 12.0, 30.0, 28.0).unwrap(),
        };
        let img = overlay(&pixels, 40, 30, &[d]);
        let at = |x: usize, y: usize| &img.data[3 * (y * 40 + x)..3 * (y * 40 + x) + 3];
        // Bottom edge of the box (the label covers the top), inside untouched.
        assert_eq!(at(20, 27), category_colour(chair));
        assert_eq!(at(20, 20), [0, 0, 0]);
    }

    fn tiny_model() -> PathBuf {
        Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/onnx/tiny_ultralytics.onnx"
        ))
        .to_path_buf()
    }

    #[test]
    fn gravity_rotates_first_and_boxes_come_back_into_the_original() {
        // The tiny model returns fixed tensor boxes (fixtures/onnx/make_tiny_models.py); with
        // gravity along +x the 64x32 photo is turned into a 32x64 upright canvas, where the
        // boxes are chair (0, 18, 12, 30) and cup (20, 36, 28, 44). A quarter turn maps
        // upright (u, v) to original (v, 32 − u).
        let mut det = detector(&tiny_model(), 1, None, 10, None).unwrap();
        let pixels = vec![100u8; 3 * 64 * 32];
        let (roll_deg, dets) = detect_photo(&mut det, &pixels, 64, 32, Some(Vector3::x())).unwrap();
        assert!((roll_deg - 90.0).abs() < 1e-9);
        let boxes: Vec<[f64; 4]> = dets
            .iter()
            .map(|d| [d.bbox.x0, d.bbox.y0, d.bbox.x1, d.bbox.y1])
            .collect();
        let want = [[18.0, 20.0, 30.0, 32.0], [36.0, 4.0, 44.0, 12.0]];
        for (g, w) in boxes.iter().zip(want) {
            for (a, b) in g.iter().zip(w) {
                assert!((a - b).abs() < 1e-6, "{boxes:?}");
            }
        }
        // Without gravity the photo is used as it is: chair (12, 2, 28, 14).
        let (roll_deg, dets) = detect_photo(&mut det, &pixels, 64, 32, None).unwrap();
        assert_eq!(roll_deg, 0.0);
        assert!((dets[0].bbox.x0 - 12.0).abs() < 1e-6 && (dets[0].bbox.y1 - 14.0).abs() < 1e-6);
    }

    #[test]
    fn json_lines_are_valid_json() {
        let d = Reported {
            label: Category::from_name("cup").unwrap(),
            p: 0.5,
            bbox: BBox::new(1.0, 2.0, 3.0, 4.0).unwrap(),
        };
        let line = json_line(Path::new("a \"b\".jpg"), 0.0, &[d]);
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["image"], "a \"b\".jpg");
        assert_eq!(v["detections"][0]["coco_id"], 47);
        assert_eq!(v["detections"][0]["bbox"][3], 4.0);
    }
}
