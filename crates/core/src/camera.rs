//! Pinhole intrinsics in the OpenCV convention (x right, y down, z forward; pixel (0,0) is the
//! top-left pixel's corner, pixel centres at +0.5).

use nalgebra::{Matrix3, Point2, Point3};

use crate::error::{Result, check_finite, check_positive};

/// Pinhole camera intrinsics `K` and the image size they belong to.
///
/// ```
/// use ardet_core::Intrinsics;
/// use nalgebra::Point3;
/// let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
/// let pixel = k.project(&Point3::new(0.1, 0.0, 1.0)).unwrap();
/// assert_eq!(pixel.x, 370.0);
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Intrinsics {
    /// Focal length along x, in pixels.
    pub fx: f64,
    /// Focal length along y, in pixels.
    pub fy: f64,
    /// Principal point x, in pixels.
    pub cx: f64,
    /// Principal point y, in pixels.
    pub cy: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Intrinsics {
    /// Validated intrinsics: focal lengths finite and > 0, principal point finite, size > 0
    /// and within [`crate::limits::check_image_size`].
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32) -> Result<Self> {
        let k = Intrinsics {
            fx,
            fy,
            cx,
            cy,
            width,
            height,
        };
        k.validate()?;
        Ok(k)
    }

    /// Checks the invariants of [`Intrinsics::new`] (the fields are public, so a value built
    /// by hand or deserialized is checked here).
    pub fn validate(&self) -> Result<()> {
        check_positive(|| "intrinsics.fx".into(), self.fx)?;
        check_positive(|| "intrinsics.fy".into(), self.fy)?;
        check_finite(|| "intrinsics.cx".into(), self.cx)?;
        check_finite(|| "intrinsics.cy".into(), self.cy)?;
        check_positive(|| "intrinsics.width".into(), self.width as f64)?;
        check_positive(|| "intrinsics.height".into(), self.height as f64)?;
        crate::limits::check_image_size("intrinsics", u64::from(self.width), u64::from(self.height))
    }

    /// `K` as a 3x3 matrix (`pixel_from_camera` on homogeneous coordinates).
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// `K⁻¹` (`camera_from_pixel` on homogeneous coordinates; valid because fx, fy > 0).
    pub fn inverse_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            1.0 / self.fx,
            0.0,
            -self.cx / self.fx,
            0.0,
            1.0 / self.fy,
            -self.cy / self.fy,
            0.0,
            0.0,
            1.0,
        )
    }

    /// Projects a point in the camera frame to pixels; `None` when it is not in front (z ≤ 0).
    #[inline]
    pub fn project(&self, point_in_camera: &Point3<f64>) -> Option<Point2<f64>> {
        (point_in_camera.z > 0.0).then(|| {
            let inv_z = 1.0 / point_in_camera.z;
            Point2::new(
                self.fx * point_in_camera.x * inv_z + self.cx,
                self.fy * point_in_camera.y * inv_z + self.cy,
            )
        })
    }

    /// The size in pixels as `(width, height)` in `f64`.
    pub fn size(&self) -> (f64, f64) {
        (self.width as f64, self.height as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;

    #[test]
    fn rejects_bad_focal_lengths_and_sizes() {
        assert!(
            matches!(Intrinsics::new(0.0, 1.0, 0.0, 0.0, 1, 1), Err(Error::NotPositive { ref field, .. }) if field == "intrinsics.fx")
        );
        assert!(
            matches!(Intrinsics::new(1.0, -3.0, 0.0, 0.0, 1, 1), Err(Error::NotPositive { ref field, .. }) if field == "intrinsics.fy")
        );
        assert!(matches!(
            Intrinsics::new(f64::NAN, 1.0, 0.0, 0.0, 1, 1),
            Err(Error::NonFinite { .. })
        ));
        assert!(
            matches!(Intrinsics::new(1.0, 1.0, f64::INFINITY, 0.0, 1, 1), Err(Error::NonFinite { ref field, .. }) if field == "intrinsics.cx")
        );
        assert!(
            matches!(Intrinsics::new(1.0, 1.0, 0.0, 0.0, 0, 1), Err(Error::NotPositive { ref field, .. }) if field == "intrinsics.width")
        );
        assert!(
            matches!(Intrinsics::new(1.0, 1.0, 0.0, 0.0, 1, 0), Err(Error::NotPositive { ref field, .. }) if field == "intrinsics.height")
        );
    }

    #[test]
    fn matrix_and_inverse_are_inverses() {
        let k = Intrinsics::new(500.0, 400.0, 320.0, 240.0, 640, 480).unwrap();
        let product = k.matrix() * k.inverse_matrix();
        assert!((product - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn projection_hand_computed() {
        let k = Intrinsics::new(500.0, 400.0, 320.0, 240.0, 640, 480).unwrap();
        let p = k.project(&Point3::new(1.0, -0.5, 2.0)).unwrap();
        assert_eq!((p.x, p.y), (570.0, 140.0));
        assert!(k.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
        assert!(k.project(&Point3::new(0.0, 0.0, 0.0)).is_none());
    }
}
