//! Surface materials of textured meshes (OBJ `usemtl` groups with their MTL entries): a
//! linear albedo tint, an optional diffuse texture and an optional alpha cut-out.

use std::path::PathBuf;
use std::sync::Arc;

/// An 8-bit RGBA texture as decoded from its file: sRGB colour, straight (not premultiplied)
/// alpha, row-major with row 0 at the **top** of the image (OBJ's `v = 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// Width in texels (≥ 1).
    pub width: u32,
    /// Height in texels (≥ 1).
    pub height: u32,
    /// `4 · width · height` bytes, RGBA.
    pub rgba: Vec<u8>,
    /// The file it was read from (for error messages and the render cache).
    pub source: PathBuf,
}

/// One material of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The MTL name (`newmtl`).
    pub name: String,
    /// `Kd`, converted from sRGB (as MTL files store display colours) to linear `[0, 1]`.
    /// Multiplies the texture's (linearised) colour when there is one.
    pub albedo_linear: [f32; 3],
    /// The diffuse texture (`map_Kd`), if any. Texture coordinates wrap (repeat).
    pub texture: Option<Arc<Texture>>,
    /// With `map_d` (the texture's alpha): texels whose alpha (in `[0, 1]`) is below this are
    /// cut out — not drawn, not in the ground truth, not hit by the VIO's rays. `None`:
    /// opaque.
    pub alpha_cutoff: Option<f32>,
}

impl Material {
    /// An untextured, opaque material of linear colour `albedo_linear`.
    pub fn plain(name: impl Into<String>, albedo_linear: [f32; 3]) -> Self {
        Material {
            name: name.into(),
            albedo_linear,
            texture: None,
            alpha_cutoff: None,
        }
    }
}

/// sRGB transfer function, decoding: an 8-bit display value to linear `[0, 1]`
/// (IEC 61966-2-1).
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encoding: linear `[0, 1]` to a display value in `[0, 1]`.
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_the_standard_points() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // Mid-grey 188/255 is ~50 % linear.
        assert!((srgb_to_linear(188.0 / 255.0) - 0.5).abs() < 0.01);
        for i in 0..=255 {
            let v = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(v)) - v).abs() < 1e-5, "{i}");
        }
    }
}
