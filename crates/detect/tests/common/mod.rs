//! Shared helpers of the integration tests: the shared models and photos, the reference
//! detections and the matching rule.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ardet_core::{BBox, Category, Detection};

/// `../shared/` beside the repository.
pub fn shared() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")).to_path_buf()
}

/// The committed tiny fixtures.
pub fn fixtures() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/onnx")).to_path_buf()
}

/// The two shared models and the score threshold their reference used.
pub const MODELS: [(&str, f64); 2] = [("yolox_nano_416", 0.3), ("yolo11n_int8_320", 0.25)];

/// Every shared photo, sorted; fails when there are none.
pub fn photos() -> Result<Vec<PathBuf>> {
    let dir = shared().join("images");
    let mut photos: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "jpg"))
        .collect();
    photos.sort();
    if photos.is_empty() {
        bail!("no photos in {}", dir.display());
    }
    Ok(photos)
}

/// The Python of the pinned test environment: `ARDET_PYTHON` (exported by `scripts/test`),
/// else the workspace's `.venv` (made by `scripts/python-env`).
pub fn python() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("ARDET_PYTHON").filter(|p| !p.is_empty()) {
        return Ok(PathBuf::from(p));
    }
    let venv = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../.venv/bin/python"
    ));
    if venv.is_file() {
        return Ok(venv.to_path_buf());
    }
    bail!(
        "no test Python: run `bash scripts/python-env` (makes .venv with the pinned packages) \
         or set ARDET_PYTHON"
    )
}

/// Photos decoded by libjpeg-turbo through Pillow (pinned in `scripts/requirements.txt`),
/// pixel-identical to the OpenCV `imread` the Python reference used: pixels, width, height.
pub fn load_rgb_libjpeg(paths: &[PathBuf]) -> Result<Vec<(Vec<u8>, u32, u32)>> {
    const SCRIPT: &str = "import sys\nfrom PIL import Image\n\
        out = sys.argv[1]\n\
        for i, p in enumerate(sys.argv[2:]):\n\
        \x20   im = Image.open(p).convert('RGB')\n\
        \x20   open(f'{out}/{i}.rgb', 'wb').write(im.tobytes())\n\
        \x20   print(im.width, im.height)\n";
    let dir = tempfile::tempdir()?;
    let python = python()?;
    let output = std::process::Command::new(&python)
        .arg("-c")
        .arg(SCRIPT)
        .arg(dir.path())
        .args(paths)
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !output.status.success() {
        bail!(
            "{} could not decode the photos with Pillow: {}",
            python.display(),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let sizes = String::from_utf8(output.stdout)?;
    let mut images = Vec::new();
    for (i, line) in sizes.lines().enumerate() {
        let mut it = line.split_whitespace().map(str::parse::<u32>);
        let (Some(Ok(w)), Some(Ok(h))) = (it.next(), it.next()) else {
            bail!("unexpected Pillow output line {line:?}");
        };
        let pixels = std::fs::read(dir.path().join(format!("{i}.rgb")))?;
        images.push((pixels, w, h));
    }
    if images.len() != paths.len() {
        bail!("Pillow decoded {} of {} photos", images.len(), paths.len());
    }
    Ok(images)
}

/// An RGB8 photo decoded by the `image` crate (pure Rust): pixels, width, height.
pub fn load_rgb(path: &Path) -> Result<(Vec<u8>, u32, u32)> {
    let img = image::open(path)
        .with_context(|| format!("decoding {}", path.display()))?
        .to_rgb8();
    let (w, h) = img.dimensions();
    Ok((img.into_raw(), w, h))
}

/// One reference detection.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    pub label: Category,
    pub score: f64,
    pub bbox: BBox,
}

/// The reference detections of `model` on the photo named `image`.
pub fn references(model: &str, image: &str) -> Result<Vec<Reference>> {
    let path = shared().join("models/reference_detections.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text)?;
    let list = json[model][image]
        .as_array()
        .with_context(|| format!("no reference for {model} / {image}"))?;
    list.iter()
        .map(|d| {
            let index = d["class_id"].as_u64().context("class_id")? as usize;
            let label = Category::from_index(index).context("class_id out of range")?;
            if label.name() != d["class"].as_str().context("class")? {
                bail!("class {} does not match class_id {index}", d["class"]);
            }
            let b: Vec<f64> = d["box_xyxy"]
                .as_array()
                .context("box_xyxy")?
                .iter()
                .map(|v| v.as_f64().context("box value"))
                .collect::<Result<_>>()?;
            Ok(Reference {
                label,
                score: d["score"].as_f64().context("score")?,
                bbox: BBox::new(b[0], b[1], b[2], b[3])?,
            })
        })
        .collect()
}

/// The rule: every reference matched by a detection of the same class with IoU ≥ 0.9
/// and a score within 0.05 (one-to-one, greedy in reference order), and no unmatched
/// detection scoring above `threshold + 0.05`. Returns a description of every failure.
pub fn compare(refs: &[Reference], dets: &[Detection], threshold: f64) -> Vec<String> {
    let mut used = vec![false; dets.len()];
    let mut problems = Vec::new();
    for r in refs {
        let best = dets
            .iter()
            .enumerate()
            .filter(|(i, d)| {
                !used[*i]
                    && d.label == r.label
                    && d.bbox.iou(&r.bbox) >= 0.9
                    && (d.p_l - r.score).abs() <= 0.05
            })
            .max_by(|a, b| a.1.bbox.iou(&r.bbox).total_cmp(&b.1.bbox.iou(&r.bbox)));
        match best {
            Some((i, _)) => used[i] = true,
            None => {
                let nearest = dets
                    .iter()
                    .filter(|d| d.label == r.label)
                    .max_by(|a, b| a.bbox.iou(&r.bbox).total_cmp(&b.bbox.iou(&r.bbox)))
                    .map(|d| format!("IoU {:.3}, score {:.3}", d.bbox.iou(&r.bbox), d.p_l));
                problems.push(format!(
                    "{} {:.3} {:?} unmatched (nearest same-class detection: {})",
                    r.label.name(),
                    r.score,
                    r.bbox,
                    nearest.unwrap_or_else(|| "none".into())
                ))
            }
        }
    }
    for (d, used) in dets.iter().zip(&used) {
        if !used && d.p_l > threshold + 0.05 {
            problems.push(format!(
                "extra {} {:.3} {:?} (above {:.2})",
                d.label.name(),
                d.p_l,
                d.bbox,
                threshold + 0.05
            ));
        }
    }
    problems
}
