//! What the detector returns, what the scale filter measures, and what the pipeline outputs.

use nalgebra::{Affine2, Isometry3, Point3};

use crate::bbox::BBox;
use crate::camera::Intrinsics;
use crate::category::Category;
use crate::error::{Error, Result};
use crate::frame::ArFrame;

/// One detection from a 2D detector, in the pixel frame of the image the detector saw (the
/// upright virtual camera's when orientation correction is on).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Detection {
    /// The box, in the detector's image frame.
    pub bbox: BBox,
    /// The label `l`.
    pub label: Category,
    /// The detector's probability `p_l` of label `l`, in `[0, 1]`.
    pub p_l: f64,
}

impl Detection {
    /// Whether [`Detection::validate`] would pass; allocates nothing (the pipeline checks every
    /// detection of every frame).
    #[inline]
    pub fn is_valid(&self) -> bool {
        let b = &self.bbox;
        [b.x0, b.y0, b.x1, b.y1].iter().all(|v| v.is_finite())
            && b.x0 <= b.x1
            && b.y0 <= b.y1
            && (0.0..=1.0).contains(&self.p_l)
    }

    /// Checks the box and that `p_l ∈ [0, 1]`, naming `field` in the error.
    pub fn validate(&self, field: &str) -> Result<()> {
        if self.is_valid() {
            return Ok(());
        }
        self.bbox.validate(&format!("{field}.bbox"))?;
        if !(0.0..=1.0).contains(&self.p_l) {
            return Err(Error::NotAProbability {
                field: format!("{field}.p_l"),
                value: self.p_l,
            });
        }
        Ok(())
    }
}

/// The metric geometry of a detection, measured from the sparse points inside its box
/// (spec §5.2).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Geometry {
    /// `loc`: component-wise median of the selected points, world frame.
    pub loc: Point3<f64>,
    /// `d = ‖loc − camera centre‖`, metres.
    pub distance_m: f64,
    /// `(D_w, D_h)` of Eq. 1, metres.
    pub size_m: [f64; 2],
    /// How many points fell inside the box.
    pub n_points: usize,
}

/// The scale filter's verdict on one detection.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ScaleAssessment {
    /// `p_scale` of Eq. 2 (1.0 when the filter is off or there is no geometry).
    pub p_scale: f64,
    /// The measured geometry; `None` when too few points fell inside the box.
    pub geometry: Option<Geometry>,
}

impl ScaleAssessment {
    /// Keep, with no geometry: what a switched-off filter contributes.
    pub const KEEP: ScaleAssessment = ScaleAssessment {
        p_scale: 1.0,
        geometry: None,
    };
}

/// The upright virtual camera an [`crate::Orientation`] stage chose for a frame (spec §5.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UprightView {
    /// The roll `θ` about the optical axis, radians.
    pub roll_rad: f64,
    /// `K'` of the virtual camera and its canvas size.
    pub intrinsics: Intrinsics,
    /// The virtual camera's pose: same centre as the original camera, rotated by `θ` about
    /// its z axis (`world_from_virtual = world_from_camera · Rz(θ)⁻¹`, spec §5.1.3).
    pub world_from_virtual: Isometry3<f64>,
    /// `A = K'·Rz(θ)·K⁻¹`: original pixels → upright pixels.
    pub upright_from_original: Affine2<f64>,
    /// `A⁻¹`: upright pixels → original pixels.
    pub original_from_upright: Affine2<f64>,
}

impl UprightView {
    /// The original camera itself (θ = 0, `A = I`): what a switched-off orientation stage gives.
    pub fn identity(frame: &ArFrame<'_>) -> Self {
        UprightView {
            roll_rad: 0.0,
            intrinsics: frame.intrinsics,
            world_from_virtual: frame.world_from_camera,
            upright_from_original: Affine2::identity(),
            original_from_upright: Affine2::identity(),
        }
    }
}

/// One detection after every stage, with every factor kept.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FusedDetection {
    /// The detector's box, in the upright (virtual) frame.
    pub bbox: BBox,
    /// The detector's label.
    pub label: Category,
    /// The final probability `p` (Eq. 9: `p = p_scale · p_map · p_l`).
    pub p: f64,
    /// The detector's probability.
    pub p_l: f64,
    /// The scale filter's factor.
    pub p_scale: f64,
    /// The semantic map's factor.
    pub p_map: f64,
    /// `loc`, `d`, `(D_w, D_h)` when the box held enough points.
    pub geometry: Option<Geometry>,
    /// The persistent 3D object this detection was associated with by the object stage
    /// ([`crate::ObjectStage`]); `None` when that stage is off (`()`) or the detection joined
    /// no object (no geometry, or too weak to start one).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub object: Option<ObjectId>,
}

/// The id of a persistent 3D object: unique within one object stage's life, never reused
/// (not even after the object is evicted or deleted), and kept across save and load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
pub struct ObjectId(pub u64);

impl std::fmt::Display for ObjectId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.0)
    }
}

impl FusedDetection {
    /// The box mapped back to the original image: the axis-aligned hull of the rotated corners.
    pub fn bbox_in_original(&self, upright: &UprightView) -> BBox {
        self.bbox.mapped(&upright.original_from_upright)
    }
}
