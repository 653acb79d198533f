//! # ardet-eval
//!
//! COCO bbox evaluation identical to pycocotools, COCO JSON IO, and the report (tables, results
//! JSON, PNG plots) of the ablation harness (spec §7).
//!
//! - [`evaluate`] reproduces `COCOeval(gt, dt, 'bbox')` + `evaluate()` + `accumulate()` +
//!   `summarize()` of pycocotools 2.0.11 number for number (see [`cocoeval`] for every rule it
//!   copies); the 12 numbers are checked against pycocotools to 1e-9 by the workspace test
//!   `coco_eval_cross_check`.
//! - [`CocoInstances`] and [`load_results`] read COCO JSON with errors that name the file and
//!   the field.
//! - [`report`] renders the paper's Tables 1 and 2 next to ours and draws the plots.
//! - [`tracking`] scores 2D multi-object tracking: CLEAR MOT and IDF1 as py-motmetrics 1.4.0,
//!   HOTA as TrackEval 1.3.0 (workspace test `tracking_cross_check`, to 1e-9).
//!
//! ```
//! use ardet_eval::{CocoInstances, evaluate, results_from_json_str};
//!
//! let gt = CocoInstances::from_json_str("gt.json", r#"{
//!     "images": [{"id": 1}],
//!     "annotations": [{"id": 1, "image_id": 1, "category_id": 62,
//!                      "bbox": [10, 10, 100, 120], "area": 12000, "iscrowd": 0}],
//!     "categories": [{"id": 62, "name": "chair"}]}"#)?;
//! let dt = results_from_json_str("dt.json",
//!     r#"[{"image_id": 1, "category_id": 62, "bbox": [10, 10, 100, 120], "score": 0.9}]"#)?;
//! let eval = evaluate(&gt, &dt)?;
//! let s = eval.summary();
//! assert!((s.ap - 1.0).abs() < 1e-12); // 1/(1+ε): pycocotools' ε in the precision
//! assert_eq!(s.ap_small, -1.0); // no small GT: undefined, as pycocotools prints -1.000
//! assert!(s.to_pycocotools_text().starts_with(
//!     " Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = 1.000\n"));
//! # Ok::<(), ardet_eval::Error>(())
//! ```
#![deny(missing_docs)]

pub mod boxes3d;
mod coco;
pub mod cocoeval;
mod error;
mod numpy;
pub mod report;
pub mod tide;
pub mod tracking;

pub use coco::{
    CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances, load_results,
    results_from_json_str, results_to_json_string, save_results,
};
pub use cocoeval::{
    AreaRange, CocoEval, CocoSummary, MAX_DETS, PrCurve, evaluate, iou_thresholds,
    recall_thresholds,
};
pub use error::{Error, Result};
