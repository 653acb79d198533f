//! Randomised COCO data sets shared by the cross-checks against pycocotools and tidecv:
//! crowds, tied scores, empty images, images with only detections, categories with
//! detections but no GT, GT with no detections, tiny/medium/large boxes, an `area` field that
//! differs from `w·h`, shuffled file order and more than 100 detections on some images.

use ardet_eval::{CocoAnnotation, CocoCategory, CocoDetection, CocoImage, CocoInstances};
use ardet_tests::Rng;

/// A box of one of three size classes; coordinates rounded to 0.01 or left as raw doubles.
fn random_box(rng: &mut Rng, round: bool) -> [f64; 4] {
    let (lo, hi) = match rng.below(3) {
        0 => (1.0, 31.0),   // small (w·h < 32²)
        1 => (33.0, 95.0),  // medium
        _ => (98.0, 320.0), // large
    };
    let mut b = [
        rng.range(0.0, 600.0),
        rng.range(0.0, 400.0),
        rng.range(lo, hi),
        rng.range(lo, hi),
    ];
    if round {
        for v in &mut b {
            *v = (*v * 100.0).round() / 100.0;
        }
    }
    b
}

fn jittered(rng: &mut Rng, g: &[f64; 4], amount: f64) -> [f64; 4] {
    let (w, h) = (g[2], g[3]);
    [
        g[0] + rng.range(-amount, amount) * w,
        g[1] + rng.range(-amount, amount) * h,
        (w * (1.0 + rng.range(-amount, amount))).max(0.0),
        (h * (1.0 + rng.range(-amount, amount))).max(0.0),
    ]
}

fn score(rng: &mut Rng, tied: bool) -> f64 {
    if tied {
        // few distinct values: many exact ties
        rng.below(5) as f64 / 4.0 * 0.9 + 0.05
    } else {
        rng.unit()
    }
}

/// One randomised data set.
pub fn dataset(seed: u64) -> (CocoInstances, Vec<CocoDetection>) {
    let mut rng = Rng(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0xA5A5);
    let round = seed % 2 == 0;
    let tied = seed % 3 != 1;
    let n_images = 5 + rng.below(36);
    let mut image_ids: Vec<i64> = Vec::new();
    let mut next_id = 1 + rng.below(50) as i64;
    for _ in 0..n_images {
        image_ids.push(next_id);
        next_id += 1 + rng.below(7) as i64;
    }
    // Non-contiguous category ids; the last has detections but no GT, the one before it has
    // GT but no detections.
    let n_cats = 3 + rng.below(5);
    let mut cat_ids: Vec<i64> = Vec::new();
    let mut c = 1 + rng.below(3) as i64;
    for _ in 0..n_cats {
        cat_ids.push(c);
        c += 1 + rng.below(9) as i64;
    }
    let dets_only_cat = cat_ids[n_cats - 1];
    let gt_only_cat = cat_ids[n_cats - 2];
    let gt_cats = &cat_ids[..n_cats - 1];

    let mut annotations = Vec::new();
    let mut dets = Vec::new();
    let mut ann_id = 1 + rng.below(1000) as i64;
    for (i, &img) in image_ids.iter().enumerate() {
        let kind = rng.below(10);
        if kind == 0 {
            continue; // empty image
        }
        let only_dets = kind == 1;
        let crowded = seed % 4 == 0 && i % 5 == 2; // > 100 detections on this image
        let n_gt = if only_dets { 0 } else { rng.below(14) };
        for _ in 0..n_gt {
            let cat = gt_cats[rng.below(gt_cats.len())];
            let crowd = rng.chance(0.12);
            let mut bbox = random_box(&mut rng, round);
            if crowd {
                bbox[2] *= 2.0;
                bbox[3] *= 2.0;
            }
            // area field: usually w·h, sometimes a "segmentation" area below it
            let mut area = bbox[2] * bbox[3];
            if rng.chance(0.25) {
                area *= rng.range(0.4, 1.0);
            }
            annotations.push(CocoAnnotation {
                id: ann_id,
                image_id: img,
                category_id: cat,
                bbox,
                area,
                iscrowd: crowd,
            });
            ann_id += 1 + rng.below(3) as i64;
            if cat == gt_only_cat {
                continue;
            }
            // detections of this GT: none, one, or a few duplicates
            let copies = [0, 1, 1, 1, 2, 3][rng.below(6)] * if crowd { 2 } else { 1 };
            for _ in 0..copies {
                let amount = [0.02, 0.08, 0.2, 0.4][rng.below(4)];
                dets.push(CocoDetection {
                    image_id: img,
                    category_id: cat,
                    bbox: jittered(&mut rng, &bbox, amount),
                    score: score(&mut rng, tied),
                });
            }
        }
        let n_fp = if crowded { 150 } else { rng.below(8) };
        for _ in 0..n_fp {
            let mut cat = cat_ids[rng.below(n_cats)];
            if cat == gt_only_cat {
                cat = dets_only_cat;
            }
            dets.push(CocoDetection {
                image_id: img,
                category_id: if crowded { gt_cats[0] } else { cat },
                bbox: random_box(&mut rng, round),
                score: score(&mut rng, tied),
            });
        }
    }
    if dets.is_empty() {
        // pycocotools cannot load an empty result list
        dets.push(CocoDetection {
            image_id: image_ids[0],
            category_id: dets_only_cat,
            bbox: [1.0, 2.0, 3.0, 4.0],
            score: 0.5,
        });
    }
    // file order matters for ties: shuffle everything
    rng.shuffle(&mut annotations);
    rng.shuffle(&mut dets);
    let mut images: Vec<CocoImage> = image_ids
        .iter()
        .map(|&id| CocoImage {
            id,
            width: Some(640),
            height: Some(480),
            file_name: Some(format!("{id:06}.png")),
        })
        .collect();
    rng.shuffle(&mut images);
    let categories = cat_ids
        .iter()
        .map(|&id| CocoCategory {
            id,
            name: format!("cat{id}"),
            supercategory: None,
        })
        .collect();
    (
        CocoInstances {
            images,
            annotations,
            categories,
        },
        dets,
    )
}
