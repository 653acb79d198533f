//! Hand-computed cases of the COCOeval rules.

use super::*;
use crate::coco::{CocoAnnotation, CocoCategory, CocoImage};

fn gt_box(id: i64, image_id: i64, category_id: i64, bbox: [f64; 4], crowd: bool) -> CocoAnnotation {
    CocoAnnotation {
        id,
        image_id,
        category_id,
        bbox,
        area: bbox[2] * bbox[3],
        iscrowd: crowd,
    }
}

fn det(image_id: i64, category_id: i64, bbox: [f64; 4], score: f64) -> CocoDetection {
    CocoDetection {
        image_id,
        category_id,
        bbox,
        score,
    }
}

fn instances(images: &[i64], cats: &[i64], annotations: Vec<CocoAnnotation>) -> CocoInstances {
    CocoInstances {
        images: images
            .iter()
            .map(|&id| CocoImage {
                id,
                width: None,
                height: None,
                file_name: None,
            })
            .collect(),
        annotations,
        categories: cats
            .iter()
            .map(|&id| CocoCategory {
                id,
                name: format!("c{id}"),
                supercategory: None,
            })
            .collect(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn bb_iou_matches_hand_values() {
    let g = [0.0, 0.0, 10.0, 10.0];
    // half overlap: inter 50, union 150
    assert_eq!(bb_iou(&[5.0, 0.0, 10.0, 10.0], &g, false), 50.0 / 150.0);
    // crowd: inter / det area = 50 / 100
    assert_eq!(bb_iou(&[5.0, 0.0, 10.0, 10.0], &g, true), 0.5);
    // a det covering a crowd region twice over: 100 / 400
    assert_eq!(bb_iou(&[0.0, 0.0, 20.0, 20.0], &g, true), 0.25);
    // touching edges: w = 0 -> 0
    assert_eq!(bb_iou(&[10.0, 0.0, 5.0, 5.0], &g, false), 0.0);
    assert_eq!(bb_iou(&[0.0, 0.0, 6.0, 10.0], &g, false), 0.6);
}

#[test]
fn envelope_and_searchsorted_by_hand() -> Result<()> {
    // Two large GTs; dets: TP (0.9), FP (0.8), TP (0.7), IoU 1 so every threshold agrees.
    let a = [0.0, 0.0, 100.0, 100.0];
    let b = [200.0, 0.0, 100.0, 100.0];
    let gt = instances(
        &[1],
        &[1],
        vec![gt_box(1, 1, 1, a, false), gt_box(2, 1, 1, b, false)],
    );
    let dets = vec![
        det(1, 1, a, 0.9),
        det(1, 1, [400.0, 400.0, 100.0, 100.0], 0.8),
        det(1, 1, b, 0.7),
    ];
    let e = evaluate(&gt, &dets)?;
    // rc = [.5, .5, 1], pr = [1, .5, 2/(3+eps)] -> envelope [1, 2/3, 2/3];
    // recall thresholds 0..=.50 (51 of them) read pr[0] = 1, .51..=1 (50) read pr[2].
    let p2 = 2.0 / (3.0 + f64::EPSILON);
    let curve = e
        .precision_curve(0, 0, AreaRange::All, 2)
        .unwrap_or_default();
    assert_eq!(curve.len(), 101);
    // pycocotools' ε makes a perfect precision 1/(1+ε) = 0.9999999999999998, not 1.
    let p1 = 1.0 / (1.0 + f64::EPSILON);
    assert!(curve[..51].iter().all(|&v| v == p1));
    assert!(curve[51..].iter().all(|&v| v == p2));
    let s = e.summary();
    assert!(close(s.ap, (51.0 * p1 + 50.0 * p2) / 101.0));
    assert!(close(s.ap, s.ap50));
    assert_eq!(s.ap_large, s.ap);
    assert_eq!(s.ap_small, -1.0);
    assert_eq!(s.ap_medium, -1.0);
    assert_eq!(s.ar100, 1.0);
    assert_eq!(s.ar10, 1.0);
    assert_eq!(s.ar1, 0.5); // one detection per image: the TP at 0.9
    assert_eq!(s.ar_small, -1.0);
    Ok(())
}

#[test]
fn equal_scores_keep_file_order() -> Result<()> {
    let g = [0.0, 0.0, 10.0, 10.0];
    let gt = instances(&[1], &[1], vec![gt_box(1, 1, 1, g, false)]);
    let partial = det(1, 1, [0.0, 0.0, 6.0, 10.0], 0.5); // IoU 0.6
    let exact = det(1, 1, g, 0.5); // IoU 1
    // partial first: it takes the GT at t = .5, .55, .6 (AP 1 there); from .65 on it is a
    // FP ahead of the TP: precision 0.5 at every recall threshold.
    let first = evaluate(&gt, &[partial, exact])?.summary();
    assert!(close(first.ap, (3.0 * 1.0 + 7.0 * 0.5) / 10.0));
    assert!(close(first.ap50, 1.0));
    assert_eq!(first.ap75, 0.5);
    assert_eq!(first.ap_small, first.ap);
    let second = evaluate(&gt, &[exact, partial])?.summary();
    assert!(close(second.ap, 1.0));
    Ok(())
}

#[test]
fn crowd_absorbs_detections_and_is_never_missed() -> Result<()> {
    let person = [0.0, 0.0, 50.0, 50.0];
    let crowd = [100.0, 0.0, 200.0, 200.0];
    let gt = instances(
        &[1],
        &[1],
        vec![gt_box(1, 1, 1, person, false), gt_box(2, 1, 1, crowd, true)],
    );
    // Three detections inside the crowd region (ignored), then the TP with a lower score.
    let dets = vec![
        det(1, 1, [110.0, 10.0, 50.0, 50.0], 0.9),
        det(1, 1, [170.0, 10.0, 50.0, 50.0], 0.8),
        det(1, 1, [230.0, 10.0, 50.0, 50.0], 0.7),
        det(1, 1, person, 0.6),
    ];
    let s = evaluate(&gt, &dets)?.summary();
    assert!(close(s.ap, 1.0));
    assert_eq!(s.ar100, 1.0);
    // Only the crowd itself: no non-ignored GT -> -1.
    let only_crowd = instances(&[1], &[1], vec![gt_box(2, 1, 1, crowd, true)]);
    assert_eq!(evaluate(&only_crowd, &dets)?.summary().ap, -1.0);
    Ok(())
}

#[test]
fn area_ranges_use_gt_area_field_and_det_box_area() -> Result<()> {
    // GT box is 40x40 (1600 px², medium) but its area field says 900 (small).
    let g = [0.0, 0.0, 40.0, 40.0];
    let mut a = gt_box(1, 1, 1, g, false);
    a.area = 900.0;
    let gt = instances(&[1], &[1], vec![a]);
    let s = evaluate(&gt, &[det(1, 1, g, 0.9)])?.summary();
    assert!(close(s.ap_small, 1.0));
    assert_eq!(s.ap_medium, -1.0);
    // A FP of 1600 px² (medium) is ignored for "small", counted for "all".
    let s = evaluate(
        &gt,
        &[det(1, 1, [500.0, 0.0, 40.0, 40.0], 0.95), det(1, 1, g, 0.9)],
    )?
    .summary();
    assert!(close(s.ap_small, 1.0));
    assert!(s.ap < 0.9);
    Ok(())
}

#[test]
fn categories_and_images_without_gt() -> Result<()> {
    let g = [0.0, 0.0, 10.0, 10.0];
    // category 2 has detections but no GT: skipped (-1), does not drag the mean down;
    // image 2 has no GT: its detection of category 1 is a FP ranked first.
    let gt = instances(&[1, 2], &[1, 2], vec![gt_box(1, 1, 1, g, false)]);
    let dets = vec![det(1, 2, g, 0.99), det(1, 1, g, 0.5)];
    let e = evaluate(&gt, &dets)?;
    assert!(close(e.summary().ap, 1.0));
    assert_eq!(e.recall_at(0, 1, AreaRange::All, 2), Some(-1.0));
    assert_eq!(e.category_ap(1), None);
    let with_fp = evaluate(&gt, &[det(2, 1, g, 0.9), det(1, 1, g, 0.5)])?;
    // tp [0,1], fp [1,1]: envelope 0.5 everywhere
    assert!(close(with_fp.summary().ap, 0.5));
    assert_eq!(with_fp.category_ap(0), Some(with_fp.summary().ap));
    // no detections at all: precision 0, recall 0 (not -1)
    let none = evaluate(&gt, &[])?.summary();
    assert_eq!(none.ap, 0.0);
    assert_eq!(none.ar100, 0.0);
    Ok(())
}

#[test]
fn detections_are_cut_to_100_per_image_before_matching() -> Result<()> {
    let g = [0.0, 0.0, 10.0, 10.0];
    let gt = instances(&[1], &[1], vec![gt_box(1, 1, 1, g, false)]);
    let mut dets: Vec<CocoDetection> = (0..100)
        .map(|i| det(1, 1, [100.0 + i as f64 * 20.0, 0.0, 10.0, 10.0], 0.9))
        .collect();
    dets.push(det(1, 1, g, 0.9)); // 101st with an equal score: cut
    assert_eq!(evaluate(&gt, &dets)?.summary().ap, 0.0);
    if let Some(d) = dets.last_mut() {
        d.score = 0.91; // now first
    }
    assert!(close(evaluate(&gt, &dets)?.summary().ap, 1.0));
    Ok(())
}

#[test]
fn unknown_result_image_is_rejected() {
    let gt = instances(&[1], &[1], vec![]);
    let err = evaluate(&gt, &[det(1, 1, [0.0; 4], 0.1), det(7, 1, [0.0; 4], 0.1)])
        .map(|_| ())
        .map_err(|e| e.to_string());
    assert_eq!(
        err,
        Err(
            "results[1].image_id: image 7 is not in the ground truth (pycocotools: 'Results \
             do not correspond to current coco set')"
                .to_owned()
        )
    );
}

#[test]
fn gt_with_id_zero_is_never_a_true_positive() -> Result<()> {
    // pycocotools tests `dtm` (the matched GT id) for truth.
    let g = [0.0, 0.0, 10.0, 10.0];
    let gt = instances(&[1], &[1], vec![gt_box(0, 1, 1, g, false)]);
    let s = evaluate(&gt, &[det(1, 1, g, 0.9)])?.summary();
    assert_eq!(s.ap, 0.0);
    Ok(())
}

#[test]
fn summary_text_has_pycocotools_format() {
    let s = CocoSummary::from_array([
        0.5, 0.75, 0.0625, -1.0, 0.1875, 1.0, 0.2, 0.3, 0.4, -1.0, 0.5, 0.6,
    ]);
    let text = s.to_pycocotools_text();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 12);
    assert_eq!(
        lines[0],
        " Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = 0.500"
    );
    assert_eq!(
        lines[1],
        " Average Precision  (AP) @[ IoU=0.50      | area=   all | maxDets=100 ] = 0.750"
    );
    // Python rounds the exact binary value half to even: 0.0625 -> 0.062
    assert_eq!(
        lines[2],
        " Average Precision  (AP) @[ IoU=0.75      | area=   all | maxDets=100 ] = 0.062"
    );
    assert_eq!(
        lines[3],
        " Average Precision  (AP) @[ IoU=0.50:0.95 | area= small | maxDets=100 ] = -1.000"
    );
    assert_eq!(
        lines[4],
        " Average Precision  (AP) @[ IoU=0.50:0.95 | area=medium | maxDets=100 ] = 0.188"
    );
    assert_eq!(
        lines[6],
        " Average Recall     (AR) @[ IoU=0.50:0.95 | area=   all | maxDets=  1 ] = 0.200"
    );
    assert_eq!(
        lines[7],
        " Average Recall     (AR) @[ IoU=0.50:0.95 | area=   all | maxDets= 10 ] = 0.300"
    );
    assert_eq!(
        lines[11],
        " Average Recall     (AR) @[ IoU=0.50:0.95 | area= large | maxDets=100 ] = 0.600"
    );
    let json = s.to_json_string();
    assert!(json.starts_with(r#"{"AP":0.5,"AP50":0.75,"AP75":0.0625,"APs":-1.0,"#));
    assert!(json.ends_with(r#""ARl":0.6}"#));
    assert_eq!(s.get("APm"), Some(0.1875));
    assert_eq!(s.get("nope"), None);
}

#[test]
fn results_do_not_depend_on_thread_count() -> Result<()> {
    let mut anns = Vec::new();
    let mut dets = Vec::new();
    let mut x = 12345u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x % 10_000) as f64 / 10_000.0
    };
    for img in 1..=30 {
        for j in 0..5 {
            let b = [
                next() * 300.0,
                next() * 300.0,
                5.0 + next() * 150.0,
                5.0 + next() * 150.0,
            ];
            anns.push(gt_box(img * 10 + j, img, 1 + (j % 4), b, j == 4));
            let jitter = [b[0] + next() * 8.0, b[1] + next() * 8.0, b[2], b[3]];
            dets.push(det(
                img,
                1 + ((j + img) % 4),
                jitter,
                (next() * 10.0).round() / 10.0,
            ));
        }
    }
    let gt = instances(&(1..=30).collect::<Vec<_>>(), &[1, 2, 3, 4], anns);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::Report {
            message: e.to_string(),
        })?
        .install(|| evaluate(&gt, &dets))?;
    let four = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .map_err(|e| Error::Report {
            message: e.to_string(),
        })?
        .install(|| evaluate(&gt, &dets))?;
    let bits = |e: &CocoEval| {
        e.precision_array()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&four));
    assert_eq!(
        one.summary().to_array().map(f64::to_bits),
        four.summary().to_array().map(f64::to_bits)
    );
    assert!(one.summary().ap > 0.0);
    Ok(())
}

#[test]
fn pr_curve_is_category_mean() -> Result<()> {
    let g = [0.0, 0.0, 10.0, 10.0];
    let gt = instances(
        &[1, 2],
        &[1, 2],
        vec![gt_box(1, 1, 1, g, false), gt_box(2, 1, 2, g, false)],
    );
    // cat 1 perfect (precision 1), cat 2: FP first then TP (precision 0.5)
    let dets = vec![det(1, 1, g, 0.9), det(2, 2, g, 0.9), det(1, 2, g, 0.8)];
    let e = evaluate(&gt, &dets)?;
    let c = e.pr_curve_iou50();
    assert_eq!(c.iou_threshold, 0.5);
    assert_eq!(c.recall.len(), 101);
    assert!(c.precision.iter().all(|&p| close(p, 0.75)));
    Ok(())
}

/// pycocotools' accumulate loop over every detection, transcribed literally.
fn literal_curve(matched: &[u16], ignored: &[u16], bit: u16, npig: usize) -> ([f64; 101], f64) {
    let nd = matched.len();
    let (mut tp, mut fp) = (0.0f64, 0.0f64);
    let mut rc = Vec::new();
    let mut pr = Vec::new();
    for i in 0..nd {
        let tps = matched[i] & bit != 0 && ignored[i] & bit == 0;
        let fps = matched[i] & bit == 0 && ignored[i] & bit == 0;
        tp += f64::from(u8::from(tps));
        fp += f64::from(u8::from(fps));
        rc.push(tp / npig as f64);
        pr.push(tp / (fp + tp + f64::EPSILON));
    }
    let recall = if nd > 0 { rc[nd - 1] } else { 0.0 };
    for i in (1..nd).rev() {
        if pr[i] > pr[i - 1] {
            pr[i - 1] = pr[i];
        }
    }
    let mut q = [0.0; 101];
    for (r, thr) in recall_thresholds().into_iter().enumerate() {
        let pi = rc.partition_point(|&x| x < thr); // searchsorted side='left'
        if pi >= nd {
            break; // IndexError: the rest stays 0
        }
        q[r] = pr[pi];
    }
    (q, recall)
}

proptest::proptest! {
    #[test]
    fn true_positive_only_curve_equals_literal_loop(
        // Ignored at every threshold (1023: unmatched outside the area range) often, as in
        // real data, where the accumulation counts it apart.
        dets in proptest::collection::vec(
            (0u16..1024, proptest::prop_oneof![0u16..1024, proptest::strategy::Just(1023u16), proptest::strategy::Just(0u16)]),
            0..80,
        ),
        npig in 1usize..50,
    ) {
        let matched: Vec<u16> = dets.iter().map(|d| d.0).collect();
        let ignored: Vec<u16> = dets.iter().map(|d| d.1).collect();
        let order: Vec<u32> = (0..dets.len() as u32).collect();
        let mut q = [[0.0; 101]; 10];
        let mut recall = [0.0; 10];
        let (mut rc, mut pr) = (Default::default(), Default::default());
        interpolated_precisions(
            &order, &matched, &ignored, npig, &recall_thresholds(), (&mut rc, &mut pr),
            &mut q, &mut recall,
        );
        for t in 0..10 {
            let (want_q, want_rc) = literal_curve(&matched, &ignored, 1 << t, npig);
            proptest::prop_assert_eq!(recall[t].to_bits(), want_rc.to_bits());
            proptest::prop_assert_eq!(q[t].map(f64::to_bits), want_q.map(f64::to_bits));
        }
    }
}

proptest::proptest! {
    /// The id index finds exactly what a binary search finds: dense ids (the table), sparse
    /// ones (the search) and ids at the ends of `i64`.
    #[test]
    fn id_index_equals_binary_search(
        ids in proptest::collection::vec(
            proptest::prop_oneof![-50i64..3000, proptest::num::i64::ANY],
            0..300,
        ),
        queries in proptest::collection::vec(
            proptest::prop_oneof![-60i64..3100, proptest::num::i64::ANY],
            0..100,
        ),
        dense in proptest::bool::ANY,
    ) {
        let mut sorted: Vec<i64> = ids.iter().copied().filter(|id| !dense || (-50..3000).contains(id)).collect();
        if !dense && ids.len() % 3 == 0 {
            sorted.extend([i64::MIN, i64::MAX]);
        }
        sorted.sort_unstable();
        sorted.dedup();
        let index = IdIndex::new(sorted.clone());
        for q in queries.iter().chain(&sorted).chain(&[i64::MIN, i64::MAX, 0]) {
            proptest::prop_assert_eq!(index.get(*q), sorted.binary_search(q).ok(), "{}", q);
        }
    }
}

#[test]
fn id_index_uses_a_table_where_ids_are_dense() {
    assert!(!IdIndex::new((1..=2000).collect()).table.is_empty());
    assert!(IdIndex::new(vec![1, 1 << 40]).table.is_empty());
    assert_eq!(IdIndex::new(Vec::new()).get(0), None);
}
