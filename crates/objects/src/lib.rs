//! # ardet-objects
//!
//! Persistent 3D objects after the fuser (spec §5.5): the optional sixth stage
//! ([`ardet_core::ObjectStage`]; `()` leaves the paper's pipeline unchanged). Each fused
//! detection with geometry joins a persistent object instance, or starts one; every object
//! has a stable [`ObjectId`](ardet_core::ObjectId) (never reused), label evidence, a state
//! (tentative → confirmed → lost), and a gravity-aligned 3D box fitted to its views.
//!
//! - **Association** ([`ObjectTracker`], spec §5.5.1): a detection may join an object when
//!   (1) its label is the object's best label or holds at least `label_share` of the object's
//!   evidence, (2) its implied object centre — `loc` pushed back by half the object's extent
//!   along the view — lies within `gate_distance · min(maxScale(l_d), maxScale(l_o))` of the object's centre
//!   (horizontally), and (3) its box overlaps the hull of the object's projected 3D box with
//!   IoU ≥ `min_iou`. Pairs are taken greedily by ascending cost `distance/maxScale + 1 − IoU`
//!   (ties: detection order, then creation order), each detection and object at most once.
//!   Unmatched detections with geometry and `p ≥ min_start_p` start tentative objects.
//! - **The box** (spec §5.5.2): from up to 16 view samples. Height: the medians of where the
//!   box's top and bottom edge rays meet the vertical plane through `loc`. Footprint: the
//!   apparent widths `D_w` of Eq. 1 seen from azimuths `φ_i` fit
//!   `D_w,i = w·|sin(φ_i − ψ)| + d·|cos(φ_i − ψ)|` by least squares over yaw `ψ` (10° steps, then 2° around the best)
//!   (one side only: the box faces the camera, `d = w`). Centre: the median of each view's
//!   `loc` pushed back by half the extent along that view. Sides are bounded by `2·maxScale(l)`.
//! - **Life cycle** (spec §5.5.3): confirmed after `confirm_hits` sightings; lost after
//!   `lost_after_frames` consecutive frames unseen while its centre projected into the image
//!   within [`MAX_EXPECTED_RANGE_M`]; tentative objects unseen for `tentative_timeout_frames`
//!   are deleted. A lost object matched again is confirmed again under the same id.
//! - **Re-scoring** (`rescore`, the `ALL+OBJ` row, spec §5.5.4): `p ← p · σ(E_l − E_o)`.
//! - **Capacity** (`max_objects`, spec §5.5.5) and **persistence** ([`ObjectTracker::to_bytes`],
//!   the `OBJECTS1` section of the map file, spec §5.5.6).
//!
//! ```
//! use ardet_core::{ArFrame, BBox, Category, Detection, FusedDetection, Geometry, Gravity};
//! use ardet_core::{Intrinsics, ScaleRange, ScaleTable, UprightView};
//! use ardet_objects::{ObjectConfig, ObjectState, ObjectTracker};
//! use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
//!
//! let chair = Category::from_name("chair")?;
//! let mut scales = ScaleTable::new();
//! scales.insert(chair, ScaleRange::new([0.35, 1.0], [0.6, 1.3])?);
//! let mut tracker = ObjectTracker::new(ObjectConfig::with_scales(scales))?;
//! let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
//! // A camera 3 m in front of a chair at the origin, looking at it (OpenCV camera: y down).
//! let pose = Isometry3::from_parts(
//!     Translation3::new(0.0, 0.45, 3.0),
//!     UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
//!         * UnitQuaternion::identity(),
//! );
//! for i in 0..4 {
//!     let frame = ArFrame::new(k, pose, Gravity::arcore_world()).with_index(i);
//!     let view = UprightView::identity(&frame);
//!     let mut dets = [FusedDetection {
//!         bbox: BBox::new(245.0, 165.0, 395.0, 315.0)?,
//!         label: chair, p: 0.8, p_l: 0.8, p_scale: 1.0, p_map: 1.0,
//!         geometry: Some(Geometry { loc: Point3::new(0.0, 0.45, 0.25), distance_m: 2.75,
//!                                   size_m: [0.83, 0.83], n_points: 12 }),
//!         object: None,
//!     }];
//!     tracker.observe_frame(i, Vector3::y(), &view, &mut dets)?;
//!     assert_eq!(dets[0].object.map(|id| id.0), Some(0)); // the same object every frame
//! }
//! let chair_3d = tracker.objects().next().expect("one object");
//! assert_eq!(chair_3d.state(), ObjectState::Confirmed);
//! assert_eq!(chair_3d.views(), 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod config;
mod error;
mod object;
mod persist;
mod tracker;

pub use config::{MAX_OBJECTS_LIMIT, ObjectConfig};
pub use error::ObjectError;
pub use object::{MAX_SAMPLES, ObjectBox, ObjectState, TrackedObject, UpFrame};
pub use persist::{SECTION_TAG, SECTION_VERSION};
pub use tracker::{MAX_EXPECTED_RANGE_M, ObjectTracker};

#[cfg(test)]
mod tests;
