//! `ardet objects`: the object stage over one session folder, its objects next to the true
//! 3D boxes (synthetic rooms, or `annotations.json` of imported real data), and the figures:
//! an overlay of the projected 3D boxes with their ids (the paper's Fig. 7, with boxes) and a
//! top-down plot of the room.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ardet::objects::{ObjectBox, UpFrame};
use ardet_core::nalgebra::Point3;
use ardet_core::{Category, View};
use ardet_eval::boxes3d::{GravityBox, iou_3d};
use ardet_session::draw::{category_colour, draw_label, draw_line};
use ardet_session::image::write_png;
use ardet_session::{RgbImage, Session};
use serde::Serialize;

use crate::data::{DataSpec, DetectorSpec, load_sessions};
use crate::detection_pass::detect_session;
use crate::objects::{ObjectRecord, TruthRecord, track_session, truth_boxes};
use crate::scoring::view_gt;

/// One object with the true object it matches best (same label, highest 3D IoU).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ListedObject {
    /// The object.
    #[serde(flatten)]
    pub object: ObjectRecord,
    /// Id of the best-matching true object of its label, if any overlaps.
    pub true_id: Option<u32>,
    /// Its 3D IoU.
    pub iou_3d: Option<f64>,
}

/// What `ardet objects` found in one session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectsReport {
    /// The session folder's name.
    pub session: String,
    /// Frames run.
    pub frames: usize,
    /// Every object the stage kept, in id order.
    pub objects: Vec<ListedObject>,
    /// The true objects (empty when the session has none).
    pub truth: Vec<TruthRecord>,
    /// Where the truth came from: `synthetic`, `annotations.json` or `none`.
    pub truth_source: String,
}

/// Runs the object stage over the session in `dir` with `detector` (`scale_db`: a TOML
/// replacing the shipped database). Images are loaded when the detector or `images` needs
/// them.
pub fn objects_of_session(
    dir: &Path,
    detector: &DetectorSpec,
    scale_db: Option<&Path>,
    images: bool,
) -> Result<(Session, ObjectsReport)> {
    let spec = DataSpec {
        from: Some(dir.to_path_buf()),
        detector: detector.clone(),
        scale_db: scale_db.map(Path::to_path_buf),
        ..DataSpec::default()
    };
    let setup = spec.setup()?;
    let needs_images = images || matches!(detector, DetectorSpec::Onnx(_));
    let mut sessions = load_sessions(dir, needs_images)?;
    if sessions.len() != 1 {
        bail!(
            "{}: --session takes one session folder; this holds {} sessions",
            dir.display(),
            sessions.len()
        );
    }
    let session = sessions.remove(0);
    let recorded = detect_session(&setup, &session, 0, View::Upright)?;
    let tracker = track_session(&setup, &session, 0, &recorded, false, |_, _| Ok(()))?;
    // Imported real data describes its boxes in annotations.json (its `objects` use the
    // data set's own box convention); synthetic rooms in `objects`.
    let (truth, truth_source) = if dir.join(ardet_realdata::annotations::FILE_NAME).is_file() {
        (annotated_truth(dir)?, "annotations.json")
    } else if !session.objects.is_empty() {
        let gt = view_gt(&session, View::Upright, 0)?;
        (truth_boxes(&session, gt), "synthetic")
    } else {
        (Vec::new(), "none")
    };
    let objects = tracker
        .objects()
        .map(|o| {
            let object = ObjectRecord::of(o);
            let best = truth
                .iter()
                .filter(|t| t.category_id == object.category_id)
                .map(|t| (t.id, iou_3d(&gravity(&object), &truth_gravity(t))))
                .filter(|&(_, iou)| iou > 0.0)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            ListedObject {
                object,
                true_id: best.map(|b| b.0),
                iou_3d: best.map(|b| b.1),
            }
        })
        .collect();
    let name = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let report = ObjectsReport {
        session: name,
        frames: session.frames.len(),
        objects,
        truth,
        truth_source: truth_source.to_owned(),
    };
    Ok((session, report))
}

/// The true 3D boxes of an imported real session's `annotations.json`, one per object id
/// (its COCO-mappable objects only).
fn annotated_truth(dir: &Path) -> Result<Vec<TruthRecord>> {
    let a = ardet_realdata::annotations::Annotations::read(dir)?;
    let mut out: Vec<TruthRecord> = Vec::new();
    for f in &a.frames {
        for o in &f.objects {
            let Some(coco) = &o.coco else { continue };
            if out.iter().any(|t| t.id == o.id) {
                continue;
            }
            let category = Category::from_name(coco)
                .with_context(|| format!("{}: object {}", dir.display(), o.id))?;
            let [sx, sy, sz] = o.box_3d.size;
            out.push(TruthRecord {
                id: o.id,
                label: category.name().to_owned(),
                category_id: category.coco_id(),
                center: o.box_3d.center,
                // annotations.json: `[sx, sy, sz]` with `sz` vertical; ours `[w, h, d]`.
                size: [sx, sz, sy],
                yaw: o.box_3d.yaw,
            });
        }
    }
    out.sort_by_key(|t| t.id);
    Ok(out)
}

fn gravity(o: &ObjectRecord) -> GravityBox {
    GravityBox {
        center: o.center,
        size: o.size,
        yaw: o.yaw,
    }
}

fn truth_gravity(t: &TruthRecord) -> GravityBox {
    GravityBox {
        center: t.center,
        size: t.size,
        yaw: t.yaw,
    }
}

fn object_box(center: [f64; 3], size: [f64; 3], yaw: f64) -> ObjectBox {
    ObjectBox {
        center: Point3::from(center),
        size,
        yaw,
    }
}

/// The 12 edges of a box as corner index pairs (corners: bottom face, then top face).
const EDGES: [(usize, usize); 12] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 0),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 4),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

impl ObjectsReport {
    /// The objects as text: one line per object with its matched true object.
    pub fn text(&self) -> String {
        let mut t = format!(
            "{}: {} frames, {} objects ({} confirmed), truth: {} ({} objects)\n",
            self.session,
            self.frames,
            self.objects.len(),
            self.objects
                .iter()
                .filter(|o| o.object.state == "confirmed")
                .count(),
            self.truth_source,
            self.truth.len()
        );
        t.push_str("    id label          state      views score  centre (x, y, z) m        size (w, h, d) m      yaw°   true id  IoU3D\n");
        for o in &self.objects {
            let r = &o.object;
            t.push_str(&format!(
                "  {:4} {:14} {:10} {:5} {:5.2}  ({:6.2}, {:5.2}, {:6.2})  ({:4.2}, {:4.2}, {:4.2})  {:6.1}  {:>7}  {}\n",
                r.id,
                r.label,
                r.state,
                r.views,
                r.score,
                r.center[0],
                r.center[1],
                r.center[2],
                r.size[0],
                r.size[1],
                r.size[2],
                r.yaw.to_degrees(),
                o.true_id.map_or("-".into(), |i| i.to_string()),
                o.iou_3d.map_or("-".into(), |v| format!("{v:.2}")),
            ));
        }
        if !self.truth.is_empty() {
            t.push_str("  true objects:\n");
            for g in &self.truth {
                t.push_str(&format!(
                    "  {:4} {:14}                         ({:6.2}, {:5.2}, {:6.2})  ({:4.2}, {:4.2}, {:4.2})  {:6.1}\n",
                    g.id,
                    g.label,
                    g.center[0],
                    g.center[1],
                    g.center[2],
                    g.size[0],
                    g.size[1],
                    g.size[2],
                    g.yaw.to_degrees()
                ));
            }
        }
        t
    }

    /// Writes `objects.json`, `overlay_<frame>.png` (when a frame has an image) and
    /// `top_down.png` into `dir`; returns the file names in the order written.
    pub fn write_files(&self, session: &Session, dir: &Path) -> Result<Vec<PathBuf>> {
        let mut wrote = vec![PathBuf::from("objects.json")];
        let path = dir.join("objects.json");
        std::fs::write(&path, serde_json::to_string_pretty(self)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
        if let Some((frame, img)) = self.overlay(session)? {
            let name = PathBuf::from(format!("overlay_{frame:05}.png"));
            write_png(&dir.join(&name), &img)?;
            wrote.push(name);
        }
        write_png(&dir.join("top_down.png"), &self.top_down(session))?;
        wrote.push("top_down.png".into());
        Ok(wrote)
    }

    /// The frame to draw — the one whose camera sees the most reported objects' centres within
    /// 5 m (ties: the earliest) — with the reported objects' projected boxes and ids (true boxes
    /// in white; tentative objects too when nothing was confirmed).
    pub fn overlay(&self, session: &Session) -> Result<Option<(u64, RgbImage)>> {
        let up = UpFrame::y_up();
        let k = session.intrinsics;
        let (w, h) = k.size();
        let reported: Vec<&ObjectRecord> = self
            .objects
            .iter()
            .map(|o| &o.object)
            .filter(|o| o.state != "tentative")
            .collect();
        let mut best: Option<(usize, usize)> = None;
        for (i, f) in session.frames.iter().enumerate() {
            if f.image.is_none() {
                continue;
            }
            let inv = f.world_from_camera.inverse();
            let n = reported
                .iter()
                .filter(|o| {
                    let p = inv * Point3::from(o.center);
                    p.z > 0.1 && p.z < 5.0 && {
                        let (u, v) = (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy);
                        (0.0..w).contains(&u) && (0.0..h).contains(&v)
                    }
                })
                .count();
            if best.is_none_or(|(_, m)| n > m) {
                best = Some((i, n));
            }
        }
        let Some((i, _)) = best else { return Ok(None) };
        let f = &session.frames[i];
        let Some(mut img) = f.image.clone() else {
            return Ok(None);
        };
        let inv = f.world_from_camera.inverse();
        let project = |p: &Point3<f64>| {
            let q = inv * p;
            (q.z > 0.05).then(|| [k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy])
        };
        let mut draw_box = |b: &ObjectBox, c: [u8; 3], thickness: i64| -> Option<[f64; 2]> {
            let corners = b.corners(&up).map(|p| project(&p));
            for (a, z) in EDGES {
                if let (Some(a), Some(z)) = (corners[a], corners[z]) {
                    draw_line(&mut img, a, z, thickness, c);
                }
            }
            corners[4..]
                .iter()
                .flatten()
                .copied()
                .reduce(|a, b| if b[1] < a[1] { b } else { a })
        };
        for t in &self.truth {
            draw_box(&object_box(t.center, t.size, t.yaw), [255, 255, 255], 1);
        }
        // The reported objects; tentative ones (1 px) only when nothing was confirmed (a short
        // session, such as the three ScanNet frames).
        let nothing_reported = reported.is_empty();
        let mut labels = Vec::new();
        for o in self
            .objects
            .iter()
            .map(|o| &o.object)
            .filter(|o| nothing_reported || o.state != "tentative")
        {
            let Ok(c) = Category::from_name(&o.label) else {
                continue;
            };
            let colour = category_colour(c);
            let thickness = if o.state == "tentative" { 1 } else { 2 };
            if let Some(top) = draw_box(&object_box(o.center, o.size, o.yaw), colour, thickness) {
                labels.push((top, format!("ID{} {}", o.id, o.label), colour));
            }
        }
        for (top, text, colour) in labels {
            draw_label(
                &mut img,
                top[0] as i64,
                top[1] as i64 - 10,
                &text,
                [0, 0, 0],
                colour,
            );
        }
        Ok(Some((f.index, img)))
    }

    /// The top-down plot: the camera path (grey), true footprints (black), the objects'
    /// footprints in their label's colour with their ids; a 1 m grid; x to the right, z down.
    pub fn top_down(&self, session: &Session) -> RgbImage {
        const SIZE: u32 = 720;
        const MARGIN: f64 = 40.0;
        let up = UpFrame::y_up();
        let boxes: Vec<ObjectBox> = self
            .truth
            .iter()
            .map(|t| object_box(t.center, t.size, t.yaw))
            .chain(
                self.objects
                    .iter()
                    .map(|o| object_box(o.object.center, o.object.size, o.object.yaw)),
            )
            .collect();
        let mut xs: Vec<f64> = Vec::new();
        let mut zs: Vec<f64> = Vec::new();
        for b in &boxes {
            for c in b.corners(&up) {
                xs.push(c.x);
                zs.push(c.z);
            }
        }
        for f in &session.frames {
            xs.push(f.world_from_camera.translation.x);
            zs.push(f.world_from_camera.translation.z);
        }
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1, z0, z1) = (lo(&xs), hi(&xs), lo(&zs), hi(&zs));
        let blank = |h: u32| RgbImage {
            width: SIZE,
            height: h,
            data: vec![255; (3 * SIZE * h) as usize],
        };
        if !(x0.is_finite() && z0.is_finite()) {
            return blank(SIZE);
        }
        // Metres to pixels: the larger side fills the width; the height follows the room.
        let span = (x1 - x0).max(z1 - z0).max(1.0);
        let s = (SIZE as f64 - 2.0 * MARGIN) / span;
        let height = ((z1 - z0) * s + 2.0 * MARGIN)
            .ceil()
            .clamp(120.0, SIZE as f64) as u32;
        let mut img = blank(height);
        let to_px = |x: f64, z: f64| [MARGIN + (x - x0) * s, MARGIN + (z - z0) * s];
        // Grid lines every 1 m, or every 10^k m on a larger plot: at most ~50 lines a side,
        // whatever the extent an outlier gives the plot.
        let step = 10f64.powi((span / 50.0).log10().ceil().max(0.0) as i32);
        let mut g = (x0 / step).floor() * step;
        while g <= x1 + step {
            draw_line(
                &mut img,
                to_px(g, z0 - step),
                to_px(g, z1 + step),
                1,
                [225, 225, 225],
            );
            g += step;
        }
        let mut g = (z0 / step).floor() * step;
        while g <= z1 + step {
            draw_line(
                &mut img,
                to_px(x0 - step, g),
                to_px(x1 + step, g),
                1,
                [225, 225, 225],
            );
            g += step;
        }
        for pair in session.frames.windows(2) {
            let (a, b) = (
                &pair[0].world_from_camera.translation,
                &pair[1].world_from_camera.translation,
            );
            draw_line(
                &mut img,
                to_px(a.x, a.z),
                to_px(b.x, b.z),
                2,
                [150, 150, 150],
            );
        }
        let footprint = |img: &mut RgbImage, b: &ObjectBox, c: [u8; 3], t: i64| {
            let corners = b.corners(&up);
            for i in 0..4 {
                let (a, z) = (corners[i], corners[(i + 1) % 4]);
                draw_line(img, to_px(a.x, a.z), to_px(z.x, z.z), t, c);
            }
        };
        for t in &self.truth {
            footprint(&mut img, &object_box(t.center, t.size, t.yaw), [0, 0, 0], 1);
        }
        for o in self
            .objects
            .iter()
            .map(|o| &o.object)
            .filter(|o| o.state != "tentative")
        {
            let Ok(c) = Category::from_name(&o.label) else {
                continue;
            };
            let colour = category_colour(c);
            footprint(&mut img, &object_box(o.center, o.size, o.yaw), colour, 2);
            let [u, v] = to_px(o.center[0], o.center[2]);
            draw_label(
                &mut img,
                u as i64 - 6,
                v as i64 - 4,
                &o.id.to_string(),
                [0, 0, 0],
                colour,
            );
        }
        draw_label(
            &mut img,
            8,
            8,
            &format!(
                "{} TOP DOWN  X RIGHT  Z DOWN  GRID {step} M  BLACK TRUE  COLOUR ESTIMATED",
                self.session
            ),
            [0, 0, 0],
            [255, 255, 255],
        );
        img
    }
}
