//! The two pieces of numpy arithmetic whose exact rounding the COCO numbers depend on.

/// `np.linspace(start, stop, num)` (endpoint included), bit for bit: `i * step + start` with
/// `step = (stop - start) / (num - 1)`, and the last value set to `stop`.
pub(crate) fn linspace<const N: usize>(start: f64, stop: f64) -> [f64; N] {
    let mut out = [start; N];
    if N < 2 {
        return out;
    }
    let step = (stop - start) / (N - 1) as f64;
    for (i, v) in out.iter_mut().enumerate() {
        *v = i as f64 * step + start;
    }
    out[N - 1] = stop;
    out
}

/// numpy's pairwise summation of a float64 run (`pairwise_sum_DOUBLE`, block 128, unrolled 8).
fn pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = 0.0;
        for &x in a {
            res += x;
        }
        res
    } else if n <= 128 {
        let mut r = [a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]];
        let whole = n - n % 8;
        // Eight independent accumulators, each adding its lane in order (bounds-check free,
        // so the compiler keeps them in vector registers; the additions are numpy's, in
        // numpy's order).
        for chunk in a[8..whole].chunks_exact(8) {
            for (rj, &x) in r.iter_mut().zip(chunk) {
                *rj += x;
            }
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for &x in &a[whole..] {
            res += x;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise_sum(&a[..n2]) + pairwise_sum(&a[n2..])
    }
}

/// `np.mean` of a contiguous float64 array, bit for bit: the reduction runs over buffers of
/// 8,192 elements, each summed pairwise, then divides by the count. `None` when empty.
pub(crate) fn mean(a: &[f64]) -> Option<f64> {
    if a.is_empty() {
        return None;
    }
    let mut sum = 0.0;
    for chunk in a.chunks(8192) {
        sum += pairwise_sum(chunk);
    }
    Some(sum / a.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_matches_numpy_reprs() {
        // repr(np.linspace(.5, .95, 10)) in numpy 2.2.6.
        let t: [f64; 10] = linspace(0.5, 0.95);
        assert_eq!(
            t,
            [
                0.5,
                0.55,
                0.6,
                0.65,
                0.7,
                0.75,
                0.8,
                0.85,
                0.8999999999999999,
                0.95
            ]
        );
        let r: [f64; 101] = linspace(0.0, 1.0);
        assert_eq!(r[1], 0.01);
        assert_eq!(r[3], 3.0 * 0.01);
        assert_eq!(r[100], 1.0);
    }

    #[test]
    fn pairwise_sum_is_not_naive() {
        // Small arrays: sequential. 8..=128: eight accumulators, so the rounding differs from a
        // left fold; checked against np.mean by hand for this input.
        assert_eq!(mean(&[1.0, 2.0, 3.0]), Some(2.0));
        assert_eq!(mean(&[]), None);
        let big = 9_007_199_254_740_992.0; // 2^53: the spacing of doubles here is 2
        let a: Vec<f64> = (0..9).map(|i| if i == 0 { big } else { 1.0 }).collect();
        // naive: every `+ 1` is a tie that rounds back to 2^53. pairwise: eight accumulators
        // ((2^53+1) + (1+1)) + ((1+1) + (1+1)) = 2^53 + 6, then the ninth: 2^53 + 7 -> 2^53 + 8.
        assert_eq!(pairwise_sum(&a), big + 8.0);
        let naive = a.iter().fold(0.0, |s, x| s + x);
        assert_eq!(naive, big);
        assert_ne!(pairwise_sum(&a), naive);
    }
}
