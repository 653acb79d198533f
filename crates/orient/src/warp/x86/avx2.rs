//! The AVX2 kernel: the SSSE3 kernel's arithmetic ([`Span::fill_vector`]) eight columns per
//! step, two columns per 256-bit register. Register `k` of a step holds column `k` in its low
//! 128-bit lane and column `k + 4` in its high one, so every in-lane instruction (`vpshufb`,
//! `vpmaddwd`, the 32-bit unpacks of the transpose) does for two columns what the SSSE3 kernel
//! does for one, and the weights of the eight columns come from one register (the low 32 bits
//! of their coordinates, as there). Chosen at run time where the CPU has AVX2.

use std::arch::x86_64::{
    __m128, __m256, __m256i, _mm_storel_epi64, _mm_storeu_si128, _mm256_add_epi32,
    _mm256_castsi256_si128, _mm256_cvtepi32_ps, _mm256_div_ps, _mm256_extracti128_si256,
    _mm256_loadu2_m128i, _mm256_madd_epi16, _mm256_mul_ps, _mm256_or_si256, _mm256_packs_epi32,
    _mm256_packus_epi16, _mm256_permutevar8x32_epi32, _mm256_set_m128, _mm256_set1_epi32,
    _mm256_setr_epi8, _mm256_setr_epi32, _mm256_shuffle_epi8, _mm256_shuffle_epi32,
    _mm256_slli_epi32, _mm256_srai_epi32, _mm256_srli_epi32, _mm256_storeu_ps, _mm256_sub_epi32,
    _mm256_sub_ps, _mm256_unpackhi_epi32, _mm256_unpackhi_epi64, _mm256_unpacklo_epi32,
    _mm256_unpacklo_epi64,
};
use std::ops::Range;

use super::super::plan::{FRAC_BITS, ROUND, Span, WEIGHT_BITS, WEIGHT_SHIFT};
use super::super::sink::{PlanarRow, RowSink, VectorRow};
use super::{NormSse2, to_rgb};

/// Bytes past `o + stride` (`o` a column's top-left tap offset) that the kernel may read: a
/// 16-byte load at `o + stride`.
const TAP_SLACK: usize = 16;

impl Span<'_> {
    /// The AVX2 kernel, equal to [`Span::fill_scalar`] bit for bit (module docs). Spans
    /// shorter than eight columns take the SSSE3 kernel.
    #[target_feature(enable = "avx2")]
    pub(in super::super) fn fill_avx2<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        if cols.len() < 8 {
            self.fill_ssse3(cols, sink);
            return;
        }
        match sink.vector() {
            VectorRow::Rgb8(mut row) => self.each_group8(
                cols,
                &mut row,
                |row: &mut &mut [u8], i, rows, vertical| {
                    store_rgb8(row, i, vertical_columns(rows, vertical))
                },
                |row, i, rgb| row[3 * i..3 * i + 3].copy_from_slice(&rgb),
            ),
            VectorRow::Planar(mut planar) => {
                let norm = NormAvx2::of(&planar.norm.sse2());
                self.each_group8(
                    cols,
                    &mut planar,
                    |planar: &mut PlanarRow<'_>, i, rows, vertical| {
                        planar.store8(&norm, i, vertical_channels(rows, vertical))
                    },
                    |planar, i, rgb| planar.put(i, rgb),
                );
            }
            VectorRow::Pixels => self.each_group8(
                cols,
                sink,
                |sink: &mut S, i, rows, vertical| {
                    for (k, px) in vertical_columns(rows, vertical).into_iter().enumerate() {
                        sink.put(i + k, to_rgb(_mm256_castsi256_si128(px)));
                        sink.put(i + k + 4, to_rgb(_mm256_extracti128_si256::<1>(px)));
                    }
                },
                |sink, i, rgb| sink.put(i, rgb),
            ),
        }
    }

    /// [`Span::each_group`] eight columns at a time (`cols.len() ≥ 8`; the last group is the
    /// span's last eight columns and may overlap the one before): `store8(out, i, the
    /// horizontal stages of columns (i + k, i + k + 4) for k = 0..4, the eight columns'
    /// (128 − wy, wy) word pairs in column order)`, or, for a group with a column whose loads
    /// would pass the end of the image (`o + stride + 16 > data.len()`), the portable
    /// kernel's values through `store1`.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn each_group8<T: ?Sized, F8, F1>(
        &self,
        cols: Range<usize>,
        out: &mut T,
        mut store8: F8,
        mut store1: F1,
    ) where
        F8: FnMut(&mut T, usize, [__m256i; 4], __m256i),
        F1: FnMut(&mut T, usize, [u8; 3]),
    {
        const _: () = assert!(FRAC_BITS == 32 && WEIGHT_SHIFT == 25);
        let (sx, sy) = (self.step_x, self.step_y);
        let (data, stride) = (self.data.as_ptr(), self.stride);
        let limit = self.data.len().checked_sub(stride + TAP_SLACK);
        // Low 32 bits of `d·step`, d = 0..8 (wrapping, as in `each_group`).
        let lanes = |s: i64| {
            let d = |k: i64| (k * s) as i32;
            _mm256_setr_epi32(0, d(1), d(2), d(3), d(4), d(5), d(6), d(7))
        };
        let (lanes_x, lanes_y) = (lanes(sx), lanes(sy));
        let one = _mm256_set1_epi32(1 << WEIGHT_BITS);
        let weights = |p: i64, lanes: __m256i| {
            let w = _mm256_srli_epi32::<{ WEIGHT_SHIFT as i32 }>(_mm256_add_epi32(
                _mm256_set1_epi32(p as i32),
                lanes,
            ));
            _mm256_add_epi32(_mm256_sub_epi32(_mm256_slli_epi32::<16>(w), w), one)
        };
        // The SSSE3 kernel's `pairs` in both lanes.
        #[rustfmt::skip]
        let pairs = _mm256_setr_epi8(
            0, -1, 3, -1, 1, -1, 4, -1, 2, -1, 5, -1, -1, -1, -1, -1,
            0, -1, 3, -1, 1, -1, 4, -1, 2, -1, 5, -1, -1, -1, -1, -1,
        );
        let n = cols.len();
        let mut next = 0;
        while next < n {
            let k = next.min(n - 8);
            next += 8;
            let i = cols.start + k;
            let x = self.x + k as i64 * sx;
            let y = self.y + k as i64 * sy;
            let o: [usize; 8] =
                std::array::from_fn(|d| self.tap(x + d as i64 * sx, y + d as i64 * sy).0);
            let Some(limit) = limit.filter(|&limit| o.iter().all(|&o| o <= limit)) else {
                let (x4, y4) = (x + 4 * sx, y + 4 * sy);
                let group = self
                    .group_scalar(x, y)
                    .into_iter()
                    .chain(self.group_scalar(x4, y4));
                for (d, rgb) in group.enumerate() {
                    store1(out, i + d, rgb);
                }
                continue;
            };
            debug_assert!(limit + stride + TAP_SLACK <= self.data.len());
            let h = weights(x, lanes_x);
            // Columns `a` (low lane) and `a + 4` (high lane), with their `(128 − wx, wx)`
            // pairs broadcast in each lane: `T_c | B_c << 16` as in `fill_vector`.
            let pixel_pair = |a: usize, horizontal: __m256i| {
                // SAFETY: every column of the group has `o + stride + 16 ≤ data.len()`
                // (checked just above), so the four 16-byte reads at `o[a]`, `o[a + 4]` and
                // those plus `stride` are inside `data`; `_mm256_loadu2_m128i` has no
                // alignment requirement.
                let [top, bottom] = unsafe {
                    [0, stride].map(|r| {
                        _mm256_loadu2_m128i(
                            data.add(o[a + 4] + r).cast(),
                            data.add(o[a] + r).cast(),
                        )
                    })
                };
                let t = _mm256_madd_epi16(_mm256_shuffle_epi8(top, pairs), horizontal);
                let b = _mm256_madd_epi16(_mm256_shuffle_epi8(bottom, pairs), horizontal);
                _mm256_or_si256(t, _mm256_slli_epi32::<16>(b))
            };
            let rows = [
                pixel_pair(0, _mm256_shuffle_epi32::<0x00>(h)),
                pixel_pair(1, _mm256_shuffle_epi32::<0x55>(h)),
                pixel_pair(2, _mm256_shuffle_epi32::<0xAA>(h)),
                pixel_pair(3, _mm256_shuffle_epi32::<0xFF>(h)),
            ];
            store8(out, i, rows, weights(y, lanes_y));
        }
    }
}

/// The vertical stage (as the SSE2 `vertical_columns`) of the eight columns, `rows[k]` and
/// the result `k` holding columns `k` (low lane) and `k + 4` (high lane).
#[target_feature(enable = "avx2")]
#[inline]
fn vertical_columns(rows: [__m256i; 4], vertical: __m256i) -> [__m256i; 4] {
    let round = _mm256_set1_epi32(ROUND);
    let column = |rows: __m256i, vertical: __m256i| {
        let sum = _mm256_add_epi32(_mm256_madd_epi16(rows, vertical), round);
        _mm256_srai_epi32::<{ 2 * WEIGHT_BITS as i32 }>(sum)
    };
    [
        column(rows[0], _mm256_shuffle_epi32::<0x00>(vertical)),
        column(rows[1], _mm256_shuffle_epi32::<0x55>(vertical)),
        column(rows[2], _mm256_shuffle_epi32::<0xAA>(vertical)),
        column(rows[3], _mm256_shuffle_epi32::<0xFF>(vertical)),
    ]
}

/// The vertical stage after the in-lane 4x4 transpose: one register per source channel, its
/// dword `d` for column `d` (the low lane's transpose gives columns 0–3, the high lane's 4–7),
/// the weights as they come.
#[target_feature(enable = "avx2")]
#[inline]
fn vertical_channels(rows: [__m256i; 4], vertical: __m256i) -> [__m256i; 3] {
    let rg01 = _mm256_unpacklo_epi32(rows[0], rows[1]);
    let rg23 = _mm256_unpacklo_epi32(rows[2], rows[3]);
    let b01 = _mm256_unpackhi_epi32(rows[0], rows[1]);
    let b23 = _mm256_unpackhi_epi32(rows[2], rows[3]);
    let round = _mm256_set1_epi32(ROUND);
    [
        _mm256_unpacklo_epi64(rg01, rg23),
        _mm256_unpackhi_epi64(rg01, rg23),
        _mm256_unpacklo_epi64(b01, b23),
    ]
    .map(|channel| {
        let sum = _mm256_add_epi32(_mm256_madd_epi16(channel, vertical), round);
        _mm256_srai_epi32::<{ 2 * WEIGHT_BITS as i32 }>(sum)
    })
}

/// Interleaved RGB8 columns `i..i + 8` of `row` from [`vertical_columns`]: packed to
/// `r g b -` per column (columns 0–3 in the low lane, 4–7 in the high one, as the SSE2
/// `store_rgb8`'s 16 bytes), squeezed to 12 bytes per lane, the two lanes' 12 bytes made
/// contiguous, 24 bytes stored.
#[target_feature(enable = "avx2")]
#[inline]
fn store_rgb8(row: &mut [u8], i: usize, px: [__m256i; 4]) {
    let bytes = _mm256_packus_epi16(
        _mm256_packs_epi32(px[0], px[1]),
        _mm256_packs_epi32(px[2], px[3]),
    );
    #[rustfmt::skip]
    let squeeze = _mm256_setr_epi8(
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
    );
    let packed = _mm256_permutevar8x32_epi32(
        _mm256_shuffle_epi8(bytes, squeeze),
        _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 3, 7),
    );
    let out = &mut row[3 * i..3 * i + 24];
    // SAFETY: `out` is 24 writable bytes (the slice index checked it): 16 at its start and 8
    // at byte 16; neither store has an alignment requirement.
    unsafe {
        _mm_storeu_si128(out.as_mut_ptr().cast(), _mm256_castsi256_si128(packed));
        _mm_storel_epi64(
            out.as_mut_ptr().add(16).cast(),
            _mm256_extracti128_si256::<1>(packed),
        );
    }
}

/// [`NormSse2`] in both lanes.
struct NormAvx2 {
    scale: __m256,
    mean: [__m256; 3],
    std: [__m256; 3],
}

impl NormAvx2 {
    #[target_feature(enable = "avx2")]
    fn of(n: &NormSse2) -> Self {
        let both = |v: __m128| _mm256_set_m128(v, v);
        NormAvx2 {
            scale: both(n.scale),
            mean: n.mean.map(both),
            std: n.std.map(both),
        }
    }
}

impl PlanarRow<'_> {
    /// Columns `i..i + 8` from [`vertical_channels`]: `(raw·scale − mean) / std` eight
    /// columns at a time (the same three IEEE operations as the SSE2 `store`).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn store8(&mut self, norm: &NormAvx2, i: usize, channels: [__m256i; 3]) {
        let planes = [&mut *self.r, &mut *self.g, &mut *self.b];
        for (c, (plane, raw)) in planes.into_iter().zip(channels).enumerate() {
            let scaled = _mm256_mul_ps(_mm256_cvtepi32_ps(raw), norm.scale);
            let value = _mm256_div_ps(_mm256_sub_ps(scaled, norm.mean[c]), norm.std[c]);
            let out = &mut plane[i..i + 8];
            // SAFETY: `out` is 8 writable `f32` (the slice index checked it), 32 bytes;
            // `_mm256_storeu_ps` has no alignment requirement.
            unsafe { _mm256_storeu_ps(out.as_mut_ptr(), value) }
        }
    }
}
