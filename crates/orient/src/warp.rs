//! The fused single-pass warp: rotation, resize, letterbox, channel order, layout and
//! normalisation in one bilinear resampling of the original frame (DESIGN §5.1).
//!
//! # Sampling
//! Output pixel `(i, j)` takes the value at `p = src_from_dst · (i + 0.5, j + 0.5)`
//! (DESIGN §3: pixel centres at +0.5). A sample is *inside the source* when `p` lies in the
//! closed image rectangle `[0, w] × [0, h]`; outside it (or outside `content`) the pixel is
//! pad. Inside, bilinear interpolation between the four nearest pixel centres, with the taps
//! clamped to the image in the half-pixel band along the border (so a pure resize reproduces
//! `cv2.resize(INTER_LINEAR)` and the image edge stays crisp, without blending into the pad
//! colour). DESIGN says only "pad where the sample falls outside"; this is the precise rule.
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
//! kernel, chosen at run time with `is_x86_feature_detected!`, takes two and one `pshufb`
//! per tap row instead of the unpacking. A unit test checks that both agree with the
//! portable kernel bit for bit, into every sink, including the columns at the end of the
//! image.
//!
//! `unsafe` is confined to this inner loop: calling the `#[target_feature]` kernels (SSE2 is
//! always present; SSSE3 only after detection), the kernels' unchecked 8-byte loads (one
//! range check per group of four columns, `o + stride + 11 ≤ data.len()` for each column's
//! top-left tap offset `o`, guards them; a group that fails it, at the image's last bytes,
//! takes the portable kernel), and the unaligned 16-byte `f32` stores into bounds-checked
//! 4-element slices. It is justified by measurement: 640x480 RGB8 → 300x300 at a 30° roll
//! (the bench workload), minimum of 500 runs on the shared 2-core development machine, in
//! one session: the previous one-column-at-a-time SSE2 kernel 329 µs (RGB8) and 387 µs (NCHW
//! f32); this SSE2 kernel 254 and 267 µs; the SSSE3 kernel 209 and 231 µs (the portable
//! kernel took 657 µs NCHW in an earlier session). The compiler does not autovectorise the
//! 3-channel gather on its own.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{
    __m128, __m128i, _mm_add_epi32, _mm_and_si128, _mm_cvtepi32_ps, _mm_cvtsi128_si32,
    _mm_cvtsi128_si64, _mm_div_ps, _mm_loadl_epi64, _mm_madd_epi16, _mm_move_epi64, _mm_mul_ps,
    _mm_or_si128, _mm_packs_epi32, _mm_packus_epi16, _mm_set1_epi32, _mm_set1_epi64x, _mm_set1_ps,
    _mm_setr_epi8, _mm_setr_epi32, _mm_setzero_si128, _mm_shuffle_epi8, _mm_shuffle_epi32,
    _mm_slli_epi32, _mm_srai_epi32, _mm_srli_epi32, _mm_srli_epi64, _mm_srli_si128, _mm_storeu_ps,
    _mm_sub_epi32, _mm_sub_ps, _mm_unpackhi_epi32, _mm_unpackhi_epi64, _mm_unpacklo_epi8,
    _mm_unpacklo_epi32, _mm_unpacklo_epi64,
};
use std::fmt;
use std::ops::Range;

use ardet_core::{ImageView, UprightView};
use nalgebra::Affine2;

use crate::error::OrientError;
use crate::tensor::{
    ChannelOrder, Layout, Letterbox, LetterboxRounding, PixelRect, Placement, TensorSpec,
};
use crate::upright::MAX_SIDE;

/// Fractional bits of the source coordinates.
const FRAC_BITS: u32 = 32;
/// 1.0 in source-coordinate fixed point.
const ONE: i64 = 1 << FRAC_BITS;
/// 0.5 in source-coordinate fixed point.
const HALF: i64 = ONE / 2;
/// Bits of each bilinear weight.
const WEIGHT_BITS: u32 = 7;
/// Shift from a coordinate to its weight bits.
const WEIGHT_SHIFT: u32 = FRAC_BITS - WEIGHT_BITS;
/// Mask of the weight bits.
const WEIGHT_MASK: i64 = (1 << WEIGHT_BITS) - 1;
/// Rounding term of the `2^14`-scaled bilinear sum.
const ROUND: i32 = 1 << (2 * WEIGHT_BITS - 1);
/// Bytes past `o + stride` (`o` a column's top-left tap offset) that the vector kernels may
/// read: 8-byte loads at `o + stride` and (SSE2) `o + stride + 3`.
#[cfg(target_arch = "x86_64")]
const TAP_SLACK: usize = 3 + 8;
/// Largest accepted source step per output pixel: a warp that shrinks more than this is
/// treated as singular (its fixed-point steps would not fit).
const MAX_STEP: f64 = (1u64 << 24) as f64;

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
    /// non-finite or non-invertible affine, or a source side above [`MAX_SIDE`].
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

/// The source image and `src_from_dst` (continuous pixel coordinates), validated.
struct Geometry<'a> {
    data: &'a [u8],
    stride: usize,
    width: i64,
    height: i64,
    /// `src_from_dst` rows: `x = m[0][0]·u + m[0][1]·v + m[0][2]`, `y = m[1]…`.
    m: [[f64; 3]; 2],
    /// Fixed-point source steps per output column.
    step_x: i64,
    step_y: i64,
}

/// How one output row is filled: pad outside `valid`, clamped taps in `valid` but outside
/// `safe`, the fast path in `safe`. Source coordinates of column `i` are
/// `x_ref + (i − i_ref)·step` (fixed point, index space: pixel centres at integers).
struct RowPlan {
    valid: Range<usize>,
    safe: Range<usize>,
    i_ref: usize,
    x_ref: i64,
    y_ref: i64,
}

/// The fast span of one row: fixed-point coordinates of its first column and the steps.
struct Span<'a> {
    data: &'a [u8],
    stride: usize,
    x: i64,
    y: i64,
    step_x: i64,
    step_y: i64,
}

impl Span<'_> {
    /// Interpolates columns `cols` (the first at `(self.x, self.y)`) into `sink`.
    #[inline]
    fn fill<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("ssse3") {
                // SAFETY: the CPU has SSSE3 (detected just above), the only target feature
                // the callee is compiled with beyond the x86_64 baseline.
                unsafe { self.fill_ssse3(cols, sink) }
            } else {
                // SAFETY: SSE2 is part of the x86_64 baseline, so the `sse2` target feature
                // the callee is compiled with is always present.
                unsafe { self.fill_sse2(cols, sink) }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.fill_scalar(cols, sink)
    }

    /// The portable kernel: [`bilinear`] per pixel.
    fn fill_scalar<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        let (mut x, mut y) = (self.x, self.y);
        for i in cols {
            sink.put(i, self.sample(x, y));
            x += self.step_x;
            y += self.step_y;
        }
    }

    /// The portable kernel's value at fixed-point coordinates `(x, y)` of the span.
    #[inline(always)]
    fn sample(&self, x: i64, y: i64) -> [u8; 3] {
        let (o, wx, wy) = self.tap(x, y);
        let six = |b: [u8; 8]| [b[0], b[1], b[2], b[3], b[4], b[5]];
        let top = six(load8(self.data, o));
        let bottom = six(load8(self.data, o + self.stride));
        bilinear(&top, &bottom, wx, wy)
    }

    /// Byte offset of the top-left tap and the weights of column `(x, y)`.
    #[inline(always)]
    fn tap(&self, x: i64, y: i64) -> (usize, i16, i16) {
        let xi = (x >> FRAC_BITS) as usize;
        let yi = (y >> FRAC_BITS) as usize;
        let wx = ((x >> WEIGHT_SHIFT) & WEIGHT_MASK) as i16;
        let wy = ((y >> WEIGHT_SHIFT) & WEIGHT_MASK) as i16;
        (yi * self.stride + 3 * xi, wx, wy)
    }

    /// The SSE2 kernel's horizontal stage (see [`Span::fill_vector`]): four 8-byte loads
    /// per pixel, the left and right pixels of both tap rows; unpacking the left and right
    /// bytes of r, g, b into (left, right) word pairs makes `pmaddwd` with `(128 − wx, wx)`
    /// the horizontal lerp of each row.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    fn fill_sse2<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        let (data, stride) = (self.data.as_ptr(), self.stride);
        let zero = _mm_setzero_si128();
        let pixel = |o: usize, horizontal: __m128i| {
            // SAFETY: `each_group` calls `pixel` only with `o + stride + TAP_SLACK ≤
            // data.len()` (checked for every column of the group first), so the four 8-byte
            // reads at `o`, `o + 3`, `o + stride` and `o + stride + 3` are inside `data`;
            // `_mm_loadl_epi64` has no alignment requirement.
            let [tl, tr, bl, br] = unsafe {
                [o, o + 3, o + stride, o + stride + 3]
                    .map(|o| _mm_loadl_epi64(data.add(o).cast::<__m128i>()))
            };
            let top = _mm_unpacklo_epi8(_mm_unpacklo_epi8(tl, tr), zero);
            let bottom = _mm_unpacklo_epi8(_mm_unpacklo_epi8(bl, br), zero);
            let t = _mm_madd_epi16(top, horizontal);
            let b = _mm_madd_epi16(bottom, horizontal);
            _mm_or_si128(t, _mm_slli_epi32::<16>(b))
        };
        self.fill_vector(cols, sink, pixel);
    }

    /// The SSSE3 kernel's horizontal stage (see [`Span::fill_vector`]): two 8-byte loads per
    /// pixel and one `pshufb` per tap row, which puts the (left, right) byte pairs of r, g, b
    /// in zero-extended word pairs for `pmaddwd` (no unpacking). Chosen at run time where
    /// the CPU has SSSE3 (module docs: measured faster than [`Span::fill_sse2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "ssse3")]
    fn fill_ssse3<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        let (data, stride) = (self.data.as_ptr(), self.stride);
        // Bytes (0, 3), (1, 4), (2, 5) of a tap row, i.e. (left, right) of r, g and b, each
        // byte zero-extended to a word (index −1 gives 0); lane 3 is 0.
        let pairs = _mm_setr_epi8(0, -1, 3, -1, 1, -1, 4, -1, 2, -1, 5, -1, -1, -1, -1, -1);
        let pixel = |o: usize, horizontal: __m128i| {
            // SAFETY: `each_group` calls `pixel` only with `o + stride + TAP_SLACK ≤
            // data.len()` (checked for every column of the group first), so the two 8-byte
            // reads at `o` and `o + stride` are inside `data`; `_mm_loadl_epi64` has no
            // alignment requirement.
            let [top, bottom] =
                unsafe { [o, o + stride].map(|o| _mm_loadl_epi64(data.add(o).cast::<__m128i>())) };
            let t = _mm_madd_epi16(_mm_shuffle_epi8(top, pairs), horizontal);
            let b = _mm_madd_epi16(_mm_shuffle_epi8(bottom, pairs), horizontal);
            _mm_or_si128(t, _mm_slli_epi32::<16>(b))
        };
        self.fill_vector(cols, sink, pixel);
    }

    /// The vector kernels, equal to [`Span::fill_scalar`] bit for bit: the same four-weight
    /// sum, horizontally first, then vertically, with `pmaddwd`. `pixel(o, horizontal)` is a
    /// kernel's horizontal stage for one column (top-left tap offset `o`, `(128 − wx, wx)`
    /// word pairs broadcast): lanes 0–2 hold `T_c | B_c << 16`, the horizontal lerps
    /// (≤ 32640) of the top and bottom tap rows of r, g, b, lane 3 junk. Four columns at a
    /// time ([`Span::each_group`]), the vertical stage is `pmaddwd` with `(128 − wy, wy)`,
    /// rounding and `>> 14`: per column with its weights broadcast for the interleaved sinks
    /// ([`vertical_columns`]), or after a 4x4 transpose, one register per channel with the
    /// four columns' weights as they come, for the NCHW planes ([`vertical_channels`]).
    /// Spans shorter than four columns take the portable kernel.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    #[inline]
    fn fill_vector<S, P>(&self, cols: Range<usize>, sink: &mut S, pixel: P)
    where
        S: RowSink,
        P: Fn(usize, __m128i) -> __m128i,
    {
        let n = cols.len();
        if n < 4 {
            self.fill_scalar(cols, sink);
            return;
        }
        match sink.vector() {
            VectorRow::Rgb8(mut row) => self.each_group(
                cols,
                &pixel,
                &mut row,
                |row: &mut &mut [u8], i, rows, vertical| {
                    store_rgb8(row, i, vertical_columns(rows, vertical))
                },
                |row, i, rgb| row[3 * i..3 * i + 3].copy_from_slice(&rgb),
            ),
            VectorRow::Planar(mut planar) => {
                let norm = planar.norm.sse2();
                self.each_group(
                    cols,
                    &pixel,
                    &mut planar,
                    |planar: &mut PlanarRow<'_>, i, rows, vertical| {
                        planar.store(&norm, i, vertical_channels(rows, vertical))
                    },
                    |planar, i, rgb| planar.put(i, rgb),
                );
            }
            VectorRow::Pixels => self.each_group(
                cols,
                &pixel,
                sink,
                |sink: &mut S, i, rows, vertical| {
                    for (d, px) in vertical_columns(rows, vertical).into_iter().enumerate() {
                        sink.put(i + d, to_rgb(px));
                    }
                },
                |sink, i, rgb| sink.put(i, rgb),
            ),
        }
    }

    /// Writes columns `cols` (`cols.len() ≥ 4`) to `out` in groups of four from the first:
    /// `store4(out, i, horizontal stages of columns i..i + 4, their (128 − wy, wy) word
    /// pairs)`; the last group is the span's last four
    /// columns, which may overlap the one before (those columns are then written twice, with
    /// the same values).
    ///
    /// Where every column of a group has `o + stride + TAP_SLACK ≤ data.len()` (`o` its
    /// top-left tap offset: all but the columns whose taps touch the last 11 bytes of the
    /// image; the safe span guarantees only the 6 bytes of two pixels at `o` and
    /// `o + stride`), `pixel` for each (the vector kernels' unchecked loads rely on this
    /// check); otherwise the portable kernel's values, column by column through `store1`.
    /// The weights of the four columns come from the low 32 bits of their coordinates in one
    /// register (`FRAC_BITS = 32`: bits 25–31 are the 7 weight bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    #[inline]
    fn each_group<T: ?Sized, P, F4, F1>(
        &self,
        cols: Range<usize>,
        pixel: &P,
        out: &mut T,
        mut store4: F4,
        mut store1: F1,
    ) where
        P: Fn(usize, __m128i) -> __m128i,
        F4: FnMut(&mut T, usize, [__m128i; 4], __m128i),
        F1: FnMut(&mut T, usize, [u8; 3]),
    {
        const _: () = assert!(FRAC_BITS == 32 && WEIGHT_SHIFT == 25);
        let (sx, sy) = (self.step_x, self.step_y);
        let stride = self.stride;
        // The largest top-left tap offset whose loads `pixel` may make lie inside `data`.
        let limit = self.data.len().checked_sub(stride + TAP_SLACK);
        // Low 32 bits of `d·step`, d = 0..4 (truncation to i32 keeps exactly the low 32
        // bits; the additions below wrap mod 2^32).
        let lanes =
            |step: i64| _mm_setr_epi32(0, step as i32, (2 * step) as i32, (3 * step) as i32);
        let (lanes_x, lanes_y) = (lanes(sx), lanes(sy));
        let one = _mm_set1_epi32(1 << WEIGHT_BITS);
        // `(128 − w, w)` word pairs of the four columns, `w = bits 25–31 of p + d·step`.
        let weights = |p: i64, lanes: __m128i| {
            let w = _mm_srli_epi32::<{ WEIGHT_SHIFT as i32 }>(_mm_add_epi32(
                _mm_set1_epi32(p as i32),
                lanes,
            ));
            _mm_add_epi32(_mm_sub_epi32(_mm_slli_epi32::<16>(w), w), one)
        };
        let n = cols.len();
        let mut next = 0;
        while next < n {
            // The last group may overlap the one before.
            let k = next.min(n - 4);
            next += 4;
            let i = cols.start + k;
            let x = self.x + k as i64 * sx;
            let y = self.y + k as i64 * sy;
            let offsets = [0, 1, 2, 3].map(|d| self.tap(x + d * sx, y + d * sy).0);
            let Some(limit) = limit.filter(|&limit| offsets.iter().all(|&o| o <= limit)) else {
                for (d, rgb) in self.group_scalar(x, y).into_iter().enumerate() {
                    store1(out, i + d, rgb);
                }
                continue;
            };
            debug_assert!(limit + stride + TAP_SLACK <= self.data.len());
            let h = weights(x, lanes_x);
            let rows = [
                pixel(offsets[0], _mm_shuffle_epi32::<0x00>(h)),
                pixel(offsets[1], _mm_shuffle_epi32::<0x55>(h)),
                pixel(offsets[2], _mm_shuffle_epi32::<0xAA>(h)),
                pixel(offsets[3], _mm_shuffle_epi32::<0xFF>(h)),
            ];
            store4(out, i, rows, weights(y, lanes_y));
        }
    }
}

impl Span<'_> {
    /// The portable kernel's values of the four columns from `(x, y)` (out of line: the
    /// vector kernels need it only at the image's last bytes).
    #[cfg(target_arch = "x86_64")]
    #[cold]
    #[inline(never)]
    fn group_scalar(&self, x: i64, y: i64) -> [[u8; 3]; 4] {
        let (sx, sy) = (self.step_x, self.step_y);
        [0, 1, 2, 3].map(|d| self.sample(x + d * sx, y + d * sy))
    }
}

impl<'a> Geometry<'a> {
    fn new(src: &ImageView<'a>, dst_from_src: &Affine2<f64>) -> Result<Self, OrientError> {
        if src.width() > MAX_SIDE || src.height() > MAX_SIDE {
            return Err(OrientError::TooLarge {
                field: "src".into(),
                width: src.width() as u64,
                height: src.height() as u64,
                max: MAX_SIDE as u64,
            });
        }
        let a = dst_from_src.matrix();
        for r in 0..3 {
            for c in 0..3 {
                crate::error::check_finite(|| format!("dst_from_src[{r}][{c}]"), a[(r, c)])?;
            }
        }
        let not_invertible = |reason: String| OrientError::NotInvertible {
            field: "dst_from_src".into(),
            reason,
        };
        if a[(2, 0)] != 0.0 || a[(2, 1)] != 0.0 || a[(2, 2)] != 1.0 {
            return Err(not_invertible(format!(
                "last row is [{}, {}, {}], not [0, 0, 1]",
                a[(2, 0)],
                a[(2, 1)],
                a[(2, 2)]
            )));
        }
        let (p, q, r, s) = (a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]);
        let det = p * s - q * r;
        if det == 0.0 || !det.is_finite() {
            return Err(not_invertible(format!("determinant {det}")));
        }
        let inv = [[s / det, -q / det], [-r / det, p / det]];
        let (tx, ty) = (a[(0, 2)], a[(1, 2)]);
        let m = [
            [inv[0][0], inv[0][1], -(inv[0][0] * tx + inv[0][1] * ty)],
            [inv[1][0], inv[1][1], -(inv[1][0] * tx + inv[1][1] * ty)],
        ];
        for v in m.iter().flatten() {
            if !v.is_finite() {
                return Err(not_invertible(format!("inverse entry {v}")));
            }
        }
        for v in [m[0][0], m[0][1], m[1][0], m[1][1]] {
            if v.abs() > MAX_STEP {
                return Err(not_invertible(format!(
                    "shrinks by more than 2^24 (inverse entry {v})"
                )));
            }
        }
        Ok(Geometry {
            data: src.data(),
            stride: src.stride(),
            width: src.width() as i64,
            height: src.height() as i64,
            m,
            step_x: to_fixed(m[0][0]),
            step_y: to_fixed(m[1][0]),
        })
    }

    /// Fills every row `sinks` yields (row `j` of a `out_width`-wide output).
    fn run<S: RowSink>(
        &self,
        content: PixelRect,
        out_width: usize,
        sinks: impl Iterator<Item = S>,
    ) {
        for (j, mut sink) in sinks.enumerate() {
            let plan = if (content.y0 as usize..content.y1 as usize).contains(&j) {
                self.plan_row(j, content)
            } else {
                None
            };
            let Some(plan) = plan else {
                sink.pad(0..out_width);
                continue;
            };
            sink.pad(0..plan.valid.start);
            self.clamped(&plan, plan.valid.start..plan.safe.start, &mut sink);
            self.fast(&plan, &mut sink);
            self.clamped(&plan, plan.safe.end..plan.valid.end, &mut sink);
            sink.pad(plan.valid.end..out_width);
        }
    }

    /// The spans of row `j` within `content`'s columns; `None` when no sample is inside.
    fn plan_row(&self, j: usize, content: PixelRect) -> Option<RowPlan> {
        let [[m00, m01, m02], [m10, m11, m12]] = self.m;
        let v = j as f64 + 0.5;
        // Index-space source coordinates at column 0: xs(i) = bx + m00·i.
        let bx = m00 * 0.5 + m01 * v + m02 - 0.5;
        let by = m10 * 0.5 + m11 * v + m12 - 0.5;
        let (w, h) = (self.width as f64, self.height as f64);
        let (tx0, tx1) = real_interval(m00, bx, -0.5, w - 0.5);
        let (ty0, ty1) = real_interval(m10, by, -0.5, h - 0.5);
        let (t0, t1) = (tx0.max(ty0), tx1.min(ty1));
        if t0.is_nan() || t1.is_nan() || t0 > t1 {
            return None;
        }
        // Candidate columns: the real interval widened by a column each side (the exact
        // integer test below decides), clamped to the content columns.
        let (c0, c1) = (content.x0 as f64, content.x1 as f64);
        // (Integer rounding of values clamped to a small range: exact, and no libm call.)
        let first = (floor_i64(t0.clamp(c0 - 2.0, c1 + 2.0)) as f64 - 1.0).max(c0);
        let last = (ceil_i64(t1.clamp(c0 - 2.0, c1 + 2.0)) as f64 + 1.0).min(c1 - 1.0);
        if first > last {
            return None;
        }
        let (i_ref, n) = (first as usize, (last - first) as i64 + 1);
        let x_ref = to_fixed(bx + m00 * first);
        let y_ref = to_fixed(by + m10 * first);
        let (w, h) = (self.width, self.height);
        let valid = intersect(
            fixed_interval(x_ref, self.step_x, -HALF, w * ONE - HALF, n),
            fixed_interval(y_ref, self.step_y, -HALF, h * ONE - HALF, n),
        );
        if valid.0 > valid.1 {
            return None;
        }
        let safe = if w >= 2 && h >= 2 {
            intersect(
                intersect(
                    fixed_interval(x_ref, self.step_x, 0, (w - 1) * ONE - 1, n),
                    fixed_interval(y_ref, self.step_y, 0, (h - 1) * ONE - 1, n),
                ),
                valid,
            )
        } else {
            (1, 0)
        };
        let to_range = |(k0, k1): (i64, i64)| i_ref + k0 as usize..i_ref + k1 as usize + 1;
        let valid = to_range(valid);
        let safe = if safe.0 <= safe.1 {
            to_range(safe)
        } else {
            valid.end..valid.end
        };
        Some(RowPlan {
            valid,
            safe,
            i_ref,
            x_ref,
            y_ref,
        })
    }

    /// Fixed-point coordinates of column `i`.
    #[inline]
    fn at(&self, plan: &RowPlan, i: usize) -> (i64, i64) {
        let k = (i - plan.i_ref) as i64;
        (plan.x_ref + k * self.step_x, plan.y_ref + k * self.step_y)
    }

    /// The inner loop over `plan.safe`, where every 2x2 tap is inside the image: no clamping,
    /// two 8-byte loads per pixel (see [`Span`]).
    #[inline]
    fn fast<S: RowSink>(&self, plan: &RowPlan, sink: &mut S) {
        if plan.safe.is_empty() {
            return;
        }
        let (x, y) = self.at(plan, plan.safe.start);
        let span = Span {
            data: self.data,
            stride: self.stride,
            x,
            y,
            step_x: self.step_x,
            step_y: self.step_y,
        };
        span.fill(plan.safe.clone(), sink);
    }

    /// Columns `range` with the taps clamped to the image (the half-pixel border band).
    fn clamped<S: RowSink>(&self, plan: &RowPlan, range: Range<usize>, sink: &mut S) {
        for i in range {
            let (x, y) = self.at(plan, i);
            let (xi, wx, dx) = clamp_tap(x, self.width);
            let (yi, wy, dy) = clamp_tap(y, self.height);
            let top = yi * self.stride + 3 * xi;
            let bottom = top + dy * self.stride;
            let d = self.data;
            let gather = |o: usize| {
                let n = o + 3 * dx;
                [d[o], d[o + 1], d[o + 2], d[n], d[n + 1], d[n + 2]]
            };
            sink.put(i, bilinear(&gather(top), &gather(bottom), wx, wy));
        }
    }
}

/// The 8 bytes at `o` (two RGB pixels and two more); near the end of the buffer the missing
/// bytes are 0 (the safe span guarantees the first 6 exist).
#[inline(always)]
fn load8(data: &[u8], o: usize) -> [u8; 8] {
    // Every caller passes an offset inside the image (`o < data.len() ≤ isize::MAX`), so
    // `o + 8` cannot overflow.
    if let Some(bytes) = data.get(o..o + 8).and_then(|s| s.try_into().ok()) {
        return bytes;
    }
    let mut bytes = [0u8; 8];
    let tail = data.get(o..).unwrap_or(&[]);
    let n = tail.len().min(8);
    bytes[..n].copy_from_slice(&tail[..n]);
    bytes
}

/// `(pixel index, weight of the next pixel, offset to the next pixel (0 or 1))` of a
/// fixed-point coordinate clamped to `[0, size − 1]`.
#[inline]
fn clamp_tap(coord: i64, size: i64) -> (usize, i16, usize) {
    let index = coord >> FRAC_BITS;
    let weight = ((coord >> WEIGHT_SHIFT) & WEIGHT_MASK) as i16;
    if index < 0 {
        (0, 0, 0)
    } else if index >= size - 1 {
        ((size - 1) as usize, 0, 0)
    } else {
        (index as usize, weight, 1)
    }
}

/// Bilinear interpolation of one channel between `tl`, `tr` (top) and `bl`, `br` (bottom)
/// with 7-bit weights `wx`, `wy` of the right and bottom pixels, rounded to 0–255: two
/// horizontal lerps in 16 bits (`(p << 7) + (q − p)·wx ≤ 32640`) and a vertical one in 32,
/// which is the four-weight sum
/// `(tl·(128−wx)(128−wy) + tr·wx(128−wy) + bl·(128−wx)wy + br·wx·wy + 2^13) >> 14`, exactly.
#[inline(always)]
fn lerp2(tl: u8, tr: u8, bl: u8, br: u8, wx: i16, wy: i16) -> u8 {
    let t = ((tl as i16) << WEIGHT_BITS) + (tr as i16 - tl as i16) * wx;
    let b = ((bl as i16) << WEIGHT_BITS) + (br as i16 - bl as i16) * wx;
    ((((t as i32) << WEIGHT_BITS) + (b - t) as i32 * wy as i32 + ROUND) >> (2 * WEIGHT_BITS)) as u8
}

/// [`lerp2`] for the three channels of `top = [tl, tr]`, `bottom = [bl, br]` (RGB RGB).
#[inline(always)]
fn bilinear(top: &[u8; 6], bottom: &[u8; 6], wx: i16, wy: i16) -> [u8; 3] {
    let lerp = |c: usize| lerp2(top[c], top[c + 3], bottom[c], bottom[c + 3], wx, wy);
    [lerp(0), lerp(1), lerp(2)]
}

/// `value · 2^32`, rounded (saturating; callers keep values far inside `i64`).
#[inline]
fn to_fixed(value: f64) -> i64 {
    (value * ONE as f64).round() as i64
}

/// The real `t` with `lo ≤ a·t + b ≤ hi` as `(t0, t1)`; empty when `t0 > t1` (or NaN).
fn real_interval(a: f64, b: f64, lo: f64, hi: f64) -> (f64, f64) {
    if a == 0.0 {
        if lo <= b && b <= hi {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (f64::INFINITY, f64::NEG_INFINITY)
        }
    } else {
        let (t0, t1) = ((lo - b) / a, (hi - b) / a);
        (t0.min(t1), t0.max(t1))
    }
}

/// The `k ∈ [0, n)` with `lo ≤ x + k·d ≤ hi`, exactly, as an inclusive `(k0, k1)`; empty when
/// `k0 > k1`. `x + k·d` is monotone in `k`, so each end is the first `k` where a monotone
/// predicate turns true: a floating-point guess (`⌈(bound − x)/d⌉` or `⌊(bound − x)/d⌋ + 1`)
/// checked with exact `i128` tests, and a bisection where the check fails (no integer
/// division: this runs four times per output row).
fn fixed_interval(x: i64, d: i64, lo: i64, hi: i64, n: i64) -> (i64, i64) {
    let at = |k: i64| x as i128 + k as i128 * d as i128;
    let (lo_w, hi_w) = (lo as i128, hi as i128);
    let ratio = |bound: i64| (bound as f64 - x as f64) / d as f64;
    let (k0, k1) = if d == 0 {
        if lo <= x && x <= hi {
            (0, n - 1)
        } else {
            (1, 0)
        }
    } else if d > 0 {
        (
            first_true(n, ceil_i64(ratio(lo)), |k| at(k) >= lo_w),
            first_true(n, floor_i64(ratio(hi)).saturating_add(1), |k| at(k) > hi_w) - 1,
        )
    } else {
        (
            first_true(n, ceil_i64(ratio(hi)), |k| at(k) <= hi_w),
            first_true(n, floor_i64(ratio(lo)).saturating_add(1), |k| at(k) < lo_w) - 1,
        )
    };
    if k0 > k1 { (1, 0) } else { (k0, k1) }
}

/// `⌈v⌉` as an integer (saturating; NaN gives 0), without a libm call (SSE2 has no
/// rounding instruction).
fn ceil_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) < v {
        t.saturating_add(1)
    } else {
        t
    }
}

/// `⌊v⌋` as an integer (saturating; NaN gives 0).
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// The first `k ∈ [0, n]` with `pred(k)` (`n` when there is none) for a `pred` that is false
/// and then true: `guess` (clamped to `[0, n]`) when it checks out, else a bisection, so the
/// result is exact whatever the guess.
fn first_true(n: i64, guess: i64, pred: impl Fn(i64) -> bool) -> i64 {
    let n = n.max(0);
    let k = guess.clamp(0, n);
    if (k == n || pred(k)) && (k == 0 || !pred(k - 1)) {
        return k;
    }
    // Invariant: the answer lies in [low, high].
    let (mut low, mut high) = (0, n);
    while low < high {
        let mid = low + (high - low) / 2;
        if pred(mid) {
            high = mid;
        } else {
            low = mid + 1;
        }
    }
    low
}

fn intersect(a: (i64, i64), b: (i64, i64)) -> (i64, i64) {
    (a.0.max(b.0), a.1.min(b.1))
}

/// Where one output row goes.
trait RowSink {
    /// Pad columns `range`.
    fn pad(&mut self, range: Range<usize>);
    /// Column `i` gets source values `rgb`.
    fn put(&mut self, i: usize, rgb: [u8; 3]);
    /// How the vector kernels write four columns at once: by default through [`RowSink::put`].
    #[cfg(target_arch = "x86_64")]
    fn vector(&mut self) -> VectorRow<'_> {
        VectorRow::Pixels
    }
}

/// A row as the vector kernels write it (see [`RowSink::vector`]).
#[cfg(target_arch = "x86_64")]
enum VectorRow<'a> {
    /// Interleaved RGB8: [`store_rgb8`].
    Rgb8(&'a mut [u8]),
    /// NCHW planes, normalised in registers: [`PlanarRow::store`].
    Planar(PlanarRow<'a>),
    /// Column by column through [`RowSink::put`].
    Pixels,
}

/// `(raw·scale − mean) / std` per **source** channel: [`TensorSpec::normalise`]'s operands,
/// so that evaluating it in SSE registers (IEEE single precision, the same three operations
/// in the same order) gives the tables' values bit for bit.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
struct Norm {
    scale: f32,
    mean: [f32; 3],
    std: [f32; 3],
}

impl Norm {
    fn of(spec: &TensorSpec) -> Self {
        let tensor = |c: usize| spec.channel_order.tensor_channel(c);
        Norm {
            scale: spec.scale,
            mean: [0, 1, 2].map(|c| spec.mean[tensor(c)]),
            std: [0, 1, 2].map(|c| spec.std[tensor(c)]),
        }
    }

    /// The operands broadcast to four lanes.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse2")]
    fn sse2(&self) -> NormSse2 {
        NormSse2 {
            scale: _mm_set1_ps(self.scale),
            mean: self.mean.map(|m| _mm_set1_ps(m)),
            std: self.std.map(|s| _mm_set1_ps(s)),
        }
    }
}

/// [`Norm`] in SSE registers.
#[cfg(target_arch = "x86_64")]
struct NormSse2 {
    scale: __m128,
    mean: [__m128; 3],
    std: [__m128; 3],
}

/// One row of each NCHW plane, indexed by source channel, for the vector kernels.
#[cfg(target_arch = "x86_64")]
struct PlanarRow<'a> {
    r: &'a mut [f32],
    g: &'a mut [f32],
    b: &'a mut [f32],
    norm: &'a Norm,
}

#[cfg(target_arch = "x86_64")]
impl PlanarRow<'_> {
    /// Columns `i..i + 4` from [`vertical_channels`] (one register per source channel):
    /// `(raw·scale − mean) / std` four columns at a time.
    #[target_feature(enable = "sse2")]
    #[inline]
    fn store(&mut self, norm: &NormSse2, i: usize, channels: [__m128i; 3]) {
        let planes = [&mut *self.r, &mut *self.g, &mut *self.b];
        for (c, (plane, raw)) in planes.into_iter().zip(channels).enumerate() {
            let scaled = _mm_mul_ps(_mm_cvtepi32_ps(raw), norm.scale);
            let value = _mm_div_ps(_mm_sub_ps(scaled, norm.mean[c]), norm.std[c]);
            let out = &mut plane[i..i + 4];
            // SAFETY: `out` is 4 writable `f32` (the slice index checked it), 16 bytes;
            // `_mm_storeu_ps` has no alignment requirement.
            unsafe { _mm_storeu_ps(out.as_mut_ptr(), value) }
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl PlanarRow<'_> {
    /// Column `i` gets source values `rgb`, normalised one by one (the same operations as
    /// [`TensorSpec::normalise`], so the same values as the tables).
    fn put(&mut self, i: usize, rgb: [u8; 3]) {
        let n = self.norm;
        let value = |c: usize| (rgb[c] as f32 * n.scale - n.mean[c]) / n.std[c];
        self.r[i] = value(0);
        self.g[i] = value(1);
        self.b[i] = value(2);
    }
}

/// The vertical stage of four columns (`rows[d]`: `T_c | B_c << 16` in lanes 0–2, see
/// [`Span::fill_vector`]; `vertical`: the columns' `(128 − wy, wy)` word pairs), column by
/// column: lanes 0–2 of each result are the rounded source channels (0–255), lane 3 junk.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
fn vertical_columns(rows: [__m128i; 4], vertical: __m128i) -> [__m128i; 4] {
    let round = _mm_set1_epi32(ROUND);
    let column = |rows: __m128i, vertical: __m128i| {
        let sum = _mm_add_epi32(_mm_madd_epi16(rows, vertical), round);
        _mm_srai_epi32::<{ 2 * WEIGHT_BITS as i32 }>(sum)
    };
    [
        column(rows[0], _mm_shuffle_epi32::<0x00>(vertical)),
        column(rows[1], _mm_shuffle_epi32::<0x55>(vertical)),
        column(rows[2], _mm_shuffle_epi32::<0xAA>(vertical)),
        column(rows[3], _mm_shuffle_epi32::<0xFF>(vertical)),
    ]
}

/// The vertical stage of four columns (as [`vertical_columns`]) after a 4x4 transpose: one
/// register per source channel, lane `d` for column `d`, the weights as they come.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
fn vertical_channels(rows: [__m128i; 4], vertical: __m128i) -> [__m128i; 3] {
    let rg01 = _mm_unpacklo_epi32(rows[0], rows[1]);
    let rg23 = _mm_unpacklo_epi32(rows[2], rows[3]);
    let b01 = _mm_unpackhi_epi32(rows[0], rows[1]);
    let b23 = _mm_unpackhi_epi32(rows[2], rows[3]);
    let round = _mm_set1_epi32(ROUND);
    [
        _mm_unpacklo_epi64(rg01, rg23),
        _mm_unpackhi_epi64(rg01, rg23),
        _mm_unpacklo_epi64(b01, b23),
    ]
    .map(|channel| {
        let sum = _mm_add_epi32(_mm_madd_epi16(channel, vertical), round);
        _mm_srai_epi32::<{ 2 * WEIGHT_BITS as i32 }>(sum)
    })
}

/// Source values of one [`vertical_columns`] column (lanes 0–2, each 0–255).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
fn to_rgb(px: __m128i) -> [u8; 3] {
    let bytes = _mm_packus_epi16(_mm_packs_epi32(px, px), px);
    let [r, g, b, _] = _mm_cvtsi128_si32(bytes).to_le_bytes();
    [r, g, b]
}

/// Interleaved RGB8 columns `i..i + 4` of `row` from [`vertical_columns`]: packed
/// to 16 bytes `r g b - r g b - …`, squeezed to 12 in two 64-bit registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
#[inline]
fn store_rgb8(row: &mut [u8], i: usize, px: [__m128i; 4]) {
    let bytes = _mm_packus_epi16(_mm_packs_epi32(px[0], px[1]), _mm_packs_epi32(px[2], px[3]));
    // Each 64-bit half `rgb- rgb-` to `rgbrgb 00`, then the upper half's 6 bytes moved
    // down to bytes 6–11.
    let low3 = _mm_set1_epi64x(0xff_ffff);
    let next3 = _mm_set1_epi64x(0xffff_ff00_0000);
    let halves = _mm_or_si128(
        _mm_and_si128(bytes, low3),
        _mm_and_si128(_mm_srli_epi64::<8>(bytes), next3),
    );
    let upper = _mm_and_si128(halves, _mm_setr_epi32(0, 0, -1, -1));
    let packed = _mm_or_si128(_mm_move_epi64(halves), _mm_srli_si128::<2>(upper));
    let out = &mut row[3 * i..3 * i + 12];
    out[..8].copy_from_slice(&_mm_cvtsi128_si64(packed).to_le_bytes());
    let last = _mm_cvtsi128_si32(_mm_srli_si128::<8>(packed));
    out[8..].copy_from_slice(&last.to_le_bytes());
}

/// One row of each NCHW plane, indexed by source channel.
struct PlanarF32<'a> {
    r: &'a mut [f32],
    g: &'a mut [f32],
    b: &'a mut [f32],
    lut: &'a [[f32; 256]; 3],
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    norm: &'a Norm,
    pad: [f32; 3],
}

impl RowSink for PlanarF32<'_> {
    fn pad(&mut self, range: Range<usize>) {
        self.r[range.clone()].fill(self.pad[0]);
        self.g[range.clone()].fill(self.pad[1]);
        self.b[range].fill(self.pad[2]);
    }

    #[inline(always)]
    fn put(&mut self, i: usize, rgb: [u8; 3]) {
        self.r[i] = self.lut[0][rgb[0] as usize];
        self.g[i] = self.lut[1][rgb[1] as usize];
        self.b[i] = self.lut[2][rgb[2] as usize];
    }

    #[cfg(target_arch = "x86_64")]
    fn vector(&mut self) -> VectorRow<'_> {
        VectorRow::Planar(PlanarRow {
            r: self.r,
            g: self.g,
            b: self.b,
            norm: self.norm,
        })
    }
}

/// One NHWC row; `position[c]` is the tensor channel of source channel `c`.
struct InterleavedF32<'a> {
    row: &'a mut [f32],
    position: [usize; 3],
    lut: &'a [[f32; 256]; 3],
    pad: [f32; 3],
}

impl RowSink for InterleavedF32<'_> {
    fn pad(&mut self, range: Range<usize>) {
        let mut pixel = [0.0; 3];
        for c in 0..3 {
            pixel[self.position[c]] = self.pad[c];
        }
        for out in self.row[3 * range.start..3 * range.end].chunks_exact_mut(3) {
            out.copy_from_slice(&pixel);
        }
    }

    #[inline(always)]
    fn put(&mut self, i: usize, rgb: [u8; 3]) {
        let out = &mut self.row[3 * i..3 * i + 3];
        for c in 0..3 {
            out[self.position[c]] = self.lut[c][rgb[c] as usize];
        }
    }
}

/// One interleaved RGB8 row.
struct Rgb8<'a> {
    row: &'a mut [u8],
    pad: [u8; 3],
}

impl RowSink for Rgb8<'_> {
    fn pad(&mut self, range: Range<usize>) {
        for out in self.row[3 * range.start..3 * range.end].chunks_exact_mut(3) {
            out.copy_from_slice(&self.pad);
        }
    }

    #[inline(always)]
    fn put(&mut self, i: usize, rgb: [u8; 3]) {
        self.row[3 * i..3 * i + 3].copy_from_slice(&rgb);
    }

    #[cfg(target_arch = "x86_64")]
    fn vector(&mut self) -> VectorRow<'_> {
        VectorRow::Rgb8(self.row)
    }
}

#[cfg(test)]
#[path = "warp_tests.rs"]
mod tests;
