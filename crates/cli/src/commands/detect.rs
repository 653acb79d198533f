//! `ardet detect`: run an ONNX detector on photos, print the detections, write overlays.

use std::io::Write;
use std::path::{Path, PathBuf};

use ardet_experiment::output::StagedDir;

use anyhow::{Context, Result};
use ardet_detect::OutputLayout;
use ardet_experiment::photos::{
    detect_photo_logged, detector, json_line, table_text, write_overlay,
};
use nalgebra::Vector3;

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
    #[command(flatten)]
    pub rerun: super::RerunArgs,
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

/// Runs `ardet detect`.
pub fn run(args: &Args) -> Result<()> {
    let rec = args.rerun.open()?;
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
    for (i, path) in args.images.iter().enumerate() {
        let rgb = image::open(path)
            .with_context(|| format!("reading {}", path.display()))?
            .to_rgb8();
        let (w, h) = rgb.dimensions();
        let pixels = rgb.into_raw();
        let log = rec.as_ref().map(|r| (r, i as u64));
        let (roll_deg, dets) = detect_photo_logged(&mut detector, &pixels, w, h, args.gravity, log)
            .with_context(|| format!("detecting in {}", path.display()))?;
        if args.json {
            stdout.write_all(json_line(path, roll_deg, &dets).as_bytes())?;
        } else {
            stdout.write_all(table_text(path, (w, h), roll_deg, &dets).as_bytes())?;
        }
        if let Some(staged) = &staged {
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .context("image path has no file name")?;
            let out = staged.path().join(format!("{stem}_detections.png"));
            write_overlay(&out, &pixels, (w, h), &dets)?;
        }
    }
    if let Some(staged) = staged {
        staged.commit("detect")?;
    }
    super::finish_rerun(rec)
}
