//! The simulated detector's parameters: one documented field per failure mode, TOML load/save,
//! validation with errors that name the field.
//!
//! The shipped defaults live in `synth/data/sim_detector.toml` ([`SHIPPED_TOML`]), the same
//! values as [`SimDetectorParams::default`] (a test keeps the two equal).

use std::path::{Path, PathBuf};

use ardet_core::Category;

use super::error::SimDetectorError;

/// The shipped default parameters as TOML, with a comment on every field
/// (`synth/data/sim_detector.toml`).
pub const SHIPPED_TOML: &str = include_str!("../../data/sim_detector.toml");

/// Every parameter of the simulated detector. See the module docs of
/// [`crate::sim_detector`] for the model each group drives.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimDetectorParams {
    /// Recall of an upright view as a function of box size, occlusion and truncation.
    pub recall: RecallParams,
    /// How the roll of the image content degrades detection (the failure orientation
    /// correction fixes).
    pub roll: RollParams,
    /// Viewpoint-dependent confusion, consistent for one object seen from one side (the failure
    /// the semantic map fixes).
    pub view: ViewParams,
    /// Scores and extra outputs of confused detections.
    pub confusion: ConfusionParams,
    /// False positives, most of them size-implausible (the failure the scale filter fixes).
    pub false_positives: FalsePositiveParams,
    /// SSD-like score distributions, threshold and top-k.
    pub score: ScoreParams,
    /// Box localisation noise.
    pub boxes: BoxParams,
    /// Plausible confusers per category (`[[confuser]]` in TOML): what a category is mistaken
    /// for from a confusing side, or when rolled. Categories without an entry are never
    /// side-confused.
    #[serde(rename = "confuser")]
    pub confusers: Vec<ConfuserEntry>,
}

/// Recall of a visible ground-truth instance in an upright image:
/// `p_detect = base · f_size · f_occlusion · f_truncation · f_roll`, with
/// `f_size = s^k / (s^k + s50^k)`, `s = √area_px` (a Hill curve: SSD MobileNet misses most small
/// objects), `f_occlusion = visible_fraction^γ`, `f_truncation = truncated_factor` for objects cut
/// by the border (1 otherwise), and `f_roll` from [`RollParams`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecallParams {
    /// Probability of detecting a large, fully visible, upright object, in `[0, 1]`.
    pub base: f64,
    /// `s50`: the square root of the visible area (pixels) at which `f_size = 0.5`, `> 0`.
    pub size_half_px: f64,
    /// `k`: steepness of the size curve, `> 0`.
    pub size_exponent: f64,
    /// `γ`: exponent on the visible fraction, `≥ 0` (0 = occlusion does not matter).
    pub occlusion_exponent: f64,
    /// Recall multiplier for truncated instances, in `[0, 1]`.
    pub truncated_factor: f64,
}

/// Roll of the image content: an upright-trained SSD is fine near 0° and much worse near 90° and
/// 180°. The roll severity `σ(θ)`, `θ = |roll|` wrapped to `[0°, 180°]`, is 0 up to
/// `tolerance_deg`, rises linearly to 1 at 90°, then goes linearly to `severity_at_180` at 180°.
/// It drives: `f_roll = 1 − σ·(1 − recall_factor)`; a per-frame confusion probability
/// `σ·confusion_prob`; the false-positive rates `× (1 + σ·fp_gain)`; the box jitter
/// `× (1 + σ·jitter_gain)`; and the true-positive logit `− σ·logit_penalty`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RollParams {
    /// Roll (degrees) up to which detection is unaffected, in `[0, 90)`.
    pub tolerance_deg: f64,
    /// Severity at 180° (upside down) relative to 90°, in `[0, 1]`.
    pub severity_at_180: f64,
    /// Recall multiplier at full severity, in `[0, 1]`.
    pub recall_factor: f64,
    /// Probability, at full severity, that a detected object gets a wrong label drawn from its
    /// confusers and `confusion_labels` (fresh each frame), in `[0, 1]`.
    pub confusion_prob: f64,
    /// Extra wrong labels a rolled view produces (drawn together with the object's confusers).
    #[serde(with = "category_names")]
    pub confusion_labels: Vec<Category>,
    /// Relative increase of both false-positive rates at full severity, `≥ 0`.
    pub fp_gain: f64,
    /// Relative increase of the box jitter at full severity, `≥ 0`.
    pub jitter_gain: f64,
    /// Decrease of the true-positive score logit at full severity, `≥ 0`.
    pub logit_penalty: f64,
}

/// Viewpoint-dependent confusion. Around each object the azimuth circle is cut into `sectors`
/// equal sides (with a per-object random offset). A hash of `(session_seed, object_id, side)`
/// decides once and for all whether that side is confusing (probability `confusion_prob`) and
/// into which of the category's confusers; a detection from a confusing side takes the confuser
/// label with probability `consistency` in each frame. The same object from the same side is
/// therefore confused the same way, and the other sides mostly label it correctly: the
/// multi-view evidence the semantic map exploits.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ViewParams {
    /// Number of sides (azimuth sectors) per object, `≥ 1`.
    pub sectors: u32,
    /// Probability that a side of an object with confusers is confusing, in `[0, 1]`.
    pub confusion_prob: f64,
    /// Per-frame probability that a view from a confusing side takes the confuser label, in
    /// `[0, 1]`.
    pub consistency: f64,
}

/// What a confused detection looks like: SSD runs per-class NMS, so a confused object often
/// also yields a weaker box with its true label.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConfusionParams {
    /// Added to the score logit of a detection with a wrong label (finite; negative = less
    /// confident).
    pub logit_offset: f64,
    /// Probability that a confused detection is accompanied by the true label on the same box,
    /// in `[0, 1]`.
    pub true_label_prob: f64,
    /// Added to the true-positive logit of that accompanying detection (finite).
    pub true_label_logit_offset: f64,
}

/// False positives, placed where the scene has surfaces so that the scale filter, which measures
/// the sparse points inside a box, can judge them:
/// - **anchored** to an object (probability `object_prob` per visible object and frame): with
///   probability `implausible_fraction` a box covering `cover_min..cover_max` of the object's box
///   whose label is size-implausible for it — its metric size is estimated as the object's
///   largest extent times the box's pixel size over the object box's larger side; at or above
///   `size_split_m` it takes a small label (a "cup" spanning a bed, a "book" spanning a couch),
///   below it a large one (a "car" on a mug); otherwise a mislocalised box (shifted by
///   `mislocalised_shift` of the object's size) with the object's own label or a confuser;
/// - **background** (Poisson, mean `background_per_frame`, at most `background_max` a frame): a
///   box on the walls/floor — with probability `background_huge_fraction` spanning
///   50–100 % of the image with a small label, else with a height of
///   `background_min_frac..background_max_frac` of the image height and a large label
///   (a "car", "elephant" or "person" the size of a picture frame).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FalsePositiveParams {
    /// Probability per visible object and frame of a false positive anchored to it, in `[0, 1]`.
    pub object_prob: f64,
    /// Fraction of anchored false positives with a size-implausible label, in `[0, 1]`.
    pub implausible_fraction: f64,
    /// Smallest fraction of the object's box an implausible anchored box covers, `> 0`.
    pub cover_min: f64,
    /// Largest fraction, `≥ cover_min`.
    pub cover_max: f64,
    /// Metric size (metres) at and above which an implausible box takes a small label, `> 0`.
    pub size_split_m: f64,
    /// Shift of a mislocalised box, as a fraction of the object's box size, `≥ 0`.
    pub mislocalised_shift: f64,
    /// Probability that a mislocalised box keeps the object's own label (else one of its
    /// confusers, when it has any), in `[0, 1]`.
    pub mislocalised_own_label_prob: f64,
    /// Mean number of background false positives per frame at zero roll, `≥ 0`.
    pub background_per_frame: f64,
    /// Most background false positives per frame.
    pub background_max: u32,
    /// Fraction of background false positives that span most of the image, in `[0, 1]`.
    pub background_huge_fraction: f64,
    /// Smallest height of a non-huge background box, as a fraction of the image height, `> 0`.
    pub background_min_frac: f64,
    /// Largest height, in `[background_min_frac, 1]`.
    pub background_max_frac: f64,
    /// False-positive boxes with a side below this (pixels) are dropped, `≥ 0`.
    pub min_box_px: f64,
    /// Labels of small objects, given to boxes that are far too large for them.
    #[serde(with = "category_names")]
    pub small_labels: Vec<Category>,
    /// Labels of large objects, given to boxes that are far too small for them.
    #[serde(with = "category_names")]
    pub large_labels: Vec<Category>,
}

/// SSD-like scores: `p_l = sigmoid(μ + s·z)`, `z ~ N(0, 1)`. True positives:
/// `μ = tp_logit_mean + tp_quality_gain·(q − 1) − σ·logit_penalty (+ confusion offset)` with
/// `q = f_size · f_occlusion · f_truncation` (clear, large objects score higher); false positives:
/// `μ = fp_logit_mean`. The two distributions overlap. Scores below `min_score` are dropped;
/// the `max_detections` highest remain (SSD MobileNet's top 10).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScoreParams {
    /// Mean logit of a perfect true positive (finite).
    pub tp_logit_mean: f64,
    /// Standard deviation of the true-positive logit, `≥ 0`.
    pub tp_logit_std: f64,
    /// Logit lost per unit of quality lost, `≥ 0`.
    pub tp_quality_gain: f64,
    /// Mean logit of a false positive (finite).
    pub fp_logit_mean: f64,
    /// Standard deviation of the false-positive logit, `≥ 0`.
    pub fp_logit_std: f64,
    /// Minimum score kept, in `(0, 1]`.
    pub min_score: f64,
    /// Most detections per frame, `≥ 1`.
    pub max_detections: u32,
}

/// Box localisation noise: each edge moves by `N(0, (jitter_frac · size)²)` (size = the box width
/// for x edges, height for y edges), times the roll factor.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxParams {
    /// Edge noise as a fraction of the box size, `≥ 0`.
    pub jitter_frac: f64,
}

/// One row of the confusion table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfuserEntry {
    /// The true category (COCO name or id in TOML).
    #[serde(with = "category_name")]
    pub category: Category,
    /// What it is mistaken for; non-empty, without `category` itself.
    #[serde(with = "category_names")]
    pub into: Vec<Category>,
}

impl Default for RecallParams {
    fn default() -> Self {
        RecallParams {
            base: 1.0,
            size_half_px: 30.0,
            size_exponent: 4.0,
            occlusion_exponent: 0.5,
            truncated_factor: 0.75,
        }
    }
}

impl Default for RollParams {
    fn default() -> Self {
        RollParams {
            tolerance_deg: 10.0,
            severity_at_180: 1.0,
            recall_factor: 0.85,
            confusion_prob: 0.12,
            confusion_labels: names(&[
                "person",
                "dog",
                "cat",
                "bird",
                "airplane",
                "umbrella",
                "kite",
                "skateboard",
                "bench",
                "suitcase",
                "chair",
                "couch",
                "bed",
                "dining table",
                "toilet",
                "tv",
                "refrigerator",
            ]),
            fp_gain: 0.2,
            jitter_gain: 0.25,
            logit_penalty: 0.4,
        }
    }
}

impl Default for ViewParams {
    fn default() -> Self {
        ViewParams {
            sectors: 8,
            confusion_prob: 0.3,
            consistency: 0.9,
        }
    }
}

impl Default for ConfusionParams {
    fn default() -> Self {
        ConfusionParams {
            logit_offset: -0.5,
            true_label_prob: 0.35,
            true_label_logit_offset: -1.0,
        }
    }
}

impl Default for FalsePositiveParams {
    fn default() -> Self {
        FalsePositiveParams {
            object_prob: 1.0,
            implausible_fraction: 0.5,
            cover_min: 0.3,
            cover_max: 1.1,
            size_split_m: 0.6,
            mislocalised_shift: 0.45,
            mislocalised_own_label_prob: 0.8,
            background_per_frame: 3.0,
            background_max: 8,
            background_huge_fraction: 0.3,
            background_min_frac: 0.06,
            background_max_frac: 0.2,
            min_box_px: 4.0,
            small_labels: names(&[
                "cup",
                "book",
                "bottle",
                "bowl",
                "cell phone",
                "remote",
                "mouse",
                "keyboard",
                "laptop",
            ]),
            large_labels: names(&[
                "bed",
                "couch",
                "dining table",
                "car",
                "elephant",
                "airplane",
            ]),
        }
    }
}

impl Default for ScoreParams {
    fn default() -> Self {
        ScoreParams {
            tp_logit_mean: 2.2,
            tp_logit_std: 1.0,
            tp_quality_gain: 1.0,
            fp_logit_mean: 1.1,
            fp_logit_std: 2.0,
            min_score: 0.1,
            max_detections: 10,
        }
    }
}

impl Default for BoxParams {
    fn default() -> Self {
        BoxParams { jitter_frac: 0.065 }
    }
}

/// The default confusion table: pairs a COCO-trained SSD plausibly mixes up from some
/// viewpoints (similar silhouette and size).
pub(super) const DEFAULT_CONFUSERS: &[(&str, &[&str])] = &[
    ("chair", &["couch", "bench", "toilet"]),
    ("couch", &["chair", "bed", "bench"]),
    ("bed", &["couch", "dining table"]),
    ("dining table", &["bed", "bench"]),
    ("bench", &["chair", "couch", "dining table"]),
    ("toilet", &["sink", "chair"]),
    ("sink", &["toilet", "bowl"]),
    ("tv", &["laptop", "microwave"]),
    ("laptop", &["tv", "keyboard", "book"]),
    ("microwave", &["oven", "tv", "toaster"]),
    ("oven", &["microwave", "refrigerator"]),
    ("refrigerator", &["oven"]),
    ("toaster", &["microwave"]),
    ("cup", &["vase", "bottle", "bowl"]),
    ("vase", &["cup", "bottle", "potted plant"]),
    ("bottle", &["cup", "vase", "wine glass"]),
    ("wine glass", &["cup", "bottle", "vase"]),
    ("bowl", &["cup", "vase", "sink"]),
    ("book", &["laptop", "cell phone", "remote"]),
    ("keyboard", &["laptop", "remote", "book"]),
    ("mouse", &["remote", "cell phone"]),
    ("remote", &["cell phone", "mouse"]),
    ("cell phone", &["remote", "book"]),
    ("clock", &["tv", "bowl"]),
    ("potted plant", &["vase", "broccoli"]),
    ("teddy bear", &["dog", "cat"]),
    ("suitcase", &["backpack", "handbag"]),
    ("backpack", &["handbag", "suitcase"]),
    ("handbag", &["backpack", "suitcase"]),
];

/// Categories by COCO name; the names are constants of this file, checked by a test.
fn names(list: &[&str]) -> Vec<Category> {
    list.iter()
        .filter_map(|n| Category::from_name(n).ok())
        .collect()
}

impl Default for SimDetectorParams {
    fn default() -> Self {
        SimDetectorParams {
            recall: RecallParams::default(),
            roll: RollParams::default(),
            view: ViewParams::default(),
            confusion: ConfusionParams::default(),
            false_positives: FalsePositiveParams::default(),
            score: ScoreParams::default(),
            boxes: BoxParams::default(),
            confusers: DEFAULT_CONFUSERS
                .iter()
                .filter_map(|(c, into)| {
                    Some(ConfuserEntry {
                        category: Category::from_name(c).ok()?,
                        into: names(into),
                    })
                })
                .collect(),
        }
    }
}

impl SimDetectorParams {
    /// The shipped defaults, parsed from [`SHIPPED_TOML`].
    pub fn shipped() -> Result<Self, SimDetectorError> {
        Self::from_toml_str(SHIPPED_TOML, "synth/data/sim_detector.toml")
    }

    /// Parses and validates TOML; `origin` names the source in errors (a path, "stdin", …).
    /// Missing fields take their default; unknown fields are errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, SimDetectorError> {
        let params: SimDetectorParams =
            toml::from_str(text).map_err(|source| SimDetectorError::Parse {
                origin: origin.to_owned(),
                source: Box::new(source),
            })?;
        params.validate().map_err(|e| e.in_origin(origin))?;
        Ok(params)
    }

    /// The parameters as TOML (validated first, so a saved file always loads back).
    pub fn to_toml_string(&self) -> Result<String, SimDetectorError> {
        self.validate()?;
        toml::to_string_pretty(self).map_err(|source| SimDetectorError::Serialize {
            source: Box::new(source),
        })
    }

    /// Loads and validates a TOML file.
    pub fn load(path: &Path) -> Result<Self, SimDetectorError> {
        let text =
            ardet_core::limits::read_text_file(path, ardet_core::limits::MAX_CONFIG_FILE_BYTES)
                .map_err(|source| SimDetectorError::Io {
                    path: path.to_owned(),
                    source,
                })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Validates and writes the parameters to a TOML file.
    pub fn save(&self, path: &Path) -> Result<(), SimDetectorError> {
        let text = self.to_toml_string()?;
        std::fs::write(path, text).map_err(|source| SimDetectorError::Io {
            path: PathBuf::from(path),
            source,
        })
    }

    /// Checks every field; the error names the first bad one (`false_positives.object_prob`).
    pub fn validate(&self) -> Result<(), SimDetectorError> {
        let r = &self.recall;
        probability("recall.base", r.base)?;
        positive("recall.size_half_px", r.size_half_px)?;
        positive("recall.size_exponent", r.size_exponent)?;
        non_negative("recall.occlusion_exponent", r.occlusion_exponent)?;
        probability("recall.truncated_factor", r.truncated_factor)?;

        let o = &self.roll;
        non_negative("roll.tolerance_deg", o.tolerance_deg)?;
        if o.tolerance_deg >= 90.0 {
            return Err(invalid("roll.tolerance_deg", o.tolerance_deg, "below 90"));
        }
        probability("roll.severity_at_180", o.severity_at_180)?;
        probability("roll.recall_factor", o.recall_factor)?;
        probability("roll.confusion_prob", o.confusion_prob)?;
        non_negative("roll.fp_gain", o.fp_gain)?;
        non_negative("roll.jitter_gain", o.jitter_gain)?;
        non_negative("roll.logit_penalty", o.logit_penalty)?;

        let v = &self.view;
        if v.sectors == 0 {
            return Err(invalid("view.sectors", 0.0, "at least 1"));
        }
        probability("view.confusion_prob", v.confusion_prob)?;
        probability("view.consistency", v.consistency)?;

        let c = &self.confusion;
        finite("confusion.logit_offset", c.logit_offset)?;
        probability("confusion.true_label_prob", c.true_label_prob)?;
        finite(
            "confusion.true_label_logit_offset",
            c.true_label_logit_offset,
        )?;

        let f = &self.false_positives;
        probability("false_positives.object_prob", f.object_prob)?;
        probability(
            "false_positives.implausible_fraction",
            f.implausible_fraction,
        )?;
        positive("false_positives.cover_min", f.cover_min)?;
        positive("false_positives.cover_max", f.cover_max)?;
        if f.cover_max < f.cover_min {
            return Err(invalid(
                "false_positives.cover_max",
                f.cover_max,
                "at least false_positives.cover_min",
            ));
        }
        positive("false_positives.size_split_m", f.size_split_m)?;
        non_negative("false_positives.mislocalised_shift", f.mislocalised_shift)?;
        probability(
            "false_positives.mislocalised_own_label_prob",
            f.mislocalised_own_label_prob,
        )?;
        non_negative(
            "false_positives.background_per_frame",
            f.background_per_frame,
        )?;
        probability(
            "false_positives.background_huge_fraction",
            f.background_huge_fraction,
        )?;
        positive("false_positives.background_min_frac", f.background_min_frac)?;
        probability("false_positives.background_max_frac", f.background_max_frac)?;
        if f.background_max_frac < f.background_min_frac {
            return Err(invalid(
                "false_positives.background_max_frac",
                f.background_max_frac,
                "at least false_positives.background_min_frac",
            ));
        }
        non_negative("false_positives.min_box_px", f.min_box_px)?;
        non_empty("false_positives.small_labels", &f.small_labels)?;
        non_empty("false_positives.large_labels", &f.large_labels)?;

        let s = &self.score;
        finite("score.tp_logit_mean", s.tp_logit_mean)?;
        non_negative("score.tp_logit_std", s.tp_logit_std)?;
        non_negative("score.tp_quality_gain", s.tp_quality_gain)?;
        finite("score.fp_logit_mean", s.fp_logit_mean)?;
        non_negative("score.fp_logit_std", s.fp_logit_std)?;
        positive("score.min_score", s.min_score)?;
        probability("score.min_score", s.min_score)?;
        if s.max_detections == 0 {
            return Err(invalid("score.max_detections", 0.0, "at least 1"));
        }

        non_negative("boxes.jitter_frac", self.boxes.jitter_frac)?;

        for (i, entry) in self.confusers.iter().enumerate() {
            let field = format!("confuser[{i}] ({})", entry.category.name());
            if entry.into.is_empty() {
                return Err(SimDetectorError::InvalidLabels {
                    field,
                    reason: "`into` is empty".to_owned(),
                });
            }
            if entry.into.contains(&entry.category) {
                return Err(SimDetectorError::InvalidLabels {
                    field,
                    reason: "a category cannot be its own confuser".to_owned(),
                });
            }
            if self.confusers[..i]
                .iter()
                .any(|e| e.category == entry.category)
            {
                return Err(SimDetectorError::InvalidLabels {
                    field,
                    reason: "the category has two entries".to_owned(),
                });
            }
        }
        Ok(())
    }
}

fn invalid(field: &str, value: f64, expected: &'static str) -> SimDetectorError {
    SimDetectorError::InvalidParam {
        field: field.to_owned(),
        value,
        expected,
    }
}

fn finite(field: &str, v: f64) -> Result<(), SimDetectorError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, v, "a finite number"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), SimDetectorError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, v, "a finite number ≥ 0"))
    }
}

fn positive(field: &str, v: f64) -> Result<(), SimDetectorError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, v, "a finite number > 0"))
    }
}

fn probability(field: &str, v: f64) -> Result<(), SimDetectorError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(invalid(field, v, "a probability in [0, 1]"))
    }
}

fn non_empty(field: &str, labels: &[Category]) -> Result<(), SimDetectorError> {
    if labels.is_empty() {
        Err(SimDetectorError::InvalidLabels {
            field: field.to_owned(),
            reason: "the list is empty".to_owned(),
        })
    } else {
        Ok(())
    }
}

/// Serde for one [`Category`] as its COCO name (reads a name or an id).
mod category_name {
    use ardet_core::Category;
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(c: &Category, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(c.name())
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Category, D::Error> {
        Category::deserialize(d)
    }
}

/// Serde for a list of [`Category`] as COCO names (reads names or ids).
mod category_names {
    use ardet_core::Category;
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &[Category], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|c| c.name()))
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Category>, D::Error> {
        Vec::<Category>::deserialize(d)
    }
}
