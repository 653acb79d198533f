//! # ardet-experiment
//!
//! The experiment harness behind `ardet ablation`, `ardet sweep` and `ardet merge`, as a
//! library: tests and users call it without a process.
//!
//! - [`data`]: where sessions and the detector come from ([`DataSpec`]: generated rooms or
//!   recorded folders; the simulated detector, an ONNX model or recorded detections);
//! - [`setup`]: what one run is ([`AblationSetup`]: detector, scale database, the rows);
//! - [`detection_pass`]: the detector once per session and view, recorded as
//!   [`ardet_session::RecordedDetections`];
//! - [`rows`]: every row on those detections (a fresh paper pipeline per row and session,
//!   replaying them through [`ardet_session::RecordedDetector`]);
//! - [`scoring`]: each row scored in its own view, COCO matching, file names;
//! - [`run`]: a run over all sessions or one shard ([`Shard`], [`RunResults`]), the
//!   `partial.json` of a shard and the merge of shards ([`Partial`]);
//! - [`ablation`], [`sweep`]: the two experiments end to end, each with one report writer
//!   shared by whole runs and merges, so sharded + merged = unsharded byte for byte;
//! - [`seeds`]: the spread over independent seeds (mean, 95 % interval, consistent gains);
//! - [`tide`], [`listing`]: the `--tide` and `--list-detections` breakdowns;
//! - [`objects`]: the object stage after `ALL` (persistent 3D objects) and its evaluation;
//! - [`object_report`]: `ardet objects` (one session's objects beside the true boxes, the
//!   overlay of projected 3D boxes and the top-down plot);
//! - [`soak`]: an hour of generated detections through the map and the object stage
//!   (`ardet soak`: superpoints, objects, memory and per-frame cost per minute);
//! - [`output`]: output folders that appear whole or not at all;
//! - [`error_text`]: a failed command's error as one line of causes (the CLI's and Python's);
//! - [`photos`]: the detector on still photos with an optional gravity (`ardet detect`);
//! - [`rerun_log`]: `--rerun FILE.rrd`, the commands' frames logged to rerun through
//!   `ardet-rerun` (feature `rerun`);
//! - [`replay`]: a JSON-lines stream of detections through the size test and the map, every
//!   factor printed (`ardet replay`; cross-checked against an independent map).
//!
//! Determinism: rows and sessions run in parallel (rayon) and are gathered in a fixed order,
//! so every byte is the same for any thread count, any sharding, and any order of the shards
//! given to [`Partial::merge`].
//!
//! ```no_run
//! use ardet_experiment::{AblationOptions, DataSpec, Shard, run_ablation};
//! let options = AblationOptions {
//!     data: DataSpec { sessions: 2, frames: Some(6), size: Some((160, 120)), ..DataSpec::default() },
//!     shard: Shard::WHOLE,
//!     seeds: 1,
//!     list_detections: false,
//!     tide: false,
//!     progress: false,
//! };
//! let out = tempfile::tempdir()?;
//! let outcome = run_ablation(&options, out.path())?;
//! assert!(outcome.stdout.contains("Table 1"));
//! # Ok::<(), anyhow::Error>(())
//! ```
#![deny(missing_docs)]

pub mod ablation;
pub mod data;
pub mod detection_pass;
pub mod error_text;
pub mod listing;
pub mod object_report;
pub mod objects;
pub mod output;
pub mod photos;
pub mod replay;
pub mod rerun_log;
pub mod rows;
pub mod run;
pub mod scoring;
pub mod seeds;
pub mod setup;
pub mod soak;
pub mod sweep;
pub mod tide;

pub use ablation::{AblationOptions, AblationOutcome, run_ablation, write_ablation_report};
pub use data::{DEFAULT_SEED, DataSpec, DetectorSpec, load_sessions, session_dirs};
pub use run::{Partial, RunResults, Shard};
pub use setup::{AblationSetup, DetectorChoice, RowSpec};
pub use sweep::{Param, SweepOptions, run_sweep, write_sweep_report};
