//! A conformance suite any implementation of a stage trait can be run through: the call
//! protocols of `ardet-core`'s traits, checked on a fixed battery of frames (rolled, tilted,
//! looking along gravity, with and without points), so a stage of your own can be dropped into
//! a [`crate::Pipeline`] with confidence.
//!
//! ```
//! use ardet::conformance;
//! use ardet::orient::GravityOrientation;
//!
//! conformance::check_orientation(|| GravityOrientation::default())?;
//! conformance::check_orientation(|| ())?;
//! # Ok::<(), ardet::conformance::Violation>(())
//! ```
//!
//! Each check builds fresh stages with the factory it is given (so state from one case does
//! not leak into the next) and returns the first [`Violation`] it finds.

use ardet_core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ardet_core::{
    ArFrame, BBox, Category, Detection, Factors, FusedDetection, Fuser, Geometry, Gravity,
    Intrinsics, MapContext, MapObservation, ObjectContext, ObjectStage, Orientation,
    ScaleAssessment, ScaleContext, ScaleFilter, SemanticMap, UprightView,
};

/// A broken call protocol: which check, on which case, and what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{check}, case {case}: {what}")]
pub struct Violation {
    /// The check that failed, e.g. `"orientation"`.
    pub check: &'static str,
    /// The case of the battery, e.g. `"roll 90°"`.
    pub case: String,
    /// What the stage did wrong.
    pub what: String,
}

fn violation(check: &'static str, case: &str, what: impl Into<String>) -> Violation {
    Violation {
        check,
        case: case.to_owned(),
        what: what.into(),
    }
}

/// The battery's camera: 640x480, fx ≠ fy.
fn intrinsics() -> Intrinsics {
    Intrinsics {
        fx: 520.0,
        fy: 500.0,
        cx: 318.0,
        cy: 242.0,
        width: 640,
        height: 480,
    }
}

/// Named poses: level, rolled by 30°, 90°, 180°, −90°, tilted down 60°, looking straight down
/// (roll undefined), translated far from the origin.
fn poses() -> Vec<(&'static str, Isometry3<f64>)> {
    let roll = |deg: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians());
    let pitch = |deg: f64| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), deg.to_radians());
    let at = Translation3::new(0.3, -1.4, -0.2);
    vec![
        ("level", Isometry3::from_parts(at, roll(0.0))),
        ("roll 30°", Isometry3::from_parts(at, roll(30.0))),
        ("roll 90°", Isometry3::from_parts(at, roll(90.0))),
        ("roll 180°", Isometry3::from_parts(at, roll(180.0))),
        ("roll −90°", Isometry3::from_parts(at, roll(-90.0))),
        (
            "tilted down 60°, rolled 20°",
            Isometry3::from_parts(at, pitch(-60.0) * roll(20.0)),
        ),
        (
            "looking along gravity",
            Isometry3::from_parts(at, pitch(-90.0)),
        ),
        (
            "far from the origin",
            Isometry3::from_parts(Translation3::new(1e4, -2.0, 3e3), roll(45.0)),
        ),
    ]
}

/// World gravity of the battery (y down in this world).
fn gravity() -> Gravity {
    Gravity::InWorld(Vector3::new(0.0, 1.0, 0.0))
}

/// 12x12 points on a 1.2 m square 2.5 m in front of `pose`.
fn points_in_front(pose: &Isometry3<f64>) -> Vec<Point3<f64>> {
    (0..144)
        .map(|i| {
            let (u, v) = ((i % 12) as f64 / 11.0 - 0.5, (i / 12) as f64 / 11.0 - 0.5);
            pose * Point3::new(1.2 * u, 1.2 * v, 2.5 + 0.1 * u * v)
        })
        .collect()
}

/// Orientation: for every pose of the battery, `upright` succeeds and returns a virtual camera
/// with the original camera's centre and orientation rolled by `roll_rad` about the optical
/// axis (`virtual_from_camera = Rz(θ)`), valid intrinsics, a finite roll, an invertible
/// `upright_from_original` whose inverse is `original_from_upright`, and pixels that agree with
/// the geometry (a world point projected by the original camera and mapped by `A` lands where
/// the virtual camera projects it, within 1e-6 px).
pub fn check_orientation<O: Orientation>(make: impl Fn() -> O) -> Result<(), Violation> {
    const CHECK: &str = "orientation";
    let k = intrinsics();
    for (case, pose) in poses() {
        let mut stage = make();
        let points = points_in_front(&pose);
        let frame = ArFrame::new(k, pose, gravity()).with_points(&points);
        let up = stage
            .upright(&frame)
            .map_err(|e| violation(CHECK, case, format!("failed: {e}")))?;
        check_upright(&frame, &up).map_err(|what| violation(CHECK, case, what))?;
    }
    Ok(())
}

fn check_upright(frame: &ArFrame<'_>, up: &UprightView) -> Result<(), String> {
    if !up.roll_rad.is_finite() {
        return Err(format!("roll {} is not finite", up.roll_rad));
    }
    up.intrinsics
        .validate()
        .map_err(|e| format!("virtual intrinsics: {e}"))?;
    let centre_shift = (up.world_from_virtual.translation.vector
        - frame.world_from_camera.translation.vector)
        .norm();
    if centre_shift > 1e-9 * (1.0 + frame.world_from_camera.translation.vector.norm()) {
        return Err(format!("the virtual camera moved by {centre_shift} m"));
    }
    // spec §5.1: the virtual camera is the original rotated by θ about its optical axis,
    // `virtual_from_camera = Rz(θ)`.
    let camera_from_virtual =
        frame.world_from_camera.rotation.inverse() * up.world_from_virtual.rotation;
    let expected = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -up.roll_rad);
    let off = camera_from_virtual.angle_to(&expected);
    if off.is_nan() || off >= 1e-9 {
        return Err(format!(
            "the virtual camera is not the original rolled by roll_rad about z (off by {off} rad)"
        ));
    }
    let round_trip = up.original_from_upright.matrix() * up.upright_from_original.matrix();
    let error = (round_trip - ardet_core::nalgebra::Matrix3::identity()).norm();
    if error.is_nan() || error >= 1e-9 {
        return Err(format!(
            "original_from_upright · upright_from_original is off identity by {error}"
        ));
    }
    let virtual_from_world = up.world_from_virtual.inverse();
    let camera_from_world = frame.world_from_camera.inverse();
    for p in frame.points_in_world {
        let (Some(original), Some(virtual_px)) = (
            frame.intrinsics.project(&(camera_from_world * p)),
            up.intrinsics.project(&(virtual_from_world * p)),
        ) else {
            return Err(format!(
                "a point in front of the camera is behind the virtual one: {p}"
            ));
        };
        let mapped = up.upright_from_original.transform_point(&original);
        let miss = (mapped - virtual_px).norm();
        if miss.is_nan() || miss >= 1e-6 {
            return Err(format!(
                "A maps a pixel {miss} px away from the virtual camera's projection"
            ));
        }
    }
    Ok(())
}

/// Scale filter: for every pose of the battery, with points and without, and with no
/// detections, `assess` succeeds and returns exactly one assessment per detection with
/// `p_scale ∈ [0, 1]` and, where there is geometry, a finite `loc`, `d ≥ 0`, sizes `≥ 0` and at
/// least one point. The labels used (chair, cup, tv, book) must be known to the filter.
pub fn check_scale_filter<S: ScaleFilter>(make: impl Fn() -> S) -> Result<(), Violation> {
    const CHECK: &str = "scale filter";
    let k = intrinsics();
    let labels = ["chair", "cup", "tv", "book"];
    let boxes = [
        (200.0, 150.0, 440.0, 330.0),
        (0.0, 0.0, 640.0, 480.0),
        (300.0, 230.0, 301.0, 231.0),
        (-50.0, -50.0, 10.0, 10.0),
        (600.0, 400.0, 900.0, 700.0),
    ];
    let detections: Vec<Detection> = boxes
        .iter()
        .zip(labels.iter().cycle())
        .map(|(&(x0, y0, x1, y1), name)| Detection {
            bbox: BBox { x0, y0, x1, y1 },
            label: Category::from_name(name).unwrap_or_else(|_| unreachable_category()),
            p_l: 0.6,
        })
        .collect();
    for (case, pose) in poses() {
        for with_points in [true, false] {
            let points = if with_points {
                points_in_front(&pose)
            } else {
                Vec::new()
            };
            let frame = ArFrame::new(k, pose, gravity()).with_points(&points);
            let upright = UprightView::identity(&frame);
            let ctx = ScaleContext::new(&frame, &upright);
            let case = format!("{case}, {} points", points.len());
            let mut stage = make();
            for dets in [&detections[..], &[]] {
                let mut out = Vec::new();
                stage
                    .assess(&ctx, dets, &mut out)
                    .map_err(|e| violation(CHECK, &case, format!("failed: {e}")))?;
                if out.len() != dets.len() {
                    return Err(violation(
                        CHECK,
                        &case,
                        format!("{} assessments for {} detections", out.len(), dets.len()),
                    ));
                }
                for (i, a) in out.iter().enumerate() {
                    check_assessment(a).map_err(|what| {
                        violation(CHECK, &case, format!("detection {i}: {what}"))
                    })?;
                }
            }
        }
    }
    Ok(())
}

/// COCO always has these; kept out of line so the battery reads plainly.
fn unreachable_category() -> Category {
    Category::from_index(0).unwrap_or_else(|| unreachable!("COCO has 80 categories"))
}

fn check_assessment(a: &ScaleAssessment) -> Result<(), String> {
    if !(0.0..=1.0).contains(&a.p_scale) {
        return Err(format!("p_scale {} outside [0, 1]", a.p_scale));
    }
    if let Some(Geometry {
        loc,
        distance_m,
        size_m,
        n_points,
    }) = a.geometry
    {
        if !loc.coords.iter().all(|c| c.is_finite()) {
            return Err(format!("loc {loc} is not finite"));
        }
        if !(distance_m.is_finite() && distance_m >= 0.0) {
            return Err(format!("distance {distance_m} m"));
        }
        if !size_m.iter().all(|s| s.is_finite() && *s >= 0.0) {
            return Err(format!("size {size_m:?} m"));
        }
        if n_points == 0 {
            return Err("geometry measured from no points".into());
        }
    }
    Ok(())
}

/// Semantic map: a 40-frame stream (two objects seen from a circling camera, rival labels,
/// detections without geometry, repeated views) gives exactly one `p_map ∈ [0, 1]` per
/// observation in every frame, and two fresh maps give the same answers (determinism). The
/// labels used (chair, couch, cup) must be known to the map.
pub fn check_semantic_map<M: SemanticMap>(make: impl Fn() -> M) -> Result<(), Violation> {
    const CHECK: &str = "semantic map";
    let label = |name| Category::from_name(name).unwrap_or_else(|_| unreachable_category());
    let (chair, couch, cup) = (label("chair"), label("couch"), label("cup"));
    let objects = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.5, 0.0, 0.5)];
    let stream: Vec<(MapContext, Vec<MapObservation>)> = (0..40u64)
        .map(|i| {
            let angle = i as f64 * 0.35;
            let centre = Point3::new(3.0 * angle.cos(), -1.4, 3.0 * angle.sin());
            let observations = objects
                .iter()
                .enumerate()
                .map(|(j, o)| {
                    let loc = o + Vector3::new(0.05 * (i % 3) as f64, 0.0, 0.0);
                    let d = (loc - centre).norm();
                    MapObservation {
                        label: if (i + j as u64) % 4 == 0 {
                            couch
                        } else {
                            chair
                        },
                        p_l: 0.3 + 0.1 * ((i + j as u64) % 6) as f64,
                        geometry: Some(Geometry {
                            loc,
                            distance_m: d,
                            size_m: [0.5, 0.9],
                            n_points: 12,
                        }),
                    }
                })
                .chain(std::iter::once(MapObservation {
                    label: cup,
                    p_l: 0.5,
                    geometry: None,
                }))
                .collect();
            (MapContext::new(i, centre), observations)
        })
        .collect();
    let run = || -> Result<Vec<f64>, Violation> {
        let mut map = make();
        let mut all = Vec::new();
        for (ctx, observations) in &stream {
            let case = format!("frame {}", ctx.frame_index);
            let mut p_map = Vec::new();
            map.observe(ctx, observations, &mut p_map)
                .map_err(|e| violation(CHECK, &case, format!("failed: {e}")))?;
            if p_map.len() != observations.len() {
                return Err(violation(
                    CHECK,
                    &case,
                    format!(
                        "{} scores for {} observations",
                        p_map.len(),
                        observations.len()
                    ),
                ));
            }
            if let Some(p) = p_map.iter().find(|p| !(0.0..=1.0).contains(*p)) {
                return Err(violation(CHECK, &case, format!("p_map {p} outside [0, 1]")));
            }
            all.extend(p_map);
        }
        Ok(all)
    };
    let (first, second) = (run()?, run()?);
    if first != second {
        return Err(violation(
            CHECK,
            "the whole stream twice",
            "two fresh maps disagree: not deterministic",
        ));
    }
    Ok(())
}

/// Object stage: over 40 frames of a camera circling two objects (chairs, now and then
/// called a couch, and a detection without geometry), on every pose of the battery, the stage
/// keeps the number and order of the detections, changes nothing but `object` and `p`, keeps
/// `p ∈ [0, 1]`, gives one detection of a frame at most one object id per object, and two
/// fresh stages give the same ids.
pub fn check_object_stage<B: ObjectStage>(make: impl Fn() -> B) -> Result<(), Violation> {
    const CHECK: &str = "object stage";
    let label = |name| Category::from_name(name).unwrap_or_else(|_| unreachable_category());
    let (chair, couch, cup) = (label("chair"), label("couch"), label("cup"));
    let objects = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.5, 0.0, 0.5)];
    let k = intrinsics();
    let run = |base: &Isometry3<f64>, case: &str| -> Result<Vec<Vec<Option<u64>>>, Violation> {
        let mut stage = make();
        let mut ids = Vec::new();
        for i in 0..40u64 {
            let angle = i as f64 * 0.15;
            let eye = Point3::new(3.0 * angle.sin(), -1.4, -3.0 * angle.cos());
            let pose = Isometry3::from_parts(
                Translation3::from(base.translation.vector + eye.coords),
                base.rotation,
            );
            let frame = ArFrame::new(k, pose, gravity()).with_index(i);
            let view = UprightView::identity(&frame);
            let mut dets: Vec<FusedDetection> = objects
                .iter()
                .enumerate()
                .map(|(j, o)| {
                    let loc = o + base.translation.vector;
                    let p = 0.3 + 0.1 * ((i + j as u64) % 6) as f64;
                    FusedDetection {
                        bbox: BBox {
                            x0: 100.0 + 200.0 * j as f64,
                            y0: 150.0,
                            x1: 220.0 + 200.0 * j as f64,
                            y1: 330.0,
                        },
                        label: if (i + j as u64) % 5 == 0 {
                            couch
                        } else {
                            chair
                        },
                        p,
                        p_l: p,
                        p_scale: 1.0,
                        p_map: 1.0,
                        geometry: Some(Geometry {
                            loc,
                            distance_m: (loc - pose.translation.vector).coords.norm(),
                            size_m: [0.5, 0.9],
                            n_points: 12,
                        }),
                        object: None,
                    }
                })
                .chain(std::iter::once(FusedDetection {
                    bbox: BBox {
                        x0: 0.0,
                        y0: 0.0,
                        x1: 20.0,
                        y1: 20.0,
                    },
                    label: cup,
                    p: 0.5,
                    p_l: 0.5,
                    p_scale: 1.0,
                    p_map: 1.0,
                    geometry: None,
                    object: None,
                }))
                .collect();
            let before = dets.clone();
            let case = format!("{case}, frame {i}");
            stage
                .associate(&ObjectContext::new(&frame, &view), &mut dets)
                .map_err(|e| violation(CHECK, &case, format!("failed: {e}")))?;
            if dets.len() != before.len() {
                return Err(violation(CHECK, &case, "changed the number of detections"));
            }
            for (a, b) in before.iter().zip(&dets) {
                if !(0.0..=1.0).contains(&b.p) {
                    return Err(violation(CHECK, &case, format!("p {} outside [0, 1]", b.p)));
                }
                let untouched = FusedDetection {
                    object: None,
                    p: a.p,
                    ..*b
                };
                if untouched != *a {
                    return Err(violation(
                        CHECK,
                        &case,
                        "changed a field other than object and p",
                    ));
                }
            }
            let frame_ids: Vec<Option<u64>> = dets.iter().map(|d| d.object.map(|o| o.0)).collect();
            let mut seen: Vec<u64> = frame_ids.iter().flatten().copied().collect();
            seen.sort_unstable();
            if seen.windows(2).any(|w| w[0] == w[1]) {
                return Err(violation(CHECK, &case, "one object id on two detections"));
            }
            ids.push(frame_ids);
        }
        Ok(ids)
    };
    for (case, pose) in poses() {
        let first = run(&pose, case)?;
        if run(&pose, case)? != first {
            return Err(violation(
                CHECK,
                case,
                "two fresh stages disagree: not deterministic",
            ));
        }
    }
    Ok(())
}

/// Fuser: on a grid of factors in `[0, 1]³`, the final probability is finite and in `[0, 1]`.
pub fn check_fuser<F: Fuser>(fuser: &F) -> Result<(), Violation> {
    const CHECK: &str = "fuser";
    let grid = [0.0, 0.01, 0.3, 0.5, 0.7, 0.99, 1.0];
    let detection = Detection {
        bbox: BBox {
            x0: 10.0,
            y0: 10.0,
            x1: 60.0,
            y1: 90.0,
        },
        label: unreachable_category(),
        p_l: 0.5,
    };
    for &p_l in &grid {
        for &p_scale in &grid {
            for &p_map in &grid {
                let d = Detection { p_l, ..detection };
                let p = fuser.fuse(&d, &Factors::new(p_l, p_scale, p_map));
                if !(0.0..=1.0).contains(&p) {
                    let case = format!("p_l {p_l}, p_scale {p_scale}, p_map {p_map}");
                    return Err(violation(CHECK, &case, format!("p = {p} outside [0, 1]")));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_fuse::{MapBoostFuser, PaperFuser, WeightedFuser};
    use ardet_map::{MapConfig, OnlineSemanticMap};
    use ardet_orient::{Canvas, GravityOrientation, OrientConfig};
    use ardet_scale::{PaperScaleFilter, ScaleDb};

    #[test]
    fn the_papers_stages_and_the_no_ops_conform() {
        for canvas in [Canvas::Expand, Canvas::Crop, Canvas::Snap90] {
            check_orientation(|| {
                GravityOrientation::new(OrientConfig {
                    canvas,
                    ..OrientConfig::default()
                })
            })
            .unwrap();
        }
        check_orientation(|| ()).unwrap();
        check_scale_filter(PaperScaleFilter::default).unwrap();
        check_scale_filter(|| ()).unwrap();
        let map = || {
            OnlineSemanticMap::new(MapConfig::with_scales(ScaleDb::shipped().table().clone()))
                .unwrap()
        };
        check_semantic_map(map).unwrap();
        check_semantic_map(|| ()).unwrap();
        check_fuser(&PaperFuser).unwrap();
        check_fuser(&WeightedFuser::new(0.5, 2.0).unwrap()).unwrap();
        check_fuser(&MapBoostFuser::new(0.5).unwrap()).unwrap();
        check_fuser(&()).unwrap();
        let objects = || {
            ardet_objects::ObjectTracker::new(ardet_objects::ObjectConfig::with_scales(
                ScaleDb::shipped().table().clone(),
            ))
            .unwrap()
        };
        check_object_stage(objects).unwrap();
        check_object_stage(|| ()).unwrap();
    }

    /// Claims to rotate the image but returns the original camera: caught by the geometry.
    struct LyingOrientation;
    impl Orientation for LyingOrientation {
        fn upright(&mut self, frame: &ArFrame<'_>) -> ardet_core::Result<UprightView> {
            Ok(UprightView {
                roll_rad: 0.3,
                ..UprightView::identity(frame)
            })
        }
    }

    /// Forgets the last detection.
    struct DropsOne;
    impl ScaleFilter for DropsOne {
        fn assess(
            &mut self,
            _: &ScaleContext<'_, '_>,
            d: &[Detection],
            out: &mut Vec<ScaleAssessment>,
        ) -> ardet_core::Result<()> {
            out.extend(d.iter().skip(1).map(|_| ScaleAssessment::KEEP));
            Ok(())
        }
    }

    /// Answers from a global counter: not deterministic across instances.
    struct Drifting(std::sync::Arc<std::sync::atomic::AtomicU64>);
    impl SemanticMap for Drifting {
        fn observe(
            &mut self,
            _: &MapContext,
            o: &[MapObservation],
            p: &mut Vec<f64>,
        ) -> ardet_core::Result<()> {
            let n = self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            p.extend(o.iter().map(|_| if n < 40 { 0.6 } else { 0.7 }));
            Ok(())
        }
    }

    /// Boosts beyond 1.
    struct Overshoot;
    impl Fuser for Overshoot {
        fn fuse(&self, _: &Detection, f: &Factors) -> f64 {
            f.p_l * 1.5
        }
    }

    /// Re-scores beyond 1.
    struct Inflates;
    impl ObjectStage for Inflates {
        fn associate(
            &mut self,
            _: &ObjectContext<'_, '_>,
            d: &mut [FusedDetection],
        ) -> ardet_core::Result<()> {
            d.iter_mut().for_each(|d| d.p *= 3.0);
            Ok(())
        }
    }

    #[test]
    fn broken_stages_are_caught_with_the_case() {
        let e = check_object_stage(|| Inflates).unwrap_err();
        assert!(e.what.contains("outside [0, 1]"), "{e}");
        let e = check_orientation(|| LyingOrientation).unwrap_err();
        assert_eq!(e.check, "orientation");
        let e = check_scale_filter(|| DropsOne).unwrap_err();
        assert!(e.what.contains("assessments for"), "{e}");
        let counter = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let e = check_semantic_map(|| Drifting(counter.clone())).unwrap_err();
        assert!(e.what.contains("deterministic"), "{e}");
        let e = check_fuser(&Overshoot).unwrap_err();
        assert!(e.to_string().starts_with("fuser, case p_l"), "{e}");
    }
}
