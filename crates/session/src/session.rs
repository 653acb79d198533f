//! The session data model and its on-disk format (DESIGN §6), shared by synthetic sessions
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

use ardet_core::{ArFrame, Category, DepthView, Gravity, ImageView, Intrinsics};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::{Value, json};

use crate::error::{Result, SynthError, io_err};
use crate::gt::GtInstance;
use crate::trajectory::HoldMode;

/// The format name in `session.json`.
pub const FORMAT_NAME: &str = "ardet-session";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u64 = 1;

/// A tightly packed RGB8 image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `3 · width · height` bytes, row-major.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// A borrowed view for [`ArFrame`].
    pub fn view(&self) -> Result<ImageView<'_>> {
        Ok(ImageView::rgb8(&self.data, self.width, self.height)?)
    }
}

/// A metric depth map registered to a frame's colour camera (same pose, own intrinsics).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthMap {
    /// The depth camera's intrinsics `K_d`; its width and height are the map's size.
    pub intrinsics: Intrinsics,
    /// `width · height` values, row-major: metres along the optical axis (camera `z`),
    /// `0` = hole (no depth).
    pub data_m: Vec<f32>,
}

impl DepthMap {
    /// A borrowed view for [`ArFrame::with_depth`] (fails when the buffer length does not
    /// match the intrinsics' size).
    pub fn view(&self) -> Result<DepthView<'_>> {
        Ok(DepthView::new(&self.data_m, self.intrinsics)?)
    }
}

/// What only a simulator knows about a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTruth {
    /// True pose in the true (room) world.
    pub world_from_camera: Isometry3<f64>,
    /// The drift: VIO world from true world.
    pub vio_from_true: Isometry3<f64>,
    /// True roll θ = atan2(gx, gy) of the true gravity in the camera (what the detector's
    /// roll-dependent misses depend on).
    pub roll_rad: f64,
    /// True gravity direction in the camera frame.
    pub gravity_in_camera: Vector3<f64>,
    /// How the phone is held.
    pub hold: HoldMode,
    /// Roll θ of the upright view `gt_upright` is labelled in: what the orientation stage
    /// (`ardet_orient::GravityOrientation`, default threshold) computes from the recorded noisy
    /// gravity, with its hold rule — the frame the pipeline's detector sees, as the paper
    /// labelled its rotation-corrected images. `roll_rad − upright_roll_rad` is the residual roll
    /// of the content in that view.
    pub upright_roll_rad: f64,
    /// `K'` and canvas size of the upright view (the frame of `gt_upright`).
    pub upright_intrinsics: Intrinsics,
}

/// One frame of a session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionFrame {
    /// Frame index.
    pub index: u64,
    /// Capture time, seconds.
    pub timestamp_s: f64,
    /// The tracker's pose estimate (VIO world, OpenCV camera).
    pub world_from_camera: Isometry3<f64>,
    /// The gravity the pipeline uses (noisy, camera frame for synthetic sessions).
    pub gravity: Gravity,
    /// The tracker's sparse points of this frame, VIO world.
    pub points_in_world: Vec<Point3<f64>>,
    /// Image path relative to the session folder, when there is an image file.
    pub image_path: Option<String>,
    /// The image, when loaded or rendered.
    pub image: Option<RgbImage>,
    /// Depth map path relative to the session folder (written as
    /// [`depth_file_name`] when `depth` is set and this is `None`).
    pub depth_path: Option<String>,
    /// The depth map, when the frame has one (always loaded by [`Session::read`]).
    pub depth: Option<DepthMap>,
    /// Simulator truth (synthetic sessions only).
    pub truth: Option<FrameTruth>,
}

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

/// Ground truth of one view of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameGt {
    /// Frame index (the COCO image id).
    pub frame_index: u64,
    /// Width of the view's image.
    pub width: u32,
    /// Height of the view's image.
    pub height: u32,
    /// Visible instances, by object id.
    pub instances: Vec<GtInstance>,
}

/// One object of a synthetic room.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInfo {
    /// Object id (as in [`GtInstance::object_id`]).
    pub id: u32,
    /// Model name.
    pub name: String,
    /// COCO category, `None` for clutter.
    pub category: Option<Category>,
    /// `[width, depth, height]`, metres.
    pub extent_m: [f64; 3],
    /// Pose in the true world.
    pub world_from_object: Isometry3<f64>,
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

/// The image file name of frame `index`.
pub fn image_file_name(index: u64) -> String {
    format!("images/{index:06}.png")
}

/// The depth map file name of frame `index`.
pub fn depth_file_name(index: u64) -> String {
    format!("depth/{index:06}.png")
}

/// Why `rel` is not a safe path inside a session folder (relative, `/`-separated, no `..`,
/// not absolute, not empty), or `None` when it is.
pub fn unsafe_relative_path(rel: &str) -> Option<&'static str> {
    use std::path::Component;
    if rel.is_empty() {
        return Some("empty path");
    }
    if rel.starts_with('/') || rel.contains('\\') || rel.contains(':') {
        return Some("absolute or not a '/'-separated relative path");
    }
    for c in Path::new(rel).components() {
        match c {
            Component::ParentDir => return Some("contains a '..' component"),
            Component::RootDir | Component::Prefix(_) => return Some("absolute path"),
            Component::CurDir | Component::Normal(_) => {}
        }
    }
    None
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
        return Err(SynthError::Format {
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
                return Err(SynthError::Format {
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

fn check_safe_path(field: &str, rel: &str) -> Result<()> {
    match unsafe_relative_path(rel) {
        None => Ok(()),
        Some(why) => Err(SynthError::Format {
            path: PathBuf::new(),
            line: 0,
            field: field.to_owned(),
            reason: format!("{rel:?}: {why} (session paths stay inside the session folder)"),
        }),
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
    /// (`crates/cli/src/output.rs`).
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let header =
            serde_json::to_string_pretty(&self.header_json()?).map_err(|e| SynthError::Format {
                path: dir.join("session.json"),
                line: 0,
                field: String::new(),
                reason: e.to_string(),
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
        if let Some(gt) = &self.gt_original {
            crate::coco::write(&dir.join("gt_original.json"), gt, self, "original")?;
        }
        if let Some(gt) = &self.gt_upright {
            crate::coco::write(&dir.join("gt_upright.json"), gt, self, "upright")?;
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
        let root: Value = serde_json::from_str(&text).map_err(|e| SynthError::Format {
            path: hp.clone(),
            line: e.line(),
            field: String::new(),
            reason: e.to_string(),
        })?;
        let c = Ctx { path: &hp, line: 0 };
        let format = c.str(c.get(&root, "", "format")?, "format")?;
        if format != FORMAT_NAME {
            return Err(c.err("format", format!("{format:?} is not {FORMAT_NAME:?}")));
        }
        let version = c.u64(c.get(&root, "", "version")?, "version")?;
        if version != FORMAT_VERSION {
            return Err(SynthError::Version {
                path: hp.clone(),
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let intrinsics = c.intrinsics(c.get(&root, "", "intrinsics")?, "intrinsics")?;
        let seed = root.get("seed").map(|v| c.u64(v, "seed")).transpose()?;
        let dataset = match root.get("dataset") {
            None | Some(Value::Null) => None,
            Some(v) => Some(c.str(v, "dataset")?.to_owned()),
        };
        let room_size_m = root
            .get("room_size_m")
            .map(|v| c.vec_n::<3>(v, "room_size_m"))
            .transpose()?;
        let mut objects = Vec::new();
        if let Some(objs) = root.get("objects") {
            let arr = objs
                .as_array()
                .ok_or_else(|| c.err("objects", "not an array".into()))?;
            for (i, o) in arr.iter().enumerate() {
                let f = format!("objects[{i}]");
                objects.push(ObjectInfo {
                    id: c.u32(c.get(o, &f, "id")?, &format!("{f}.id"))?,
                    name: c
                        .str(c.get(o, &f, "name")?, &format!("{f}.name"))?
                        .to_owned(),
                    category: match c.get(o, &f, "category")? {
                        Value::Null => None,
                        v => Some(c.category(v, &format!("{f}.category"))?),
                    },
                    extent_m: c.vec_n::<3>(c.get(o, &f, "extent_m")?, &format!("{f}.extent_m"))?,
                    world_from_object: c.pose(
                        c.get(o, &f, "world_from_object")?,
                        &format!("{f}.world_from_object"),
                    )?,
                });
            }
        }
        let fp = dir.join("frames.jsonl");
        let file = std::fs::File::open(&fp).map_err(io_err(&fp))?;
        let mut frames: Vec<SessionFrame> = Vec::new();
        let mut reader = std::io::BufReader::new(file);
        let mut line = String::new();
        let mut line_no = 0;
        while ardet_core::limits::read_line_limited(&mut reader, &mut line).map_err(|e| {
            SynthError::Format {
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
            let c = Ctx {
                path: &fp,
                line: line_no,
            };
            let v: Value = serde_json::from_str(&line)
                .map_err(|e| c.err("", format!("invalid JSON (truncated line?): {e}")))?;
            let mut frame = c.frame(&v)?;
            // Lookups go by index (COCO image ids, recorded detections): a duplicate or a
            // step back would silently pair a frame with another frame's data.
            if let Some(prev) = frames.last()
                && frame.index <= prev.index
            {
                return Err(c.err(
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
            if let Some((rel, k)) = c.depth_decl(&v)? {
                frame.depth = Some(c.depth_map(dir, &rel, k)?);
                frame.depth_path = Some(rel);
            }
            frames.push(frame);
        }
        let n_frames = c.u64(c.get(&root, "", "n_frames")?, "n_frames")?;
        if n_frames != frames.len() as u64 {
            return Err(SynthError::Format {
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

fn with_path(e: SynthError, path: &Path, line: usize) -> SynthError {
    match e {
        SynthError::Format { field, reason, .. } => SynthError::Format {
            path: path.to_path_buf(),
            line,
            field,
            reason,
        },
        other => other,
    }
}

/// Encodes an RGB8 image as PNG (deterministic bytes).
pub fn write_png(path: &Path, img: &RgbImage) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let buf =
        image::RgbImage::from_raw(img.width, img.height, img.data.clone()).ok_or_else(|| {
            SynthError::Image {
                path: path.to_path_buf(),
                reason: "buffer size does not match width x height".into(),
            }
        })?;
    buf.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| SynthError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

/// Encodes an RGB8 image as PNG with the strongest compression (slower; for overlays and
/// figures that are kept).
pub fn write_png_small(path: &Path, img: &RgbImage) -> Result<()> {
    use image::ImageEncoder as _;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let bad = |reason: String| SynthError::Image {
        path: path.to_path_buf(),
        reason,
    };
    if img.data.len() != 3 * img.width as usize * img.height as usize {
        return Err(bad("buffer size does not match width x height".into()));
    }
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let encoder = PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Best,
        FilterType::Adaptive,
    );
    encoder
        .write_image(
            &img.data,
            img.width,
            img.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| bad(e.to_string()))
}

/// Encodes a depth map as a 16-bit greyscale PNG of millimetres (deterministic bytes): each
/// value rounded to the nearest millimetre; holes, non-finite and non-positive values, and
/// depths above 65.535 m (which 16 bits cannot hold) are written as `0`.
pub fn write_depth_png(path: &Path, depth: &DepthMap) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let (w, h) = (depth.intrinsics.width, depth.intrinsics.height);
    let mm: Vec<u16> = depth.data_m.iter().map(|&z| depth_to_mm(z)).collect();
    let buf =
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(w, h, mm).ok_or_else(|| {
            SynthError::Image {
                path: path.to_path_buf(),
                reason: format!(
                    "depth buffer holds {} values, {w}x{h} needs {}",
                    depth.data_m.len(),
                    w as usize * h as usize
                ),
            }
        })?;
    buf.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| SynthError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

/// Millimetres of a depth in metres as [`write_depth_png`] stores it (`0` = hole).
pub fn depth_to_mm(z_m: f32) -> u16 {
    if !(z_m.is_finite() && z_m > 0.0) {
        return 0;
    }
    let mm = (z_m as f64 * 1000.0).round();
    if mm > u16::MAX as f64 { 0 } else { mm as u16 }
}

/// Decodes a depth PNG written by [`write_depth_png`]: `(width, height, metres)`; refuses
/// anything but 16-bit greyscale.
pub fn read_depth_png(path: &Path) -> Result<(u32, u32, Vec<f32>)> {
    use image::ImageDecoder as _;
    let bad = |reason: String| SynthError::Image {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(io_err(path))?;
    let decoder = image::codecs::png::PngDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| bad(e.to_string()))?;
    if decoder.color_type() != image::ColorType::L16 {
        return Err(bad(format!(
            "a depth map must be a 16-bit greyscale PNG, this one is {:?}",
            decoder.color_type()
        )));
    }
    let (w, h) = decoder.dimensions();
    // Checked from the header, before the decoder allocates (a 20-byte header can declare
    // 2^31 x 2^31 pixels).
    ardet_core::limits::check_image_size("depth", u64::from(w), u64::from(h))
        .map_err(|e| bad(e.to_string()))?;
    if u64::from(w) * u64::from(h) > ardet_core::limits::MAX_DEPTH_PIXELS {
        return Err(bad(format!(
            "{w}x{h}: a depth map has at most {} pixels (ardet_core::limits::MAX_DEPTH_PIXELS)",
            ardet_core::limits::MAX_DEPTH_PIXELS
        )));
    }
    let img = image::DynamicImage::from_decoder(decoder).map_err(|e| bad(e.to_string()))?;
    let image::DynamicImage::ImageLuma16(buf) = img else {
        return Err(bad("a depth map must be a 16-bit greyscale PNG".into()));
    };
    Ok((
        w,
        h,
        buf.into_raw()
            .into_iter()
            .map(|mm| mm as f32 / 1000.0)
            .collect(),
    ))
}

/// Decodes a PNG or JPEG (recognised by its content, not its extension) into RGB8.
pub fn read_png(path: &Path) -> Result<RgbImage> {
    let bad = |e: image::ImageError| SynthError::Image {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let reader = image::ImageReader::open(path)
        .map_err(io_err(path))?
        .with_guessed_format()
        .map_err(io_err(path))?;
    // The header's size is checked before anything is decoded (image-rs's own default limit,
    // 512 MiB per allocation, applies too).
    let (w, h) = image::ImageReader::open(path)
        .map_err(io_err(path))?
        .with_guessed_format()
        .map_err(io_err(path))?
        .into_dimensions()
        .map_err(bad)?;
    ardet_core::limits::check_image_size("image", u64::from(w), u64::from(h)).map_err(|e| {
        SynthError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        }
    })?;
    let img = reader.decode().map_err(bad)?.to_rgb8();
    Ok(RgbImage {
        width: img.width(),
        height: img.height(),
        data: img.into_raw(),
    })
}

/// Field access with errors naming the file, line and field.
pub(crate) struct Ctx<'a> {
    pub(crate) path: &'a Path,
    pub(crate) line: usize,
}

impl Ctx<'_> {
    pub(crate) fn err(&self, field: &str, reason: String) -> SynthError {
        SynthError::Format {
            path: self.path.to_path_buf(),
            line: self.line,
            field: field.to_owned(),
            reason,
        }
    }

    fn join(prefix: &str, name: &str) -> String {
        if prefix.is_empty() {
            name.to_owned()
        } else {
            format!("{prefix}.{name}")
        }
    }

    pub(crate) fn get<'v>(&self, v: &'v Value, prefix: &str, name: &str) -> Result<&'v Value> {
        v.get(name)
            .ok_or_else(|| self.err(&Self::join(prefix, name), "missing field".into()))
    }

    pub(crate) fn f64(&self, v: &Value, field: &str) -> Result<f64> {
        let x = v
            .as_f64()
            .ok_or_else(|| self.err(field, format!("expected a number, found {}", kind(v))))?;
        if !x.is_finite() {
            return Err(self.err(field, format!("not finite ({x})")));
        }
        Ok(x)
    }

    pub(crate) fn u64(&self, v: &Value, field: &str) -> Result<u64> {
        v.as_u64().ok_or_else(|| {
            self.err(
                field,
                format!("expected a non-negative integer, found {}", kind(v)),
            )
        })
    }

    /// A non-negative integer that must fit in 32 bits (no wrapping `as` cast: issue 16 found
    /// a `category_id` of 2³² + 62 read as 62).
    pub(crate) fn u32(&self, v: &Value, field: &str) -> Result<u32> {
        let x = self.u64(v, field)?;
        u32::try_from(x).map_err(|_| self.err(field, format!("{x} does not fit in 32 bits")))
    }

    pub(crate) fn str<'v>(&self, v: &'v Value, field: &str) -> Result<&'v str> {
        v.as_str()
            .ok_or_else(|| self.err(field, format!("expected a string, found {}", kind(v))))
    }

    pub(crate) fn vec_n<const N: usize>(&self, v: &Value, field: &str) -> Result<[f64; N]> {
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                field,
                format!("expected an array of {N} numbers, found {}", kind(v)),
            )
        })?;
        if arr.len() != N {
            return Err(self.err(field, format!("expected {N} numbers, found {}", arr.len())));
        }
        let mut out = [0.0; N];
        for (i, x) in arr.iter().enumerate() {
            out[i] = self.f64(x, &format!("{field}[{i}]"))?;
        }
        Ok(out)
    }

    pub(crate) fn category(&self, v: &Value, field: &str) -> Result<Category> {
        match v {
            Value::String(s) => s
                .parse::<Category>()
                .map_err(|e| self.err(field, e.to_string())),
            Value::Number(_) => {
                let id = self.u32(v, field)?;
                Category::try_from_coco_id(id).map_err(|e| self.err(field, e.to_string()))
            }
            _ => Err(self.err(
                field,
                format!("expected a category name or id, found {}", kind(v)),
            )),
        }
    }

    pub(crate) fn intrinsics(&self, v: &Value, field: &str) -> Result<Intrinsics> {
        let g = |n: &str| self.get(v, field, n);
        let k = Intrinsics {
            fx: self.f64(g("fx")?, &format!("{field}.fx"))?,
            fy: self.f64(g("fy")?, &format!("{field}.fy"))?,
            cx: self.f64(g("cx")?, &format!("{field}.cx"))?,
            cy: self.f64(g("cy")?, &format!("{field}.cy"))?,
            width: self.u32(g("width")?, &format!("{field}.width"))?,
            height: self.u32(g("height")?, &format!("{field}.height"))?,
        };
        k.validate().map_err(|e| self.err(field, e.to_string()))?;
        Ok(k)
    }

    pub(crate) fn pose(&self, v: &Value, field: &str) -> Result<Isometry3<f64>> {
        let q = self.vec_n::<4>(
            self.get(v, field, "rotation_xyzw")?,
            &format!("{field}.rotation_xyzw"),
        )?;
        let t = self.vec_n::<3>(
            self.get(v, field, "translation_m")?,
            &format!("{field}.translation_m"),
        )?;
        let quat = Quaternion::new(q[3], q[0], q[1], q[2]);
        let norm = quat.norm();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(self.err(
                &format!("{field}.rotation_xyzw"),
                format!("quaternion norm {norm} is not 1"),
            ));
        }
        Ok(Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_quaternion(quat),
        ))
    }

    /// The `depth` declaration of a frame line: `(path, K_d)`, `None` when absent or null.
    fn depth_decl(&self, v: &Value) -> Result<Option<(String, Intrinsics)>> {
        let d = match v.get("depth") {
            None | Some(Value::Null) => return Ok(None),
            Some(d) => d,
        };
        let rel = self.str(self.get(d, "depth", "path")?, "depth.path")?;
        self.safe_path(rel, "depth.path")?;
        let k = self.intrinsics(self.get(d, "depth", "intrinsics")?, "depth.intrinsics")?;
        Ok(Some((rel.to_owned(), k)))
    }

    /// Loads a declared depth map, checking its size against the declared intrinsics.
    fn depth_map(&self, dir: &Path, rel: &str, k: Intrinsics) -> Result<DepthMap> {
        let p = dir.join(rel);
        let (w, h, data_m) = read_depth_png(&p).map_err(|e| match e {
            SynthError::Image { reason, .. } => self.err("depth.path", format!("{rel}: {reason}")),
            SynthError::Io { source, .. } => self.err("depth.path", format!("{rel}: {source}")),
            other => other,
        })?;
        if w != k.width {
            return Err(self.err(
                "depth.intrinsics.width",
                format!("{rel} is {w} px wide, the frame declares {}", k.width),
            ));
        }
        if h != k.height {
            return Err(self.err(
                "depth.intrinsics.height",
                format!("{rel} is {h} px high, the frame declares {}", k.height),
            ));
        }
        Ok(DepthMap {
            intrinsics: k,
            data_m,
        })
    }

    fn safe_path(&self, rel: &str, field: &str) -> Result<()> {
        match unsafe_relative_path(rel) {
            None => Ok(()),
            Some(why) => Err(self.err(
                field,
                format!("{rel:?}: {why} (session paths stay inside the session folder)"),
            )),
        }
    }

    fn frame(&self, v: &Value) -> Result<SessionFrame> {
        let index = self.u64(self.get(v, "", "index")?, "index")?;
        let timestamp_s = self.f64(self.get(v, "", "timestamp_s")?, "timestamp_s")?;
        let world_from_camera =
            self.pose(self.get(v, "", "world_from_camera")?, "world_from_camera")?;
        let g = self.get(v, "", "gravity")?;
        let gravity = match (g.get("in_camera"), g.get("in_world")) {
            (Some(x), None) => {
                Gravity::InCamera(Vector3::from(self.vec_n::<3>(x, "gravity.in_camera")?))
            }
            (None, Some(x)) => {
                Gravity::InWorld(Vector3::from(self.vec_n::<3>(x, "gravity.in_world")?))
            }
            _ => {
                return Err(self.err(
                    "gravity",
                    "expected exactly one of in_camera, in_world".into(),
                ));
            }
        };
        gravity
            .validate()
            .map_err(|e| self.err("gravity", e.to_string()))?;
        let pts = self.get(v, "", "points_in_world")?;
        let arr = pts.as_array().ok_or_else(|| {
            self.err(
                "points_in_world",
                format!("expected an array, found {}", kind(pts)),
            )
        })?;
        let mut points_in_world = Vec::with_capacity(arr.len());
        for (i, p) in arr.iter().enumerate() {
            points_in_world.push(Point3::from(
                self.vec_n::<3>(p, &format!("points_in_world[{i}]"))?,
            ));
        }
        let image_path = match v.get("image") {
            None | Some(Value::Null) => None,
            Some(x) => {
                let rel = self.str(x, "image")?;
                self.safe_path(rel, "image")?;
                Some(rel.to_owned())
            }
        };
        let truth = match v.get("truth") {
            None | Some(Value::Null) => None,
            Some(t) => Some(FrameTruth {
                world_from_camera: self.pose(
                    self.get(t, "truth", "world_from_camera")?,
                    "truth.world_from_camera",
                )?,
                vio_from_true: self.pose(
                    self.get(t, "truth", "vio_from_true")?,
                    "truth.vio_from_true",
                )?,
                roll_rad: self.f64(self.get(t, "truth", "roll_rad")?, "truth.roll_rad")?,
                upright_roll_rad: self.f64(
                    self.get(t, "truth", "upright_roll_rad")?,
                    "truth.upright_roll_rad",
                )?,
                gravity_in_camera: Vector3::from(self.vec_n::<3>(
                    self.get(t, "truth", "gravity_in_camera")?,
                    "truth.gravity_in_camera",
                )?),
                hold: match self.str(self.get(t, "truth", "hold")?, "truth.hold")? {
                    "portrait" => HoldMode::Portrait,
                    "landscape" => HoldMode::Landscape,
                    "landscape_flipped" => HoldMode::LandscapeFlipped,
                    "tilted" => HoldMode::Tilted,
                    other => {
                        return Err(self.err("truth.hold", format!("unknown hold mode {other:?}")));
                    }
                },
                upright_intrinsics: self.intrinsics(
                    self.get(t, "truth", "upright_intrinsics")?,
                    "truth.upright_intrinsics",
                )?,
            }),
        };
        Ok(SessionFrame {
            index,
            timestamp_s,
            world_from_camera,
            gravity,
            points_in_world,
            image_path,
            image: None,
            depth_path: None,
            depth: None,
            truth,
        })
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{FurnitureSource, SynthConfig, generate_session};

    fn small() -> Session {
        let mut c = SynthConfig {
            furniture: FurnitureSource::Builtin,
            ..SynthConfig::default()
        };
        c.trajectory.frames = [3, 3];
        c.render.width = 64;
        c.render.height = 48;
        c.render.images = true;
        generate_session(1, &c).unwrap()
    }

    #[test]
    fn write_then_read_round_trips() {
        let s = small();
        let tmp = tempfile::tempdir().unwrap();
        s.write(tmp.path()).unwrap();
        let back = Session::read(tmp.path(), true).unwrap();
        assert_eq!(back.intrinsics, s.intrinsics);
        assert_eq!(back.frames.len(), 3);
        for (a, b) in back.frames.iter().zip(&s.frames) {
            assert_eq!(a.image, b.image);
            assert_eq!(a.points_in_world.len(), b.points_in_world.len());
            for (p, q) in a.points_in_world.iter().zip(&b.points_in_world) {
                assert!((p - q).norm() < 1e-12);
            }
            assert!(
                (a.world_from_camera.translation.vector - b.world_from_camera.translation.vector)
                    .norm()
                    < 1e-12
            );
            assert!(
                a.world_from_camera
                    .rotation
                    .angle_to(&b.world_from_camera.rotation)
                    < 1e-9
            );
            assert_eq!(
                a.truth.as_ref().map(|t| t.hold),
                b.truth.as_ref().map(|t| t.hold)
            );
        }
        assert_eq!(back.objects.len(), s.objects.len());
        let (ga, gb) = (back.gt_upright.unwrap(), s.gt_upright.unwrap());
        assert_eq!(ga.len(), gb.len());
        for (a, b) in ga.iter().zip(&gb) {
            assert_eq!(a.instances, b.instances);
            assert_eq!((a.width, a.height), (b.width, b.height));
        }
    }

    fn broken(edit: impl Fn(&Path)) -> String {
        let tmp = tempfile::tempdir().unwrap();
        small().write(tmp.path()).unwrap();
        edit(tmp.path());
        Session::read(tmp.path(), false).unwrap_err().to_string()
    }

    fn edit_line(dir: &Path, line: usize, f: impl Fn(&str) -> String) {
        let p = dir.join("frames.jsonl");
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(i, l)| if i + 1 == line { f(l) } else { l.to_owned() })
            .collect();
        std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    }

    #[test]
    fn bad_files_are_rejected_naming_file_line_and_field() {
        let e = broken(|d| edit_line(d, 2, |l| l[..l.len() / 2].to_owned()));
        assert!(
            e.contains("frames.jsonl:2") && e.contains("truncated"),
            "{e}"
        );
        let e = broken(|d| {
            edit_line(d, 3, |l| {
                l.replacen("\"timestamp_s\":2.0", "\"timestamp_s\":NaN", 1)
            })
        });
        assert!(e.contains("frames.jsonl:3"), "{e}");
        let e = broken(|d| edit_line(d, 1, |l| l.replacen("\"timestamp_s\":0.0,", "", 1)));
        assert!(
            e.contains("frames.jsonl:1") && e.contains("timestamp_s") && e.contains("missing"),
            "{e}"
        );
        let e = broken(|d| {
            edit_line(d, 2, |l| {
                l.replacen("\"translation_m\":[", "\"translation_m\":[null,", 1)
            })
        });
        assert!(
            e.contains("frames.jsonl:2") && e.contains("translation_m"),
            "{e}"
        );
        let e = broken(|d| {
            let p = d.join("session.json");
            let t = std::fs::read_to_string(&p)
                .unwrap()
                .replace("\"version\": 1", "\"version\": 2");
            std::fs::write(&p, t).unwrap();
        });
        assert!(e.contains("session.json") && e.contains("version 2"), "{e}");
        let e = broken(|d| {
            let p = d.join("frames.jsonl");
            let t = std::fs::read_to_string(&p).unwrap();
            let keep: Vec<&str> = t.lines().take(2).collect();
            std::fs::write(&p, keep.join("\n") + "\n").unwrap();
        });
        assert!(e.contains("n_frames"), "{e}");
        let e = broken(|d| std::fs::remove_file(d.join("session.json")).unwrap());
        assert!(e.contains("session.json"), "{e}");
    }

    fn with_depth(mut s: Session) -> Session {
        let k = Intrinsics::new(8.0, 8.0, 8.0, 6.0, 16, 12).unwrap();
        let mut data_m: Vec<f32> = (0..16 * 12).map(|i| 0.3 + i as f32 * 0.0437).collect();
        data_m[0] = 0.0; // hole
        data_m[1] = f32::NAN; // hole
        data_m[2] = 70.0; // beyond 65.535 m: written as a hole
        data_m[3] = 65.535; // the largest value that fits
        data_m[4] = 0.0004; // rounds to 0 mm: a hole
        s.frames[0].depth = Some(DepthMap {
            intrinsics: k,
            data_m,
        });
        s.dataset = Some("test".into());
        s
    }

    #[test]
    fn depth_maps_round_trip_to_the_millimetre() {
        let s = with_depth(small());
        let tmp = tempfile::tempdir().unwrap();
        s.write(tmp.path()).unwrap();
        let line = std::fs::read_to_string(tmp.path().join("frames.jsonl")).unwrap();
        assert!(line.contains(r#""depth":{"intrinsics":{"#), "{line}");
        assert!(tmp.path().join("depth/000000.png").exists());
        let back = Session::read(tmp.path(), false).unwrap();
        assert_eq!(back.dataset.as_deref(), Some("test"));
        let (a, b) = (
            back.frames[0].depth.as_ref().unwrap(),
            s.frames[0].depth.as_ref().unwrap(),
        );
        assert_eq!(a.intrinsics, b.intrinsics);
        assert_eq!(
            back.frames[0].depth_path.as_deref(),
            Some("depth/000000.png")
        );
        assert_eq!(&a.data_m[..5], &[0.0, 0.0, 0.0, 65.535, 0.0]);
        for (x, y) in a.data_m.iter().zip(&b.data_m).skip(5) {
            assert!((x - y).abs() <= 0.0005 + 1e-6, "{x} vs {y}");
        }
        assert!(back.frames[1].depth.is_none() && back.frames[1].depth_path.is_none());
        let f = back.frames[0].ar_frame(&back.intrinsics).unwrap();
        assert_eq!(f.depth.unwrap().width(), 16);
        // Deterministic bytes.
        let tmp2 = tempfile::tempdir().unwrap();
        s.write(tmp2.path()).unwrap();
        for name in ["depth/000000.png", "frames.jsonl", "session.json"] {
            assert_eq!(
                std::fs::read(tmp.path().join(name)).unwrap(),
                std::fs::read(tmp2.path().join(name)).unwrap(),
                "{name}"
            );
        }
    }

    #[test]
    fn a_depth_png_of_the_wrong_size_or_type_is_rejected() {
        let tmp = tempfile::tempdir().unwrap();
        with_depth(small()).write(tmp.path()).unwrap();
        let p = tmp.path().join("depth/000000.png");
        let k = Intrinsics::new(8.0, 8.0, 8.0, 6.0, 15, 12).unwrap();
        write_depth_png(
            &p,
            &DepthMap {
                intrinsics: k,
                data_m: vec![1.0; 15 * 12],
            },
        )
        .unwrap();
        let e = Session::read(tmp.path(), false).unwrap_err().to_string();
        assert!(
            e.contains("frames.jsonl:1")
                && e.contains("depth.intrinsics.width")
                && e.contains("15"),
            "{e}"
        );
        let k = Intrinsics::new(8.0, 8.0, 8.0, 6.0, 16, 11).unwrap();
        write_depth_png(
            &p,
            &DepthMap {
                intrinsics: k,
                data_m: vec![1.0; 16 * 11],
            },
        )
        .unwrap();
        let e = Session::read(tmp.path(), false).unwrap_err().to_string();
        assert!(
            e.contains("frames.jsonl:1") && e.contains("depth.intrinsics.height"),
            "{e}"
        );
        write_png(
            &p,
            &RgbImage {
                width: 16,
                height: 12,
                data: vec![0; 3 * 16 * 12],
            },
        )
        .unwrap();
        let e = Session::read(tmp.path(), false).unwrap_err().to_string();
        assert!(
            e.contains("frames.jsonl:1") && e.contains("depth.path") && e.contains("16-bit"),
            "{e}"
        );
        std::fs::remove_file(&p).unwrap();
        let e = Session::read(tmp.path(), false).unwrap_err().to_string();
        assert!(
            e.contains("frames.jsonl:1") && e.contains("depth.path"),
            "{e}"
        );
    }

    #[test]
    fn paths_outside_the_session_folder_are_rejected() {
        for bad in [
            "../x.png",
            "images/../../x.png",
            "/etc/x.png",
            "C:/x.png",
            "",
        ] {
            let e = broken(|d| {
                edit_line(d, 2, |l| {
                    l.replacen("\"images/000001.png\"", &format!("{bad:?}"), 1)
                })
            });
            assert!(
                e.contains("frames.jsonl:2") && e.contains("image"),
                "{bad}: {e}"
            );
        }
        let e = broken(|d| {
            write_depth_png(
                &d.join("depth/000000.png"),
                &DepthMap {
                    intrinsics: Intrinsics::new(8.0, 8.0, 8.0, 6.0, 16, 12).unwrap(),
                    data_m: vec![1.0; 16 * 12],
                },
            )
            .unwrap();
            edit_line(d, 1, |l| {
                l.replacen(
                    "\"image\":",
                    r#""depth":{"path":"../depth/000000.png","intrinsics":{"fx":8.0,"fy":8.0,"cx":8.0,"cy":6.0,"width":16,"height":12}},"image":"#,
                    1,
                )
            })
        });
        assert!(
            e.contains("frames.jsonl:1") && e.contains("depth.path") && e.contains(".."),
            "{e}"
        );
        // The writer refuses them too.
        let mut s = small();
        s.frames[1].image_path = Some("../escape.png".into());
        let tmp = tempfile::tempdir().unwrap();
        let e = s.write(tmp.path()).unwrap_err().to_string();
        assert!(e.contains("frames.jsonl:2") && e.contains("image"), "{e}");
        assert!(!tmp.path().parent().unwrap().join("escape.png").exists());
    }

    #[test]
    fn files_without_depth_or_dataset_still_read() {
        let tmp = tempfile::tempdir().unwrap();
        small().write(tmp.path()).unwrap();
        let text = std::fs::read_to_string(tmp.path().join("frames.jsonl")).unwrap();
        assert!(!text.contains("depth"));
        assert!(
            !std::fs::read_to_string(tmp.path().join("session.json"))
                .unwrap()
                .contains("dataset")
        );
        // An explicit null is "no depth" too.
        edit_line(tmp.path(), 2, |l| {
            l.replacen("\"image\":", "\"depth\":null,\"image\":", 1)
        });
        let s = Session::read(tmp.path(), true).unwrap();
        assert!(s.dataset.is_none());
        assert!(
            s.frames
                .iter()
                .all(|f| f.depth.is_none() && f.depth_path.is_none())
        );
        assert!(s.frames.iter().all(|f| f.image.is_some()));
    }

    #[test]
    fn nan_is_refused_by_the_writer() {
        let mut s = small();
        s.frames[1].points_in_world[0].y = f64::NAN;
        let tmp = tempfile::tempdir().unwrap();
        let e = s.write(tmp.path()).unwrap_err().to_string();
        assert!(e.contains("points_in_world[0]") && e.contains(":2:"), "{e}");
    }
}
