//! # ardet-fuzz-targets
//!
//! One fuzz target per parser and per stage of ardet, each a plain `pub fn(&[u8])` so that the
//! same code runs under libFuzzer (the `fuzz/` cargo-fuzz crate, nightly) and in the normal
//! stable `cargo test --workspace` (`tests/corpus.rs` replays the committed seeds of
//! `fuzz/seeds/<target>/` and every past crash input of `fuzz/regressions/<target>/`).
//!
//! Issue 16: bad input never hangs, crashes or lies. Every target drives the real public API
//! and discards its `Result`s: an error is the right answer to bad bytes; a panic, a hang or a
//! huge allocation is the bug a target exists to find.
//!
//! Conventions shared by every target:
//! - Inputs longer than [`MAX_INPUT_LEN`] (1 MiB) are ignored (the target returns at once), so
//!   the work per input stays bounded by the library's own cost per byte.
//! - Targets whose API reads files or folders write the bytes into a fresh
//!   [`tempfile::TempDir`] first; inputs of several files are split on [`PART_SEPARATOR`]
//!   (`"\n----8<----\n"`), the parts in the order each target documents, missing trailing
//!   parts meaning "file absent".
//! - Text formats (JSON, TOML, JSON lines given as `&str`) return early on bytes that are not
//!   UTF-8 where the API takes `&str`; file-reading APIs get the raw bytes.

use std::path::Path;

use ardet_core::nalgebra::Point3;
use ardet_core::{Category, Geometry, MapContext, MapObservation};
use ardet_detect::{
    DecoderBinding, OutputLayout, SsdOutputs, TensorView, decode_tf_ssd, decode_ultralytics,
    decode_yolox,
};
use ardet_session::image::read_depth_png;
use ardet_session::{RecordedDetections, View};
use ardet_session::{Session, unsafe_relative_path};
use ardet_synth::furniture::{FurnitureLibrary, Manifest};
use ardet_synth::mesh::{Mesh, ObjImport, UpAxis};
use ardet_synth::trajectory::MotionProfile;

/// Inputs longer than this (1 MiB) are ignored by every target.
pub const MAX_INPUT_LEN: usize = 1 << 20;

/// Separates the files of a multi-file input: `"\n----8<----\n"`.
pub const PART_SEPARATOR: &[u8] = b"\n----8<----\n";

/// The names of every target, in the order of this file; `tests/corpus.rs` and the `fuzz/`
/// crate have one entry per name.
pub const TARGETS: [&str; 10] = [
    "session",
    "detections",
    "coco_eval",
    "scale_db",
    "map_file",
    "replay_stream",
    "motion_file",
    "obj_manifest",
    "decoder_tensors",
    "depth_png",
];

/// The target function called `name` (one of [`TARGETS`]).
pub fn target_by_name(name: &str) -> Option<fn(&[u8])> {
    Some(match name {
        "session" => session,
        "detections" => detections,
        "coco_eval" => coco_eval,
        "scale_db" => scale_db,
        "map_file" => map_file,
        "replay_stream" => replay_stream,
        "motion_file" => motion_file,
        "obj_manifest" => obj_manifest,
        "decoder_tensors" => decoder_tensors,
        "depth_png" => depth_png,
        _ => return None,
    })
}

/// Splits `data` on every [`PART_SEPARATOR`] (no separator: one part).
pub fn split_parts(data: &[u8]) -> Vec<&[u8]> {
    let mut parts = Vec::new();
    let mut rest = data;
    while let Some(at) = rest
        .windows(PART_SEPARATOR.len())
        .position(|w| w == PART_SEPARATOR)
    {
        parts.push(&rest[..at]);
        rest = &rest[at + PART_SEPARATOR.len()..];
    }
    parts.push(rest);
    parts
}

/// Joins `parts` with [`PART_SEPARATOR`] (the inverse of [`split_parts`] for parts that hold
/// no separator); used to build seeds.
pub fn join_parts(parts: &[&[u8]]) -> Vec<u8> {
    parts.join(PART_SEPARATOR)
}

/// A fresh temporary folder; `None` (the input is skipped) if the system cannot make one.
fn temp_dir() -> Option<tempfile::TempDir> {
    tempfile::Builder::new()
        .prefix("ardet-fuzz-")
        .tempdir()
        .ok()
}

/// Writes `parts[i]` as `dir/names[i]` for every part that exists.
fn write_parts(dir: &Path, names: &[&str], parts: &[&[u8]]) -> Option<()> {
    for (name, part) in names.iter().zip(parts) {
        std::fs::write(dir.join(name), part).ok()?;
    }
    Some(())
}

/// `session`: a session folder → [`Session::read`]`(dir, false)`.
///
/// Bytes: up to four parts split on [`PART_SEPARATOR`]: `session.json`, `frames.jsonl`,
/// `gt_original.json`, `gt_upright.json`, written under those names (a missing part is an
/// absent file; parts past the fourth are ignored). Images are not loaded; depth maps a frame
/// declares are read (they do not exist in the folder, unless the path names a written file).
/// When the session reads, every frame's [`ardet_core::ArFrame`] is built too.
pub fn session(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let Some(dir) = temp_dir() else { return };
    let parts = split_parts(data);
    let names = [
        "session.json",
        "frames.jsonl",
        "gt_original.json",
        "gt_upright.json",
    ];
    if write_parts(dir.path(), &names, &parts).is_none() {
        return;
    }
    if let Ok(s) = Session::read(dir.path(), false) {
        for f in &s.frames {
            let _ = f.ar_frame(&s.intrinsics);
        }
    }
}

/// `detections`: `detections.jsonl` of a session folder → [`RecordedDetections::read`].
///
/// Bytes: the whole file. When it reads, every recorded `(view, frame)` is looked up again.
pub fn detections(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let Some(dir) = temp_dir() else { return };
    if std::fs::write(dir.path().join(ardet_session::detections::FILE_NAME), data).is_err() {
        return;
    }
    if let Ok(rec) = RecordedDetections::read(dir.path()) {
        for view in [View::Original, View::Upright] {
            let _ = rec.has_view(view);
            for frame in 0..4 {
                let _ = rec.get(view, frame);
            }
        }
    }
}

/// `coco_eval`: COCO JSON → [`ardet_eval::CocoInstances::from_json_str`] and
/// [`ardet_eval::results_from_json_str`], then, when both parse, the COCO evaluation
/// ([`ardet_eval::evaluate`], with its summary) and the TIDE breakdown
/// ([`ardet_eval::tide::tide`], default thresholds).
///
/// Bytes: two parts split on [`PART_SEPARATOR`]: the instances (ground-truth) document, then
/// the results document; each must be UTF-8 (else that parser is skipped). One part: it is fed
/// to both parsers.
pub fn coco_eval(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let parts = split_parts(data);
    let gt_text = std::str::from_utf8(parts[0]).ok();
    let dt_text = std::str::from_utf8(parts.get(1).copied().unwrap_or(parts[0])).ok();
    let gt = gt_text.and_then(|t| ardet_eval::CocoInstances::from_json_str("gt.json", t).ok());
    let dt = dt_text.and_then(|t| ardet_eval::results_from_json_str("dt.json", t).ok());
    if let (Some(gt), Some(dt)) = (gt, dt) {
        if let Ok(eval) = ardet_eval::evaluate(&gt, &dt) {
            let _ = eval.summary().to_pycocotools_text();
        }
        let _ = ardet_eval::tide::tide(&gt, &dt, ardet_eval::tide::TideConfig::default());
    }
}

/// `scale_db`: TOML text → [`ardet_scale::ScaleDb::from_toml_str`]`(text, "fuzz")`.
///
/// Bytes: the database file (UTF-8, else skipped). When it parses, the range of every COCO
/// category is looked up.
pub fn scale_db(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(db) = ardet_scale::ScaleDb::from_toml_str(text, "fuzz") {
        for c in Category::all() {
            let _ = db.range(c);
        }
    }
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), bitwise: the checksum of the map
/// format (`ardet_map::persist`), recomputed by [`map_file`] for its repaired copy.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    c ^ 0xFFFF_FFFF
}

/// Length of a map file's header: magic (8), version (`u32`), payload length (`u64`).
const MAP_HEADER_LEN: usize = 8 + 4 + 8;

/// `data` with the payload length and the trailing CRC of a map file made consistent with its
/// size (the last 4 bytes are replaced by the CRC of everything before them), so that mutations
/// of the payload reach the decoder instead of stopping at the checksum; `None` when `data` is
/// shorter than a header and a CRC.
pub fn repair_map_file(data: &[u8]) -> Option<Vec<u8>> {
    let body_len = data.len().checked_sub(4)?;
    let payload_len = body_len.checked_sub(MAP_HEADER_LEN)? as u64;
    let mut fixed = data[..body_len].to_vec();
    fixed[12..MAP_HEADER_LEN].copy_from_slice(&payload_len.to_le_bytes());
    let crc = crc32(&fixed);
    fixed.extend_from_slice(&crc.to_le_bytes());
    Some(fixed)
}

/// `map_file`: a saved map → [`ardet_map::OnlineSemanticMap::load`], twice: the bytes as
/// given, then the copy [`repair_map_file`] makes (payload length and CRC recomputed, so the
/// fuzzer's payload mutations reach the decoder and its validation). For each map that loads:
/// one update ([`ardet_map::OnlineSemanticMap::observe_frame`]: a detection of the first
/// category of its scale table at `(0.5, 0, 2)` seen from the origin, and one without
/// geometry), a snapshot of every superpoint, and a save.
///
/// Bytes: the whole map file (`ardet_map::persist` documents the layout).
pub fn map_file(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    if let Ok(map) = ardet_map::OnlineSemanticMap::load(data) {
        exercise_map(map);
    }
    if let Some(fixed) = repair_map_file(data)
        && let Ok(map) = ardet_map::OnlineSemanticMap::load(&fixed[..])
    {
        exercise_map(map);
    }
}

/// One update, a snapshot and a save of a loaded map (see [`map_file`]).
fn exercise_map(mut map: ardet_map::OnlineSemanticMap) {
    let label = map.config().scales.iter().next().map(|(c, _)| c);
    if let Some(label) = label {
        let observations = [
            MapObservation {
                label,
                p_l: 0.8,
                geometry: Some(Geometry {
                    loc: Point3::new(0.5, 0.0, 2.0),
                    distance_m: 0.0,
                    size_m: [0.5, 0.9],
                    n_points: 12,
                }),
            },
            MapObservation {
                label,
                p_l: 0.4,
                geometry: None,
            },
        ];
        let mut p_map = Vec::new();
        let _ = map.observe_frame(
            &MapContext::new(0, Point3::origin()),
            &observations,
            &mut p_map,
        );
    }
    for sp in map.snapshot() {
        let _ = sp.top_label;
    }
    let _ = map.save(std::io::sink());
}

/// `replay_stream`: a JSON-lines frame stream → [`ardet_experiment::replay::replay`] with
/// the shipped scale database ([`ardet_scale::ScaleDb::shipped`]), the output discarded.
///
/// Bytes: the stream, one frame a line (`{"camera_center":[x,y,z],"detections":[…]}`, see
/// that module); read through [`std::io::BufRead`], so bytes that are not UTF-8 reach it.
pub fn replay_stream(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let db = ardet_scale::ScaleDb::shipped();
    let _ = ardet_experiment::replay::replay(data, std::io::sink(), &db, "fuzz");
}

/// `motion_file`: a phone trajectory text file (ARKit 13-column or ARCore 8-column lines) →
/// [`MotionProfile::load`].
///
/// Bytes: the whole file, written as `motion.txt` in a temporary folder.
pub fn motion_file(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let Some(dir) = temp_dir() else { return };
    let path = dir.path().join("motion.txt");
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let _ = MotionProfile::load(&path);
}

/// The default OBJ name of [`obj_manifest`] (a manifest that names no usable file).
const DEFAULT_OBJ_NAME: &str = "chair.obj";

/// `obj_manifest`: a furniture folder → [`FurnitureLibrary::load_dir`], and the OBJ alone →
/// [`Mesh::load_obj`] (default import, then +Z up in centimetres).
///
/// Bytes: two parts split on [`PART_SEPARATOR`]: `manifest.toml`, then one OBJ file. The OBJ is
/// written under the `file` of the manifest's first `[[mesh]]` when the manifest parses and
/// that name is a safe relative path ([`unsafe_relative_path`]) other than `manifest.toml`,
/// else as `chair.obj`. An empty first part means no manifest at all (every `*.obj` of the
/// folder is loaded); one part only: a manifest with no OBJ.
pub fn obj_manifest(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let Some(dir) = temp_dir() else { return };
    let parts = split_parts(data);
    let manifest = parts[0];
    if !manifest.is_empty() && std::fs::write(dir.path().join("manifest.toml"), manifest).is_err() {
        return;
    }
    let obj_name = std::str::from_utf8(manifest)
        .ok()
        .and_then(|t| toml::from_str::<Manifest>(t).ok())
        .and_then(|m| m.meshes.first().map(|e| e.file.clone()))
        .filter(|f| unsafe_relative_path(f).is_none() && f.as_str() != "manifest.toml")
        .unwrap_or_else(|| DEFAULT_OBJ_NAME.to_owned());
    let obj_path = dir.path().join(&obj_name);
    if let Some(obj) = parts.get(1) {
        if let Some(parent) = obj_path.parent()
            && std::fs::create_dir_all(parent).is_err()
        {
            return;
        }
        if std::fs::write(&obj_path, obj).is_err() {
            return;
        }
        let _ = Mesh::load_obj(&obj_path, ObjImport::default());
        let _ = Mesh::load_obj(
            &obj_path,
            ObjImport {
                units: ardet_synth::mesh::Units::Centimetres,
                up: UpAxis::Z,
            },
        );
    }
    if let Ok(lib) = FurnitureLibrary::load_dir(dir.path()) {
        let _ = lib.categories();
    }
}

/// The tensor names [`decoder_tensors`] gives its tensors, by decoder: the YOLO layouts' single
/// output, then the TF SSD outputs in role order.
const YOLO_OUTPUT_NAME: &str = "output0";
const SSD_OUTPUT_NAMES: [&str; 4] = [
    "detection_boxes",
    "detection_classes",
    "detection_scores",
    "num_detections",
];

/// Length of the fixed header of a [`decoder_tensors`] input.
pub const DECODER_HEADER_LEN: usize = 1 + 4 + 4 + 4 + 12;

/// The most tensors one [`decoder_tensors`] input holds.
pub const DECODER_MAX_TENSORS: usize = 4;

/// A little-endian reader over a byte slice that stops at the end.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        if self.0.len() < n {
            return None;
        }
        let (head, tail) = self.0.split_at(n);
        self.0 = tail;
        Some(head)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }
    fn u32(&mut self) -> Option<u32> {
        let b = self.take(4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn f32(&mut self) -> Option<f32> {
        self.u32().map(f32::from_bits)
    }
}

/// One tensor of a [`decoder_tensors`] input, owned.
struct OwnedTensor {
    shape: Vec<usize>,
    data: Vec<f32>,
}

/// The decoder a [`decoder_tensors`] input selects (its first byte, modulo 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecoderChoice {
    /// `0`: [`decode_ultralytics`].
    Ultralytics,
    /// `1`: [`decode_yolox`].
    Yolox,
    /// `2`: [`decode_tf_ssd`].
    TfSsd,
}

/// One tensor of a [`decoder_tensors`] seed: `shape` and `data` (any lengths).
#[derive(Debug, Clone, PartialEq)]
pub struct SeedTensor {
    /// The dims.
    pub shape: Vec<u32>,
    /// The values.
    pub data: Vec<f32>,
}

/// Encodes a [`decoder_tensors`] input (the inverse of its parser); used to build seeds.
pub fn encode_decoder_input(
    decoder: DecoderChoice,
    input_size: (u32, u32),
    score_threshold: f32,
    strides: [u32; 3],
    tensors: &[SeedTensor],
) -> Vec<u8> {
    let mut out = vec![match decoder {
        DecoderChoice::Ultralytics => 0u8,
        DecoderChoice::Yolox => 1,
        DecoderChoice::TfSsd => 2,
    }];
    out.extend_from_slice(&input_size.0.to_le_bytes());
    out.extend_from_slice(&input_size.1.to_le_bytes());
    out.extend_from_slice(&score_threshold.to_bits().to_le_bytes());
    for s in strides {
        out.extend_from_slice(&s.to_le_bytes());
    }
    for t in tensors {
        out.push(t.shape.len() as u8);
        for &d in &t.shape {
            out.extend_from_slice(&d.to_le_bytes());
        }
        out.extend_from_slice(&(t.data.len() as u32).to_le_bytes());
        for v in &t.data {
            out.extend_from_slice(&v.to_bits().to_le_bytes());
        }
    }
    out
}

/// `decoder_tensors`: raw model outputs → [`TensorView::new`], then the decoder the input
/// chooses ([`decode_ultralytics`], [`decode_yolox`] or [`decode_tf_ssd`]) on the tensors that
/// construct, and the automatic binding ([`DecoderBinding::select`], then
/// [`DecoderBinding::decode`]) and the explicit one ([`DecoderBinding::bind`]) of that layout.
///
/// Bytes (integers and floats little-endian; an input that ends early just has fewer tensors):
///
/// ```text
/// decoder          u8        % 3: 0 ultralytics, 1 yolox, 2 tf-ssd
/// input size       2 × u32   the model input tensor's (width, height)
/// score threshold  f32
/// yolox strides    3 × u32   used by the yolox decoder only (the binding uses 8, 16, 32)
/// then up to 4 tensors, each:
///   rank           u8
///   dims           rank × u32 (any values, huge included; each taken as a usize)
///   count          u32       f32 values that follow (clamped to the bytes left)
///   data           count × f32
/// ```
///
/// Tensor names: the YOLO decoders read the first tensor, named `output0`; tf-ssd names them
/// `detection_boxes`, `detection_classes`, `detection_scores`, `num_detections` (the fourth is
/// optional) and needs the first three to construct.
pub fn decoder_tensors(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let mut r = Bytes(data);
    let (Some(choice), Some(w), Some(h), Some(threshold)) = (r.u8(), r.u32(), r.u32(), r.f32())
    else {
        return;
    };
    let (Some(s0), Some(s1), Some(s2)) = (r.u32(), r.u32(), r.u32()) else {
        return;
    };
    let choice = match choice % 3 {
        0 => DecoderChoice::Ultralytics,
        1 => DecoderChoice::Yolox,
        _ => DecoderChoice::TfSsd,
    };
    let input_size = (w, h);
    let strides = [s0, s1, s2];
    let mut tensors = Vec::new();
    while tensors.len() < DECODER_MAX_TENSORS {
        let Some(rank) = r.u8() else { break };
        let mut shape = Vec::with_capacity(rank as usize);
        for _ in 0..rank {
            match r.u32() {
                Some(d) => shape.push(d as usize),
                None => break,
            }
        }
        if shape.len() != rank as usize {
            break;
        }
        let Some(count) = r.u32() else { break };
        let count = (count as usize).min(r.0.len() / 4);
        let values = (0..count).filter_map(|_| r.f32()).collect();
        tensors.push(OwnedTensor {
            shape,
            data: values,
        });
    }
    let names: &[&str] = match choice {
        DecoderChoice::TfSsd => &SSD_OUTPUT_NAMES,
        DecoderChoice::Ultralytics | DecoderChoice::Yolox => &[YOLO_OUTPUT_NAME; 4],
    };
    let views: Vec<Option<TensorView<'_>>> = tensors
        .iter()
        .zip(names)
        .map(|(t, name)| TensorView::new(name, &t.shape, &t.data).ok())
        .collect();
    let mut out = Vec::new();
    match choice {
        DecoderChoice::Ultralytics => {
            if let Some(Some(v)) = views.first() {
                let _ = decode_ultralytics(v, threshold, &mut out);
            }
        }
        DecoderChoice::Yolox => {
            if let Some(Some(v)) = views.first() {
                let _ = decode_yolox(v, input_size, &strides, threshold, &mut out);
            }
        }
        DecoderChoice::TfSsd => {
            if let (Some(Some(boxes)), Some(Some(classes)), Some(Some(scores))) =
                (views.first(), views.get(1), views.get(2))
            {
                let num_detections = views.get(3).and_then(Option::as_ref);
                let _ = decode_tf_ssd(
                    &SsdOutputs {
                        boxes,
                        classes,
                        scores,
                        num_detections,
                    },
                    input_size,
                    threshold,
                    &mut out,
                );
            }
        }
    }
    let constructed: Vec<TensorView<'_>> = views.into_iter().flatten().collect();
    if let Ok(binding) = DecoderBinding::select(&constructed, input_size) {
        out.clear();
        let _ = binding.decode(&constructed, input_size, threshold, &mut out);
    }
    let layout = match choice {
        DecoderChoice::Ultralytics => OutputLayout::Ultralytics,
        DecoderChoice::Yolox => OutputLayout::YOLOX,
        DecoderChoice::TfSsd => OutputLayout::TfSsd,
    };
    if let Ok(binding) = DecoderBinding::bind(layout, &constructed, input_size) {
        out.clear();
        let _ = binding.decode(&constructed, input_size, threshold, &mut out);
    }
}

/// `depth_png`: a PNG → [`read_depth_png`] (which accepts 16-bit greyscale only).
///
/// Bytes: the whole file, written as `depth.png` in a temporary folder.
pub fn depth_png(data: &[u8]) {
    if data.len() > MAX_INPUT_LEN {
        return;
    }
    let Some(dir) = temp_dir() else { return };
    let path = dir.path().join("depth.png");
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let _ = read_depth_png(&path);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_round_trip() {
        let parts: [&[u8]; 3] = [b"a", b"", b"{\"x\": 1}\n"];
        assert_eq!(split_parts(&join_parts(&parts)), parts.to_vec());
        assert_eq!(split_parts(b"no separator"), vec![&b"no separator"[..]]);
    }

    #[test]
    fn crc_matches_the_map_format() {
        // The check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn every_target_has_a_function() {
        for name in TARGETS {
            assert!(target_by_name(name).is_some(), "{name}");
        }
        assert!(target_by_name("nope").is_none());
    }
}
