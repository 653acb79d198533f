//! Invariants of the whole paper pipeline on arbitrary posed frames and noisy detections, drawn
//! with `ardet-synth`'s proptest strategies (feature `proptest`): it never fails on valid input,
//! and every factor stays in its range — p_scale ∈ {0.5, 1} (Eq. 2), 0.5 ≤ p_map < 1 (Eq. 8),
//! p = p_scale · p_map · p_l ≤ p_l (Eq. 9).

use ardet::core::{DetectContext, Detection, Detector};
use ardet::paper::{Modules, PaperConfig, paper_pipeline};
use ardet_synth::strategies::{PosedFrame, detection, posed_frame};
use proptest::prelude::*;

/// Replays one list of detections per frame.
struct Scripted(Vec<Vec<Detection>>);

impl Detector for Scripted {
    fn detect(
        &mut self,
        ctx: &DetectContext<'_, '_>,
        out: &mut Vec<Detection>,
    ) -> ardet::core::Result<()> {
        out.extend_from_slice(&self.0[ctx.frame.index as usize]);
        Ok(())
    }
}

fn session() -> impl Strategy<Value = Vec<(PosedFrame, Vec<Detection>)>> {
    proptest::collection::vec(
        (
            posed_frame(),
            proptest::collection::vec(detection(640, 480), 0..10),
        ),
        1..6,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn every_factor_stays_in_range(frames in session(), orientation in any::<bool>()) {
        let script = frames.iter().map(|(_, d)| d.clone()).collect();
        let modules = Modules { orientation, ..Modules::ALL };
        let mut pipeline = paper_pipeline(Scripted(script), PaperConfig { modules, ..PaperConfig::default() }).unwrap();
        for (index, (frame, detections)) in frames.iter().enumerate() {
            let ar = frame.ar_frame().with_index(index as u64);
            let out = pipeline.run(&ar).unwrap();
            prop_assert_eq!(out.detections.len(), detections.len());
            let upright = out.upright.unwrap();
            for d in &out.detections {
                prop_assert!(d.p_scale == 0.5 || d.p_scale == 1.0, "p_scale {}", d.p_scale);
                prop_assert!((0.5..1.0).contains(&d.p_map), "p_map {}", d.p_map);
                prop_assert_eq!(d.p, d.p_scale * d.p_map * d.p_l);
                prop_assert!(d.p <= d.p_l);
                if d.geometry.is_none() {
                    prop_assert_eq!((d.p_scale, d.p_map), (1.0, 0.5));
                }
                let b = d.bbox_in_original(&upright);
                prop_assert!([b.x0, b.y0, b.x1, b.y1].iter().all(|v| v.is_finite()));
            }
        }
    }
}
