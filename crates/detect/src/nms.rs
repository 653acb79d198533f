//! Score threshold, greedy non-maximum suppression and top-K.

use crate::decode::Candidate;
use crate::error::{Error, Result};

/// Greedy non-maximum suppression settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nms {
    /// A candidate is suppressed when its IoU with a kept, higher-scored box exceeds this.
    pub iou_threshold: f32,
    /// `true`: boxes of different classes suppress each other; `false`: only same-class boxes.
    pub class_agnostic: bool,
}

/// What happens between the decoder and the detector's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Postprocess {
    /// Candidates with score `≤` this are dropped before NMS.
    pub score_threshold: f32,
    /// `None`: no suppression (the model already ran NMS, as TF-OD-API SSD exports do).
    pub nms: Option<Nms>,
    /// At most this many detections per frame, highest score first (the paper keeps 10).
    pub top_k: usize,
}

/// The paper's detector keeps the 10 highest-scored detections per frame.
pub const PAPER_TOP_K: usize = 10;

impl Postprocess {
    /// Rejects a threshold outside `[0, 1]` (or NaN) and an IoU threshold outside `[0, 1]`.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.score_threshold) {
            return Err(Error::InvalidConfig {
                field: "postprocess.score_threshold".into(),
                reason: format!("must lie in [0, 1], got {}", self.score_threshold),
            });
        }
        if let Some(nms) = &self.nms
            && !(0.0..=1.0).contains(&nms.iou_threshold)
        {
            return Err(Error::InvalidConfig {
                field: "postprocess.nms.iou_threshold".into(),
                reason: format!("must lie in [0, 1], got {}", nms.iou_threshold),
            });
        }
        Ok(())
    }
}

/// Greedy NMS over `candidates` (reordered in place: sorted by descending score, ties broken
/// by box and label so the result does not depend on decoder order), appending at most `top_k` survivors to
/// `keep` in descending score order. With `nms = None` only the sort and top-K apply.
pub fn suppress(
    candidates: &mut [Candidate],
    nms: Option<&Nms>,
    top_k: usize,
    keep: &mut Vec<Candidate>,
) {
    candidates.sort_unstable_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(a.x0.total_cmp(&b.x0))
            .then(a.y0.total_cmp(&b.y0))
            .then(a.x1.total_cmp(&b.x1))
            .then(a.y1.total_cmp(&b.y1))
            .then(a.label.index().cmp(&b.label.index()))
    });
    let start = keep.len();
    for c in candidates.iter() {
        if keep.len() - start >= top_k {
            break;
        }
        let suppressed = nms.is_some_and(|nms| {
            keep[start..]
                .iter()
                .any(|k| (nms.class_agnostic || k.label == c.label) && k.iou(c) > nms.iou_threshold)
        });
        if !suppressed {
            keep.push(*c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::OutputLayout;
    use ardet_core::Category;
    use proptest::prelude::*;

    fn cand(x0: f32, y0: f32, x1: f32, y1: f32, class: usize, score: f32) -> Candidate {
        Candidate {
            x0,
            y0,
            x1,
            y1,
            label: Category::from_index(class).unwrap(),
            score,
        }
    }

    #[test]
    fn iou_by_hand() {
        let a = cand(0.0, 0.0, 8.0, 6.0, 0, 1.0);
        let b = cand(1.0, 0.0, 9.0, 6.0, 0, 1.0);
        // Intersection 7·6 = 42, union 48 + 48 − 42 = 54.
        assert_eq!(a.iou(&b), 42.0 / 54.0);
        assert_eq!(a.iou(&cand(20.0, 20.0, 21.0, 21.0, 0, 1.0)), 0.0);
        assert_eq!(
            cand(1.0, 1.0, 1.0, 1.0, 0, 1.0).iou(&cand(1.0, 1.0, 1.0, 1.0, 0, 1.0)),
            0.0
        );
    }

    #[test]
    fn class_aware_and_agnostic_suppression() {
        let base = [
            cand(0.0, 0.0, 10.0, 10.0, 56, 0.6),
            cand(1.0, 0.0, 11.0, 10.0, 57, 0.8), // IoU 90/110 = 0.82 with the first
            cand(0.0, 1.0, 10.0, 11.0, 56, 0.7), // IoU 0.82 with the first, 0.68 with the second
        ];
        let nms = |agnostic| Nms {
            iou_threshold: 0.5,
            class_agnostic: agnostic,
        };
        let mut keep = Vec::new();
        suppress(&mut base.clone(), Some(&nms(false)), 10, &mut keep);
        // Sorted by score: 57 (0.8) kept, 56 (0.7) kept (other class), 56 (0.6) suppressed by 0.7.
        assert_eq!(
            keep.iter().map(|c| c.score).collect::<Vec<_>>(),
            vec![0.8, 0.7]
        );
        keep.clear();
        suppress(&mut base.clone(), Some(&nms(true)), 10, &mut keep);
        assert_eq!(keep.iter().map(|c| c.score).collect::<Vec<_>>(), vec![0.8]);
        keep.clear();
        suppress(&mut base.clone(), None, 2, &mut keep);
        assert_eq!(
            keep.iter().map(|c| c.score).collect::<Vec<_>>(),
            vec![0.8, 0.7]
        );
    }

    #[test]
    fn ties_do_not_depend_on_input_order() {
        let a = cand(0.0, 0.0, 10.0, 10.0, 1, 0.5);
        let b = cand(2.0, 0.0, 12.0, 10.0, 1, 0.5);
        let nms = Nms {
            iou_threshold: 0.5,
            class_agnostic: false,
        };
        let (mut k1, mut k2) = (Vec::new(), Vec::new());
        suppress(&mut [a, b], Some(&nms), 10, &mut k1);
        suppress(&mut [b, a], Some(&nms), 10, &mut k2);
        assert_eq!(k1, k2);
        assert_eq!(k1, vec![a]);
    }

    #[test]
    fn defaults_and_validation() {
        let y = Postprocess::for_layout(&OutputLayout::YOLOX);
        assert_eq!((y.score_threshold, y.top_k), (0.1, PAPER_TOP_K));
        assert_eq!(
            y.nms,
            Some(Nms {
                iou_threshold: 0.45,
                class_agnostic: true
            })
        );
        let u = Postprocess::for_layout(&OutputLayout::Ultralytics);
        assert_eq!(
            u.nms,
            Some(Nms {
                iou_threshold: 0.7,
                class_agnostic: false
            })
        );
        assert_eq!(Postprocess::for_layout(&OutputLayout::TfSsd).nms, None);
        let bad = Postprocess {
            score_threshold: f32::NAN,
            ..u
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("score_threshold")
        );
        let bad = Postprocess {
            nms: Some(Nms {
                iou_threshold: 1.5,
                class_agnostic: false,
            }),
            ..u
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("iou_threshold")
        );
    }

    fn candidates() -> impl Strategy<Value = Vec<Candidate>> {
        prop::collection::vec(
            (
                0.0f32..50.0,
                0.0f32..50.0,
                1.0f32..30.0,
                1.0f32..30.0,
                0usize..3,
                0.0f32..1.0,
            ),
            0..40,
        )
        .prop_map(|v| {
            v.into_iter()
                .map(|(x, y, w, h, c, s)| cand(x, y, x + w, y + h, c, s))
                .collect()
        })
    }

    proptest! {
        #[test]
        fn kept_boxes_are_sorted_bounded_and_do_not_overlap(
            mut cands in candidates(),
            iou in 0.1f32..0.9,
            agnostic: bool,
            top_k in 0usize..15,
        ) {
            let original = cands.clone();
            let nms = Nms { iou_threshold: iou, class_agnostic: agnostic };
            let mut keep = Vec::new();
            suppress(&mut cands, Some(&nms), top_k, &mut keep);
            prop_assert!(keep.len() <= top_k.min(original.len()));
            for w in keep.windows(2) {
                prop_assert!(w[0].score >= w[1].score);
            }
            for (i, a) in keep.iter().enumerate() {
                prop_assert!(original.contains(a));
                for b in &keep[i + 1..] {
                    if agnostic || a.label == b.label {
                        prop_assert!(a.iou(b) <= iou);
                    }
                }
            }
            // Greedy NMS always keeps the best candidate.
            if top_k > 0 && !original.is_empty() {
                let best = original.iter().map(|c| c.score).fold(f32::NEG_INFINITY, f32::max);
                prop_assert_eq!(keep[0].score, best);
            }
        }
    }
}
