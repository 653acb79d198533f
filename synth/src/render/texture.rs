//! Textures for the RGB pass: mip pyramids in linear light, trilinear sampling with wrap
//! addressing, and the alpha cut-out test shared by the id pass and the RGB pass.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, Weak};

use crate::material::{Material, Texture, srgb_to_linear};

/// A texture's mip pyramid, linear light: level 0 is the texture, each next level a 2x2 box
/// filter of the previous one (odd sizes clamp at the last row/column), down to 1x1.
#[derive(Debug, Clone, PartialEq)]
pub struct MipTexture {
    levels: Vec<MipLevel>,
}

#[derive(Debug, Clone, PartialEq)]
struct MipLevel {
    w: usize,
    h: usize,
    /// Linear RGB and alpha, each `value · 65535`, row 0 at the top (OBJ `v = 1`).
    texels: Vec<[u16; 4]>,
}

/// `x.floor()` without the libm call (x86-64's baseline has no `roundss`): exact for every
/// finite `f32` (beyond 2²³ every float is an integer already).
#[inline]
pub(crate) fn floor(x: f32) -> f32 {
    if x.abs() < 8_388_608.0 {
        let t = x as i32 as f32;
        if t > x { t - 1.0 } else { t }
    } else {
        x
    }
}

/// `srgb_to_linear(i / 255) · 65535`, rounded.
fn srgb_table() -> &'static [u16; 256] {
    static T: OnceLock<[u16; 256]> = OnceLock::new();
    T.get_or_init(|| {
        let mut t = [0u16; 256];
        for (i, v) in t.iter_mut().enumerate() {
            *v = (srgb_to_linear(i as f32 / 255.0) * 65535.0 + 0.5) as u16;
        }
        t
    })
}

impl MipTexture {
    /// Builds the pyramid of `tex` (sRGB decoded to linear; alpha kept linear).
    pub fn build(tex: &Texture) -> MipTexture {
        let (w, h) = (tex.width.max(1) as usize, tex.height.max(1) as usize);
        let lut = srgb_table();
        let mut texels = Vec::with_capacity(w * h);
        for i in 0..w * h {
            let px = tex.rgba.get(4 * i..4 * i + 4).unwrap_or(&[0, 0, 0, 255]);
            texels.push([
                lut[px[0] as usize],
                lut[px[1] as usize],
                lut[px[2] as usize],
                px[3] as u16 * 257,
            ]);
        }
        let mut levels = vec![MipLevel { w, h, texels }];
        while let Some(last) = levels.last().filter(|l| l.w > 1 || l.h > 1) {
            let (nw, nh) = ((last.w / 2).max(1), (last.h / 2).max(1));
            let mut next = Vec::with_capacity(nw * nh);
            for y in 0..nh {
                let (y0, y1) = ((2 * y).min(last.h - 1), (2 * y + 1).min(last.h - 1));
                for x in 0..nw {
                    let (x0, x1) = ((2 * x).min(last.w - 1), (2 * x + 1).min(last.w - 1));
                    let t = |xx: usize, yy: usize| last.texels[yy * last.w + xx];
                    let (a, b, c, d) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
                    let mut o = [0u16; 4];
                    for k in 0..4 {
                        o[k] = ((a[k] as u32 + b[k] as u32 + c[k] as u32 + d[k] as u32 + 2) / 4)
                            as u16;
                    }
                    next.push(o);
                }
            }
            levels.push(MipLevel {
                w: nw,
                h: nh,
                texels: next,
            });
        }
        MipTexture { levels }
    }

    /// Number of levels.
    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    /// Size of level 0, texels.
    pub fn size(&self) -> (usize, usize) {
        (self.levels[0].w, self.levels[0].h)
    }

    /// Level of detail for a pixel footprint: `duv_dx`, `duv_dy` are the UV derivatives along
    /// one output pixel in x and y; `log2` of the longer footprint side in level-0 texels.
    pub fn lod(&self, duv_dx: [f32; 2], duv_dy: [f32; 2]) -> f32 {
        let (w, h) = (self.levels[0].w as f32, self.levels[0].h as f32);
        let (ax, ay) = (duv_dx[0] * w, duv_dx[1] * h);
        let (bx, by) = (duv_dy[0] * w, duv_dy[1] * h);
        let l2 = (ax * ax + ay * ay).max(bx * bx + by * by);
        0.5 * l2.max(1e-16).log2()
    }

    /// Bilinear sample of one level (wrap addressing), linear RGBA in `[0, 1]`.
    fn bilinear(&self, level: usize, u: f32, v: f32) -> [f32; 4] {
        let l = &self.levels[level];
        let u = u - floor(u);
        let v = v - floor(v);
        let x = u * l.w as f32 - 0.5;
        let y = (1.0 - v) * l.h as f32 - 0.5;
        let (xf, yf) = (floor(x), floor(y));
        let (fx, fy) = (x - xf, y - yf);
        // u, v ∈ [0, 1) so xf ∈ [−1, w − 1]: −1 wraps to the last texel (no division).
        let wrap = |f: f32, n: usize| {
            if f < 0.0 {
                n - 1
            } else {
                (f as usize).min(n - 1)
            }
        };
        let (x0, y0) = (wrap(xf, l.w), wrap(yf, l.h));
        let x1 = if x0 + 1 == l.w { 0 } else { x0 + 1 };
        let y1 = if y0 + 1 == l.h { 0 } else { y0 + 1 };
        let t = |xx: usize, yy: usize| l.texels[yy * l.w + xx];
        let (a, b, c, d) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
        let mut o = [0f32; 4];
        for k in 0..4 {
            let top = a[k] as f32 + (b[k] as f32 - a[k] as f32) * fx;
            let bottom = c[k] as f32 + (d[k] as f32 - c[k] as f32) * fx;
            o[k] = (top + (bottom - top) * fy) * (1.0 / 65535.0);
        }
        o
    }

    /// Trilinear sample at `(u, v)` (OBJ convention, wrapping) and level of detail `lod`
    /// (clamped to the pyramid), linear RGBA. Within 0.15 of an integer level only that
    /// level is read ("brilinear": fewer texel reads, no visible seams).
    pub fn sample(&self, u: f32, v: f32, lod: f32) -> [f32; 4] {
        let max = (self.levels.len() - 1) as f32;
        let lod = if lod.is_finite() {
            lod.clamp(0.0, max)
        } else {
            0.0
        };
        let l0 = floor(lod);
        let t = ((lod - l0 - 0.15) / 0.7).clamp(0.0, 1.0);
        if t >= 1.0 && l0 < max {
            return self.bilinear(l0 as usize + 1, u, v);
        }
        let a = self.bilinear(l0 as usize, u, v);
        if t <= 0.0 || l0 >= max {
            return a;
        }
        let b = self.bilinear(l0 as usize + 1, u, v);
        [0, 1, 2, 3].map(|k| a[k] + (b[k] - a[k]) * t)
    }
}

/// Whether the alpha cut-out keeps texture coordinate `uv` of `tex`: the nearest level-0
/// texel's alpha (`a / 255`) is at least `cutoff`. Shared by the id pass (ground truth) and
/// the RGB pass, so both cut out the same texels.
#[inline]
pub fn cutout_keeps(tex: &Texture, cutoff: f32, uv: [f32; 2]) -> bool {
    let (w, h) = (tex.width.max(1) as usize, tex.height.max(1) as usize);
    let u = uv[0] - uv[0].floor();
    let v = uv[1] - uv[1].floor();
    if !(u.is_finite() && v.is_finite()) {
        return true;
    }
    let x = ((u * w as f32) as usize).min(w - 1);
    let y = (((1.0 - v) * h as f32) as usize).min(h - 1);
    let a = tex.rgba.get(4 * (y * w + x) + 3).copied().unwrap_or(255);
    a as f32 >= cutoff * 255.0
}

/// A material as the renderer uses it: the material and its texture's mip pyramid.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMaterial {
    /// The material.
    pub material: Material,
    /// The pyramid of `material.texture` (shared between scenes through a cache keyed by the
    /// texture's `Arc`).
    pub mips: Option<Arc<MipTexture>>,
}

impl SceneMaterial {
    /// The material with its pyramid (built once per texture per process).
    pub fn new(material: Material) -> SceneMaterial {
        let mips = material.texture.as_ref().map(mips_of);
        SceneMaterial { material, mips }
    }

    /// The texture and threshold of the alpha cut-out, if this material has one.
    #[inline]
    pub fn cutout(&self) -> Option<(&Texture, f32)> {
        match (&self.material.texture, self.material.alpha_cutoff) {
            (Some(t), Some(c)) => Some((t, c)),
            _ => None,
        }
    }
}

type MipCache = HashMap<usize, (Weak<Texture>, Arc<MipTexture>)>;

/// The pyramid of `tex`, from a process-wide cache keyed by the `Arc`'s pointer (checked
/// against a weak reference, so a freed and reused address never hits a stale entry). The
/// pyramid is a pure function of the texture, so caching changes no bytes.
pub fn mips_of(tex: &Arc<Texture>) -> Arc<MipTexture> {
    static CACHE: OnceLock<Mutex<MipCache>> = OnceLock::new();
    let key = Arc::as_ptr(tex) as usize;
    let cache = CACHE.get_or_init(Default::default);
    if let Ok(c) = cache.lock() {
        if let Some((weak, mips)) = c.get(&key) {
            if weak.upgrade().is_some_and(|t| Arc::ptr_eq(&t, tex)) {
                return mips.clone();
            }
        }
    }
    let mips = Arc::new(MipTexture::build(tex));
    if let Ok(mut c) = cache.lock() {
        c.retain(|_, (w, _)| w.strong_count() > 0);
        c.insert(key, (Arc::downgrade(tex), mips.clone()));
    }
    mips
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: u32, cell: u32) -> Texture {
        let mut rgba = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let v = if ((x / cell) + (y / cell)) % 2 == 0 {
                    255
                } else {
                    0
                };
                rgba.extend_from_slice(&[v, v, v, 255]);
            }
        }
        Texture {
            width: n,
            height: n,
            rgba,
            source: "checker".into(),
        }
    }

    #[test]
    fn pyramid_averages_in_linear_light() {
        let m = MipTexture::build(&checker(64, 1));
        assert_eq!(m.n_levels(), 7);
        // The 1x1 top level of a black/white checker is 0.5 linear (not sRGB 0.5).
        let top = m.sample(0.3, 0.7, 10.0);
        assert!((top[0] - 0.5).abs() < 1e-3, "{top:?}");
        // Level 0 texels are exact.
        let t = m.sample(0.5 / 64.0, 1.0 - 0.5 / 64.0, 0.0);
        assert!((t[0] - 1.0).abs() < 1e-4, "{t:?}");
    }

    #[test]
    fn cache_returns_the_same_pyramid() {
        let t = Arc::new(checker(8, 2));
        assert!(Arc::ptr_eq(&mips_of(&t), &mips_of(&t)));
    }
}
