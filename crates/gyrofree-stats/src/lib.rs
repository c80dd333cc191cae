//! The robust statistics every estimator and check of gyrofree uses, in one place: medians (of
//! any values, and of squares by their bits), the χ² distribution (its medians, its tail and
//! the quantile a test's threshold is), and the noise level a series' differences show.
//!
//! Nothing here knows of arrays or records: these are the numbers a noise model, a fit's noise
//! estimate, a consistency test and an uncertainty are built from.
//!
//! ```
//! use gyrofree_stats::{chi2_quantile, chi2_tail, median};
//! let mut v = [3.0, 1.0, 2.0];
//! assert_eq!(median(&mut v), 2.0);
//! // The 95 % point of χ²₁ is 3.841…, and its tail there is 5 %.
//! let x = chi2_quantile(1, 0.05);
//! assert!((x - 3.841_458_820_694_124).abs() < 1e-9);
//! assert!((chi2_tail(1, x) - 0.05).abs() < 1e-12);
//! ```

/// The median of `v` (reordered; 0 when empty): the upper median for an even count.
#[must_use]
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The median of `v`, whose values are squares (never of negative sign), reordered; 0 when
/// empty. Ordered by their bits, which for such values is their order (and `f64::total_cmp`'s):
/// the same element as [`median`], found by integer comparisons.
#[must_use]
pub fn median_of_squares(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by_key(mid, |x| x.to_bits()).1
}

/// The variance of Gaussian values whose squares are `v` (reordered), where a minority of the
/// values may be much larger (a motion's, not the noise's): from the median of the squares,
/// then twice from the median of those below the 99.9 % point of the variance found (what
/// exceeds it is not noise of that level). A minority of large values raises a plain median's
/// estimate by `1/(1 − ε)²` for a share ε of them (17 % of a record: 1.45×); trimmed, they
/// count only where they are within the noise.
#[must_use]
pub fn robust_variance_of_squares(v: &mut [f64]) -> f64 {
    /// The 99.9 % point of χ²₁.
    const TAIL: f64 = 10.827_566_170_662_733;
    let mut var = median_of_squares(v) / MEDIAN_CHI2_1;
    for _ in 0..2 {
        let limit = TAIL * var;
        let mut kept = 0;
        for i in 0..v.len() {
            if v[i] <= limit {
                v.swap(kept, i);
                kept += 1;
            }
        }
        if kept == 0 {
            break;
        }
        var = median_of_squares(&mut v[..kept]) / MEDIAN_CHI2_1;
    }
    var
}

/// Sample budget of a channel's noise level per difference lag (the noise model): at most this
/// many evenly spaced samples — the median of 4000 χ²₁ draws is within ≈ 5 % of its value.
pub const CHANNEL_NOISE_SAMPLES: usize = 4_000;

/// Sample budget of the fused fit's noise levels (sym P's, α's, each rate channel's): at most
/// this many evenly spaced samples — the median of 2000 χ²₃ draws is within ≈ 4 % of its value
/// (of χ²₁ draws, a few per cent).
pub const FIT_NOISE_SAMPLES: usize = 2_000;

/// The median of a χ² variable with `d` = 1…6 degrees of freedom (the levels that medians of
/// squared sums of 1 to 6 Gaussian components are divided by).
pub const MEDIAN_CHI2: [f64; 6] = [
    0.454_936_423_119_572_8,
    1.386_294_361_119_890_6,
    2.365_973_884_375_338,
    3.356_693_980_033_322,
    4.351_460_191_096_471,
    5.348_120_627_502_12,
];

/// The median of χ²₁: a squared standard normal is below it half the time.
pub const MEDIAN_CHI2_1: f64 = MEDIAN_CHI2[0];

/// The median of a χ² variable with `d ≥ 1` degrees of freedom: exact (the table) for d ≤ 6,
/// else the quantile of [`chi2_quantile`].
#[must_use]
pub fn chi2_median(d: usize) -> f64 {
    match d {
        0 => 0.0,
        1..=6 => MEDIAN_CHI2[d - 1],
        _ => chi2_quantile(d, 0.5),
    }
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, nine terms: relative error below 1e-14).
#[must_use]
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised upper incomplete gamma function `Q(a, x) = Γ(a, x) / Γ(a)`, `a > 0`,
/// `x ≥ 0`: the series of `P = 1 − Q` below `x = a + 1`, Lentz's continued fraction of `Q`
/// above (accurate in relative terms far into the tail, where `1 − P` would cancel).
#[must_use]
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_front = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        return (1.0 - sum * ln_front.exp()).clamp(0.0, 1.0);
    }
    let tiny = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..10_000 {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < tiny {
            d = tiny;
        }
        c = b + an / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (ln_front.exp() * h).clamp(0.0, 1.0)
}

/// `P(χ²_d > x)`: the chance that a χ² variable with `d ≥ 1` degrees of freedom exceeds `x`.
#[must_use]
pub fn chi2_tail(d: usize, x: f64) -> f64 {
    gamma_q(d.max(1) as f64 / 2.0, x.max(0.0) / 2.0)
}

/// The `x` with `P(χ²_d > x) = p` (`d ≥ 1`, `0 < p < 1`): a test's threshold for a false-alarm
/// chance `p`. Bisection on the tail (monotone) to 1e-12 relative, from the bracket `[0, d]`
/// doubled until it holds the point.
#[must_use]
pub fn chi2_quantile(d: usize, p: f64) -> f64 {
    let d = d.max(1);
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let (mut lo, mut hi) = (0.0f64, (d as f64).max(1.0));
    while chi2_tail(d, hi) > p {
        lo = hi;
        hi *= 2.0;
        if hi > 1e7 {
            break;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_tail(d, mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The standard deviation a series' squared second differences `x[s+L] − 2x[s] + x[s−L]` show
/// for white noise: their expectation is 6σ², so σ² = median / (6 × median of χ²₁).
#[must_use]
pub fn white_variance_from_second_difference_median(median_square: f64) -> f64 {
    median_square / (6.0 * MEDIAN_CHI2_1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_quantile_at_one_half() {
        for d in 1..=6 {
            let q = chi2_quantile(d, 0.5);
            assert!((q / MEDIAN_CHI2[d - 1] - 1.0).abs() < 1e-10, "{d}: {q}");
        }
    }

    #[test]
    fn tails_match_closed_forms() {
        // χ²₂: P(> x) = e^(−x/2); χ²₁: P(> x) = erfc(√(x/2)), at x = 1: 0.317310507862914.
        for x in [0.1, 1.0, 5.0, 30.0, 200.0, 1400.0] {
            let want = (-x / 2.0f64).exp();
            let got = chi2_tail(2, x);
            assert!((got / want - 1.0).abs() < 1e-12, "{x}: {got} vs {want}");
        }
        assert!((chi2_tail(1, 1.0) - 0.317_310_507_862_914_1).abs() < 1e-14);
        // Deep tail of χ²₆: Q(3, y) = e^(−y) (1 + y + y²/2), y = x/2.
        let x = 100.0;
        let y: f64 = x / 2.0;
        let want = (-y).exp() * (1.0 + y + y * y / 2.0);
        assert!((chi2_tail(6, x) / want - 1.0).abs() < 1e-12);
    }

    #[test]
    fn quantiles_invert_the_tail() {
        for d in [1, 3, 6, 12, 40] {
            for p in [0.5, 1e-3, 1e-8, 1e-14] {
                let x = chi2_quantile(d, p);
                assert!((chi2_tail(d, x) / p - 1.0).abs() < 1e-8, "{d} {p}");
            }
        }
    }

    #[test]
    fn medians() {
        let mut v = [4.0, 1.0, 9.0, 16.0];
        assert_eq!(median(&mut v), 9.0);
        let mut w = [4.0, 1.0, 9.0, 16.0];
        assert_eq!(median_of_squares(&mut w), 9.0);
        assert_eq!(median(&mut []), 0.0);
        assert_eq!(chi2_median(3), MEDIAN_CHI2[2]);
        assert!((chi2_median(9) / chi2_quantile(9, 0.5) - 1.0).abs() < 1e-12);
    }
}
