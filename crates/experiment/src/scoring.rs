//! Scoring the rows: the sessions' ground truth as one COCO data set per view, each row scored
//! in its own view (paper §4), COCO's greedy matching for the per-detection listings and
//! histograms, and the row file names.

use std::path::Path;

use anyhow::{Context, Result, bail};
use ardet::paper::Modules;
use ardet_core::View;
use ardet_eval::report::{FactorSample, ReportRow};
use ardet_eval::{CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances, evaluate};
use ardet_session::{FrameGt, Session};
use rayon::prelude::*;

use crate::rows::{RowResult, image_id};

/// The ground truth of one view of all sessions as one COCO data set (image ids from
/// [`image_id`]).
pub fn coco_ground_truth(sessions: &[Session], frame: View) -> Result<CocoInstances> {
    coco_ground_truth_from(sessions, 0, frame)
}

/// [`coco_ground_truth`] of sessions whose first is session `first` of the whole set (a
/// shard): image ids are global, annotation ids count from 1 within these sessions (a merge
/// renumbers them, [`crate::RunResults::merge`]).
pub fn coco_ground_truth_from(
    sessions: &[Session],
    first: usize,
    frame: View,
) -> Result<CocoInstances> {
    let mut gt = CocoInstances {
        images: Vec::new(),
        annotations: Vec::new(),
        categories: CocoCategory::coco80(),
    };
    let mut next_id = 1;
    for (s, session) in (first..).zip(sessions) {
        for f in view_gt(session, frame, s)? {
            let id = image_id(s, f.frame_index);
            gt.images.push(CocoImage {
                id,
                width: Some(f.width),
                height: Some(f.height),
                file_name: None,
            });
            for inst in &f.instances {
                gt.annotations.push(CocoAnnotation {
                    id: next_id,
                    image_id: id,
                    category_id: i64::from(inst.category.coco_id()),
                    bbox: inst.bbox.to_xywh(),
                    area: inst.area_px,
                    iscrowd: false,
                });
                next_id += 1;
            }
        }
    }
    Ok(gt)
}

pub(crate) fn view_gt(session: &Session, frame: View, index: usize) -> Result<&[FrameGt]> {
    let gt = match frame {
        View::Original => session.gt_original.as_deref(),
        View::Upright => session.gt_upright.as_deref(),
    };
    let gt =
        gt.with_context(|| format!("session {index} has no {} ground truth", frame.as_str()))?;
    if gt.len() != session.frames.len() {
        bail!(
            "session {index}: {} ground truth has {} frames, the session {}",
            frame.as_str(),
            gt.len(),
            session.frames.len()
        );
    }
    Ok(gt)
}

/// The frame a configuration is scored in.
pub fn scored_frame(modules: &Modules) -> View {
    if modules.orientation {
        View::Upright
    } else {
        View::Original
    }
}

/// Which detections match a ground-truth box of their category at IoU ≥ `iou` — COCO's greedy
/// matching (per image and category, descending score, each GT matched once, crowds never).
pub fn true_positives(gt: &CocoInstances, detections: &[CocoDetection], iou: f64) -> Vec<bool> {
    use std::collections::BTreeMap;
    let mut by_key: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
    for (i, a) in gt.annotations.iter().enumerate() {
        if !a.iscrowd {
            by_key
                .entry((a.image_id, a.category_id))
                .or_default()
                .push(i);
        }
    }
    let mut order: Vec<usize> = (0..detections.len()).collect();
    order.sort_by(|&a, &b| {
        detections[b]
            .score
            .total_cmp(&detections[a].score)
            .then(a.cmp(&b))
    });
    let mut used = vec![false; gt.annotations.len()];
    let mut tp = vec![false; detections.len()];
    for i in order {
        let d = &detections[i];
        let Some(candidates) = by_key.get(&(d.image_id, d.category_id)) else {
            continue;
        };
        let mut best = (iou, None);
        for &g in candidates {
            if used[g] {
                continue;
            }
            let v = xywh_iou(&d.bbox, &gt.annotations[g].bbox);
            if v >= best.0 {
                best = (v, Some(g));
            }
        }
        if let (_, Some(g)) = best {
            used[g] = true;
            tp[i] = true;
        }
    }
    tp
}

fn xywh_iou(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let iw = ((a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0])).max(0.0);
    let ih = ((a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let union = a[2] * a[3] + b[2] * b[3] - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// Scores every row in its own frame and builds the report rows; writes each row's COCO
/// results to `results_dir` when given.
pub fn score_rows(
    gt_original: &CocoInstances,
    gt_upright: &CocoInstances,
    rows: &[RowResult],
    results_dir: Option<&Path>,
) -> Result<Vec<ReportRow>> {
    if let Some(dir) = results_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        gt_original.save(dir.join("gt_original.json"))?;
        gt_upright.save(dir.join("gt_upright.json"))?;
    }
    rows.par_iter()
        .map(|row| {
            let frame = scored_frame(&row.spec.modules);
            let gt = if frame == View::Upright {
                gt_upright
            } else {
                gt_original
            };
            let name = row.spec.name.clone();
            let eval =
                evaluate(gt, &row.detections).with_context(|| format!("evaluating {name}"))?;
            let tp = true_positives(gt, &row.detections, 0.5);
            let samples = row
                .factors
                .iter()
                .zip(tp)
                .map(|(&(p_scale, p_map), is_true_positive)| FactorSample {
                    p_scale,
                    p_map,
                    is_true_positive,
                })
                .collect();
            if let Some(dir) = results_dir {
                ardet_eval::save_results(
                    dir.join(format!("{}.json", file_stem(&name))),
                    &row.detections,
                )?;
            }
            Ok(ReportRow::from_eval(name, frame, &eval).with_samples(samples))
        })
        .collect()
}

/// `SF+OC+SSD` → `sf_oc_ssd`, `ALL [depth]` → `all_depth`: lower case, every run of other
/// characters than letters and digits one `_`.
pub fn file_stem(row_name: &str) -> String {
    let mut stem = String::with_capacity(row_name.len());
    for c in row_name.chars() {
        if c.is_ascii_alphanumeric() {
            stem.push(c.to_ascii_lowercase());
        } else if !stem.ends_with('_') {
            stem.push('_');
        }
    }
    stem.trim_end_matches('_').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ann(id: i64, image_id: i64, bbox: [f64; 4]) -> CocoAnnotation {
        CocoAnnotation {
            id,
            image_id,
            category_id: 62,
            bbox,
            area: bbox[2] * bbox[3],
            iscrowd: false,
        }
    }

    fn det(image_id: i64, bbox: [f64; 4], score: f64) -> CocoDetection {
        CocoDetection {
            image_id,
            category_id: 62,
            bbox,
            score,
        }
    }

    #[test]
    fn greedy_matching_gives_each_gt_to_the_best_scored_detection() {
        let gt = CocoInstances {
            images: vec![CocoImage {
                id: 1,
                width: None,
                height: None,
                file_name: None,
            }],
            annotations: vec![ann(1, 1, [0.0, 0.0, 10.0, 10.0])],
            categories: CocoCategory::coco80(),
        };
        // Two detections on the same GT: the higher score wins, the other is a duplicate.
        let dets = [
            det(1, [0.0, 0.0, 10.0, 9.0], 0.4),
            det(1, [1.0, 0.0, 10.0, 10.0], 0.9),
            det(1, [50.0, 50.0, 5.0, 5.0], 0.95),
        ];
        assert_eq!(true_positives(&gt, &dets, 0.5), vec![false, true, false]);
    }

    #[test]
    fn file_stems_are_plain() {
        assert_eq!(file_stem("SF+OC+SSD"), "sf_oc_ssd");
        assert_eq!(file_stem("ALL"), "all");
        assert_eq!(file_stem("SF+OC+SSD [gravity]"), "sf_oc_ssd_gravity");
    }
}
