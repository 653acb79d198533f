//! The equations of paper §3.3 as spec §5.3 fixes them, one pure function each.
//!
//! Equation numbers are the paper's (Li et al., ISMAR 2020): Eq. 3 the scale index `s`, Eq. 4
//! `E_in`, Eq. 5 `w_v`, Eq. 6 `w_s`, Eq. 7 the superpoint score update `E_l^sp`, Eq. 8 `p_map`.
//! [`crate::OnlineSemanticMap`] calls exactly these functions, so they can be held against the
//! paper (and tested) one by one.

use nalgebra::Vector3;

/// The default `k_s` of Eq. 6: the paper normalises `s_diff` over the range `[0, 5]`.
pub const DEFAULT_K_S: f64 = 0.2;

/// The largest `f64` below 1: the ceiling of [`map_probability`].
pub const P_MAP_MAX: f64 = 1.0 - f64::EPSILON / 2.0;

/// Rounds half away from zero (`round(-0.5) = -1`, `round(2.5) = 3`), spec §5.3 step 1.
///
/// Values beyond `i32`'s range saturate; `log2` of a positive finite `f64` lies in
/// `[-1074, 1024]`, far inside it.
#[inline]
pub fn round_half_away(x: f64) -> i32 {
    // `f64::round` rounds half away from zero; `as` saturates.
    x.round() as i32
}

/// `s = round(log2 d)` (Eq. 3, round half away from zero): the integer scale of an observation
/// at distance `d` metres. `d < 1 m` gives negative scales (`d = 0.7 → −1`).
#[inline]
pub fn scale_index(distance_m: f64) -> i32 {
    round_half_away(distance_m.log2())
}

/// The angle between two directions, radians, as `atan2(|a × b|, a · b)`: accurate for nearly
/// parallel and nearly opposite vectors, where `acos(a · b)` loses half its digits.
#[inline]
pub fn angle_rad(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The view weight `w_v` of Eq. 5, from `v_diff` in degrees: 0 below 45°, `(v_diff − 45)/45`
/// from 45° to 90° inclusive, 1 above.
#[inline]
pub fn view_weight(v_diff_deg: f64) -> f64 {
    if v_diff_deg < 45.0 {
        0.0
    } else if v_diff_deg <= 90.0 {
        (v_diff_deg - 45.0) / 45.0
    } else {
        1.0
    }
}

/// The scale weight `w_s` of Eq. 6: `k_s · s_diff` if `s_diff < 1/k_s`, else 1. `s_diff = +∞`
/// (no superpoint in `S_in`) gives 1.
#[inline]
pub fn scale_weight(s_diff: f64, k_s: f64) -> f64 {
    if s_diff < 1.0 / k_s {
        k_s * s_diff
    } else {
        1.0
    }
}

/// The incoming score `E_in = (w_v + w_s)/2 · p_l` (Eq. 4).
#[inline]
pub fn incoming_score(w_v: f64, w_s: f64, p_l: f64) -> f64 {
    (w_v + w_s) / 2.0 * p_l
}

/// The increment of a superpoint's score `E_l^sp` (Eq. 7, spec §5.3 step 5): `E_in + 1` when
/// the superpoint lies within `minScale(l)` of the observation (`D ≤ minScale`, the reward),
/// `E_in` otherwise.
#[inline]
pub fn score_increment(e_in: f64, distance_m: f64, min_scale_m: f64) -> f64 {
    if distance_m <= min_scale_m {
        e_in + 1.0
    } else {
        e_in
    }
}

/// `p_map = 1/(1 + e^(E_o − E_l))` if `E_l ≥ E_o`, else 0.5 (Eq. 8), with `E_l` the best score
/// of the detected label and `E_o` the best score of any other label in `S_update`.
///
/// Mathematically `0.5 ≤ p_map < 1`. In `f64` the logistic rounds to exactly 1 once
/// `E_l − E_o > 36.7`; the paper is silent on this, and this function returns [`P_MAP_MAX`]
/// (`1 − 2⁻⁵³`, 1.1e-16 below 1) instead so that the strict bound holds for every stream.
#[inline]
pub fn map_probability(e_l: f64, e_o: f64) -> f64 {
    if e_l >= e_o {
        (1.0 / (1.0 + (e_o - e_l).exp())).min(P_MAP_MAX)
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_half_away_from_zero() {
        assert_eq!(round_half_away(0.5), 1);
        assert_eq!(round_half_away(-0.5), -1);
        assert_eq!(round_half_away(1.5), 2);
        assert_eq!(round_half_away(-1.5), -2);
        assert_eq!(round_half_away(2.5), 3);
        assert_eq!(round_half_away(-2.5), -3);
        assert_eq!(round_half_away(0.49999999999999994), 0);
        assert_eq!(round_half_away(-0.49999999999999994), 0);
        assert_eq!(round_half_away(-0.0), 0);
    }

    #[test]
    fn scale_index_eq3() {
        assert_eq!(scale_index(1.0), 0);
        assert_eq!(scale_index(2.0), 1);
        assert_eq!(scale_index(3.0), 2); // log2 3 = 1.585
        assert_eq!(scale_index(2.8), 1); // log2 2.8 = 1.485
        assert_eq!(scale_index(0.7), -1); // log2 0.7 = -0.515
        assert_eq!(scale_index(0.75), 0); // log2 0.75 = -0.415
        assert_eq!(scale_index(0.25), -2);
        // 2^-1.5 rounded to f64 has log2 exactly -1.5 (glibc), a tie: away from zero.
        let d = 0.3535533905932738_f64;
        assert_eq!(d.log2(), -1.5);
        assert_eq!(scale_index(d), -2);
        let d = 2.8284271247461903_f64;
        assert_eq!(d.log2(), 1.5);
        assert_eq!(scale_index(d), 2);
        // 2^-0.5 is not representable: its nearest f64 has log2 = -0.4999999999999999 → 0.
        let d = std::f64::consts::FRAC_1_SQRT_2;
        assert!(d.log2() > -0.5);
        assert_eq!(scale_index(d), 0);
    }

    #[test]
    fn angle_is_exact_at_45_and_90_degrees() {
        let x = Vector3::new(1.0, 0.0, 0.0);
        let diag = Vector3::new(1.0, 1.0, 0.0) / 2f64.sqrt();
        assert_eq!(angle_rad(&x, &diag).to_degrees(), 45.0);
        assert_eq!(angle_rad(&x, &Vector3::y()).to_degrees(), 90.0);
        assert_eq!(angle_rad(&x, &-x).to_degrees(), 180.0);
        assert_eq!(angle_rad(&x, &x), 0.0);
        // Nearly parallel: acos would give 0 (or 1.5e-8) here; atan2 keeps 1e-12.
        let tiny = Vector3::new(1.0, 1e-12, 0.0);
        let a = angle_rad(&x, &(tiny / tiny.norm()));
        assert!((a - 1e-12).abs() < 1e-24, "{a}");
    }

    #[test]
    fn view_weight_eq5() {
        assert_eq!(view_weight(0.0), 0.0);
        assert_eq!(view_weight(44.999), 0.0);
        assert_eq!(view_weight(45.0), 0.0);
        assert_eq!(view_weight(67.5), 0.5);
        assert_eq!(view_weight(90.0), 1.0);
        assert_eq!(view_weight(90.001), 1.0);
        assert_eq!(view_weight(180.0), 1.0);
    }

    #[test]
    fn scale_weight_eq6() {
        assert_eq!(scale_weight(0.0, 0.2), 0.0);
        assert_eq!(scale_weight(1.0, 0.2), 0.2);
        assert_eq!(scale_weight(3.0, 0.2), 0.2 * 3.0);
        assert_eq!(scale_weight(4.0, 0.2), 0.8);
        assert_eq!(scale_weight(5.0, 0.2), 1.0);
        assert_eq!(scale_weight(7.0, 0.2), 1.0);
        assert_eq!(scale_weight(f64::INFINITY, 0.2), 1.0);
    }

    #[test]
    fn incoming_score_eq4() {
        assert_eq!(incoming_score(1.0, 1.0, 0.8), 0.8);
        assert_eq!(incoming_score(0.0, 0.2, 0.5), 0.05);
        assert_eq!(incoming_score(0.5, 0.5, 0.9), 0.45);
    }

    #[test]
    fn score_increment_eq7_rewards_within_min_scale() {
        assert_eq!(score_increment(0.3, 0.2, 0.2), 1.3);
        assert_eq!(score_increment(0.3, 0.0, 0.2), 1.3);
        assert_eq!(score_increment(0.3, 0.21, 0.2), 0.3);
    }

    #[test]
    fn map_probability_eq8() {
        assert_eq!(map_probability(0.0, 0.0), 0.5);
        assert_eq!(map_probability(1.0, 0.0), 1.0 / (1.0 + (-1.0f64).exp()));
        assert_eq!(map_probability(2.5, 1.0), 1.0 / (1.0 + (-1.5f64).exp()));
        // E_l < E_o: never below 0.5.
        assert_eq!(map_probability(1.0, 1.0000001), 0.5);
        assert_eq!(map_probability(0.0, 7.0), 0.5);
        // Far apart: the logistic rounds to 1 in f64; the result stays strictly below 1.
        assert_eq!(map_probability(40.0, 0.0), P_MAP_MAX);
        assert_eq!(P_MAP_MAX, f64::from_bits(1.0f64.to_bits() - 1));
        assert_eq!(map_probability(1e300, 0.0), P_MAP_MAX);
    }
}
