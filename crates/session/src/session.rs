//! The session data model and its on-disk format (spec §6), shared by synthetic sessions
//! and real recordings.
//!
//! A session folder holds:
//! - `session.json`: `{"format": "ardet-session", "version": 1, "intrinsics": {fx, fy, cx,
//!   cy, width, height}, "image_size": [w, h], "conventions": {...}, "n_frames", optional
//!   "seed", "room_size_m", "dataset", "objects"}`. `dataset` names where a real recording
//!   comes from (e.g. `"sunrgbd"`, `"scannet"`); synthetic sessions have none;
//! - `frames.jsonl`: one JSON object per line and frame: `index`, `timestamp_s`,
//!   `world_from_camera` as `{"rotation_xyzw": [x, y, z, w], "translation_m": [x, y, z]}` (a
//!   unit quaternion and the camera centre; OpenCV camera; the VIO estimate), `gravity` as
//!   `{"in_camera": [x, y, z]}` or `{"in_world": [x, y, z]}` (unit, pointing down),
//!   `points_in_world` as `[[x, y, z], ...]` (metres, same world as the pose), `image`
//!   (path relative to the folder, or null), optional `depth` (absent or null when the frame
//!   has no depth map, else `{"path": "depth/NNNNNN.png", "intrinsics": {fx, fy, cx, cy,
//!   width, height}}`: the depth camera's `K_d` and size, same pose as the colour camera), and
//!   for synthetic sessions `truth` (true pose, drift, true roll θ and gravity, upright view
//!   intrinsics, hold mode);
//! - `images/NNNNNN.png` (RGB8), when rendered; imported real sessions keep their JPEGs
//!   (`images/NNNNNN.jpg`; [`read_png`] recognises the format by content);
//! - `depth/NNNNNN.png`, when a frame has a depth map: a 16-bit greyscale PNG of depth along
//!   the optical axis in millimetres, rounded to the nearest millimetre; `0` is a hole (no
//!   depth; also written for non-finite or non-positive values and for depths above
//!   65.535 m, which 16 bits cannot hold). Its size must equal the declared
//!   `depth.intrinsics` width and height. Depth is geometry, like the points: [`Session::read`]
//!   always loads it;
//! - `gt_original.json`, `gt_upright.json`: COCO instances (see [`crate::coco`]), optional;
//! - `detections.jsonl`: a detector's output per frame and view, optional (see
//!   [`crate::detections`]; `ardet synth --detections` writes the simulated detector's).
//!
//! Readers reject a wrong format name or version, a truncated line, a missing field, a
//! non-finite or ill-typed number, naming the file, the line and the field.
//!
//! Paths inside a session (`image`, `depth.path`) are relative to the session folder, use
//! `/` separators and may not be absolute or contain `..`: a session file never reaches
//! outside its folder. Both the reader and the writer refuse other paths.

use std::io::Write;
use std::path::{Path, PathBuf};

use ardet_core::{ArFrame, Gravity, Intrinsics};
use nalgebra::Isometry3;
use serde_json::{Value, json};

use crate::error::{Result, SessionError, io_err};
use crate::format::{
    FORMAT_NAME, FORMAT_VERSION, check_safe_path, depth_file_name, image_file_name,
};
use crate::gt::FrameGt;
use crate::image::{DepthMap, read_depth_png, read_png, write_depth_png, write_png};
use crate::lines::{At, FormatLine, FrameLine, HeaderFile};
pub use crate::model::{FrameTruth, HoldMode, ObjectInfo, SessionFrame};

impl SessionFrame {
    /// The [`ArFrame`] of this frame (borrowing its points, image and depth map, if present).
    pub fn ar_frame(&self, intrinsics: &Intrinsics) -> Result<ArFrame<'_>> {
        let mut f = ArFrame::new(*intrinsics, self.world_from_camera, self.gravity)
            .with_index(self.index)
            .with_timestamp_s(self.timestamp_s)
            .with_points(&self.points_in_world);
        if let Some(img) = &self.image {
            f = f.with_image(img.view()?);
        }
        if let Some(depth) = &self.depth {
            f = f.with_depth(depth.view()?);
        }
        Ok(f)
    }
}

/// A session: intrinsics, frames, optional ground truth and objects.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// Intrinsics of the original images.
    pub intrinsics: Intrinsics,
    /// The seed that generated it (synthetic sessions).
    pub seed: Option<u64>,
    /// Room size `[W, H, D]` (synthetic sessions).
    pub room_size_m: Option<[f64; 3]>,
    /// The frames.
    pub frames: Vec<SessionFrame>,
    /// Ground truth of the original views, one per frame.
    pub gt_original: Option<Vec<FrameGt>>,
    /// Ground truth of the true upright views, one per frame.
    pub gt_upright: Option<Vec<FrameGt>>,
    /// The room's objects (synthetic sessions; imported real sessions list their annotated
    /// objects).
    pub objects: Vec<ObjectInfo>,
    /// Where a real recording comes from (`"sunrgbd"`, `"scannet"`, …); `None` for synthetic
    /// sessions.
    pub dataset: Option<String>,
}

fn pose_json(field: &str, p: &Isometry3<f64>) -> Result<Value> {
    let q = p.rotation.quaternion();
    let t = p.translation.vector;
    let vals = [q.i, q.j, q.k, q.w, t.x, t.y, t.z];
    check_finite_all(field, &vals)?;
    Ok(json!({"rotation_xyzw": [q.i, q.j, q.k, q.w], "translation_m": [t.x, t.y, t.z]}))
}

fn check_finite_all(field: &str, vals: &[f64]) -> Result<()> {
    if let Some(i) = vals.iter().position(|v| !v.is_finite()) {
        return Err(SessionError::Format {
            path: PathBuf::new(),
            line: 0,
            field: format!("{field}[{i}]"),
            reason: format!("not finite ({}) — refusing to write", vals[i]),
        });
    }
    Ok(())
}

fn intrinsics_json(k: &Intrinsics) -> Value {
    json!({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy, "width": k.width, "height": k.height})
}

fn hold_name(h: HoldMode) -> &'static str {
    match h {
        HoldMode::Portrait => "portrait",
        HoldMode::Landscape => "landscape",
        HoldMode::LandscapeFlipped => "landscape_flipped",
        HoldMode::Tilted => "tilted",
    }
}

impl SessionFrame {
    /// This frame as one `frames.jsonl` line (no newline).
    pub fn to_json_line(&self) -> Result<String> {
        let (gname, g) = match self.gravity {
            Gravity::InCamera(g) => ("in_camera", g),
            Gravity::InWorld(g) => ("in_world", g),
        };
        check_finite_all("gravity", g.as_slice())?;
        check_finite_all("timestamp_s", &[self.timestamp_s])?;
        let mut pts = Vec::with_capacity(self.points_in_world.len());
        for (i, p) in self.points_in_world.iter().enumerate() {
            check_finite_all(&format!("points_in_world[{i}]"), p.coords.as_slice())?;
            pts.push(json!([p.x, p.y, p.z]));
        }
        if let Some(rel) = &self.image_path {
            check_safe_path("image", rel)?;
        }
        let mut v = json!({
            "index": self.index,
            "timestamp_s": self.timestamp_s,
            "world_from_camera": pose_json("world_from_camera", &self.world_from_camera)?,
            "gravity": {gname: [g.x, g.y, g.z]},
            "points_in_world": pts,
            "image": self.image_path,
        });
        match (&self.depth, &self.depth_path) {
            (Some(d), _) => {
                let rel = self.depth_file();
                check_safe_path("depth.path", &rel)?;
                v["depth"] = json!({"path": rel, "intrinsics": intrinsics_json(&d.intrinsics)});
            }
            (None, Some(_)) => {
                return Err(SessionError::Format {
                    path: PathBuf::new(),
                    line: 0,
                    field: "depth".into(),
                    reason: "depth_path is set but the depth map is not — refusing to write".into(),
                });
            }
            (None, None) => {}
        }
        if let Some(t) = &self.truth {
            check_finite_all("truth.roll_rad", &[t.roll_rad])?;
            check_finite_all("truth.upright_roll_rad", &[t.upright_roll_rad])?;
            check_finite_all("truth.gravity_in_camera", t.gravity_in_camera.as_slice())?;
            v["truth"] = json!({
                "world_from_camera": pose_json("truth.world_from_camera", &t.world_from_camera)?,
                "vio_from_true": pose_json("truth.vio_from_true", &t.vio_from_true)?,
                "roll_rad": t.roll_rad,
                "upright_roll_rad": t.upright_roll_rad,
                "gravity_in_camera": [t.gravity_in_camera.x, t.gravity_in_camera.y, t.gravity_in_camera.z],
                "hold": hold_name(t.hold),
                "upright_intrinsics": intrinsics_json(&t.upright_intrinsics),
            });
        }
        Ok(v.to_string())
    }
}

impl SessionFrame {
    /// The depth file this frame writes: `depth_path`, or [`depth_file_name`] of its index.
    fn depth_file(&self) -> String {
        self.depth_path
            .clone()
            .unwrap_or_else(|| depth_file_name(self.index))
    }
}

impl Session {
    /// `session.json` as a JSON value.
    pub fn header_json(&self) -> Result<Value> {
        let k = &self.intrinsics;
        let mut v = json!({
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "intrinsics": intrinsics_json(k),
            "image_size": [k.width, k.height],
            "n_frames": self.frames.len(),
            "conventions": {
                "units": "metres, seconds, radians",
                "camera": "OpenCV: x right, y down, z forward; pixel (0,0) is the top-left pixel's corner",
                "world_from_camera": "rotation_xyzw: unit quaternion [x, y, z, w]; translation_m: camera centre in the world",
                "gravity": "unit vector pointing down, in_camera (OpenCV camera frame) or in_world",
                "world": "the tracker's (VIO) world, gravity-aligned, +y up; truth.* use the true room world",
            },
        });
        if let Some(seed) = self.seed {
            v["seed"] = json!(seed);
        }
        if let Some(d) = &self.dataset {
            v["dataset"] = json!(d);
        }
        if let Some(s) = self.room_size_m {
            check_finite_all("room_size_m", &s)?;
            v["room_size_m"] = json!(s);
        }
        if !self.objects.is_empty() {
            let mut objs = Vec::with_capacity(self.objects.len());
            for o in &self.objects {
                check_finite_all("objects.extent_m", &o.extent_m)?;
                objs.push(json!({
                    "id": o.id,
                    "name": o.name,
                    "category": o.category.map(|c| c.name()),
                    "category_id": o.category.map(|c| c.coco_id()),
                    "extent_m": o.extent_m,
                    "world_from_object": pose_json("objects.world_from_object", &o.world_from_object)?,
                }));
            }
            v["objects"] = Value::Array(objs);
        }
        Ok(v)
    }

    /// Writes the session folder (created if needed): `session.json`, `frames.jsonl`, the
    /// images of frames that hold one (as PNG), their depth maps (16-bit PNG, millimetres),
    /// and the COCO ground truth when present.
    /// Deterministic: the same session gives the same bytes.
    ///
    /// The files are written in place, one after the other: a failure or a kill part-way
    /// leaves a partial folder, and files already in `dir` that this session does not write
    /// stay. For an all-or-nothing write, write into a fresh folder beside the target and
    /// rename it into place, as every `ardet` command does with its `--out`
    /// (`crates/experiment/src/output.rs`).
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let header = serde_json::to_string_pretty(&self.header_json()?).map_err(|e| {
            SessionError::Format {
                path: dir.join("session.json"),
                line: 0,
                field: String::new(),
                reason: e.to_string(),
            }
        })?;
        let p = dir.join("session.json");
        std::fs::write(&p, header + "\n").map_err(io_err(&p))?;
        let p = dir.join("frames.jsonl");
        let file = std::fs::File::create(&p).map_err(io_err(&p))?;
        let mut w = std::io::BufWriter::new(file);
        for f in &self.frames {
            let line = f
                .to_json_line()
                .map_err(|e| with_path(e, &p, f.index as usize + 1))?;
            w.write_all(line.as_bytes())
                .and_then(|_| w.write_all(b"\n"))
                .map_err(io_err(&p))?;
        }
        w.flush().map_err(io_err(&p))?;
        for f in &self.frames {
            if let (Some(img), Some(rel)) = (&f.image, &f.image_path) {
                write_png(&dir.join(rel), img)?;
            }
            if let Some(d) = &f.depth {
                write_depth_png(&dir.join(f.depth_file()), d)?;
            }
        }
        let file_name = |index: u64| {
            self.frames
                .iter()
                .find(|fr| fr.index == index)
                .and_then(|fr| fr.image_path.clone())
                .unwrap_or_else(|| image_file_name(index))
        };
        if let Some(gt) = &self.gt_original {
            crate::coco::write(&dir.join("gt_original.json"), gt, "original", &file_name)?;
        }
        if let Some(gt) = &self.gt_upright {
            crate::coco::write(&dir.join("gt_upright.json"), gt, "upright", &file_name)?;
        }
        Ok(())
    }

    /// Reads a session folder. Images are loaded when `load_images` (else only their paths);
    /// depth maps are always loaded (they are geometry, like the points); the COCO ground
    /// truth is read when present.
    pub fn read(dir: &Path, load_images: bool) -> Result<Session> {
        let hp = dir.join("session.json");
        let text = ardet_core::limits::read_text_file(&hp, ardet_core::limits::MAX_TEXT_FILE_BYTES)
            .map_err(io_err(&hp))?;
        let at = At { path: &hp, line: 0 };
        if !text.trim_start().starts_with('{') {
            return Err(at.err("", "expected a JSON object".into()));
        }
        let FormatLine { format, version } = at.parse(&text)?;
        if format != FORMAT_NAME {
            return Err(at.err("format", format!("{format:?} is not {FORMAT_NAME:?}")));
        }
        if version != FORMAT_VERSION {
            return Err(SessionError::Version {
                path: hp.clone(),
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let header: HeaderFile = at.parse(&text)?;
        let (intrinsics, objects) = header.model(at)?;
        let (seed, dataset, room_size_m) = (header.seed, header.dataset, header.room_size_m);
        let fp = dir.join("frames.jsonl");
        let file = std::fs::File::open(&fp).map_err(io_err(&fp))?;
        let mut frames: Vec<SessionFrame> = Vec::new();
        let mut reader = std::io::BufReader::new(file);
        let mut line = String::new();
        let mut line_no = 0;
        while ardet_core::limits::read_line_limited(&mut reader, &mut line).map_err(|e| {
            SessionError::Format {
                path: fp.clone(),
                line: line_no + 1,
                field: String::new(),
                reason: e.to_string(),
            }
        })? {
            line_no += 1;
            if line.trim().is_empty() {
                continue;
            }
            let at = At {
                path: &fp,
                line: line_no,
            };
            if !line.trim_start().starts_with('{') {
                return Err(at.err("", "expected a JSON object".into()));
            }
            let parsed: FrameLine = at.parse(&line).map_err(|e| match e {
                // A line cut short reads as JSON ending early: say so.
                SessionError::Format {
                    path,
                    line,
                    field,
                    reason,
                } if reason.contains("EOF while parsing") => SessionError::Format {
                    path,
                    line,
                    field,
                    reason: format!("{reason} (truncated line?)"),
                },
                other => other,
            })?;
            let (mut frame, depth) = parsed.model(at)?;
            // Lookups go by index (COCO image ids, recorded detections): a duplicate or a
            // step back would silently pair a frame with another frame's data.
            if let Some(prev) = frames.last()
                && frame.index <= prev.index
            {
                return Err(at.err(
                    "index",
                    format!(
                        "{} after {}: frame indices must be unique and increasing",
                        frame.index, prev.index
                    ),
                ));
            }
            if load_images && let Some(rel) = &frame.image_path {
                frame.image = Some(read_png(&dir.join(rel))?);
            }
            if let Some((rel, k)) = depth {
                frame.depth = Some(depth_map(at, dir, &rel, k)?);
                frame.depth_path = Some(rel);
            }
            frames.push(frame);
        }
        let n_frames = header.n_frames;
        if n_frames != frames.len() as u64 {
            return Err(SessionError::Format {
                path: fp,
                line: frames.len(),
                field: "n_frames".into(),
                reason: format!(
                    "session.json says {n_frames} frames, frames.jsonl holds {} (truncated file?)",
                    frames.len()
                ),
            });
        }
        let gt = |name: &str| -> Result<Option<Vec<FrameGt>>> {
            let p = dir.join(name);
            if p.exists() {
                crate::coco::read(&p).map(Some)
            } else {
                Ok(None)
            }
        };
        Ok(Session {
            intrinsics,
            seed,
            room_size_m,
            frames,
            gt_original: gt("gt_original.json")?,
            gt_upright: gt("gt_upright.json")?,
            objects,
            dataset,
        })
    }
}

fn with_path(e: SessionError, path: &Path, line: usize) -> SessionError {
    match e {
        SessionError::Format { field, reason, .. } => SessionError::Format {
            path: path.to_path_buf(),
            line,
            field,
            reason,
        },
        other => other,
    }
}

/// Loads a declared depth map, checking its size against the declared intrinsics.
fn depth_map(at: At<'_>, dir: &Path, rel: &str, k: Intrinsics) -> Result<DepthMap> {
    let p = dir.join(rel);
    let (w, h, data_m) = read_depth_png(&p).map_err(|e| match e {
        SessionError::Image { reason, .. } => at.err("depth.path", format!("{rel}: {reason}")),
        SessionError::Io { source, .. } => at.err("depth.path", format!("{rel}: {source}")),
        other => other,
    })?;
    if w != k.width {
        return Err(at.err(
            "depth.intrinsics.width",
            format!("{rel} is {w} px wide, the frame declares {}", k.width),
        ));
    }
    if h != k.height {
        return Err(at.err(
            "depth.intrinsics.height",
            format!("{rel} is {h} px high, the frame declares {}", k.height),
        ));
    }
    Ok(DepthMap {
        intrinsics: k,
        data_m,
    })
}
