//! # ardet-synth
//!
//! Deterministic synthetic AR sessions (spec §6): the data set the ablation, the property
//! tests and the benchmarks run on. One session is
//!
//! 1. a room ([`room`]): floor, ceiling and walls with 3–9 m sides, furniture from OBJ meshes
//!    ([`furniture`]: the project's own 22 COCO categories in `fixtures/furniture/`, loaded
//!    through tobj like any user folder) scaled to real-world sizes, dropped with random yaw
//!    and settled by rapier3d, small objects on tables and counters;
//! 2. a handheld trajectory ([`trajectory`]): 1.2–1.7 m eye height, aimed at furniture, 1 fps,
//!    60–120 frames, portrait / landscape both ways / tilted segments, optionally moving like
//!    a real phone path;
//! 3. VIO output ([`vio`]): drifting pose, noisy gravity, 100–500 sparse points a frame from
//!    parry3d ray casts, expressed in the drifting world;
//! 4. renders ([`raster`]): a z-buffer rasteriser for ids (cheap) and RGB (optional), and
//!    optionally ([`generate::SynthConfig::depth`]) a phone-like metric depth map per frame
//!    ([`depth`]: ARCore Depth API / LiDAR resolution, range, distance-dependent noise,
//!    holes at depth edges and random dropouts), sampled from the same z-buffer;
//! 5. ground truth ([`groundtruth`], [`GtInstance`]) for the original view and for
//!    the true upright virtual view of `ardet-orient`;
//! 6. written in the session format of `ardet-session`, shared with real recordings.
//!
//! With a textured asset library ([`assets`]: `../shared/assets`, metric textured OBJ models
//! of 21 COCO categories with licences and attribution, floor and wall textures; loaded by
//! `obj_textured`), rooms are typed rooms (`layout`: [`room::RoomType`], living room, bedroom, kitchen,
//! dining room, bathroom, office) of textured objects with textured floors and walls
//! ([`generate::FurnitureSource::Assets`], `ardet synth --assets DIR`).
//!
//! Everything is a pure function of the seed: [`rng::SynthRng`] is implemented here, physics
//! is single-threaded with a fixed step count, and [`generate::generate_dataset`] derives one
//! seed per room, so the bytes do not depend on the thread count.
//!
//! Where the paper is silent, the choices are documented on the items: the hold-mode ↔ roll
//! mapping ([`trajectory`]), upright GT restricted to pixels the original camera saw
//! ([`raster::Renderer::render_within`]), `visible_fraction` excluding truncation
//! ([`groundtruth::instances`]), COCO image id = frame index and pose serialisation as
//! quaternion + translation (`ardet_session::coco`, `ardet_session::session`).
//!
//! ```
//! use ardet_synth::generate::{FurnitureSource, SynthConfig, generate_session};
//! let mut config = SynthConfig { furniture: FurnitureSource::Builtin, ..SynthConfig::default() };
//! config.trajectory.frames = [2, 2];
//! config.render.width = 64;
//! config.render.height = 48;
//! let session = generate_session(7, &config)?;
//! assert_eq!(session.frames.len(), 2);
//! let frame = session.frames[0].ar_frame(&session.intrinsics)?;
//! assert!(frame.points_in_world.len() >= 100);
//! assert_eq!(session.gt_upright.as_ref().map(|g| g.len()), Some(2));
//! # Ok::<(), ardet_synth::SynthError>(())
//! ```
#![deny(missing_docs)]

pub mod assets;
pub mod depth;
pub mod error;
pub mod furniture;
pub mod generate;
pub mod groundtruth;
mod layout;
mod material;
pub mod mesh;
mod obj_textured;
pub mod raster;
pub mod render;
pub mod rng;
pub mod room;
mod scene;
pub mod sim_detector;
#[cfg(feature = "proptest")]
pub mod strategies;
pub mod trajectory;
pub mod vio;

pub use ardet_session::GtInstance;
pub use error::{Result, SynthError};
