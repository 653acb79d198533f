//! The VIO model: what a tracker such as ARCore reports instead of the truth.
//!
//! - Pose drift: the reported world is `vio_from_true(k) = T(t_k)·R_y(ψ_k)`, a random walk in
//!   translation and in yaw about gravity (the four unobservable degrees of freedom of
//!   visual-inertial odometry; roll and pitch are observable through gravity and do not
//!   drift). A random walk's spread grows as √t over the session. The reported pose is
//!   `world_from_camera_vio = vio_from_true · world_from_camera_true`.
//! - Gravity: the pipeline's gravity is the gravity sensor's, in the camera frame, the true
//!   direction turned by a small random tilt (a few tenths of a degree) in every frame.
//! - Points: fresh random pixels every frame (no correspondence between frames), a parry3d ray
//!   cast from the true camera onto the visible surface, depth-proportional noise, a fraction
//!   of outliers (a wrong depth along the same ray: the typical triangulation failure), all
//!   mapped through the same drift into the VIO world, like a real tracker's point cloud.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Cuboid, TriMesh};
use rapier3d::math::{Pose, Vector};

use ardet_core::Intrinsics;

use crate::error::{Result, SynthError, config_err};
use crate::rng::SynthRng;
use crate::room::{Room, to_glam_point, to_glam_pose};

/// Every parameter of the VIO model, with its default's rationale.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct VioConfig {
    /// Translation random walk, metres per √second per axis (0.005: ARCore/ARKit drift a few
    /// centimetres over a room-scale session of one to two minutes, ~5 cm after 100 s).
    pub translation_drift_m_per_sqrt_s: f64,
    /// Yaw random walk about gravity, degrees per √second (0.05: ~0.5° after 100 s, the
    /// heading drift reported for phone VIO over short sessions).
    pub yaw_drift_deg_per_sqrt_s: f64,
    /// Gravity sensor tilt noise (sd per axis), degrees (0.3: Android `TYPE_GRAVITY` and ARKit
    /// gravity are accurate to a few tenths of a degree).
    pub gravity_noise_deg: f64,
    /// Range of the number of points per frame (spec §6: 100–500; ARCore returns a few
    /// hundred feature points per frame).
    pub points_per_frame: [usize; 2],
    /// Point noise sd as a fraction of depth (0.01: 1 cm at 1 m, stereo-from-motion depth
    /// error grows with depth).
    pub depth_noise_fraction: f64,
    /// Fraction of outliers (0.05: mismatched features triangulated at a wrong depth).
    pub outlier_fraction: f64,
    /// Outlier depth factor range `[lo, hi]`: an outlier sits at `factor · true depth` along
    /// its ray, log-uniform (0.5–2.0).
    pub outlier_depth_factor: [f64; 2],
    /// Points farther than this are not tracked, metres (6: feature tracking on a phone
    /// camera fails on distant low-parallax surfaces).
    pub max_depth_m: f64,
}

impl Default for VioConfig {
    fn default() -> Self {
        VioConfig {
            translation_drift_m_per_sqrt_s: 0.005,
            yaw_drift_deg_per_sqrt_s: 0.05,
            gravity_noise_deg: 0.3,
            points_per_frame: [100, 500],
            depth_noise_fraction: 0.01,
            outlier_fraction: 0.05,
            outlier_depth_factor: [0.5, 2.0],
            max_depth_m: 6.0,
        }
    }
}

impl VioConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            (
                "vio.translation_drift_m_per_sqrt_s",
                self.translation_drift_m_per_sqrt_s,
            ),
            (
                "vio.yaw_drift_deg_per_sqrt_s",
                self.yaw_drift_deg_per_sqrt_s,
            ),
            ("vio.gravity_noise_deg", self.gravity_noise_deg),
            ("vio.depth_noise_fraction", self.depth_noise_fraction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(config_err(f, format!("{v}: need finite ≥ 0")));
            }
        }
        if !(0.0..=1.0).contains(&self.outlier_fraction) {
            return Err(config_err(
                "vio.outlier_fraction",
                format!("{}: need [0, 1]", self.outlier_fraction),
            ));
        }
        let [lo, hi] = self.outlier_depth_factor;
        if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
            return Err(config_err(
                "vio.outlier_depth_factor",
                format!("{:?}: need 0 < lo ≤ hi", self.outlier_depth_factor),
            ));
        }
        if self.points_per_frame[0] > self.points_per_frame[1] || self.points_per_frame[1] > 100_000
        {
            return Err(config_err(
                "vio.points_per_frame",
                format!("{:?}", self.points_per_frame),
            ));
        }
        if !(self.max_depth_m.is_finite() && self.max_depth_m > 0.1) {
            return Err(config_err(
                "vio.max_depth_m",
                format!("{}: need > 0.1", self.max_depth_m),
            ));
        }
        Ok(())
    }
}

/// The room's surfaces for parry3d ray casts: object triangle meshes and the shell slabs.
#[derive(Debug)]
pub struct RayScene {
    objects: Vec<(Pose, TriMesh, [f32; 6])>,
    shell: Vec<(Pose, Cuboid)>,
}

impl RayScene {
    /// Builds the ray-cast shapes of a room.
    pub fn new(room: &Room) -> Result<RayScene> {
        let mut objects = Vec::with_capacity(room.objects.len());
        for o in &room.objects {
            let verts: Vec<Vector> = o.mesh.positions.iter().map(to_glam_point).collect();
            let mesh = TriMesh::new(verts, o.mesh.triangles.clone()).map_err(|e| {
                SynthError::Generation {
                    reason: format!("{}: trimesh: {e}", o.name),
                }
            })?;
            let mut aabb = [f32::MAX, f32::MAX, f32::MAX, f32::MIN, f32::MIN, f32::MIN];
            for p in &o.mesh.positions {
                let q = o.world_from_object * p;
                for i in 0..3 {
                    aabb[i] = aabb[i].min(q[i] as f32);
                    aabb[i + 3] = aabb[i + 3].max(q[i] as f32);
                }
            }
            objects.push((to_glam_pose(&o.world_from_object), mesh, aabb));
        }
        let shell = room
            .shell()
            .into_iter()
            .filter_map(|(m, _)| {
                let (lo, hi) = m.bounds()?;
                let c = nalgebra::center(&lo, &hi);
                let half = (hi - lo) * 0.5;
                Some((
                    Pose::from_translation(to_glam_point(&c)),
                    Cuboid::new(Vector::new(half.x as f32, half.y as f32, half.z as f32)),
                ))
            })
            .collect();
        Ok(RayScene { objects, shell })
    }

    /// Distance along the unit ray to the first surface, and the object hit (`None` = shell).
    pub fn cast(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_m: f64,
    ) -> Option<(f64, Option<u32>)> {
        let ray = Ray::new(
            to_glam_point(origin),
            Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
        );
        let mut best = max_m as f32;
        let mut hit: Option<Option<u32>> = None;
        for (pose, c) in &self.shell {
            if let Some(t) = c.cast_ray(pose, &ray, best, true) {
                best = t;
                hit = Some(None);
            }
        }
        let (o, d) = (ray.origin, ray.dir);
        for (i, (pose, mesh, b)) in self.objects.iter().enumerate() {
            // Slab test against the world AABB first.
            let (mut t0, mut t1) = (0.0f32, best);
            for a in 0..3 {
                let inv = 1.0 / d[a];
                let (mut ta, mut tb) = ((b[a] - o[a]) * inv, (b[a + 3] - o[a]) * inv);
                if ta > tb {
                    std::mem::swap(&mut ta, &mut tb);
                }
                t0 = t0.max(ta);
                t1 = t1.min(tb);
            }
            if t0 > t1 {
                continue;
            }
            if let Some(t) = mesh.cast_ray(pose, &ray, best, false) {
                best = t;
                hit = Some(Some(i as u32));
            }
        }
        hit.map(|h| (best as f64, h))
    }
}

/// The drift state of one session.
#[derive(Debug, Clone)]
pub struct Drift {
    translation_m: Vector3<f64>,
    yaw_rad: f64,
}

impl Drift {
    /// No drift (the first frame of a session).
    pub fn new() -> Self {
        Drift {
            translation_m: Vector3::zeros(),
            yaw_rad: 0.0,
        }
    }

    /// One random-walk step over `dt_s` seconds.
    pub fn step(&mut self, rng: &mut SynthRng, config: &VioConfig, dt_s: f64) {
        let s = config.translation_drift_m_per_sqrt_s * dt_s.sqrt();
        self.translation_m += Vector3::new(rng.normal(), rng.normal(), rng.normal()) * s;
        self.yaw_rad += rng.normal() * config.yaw_drift_deg_per_sqrt_s.to_radians() * dt_s.sqrt();
    }

    /// `vio_from_true`.
    pub fn vio_from_true(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.translation_m),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), self.yaw_rad),
        )
    }
}

impl Default for Drift {
    fn default() -> Self {
        Drift::new()
    }
}

/// The noisy gravity direction in the camera frame: the true one tilted by N(0, σ²) per axis.
pub fn noisy_gravity(
    rng: &mut SynthRng,
    config: &VioConfig,
    true_in_camera: &Vector3<f64>,
) -> Vector3<f64> {
    let s = config.gravity_noise_deg.to_radians();
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(
        rng.normal() * s,
        rng.normal() * s,
        rng.normal() * s,
    ));
    tilt * true_in_camera
}

/// Appends this frame's sparse points (VIO world) to `out`; returns how many were appended.
pub fn sample_points(
    rng: &mut SynthRng,
    config: &VioConfig,
    scene: &RayScene,
    k: &Intrinsics,
    world_from_camera_true: &Isometry3<f64>,
    vio_from_true: &Isometry3<f64>,
    out: &mut Vec<Point3<f64>>,
) -> usize {
    let n = rng.int_in(config.points_per_frame[0], config.points_per_frame[1]);
    let origin = Point3::from(world_from_camera_true.translation.vector);
    let start = out.len();
    let mut attempts = 0;
    while out.len() - start < n && attempts < 4 * n + 16 {
        attempts += 1;
        let (u, v) = (
            rng.range(0.0, k.width as f64),
            rng.range(0.0, k.height as f64),
        );
        let ray_cam = Vector3::new((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        let Some(ray_cam_unit) = ray_cam.try_normalize(1e-12) else {
            continue;
        };
        let dir = world_from_camera_true.rotation * ray_cam_unit;
        let Some((t, _)) = scene.cast(&origin, &dir, config.max_depth_m / ray_cam_unit.z) else {
            continue;
        };
        let depth = t * ray_cam_unit.z;
        if depth > config.max_depth_m {
            continue;
        }
        let p = if rng.chance(config.outlier_fraction) {
            let [lo, hi] = config.outlier_depth_factor;
            let f = (lo.ln() + rng.uniform() * (hi.ln() - lo.ln())).exp();
            origin + dir * (t * f)
        } else {
            let s = config.depth_noise_fraction * depth;
            origin + dir * t + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * s
        };
        out.push(vio_from_true * p);
    }
    out.len() - start
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::furniture::FurnitureLibrary;
    use crate::raster::{Renderer, Scene};
    use crate::room::RoomConfig;
    use crate::trajectory::{TrajectoryConfig, generate};

    #[test]
    fn drift_grows_like_a_random_walk() {
        let config = VioConfig::default();
        let mut spread_10 = 0.0;
        let mut spread_100 = 0.0;
        for s in 0..200 {
            let mut rng = SynthRng::new(s);
            let mut d = Drift::new();
            for k in 1..=100 {
                d.step(&mut rng, &config, 1.0);
                if k == 10 {
                    spread_10 += d.translation_m.norm_squared();
                }
            }
            spread_100 += d.translation_m.norm_squared();
        }
        // E‖t‖² = 3 σ² k: ratio 10 between k = 100 and k = 10.
        let ratio = spread_100 / spread_10;
        assert!((ratio - 10.0).abs() < 3.0, "{ratio}");
        let expected = 3.0 * 0.005f64.powi(2) * 100.0 * 200.0;
        assert!(
            (spread_100 / expected - 1.0).abs() < 0.25,
            "{}",
            spread_100 / expected
        );
    }

    #[test]
    fn gravity_noise_is_a_few_tenths_of_a_degree() {
        let config = VioConfig::default();
        let mut rng = SynthRng::new(1);
        let g = Vector3::new(0.0, 1.0, 0.0);
        let mut sum = 0.0;
        for _ in 0..1000 {
            let n = noisy_gravity(&mut rng, &config, &g);
            assert!((n.norm() - 1.0).abs() < 1e-12);
            sum += n.angle(&g).to_degrees();
        }
        let mean = sum / 1000.0;
        assert!(mean > 0.1 && mean < 0.6, "{mean}");
    }

    #[test]
    fn points_lie_on_visible_surfaces_and_agree_with_the_depth_buffer() {
        let lib = FurnitureLibrary::builtin();
        let room = Room::generate(2, &lib, &RoomConfig::default()).unwrap();
        let traj = generate(2, &room, &TrajectoryConfig::default()).unwrap();
        let rays = RayScene::new(&room).unwrap();
        let scene = Scene::from_room(&room);
        let k = Intrinsics::new(250.0, 250.0, 160.0, 120.0, 320, 240).unwrap();
        let config = VioConfig {
            outlier_fraction: 0.0,
            depth_noise_fraction: 0.0,
            ..VioConfig::default()
        };
        let mut renderer = Renderer::default();
        let mut rng = SynthRng::new(3);
        let pose = traj[0].world_from_camera;
        renderer.render(&scene, &k, &pose, false);
        let mut pts = Vec::new();
        let n = sample_points(
            &mut rng,
            &config,
            &rays,
            &k,
            &pose,
            &Isometry3::identity(),
            &mut pts,
        );
        assert!((100..=500).contains(&n), "{n}");
        let mut agree = 0;
        for p in &pts {
            let c = pose.inverse() * p;
            let px = k.project(&c).unwrap();
            let (x, y) = (px.x.floor() as usize, px.y.floor() as usize);
            let z = renderer.depth(y.min(239) * 320 + x.min(319)) as f64;
            if (z - c.z).abs() < 0.02 * c.z + 0.01 {
                agree += 1;
            }
        }
        // Pixel-centre sampling vs exact ray: a few points at depth edges disagree.
        assert!(agree as f64 > 0.9 * n as f64, "{agree}/{n}");
        // Fresh pixels every frame: a second draw shares no point with the first.
        let mut pts2 = Vec::new();
        sample_points(
            &mut rng,
            &config,
            &rays,
            &k,
            &pose,
            &Isometry3::identity(),
            &mut pts2,
        );
        assert!(
            pts2.iter()
                .all(|p| pts.iter().all(|q| (p - q).norm() > 1e-9))
        );
    }

    #[test]
    fn bad_config_is_rejected() {
        let c = VioConfig {
            outlier_fraction: 1.5,
            ..VioConfig::default()
        };
        assert!(c.validate().is_err());
        assert!(VioConfig::default().validate().is_ok());
    }
}
