//! `ardet detect`: run an ONNX detector on photos, print the detections, write overlays.

use std::io::Write;
use std::path::{Path, PathBuf};

use ardet_experiment::output::StagedDir;

use anyhow::{Context, Result};
use ardet_core::{ArFrame, BBox, Category, Gravity, ImageView, Intrinsics, Orientation, Pipeline};
use ardet_detect::{OnnxDetector, OutputLayout};
use ardet_session::RgbImage;
use ardet_session::draw::{category_colour, draw_label, draw_rect};
use nalgebra::{Isometry3, Vector3};

/// Options of `ardet detect`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The ONNX model (Ultralytics YOLOv8/YOLO11, YOLOX or TF-OD-API SSD export, COCO-80).
    #[arg(long, value_name = "M.onnx")]
    pub model: PathBuf,
    /// Photos (any format the `image` crate reads: PNG, JPEG).
    #[arg(required = true, value_name = "IMAGE")]
    pub images: Vec<PathBuf>,
    /// Gravity in the camera frame (OpenCV: x right, y down, z forward), `gx,gy,gz`: the
    /// orientation stage rotates the photo upright before the detector sees it, and the
    /// boxes are mapped back into the original photo.
    #[arg(long, value_name = "gx,gy,gz", value_parser = parse_gravity, allow_hyphen_values = true)]
    pub gravity: Option<Vector3<f64>>,
    /// Write `<stem>_detections.png` overlays (boxes and labels on the original photo) here
    /// (the folder is replaced whole once every photo succeeded).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace `--out` even when it holds files ardet did not write.
    #[arg(long)]
    pub force: bool,
    /// ONNX Runtime intra-op threads (1 to 256).
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = super::parse_threads)]
    pub threads: usize,
    /// Keep detections scoring above this (default: the model family's usual threshold).
    #[arg(long, value_name = "P")]
    pub score_threshold: Option<f32>,
    /// At most this many detections per photo.
    #[arg(long, default_value_t = ardet_detect::PAPER_TOP_K, value_name = "K")]
    pub top_k: usize,
    /// Decode as this layout (ultralytics, yolox, tf-ssd) instead of choosing from the outputs.
    #[arg(long, value_name = "LAYOUT")]
    pub layout: Option<OutputLayout>,
    /// Print one JSON line per photo instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn parse_gravity(s: &str) -> Result<Vector3<f64>, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| c.trim().parse::<f64>().map_err(|e| format!("{c:?}: {e}")))
        .collect::<Result<_, _>>()?;
    let [x, y, z] = v[..] else {
        return Err(format!("expected gx,gy,gz, got {} values", v.len()));
    };
    let g = Vector3::new(x, y, z);
    if !g.iter().all(|c| c.is_finite()) || g.norm_squared() == 0.0 {
        return Err("gravity must be finite and non-zero".into());
    }
    Ok(g)
}

/// One detection as `ardet detect` reports it.
#[derive(Debug, Clone, Copy)]
struct Reported {
    label: Category,
    p: f64,
    /// In the original photo's pixels.
    bbox: BBox,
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
fn nominal_intrinsics(w: u32, h: u32) -> Result<Intrinsics> {
    let f = w.max(h) as f64;
    Ok(Intrinsics::new(f, f, w as f64 / 2.0, h as f64 / 2.0, w, h)?)
}

/// Runs the orientation stage (when `gravity` is given) and the detector on one photo.
fn detect_one(
    detector: &mut OnnxDetector,
    pixels: &[u8],
    w: u32,
    h: u32,
    gravity: Option<Vector3<f64>>,
) -> Result<(f64, Vec<Reported>)> {
    let image = ImageView::rgb8(pixels, w, h)?;
    let k = nominal_intrinsics(w, h)?;
    let g = gravity.unwrap_or_else(Vector3::y);
    let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(g)).with_image(image);
    let orientation: Box<dyn Orientation> = match gravity {
        Some(_) => Box::new(ardet_orient::GravityOrientation::default()),
        None => Box::new(()),
    };
    let mut pipeline = Pipeline::new()
        .with_orientation(orientation)
        .with_detector(&mut *detector);
    let output = pipeline.run(&frame)?;
    let upright = output
        .upright
        .context("the pipeline returned no upright view")?;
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
fn overlay(pixels: &[u8], w: u32, h: u32, detections: &[Reported]) -> RgbImage {
    let mut img = RgbImage {
        width: w,
        height: h,
        data: pixels.to_vec(),
    };
    for d in detections {
        let c = category_colour(d.label);
        let (x0, y0, x1, y1) = (
            d.bbox.x0.round() as i64,
            d.bbox.y0.round() as i64,
            d.bbox.x1.round() as i64,
            d.bbox.y1.round() as i64,
        );
        draw_rect(&mut img, x0, y0, x1, y1, 2, c);
        let label = format!("{} {}", d.label.name(), (d.p * 100.0).round() as i64);
        let ly = if y0 >= 9 { y0 - 9 } else { y0 };
        draw_label(&mut img, x0, ly, &label, [0, 0, 0], c);
    }
    img
}

fn json_line(image: &Path, roll_deg: f64, dets: &[Reported]) -> String {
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

/// Runs `ardet detect`.
pub fn run(args: &Args) -> Result<()> {
    let mut detector = detector(
        &args.model,
        args.threads,
        args.score_threshold,
        args.top_k,
        args.layout,
    )?;
    let mut inputs: Vec<&Path> = args.images.iter().map(PathBuf::as_path).collect();
    inputs.push(&args.model);
    let staged = args
        .out
        .as_ref()
        .map(|dir| StagedDir::new(dir, args.force, &inputs))
        .transpose()?;
    let mut stdout = std::io::stdout().lock();
    if !args.json {
        writeln!(
            stdout,
            "# model {} ({} decoder)",
            args.model.display(),
            detector.layout().name()
        )?;
    }
    for path in &args.images {
        let rgb = image::open(path)
            .with_context(|| format!("reading {}", path.display()))?
            .to_rgb8();
        let (w, h) = rgb.dimensions();
        let pixels = rgb.into_raw();
        let (roll_deg, dets) = detect_one(&mut detector, &pixels, w, h, args.gravity)
            .with_context(|| format!("detecting in {}", path.display()))?;
        if args.json {
            stdout.write_all(json_line(path, roll_deg, &dets).as_bytes())?;
        } else {
            writeln!(
                stdout,
                "{} ({w}x{h}, roll {roll_deg:.1} deg): {} detections",
                path.display(),
                dets.len()
            )?;
            for d in &dets {
                writeln!(
                    stdout,
                    "  {:<14} {:.3}  [{:.1}, {:.1}, {:.1}, {:.1}]",
                    d.label.name(),
                    d.p,
                    d.bbox.x0,
                    d.bbox.y0,
                    d.bbox.x1,
                    d.bbox.y1
                )?;
            }
        }
        if let Some(staged) = &staged {
            let dir = staged.path();
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .context("image path has no file name")?;
            let out = dir.join(format!("{stem}_detections.png"));
            let img = overlay(&pixels, w, h, &dets);
            let buffer = image::RgbImage::from_raw(img.width, img.height, img.data)
                .context("overlay buffer size")?;
            buffer
                .save(&out)
                .with_context(|| format!("writing {}", out.display()))?;
        }
    }
    if let Some(staged) = staged {
        staged.commit("detect")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_parses_three_finite_components() {
        assert_eq!(
            parse_gravity("1,-2, 3").unwrap(),
            Vector3::new(1.0, -2.0, 3.0)
        );
        assert!(parse_gravity("1,2").is_err());
        assert!(parse_gravity("0,0,0").is_err());
        assert!(parse_gravity("nan,1,0").is_err());
    }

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
        let (roll_deg, dets) = detect_one(&mut det, &pixels, 64, 32, Some(Vector3::x())).unwrap();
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
        let (roll_deg, dets) = detect_one(&mut det, &pixels, 64, 32, None).unwrap();
        assert_eq!(roll_deg, 0.0);
        assert!((dets[0].bbox.x0 - 12.0).abs() < 1e-6 && (dets[0].bbox.y1 - 14.0).abs() < 1e-6);
    }

    #[test]
    fn run_writes_overlays() {
        let dir = tempfile::tempdir().unwrap();
        let photo = dir.path().join("grey.png");
        image::RgbImage::from_pixel(64, 32, image::Rgb([90, 90, 90]))
            .save(&photo)
            .unwrap();
        let args = Args {
            model: tiny_model(),
            images: vec![photo],
            gravity: None,
            out: Some(dir.path().join("out")),
            force: false,
            threads: 1,
            score_threshold: None,
            top_k: 10,
            layout: None,
            json: true,
        };
        run(&args).unwrap();
        let overlay = image::open(dir.path().join("out/grey_detections.png"))
            .unwrap()
            .to_rgb8();
        assert_eq!(overlay.dimensions(), (64, 32));
        let chair = Category::from_name("chair").unwrap();
        // The chair box's bottom edge (y = 13) in its colour.
        assert_eq!(overlay.get_pixel(20, 13).0, category_colour(chair));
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
