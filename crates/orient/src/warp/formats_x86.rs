//! The SSE2 kernels of the layouts other than RGB8, one output pixel at a time with the
//! channels side by side in one register: for 4:2:0 YUV the four taps converted
//! (`luma[Y] + u_terms[U] + v_terms[V]`, `>> 20`, clamped to 0–255), for 4-byte packed pixels
//! (RGBA8, BGRA8) the two pixels of each tap row from one 8-byte read; then the same two-stage
//! `pmaddwd` bilinear sum as the RGB8 kernels. Equal to `formats`' portable loop bit for bit
//! (a unit test compares them; the format tests compare both with the RGB8 warp of the
//! converted frame). SSE2 is the `x86_64` baseline: no detection needed. Loads are bounds
//! checked (no `unsafe` beyond the target-feature calls and the table reads).

use std::arch::x86_64::{
    __m128i, _mm_add_epi32, _mm_cvtsi128_si32, _mm_loadu_si128, _mm_madd_epi16, _mm_max_epi16,
    _mm_min_epi16, _mm_or_si128, _mm_packs_epi32, _mm_packus_epi16, _mm_set1_epi16, _mm_set1_epi32,
    _mm_set1_epi64x, _mm_setzero_si128, _mm_shuffle_epi32, _mm_slli_epi32, _mm_srai_epi32,
    _mm_srli_si128, _mm_unpacklo_epi8, _mm_unpacklo_epi16,
};
use std::ops::Range;

use super::plan::{Geometry, ROUND, RowPlan, WEIGHT_BITS, clamp_tap};
use super::sink::RowSink;
use super::taps::{PackedTaps, YuvTaps};

impl Geometry<'_> {
    /// Columns `range` of a YUV source (taps clamped as in `formats`).
    #[target_feature(enable = "sse2")]
    pub(super) fn fill_yuv_sse2<S: RowSink>(
        &self,
        t: &YuvTaps<'_>,
        plan: &RowPlan,
        range: Range<usize>,
        sink: &mut S,
    ) {
        let zero = _mm_setzero_si128();
        let max = _mm_set1_epi16(255);
        let one = 1i32 << WEIGHT_BITS;
        // SAFETY (both loads): `[i32; 4]` is 16 readable bytes; `_mm_loadu_si128` has no
        // alignment requirement.
        let u_terms = |u: u8| unsafe { _mm_loadu_si128(t.u_terms[u as usize].as_ptr().cast()) };
        let v_terms = |v: u8| unsafe { _mm_loadu_si128(t.v_terms[v as usize].as_ptr().cast()) };
        let chroma =
            |i: usize, j: usize| _mm_add_epi32(u_terms(t.u.at(i, j)), v_terms(t.v.at(i, j)));
        // (r, g, b, junk) of a tap: luma plus chroma terms, >> 20 (saturated below).
        let tap = |luma: u8, c: __m128i| {
            _mm_srai_epi32::<20>(_mm_add_epi32(_mm_set1_epi32(t.luma[luma as usize]), c))
        };
        // Two taps (left, right) → their clamped channels as (left, right) word pairs.
        let pairs = |left: __m128i, right: __m128i| {
            let both = _mm_min_epi16(_mm_max_epi16(_mm_packs_epi32(left, right), zero), max);
            _mm_unpacklo_epi16(both, _mm_srli_si128::<8>(both))
        };
        let (rs, ps) = (t.y.row_stride, t.y.pixel_stride);
        for i in range {
            let (x, y) = self.at(plan, i);
            let (xi, wx, dx) = clamp_tap(x, self.width);
            let (yi, wy, dy) = clamp_tap(y, self.height);
            let (i0, i1, j0, j1) = (xi / 2, (xi + dx) / 2, yi / 2, (yi + dy) / 2);
            let (top, bottom) = (yi * rs, (yi + dy) * rs);
            let (left, right) = (xi * ps, (xi + dx) * ps);
            let luma = |o: usize| t.y.data[o];
            let top = pairs(
                tap(luma(top + left), chroma(i0, j0)),
                tap(luma(top + right), chroma(i1, j0)),
            );
            let bottom = pairs(
                tap(luma(bottom + left), chroma(i0, j1)),
                tap(luma(bottom + right), chroma(i1, j1)),
            );
            let (wx, wy) = (wx as i32, wy as i32);
            let horizontal = _mm_set1_epi32((wx << 16) | (one - wx));
            let vertical = _mm_set1_epi32((wy << 16) | (one - wy));
            // T_c | B_c << 16 (each ≤ 32640), then the vertical lerp, rounded.
            let rows = _mm_or_si128(
                _mm_madd_epi16(top, horizontal),
                _mm_slli_epi32::<16>(_mm_madd_epi16(bottom, horizontal)),
            );
            let sum = _mm_add_epi32(_mm_madd_epi16(rows, vertical), _mm_set1_epi32(ROUND));
            let value = _mm_srai_epi32::<{ 2 * WEIGHT_BITS as i32 }>(sum);
            let bytes = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packs_epi32(value, zero), zero));
            let [r, g, b, _] = bytes.to_le_bytes();
            sink.put(i, [r, g, b]);
        }
    }

    /// Columns `range` of a 4-byte packed source (RGBA8, BGRA8), taps clamped as in
    /// `formats`.
    #[target_feature(enable = "sse2")]
    pub(super) fn fill_packed4_sse2<S: RowSink>(
        &self,
        t: &PackedTaps<'_>,
        plan: &RowPlan,
        range: Range<usize>,
        sink: &mut S,
    ) {
        debug_assert_eq!(t.bytes_per_pixel, 4);
        let zero = _mm_setzero_si128();
        let one = 1i32 << WEIGHT_BITS;
        // The 8 bytes of the left and right pixels of a tap row as (left, right) word pairs
        // of bytes 0..4: (b0, b0'), (b1, b1'), (b2, b2'), (b3, b3').
        let row = |o: usize, dx: usize| {
            let bytes: [u8; 8] = match t.data.get(o..o + 8) {
                Some(b) if dx == 1 => b.try_into().unwrap_or([0; 8]),
                _ => {
                    let mut b = [0u8; 8];
                    b[..4].copy_from_slice(&t.data[o..o + 4]);
                    let r = o + 4 * dx;
                    b[4..].copy_from_slice(&t.data[r..r + 4]);
                    b
                }
            };
            let words = _mm_unpacklo_epi8(_mm_set1_epi64x(i64::from_le_bytes(bytes)), zero);
            _mm_unpacklo_epi16(words, _mm_srli_si128::<8>(words))
        };
        let bgra = t.rgb == [2, 1, 0];
        for i in range {
            let (x, y) = self.at(plan, i);
            let (xi, wx, dx) = clamp_tap(x, self.width);
            let (yi, wy, dy) = clamp_tap(y, self.height);
            let top = yi * t.stride + 4 * xi;
            let (wx, wy) = (wx as i32, wy as i32);
            let horizontal = _mm_set1_epi32((wx << 16) | (one - wx));
            let vertical = _mm_set1_epi32((wy << 16) | (one - wy));
            let rows = _mm_or_si128(
                _mm_madd_epi16(row(top, dx), horizontal),
                _mm_slli_epi32::<16>(_mm_madd_epi16(row(top + dy * t.stride, dx), horizontal)),
            );
            let sum = _mm_add_epi32(_mm_madd_epi16(rows, vertical), _mm_set1_epi32(ROUND));
            let mut value = _mm_srai_epi32::<{ 2 * WEIGHT_BITS as i32 }>(sum);
            if bgra {
                value = _mm_shuffle_epi32::<0b11_00_01_10>(value);
            }
            let bytes = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packs_epi32(value, zero), zero));
            let [r, g, b, _] = bytes.to_le_bytes();
            sink.put(i, [r, g, b]);
        }
    }
}
