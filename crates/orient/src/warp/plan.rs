//! Row planning: the validated source geometry, the split of each output row into pad, the
//! clamped border band and the fast span whose 2x2 taps are all inside the image, and the
//! exact fixed-point (32.32) and interval arithmetic that split rests on. [`Span::fill`]
//! hands the fast span to a kernel (`scalar`; `simd`, the portable SIMD one, NEON on `aarch64`;
//! or on `x86_64` the vector kernels in `x86`: AVX2, SSSE3 or SSE2, the best the CPU has).

use std::ops::Range;

use ardet_core::{ImageView, PixelFormat};
use nalgebra::Affine2;

use crate::error::OrientError;
use crate::tensor::PixelRect;
use crate::upright::MAX_SIDE;

use super::WarpKernel;
use super::sink::RowSink;
use super::taps::SourceTaps;

/// Fractional bits of the source coordinates.
pub(super) const FRAC_BITS: u32 = 32;
/// 1.0 in source-coordinate fixed point.
const ONE: i64 = 1 << FRAC_BITS;
/// 0.5 in source-coordinate fixed point.
const HALF: i64 = ONE / 2;
/// Bits of each bilinear weight.
pub(super) const WEIGHT_BITS: u32 = 7;
/// Shift from a coordinate to its weight bits.
pub(super) const WEIGHT_SHIFT: u32 = FRAC_BITS - WEIGHT_BITS;
/// Mask of the weight bits.
const WEIGHT_MASK: i64 = (1 << WEIGHT_BITS) - 1;
/// Rounding term of the `2^14`-scaled bilinear sum.
pub(super) const ROUND: i32 = 1 << (2 * WEIGHT_BITS - 1);
/// Largest accepted source step per output pixel: a warp that shrinks more than this is
/// treated as singular (its fixed-point steps would not fit).
const MAX_STEP: f64 = (1u64 << 24) as f64;

/// The source image and `src_from_dst` (continuous pixel coordinates), validated.
pub(super) struct Geometry<'a> {
    /// Every layout but packed RGB8 (which the vector kernels read through `data`/`stride`).
    taps: Option<SourceTaps<'a>>,
    pub(super) data: &'a [u8],
    pub(super) stride: usize,
    pub(super) width: i64,
    pub(super) height: i64,
    /// `src_from_dst` rows: `x = m[0][0]·u + m[0][1]·v + m[0][2]`, `y = m[1]…`.
    m: [[f64; 3]; 2],
    /// Fixed-point source steps per output column.
    pub(super) step_x: i64,
    pub(super) step_y: i64,
}

/// How one output row is filled: pad outside `valid`, clamped taps in `valid` but outside
/// `safe`, the fast path in `safe`. Source coordinates of column `i` are
/// `x_ref + (i − i_ref)·step` (fixed point, index space: pixel centres at integers).
pub(super) struct RowPlan {
    pub(super) valid: Range<usize>,
    pub(super) safe: Range<usize>,
    i_ref: usize,
    x_ref: i64,
    y_ref: i64,
}

/// The fast span of one row: fixed-point coordinates of its first column and the steps.
pub(super) struct Span<'a> {
    pub(super) data: &'a [u8],
    pub(super) stride: usize,
    pub(super) x: i64,
    pub(super) y: i64,
    pub(super) step_x: i64,
    pub(super) step_y: i64,
}

impl Span<'_> {
    /// Interpolates columns `cols` (the first at `(self.x, self.y)`) into `sink`.
    #[inline]
    pub(super) fn fill<S: RowSink>(&self, cols: Range<usize>, sink: &mut S) {
        match WarpKernel::active() {
            // SAFETY: `active` returns `Avx2` only where the CPU has AVX2 (detected), which
            // implies every target feature the callee is compiled with (AVX2 and the SSE
            // levels below it).
            #[cfg(target_arch = "x86_64")]
            WarpKernel::Avx2 => unsafe { self.fill_avx2(cols, sink) },
            // SAFETY: `active` returns `Ssse3` only where the CPU has SSSE3 (detected), the
            // only target feature the callee is compiled with beyond the x86_64 baseline.
            #[cfg(target_arch = "x86_64")]
            WarpKernel::Ssse3 => unsafe { self.fill_ssse3(cols, sink) },
            // SAFETY: SSE2 is part of the x86_64 baseline, so the `sse2` target feature the
            // callee is compiled with is always present.
            #[cfg(target_arch = "x86_64")]
            WarpKernel::Sse2 => unsafe { self.fill_sse2(cols, sink) },
            #[cfg(target_endian = "little")]
            WarpKernel::Simd => self.fill_simd(cols, sink),
            WarpKernel::Portable => self.fill_scalar(cols, sink),
            // Kernels this target does not compile (`active` never returns them).
            #[allow(unreachable_patterns)]
            _ => self.fill_scalar(cols, sink),
        }
    }

    /// Byte offset of the top-left tap and the weights of column `(x, y)`.
    #[inline(always)]
    pub(super) fn tap(&self, x: i64, y: i64) -> (usize, i16, i16) {
        let xi = (x >> FRAC_BITS) as usize;
        let yi = (y >> FRAC_BITS) as usize;
        let wx = ((x >> WEIGHT_SHIFT) & WEIGHT_MASK) as i16;
        let wy = ((y >> WEIGHT_SHIFT) & WEIGHT_MASK) as i16;
        (yi * self.stride + 3 * xi, wx, wy)
    }
}

impl<'a> Geometry<'a> {
    pub(super) fn new(
        src: &ImageView<'a>,
        dst_from_src: &Affine2<f64>,
    ) -> Result<Self, OrientError> {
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
            taps: (src.format() != PixelFormat::Rgb8).then(|| SourceTaps::of(src.pixels())),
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
    pub(super) fn run<S: RowSink>(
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
            if let Some(taps) = &self.taps {
                self.fill_taps(taps, &plan, plan.valid.clone(), &mut sink);
            } else {
                self.clamped(&plan, plan.valid.start..plan.safe.start, &mut sink);
                self.fast(&plan, &mut sink);
                self.clamped(&plan, plan.safe.end..plan.valid.end, &mut sink);
            }
            sink.pad(plan.valid.end..out_width);
        }
    }

    /// The spans of row `j` within `content`'s columns; `None` when no sample is inside.
    pub(super) fn plan_row(&self, j: usize, content: PixelRect) -> Option<RowPlan> {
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
    pub(super) fn at(&self, plan: &RowPlan, i: usize) -> (i64, i64) {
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
}

/// `(pixel index, weight of the next pixel, offset to the next pixel (0 or 1))` of a
/// fixed-point coordinate clamped to `[0, size − 1]`.
#[inline]
pub(super) fn clamp_tap(coord: i64, size: i64) -> (usize, i16, usize) {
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
pub(super) fn fixed_interval(x: i64, d: i64, lo: i64, hi: i64, n: i64) -> (i64, i64) {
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
