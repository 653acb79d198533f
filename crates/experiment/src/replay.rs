//! The replay behind `ardet replay`: a JSON-lines stream of frames through the scale filter's size test (Eq. 2)
//! and the online semantic map (Alg. 1), every factor printed (spec §5.3), so the map can be
//! checked against an independent implementation.
//!
//! Input, one frame per line:
//! `{"camera_center":[x,y,z], "detections":[{"label":"chair" or 62, "p":0.8,
//! "loc":[x,y,z] or null, "size":[D_w,D_h] or null}]}`.
//! Output, one line per detection in input order:
//! `{"frame":i,"det":j,"label":"chair","p_l":…,"p_scale":…,"p_map":…,"p":…}`, every number at
//! full round-trip precision (shortest representation that parses back to the same `f64`).
//!
//! Choices where the paper is silent: frames are numbered from 0 and detections from 0 in input
//! order; blank lines are skipped (but counted in error line numbers); `loc` or `size` may be
//! omitted (same as `null`); a detection has geometry only when both are given, otherwise
//! `p_scale = 1` and `p_map = 0.5` (spec §5.2's bypass); unknown keys are errors (a typo such
//! as `"sise"` would otherwise silently drop the geometry); `label` is printed as its COCO name
//! whichever form the input used; every detection's category must be in the scale database,
//! with or without geometry; `p = p_scale · p_map · p_l` in that order of multiplication.

use std::io::{BufRead, Write};

use anyhow::{Context, anyhow, bail};
use ardet_core::nalgebra::Point3;
use ardet_core::{Category, Geometry, MapContext, MapObservation};
use ardet_map::{MapConfig, OnlineSemanticMap};
use ardet_scale::ScaleDb;
use serde_json::Value;

use crate::rerun_log::Recorder;

/// The penalty of Eq. 2 (spec §5.2 default).
const P_SCALE_PENALTY: f64 = 0.5;

/// One detection of an input line.
#[derive(Debug, Clone, Copy)]
struct InputDetection {
    label: Category,
    p_l: f64,
    loc: Option<[f64; 3]>,
    size_m: Option<[f64; 2]>,
}

/// One output line.
#[derive(serde::Serialize)]
struct OutputLine {
    frame: usize,
    det: usize,
    label: &'static str,
    p_l: f64,
    p_scale: f64,
    p_map: f64,
    p: f64,
}

/// Replays `input` (named `origin` in errors) against `db`, writing JSON lines to `output`.
pub fn replay(
    input: impl BufRead,
    output: impl Write,
    db: &ScaleDb,
    origin: &str,
) -> anyhow::Result<()> {
    replay_logged(input, output, db, origin, None)
}

/// [`replay`], also logging every frame to `recorder` (`ardet replay --rerun`).
pub fn replay_logged(
    input: impl BufRead,
    mut output: impl Write,
    db: &ScaleDb,
    origin: &str,
    recorder: Option<&Recorder>,
) -> anyhow::Result<()> {
    let mut map = OnlineSemanticMap::new(MapConfig::with_scales(db.table().clone()))?;
    let mut detections = Vec::new();
    let mut observations = Vec::new();
    let mut p_scale = Vec::new();
    let mut p_map = Vec::new();
    let mut frame = 0usize;
    let mut input = input;
    let mut line = String::new();
    let mut line_no = 0;
    loop {
        let at = |line_no: usize| format!("{origin}: line {line_no}");
        // Lines are bounded (ardet_core::limits::MAX_LINE_BYTES) before they are buffered.
        if !ardet_core::limits::read_line_limited(&mut input, &mut line)
            .with_context(|| at(line_no + 1))?
        {
            break;
        }
        line_no += 1;
        let at = || at(line_no);
        if line.trim().is_empty() {
            continue;
        }
        let camera = parse_frame(&line, &mut detections).with_context(at)?;
        observations.clear();
        p_scale.clear();
        for (j, d) in detections.iter().enumerate() {
            let range = db
                .range(d.label)
                .with_context(|| format!("detections[{j}].label"))
                .with_context(at)?;
            let geometry = match (d.loc, d.size_m) {
                (Some(loc), Some(size_m)) => {
                    let loc = Point3::from(loc);
                    Some(Geometry {
                        loc,
                        distance_m: (loc - camera).norm(),
                        size_m,
                        n_points: 0,
                    })
                }
                _ => None,
            };
            p_scale.push(match &geometry {
                Some(g) => ardet_scale::p_scale(range, g.size_m, P_SCALE_PENALTY),
                None => 1.0,
            });
            observations.push(MapObservation {
                label: d.label,
                p_l: d.p_l,
                geometry,
            });
        }
        p_map.clear();
        map.observe_frame(
            &MapContext::new(frame as u64, camera),
            &observations,
            &mut p_map,
        )
        .with_context(at)?;
        if let Some(r) = recorder {
            r.log_replay_frame(frame as u64, &camera, &observations, &p_scale, &p_map, &map)?;
        }
        for (j, d) in detections.iter().enumerate() {
            let line = OutputLine {
                frame,
                det: j,
                label: d.label.name(),
                p_l: d.p_l,
                p_scale: p_scale[j],
                p_map: p_map[j],
                p: p_scale[j] * p_map[j] * d.p_l,
            };
            serde_json::to_writer(&mut output, &line)?;
            output.write_all(b"\n")?;
        }
        frame += 1;
    }
    output.flush()?;
    Ok(())
}

/// One input line as written (serde; every key known, `loc`/`size` optional or `null`).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameLine {
    camera_center: Vec<f64>,
    detections: Vec<DetectionLine>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DetectionLine {
    label: Value,
    p: f64,
    #[serde(default)]
    loc: Option<Vec<f64>>,
    #[serde(default)]
    size: Option<Vec<f64>>,
}

/// Exactly `N` numbers (serde has already refused anything but finite numbers).
fn numbers<const N: usize>(v: &[f64], field: &str) -> anyhow::Result<[f64; N]> {
    <[f64; N]>::try_from(v).map_err(|_| {
        anyhow!(
            "{field}: expected an array of {N} numbers, got {} elements",
            v.len()
        )
    })
}

/// Parses one frame line into its camera centre and `detections`: serde with the path of the
/// offending field in every error (`detections[2].loc: invalid length 4, …`), then the
/// checks serde cannot make (ranges, limits, known labels).
fn parse_frame(line: &str, detections: &mut Vec<InputDetection>) -> anyhow::Result<Point3<f64>> {
    // serde_json would read a struct from an array too: a frame is an object.
    if !line.trim_start().starts_with('{') {
        bail!("frame: expected a JSON object");
    }
    let mut de = serde_json::Deserializer::from_str(line);
    let frame: FrameLine = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        if path == "." {
            anyhow!("frame: {}", e.inner())
        } else {
            anyhow!("{path}: {}", e.inner())
        }
    })?;
    de.end().map_err(|e| anyhow!("malformed JSON: {e}"))?;
    let camera = numbers::<3>(&frame.camera_center, "camera_center")?;
    ardet_core::limits::check_point("camera_center", &camera)?;
    if frame.detections.len() > ardet_core::limits::MAX_DETECTIONS_PER_FRAME {
        bail!(
            "detections: {} in one frame, at most {} (ardet_core::limits::MAX_DETECTIONS_PER_FRAME)",
            frame.detections.len(),
            ardet_core::limits::MAX_DETECTIONS_PER_FRAME
        );
    }
    detections.clear();
    for (j, d) in frame.detections.into_iter().enumerate() {
        let field = format!("detections[{j}]");
        let label = label(&d.label, &format!("{field}.label"))?;
        if !(0.0..=1.0).contains(&d.p) {
            bail!("{field}.p: must lie in [0, 1] (got {})", d.p);
        }
        let loc = d
            .loc
            .map(|v| numbers::<3>(&v, &format!("{field}.loc")))
            .transpose()?;
        if let Some(loc) = &loc {
            ardet_core::limits::check_point(&format!("{field}.loc"), loc)?;
        }
        let size = d
            .size
            .map(|v| numbers::<2>(&v, &format!("{field}.size")))
            .transpose()?;
        if let Some(size) = size {
            if let Some(i) = size.iter().position(|&s| s < 0.0) {
                bail!("{field}.size[{i}]: must be >= 0 (got {})", size[i]);
            }
        }
        detections.push(InputDetection {
            label,
            p_l: d.p,
            loc,
            size_m: size,
        });
    }
    Ok(Point3::from(camera))
}

/// A COCO name or official COCO id.
fn label(v: &Value, field: &str) -> anyhow::Result<Category> {
    match v {
        Value::String(name) => Category::from_name(name).with_context(|| field.to_owned()),
        Value::Number(n) => {
            let id = n
                .as_u64()
                .and_then(|id| u32::try_from(id).ok())
                .ok_or_else(|| anyhow!("{field}: {n} is not a COCO category id"))?;
            Category::try_from_coco_id(id).with_context(|| field.to_owned())
        }
        other => bail!("{field}: expected a COCO name or id, got {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db() -> ScaleDb {
        ScaleDb::from_toml_str(
            "[[category]]\nname = \"chair\"\nwidth = [0.5, 1.0]\nheight = [0.6, 2.0]\n\n\
             [[category]]\nid = 63\nwidth = [0.25, 3.0]\nheight = [0.4, 1.0]\n",
            "test.toml",
        )
        .unwrap()
    }

    fn run_str(input: &str) -> anyhow::Result<Vec<Value>> {
        let mut out = Vec::new();
        replay(input.as_bytes(), &mut out, &db(), "in.jsonl")?;
        Ok(String::from_utf8(out)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect())
    }

    fn sigmoid(x: f64) -> f64 {
        1.0 / (1.0 + (-x).exp())
    }

    #[test]
    fn replays_a_hand_computed_stream() {
        let input = r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.8,"loc":[0,0,2],"size":[0.7,0.9]},{"label":63,"p":0.4,"loc":null,"size":[1,1]}]}

{"camera_center":[2,0,2],"detections":[{"label":62,"p":0.6,"loc":[0,0,2],"size":[5.0,0.9]}]}
"#;
        let out = run_str(input).unwrap();
        assert_eq!(out.len(), 3);
        // Frame 0, det 0: a new superpoint, E_in = 0.8, p_map = σ(0.8); size plausible.
        let p_map = sigmoid(0.8);
        assert_eq!(
            out[0],
            serde_json::json!({"frame":0,"det":0,"label":"chair","p_l":0.8,"p_scale":1.0,
                "p_map":p_map,"p":1.0 * p_map * 0.8})
        );
        // Frame 0, det 1: no loc, so no geometry: p_scale 1, p_map 0.5; label printed as a name.
        assert_eq!(
            out[1],
            serde_json::json!({"frame":0,"det":1,"label":"couch","p_l":0.4,"p_scale":1.0,
                "p_map":0.5,"p":1.0 * 0.5 * 0.4})
        );
        // Frame 1 (the blank line is skipped): seen from 90° away, rewarded: 0.8 + (0.3 + 1);
        // 5 m wide: p_scale = 0.5.
        let p_map = sigmoid(0.8 + (0.3 + 1.0));
        assert_eq!(
            out[2],
            serde_json::json!({"frame":1,"det":0,"label":"chair","p_l":0.6,"p_scale":0.5,
                "p_map":p_map,"p":0.5 * p_map * 0.6})
        );
    }

    #[test]
    fn numbers_are_printed_at_full_precision() {
        let input = r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.1234567890123456789,"loc":[0,0,2],"size":[0.7,0.9]}]}"#;
        let mut out = Vec::new();
        replay(input.as_bytes(), &mut out, &db(), "in").unwrap();
        let text = String::from_utf8(out).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        let p_map = sigmoid(0.12345678901234568);
        assert_eq!(v["p_map"].as_f64().unwrap().to_bits(), p_map.to_bits());
        assert!(text.contains("\"p_l\":0.12345678901234568,"), "{text}");
    }

    #[test]
    fn errors_name_the_line_and_field() {
        let ok = r#"{"camera_center":[0,0,0],"detections":[]}"#;
        let cases = [
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":NaN}]}"#,
                "detections[0].p: expected value",
            ),
            (
                r#"{"camera_center":[0,0],"detections":[]}"#,
                "camera_center: expected an array of 3 numbers, got 2",
            ),
            (
                r#"{"camera_center":[0,0,"x"],"detections":[]}"#,
                "camera_center[2]: invalid type: string \"x\", expected f64",
            ),
            (
                r#"{"detections":[]}"#,
                "frame: missing field `camera_center`",
            ),
            (
                r#"{"camera_center":[0,0,0]}"#,
                "frame: missing field `detections`",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chiar","p":0.5}]}"#,
                "detections[0].label",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":61,"p":0.5}]}"#,
                "detections[0].label",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"tv","p":0.5}]}"#,
                "\"tv\"",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":1.5}]}"#,
                "detections[0].p: must lie in [0, 1]",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair"}]}"#,
                "detections[0]: missing field `p`",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.5,"loc":[1,2,3,4]}]}"#,
                "detections[0].loc: expected an array of 3 numbers, got 4",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.5,"size":[1]}]}"#,
                "detections[0].size: expected an array of 2 numbers, got 1",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.5,"size":[1,-1]}]}"#,
                "detections[0].size[1]: must be >= 0",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.5,"sise":[1,1]}]}"#,
                "detections[0].sise: unknown field `sise`",
            ),
            (
                r#"{"camera_center":[0,0,0],"detections":[{"label":"chair","p":0.5,"loc":[0,0,0],"size":[1,1]}]}"#,
                "camera centre",
            ),
            (
                r#"{"camera_center":[0,0,1e999],"detections":[]}"#,
                "camera_center[2]: number out of range",
            ),
            (r#"[1,2]"#, "frame: expected a JSON object"),
        ];
        let mut wrong = Vec::new();
        for (bad, needle) in cases {
            let input = format!("{ok}\n{ok}\n{bad}\n{ok}\n");
            let err = format!("{:#}", run_str(&input).unwrap_err());
            if !(err.contains("in.jsonl: line 3") && err.contains(needle)) {
                wrong.push(format!("{err} lacks {needle}"));
            }
        }
        assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    }
}
