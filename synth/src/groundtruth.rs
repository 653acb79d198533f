//! Ground truth from an id buffer: one [`GtInstance`] per visible object of a view.

use nalgebra::Point3;

use ardet_core::BBox;

use crate::raster::{Renderer, Scene};
use crate::room::Room;
use ardet_session::GtInstance;

/// Ground-truth parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct GtConfig {
    /// Objects with fewer visible pixels are not annotated (16 px = a 4x4 sliver, below what
    /// a COCO annotator labels; COCO's "small" range starts at 0 but practically at ~10 px²).
    pub min_visible_px: u32,
}

impl Default for GtConfig {
    fn default() -> Self {
        GtConfig { min_visible_px: 16 }
    }
}

#[derive(Debug, Clone, Copy)]
struct Acc {
    n: u32,
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

/// Scratch for [`instances`], reused across frames.
#[derive(Debug, Clone, Default)]
pub struct GtScratch {
    acc: Vec<Acc>,
}

/// The ground-truth instances of the view just rendered by `renderer` (boxes in that view's
/// pixel frame: `[min x, min y, max x + 1, max y + 1]` of the visible pixels; area = visible
/// pixel count; `visible_fraction` = visible / silhouette pixels inside the image, so
/// truncation is reported by `truncated` and not counted as occlusion).
pub fn instances(
    renderer: &Renderer,
    scene: &Scene,
    room: &Room,
    camera_centre: &Point3<f64>,
    config: &GtConfig,
    scratch: &mut GtScratch,
    out: &mut Vec<GtInstance>,
) {
    let w = renderer.width();
    scratch.acc.clear();
    scratch.acc.resize(
        scene.meshes.len(),
        Acc {
            n: 0,
            x0: u32::MAX,
            y0: u32::MAX,
            x1: 0,
            y1: 0,
        },
    );
    for (y, row) in renderer.ids.chunks_exact(w.max(1) as usize).enumerate() {
        let y = y as u32;
        for (x, &id) in row.iter().enumerate() {
            if id == 0 {
                continue;
            }
            let Some(a) = scratch.acc.get_mut(id as usize - 1) else {
                continue;
            };
            let x = x as u32;
            a.n += 1;
            a.x0 = a.x0.min(x);
            a.x1 = a.x1.max(x);
            a.y0 = a.y0.min(y);
            a.y1 = a.y1.max(y);
        }
    }
    out.clear();
    for (mi, a) in scratch.acc.iter().enumerate() {
        if a.n < config.min_visible_px.max(1) {
            continue;
        }
        let Some(object_id) = scene.meshes[mi].object else {
            continue;
        };
        let Some(object) = room.objects.get(object_id as usize) else {
            continue;
        };
        let Some(category) = object.category else {
            continue;
        };
        let c_obj = object.world_from_object.inverse() * camera_centre;
        out.push(GtInstance {
            object_id,
            category,
            bbox: BBox {
                x0: a.x0 as f64,
                y0: a.y0 as f64,
                x1: a.x1 as f64 + 1.0,
                y1: a.y1 as f64 + 1.0,
            },
            area_px: a.n as f64,
            visible_fraction: (a.n as f64 / renderer.coverage[mi].max(1) as f64).min(1.0),
            truncated: renderer.truncated[mi],
            view_azimuth_rad: c_obj.x.atan2(c_obj.z),
            distance_m: (object.centre() - camera_centre).norm(),
            extent_m: object.extent_m,
        });
    }
}
