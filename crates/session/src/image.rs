//! Images of a session: packed RGB8 renders and photos, metric depth maps, and their PNG
//! (and, for reading, JPEG) files.

use std::path::Path;

use ardet_core::{DepthView, ImageView, Intrinsics};

use crate::error::{Result, SessionError, io_err};

/// A tightly packed RGB8 image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `3 · width · height` bytes, row-major.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// A borrowed view for [`ardet_core::ArFrame`].
    pub fn view(&self) -> Result<ImageView<'_>> {
        Ok(ImageView::rgb8(&self.data, self.width, self.height)?)
    }
}

/// A metric depth map registered to a frame's colour camera (same pose, own intrinsics).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthMap {
    /// The depth camera's intrinsics `K_d`; its width and height are the map's size.
    pub intrinsics: Intrinsics,
    /// `width · height` values, row-major: metres along the optical axis (camera `z`),
    /// `0` = hole (no depth).
    pub data_m: Vec<f32>,
}

impl DepthMap {
    /// A borrowed view for [`ardet_core::ArFrame::with_depth`] (fails when the buffer length does not
    /// match the intrinsics' size).
    pub fn view(&self) -> Result<DepthView<'_>> {
        Ok(DepthView::new(&self.data_m, self.intrinsics)?)
    }
}

/// Encodes an RGB8 image as PNG (deterministic bytes).
pub fn write_png(path: &Path, img: &RgbImage) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let buf =
        image::RgbImage::from_raw(img.width, img.height, img.data.clone()).ok_or_else(|| {
            SessionError::Image {
                path: path.to_path_buf(),
                reason: "buffer size does not match width x height".into(),
            }
        })?;
    buf.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| SessionError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

/// Encodes an RGB8 image as PNG with the strongest compression (slower; for overlays and
/// figures that are kept).
pub fn write_png_small(path: &Path, img: &RgbImage) -> Result<()> {
    use image::ImageEncoder as _;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let bad = |reason: String| SessionError::Image {
        path: path.to_path_buf(),
        reason,
    };
    if img.data.len() != 3 * img.width as usize * img.height as usize {
        return Err(bad("buffer size does not match width x height".into()));
    }
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let encoder = PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Best,
        FilterType::Adaptive,
    );
    encoder
        .write_image(
            &img.data,
            img.width,
            img.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| bad(e.to_string()))
}

/// Encodes a depth map as a 16-bit greyscale PNG of millimetres (deterministic bytes): each
/// value rounded to the nearest millimetre; holes, non-finite and non-positive values, and
/// depths above 65.535 m (which 16 bits cannot hold) are written as `0`.
pub fn write_depth_png(path: &Path, depth: &DepthMap) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let (w, h) = (depth.intrinsics.width, depth.intrinsics.height);
    let mm: Vec<u16> = depth.data_m.iter().map(|&z| depth_to_mm(z)).collect();
    let buf =
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(w, h, mm).ok_or_else(|| {
            SessionError::Image {
                path: path.to_path_buf(),
                reason: format!(
                    "depth buffer holds {} values, {w}x{h} needs {}",
                    depth.data_m.len(),
                    w as usize * h as usize
                ),
            }
        })?;
    buf.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| SessionError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

/// Millimetres of a depth in metres as [`write_depth_png`] stores it (`0` = hole).
pub fn depth_to_mm(z_m: f32) -> u16 {
    if !(z_m.is_finite() && z_m > 0.0) {
        return 0;
    }
    let mm = (z_m as f64 * 1000.0).round();
    if mm > u16::MAX as f64 { 0 } else { mm as u16 }
}

/// Decodes a depth PNG written by [`write_depth_png`]: `(width, height, metres)`; refuses
/// anything but 16-bit greyscale.
pub fn read_depth_png(path: &Path) -> Result<(u32, u32, Vec<f32>)> {
    use image::ImageDecoder as _;
    let bad = |reason: String| SessionError::Image {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(io_err(path))?;
    let decoder = image::codecs::png::PngDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| bad(e.to_string()))?;
    if decoder.color_type() != image::ColorType::L16 {
        return Err(bad(format!(
            "a depth map must be a 16-bit greyscale PNG, this one is {:?}",
            decoder.color_type()
        )));
    }
    let (w, h) = decoder.dimensions();
    // Checked from the header, before the decoder allocates (a 20-byte header can declare
    // 2^31 x 2^31 pixels).
    ardet_core::limits::check_image_size("depth", u64::from(w), u64::from(h))
        .map_err(|e| bad(e.to_string()))?;
    if u64::from(w) * u64::from(h) > ardet_core::limits::MAX_DEPTH_PIXELS {
        return Err(bad(format!(
            "{w}x{h}: a depth map has at most {} pixels (ardet_core::limits::MAX_DEPTH_PIXELS)",
            ardet_core::limits::MAX_DEPTH_PIXELS
        )));
    }
    let img = image::DynamicImage::from_decoder(decoder).map_err(|e| bad(e.to_string()))?;
    let image::DynamicImage::ImageLuma16(buf) = img else {
        return Err(bad("a depth map must be a 16-bit greyscale PNG".into()));
    };
    Ok((
        w,
        h,
        buf.into_raw()
            .into_iter()
            .map(|mm| mm as f32 / 1000.0)
            .collect(),
    ))
}

/// Decodes a PNG or JPEG (recognised by its content, not its extension) into RGB8.
pub fn read_png(path: &Path) -> Result<RgbImage> {
    let bad = |e: image::ImageError| SessionError::Image {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let reader = image::ImageReader::open(path)
        .map_err(io_err(path))?
        .with_guessed_format()
        .map_err(io_err(path))?;
    // The header's size is checked before anything is decoded (image-rs's own default limit,
    // 512 MiB per allocation, applies too).
    let (w, h) = image::ImageReader::open(path)
        .map_err(io_err(path))?
        .with_guessed_format()
        .map_err(io_err(path))?
        .into_dimensions()
        .map_err(bad)?;
    ardet_core::limits::check_image_size("image", u64::from(w), u64::from(h)).map_err(|e| {
        SessionError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        }
    })?;
    let img = reader.decode().map_err(bad)?.to_rgb8();
    Ok(RgbImage {
        width: img.width(),
        height: img.height(),
        data: img.into_raw(),
    })
}
