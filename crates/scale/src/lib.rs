//! # ardet-scale
//!
//! Scale-based filtering (paper §3.2, spec §5.2): the AR framework's sparse, metric 3D points
//! tell how far away a detected object is, so the box's pixel size gives its metric size, and a
//! per-category database of plausible sizes rejects false positives such as a 5 m tall book.
//!
//! - [`PaperScaleFilter`] implements [`ardet_core::ScaleFilter`]: points projected into the
//!   virtual upright camera, the component-wise median `loc` of those inside the box, the
//!   distance `d`, the metric size `(D_w, D_h)` of Eq. 1 and `p_scale` of Eq. 2.
//! - [`ScaleDb`] is the database, read from the TOML format of spec §5.2; [`ScaleDb::shipped`]
//!   covers all 80 COCO categories with conservative ranges and one line of rationale each
//!   ([`SHIPPED_TOML`]). The semantic map takes its neighbourhood radii `minScale(l)` and
//!   `maxScale(l)` from [`ScaleDb::table`].
//! - The pure pieces — [`metric_size`] (Eq. 1), [`p_scale`] (Eq. 2), [`median_point`],
//!   [`median_in_place`] — are public for tests and for other pipelines.
//! - [`size`]: the size estimators behind `ScaleFilterConfig::size_estimator` — the paper's
//!   Eq. 1 (default), Eq. 1 with the camera-frame depth, and the gravity-aware
//!   [`gravity_aware_size`] — and the geometry source `ScaleFilterConfig::geometry` (the
//!   sparse points, or a metric depth image).
//!
//! ```
//! use ardet_core::{ArFrame, BBox, Category, Detection, Gravity, Intrinsics};
//! use ardet_core::{ScaleContext, ScaleFilter, UprightView};
//! use ardet_scale::{PaperScaleFilter, ScaleDb, ScaleFilterConfig};
//! use nalgebra::{Isometry3, Point3};
//!
//! // A database with one category, as a user's `--scale-db` file would hold it.
//! let db = ScaleDb::from_toml_str(
//!     "[[category]]\nname = \"chair\"\nwidth = [0.25, 1.3]\nheight = [0.35, 1.5]\n",
//!     "my_db.toml",
//! )?;
//! let mut filter = PaperScaleFilter::new(db, ScaleFilterConfig::default())?;
//!
//! // A camera at the origin looking along +z; points on a surface 2 m ahead.
//! let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
//! let points: Vec<Point3<f64>> = (0..9)
//!     .map(|i| Point3::new(-0.2 + 0.05 * i as f64, 0.1, 2.0))
//!     .collect();
//! let frame = ArFrame::new(k, Isometry3::identity(), Gravity::arcore_world()).with_points(&points);
//! let upright = UprightView::identity(&frame);
//! let chair = Category::from_name("chair")?;
//! let detections = [
//!     // 160x200 px at 2 m: 0.64 m x 0.8 m, a plausible chair.
//!     Detection { bbox: BBox::new(220.0, 150.0, 380.0, 350.0)?, label: chair, p_l: 0.9 },
//!     // 150x1000 px at 2 m: 4 m tall, not a chair.
//!     Detection { bbox: BBox::new(220.0, -400.0, 370.0, 600.0)?, label: chair, p_l: 0.8 },
//! ];
//! let mut out = Vec::new();
//! filter.assess(&ScaleContext::new(&frame, &upright), &detections, &mut out)?;
//! let g = out[0].geometry.expect("nine points in the box");
//! assert!((g.distance_m - 2.0025).abs() < 1e-3);
//! assert_eq!(out[0].p_scale, 1.0);
//! assert_eq!(out[1].p_scale, 0.5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Where the paper is silent, the choices are documented on the item they concern:
//! the frame the median is taken in and the database-lookup rule on [`PaperScaleFilter`], the
//! file-format strictness on [`ScaleDb`].
#![deny(missing_docs)]

mod db;
mod error;
mod filter;
mod grid;
pub mod size;

pub use db::{SHIPPED_ORIGIN, SHIPPED_TOML, ScaleDb};
pub use error::{EntryRef, ScaleError};
pub use filter::{
    PaperScaleFilter, ScaleFilterConfig, median_in_place, median_point, metric_size, p_scale,
};
pub use size::{GeometrySource, SizeEstimator, estimate_size, gravity_aware_size};
