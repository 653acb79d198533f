//! A strict reader of the realdata folder (`../shared/realdata`, see its README): `index.json`
//! (`ardet-realdata/index-v1`), the per-frame `*.frame.json` (`ardet-realdata/frame-v1`), the
//! ScanNet `scene.json` (`ardet-realdata/scene-v1`) and the raw `f32` arrays (`*.bin`) with
//! their JSON headers (`ardet-realdata/array-v1`).
//!
//! Every error names the file and the field (`sunrgbd/000001.frame.json: objects[3].box_2d:
//! invalid length 3, expected an array of length 4`). Checked beyond the JSON types:
//! schema names; paths inside the files are relative, `/`-separated, without `..` (they stay
//! inside the realdata folder); arrays are `float32`, little endian, shape `[N, C]` with one
//! field name per column, and `bytes == N·C·4` equals the `.bin` file's length *before* any
//! allocation; every array value is finite; the frame's `points.count`/`fields` agree with the
//! header; `world_from_camera` is a rigid transform (`R` orthonormal to 1e-4, det +1, last row
//! `0 0 0 1`); `gravity_camera = Rᵀ·(0, 0, −1)` to 1e-4; the JPEG's size equals
//! `image.width`/`height`; each ScanNet frame lies in a scene listed by the index whose
//! `frames` name it. The `sha256` of the headers is not recomputed (the length check catches
//! truncation; `tools/verify.py` checks the hashes).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use serde::de::DeserializeOwned;

use crate::error::{Result, format_err, io_err};

/// Schema of `index.json`.
pub const INDEX_SCHEMA: &str = "ardet-realdata/index-v1";
/// Schema of `*.frame.json`.
pub const FRAME_SCHEMA: &str = "ardet-realdata/frame-v1";
/// Schema of `scene.json`.
pub const SCENE_SCHEMA: &str = "ardet-realdata/scene-v1";
/// Schema of the array headers.
pub const ARRAY_SCHEMA: &str = "ardet-realdata/array-v1";

/// Which data set(s) to read or import.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dataset {
    /// Both.
    All,
    /// The SUN RGB-D frames only.
    SunRgbd,
    /// The ScanNet frames (and their scenes) only.
    ScanNet,
}

impl Dataset {
    /// Whether frames of `kind` are selected.
    pub fn includes(self, kind: DatasetKind) -> bool {
        match self {
            Dataset::All => true,
            Dataset::SunRgbd => kind == DatasetKind::SunRgbd,
            Dataset::ScanNet => kind == DatasetKind::ScanNet,
        }
    }
}

/// The data set one frame comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DatasetKind {
    /// SUN RGB-D (Kinect v2 frames, each in its own upright-depth world).
    SunRgbd,
    /// ScanNet v2 (posed frames of a reconstructed scan).
    ScanNet,
}

impl DatasetKind {
    /// The `dataset` string of the realdata files (`"SUN RGB-D"`, `"ScanNet v2"`).
    pub fn realdata_name(self) -> &'static str {
        match self {
            DatasetKind::SunRgbd => "SUN RGB-D",
            DatasetKind::ScanNet => "ScanNet v2",
        }
    }

    /// The short tag ardet sessions record (`"sunrgbd"`, `"scannet"`).
    pub fn tag(self) -> &'static str {
        match self {
            DatasetKind::SunRgbd => "sunrgbd",
            DatasetKind::ScanNet => "scannet",
        }
    }

    fn from_realdata_name(s: &str) -> Option<Self> {
        match s {
            "SUN RGB-D" => Some(DatasetKind::SunRgbd),
            "ScanNet v2" => Some(DatasetKind::ScanNet),
            _ => None,
        }
    }
}

/// `index.json`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Index {
    /// [`INDEX_SCHEMA`].
    pub schema: String,
    /// Every frame.
    pub frames: Vec<IndexFrame>,
    /// Every scene (`scene.json` paths relative to the realdata folder).
    pub scenes: Vec<String>,
}

/// One frame of `index.json`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct IndexFrame {
    /// E.g. `sunrgbd/000001`.
    pub frame_id: String,
    /// Path of the frame JSON, relative to the realdata folder.
    pub frame_json: String,
    /// `"SUN RGB-D"` or `"ScanNet v2"`.
    pub dataset: String,
    /// Number of objects of the frame.
    pub n_objects: usize,
    /// Number of points of the frame.
    pub n_points: usize,
}

/// `*.frame.json` (the fields ardet uses; others are ignored).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct FrameFile {
    /// [`FRAME_SCHEMA`].
    pub schema: String,
    /// `"SUN RGB-D"` or `"ScanNet v2"`.
    pub dataset: String,
    /// E.g. `scannet/scene0000_00/00011`.
    pub frame_id: String,
    /// The colour image.
    pub image: ImageRef,
    /// Pinhole intrinsics in ardet's pixel convention (corner origin).
    pub intrinsics: FrameIntrinsics,
    /// Row-major `[R t; 0 0 0 1]`: `X_world = R·X_cam + t`, dataset world (+z up).
    pub world_from_camera: [[f64; 4]; 4],
    /// Unit gravity (down) in the OpenCV camera frame.
    pub gravity_camera: [f64; 3],
    /// `atan2(gx, gy)`, degrees.
    pub roll_deg: f64,
    /// `asin(gz)`, degrees.
    pub pitch_deg: f64,
    /// The frame's point array (camera frame).
    pub points: ArrayRef,
    /// The annotated objects.
    pub objects: Vec<FrameObject>,
}

/// The image entry of a frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ImageRef {
    /// File name relative to the frame JSON's folder.
    pub file: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `"jpeg"`.
    pub format: String,
}

/// The intrinsics entry of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct FrameIntrinsics {
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x (corner-origin pixels).
    pub cx: f64,
    /// Principal point y.
    pub cy: f64,
}

/// A reference to an array file pair.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ArrayRef {
    /// The `.bin` file, relative to the referring JSON's folder.
    pub file: String,
    /// The header `.json`, relative to the referring JSON's folder.
    pub header: String,
    /// Number of rows.
    pub count: usize,
    /// Column names.
    pub fields: Vec<String>,
    /// `"camera"` (frames) or absent (scene vertices, world frame).
    #[serde(default)]
    pub frame: Option<String>,
}

/// An oriented 3D box: `corner = center + Rz(yaw)·(±sx/2, ±sy/2, ±sz/2)` in a +z-up world.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Box3d {
    /// `"world"`.
    pub frame: BoxFrame,
    /// Centre, metres.
    pub center: [f64; 3],
    /// `[sx, sy, sz]`, metres; `sz` vertical, `sx` along the yaw direction.
    pub size: [f64; 3],
    /// Counter-clockwise about +z from +x, radians.
    pub yaw: f64,
}

/// The frame a [`Box3d`] is given in (always the world).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum BoxFrame {
    /// The dataset world.
    #[serde(rename = "world")]
    World,
}

/// The box in the camera frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Box3dCamera {
    /// Centre, camera frame.
    pub center: [f64; 3],
    /// The 8 corners: 0 (−,−,−), 1 (+,−,−), 2 (+,+,−), 3 (−,+,−), 4–7 the same with +z.
    pub corners: [[f64; 3]; 8],
}

/// An `Option` that must be present (possibly `null`).
fn required<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> std::result::Result<Option<T>, D::Error> {
    Option::<T>::deserialize(d)
}

/// One annotated object of a frame.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct FrameObject {
    /// Index within the frame.
    pub id: u32,
    /// The dataset's class name.
    pub name: String,
    /// COCO category name, `null` when none maps.
    #[serde(deserialize_with = "required")]
    pub coco: Option<String>,
    /// `[x0, y0, x1, y1]`, ardet pixels: SUN RGB-D human box (visible part); ScanNet tight box
    /// of the visible vertices.
    pub box_2d: [f64; 4],
    /// The projected 3D box clipped to the image, `null` when a corner is behind the camera.
    #[serde(deserialize_with = "required")]
    pub box_2d_projected: Option<[f64; 4]>,
    /// Fraction of the projected 3D box outside the image, `null` when a corner is behind.
    #[serde(deserialize_with = "required")]
    pub box_3d_projected_truncation: Option<f64>,
    /// The amodal 3D box, dataset world.
    pub box_3d: Box3d,
    /// The same box in the camera frame.
    pub box_3d_camera: Box3dCamera,
    /// ScanNet: the instance id (stable across frames; rows of `points.bin` carry it).
    #[serde(default)]
    pub instance_id: Option<u32>,
    /// ScanNet: visible / all vertices of the instance.
    #[serde(default)]
    pub visible_fraction: Option<f64>,
}

/// `scene.json` (ScanNet).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SceneFile {
    /// [`SCENE_SCHEMA`].
    pub schema: String,
    /// E.g. `scene0000_00`.
    pub scene_id: String,
    /// The scene's vertex array (world frame).
    pub vertices: ArrayRef,
    /// The frame ids posed in this scene.
    pub frames: Vec<String>,
    /// Every annotated instance.
    pub objects: Vec<SceneObject>,
}

/// One instance of a scene.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SceneObject {
    /// Instance id (`instance_id` column of the vertex arrays).
    pub instance_id: u32,
    /// The dataset's class name.
    pub name: String,
    /// NYU40 class id.
    pub nyu40_id: u32,
    /// COCO category name, `null` when none maps.
    #[serde(deserialize_with = "required")]
    pub coco: Option<String>,
    /// Wall, floor or ceiling.
    pub structure: bool,
    /// Number of vertices.
    pub n_vertices: usize,
    /// Axis-aligned box of the vertices (`yaw = 0`), world.
    pub box_3d: Box3d,
}

/// An array header (`*.points.json`, `vertices.json`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ArrayHeader {
    /// [`ARRAY_SCHEMA`].
    pub schema: String,
    /// The `.bin` file name.
    pub file: String,
    /// `"float32"`.
    pub dtype: String,
    /// `"little"`.
    pub byte_order: String,
    /// `[N, C]`.
    pub shape: Vec<u64>,
    /// `C` column names.
    pub fields: Vec<String>,
    /// `N·C·4`.
    pub bytes: u64,
}

/// A checked `f32` array, row-major `[rows, cols]`.
#[derive(Debug, Clone, PartialEq)]
pub struct F32Array {
    /// The `.bin` file it was read from.
    pub path: PathBuf,
    /// Column names.
    pub fields: Vec<String>,
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// `rows · cols` values.
    pub data: Vec<f32>,
}

impl F32Array {
    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// The column index of `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.fields.iter().position(|f| f == name)
    }

    /// Reads `bin` with its header `header`, checking everything listed in the module doc.
    pub fn read(bin: &Path, header: &Path) -> Result<F32Array> {
        let h: ArrayHeader = read_json(header)?;
        let bad = |field: &str, reason: String| format_err(header, field, reason);
        if h.schema != ARRAY_SCHEMA {
            return Err(bad(
                "schema",
                format!("{:?} is not {ARRAY_SCHEMA:?}", h.schema),
            ));
        }
        if h.dtype != "float32" {
            return Err(bad(
                "dtype",
                format!("{:?}: only \"float32\" (f32) is supported", h.dtype),
            ));
        }
        if h.byte_order != "little" {
            return Err(bad(
                "byte_order",
                format!("{:?}: only \"little\" is supported", h.byte_order),
            ));
        }
        let bin_name = bin.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if h.file != bin_name {
            return Err(bad(
                "file",
                format!("{:?} does not name the array file {bin_name:?}", h.file),
            ));
        }
        let [n, c] = h.shape[..] else {
            return Err(bad(
                "shape",
                format!("expected [N, C], found {} numbers", h.shape.len()),
            ));
        };
        if c == 0 || h.fields.len() as u64 != c {
            return Err(bad(
                "fields",
                format!("{} names for {c} columns", h.fields.len()),
            ));
        }
        let needed = n
            .checked_mul(c)
            .and_then(|x| x.checked_mul(4))
            .ok_or_else(|| bad("shape", format!("[{n}, {c}] overflows")))?;
        if h.bytes != needed {
            return Err(bad(
                "bytes",
                format!("{} but shape [{n}, {c}] of f32 needs {needed}", h.bytes),
            ));
        }
        let actual = std::fs::metadata(bin).map_err(io_err(bin))?.len();
        if actual != needed {
            return Err(format_err(
                bin,
                "bytes",
                format!(
                    "the file holds {actual} bytes, its header {} says {needed} (truncated or wrong file?)",
                    header.display()
                ),
            ));
        }
        let raw = std::fs::read(bin).map_err(io_err(bin))?;
        if raw.len() as u64 != needed {
            return Err(format_err(
                bin,
                "bytes",
                format!("read {} bytes, expected {needed}", raw.len()),
            ));
        }
        let data: Vec<f32> = raw
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let cols = c as usize;
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(format_err(
                bin,
                format!("row {}.{}", i / cols, h.fields[i % cols]),
                format!("not finite ({})", data[i]),
            ));
        }
        Ok(F32Array {
            path: bin.to_path_buf(),
            fields: h.fields,
            rows: n as usize,
            cols,
            data,
        })
    }

    /// The column of `name`, or an error naming the array file and `field` (where the
    /// reference listed its fields).
    fn require_column(&self, name: &str) -> Result<usize> {
        self.column(name).ok_or_else(|| {
            format_err(
                &self.path,
                "fields",
                format!("no {name:?} column (has {:?})", self.fields),
            )
        })
    }
}

/// Reads a JSON file into `T`, naming the file and the field path on failure.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = ardet_core::limits::read_text_file(path, ardet_core::limits::MAX_TEXT_FILE_BYTES)
        .map_err(io_err(path))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let mut field = e.path().to_string();
        if field == "." {
            field.clear();
        }
        let reason = e.into_inner().to_string();
        // serde names a missing field in the message, at its parent's path: move it into the
        // field path (`objects[3]` + "missing field `box_2d`" → `objects[3].box_2d`).
        if let Some(rest) = reason.strip_prefix("missing field `")
            && let Some(end) = rest.find('`')
        {
            let name = &rest[..end];
            field = if field.is_empty() {
                name.to_owned()
            } else {
                format!("{field}.{name}")
            };
        }
        format_err(path, field, reason)
    })
}

/// Checks that `rel` (found in `file` at `field`) stays inside the realdata folder.
pub(crate) fn check_rel(file: &Path, field: &str, rel: &str) -> Result<()> {
    match ardet_session::unsafe_relative_path(rel) {
        None => Ok(()),
        Some(why) => Err(format_err(
            file,
            field,
            format!("{rel:?}: {why} (paths must stay inside the realdata folder)"),
        )),
    }
}

/// One frame, read and checked.
#[derive(Debug, Clone)]
pub struct RealFrame {
    /// Which data set.
    pub kind: DatasetKind,
    /// The frame JSON's path.
    pub json_path: PathBuf,
    /// Its content.
    pub file: FrameFile,
    /// The JPEG's path.
    pub image_path: PathBuf,
    /// The frame's points (camera frame; columns `x y z r g b`, ScanNet adds `instance_id
    /// nyu40_id vertex_index`).
    pub points: F32Array,
    /// Column of `instance_id` in `points` (ScanNet).
    pub instance_column: Option<usize>,
    /// Index into [`RealData::scenes`] of the frame's scene (ScanNet).
    pub scene: Option<usize>,
}

impl RealFrame {
    /// `R` and `t` of `world_from_camera` (dataset world).
    pub fn rotation_translation(&self) -> (Matrix3<f64>, Vector3<f64>) {
        let m = &self.file.world_from_camera;
        (
            Matrix3::new(
                m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
            ),
            Vector3::new(m[0][3], m[1][3], m[2][3]),
        )
    }

    /// Point `i` in the camera frame.
    pub fn point_camera(&self, i: usize) -> Vector3<f64> {
        let r = self.points.row(i);
        Vector3::new(r[0] as f64, r[1] as f64, r[2] as f64)
    }
}

/// One ScanNet scene, read and checked.
#[derive(Debug, Clone)]
pub struct RealScene {
    /// The `scene.json` path.
    pub json_path: PathBuf,
    /// Its path relative to the realdata folder, as `index.json` lists it.
    pub rel: String,
    /// Its content.
    pub file: SceneFile,
    /// The vertices (world frame), when a selected frame needs them.
    pub vertices: Option<F32Array>,
    /// Column of `instance_id` in `vertices`.
    pub instance_column: usize,
}

/// The realdata folder, read and checked.
#[derive(Debug, Clone)]
pub struct RealData {
    /// The folder.
    pub root: PathBuf,
    /// `index.json`.
    pub index: Index,
    /// The selected frames, in the order of `index.json`.
    pub frames: Vec<RealFrame>,
    /// Every scene of `index.json` (vertices loaded for those with selected frames).
    pub scenes: Vec<RealScene>,
}

impl RealData {
    /// Reads `index.json` and the frames (and ScanNet scenes) of `which`.
    pub fn open(root: &Path, which: Dataset) -> Result<RealData> {
        let index_path = root.join("index.json");
        let index: Index = read_json(&index_path)?;
        if index.schema != INDEX_SCHEMA {
            return Err(format_err(
                &index_path,
                "schema",
                format!("{:?} is not {INDEX_SCHEMA:?}", index.schema),
            ));
        }
        let mut scenes = Vec::with_capacity(index.scenes.len());
        for (i, rel) in index.scenes.iter().enumerate() {
            check_rel(&index_path, &format!("scenes[{i}]"), rel)?;
            let p = root.join(rel);
            let file: SceneFile = read_json(&p)?;
            if file.schema != SCENE_SCHEMA {
                return Err(format_err(
                    &p,
                    "schema",
                    format!("{:?} is not {SCENE_SCHEMA:?}", file.schema),
                ));
            }
            check_rel(&p, "vertices.file", &file.vertices.file)?;
            check_rel(&p, "vertices.header", &file.vertices.header)?;
            for (j, o) in file.objects.iter().enumerate() {
                check_box(&p, &format!("objects[{j}].box_3d"), &o.box_3d)?;
            }
            scenes.push(RealScene {
                json_path: p,
                rel: rel.clone(),
                file,
                vertices: None,
                instance_column: 0,
            });
        }
        let mut frames = Vec::new();
        for (i, entry) in index.frames.iter().enumerate() {
            let field = format!("frames[{i}]");
            let kind = DatasetKind::from_realdata_name(&entry.dataset).ok_or_else(|| {
                format_err(
                    &index_path,
                    format!("{field}.dataset"),
                    format!(
                        "{:?} is neither \"SUN RGB-D\" nor \"ScanNet v2\"",
                        entry.dataset
                    ),
                )
            })?;
            if !which.includes(kind) {
                continue;
            }
            check_rel(
                &index_path,
                &format!("{field}.frame_json"),
                &entry.frame_json,
            )?;
            let frame = read_frame(root, &index_path, &field, entry, kind, &mut scenes)?;
            frames.push(frame);
        }
        Ok(RealData {
            root: root.to_path_buf(),
            index,
            frames,
            scenes,
        })
    }
}

fn check_box(file: &Path, field: &str, b: &Box3d) -> Result<()> {
    if b.size.iter().any(|s| *s <= 0.0) {
        return Err(format_err(
            file,
            format!("{field}.size"),
            format!("{:?}: every side must be > 0", b.size),
        ));
    }
    Ok(())
}

fn read_frame(
    root: &Path,
    index_path: &Path,
    field: &str,
    entry: &IndexFrame,
    kind: DatasetKind,
    scenes: &mut [RealScene],
) -> Result<RealFrame> {
    let p = root.join(&entry.frame_json);
    let dir = p.parent().unwrap_or(root).to_path_buf();
    let file: FrameFile = read_json(&p)?;
    let bad = |f: &str, reason: String| format_err(&p, f, reason);
    if file.schema != FRAME_SCHEMA {
        return Err(bad(
            "schema",
            format!("{:?} is not {FRAME_SCHEMA:?}", file.schema),
        ));
    }
    if file.frame_id != entry.frame_id {
        return Err(bad(
            "frame_id",
            format!(
                "{:?}, but {} {field}.frame_id says {:?}",
                file.frame_id,
                index_path.display(),
                entry.frame_id
            ),
        ));
    }
    if file.dataset != kind.realdata_name() {
        return Err(bad(
            "dataset",
            format!(
                "{:?}, but index.json says {:?}",
                file.dataset, entry.dataset
            ),
        ));
    }
    // Image.
    check_rel(&p, "image.file", &file.image.file)?;
    if file.image.format != "jpeg" {
        return Err(bad(
            "image.format",
            format!("{:?}: only \"jpeg\" is supported", file.image.format),
        ));
    }
    let image_path = dir.join(&file.image.file);
    let (w, h) = image::ImageReader::open(&image_path)
        .map_err(io_err(&image_path))?
        .with_guessed_format()
        .map_err(io_err(&image_path))?
        .into_dimensions()
        .map_err(|e| format_err(&image_path, "", format!("not a readable image: {e}")))?;
    if w != file.image.width {
        return Err(bad(
            "image.width",
            format!(
                "{}, but {} is {w} px wide",
                file.image.width, file.image.file
            ),
        ));
    }
    if h != file.image.height {
        return Err(bad(
            "image.height",
            format!(
                "{}, but {} is {h} px high",
                file.image.height, file.image.file
            ),
        ));
    }
    let k = &file.intrinsics;
    ardet_core::Intrinsics::new(k.fx, k.fy, k.cx, k.cy, w, h)
        .map_err(|e| bad("intrinsics", e.to_string()))?;
    // Pose and gravity.
    let m = &file.world_from_camera;
    if m[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(bad(
            "world_from_camera[3]",
            format!("{:?} is not [0, 0, 0, 1]", m[3]),
        ));
    }
    let r = Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    );
    let ortho = (r.transpose() * r - Matrix3::identity()).abs().max();
    if ortho > 1e-4 || r.determinant() < 0.0 {
        return Err(bad(
            "world_from_camera",
            format!(
                "not a rotation (|RᵀR − I| = {ortho:.2e}, det {:.6})",
                r.determinant()
            ),
        ));
    }
    let g = Vector3::from(file.gravity_camera);
    let expected = r.transpose() * Vector3::new(0.0, 0.0, -1.0);
    if (g - expected).amax() > 1e-4 {
        return Err(bad(
            "gravity_camera",
            format!(
                "{:?} differs from Rᵀ·(0, 0, −1) = [{:.6}, {:.6}, {:.6}] by more than 1e-4",
                file.gravity_camera, expected.x, expected.y, expected.z
            ),
        ));
    }
    // Points.
    check_rel(&p, "points.file", &file.points.file)?;
    check_rel(&p, "points.header", &file.points.header)?;
    let points = F32Array::read(&dir.join(&file.points.file), &dir.join(&file.points.header))?;
    if points.rows != file.points.count {
        return Err(bad(
            "points.count",
            format!(
                "{}, but {} holds {} rows",
                file.points.count, file.points.file, points.rows
            ),
        ));
    }
    if points.fields != file.points.fields {
        return Err(bad(
            "points.fields",
            format!(
                "{:?}, but {} has {:?}",
                file.points.fields, file.points.header, points.fields
            ),
        ));
    }
    if file.points.frame.as_deref() != Some("camera") {
        return Err(bad(
            "points.frame",
            format!("{:?}: expected \"camera\"", file.points.frame),
        ));
    }
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        if points.fields.get(i).map(String::as_str) != Some(name) {
            return Err(bad(
                "points.fields",
                format!("{:?}: the first three must be x, y, z", points.fields),
            ));
        }
    }
    // Objects.
    for (j, o) in file.objects.iter().enumerate() {
        let f = format!("objects[{j}]");
        ardet_core::BBox::new(o.box_2d[0], o.box_2d[1], o.box_2d[2], o.box_2d[3])
            .map_err(|e| bad(&format!("{f}.box_2d"), e.to_string()))?;
        check_box(&p, &format!("{f}.box_3d"), &o.box_3d)?;
        if let Some(c) = &o.coco {
            c.parse::<ardet_core::Category>()
                .map_err(|e| bad(&format!("{f}.coco"), e.to_string()))?;
        }
        if kind == DatasetKind::ScanNet {
            if o.instance_id.is_none() {
                return Err(bad(
                    &format!("{f}.instance_id"),
                    "missing field (ScanNet objects carry it)".into(),
                ));
            }
            match o.visible_fraction {
                None => {
                    return Err(bad(
                        &format!("{f}.visible_fraction"),
                        "missing field (ScanNet objects carry it)".into(),
                    ));
                }
                Some(v) if !(0.0..=1.0).contains(&v) => {
                    return Err(bad(
                        &format!("{f}.visible_fraction"),
                        format!("{v} is not in [0, 1]"),
                    ));
                }
                Some(_) => {}
            }
        }
    }
    if entry.n_objects != file.objects.len() {
        return Err(format_err(
            index_path,
            format!("{field}.n_objects"),
            format!(
                "{}, but {} lists {}",
                entry.n_objects,
                entry.frame_json,
                file.objects.len()
            ),
        ));
    }
    if entry.n_points != points.rows {
        return Err(format_err(
            index_path,
            format!("{field}.n_points"),
            format!("{}, but the frame has {}", entry.n_points, points.rows),
        ));
    }
    // ScanNet: the scene in the frame's folder.
    let (instance_column, scene) = match kind {
        DatasetKind::SunRgbd => (None, None),
        DatasetKind::ScanNet => {
            let col = points.require_column("instance_id")?;
            let scene_rel = match entry.frame_json.rsplit_once('/') {
                Some((d, _)) => format!("{d}/scene.json"),
                None => "scene.json".to_owned(),
            };
            let si = scenes
                .iter()
                .position(|s| s.rel == scene_rel)
                .ok_or_else(|| {
                    format_err(
                        index_path,
                        "scenes",
                        format!(
                            "{scene_rel} (the scene of {}) is not listed",
                            entry.frame_id
                        ),
                    )
                })?;
            let s = &mut scenes[si];
            if !s.file.frames.contains(&entry.frame_id) {
                return Err(format_err(
                    &s.json_path,
                    "frames",
                    format!("does not list {}", entry.frame_id),
                ));
            }
            if s.vertices.is_none() {
                let sdir = s.json_path.parent().unwrap_or(root).to_path_buf();
                let v = F32Array::read(
                    &sdir.join(&s.file.vertices.file),
                    &sdir.join(&s.file.vertices.header),
                )?;
                if v.rows != s.file.vertices.count {
                    return Err(format_err(
                        &s.json_path,
                        "vertices.count",
                        format!(
                            "{}, but the array holds {} rows",
                            s.file.vertices.count, v.rows
                        ),
                    ));
                }
                if v.fields != s.file.vertices.fields || v.fields.get(..3) != Some(&xyz()[..]) {
                    return Err(format_err(
                        &s.json_path,
                        "vertices.fields",
                        format!(
                            "{:?} vs the header's {:?} (the first three must be x, y, z)",
                            s.file.vertices.fields, v.fields
                        ),
                    ));
                }
                s.instance_column = v.require_column("instance_id")?;
                s.vertices = Some(v);
            }
            (Some(col), Some(si))
        }
    };
    Ok(RealFrame {
        kind,
        json_path: p,
        file,
        image_path,
        points,
        instance_column,
        scene,
    })
}

fn xyz() -> [String; 3] {
    ["x".to_owned(), "y".to_owned(), "z".to_owned()]
}
