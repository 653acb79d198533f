//! # ardet-orient
//!
//! Orientation correction (paper §3.1, spec §5.1): the roll `θ` from gravity, the virtual
//! upright camera (`K'`, `world_from_virtual`), the affine `A = K'·Rz(θ)·K⁻¹` between the
//! original and upright pixels, canvas policies, box mapping both ways, and one fused
//! bilinear warp from the original RGB frame straight into a detector's input tensor
//! (rotation, resize, letterbox, channel order, layout and normalisation in a single pass,
//! no intermediate image).
//!
//! - [`roll_from_gravity`]: `θ = atan2(gx, gy)`, undefined near the vertical;
//!   [`GravityOrientation`] keeps the previous `θ` then and implements
//!   [`ardet_core::Orientation`].
//! - [`upright_view`]: the pure map from `(K, world_from_camera, θ, Canvas)` to the
//!   [`ardet_core::UprightView`]; the synthetic generator uses it for upright ground truth.
//! - [`letterbox`] and [`Warper`]: the detector input. The affine for a detector is
//!   `tensor_from_original = tensor_from_upright · upright_from_original`
//!   ([`Letterbox::tensor_from_original`]; [`Warper::warp_upright_into_tensor`] does it all).
//! - Boxes: [`ardet_core::BBox::mapped`] with `upright_from_original` /
//!   `original_from_upright` (the axis-aligned hull of the mapped corners).
//!
//! Conventions: OpenCV camera (x right, y down, z forward), `virtual_from_camera = Rz(θ)`,
//! pixel centres at +0.5. Where the paper is silent, the choices are documented on
//! [`upright_view`] (`K'`), [`Canvas`] (placement), [`letterbox`] (per-axis scale) and the
//! [`warp`] module (border rule and fixed-point arithmetic).
//!
//! ```
//! use ardet_core::{ArFrame, BBox, Gravity, ImageView, Intrinsics, Orientation};
//! use ardet_orient::{GravityOrientation, LetterboxRounding, Placement, TensorSpec, Warper};
//! use nalgebra::{Isometry3, Vector3};
//!
//! let (w, h) = (640u32, 480u32);
//! let pixels = vec![90u8; (3 * w * h) as usize];
//! let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, w, h)?;
//! // The device is held in landscape: gravity points to the image's right edge.
//! let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::x()))
//!     .with_image(ImageView::rgb8(&pixels, w, h)?);
//!
//! let mut orientation = GravityOrientation::default();
//! let upright = orientation.upright(&frame)?;
//! assert_eq!((upright.intrinsics.width, upright.intrinsics.height), (480, 640));
//!
//! // YOLOX input, straight from the original frame.
//! let spec = TensorSpec::yolox(416);
//! let mut tensor = vec![0.0f32; 3 * 416 * 416];
//! let mut warper = Warper::new();
//! let lb = warper.warp_upright_into_tensor(
//!     frame.image.as_ref().unwrap(), &upright, &spec, Placement::TopLeft, LetterboxRounding::Floor, &mut tensor)?;
//! assert_eq!(lb.content.x1, 312); // 480·0.65
//!
//! // A box found in the upright image, back in the original frame.
//! let in_upright = BBox::new(100.0, 200.0, 180.0, 260.0)?;
//! let in_original = in_upright.mapped(&upright.original_from_upright);
//! assert!((in_original.x0 - 200.0).abs() < 1e-9 && (in_original.y0 - 300.0).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod error;
mod roll;
mod tensor;
mod upright;
pub mod warp;

pub use error::OrientError;
pub use roll::{DEFAULT_MIN_TILT_DEG, GravityOrientation, OrientConfig, roll_from_gravity};
pub use tensor::{
    ChannelOrder, Layout, Letterbox, LetterboxRounding, PixelRect, Placement, TensorSpec, letterbox,
};
pub use upright::{Canvas, MAX_SIDE, upright_view};
pub use warp::Warper;
