//! `ardet ablation`: the paper's ablation (Tables 1 and 2) on synthetic or recorded sessions.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use ardet::paper::Modules;
use ardet_eval::report::Report;
use ardet_scale::{GeometrySource, ScaleDb, ScaleFilterConfig, SizeEstimator};
use ardet_synth::detections::RecordedDetections;
use ardet_synth::generate::{SynthConfig, generate_dataset};
use ardet_synth::session::Session;
use ardet_synth::sim_detector::SimDetectorParams;

use crate::ablation::{
    AblationSetup, DetectorChoice, RowResult, coco_ground_truth, run_rows, score_rows,
    true_positives,
};
use ardet_core::BBox;
use ardet_eval::CocoInstances;
use ardet_eval::report::Frame;

use crate::output::StagedDir;

/// The seed of the default data set (the reporting seed; the simulated detector is calibrated
/// on other seeds).
pub const DEFAULT_SEED: u64 = 0;

/// Options of `ardet ablation`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub data: DataArgs,
    /// Output folder: results.json, the plots, and every row's COCO results. Written beside it
    /// first and moved into place only when everything succeeded, so a failure or a kill
    /// leaves the previous output whole, never a mix of old and new rows.
    #[arg(long, default_value = "out/ablation")]
    pub out: PathBuf,
    /// Replace `--out` even when it holds files ardet did not write (without it such a folder
    /// is refused; an earlier ardet output is always replaced, whole, on success).
    #[arg(long)]
    pub force: bool,
    /// Also print every detection of the ALL row(s) — label, p_l, p_scale, p_map, the
    /// measured metric size and the ground truth it matches (IoU ≥ 0.5, same label: TP; else
    /// the best-overlapping object) — and write them to detections_all.tsv: what the scale
    /// filter and the map do to each of the detector's boxes (best on a few real frames).
    #[arg(long)]
    pub list_detections: bool,
    /// Also print where each row's errors go (TIDE, Bolya et al. 2020: classification,
    /// localisation, both, duplicate, background, missed, as dAP at IoU .5 and counts), and
    /// which of the baseline's errors and true positives the scale filter and the map
    /// penalise; writes tide.json.
    #[arg(long)]
    pub tide: bool,
}

/// Where the sessions and the detector come from (shared with `ardet sweep`).
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// Number of synthetic rooms (one session each), generated in memory.
    #[arg(long, default_value_t = 12, value_parser = super::parse_sessions)]
    pub sessions: usize,
    /// Seed of the synthetic data set.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Frames per synthetic session (default: 60–120, drawn per room).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Image size of the synthetic sessions, `WIDTHxHEIGHT` (default 640x480).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Recorded sessions instead: a session folder (with session.json) or a folder of them.
    #[arg(long, value_name = "DIR")]
    pub from: Option<PathBuf>,
    /// Synthetic sessions in typed rooms built from a textured asset library (e.g.
    /// ../shared/assets) instead of the shipped untextured furniture.
    #[arg(long, value_name = "DIR", conflicts_with = "from")]
    pub assets: Option<PathBuf>,
    /// A scale database (TOML, DESIGN §5.2) replacing the shipped one.
    #[arg(long, value_name = "FILE")]
    pub scale_db: Option<PathBuf>,
    /// `sim` (the simulated SSD, default), `onnx:MODEL.onnx` (a real model on the renders) or
    /// `recorded` (each `--from` session's detections.jsonl, e.g. an on-device detector's).
    #[arg(long, default_value = "sim", value_parser = parse_detector)]
    pub detector: DetectorArg,
    /// Parameters of the simulated detector (TOML; default: the shipped calibration).
    #[arg(long, value_name = "FILE")]
    pub sim_params: Option<PathBuf>,
    /// Drop detections whose final score p is below this before scoring (default 0: keep all,
    /// as COCO AP expects). With a threshold, recall can change between rows, as in the
    /// paper's Table 2, where the app kept only boxes that survived its modules.
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    pub min_score: f64,
    /// Where the scale filter takes an object's location from: `points` (the tracker's sparse
    /// points, the paper) or `depth` (each frame's metric depth image, as the ARCore Depth
    /// API or a LiDAR gives; synthetic sessions then render one, recorded sessions need one).
    #[arg(long, default_value = "points", value_name = "SOURCE")]
    pub geometry: GeometrySource,
    /// How the metric size is computed from the box: `paper` (Eq. 1, d = ‖loc − c‖),
    /// `depth` (Eq. 1 with the camera-frame depth of loc) or `gravity` (the box-edge rays cut
    /// by the vertical plane through loc). A comma-separated list, or `all`, runs every row
    /// with geometry once per estimator, side by side.
    #[arg(long, default_value = "paper", value_name = "LIST", value_parser = parse_estimators)]
    pub size_estimator: Estimators,
}

/// `--size-estimator` as parsed: one or more estimators, in the order given.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimators(pub Vec<SizeEstimator>);

fn parse_estimators(s: &str) -> Result<Estimators, String> {
    if s == "all" {
        return Ok(Estimators(SizeEstimator::ALL.to_vec()));
    }
    let mut list = Vec::new();
    for part in s.split(',') {
        let e: SizeEstimator = part.trim().parse()?;
        if list.contains(&e) {
            return Err(format!("{e} is listed twice in {s:?}"));
        }
        list.push(e);
    }
    Ok(Estimators(list))
}

/// `--detector` as parsed.
#[derive(Debug, Clone)]
pub enum DetectorArg {
    /// The simulated detector.
    Sim,
    /// An ONNX model path.
    Onnx(PathBuf),
    /// The sessions' `detections.jsonl`.
    Recorded,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parsed = s
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if w >= 16 && h >= 16 => Ok((w, h)),
        _ => Err(format!(
            "expected WIDTHxHEIGHT with both sides ≥ 16, e.g. 640x480, got {s:?}"
        )),
    }
}

fn parse_detector(s: &str) -> Result<DetectorArg, String> {
    match s.split_once(':') {
        None if s == "sim" => Ok(DetectorArg::Sim),
        None if s == "recorded" => Ok(DetectorArg::Recorded),
        Some(("onnx", path)) if !path.is_empty() => Ok(DetectorArg::Onnx(PathBuf::from(path))),
        _ => Err(format!(
            "expected `sim`, `onnx:MODEL.onnx` or `recorded`, got {s:?}"
        )),
    }
}

impl DataArgs {
    /// Every input path of these options: `--out` may be none of them, nor a folder above one.
    pub fn input_paths(&self) -> Vec<&Path> {
        let mut paths: Vec<&Path> = [&self.from, &self.assets, &self.scale_db, &self.sim_params]
            .into_iter()
            .flatten()
            .map(PathBuf::as_path)
            .collect();
        if let DetectorArg::Onnx(model) = &self.detector {
            paths.push(model);
        }
        paths
    }

    /// The detector and scale database these options name.
    pub fn setup(&self) -> Result<AblationSetup> {
        let scale_db = match &self.scale_db {
            Some(path) => ScaleDb::from_toml_file(path)?,
            None => ScaleDb::shipped(),
        };
        let detector = match &self.detector {
            DetectorArg::Sim => DetectorChoice::Sim(Box::new(match &self.sim_params {
                Some(path) => SimDetectorParams::load(path)?,
                None => SimDetectorParams::default(),
            })),
            DetectorArg::Onnx(path) => {
                if self.sim_params.is_some() {
                    bail!("--sim-params only applies to --detector sim");
                }
                DetectorChoice::Onnx(path.clone())
            }
            DetectorArg::Recorded => {
                let Some(dir) = &self.from else {
                    bail!("--detector recorded replays the detections.jsonl of --from sessions");
                };
                let recorded = session_dirs(dir)?
                    .iter()
                    .map(|d| {
                        RecordedDetections::read(d)
                            .with_context(|| format!("session {}", d.display()))
                    })
                    .collect::<Result<_>>()?;
                DetectorChoice::Recorded(recorded)
            }
        };
        if !(0.0..=1.0).contains(&self.min_score) {
            bail!("--min-score must lie in [0, 1], got {}", self.min_score);
        }
        Ok(AblationSetup {
            detector,
            scale_db,
            rows: Modules::ablation_rows().to_vec(),
            min_score: self.min_score,
            scale_filter: ScaleFilterConfig {
                geometry: self.geometry,
                ..ScaleFilterConfig::default()
            },
            estimators: self.size_estimator.0.clone(),
        })
    }

    /// The synthetic configuration these options imply (images only for a real model).
    pub fn synth_config(&self) -> SynthConfig {
        let mut config = SynthConfig::default();
        if let Some(dir) = &self.assets {
            config.furniture = ardet_synth::generate::FurnitureSource::Assets(dir.clone());
        }
        config.render.images = matches!(self.detector, DetectorArg::Onnx(_));
        if let Some(n) = self.frames {
            config.trajectory.frames = [n, n];
        }
        if let Some((width, height)) = self.size {
            config.render.width = width;
            config.render.height = height;
        }
        if self.geometry == GeometrySource::Depth {
            // The default depth sensor at a quarter of the colour resolution, like ARCore's.
            let defaults = ardet_synth::depth::DepthConfig::default();
            config.depth = Some(ardet_synth::depth::DepthConfig {
                width: (config.render.width / 4).max(1),
                height: (config.render.height / 4).max(1),
                ..defaults
            });
        }
        config
    }

    /// Loads or generates the sessions.
    pub fn sessions(&self, config: &SynthConfig) -> Result<Vec<Session>> {
        match &self.from {
            Some(dir) => load_sessions(dir, config.render.images),
            None => {
                if self.sessions == 0 {
                    bail!("--sessions must be at least 1");
                }
                Ok(generate_dataset(self.sessions, self.seed, config)?)
            }
        }
    }
}

/// A session folder, or a folder whose sub-folders (sorted by name) are sessions.
pub fn session_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    if dir.join("session.json").exists() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("session.json").exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        bail!(
            "{}: no session.json in it or in any sub-folder",
            dir.display()
        );
    }
    Ok(dirs)
}

/// Reads the sessions of [`session_dirs`].
pub fn load_sessions(dir: &Path, images: bool) -> Result<Vec<Session>> {
    session_dirs(dir)?
        .iter()
        .map(|d| {
            Session::read(d, images).with_context(|| format!("reading session {}", d.display()))
        })
        .collect()
}

/// Runs the ablation and prints the tables.
pub fn run(args: &Args) -> Result<()> {
    let started = Instant::now();
    let setup = args.data.setup()?;
    // Refused before any work when --out may not be replaced.
    let staged = StagedDir::new(&args.out, args.force, &args.data.input_paths())?;
    let out = staged.path();
    let mut wrote = Vec::new();
    let config = args.data.synth_config();
    eprintln!(
        "ardet ablation: {} ({} rows)",
        match &args.data.from {
            Some(dir) => format!("sessions from {}", dir.display()),
            None => format!(
                "{} synthetic rooms, seed {}",
                args.data.sessions, args.data.seed
            ),
        },
        setup.row_specs().len()
    );
    let sessions = args.data.sessions(&config)?;
    let n_frames: usize = sessions.iter().map(|s| s.frames.len()).sum();
    let generated = started.elapsed();
    let rows = run_rows(&setup, &sessions, true)?;
    let results_dir = out.join("results");
    let report_rows = score_rows(&sessions, &rows, Some(&results_dir))?;
    if args.list_detections {
        let names = session_names(&args.data, sessions.len())?;
        let gt = coco_ground_truth(&sessions, Frame::Upright)?;
        let mut tsv = String::new();
        for row in rows.iter().filter(|r| r.spec.modules == Modules::ALL) {
            let (text, rows_tsv) = detection_listing(&sessions, &names, row, &gt);
            println!("{text}");
            tsv.push_str(&rows_tsv);
        }
        let path = out.join("detections_all.tsv");
        std::fs::write(&path, format!("{}{tsv}", DetectionListing::TSV_HEADER))
            .with_context(|| format!("writing {}", path.display()))?;
        wrote.push(staged.final_name(&path));
    }
    // The histograms show ALL, where both factors are live.
    let histogram_row = setup
        .row_specs()
        .into_iter()
        .find(|r| r.modules == Modules::ALL)
        .map_or_else(|| "ALL".to_owned(), |r| r.name);
    let report = Report::new(report_rows)?.with_histogram_row(histogram_row);
    let files = report.write(out)?;
    println!("{}", report.tables());
    if args.tide {
        let (text, json) = tide_breakdown(&sessions, &rows)?;
        println!("{text}");
        let path = out.join("tide.json");
        std::fs::write(&path, serde_json::to_string_pretty(&json)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
        wrote.push(staged.final_name(&path));
    }
    let name = |p: &Path| staged.final_name(p).display().to_string();
    let summary = format!(
        "wrote {}, {}, {}, {}, {} and COCO results per row in {}",
        name(&files.results_json),
        name(&files.ap_plot),
        name(&files.pr_plot),
        name(&files.p_scale_hist),
        name(&files.p_map_hist),
        name(&results_dir)
    );
    staged.commit("ablation")?;
    for path in wrote {
        eprintln!("wrote {}", path.display());
    }
    eprintln!(
        "{} sessions, {n_frames} frames; data {:.1} s, total {:.1} s",
        sessions.len(),
        generated.as_secs_f64(),
        started.elapsed().as_secs_f64()
    );
    eprintln!("{summary}");
    Ok(())
}

/// TIDE per row (each in its own frame), and what SF and OSM do to the errors of the row
/// without them: the text tables and the JSON of `--tide`.
fn tide_breakdown(sessions: &[Session], rows: &[RowResult]) -> Result<(String, serde_json::Value)> {
    use ardet_eval::tide::{DetectionOutcome, TideConfig, TideError, tide};
    use std::fmt::Write as _;
    let gt_original = coco_ground_truth(sessions, Frame::Original)?;
    let gt_upright = coco_ground_truth(sessions, Frame::Upright)?;
    let mut text = String::from(
        "Where the errors go (TIDE at IoU .5: dAP = AP gained by fixing only that error type; n = count)\n",
    );
    let _ = write!(text, "{:<22} {:>6}", "Configuration", "AP50");
    for e in TideError::ALL {
        let _ = write!(text, " {:>11}", e.name());
    }
    let _ = writeln!(text, " {:>8} {:>8}", "FalsePos", "FalseNeg");
    let mut json_rows = Vec::new();
    let mut reports = Vec::new();
    for row in rows {
        let gt = if row.spec.modules.orientation {
            &gt_upright
        } else {
            &gt_original
        };
        let r = tide(gt, &row.detections, TideConfig::default());
        let _ = write!(text, "{:<22} {:>6.1}", row.spec.name, r.ap);
        for e in TideError::ALL {
            let cell = format!("{:.1} ({})", r.main[&e], r.counts[&e]);
            let _ = write!(text, " {cell:>11}");
        }
        let _ = writeln!(text, " {:>8.1} {:>8.1}", r.false_pos, r.false_neg);
        json_rows.push(serde_json::json!({
            "row": row.spec.name,
            "frame": if row.spec.modules.orientation { "upright" } else { "original" },
            "ap50": r.ap,
            "dap": TideError::ALL.iter().map(|e| (e.name(), r.main[e])).collect::<BTreeMap<_, _>>(),
            "counts": TideError::ALL.iter().map(|e| (e.name(), r.counts[e])).collect::<BTreeMap<_, _>>(),
            "false_pos": r.false_pos,
            "false_neg": r.false_neg,
        }));
        reports.push(r);
    }
    // What each module does to the baseline's detections: the same boxes, rescored.
    let mut effects = Vec::new();
    let _ = writeln!(
        text,
        "\nWhat the modules do to the baseline's detections (by TIDE outcome in the baseline; SF: share with p_scale < 1; OSM: mean p_map)"
    );
    for row in rows {
        let m = row.spec.modules;
        if !(m.scale_filter || m.semantic_map) {
            continue;
        }
        let Some(b) = rows.iter().position(|r| {
            r.spec.modules.orientation == m.orientation
                && !r.spec.modules.scale_filter
                && !r.spec.modules.semantic_map
        }) else {
            continue;
        };
        let (base, this) = (&rows[b], row);
        let aligned = base.detections.len() == this.detections.len()
            && base
                .detections
                .iter()
                .zip(&this.detections)
                .all(|(x, y)| x.image_id == y.image_id && x.bbox == y.bbox);
        if !aligned {
            let _ = writeln!(
                text,
                "{}: detections differ from {} (--min-score drops different boxes): not compared",
                row.spec.name, base.spec.name
            );
            continue;
        }
        let _ = writeln!(text, "{} vs {}", row.spec.name, base.spec.name);
        let mut per_kind = Vec::new();
        // The baseline's outcomes worth following: true positives and every detection error.
        let kinds: Vec<(&str, DetectionOutcome)> =
            std::iter::once(("TP", DetectionOutcome::TruePositive))
                .chain(
                    TideError::ALL
                        .into_iter()
                        .filter(|e| *e != TideError::Miss)
                        .map(|e| (e.name(), DetectionOutcome::Error(e))),
                )
                .collect();
        for (name, outcome) in &kinds {
            let idx: Vec<usize> = (0..base.detections.len())
                .filter(|&k| reports[b].outcomes[k] == *outcome)
                .collect();
            if idx.is_empty() {
                continue;
            }
            let penalised = idx.iter().filter(|&&k| this.factors[k].0 < 1.0).count();
            let mean_p_map = idx.iter().map(|&k| this.factors[k].1).sum::<f64>() / idx.len() as f64;
            let mut line = format!("  {name:<5} n={:<6}", idx.len());
            if m.scale_filter {
                let share = 100.0 * penalised as f64 / idx.len() as f64;
                let _ = write!(line, " SF penalises {share:>5.1} %");
            }
            if m.semantic_map {
                let _ = write!(line, "   mean p_map {mean_p_map:.3}");
            }
            let _ = writeln!(text, "{line}");
            per_kind.push(serde_json::json!({
                "outcome": name, "n": idx.len(),
                "sf_penalised_fraction": penalised as f64 / idx.len() as f64,
                "mean_p_map": mean_p_map,
            }));
        }
        effects.push(serde_json::json!({"row": row.spec.name, "baseline": base.spec.name, "by_outcome": per_kind}));
    }
    Ok((
        text,
        serde_json::json!({"config": {"pos_threshold": 0.5, "background_threshold": 0.1, "max_dets": 100}, "rows": json_rows, "module_effects": effects}),
    ))
}

/// The session names the listing shows: folder names with `--from`, else `room_NN`.
fn session_names(data: &DataArgs, n: usize) -> Result<Vec<String>> {
    match &data.from {
        Some(dir) => Ok(session_dirs(dir)?
            .iter()
            .map(|d| {
                d.file_name()
                    .map_or_else(|| d.display().to_string(), |n| n.to_string_lossy().into())
            })
            .collect()),
        None => Ok((0..n).map(|i| format!("room_{i:02}")).collect()),
    }
}

/// The per-detection listing of `ardet ablation --list-detections`.
struct DetectionListing;

impl DetectionListing {
    const TSV_HEADER: &'static str = "row\tsession\tframe\tlabel\tp_l\tp_scale\tp_map\tp\tsize_w_m\tsize_h_m\tn_points\tmatch\tgt_label\tgt_iou\tgt_true_height_m\n";
}

/// One row's detections, one line each, best score first per frame, with a summary; and the
/// same as TSV lines.
fn detection_listing(
    sessions: &[Session],
    names: &[String],
    row: &RowResult,
    gt: &CocoInstances,
) -> (String, String) {
    use std::fmt::Write as _;
    let tp = true_positives(gt, &row.detections, 0.5);
    let mut order: Vec<usize> = (0..row.detections.len()).collect();
    order.sort_by(|&a, &b| {
        let (da, db) = (&row.details[a], &row.details[b]);
        (da.session, da.frame)
            .cmp(&(db.session, db.frame))
            .then(row.detections[b].score.total_cmp(&row.detections[a].score))
            .then(a.cmp(&b))
    });
    let mut text = format!(
        "Detections of {} (upright view; TP = IoU >= 0.5 with an unmatched GT box of the same label)\n\
         {:<22} {:>5}  {:<14} {:>5} {:>7} {:>5} {:>5}  {:>13} {:>6}  {}\n",
        row.spec.name,
        "session",
        "frame",
        "label",
        "p_l",
        "p_scale",
        "p_map",
        "p",
        "size w x h m",
        "points",
        "ground truth"
    );
    let mut tsv = String::new();
    let (mut counts, mut penalised) = ([0usize; 2], [0usize; 2]);
    for i in order {
        let (d, detail, (p_scale, p_map)) = (&row.detections[i], &row.details[i], row.factors[i]);
        let label = u32::try_from(d.category_id)
            .ok()
            .and_then(ardet_core::Category::from_coco_id)
            .map_or_else(|| d.category_id.to_string(), |c| c.name().to_owned());
        let bbox = BBox::from_xywh(d.bbox[0], d.bbox[1], d.bbox[2], d.bbox[3]).ok();
        // The best-overlapping ground-truth object of any label.
        let best = sessions[detail.session]
            .gt_upright
            .as_ref()
            .and_then(|g| g.iter().find(|f| f.frame_index == detail.frame))
            .and_then(|f| {
                f.instances
                    .iter()
                    .filter_map(|g| Some((bbox?.iou(&g.bbox), g)))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
            });
        let is_tp = tp[i];
        counts[usize::from(is_tp)] += 1;
        penalised[usize::from(is_tp)] += usize::from(p_scale < 1.0);
        let verdict = if is_tp { "TP" } else { "FP" };
        let gt_text = match best {
            Some((iou, g)) if iou > 0.0 => format!(
                "{verdict} {} IoU {iou:.2}, true height {:.2} m",
                g.category.name(),
                g.extent_m[2]
            ),
            _ => format!("{verdict} background"),
        };
        let (size_text, n_text) = match detail.size {
            Some(([w, h], n)) => (format!("{w:.2} x {h:.2}"), n.to_string()),
            None => ("-".to_owned(), "<3".to_owned()),
        };
        let _ = writeln!(
            text,
            "{:<22} {:>5}  {:<14} {:>5.2} {:>7.2} {:>5.2} {:>5.2}  {:>13} {:>6}  {}",
            names.get(detail.session).map_or("?", String::as_str),
            detail.frame,
            label,
            detail.p_l,
            p_scale,
            p_map,
            d.score,
            size_text,
            n_text,
            gt_text
        );
        let (w, h, n) = detail.size.map_or(
            (String::new(), String::new(), String::new()),
            |([w, h], n)| (w.to_string(), h.to_string(), n.to_string()),
        );
        let _ = writeln!(
            tsv,
            "{}\t{}\t{}\t{label}\t{}\t{p_scale}\t{p_map}\t{}\t{w}\t{h}\t{n}\t{verdict}\t{}\t{}\t{}",
            row.spec.name,
            names.get(detail.session).map_or("?", String::as_str),
            detail.frame,
            detail.p_l,
            d.score,
            best.map_or("", |(_, g)| g.category.name()),
            best.map_or(String::new(), |(iou, _)| iou.to_string()),
            best.map_or(String::new(), |(_, g)| g.extent_m[2].to_string()),
        );
    }
    let _ = writeln!(
        text,
        "{} detections: {} TP ({} penalised by the scale filter), {} FP ({} penalised); {} GT objects",
        row.detections.len(),
        counts[1],
        penalised[1],
        counts[0],
        penalised[0],
        gt.annotations.len()
    );
    (text, tsv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detector_argument_parses_sim_and_onnx() {
        assert!(matches!(parse_detector("sim"), Ok(DetectorArg::Sim)));
        assert!(
            matches!(parse_detector("onnx:m.onnx"), Ok(DetectorArg::Onnx(p)) if p == Path::new("m.onnx"))
        );
        assert!(matches!(
            parse_detector("recorded"),
            Ok(DetectorArg::Recorded)
        ));
        assert!(parse_detector("onnx:").is_err());
        assert!(parse_detector("yolo").is_err());
    }

    #[test]
    fn estimator_lists_parse_in_order_and_reject_repeats() {
        use SizeEstimator::*;
        assert_eq!(parse_estimators("paper"), Ok(Estimators(vec![Paper])));
        assert_eq!(
            parse_estimators("gravity,paper"),
            Ok(Estimators(vec![Gravity, Paper]))
        );
        assert_eq!(
            parse_estimators("all"),
            Ok(Estimators(vec![Paper, Depth, Gravity]))
        );
        assert!(parse_estimators("paper,paper").is_err());
        assert!(parse_estimators("euclid").unwrap_err().contains("gravity"));
    }

    #[test]
    fn size_argument_parses_and_rejects_tiny_or_malformed() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert!(parse_size("8x8").is_err());
        assert!(parse_size("640*480").is_err());
        assert!(parse_size("x480").is_err());
    }
}
