//! The output sinks: where the values of one output row go ([`RowSink`]), into an NCHW
//! plane triple, an NHWC row (both `f32` through the normalisation tables) or an RGB8 row,
//! and the normalisation operands [`Norm`] the vector kernels evaluate in registers.

use std::ops::Range;

use crate::tensor::TensorSpec;

/// Where one output row goes.
pub(super) trait RowSink {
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

/// `(raw·scale − mean) / std` per **source** channel: [`TensorSpec::normalise`]'s operands,
/// so that evaluating it in SSE registers (IEEE single precision, the same three operations
/// in the same order) gives the tables' values bit for bit.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(super) struct Norm {
    pub(super) scale: f32,
    pub(super) mean: [f32; 3],
    pub(super) std: [f32; 3],
}

impl Norm {
    pub(super) fn of(spec: &TensorSpec) -> Self {
        let tensor = |c: usize| spec.channel_order.tensor_channel(c);
        Norm {
            scale: spec.scale,
            mean: [0, 1, 2].map(|c| spec.mean[tensor(c)]),
            std: [0, 1, 2].map(|c| spec.std[tensor(c)]),
        }
    }
}

/// One row of each NCHW plane, indexed by source channel.
pub(super) struct PlanarF32<'a> {
    pub(super) r: &'a mut [f32],
    pub(super) g: &'a mut [f32],
    pub(super) b: &'a mut [f32],
    pub(super) lut: &'a [[f32; 256]; 3],
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(super) norm: &'a Norm,
    pub(super) pad: [f32; 3],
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
pub(super) struct InterleavedF32<'a> {
    pub(super) row: &'a mut [f32],
    pub(super) position: [usize; 3],
    pub(super) lut: &'a [[f32; 256]; 3],
    pub(super) pad: [f32; 3],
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
pub(super) struct Rgb8<'a> {
    pub(super) row: &'a mut [u8],
    pub(super) pad: [u8; 3],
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

#[cfg(target_arch = "x86_64")]
/// A row as the vector kernels write it (see [`RowSink::vector`]).
pub(super) enum VectorRow<'a> {
    /// Interleaved RGB8: [`store_rgb8`].
    Rgb8(&'a mut [u8]),
    /// NCHW planes, normalised in registers: [`PlanarRow::store`].
    Planar(PlanarRow<'a>),
    /// Column by column through [`RowSink::put`].
    Pixels,
}

#[cfg(target_arch = "x86_64")]
/// One row of each NCHW plane, indexed by source channel, for the vector kernels.
pub(super) struct PlanarRow<'a> {
    pub(super) r: &'a mut [f32],
    pub(super) g: &'a mut [f32],
    pub(super) b: &'a mut [f32],
    pub(super) norm: &'a Norm,
}
