//! What a model's input tensor expects, and how the upright image is placed in it.
//!
//! The tensor description ([`TensorSpec`]: size, channel order, layout, normalisation, pad) and
//! the letterbox come from `ardet-orient`, whose fused warp writes the tensor; this module adds
//! what only a detector needs to know: how each model family resizes ([`Resize`]) and the
//! tensor's element type. Each family's preset (`InputSpec::yolox`, …) lives in its file under
//! `families/`.

use ardet_orient::{Letterbox, LetterboxRounding, PixelRect, Placement, TensorSpec, letterbox};
use nalgebra::{Affine2, Matrix3};

use crate::error::{Error, Result};

/// The tensor's element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementType {
    /// `float32`.
    F32,
    /// `uint8` (TF-OD-API `image_tensor`): the warped values are rounded and clamped to 0–255.
    U8,
}

/// How the upright image is resized into the tensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resize {
    /// Aspect-preserving letterbox, `r = min(W/w, H/h)` (see [`ardet_orient::letterbox`]).
    Letterbox {
        /// Top-left (YOLOX) or centred (Ultralytics).
        placement: Placement,
        /// Floor (YOLOX) or round-half-even (Ultralytics) content size.
        rounding: LetterboxRounding,
    },
    /// Stretched over the whole tensor, aspect not preserved (TF-OD-API
    /// `fixed_shape_resizer`, the paper's SSD MobileNet v1 at 300x300).
    Stretch,
}

/// Everything the preprocessing needs to write one model's input tensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputSpec {
    /// Size, channel order, layout, normalisation and padding.
    pub tensor: TensorSpec,
    /// Letterbox or stretch.
    pub resize: Resize,
    /// float32 or uint8.
    pub element: ElementType,
}

impl InputSpec {
    /// Number of tensor elements, `3·W·H`.
    pub fn len(&self) -> usize {
        self.tensor.len().unwrap_or(0)
    }

    /// Whether the tensor has no element (never true for a validated spec).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(width, height)` of the tensor.
    pub fn size(&self) -> (u32, u32) {
        (self.tensor.width, self.tensor.height)
    }

    /// The tensor shape, `[1, 3, H, W]` or `[1, H, W, 3]`.
    pub fn shape(&self) -> [usize; 4] {
        let (w, h) = (self.tensor.width as usize, self.tensor.height as usize);
        match self.tensor.layout {
            ardet_orient::Layout::Nchw => [1, 3, h, w],
            ardet_orient::Layout::Nhwc => [1, h, w, 3],
        }
    }

    /// Rejects a size outside `1..=16384` and what [`TensorSpec::validate`] rejects.
    pub fn validate(&self) -> Result<()> {
        let (w, h) = self.size();
        if !(1..=1 << 14).contains(&w) || !(1..=1 << 14).contains(&h) {
            return Err(Error::InvalidConfig {
                field: "input.tensor size".into(),
                reason: format!("{w}x{h} is not in 1..=16384"),
            });
        }
        self.tensor
            .validate()
            .map_err(|source| Error::Preprocess { source })
    }

    /// Where a `canvas_width x canvas_height` upright image lands in the tensor.
    pub fn letterbox(&self, canvas_width: u32, canvas_height: u32) -> Result<Letterbox> {
        if canvas_width == 0 || canvas_height == 0 {
            return Err(Error::InvalidView {
                reason: format!("empty upright canvas {canvas_width}x{canvas_height}"),
            });
        }
        Ok(match self.resize {
            Resize::Letterbox {
                placement,
                rounding,
            } => letterbox(
                canvas_width,
                canvas_height,
                &self.tensor,
                placement,
                rounding,
            ),
            Resize::Stretch => {
                let (w, h) = self.size();
                let sx = w as f64 / canvas_width as f64;
                let sy = h as f64 / canvas_height as f64;
                Letterbox {
                    ratio: sx.min(sy),
                    content: PixelRect::full(w, h),
                    tensor_from_src: Affine2::from_matrix_unchecked(Matrix3::new(
                        sx, 0.0, 0.0, 0.0, sy, 0.0, 0.0, 0.0, 1.0,
                    )),
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::OutputLayout;

    #[test]
    fn family_presets_follow_the_model_readme() {
        let y = InputSpec::yolox(416, 416);
        assert_eq!(y.tensor.channel_order, ardet_orient::ChannelOrder::Bgr);
        assert_eq!((y.tensor.scale, y.tensor.pad_value), (1.0, 114));
        let u = InputSpec::ultralytics(320, 320);
        assert_eq!(u.tensor.channel_order, ardet_orient::ChannelOrder::Rgb);
        assert_eq!(u.tensor.normalise(255, 0), 1.0);
        assert_eq!(u.shape(), [1, 3, 320, 320]);
        let s = InputSpec::tf_ssd(300, 300);
        assert_eq!(
            (s.element, s.resize, s.shape()),
            (ElementType::U8, Resize::Stretch, [1, 300, 300, 3])
        );
        let f = InputSpec::for_layout(
            &OutputLayout::YOLOX,
            64,
            32,
            ardet_orient::Layout::Nhwc,
            ElementType::F32,
        );
        assert_eq!(
            (f.size(), f.tensor.layout, f.len()),
            ((64, 32), ardet_orient::Layout::Nhwc, 3 * 64 * 32)
        );
    }

    #[test]
    fn letterbox_and_stretch_geometry() {
        // YOLOX 640x480 into 416: r = 0.65, content 416x312 at the top-left.
        let lb = InputSpec::yolox(416, 416).letterbox(640, 480).unwrap();
        assert_eq!(lb.content, PixelRect::full(416, 312));
        // Ultralytics 640x480 into 320: content 320x240 at top = round(40 − 0.1) = 40.
        let lb = InputSpec::ultralytics(320, 320)
            .letterbox(640, 480)
            .unwrap();
        assert_eq!((lb.content.y0, lb.content.y1), (40, 280));
        // Stretch: independent scales, the whole tensor.
        let lb = InputSpec::tf_ssd(300, 300).letterbox(600, 150).unwrap();
        assert_eq!(lb.content, PixelRect::full(300, 300));
        let m = lb.tensor_from_src.matrix();
        assert_eq!((m[(0, 0)], m[(1, 1)]), (0.5, 2.0));
        assert!(InputSpec::tf_ssd(300, 300).letterbox(0, 10).is_err());
    }

    #[test]
    fn validation_names_the_field() {
        let mut s = InputSpec::ultralytics(320, 320);
        assert!(s.validate().is_ok());
        s.tensor.std[2] = 0.0;
        assert!(s.validate().unwrap_err().to_string().contains("std[2]"));
        let s = InputSpec::ultralytics(0, 320);
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("tensor size")
        );
    }
}
