//! One frame's points projected into the virtual camera and bucketed by image cell, so that a
//! box only tests the points of the cells it overlaps instead of every point of the frame.

use ardet_core::nalgebra::Point3;
use ardet_core::{BBox, UprightView};

/// Cells per image axis: 16 x 16 cells of 40 x 30 px on a 640x480 canvas.
const GRID: usize = 16;
const CELLS: usize = GRID * GRID;
/// The bucket of dropped points (behind the camera, too close, non-finite depth), after the
/// cells.
const DUMP: usize = CELLS;

/// Points of one frame, projected once. Structure of arrays, bucketed by cell: the points of
/// cell `i` (row-major, `i = row · GRID + col`) are at `cell_start[i]..cell_start[i + 1]`, and
/// the first `len` entries are the points kept.
///
/// Points that project outside the canvas are kept in the nearest border cell (boxes are not
/// clipped to the canvas either), so the cell range of a box always holds every point inside
/// it: the cell index `clamp(trunc(u / cell_w))` is monotone in `u`.
#[derive(Debug, Clone)]
pub(crate) struct ProjectedPoints {
    /// Projection order (staging for the bucket sort).
    staged_u: Vec<f64>,
    staged_v: Vec<f64>,
    staged_in_camera: [Vec<f64>; 3],
    staged_cell: Vec<u16>,
    /// Bucketed by cell.
    u: Vec<f64>,
    v: Vec<f64>,
    in_camera: [Vec<f64>; 3],
    cell_start: [usize; CELLS + 1],
    cells_per_px: [f64; 2],
    /// Points kept this frame (the buffers may be longer: they only grow).
    len: usize,
}

/// The cell column (or row) of pixel coordinate `x`, clamped to the grid.
#[inline]
fn cell_of(x: f64, cells_per_px: f64) -> usize {
    // `as i32` truncates and saturates (NaN → 0); the clamp keeps off-canvas coordinates in
    // the border cells. Both steps are monotone in `x`.
    ((x * cells_per_px) as i32).clamp(0, GRID as i32 - 1) as usize
}

/// Grows `buf` to at least `n` elements; never shrinks it.
fn grow<T: Copy>(buf: &mut Vec<T>, n: usize, fill: T) {
    if buf.len() < n {
        buf.resize(n, fill);
    }
}

impl Default for ProjectedPoints {
    fn default() -> Self {
        ProjectedPoints {
            staged_u: Vec::new(),
            staged_v: Vec::new(),
            staged_in_camera: Default::default(),
            staged_cell: Vec::new(),
            u: Vec::new(),
            v: Vec::new(),
            in_camera: Default::default(),
            cell_start: [0; CELLS + 1],
            cells_per_px: [0.0; 2],
            len: 0,
        }
    }
}

impl ProjectedPoints {
    /// Number of points kept this frame.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Capacity of the per-point buffers (to check reuse in tests).
    #[cfg(test)]
    pub(crate) fn capacity(&self) -> usize {
        self.u.capacity()
    }

    /// Address of the first per-point buffer (to check reuse in tests).
    #[cfg(test)]
    pub(crate) fn buffer_ptr(&self) -> *const f64 {
        self.u.as_ptr()
    }

    /// Projects every world point into the camera of `upright` (pose `world_from_camera`,
    /// intrinsics `K'`), keeping points with a finite depth `z > z_min_m`, and buckets them by
    /// cell.
    ///
    /// Three simple passes (measured faster than one fused, compacting pass): project every
    /// point; give each its cell, or the dump bucket past the last cell when it is dropped;
    /// counting-sort into cell order.
    pub(crate) fn project(
        &mut self,
        points_in_world: &[Point3<f64>],
        upright: &UprightView,
        z_min_m: f64,
    ) {
        let camera_from_world = upright.world_from_camera.inverse();
        let r = camera_from_world.rotation.to_rotation_matrix().into_inner();
        let t = camera_from_world.translation.vector;
        let k = &upright.intrinsics;
        let cells_per_px = [GRID as f64 / k.width as f64, GRID as f64 / k.height as f64];
        self.cells_per_px = cells_per_px;

        // Buffers only ever grow: no allocation (nor clearing) once the largest frame is seen.
        // Local slices, so that the loops do not reload the buffers through `self`.
        let n_in = points_in_world.len();
        grow(&mut self.staged_cell, n_in, 0);
        for buf in [
            &mut self.staged_u,
            &mut self.staged_v,
            &mut self.u,
            &mut self.v,
        ]
        .into_iter()
        .chain(self.staged_in_camera.iter_mut())
        .chain(self.in_camera.iter_mut())
        {
            grow(buf, n_in, 0.0);
        }
        let [sx, sy, sz] = &mut self.staged_in_camera;
        let (sx, sy, sz) = (&mut sx[..n_in], &mut sy[..n_in], &mut sz[..n_in]);
        let (su, sv) = (&mut self.staged_u[..n_in], &mut self.staged_v[..n_in]);
        let scell = &mut self.staged_cell[..n_in];

        for (i, p) in points_in_world.iter().enumerate() {
            let pc = r * p.coords + t;
            let inv_z = 1.0 / pc.z;
            su[i] = k.fx * pc.x * inv_z + k.cx;
            sv[i] = k.fy * pc.y * inv_z + k.cy;
            sx[i] = pc.x;
            sy[i] = pc.y;
            sz[i] = pc.z;
        }

        let mut counts = [0usize; CELLS + 1];
        for i in 0..n_in {
            let (u, v, z) = (su[i], sv[i], sz[i]);
            // `z > z_min` is false for NaN. A point kept with a non-finite `u` or `v` is never
            // selected (`select_in_box` only accepts finite boxes, and NaN compares false), and
            // a finite `u`, `v`, `z` imply a finite `x`, `y`: no NaN or infinity ever reaches a
            // median.
            let keep = (z > z_min_m) & (z < f64::INFINITY);
            let cell = if keep {
                cell_of(v, cells_per_px[1]) * GRID + cell_of(u, cells_per_px[0])
            } else {
                DUMP
            };
            scell[i] = cell as u16;
            counts[cell] += 1;
        }
        self.len = n_in - counts[DUMP];

        // Counting sort by cell; `cursor` is where the next point of each cell goes. The
        // dropped points land after `len`, where no cell range reaches.
        let mut cursor = [0usize; CELLS + 1];
        let mut start = 0;
        for (cell, &count) in counts.iter().enumerate() {
            self.cell_start[cell] = start;
            cursor[cell] = start;
            start += count;
        }
        let [dx, dy, dz] = &mut self.in_camera;
        let (dx, dy, dz) = (&mut dx[..n_in], &mut dy[..n_in], &mut dz[..n_in]);
        let (du, dv) = (&mut self.u[..n_in], &mut self.v[..n_in]);
        for i in 0..n_in {
            let slot = &mut cursor[scell[i] as usize];
            let j = *slot;
            *slot += 1;
            du[j] = su[i];
            dv[j] = sv[i];
            dx[j] = sx[i];
            dy[j] = sy[i];
            dz[j] = sz[i];
        }
    }

    /// Writes the camera-frame coordinates of the points whose projection lies inside `bbox`
    /// (borders included) to the front of `out` (each at least [`Self::len`] long) and returns
    /// how many there are. A box with a non-finite corner selects nothing.
    pub(crate) fn select_in_box(&self, bbox: &BBox, out: &mut [Vec<f64>; 3]) -> usize {
        let (x0, y0, x1, y1) = (bbox.x0, bbox.y0, bbox.x1, bbox.y1);
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
            return 0;
        }
        let [per_col, per_row] = self.cells_per_px;
        let (col0, col1) = (cell_of(x0, per_col), cell_of(x1, per_col));
        let (row0, row1) = (cell_of(y0, per_row), cell_of(y1, per_row));
        if col0 > col1 || row0 > row1 {
            return 0;
        }
        let [ox, oy, oz] = out;
        let [cx, cy, cz] = &self.in_camera;
        // `cell_start` holds offsets into the first `len` elements only.
        let mut count = 0usize;
        for row in row0..=row1 {
            // The cells col0..=col1 of one row are contiguous.
            let from = self.cell_start[row * GRID + col0];
            let to = self.cell_start[row * GRID + col1 + 1];
            let (us, vs) = (&self.u[from..to], &self.v[from..to]);
            let (xs, ys, zs) = (&cx[from..to], &cy[from..to], &cz[from..to]);
            // Branch-free compaction: write every point at `count`, advance only when it
            // is inside. `count` never exceeds the number of points visited (≤ `len`).
            for i in 0..us.len() {
                let (u, v) = (us[i], vs[i]);
                let inside = (u >= x0) & (u <= x1) & (v >= y0) & (v <= y1);
                ox[count] = xs[i];
                oy[count] = ys[i];
                oz[count] = zs[i];
                count += inside as usize;
            }
        }
        count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_core::nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use ardet_core::{ArFrame, Gravity, Intrinsics};
    use proptest::prelude::*;

    /// Every kept point, brute force: (u, v, camera-frame point), for comparison.
    fn brute_force(
        points: &[Point3<f64>],
        upright: &UprightView,
        z_min_m: f64,
    ) -> Vec<(f64, f64, [f64; 3])> {
        let k = &upright.intrinsics;
        points
            .iter()
            .map(|p| upright.world_from_camera.inverse_transform_point(p))
            .filter(|pc| pc.z > z_min_m)
            .map(|pc| {
                let u = k.fx * pc.x / pc.z + k.cx;
                let v = k.fy * pc.y / pc.z + k.cy;
                (u, v, [pc.x, pc.y, pc.z])
            })
            .collect()
    }

    proptest! {
        /// The grid selects exactly the points a scan of every point selects, for boxes on,
        /// across and off the canvas and points projecting off the canvas.
        #[test]
        fn grid_selection_equals_brute_force(
            pts in prop::collection::vec(
                (-4.0..4.0f64, -4.0..4.0f64, -1.0..6.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z)),
                0..300,
            ),
            boxes in prop::collection::vec(
                (-400.0..1000.0f64, -400.0..900.0f64, 0.0..700.0f64, 0.0..600.0f64),
                1..8,
            ),
            yaw in -1.0..1.0f64,
        ) {
            let k = Intrinsics::new(480.0, 500.0, 300.0, 250.0, 640, 480).unwrap();
            let pose = Isometry3::from_parts(
                Translation3::new(0.3, -0.2, 0.1),
                UnitQuaternion::from_euler_angles(0.1, yaw, 0.05),
            );
            let world: Vec<_> = pts.iter().map(|p| pose * p).collect();
            let frame = ArFrame::new(k, pose, Gravity::arcore_world()).with_points(&world);
            let upright = UprightView::identity(&frame);
            let mut grid = ProjectedPoints::default();
            grid.project(&world, &upright, 0.05);
            let all = brute_force(&world, &upright, 0.05);
            prop_assert_eq!(grid.len(), all.len());
            let mut out: [Vec<f64>; 3] = Default::default();
            for axis in &mut out {
                axis.resize(grid.len(), 0.0);
            }
            for (x, y, w, h) in boxes {
                let bbox = BBox::new(x, y, x + w, y + h).unwrap();
                let n = grid.select_in_box(&bbox, &mut out);
                let got: Vec<[f64; 3]> = (0..n).map(|i| [out[0][i], out[1][i], out[2][i]]).collect();
                // The brute force divides where the grid multiplies by 1/z: compare the
                // selections away from the box borders only.
                let margin = 1e-9;
                let strictly_inside = all.iter().filter(|(u, v, _)| {
                    *u > bbox.x0 + margin && *u < bbox.x1 - margin && *v > bbox.y0 + margin && *v < bbox.y1 - margin
                }).count();
                let loosely_inside = all.iter().filter(|(u, v, _)| {
                    *u >= bbox.x0 - margin && *u <= bbox.x1 + margin && *v >= bbox.y0 - margin && *v <= bbox.y1 + margin
                });
                prop_assert!(n >= strictly_inside && n <= loosely_inside.clone().count());
                let want: Vec<[f64; 3]> = loosely_inside.map(|(_, _, p)| *p).collect();
                // (The brute force rotates with the quaternion, the grid with the matrix.)
                let near = |a: &[f64; 3], b: &[f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9);
                for p in &got {
                    prop_assert!(want.iter().any(|q| near(p, q)), "{:?} selected but not inside", p);
                }
            }
        }
    }

    #[test]
    fn a_box_with_non_finite_or_inverted_corners_selects_nothing() {
        let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap();
        let world = [Point3::new(0.0, 0.0, 2.0), Point3::new(0.1, 0.1, 2.0)];
        let frame =
            ArFrame::new(k, Isometry3::identity(), Gravity::arcore_world()).with_points(&world);
        let mut grid = ProjectedPoints::default();
        grid.project(&world, &UprightView::identity(&frame), 0.05);
        let mut out: [Vec<f64>; 3] = [vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]];
        let nan_box = BBox {
            x0: f64::NAN,
            y0: 0.0,
            x1: 640.0,
            y1: 480.0,
        };
        assert_eq!(grid.select_in_box(&nan_box, &mut out), 0);
        let infinite = BBox {
            x0: 0.0,
            y0: 0.0,
            x1: f64::INFINITY,
            y1: 480.0,
        };
        assert_eq!(grid.select_in_box(&infinite, &mut out), 0);
        let inverted = BBox {
            x0: 600.0,
            y0: 0.0,
            x1: 10.0,
            y1: 480.0,
        };
        assert_eq!(grid.select_in_box(&inverted, &mut out), 0);
        let all = BBox {
            x0: 0.0,
            y0: 0.0,
            x1: 640.0,
            y1: 480.0,
        };
        assert_eq!(grid.select_in_box(&all, &mut out), 2);
    }
}
