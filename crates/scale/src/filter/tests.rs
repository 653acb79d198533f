use super::*;
use ardet_core::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use ardet_core::{ArFrame, Category, Gravity};

/// fx = 500, fy = 400, principal point (320, 240), 640x480.
fn k() -> Intrinsics {
    Intrinsics::new(500.0, 400.0, 320.0, 240.0, 640, 480).unwrap()
}

fn cat(name: &str) -> Category {
    Category::from_name(name).unwrap()
}

fn det(name: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Detection {
    Detection {
        bbox: BBox::new(x0, y0, x1, y1).unwrap(),
        label: cat(name),
        p_l: 0.7,
    }
}

/// A database with `cup` and `book` only.
fn db() -> ScaleDb {
    ScaleDb::from_toml_str(
        "[[category]]\nname = \"cup\"\nwidth = [0.1, 0.4]\nheight = [0.4, 1.0]\n\
         [[category]]\nname = \"book\"\nwidth = [0.1, 0.39]\nheight = [0.4, 1.0]\n",
        "test.toml",
    )
    .unwrap()
}

fn filter(config: ScaleFilterConfig) -> PaperScaleFilter {
    PaperScaleFilter::new(db(), config).unwrap()
}

/// Runs `f` on one frame whose camera is `world_from_camera`; `points_in_camera` are placed in
/// the world through that pose.
fn assess_posed(
    f: &mut PaperScaleFilter,
    world_from_camera: Isometry3<f64>,
    points_in_camera: &[Point3<f64>],
    dets: &[Detection],
) -> ardet_core::Result<Vec<ScaleAssessment>> {
    let points: Vec<Point3<f64>> = points_in_camera
        .iter()
        .map(|p| world_from_camera * p)
        .collect();
    let frame = ArFrame::new(k(), world_from_camera, Gravity::arcore_world()).with_points(&points);
    let upright = UprightView::identity(&frame);
    let mut out = Vec::new();
    f.assess(&ScaleContext::new(&frame, &upright), dets, &mut out)?;
    Ok(out)
}

fn assess(
    f: &mut PaperScaleFilter,
    points_in_camera: &[Point3<f64>],
    dets: &[Detection],
) -> Vec<ScaleAssessment> {
    assess_posed(f, Isometry3::identity(), points_in_camera, dets).unwrap()
}

/// Three points 2 m ahead projecting to u = 288.75, 320, 351.25 and v = 290 (dyadic values, so
/// every projection is exact).
fn three_points() -> [Point3<f64>; 3] {
    [
        Point3::new(-0.125, 0.25, 2.0),
        Point3::new(0.0, 0.25, 2.0),
        Point3::new(0.125, 0.25, 2.0),
    ]
}

#[test]
fn eq1_metric_size_hand_computed() {
    let b = BBox::new(10.0, 20.0, 110.0, 100.0).unwrap(); // 100 x 80 px
    assert_eq!(metric_size(&b, &k(), 2.0), [0.4, 0.4]);
    let [w, h] = metric_size(&b, &k(), 3.5);
    assert!((w - 0.7).abs() < 1e-15 && (h - 0.7).abs() < 1e-15);
    assert_eq!(metric_size(&b, &k(), 0.0), [0.0, 0.0]);
}

#[test]
fn eq2_boundaries_pass_and_outside_is_penalised() {
    let r = ScaleRange::new([0.25, 1.3], [0.35, 1.5]).unwrap();
    assert_eq!(p_scale(&r, [0.25, 0.35], 0.5), 1.0);
    assert_eq!(p_scale(&r, [1.3, 1.5], 0.5), 1.0);
    assert_eq!(p_scale(&r, [0.25, 1.5], 0.5), 1.0);
    assert_eq!(p_scale(&r, [0.8, 0.9], 0.5), 1.0);
    assert_eq!(p_scale(&r, [0.2499, 0.9], 0.5), 0.5);
    assert_eq!(p_scale(&r, [1.3001, 0.9], 0.5), 0.5);
    assert_eq!(p_scale(&r, [0.8, 0.3499], 0.5), 0.5);
    assert_eq!(p_scale(&r, [0.8, 1.5001], 0.3), 0.3);
    assert_eq!(p_scale(&r, [f64::NAN, 0.9], 0.5), 0.5);
}

#[test]
fn median_odd_even_and_degenerate_counts() {
    assert_eq!(median_in_place(&mut [5.0]), Some(5.0));
    assert_eq!(median_in_place(&mut [9.0, -1.0]), Some(4.0));
    assert_eq!(median_in_place(&mut [3.0, -7.0, 1.0, 2.0, 10.0]), Some(2.0));
    assert_eq!(
        median_in_place(&mut [3.0, -7.0, 1.0, 2.0, 10.0, 2.5]),
        Some(2.25)
    );
    assert_eq!(median_in_place(&mut [1.0, 1.0, 1.0, 4.0]), Some(1.0));
    assert_eq!(median_in_place(&mut []), None);

    let pts = [
        Point3::new(0.0, 10.0, -1.0),
        Point3::new(4.0, 20.0, -3.0),
        Point3::new(2.0, 30.0, -2.0),
        Point3::new(6.0, 40.0, -4.0),
    ];
    // Component-wise: x (2+4)/2, y (20+30)/2, z (-3-2)/2.
    assert_eq!(median_point(&pts), Some(Point3::new(3.0, 25.0, -2.5)));
    assert_eq!(median_point(&pts[..3]), Some(Point3::new(2.0, 20.0, -2.0)));
    assert_eq!(median_point(&[]), None);
}

#[test]
fn filter_hand_computed_even_count_with_border_point() {
    // Camera frame: p1 (320, 240), p2 (351.25, 240), p3 (320, 250), p4 (288.75, 260) on the
    // bottom border, p5 (445, 240) outside the box.
    let points = [
        Point3::new(0.0, 0.0, 2.0),
        Point3::new(0.125, 0.0, 2.0),
        Point3::new(0.0, 0.1, 4.0),
        Point3::new(-0.125, 0.1, 2.0),
        Point3::new(0.5, 0.0, 2.0),
    ];
    let d = det("cup", 280.0, 230.0, 360.0, 260.0); // 80 x 30 px
    let out = assess(&mut filter(ScaleFilterConfig::default()), &points, &[d]);
    let g = out[0].geometry.unwrap();
    assert_eq!(g.n_points, 4);
    // x: {0, 0.125, 0, -0.125} -> 0; y: {0, 0, 0.1, 0.1} -> 0.05; z: {2, 2, 4, 2} -> 2.
    assert_eq!(g.loc, Point3::new(0.0, 0.05, 2.0));
    let dist = (0.05f64 * 0.05 + 4.0).sqrt();
    assert!((g.distance_m - dist).abs() < 1e-15);
    // Eq. 1: D_w = 80/500·d, D_h = 30/400·d.
    assert!((g.size_m[0] - 0.16 * dist).abs() < 1e-15);
    assert!((g.size_m[1] - 0.075 * dist).abs() < 1e-15);
    // cup height range [0.4, 1.0]: 0.15 m is too short.
    assert_eq!(out[0].p_scale, 0.5);
}

#[test]
fn exactly_on_the_range_boundary_passes() {
    // Points 2 m ahead on the optical axis' level: the median is (0, 0, 2), d = 2 exactly.
    let points = three_points().map(|p| Point3::new(p.x, 0.0, p.z));
    // 100 x 160 px at d = 2: D_w = 0.4, D_h = 0.8 (exact in binary).
    let cup = det("cup", 270.0, 160.0, 370.0, 320.0);
    // book's width range ends at 0.39: the same box is penalised.
    let book = det("book", 270.0, 160.0, 370.0, 320.0);
    let out = assess(
        &mut filter(ScaleFilterConfig::default()),
        &points,
        &[cup, book],
    );
    let g = out[0].geometry.unwrap();
    assert_eq!(g.distance_m, 2.0);
    assert_eq!(g.size_m, [0.4, 0.8]);
    assert_eq!(out[0].p_scale, 1.0);
    assert_eq!(out[1].p_scale, 0.5);

    // Width exactly at the minimum too: 25 px at d = 2 is 0.1 m, height 80 px is 0.4 m.
    let small = det("cup", 300.0, 200.0, 325.0, 280.0);
    let out = assess(
        &mut filter(ScaleFilterConfig {
            min_points: 1,
            ..Default::default()
        }),
        &points,
        &[small],
    );
    assert_eq!(out[0].geometry.unwrap().size_m, [0.1, 0.4]);
    assert_eq!(out[0].p_scale, 1.0);
}

#[test]
fn points_behind_or_too_close_are_ignored() {
    let mut points = vec![Point3::new(0.0, 0.25, 2.0), Point3::new(0.125, 0.25, 2.0)];
    // These would project into the box if they were not culled.
    points.push(Point3::new(0.125, 0.25, -2.0)); // behind: would land at (288.75, 190)
    points.push(Point3::new(0.0, 0.0, 0.05)); // z = z_min exactly: dropped
    points.push(Point3::new(0.0, 0.0, -0.0)); // z = 0
    points.push(Point3::new(0.0, 0.0, -1e-9));
    let d = det("cup", 200.0, 100.0, 440.0, 380.0);
    let mut f = filter(ScaleFilterConfig::default());
    let out = assess(&mut f, &points, &[d]);
    assert_eq!(out[0], ScaleAssessment::KEEP);

    // Just beyond z_min counts: three points now.
    points.push(Point3::new(0.0, 0.0, 0.0501));
    let out = assess(&mut f, &points, &[d]);
    assert_eq!(out[0].geometry.unwrap().n_points, 3);
}

#[test]
fn points_on_every_border_are_included() {
    // u = 288.75, 320, 351.25 at v = 290; the box's left and right edges pass through the
    // outer two, its top and bottom through v = 290.
    let d = det("cup", 288.75, 290.0, 351.25, 290.0);
    let out = assess(
        &mut filter(ScaleFilterConfig::default()),
        &three_points(),
        &[d],
    );
    assert_eq!(out[0].geometry.unwrap().n_points, 3);
    // Shift the box's left edge a hair to the right: the left point leaves it.
    let d = det("cup", 288.75 + 1e-9, 290.0, 351.25, 290.0);
    let out = assess(
        &mut filter(ScaleFilterConfig::default()),
        &three_points(),
        &[d],
    );
    assert_eq!(out[0], ScaleAssessment::KEEP);
}

#[test]
fn under_min_points_there_is_no_geometry_and_no_penalty() {
    let points = &three_points()[..2];
    // A box ten times too tall for a cup: still p_scale = 1 without geometry.
    let d = det("cup", 0.0, 0.0, 640.0, 480.0);
    let out = assess(&mut filter(ScaleFilterConfig::default()), points, &[d]);
    assert_eq!(out[0], ScaleAssessment::KEEP);
    let two = ScaleFilterConfig {
        min_points: 2,
        ..Default::default()
    };
    let out = assess(&mut filter(two), points, &[d]);
    assert_eq!(out[0].geometry.unwrap().n_points, 2);
    assert_eq!(out[0].p_scale, 0.5);
    // min_points = 0 still needs one point.
    let zero = ScaleFilterConfig {
        min_points: 0,
        ..Default::default()
    };
    let out = assess(&mut filter(zero), &[], &[d]);
    assert_eq!(out[0], ScaleAssessment::KEEP);
    // spec §5.2: the no-geometry p_scale is configurable.
    let doubt = ScaleFilterConfig {
        no_geometry_p_scale: 0.8,
        ..Default::default()
    };
    let out = assess(&mut filter(doubt), points, &[d]);
    assert_eq!((out[0].p_scale, out[0].geometry), (0.8, None));
    let bad = ScaleFilterConfig {
        no_geometry_p_scale: 1.2,
        ..Default::default()
    };
    assert!(bad.validate().is_err());
}

#[test]
fn empty_point_cloud_and_empty_detections() {
    let mut f = filter(ScaleFilterConfig::default());
    let dets = [
        det("cup", 0.0, 0.0, 640.0, 480.0),
        det("book", 10.0, 10.0, 20.0, 20.0),
    ];
    let out = assess(&mut f, &[], &dets);
    assert_eq!(out, vec![ScaleAssessment::KEEP; 2]);
    assert!(assess(&mut f, &three_points(), &[]).is_empty());
}

#[test]
fn a_box_outside_the_image_selects_nothing() {
    let d = det("cup", 700.0, 500.0, 900.0, 700.0);
    let out = assess(
        &mut filter(ScaleFilterConfig::default()),
        &three_points(),
        &[d],
    );
    assert_eq!(out[0], ScaleAssessment::KEEP);
    let d = det("cup", -300.0, -200.0, -10.0, -5.0);
    let out = assess(
        &mut filter(ScaleFilterConfig::default()),
        &three_points(),
        &[d],
    );
    assert_eq!(out[0], ScaleAssessment::KEEP);
}

#[test]
fn without_penalty_geometry_is_still_measured_and_the_db_not_consulted() {
    let off = ScaleFilterConfig {
        apply_penalty: false,
        ..Default::default()
    };
    // `chair` is not in the test database.
    let d = det("chair", 0.0, 0.0, 640.0, 480.0);
    let out = assess(&mut filter(off), &three_points(), &[d]);
    assert_eq!(out[0].p_scale, 1.0);
    let g = out[0].geometry.unwrap();
    assert_eq!(g.loc, Point3::new(0.0, 0.25, 2.0));
    assert_eq!(g.n_points, 3);
}

#[test]
fn missing_category_is_a_scale_filter_error_naming_it() {
    let mut f = filter(ScaleFilterConfig::default());
    let dets = [
        det("cup", 0.0, 0.0, 10.0, 10.0),
        det("chair", 0.0, 0.0, 10.0, 10.0),
    ];
    let points: [Point3<f64>; 0] = [];
    let frame =
        ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_points(&points);
    let upright = UprightView::identity(&frame);
    let mut out = Vec::new();
    let err = f
        .assess(&ScaleContext::new(&frame, &upright), &dets, &mut out)
        .unwrap_err();
    assert!(out.is_empty(), "an error leaves `out` untouched");
    match &err {
        Error::Stage { stage, source } => {
            assert_eq!(*stage, StageKind::ScaleFilter);
            let inner = source.downcast_ref::<ScaleError>().unwrap();
            assert!(
                matches!(inner, ScaleError::NotInDatabase { category, .. } if *category == cat("chair"))
            );
        }
        other => panic!("expected a stage error, got {other}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("\"chair\"") && msg.contains("test.toml"),
        "{msg}"
    );
}

#[test]
fn non_finite_points_never_reach_the_geometry() {
    let mut points = three_points().to_vec();
    points.push(Point3::new(f64::NAN, 0.25, 2.0));
    points.push(Point3::new(0.0, f64::INFINITY, 2.0));
    points.push(Point3::new(0.0, 0.25, f64::INFINITY));
    points.push(Point3::new(0.0, 0.25, f64::NAN));
    let d = det("cup", 0.0, 0.0, 640.0, 480.0);
    let out = assess(&mut filter(ScaleFilterConfig::default()), &points, &[d]);
    let g = out[0].geometry.unwrap();
    assert_eq!(g.n_points, 3);
    assert_eq!(g.loc, Point3::new(0.0, 0.25, 2.0));
}

#[test]
fn loc_is_in_the_world_and_follows_the_camera_pose() {
    let pose = Isometry3::from_parts(
        Translation3::new(1.0, -2.0, 3.0),
        UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1),
    );
    let d = det("cup", 270.0, 160.0, 370.0, 320.0);
    let points = three_points().map(|p| Point3::new(p.x, 0.0, p.z));
    let out = assess_posed(
        &mut filter(ScaleFilterConfig::default()),
        pose,
        &points,
        &[d],
    )
    .unwrap();
    let g = out[0].geometry.unwrap();
    let expected = pose * Point3::new(0.0, 0.0, 2.0);
    assert!(
        (g.loc - expected).norm() < 1e-12,
        "{:?} vs {expected:?}",
        g.loc
    );
    let centre = Point3::from(pose.translation.vector);
    assert!(((g.loc - centre).norm() - 2.0).abs() < 1e-12);
    assert!((g.distance_m - 2.0).abs() < 1e-12);
    assert!((g.size_m[0] - 0.4).abs() < 1e-12 && (g.size_m[1] - 0.8).abs() < 1e-12);
    assert_eq!(out[0].p_scale, 1.0);
}

#[test]
fn boxes_live_in_the_virtual_camera() {
    // The upright camera is the original rolled by 90° about its optical axis, with K' the
    // swapped-size canvas: points are projected through `ctx.upright`, not the original pose.
    let points = [
        Point3::new(0.0, 0.0, 2.0),
        Point3::new(0.25, 0.0, 2.0),
        Point3::new(0.5, 0.0, 2.0),
    ];
    let frame =
        ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_points(&points);
    let roll = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let k_up = Intrinsics::new(400.0, 500.0, 240.0, 320.0, 480, 640).unwrap();
    let upright = UprightView {
        roll_rad: std::f64::consts::FRAC_PI_2,
        intrinsics: k_up,
        world_from_virtual: Isometry3::from_parts(Translation3::identity(), roll),
        ..UprightView::identity(&frame)
    };
    // In the virtual camera the points lie along -y: u = 240, v = 320, 257.5, 195.
    let d = det("cup", 230.0, 190.0, 250.0, 330.0);
    let mut out = Vec::new();
    let mut f = filter(ScaleFilterConfig::default());
    f.assess(&ScaleContext::new(&frame, &upright), &[d], &mut out)
        .unwrap();
    let g = out[0].geometry.unwrap();
    assert_eq!(g.n_points, 3);
    assert!(
        (g.loc - Point3::new(0.25, 0.0, 2.0)).norm() < 1e-12,
        "{:?}",
        g.loc
    );
    // Eq. 1 uses f'x = 400 for the 20 px width and f'y = 500 for the 140 px height.
    let dist = (0.25f64 * 0.25 + 4.0).sqrt();
    assert!((g.distance_m - dist).abs() < 1e-12);
    assert!((g.size_m[0] - 20.0 / 400.0 * dist).abs() < 1e-12);
    assert!((g.size_m[1] - 140.0 / 500.0 * dist).abs() < 1e-12);
}

#[test]
fn invalid_configs_are_rejected() {
    for (config, field) in [
        (
            ScaleFilterConfig {
                penalty: 1.5,
                ..Default::default()
            },
            "penalty",
        ),
        (
            ScaleFilterConfig {
                penalty: -0.1,
                ..Default::default()
            },
            "penalty",
        ),
        (
            ScaleFilterConfig {
                penalty: f64::NAN,
                ..Default::default()
            },
            "penalty",
        ),
        (
            ScaleFilterConfig {
                z_min_m: -0.1,
                ..Default::default()
            },
            "z_min_m",
        ),
        (
            ScaleFilterConfig {
                z_min_m: f64::INFINITY,
                ..Default::default()
            },
            "z_min_m",
        ),
    ] {
        let err = PaperScaleFilter::new(db(), config).unwrap_err();
        assert!(
            matches!(err, ScaleError::InvalidConfig { field: f, .. } if f == field),
            "{err}"
        );
    }
    assert!(
        PaperScaleFilter::new(
            db(),
            ScaleFilterConfig {
                penalty: 0.0,
                z_min_m: 0.0,
                ..Default::default()
            }
        )
        .is_ok()
    );
}

#[test]
fn buffers_are_reused_across_frames() {
    let mut f = filter(ScaleFilterConfig::default());
    let points: Vec<Point3<f64>> = (0..500)
        .map(|i| {
            Point3::new(
                0.001 * i as f64 - 0.25,
                0.0005 * i as f64,
                1.0 + 0.01 * i as f64,
            )
        })
        .collect();
    let dets = [
        det("cup", 0.0, 0.0, 640.0, 480.0),
        det("cup", 300.0, 200.0, 400.0, 300.0),
    ];
    let first = assess(&mut f, &points, &dets);
    let state = |f: &PaperScaleFilter| {
        (
            f.points.capacity(),
            f.points.buffer_ptr(),
            f.selected[0].capacity(),
            f.selected[2].as_ptr(),
        )
    };
    let warm = state(&f);
    for _ in 0..3 {
        assert_eq!(assess(&mut f, &points, &dets), first);
        assert_eq!(state(&f), warm);
    }
    // Fewer points later: still the same buffers.
    assess(&mut f, &points[..100], &dets);
    assert_eq!(state(&f), warm);
}

#[test]
fn default_filter_uses_the_shipped_database() {
    let f = PaperScaleFilter::default();
    assert_eq!(f.db().origin(), crate::SHIPPED_ORIGIN);
    assert_eq!(f.config(), &ScaleFilterConfig::default());
    assert!(format!("{f:?}").contains("shipped"));
}

#[cfg(feature = "serde")]
#[test]
fn config_deserializes_with_defaults_and_rejects_unknown_fields() {
    let c: ScaleFilterConfig = toml::from_str("penalty = 0.4\napply_penalty = false\n").unwrap();
    assert_eq!(
        c,
        ScaleFilterConfig {
            penalty: 0.4,
            apply_penalty: false,
            ..Default::default()
        }
    );
    assert!(toml::from_str::<ScaleFilterConfig>("penalti = 0.4\n").is_err());
}

/// Values drawn from a few, so that duplicates (and both zeros) are common, or from a range.
fn median_inputs() -> impl proptest::strategy::Strategy<Value = Vec<f64>> {
    use proptest::prelude::*;
    let few = prop::sample::select(vec![-2.5, -1.0, -0.0, 0.0, 0.25, 1.0, 3.0, 1e300, -1e-300]);
    let any = -1e3..1e3f64;
    prop_oneof![
        prop::collection::vec(few.clone(), 0..200),
        prop::collection::vec(any.clone(), 0..400),
        prop::collection::vec(prop_oneof![few.boxed(), any.boxed()], 0..300),
    ]
}

proptest::proptest! {
    /// The filter's median (integer keys, out-of-place quickselect) is `median_in_place`'s bit
    /// for bit, for every count (short and long ranges, odd and even), with many duplicates
    /// and both zeros; the buffers are reused as the filter does.
    #[test]
    fn median_by_keys_is_median_in_place_bit_for_bit(values in median_inputs()) {
        let (mut keys, mut scratch) = (vec![7i64; 3], Vec::new());
        let got = median_by_keys(&values, &mut keys, &mut scratch);
        let want = median_in_place(&mut values.clone());
        proptest::prop_assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits));
    }

    /// `select_key_pair` gives the k-th and (k − 1)-th keys of a sort, for every k.
    #[test]
    fn select_key_pair_matches_a_sort(
        keys in proptest::collection::vec(-50i64..50, 1..150),
        k_frac in 0.0..1.0f64,
    ) {
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        let k = ((keys.len() as f64 * k_frac) as usize).min(keys.len() - 1);
        let mut scratch = vec![0; keys.len()];
        let (kth, below) = select_key_pair(&mut keys.clone(), &mut scratch, k, true);
        proptest::prop_assert_eq!(kth, sorted[k]);
        proptest::prop_assert_eq!(below, sorted[k.saturating_sub(1)]);
        let (kth, same) = select_key_pair(&mut keys.clone(), &mut scratch, k, false);
        proptest::prop_assert_eq!((kth, same), (sorted[k], sorted[k]));
    }
}

#[test]
fn total_keys_order_like_total_cmp_and_round_trip() {
    let values = [
        f64::NEG_INFINITY,
        -1e300,
        -1.0,
        -1e-310,
        -0.0,
        0.0,
        1e-310,
        1.0,
        1e300,
        f64::INFINITY,
    ];
    for a in values {
        assert_eq!(from_total_key(total_key(a)).to_bits(), a.to_bits());
        for b in values {
            assert_eq!(
                total_key(a).cmp(&total_key(b)),
                a.total_cmp(&b),
                "{a} vs {b}"
            );
        }
    }
}

#[test]
fn partition_into_splits_around_the_pivot_in_order() {
    let keys = [5i64, 1, 9, 3, 5, 7, 2];
    let mut dst = [0i64; 7];
    let lower = partition_into(keys.iter().copied(), &mut dst, 5);
    assert_eq!(lower, 3);
    // `< 5` in order at the front; `≥ 5` from the back, last seen first.
    assert_eq!(dst, [1, 3, 2, 7, 5, 9, 5]);
    let mut none = [0i64; 0];
    assert_eq!(partition_into(std::iter::empty(), &mut none, 0), 0);
}

/// The AVX2 build of the per-box work gives exactly the portable build's results.
#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_and_portable_paths_agree_bit_for_bit() {
    if !std::arch::is_x86_feature_detected!("avx2") {
        // Nothing to compare on this CPU: the portable path is the only one `assess` takes,
        // and every other test covers it.
        return;
    }
    let points: Vec<Point3<f64>> = (0..700)
        .map(|i| {
            let t = i as f64;
            Point3::new(
                (t * 0.37).sin() * 1.5,
                (t * 0.11).cos(),
                0.5 + (t * 0.07) % 5.0,
            )
        })
        .collect();
    let dets = [
        det("cup", 0.0, 0.0, 640.0, 480.0),
        det("book", 100.0, 50.0, 300.0, 400.0),
        det("cup", 310.0, 200.0, 330.0, 230.0),
        det("book", 500.0, 10.0, 639.0, 200.0),
    ];
    let mut f = filter(ScaleFilterConfig::default());
    let frame =
        ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_points(&points);
    let upright = UprightView::identity(&frame);
    let mut portable = Vec::new();
    f.assess(&ScaleContext::new(&frame, &upright), &dets, &mut portable)
        .unwrap();
    portable.clear();
    let geometry = FrameGeometry::new(&frame, &upright, f.config()).unwrap();
    f.measure_all(&dets, &geometry, &mut portable).unwrap();
    let mut wide = Vec::new();
    // SAFETY: AVX2 is detected above.
    unsafe { f.measure_all_avx2(&dets, &geometry, &mut wide) }.unwrap();
    assert_eq!(format!("{portable:?}"), format!("{wide:?}"));
    let measured = portable.iter().filter(|a| a.geometry.is_some()).count();
    assert!(measured >= 3, "only {measured} boxes measured");
}

/// A 160x120 depth image at ¼ of the colour camera `k()` (fx 500, fy 400, 640x480).
fn k_depth() -> Intrinsics {
    Intrinsics::new(125.0, 100.0, 80.0, 60.0, 160, 120).unwrap()
}

fn depth_config() -> ScaleFilterConfig {
    ScaleFilterConfig {
        geometry: GeometrySource::Depth,
        apply_penalty: false,
        ..ScaleFilterConfig::default()
    }
}

fn assess_depth(
    f: &mut PaperScaleFilter,
    depth: &[f32],
    dets: &[Detection],
) -> ardet_core::Result<Vec<ScaleAssessment>> {
    let view = DepthView::new(depth, k_depth()).unwrap();
    let frame = ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_depth(view);
    let upright = UprightView::identity(&frame);
    let mut out = Vec::new();
    f.assess(&ScaleContext::new(&frame, &upright), dets, &mut out)?;
    Ok(out)
}

#[test]
fn depth_source_on_a_plane_hand_computed() {
    // A wall 2 m ahead everywhere. Box [200, 160, 440, 320]: central region [260, 200, 380,
    // 280] = depth pixels [65, 50, 95, 70], whose centres i + 0.5 lie inside for i = 65..=94
    // (30 columns) and 50..=69 (20 rows): 600 pixels.
    let depth = vec![2.0f32; 160 * 120];
    let mut f = filter(depth_config());
    let out = assess_depth(&mut f, &depth, &[det("cup", 200.0, 160.0, 440.0, 320.0)]).unwrap();
    let g = out[0].geometry.expect("depth inside the box");
    assert_eq!(g.n_points, 600);
    // loc on the ray through the box centre (320, 240) = the principal point: (0, 0, 2).
    assert_eq!(g.loc, Point3::new(0.0, 0.0, 2.0));
    assert_eq!(g.distance_m, 2.0);
    // Eq. 1: 240/500 · 2 = 0.96, 160/400 · 2 = 0.8.
    assert_eq!(g.size_m, [0.96, 0.8]);
    assert_eq!(out[0].p_scale, 1.0);
}

#[test]
fn depth_source_picks_the_object_not_the_background() {
    // An object at 1.5 m filling 40 % of the box (its central part and a bit more), the
    // background at 4 m in the rest: a median over the whole box would read 4 m.
    let mut depth = vec![4.0f32; 160 * 120];
    // Box in depth pixels [40, 30, 120, 90]; object pixels [56, 42, 104, 78] (48x36 of 80x60).
    for y in 42..78 {
        for x in 56..104 {
            depth[y * 160 + x] = 1.5;
        }
    }
    let mut f = filter(depth_config());
    let out = assess_depth(&mut f, &depth, &[det("cup", 160.0, 120.0, 480.0, 360.0)]).unwrap();
    let g = out[0].geometry.unwrap();
    assert_eq!(g.distance_m, 1.5);
    let whole: Vec<f64> = (30..90)
        .flat_map(|y| (40..120).map(move |x| (x, y)))
        .map(|(x, y)| depth[y * 160 + x] as f64)
        .collect();
    assert_eq!(median_in_place(&mut whole.clone()), Some(4.0));
}

#[test]
fn depth_source_holes_small_boxes_and_missing_depth() {
    let mut depth = vec![0.0f32; 160 * 120];
    // Only two valid pixels near the centre, NaN and negative elsewhere in a small box.
    depth[60 * 160 + 80] = 2.0;
    depth[60 * 160 + 81] = 2.0;
    depth[61 * 160 + 80] = f32::NAN;
    depth[61 * 160 + 81] = -1.0;
    let mut f = filter(depth_config());
    let dets = [
        // Covers depth pixels 78..84 x 58..64: two valid values, under min_points = 3.
        det("cup", 312.0, 232.0, 336.0, 256.0),
        // Entirely outside the image.
        det("cup", 700.0, 500.0, 800.0, 600.0),
    ];
    let out = assess_depth(&mut f, &depth, &dets).unwrap();
    assert!(out.iter().all(|a| a.geometry.is_none()), "{out:?}");
    // With three valid pixels the small box gets geometry from the whole box (its central
    // region holds fewer than three).
    depth[62 * 160 + 82] = 3.0;
    let out = assess_depth(&mut f, &depth, &dets[..1]).unwrap();
    let g = out[0].geometry.unwrap();
    // Median depth 2 (of 2, 2, 3), on the ray through the box centre (324, 244).
    assert_eq!((g.n_points, g.loc.z), (3, 2.0));
    assert_eq!(g.loc.x, 4.0 / 500.0 * 2.0);
    // A frame without depth is an error naming the frame, not a silent fall-back to points.
    let frame = ArFrame::new(k(), Isometry3::identity(), Gravity::arcore_world()).with_index(9);
    let upright = UprightView::identity(&frame);
    let err = f
        .assess(&ScaleContext::new(&frame, &upright), &dets, &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(err.contains("frame 9 has no depth image"), "{err}");
}

#[test]
fn the_paper_estimator_is_the_default_and_unchanged() {
    // The default configuration measures exactly Eq. 1 with d = ‖median‖ (bit for bit).
    let points = three_points();
    let mut f = filter(ScaleFilterConfig::default());
    let out = assess(&mut f, &points, &[det("cup", 280.0, 280.0, 360.0, 300.0)]);
    let g = out[0].geometry.unwrap();
    let median = median_point(&points).unwrap();
    let bbox = BBox::new(280.0, 280.0, 360.0, 300.0).unwrap();
    assert_eq!(g.distance_m, median.coords.norm());
    assert_eq!(g.size_m, metric_size(&bbox, &k(), median.coords.norm()));
    // The other estimators on the same box: depth uses z = 2 instead of ‖(0, 0.25, 2)‖.
    let mut f = filter(ScaleFilterConfig {
        size_estimator: SizeEstimator::Depth,
        ..ScaleFilterConfig::default()
    });
    let g = assess(&mut f, &points, &[det("cup", 280.0, 280.0, 360.0, 300.0)])[0]
        .geometry
        .unwrap();
    assert_eq!(g.size_m, metric_size(&bbox, &k(), 2.0));
}

#[test]
fn gravity_estimator_reads_gravity_from_the_frame() {
    // A board 0.5 m wide and 0.4 m tall, 2 m ahead of a level camera (gravity along +y of the
    // camera): the gravity-aware estimate equals Eq. 1 with d = z, and is exact.
    let points: Vec<Point3<f64>> = (0..9)
        .map(|i| Point3::new(-0.2 + 0.05 * i as f64, 0.0, 2.0))
        .collect();
    let mut f = filter(ScaleFilterConfig {
        size_estimator: SizeEstimator::Gravity,
        apply_penalty: false,
        ..ScaleFilterConfig::default()
    });
    let frame = ArFrame::new(
        k(),
        Isometry3::identity(),
        Gravity::InCamera(Vector3::new(0.0, 9.81, 0.0)),
    )
    .with_points(&points);
    let upright = UprightView::identity(&frame);
    let mut out = Vec::new();
    // 0.5 m at 2 m: 125 px wide; 0.4 m: 80 px tall (fy = 400).
    let dets = [det("cup", 257.5, 200.0, 382.5, 280.0)];
    f.assess(&ScaleContext::new(&frame, &upright), &dets, &mut out)
        .unwrap();
    let [w, h] = out[0].geometry.unwrap().size_m;
    assert!(
        (w - 0.5).abs() < 1e-12 && (h - 0.4).abs() < 1e-12,
        "{w} {h}"
    );
}
