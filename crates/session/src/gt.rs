//! Ground-truth instances of one view of one frame: what the COCO ground truth files hold and
//! what the simulated detector perceives.

use ardet_core::{BBox, Category};

/// One visible object instance in one view (original or upright) of one frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GtInstance {
    /// Stable id of the object within its session (the same physical object in every frame).
    pub object_id: u32,
    /// COCO category.
    pub category: Category,
    /// Box of the object's visible pixels in this view's pixel frame.
    pub bbox: BBox,
    /// Number of visible pixels (COCO `area`).
    pub area_px: f64,
    /// Visible pixels / pixels the object would cover unoccluded (1.0 = fully visible).
    pub visible_fraction: f64,
    /// Whether the object is cut by the image border.
    pub truncated: bool,
    /// Azimuth of the camera around the object's vertical axis, in the object's own frame,
    /// radians in (−π, π]: the same side of the same object gives similar values.
    pub view_azimuth_rad: f64,
    /// Distance from the camera centre to the object's centre, metres.
    pub distance_m: f64,
    /// The object's true metric extent `[width, depth, height]`, metres.
    pub extent_m: [f64; 3],
}

/// Ground truth of one view of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameGt {
    /// Frame index (the COCO image id).
    pub frame_index: u64,
    /// Width of the view's image.
    pub width: u32,
    /// Height of the view's image.
    pub height: u32,
    /// Visible instances, by object id.
    pub instances: Vec<GtInstance>,
}
