//! The portable SIMD kernel: the SSE2 kernel's arithmetic written with the `wide` crate's
//! vectors, so that it compiles to NEON on `aarch64` (and to SSE2 on `x86_64`, where it is
//! only run on request, for measurement and for the bit-identity test). Safe code: every load
//! is a checked slice.
//!
//! Per column, `L` holds the 8 bytes at the top-left tap `o` and the 8 at `o + stride` (the
//! bottom-left), `R` the same 3 bytes (one pixel) further on; `unpack_low(L, R)` interleaves
//! the top row's left and right bytes (`zip1` on NEON, `punpcklbw` on SSE2), so that its
//! first six bytes, zero-extended to words, are the (left, right) pairs of r, g, b, and a dot
//! product with `(128 − wx, wx)` (`pmaddwd`; `smull` + `addp`) is the horizontal lerp of
//! each channel, `T_c ≤ 32640`; `unpack_high` gives the bottom row's `B_c` likewise. The
//! vertical stage is one more dot product of the `(T_c, B_c)` word pairs with
//! `(128 − wy, wy)`, rounded and shifted by 14: the four-weight sum of
//! [`lerp2`](super::scalar::lerp2), exactly.
//!
//! The `(T_c, B_c)` pairs are built as `T_c | B_c << 16` in 32-bit lanes read as 16-bit ones,
//! which puts `T_c` first only on a little-endian target; a big-endian one runs the scalar
//! kernel instead ([`super::WarpKernel::active`]).

use std::ops::Range;

use wide::{i16x8, i32x4, u8x16, u64x2};

use super::plan::{ROUND, Span, WEIGHT_BITS};
use super::sink::RowSink;

/// Bytes read past a column's top-left (or bottom-left) tap offset: 8 at `+3`.
const READ: usize = 3 + 8;

impl Span<'_> {
    /// The portable SIMD kernel (module docs), one column per step; a column whose bottom
    /// row's loads would pass the end of the image (its last 11 bytes) takes
    /// [`Span::sample`]. Out of line (one call per row), so that the kernels the CPU does
    /// not run leave the code around the dispatch as it was.
    #[inline(never)]
    pub(super) fn fill_simd<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        let (data, stride) = (self.data, self.stride);
        let one = i32x4::splat(1 << WEIGHT_BITS);
        let round = i32x4::splat(ROUND);
        // `(128 − w, w)` word pairs, four times, from the weight `w`.
        let pairs = |w: i16| -> i16x8 {
            let w = i32x4::splat(w as i32);
            bytemuck::cast((w << 16) - w + one)
        };
        let (mut x, mut y) = (self.x, self.y);
        for i in cols {
            let (o, wx, wy) = self.tap(x, y);
            // One check for both tap rows: `block` is the `stride + READ` bytes from `o`, so
            // `block[stride..]` is the bottom row's `READ`. The span guarantees only the 6
            // bytes at `o + stride`, hence the fallback at the image's last bytes.
            let taps = data
                .get(o..o + stride + READ)
                .map(|block| (&block[..READ], &block[stride..]));
            let rgb = match taps {
                Some((top, bottom)) => {
                    let word = |row: &[u8], at: usize| {
                        let mut bytes = [0u8; 8];
                        bytes.copy_from_slice(&row[at..at + 8]);
                        u64::from_ne_bytes(bytes)
                    };
                    let left: u8x16 = bytemuck::cast(u64x2::new([word(top, 0), word(bottom, 0)]));
                    let right: u8x16 = bytemuck::cast(u64x2::new([word(top, 3), word(bottom, 3)]));
                    let horizontal = pairs(wx);
                    let t = i16x8::from_u8x16_low(u8x16::unpack_low(left, right)).dot(horizontal);
                    let b = i16x8::from_u8x16_low(u8x16::unpack_high(left, right)).dot(horizontal);
                    let rows: i16x8 = bytemuck::cast(t | (b << 16));
                    let sum = rows.dot(pairs(wy)) + round;
                    let [r, g, b, _] = (sum >> (2 * WEIGHT_BITS)).to_array();
                    [r as u8, g as u8, b as u8]
                }
                None => self.sample(x, y),
            };
            sink.put(i, rgb);
            x += self.step_x;
            y += self.step_y;
        }
    }
}
