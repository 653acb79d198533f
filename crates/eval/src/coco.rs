//! COCO JSON IO: instances (ground truth) and detection results.
//!
//! A typed serde pass parses well-formed files fast; when it fails or a value is rejected, a
//! second pass walks a `serde_json::Value` by hand so that the error names the file and the
//! JSON path (`gt.json: annotations[17].bbox: expected 4 numbers`). On a JSON object with a
//! repeated key the second pass decides, keeping the last value as Python's `json` does. Numbers are parsed to the
//! nearest `f64` (serde_json's `float_roundtrip`), exactly as Python's `json` module does, so
//! the evaluation sees the same bits as pycocotools.
//!
//! What is accepted, and where it differs from pycocotools (the paper is silent on this):
//! - ids (`images[].id`, `annotations[].id`, `category_id`, `image_id`) must be integers that
//!   fit an `i64`; pycocotools would also accept `1.0`.
//! - `bbox` is `[x, y, w, h]`, four finite numbers with `w, h >= 0`; `area` is a finite number
//!   `>= 0`; `score` is finite. NaN, infinity and negative sizes are rejected (pycocotools
//!   would compute with them).
//! - `iscrowd` is `0`, `1`, `false` or `true`; when absent it is `0` (pycocotools raises a
//!   `KeyError` in `computeIoU`). A GT `ignore` field is not read: pycocotools overwrites it
//!   with `iscrowd` before evaluating.
//! - duplicate annotation ids in the ground truth are rejected (pycocotools' id index keeps
//!   the last one and silently evaluates it twice).
//! - unknown fields are ignored (segmentation, info, licenses, ...).

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// One entry of `images`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CocoImage {
    /// Image id.
    pub id: i64,
    /// Width in pixels, when the file gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<u32>,
    /// Height in pixels, when the file gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<u32>,
    /// File name, when the file gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file_name: Option<String>,
}

/// One entry of `categories`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CocoCategory {
    /// Category id (official COCO ids are 1..90 with gaps).
    pub id: i64,
    /// Name (empty when the file has none).
    pub name: String,
    /// Super-category, when the file gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub supercategory: Option<String>,
}

impl CocoCategory {
    /// The 80 COCO detection categories of `ardet-core`, official ids and names.
    pub fn coco80() -> Vec<CocoCategory> {
        ardet_core::Category::all()
            .map(|c| CocoCategory {
                id: i64::from(c.coco_id()),
                name: c.name().to_owned(),
                supercategory: None,
            })
            .collect()
    }
}

/// One ground-truth box of `annotations`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CocoAnnotation {
    /// Annotation id (unique within the file).
    pub id: i64,
    /// Image it belongs to.
    pub image_id: i64,
    /// Its category.
    pub category_id: i64,
    /// `[x, y, w, h]` in pixels.
    pub bbox: [f64; 4],
    /// The `area` field; COCO's area ranges (small/medium/large) are decided on it, not on
    /// the box.
    pub area: f64,
    /// Crowd region: never a false negative, may absorb any number of detections, IoU against
    /// it is intersection / detection area.
    #[serde(serialize_with = "crowd_as_int")]
    pub iscrowd: bool,
}

fn crowd_as_int<S: serde::Serializer>(v: &bool, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_u8(u8::from(*v))
}

/// A COCO instances file (the ground truth).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CocoInstances {
    /// `images`.
    pub images: Vec<CocoImage>,
    /// `annotations`.
    pub annotations: Vec<CocoAnnotation>,
    /// `categories`.
    pub categories: Vec<CocoCategory>,
}

/// One detection of a COCO results file: `{image_id, category_id, bbox, score}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CocoDetection {
    /// Image id; must be one of the ground truth's images.
    pub image_id: i64,
    /// Category id.
    pub category_id: i64,
    /// `[x, y, w, h]` in pixels.
    pub bbox: [f64; 4],
    /// Confidence; higher first.
    pub score: f64,
}

/// The scanner of the common results shape (before the typed pass).
mod scan;

/// The typed fast pass: `None` whenever the hand walk must decide (error or odd input).
mod fast {
    use super::*;

    #[derive(Deserialize)]
    struct Image {
        id: i64,
        width: Option<u32>,
        height: Option<u32>,
        file_name: Option<String>,
    }

    #[derive(Deserialize)]
    struct Category {
        id: i64,
        name: Option<String>,
        supercategory: Option<String>,
    }

    #[derive(Deserialize)]
    struct Annotation {
        id: i64,
        image_id: i64,
        category_id: i64,
        bbox: [f64; 4],
        area: f64,
        iscrowd: Option<Value>,
    }

    #[derive(Deserialize)]
    struct Instances {
        images: Vec<Image>,
        annotations: Vec<Annotation>,
        categories: Vec<Category>,
    }

    #[derive(Deserialize)]
    struct Detection {
        image_id: i64,
        category_id: i64,
        bbox: [f64; 4],
        score: f64,
    }

    pub(super) fn size_ok(b: &[f64; 4]) -> bool {
        b.iter().all(|v| v.is_finite()) && b[2] >= 0.0 && b[3] >= 0.0
    }

    pub(super) fn instances(text: &str) -> Option<CocoInstances> {
        let raw: Instances = serde_json::from_str(text).ok()?;
        let mut annotations = Vec::with_capacity(raw.annotations.len());
        for a in raw.annotations {
            let iscrowd = match a.iscrowd {
                None | Some(Value::Null) | Some(Value::Bool(false)) => false,
                Some(Value::Bool(true)) => true,
                Some(v) => match v.as_u64() {
                    Some(0) => false,
                    Some(1) => true,
                    _ => return None,
                },
            };
            if !size_ok(&a.bbox) || !a.area.is_finite() || a.area < 0.0 {
                return None;
            }
            annotations.push(CocoAnnotation {
                id: a.id,
                image_id: a.image_id,
                category_id: a.category_id,
                bbox: a.bbox,
                area: a.area,
                iscrowd,
            });
        }
        Some(CocoInstances {
            images: raw
                .images
                .into_iter()
                .map(|i| CocoImage {
                    id: i.id,
                    width: i.width,
                    height: i.height,
                    file_name: i.file_name,
                })
                .collect(),
            annotations,
            categories: raw
                .categories
                .into_iter()
                .map(|c| CocoCategory {
                    id: c.id,
                    name: c.name.unwrap_or_default(),
                    supercategory: c.supercategory,
                })
                .collect(),
        })
    }

    pub(super) fn results(text: &str) -> Option<Vec<CocoDetection>> {
        let raw: Vec<Detection> = serde_json::from_str(text).ok()?;
        raw.into_iter()
            .map(|d| {
                (size_ok(&d.bbox) && d.score.is_finite()).then_some(CocoDetection {
                    image_id: d.image_id,
                    category_id: d.category_id,
                    bbox: d.bbox,
                    score: d.score,
                })
            })
            .collect()
    }
}

fn read_text(path: &Path) -> Result<String> {
    ardet_core::limits::read_text_file(path, ardet_core::limits::MAX_COCO_FILE_BYTES).map_err(
        |source| Error::Io {
            path: path.to_owned(),
            source,
        },
    )
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

fn file_label(path: &Path) -> String {
    path.display().to_string()
}

impl CocoInstances {
    /// Reads and validates an instances file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        Self::from_json_str(&file_label(path), &read_text(path)?)
    }

    /// Parses an instances document; `file` names it in errors.
    pub fn from_json_str(file: &str, text: &str) -> Result<Self> {
        let out = match fast::instances(text) {
            Some(out) => out,
            None => Self::walk(file, text)?,
        };
        out.check_unique_annotation_ids(file)?;
        Ok(out)
    }

    fn walk(file: &str, text: &str) -> Result<Self> {
        let root: Value = serde_json::from_str(text).map_err(|source| Error::Json {
            file: file.to_owned(),
            source,
        })?;
        let obj = root
            .as_object()
            .ok_or_else(|| Error::field(file, "(root)", "expected an object"))?;
        let images = array_field(file, obj, "", "images")?
            .iter()
            .enumerate()
            .map(|(i, v)| parse_image(file, &format!("images[{i}]"), v))
            .collect::<Result<Vec<_>>>()?;
        let annotations = array_field(file, obj, "", "annotations")?
            .iter()
            .enumerate()
            .map(|(i, v)| parse_annotation(file, &format!("annotations[{i}]"), v))
            .collect::<Result<Vec<_>>>()?;
        let categories = array_field(file, obj, "", "categories")?
            .iter()
            .enumerate()
            .map(|(i, v)| parse_category(file, &format!("categories[{i}]"), v))
            .collect::<Result<Vec<_>>>()?;
        Ok(CocoInstances {
            images,
            annotations,
            categories,
        })
    }

    fn check_unique_annotation_ids(&self, file: &str) -> Result<()> {
        let mut ids: Vec<(i64, usize)> = self
            .annotations
            .iter()
            .enumerate()
            .map(|(i, a)| (a.id, i))
            .collect();
        ids.sort_unstable();
        for w in ids.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(Error::field(
                    file,
                    format!("annotations[{}].id", w[1].1),
                    format!(
                        "duplicate annotation id {} (also annotations[{}])",
                        w[1].0, w[0].1
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The document as compact JSON.
    pub fn to_json_string(&self) -> String {
        // Serialising plain structs of numbers and strings cannot fail; NaN cannot occur in a
        // validated value and would be written as `null` by serde_json anyway.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Writes the document as JSON, in place (truncating the file first: not atomic on its
    /// own; the `ardet` commands write into a staging folder they swap in on success).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        write_text(path.as_ref(), &self.to_json_string())
    }
}

/// Reads and validates a results file (`[{image_id, category_id, bbox, score}, ...]`).
///
/// Whether the image ids exist in the ground truth is checked by
/// [`evaluate`](crate::evaluate), which has both.
pub fn load_results(path: impl AsRef<Path>) -> Result<Vec<CocoDetection>> {
    let path = path.as_ref();
    results_from_json_str(&file_label(path), &read_text(path)?)
}

/// Parses a results document; `file` names it in errors.
pub fn results_from_json_str(file: &str, text: &str) -> Result<Vec<CocoDetection>> {
    // The scanner reads the common shape; serde whatever else (the same values), the `Value`
    // walk below names the field of an error.
    let scanned = scan::results(text).filter(|dets| {
        dets.iter()
            .all(|d| fast::size_ok(&d.bbox) && d.score.is_finite())
    });
    if let Some(dets) = scanned.or_else(|| fast::results(text)) {
        return Ok(dets);
    }
    let root: Value = serde_json::from_str(text).map_err(|source| Error::Json {
        file: file.to_owned(),
        source,
    })?;
    let items = root
        .as_array()
        .ok_or_else(|| Error::field(file, "(root)", "expected an array of detections"))?;
    items
        .iter()
        .enumerate()
        .map(|(i, v)| parse_detection(file, &format!("[{i}]"), v))
        .collect()
}

/// The detections as a compact COCO results JSON array.
pub fn results_to_json_string(dets: &[CocoDetection]) -> String {
    serde_json::to_string(dets).unwrap_or_default()
}

/// Writes detections as a COCO results file, in place (not atomic on its own, like
/// [`CocoInstances::save`]).
pub fn save_results(path: impl AsRef<Path>, dets: &[CocoDetection]) -> Result<()> {
    write_text(path.as_ref(), &results_to_json_string(dets))
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_owned()
    } else {
        format!("{prefix}.{key}")
    }
}

fn as_object<'a>(file: &str, path: &str, v: &'a Value) -> Result<&'a Map<String, Value>> {
    v.as_object()
        .ok_or_else(|| Error::field(file, path, "expected an object"))
}

fn required<'a>(
    file: &str,
    obj: &'a Map<String, Value>,
    prefix: &str,
    key: &str,
) -> Result<&'a Value> {
    obj.get(key)
        .ok_or_else(|| Error::field(file, join(prefix, key), "missing"))
}

fn array_field<'a>(
    file: &str,
    obj: &'a Map<String, Value>,
    prefix: &str,
    key: &str,
) -> Result<&'a Vec<Value>> {
    required(file, obj, prefix, key)?
        .as_array()
        .ok_or_else(|| Error::field(file, join(prefix, key), "expected an array"))
}

fn int_field(file: &str, obj: &Map<String, Value>, prefix: &str, key: &str) -> Result<i64> {
    let v = required(file, obj, prefix, key)?;
    v.as_i64().ok_or_else(|| {
        Error::field(
            file,
            join(prefix, key),
            format!("expected an integer id, got {v}"),
        )
    })
}

fn finite_number(file: &str, path: &str, v: &Value) -> Result<f64> {
    // serde_json rejects NaN/Infinity literals and out-of-range numbers at parse time, so a
    // Number here is always finite; the check stays for values built in memory.
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(Error::field(file, path, "not finite")),
        None => Err(Error::field(
            file,
            path,
            format!("expected a number, got {v}"),
        )),
    }
}

fn bbox_field(file: &str, obj: &Map<String, Value>, prefix: &str) -> Result<[f64; 4]> {
    let path = join(prefix, "bbox");
    let v = required(file, obj, prefix, "bbox")?;
    let arr = match v.as_array() {
        Some(a) if a.len() == 4 => a,
        _ => return Err(Error::field(file, path, "expected 4 numbers")),
    };
    let mut b = [0.0; 4];
    for (i, x) in arr.iter().enumerate() {
        b[i] = finite_number(file, &format!("{path}[{i}]"), x)
            .map_err(|_| Error::field(file, &path, "expected 4 numbers"))?;
    }
    if b[2] < 0.0 || b[3] < 0.0 {
        return Err(Error::field(
            file,
            path,
            format!(
                "negative size (w = {}, h = {}); bbox is [x, y, w, h]",
                b[2], b[3]
            ),
        ));
    }
    Ok(b)
}

fn opt_u32(file: &str, obj: &Map<String, Value>, prefix: &str, key: &str) -> Result<Option<u32>> {
    match obj.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => v
            .as_u64()
            .and_then(|x| u32::try_from(x).ok())
            .map(Some)
            .ok_or_else(|| {
                Error::field(
                    file,
                    join(prefix, key),
                    format!("expected a non-negative integer, got {v}"),
                )
            }),
    }
}

fn opt_string(
    file: &str,
    obj: &Map<String, Value>,
    prefix: &str,
    key: &str,
) -> Result<Option<String>> {
    match obj.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(s.clone())),
        Some(v) => Err(Error::field(
            file,
            join(prefix, key),
            format!("expected a string, got {v}"),
        )),
    }
}

fn parse_image(file: &str, path: &str, v: &Value) -> Result<CocoImage> {
    let obj = as_object(file, path, v)?;
    Ok(CocoImage {
        id: int_field(file, obj, path, "id")?,
        width: opt_u32(file, obj, path, "width")?,
        height: opt_u32(file, obj, path, "height")?,
        file_name: opt_string(file, obj, path, "file_name")?,
    })
}

fn parse_category(file: &str, path: &str, v: &Value) -> Result<CocoCategory> {
    let obj = as_object(file, path, v)?;
    Ok(CocoCategory {
        id: int_field(file, obj, path, "id")?,
        name: opt_string(file, obj, path, "name")?.unwrap_or_default(),
        supercategory: opt_string(file, obj, path, "supercategory")?,
    })
}

fn parse_annotation(file: &str, path: &str, v: &Value) -> Result<CocoAnnotation> {
    let obj = as_object(file, path, v)?;
    let area_path = join(path, "area");
    let area = finite_number(file, &area_path, required(file, obj, path, "area")?)?;
    if area < 0.0 {
        return Err(Error::field(
            file,
            area_path,
            format!("negative area {area}"),
        ));
    }
    let iscrowd = match obj.get("iscrowd") {
        None | Some(Value::Null) => false,
        Some(Value::Bool(b)) => *b,
        Some(v) => match v.as_u64() {
            Some(0) => false,
            Some(1) => true,
            _ => {
                return Err(Error::field(
                    file,
                    join(path, "iscrowd"),
                    format!("expected 0 or 1, got {v}"),
                ));
            }
        },
    };
    Ok(CocoAnnotation {
        id: int_field(file, obj, path, "id")?,
        image_id: int_field(file, obj, path, "image_id")?,
        category_id: int_field(file, obj, path, "category_id")?,
        bbox: bbox_field(file, obj, path)?,
        area,
        iscrowd,
    })
}

fn parse_detection(file: &str, path: &str, v: &Value) -> Result<CocoDetection> {
    let obj = as_object(file, path, v)?;
    let score_path = join(path, "score");
    Ok(CocoDetection {
        image_id: int_field(file, obj, path, "image_id")?,
        category_id: int_field(file, obj, path, "category_id")?,
        bbox: bbox_field(file, obj, path)?,
        score: finite_number(file, &score_path, required(file, obj, path, "score")?)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GT: &str = r#"{"images":[{"id":1,"width":640,"height":480,"file_name":"a.png"},{"id":2}],
        "annotations":[{"id":1,"image_id":1,"category_id":62,"bbox":[10,20,30,40],"area":1200,"iscrowd":0},
                       {"id":2,"image_id":2,"category_id":62,"bbox":[0.5,0.25,3,4],"area":12.5,"iscrowd":1}],
        "categories":[{"id":62,"name":"chair","supercategory":"furniture"}]}"#;

    #[test]
    fn parses_instances_and_round_trips() -> Result<()> {
        let gt = CocoInstances::from_json_str("gt.json", GT)?;
        assert_eq!(gt.images.len(), 2);
        assert_eq!(gt.images[0].width, Some(640));
        assert_eq!(gt.annotations[1].bbox, [0.5, 0.25, 3.0, 4.0]);
        assert!(gt.annotations[1].iscrowd);
        assert_eq!(gt.categories[0].name, "chair");
        let again = CocoInstances::from_json_str("again", &gt.to_json_string())?;
        assert_eq!(again, gt);
        Ok(())
    }

    fn gt_error(text: &str) -> String {
        match CocoInstances::from_json_str("gt.json", text) {
            Ok(_) => "accepted".to_owned(),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn errors_name_file_and_field() {
        let bad_bbox = GT.replace("[10,20,30,40]", "[10,20,30]");
        assert_eq!(
            gt_error(&bad_bbox),
            "gt.json: annotations[0].bbox: expected 4 numbers"
        );
        let neg = GT.replace("[10,20,30,40]", "[10,20,-30,40]");
        assert!(gt_error(&neg).starts_with("gt.json: annotations[0].bbox: negative size"));
        let area = GT.replace("\"area\":12.5", "\"area\":-1");
        assert_eq!(
            gt_error(&area),
            "gt.json: annotations[1].area: negative area -1"
        );
        let no_area = GT.replace(",\"area\":1200", "");
        assert_eq!(gt_error(&no_area), "gt.json: annotations[0].area: missing");
        let crowd = GT.replace("\"iscrowd\":1", "\"iscrowd\":2");
        assert_eq!(
            gt_error(&crowd),
            "gt.json: annotations[1].iscrowd: expected 0 or 1, got 2"
        );
        let id = GT.replace("{\"id\":2}", "{\"id\":2.5}");
        assert_eq!(
            gt_error(&id),
            "gt.json: images[1].id: expected an integer id, got 2.5"
        );
        let dup = GT.replace("{\"id\":2,\"image_id\":2", "{\"id\":1,\"image_id\":2");
        assert_eq!(
            gt_error(&dup),
            "gt.json: annotations[1].id: duplicate annotation id 1 (also annotations[0])"
        );
        assert!(gt_error("{\"images\":[],\"annotations\":[]}").ends_with("categories: missing"));
        assert!(gt_error("[1,").starts_with("gt.json: not valid JSON"));
        assert!(gt_error(&GT.replace("1200", "NaN")).starts_with("gt.json: not valid JSON"));
    }

    #[test]
    fn results_parse_and_reject_bad_values() -> Result<()> {
        let dets = results_from_json_str(
            "dt.json",
            r#"[{"image_id":1,"category_id":62,"bbox":[1,2,3,4],"score":0.5,"segmentation":[]}]"#,
        )?;
        assert_eq!(dets[0].score, 0.5);
        let again = results_from_json_str("x", &results_to_json_string(&dets))?;
        assert_eq!(again, dets);
        let err = results_from_json_str(
            "dt.json",
            r#"[{"image_id":1,"category_id":62,"bbox":[1,2,3,4]}]"#,
        )
        .map(|_| ())
        .map_err(|e| e.to_string());
        assert_eq!(err, Err("dt.json: [0].score: missing".to_owned()));
        let err = results_from_json_str(
            "dt.json",
            r#"[{"image_id":1,"category_id":62,"bbox":[1,2,3,"4"],"score":1}]"#,
        )
        .map(|_| ())
        .map_err(|e| e.to_string());
        assert_eq!(err, Err("dt.json: [0].bbox: expected 4 numbers".to_owned()));
        let err = results_from_json_str("dt.json", r#"{"a":1}"#)
            .map(|_| ())
            .map_err(|e| e.to_string());
        assert_eq!(
            err,
            Err("dt.json: (root): expected an array of detections".to_owned())
        );
        Ok(())
    }

    #[test]
    fn fast_pass_and_walk_agree() -> Result<()> {
        let fast = fast::instances(GT);
        assert!(fast.is_some());
        assert_eq!(fast, Some(CocoInstances::walk("gt.json", GT)?));
        // a repeated key: the typed pass refuses, the walk keeps the last value like Python
        let dets = results_from_json_str(
            "dt.json",
            r#"[{"image_id":1,"category_id":1,"bbox":[1,2,3,4],"score":0.1,"score":0.7}]"#,
        )?;
        assert_eq!(dets[0].score, 0.7);
        Ok(())
    }

    #[test]
    fn numbers_parse_to_nearest_double() -> Result<()> {
        // 0.1 + a digit string that needs correct rounding (serde_json's default fast path is
        // off by one ulp on some inputs like this one).
        let dets = results_from_json_str(
            "dt.json",
            r#"[{"image_id":1,"category_id":1,"bbox":[2.2250738585072011e-308,0.30000000000000004,1.7976931348623157e308,9007199254740993],"score":0.1}]"#,
        )?;
        assert_eq!(dets[0].bbox[0].to_bits(), 0x000f_ffff_ffff_ffff); // as Python parses it
        assert_eq!(dets[0].bbox[1], 0.30000000000000004);
        assert_eq!(dets[0].bbox[2], f64::MAX);
        assert_eq!(dets[0].bbox[3], 9007199254740992.0);
        Ok(())
    }
}
