use super::*;
use ardet_core::{BBox, Category};
use proptest::prelude::*;

fn det(p_l: f64) -> Detection {
    Detection {
        bbox: BBox::new(10.0, 20.0, 60.0, 100.0).unwrap(),
        label: Category::from_name("chair").unwrap(),
        p_l,
    }
}

fn fuse(f: &impl Fuser, p_l: f64, p_scale: f64, p_map: f64) -> f64 {
    f.fuse(&det(p_l), &Factors::new(p_l, p_scale, p_map))
}

#[test]
fn paper_fuser_hand_computed() {
    assert_eq!(fuse(&PaperFuser, 0.8, 1.0, 1.0), 0.8);
    assert_eq!(fuse(&PaperFuser, 0.8, 0.5, 1.0), 0.4);
    assert_eq!(fuse(&PaperFuser, 0.8, 1.0, 0.5), 0.4);
    assert_eq!(fuse(&PaperFuser, 0.8, 0.5, 0.5), 0.2);
    assert!(
        (fuse(&PaperFuser, 0.9, 0.5, 0.7310585786300049) - 0.9 * 0.5 * 0.7310585786300049).abs()
            < 1e-15
    );
    assert_eq!(fuse(&PaperFuser, 0.0, 0.5, 0.5), 0.0);
}

#[test]
fn out_of_range_factors_are_clamped_and_nan_is_zero() {
    assert_eq!(fuse(&PaperFuser, 0.9, 2.0, 1.0), 1.0);
    assert_eq!(fuse(&PaperFuser, 0.9, -1.0, 1.0), 0.0);
    assert_eq!(fuse(&PaperFuser, 0.9, f64::NAN, 1.0), 0.0);
    assert_eq!(fuse(&WeightedFuser::default(), f64::NAN, 1.0, 1.0), 0.0);
    assert_eq!(fuse(&MapBoostFuser::default(), 0.9, 1.0, f64::NAN), 0.9);
}

#[test]
fn weighted_fuser_hand_computed() {
    let w = WeightedFuser::new(0.5, 2.0).unwrap();
    // 0.8 · 0.25^0.5 · 0.5^2 = 0.8 · 0.5 · 0.25 = 0.1
    assert!((fuse(&w, 0.8, 0.25, 0.5) - 0.1).abs() < 1e-15);
    // a = 0 drops the scale factor, b = 0 the map factor (0^0 = 1).
    let no_scale = WeightedFuser::new(0.0, 1.0).unwrap();
    assert_eq!(fuse(&no_scale, 0.8, 0.0, 0.5), 0.4);
    let no_map = WeightedFuser::new(1.0, 0.0).unwrap();
    assert_eq!(fuse(&no_map, 0.8, 0.5, 0.6), 0.4);
    assert_eq!(fuse(&WeightedFuser::default(), 0.8, 0.5, 0.5), 0.2);
    assert_eq!((w.scale_exponent(), w.map_exponent()), (0.5, 2.0));
}

#[test]
fn weighted_fuser_rejects_bad_exponents() {
    for (a, b, field) in [
        (-1.0, 1.0, "WeightedFuser.scale_exponent"),
        (f64::NAN, 1.0, "WeightedFuser.scale_exponent"),
        (1.0, f64::INFINITY, "WeightedFuser.map_exponent"),
    ] {
        let err = WeightedFuser::new(a, b).unwrap_err();
        assert!(matches!(err, FuseError::InvalidParameter { field: f, .. } if f == field));
        assert!(err.to_string().contains(field), "{err}");
    }
}

#[test]
fn map_boost_fuser_hand_computed() {
    let b = MapBoostFuser::default();
    // No support (p_map = 0.5, also what the map gives without geometry): p = p_scale · p_l.
    assert_eq!(fuse(&b, 0.6, 1.0, 0.5), 0.6);
    assert_eq!(fuse(&b, 0.6, 0.5, 0.5), 0.3);
    // c = 2·0.75 − 1 = 0.5: 0.6 + 0.5 · 0.4 = 0.8, then the scale penalty halves it.
    assert!((fuse(&b, 0.6, 1.0, 0.75) - 0.8).abs() < 1e-15);
    assert!((fuse(&b, 0.6, 0.5, 0.75) - 0.4).abs() < 1e-15);
    // Gain 0.5: 0.6 + 0.5 · 0.5 · 0.4 = 0.7.
    let half = MapBoostFuser::new(0.5).unwrap();
    assert!((fuse(&half, 0.6, 1.0, 0.75) - 0.7).abs() < 1e-15);
    assert_eq!(half.gain(), 0.5);
    // Gain 0 ignores the map.
    assert_eq!(fuse(&MapBoostFuser::new(0.0).unwrap(), 0.6, 1.0, 0.99), 0.6);
    // A map value below 0.5 (another map's) is no evidence, never a discount.
    assert_eq!(fuse(&b, 0.6, 1.0, 0.2), 0.6);
}

#[test]
fn map_boost_fuser_rejects_bad_gain() {
    for g in [-0.1, 1.1, f64::NAN] {
        assert!(matches!(
            MapBoostFuser::new(g),
            Err(FuseError::InvalidParameter {
                field: "MapBoostFuser.gain",
                ..
            })
        ));
    }
}

fn factor() -> impl Strategy<Value = f64> {
    prop_oneof![0.5..=1.0f64, Just(0.5), Just(1.0)]
}

proptest! {
    #[test]
    fn paper_fuser_never_raises_p_l(p_l in 0.0..=1.0f64, p_scale in factor(), p_map in factor()) {
        let p = fuse(&PaperFuser, p_l, p_scale, p_map);
        prop_assert!(p <= p_l, "p = {} > p_l = {}", p, p_l);
        prop_assert!(p >= 0.25 * p_l - 1e-15);
        prop_assert!((0.0..=1.0).contains(&p));
        prop_assert_eq!(p, p_scale * p_map * p_l);
    }

    #[test]
    fn unit_exponents_are_the_paper(p_l in 0.0..=1.0f64, p_scale in 0.0..=1.0f64, p_map in 0.0..=1.0f64) {
        let paper = fuse(&PaperFuser, p_l, p_scale, p_map);
        let weighted = fuse(&WeightedFuser::default(), p_l, p_scale, p_map);
        prop_assert!((paper - weighted).abs() <= 1e-15);
    }

    #[test]
    fn map_boost_is_a_probability_and_never_below_scale_times_p_l(
        p_l in 0.0..=1.0f64, p_scale in factor(), p_map in 0.0..=1.0f64, gain in 0.0..=1.0f64,
    ) {
        let b = MapBoostFuser::new(gain).unwrap();
        let p = fuse(&b, p_l, p_scale, p_map);
        prop_assert!((0.0..=1.0).contains(&p));
        prop_assert!(p >= p_scale * p_l - 1e-15);
        // Monotone in the map's support.
        let more = fuse(&b, p_l, p_scale, (p_map + 0.1).min(1.0));
        prop_assert!(more >= p - 1e-15);
    }
}
