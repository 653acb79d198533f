//! The session data model and its on-disk format (DESIGN §6), shared by synthetic sessions
//! and real recordings.
//!
//! A session folder holds:
//! - `session.json`: `{"format": "ardet-session", "version": 1, "intrinsics": {fx, fy, cx,
//!   cy, width, height}, "image_size": [w, h], "conventions": {...}, "n_frames", optional
//!   "seed", "room_size_m", "objects"}`;
//! - `frames.jsonl`: one JSON object per line and frame: `index`, `timestamp_s`,
//!   `world_from_camera` as `{"rotation_xyzw": [x, y, z, w], "translation_m": [x, y, z]}` (a
//!   unit quaternion and the camera centre; OpenCV camera; the VIO estimate), `gravity` as
//!   `{"in_camera": [x, y, z]}` or `{"in_world": [x, y, z]}` (unit, pointing down),
//!   `points_in_world` as `[[x, y, z], ...]` (metres, same world as the pose), `image`
//!   (path relative to the folder, or null), and for synthetic sessions `truth` (true pose,
//!   drift, true roll θ and gravity, upright view intrinsics, hold mode);
//! - `images/NNNNNN.png` (RGB8), when rendered;
//! - `gt_original.json`, `gt_upright.json`: COCO instances (see [`crate::coco`]), optional;
//! - `detections.jsonl`: a detector's output per frame and view, optional (see
//!   [`crate::detections`]; `ardet synth --detections` writes the simulated detector's).
//!
//! Readers reject a wrong format name or version, a truncated line, a missing field, a
//! non-finite or ill-typed number, naming the file, the line and the field.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use ardet_core::{ArFrame, Category, Gravity, ImageView, Intrinsics};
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
    /// Simulator truth (synthetic sessions only).
    pub truth: Option<FrameTruth>,
}

impl SessionFrame {
    /// The [`ArFrame`] of this frame (borrowing its points and image, if present).
    pub fn ar_frame(&self, intrinsics: &Intrinsics) -> Result<ArFrame<'_>> {
        let mut f = ArFrame::new(*intrinsics, self.world_from_camera, self.gravity)
            .with_index(self.index)
            .with_timestamp_s(self.timestamp_s)
            .with_points(&self.points_in_world);
        if let Some(img) = &self.image {
            f = f.with_image(img.view()?);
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
    /// The room's objects (synthetic sessions).
    pub objects: Vec<ObjectInfo>,
}

/// The image file name of frame `index`.
pub fn image_file_name(index: u64) -> String {
    format!("images/{index:06}.png")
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
        let mut v = json!({
            "index": self.index,
            "timestamp_s": self.timestamp_s,
            "world_from_camera": pose_json("world_from_camera", &self.world_from_camera)?,
            "gravity": {gname: [g.x, g.y, g.z]},
            "points_in_world": pts,
            "image": self.image_path,
        });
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
    /// images of frames that hold one (as PNG), and the COCO ground truth when present.
    /// Deterministic: the same session gives the same bytes.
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
    /// the COCO ground truth is read when present.
    pub fn read(dir: &Path, load_images: bool) -> Result<Session> {
        let hp = dir.join("session.json");
        let text = std::fs::read_to_string(&hp).map_err(io_err(&hp))?;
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
                    id: c.u64(c.get(o, &f, "id")?, &format!("{f}.id"))? as u32,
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
        let mut frames = Vec::new();
        for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line.map_err(io_err(&fp))?;
            if line.trim().is_empty() {
                continue;
            }
            let c = Ctx {
                path: &fp,
                line: i + 1,
            };
            let v: Value = serde_json::from_str(&line)
                .map_err(|e| c.err("", format!("invalid JSON (truncated line?): {e}")))?;
            let mut frame = c.frame(&v)?;
            if load_images && let Some(rel) = &frame.image_path {
                frame.image = Some(read_png(&dir.join(rel))?);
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

/// Decodes a PNG (or JPEG) into RGB8.
pub fn read_png(path: &Path) -> Result<RgbImage> {
    let img = image::open(path)
        .map_err(|e| SynthError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?
        .to_rgb8();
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
                let id = self.u64(v, field)?;
                Category::try_from_coco_id(id as u32).map_err(|e| self.err(field, e.to_string()))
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
            width: self.u64(g("width")?, &format!("{field}.width"))? as u32,
            height: self.u64(g("height")?, &format!("{field}.height"))? as u32,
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
            Some(x) => Some(self.str(x, "image")?.to_owned()),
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

    #[test]
    fn nan_is_refused_by_the_writer() {
        let mut s = small();
        s.frames[1].points_in_world[0].y = f64::NAN;
        let tmp = tempfile::tempdir().unwrap();
        let e = s.write(tmp.path()).unwrap_err().to_string();
        assert!(e.contains("points_in_world[0]") && e.contains(":2:"), "{e}");
    }
}
