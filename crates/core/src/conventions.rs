//! Coordinate conventions and converters from ARCore / ARKit matrices.
//!
//! ardet's camera frame is OpenCV's: x right, y down, z forward. ARCore and ARKit use the
//! OpenGL camera (x right, y up, z backward), so `camera_gl_from_camera_cv = diag(1, −1, −1)`:
//!
//! `world_from_camera_cv = world_from_camera_gl · diag(1, −1, −1)`.

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result, check_finite};

/// Largest accepted `‖RᵀR − I‖` (Frobenius) for an incoming rotation. AR frameworks hand over
/// `f32` matrices, whose orthogonality error is around 1e-6; 1e-3 accepts those and rejects
/// scaled or sheared matrices. Accepted matrices are re-orthonormalised.
pub const ROTATION_TOLERANCE: f64 = 1e-3;

/// Which matrix an AR framework handed over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArMatrix {
    /// The camera pose, `world_from_camera_gl` (ARCore `Camera.getPose().toMatrix`, ARKit
    /// `ARCamera.transform`).
    Pose,
    /// The view matrix, `camera_gl_from_world` (ARCore `Camera.getViewMatrix`, ARKit
    /// `ARCamera.viewMatrix(for:)` in landscape-right).
    View,
}

/// `world_from_camera` (OpenCV camera) from an ARCore column-major 4x4 pose or view matrix.
///
/// ```
/// use ardet_core::{ArMatrix, from_arcore};
/// let identity = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
/// let world_from_camera = from_arcore(&identity, ArMatrix::Pose)?;
/// // An identity ARCore pose looks along world −z: the OpenCV camera's +z axis.
/// let forward = world_from_camera.rotation * nalgebra::Vector3::z();
/// assert!((forward - nalgebra::Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
/// # Ok::<(), ardet_core::Error>(())
/// ```
pub fn from_arcore(column_major: &[f64; 16], kind: ArMatrix) -> Result<Isometry3<f64>> {
    from_gl(column_major, kind, "arcore")
}

/// `world_from_camera` (OpenCV camera) from an ARKit column-major 4x4 (`simd_float4x4`)
/// transform or view matrix. ARKit's camera frame is OpenGL's, like ARCore's.
pub fn from_arkit(column_major: &[f64; 16], kind: ArMatrix) -> Result<Isometry3<f64>> {
    from_gl(column_major, kind, "arkit")
}

/// The column-major 16 values of a 4x4 matrix (the layout ARCore and ARKit use).
pub fn column_major(m: &Matrix4<f64>) -> [f64; 16] {
    let mut out = [0.0; 16];
    out.copy_from_slice(m.as_slice());
    out
}

fn from_gl(values: &[f64; 16], kind: ArMatrix, source: &str) -> Result<Isometry3<f64>> {
    for (i, v) in values.iter().enumerate() {
        check_finite(|| format!("{source} matrix[{i}]"), *v)?;
    }
    let m = Matrix4::from_column_slice(values);
    let bottom = m.fixed_view::<1, 4>(3, 0);
    if (bottom - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).norm() > ROTATION_TOLERANCE {
        return Err(Error::NotARotation {
            field: format!("{source} matrix"),
            reason: format!("bottom row is {bottom:?}, expected [0, 0, 0, 1]"),
        });
    }
    let rotation = rotation_from_matrix(
        &format!("{source} matrix"),
        &m.fixed_view::<3, 3>(0, 0).into_owned(),
    )?;
    let translation = Translation3::from(Vector3::from(m.fixed_view::<3, 1>(0, 3)));
    let world_from_gl = match kind {
        ArMatrix::Pose => Isometry3::from_parts(translation, rotation),
        ArMatrix::View => Isometry3::from_parts(translation, rotation).inverse(),
    };
    Ok(world_from_gl * gl_from_cv())
}

/// `camera_gl_from_camera_cv`: a half turn about x, `diag(1, −1, −1)`.
pub fn gl_from_cv() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// A validated, re-orthonormalised rotation from a 3x3 matrix.
pub fn rotation_from_matrix(field: &str, m: &Matrix3<f64>) -> Result<UnitQuaternion<f64>> {
    for (i, v) in m.iter().enumerate() {
        check_finite(|| format!("{field}.rotation[{i}]"), *v)?;
    }
    let orthogonality = (m.transpose() * m - Matrix3::identity()).norm();
    if orthogonality > ROTATION_TOLERANCE {
        return Err(Error::NotARotation {
            field: field.to_owned(),
            reason: format!("‖RᵀR − I‖ = {orthogonality:.3e} exceeds {ROTATION_TOLERANCE:.0e}"),
        });
    }
    let det = m.determinant();
    if det < 0.0 {
        return Err(Error::NotARotation {
            field: field.to_owned(),
            reason: format!("determinant {det:.6} is negative (a reflection)"),
        });
    }
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix(m),
    ))
}

/// Checks an isometry built elsewhere: a finite translation within
/// ±[`crate::limits::MAX_COORDINATE_M`], a finite unit quaternion.
pub fn validate_isometry(field: &str, pose: &Isometry3<f64>) -> Result<()> {
    for (axis, c) in ["x", "y", "z"].iter().zip(pose.translation.vector.iter()) {
        check_finite(|| format!("{field}.translation.{axis}"), *c)?;
        if c.abs() > crate::limits::MAX_COORDINATE_M {
            crate::limits::check_coordinate(&format!("{field}.translation.{axis}"), *c)?;
        }
    }
    let q = pose.rotation.as_ref();
    for (name, c) in ["i", "j", "k", "w"].iter().zip(q.coords.iter()) {
        check_finite(|| format!("{field}.rotation.{name}"), *c)?;
    }
    let norm = q.norm();
    if (norm - 1.0).abs() > ROTATION_TOLERANCE {
        return Err(Error::NotARotation {
            field: field.to_owned(),
            reason: format!("quaternion norm {norm:.6} is not 1"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const IDENTITY: [f64; 16] = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];

    fn axis(pose: &Isometry3<f64>, v: Vector3<f64>) -> Vector3<f64> {
        pose.rotation * v
    }

    #[test]
    fn identity_arcore_pose_looks_along_minus_z() {
        let p = from_arcore(&IDENTITY, ArMatrix::Pose).unwrap();
        assert!((axis(&p, Vector3::z()) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((axis(&p, Vector3::y()) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        assert!((axis(&p, Vector3::x()) - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn translated_pose_keeps_its_centre_and_view_matrix_inverts() {
        // Pose: yaw 90° about +y (GL camera looks along -x), centre (1, 1.5, 2).
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
        let pose_gl = Isometry3::from_parts(Translation3::new(1.0, 1.5, 2.0), yaw).to_homogeneous();
        let p = from_arkit(&column_major(&pose_gl), ArMatrix::Pose).unwrap();
        assert!((p.translation.vector - Vector3::new(1.0, 1.5, 2.0)).norm() < 1e-12);
        assert!((axis(&p, Vector3::z()) - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        let view = pose_gl.try_inverse().unwrap();
        let q = from_arcore(&column_major(&view), ArMatrix::View).unwrap();
        assert!((q.to_homogeneous() - p.to_homogeneous()).norm() < 1e-12);
    }

    #[test]
    fn column_major_layout_puts_translation_in_elements_12_to_14() {
        let mut m = IDENTITY;
        m[12] = 4.0;
        m[13] = 5.0;
        m[14] = 6.0;
        let p = from_arcore(&m, ArMatrix::Pose).unwrap();
        assert_eq!(p.translation.vector, Vector3::new(4.0, 5.0, 6.0));
    }

    #[test]
    fn rejects_scaled_reflected_and_nan_matrices() {
        let mut scaled = IDENTITY;
        scaled[0] = 2.0;
        assert!(matches!(
            from_arcore(&scaled, ArMatrix::Pose),
            Err(Error::NotARotation { .. })
        ));
        let mut reflected = IDENTITY;
        reflected[10] = -1.0;
        let err = from_arcore(&reflected, ArMatrix::Pose).unwrap_err();
        assert!(err.to_string().contains("determinant"), "{err}");
        let mut nan = IDENTITY;
        nan[5] = f64::NAN;
        assert!(
            matches!(from_arcore(&nan, ArMatrix::Pose), Err(Error::NonFinite { ref field, .. }) if field == "arcore matrix[5]")
        );
        let mut projective = IDENTITY;
        projective[3] = 0.5;
        assert!(matches!(
            from_arcore(&projective, ArMatrix::Pose),
            Err(Error::NotARotation { .. })
        ));
    }

    #[test]
    fn accepts_f32_rounding() {
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3);
        let m = column_major(&yaw.to_homogeneous()).map(|v| v as f32 as f64);
        assert!(from_arcore(&m, ArMatrix::Pose).is_ok());
    }
}
