//! `ardet ablation --tide`: where each row's errors go (TIDE, Bolya et al. 2020) and what the
//! scale filter and the map do to the baseline's detections, by TIDE outcome.

use std::collections::BTreeMap;

use anyhow::Result;
use ardet_core::View;
use ardet_session::Session;

use crate::rows::RowResult;
use crate::scoring::coco_ground_truth;

/// TIDE per row (each in its own frame), and what SF and OSM do to the errors of the row
/// without them: the text tables and the JSON of `--tide`.
pub fn tide_breakdown(
    sessions: &[Session],
    rows: &[RowResult],
) -> Result<(String, serde_json::Value)> {
    use ardet_eval::tide::{DetectionOutcome, TideConfig, TideError, tide};
    use std::fmt::Write as _;
    let gt_original = coco_ground_truth(sessions, View::Original)?;
    let gt_upright = coco_ground_truth(sessions, View::Upright)?;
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
