//! COCO instance files (`gt_original.json`, `gt_upright.json`).
//!
//! `images`: `{id, file_name, width, height}` with `id` = frame index; `annotations`: `{id
//! (1-based, unique in the file), image_id, category_id (official COCO id), bbox [x, y, w, h],
//! area (visible pixels), iscrowd: 0, ardet: {object_id, visible_fraction, truncated,
//! view_azimuth_rad, distance_m, extent_m}}`; `categories`: all 80 COCO categories
//! `{id, name}`. The extra `ardet` member is ignored by COCO tools and lets [`read`] restore
//! every [`GtInstance`] field. Upright images are the original render warped by the frame's
//! upright affine; their `file_name` names the original render.

use std::path::Path;

use ardet_core::{BBox, Category};
use serde_json::{Value, json};

use crate::error::{Result, SessionError, io_err};
use crate::format::FORMAT_VERSION;
use crate::gt::{FrameGt, GtInstance};
use crate::lines::{At, category};

/// The COCO document of one view's ground truth; `file_name` gives each frame's image file
/// (the session's `image` path of that frame).
pub fn to_json(gt: &[FrameGt], view: &str, file_name: &dyn Fn(u64) -> String) -> Value {
    let images: Vec<Value> = gt
        .iter()
        .map(|f| {
            let file = file_name(f.frame_index);
            json!({"id": f.frame_index, "file_name": file, "width": f.width, "height": f.height})
        })
        .collect();
    let mut annotations = Vec::new();
    let mut next_id = 1u64;
    for f in gt {
        for g in &f.instances {
            annotations.push(json!({
                "id": next_id,
                "image_id": f.frame_index,
                "category_id": g.category.coco_id(),
                "bbox": g.bbox.to_xywh(),
                "area": g.area_px,
                "iscrowd": 0,
                "ardet": {
                    "object_id": g.object_id,
                    "visible_fraction": g.visible_fraction,
                    "truncated": g.truncated,
                    "view_azimuth_rad": g.view_azimuth_rad,
                    "distance_m": g.distance_m,
                    "extent_m": g.extent_m,
                },
            }));
            next_id += 1;
        }
    }
    let categories: Vec<Value> = Category::all()
        .map(|c| json!({"id": c.coco_id(), "name": c.name()}))
        .collect();
    json!({
        "info": {"description": format!("ardet-synth ground truth, {view} view"), "version": FORMAT_VERSION},
        "images": images,
        "annotations": annotations,
        "categories": categories,
    })
}

/// A COCO file as [`read`] needs it (the rest of the document is ignored).
#[derive(serde::Deserialize)]
struct GtFile {
    images: Vec<GtImage>,
    annotations: Vec<GtAnnotation>,
}

#[derive(serde::Deserialize)]
struct GtImage {
    id: u64,
    width: u32,
    height: u32,
}

#[derive(serde::Deserialize)]
struct GtAnnotation {
    id: u32,
    image_id: u64,
    category_id: Value,
    bbox: [f64; 4],
    area: f64,
    #[serde(default)]
    ardet: Option<GtExtras>,
}

/// The `ardet` member: what COCO does not hold about an instance.
#[derive(serde::Deserialize)]
struct GtExtras {
    object_id: u32,
    visible_fraction: f64,
    truncated: bool,
    view_azimuth_rad: f64,
    distance_m: f64,
    extent_m: [f64; 3],
}

/// Writes a COCO file (compact JSON, deterministic).
pub fn write(
    path: &Path,
    gt: &[FrameGt],
    view: &str,
    file_name: &dyn Fn(u64) -> String,
) -> Result<()> {
    let v = to_json(gt, view, file_name);
    std::fs::write(path, v.to_string() + "\n").map_err(io_err(path))
}

/// Reads a COCO file written by [`write()`] (annotations without the `ardet` member get
/// neutral values: object id = annotation id, fully visible, not truncated, zeros).
///
/// The file is first checked by `ardet eval`'s own reader ([`ardet_eval::CocoInstances`]), so
/// a session's ground truth obeys exactly the rules `ardet eval` enforces (finite boxes with
/// `w, h ≥ 0`, `area ≥ 0`, known categories, unique ids...).
pub fn read(path: &Path) -> Result<Vec<FrameGt>> {
    let text = ardet_core::limits::read_text_file(path, ardet_core::limits::MAX_COCO_FILE_BYTES)
        .map_err(io_err(path))?;
    ardet_eval::CocoInstances::from_json_str(&path.display().to_string(), &text).map_err(|e| {
        SessionError::Format {
            path: path.to_path_buf(),
            line: 0,
            field: String::new(),
            reason: format!("not valid COCO ground truth ({e})"),
        }
    })?;
    let at = At { path, line: 0 };
    let file: GtFile = at.parse(&text)?;
    let mut frames: Vec<FrameGt> = file
        .images
        .iter()
        .map(|im| FrameGt {
            frame_index: im.id,
            width: im.width,
            height: im.height,
            instances: Vec::new(),
        })
        .collect();
    for (i, a) in file.annotations.iter().enumerate() {
        let f = format!("annotations[{i}]");
        let [x, y, w, h] = a.bbox;
        let bbox =
            BBox::from_xywh(x, y, w, h).map_err(|e| at.err(&format!("{f}.bbox"), e.to_string()))?;
        let category = category(at, &a.category_id, &format!("{f}.category_id"))?;
        let mut g = GtInstance {
            object_id: a.id,
            category,
            bbox,
            area_px: a.area,
            visible_fraction: 1.0,
            truncated: false,
            view_azimuth_rad: 0.0,
            distance_m: 0.0,
            extent_m: [0.0; 3],
        };
        if let Some(x) = &a.ardet {
            g.object_id = x.object_id;
            g.visible_fraction = x.visible_fraction;
            g.truncated = x.truncated;
            g.view_azimuth_rad = x.view_azimuth_rad;
            g.distance_m = x.distance_m;
            g.extent_m = x.extent_m;
        }
        let image_id = a.image_id;
        let frame = frames
            .iter_mut()
            .find(|fr| fr.frame_index == image_id)
            .ok_or_else(|| {
                at.err(
                    &format!("{f}.image_id"),
                    format!("no image with id {image_id}"),
                )
            })?;
        frame.instances.push(g);
    }
    Ok(frames)
}
