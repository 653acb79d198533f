//! The portable scalar kernel: [`bilinear`] per pixel (16-bit horizontal lerps, a 32-bit
//! vertical one, every load bounds-checked), over the fast span and, with clamped taps, over
//! the border band.

use std::ops::Range;

use super::plan::{Geometry, ROUND, RowPlan, Span, WEIGHT_BITS, clamp_tap};
use super::sink::RowSink;

impl Span<'_> {
    /// The portable kernel: [`bilinear`] per pixel.
    pub(super) fn fill_scalar<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        let (mut x, mut y) = (self.x, self.y);
        for i in cols {
            sink.put(i, self.sample(x, y));
            x += self.step_x;
            y += self.step_y;
        }
    }

    /// The portable kernel's value at fixed-point coordinates `(x, y)` of the span.
    #[inline(always)]
    pub(super) fn sample(&self, x: i64, y: i64) -> [u8; 3] {
        let (o, wx, wy) = self.tap(x, y);
        let six = |b: [u8; 8]| [b[0], b[1], b[2], b[3], b[4], b[5]];
        let top = six(load8(self.data, o));
        let bottom = six(load8(self.data, o + self.stride));
        bilinear(&top, &bottom, wx, wy)
    }
}

impl Geometry<'_> {
    /// Columns `range` with the taps clamped to the image (the half-pixel border band).
    pub(super) fn clamped<S: RowSink>(&self, plan: &RowPlan, range: Range<usize>, sink: &mut S) {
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

/// Bilinear interpolation of one channel between `tl`, `tr` (top) and `bl`, `br` (bottom)
/// with 7-bit weights `wx`, `wy` of the right and bottom pixels, rounded to 0–255: two
/// horizontal lerps in 16 bits (`(p << 7) + (q − p)·wx ≤ 32640`) and a vertical one in 32,
/// which is the four-weight sum
/// `(tl·(128−wx)(128−wy) + tr·wx(128−wy) + bl·(128−wx)wy + br·wx·wy + 2^13) >> 14`, exactly.
#[inline(always)]
pub(super) fn lerp2(tl: u8, tr: u8, bl: u8, br: u8, wx: i16, wy: i16) -> u8 {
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
