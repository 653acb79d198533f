//! One AR frame as the AR framework delivers it: the context every stage reads.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::camera::Intrinsics;
use crate::conventions::validate_isometry;
use crate::error::{Error, Result, check_finite};
use crate::image::ImageView;

/// The direction of gravity (pointing down), in the world or in the camera frame.
///
/// ARCore/ARKit worlds are gravity-aligned with y up, so their gravity is
/// [`Gravity::arcore_world`] = `(0, −1, 0)` in the world; Android's `TYPE_GRAVITY` sensor, after
/// remapping its axes to the OpenCV camera frame, gives it directly in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Gravity {
    /// Gravity expressed in the world frame of `world_from_camera`.
    InWorld(Vector3<f64>),
    /// Gravity expressed in the (OpenCV) camera frame.
    InCamera(Vector3<f64>),
}

impl Gravity {
    /// Gravity of an ARCore/ARKit world (y up): `(0, −1, 0)` in the world.
    pub fn arcore_world() -> Self {
        Gravity::InWorld(Vector3::new(0.0, -1.0, 0.0))
    }

    /// Checks that the vector is finite and non-zero.
    pub fn validate(&self) -> Result<()> {
        let (field, v) = match self {
            Gravity::InWorld(v) => ("gravity_in_world", v),
            Gravity::InCamera(v) => ("gravity_in_camera", v),
        };
        for (axis, c) in ["x", "y", "z"].iter().zip(v.iter()) {
            check_finite(|| format!("{field}.{axis}"), *c)?;
        }
        if v.amax() == 0.0 {
            return Err(Error::ZeroVector {
                field: field.into(),
            });
        }
        Ok(())
    }

    /// The unit gravity direction in the camera frame, `camera_from_world · g_world`.
    /// Fails on a zero or non-finite vector. Any finite magnitude works: the vector is scaled
    /// by its largest component before it is normalised, so `(1e308, 1e308, 0)` (whose norm
    /// overflows) is the direction `(1, 1, 0)/√2`, and `(1e-320, 0, 0)` (whose square
    /// underflows) is `x`.
    pub fn in_camera(&self, world_from_camera: &Isometry3<f64>) -> Result<Vector3<f64>> {
        let v = self.unit()?;
        Ok(match self {
            Gravity::InWorld(_) => world_from_camera.rotation.inverse_transform_vector(&v),
            Gravity::InCamera(_) => v,
        })
    }

    /// The unit gravity direction in the world frame, `world_from_camera · g_camera`.
    pub fn in_world(&self, world_from_camera: &Isometry3<f64>) -> Result<Vector3<f64>> {
        let v = self.unit()?;
        Ok(match self {
            Gravity::InWorld(_) => v,
            Gravity::InCamera(_) => world_from_camera.rotation.transform_vector(&v),
        })
    }

    /// The stored vector as a unit vector, overflow- and underflow-safe.
    fn unit(&self) -> Result<Vector3<f64>> {
        self.validate()?;
        let v = match self {
            Gravity::InWorld(g) | Gravity::InCamera(g) => *g,
        };
        // Vectors of ordinary magnitude are normalised as they are (the same bits as before).
        let norm = v.norm();
        let v = if norm.is_finite() && norm > 1e-150 {
            v
        } else {
            v / v.amax()
        };
        v.try_normalize(0.0).ok_or_else(|| Error::ZeroVector {
            field: "gravity".into(),
        })
    }
}

/// A borrowed metric depth image: `f32` metres along the optical axis (the camera-frame `z`,
/// as the ARCore Depth API, ARKit's `sceneDepth` and Kinect-style sensors deliver it),
/// row-major and tightly packed; `0`, negative and non-finite values mean "no depth" (a hole).
///
/// The depth camera is registered to the colour camera: the same pose (`world_from_camera` of
/// the frame) with its own resolution and intrinsics (phones deliver 160x120 to 256x192), so
/// the colour pixel `(u, v)` and the depth pixel `(u_d, v_d)` of one ray are related by
/// `K_d · K⁻¹`.
///
/// ```
/// use ardet_core::{DepthView, Intrinsics};
/// let k = Intrinsics::new(100.0, 100.0, 80.0, 60.0, 160, 120)?;
/// let depth = vec![1.5_f32; 160 * 120];
/// let view = DepthView::new(&depth, k)?;
/// assert_eq!(view.at(10, 20), Some(1.5));
/// assert!(DepthView::new(&depth[1..], k).is_err());
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct DepthView<'a> {
    data: &'a [f32],
    intrinsics: Intrinsics,
}

impl<'a> DepthView<'a> {
    /// A depth view of `intrinsics.width × intrinsics.height` values; fails on invalid
    /// intrinsics or a buffer of another length.
    pub fn new(data: &'a [f32], intrinsics: Intrinsics) -> Result<Self> {
        intrinsics.validate()?;
        let needed = intrinsics.width as usize * intrinsics.height as usize;
        if data.len() != needed {
            return Err(Error::DepthSize {
                width: intrinsics.width,
                height: intrinsics.height,
                needed,
                len: data.len(),
            });
        }
        Ok(DepthView { data, intrinsics })
    }

    /// The depth camera's intrinsics `K_d` (its size is the depth image's).
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.intrinsics.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.intrinsics.height
    }

    /// The raw values, row-major.
    pub fn data(&self) -> &'a [f32] {
        self.data
    }

    /// The depth of pixel `(x, y)` in metres, `None` outside the image or at a hole.
    #[inline]
    pub fn at(&self, x: u32, y: u32) -> Option<f32> {
        if x >= self.intrinsics.width || y >= self.intrinsics.height {
            return None;
        }
        let z = self.data[y as usize * self.intrinsics.width as usize + x as usize];
        (z.is_finite() && z > 0.0).then_some(z)
    }
}

/// One AR frame: the context struct every stage receives (fields may be added in later
/// versions, so build it with [`ArFrame::new`] and the `with_*` methods).
///
/// ```
/// use ardet_core::{ArFrame, Gravity, Intrinsics};
/// use nalgebra::{Isometry3, Point3};
/// let points = [Point3::new(0.0, 0.0, 2.0)];
/// let frame = ArFrame::new(
///     Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?,
///     Isometry3::identity(),
///     Gravity::InCamera(nalgebra::Vector3::y()),
/// )
/// .with_points(&points)
/// .with_index(7);
/// frame.validate()?;
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct ArFrame<'a> {
    /// Frame index within the session.
    pub index: u64,
    /// Capture time in seconds.
    pub timestamp_s: f64,
    /// Camera intrinsics `K` of the original image.
    pub intrinsics: Intrinsics,
    /// Camera pose, OpenCV camera convention (use [`crate::from_arcore`] / [`crate::from_arkit`]).
    pub world_from_camera: Isometry3<f64>,
    /// Direction of gravity.
    pub gravity: Gravity,
    /// The AR framework's sparse feature points of this frame, metric, in the world frame.
    pub points_in_world: &'a [Point3<f64>],
    /// The original RGB image, when there is one (benchmarks and replays run without).
    pub image: Option<ImageView<'a>>,
    /// A metric depth image registered to this camera (ARCore Depth API, LiDAR), when there
    /// is one: an alternative geometry source to the sparse points.
    pub depth: Option<DepthView<'a>>,
}

impl<'a> ArFrame<'a> {
    /// A frame without points or image, index 0, time 0.
    pub fn new(
        intrinsics: Intrinsics,
        world_from_camera: Isometry3<f64>,
        gravity: Gravity,
    ) -> Self {
        ArFrame {
            index: 0,
            timestamp_s: 0.0,
            intrinsics,
            world_from_camera,
            gravity,
            points_in_world: &[],
            image: None,
            depth: None,
        }
    }

    /// Sets the frame index.
    pub fn with_index(mut self, index: u64) -> Self {
        self.index = index;
        self
    }

    /// Sets the capture time.
    pub fn with_timestamp_s(mut self, timestamp_s: f64) -> Self {
        self.timestamp_s = timestamp_s;
        self
    }

    /// Sets the sparse points (world frame).
    pub fn with_points(mut self, points_in_world: &'a [Point3<f64>]) -> Self {
        self.points_in_world = points_in_world;
        self
    }

    /// Sets the image.
    pub fn with_image(mut self, image: ImageView<'a>) -> Self {
        self.image = Some(image);
        self
    }

    /// Sets the depth image.
    pub fn with_depth(mut self, depth: DepthView<'a>) -> Self {
        self.depth = Some(depth);
        self
    }

    /// The camera centre in the world (the translation of `world_from_camera`).
    pub fn camera_center(&self) -> Point3<f64> {
        Point3::from(self.world_from_camera.translation.vector)
    }

    /// Rejects what no stage can work with: NaN/inf anywhere, bad intrinsics, a pose whose
    /// rotation is not a rotation, zero gravity, an image whose size disagrees with `K`.
    pub fn validate(&self) -> Result<()> {
        check_finite(|| "timestamp_s".into(), self.timestamp_s)?;
        self.intrinsics.validate()?;
        validate_isometry("world_from_camera", &self.world_from_camera)?;
        self.gravity.validate()?;
        for (i, p) in self.points_in_world.iter().enumerate() {
            for (axis, c) in ["x", "y", "z"].iter().zip(p.coords.iter()) {
                // Formats the field name only on the error path (no allocation per frame).
                if c.is_nan() || c.abs() > crate::limits::MAX_COORDINATE_M {
                    crate::limits::check_coordinate(&format!("points_in_world[{i}].{axis}"), *c)?;
                }
            }
        }
        if let Some(image) = &self.image
            && (image.width() != self.intrinsics.width || image.height() != self.intrinsics.height)
        {
            return Err(Error::ImageSize {
                width: self.intrinsics.width,
                height: self.intrinsics.height,
                stride: image.stride(),
                needed: image.stride() * self.intrinsics.height as usize,
                len: image.data().len(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn k() -> Intrinsics {
        Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap()
    }

    /// Issue 16: gravity whose norm overflows counted as zero after normalising.
    #[test]
    fn gravity_of_any_finite_magnitude_is_its_direction() {
        let pose = Isometry3::identity();
        for scale in [1e308, 1.0, 1e-310] {
            let g = Gravity::InCamera(Vector3::new(scale, scale, 0.0))
                .in_camera(&pose)
                .unwrap();
            let expected = std::f64::consts::FRAC_1_SQRT_2;
            assert!(
                (g.x - expected).abs() < 1e-15 && (g.y - expected).abs() < 1e-15,
                "{g}"
            );
        }
        assert!(Gravity::InWorld(Vector3::zeros()).in_camera(&pose).is_err());
    }

    /// Issue 16: a frame 1e29 m from the origin is refused, naming the field.
    #[test]
    fn coordinates_beyond_the_documented_limit_are_refused() {
        let far = [Point3::new(0.0, 1e29, 0.0)];
        let frame =
            ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_points(&far);
        let err = frame.validate().unwrap_err();
        assert!(
            err.to_string()
                .contains("points_in_world[0].y = 1e29 is out of range"),
            "{err}"
        );
        let pose = Isometry3::translation(1e29, 0.0, 0.0);
        let err = ArFrame::new(k(), pose, Gravity::arcore_world())
            .validate()
            .unwrap_err();
        assert!(
            err.to_string().contains("world_from_camera.translation.x"),
            "{err}"
        );
    }

    /// A stride or height that overflows `stride · (height − 1)` must not wrap into a small
    /// "needed" length.
    #[test]
    fn an_image_whose_declared_size_overflows_is_refused() {
        let data = [0u8; 12];
        assert!(ImageView::rgb8_with_stride(&data, 1, u32::MAX, usize::MAX / 2).is_err());
        assert!(ImageView::rgb8_with_stride(&data, 2, 2, 6).is_ok());
    }

    #[test]
    fn gravity_world_to_camera_for_a_level_camera() {
        // Camera looking along world +x, OpenCV camera y (down) = world -y.
        let pose = crate::from_arcore(
            &crate::conventions::column_major(&nalgebra::Matrix4::from(
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2)
                    .to_homogeneous(),
            )),
            crate::ArMatrix::Pose,
        )
        .unwrap();
        let g = Gravity::arcore_world().in_camera(&pose).unwrap();
        assert!((g - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12, "{g:?}");
        let back = Gravity::InCamera(g).in_world(&pose).unwrap();
        assert!((back - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn zero_and_nan_gravity_are_errors() {
        let pose = Isometry3::identity();
        assert!(matches!(
            Gravity::InWorld(Vector3::zeros()).in_camera(&pose),
            Err(Error::ZeroVector { .. })
        ));
        assert!(matches!(
            Gravity::InCamera(Vector3::new(0.0, f64::NAN, 0.0)).in_camera(&pose),
            Err(Error::NonFinite { ref field, .. }) if field == "gravity_in_camera.y"
        ));
    }

    #[test]
    fn frame_validation_names_the_bad_point() {
        let points = [
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.0, f64::INFINITY, 1.0),
        ];
        let frame =
            ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_points(&points);
        let err = frame.validate().unwrap_err();
        assert!(
            matches!(err, Error::NonFinite { ref field, .. } if field == "points_in_world[1].y"),
            "{err}"
        );
    }

    #[test]
    fn frame_validation_rejects_nan_pose() {
        let pose = Isometry3::from_parts(
            Translation3::new(f64::NAN, 0.0, 0.0),
            UnitQuaternion::identity(),
        );
        let frame = ArFrame::new(k(), pose, Gravity::arcore_world());
        assert!(matches!(frame.validate(), Err(Error::NonFinite { .. })));
    }

    #[test]
    fn image_view_checks_its_buffer() {
        let data = vec![0u8; 3 * 4 * 2];
        assert!(ImageView::rgb8(&data, 4, 2).is_ok());
        assert!(matches!(
            ImageView::rgb8(&data, 4, 3),
            Err(Error::ImageSize { .. })
        ));
        assert!(matches!(
            ImageView::rgb8(&data, 0, 3),
            Err(Error::ImageSize { .. })
        ));
        let view = ImageView::rgb8(&data, 4, 2).unwrap();
        let frame =
            ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_image(view);
        assert!(matches!(frame.validate(), Err(Error::ImageSize { .. })));
    }
}
