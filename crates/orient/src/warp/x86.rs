//! The `x86_64` vector kernels (SSE2, and SSSE3 chosen at run time): the horizontal stages,
//! the four-column groups with their range check, the vertical stages and the stores into
//! the RGB8 row or the NCHW planes (normalised in registers). The AVX2 kernel, eight columns
//! per step with the same arithmetic, is in `avx2`.

mod avx2;

use std::arch::x86_64::{
    __m128, __m128i, _mm_add_epi32, _mm_and_si128, _mm_cvtepi32_ps, _mm_cvtsi128_si32,
    _mm_cvtsi128_si64, _mm_div_ps, _mm_loadl_epi64, _mm_madd_epi16, _mm_move_epi64, _mm_mul_ps,
    _mm_or_si128, _mm_packs_epi32, _mm_packus_epi16, _mm_set1_epi32, _mm_set1_epi64x, _mm_set1_ps,
    _mm_setr_epi8, _mm_setr_epi32, _mm_setzero_si128, _mm_shuffle_epi8, _mm_shuffle_epi32,
    _mm_slli_epi32, _mm_srai_epi32, _mm_srli_epi32, _mm_srli_epi64, _mm_srli_si128, _mm_storeu_ps,
    _mm_sub_epi32, _mm_sub_ps, _mm_unpackhi_epi32, _mm_unpackhi_epi64, _mm_unpacklo_epi8,
    _mm_unpacklo_epi32, _mm_unpacklo_epi64,
};
use std::ops::Range;

use super::plan::{FRAC_BITS, ROUND, Span, WEIGHT_BITS, WEIGHT_SHIFT};
use super::sink::{Norm, PlanarRow, RowSink, VectorRow};

/// Bytes past `o + stride` (`o` a column's top-left tap offset) that the vector kernels may
/// read: 8-byte loads at `o + stride` and (SSE2) `o + stride + 3`.
const TAP_SLACK: usize = 3 + 8;

impl Span<'_> {
    /// The SSE2 kernel's horizontal stage (see [`Span::fill_vector`]): four 8-byte loads
    /// per pixel, the left and right pixels of both tap rows; unpacking the left and right
    /// bytes of r, g, b into (left, right) word pairs makes `pmaddwd` with `(128 − wx, wx)`
    /// the horizontal lerp of each row.
    #[target_feature(enable = "sse2")]
    pub(super) fn fill_sse2<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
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
    #[target_feature(enable = "ssse3")]
    pub(super) fn fill_ssse3<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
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
    #[cold]
    #[inline(never)]
    fn group_scalar(&self, x: i64, y: i64) -> [[u8; 3]; 4] {
        let (sx, sy) = (self.step_x, self.step_y);
        [0, 1, 2, 3].map(|d| self.sample(x + d * sx, y + d * sy))
    }
}

impl Norm {
    /// The operands broadcast to four lanes.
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
struct NormSse2 {
    scale: __m128,
    mean: [__m128; 3],
    std: [__m128; 3],
}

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

impl PlanarRow<'_> {
    /// Column `i` gets source values `rgb`, normalised one by one (the same operations as
    /// [`TensorSpec::normalise`](crate::TensorSpec::normalise), so the same values as the
    /// tables).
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
#[target_feature(enable = "sse2")]
#[inline]
fn to_rgb(px: __m128i) -> [u8; 3] {
    let bytes = _mm_packus_epi16(_mm_packs_epi32(px, px), px);
    let [r, g, b, _] = _mm_cvtsi128_si32(bytes).to_le_bytes();
    [r, g, b]
}

/// Interleaved RGB8 columns `i..i + 4` of `row` from [`vertical_columns`]: packed
/// to 16 bytes `r g b - r g b - …`, squeezed to 12 in two 64-bit registers.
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
