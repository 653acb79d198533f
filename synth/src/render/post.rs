//! The camera model after shading: exposure, motion blur, defocus, sensor noise, tone curve,
//! sRGB encoding and optional JPEG-like compression. Every pass is row-parallel with rows
//! computed independently and reductions summed row by row in order, so the bytes do not
//! depend on the thread count.

use rayon::prelude::*;

use super::{Exposure, SensorNoise};
use crate::material::linear_to_srgb;
use crate::rng::mix64;

/// Linear luminance (Rec. 709).
#[inline]
pub(crate) fn luminance(c: &[f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The exposure scale of a linear frame: `key / geometric-mean luminance` for auto-exposure
/// (clamped to `[1/64, 64]`), or the fixed scale.
pub(crate) fn exposure_scale(hdr: &[[f32; 3]], w: usize, exposure: &Exposure) -> f32 {
    match *exposure {
        Exposure::Fixed { scale } => scale,
        Exposure::Auto { key } => {
            let rows: Vec<f64> = hdr
                .par_chunks(w.max(1))
                .map(|row| {
                    row.iter()
                        .map(|c| (luminance(c).max(0.0) as f64 + 1e-4).ln())
                        .sum::<f64>()
                })
                .collect();
            let n = hdr.len().max(1) as f64;
            let mean = (rows.iter().sum::<f64>() / n).exp() as f32;
            (key / mean.max(1e-6)).clamp(1.0 / 64.0, 64.0)
        }
    }
}

/// Multiplies every pixel by `s`.
pub(crate) fn scale(hdr: &mut [[f32; 3]], w: usize, s: f32) {
    hdr.par_chunks_mut(w.max(1)).for_each(|row| {
        for c in row {
            *c = c.map(|v| v * s);
        }
    });
}

/// Motion blur: each pixel averages `src` along its motion vector (`mv`, pixels travelled
/// during the exposure), centred on the pixel, nearest taps, at most 16.
pub(crate) fn motion_blur(
    src: &[[f32; 3]],
    mv: &[[f32; 2]],
    w: usize,
    h: usize,
    dst: &mut [[f32; 3]],
) {
    dst.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, out) in row.iter_mut().enumerate() {
            let p = y * w + x;
            let [mx, my] = mv[p];
            let len = mx.hypot(my);
            if len < 0.5 || !len.is_finite() {
                *out = src[p];
                continue;
            }
            let n = (len.ceil() as usize + 1).min(16);
            let mut acc = [0f32; 3];
            for i in 0..n {
                let s = i as f32 / (n - 1) as f32 - 0.5;
                let xx = (x as f32 + 0.5 + s * mx).floor().clamp(0.0, (w - 1) as f32) as usize;
                let yy = (y as f32 + 0.5 + s * my).floor().clamp(0.0, (h - 1) as f32) as usize;
                let c = src[yy * w + xx];
                for k in 0..3 {
                    acc[k] += c[k];
                }
            }
            *out = acc.map(|v| v / n as f32);
        }
    });
}

/// One `[1 2 1] / 4` binomial blur, separable (clamped borders), `src` → `dst` through `tmp`.
pub(crate) fn binomial(
    src: &[[f32; 3]],
    w: usize,
    h: usize,
    tmp: &mut [[f32; 3]],
    dst: &mut [[f32; 3]],
) {
    tmp.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let s = &src[y * w..(y + 1) * w];
        for x in 0..w {
            let (a, b, c) = (s[x.saturating_sub(1)], s[x], s[(x + 1).min(w - 1)]);
            row[x] = [0, 1, 2].map(|k| 0.25 * (a[k] + 2.0 * b[k] + c[k]));
        }
    });
    let tmp = &*tmp;
    dst.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let (ya, yc) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let (a, b, c) = (tmp[ya * w + x], tmp[y * w + x], tmp[yc * w + x]);
            row[x] = [0, 1, 2].map(|k| 0.25 * (a[k] + 2.0 * b[k] + c[k]));
        }
    });
}

/// Defocus: per pixel, the circle of confusion `coc` (diameter, pixels) blends the sharp
/// image, one binomial blur (σ ≈ 0.7 px) and two (σ = 1 px) — a cheap stand-in for a
/// variable-radius disc that is right for the slight (≲ 2 px) blur of a phone lens.
pub(crate) fn defocus(
    hdr: &mut [[f32; 3]],
    coc: &[f32],
    w: usize,
    h: usize,
    b1: &mut Vec<[f32; 3]>,
    b2: &mut Vec<[f32; 3]>,
    tmp: &mut Vec<[f32; 3]>,
) {
    for v in [&mut *b1, &mut *b2, &mut *tmp] {
        v.clear();
        v.resize(w * h, [0.0; 3]);
    }
    binomial(hdr, w, h, tmp, b1);
    binomial(b1, w, h, tmp, b2);
    let (b1, b2) = (&*b1, &*b2);
    hdr.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, out) in row.iter_mut().enumerate() {
            let p = y * w + x;
            let c = coc[p].clamp(0.0, 2.0);
            let (a, b, t) = if c <= 1.0 {
                (*out, b1[p], c)
            } else {
                (b1[p], b2[p], c - 1.0)
            };
            *out = [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t);
        }
    });
}

/// `linear_to_srgb(i / SRGB_STEPS) · 255`, rounded.
const SRGB_STEPS: usize = 16384;

fn srgb_encode_table() -> &'static [u8] {
    static T: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        (0..=SRGB_STEPS)
            .map(|i| (linear_to_srgb(i as f32 / SRGB_STEPS as f32) * 255.0 + 0.5) as u8)
            .collect()
    })
}

/// The tone curve: identity up to 0.8, then a smooth exponential shoulder towards 1
/// (highlights roll off instead of clipping hard).
#[inline]
pub(crate) fn tone(x: f32) -> f32 {
    if x <= 0.8 {
        x.max(0.0)
    } else {
        0.8 + 0.2 * (1.0 - (-(x - 0.8) / 0.2).exp())
    }
}

/// Sensor noise (optional), tone curve and sRGB encoding of the exposed linear frame into
/// RGB8. Noise: `e = v · full_well` electrons, `σ = √(e + read²) / full_well`, Gaussian
/// approximated by a sum of four uniforms (Irwin–Hall), hashed from `(seed, frame, pixel,
/// channel)`.
pub(crate) fn encode(
    hdr: &[[f32; 3]],
    w: usize,
    noise: Option<&SensorNoise>,
    shoulder: bool,
    seed: u64,
    frame: u64,
    out: &mut [u8],
) {
    let table = srgb_encode_table();
    let key = mix64(seed ^ mix64(frame.wrapping_add(0x5EED_F00D)));
    out.par_chunks_mut(3 * w).enumerate().for_each(|(y, row)| {
        for x in 0..w {
            let p = y * w + x;
            let mut c = hdr[p];
            if let Some(n) = noise {
                let fw = n.full_well_e.max(1.0);
                let read2 = n.read_noise_e * n.read_noise_e;
                let h1 = mix64(key ^ (2 * p as u64));
                let h2 = mix64(key ^ (2 * p as u64 + 1));
                for (k, v) in c.iter_mut().enumerate() {
                    let bits = if k == 0 {
                        h1
                    } else if k == 1 {
                        (h1 >> 40) | (h2 << 24)
                    } else {
                        h2 >> 16
                    };
                    // Four 10-bit uniforms: sum − 2 has variance 1/3.
                    let mut s = 0u32;
                    for j in 0..4 {
                        s += ((bits >> (10 * j)) & 1023) as u32;
                    }
                    let g = ((s as f32 + 2.0) / 1024.0 - 2.0) * 1.732_050_8;
                    let e = (*v * fw).max(0.0);
                    *v += g * (e + read2).sqrt() / fw;
                }
            }
            for k in 0..3 {
                let t = if shoulder {
                    tone(c[k])
                } else {
                    c[k].clamp(0.0, 1.0)
                };
                row[3 * x + k] = table[(t * SRGB_STEPS as f32 + 0.5) as usize];
            }
        }
    });
}

/// JPEG-like compression: YCbCr, 8x8 DCT blocks, quantised with the standard (Annex K)
/// luminance / chrominance tables scaled to `quality` (1–100, libjpeg's scaling), no chroma
/// subsampling, no entropy coding (only the loss matters here).
pub(crate) fn jpeg_like(rgb: &mut [u8], w: usize, h: usize, quality: u8) {
    const LUMA: [u16; 64] = [
        16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57, 69,
        56, 14, 17, 22, 29, 51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81,
        104, 113, 92, 49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99,
    ];
    const CHROMA: [u16; 64] = [
        17, 18, 24, 47, 99, 99, 99, 99, 18, 21, 26, 66, 99, 99, 99, 99, 24, 26, 56, 99, 99, 99, 99,
        99, 47, 66, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99,
        99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99,
    ];
    let q = quality.clamp(1, 100) as u32;
    let s = if q < 50 { 5000 / q } else { 200 - 2 * q };
    let table = |t: &[u16; 64]| t.map(|v| ((v as u32 * s + 50) / 100).clamp(1, 255) as f32);
    let (ql, qc) = (table(&LUMA), table(&CHROMA));
    // cos((2x + 1) u π / 16) · c(u) / 2.
    let mut basis = [[0f32; 8]; 8];
    for (u, b) in basis.iter_mut().enumerate() {
        let cu = if u == 0 {
            std::f32::consts::FRAC_1_SQRT_2
        } else {
            1.0
        };
        for (x, v) in b.iter_mut().enumerate() {
            *v = 0.5 * cu * ((2 * x + 1) as f32 * u as f32 * std::f32::consts::PI / 16.0).cos();
        }
    }
    let bands: Vec<(usize, &mut [u8])> = rgb.chunks_mut(3 * w * 8).enumerate().collect();
    bands.into_par_iter().for_each(|(by, band)| {
        let rows = (h - 8 * by).min(8);
        for bx in 0..w.div_ceil(8) {
            let mut planes = [[0f32; 64]; 3];
            for y in 0..8 {
                for x in 0..8 {
                    let (xx, yy) = ((8 * bx + x).min(w - 1), y.min(rows - 1));
                    let p = &band[3 * (yy * w + xx)..3 * (yy * w + xx) + 3];
                    let (r, g, b) = (p[0] as f32, p[1] as f32, p[2] as f32);
                    planes[0][8 * y + x] = 0.299 * r + 0.587 * g + 0.114 * b - 128.0;
                    planes[1][8 * y + x] = -0.168_736 * r - 0.331_264 * g + 0.5 * b;
                    planes[2][8 * y + x] = 0.5 * r - 0.418_688 * g - 0.081_312 * b;
                }
            }
            for (ci, plane) in planes.iter_mut().enumerate() {
                let qt = if ci == 0 { &ql } else { &qc };
                // Separable DCT: rows, then columns (coef[v][u] = Σ_y Σ_x B[v][y] B[u][x] p[y][x]).
                let mut rowt = [0f32; 64];
                for y in 0..8 {
                    for u in 0..8 {
                        let mut acc = 0.0;
                        for x in 0..8 {
                            acc += plane[8 * y + x] * basis[u][x];
                        }
                        rowt[8 * y + u] = acc;
                    }
                }
                let mut coef = [0f32; 64];
                for v in 0..8 {
                    for u in 0..8 {
                        let mut acc = 0.0;
                        for y in 0..8 {
                            acc += rowt[8 * y + u] * basis[v][y];
                        }
                        let qv = qt[8 * v + u];
                        coef[8 * v + u] = (acc / qv).round() * qv;
                    }
                }
                // Inverse: columns, then rows.
                for y in 0..8 {
                    for u in 0..8 {
                        let mut acc = 0.0;
                        for v in 0..8 {
                            acc += coef[8 * v + u] * basis[v][y];
                        }
                        rowt[8 * y + u] = acc;
                    }
                }
                for y in 0..8 {
                    for x in 0..8 {
                        let mut acc = 0.0;
                        for u in 0..8 {
                            acc += rowt[8 * y + u] * basis[u][x];
                        }
                        plane[8 * y + x] = acc;
                    }
                }
            }
            for y in 0..rows {
                for x in 0..8 {
                    let xx = 8 * bx + x;
                    if xx >= w {
                        break;
                    }
                    let (l, cb, cr) = (
                        planes[0][8 * y + x] + 128.0,
                        planes[1][8 * y + x],
                        planes[2][8 * y + x],
                    );
                    let px = &mut band[3 * (y * w + xx)..3 * (y * w + xx) + 3];
                    px[0] = (l + 1.402 * cr).round().clamp(0.0, 255.0) as u8;
                    px[1] = (l - 0.344_136 * cb - 0.714_136 * cr)
                        .round()
                        .clamp(0.0, 255.0) as u8;
                    px[2] = (l + 1.772 * cb).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    });
}
