//! `session.json` and `frames.jsonl` as written, read with serde through
//! `serde_path_to_error` (every error names the field path), then checked and turned into the
//! data model: finite numbers (JSON has no others), unit quaternions, exactly one gravity,
//! intrinsics that validate, paths that stay inside the folder, known categories.

use std::path::Path;

use ardet_core::{Category, Gravity, Intrinsics};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use serde_json::Value;

use crate::error::{Result, SessionError};
use crate::format::unsafe_relative_path;
use crate::model::{FrameTruth, HoldMode, ObjectInfo, SessionFrame};

/// Where a value sits: the file, the line (0 for whole-file documents).
#[derive(Clone, Copy)]
pub(crate) struct At<'a> {
    pub(crate) path: &'a Path,
    pub(crate) line: usize,
}

impl At<'_> {
    pub(crate) fn err(&self, field: &str, reason: String) -> SessionError {
        SessionError::Format {
            path: self.path.to_path_buf(),
            line: self.line,
            field: field.to_owned(),
            reason,
        }
    }

    /// `text` as a `T`, errors naming the field path (`world_from_camera.translation_m`).
    pub(crate) fn parse<'de, T: Deserialize<'de>>(&self, text: &'de str) -> Result<T> {
        let mut de = serde_json::Deserializer::from_str(text);
        let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let (field, reason) = crate::json::serde_field(&e);
            // A whole-file document (line 0) gets the line serde stopped at.
            let line = if self.line == 0 {
                e.inner().line()
            } else {
                self.line
            };
            At { line, ..*self }.err(&field, reason)
        })?;
        de.end()
            .map_err(|e| self.err("", format!("invalid JSON: {e}")))?;
        Ok(value)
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
}

/// The two fields read before anything else, so that a file of another format or version is
/// named as such rather than by its first unknown field.
#[derive(Deserialize)]
pub(crate) struct FormatLine {
    pub(crate) format: String,
    pub(crate) version: u64,
}

/// `session.json` (the fields a reader needs; the rest, such as `conventions`, is ignored).
#[derive(Deserialize)]
pub(crate) struct HeaderFile {
    intrinsics: IntrinsicsLine,
    #[serde(default)]
    pub(crate) seed: Option<u64>,
    #[serde(default)]
    pub(crate) dataset: Option<String>,
    #[serde(default)]
    pub(crate) room_size_m: Option<[f64; 3]>,
    #[serde(default)]
    objects: Vec<ObjectLine>,
    pub(crate) n_frames: u64,
}

#[derive(Deserialize)]
struct IntrinsicsLine {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: u32,
    height: u32,
}

#[derive(Deserialize)]
struct PoseLine {
    rotation_xyzw: [f64; 4],
    translation_m: [f64; 3],
}

#[derive(Deserialize)]
struct ObjectLine {
    id: u32,
    name: String,
    category: Value,
    extent_m: [f64; 3],
    world_from_object: PoseLine,
}

/// One line of `frames.jsonl`.
#[derive(Deserialize)]
pub(crate) struct FrameLine {
    index: u64,
    timestamp_s: f64,
    world_from_camera: PoseLine,
    gravity: GravityLine,
    points_in_world: Vec<[f64; 3]>,
    #[serde(default)]
    image: Option<String>,
    #[serde(default)]
    depth: Option<DepthLine>,
    #[serde(default)]
    truth: Option<TruthLine>,
}

#[derive(Deserialize)]
struct GravityLine {
    #[serde(default)]
    in_camera: Option<[f64; 3]>,
    #[serde(default)]
    in_world: Option<[f64; 3]>,
}

#[derive(Deserialize)]
struct DepthLine {
    path: String,
    intrinsics: IntrinsicsLine,
}

#[derive(Deserialize)]
struct TruthLine {
    world_from_camera: PoseLine,
    vio_from_true: PoseLine,
    roll_rad: f64,
    upright_roll_rad: f64,
    gravity_in_camera: [f64; 3],
    hold: HoldMode,
    upright_intrinsics: IntrinsicsLine,
}

fn intrinsics(at: At<'_>, k: &IntrinsicsLine, field: &str) -> Result<Intrinsics> {
    let k = Intrinsics {
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
        width: k.width,
        height: k.height,
    };
    k.validate().map_err(|e| at.err(field, e.to_string()))?;
    Ok(k)
}

fn pose(at: At<'_>, p: &PoseLine, field: &str) -> Result<Isometry3<f64>> {
    let [x, y, z, w] = p.rotation_xyzw;
    let quat = Quaternion::new(w, x, y, z);
    let norm = quat.norm();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(at.err(
            &format!("{field}.rotation_xyzw"),
            format!("quaternion norm {norm} is not 1"),
        ));
    }
    let [tx, ty, tz] = p.translation_m;
    Ok(Isometry3::from_parts(
        Translation3::new(tx, ty, tz),
        UnitQuaternion::from_quaternion(quat),
    ))
}

/// A COCO category by name or official id.
pub(crate) fn category(at: At<'_>, v: &Value, field: &str) -> Result<Category> {
    match v {
        Value::String(s) => s
            .parse::<Category>()
            .map_err(|e| at.err(field, e.to_string())),
        Value::Number(n) => {
            let id = n
                .as_u64()
                .ok_or_else(|| at.err(field, format!("{n} is not a COCO category id")))?;
            let id = u32::try_from(id)
                .map_err(|_| at.err(field, format!("{id} does not fit in 32 bits")))?;
            Category::try_from_coco_id(id).map_err(|e| at.err(field, e.to_string()))
        }
        other => Err(at.err(
            field,
            format!("expected a category name or id, found {other}"),
        )),
    }
}

impl HeaderFile {
    /// The intrinsics and the objects, checked.
    pub(crate) fn model(&self, at: At<'_>) -> Result<(Intrinsics, Vec<ObjectInfo>)> {
        let k = intrinsics(at, &self.intrinsics, "intrinsics")?;
        let objects = self
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let f = format!("objects[{i}]");
                Ok(ObjectInfo {
                    id: o.id,
                    name: o.name.clone(),
                    category: match &o.category {
                        Value::Null => None,
                        v => Some(category(at, v, &format!("{f}.category"))?),
                    },
                    extent_m: o.extent_m,
                    world_from_object: pose(
                        at,
                        &o.world_from_object,
                        &format!("{f}.world_from_object"),
                    )?,
                })
            })
            .collect::<Result<_>>()?;
        Ok((k, objects))
    }
}

impl FrameLine {
    /// The frame (without images or depth, which the caller loads) and its depth declaration
    /// `(path, K_d)`, checked.
    pub(crate) fn model(self, at: At<'_>) -> Result<(SessionFrame, Option<(String, Intrinsics)>)> {
        let world_from_camera = pose(at, &self.world_from_camera, "world_from_camera")?;
        let gravity = match (self.gravity.in_camera, self.gravity.in_world) {
            (Some(g), None) => Gravity::InCamera(Vector3::from(g)),
            (None, Some(g)) => Gravity::InWorld(Vector3::from(g)),
            _ => {
                return Err(at.err(
                    "gravity",
                    "expected exactly one of in_camera, in_world".into(),
                ));
            }
        };
        gravity
            .validate()
            .map_err(|e| at.err("gravity", e.to_string()))?;
        if let Some(rel) = &self.image {
            at.safe_path(rel, "image")?;
        }
        let depth = match self.depth {
            None => None,
            Some(d) => {
                at.safe_path(&d.path, "depth.path")?;
                let k = intrinsics(at, &d.intrinsics, "depth.intrinsics")?;
                Some((d.path, k))
            }
        };
        let truth = match self.truth {
            None => None,
            Some(t) => Some(FrameTruth {
                world_from_camera: pose(at, &t.world_from_camera, "truth.world_from_camera")?,
                vio_from_true: pose(at, &t.vio_from_true, "truth.vio_from_true")?,
                roll_rad: t.roll_rad,
                upright_roll_rad: t.upright_roll_rad,
                gravity_in_camera: Vector3::from(t.gravity_in_camera),
                hold: t.hold,
                upright_intrinsics: intrinsics(
                    at,
                    &t.upright_intrinsics,
                    "truth.upright_intrinsics",
                )?,
            }),
        };
        let frame = SessionFrame {
            index: self.index,
            timestamp_s: self.timestamp_s,
            world_from_camera,
            gravity,
            points_in_world: self.points_in_world.into_iter().map(Point3::from).collect(),
            image_path: self.image,
            image: None,
            depth_path: None,
            depth: None,
            truth,
        };
        Ok((frame, depth))
    }
}
