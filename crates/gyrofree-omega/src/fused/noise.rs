//! Noise levels of the smoother, estimated from the record itself.

use super::{Sym3, skew_square_residual_sym};

/// Noise levels of the smoother, estimated from the record itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct NoiseLevels {
    /// Variance of each Frobenius-weighted sym-P component: the approximant's residual lives in
    /// the 3-dimensional normal space of the skew squares, so `E[residual²] ≈ 3 σ²`.
    pub(super) sym_var: f64,
    /// Variance of white noise in α: second differences of white noise have variance 6σ², while
    /// a smooth α contributes only O(Δt⁴).
    pub(super) alpha_var: f64,
}

/// At most this many samples (evenly spaced among the fitted ones) estimate the sym-P noise
/// (the fit's budget, [`gyrofree_stats::FIT_NOISE_SAMPLES`]).
pub(super) const NOISE_SAMPLES: usize = gyrofree_stats::FIT_NOISE_SAMPLES;

impl NoiseLevels {
    /// Robust (median-based) estimates: a χ²₃ variable has median ≈ 2.366 times its mean/3, and
    /// medians ignore the few samples where a real signal (an impact's onset) dominates. The
    /// sym-P level comes from the approximant's residual at up to [`NOISE_SAMPLES`] of the fitted
    /// samples, the α level from second differences of α centred on the fitted samples; both are
    /// floored at 10⁻¹⁴ of the largest fitted |sym P| and |α| (round-off).
    pub(super) fn estimate(
        fit_s: &[Sym3],
        d2: &mut [f64],
        amax: f64,
        scratch: &mut Vec<f64>,
    ) -> Self {
        const MEDIAN_CHI2_3: f64 = gyrofree_stats::MEDIAN_CHI2[2];
        // Both series are squares: their median by their bits.
        let median = gyrofree_stats::median_of_squares;
        let scale = fit_s.iter().map(Sym3::norm).fold(0.0, f64::max);
        let step = fit_s.len().div_ceil(NOISE_SAMPLES).max(1);
        scratch.clear();
        scratch.extend(
            fit_s
                .iter()
                .step_by(step)
                .map(|s| skew_square_residual_sym(s).powi(2)),
        );
        let sym_var = (median(scratch) / MEDIAN_CHI2_3)
            .max((1e-14 * scale).powi(2))
            .max(f64::MIN_POSITIVE);
        let alpha_var = (median(d2) / (6.0 * MEDIAN_CHI2_3))
            .max((1e-14 * amax).powi(2))
            .max(f64::MIN_POSITIVE);
        Self { sym_var, alpha_var }
    }
}

/// By default the smoother works on at most this many cells of consecutive samples; a longer
/// record is cut into cells of `⌈N / MAX_SMOOTH_CELLS⌉` samples whose correction `ω − ω_fit` is taken as
/// constant within the cell (it varies on the time scale of the integration noise, not of the
/// motion) and interpolated linearly between cell centres.
pub const MAX_SMOOTH_CELLS: usize = 16_384;
