//! The noise a record's consistency is judged against (THEORY §8f): each channel's white level
//! before any filter, from the channel's own readings — never from what a rigid fit leaves,
//! where a misfit would raise the yardstick it is measured with — with the quantisation step
//! the readings sit on, and the correlation a filter gave the noise.
//!
//! A zero-phase low-pass filter H passes the low frequencies whole: a slow fault's signature
//! and the noise's density there are what they were before it. So the level that judges a sum
//! over many samples is the white level before the filter, `√(R(0) / Σg²)` (R(0) the filtered
//! noise's variance, Σg² the filter's noise gain); a sum over fewer samples than the filter's
//! memory sees less ([`correlation`] gives the filter's autocorrelation, which the window
//! variances of the test are computed from).

use super::{Series, impulse_response};

/// A reading `k` steps from the first lies on the grid within [`GRID_TOLERANCE`] `· |k|` steps
/// (the digits it was written with), never more than [`GRID_MOST`] of a step.
pub(crate) const GRID_TOLERANCE: f64 = 1e-6;

/// The most a reading may lie off the grid, in steps: without it a tiny smallest difference (a
/// filtered rail's readings differ by 10⁻⁸) puts every reading "on a grid" of 10⁹ steps.
pub(crate) const GRID_MOST: f64 = 0.05;

/// The quantisation step of a channel: the smallest non-zero difference of consecutive
/// readings (over at most [`STEP_SAMPLES`] evenly spaced pairs), when every examined reading
/// lies on that grid from the first one (within [`GRID_TOLERANCE`] and [`GRID_MOST`]) and the
/// step is above round-off (10⁻¹⁰ of the largest |reading|); else 0 (no step: the readings are
/// not on a grid, or never change).
pub(crate) fn quantisation_step(x: &(impl Series + ?Sized)) -> f64 {
    let n = x.len();
    if n < 3 {
        return 0.0;
    }
    let stride = (n - 1).div_ceil(STEP_SAMPLES).max(1);
    let mut q = f64::INFINITY;
    let mut changes = 0usize;
    for s in (0..n - 1).step_by(stride) {
        let d = (x.at(s + 1) - x.at(s)).abs();
        if d > 0.0 {
            changes += 1;
            q = q.min(d);
        }
    }
    if changes < 8 || !q.is_finite() {
        return 0.0;
    }
    // The grid first: continuous readings leave it at once, so the round-off bound (the pairs'
    // largest |reading|) is formed only for readings on it.
    let x0 = x.at(0);
    let on_grid = (0..n).step_by(stride).all(|s| {
        let k = (x.at(s) - x0) / q;
        (k - k.round()).abs() <= (GRID_TOLERANCE * k.abs().max(1.0)).min(GRID_MOST)
    });
    if !on_grid {
        return 0.0;
    }
    let top = (0..n - 1)
        .step_by(stride)
        .fold(0.0f64, |t, s| t.max(x.at(s).abs()).max(x.at(s + 1).abs()));
    if q > 1e-10 * top { q } else { 0.0 }
}

/// The largest |value| of `values` (0 when empty), four running maxima at a time (the same value:
/// a maximum does not depend on the order).
fn largest_abs(values: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let chunks = values.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (x, v) in m.iter_mut().zip(c) {
            *x = x.max(v.abs());
        }
    }
    rest.iter()
        .fold(m[0].max(m[1]).max(m[2].max(m[3])), |t, v| t.max(v.abs()))
}

/// Lags 1, 2, 4, … of the fourth-difference profile.
pub(crate) const FOURTH_LAGS: usize = 10;

/// The variance of a channel's fourth differences `x[s−2L] − 4x[s−L] + 6x[s] − 4x[s+L] +
/// x[s+2L]` at lags L = 1, 2, 4, … (at most [`FOURTH_LAGS`], while `n > 8L`), each from at most
/// `NOISE_SAMPLES` evenly spaced samples by [`gyrofree_stats::robust_variance_of_squares`].
/// A smooth motion adds `O(L⁸)`, far less than to second differences at the lags where a
/// filter's noise reaches its plateau.
pub(crate) fn fourth_profile(x: &(impl Series + ?Sized), d: &mut Vec<f64>) -> Vec<f64> {
    let n = x.len();
    let mut out = Vec::new();
    for i in 0..FOURTH_LAGS {
        let l = 1usize << i;
        if n <= 8 * l {
            break;
        }
        let stride = (n - 4 * l).div_ceil(super::NOISE_SAMPLES).max(1);
        d.clear();
        d.extend((2 * l..n - 2 * l).step_by(stride).map(|s| {
            let v = x.at(s - 2 * l) - 4.0 * x.at(s - l) + 6.0 * x.at(s) - 4.0 * x.at(s + l)
                + x.at(s + 2 * l);
            v * v
        }));
        out.push(gyrofree_stats::robust_variance_of_squares(d));
    }
    out
}

/// The fourth-difference variances of unit white noise through the J211 filter at class
/// `ratio` × the sampling rate, at lags 1, 2, 4, … (`lags` of them):
/// `70r(0) − 112r(L) + 56r(2L) − 16r(3L) + 2r(4L)`.
pub(crate) fn fourth_shape(ratio: f64, lags: usize) -> Vec<f64> {
    let r = correlation(ratio, 1);
    let at = |l: usize| r.get(l).copied().unwrap_or(0.0);
    (0..lags)
        .map(|i| {
            let l = 1usize << i;
            70.0 * at(0) - 112.0 * at(l) + 56.0 * at(2 * l) - 16.0 * at(3 * l) + 2.0 * at(4 * l)
        })
        .collect()
}

/// The white level before the filter at `ratio` of a channel whose fourth-difference profile
/// is `e4`, from the ratios `e4(L) / c4(L)` over the lags where the filter leaves the noise a
/// share above 10⁻⁶ of its plateau (below, round-off and the filter's far tail decide): a
/// motion only adds to each lag, so the lags nearest the smallest ratio are the least touched
/// by it — the median of those within 1.5× of the smallest (the smallest alone would be biased
/// low by its own scatter).
pub(crate) fn white_before_filter(e4: &[f64], ratio: f64) -> Option<f64> {
    let shape = fourth_shape(ratio, e4.len());
    let plateau = shape.iter().copied().fold(0.0, f64::max);
    let mut rho: Vec<f64> = e4
        .iter()
        .zip(&shape)
        .filter(|&(_, &c)| c > 1e-6 * plateau)
        .map(|(e, c)| e / c)
        .collect();
    let lo = rho.iter().copied().reduce(f64::min)?;
    rho.retain(|&r| r <= 1.5 * lo);
    rho.sort_by(f64::total_cmp);
    Some(rho[(rho.len() - 1) / 2].sqrt())
}

/// The class (over the sampling rate) whose fourth-difference shape a channel's profile `e4`
/// follows most closely from lag 1 to where the shape reaches its plateau: the filtered noise's
/// ratio `e4(L) / c4(L)` is the same at every lag for the right class, while a class too high
/// makes it rise by about `(c/c*)⁷` from lag 1 to the plateau and one too low makes it fall (a
/// motion only raises the longer lags, which biases the class low: the noise level then comes
/// out high, never low). Searched over a grid of 1/32 decade of [`super::CLASS_RANGE`];
/// `None` when the profile has too few lags.
pub(crate) fn recognise_fourth(e4: &[f64]) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for (ratio, shape) in fourth_shapes() {
        let plateau = shape.iter().copied().fold(0.0, f64::max);
        let onset = shape.iter().position(|&c| c >= 0.5 * plateau)?;
        let lags: Vec<f64> = e4
            .iter()
            .zip(shape)
            .take(onset + 2)
            .filter(|&(_, &c)| c > 1e-6 * plateau)
            .map(|(e, c)| e / c)
            .collect();
        if lags.len() < 3 {
            continue;
        }
        let hi = lags.iter().copied().fold(0.0, f64::max);
        let lo = lags.iter().copied().fold(f64::INFINITY, f64::min);
        if lo.is_nan() || lo <= 0.0 {
            continue;
        }
        let spread = hi / lo;
        if best.is_none_or(|(s, _)| spread < s) {
            best = Some((spread, *ratio));
        }
    }
    best.map(|(_, r)| r)
}

/// The fourth-difference shapes of the class grid, computed once per process.
fn fourth_shapes() -> &'static [(f64, Vec<f64>)] {
    static SHAPES: std::sync::OnceLock<Vec<(f64, Vec<f64>)>> = std::sync::OnceLock::new();
    SHAPES.get_or_init(|| {
        let (lo, hi) = (super::CLASS_RANGE.0.log10(), super::CLASS_RANGE.1.log10());
        let steps = ((hi - lo) * 32.0).ceil() as usize;
        (0..=steps)
            .map(|i| {
                let r = 10f64.powf(lo + (hi - lo) * i as f64 / steps as f64);
                (r, fourth_shape(r, FOURTH_LAGS))
            })
            .collect()
    })
}

/// The J211 channel frequency classes (Hz): the filters DAQ software and hardware apply.
pub(crate) const STANDARD_CLASSES: [f64; 4] = [60.0, 180.0, 600.0, 1000.0];

/// A recognised class within a factor [`SNAP_FACTOR`] of a standard one is taken as that one:
/// a record's own noise recognises a class to ±15 % where it rests, to ±30 % on a continuous
/// fast motion, and a filter applied before us is almost always a standard class.
pub(crate) const SNAP_FACTOR: f64 = 1.4;

/// `class` (Hz), or the standard J211 class within [`SNAP_FACTOR`] of it.
pub(crate) fn snap_to_class(class: f64) -> f64 {
    STANDARD_CLASSES
        .iter()
        .copied()
        .find(|s| (class / s).ln().abs() < SNAP_FACTOR.ln())
        .unwrap_or(class)
}

/// At most this many pairs of consecutive readings are examined for a step.
const STEP_SAMPLES: usize = 1_000;

/// `Σg²` of the J211 filter at class `ratio` × the sampling rate: the variance white noise
/// keeps through it.
pub(crate) fn noise_gain(ratio: f64) -> f64 {
    let g = impulse_response(ratio);
    let s = g[0] * g[0] + 2.0 * g[1..].iter().map(|v| v * v).sum::<f64>();
    s.clamp(f64::MIN_POSITIVE, 1.0)
}

/// `Σg²` of the J211 filters `classes` (Hz) applied in turn at interval `dt`.
pub(crate) fn cascade_gain(classes: &[f64], dt: f64) -> f64 {
    crate::uncertainty::white_gain(classes, Some(dt)).max(f64::MIN_POSITIVE)
}

/// The autocorrelation `r[l] = Σ_j g_j g_{j + l·stride}` of white noise of unit variance
/// through the J211 filter at class `ratio` × the sampling rate, at lags of `stride` samples,
/// to where it is below 10⁻⁶ of `r[0]`.
pub(crate) fn correlation(ratio: f64, stride: usize) -> Vec<f64> {
    let mut out = Vec::new();
    correlation_into(ratio, stride, &mut out);
    out
}

/// [`correlation`] into `out` (cleared first), cached: a record of the same class and stride
/// as the last one reuses it (computing it costs a filter's impulse response).
pub(crate) fn correlation_into(ratio: f64, stride: usize, out: &mut Vec<f64>) {
    static LAST: std::sync::Mutex<Option<(u64, usize, Vec<f64>)>> = std::sync::Mutex::new(None);
    if let Ok(last) = LAST.lock()
        && let Some((r, s, v)) = last.as_ref()
        && *r == ratio.to_bits()
        && *s == stride
    {
        out.clear();
        out.extend_from_slice(v);
        return;
    }
    let v = correlation_uncached(ratio, stride);
    out.clear();
    out.extend_from_slice(&v);
    if let Ok(mut last) = LAST.lock() {
        *last = Some((ratio.to_bits(), stride, v));
    }
}

fn correlation_uncached(ratio: f64, stride: usize) -> Vec<f64> {
    let g = impulse_response(ratio);
    let w = g.len() as i64;
    let at = |j: i64| g.get(j.unsigned_abs() as usize).copied().unwrap_or(0.0);
    let r = |lag: i64| -> f64 { (-w..w).map(|j| at(j) * at(j + lag)).sum() };
    let r0 = r(0);
    let mut out = vec![r0];
    let stride = stride.max(1) as i64;
    let mut l = 1;
    while l * stride < 2 * w {
        let v = r(l * stride);
        if v.abs() < 1e-6 * r0 && l > 1 {
            break;
        }
        out.push(v);
        l += 1;
    }
    out
}

/// Floors each channel's yardstick at the quantisation noise of its step (`step/√12`, uniform
/// rounding), at round-off (10⁻⁹ of the largest |reading| of any channel: a channel that reads
/// exactly 0, the centre of a body in free fall, has no noise of its own to measure) and at
/// 10⁻³ of the channels' median level (so that no channel's weight swamps the others' in the
/// test's numerics).
/// `scratch` is reused.
pub(crate) fn floor(yardstick: &mut [f64], step: &[f64], values: &[f64], scratch: &mut Vec<f64>) {
    let top = largest_abs(values);
    scratch.clear();
    scratch.extend_from_slice(yardstick);
    let typical = gyrofree_stats::median(scratch);
    for (c, y) in yardstick.iter_mut().enumerate() {
        let q = step.get(c).copied().unwrap_or(0.0) / 12f64.sqrt();
        *y = y
            .max(q)
            .max(1e-9 * top)
            .max(1e-3 * typical)
            .max(f64::MIN_POSITIVE);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_found_on_a_grid_and_not_elsewhere() {
        let x: Vec<f64> = (0..5000)
            .map(|i| ((i as f64 * 0.37).sin() * 40.0).round() * 0.05 + 9.8)
            .collect();
        let q = quantisation_step(&x[..]);
        assert!((q - 0.05).abs() < 1e-9, "{q}");
        let y: Vec<f64> = (0..5000).map(|i| (i as f64 * 0.37).sin() * 2.0).collect();
        assert_eq!(quantisation_step(&y[..]), 0.0);
        assert_eq!(quantisation_step(&[1.0; 100][..]), 0.0);
    }

    #[test]
    fn the_noise_gain_is_the_correlation_at_lag_zero() {
        for ratio in [0.009, 0.03, 0.05] {
            let g = noise_gain(ratio);
            let r = correlation(ratio, 1);
            assert!((r[0] / g - 1.0).abs() < 1e-12);
            // A low-pass filter passes a constant whole: the lags sum to one.
            let total: f64 = r[0] + 2.0 * r[1..].iter().sum::<f64>();
            assert!((total - 1.0).abs() < 1e-3, "{ratio}: {total}");
        }
    }
}
