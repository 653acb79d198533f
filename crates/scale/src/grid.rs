//! One frame's points projected into the virtual camera and bucketed by image cell, so that a
//! box only tests the points of the cells it overlaps instead of every point of the frame.

use ardet_core::nalgebra::{Matrix3, Point3, Vector3};
use ardet_core::{BBox, UprightView};

/// Cells per image axis: 16 x 16 cells of 40 x 30 px on a 640x480 canvas.
const GRID: usize = 16;
const CELLS: usize = GRID * GRID;
/// The bucket of dropped points (behind the camera, too close, non-finite depth), after the
/// cells.
const DUMP: usize = CELLS;

/// Points of one frame, projected once, in input order (structure of arrays), with an index
/// bucketed by cell: the points of cell `i` (row-major, `i = row · GRID + col`) are
/// `order[cell_start[i]..cell_start[i + 1]]`, and the first `len` entries of `order` are the
/// points kept.
///
/// Points that project outside the canvas are kept in the nearest border cell (boxes are not
/// clipped to the canvas either), so the cell range of a box always holds every point inside
/// it: the cell index ([`cell_of`]) is monotone in `u` and `v`.
///
/// Indices and counts are `u32`: a frame holds fewer than 2^32 points (96 GiB of them).
#[derive(Debug, Clone)]
pub(crate) struct ProjectedPoints {
    /// Per point, in input order: pixel coordinates and camera-frame coordinates.
    u: Vec<f64>,
    v: Vec<f64>,
    in_camera: [Vec<f64>; 3],
    /// Per point, in input order: its cell, or [`DUMP`] when dropped.
    cell: Vec<u16>,
    /// Point indices sorted by cell (a counting sort moves one `u32` per point, not the
    /// points' five coordinates).
    order: Vec<u32>,
    cell_start: [u32; CELLS + 1],
    cells_per_px: [f64; 2],
    /// Points kept this frame (the buffers may be longer: they only grow).
    len: usize,
}

/// The cell column (or row) of pixel coordinate `x`: `x · cells_per_px` clamped to
/// `[0, GRID − 1]` and rounded to the nearest integer, so the border cells are half as wide
/// as the others (a NaN lands in cell 0).
///
/// Every step is monotone in `x`, which is all the selection needs: a point inside a box lies
/// in the cell range of the box's corners. Branch-free arithmetic (the rounding adds 2^52,
/// whose unit in the last place is 1), so that the loop computing every point's cell is
/// vectorized.
#[inline]
fn cell_of(x: f64, cells_per_px: f64) -> usize {
    const ROUND: f64 = 4_503_599_627_370_496.0; // 2^52
    // `max` returns 0 for a NaN `x`.
    let clamped = (x * cells_per_px).max(0.0).min((GRID - 1) as f64);
    ((clamped + ROUND).to_bits() & (GRID as u64 - 1)) as usize
}

/// What [`ProjectedPoints::project`] needs of the virtual camera.
struct Camera {
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
    focal: [f64; 2],
    principal: [f64; 2],
    cells_per_px: [f64; 2],
    z_min_m: f64,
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
            u: Vec::new(),
            v: Vec::new(),
            in_camera: Default::default(),
            cell: Vec::new(),
            order: Vec::new(),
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
    /// Simple passes (each vectorized or branch-free): project every point; give each its cell,
    /// or the dump bucket past the last cell when it is dropped; count per cell;
    /// counting-sort the point indices into cell order.
    pub(crate) fn project(
        &mut self,
        points_in_world: &[Point3<f64>],
        upright: &UprightView,
        z_min_m: f64,
    ) {
        let camera_from_world = upright.world_from_virtual.inverse();
        let k = &upright.intrinsics;
        let camera = Camera {
            rotation: camera_from_world.rotation.to_rotation_matrix().into_inner(),
            translation: camera_from_world.translation.vector,
            focal: [k.fx, k.fy],
            principal: [k.cx, k.cy],
            cells_per_px: [GRID as f64 / k.width as f64, GRID as f64 / k.height as f64],
            z_min_m,
        };
        self.cells_per_px = camera.cells_per_px;

        // Buffers only ever grow: no allocation (nor clearing) once the largest frame is seen.
        let n_in = points_in_world.len();
        grow(&mut self.cell, n_in, 0);
        grow(&mut self.order, n_in, 0);
        for buf in [&mut self.u, &mut self.v]
            .into_iter()
            .chain(self.in_camera.iter_mut())
        {
            grow(buf, n_in, 0.0);
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (detected just above), all `stage_avx2` requires.
            // Measured: 1 µs of the scale benchmark's 11.8 µs (10 boxes, 1,000 points).
            unsafe { self.stage_avx2(points_in_world, &camera) };
        } else {
            self.stage(points_in_world, &camera);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.stage(points_in_world, &camera);

        let cells = &self.cell[..n_in];
        // Pass 3: count per cell.
        let mut counts = [0u32; CELLS + 1];
        for &cell in cells {
            counts[cell as usize] += 1;
        }
        self.len = n_in - counts[DUMP] as usize;

        // Counting sort by cell; `cursor` is where the next index of each cell goes. The
        // dropped points land after `len`, where no cell range reaches.
        let mut cursor = [0u32; CELLS + 1];
        let mut start = 0;
        for (cell, &count) in counts.iter().enumerate() {
            self.cell_start[cell] = start;
            cursor[cell] = start;
            start += count;
        }
        let order = &mut self.order[..n_in];
        for (i, &cell) in cells.iter().enumerate() {
            let slot = &mut cursor[cell as usize];
            order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// [`Self::stage`] compiled for AVX2 (four `f64` per vector instead of two; no FMA, so the
    /// results are bit for bit those of [`Self::stage`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn stage_avx2(&mut self, points_in_world: &[Point3<f64>], camera: &Camera) {
        self.stage(points_in_world, camera);
    }

    /// Passes 1 and 2 of [`Self::project`], vectorized: project every point (into the first
    /// `points_in_world.len()` elements of the per-point buffers), then give each its cell, or
    /// the dump bucket when it is dropped.
    #[inline(always)]
    fn stage(&mut self, points_in_world: &[Point3<f64>], camera: &Camera) {
        let n_in = points_in_world.len();
        // Local slices, so that the loops do not reload the buffers through `self`.
        let [xs, ys, zs] = &mut self.in_camera;
        let (xs, ys, zs) = (&mut xs[..n_in], &mut ys[..n_in], &mut zs[..n_in]);
        let (us, vs) = (&mut self.u[..n_in], &mut self.v[..n_in]);
        let cells = &mut self.cell[..n_in];
        let (r, t) = (&camera.rotation, &camera.translation);
        let ([fx, fy], [cx, cy]) = (camera.focal, camera.principal);
        for (i, p) in points_in_world.iter().enumerate() {
            let pc = r * p.coords + t;
            let inv_z = 1.0 / pc.z;
            us[i] = fx * pc.x * inv_z + cx;
            vs[i] = fy * pc.y * inv_z + cy;
            xs[i] = pc.x;
            ys[i] = pc.y;
            zs[i] = pc.z;
        }
        let [per_col, per_row] = camera.cells_per_px;
        for (((cell, &u), &v), &z) in cells.iter_mut().zip(&*us).zip(&*vs).zip(&*zs) {
            // `z > z_min` is false for NaN. A point kept with a non-finite `u` or `v` is never
            // selected (`select_in_box` only accepts finite boxes, and NaN compares false), and
            // a finite `u`, `v`, `z` imply a finite `x`, `y`: no NaN or infinity ever reaches a
            // median.
            let keep = (z > camera.z_min_m) & (z < f64::INFINITY);
            let in_grid = cell_of(v, per_row) * GRID + cell_of(u, per_col);
            *cell = if keep { in_grid } else { DUMP } as u16;
        }
    }

    /// Writes the camera-frame coordinates of the points whose projection lies inside `bbox`
    /// (borders included) to the front of `out` (each at least [`Self::len`] long) and returns
    /// how many there are, in cell order. A box with a non-finite corner selects nothing.
    #[inline(always)]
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
        // Slices of one length each, so that one bounds check per point covers the five
        // loads and one the three stores.
        let n_in = self.cell.len().min(self.order.len());
        let [cx, cy, cz] = &self.in_camera;
        let (us, vs) = (&self.u[..n_in], &self.v[..n_in]);
        let (cx, cy, cz) = (&cx[..n_in], &cy[..n_in], &cz[..n_in]);
        let [ox, oy, oz] = out;
        let n_out = self.len.min(ox.len()).min(oy.len()).min(oz.len());
        let (ox, oy, oz) = (&mut ox[..n_out], &mut oy[..n_out], &mut oz[..n_out]);
        // `cell_start` holds offsets into the first `len` elements of `order` only.
        let mut count = 0usize;
        for row in row0..=row1 {
            // The cells col0..=col1 of one row are contiguous.
            let from = self.cell_start[row * GRID + col0] as usize;
            let to = self.cell_start[row * GRID + col1 + 1] as usize;
            // Branch-free compaction: write every point at `count`, advance only when it
            // is inside. `count` never exceeds the number of points visited (≤ `len`).
            for &i in &self.order[from..to] {
                let i = i as usize;
                let (u, v) = (us[i], vs[i]);
                let inside = (u >= x0) & (u <= x1) & (v >= y0) & (v <= y1);
                ox[count] = cx[i];
                oy[count] = cy[i];
                oz[count] = cz[i];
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
            .map(|p| upright.world_from_virtual.inverse_transform_point(p))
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

    /// The AVX2 build of the projection passes gives exactly the portable build's buffers.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_portable_staging_agree_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            // Nothing to compare on this CPU: `project` only takes the portable path.
            return;
        }
        let k = Intrinsics::new(480.0, 500.0, 300.0, 250.0, 640, 480).unwrap();
        let pose = Isometry3::from_parts(
            Translation3::new(0.3, -0.2, 0.1),
            UnitQuaternion::from_euler_angles(0.1, 0.7, 0.05),
        );
        let world: Vec<_> = (0..333)
            .map(|i| {
                let t = i as f64;
                pose * Point3::new((t * 0.3).sin() * 3.0, (t * 0.17).cos() * 2.0, t % 7.0 - 1.0)
            })
            .collect();
        let frame = ArFrame::new(k, pose, Gravity::arcore_world()).with_points(&world);
        let upright = UprightView::identity(&frame);
        let mut portable = ProjectedPoints::default();
        portable.project(&world, &upright, 0.05); // grows the buffers, sets the camera
        let camera_from_world = pose.inverse();
        let camera = Camera {
            rotation: camera_from_world.rotation.to_rotation_matrix().into_inner(),
            translation: camera_from_world.translation.vector,
            focal: [k.fx, k.fy],
            principal: [k.cx, k.cy],
            cells_per_px: portable.cells_per_px,
            z_min_m: 0.05,
        };
        let mut wide = portable.clone();
        portable.stage(&world, &camera);
        // SAFETY: AVX2 is detected above.
        unsafe { wide.stage_avx2(&world, &camera) };
        let bits = |p: &ProjectedPoints| {
            let mut all: Vec<u64> = [
                &p.u,
                &p.v,
                &p.in_camera[0],
                &p.in_camera[1],
                &p.in_camera[2],
            ]
            .iter()
            .flat_map(|b| b.iter().map(|x| x.to_bits()))
            .collect();
            all.extend(p.cell.iter().map(|&c| c as u64));
            all
        };
        assert_eq!(bits(&portable), bits(&wide));
        assert!(portable.cell.iter().any(|&c| c as usize == DUMP));
        assert!(portable.cell.iter().any(|&c| (c as usize) < CELLS));
    }
}
