//! [`ObjectConfig`]: the object stage's parameters (spec §5.5.1).

use ardet_core::ScaleTable;

use crate::error::ObjectError;

/// Parameters of [`crate::ObjectTracker`]. The paper has no object stage; every value here is
/// ardet's choice, documented in spec §5.5.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectConfig {
    /// Per-category metric ranges: `maxScale(l)` normalises the 3D gate and bounds box sizes.
    /// Pass `ardet_scale::ScaleDb::table()` (the paper preset does). A detection with geometry
    /// whose category the table lacks is an error.
    pub scales: ScaleTable,
    /// 3D gate: a detection may join an object when the distance from its implied object
    /// centre to the object's centre is at most `gate_distance · min(maxScale(l_d),
    /// maxScale(l_o))`, the smaller of the two labels' scales (default 0.5).
    pub gate_distance: f64,
    /// 2D gate: the IoU of the detection's box with the hull of the object's projected 3D box
    /// must be at least this (default 0.1), when the object has a box in front of the camera.
    pub min_iou: f64,
    /// Label compatibility: the detection's label must be the object's best label or hold at
    /// least this share of the object's label evidence (default 0.3).
    pub label_share: f64,
    /// Duplicates: an object seen this frame merges into an older object of the same best
    /// label whose centre lies within `merge_distance · maxScale(l)` horizontally and whose box
    /// overlaps it vertically, unless both were seen in this frame (default 0.3).
    pub merge_distance: f64,
    /// Sightings that confirm a tentative object (N, default 3).
    pub confirm_hits: u32,
    /// A confirmed object becomes lost after this many consecutive frames unseen while its
    /// centre was in view (M, default 30).
    pub lost_after_frames: u32,
    /// A tentative object unseen for this many frames is deleted (default 10).
    pub tentative_timeout_frames: u32,
    /// Unmatched detections start a new object only when their final `p` is at least this
    /// (default 0.2).
    pub min_start_p: f64,
    /// Capacity: at most this many objects are kept. Past it, the stage evicts down to 7/8 of
    /// it in one pass: lost objects first, then tentative, then confirmed, the least recently
    /// seen first within each (`None`: unbounded).
    pub max_objects: Option<usize>,
    /// The object-evidence fuser (`ALL+OBJ`): re-score `p` by the object's label evidence
    /// (spec §5.5.4). Off by default: the stage then only associates and never changes `p`.
    pub rescore: bool,
}

/// The most objects a bounded stage may be configured to keep.
pub const MAX_OBJECTS_LIMIT: usize = 10_000_000;

impl Default for ObjectConfig {
    fn default() -> Self {
        ObjectConfig {
            scales: ScaleTable::new(),
            gate_distance: 0.5,
            min_iou: 0.1,
            label_share: 0.3,
            merge_distance: 0.3,
            confirm_hits: 3,
            lost_after_frames: 30,
            tentative_timeout_frames: 10,
            min_start_p: 0.2,
            max_objects: None,
            rescore: false,
        }
    }
}

impl ObjectConfig {
    /// The defaults with the given scale table.
    pub fn with_scales(scales: ScaleTable) -> Self {
        ObjectConfig {
            scales,
            ..Self::default()
        }
    }

    /// Checks every field's domain, naming the field.
    pub fn validate(&self) -> Result<(), ObjectError> {
        let bad = |field, expected, value: f64| {
            Err(ObjectError::InvalidConfig {
                field,
                expected,
                value,
            })
        };
        if !(self.gate_distance.is_finite() && self.gate_distance > 0.0) {
            return bad("gate_distance", "finite and > 0", self.gate_distance);
        }
        if !(self.merge_distance.is_finite() && self.merge_distance >= 0.0) {
            return bad("merge_distance", "finite and ≥ 0", self.merge_distance);
        }
        for (field, v) in [
            ("min_iou", self.min_iou),
            ("label_share", self.label_share),
            ("min_start_p", self.min_start_p),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(field, "in [0, 1]", v);
            }
        }
        if self.confirm_hits == 0 {
            return bad("confirm_hits", "≥ 1", 0.0);
        }
        if self.lost_after_frames == 0 {
            return bad("lost_after_frames", "≥ 1", 0.0);
        }
        if self.tentative_timeout_frames == 0 {
            return bad("tentative_timeout_frames", "≥ 1", 0.0);
        }
        if let Some(n) = self.max_objects
            && !(1..=MAX_OBJECTS_LIMIT).contains(&n)
        {
            return bad("max_objects", "in 1 ..= 10,000,000", n as f64);
        }
        Ok(())
    }
}
