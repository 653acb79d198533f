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
use crate::json::Ctx;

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
    let root: Value = serde_json::from_str(&text).map_err(|e| SessionError::Format {
        path: path.to_path_buf(),
        line: e.line(),
        field: String::new(),
        reason: e.to_string(),
    })?;
    let c = Ctx { path, line: 0 };
    let images = c
        .get(&root, "", "images")?
        .as_array()
        .ok_or_else(|| c.err("images", "not an array".into()))?;
    let mut frames: Vec<FrameGt> = Vec::with_capacity(images.len());
    for (i, im) in images.iter().enumerate() {
        let f = format!("images[{i}]");
        frames.push(FrameGt {
            frame_index: c.u64(c.get(im, &f, "id")?, &format!("{f}.id"))?,
            width: c.u32(c.get(im, &f, "width")?, &format!("{f}.width"))?,
            height: c.u32(c.get(im, &f, "height")?, &format!("{f}.height"))?,
            instances: Vec::new(),
        });
    }
    let anns = c
        .get(&root, "", "annotations")?
        .as_array()
        .ok_or_else(|| c.err("annotations", "not an array".into()))?;
    for (i, a) in anns.iter().enumerate() {
        let f = format!("annotations[{i}]");
        let image_id = c.u64(c.get(a, &f, "image_id")?, &format!("{f}.image_id"))?;
        let bbox = c.vec_n::<4>(c.get(a, &f, "bbox")?, &format!("{f}.bbox"))?;
        let bbox = BBox::from_xywh(bbox[0], bbox[1], bbox[2], bbox[3])
            .map_err(|e| c.err(&format!("{f}.bbox"), e.to_string()))?;
        let category = c.category(c.get(a, &f, "category_id")?, &format!("{f}.category_id"))?;
        let area_px = c.f64(c.get(a, &f, "area")?, &format!("{f}.area"))?;
        let id = c.u32(c.get(a, &f, "id")?, &format!("{f}.id"))?;
        let mut g = GtInstance {
            object_id: id,
            category,
            bbox,
            area_px,
            visible_fraction: 1.0,
            truncated: false,
            view_azimuth_rad: 0.0,
            distance_m: 0.0,
            extent_m: [0.0; 3],
        };
        if let Some(x) = a.get("ardet") {
            let p = format!("{f}.ardet");
            g.object_id = c.u32(c.get(x, &p, "object_id")?, &format!("{p}.object_id"))?;
            g.visible_fraction = c.f64(
                c.get(x, &p, "visible_fraction")?,
                &format!("{p}.visible_fraction"),
            )?;
            g.truncated = c
                .get(x, &p, "truncated")?
                .as_bool()
                .ok_or_else(|| c.err(&format!("{p}.truncated"), "expected a boolean".into()))?;
            g.view_azimuth_rad = c.f64(
                c.get(x, &p, "view_azimuth_rad")?,
                &format!("{p}.view_azimuth_rad"),
            )?;
            g.distance_m = c.f64(c.get(x, &p, "distance_m")?, &format!("{p}.distance_m"))?;
            g.extent_m = c.vec_n::<3>(c.get(x, &p, "extent_m")?, &format!("{p}.extent_m"))?;
        }
        let frame = frames
            .iter_mut()
            .find(|fr| fr.frame_index == image_id)
            .ok_or_else(|| {
                c.err(
                    &format!("{f}.image_id"),
                    format!("no image with id {image_id}"),
                )
            })?;
        frame.instances.push(g);
    }
    Ok(frames)
}
