//! The fused single-pass warp: rotation, resize, letterbox, channel order, layout and
//! normalisation in one bilinear resampling of the original frame (spec §5.1).
//!
//! # Sampling
//! Output pixel `(i, j)` takes the value at `p = src_from_dst · (i + 0.5, j + 0.5)`
//! (spec §3: pixel centres at +0.5). A sample is *inside the source* when `p` lies in the
//! closed image rectangle `[0, w] × [0, h]`; outside it (or outside `content`) the pixel is
//! pad. Inside, bilinear interpolation between the four nearest pixel centres, with the taps
//! clamped to the image in the half-pixel band along the border (so a pure resize reproduces
//! `cv2.resize(INTER_LINEAR)` and the image edge stays crisp, without blending into the pad
//! colour). This is the precise rule of spec §5.1.5 ("Sampling rule").
//!
//! # Arithmetic
//! Source coordinates are 32.32 fixed point, stepped incrementally along an output row; the
//! bilinear weights are 7-bit (`1/128` pixel; OpenCV's warps use `1/32`), the four weights
//! sum to `2^14`, and the result is rounded to the nearest 0–255 value, as OpenCV's 8-bit
//! warps do. The tensor value is `(raw·scale − mean[c]) / std[c]` of that raw value, from a
//! table in the portable path and evaluated four columns at a time in SSE registers in the
//! NCHW vector path (the same three IEEE single-precision operations in the same order, so
//! the same bits; a unit test checks it), so `warp_into_tensor` equals the normalisation of
//! `warp_into_rgb8` exactly. Each row is split into the span whose 2x2 taps are all inside
//! the image (the inner loop: no clamping), the border bands (clamped taps) and pad; the
//! spans are computed exactly in integers from the same fixed-point coordinates the loop
//! uses (bounds found from a floating-point guess checked with exact `i128` tests, with a
//! bisection fallback: no integer division per row).
//!
//! # The inner loop
//! A portable kernel (`bilinear` per pixel, 16-bit horizontal lerps and a 32-bit vertical
//! one, every load bounds-checked) and, on `x86_64`, two vector kernels that evaluate the
//! same integer sum for the three channels of a pixel at once with `pmaddwd`, horizontally
//! then vertically, four columns per step: the weights of the four columns from one
//! register (the low 32 bits of their coordinates); the vertical stage per column for the
//! interleaved outputs (RGB8 packed and stored 12 bytes at a time), or after a 4x4
//! transpose, per channel, for the NCHW planes (four `f32` per plane at a time). The SSE2
//! kernel (the `x86_64` baseline) takes four 8-byte loads per pixel and unpacks; the SSSE3
//! kernel takes two and one `pshufb` per tap row instead of the unpacking; the AVX2 kernel
//! (`x86/avx2.rs`) does the SSSE3 kernel's arithmetic for eight columns per step, two per
//! 256-bit register (column `k` in the low lane, `k + 4` in the high one, so that every
//! in-lane instruction serves two columns), and stores 24 RGB8 bytes or eight `f32` per plane
//! at a time. The best of the three the CPU has is chosen once at run time with
//! `is_x86_feature_detected!` ([`WarpKernel::active`]: AVX2 is passed over on AMD's Zen and
//! Zen+, whose 128-bit units make it slower there). A unit test checks that all three agree
//! with the portable kernel bit for bit, into every sink, including the columns at the end of
//! the image.
//! There is no AVX-512 kernel: no machine here has AVX-512 (nor does valgrind, which runs the
//! instruction-count check), and an unsafe kernel that was never run is not shipped.
//!
//! The portable SIMD kernel (`simd.rs`, [`WarpKernel::Simd`]) is the SSE2 kernel's arithmetic
//! one column at a time in the `wide` crate's vectors, in safe code: NEON on `aarch64` (the
//! kernel phones run), SSE2 on `x86_64`, where it runs only when `ARDET_WARP_KERNEL=simd` asks
//! for it (the bit-identity test runs it on every target). Its 16-bit lanes are read from
//! 32-bit ones, which holds on little-endian targets; a big-endian one runs the portable
//! kernel. On the Zen EPYC here its SSE2 code takes 601 / 718 µs (RGB8 / NCHW f32, min of
//! 2,000 calls; 6.6 / 7.0 M instructions) against the portable kernel's 1,071 / 1,233 µs
//! (9.6 / 9.9 M) and the four-column SSE2 kernel's 352 / 398 µs (3.7 / 3.8 M); on NEON it is
//! not measured (no ARM machine here).
//!
//! # Other layouts
//! RGBA8, BGRA8 and 4:2:0 YUV (NV12, NV21, I420, `YUV_420_888`) are read tap by tap: each of
//! the four taps of an output pixel as an RGB value (YUV converted with the chroma of its 2x2
//! block), interpolated with the same weights and rounding, so the result equals the RGB8 warp
//! of the converted frame bit for bit. On `x86_64`, SSE2 kernels do one pixel at a time with
//! the channels side by side (`formats_x86`); measured in `benches/bench_formats.rs` (see
//! `scripts/compare-yuv-opencv` for the comparison with OpenCV).
//!
//! `unsafe` is confined to this inner loop: calling the `#[target_feature]` kernels (SSE2 is
//! always present; SSSE3 and AVX2 only after detection), the kernels' unchecked loads (one
//! range check per group of columns guards them: `o + stride + 11 ≤ data.len()` for the
//! 8-byte loads of each column's top-left tap offset `o` in a group of four, `o + stride +
//! 16 ≤ data.len()` for the AVX2 kernel's 16-byte loads in a group of eight; a group that
//! fails it, at the image's last bytes, takes the portable kernel), and the unaligned stores
//! into bounds-checked slices (16 bytes of `f32` or 32 with AVX2; 16 + 8 RGB8 bytes). It is
//! justified by measurement: 640x480 RGB8 → 300x300 at a 30° roll (the bench workload),
//! minimum of 500 runs on the shared 2-core development machine, in one session: the previous
//! one-column-at-a-time SSE2 kernel 329 µs (RGB8) and 387 µs (NCHW f32); this SSE2 kernel 254
//! and 267 µs; the SSSE3 kernel 209 and 231 µs (the portable kernel took 657 µs NCHW in an
//! earlier session). The compiler does not autovectorise the 3-channel gather on its own.
//! `bash scripts/compare-opencv` times every kernel the CPU has beside OpenCV; on the Zen
//! EPYC here (family 17h model 1), min of 2,000 calls: SSE2 339 / 396 µs, SSSE3 290 / 356 µs,
//! AVX2 370 / 389 µs (RGB8 / NCHW f32), although AVX2 executes 26 % fewer instructions than
//! SSSE3 (`benches/instructions.json`); its gain on CPUs with 256-bit units is not measured.

// One job per file: `plan` splits each output row into pad, border band and fast span
// (the fixed-point and interval maths); `scalar` is the portable kernel, `simd` the portable
// SIMD one; `x86` the SSE2 and SSSE3 kernels, `x86/avx2` the AVX2 one; `sink` where a row's values go (RGB8, NCHW or NHWC `f32`); `taps` the
// sources of the other layouts (RGBA, BGRA, YUV: spec §5.1.7), `formats` their portable loop
// and `formats_x86` their SSE2 kernels.
mod dispatch;
mod formats;
#[cfg(target_arch = "x86_64")]
mod formats_x86;
mod plan;
mod scalar;
#[cfg(target_endian = "little")]
mod simd;
mod sink;
mod taps;
#[cfg(target_arch = "x86_64")]
mod x86;

pub use dispatch::WarpKernel;

use std::fmt;

use ardet_core::{ImageView, UprightView};
use nalgebra::Affine2;

use crate::error::OrientError;
use crate::tensor::{
    ChannelOrder, Layout, Letterbox, LetterboxRounding, PixelRect, Placement, TensorSpec,
};
use plan::Geometry;
use sink::{InterleavedF32, Norm, PlanarF32, Rgb8};

/// A reusable warper: holds the normalisation tables of the last [`TensorSpec`]. No
/// allocation at all (the tables live inline); they are rebuilt only when the spec's
/// normalisation or channel order changes.
///
/// ```
/// use ardet_core::{ImageView, Intrinsics};
/// use ardet_orient::{Canvas, Letterbox, LetterboxRounding, Placement, TensorSpec, Warper, upright_view};
/// use nalgebra::Isometry3;
///
/// let (w, h) = (64u32, 48u32);
/// let pixels = vec![200u8; (3 * w * h) as usize];
/// let image = ImageView::rgb8(&pixels, w, h)?;
/// let k = Intrinsics::new(60.0, 60.0, 32.0, 24.0, w, h)?;
/// let upright = upright_view(&k, &Isometry3::identity(), 0.3, Canvas::Expand)?;
///
/// // Rotate the frame upright and letterbox it into a 32x32 tensor, in one pass.
/// let spec = TensorSpec::ultralytics(32);
/// let mut tensor = vec![0.0f32; 3 * 32 * 32];
/// let mut warper = Warper::new();
/// let lb = warper.warp_upright_into_tensor(
///     &image, &upright, &spec, Placement::Centered, LetterboxRounding::Round, &mut tensor)?;
/// // The tensor's centre shows the image, its corner the pad value 114.
/// assert_eq!(tensor[16 * 32 + 16], spec.normalise(200, 0)); // 200 · (1/255)
/// assert_eq!(tensor[0], spec.normalise(114, 0));
/// // Boxes found in the tensor map back through the letterbox and the upright view: the
/// // tensor's centre shows the original's centre.
/// let upright_from_tensor = lb.src_from_tensor().ok_or("degenerate letterbox")?;
/// let original_from_tensor = upright.original_from_upright * upright_from_tensor;
/// let centre = original_from_tensor.transform_point(&nalgebra::Point2::new(16.0, 16.0));
/// assert!((centre - nalgebra::Point2::new(32.0, 24.0)).norm() < 1.5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone)]
pub struct Warper {
    /// `lut[c][raw]`: the normalised value of raw `raw` of **source** channel `c`.
    lut: [[f32; 256]; 3],
    /// What `lut` was built for.
    lut_key: Option<LutKey>,
}

impl fmt::Debug for Warper {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Warper")
            .field("lut_key", &self.lut_key)
            .finish_non_exhaustive()
    }
}

impl Default for Warper {
    fn default() -> Self {
        Self::new()
    }
}

/// The parts of a [`TensorSpec`] the tables depend on (bit patterns, so NaN-free equality).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct LutKey {
    order: ChannelOrder,
    scale: u32,
    mean: [u32; 3],
    std: [u32; 3],
}

impl LutKey {
    fn of(spec: &TensorSpec) -> Self {
        LutKey {
            order: spec.channel_order,
            scale: spec.scale.to_bits(),
            mean: spec.mean.map(f32::to_bits),
            std: spec.std.map(f32::to_bits),
        }
    }
}

impl Warper {
    /// A warper with no tables yet.
    pub fn new() -> Self {
        Warper {
            lut: [[0.0; 256]; 3],
            lut_key: None,
        }
    }

    /// One bilinear pass: `out[pixel] = sample(src, dst_from_src⁻¹ · pixel_centre)` for
    /// pixels inside `content`, pad elsewhere and where the sample falls outside the source
    /// (see the module docs for the exact rule). `out.len()` must be `3·W·H`, laid out and
    /// normalised as `spec` says. For a detector, `dst_from_src` is
    /// [`Letterbox::tensor_from_original`] and `content` is [`Letterbox::content`]
    /// ([`Warper::warp_upright_into_tensor`] does both).
    ///
    /// Fails on an invalid spec, a wrong `out.len()`, a `content` outside the tensor, a
    /// non-finite or non-invertible affine, or a source side above
    /// [`MAX_SIDE`](crate::MAX_SIDE).
    pub fn warp_into_tensor(
        &mut self,
        src: &ImageView<'_>,
        dst_from_src: &Affine2<f64>,
        content: PixelRect,
        spec: &TensorSpec,
        out: &mut [f32],
    ) -> Result<(), OrientError> {
        spec.validate()?;
        check_len("out", spec.len(), out.len())?;
        content.validate("content", spec.width, spec.height)?;
        let geometry = Geometry::new(src, dst_from_src)?;
        self.update_lut(spec);
        let lut = &self.lut;
        let pad = [0, 1, 2].map(|c| lut[c][spec.pad_value as usize]);
        let w = spec.width as usize;
        let h = spec.height as usize;
        match spec.layout {
            Layout::Nchw => {
                let (p0, rest) = out.split_at_mut(w * h);
                let (p1, p2) = rest.split_at_mut(w * h);
                // Planes indexed by source channel.
                let (pr, pg, pb) = match spec.channel_order {
                    ChannelOrder::Rgb => (p0, p1, p2),
                    ChannelOrder::Bgr => (p2, p1, p0),
                };
                let norm = Norm::of(spec);
                let rows = pr
                    .chunks_exact_mut(w)
                    .zip(pg.chunks_exact_mut(w))
                    .zip(pb.chunks_exact_mut(w))
                    .map(|((r, g), b)| PlanarF32 {
                        r,
                        g,
                        b,
                        lut,
                        norm: &norm,
                        pad,
                    });
                geometry.run(content, w, rows);
            }
            Layout::Nhwc => {
                let position = [0, 1, 2].map(|c| spec.channel_order.tensor_channel(c));
                let rows = out.chunks_exact_mut(3 * w).map(|row| InterleavedF32 {
                    row,
                    position,
                    lut,
                    pad,
                });
                geometry.run(content, w, rows);
            }
        }
        Ok(())
    }

    /// The same into an interleaved RGB8 image (`width x height x 3`), `pad` (RGB) outside
    /// the source. `out.len()` must be `3·width·height`.
    pub fn warp_into_rgb8(
        &mut self,
        src: &ImageView<'_>,
        dst_from_src: &Affine2<f64>,
        width: u32,
        height: u32,
        pad: [u8; 3],
        out: &mut [u8],
    ) -> Result<(), OrientError> {
        if width == 0 || height == 0 {
            return Err(OrientError::EmptySize {
                field: "output".into(),
                width,
                height,
            });
        }
        let len = (width as usize)
            .checked_mul(height as usize)
            .and_then(|n| n.checked_mul(3));
        check_len("out", len, out.len())?;
        let geometry = Geometry::new(src, dst_from_src)?;
        let w = width as usize;
        let rows = out.chunks_exact_mut(3 * w).map(|row| Rgb8 { row, pad });
        geometry.run(PixelRect::full(width, height), w, rows);
        Ok(())
    }

    /// The whole detector input of one frame: letterboxes `upright`'s canvas into `spec`
    /// and warps the **original** frame `src` straight into the tensor through
    /// `tensor_from_original = tensor_from_upright · upright_from_original`. Returns the
    /// letterbox, whose [`Letterbox::src_from_tensor`] maps detector boxes back to the upright
    /// frame.
    pub fn warp_upright_into_tensor(
        &mut self,
        src: &ImageView<'_>,
        upright: &UprightView,
        spec: &TensorSpec,
        placement: Placement,
        rounding: LetterboxRounding,
        out: &mut [f32],
    ) -> Result<Letterbox, OrientError> {
        spec.validate()?;
        let lb = Letterbox::for_upright(upright, spec, placement, rounding);
        self.warp_into_tensor(
            src,
            &lb.tensor_from_original(upright),
            lb.content,
            spec,
            out,
        )?;
        Ok(lb)
    }

    fn update_lut(&mut self, spec: &TensorSpec) {
        let key = LutKey::of(spec);
        if self.lut_key == Some(key) {
            return;
        }
        for (c, table) in self.lut.iter_mut().enumerate() {
            let channel = spec.channel_order.tensor_channel(c);
            for (raw, value) in table.iter_mut().enumerate() {
                *value = spec.normalise(raw as u8, channel);
            }
        }
        self.lut_key = Some(key);
    }
}

fn check_len(field: &str, expected: Option<usize>, got: usize) -> Result<(), OrientError> {
    match expected {
        Some(expected) if expected == got => Ok(()),
        expected => Err(OrientError::BufferSize {
            field: field.into(),
            expected: expected.unwrap_or(usize::MAX),
            got,
        }),
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod format_tests;
