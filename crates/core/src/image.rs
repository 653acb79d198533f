//! Borrowed camera images in the layouts phones deliver (spec §5.1.7): packed RGB8, RGBA8 and
//! BGRA8, and 4:2:0 YUV — NV12 (ARKit's `capturedImage`), NV21 (Android's camera default),
//! I420, and the general `YUV_420_888` of ARCore's `Frame.acquireCameraImage` with explicit
//! row and pixel strides for every plane.
//!
//! Nothing is converted here: the fused warp of `ardet-orient` reads these planes directly in
//! its one rotate+resize+normalise pass. [`YuvColor::to_rgb`] is the one YUV → RGB rule both
//! that warp and any reference use.

use crate::error::{Error, Result};

/// The memory layout of an [`ImageView`]'s pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PixelFormat {
    /// Interleaved `R G B`, one byte each.
    Rgb8,
    /// Interleaved `R G B A` (alpha ignored).
    Rgba8,
    /// Interleaved `B G R A` (alpha ignored): Metal's, Unity's and ARKit's converted buffers.
    Bgra8,
    /// 4:2:0, a Y plane and one interleaved `U V` plane (ARKit's bi-planar
    /// `kCVPixelFormatType_420YpCbCr8BiPlanar*`).
    Nv12,
    /// 4:2:0, a Y plane and one interleaved `V U` plane (Android's `NV21`).
    Nv21,
    /// 4:2:0, three planes Y, U, V (`YV12` is I420 with the U and V planes swapped: pass them
    /// to [`ImageView::i420`] in U, V order).
    I420,
    /// 4:2:0 with arbitrary row and pixel strides per plane (Android's `YUV_420_888`).
    Yuv420,
}

/// The YUV → RGB matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum YuvMatrix {
    /// ITU-R BT.601 (`Kr = 0.299`, `Kb = 0.114`): SD video, JPEG, Android's camera.
    Bt601,
    /// ITU-R BT.709 (`Kr = 0.2126`, `Kb = 0.0722`): HD video, ARKit's `capturedImage`.
    Bt709,
}

/// The YUV value range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum YuvRange {
    /// "Video" or "limited" range: Y in `[16, 235]`, U and V in `[16, 240]`.
    Video,
    /// Full range: Y, U and V in `[0, 255]`.
    Full,
}

/// How a YUV image's values map to RGB: the matrix and the range.
///
/// The conversion is integer arithmetic with 20 fractional bits, rounded and saturated:
/// `R = sat((cy·(Y − y0) + cvr·(V − 128) + 2^19) >> 20)`,
/// `G = sat((cy·(Y − y0) + cvg·(V − 128) + cug·(U − 128) + 2^19) >> 20)`,
/// `B = sat((cy·(Y − y0) + cub·(U − 128) + 2^19) >> 20)`, with `Y − y0` clamped at 0.
/// For BT.601 video range the coefficients are OpenCV's (`ITUR_BT_601_*` of
/// `cv::cvtColor(COLOR_YUV2RGB_NV12)`, which rounds the standard's to three decimals), so the
/// result equals OpenCV's bit for bit; the other three are the standard's exact values
/// (`cvr = 2(1 − Kr)·s`, `cub = 2(1 − Kb)·s`, `cug = −2Kb(1 − Kb)/Kg·s`,
/// `cvg = −2Kr(1 − Kr)/Kg·s`, `cy = 255/219` and `s = 255/224` in video range, 1 in full
/// range) rounded to `2^−20`.
///
/// ```
/// use ardet_core::YuvColor;
/// // Video-range black, white and mid-grey.
/// assert_eq!(YuvColor::BT601_VIDEO.to_rgb(16, 128, 128), [0, 0, 0]);
/// assert_eq!(YuvColor::BT601_VIDEO.to_rgb(235, 128, 128), [255, 255, 255]);
/// assert_eq!(YuvColor::BT709_FULL.to_rgb(128, 128, 128), [128, 128, 128]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct YuvColor {
    /// The matrix.
    pub matrix: YuvMatrix,
    /// The range.
    pub range: YuvRange,
}

/// The integer coefficients of one [`YuvColor`] (20 fractional bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct YuvCoefficients {
    /// Luma offset `y0` (16 in video range, 0 in full range).
    pub y0: i32,
    /// Luma gain.
    pub cy: i32,
    /// V → R.
    pub cvr: i32,
    /// V → G.
    pub cvg: i32,
    /// U → G.
    pub cug: i32,
    /// U → B.
    pub cub: i32,
}

/// Fractional bits of [`YuvCoefficients`].
pub const YUV_SHIFT: u32 = 20;

impl YuvColor {
    /// BT.601, video range (OpenCV's `COLOR_YUV2RGB_NV12` / `_NV21` / `_I420`).
    pub const BT601_VIDEO: YuvColor = YuvColor {
        matrix: YuvMatrix::Bt601,
        range: YuvRange::Video,
    };
    /// BT.601, full range (JPEG's YCbCr).
    pub const BT601_FULL: YuvColor = YuvColor {
        matrix: YuvMatrix::Bt601,
        range: YuvRange::Full,
    };
    /// BT.709, video range (`kCVPixelFormatType_420YpCbCr8BiPlanarVideoRange`).
    pub const BT709_VIDEO: YuvColor = YuvColor {
        matrix: YuvMatrix::Bt709,
        range: YuvRange::Video,
    };
    /// BT.709, full range (`kCVPixelFormatType_420YpCbCr8BiPlanarFullRange`, ARKit).
    pub const BT709_FULL: YuvColor = YuvColor {
        matrix: YuvMatrix::Bt709,
        range: YuvRange::Full,
    };

    /// The integer coefficients (see the type's docs for where they come from).
    pub const fn coefficients(self) -> YuvCoefficients {
        const fn c(y0: i32, [cy, cvr, cvg, cug, cub]: [i32; 5]) -> YuvCoefficients {
            YuvCoefficients {
                y0,
                cy,
                cvr,
                cvg,
                cug,
                cub,
            }
        }
        match (self.matrix, self.range) {
            (YuvMatrix::Bt601, YuvRange::Video) => {
                c(16, [1_220_542, 1_673_527, -852_492, -409_993, 2_116_026])
            }
            (YuvMatrix::Bt601, YuvRange::Full) => {
                c(0, [1_048_576, 1_470_104, -748_826, -360_853, 1_858_077])
            }
            (YuvMatrix::Bt709, YuvRange::Video) => {
                c(16, [1_220_945, 1_879_825, -558_796, -223_607, 2_215_014])
            }
            (YuvMatrix::Bt709, YuvRange::Full) => {
                c(0, [1_048_576, 1_651_297, -490_864, -196_424, 1_945_738])
            }
        }
    }

    /// One pixel's RGB (see the type's docs for the rule).
    #[inline]
    pub fn to_rgb(self, y: u8, u: u8, v: u8) -> [u8; 3] {
        self.coefficients().to_rgb(y, u, v)
    }
}

impl YuvCoefficients {
    /// One pixel's RGB: [`YuvColor`]'s rule with these coefficients.
    #[inline(always)]
    pub fn to_rgb(&self, y: u8, u: u8, v: u8) -> [u8; 3] {
        let luma = (y as i32 - self.y0).max(0) * self.cy + (1 << (YUV_SHIFT - 1));
        let (u, v) = (u as i32 - 128, v as i32 - 128);
        let sat = |x: i32| (x >> YUV_SHIFT).clamp(0, 255) as u8;
        [
            sat(luma + self.cvr * v),
            sat(luma + self.cvg * v + self.cug * u),
            sat(luma + self.cub * u),
        ]
    }
}

/// One plane of a YUV image: `data[row·row_stride + col·pixel_stride]` is sample `(col, row)`.
///
/// For NV12 the U plane is the interleaved chroma buffer with `pixel_stride = 2` and the V plane
/// the same buffer from its second byte, as ARCore's `YUV_420_888` planes are on most phones.
#[derive(Debug, Clone, Copy)]
pub struct Plane<'a> {
    /// The plane's bytes, from its first sample.
    pub data: &'a [u8],
    /// Bytes from one row to the next.
    pub row_stride: usize,
    /// Bytes from one sample to the next within a row (1 for planar, 2 for interleaved).
    pub pixel_stride: usize,
}

impl<'a> Plane<'a> {
    /// A plane.
    pub fn new(data: &'a [u8], row_stride: usize, pixel_stride: usize) -> Self {
        Plane {
            data,
            row_stride,
            pixel_stride,
        }
    }

    /// Checks that `width × height` samples fit: `pixel_stride ≥ 1`,
    /// `row_stride ≥ pixel_stride·(width − 1) + 1` and
    /// `len ≥ row_stride·(height − 1) + pixel_stride·(width − 1) + 1`, with checked arithmetic.
    fn validate(&self, name: &'static str, width: u32, height: u32) -> Result<()> {
        let fail = |field: &'static str, reason: String| {
            Err(Error::ImagePlane {
                plane: name,
                field,
                reason,
            })
        };
        if self.pixel_stride == 0 {
            return fail("pixel_stride", "is 0".into());
        }
        let row = self
            .pixel_stride
            .checked_mul(width as usize - 1)
            .and_then(|n| n.checked_add(1));
        let Some(row) = row.filter(|&row| row <= self.row_stride) else {
            return fail(
                "row_stride",
                format!(
                    "{} is less than the {} bytes of a row of {width} samples {} bytes apart",
                    self.row_stride,
                    row.map_or("overflowing".into(), |r| r.to_string()),
                    self.pixel_stride
                ),
            );
        };
        let needed = self
            .row_stride
            .checked_mul(height as usize - 1)
            .and_then(|n| n.checked_add(row));
        match needed {
            Some(needed) if needed <= self.data.len() => Ok(()),
            needed => fail(
                "data",
                format!(
                    "holds {} bytes, but {width}x{height} samples with row_stride {} and \
                     pixel_stride {} need {}",
                    self.data.len(),
                    self.row_stride,
                    self.pixel_stride,
                    needed.map_or("more than usize::MAX".into(), |n| n.to_string())
                ),
            ),
        }
    }

    /// Sample `(col, row)`; the caller keeps it inside the validated size.
    #[inline(always)]
    pub fn at(&self, col: usize, row: usize) -> u8 {
        self.data[row * self.row_stride + col * self.pixel_stride]
    }
}

/// The pixels of an [`ImageView`], by layout.
#[derive(Debug, Clone, Copy)]
pub enum Pixels<'a> {
    /// Interleaved 8-bit pixels: `data[y·stride + x·bytes_per_pixel + rgb[c]]` is channel `c`
    /// (R, G, B) of pixel `(x, y)`.
    Packed {
        /// The bytes, from the first pixel.
        data: &'a [u8],
        /// Bytes per row.
        stride: usize,
        /// 3 (RGB8) or 4 (RGBA8, BGRA8).
        bytes_per_pixel: usize,
        /// Byte offsets of R, G and B within a pixel.
        rgb: [usize; 3],
    },
    /// 4:2:0 YUV: chroma sample `(x/2, y/2)` (integer division) belongs to pixel `(x, y)`;
    /// the chroma planes are `⌈width/2⌉ × ⌈height/2⌉`.
    Yuv420 {
        /// Luma, `width × height`.
        y: Plane<'a>,
        /// Cb.
        u: Plane<'a>,
        /// Cr.
        v: Plane<'a>,
        /// Matrix and range.
        color: YuvColor,
    },
}

/// A borrowed camera image in any [`PixelFormat`], its sizes and strides validated.
///
/// ```
/// use ardet_core::{ImageView, PixelFormat, YuvColor};
/// let (w, h) = (4u32, 2u32);
/// let y = [16u8, 60, 120, 235, 16, 60, 120, 235];
/// let uv = [128u8, 128, 128, 128]; // one U V pair per 2x2 block: grey
/// let nv12 = ImageView::nv12(&y, 4, &uv, 4, w, h, YuvColor::BT601_VIDEO)?;
/// assert_eq!(nv12.format(), PixelFormat::Nv12);
/// assert_eq!(nv12.rgb_at(3, 1), [255, 255, 255]);
/// // A chroma plane one byte short is refused, naming the plane and the field.
/// let e = ImageView::nv12(&y, 4, &uv[..3], 4, w, h, YuvColor::BT601_VIDEO).unwrap_err();
/// assert!(e.to_string().contains("plane uv") && e.to_string().contains("data"), "{e}");
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ImageView<'a> {
    width: u32,
    height: u32,
    format: PixelFormat,
    pixels: Pixels<'a>,
}

impl<'a> ImageView<'a> {
    /// A tightly packed RGB8 view (`stride = 3 · width`).
    pub fn rgb8(data: &'a [u8], width: u32, height: u32) -> Result<Self> {
        Self::rgb8_with_stride(data, width, height, 3 * width as usize)
    }

    /// An RGB8 view with an explicit row stride in bytes (≥ `3 · width`).
    pub fn rgb8_with_stride(
        data: &'a [u8],
        width: u32,
        height: u32,
        stride: usize,
    ) -> Result<Self> {
        Self::packed(data, width, height, stride, PixelFormat::Rgb8, 3, [0, 1, 2])
    }

    /// An RGBA8 view (row stride in bytes, ≥ `4 · width`); alpha is ignored.
    pub fn rgba8(data: &'a [u8], width: u32, height: u32, stride: usize) -> Result<Self> {
        Self::packed(
            data,
            width,
            height,
            stride,
            PixelFormat::Rgba8,
            4,
            [0, 1, 2],
        )
    }

    /// A BGRA8 view (row stride in bytes, ≥ `4 · width`); alpha is ignored.
    pub fn bgra8(data: &'a [u8], width: u32, height: u32, stride: usize) -> Result<Self> {
        Self::packed(
            data,
            width,
            height,
            stride,
            PixelFormat::Bgra8,
            4,
            [2, 1, 0],
        )
    }

    fn packed(
        data: &'a [u8],
        width: u32,
        height: u32,
        stride: usize,
        format: PixelFormat,
        bytes_per_pixel: usize,
        rgb: [usize; 3],
    ) -> Result<Self> {
        let row = bytes_per_pixel * width as usize;
        // Checked: a hostile stride or height must not wrap into a small `needed`.
        let needed = match height {
            0 => Some(0),
            h => stride
                .checked_mul(h as usize - 1)
                .and_then(|n| n.checked_add(row)),
        };
        if width == 0 || height == 0 || stride < row || needed.is_none_or(|n| data.len() < n) {
            return Err(Error::ImageSize {
                width,
                height,
                stride,
                needed: needed.unwrap_or(usize::MAX),
                len: data.len(),
            });
        }
        Ok(ImageView {
            width,
            height,
            format,
            pixels: Pixels::Packed {
                data,
                stride,
                bytes_per_pixel,
                rgb,
            },
        })
    }

    /// NV12: a Y plane (`y_stride` bytes per row) and an interleaved `U V` plane
    /// (`uv_stride` bytes per row, `⌈height/2⌉` rows of `⌈width/2⌉` pairs).
    #[allow(clippy::too_many_arguments)] // the planes of the format, as the platforms name them
    pub fn nv12(
        y: &'a [u8],
        y_stride: usize,
        uv: &'a [u8],
        uv_stride: usize,
        width: u32,
        height: u32,
        color: YuvColor,
    ) -> Result<Self> {
        let (y, (u, v)) = Self::semi_planar(y, y_stride, uv, uv_stride, width, height)?;
        Self::yuv(PixelFormat::Nv12, y, u, v, width, height, color)
    }

    /// NV21: as [`ImageView::nv12`] with the chroma pairs in `V U` order.
    #[allow(clippy::too_many_arguments)]
    pub fn nv21(
        y: &'a [u8],
        y_stride: usize,
        vu: &'a [u8],
        vu_stride: usize,
        width: u32,
        height: u32,
        color: YuvColor,
    ) -> Result<Self> {
        let (y, (v, u)) = Self::semi_planar(y, y_stride, vu, vu_stride, width, height)?;
        Self::yuv(PixelFormat::Nv21, y, u, v, width, height, color)
    }

    /// I420: three planes Y, U, V, each with its own row stride (chroma planes
    /// `⌈width/2⌉ × ⌈height/2⌉`).
    #[allow(clippy::too_many_arguments)]
    pub fn i420(
        y: &'a [u8],
        y_stride: usize,
        u: &'a [u8],
        u_stride: usize,
        v: &'a [u8],
        v_stride: usize,
        width: u32,
        height: u32,
        color: YuvColor,
    ) -> Result<Self> {
        Self::yuv(
            PixelFormat::I420,
            Plane::new(y, y_stride, 1),
            Plane::new(u, u_stride, 1),
            Plane::new(v, v_stride, 1),
            width,
            height,
            color,
        )
    }

    /// Android's `YUV_420_888`: three planes with the row and pixel strides
    /// `Image.getPlanes()[i].getRowStride()` / `getPixelStride()` report (the U and V planes
    /// may overlap in memory, as they do when the buffer is really NV21).
    pub fn yuv_420_888(
        y: Plane<'a>,
        u: Plane<'a>,
        v: Plane<'a>,
        width: u32,
        height: u32,
        color: YuvColor,
    ) -> Result<Self> {
        Self::yuv(PixelFormat::Yuv420, y, u, v, width, height, color)
    }

    /// The Y plane and the two chroma planes (first and second byte of each pair) of NV12 /
    /// NV21.
    fn semi_planar(
        y: &'a [u8],
        y_stride: usize,
        chroma: &'a [u8],
        chroma_stride: usize,
        width: u32,
        height: u32,
    ) -> Result<(Plane<'a>, (Plane<'a>, Plane<'a>))> {
        let pairs = Self::interleaved_chroma(chroma, chroma_stride, width, height)?;
        Ok((Plane::new(y, y_stride, 1), pairs))
    }

    /// The two chroma planes of an interleaved chroma buffer (validated as one plane of
    /// `⌈width/2⌉` pairs, so its errors name `uv`).
    fn interleaved_chroma(
        data: &'a [u8],
        stride: usize,
        width: u32,
        height: u32,
    ) -> Result<(Plane<'a>, Plane<'a>)> {
        check_sides(width, height)?;
        let pairs = Plane::new(data, stride, 2);
        // Both bytes of the last pair must exist: validate the plane as 2·⌈w/2⌉ bytes wide.
        Plane::new(data, stride, 1).validate("uv", 2 * width.div_ceil(2), height.div_ceil(2))?;
        let second = Plane::new(data.get(1..).unwrap_or(&[]), stride, 2);
        Ok((pairs, second))
    }

    fn yuv(
        format: PixelFormat,
        y: Plane<'a>,
        u: Plane<'a>,
        v: Plane<'a>,
        width: u32,
        height: u32,
        color: YuvColor,
    ) -> Result<Self> {
        check_sides(width, height)?;
        y.validate("y", width, height)?;
        let (cw, ch) = (width.div_ceil(2), height.div_ceil(2));
        u.validate("u", cw, ch)?;
        v.validate("v", cw, ch)?;
        Ok(ImageView {
            width,
            height,
            format,
            pixels: Pixels::Yuv420 { y, u, v, color },
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The layout the view was made with.
    pub fn format(&self) -> PixelFormat {
        self.format
    }

    /// The planes, for readers that handle each layout (the fused warp).
    pub fn pixels(&self) -> Pixels<'a> {
        self.pixels
    }

    /// Row stride in bytes of the first plane (the packed pixels, or Y).
    pub fn stride(&self) -> usize {
        match self.pixels {
            Pixels::Packed { stride, .. } => stride,
            Pixels::Yuv420 { y, .. } => y.row_stride,
        }
    }

    /// The raw bytes of the first plane (the packed pixels, or Y).
    pub fn data(&self) -> &'a [u8] {
        match self.pixels {
            Pixels::Packed { data, .. } => data,
            Pixels::Yuv420 { y, .. } => y.data,
        }
    }

    /// Row `y` of an RGB8 view (`3 · width` bytes); `None` for every other format.
    pub fn rgb8_row(&self, y: u32) -> Option<&'a [u8]> {
        match self.pixels {
            Pixels::Packed {
                data,
                stride,
                bytes_per_pixel: 3,
                rgb: [0, 1, 2],
            } if y < self.height => {
                let start = y as usize * stride;
                data.get(start..start + 3 * self.width as usize)
            }
            _ => None,
        }
    }

    /// The RGB value of pixel `(x, y)` (YUV converted by [`YuvColor::to_rgb`]), or black
    /// outside the image.
    pub fn rgb_at(&self, x: u32, y: u32) -> [u8; 3] {
        if x >= self.width || y >= self.height {
            return [0; 3];
        }
        let (x, y) = (x as usize, y as usize);
        match self.pixels {
            Pixels::Packed {
                data,
                stride,
                bytes_per_pixel,
                rgb,
            } => rgb.map(|c| data[y * stride + x * bytes_per_pixel + c]),
            Pixels::Yuv420 {
                y: luma,
                u,
                v,
                color,
            } => color.to_rgb(luma.at(x, y), u.at(x / 2, y / 2), v.at(x / 2, y / 2)),
        }
    }
}

fn check_sides(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::ImagePlane {
            plane: "y",
            field: "width/height",
            reason: format!("{width}x{height} is empty"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opencv_bt601_corner_values() {
        let c = YuvColor::BT601_VIDEO;
        assert_eq!(c.to_rgb(16, 128, 128), [0, 0, 0]);
        assert_eq!(c.to_rgb(235, 128, 128), [255, 255, 255]);
        // Y below 16 clamps to black rather than going negative.
        assert_eq!(c.to_rgb(0, 128, 128), [0, 0, 0]);
        // Hand-computed: Y=81 U=90 V=240: luma = 65·1220542 + 2^19 = 79859518;
        // R = (79859518 + 112·1673527) >> 20 = 267294542 >> 20 = 254;
        // G = (79859518 − 112·852492 + 38·409993) >> 20 = −39852 >> 20 → 0;
        // B = (79859518 − 38·2116026) >> 20 = −549470 >> 20 → 0.
        assert_eq!(c.to_rgb(81, 90, 240), [254, 0, 0]);
        // Y=145 U=54 V=34: luma = 129·1220542 + 2^19 = 157974206;
        // R = (157974206 − 94·1673527) >> 20 = 662668 >> 20 = 0;
        // G = (157974206 + 94·852492 + 74·409993) >> 20 = 268447936 >> 20 = 256 → 255;
        // B = (157974206 − 74·2116026) >> 20 = 1388282 >> 20 = 1.
        assert_eq!(c.to_rgb(145, 54, 34), [0, 255, 1]);
    }

    #[test]
    fn full_range_grey_is_identity() {
        for color in [YuvColor::BT601_FULL, YuvColor::BT709_FULL] {
            for y in 0..=255u8 {
                assert_eq!(color.to_rgb(y, 128, 128), [y; 3]);
            }
        }
    }

    #[test]
    fn planes_are_validated_with_named_fields() {
        let y = vec![0u8; 16];
        let uv = vec![128u8; 8];
        assert!(ImageView::nv12(&y, 4, &uv, 4, 4, 4, YuvColor::BT601_VIDEO).is_ok());
        let err = |r: Result<ImageView<'_>>| r.unwrap_err().to_string();
        let e = err(ImageView::nv12(&y, 3, &uv, 4, 4, 4, YuvColor::BT601_VIDEO));
        assert!(e.contains("plane y") && e.contains("row_stride"), "{e}");
        let e = err(ImageView::nv12(
            &y[..15],
            4,
            &uv,
            4,
            4,
            4,
            YuvColor::BT601_VIDEO,
        ));
        assert!(e.contains("plane y") && e.contains("data"), "{e}");
        let e = err(ImageView::nv21(&y, 4, &uv, 3, 4, 4, YuvColor::BT601_VIDEO));
        assert!(e.contains("plane uv") && e.contains("row_stride"), "{e}");
        let e = err(ImageView::i420(
            &y,
            4,
            &uv,
            2,
            &uv[..3],
            2,
            4,
            4,
            YuvColor::BT601_VIDEO,
        ));
        assert!(e.contains("plane v") && e.contains("data"), "{e}");
        let e = err(ImageView::yuv_420_888(
            Plane::new(&y, 4, 1),
            Plane::new(&uv, 4, 0),
            Plane::new(&uv, 4, 2),
            4,
            4,
            YuvColor::BT601_VIDEO,
        ));
        assert!(e.contains("plane u") && e.contains("pixel_stride"), "{e}");
        // Hostile strides overflow into an error, never a small `needed`.
        let e = err(ImageView::yuv_420_888(
            Plane::new(&y, usize::MAX, 1),
            Plane::new(&uv, 4, 2),
            Plane::new(&uv, 4, 2),
            4,
            4,
            YuvColor::BT601_VIDEO,
        ));
        assert!(e.contains("plane y") && e.contains("usize::MAX"), "{e}");
        let e = err(ImageView::yuv_420_888(
            Plane::new(&y, 4, usize::MAX),
            Plane::new(&uv, 4, 2),
            Plane::new(&uv, 4, 2),
            4,
            4,
            YuvColor::BT601_VIDEO,
        ));
        assert!(e.contains("row_stride") && e.contains("overflowing"), "{e}");
        let e = err(ImageView::nv12(&y, 4, &uv, 4, 0, 4, YuvColor::BT601_VIDEO));
        assert!(e.contains("empty"), "{e}");
        // Odd sides: the chroma planes are ⌈w/2⌉ x ⌈h/2⌉.
        let y = vec![0u8; 15];
        let uv = vec![128u8; 12];
        assert!(ImageView::nv12(&y, 5, &uv, 6, 5, 3, YuvColor::BT601_VIDEO).is_ok());
        assert!(ImageView::nv12(&y, 5, &uv[..11], 6, 5, 3, YuvColor::BT601_VIDEO).is_err());
        let rgba = vec![0u8; 4 * 4 * 2];
        assert!(ImageView::rgba8(&rgba, 4, 2, 16).is_ok());
        assert!(ImageView::bgra8(&rgba, 4, 2, 15).is_err());
    }

    #[test]
    fn every_layout_reads_the_same_pixel() {
        // One 2x2 image, red green / blue white, in each packed layout.
        let rgb = [255u8, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255];
        let rgba: Vec<u8> = rgb.chunks(3).flat_map(|p| [p[0], p[1], p[2], 9]).collect();
        let bgra: Vec<u8> = rgb.chunks(3).flat_map(|p| [p[2], p[1], p[0], 9]).collect();
        let views = [
            ImageView::rgb8(&rgb, 2, 2).unwrap(),
            ImageView::rgba8(&rgba, 2, 2, 8).unwrap(),
            ImageView::bgra8(&bgra, 2, 2, 8).unwrap(),
        ];
        for view in views {
            assert_eq!(view.rgb_at(1, 0), [0, 255, 0], "{:?}", view.format());
            assert_eq!(view.rgb_at(0, 1), [0, 0, 255], "{:?}", view.format());
            assert_eq!(view.rgb_at(2, 0), [0, 0, 0]);
        }
        assert_eq!(views[0].rgb8_row(1), Some(&rgb[6..]));
        assert_eq!(views[1].rgb8_row(0), None);
        // NV12, NV21, I420 and YUV_420_888 of one 4x2 image agree.
        let y = [16u8, 50, 100, 235, 30, 70, 140, 200];
        let (u, v) = ([90u8, 200], [240u8, 60]);
        let uv = [u[0], v[0], u[1], v[1]];
        let vu = [v[0], u[0], v[1], u[1]];
        let c = YuvColor::BT709_VIDEO;
        let all = [
            ImageView::nv12(&y, 4, &uv, 4, 4, 2, c).unwrap(),
            ImageView::nv21(&y, 4, &vu, 4, 4, 2, c).unwrap(),
            ImageView::i420(&y, 4, &u, 2, &v, 2, 4, 2, c).unwrap(),
            ImageView::yuv_420_888(
                Plane::new(&y, 4, 1),
                Plane::new(&uv, 4, 2),
                Plane::new(&uv[1..], 4, 2),
                4,
                2,
                c,
            )
            .unwrap(),
        ];
        for view in &all {
            for (py, px) in [(0, 0), (1, 1), (0, 2), (1, 3)] {
                let chroma = px / 2;
                assert_eq!(
                    view.rgb_at(px, py),
                    c.to_rgb(
                        y[(4 * py + px) as usize],
                        u[chroma as usize],
                        v[chroma as usize]
                    ),
                    "{:?} ({px}, {py})",
                    view.format()
                );
            }
        }
    }
}
