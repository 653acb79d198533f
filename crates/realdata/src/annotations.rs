//! `annotations.json`: every annotated object of every frame of an imported session, COCO
//! category or not, with the metric truth a size study needs.
//!
//! ```json
//! {"format": "ardet-realdata-annotations", "version": 1, "dataset": "sunrgbd",
//!  "source": "sunrgbd/000001",
//!  "frames": [{"index": 0, "frame_id": "sunrgbd/000001", "objects": [
//!    {"id": 0, "name": "bed", "coco": "bed", "box_original": [x0, y0, x1, y1],
//!     "box_upright": [x0, y0, x1, y1], "truncation_3d": 0.019, "untruncated": true,
//!     "true_height_m": 1.9696, "true_width_m": 2.1334, "true_max_horizontal_m": 2.3021,
//!     "box_3d": {"center": [x, y, z], "size": [sx, sy, sz], "yaw": r}}]}]}
//! ```
//!
//! - `source`: the realdata frame id(s) of the session, joined by `", "`.
//! - `id`: the object id of the ground truth (`GtInstance::object_id`): SUN RGB-D's per-frame
//!   object `id`, ScanNet's `instance_id` (stable across frames).
//! - `name`: the dataset's class name; `coco`: the COCO category name or `null`.
//! - `box_original`: the realdata `box_2d`; `box_upright`: the same object in the upright
//!   view of the session's `gt_upright.json` (see [`mod@crate::import`] for the rule per data set).
//! - `truncation_3d`: `box_3d_projected_truncation` (fraction of the projected 3D box outside
//!   the image; `null` when a corner is behind the camera); `untruncated` = non-null and
//!   `< 0.1` (the realdata README's definition).
//! - `true_height_m` = `sz`; `true_width_m` = the apparent width
//!   ([`crate::geometry::apparent_width`], = `gt_apparent_width` of `verification.json`);
//!   `true_max_horizontal_m` = `max(sx, sy)`.
//! - `box_3d`: in the session's (ardet, +y up) world: `center` = `M·center`, `size` = the
//!   dataset's `[sx, sy, sz]` (`sz` vertical), `yaw` = the dataset's yaw, now about +y
//!   (see [`crate::geometry::ardet_object_pose`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Result, format_err, io_err};

/// The file name in a session folder.
pub const FILE_NAME: &str = "annotations.json";
/// The `format` value.
pub const FORMAT_NAME: &str = "ardet-realdata-annotations";
/// The `version` value.
pub const FORMAT_VERSION: u64 = 1;

/// `annotations.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Annotations {
    /// [`FORMAT_NAME`].
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub version: u64,
    /// `"sunrgbd"` or `"scannet"`.
    pub dataset: String,
    /// The realdata frame id(s), joined by `", "`.
    pub source: String,
    /// One entry per session frame.
    pub frames: Vec<AnnotatedFrame>,
}

/// One frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnnotatedFrame {
    /// The session frame index.
    pub index: u64,
    /// The realdata frame id.
    pub frame_id: String,
    /// Every annotated object of the frame.
    pub objects: Vec<AnnotatedObject>,
}

/// One object of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnnotatedObject {
    /// Object id (as in the ground truth's `object_id`).
    pub id: u32,
    /// The dataset's class name.
    pub name: String,
    /// COCO category name, `None` when none maps.
    pub coco: Option<String>,
    /// `[x0, y0, x1, y1]` in the original image.
    pub box_original: [f64; 4],
    /// `[x0, y0, x1, y1]` in the upright view.
    pub box_upright: [f64; 4],
    /// Fraction of the projected 3D box outside the image (`None`: a corner is behind).
    pub truncation_3d: Option<f64>,
    /// `truncation_3d` is known and `< 0.1`.
    pub untruncated: bool,
    /// `sz`, metres.
    pub true_height_m: f64,
    /// The apparent width, metres.
    pub true_width_m: f64,
    /// `max(sx, sy)`, metres.
    pub true_max_horizontal_m: f64,
    /// The 3D box in the session's world.
    pub box_3d: AnnotatedBox3d,
}

/// A 3D box in ardet's +y-up world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnnotatedBox3d {
    /// Centre, metres.
    pub center: [f64; 3],
    /// `[sx, sy, sz]`, metres (`sz` vertical).
    pub size: [f64; 3],
    /// Rotation about +y, radians.
    pub yaw: f64,
}

impl Annotations {
    /// Writes `dir/annotations.json` (pretty JSON, deterministic).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let p = dir.join(FILE_NAME);
        self.check(&p)?;
        let text =
            serde_json::to_string_pretty(self).map_err(|e| format_err(&p, "", e.to_string()))?;
        std::fs::write(&p, text + "\n").map_err(io_err(&p))
    }

    /// Reads `dir/annotations.json`, strictly (unknown fields, a wrong format name or
    /// version, non-finite numbers are errors naming the file and the field).
    pub fn read(dir: &Path) -> Result<Annotations> {
        let p = dir.join(FILE_NAME);
        let a: Annotations = crate::source::read_json(&p)?;
        a.check(&p)?;
        Ok(a)
    }

    fn check(&self, p: &Path) -> Result<()> {
        if self.format != FORMAT_NAME {
            return Err(format_err(
                p,
                "format",
                format!("{:?} is not {FORMAT_NAME:?}", self.format),
            ));
        }
        if self.version != FORMAT_VERSION {
            return Err(format_err(
                p,
                "version",
                format!(
                    "{} is not supported (this reader reads {FORMAT_VERSION})",
                    self.version
                ),
            ));
        }
        for (i, f) in self.frames.iter().enumerate() {
            for (j, o) in f.objects.iter().enumerate() {
                let field = format!("frames[{i}].objects[{j}]");
                let sizes = [o.true_height_m, o.true_width_m, o.true_max_horizontal_m];
                let mut nums = o
                    .box_original
                    .iter()
                    .chain(&o.box_upright)
                    .chain(o.truncation_3d.iter())
                    .chain(&sizes)
                    .chain(&o.box_3d.center)
                    .chain(&o.box_3d.size)
                    .chain(std::iter::once(&o.box_3d.yaw));
                if let Some(x) = nums.find(|x| !x.is_finite()) {
                    return Err(format_err(p, field, format!("not finite ({x})")));
                }
                if o.untruncated != o.truncation_3d.is_some_and(|t| t < 0.1) {
                    return Err(format_err(
                        p,
                        format!("{field}.untruncated"),
                        format!(
                            "{} contradicts truncation_3d {:?} (untruncated = known and < 0.1)",
                            o.untruncated, o.truncation_3d
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}
