//! `detections.jsonl` of a session folder: a detector's output per frame and view, so a
//! recording made with an on-device detector (or the simulated one) can be replayed through
//! the stages without running the detector again (`ardet ablation --detector recorded`).
//!
//! One JSON object per line:
//! `{"frame": 3, "view": "original", "detections": [{"label": "chair", "p": 0.81,
//! "bbox": [x0, y0, x1, y1]}, ...]}` — `view` is `"original"` (boxes in the camera image's
//! pixels) or `"upright"` (boxes in the upright view the orientation stage derives from the
//! frame's gravity, `ardet_orient::GravityOrientation` with default settings); `label` is a
//! COCO name or id; `p` is the detector's probability `p_l`. A frame may have a line per view.
//! The reader rejects malformed lines, unknown views or labels, non-finite or inverted boxes
//! and probabilities outside `[0, 1]`, naming the file, line and field.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use ardet_core::{BBox, Category, DetectContext, Detection, Detector, Orientation, View};
use serde_json::{Value, json};

use crate::error::{Result, SessionError, io_err};
use crate::session::Session;

/// The file name inside a session folder.
pub const FILE_NAME: &str = "detections.jsonl";

/// One line of `detections.jsonl` as written (unknown keys are ignored: a recorder may add
/// its own).
#[derive(serde::Deserialize)]
struct Line {
    frame: u64,
    view: String,
    detections: Vec<LineDetection>,
}

#[derive(serde::Deserialize)]
struct LineDetection {
    label: Value,
    p: f64,
    bbox: [f64; 4],
}

/// Recorded detections by `(view, frame index)`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordedDetections {
    by_frame: BTreeMap<(View, u64), Vec<Detection>>,
}

impl RecordedDetections {
    /// No detections.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the detections of one frame in one view.
    pub fn insert(&mut self, view: View, frame: u64, detections: Vec<Detection>) {
        self.by_frame.insert((view, frame), detections);
    }

    /// Adds every frame of `other` (replacing frames recorded in both).
    pub fn extend(&mut self, other: RecordedDetections) {
        self.by_frame.extend(other.by_frame);
    }

    /// The detections of one frame in one view, if recorded.
    pub fn get(&self, view: View, frame: u64) -> Option<&[Detection]> {
        self.by_frame.get(&(view, frame)).map(Vec::as_slice)
    }

    /// Whether any frame was recorded in `view`.
    pub fn has_view(&self, view: View) -> bool {
        self.by_frame.keys().any(|(v, _)| *v == view)
    }

    /// Writes `detections.jsonl` into `dir` (lines ordered by view, then frame), in place:
    /// like `Session::write`, not atomic on its own.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join(FILE_NAME);
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path).map_err(io_err(&path))?);
        for ((view, frame), detections) in &self.by_frame {
            let dets: Vec<Value> = detections
                .iter()
                .map(|d| {
                    json!({"label": d.label.name(), "p": d.p_l,
                           "bbox": [d.bbox.x0, d.bbox.y0, d.bbox.x1, d.bbox.y1]})
                })
                .collect();
            let line = json!({"frame": frame, "view": view.as_str(), "detections": dets});
            writeln!(out, "{line}").map_err(io_err(&path))?;
        }
        out.flush().map_err(io_err(&path))
    }

    /// Reads `detections.jsonl` from `dir`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(FILE_NAME);
        let file = std::fs::File::open(&path).map_err(io_err(&path))?;
        let mut recorded = Self::new();
        let mut reader = std::io::BufReader::new(file);
        let mut line = String::new();
        let mut line_no = 0;
        loop {
            let more =
                ardet_core::limits::read_line_limited(&mut reader, &mut line).map_err(|e| {
                    SessionError::Format {
                        path: path.clone(),
                        line: line_no + 1,
                        field: String::new(),
                        reason: e.to_string(),
                    }
                })?;
            if !more {
                break;
            }
            line_no += 1;
            if line.trim().is_empty() {
                continue;
            }
            let err = |field: &str, reason: String| SessionError::Format {
                path: path.clone(),
                line: line_no,
                field: field.to_owned(),
                reason,
            };
            // serde_json reads a struct from an array too: a line is an object.
            if !line.trim_start().starts_with('{') {
                return Err(err("", "expected a JSON object".into()));
            }
            let mut de = serde_json::Deserializer::from_str(&line);
            let parsed: Line = serde_path_to_error::deserialize(&mut de).map_err(|e| {
                let (field, reason) = crate::json::serde_field(&e);
                err(&field, reason)
            })?;
            de.end()
                .map_err(|e| err("", format!("invalid JSON: {e}")))?;
            let view = match parsed.view.as_str() {
                "original" => View::Original,
                "upright" => View::Upright,
                other => {
                    return Err(err(
                        "view",
                        format!("expected \"original\" or \"upright\", got {other:?}"),
                    ));
                }
            };
            let (frame, dets) = (parsed.frame, parsed.detections);
            if dets.len() > ardet_core::limits::MAX_DETECTIONS_PER_FRAME {
                return Err(err(
                    "detections",
                    format!(
                        "{} detections: at most {} per frame (ardet_core::limits::MAX_DETECTIONS_PER_FRAME)",
                        dets.len(),
                        ardet_core::limits::MAX_DETECTIONS_PER_FRAME
                    ),
                ));
            }
            let mut detections = Vec::with_capacity(dets.len());
            for (j, d) in dets.iter().enumerate() {
                let field = |name: &str| format!("detections[{j}].{name}");
                let label = match &d.label {
                    Value::String(name) => Category::from_name(name),
                    Value::Number(id) => id
                        .as_u64()
                        .and_then(|id| u32::try_from(id).ok())
                        .map_or_else(
                            || Category::from_name(&id.to_string()),
                            Category::try_from_coco_id,
                        ),
                    other => {
                        return Err(err(
                            &field("label"),
                            format!("expected a COCO name or id, got {other}"),
                        ));
                    }
                }
                .map_err(|e| err(&field("label"), e.to_string()))?;
                let (p_l, bbox) = (d.p, d.bbox);
                let detection = Detection {
                    bbox: BBox::new(bbox[0], bbox[1], bbox[2], bbox[3])
                        .map_err(|e| err(&field("bbox"), e.to_string()))?,
                    label,
                    p_l,
                };
                detection
                    .validate("detection")
                    .map_err(|e| err(&field("p"), e.to_string()))?;
                detections.push(detection);
            }
            if recorded
                .by_frame
                .insert((view, frame), detections)
                .is_some()
            {
                return Err(err(
                    "frame",
                    format!("frame {frame} recorded twice in the {} view", view.as_str()),
                ));
            }
        }
        Ok(recorded)
    }
}

/// Runs `detector` on every frame of `session` behind `orientation` (`None`: the original
/// view) and records its detections under `view` — the orientation and detector stages
/// alone, called as [`ardet_core::Pipeline`] calls them (validated frame, validated
/// detections). The one detection pass of the experiment harness and of
/// `ardet synth --detections`.
pub fn record_frames<O: Orientation, D: Detector>(
    mut orientation: Option<O>,
    mut detector: D,
    session: &Session,
    view: View,
) -> Result<RecordedDetections> {
    let mut recorded = RecordedDetections::new();
    let mut detections: Vec<Detection> = Vec::new();
    for f in &session.frames {
        let stage = |source| SessionError::Stage {
            frame: f.index,
            source,
        };
        let frame = f.ar_frame(&session.intrinsics)?;
        frame.validate().map_err(stage)?;
        let upright = orientation.upright(&frame).map_err(stage)?;
        detections.clear();
        detector
            .detect(&DetectContext::new(&frame, &upright), &mut detections)
            .map_err(stage)?;
        for (i, d) in detections.iter().enumerate() {
            d.validate(&format!("detections[{i}]"))
                .map_err(|e| stage(ardet_core::Error::stage(ardet_core::StageKind::Detector, e)))?;
        }
        recorded.insert(view, f.index, detections.clone());
    }
    Ok(recorded)
}

/// Replays recorded detections as a [`Detector`]: on each frame it returns what was recorded
/// for that frame's index in one view, and fails (naming the frame and the view) where
/// nothing was. The view must be the one the pipeline detects in ([`View::of_orientation`]).
///
/// ```
/// use ardet_core::{BBox, Category, Detection, Pipeline, View};
/// use ardet_session::{RecordedDetections, RecordedDetector};
/// let mut recorded = RecordedDetections::new();
/// let chair = Category::from_name("chair")?;
/// let chair = Detection { bbox: BBox::new(1.0, 1.0, 9.0, 9.0)?, label: chair, p_l: 0.75 };
/// recorded.insert(View::Original, 0, vec![chair]);
/// let mut pipeline = Pipeline::new().with_detector(RecordedDetector::new(&recorded, View::Original));
/// # let k = ardet_core::Intrinsics::new(10.0, 10.0, 5.0, 5.0, 10, 10)?;
/// # let gravity = ardet_core::Gravity::InCamera(ardet_core::nalgebra::Vector3::new(0.0, 1.0, 0.0));
/// # let frame = ardet_core::ArFrame::new(k, ardet_core::nalgebra::Isometry3::identity(), gravity);
/// let out = pipeline.run(&frame)?;
/// assert_eq!(out.detections[0].p_l, 0.75);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct RecordedDetector<'a> {
    recorded: &'a RecordedDetections,
    view: View,
}

impl<'a> RecordedDetector<'a> {
    /// Replays `recorded`'s detections of `view`.
    pub fn new(recorded: &'a RecordedDetections, view: View) -> Self {
        RecordedDetector { recorded, view }
    }
}

impl Detector for RecordedDetector<'_> {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let cached = self
            .recorded
            .get(self.view, ctx.frame.index)
            .ok_or_else(|| {
                ardet_core::Error::stage(
                    ardet_core::StageKind::Detector,
                    format!(
                        "no recorded {} detections for frame {}",
                        self.view, ctx.frame.index
                    ),
                )
            })?;
        out.extend_from_slice(cached);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chair(p_l: f64) -> Detection {
        Detection {
            bbox: BBox::new(10.0, 20.0, 110.5, 220.25).unwrap(),
            label: Category::from_name("chair").unwrap(),
            p_l,
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = RecordedDetections::new();
        r.insert(View::Original, 0, vec![chair(0.8125), chair(0.1)]);
        r.insert(View::Upright, 0, vec![]);
        r.insert(View::Upright, 7, vec![chair(1.0 / 3.0)]);
        r.write(dir.path()).unwrap();
        let back = RecordedDetections::read(dir.path()).unwrap();
        assert_eq!(back, r);
        assert!(back.has_view(View::Upright));
        assert_eq!(back.get(View::Upright, 7).unwrap()[0].p_l, 1.0 / 3.0);
        assert!(back.get(View::Original, 7).is_none());
    }

    #[test]
    fn bad_lines_name_the_file_line_and_field() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (r#"{"frame":0,"view":"sideways","detections":[]}"#, "view"),
            (
                r#"{"frame":0,"view":"original","detections":[{"label":"sofa","p":0.5,"bbox":[0,0,1,1]}]}"#,
                "detections[0].label",
            ),
            (
                r#"{"frame":0,"view":"original","detections":[{"label":62,"p":1.5,"bbox":[0,0,1,1]}]}"#,
                "detections[0].p",
            ),
            (
                r#"{"frame":0,"view":"original","detections":[{"label":62,"p":0.5,"bbox":[5,0,1,1]}]}"#,
                "detections[0].bbox",
            ),
            (
                r#"{"frame":0,"view":"original","detections":[{"label":62,"p":0.5,"bbox":[0,0,1]}]}"#,
                "detections[0].bbox",
            ),
            (
                r#"{"frame":0,"view":"original","detections":[{"label":62,"p":0.5,"bbox":[0,0,1,1]}"#,
                "detections",
            ),
            (r#"{"view":"original","detections":[]}"#, "frame"),
            (
                r#"{"frame":0,"view":"original","detections":[{"label":62,"bbox":[0,0,1,1]}]}"#,
                "detections[0].p",
            ),
            (r#"{"frame":-1,"view":"original","detections":[]}"#, "frame"),
            (r#"[0,"original",[]]"#, ""),
            (
                "{\"frame\":0,\"view\":\"original\",\"detections\":[]}\n{\"frame\":0,\"view\":\"original\",\"detections\":[]}",
                "frame",
            ),
        ];
        for (text, field) in cases {
            std::fs::write(dir.path().join(FILE_NAME), text).unwrap();
            let e = RecordedDetections::read(dir.path()).unwrap_err();
            match &e {
                SessionError::Format { path, field: f, .. } => {
                    assert!(path.ends_with(FILE_NAME));
                    assert_eq!(f, field, "{e}");
                }
                other => panic!("unexpected {other}"),
            }
        }
        std::fs::remove_file(dir.path().join(FILE_NAME)).unwrap();
        assert!(matches!(
            RecordedDetections::read(dir.path()),
            Err(SessionError::Io { .. })
        ));
    }
}
