//! Roll `θ` from gravity (paper §3.1, spec §5.1) and the stateful [`GravityOrientation`]
//! stage.

use ardet_core::{ArFrame, Gravity, Intrinsics, Orientation, StageKind, UprightView};
use nalgebra::{Isometry3, Vector3};

use crate::error::OrientError;
use crate::upright::{Canvas, upright_view};

/// Default tilt below which the roll is undefined: spec §5.1's 10°.
pub const DEFAULT_MIN_TILT_DEG: f64 = 10.0;

/// The roll `θ = atan2(gx, gy)` that turns the camera about its optical axis so that gravity
/// points straight down the image (spec §5.1).
///
/// With `virtual_from_camera = Rz(θ)`, gravity in the virtual camera is
/// `Rz(θ)·g = (0, ‖(gx, gy)‖, gz)`: its x is 0 and its y is positive, so the image x axis is
/// perpendicular to gravity and gravity points to +y. The result lies in `(−π, π]`.
///
/// Returns `None` when the roll is undefined: the camera looks nearly along gravity
/// (`‖(gx, gy)‖ < sin(min_tilt_deg)·‖g‖`), `g` is zero, or anything is non-finite. It never
/// returns NaN. Equality with the threshold counts as defined.
///
/// ```
/// use ardet_orient::roll_from_gravity;
/// use nalgebra::Vector3;
/// // Gravity towards the image's right edge: turn a quarter turn so that it points down.
/// let theta = roll_from_gravity(&Vector3::new(1.0, 0.0, 0.0), 10.0).unwrap();
/// assert_eq!(theta, std::f64::consts::FRAC_PI_2);
/// // Looking straight down at the floor: undefined.
/// assert_eq!(roll_from_gravity(&Vector3::new(0.01, 0.0, 1.0), 10.0), None);
/// ```
pub fn roll_from_gravity(gravity_in_camera: &Vector3<f64>, min_tilt_deg: f64) -> Option<f64> {
    // Scale-free: divide by the largest component first, so that a vector whose norm
    // overflows (1e308, 1e308, 0) or underflows still has its direction's roll.
    // Vectors of ordinary magnitude are used as they are (the same bits as before).
    let raw = gravity_in_camera.norm();
    let g = if raw.is_finite() && raw > 1e-150 {
        *gravity_in_camera
    } else {
        gravity_in_camera / gravity_in_camera.amax()
    };
    let (gx, gy) = (g.x, g.y);
    let in_image_plane = gx.hypot(gy);
    let norm = g.norm();
    let threshold = min_tilt_deg.to_radians().sin() * norm;
    // Written so that every NaN comparison lands on `None`.
    let defined = norm.is_finite() && in_image_plane > 0.0 && in_image_plane >= threshold;
    defined.then(|| gx.atan2(gy))
}

/// Configuration of [`GravityOrientation`]. Plain data; checked when used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientConfig {
    /// How the upright canvas is sized (default [`Canvas::Expand`]).
    pub canvas: Canvas,
    /// Below this angle between the optical axis and gravity the roll is undefined and the
    /// previous frame's roll is kept (spec §5.1: 10°). Must lie in `[0, 90]`.
    pub min_tilt_deg: f64,
}

impl Default for OrientConfig {
    fn default() -> Self {
        OrientConfig {
            canvas: Canvas::Expand,
            min_tilt_deg: DEFAULT_MIN_TILT_DEG,
        }
    }
}

impl OrientConfig {
    /// Checks that `min_tilt_deg ∈ [0, 90]`.
    pub fn validate(&self) -> Result<(), OrientError> {
        if !(0.0..=90.0).contains(&self.min_tilt_deg) {
            return Err(OrientError::OutOfRange {
                field: "min_tilt_deg".into(),
                value: self.min_tilt_deg,
                expected: "[0, 90] degrees",
            });
        }
        Ok(())
    }
}

/// The paper's orientation stage: the roll from gravity, the virtual upright camera and its
/// canvas, frame after frame.
///
/// State: the roll of the last frame whose roll was defined (0 before the first one), kept
/// for frames that look nearly along gravity. The state holds the unsnapped roll, so
/// [`Canvas::Snap90`] snaps each frame independently (no hysteresis: a device held near 45°
/// may flip between two quarter turns; the paper is silent here).
///
/// ```
/// use ardet_core::{ArFrame, Gravity, Intrinsics, Orientation};
/// use ardet_orient::GravityOrientation;
/// use nalgebra::{Isometry3, Vector3};
/// let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480)?;
/// let mut stage = GravityOrientation::default();
/// // Gravity points to the image's left: the device is held in landscape.
/// let frame = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(-Vector3::x()));
/// let view = stage.upright(&frame)?;
/// assert_eq!(view.roll_rad, -std::f64::consts::FRAC_PI_2);
/// assert_eq!((view.intrinsics.width, view.intrinsics.height), (480, 640));
/// // Looking straight down: the previous roll is kept.
/// let down = ArFrame::new(k, Isometry3::identity(), Gravity::InCamera(Vector3::z()));
/// assert_eq!(stage.upright(&down)?.roll_rad, -std::f64::consts::FRAC_PI_2);
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GravityOrientation {
    /// The configuration; may be changed between frames.
    pub config: OrientConfig,
    previous_roll_rad: f64,
}

impl GravityOrientation {
    /// A stage with the given configuration and no history (previous roll 0).
    pub fn new(config: OrientConfig) -> Self {
        GravityOrientation {
            config,
            previous_roll_rad: 0.0,
        }
    }

    /// Forgets the previous roll (back to 0), e.g. at the start of a new session.
    pub fn reset(&mut self) {
        self.previous_roll_rad = 0.0;
    }

    /// The roll of the last frame whose roll was defined (0 if none yet).
    pub fn previous_roll_rad(&self) -> f64 {
        self.previous_roll_rad
    }

    /// The roll for gravity `gravity_in_camera`: [`roll_from_gravity`], or the previous roll
    /// when that is undefined. Updates the state. Fails only on an invalid configuration.
    pub fn roll_rad(&mut self, gravity_in_camera: &Vector3<f64>) -> Result<f64, OrientError> {
        self.config.validate()?;
        if let Some(theta) = roll_from_gravity(gravity_in_camera, self.config.min_tilt_deg) {
            self.previous_roll_rad = theta;
        }
        Ok(self.previous_roll_rad)
    }

    /// The upright view of one frame given its parts (what [`Orientation::upright`] does
    /// with an [`ArFrame`]). Updates the state.
    pub fn upright_view(
        &mut self,
        intrinsics: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
        gravity: &Gravity,
    ) -> Result<UprightView, OrientError> {
        let gravity_in_camera = gravity.in_camera(world_from_camera)?;
        let theta = self.roll_rad(&gravity_in_camera)?;
        upright_view(intrinsics, world_from_camera, theta, self.config.canvas)
    }
}

impl Orientation for GravityOrientation {
    fn upright(&mut self, frame: &ArFrame<'_>) -> ardet_core::Result<UprightView> {
        self.upright_view(&frame.intrinsics, &frame.world_from_camera, &frame.gravity)
            .map_err(|e| match e {
                OrientError::Core(core) => core,
                other => ardet_core::Error::stage(StageKind::Orientation, other),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// Issue 16: `(1e308, 1e308, 0)` has an infinite norm and read as "undefined, keep the
    /// previous roll" (0°: upright), a silent wrong answer. Its direction is (1, 1, 0)/√2.
    #[test]
    fn gravity_whose_norm_overflows_or_underflows_has_its_direction_s_roll() {
        for scale in [1e308, 1e200, 1.0, 1e-200, 5e-324] {
            let g = Vector3::new(scale, scale, 0.0);
            assert_eq!(
                roll_from_gravity(&g, 10.0),
                Some(FRAC_PI_4),
                "scale {scale}"
            );
        }
        // Still undefined when it is undefined: along the optical axis, or zero.
        assert_eq!(
            roll_from_gravity(&Vector3::new(0.0, 1e-300, 1e308), 10.0),
            None
        );
        assert_eq!(roll_from_gravity(&Vector3::zeros(), 10.0), None);
    }

    #[test]
    fn theta_for_the_four_axis_directions() {
        assert_eq!(
            roll_from_gravity(&Vector3::new(0.0, 1.0, 0.0), 10.0),
            Some(0.0)
        );
        assert_eq!(
            roll_from_gravity(&Vector3::new(1.0, 0.0, 0.0), 10.0),
            Some(FRAC_PI_2)
        );
        assert_eq!(
            roll_from_gravity(&Vector3::new(0.0, -1.0, 0.0), 10.0),
            Some(PI)
        );
        assert_eq!(
            roll_from_gravity(&Vector3::new(-1.0, 0.0, 0.0), 10.0),
            Some(-FRAC_PI_2)
        );
        // 45° between +x and +y, with a forward component that does not matter.
        let theta = roll_from_gravity(&Vector3::new(2.0, 2.0, 1.0), 10.0).unwrap();
        assert!((theta - PI / 4.0).abs() < 1e-15);
    }

    #[test]
    fn rotating_gravity_by_theta_puts_it_on_plus_y() {
        let g = Vector3::new(0.3, -0.8, 0.52);
        let theta = roll_from_gravity(&g, 10.0).unwrap();
        let (s, c) = theta.sin_cos();
        // Rz(θ)·g.
        let gv = Vector3::new(c * g.x - s * g.y, s * g.x + c * g.y, g.z);
        assert!(gv.x.abs() < 1e-15, "{gv:?}");
        assert!((gv.y - g.x.hypot(g.y)).abs() < 1e-15);
    }

    #[test]
    fn threshold_is_sin_of_min_tilt() {
        // Tilt exactly 10° from the optical axis: ‖(gx, gy)‖ = sin 10° · ‖g‖ is defined.
        let t = 10f64.to_radians();
        let at = Vector3::new(0.0, t.sin(), t.cos());
        assert_eq!(roll_from_gravity(&at, 10.0), Some(0.0));
        let t = 9.9f64.to_radians();
        let below = Vector3::new(0.0, t.sin(), t.cos());
        assert_eq!(roll_from_gravity(&below, 10.0), None);
        // A configurable threshold.
        assert_eq!(roll_from_gravity(&below, 5.0), Some(0.0));
        // With a zero threshold only exactly-along-gravity is undefined.
        assert_eq!(roll_from_gravity(&Vector3::new(0.0, 0.0, 1.0), 0.0), None);
        assert_eq!(
            roll_from_gravity(&Vector3::new(0.0, 1e-300, 1.0), 0.0),
            Some(0.0)
        );
    }

    #[test]
    fn degenerate_gravity_is_undefined_not_nan() {
        for g in [
            Vector3::zeros(),
            Vector3::new(f64::NAN, 1.0, 0.0),
            Vector3::new(f64::INFINITY, 1.0, 0.0),
            Vector3::new(1.0, 1.0, f64::NEG_INFINITY),
        ] {
            assert_eq!(roll_from_gravity(&g, 10.0), None, "{g:?}");
        }
        assert_eq!(roll_from_gravity(&Vector3::y(), f64::NAN), None);
    }

    #[test]
    fn looking_along_gravity_keeps_the_previous_theta() {
        let mut stage = GravityOrientation::default();
        // First frame looking down: 0.
        assert_eq!(stage.roll_rad(&Vector3::z()).unwrap(), 0.0);
        assert_eq!(stage.roll_rad(&Vector3::x()).unwrap(), FRAC_PI_2);
        // Looking down (and up) keeps the quarter turn.
        assert_eq!(
            stage.roll_rad(&Vector3::new(0.01, 0.0, 1.0)).unwrap(),
            FRAC_PI_2
        );
        assert_eq!(stage.roll_rad(&-Vector3::z()).unwrap(), FRAC_PI_2);
        assert_eq!(stage.previous_roll_rad(), FRAC_PI_2);
        stage.reset();
        assert_eq!(stage.roll_rad(&Vector3::z()).unwrap(), 0.0);
    }

    #[test]
    fn invalid_min_tilt_is_an_error() {
        for bad in [-1.0, 90.5, f64::NAN] {
            let mut stage = GravityOrientation::new(OrientConfig {
                min_tilt_deg: bad,
                ..OrientConfig::default()
            });
            assert!(matches!(
                stage.roll_rad(&Vector3::y()),
                Err(OrientError::OutOfRange { ref field, .. }) if field == "min_tilt_deg"
            ));
        }
    }

    #[test]
    fn stage_uses_world_gravity_and_reports_core_errors() {
        let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0, 640, 480).unwrap();
        let mut stage = GravityOrientation::default();
        // Camera rolled by +30° about its optical axis relative to an upright camera looking
        // along world +z with world gravity +y: θ must undo it.
        let roll = 30f64.to_radians();
        let pose = Isometry3::rotation(Vector3::z() * roll);
        let frame = ArFrame::new(k, pose, Gravity::InWorld(Vector3::y()));
        let view = stage.upright(&frame).unwrap();
        assert!((view.roll_rad - roll).abs() < 1e-12, "{}", view.roll_rad);
        // Gravity in the virtual camera points along +y.
        let gv = view
            .world_from_virtual
            .rotation
            .inverse_transform_vector(&Vector3::y());
        assert!(gv.x.abs() < 1e-12 && gv.y > 0.0, "{gv:?}");
        let zero = ArFrame::new(k, pose, Gravity::InWorld(Vector3::zeros()));
        assert!(matches!(
            stage.upright(&zero),
            Err(ardet_core::Error::ZeroVector { .. })
        ));
        stage.config.min_tilt_deg = -3.0;
        assert!(matches!(
            stage.upright(&frame),
            Err(ardet_core::Error::Stage {
                stage: StageKind::Orientation,
                ..
            })
        ));
    }
}
