//! A simulated SSD MobileNet: turns the ground truth of one view into detections with the
//! failure modes the paper's modules fix (spec §6.9; paper §1, §3, §4 Results).
//!
//! | failure mode | module that fixes it | parameters |
//! |---|---|---|
//! | misses and label confusion growing with the roll of the image content | orientation correction (§3.1) | [`RollParams`] |
//! | small, occluded and truncated objects mostly missed (SSD MobileNet's size curve) | none (the paper's APs/ARs stay near 0) | [`RecallParams`] |
//! | size-implausible false positives, out-of-place categories included | scale-based filtering (§3.2) | [`FalsePositiveParams`] |
//! | confusion that depends on the viewpoint, consistent for one object and side | online semantic map (§3.3) | [`ViewParams`], [`ConfusionParams`], [`ConfuserEntry`] |
//! | box jitter | none | [`BoxParams`] |
//! | SSD-like scores, a threshold, the top 10 | fusion (§3.4) works on them | [`ScoreParams`] |
//!
//! # Model, per frame
//!
//! Let `σ(θ)` be the roll severity of the image content ([`RollParams`]; `θ = image_roll_rad`:
//! the device roll in the original view, ≈ the residual noise in the upright view).
//! 1. **True positives.** Each visible instance is detected with probability
//!    `p_detect = base · f_size · f_occlusion · f_truncation · (1 − σ·(1 − recall_factor))`
//!    ([`RecallParams`]). A detected instance's label is the confuser of its current side when
//!    that side is confusing ([`SimDetector::side_confuser`]; taken with probability
//!    `view.consistency`), else, with probability `σ·roll.confusion_prob`, a label drawn from its
//!    confusers and `roll.confusion_labels`, else its true category. Its box is the ground-truth
//!    box with Gaussian edge jitter; its score is `sigmoid(μ + s·z)` ([`ScoreParams`]). A
//!    confused detection may be accompanied by a weaker detection with the true label on the
//!    same box ([`ConfusionParams`]: SSD's NMS is per class).
//! 2. **Anchored false positives** inside or around visible objects' boxes, and **background
//!    false positives** on the walls and floor ([`FalsePositiveParams`]); both rates grow with
//!    `σ`. Most carry a label whose real-world size cannot match the box (a "cup" spanning a bed,
//!    a "bed" the size of a mug, an "elephant" the size of a picture frame), so the scale
//!    filter's `D_w, D_h` (Eq. 1) falls outside the category's range and Eq. 2 gives
//!    `p_scale = 0.5`; the rest are plausible mislocalised boxes that only the map can down-weight.
//! 3. Scores below `score.min_score` are dropped; the `score.max_detections` (10) highest
//!    remain, in descending score (ties: label, then box coordinates).
//!
//! # Determinism
//!
//! Every random draw comes from a counter-based SplitMix64 stream keyed by
//! `(session_seed, frame_index, object_id, purpose)` (the per-side confusion by
//! `(session_seed, side, object_id)`, with no frame), so an object's detection never depends on
//! call order, threads, or which other objects are in view. Only the final top-k cut couples
//! objects, as in a real detector. [`SimDetector::detect`] allocates nothing after `out` has
//! grown to its working size.
//!
//! # Where the paper is silent (choices made here)
//!
//! - The detector sees no pixels: it perceives [`GtInstance`]s of the view it is run on
//!   (original or upright), so it is exactly as good as its parameters say, and the stage
//!   crates are tested against known failure rates.
//! - Box size uses `√area_px` (visible pixels), the quantity COCO's area ranges use.
//! - The metric size of an anchored false positive is estimated from the anchor's true extent
//!   (`max(extent_m) / max(box side px)` metres per pixel) because the frame input carries no
//!   intrinsics; background boxes choose their label by pixel size alone (at indoor distances a
//!   box of 6–20 % of the image height spans ≈ 0.1–1 m, far below a car or an elephant; one of
//!   50–100 % spans metres, far above a cup).
//! - The label pools mix in-data-set categories (a "bed" the size of a mug, a "book" spanning a
//!   couch) with out-of-place ones (a "car", an "elephant"). COCO evaluation skips categories
//!   without ground truth, so out-of-place labels only take top-10 slots; the in-set ones are
//!   what makes the scale filter's AP gain measurable, as in the paper's Table 2.
//! - Invalid input never panics: an instance with a non-finite or inverted box, or a non-finite
//!   area or visible fraction, is ignored; a non-finite roll counts as full severity (`σ = 1`);
//!   an image with a zero side yields no detections.
//! - `out` is cleared first, so a buffer can be reused across frames.
//!
//! # Calibration (issue 4 item 7)
//!
//! Target: the raw configuration (SSD row: original views, no stage) on the default data set
//! lands near the paper's SSD row, AP ≈ 8.0 and AR10 ≈ 24.0 (COCO, %); the OC+SSD row
//! (upright views: AP 10.7, AR10 30.0) is the check of the roll parameters.
//!
//! Tool: `cargo run --release -p ardet-synth --example calibrate_sim_detector -- [--seeds 1,2]
//! [--set KEY=VALUE]... [--grid KEY=V1,V2,...]...`. It generates the default data set's 12 rooms
//! (`generate::generate_dataset`, default `SynthConfig`) for each **calibration** data-set seed
//! (1 and 2; it refuses 0, the reporting seed of `ardet synth` / the ablation), runs this
//! detector on every original view (roll = the true device roll) and every upright view (roll =
//! the residual of the noisy-gravity estimate), scores both with `ardet-eval`'s
//! pycocotools-identical evaluator, and prints AP/AR10 (and the other summary numbers, and the
//! mean scores of true and false positives) for each grid point, then the point nearest the
//! target (squared relative error of AP and AR10) among those where true positives score higher
//! than false positives on average.
//!
//! Procedure followed (calibration seeds 1 and 2: 24 rooms, 2,255 frames, 13,456 original-view
//! instances, 61 % of the frames rolled by more than 45°, as the trajectory generator holds the
//! phone in portrait 40 % and flipped landscape 10 % of the time):
//! 1. The shape parameters were set from the paper's ratios, with `--set`/`--grid` sweeps:
//!    `boxes.jitter_frac = 0.065` gives AP75/AP50 ≈ 0.6 (paper 0.72; 0.09 gives 0.36, the ratio
//!    falls steeply); the roll penalty (`roll.*`) was lowered until OC+SSD / SSD ≈ 1.2 in AR10
//!    (paper 1.25) — with 61 % of the frames rolled, the paper's modest OC gain bounds the
//!    per-frame penalty at 90° to ≈ 15 % recall, 12 % confusion, +25 % jitter;
//!    `recall.size_half_px = 30` and `size_exponent = 4` keep APs/ARs low (paper 0.3/0.1) while
//!    medium and large objects are found; the false-positive load (`object_prob = 1`,
//!    `background_per_frame = 3`, wide FP scores `fp_logit_std = 2`) is what brings the
//!    precision down to the paper's AP/AR10 ≈ 1/3 — the data set has ≈ 6 instances a frame
//!    against the paper's 1.7, so the top 10 leaves less room for false positives.
//! 2. The final grid on the two most influential parameters, `recall.base` (moves AR10 and AP
//!    together) × `score.fp_logit_mean` (moves AP at nearly constant AR10):
//!    `--grid recall.base=0.9,0.95,1.0 --grid score.fp_logit_mean=0.9,1.1,1.3`:
//!
//! | `recall.base` | `fp_logit_mean` 0.9 | 1.1 | 1.3 |
//! |---|---|---|---|
//! | 0.90 | AP 7.76, AR10 20.77 | 7.36, 20.33 | 6.92, 19.79 |
//! | 0.95 | 8.26, 21.71 | 7.83, 21.26 | 7.36, 20.66 |
//! | 1.00 | 8.90, 22.86 | **8.43, 22.36** | 7.91, 21.71 |
//!
//! Chosen: `recall.base = 1.0`, `score.fp_logit_mean = 1.1` (the shipped values). On the
//! calibration seeds: SSD (original) AP 8.43, AP50 14.58, AP75 9.12, APs 3.81, APm 11.61,
//! APl 12.49, AR10 22.36; OC+SSD (upright) AP 11.44, AR10 27.23. True positives score 0.829 on
//! average, false positives 0.791.
//!
//! Limits, stated plainly: AR10 stays ≈ 1.6 points under the paper's 24 at any AP near 8 — even
//! `recall.base = 1` leaves it at 22–23, because the paper's AR10 (24) exceeds its own ARs, ARm
//! and ARl (0.1, 6.3, 17.6), which this data set's mix of sizes cannot reproduce together; APs
//! and ARs (3.8, 6.5) are above the paper's; and the TP/FP score gap is small (the top-10 cut
//! keeps only the strongest false positives). The figures move when the world generator
//! changes: rerun the tool and update the table and the shipped values together.

//! # Example
//!
//! ```
//! use ardet_core::{BBox, Category};
//! use ardet_session::GtInstance;
//! use ardet_synth::sim_detector::{SimDetector, SimDetectorParams, SimFrameInput};
//!
//! let chair = GtInstance {
//!     object_id: 3,
//!     category: Category::from_name("chair")?,
//!     bbox: BBox::new(200.0, 150.0, 380.0, 420.0)?,
//!     area_px: 30_000.0,
//!     visible_fraction: 1.0,
//!     truncated: false,
//!     view_azimuth_rad: 0.4,
//!     distance_m: 2.0,
//!     extent_m: [0.5, 0.5, 0.9],
//! };
//! let mut detector = SimDetector::new(SimDetectorParams::default())?;
//! let input = SimFrameInput {
//!     session_seed: 42,
//!     frame_index: 0,
//!     image_roll_rad: 0.0,
//!     width: 640,
//!     height: 480,
//!     instances: &[chair],
//! };
//! let mut detections = Vec::new();
//! detector.detect(&input, &mut detections);
//! assert!(detections.len() <= 10);
//! assert!(detections.iter().all(|d| d.p_l > 0.0 && d.p_l <= 1.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod params;
mod rng;
mod session;
#[cfg(test)]
mod tests;

use std::cmp::Ordering;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use ardet_core::{BBox, Category, Detection};

use ardet_session::GtInstance;
use rng::{Purpose, Stream, background_subject, object_subject};

pub use error::SimDetectorError;
pub use params::{
    BoxParams, ConfuserEntry, ConfusionParams, FalsePositiveParams, RecallParams, RollParams,
    SHIPPED_TOML, ScoreParams, SimDetectorParams, ViewParams,
};
pub use session::{SessionSimDetector, record_session, record_view};

/// What the simulated detector perceives in one frame.
#[derive(Debug, Clone, Copy)]
pub struct SimFrameInput<'a> {
    /// The session's seed (the same for every frame of a session).
    pub session_seed: u64,
    /// The frame's index in its session.
    pub frame_index: u64,
    /// Roll of the image content the detector sees, radians: the device roll for the original
    /// view, ≈ the residual gravity noise for the upright view.
    pub image_roll_rad: f64,
    /// Width of the detector's view, pixels.
    pub width: u32,
    /// Height of the detector's view, pixels.
    pub height: u32,
    /// Ground truth of this view (boxes in its pixel frame).
    pub instances: &'a [GtInstance],
}

/// The simulated detector. Cheap to clone; holds its parameters and the resolved confusion
/// table, and no per-frame state.
#[derive(Debug, Clone)]
pub struct SimDetector {
    params: SimDetectorParams,
    /// Confusers by category index (`Category::index()`), resolved once.
    confusers: Vec<Vec<Category>>,
}

impl SimDetector {
    /// A detector with validated parameters.
    pub fn new(params: SimDetectorParams) -> Result<Self, SimDetectorError> {
        params.validate()?;
        let mut confusers = vec![Vec::new(); Category::COUNT];
        for entry in &params.confusers {
            if let Some(slot) = confusers.get_mut(entry.category.index()) {
                slot.clone_from(&entry.into);
            }
        }
        Ok(SimDetector { params, confusers })
    }

    /// The parameters.
    pub fn params(&self) -> &SimDetectorParams {
        &self.params
    }

    /// The roll severity `σ(θ) ∈ [0, 1]` of image content rolled by `image_roll_rad`
    /// ([`RollParams`]): 0 up to `tolerance_deg`, 1 at 90°, `severity_at_180` at 180°,
    /// piecewise linear in `|θ|` between; non-finite → 1.
    pub fn roll_severity(&self, image_roll_rad: f64) -> f64 {
        if !image_roll_rad.is_finite() {
            return 1.0;
        }
        let mut theta = image_roll_rad.rem_euclid(TAU);
        if theta > PI {
            theta = TAU - theta;
        }
        let tolerance = self.params.roll.tolerance_deg.to_radians();
        if theta <= tolerance {
            0.0
        } else if theta <= FRAC_PI_2 {
            (theta - tolerance) / (FRAC_PI_2 - tolerance)
        } else {
            1.0 + (self.params.roll.severity_at_180 - 1.0) * (theta - FRAC_PI_2) / FRAC_PI_2
        }
    }

    /// Detection quality `q = f_size · f_occlusion · f_truncation ∈ [0, 1]` of an instance
    /// ([`RecallParams`]): `p_detect = base · q · f_roll`.
    pub fn quality(&self, instance: &GtInstance) -> f64 {
        let r = &self.params.recall;
        let s = instance.area_px.max(0.0).sqrt();
        let sk = s.powf(r.size_exponent);
        let f_size = if sk.is_finite() {
            let s50k = r.size_half_px.powf(r.size_exponent);
            sk / (sk + s50k)
        } else {
            1.0 // √area beyond f64's power range: as large as it gets
        };
        let f_occlusion = instance
            .visible_fraction
            .clamp(0.0, 1.0)
            .powf(r.occlusion_exponent);
        let f_truncation = if instance.truncated {
            r.truncated_factor
        } else {
            1.0
        };
        (f_size * f_occlusion * f_truncation).clamp(0.0, 1.0)
    }

    /// Probability that `instance` is detected at roll severity `severity`:
    /// `base · q · (1 − σ·(1 − recall_factor))`.
    pub fn detection_probability(&self, instance: &GtInstance, severity: f64) -> f64 {
        let f_roll = 1.0 - severity.clamp(0.0, 1.0) * (1.0 - self.params.roll.recall_factor);
        (self.params.recall.base * self.quality(instance) * f_roll).clamp(0.0, 1.0)
    }

    /// The label object `object_id` (true `category`) is mistaken for when seen from azimuth
    /// `view_azimuth_rad` (in the object's frame), if that side is confusing; `None` otherwise.
    /// A pure function of `(session_seed, object_id, side)`: the same object from the same side
    /// always gets the same answer ([`ViewParams`]).
    pub fn side_confuser(
        &self,
        session_seed: u64,
        object_id: u32,
        category: Category,
        view_azimuth_rad: f64,
    ) -> Option<Category> {
        let list = self.confusers.get(category.index())?;
        if list.is_empty() || !view_azimuth_rad.is_finite() {
            return None;
        }
        let subject = object_subject(object_id);
        let sectors = u64::from(self.params.view.sectors);
        let offset =
            Stream::new(session_seed, rng::NO_FRAME, subject, Purpose::SectorOffset).uniform();
        let in_sectors = view_azimuth_rad.rem_euclid(TAU) / TAU * sectors as f64 + offset;
        let side = (in_sectors.floor() as u64) % sectors;
        let mut s = Stream::new(session_seed, side, subject, Purpose::Side);
        if s.uniform() >= self.params.view.confusion_prob {
            return None;
        }
        list.get(s.index(list.len())).copied()
    }

    /// Detects the objects of one frame: clears `out`, then fills it with at most
    /// `score.max_detections` detections in descending score, boxes inside the image,
    /// `p_l ∈ [score.min_score, 1]`.
    pub fn detect(&mut self, input: &SimFrameInput<'_>, out: &mut Vec<Detection>) {
        out.clear();
        if input.width == 0 || input.height == 0 {
            return;
        }
        let image = (f64::from(input.width), f64::from(input.height));
        let severity = self.roll_severity(input.image_roll_rad);
        for instance in input.instances {
            if !usable(instance) {
                continue;
            }
            self.true_positive(input, instance, severity, image, out);
            self.anchored_false_positive(input, instance, severity, image, out);
        }
        self.background_false_positives(input, severity, image, out);

        let min_score = self.params.score.min_score;
        out.retain(|d| d.p_l >= min_score);
        out.sort_unstable_by(descending_score);
        out.truncate(self.params.score.max_detections as usize);
    }

    /// Step 1 of the model: the instance's own detection (and its true-label companion).
    fn true_positive(
        &self,
        input: &SimFrameInput<'_>,
        instance: &GtInstance,
        severity: f64,
        image: (f64, f64),
        out: &mut Vec<Detection>,
    ) {
        let p = &self.params;
        let subject = object_subject(instance.object_id);
        let key = |purpose| Stream::new(input.session_seed, input.frame_index, subject, purpose);

        if key(Purpose::Detect).uniform() >= self.detection_probability(instance, severity) {
            return;
        }

        let mut label_rng = key(Purpose::Label);
        let (u_side, u_roll, pick, u_companion) = (
            label_rng.uniform(),
            label_rng.uniform(),
            label_rng.next_u64(),
            label_rng.uniform(),
        );
        let truth = instance.category;
        let side = self.side_confuser(
            input.session_seed,
            instance.object_id,
            truth,
            instance.view_azimuth_rad,
        );
        let label = match side {
            Some(confuser) if u_side < p.view.consistency => confuser,
            _ if u_roll < severity * p.roll.confusion_prob => self.roll_confuser(truth, pick),
            _ => truth,
        };
        let confused = label != truth;

        let mut jitter = key(Purpose::Jitter);
        let gain = 1.0 + severity * p.roll.jitter_gain;
        let b = &instance.bbox;
        let sx = p.boxes.jitter_frac * b.width() * gain;
        let sy = p.boxes.jitter_frac * b.height() * gain;
        let Some(bbox) = finished_box(
            b.x0 + sx * jitter.normal(),
            b.y0 + sy * jitter.normal(),
            b.x1 + sx * jitter.normal(),
            b.y1 + sy * jitter.normal(),
            image,
            1.0,
        ) else {
            return;
        };

        let mut score = key(Purpose::Score);
        let s = &p.score;
        let mu = s.tp_logit_mean + s.tp_quality_gain * (self.quality(instance) - 1.0)
            - severity * p.roll.logit_penalty;
        let offset = if confused {
            p.confusion.logit_offset
        } else {
            0.0
        };
        out.push(Detection {
            bbox,
            label,
            p_l: sigmoid(mu + offset + s.tp_logit_std * score.normal()),
        });
        if confused && u_companion < p.confusion.true_label_prob {
            out.push(Detection {
                bbox,
                label: truth,
                p_l: sigmoid(
                    mu + p.confusion.true_label_logit_offset + s.tp_logit_std * score.normal(),
                ),
            });
        }
    }

    /// A rolled view's wrong label: uniform over the category's confusers followed by
    /// `roll.confusion_labels` (the true category when the pick lands on it).
    fn roll_confuser(&self, truth: Category, pick: u64) -> Category {
        let own: &[Category] = self.confusers.get(truth.index()).map_or(&[], |v| v);
        let extra = &self.params.roll.confusion_labels;
        let n = (own.len() + extra.len()) as u64;
        if n == 0 {
            return truth;
        }
        let i = (pick % n) as usize;
        match own.get(i) {
            Some(c) => *c,
            None => extra.get(i - own.len()).copied().unwrap_or(truth),
        }
    }

    /// Step 2a: a false positive anchored to `instance`'s box ([`FalsePositiveParams`]).
    fn anchored_false_positive(
        &self,
        input: &SimFrameInput<'_>,
        instance: &GtInstance,
        severity: f64,
        image: (f64, f64),
        out: &mut Vec<Detection>,
    ) {
        let f = &self.params.false_positives;
        let mut r = Stream::new(
            input.session_seed,
            input.frame_index,
            object_subject(instance.object_id),
            Purpose::AnchoredFalsePositive,
        );
        let rate = (f.object_prob * (1.0 + severity * self.params.roll.fp_gain)).min(1.0);
        if r.uniform() >= rate {
            return;
        }
        let b = &instance.bbox;
        let (bw, bh) = (b.width(), b.height());
        let (cx, cy) = (0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1));
        let (bbox, label) = if r.uniform() < f.implausible_fraction {
            let cover = r.range(f.cover_min, f.cover_max);
            let aspect = (0.25 * r.normal()).exp();
            let (w, h) = (cover * bw * aspect, cover * bh / aspect);
            let x = cx + r.range(-0.5, 0.5) * (bw - w).abs();
            let y = cy + r.range(-0.5, 0.5) * (bh - h).abs();
            let Some(bbox) = finished_box(
                x - 0.5 * w,
                y - 0.5 * h,
                x + 0.5 * w,
                y + 0.5 * h,
                image,
                f.min_box_px,
            ) else {
                return;
            };
            let extent_m = instance.extent_m.iter().copied().fold(0.0, f64::max);
            let side_px = bw.max(bh);
            if !(extent_m.is_finite() && extent_m > 0.0 && side_px > 0.0) {
                return;
            }
            let size_m = bbox.width().max(bbox.height()) * extent_m / side_px;
            let pool = if size_m >= f.size_split_m {
                &f.small_labels
            } else {
                &f.large_labels
            };
            let Some(label) = pool.get(r.index(pool.len())).copied() else {
                return;
            };
            (bbox, label)
        } else {
            let angle = r.range(0.0, TAU);
            let scale = (0.3 * r.normal()).exp();
            let x = cx + angle.cos() * f.mislocalised_shift * bw;
            let y = cy + angle.sin() * f.mislocalised_shift * bh;
            let (w, h) = (scale * bw, scale * bh);
            let Some(bbox) = finished_box(
                x - 0.5 * w,
                y - 0.5 * h,
                x + 0.5 * w,
                y + 0.5 * h,
                image,
                f.min_box_px,
            ) else {
                return;
            };
            let own = instance.category;
            let confusers: &[Category] = self.confusers.get(own.index()).map_or(&[], |v| v);
            let keep = r.uniform() < f.mislocalised_own_label_prob;
            let pick = r.index(confusers.len());
            let label = if keep {
                own
            } else {
                confusers.get(pick).copied().unwrap_or(own)
            };
            (bbox, label)
        };
        let s = &self.params.score;
        out.push(Detection {
            bbox,
            label,
            p_l: sigmoid(s.fp_logit_mean + s.fp_logit_std * r.normal()),
        });
    }

    /// Step 2b: false positives on the walls and floor ([`FalsePositiveParams`]).
    fn background_false_positives(
        &self,
        input: &SimFrameInput<'_>,
        severity: f64,
        image: (f64, f64),
        out: &mut Vec<Detection>,
    ) {
        let f = &self.params.false_positives;
        let (width, height) = image;
        let mean = f.background_per_frame * (1.0 + severity * self.params.roll.fp_gain);
        let count = Stream::new(
            input.session_seed,
            input.frame_index,
            0,
            Purpose::BackgroundCount,
        )
        .poisson(mean, f.background_max);
        for slot in 0..count {
            let mut r = Stream::new(
                input.session_seed,
                input.frame_index,
                background_subject(slot),
                Purpose::BackgroundFalsePositive,
            );
            let (w, h, pool) = if r.uniform() < f.background_huge_fraction {
                (
                    r.range(0.5, 1.0) * width,
                    r.range(0.5, 1.0) * height,
                    &f.small_labels,
                )
            } else {
                let h = r.range(f.background_min_frac, f.background_max_frac) * height;
                (
                    (h * (0.35 * r.normal()).exp()).min(width),
                    h,
                    &f.large_labels,
                )
            };
            let x0 = r.range(0.0, width - w);
            let y0 = r.range(0.0, height - h);
            let Some(bbox) = finished_box(x0, y0, x0 + w, y0 + h, image, f.min_box_px) else {
                continue;
            };
            let Some(label) = pool.get(r.index(pool.len())).copied() else {
                continue;
            };
            let s = &self.params.score;
            out.push(Detection {
                bbox,
                label,
                p_l: sigmoid(s.fp_logit_mean + s.fp_logit_std * r.normal()),
            });
        }
    }
}

/// Whether an instance's fields can be used (finite, ordered box; finite area and visibility).
fn usable(instance: &GtInstance) -> bool {
    let b = &instance.bbox;
    [
        b.x0,
        b.y0,
        b.x1,
        b.y1,
        instance.area_px,
        instance.visible_fraction,
    ]
    .iter()
    .all(|v| v.is_finite())
        && b.x1 > b.x0
        && b.y1 > b.y0
}

/// The box with corners in order, clamped to the image, or `None` when a side is below
/// `min_side_px` (or not finite).
fn finished_box(
    xa: f64,
    ya: f64,
    xb: f64,
    yb: f64,
    (width, height): (f64, f64),
    min_side_px: f64,
) -> Option<BBox> {
    let x0 = xa.min(xb).clamp(0.0, width);
    let x1 = xa.max(xb).clamp(0.0, width);
    let y0 = ya.min(yb).clamp(0.0, height);
    let y1 = ya.max(yb).clamp(0.0, height);
    let min_side = min_side_px.max(1.0);
    // NaN fails both comparisons, so a non-finite corner never gets through.
    (x1 - x0 >= min_side && y1 - y0 >= min_side).then_some(BBox { x0, y0, x1, y1 })
}

/// The logistic function; `(0, 1]` for any finite logit that does not underflow (those fall
/// below any `min_score` and are dropped).
fn sigmoid(logit: f64) -> f64 {
    1.0 / (1.0 + (-logit).exp())
}

/// Descending score, then label, then box: a total order, so `sort_unstable` is deterministic.
fn descending_score(a: &Detection, b: &Detection) -> Ordering {
    b.p_l
        .total_cmp(&a.p_l)
        .then(a.label.cmp(&b.label))
        .then(a.bbox.x0.total_cmp(&b.bbox.x0))
        .then(a.bbox.y0.total_cmp(&b.bbox.y0))
        .then(a.bbox.x1.total_cmp(&b.bbox.x1))
        .then(a.bbox.y1.total_cmp(&b.bbox.y1))
}
