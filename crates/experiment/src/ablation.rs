//! The paper's ablation as a library call: run (whole, one shard, over several seeds), then
//! write the report — the same function for an unsharded run and for `ardet merge`, so the
//! two write the same bytes.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ardet::paper::Modules;
use ardet_core::View;
use ardet_eval::report::Report;
use ardet_session::Session;

use crate::data::DataSpec;
use crate::listing::{DetectionListing, detection_listing};
use crate::objects::summarise;
use crate::run::{Partial, RunResults, Shard};
use crate::scoring::score_rows;
use crate::seeds::{SeedSummary, summarise_seeds};
use crate::setup::AblationSetup;
use crate::tide::tide_breakdown;

/// What `ardet ablation` is asked to do.
#[derive(Debug, Clone)]
pub struct AblationOptions {
    /// Sessions, detector and settings (with `seeds > 1`, `data.seed` is the first seed).
    pub data: DataSpec,
    /// Which shard to run (`Shard::WHOLE`: all sessions, then the report).
    pub shard: Shard,
    /// Independent seeds `data.seed, data.seed + 1, …` (synthetic sessions only).
    pub seeds: usize,
    /// Also list every detection of the ALL rows (whole runs of one seed only).
    pub list_detections: bool,
    /// Also break the errors down with TIDE (whole runs of one seed only).
    pub tide: bool,
    /// Show a progress bar.
    pub progress: bool,
}

/// What an ablation run wrote and has to say; the caller prints it.
#[derive(Debug, Clone, Default)]
pub struct AblationOutcome {
    /// Text for standard output (the tables, listings, TIDE, the seeds' summary).
    pub stdout: String,
    /// The files written, relative to the output folder, in the order they were written.
    pub wrote: Vec<PathBuf>,
    /// Sessions and frames run (per seed).
    pub sessions: usize,
    /// Frames of those sessions (per seed; the first seed's).
    pub frames: usize,
}

/// Runs the ablation into `out` (a fresh folder): the report of a whole run, or the
/// `partial.json` of a shard.
pub fn run_ablation(options: &AblationOptions, out: &Path) -> Result<AblationOutcome> {
    let whole = options.shard == Shard::WHOLE;
    if options.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if options.seeds > 1 && options.data.from.is_some() {
        bail!("--seeds draws new synthetic rooms per seed: not with --from");
    }
    if (options.list_detections || options.tide) && (!whole || options.seeds > 1) {
        bail!(
            "--list-detections and --tide need the sessions of one whole run: not with --shard or --seeds"
        );
    }
    let setup = AblationSetup {
        objects: true,
        ..options.data.setup()?
    };
    if options.progress {
        eprintln!(
            "ardet ablation: {} ({} rows)",
            match &options.data.from {
                Some(dir) => format!("sessions from {}", dir.display()),
                None => format!(
                    "{} synthetic rooms, seed {}",
                    options.data.sessions, options.data.seed
                ),
            },
            setup.row_specs().len()
        );
    }
    let total = options.data.session_count()?;
    let range = options.shard.range(total);
    let config = options.data.synth_config();
    let mut runs = Vec::with_capacity(options.seeds);
    let mut kept_sessions: Option<Vec<Session>> = None;
    for j in 0..options.seeds {
        let seed = options.data.seed.wrapping_add(j as u64);
        let data = DataSpec {
            seed,
            ..options.data.clone()
        };
        let sessions = data.sessions_in(&config, range.clone())?;
        let results = RunResults::run(&setup, &sessions, range.start, options.progress)?;
        if options.list_detections || options.tide {
            kept_sessions = Some(sessions);
        }
        runs.push((seed as f64, results));
    }
    let partial = Partial {
        kind: "ablation".into(),
        config: fingerprint(options),
        shard: options.shard,
        sessions_total: total,
        runs,
    };
    if !whole {
        partial.write(out)?;
        return Ok(AblationOutcome {
            stdout: format!(
                "shard {}: sessions {}..{} of {total}; merge every shard's folder with `ardet merge`\n",
                options.shard, range.start, range.end
            ),
            wrote: vec![PathBuf::from(crate::run::PARTIAL_FILE)],
            sessions: range.len(),
            frames: partial.runs.first().map_or(0, |(_, r)| r.frames),
        });
    }
    let mut outcome = write_ablation_report(&partial, out)?;
    if let Some(sessions) = kept_sessions {
        let results = &partial.runs[0].1;
        if options.list_detections {
            let names = options.data.session_names(sessions.len())?;
            let gt = results.gt(View::Upright);
            let (mut listings, mut tsv) = (String::new(), String::new());
            for row in results
                .rows
                .iter()
                .filter(|r| r.spec.modules == Modules::ALL)
            {
                let (text, rows_tsv) = detection_listing(&sessions, &names, row, gt);
                listings.push_str(&format!("{text}\n"));
                tsv.push_str(&rows_tsv);
            }
            // Printed before the tables, as ever.
            outcome.stdout.insert_str(0, &listings);
            let path = out.join("detections_all.tsv");
            std::fs::write(&path, format!("{}{tsv}", DetectionListing::TSV_HEADER))
                .with_context(|| format!("writing {}", path.display()))?;
            outcome.wrote.push("detections_all.tsv".into());
        }
        if options.tide {
            let (text, json) = tide_breakdown(&sessions, &results.rows)?;
            outcome.stdout.push_str(&format!("{text}\n"));
            let path = out.join("tide.json");
            std::fs::write(&path, serde_json::to_string_pretty(&json)? + "\n")
                .with_context(|| format!("writing {}", path.display()))?;
            outcome.wrote.push("tide.json".into());
        }
    }
    Ok(outcome)
}

/// Writes the report of merged (or whole) ablation runs into `out`: with one seed,
/// `results.json`, the plots and `results/` exactly as an unsharded run; with several,
/// each seed's report in `seed_<S>/` and `seeds.json` with every row's mean and interval.
pub fn write_ablation_report(partial: &Partial, out: &Path) -> Result<AblationOutcome> {
    if partial.kind != "ablation" {
        bail!("partial results of `{}`, not of `ablation`", partial.kind);
    }
    let mut outcome = AblationOutcome {
        sessions: partial.sessions_total,
        frames: partial.runs.first().map_or(0, |(_, r)| r.frames),
        ..AblationOutcome::default()
    };
    let mut per_seed = Vec::with_capacity(partial.runs.len());
    for (key, results) in &partial.runs {
        let dir = if partial.runs.len() == 1 {
            out.to_path_buf()
        } else {
            out.join(format!("seed_{key}"))
        };
        let rel = |p: &Path| p.strip_prefix(out).unwrap_or(p).to_path_buf();
        let results_dir = dir.join("results");
        let report_rows = score_rows(
            &results.gt_original,
            &results.gt_upright,
            &results.rows,
            Some(&results_dir),
        )?;
        // The histograms show ALL, where both factors are live.
        let histogram_row = results
            .rows
            .iter()
            .find(|r| r.spec.modules == Modules::ALL)
            .map_or_else(|| "ALL".to_owned(), |r| r.spec.name.clone());
        let mut report = Report::new(report_rows.clone())?.with_histogram_row(histogram_row);
        let mut objects_table = None;
        if let Some(objects) = &results.objects {
            let all_ap = report_rows
                .iter()
                .find(|r| r.name == "ALL")
                .map_or(-1.0, |r| r.summary.ap);
            let summary = summarise(objects, &results.gt_upright, all_ap)?;
            objects_table = Some(summary.table(objects.len()));
            report = report.with_objects(serde_json::to_value(&summary)?);
        }
        let files = report.write(&dir)?;
        if partial.runs.len() == 1 {
            outcome.stdout.push_str(&format!("{}\n", report.tables()));
            if let Some(table) = objects_table {
                outcome.stdout.push_str(&format!("{table}\n"));
            }
        }
        outcome.wrote.extend(
            [
                &files.results_json,
                &files.ap_plot,
                &files.pr_plot,
                &files.p_scale_hist,
                &files.p_map_hist,
                &results_dir,
            ]
            .map(|p| rel(p)),
        );
        per_seed.push((*key as u64, report_rows));
    }
    if per_seed.len() > 1 {
        let summary: SeedSummary = summarise_seeds(&per_seed)?;
        let path = out.join("seeds.json");
        std::fs::write(
            &path,
            serde_json::to_string_pretty(&summary.to_json())? + "\n",
        )
        .with_context(|| format!("writing {}", path.display()))?;
        outcome.wrote.push("seeds.json".into());
        outcome.stdout.push_str(&summary.table());
    }
    Ok(outcome)
}

/// Every option that decides the results of a run, as one line: shards of one run share it,
/// and `ardet merge` refuses to mix shards whose lines differ.
pub fn fingerprint(options: &AblationOptions) -> String {
    let d = &options.data;
    format!(
        "ablation sessions={} seed={} seeds={} frames={:?} size={:?} from={:?} assets={:?} scale_db={:?} detector={:?} sim_params={:?} min_score={} geometry={:?} estimators={:?}",
        d.sessions,
        d.seed,
        options.seeds,
        d.frames,
        d.size,
        d.from,
        d.assets,
        d.scale_db,
        d.detector,
        d.sim_params,
        d.min_score,
        d.geometry,
        d.size_estimators
    )
}
