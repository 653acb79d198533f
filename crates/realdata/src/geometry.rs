//! The geometry of the import: the world change, poses, boxes, projections and depth maps.

use std::f64::consts::PI;

use ardet_core::{BBox, Intrinsics};
use nalgebra::{
    Affine2, Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};

/// `M`: the datasets' +z-up world to ardet's +y-up world, `X_ardet = M·X_dataset`
/// (`(x, y, z) ↦ (x, z, −y)`, a proper rotation: det +1).
pub fn ardet_from_dataset() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0)
}

/// `world_from_camera` in ardet's world from the dataset's `R`, `t`: `(M·R, M·t)`.
pub fn ardet_pose(r: &Matrix3<f64>, t: &Vector3<f64>) -> Isometry3<f64> {
    let m = ardet_from_dataset();
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m * r));
    Isometry3::from_parts(Translation3::from(m * t), rot)
}

/// The pose of a dataset box in ardet's world: translation `M·center`, rotation about ardet's
/// +y by `yaw`. The dataset's yaw turns counter-clockwise about +z from +x; `M` maps +z to +y,
/// so the same box turns by the same angle about +y. In this object frame the box spans
/// `±sx/2` along x, `±sz/2` (height) along y and `±sy/2` along z.
pub fn ardet_object_pose(center: &[f64; 3], yaw: f64) -> Isometry3<f64> {
    let c = ardet_from_dataset() * Vector3::from(*center);
    Isometry3::from_parts(
        Translation3::from(c),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw),
    )
}

/// The 8 corners of a box of `size = [sx, sy, sz]` posed by [`ardet_object_pose`], ardet world,
/// in the realdata order (0 (−,−,−), 1 (+,−,−), 2 (+,+,−), 3 (−,+,−), 4–7 with +z, signs of
/// the dataset's `(sx, sy, sz)` axes).
pub fn ardet_box_corners(world_from_object: &Isometry3<f64>, size: &[f64; 3]) -> [Point3<f64>; 8] {
    const SIGNS: [[f64; 3]; 8] = [
        [-1.0, -1.0, -1.0],
        [1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, 1.0],
    ];
    SIGNS.map(|s| {
        // Dataset object axes (x, y, z) are ardet object axes (x, −z, y).
        let local = Point3::new(
            s[0] * size[0] / 2.0,
            s[2] * size[2] / 2.0,
            -s[1] * size[1] / 2.0,
        );
        world_from_object * local
    })
}

/// Azimuth of `camera_centre` around the object's vertical axis, in the object's own frame,
/// `atan2(x, z)` in (−π, π] (as `ardet_synth::groundtruth`).
pub fn view_azimuth(world_from_object: &Isometry3<f64>, camera_centre: &Point3<f64>) -> f64 {
    let c = world_from_object.inverse_transform_point(camera_centre);
    let a = c.x.atan2(c.z);
    if a <= -PI { a + 2.0 * PI } else { a }
}

/// The box's *apparent* width: the extent of its 8 corners along the horizontal direction
/// perpendicular to the view, `lat = up × normalize(horizontal part of the camera's optical
/// axis)` (ardet world, up = +y). This is exactly `gt_apparent_width` of the realdata
/// `verification.json` (`tools/verify.py`), which uses the camera's viewing direction, not
/// the direction to the box centre.
pub fn apparent_width(corners: &[Point3<f64>; 8], world_from_camera: &Isometry3<f64>) -> f64 {
    let up = Vector3::y();
    let horizontal = |v: Vector3<f64>| (v - up * v.dot(&up)).try_normalize(1e-9);
    // Looking straight down or up, the image's up direction (camera −y) is the horizontal
    // viewing direction instead.
    let fh = horizontal(world_from_camera.rotation * Vector3::z())
        .or_else(|| horizontal(world_from_camera.rotation * -Vector3::y()))
        .unwrap_or_else(Vector3::z);
    let lat = up.cross(&fh);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for c in corners {
        let x = c.coords.dot(&lat);
        lo = lo.min(x);
        hi = hi.max(x);
    }
    hi - lo
}

/// Projects `p` (camera frame) with `k`; `None` at or behind `z = 0`.
pub fn project(k: &Intrinsics, p: &Vector3<f64>) -> Option<(f64, f64)> {
    (p.z > 0.0).then(|| (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy))
}

/// The ellipse rule: the bounding box of the image under the affine `a` of the ellipse
/// inscribed in `b`, clipped to `[0, width] × [0, height]`. With `L` the linear part of `a`
/// and `(w, h)` the box size, the half-extents are `hx = √((L00·w/2)² + (L01·h/2)²)`, `hy =
/// √((L10·w/2)² + (L11·h/2)²)` around the mapped centre. Kalra et al. (2021) show it is
/// tighter and closer to the rotated object's true box than the hull of the mapped corners,
/// which inflates a square box by ~19 % at 12° roll.
pub fn ellipse_box(b: &BBox, a: &Affine2<f64>, width: f64, height: f64) -> BBox {
    let m = a.matrix();
    let (w2, h2) = (b.width() / 2.0, b.height() / 2.0);
    let c = b.center();
    let cx = m[(0, 0)] * c.x + m[(0, 1)] * c.y + m[(0, 2)];
    let cy = m[(1, 0)] * c.x + m[(1, 1)] * c.y + m[(1, 2)];
    let hx = (m[(0, 0)] * w2).hypot(m[(0, 1)] * h2);
    let hy = (m[(1, 0)] * w2).hypot(m[(1, 1)] * h2);
    clip(cx - hx, cy - hy, cx + hx, cy + hy, width, height)
}

/// `[x0, y0, x1, y1]` clipped to `[0, width] × [0, height]` (an empty box stays at the edge).
pub fn clip(x0: f64, y0: f64, x1: f64, y1: f64, width: f64, height: f64) -> BBox {
    let cx = |x: f64| x.clamp(0.0, width);
    let cy = |y: f64| y.clamp(0.0, height);
    BBox {
        x0: cx(x0),
        y0: cy(y0),
        x1: cx(x1).max(cx(x0)),
        y1: cy(y1).max(cy(y0)),
    }
}

/// The depth camera of the imported depth maps: a quarter of the colour resolution
/// (`width / 4`, `height / 4` rounded down) with `K_d = K / 4` (`fx/4, fy/4, cx/4, cy/4`, exact
/// in the corner-origin pixel convention: depth pixel `(i, j)` covers colour pixels
/// `[4i, 4i + 4) × [4j, 4j + 4)`).
pub fn quarter_intrinsics(k: &Intrinsics) -> Intrinsics {
    Intrinsics {
        fx: k.fx / 4.0,
        fy: k.fy / 4.0,
        cx: k.cx / 4.0,
        cy: k.cy / 4.0,
        width: (k.width / 4).max(1),
        height: (k.height / 4).max(1),
    }
}

/// A min-z buffer of `k_d`'s size; `+∞` = empty.
#[derive(Debug, Clone)]
pub struct ZBuffer {
    k: Intrinsics,
    z: Vec<f32>,
}

impl ZBuffer {
    /// An empty buffer.
    pub fn new(k_d: Intrinsics) -> Self {
        ZBuffer {
            k: k_d,
            z: vec![f32::INFINITY; k_d.width as usize * k_d.height as usize],
        }
    }

    fn put(&mut self, x: usize, y: usize, z: f32) {
        let i = y * self.k.width as usize + x;
        if z < self.z[i] {
            self.z[i] = z;
        }
    }

    /// Puts a camera-frame point into the one pixel it projects to (min z); points at
    /// `z ≤ 0` or outside are ignored.
    pub fn point(&mut self, p: &Vector3<f64>) {
        let Some((u, v)) = project(&self.k, p) else {
            return;
        };
        let (x, y) = (u.floor(), v.floor());
        if x >= 0.0 && y >= 0.0 && x < self.k.width as f64 && y < self.k.height as f64 {
            self.put(x as usize, y as usize, p.z as f32);
        }
    }

    /// Splats a camera-frame point as a square of `half_m` metres half-size: every pixel whose
    /// centre lies within `±h` depth pixels of its projection, `h = half_m·f_d/z` clamped to
    /// `[0.5, 16]` (per axis, `fx_d` and `fy_d`), takes the minimum z. Points at
    /// `z ≤ min_z_m` are skipped.
    pub fn splat(&mut self, p: &Vector3<f64>, half_m: f64, min_z_m: f64) {
        if p.z <= min_z_m {
            return;
        }
        let Some((u, v)) = project(&self.k, p) else {
            return;
        };
        let hx = (half_m * self.k.fx / p.z).clamp(0.5, 16.0);
        let hy = (half_m * self.k.fy / p.z).clamp(0.5, 16.0);
        let (w, h) = (self.k.width as f64, self.k.height as f64);
        // Pixel centres px + 0.5 in [u − hx, u + hx].
        let x0 = (u - hx - 0.5).ceil().max(0.0);
        let x1 = (u + hx - 0.5).floor().min(w - 1.0);
        let y0 = (v - hy - 0.5).ceil().max(0.0);
        let y1 = (v + hy - 0.5).floor().min(h - 1.0);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let z = p.z as f32;
        for y in y0 as usize..=y1 as usize {
            for x in x0 as usize..=x1 as usize {
                self.put(x, y, z);
            }
        }
    }

    /// The depth values, metres, `0` where nothing landed.
    pub fn into_depth(self) -> Vec<f32> {
        self.z
            .into_iter()
            .map(|z| if z.is_finite() { z } else { 0.0 })
            .collect()
    }
}
