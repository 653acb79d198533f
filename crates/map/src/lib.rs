//! # ardet-map
//!
//! The online semantic map of Li et al., "Object Detection in the Context of Mobile Augmented
//! Reality" (ISMAR 2020), §3.3 and Alg. 1, exactly as spec §5.3 specifies it: detections
//! with a 3D location are fused into *superpoints* that accumulate per-label scores, view
//! directions and scales across frames, and each detection gets a factor `p_map ∈ [0.5, 1)` from
//! the superpoints around it (Eq. 8).
//!
//! - [`OnlineSemanticMap`] implements [`ardet_core::SemanticMap`]; [`MapConfig`] holds `k_s`,
//!   the no-geometry bypass value and the [`ardet_core::ScaleTable`] that gives `minScale(l)` and
//!   `maxScale(l)`.
//! - Neighbour queries go through a uniform hash grid whose per-query cost depends on the local
//!   density only, never on the size of the map; results are bit-identical to a brute-force scan.
//! - [`MapConfig::capacity`]: unbounded (the paper) by default, or [`MapCapacity::Bounded`]:
//!   at most `max_superpoints`, the least recently seen evicted first.
//! - [`OnlineSemanticMap::save`] / [`OnlineSemanticMap::load`]: a versioned, checksummed binary
//!   file; every `f64` round-trips exactly ([`persist`] documents the layout). Other crates can
//!   store opaque [`MapSection`]s in the same file
//!   ([`OnlineSemanticMap::save_with_sections`]).
//! - [`OnlineSemanticMap::snapshot`]: a read-only view of every superpoint, for drawing.
//! - [`equations`]: Eqs. 3–8 as pure functions.
//!
//! ```
//! use ardet_core::{Category, Geometry, MapContext, MapObservation, ScaleRange, ScaleTable};
//! use ardet_core::nalgebra::Point3;
//! use ardet_map::{MapConfig, OnlineSemanticMap};
//!
//! let chair = Category::from_name("chair")?;
//! let mut scales = ScaleTable::new();
//! scales.insert(chair, ScaleRange::new([0.35, 1.0], [0.6, 1.3])?);
//! let mut map = OnlineSemanticMap::new(MapConfig::with_scales(scales))?;
//!
//! let obs = MapObservation {
//!     label: chair,
//!     p_l: 0.8,
//!     geometry: Some(Geometry { loc: Point3::new(0.0, 0.0, 2.0), distance_m: 0.0, size_m: [0.5, 0.9], n_points: 12 }),
//! };
//! let mut p_map = Vec::new();
//! // First sight: a new superpoint with score E_in = (1 + 1)/2 · 0.8; p_map = σ(0.8).
//! map.observe_frame(&MapContext::new(0, Point3::origin()), &[obs], &mut p_map)?;
//! assert_eq!(map.len(), 1);
//! assert!((p_map[0] - 1.0 / (1.0 + (-0.8f64).exp())).abs() < 1e-15);
//!
//! // The same chair from 90° away: merged into the same superpoint, rewarded (+1 within
//! // minScale) with E_in = (w_v + w_s)/2 · p_l = (1 + 0)/2 · 0.8: score 0.8 + 1.4, p_map = σ(2.2).
//! map.observe_frame(&MapContext::new(1, Point3::new(2.0, 0.0, 2.0)), &[obs], &mut p_map)?;
//! assert_eq!(map.len(), 1);
//! assert!((p_map[1] - 1.0 / (1.0 + (-2.2f64).exp())).abs() < 1e-15);
//! let top = map.snapshot().next().map(|sp| sp.top_label);
//! assert_eq!(top, Some(chair));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Choices where the paper is silent are listed on [`OnlineSemanticMap`], [`MapConfig`] and
//! [`equations::map_probability`].
#![deny(missing_docs)]

mod config;
pub mod equations;
mod error;
mod grid;
mod map;
pub mod persist;
mod small;

pub use config::{MAX_SUPERPOINTS, MIN_CELL_SIZE_M, MapCapacity, MapConfig};
pub use error::MapError;
pub use map::{OnlineSemanticMap, SuperpointView};
pub use persist::MapSection;
