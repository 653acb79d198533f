//! `ardet ablation --list-detections`: every detection of a row with its factors, measured
//! size and the ground truth it matches, as text and as TSV.

use ardet_core::BBox;
use ardet_eval::CocoInstances;
use ardet_session::Session;

use crate::rows::RowResult;
use crate::scoring::true_positives;

/// The per-detection listing of `ardet ablation --list-detections`.
#[derive(Debug)]
pub struct DetectionListing;

impl DetectionListing {
    /// The header line of `detections_all.tsv`.
    pub const TSV_HEADER: &'static str = "row\tsession\tframe\tlabel\tp_l\tp_scale\tp_map\tp\tsize_w_m\tsize_h_m\tn_points\tmatch\tgt_label\tgt_iou\tgt_true_height_m\n";
}

/// One row's detections, one line each, best score first per frame, with a summary; and the
/// same as TSV lines.
pub fn detection_listing(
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
