//! The simulated detector bound to one session: an [`ardet_core::Detector`], so it runs
//! behind the orientation stage like any real detector.

use ardet_core::{DetectContext, Detection, Detector, View};
use ardet_orient::{GravityOrientation, OrientConfig};
use ardet_session::detections::record_frames;
use ardet_session::{FrameGt, RecordedDetections, Session};

use super::{SimDetector, SimDetectorParams, SimFrameInput};

/// The simulated detector on one session: on each frame it perceives the ground truth of the
/// view the pipeline detects in (`gt`, one entry per frame, in frame order). In the upright
/// view the content's residual roll is the true roll minus the roll θ the orientation stage
/// chose from the noisy gravity (`ctx.upright.roll_rad`); in the original view it is the true
/// roll, or, for a recording without simulator truth, the roll θ its recorded gravity implies
/// ([`ardet_orient::roll_from_gravity`]).
#[derive(Debug)]
pub struct SessionSimDetector<'s> {
    detector: SimDetector,
    session: &'s Session,
    gt: &'s [FrameGt],
    view: View,
    seed: u64,
}

impl<'s> SessionSimDetector<'s> {
    /// The detector `detector` on `session`, perceiving `gt` (the session's ground truth of
    /// `view`), its random streams keyed by `seed` (the session's seed).
    pub fn new(
        detector: SimDetector,
        session: &'s Session,
        gt: &'s [FrameGt],
        view: View,
        seed: u64,
    ) -> Self {
        SessionSimDetector {
            detector,
            session,
            gt,
            view,
            seed,
        }
    }
}

/// The simulated detector (`params`) on every frame of `session` in both views, as
/// `detections.jsonl` records it (`ardet synth --detections`): the upright view through the
/// orientation stage with default settings. `index` is the session's place in its data set
/// (the detector's seed when the session has none).
pub fn record_session(
    params: &SimDetectorParams,
    session: &Session,
    index: usize,
) -> crate::Result<RecordedDetections> {
    let mut recorded = RecordedDetections::new();
    for view in View::BOTH {
        recorded.extend(record_view(params, session, index, view)?);
    }
    Ok(recorded)
}

/// [`record_session`] in one view.
pub fn record_view(
    params: &SimDetectorParams,
    session: &Session,
    index: usize,
    view: View,
) -> crate::Result<RecordedDetections> {
    let gt = match view {
        View::Original => session.gt_original.as_deref(),
        View::Upright => session.gt_upright.as_deref(),
    };
    let gt = gt.ok_or_else(|| {
        crate::error::config_err("session", format!("no {view} ground truth to perceive"))
    })?;
    if gt.len() != session.frames.len() {
        return Err(crate::error::config_err(
            "session",
            format!(
                "{view} ground truth has {} frames, the session {}",
                gt.len(),
                session.frames.len()
            ),
        ));
    }
    let detector = SessionSimDetector::new(
        SimDetector::new(params.clone())?,
        session,
        gt,
        view,
        session.seed.unwrap_or(index as u64),
    );
    let orientation =
        (view == View::Upright).then(|| GravityOrientation::new(OrientConfig::default()));
    Ok(record_frames(orientation, detector, session, view)?)
}

/// Wraps an angle to (−π, π].
pub(crate) fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

impl Detector for SessionSimDetector<'_> {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet_core::Result<()> {
        let index = ctx.frame.index as usize;
        let fail = |what: String| ardet_core::Error::stage(ardet_core::StageKind::Detector, what);
        let gt = self
            .gt
            .get(index)
            .ok_or_else(|| fail(format!("no ground truth for frame {index}")))?;
        let frame = self
            .session
            .frames
            .get(index)
            .ok_or_else(|| fail(format!("no frame {index}")))?;
        let true_roll = frame.truth.as_ref().map(|t| t.roll_rad);
        let image_roll_rad = match (self.view, true_roll) {
            (View::Upright, Some(roll)) => wrap_angle(roll - ctx.upright.roll_rad),
            (View::Upright, None) => 0.0,
            // A recording without simulator truth: the roll the recorded gravity implies.
            (View::Original, None) => {
                let g = ctx.frame.gravity.in_camera(&ctx.frame.world_from_camera)?;
                ardet_orient::roll_from_gravity(&g, 0.0).unwrap_or(0.0)
            }
            (View::Original, Some(roll)) => roll,
        };
        let input = SimFrameInput {
            session_seed: self.seed,
            frame_index: ctx.frame.index,
            image_roll_rad,
            width: gt.width,
            height: gt.height,
            instances: &gt.instances,
        };
        // `out` arrives empty (Detector protocol); the simulated detector clears and fills it.
        self.detector.detect(&input, out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::wrap_angle;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(0.0), 0.0);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(PI) - PI).abs() < 1e-12);
    }
}
