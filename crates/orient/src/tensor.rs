//! What a detector wants as input ([`TensorSpec`]) and the letterbox that places an image in
//! it ([`letterbox`]).

use ardet_core::UprightView;
use nalgebra::{Affine2, Matrix3};

use crate::error::{OrientError, check_finite};

/// Order of the three colour channels in the tensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ChannelOrder {
    /// Red, green, blue (Ultralytics, most PyTorch models).
    #[default]
    Rgb,
    /// Blue, green, red (YOLOX and other OpenCV-trained models).
    Bgr,
}

impl ChannelOrder {
    /// The tensor channel that receives source channel `c` (0 = red, 1 = green, 2 = blue).
    #[inline]
    pub fn tensor_channel(self, c: usize) -> usize {
        match self {
            ChannelOrder::Rgb => c,
            ChannelOrder::Bgr => 2 - c,
        }
    }
}

/// Memory layout of the tensor (batch size 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Layout {
    /// Planar `[1, 3, H, W]`: three planes of `W·H` values.
    #[default]
    Nchw,
    /// Interleaved `[1, H, W, 3]`.
    Nhwc,
}

/// What a detector wants: size, channel order, layout, normalisation
/// `value = (raw·scale − mean[c]) / std[c]`, and the raw (0–255) value for pixels outside the
/// content or outside the source image.
///
/// `c` in `mean[c]`, `std[c]` is the **tensor** channel: for [`ChannelOrder::Bgr`], `mean[0]`
/// belongs to blue. The normalisation is evaluated in `f32` exactly as written, once per raw
/// value, into a table.
///
/// ```
/// use ardet_orient::{ChannelOrder, TensorSpec};
/// let spec = TensorSpec::yolox(416);
/// assert_eq!((spec.width, spec.channel_order, spec.pad_value), (416, ChannelOrder::Bgr, 114));
/// assert_eq!(spec.normalise(255, 0), 255.0);
/// assert_eq!(TensorSpec::ultralytics(320).normalise(255, 2), 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensorSpec {
    /// Tensor width `W`, pixels.
    pub width: u32,
    /// Tensor height `H`, pixels.
    pub height: u32,
    /// Channel order.
    pub channel_order: ChannelOrder,
    /// Memory layout.
    pub layout: Layout,
    /// Multiplies the raw 0–255 value first.
    pub scale: f32,
    /// Subtracted after scaling, per tensor channel.
    pub mean: [f32; 3],
    /// Divides last, per tensor channel; must be > 0.
    pub std: [f32; 3],
    /// Raw value (0–255) of padding, before normalisation.
    pub pad_value: u8,
}

impl TensorSpec {
    /// Raw 0–255 values (`scale 1`, `mean 0`, `std 1`), RGB, NCHW, pad 0.
    pub fn raw(width: u32, height: u32) -> Self {
        TensorSpec {
            width,
            height,
            channel_order: ChannelOrder::Rgb,
            layout: Layout::Nchw,
            scale: 1.0,
            mean: [0.0; 3],
            std: [1.0; 3],
            pad_value: 0,
        }
    }

    /// YOLOX (`shared/models/README.md`): `size`², NCHW, BGR, raw 0–255, pad 114; letterbox
    /// with [`LetterboxRounding::Floor`] and [`Placement::TopLeft`].
    pub fn yolox(size: u32) -> Self {
        TensorSpec {
            channel_order: ChannelOrder::Bgr,
            pad_value: 114,
            ..TensorSpec::raw(size, size)
        }
    }

    /// Ultralytics YOLOv8/YOLO11: `size`², NCHW, RGB, `/255`, pad 114; letterbox with
    /// [`LetterboxRounding::Round`] and [`Placement::Centered`].
    pub fn ultralytics(size: u32) -> Self {
        TensorSpec {
            scale: 1.0 / 255.0,
            pad_value: 114,
            ..TensorSpec::raw(size, size)
        }
    }

    /// Number of `f32` values: `3·W·H` (`None` if that overflows `usize`).
    pub fn len(&self) -> Option<usize> {
        (self.width as usize)
            .checked_mul(self.height as usize)
            .and_then(|n| n.checked_mul(3))
    }

    /// Whether the tensor has no pixels.
    pub fn is_empty(&self) -> bool {
        self.width == 0 || self.height == 0
    }

    /// `(raw·scale − mean[c]) / std[c]` for tensor channel `c` (0, 1 or 2).
    #[inline]
    pub fn normalise(&self, raw: u8, c: usize) -> f32 {
        (raw as f32 * self.scale - self.mean[c]) / self.std[c]
    }

    /// Checks a non-zero size, finite `scale` and `mean`, finite `std > 0`.
    pub fn validate(&self) -> Result<(), OrientError> {
        if self.is_empty() {
            return Err(OrientError::EmptySize {
                field: "spec".into(),
                width: self.width,
                height: self.height,
            });
        }
        check_finite(|| "spec.scale".into(), self.scale as f64)?;
        for c in 0..3 {
            check_finite(|| format!("spec.mean[{c}]"), self.mean[c] as f64)?;
            let std = check_finite(|| format!("spec.std[{c}]"), self.std[c] as f64)?;
            if std <= 0.0 {
                return Err(OrientError::OutOfRange {
                    field: format!("spec.std[{c}]"),
                    value: std,
                    expected: "(0, inf)",
                });
            }
        }
        Ok(())
    }
}

/// Axis-aligned rectangle of output pixels `[x0, x1) × [y0, y1)` that receives samples;
/// everything else gets pad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct PixelRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelRect {
    /// The whole `width x height` image.
    pub fn full(width: u32, height: u32) -> Self {
        PixelRect {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Columns covered (0 when inverted).
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows covered (0 when inverted).
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Whether it covers no pixel.
    pub fn is_empty(&self) -> bool {
        self.width() == 0 || self.height() == 0
    }

    /// Checks `x0 ≤ x1 ≤ width` and `y0 ≤ y1 ≤ height`, naming `field`.
    pub fn validate(&self, field: &str, width: u32, height: u32) -> Result<(), OrientError> {
        if self.x0 > self.x1 || self.y0 > self.y1 || self.x1 > width || self.y1 > height {
            return Err(OrientError::InvalidRect {
                field: field.into(),
                x0: self.x0,
                y0: self.y0,
                x1: self.x1,
                y1: self.y1,
                width,
                height,
            });
        }
        Ok(())
    }
}

/// Where the letterboxed content sits in the tensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Placement {
    /// At the top-left corner; padding right and bottom (YOLOX).
    #[default]
    TopLeft,
    /// Centred: offset `round(d/2 − 0.1)` for a total padding of `d` pixels, which is
    /// `⌊d/2⌋` (Ultralytics' `LetterBox`: the odd pixel goes right/bottom).
    Centered,
}

/// How the resized content size `(src_w·r, src_h·r)` becomes whole pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LetterboxRounding {
    /// `⌊src·r⌋` (YOLOX's `int(w·r)`).
    #[default]
    Floor,
    /// Round half to even (Ultralytics' Python `round(w·r)`).
    Round,
}

/// Letterbox of a `src_w x src_h` image into a tensor: ratio `r = min(W/src_w, H/src_h)`,
/// the content rectangle and the `tensor_from_src` affine.
///
/// `tensor_from_src` scales each axis by `content size / src size` (what `cv2.resize` to the
/// content size does, so the tensor matches the Python references pixel for pixel); this
/// equals `r` except for the rounding of the content size to whole pixels. Decoders that
/// follow the references divide boxes by `ratio`; [`Letterbox::src_from_tensor`] is the exact
/// inverse of the resampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Letterbox {
    /// `r = min(W/src_w, H/src_h)`.
    pub ratio: f64,
    /// The tensor pixels that receive image content.
    pub content: PixelRect,
    /// Source pixels → tensor pixels.
    pub tensor_from_src: Affine2<f64>,
}

/// The letterbox of a `src_w x src_h` image into `spec`'s tensor.
///
/// YOLOX: `(Placement::TopLeft, LetterboxRounding::Floor)`; Ultralytics:
/// `(Placement::Centered, LetterboxRounding::Round)`. The content size is at least one pixel
/// and at most the tensor's. Zero sizes (source or tensor) give `ratio 0`, an empty content
/// and a singular `tensor_from_src`, which the warp rejects.
///
/// ```
/// use ardet_orient::{letterbox, LetterboxRounding, Placement, PixelRect, TensorSpec};
/// let lb = letterbox(640, 480, &TensorSpec::ultralytics(320), Placement::Centered, LetterboxRounding::Round);
/// assert_eq!(lb.ratio, 0.5);
/// assert_eq!(lb.content, PixelRect { x0: 0, y0: 40, x1: 320, y1: 280 });
/// ```
pub fn letterbox(
    src_w: u32,
    src_h: u32,
    spec: &TensorSpec,
    placement: Placement,
    rounding: LetterboxRounding,
) -> Letterbox {
    if src_w == 0 || src_h == 0 || spec.is_empty() {
        return Letterbox {
            ratio: 0.0,
            content: PixelRect::default(),
            tensor_from_src: Affine2::from_matrix_unchecked(Matrix3::from_diagonal(
                &nalgebra::Vector3::new(0.0, 0.0, 1.0),
            )),
        };
    }
    let (w, h) = (spec.width as f64, spec.height as f64);
    let ratio = (w / src_w as f64).min(h / src_h as f64);
    let size = |src: u32, max: u32| {
        let exact = src as f64 * ratio;
        let whole = match rounding {
            LetterboxRounding::Floor => exact.floor(),
            LetterboxRounding::Round => exact.round_ties_even(),
        };
        whole.clamp(1.0, max as f64) as u32
    };
    let (new_w, new_h) = (size(src_w, spec.width), size(src_h, spec.height));
    let offset = |pad: u32| match placement {
        Placement::TopLeft => 0,
        Placement::Centered => (pad as f64 / 2.0 - 0.1).round_ties_even().max(0.0) as u32,
    };
    let (left, top) = (offset(spec.width - new_w), offset(spec.height - new_h));
    let tensor_from_src = Matrix3::new(
        new_w as f64 / src_w as f64,
        0.0,
        left as f64,
        0.0,
        new_h as f64 / src_h as f64,
        top as f64,
        0.0,
        0.0,
        1.0,
    );
    Letterbox {
        ratio,
        content: PixelRect {
            x0: left,
            y0: top,
            x1: left + new_w,
            y1: top + new_h,
        },
        tensor_from_src: Affine2::from_matrix_unchecked(tensor_from_src),
    }
}

impl Letterbox {
    /// The letterbox of an upright view's canvas (`upright.intrinsics` size) into `spec`.
    pub fn for_upright(
        upright: &UprightView,
        spec: &TensorSpec,
        placement: Placement,
        rounding: LetterboxRounding,
    ) -> Letterbox {
        letterbox(
            upright.intrinsics.width,
            upright.intrinsics.height,
            spec,
            placement,
            rounding,
        )
    }

    /// The composed detector affine `tensor_from_original = tensor_from_upright ·
    /// upright_from_original`, for a letterbox of the upright canvas: pass it with
    /// [`Letterbox::content`] to [`crate::Warper::warp_into_tensor`] to fill the tensor from
    /// the original frame in one pass.
    pub fn tensor_from_original(&self, upright: &UprightView) -> Affine2<f64> {
        self.tensor_from_src * upright.upright_from_original
    }

    /// Tensor pixels → source pixels (`None` for a degenerate letterbox).
    pub fn src_from_tensor(&self) -> Option<Affine2<f64>> {
        self.tensor_from_src
            .matrix()
            .try_inverse()
            .map(Affine2::from_matrix_unchecked)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    #[test]
    fn yolox_letterbox_is_floor_top_left() {
        let spec = TensorSpec::yolox(416);
        let lb = letterbox(
            640,
            480,
            &spec,
            Placement::TopLeft,
            LetterboxRounding::Floor,
        );
        assert_eq!(lb.ratio, 0.65);
        assert_eq!(lb.content, PixelRect::full(416, 312));
        // A portrait photo 810x1080: r = 416/1080, width floor(810·r) = floor(312) = 312.
        let lb = letterbox(
            810,
            1080,
            &spec,
            Placement::TopLeft,
            LetterboxRounding::Floor,
        );
        assert_eq!(lb.content, PixelRect::full(312, 416));
        // 333x500: r = 0.832, width 277.056 -> 277.
        let lb = letterbox(
            333,
            500,
            &spec,
            Placement::TopLeft,
            LetterboxRounding::Floor,
        );
        assert_eq!(lb.content, PixelRect::full(277, 416));
        let p = lb
            .tensor_from_src
            .transform_point(&Point2::new(333.0, 500.0));
        assert!((p - Point2::new(277.0, 416.0)).norm() < 1e-12);
    }

    #[test]
    fn ultralytics_letterbox_is_round_centred() {
        let spec = TensorSpec::ultralytics(320);
        // 333x500: r = 0.64, new (213.12 -> 213, 320), dw = 107, left = round(53.4) = 53.
        let lb = letterbox(
            333,
            500,
            &spec,
            Placement::Centered,
            LetterboxRounding::Round,
        );
        assert_eq!(
            lb.content,
            PixelRect {
                x0: 53,
                y0: 0,
                x1: 266,
                y1: 320
            }
        );
        // dh = 41 -> top = round(20.4) = 20 (the odd pixel goes to the bottom).
        let lb = letterbox(
            1000,
            559,
            &spec,
            Placement::Centered,
            LetterboxRounding::Round,
        );
        // r = 0.32, new h = round(178.88) = 179, dh = 141, top = round(70.4) = 70.
        assert_eq!(lb.content.y0, 70);
        assert_eq!(lb.content.height(), 179);
        // Python's round is half-to-even: r = 0.5, 5·0.5 = 2.5 -> 2 and 7·0.5 = 3.5 -> 4.
        let five = TensorSpec::ultralytics(5);
        let lb = letterbox(5, 10, &five, Placement::TopLeft, LetterboxRounding::Round);
        assert_eq!(lb.content, PixelRect::full(2, 5));
        let lb = letterbox(7, 10, &five, Placement::TopLeft, LetterboxRounding::Round);
        assert_eq!(lb.content, PixelRect::full(4, 5));
    }

    #[test]
    fn degenerate_letterbox_is_empty() {
        let lb = letterbox(
            0,
            10,
            &TensorSpec::raw(8, 8),
            Placement::Centered,
            LetterboxRounding::Round,
        );
        assert!(lb.content.is_empty());
        assert!(lb.src_from_tensor().is_none());
        let lb = letterbox(
            10,
            10,
            &TensorSpec::raw(0, 8),
            Placement::TopLeft,
            LetterboxRounding::Floor,
        );
        assert_eq!(lb.ratio, 0.0);
    }

    #[test]
    fn spec_validation() {
        assert!(TensorSpec::raw(3, 3).validate().is_ok());
        assert!(matches!(
            TensorSpec::raw(0, 3).validate(),
            Err(OrientError::EmptySize { .. })
        ));
        let mut spec = TensorSpec::raw(3, 3);
        spec.std[1] = 0.0;
        assert!(matches!(
            spec.validate(),
            Err(OrientError::OutOfRange { ref field, .. }) if field == "spec.std[1]"
        ));
        spec.std[1] = 1.0;
        spec.mean[2] = f32::NAN;
        assert!(matches!(
            spec.validate(),
            Err(OrientError::NonFinite { ref field, .. }) if field == "spec.mean[2]"
        ));
    }

    #[test]
    fn normalisation_hand_computed() {
        let spec = TensorSpec {
            scale: 1.0 / 255.0,
            mean: [0.485, 0.456, 0.406],
            std: [0.229, 0.224, 0.225],
            ..TensorSpec::raw(1, 1)
        };
        assert_eq!(spec.normalise(255, 0), (1.0 - 0.485) / 0.229);
        assert_eq!(spec.normalise(0, 2), -0.406 / 0.225);
        assert_eq!(ChannelOrder::Bgr.tensor_channel(0), 2);
        assert_eq!(ChannelOrder::Rgb.tensor_channel(0), 0);
    }
}
