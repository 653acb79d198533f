//! One run of the rows over a set of sessions — all of them, or one shard — and the partial
//! results file that lets N shards run as N independent jobs and merge into exactly the
//! unsharded run.
//!
//! A shard `K/N` (1-based) takes the sessions with index `i` such that
//! `floor(i·N/T) = K−1` for `T` sessions in all: a contiguous, stateless block, so each job
//! needs nothing but its `K`, `N` and the command line. Everything a shard computes is
//! global (image ids, session numbers, detector seeds: [`crate::rows::run_rows_from`]), so
//! concatenating the shards' rows and ground truth in session order gives the unsharded
//! rows, and scoring them gives the same bytes.
//!
//! `partial.json` (written by `--shard`, read by `ardet merge`):
//! `{"format": "ardet-partial", "version": 1, "kind": "ablation" | "sweep", "config": "…",
//! "shard": [K, N], "sessions_total": T, "runs": [{"key": seed or value, "first": i0,
//! "end": i1, "frames": n, "rows": [{"name", "orientation", "scale_filter", "semantic_map",
//! "estimator", "detections": [[image_id, category_id, x, y, w, h, score], …],
//! "factors": [[p_scale, p_map], …], "details": [[session, frame, p_l, w|null, h|null,
//! n|null], …]}], "gt_original": COCO, "gt_upright": COCO, "objects": [SessionObjects, …]
//! (only when the run had the object stage)}]}`. `config` is every option
//! that decides the results (a merge refuses shards of different runs); numbers are written
//! at full precision and read back to the same bits.

use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use ardet::paper::Modules;
use ardet_core::View;
use ardet_eval::{CocoDetection, CocoInstances};
use ardet_scale::SizeEstimator;
use ardet_session::Session;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::objects::{SessionObjects, session_objects};
use crate::rows::{DetectionDetail, RowResult, run_rows_cached};
use crate::scoring::coco_ground_truth_from;
use crate::setup::{AblationSetup, RowSpec};

/// The file a shard writes into its output folder.
pub const PARTIAL_FILE: &str = "partial.json";
const FORMAT_NAME: &str = "ardet-partial";
const FORMAT_VERSION: u64 = 1;

/// Shard `index` of `count` (1-based `index`, `K/N` on the command line).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, 1-based.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole run as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// The sessions of this shard among `total`: `i` with `floor(i·N/T) = K−1`.
    pub fn range(self, total: usize) -> std::ops::Range<usize> {
        let start = |k: usize| (k * total).div_ceil(self.count);
        start(self.index - 1)..start(self.index)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("expected K/N (e.g. 2/8), got {s:?}"))?;
        let k: usize = k.trim().parse().map_err(|e| format!("K in {s:?}: {e}"))?;
        let n: usize = n.trim().parse().map_err(|e| format!("N in {s:?}: {e}"))?;
        if n == 0 || n > ardet_core::limits::MAX_SESSIONS || k == 0 || k > n {
            return Err(format!(
                "{s:?}: need 1 ≤ K ≤ N ≤ {}",
                ardet_core::limits::MAX_SESSIONS
            ));
        }
        Ok(Shard { index: k, count: n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The rows over some sessions, with their ground truth: what scoring needs.
#[derive(Debug, Clone)]
pub struct RunResults {
    /// Index of the first session in the whole set.
    pub first: usize,
    /// One past the last session's index.
    pub end: usize,
    /// Frames over these sessions.
    pub frames: usize,
    /// The rows, in report order.
    pub rows: Vec<RowResult>,
    /// Ground truth of the original view (global image ids).
    pub gt_original: CocoInstances,
    /// Ground truth of the upright view (global image ids).
    pub gt_upright: CocoInstances,
    /// The object stage after `ALL`, one entry per session, when the setup asks for it
    /// ([`AblationSetup::objects`]) and `ALL` is among the rows.
    pub objects: Option<Vec<SessionObjects>>,
}

impl RunResults {
    /// Runs every row of `setup` over `sessions`, whose first is session `first` of the
    /// whole set.
    pub fn run(
        setup: &AblationSetup,
        sessions: &[Session],
        first: usize,
        progress: bool,
    ) -> Result<RunResults> {
        let (rows, cached) = run_rows_cached(setup, sessions, first, progress)?;
        let objects = if setup.objects && setup.rows.contains(&Modules::ALL) {
            let per_session: Vec<SessionObjects> = sessions
                .par_iter()
                .enumerate()
                .map(|(s, session)| session_objects(setup, session, first + s, &cached[2 * s + 1]))
                .collect::<Result<_>>()?;
            Some(per_session)
        } else {
            None
        };
        Ok(RunResults {
            first,
            end: first + sessions.len(),
            frames: sessions.iter().map(|s| s.frames.len()).sum(),
            rows,
            gt_original: coco_ground_truth_from(sessions, first, View::Original)?,
            gt_upright: coco_ground_truth_from(sessions, first, View::Upright)?,
            objects,
        })
    }

    /// The ground truth of `view`.
    pub fn gt(&self, view: View) -> &CocoInstances {
        match view {
            View::Original => &self.gt_original,
            View::Upright => &self.gt_upright,
        }
    }

    /// Concatenates the runs of consecutive session ranges (in any order given) into the run
    /// of their union: rows and ground truth in session order, annotation ids renumbered as
    /// one run numbers them. Fails when the ranges leave a gap or overlap, or the rows differ.
    pub fn merge(mut parts: Vec<RunResults>) -> Result<RunResults> {
        parts.sort_by_key(|p| p.first);
        let mut parts = parts.into_iter();
        let mut merged = parts.next().context("nothing to merge")?;
        for part in parts {
            ensure!(
                part.first == merged.end,
                "shards do not tile the sessions: one ends at session {}, the next starts at {}",
                merged.end,
                part.first
            );
            ensure!(
                part.rows.len() == merged.rows.len()
                    && part
                        .rows
                        .iter()
                        .zip(&merged.rows)
                        .all(|(a, b)| a.spec == b.spec),
                "shards ran different rows"
            );
            merged.end = part.end;
            merged.frames += part.frames;
            for (row, add) in merged.rows.iter_mut().zip(part.rows) {
                row.detections.extend(add.detections);
                row.factors.extend(add.factors);
                row.details.extend(add.details);
            }
            append_gt(&mut merged.gt_original, part.gt_original);
            append_gt(&mut merged.gt_upright, part.gt_upright);
            merged.objects = match (merged.objects.take(), part.objects) {
                (Some(mut a), Some(b)) => {
                    a.extend(b);
                    Some(a)
                }
                (None, None) => None,
                _ => bail!("shards differ in whether they ran the object stage"),
            };
        }
        Ok(merged)
    }
}

fn append_gt(into: &mut CocoInstances, add: CocoInstances) {
    let offset = into.annotations.len() as i64;
    into.images.extend(add.images);
    into.annotations
        .extend(add.annotations.into_iter().map(|mut a| {
            a.id += offset;
            a
        }));
}

/// The partial results of one shard: one run per seed (ablation) or per value (sweep).
#[derive(Debug, Clone)]
pub struct Partial {
    /// `"ablation"` or `"sweep"`.
    pub kind: String,
    /// Every option that decides the results; shards of one run share it.
    pub config: String,
    /// Which shard.
    pub shard: Shard,
    /// Sessions in the whole set.
    pub sessions_total: usize,
    /// `(key, results)`: the seed or the swept value, in run order.
    pub runs: Vec<(f64, RunResults)>,
}

#[derive(Serialize, Deserialize)]
struct PartialFile {
    format: String,
    version: u64,
    kind: String,
    config: String,
    shard: [usize; 2],
    sessions_total: usize,
    runs: Vec<RunFile>,
}

#[derive(Serialize, Deserialize)]
struct RunFile {
    key: f64,
    first: usize,
    end: usize,
    frames: usize,
    rows: Vec<RowFile>,
    gt_original: serde_json::Value,
    gt_upright: serde_json::Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    objects: Option<Vec<SessionObjects>>,
}

#[derive(Serialize, Deserialize)]
struct RowFile {
    name: String,
    orientation: bool,
    scale_filter: bool,
    semantic_map: bool,
    estimator: String,
    detections: Vec<DetectionLine>,
    factors: Vec<(f64, f64)>,
    details: Vec<DetailLine>,
}

/// `[image_id, category_id, x, y, w, h, score]`.
type DetectionLine = (i64, i64, f64, f64, f64, f64, f64);
/// `[session, frame, p_l, D_w | null, D_h | null, n_points | null]`.
type DetailLine = (usize, u64, f64, Option<f64>, Option<f64>, Option<usize>);

impl Partial {
    /// Writes `partial.json` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let file = PartialFile {
            format: FORMAT_NAME.into(),
            version: FORMAT_VERSION,
            kind: self.kind.clone(),
            config: self.config.clone(),
            shard: [self.shard.index, self.shard.count],
            sessions_total: self.sessions_total,
            runs: self.runs.iter().map(|(key, r)| run_file(*key, r)).collect(),
        };
        let path = dir.join(PARTIAL_FILE);
        let text = serde_json::to_string(&file)? + "\n";
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    }

    /// Reads `partial.json` from `dir`; errors name the file and the field.
    pub fn read(dir: &Path) -> Result<Partial> {
        let path = dir.join(PARTIAL_FILE);
        let text =
            ardet_core::limits::read_text_file(&path, ardet_core::limits::MAX_COCO_FILE_BYTES)
                .with_context(|| format!("reading {}", path.display()))?;
        let mut de = serde_json::Deserializer::from_str(&text);
        let file: PartialFile = serde_path_to_error::deserialize(&mut de)
            .map_err(|e| anyhow::anyhow!("{}: {}: {}", path.display(), e.path(), e.inner()))?;
        let at = |field: &str| format!("{}: {field}", path.display());
        ensure!(
            file.format == FORMAT_NAME,
            "{}: {:?} is not {FORMAT_NAME:?}",
            at("format"),
            file.format
        );
        ensure!(
            file.version == FORMAT_VERSION,
            "{}: version {} is not supported (this reader reads {FORMAT_VERSION})",
            at("version"),
            file.version
        );
        let [index, count] = file.shard;
        ensure!(
            count >= 1 && (1..=count).contains(&index),
            "{}: [{index}, {count}] is not a shard K/N",
            at("shard")
        );
        let runs = file
            .runs
            .into_iter()
            .enumerate()
            .map(|(i, r)| {
                let key = r.key;
                read_run(r)
                    .map(|r| (key, r))
                    .with_context(|| at(&format!("runs[{i}]")))
            })
            .collect::<Result<_>>()?;
        Ok(Partial {
            kind: file.kind,
            config: file.config,
            shard: Shard { index, count },
            sessions_total: file.sessions_total,
            runs,
        })
    }

    /// Merges the partial results of every shard of one run (each exactly once) into the
    /// unsharded runs.
    pub fn merge(mut parts: Vec<Partial>) -> Result<Partial> {
        ensure!(!parts.is_empty(), "no partial results to merge");
        parts.sort_by_key(|p| p.shard.index);
        let count = parts[0].shard.count;
        for (i, p) in parts.iter().enumerate() {
            ensure!(
                p.kind == parts[0].kind && p.config == parts[0].config,
                "shard {} comes from another run than shard {} (different command or options):\n  {}\n  {}",
                p.shard,
                parts[0].shard,
                p.config,
                parts[0].config
            );
            ensure!(
                p.shard.count == count && p.shard.index == i + 1,
                "expected shards 1/{count} … {count}/{count} once each, got {}",
                parts
                    .iter()
                    .map(|p| p.shard.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        ensure!(
            parts.len() == count,
            "{} of {count} shards given: every shard is needed",
            parts.len()
        );
        let n_runs = parts[0].runs.len();
        let mut runs = Vec::with_capacity(n_runs);
        for r in 0..n_runs {
            let key = parts[0].runs[r].0;
            let mut pieces = Vec::with_capacity(count);
            for p in &parts {
                let (k, run) = p.runs.get(r).context("shards hold different runs")?;
                ensure!(
                    k.to_bits() == key.to_bits(),
                    "shards hold different runs ({k} vs {key})"
                );
                pieces.push(run.clone());
            }
            let merged = RunResults::merge(pieces)?;
            ensure!(
                merged.first == 0 && merged.end == parts[0].sessions_total,
                "the shards cover sessions {}..{} of {}",
                merged.first,
                merged.end,
                parts[0].sessions_total
            );
            runs.push((key, merged));
        }
        let first = parts.swap_remove(0);
        Ok(Partial {
            shard: Shard::WHOLE,
            runs,
            ..first
        })
    }
}

fn run_file(key: f64, r: &RunResults) -> RunFile {
    RunFile {
        key,
        first: r.first,
        end: r.end,
        frames: r.frames,
        rows: r
            .rows
            .iter()
            .map(|row| RowFile {
                name: row.spec.name.clone(),
                orientation: row.spec.modules.orientation,
                scale_filter: row.spec.modules.scale_filter,
                semantic_map: row.spec.modules.semantic_map,
                estimator: row.spec.estimator.to_string(),
                detections: row
                    .detections
                    .iter()
                    .map(|d| {
                        let [x, y, w, h] = d.bbox;
                        (d.image_id, d.category_id, x, y, w, h, d.score)
                    })
                    .collect(),
                factors: row.factors.clone(),
                details: row
                    .details
                    .iter()
                    .map(|d| {
                        (
                            d.session,
                            d.frame,
                            d.p_l,
                            d.size.map(|s| s.0[0]),
                            d.size.map(|s| s.0[1]),
                            d.size.map(|s| s.1),
                        )
                    })
                    .collect(),
            })
            .collect(),
        gt_original: coco_value(&r.gt_original),
        gt_upright: coco_value(&r.gt_upright),
        objects: r.objects.clone(),
    }
}

fn coco_value(gt: &CocoInstances) -> serde_json::Value {
    serde_json::to_value(gt).unwrap_or(serde_json::Value::Null)
}

fn read_run(r: RunFile) -> Result<RunResults> {
    ensure!(r.first <= r.end, "first {} > end {}", r.first, r.end);
    let rows = r
        .rows
        .into_iter()
        .map(|row| {
            let estimator: SizeEstimator = row
                .estimator
                .parse()
                .map_err(|e: String| anyhow::anyhow!("rows.estimator: {e}"))?;
            ensure!(
                row.factors.len() == row.detections.len()
                    && row.details.len() == row.detections.len(),
                "row {}: {} detections, {} factors, {} details",
                row.name,
                row.detections.len(),
                row.factors.len(),
                row.details.len()
            );
            Ok(RowResult {
                spec: RowSpec {
                    modules: Modules {
                        orientation: row.orientation,
                        scale_filter: row.scale_filter,
                        semantic_map: row.semantic_map,
                    },
                    estimator,
                    name: row.name,
                },
                detections: row
                    .detections
                    .into_iter()
                    .map(|(image_id, category_id, x, y, w, h, score)| CocoDetection {
                        image_id,
                        category_id,
                        bbox: [x, y, w, h],
                        score,
                    })
                    .collect(),
                factors: row.factors,
                details: row
                    .details
                    .into_iter()
                    .map(|(session, frame, p_l, w, h, n)| DetectionDetail {
                        session,
                        frame,
                        p_l,
                        size: match (w, h, n) {
                            (Some(w), Some(h), Some(n)) => Some(([w, h], n)),
                            _ => None,
                        },
                    })
                    .collect(),
            })
        })
        .collect::<Result<_>>()?;
    let gt = |v: serde_json::Value, field: &str| -> Result<CocoInstances> {
        if v.is_null() {
            bail!("{field}: missing");
        }
        CocoInstances::from_json_str(field, &v.to_string()).map_err(|e| anyhow::anyhow!("{e}"))
    };
    Ok(RunResults {
        first: r.first,
        end: r.end,
        frames: r.frames,
        rows,
        gt_original: gt(r.gt_original, "gt_original")?,
        gt_upright: gt(r.gt_upright, "gt_upright")?,
        objects: r.objects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_sessions_in_contiguous_blocks() {
        for total in [0, 1, 2, 5, 12, 13, 100] {
            for count in 1..=7 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard { index, count }.range(total);
                    assert_eq!(r.start, next, "{index}/{count} of {total}");
                    // floor(i·N/T) = K−1 for every i of shard K.
                    for i in r.clone() {
                        assert_eq!(i * count / total, index - 1);
                    }
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
    }

    #[test]
    fn shard_arguments_parse_and_reject_nonsense() {
        assert_eq!("2/8".parse(), Ok(Shard { index: 2, count: 8 }));
        for bad in ["0/3", "4/3", "1/0", "1", "a/b", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
