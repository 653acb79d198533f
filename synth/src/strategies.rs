//! proptest strategies for the stage crates' property tests (feature `proptest`): posed
//! frames (intrinsics, poses, gravity), point clouds, noisy detections.
//!
//! ```
//! use ardet_synth::strategies::posed_frame;
//! use proptest::strategy::{Strategy, ValueTree};
//! use proptest::test_runner::TestRunner;
//! let mut runner = TestRunner::deterministic();
//! let frame = posed_frame().new_tree(&mut runner).unwrap().current();
//! frame.ar_frame().validate()?;
//! # Ok::<(), ardet_core::Error>(())
//! ```

use std::ops::Range;

use ardet_core::{ArFrame, BBox, Category, Detection, Gravity, Intrinsics};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// Intrinsics of phone-like cameras: 64–1920 px wide, 3:4 to 16:9, 40–100° horizontal field of
/// view, principal point within 5 % of the centre, `fy/fx` within 1 %.
pub fn intrinsics() -> impl Strategy<Value = Intrinsics> {
    (
        64u32..1920,
        0.5f64..1.34,
        40f64..100.0,
        -0.05f64..0.05,
        -0.05f64..0.05,
        0.99f64..1.01,
    )
        .prop_filter_map(
            "valid intrinsics",
            |(w, aspect, hfov_deg, dcx, dcy, ratio)| {
                let h = ((w as f64 * aspect).round() as u32).max(16);
                let fx = 0.5 * w as f64 / (0.5 * hfov_deg.to_radians()).tan();
                Intrinsics::new(
                    fx,
                    fx * ratio,
                    (0.5 + dcx) * w as f64,
                    (0.5 + dcy) * h as f64,
                    w,
                    h,
                )
                .ok()
            },
        )
}

/// A uniformly random rotation (from a random unit quaternion).
pub fn rotation() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1f64..1.0, -1f64..1.0, -1f64..1.0, -1f64..1.0).prop_filter_map(
        "non-zero quaternion",
        |(w, i, j, k)| {
            let q = nalgebra::Quaternion::new(w, i, j, k);
            (q.norm() > 0.1).then(|| UnitQuaternion::from_quaternion(q))
        },
    )
}

/// A camera pose: any rotation, camera centre within 10 m of the origin.
pub fn pose() -> impl Strategy<Value = Isometry3<f64>> {
    (rotation(), -10f64..10.0, -10f64..10.0, -10f64..10.0)
        .prop_map(|(r, x, y, z)| Isometry3::from_parts(Translation3::new(x, y, z), r))
}

/// A handheld AR camera in a +Y-up world: 1.0–1.8 m high, pitch within ±60°, any yaw, any
/// roll (portrait, landscape, in between).
pub fn handheld_pose() -> impl Strategy<Value = Isometry3<f64>> {
    (
        -5f64..5.0,
        1.0f64..1.8,
        -5f64..5.0,
        -3.2f64..3.2,
        -1.05f64..1.05,
        -3.2f64..3.2,
    )
        .prop_map(|(x, y, z, yaw, pitch, roll)| {
            let forward = Vector3::new(
                yaw.sin() * pitch.cos(),
                pitch.sin(),
                yaw.cos() * pitch.cos(),
            );
            let eye = Point3::new(x, y, z);
            let level = crate::trajectory::look_at(&eye, &(eye + forward))
                .unwrap_or_else(UnitQuaternion::identity);
            Isometry3::from_parts(
                Translation3::new(x, y, z),
                level * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll),
            )
        })
}

/// A unit gravity direction in the camera frame (any direction, including near the optical
/// axis where the roll is undefined).
pub fn gravity_in_camera() -> impl Strategy<Value = Vector3<f64>> {
    (-1f64..1.0, -1f64..1.0, -1f64..1.0).prop_filter_map("non-zero gravity", |(x, y, z)| {
        Vector3::new(x, y, z).try_normalize(1e-3)
    })
}

/// A point cloud of `n` points in a 20 m cube around the origin.
pub fn point_cloud(n: Range<usize>) -> impl Strategy<Value = Vec<Point3<f64>>> {
    proptest::collection::vec(
        (-10f64..10.0, -10f64..10.0, -10f64..10.0).prop_map(|(x, y, z)| Point3::new(x, y, z)),
        n,
    )
}

/// An owned posed frame: what an [`ArFrame`] borrows from.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedFrame {
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Pose.
    pub world_from_camera: Isometry3<f64>,
    /// Gravity (in the world, consistent with a +Y-up world, slightly noisy).
    pub gravity: Gravity,
    /// Points in the world, mostly in front of the camera.
    pub points_in_world: Vec<Point3<f64>>,
}

impl PosedFrame {
    /// The [`ArFrame`] borrowing this frame's points.
    pub fn ar_frame(&self) -> ArFrame<'_> {
        ArFrame::new(self.intrinsics, self.world_from_camera, self.gravity)
            .with_points(&self.points_in_world)
    }
}

/// A handheld frame with 0–500 points: 90 % seen by the camera (random pixels, 0.3–8 m
/// deep), 10 % anywhere in the 20 m cube; gravity is the world's `(0, −1, 0)` tilted by up
/// to 1°.
pub fn posed_frame() -> impl Strategy<Value = PosedFrame> {
    (
        intrinsics(),
        handheld_pose(),
        -0.017f64..0.017,
        -0.017f64..0.017,
        0usize..500,
        any::<u64>(),
    )
        .prop_map(|(k, pose, tx, tz, n, seed)| {
            let mut rng = crate::rng::SynthRng::new(seed);
            let points_in_world = (0..n)
                .map(|_| {
                    if rng.chance(0.9) {
                        let (u, v) = (
                            rng.range(0.0, k.width as f64),
                            rng.range(0.0, k.height as f64),
                        );
                        let z = rng.range(0.3, 8.0);
                        pose * Point3::new((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z)
                    } else {
                        Point3::new(
                            rng.range(-10.0, 10.0),
                            rng.range(-10.0, 10.0),
                            rng.range(-10.0, 10.0),
                        )
                    }
                })
                .collect();
            let g = UnitQuaternion::from_scaled_axis(Vector3::new(tx, 0.0, tz))
                * Vector3::new(0.0, -1.0, 0.0);
            PosedFrame {
                intrinsics: k,
                world_from_camera: pose,
                gravity: Gravity::InWorld(g),
                points_in_world,
            }
        })
}

/// A detection with a box inside a `width x height` image (at least 2 px a side), any
/// category, `p_l ∈ [0.01, 1]`.
pub fn detection(width: u32, height: u32) -> impl Strategy<Value = Detection> {
    let (w, h) = (width.max(4) as f64, height.max(4) as f64);
    (
        0f64..1.0,
        0f64..1.0,
        0f64..1.0,
        0f64..1.0,
        0usize..80,
        0.01f64..=1.0,
    )
        .prop_filter_map("valid detection", move |(a, b, c, d, cat, p_l)| {
            let (x0, x1) = (a.min(b) * (w - 2.0), a.max(b) * (w - 2.0) + 2.0);
            let (y0, y1) = (c.min(d) * (h - 2.0), c.max(d) * (h - 2.0) + 2.0);
            Some(Detection {
                bbox: BBox::new(x0, y0, x1, y1).ok()?,
                label: Category::from_index(cat)?,
                p_l,
            })
        })
}

/// Noisy detections of ground-truth boxes: each box kept with probability 0.8, its corners
/// jittered by up to 10 % of its size (clamped to the image), its label kept with probability
/// 0.8 (else any category), a score in `[0.05, 1]`; plus 0–5 false positives anywhere.
pub fn noisy_detections(
    gt: Vec<(BBox, Category)>,
    width: u32,
    height: u32,
) -> impl Strategy<Value = Vec<Detection>> {
    let n = gt.len();
    let per_box = proptest::collection::vec(
        (
            0f64..1.0,
            -0.1f64..0.1,
            -0.1f64..0.1,
            -0.1f64..0.1,
            -0.1f64..0.1,
            0f64..1.0,
            0usize..80,
            0.05f64..=1.0,
        ),
        n,
    );
    let fps = proptest::collection::vec(detection(width, height), 0..6);
    (per_box, fps).prop_map(move |(noise, mut fps)| {
        let (w, h) = (width as f64, height as f64);
        let mut out = Vec::with_capacity(n + fps.len());
        for ((bbox, cat), (keep, a, b, c, d, flip, other, p_l)) in gt.iter().zip(noise) {
            if keep >= 0.8 {
                continue;
            }
            let (bw, bh) = (bbox.width(), bbox.height());
            let x0 = (bbox.x0 + a * bw).clamp(0.0, w);
            let x1 = (bbox.x1 + b * bw).clamp(0.0, w).max(x0);
            let y0 = (bbox.y0 + c * bh).clamp(0.0, h);
            let y1 = (bbox.y1 + d * bh).clamp(0.0, h).max(y0);
            let label = if flip < 0.8 {
                *cat
            } else {
                Category::from_index(other).unwrap_or(*cat)
            };
            out.push(Detection {
                bbox: BBox { x0, y0, x1, y1 },
                label,
                p_l,
            });
        }
        out.append(&mut fps);
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn frames_validate_and_points_are_finite(f in posed_frame()) {
            prop_assert!(f.ar_frame().validate().is_ok());
            prop_assert!(f.points_in_world.iter().all(|p| p.coords.iter().all(|c| c.is_finite())));
            let c = f.world_from_camera.translation.vector;
            prop_assert!((1.0..=1.8).contains(&c.y));
        }

        #[test]
        fn detections_are_valid_and_inside_the_image(
            d in noisy_detections(vec![(BBox { x0: 10.0, y0: 10.0, x1: 50.0, y1: 80.0 }, Category::from_index(0).unwrap())], 640, 480)
        ) {
            for (i, det) in d.iter().enumerate() {
                let field = format!("d[{i}]");
                prop_assert!(det.validate(&field).is_ok());
                prop_assert!(det.bbox.x1 <= 640.0 && det.bbox.y1 <= 480.0 && det.bbox.x0 >= 0.0 && det.bbox.y0 >= 0.0);
            }
        }

        #[test]
        fn rotations_are_unit(r in rotation(), g in gravity_in_camera()) {
            prop_assert!((r.quaternion().norm() - 1.0).abs() < 1e-9);
            prop_assert!((g.norm() - 1.0).abs() < 1e-9);
        }
    }
}
