//! The fused estimator (THEORY §4, beyond the research note): ω from the integral of skew P,
//! with ω(0), a constant α bias and a constant sym-P offset fitted so that `hat(ω)² = sym P`
//! along the whole record.
//!
//! # Method
//! With `I(t) = ∫₀ᵗ α dτ` (fourth-order rule on uniform sampling), the model is
//!
//! ```text
//! ω(t) = ω₀ + I(t) − b t                      (b: constant bias of α)
//! sym P(t) ≈ S₀ + hat(ω(t))²                  (S₀: constant symmetric offset from channel biases)
//! minimise  Σₜ ‖sym P(t) − S₀ − hat(ω(t))²‖²_F  over (ω₀, b, S₀) ∈ ℝ³ × ℝ³ × Sym₃ (12 unknowns)
//! ```
//!
//! by Levenberg–Marquardt from the two Algorithm-I seeds `±ω_I(t*)` at the sample `t*` of largest
//! `|ω|`; the better of the two minima is kept. A single sample cannot fix the sign of ω (ω and −ω
//! give the same Ω²), but a record can, as soon as α is not zero throughout: the two branches then
//! fit differently, and [`FusedFit::sign_margin`] (the cost with ω mirrored at `t*` over the best
//! cost) says by how much.
//!
//! # Assumptions
//! - channel biases are constant over the record (so the α bias and the sym-P offset are);
//! - the record is one rigid motion, sampled fast enough for the quadrature of α;
//! - α is not identically zero (otherwise the sign of a constant spin is unobservable: the margin
//!   is then ≈ 1, and the fit still returns a valid ±ω).
//!
//! The fit needs the whole record (a batch method); it uses at most
//! [`FusedOptions::max_fit_samples`] evenly spaced samples, while `I(t)` is always integrated at the
//! full rate, so long records cost O(N) plus a bounded fit.
//!
//! # Smoother
//! After the fit, a two-filter extended Kalman smoother corrects the integration noise that the fit
//! (three constants for ω) cannot: see [`FusedOptions::smooth`]. On records longer than
//! [`MAX_SMOOTH_CELLS`] samples it works on cells of consecutive samples, each cell contributing
//! all its measurements through exact sufficient statistics, so no sample is discarded. Where
//! its forward and backward filters disagree beyond chance at some cell (χ²₃ above its upper
//! 10⁻⁶ quantile: on a long slow record one linearisation can lose the branch of `hat(ω)²` near
//! ω = 0 and go on confident), it is relinearised at its own corrections until no cell's moves
//! by 0.05 posterior sd (an iterated extended smoother, at most 40 passes); records whose filters
//! agree cost one pass.
//!
//! # Cost
//! One thread, O(N) with small constants, in two passes: [`FusedRecorder`] takes the samples in
//! order (integral, fitted subsample, per-cell moments of `sym P`, `∫α` and t), then solves (fit,
//! smoother filters on at most [`MAX_SMOOTH_CELLS`] cells from those moments, one pass writing ω
//! and α with `∫α` re-integrated). Neither `sym P` nor `∫α` is stored per sample (`sym P` only by
//! a caller that wants the quality). [`fused_in_place`] with a reused [`FusedWorkspace`]
//! allocates nothing on repeated calls.

mod fit;
mod noise;
mod partial;
mod rates;
mod recorder;
mod sign;
mod smoother;
#[cfg(test)]
mod tests;

/// Fewest samples the fused estimator processes (the pipeline's `Method::min_samples` for the
/// fused method).
pub const MIN_FUSED_SAMPLES: usize = 8;

pub use noise::MAX_SMOOTH_CELLS;
pub use partial::{fused_partial, fused_partial_with_rates};
pub use rates::{RATE_NOISE_SAMPLES, RateInput, rate_noise};
pub use recorder::FusedRecorder;
pub use sign::{SIGN_MARGIN_CLEAR, SignEvidence};

use crate::integrate::{CumulativeSteps, checked_uniform_step};
use crate::{OmegaError, check_len};
use fit::{Fitted, Problem, W2, d_hat_squared, hth_sym, unpack, with_omega0};
use gyrofree_so3::{
    Mat3, Sym3, Vec3,
    roots::{skew_square_approx, skew_square_residual_sym},
};
use nalgebra::{SMatrix, SVector};
use noise::NoiseLevels;
use smoother::{Cell, CellMoments, MAX_STEP_SIGMA, build_cells, filter, for_each_correction};

type M12 = SMatrix<f64, 12, 12>;
type V12 = SVector<f64, 12>;

/// Options of the fused estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedOptions {
    /// Fit a constant bias of α (3 unknowns).
    pub fit_alpha_bias: bool,
    /// Fit a constant offset of sym P (6 unknowns).
    pub fit_sym_offset: bool,
    /// At most this many (evenly spaced) samples enter the fit.
    pub max_fit_samples: usize,
    /// Levenberg–Marquardt iteration limit per seed.
    pub max_iterations: usize,
    /// After the fit, smooth ω with a two-filter (forward–backward) extended Kalman smoother that
    /// uses `hat(ω)² = sym P − S₀` at every sample, so integration noise does not accumulate.
    pub smooth: bool,
    /// Compute the per-sample [`FusedEstimate::quality`] (left empty when `false`).
    pub quality: bool,
    /// The smoother works on at most this many cells of consecutive samples (default
    /// [`MAX_SMOOTH_CELLS`]); see there.
    pub max_smooth_cells: usize,
    /// A guess of ω at the first sample that picks the sign of ω when the record fixes none
    /// (neither α nor gravity: [`SignEvidence::Hint`]); ignored otherwise.
    pub omega0_hint: Option<Vec3>,
}

impl Default for FusedOptions {
    fn default() -> Self {
        Self {
            fit_alpha_bias: true,
            fit_sym_offset: true,
            max_fit_samples: 20_000,
            max_iterations: 200,
            smooth: true,
            quality: true,
            max_smooth_cells: MAX_SMOOTH_CELLS,
            omega0_hint: None,
        }
    }
}

/// The fitted constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedFit {
    /// ω at the first sample (rad/s, body frame).
    pub omega0: Vec3,
    /// Constant bias removed from α (rad/s²).
    pub alpha_bias: Vec3,
    /// Constant offset removed from sym P (1/s²).
    pub sym_offset: Mat3,
    /// Root-mean-square residual `‖sym P − S₀ − hat(ω)²‖_F` over the fitted samples (1/s²).
    pub rms_residual: f64,
    /// Cost of the same fit with ω mirrored at the sample of largest |ω| (`ω(t*) → −ω(t*)`), over
    /// the best cost: ≫ 1 when the record fixes the sign, ≈ 1 when it cannot (α ≈ 0 throughout).
    /// When it is below [`SIGN_MARGIN_CLEAR`] and the specific force was given, the larger of it
    /// and the gravity margin (the same ratio for the turning of gravity in the body frame).
    pub sign_margin: f64,
    /// What fixed the sign.
    pub sign_evidence: SignEvidence,
    /// The gravity margin, when gravity was consulted (α left the sign open and the specific
    /// force was given).
    pub gravity_margin: Option<f64>,
    /// ω(0) of the other sign branch (the fit with ω mirrored at the sample of largest |ω|).
    pub mirror_omega0: Vec3,
    /// Samples used in the fit.
    pub samples_used: usize,
    /// Levenberg–Marquardt iterations of the kept branch.
    pub iterations: usize,
    /// Estimated noise std of each weighted sym-P component (1/s²), used by the smoother (0 when
    /// not smoothing).
    pub sym_noise: f64,
    /// Estimated white-noise std of α per sample (rad/s²), used by the smoother.
    pub alpha_noise: f64,
}

/// The fused estimate over a record.
#[derive(Debug, Clone, PartialEq)]
pub struct FusedEstimate {
    /// The fitted constants.
    pub fit: FusedFit,
    /// ω at every sample (rad/s).
    pub omega: Vec<Vec3>,
    /// α with the fitted bias removed (rad/s²).
    pub alpha: Vec<Vec3>,
    /// Per-sample quality: `‖sym P − S₀ − hat(ω)²‖_F / (|ω|² + rms_residual)` — about 1 or below
    /// where the record is consistent with a rigid motion, large where it is not. Empty when
    /// [`FusedOptions::quality`] is off.
    pub quality: Vec<f64>,
}

/// Reusable memory of [`fused_in_place`]: the fit subsample, the smoother's cells and filters.
/// Keeping one across calls makes repeated estimates allocation-free.
#[derive(Debug, Clone, Default)]
pub struct FusedWorkspace {
    fit_t: Vec<f64>,
    fit_s: Vec<Sym3>,
    fit_i: Vec<Vec3>,
    fit_idx: Vec<usize>,
    /// `|αₖ₊₁ − 2αₖ + αₖ₋₁|²` centred on the fitted samples.
    d2: Vec<f64>,
    moments: Vec<CellMoments>,
    scratch: Vec<f64>,
    cells: Vec<Cell>,
    forward: Vec<(Vec3, Sym3)>,
    /// The backward filter's prediction (δ, Λ) at each cell.
    backward: Vec<(Vec3, Sym3)>,
    corr: Vec<Vec3>,
    /// Per cell, the posterior information of its correction (`Λ_s`, (rad/s)⁻²) where the last
    /// estimate ran the smoother of sym P alone; empty otherwise.
    corr_info: Vec<Sym3>,
    /// The smoother's linearisation points (the last pass's corrections).
    lin: Vec<Vec3>,
    segments: Vec<sign::Segment>,
    /// `∫α` per sample ([`fused_partial`] only).
    integral: Vec<Vec3>,
    /// Per smoother cell and rate channel, the first pass's sums of the rate rows.
    rate_moments: Vec<rates::RateMoments>,
    /// Per merged cell and rate channel: valid samples and `Σ (r − n·ω_fit)`.
    rate_sums: Vec<(f64, f64)>,
    /// The rate channels' biases the last estimate with rate rows fitted (rad/s).
    rate_bias: Vec<f64>,
    /// Their posterior standard deviations (rad/s).
    rate_bias_sd: Vec<f64>,
}

impl FusedWorkspace {
    /// The constant bias of each rate channel (rad/s) fitted by the last estimate that had rate
    /// rows ([`FusedRecorder::with_rates`]); empty otherwise.
    #[must_use]
    pub fn rate_biases(&self) -> &[f64] {
        &self.rate_bias
    }

    /// The posterior information of ω (the inverse of its covariance, (rad/s)⁻²) that the last
    /// estimate's smoother gives every `stride`-th of its `n` samples, into `out`: that of the
    /// correction of the sample's cell given the fit (the fit's own constants — α bias, sym-P
    /// offset — taken as known). `out` is left empty where the last estimate did not smooth with
    /// sym P alone (rate rows, no smoothing) or was of another length.
    pub fn omega_information(&self, n: usize, stride: usize, out: &mut Vec<Sym3>) {
        out.clear();
        let cells = &self.cells;
        let covered = cells.last().map_or(0, |c| c.start + c.n);
        if cells.is_empty() || self.corr_info.len() != cells.len() || covered != n {
            return;
        }
        let mut j = 0;
        for k in (0..n).step_by(stride.max(1)) {
            while k >= cells[j].start + cells[j].n {
                j += 1;
            }
            out.push(self.corr_info[j]);
        }
    }

    /// The posterior standard deviation of each of [`FusedWorkspace::rate_biases`] (rad/s): the
    /// bias prior (`RateInput::bias_var`) combined with what the record tells of it.
    #[must_use]
    pub fn rate_bias_sds(&self) -> &[f64] {
        &self.rate_bias_sd
    }
}

/// Runs the fused estimator over a record of `sym P` and α samples at times `t`.
///
/// A convenience form of [`fused_in_place`] (which it calls) that allocates its outputs.
///
/// # Errors
/// [`OmegaError::TooFewSamples`] below [`MIN_FUSED_SAMPLES`], and the input errors of
/// [`crate::integrate::cumulative`] and of mismatched lengths or non-finite `sym P`.
///
/// # Examples
/// ```
/// use gyrofree_omega::fused::{fused, FusedOptions};
/// use gyrofree_so3::{hat, hat_squared, sym, Vec3};
/// // A body spinning with ω(t) = (30, 20 t, −10 + 5 t²): α = (0, 20, 10 t).
/// let t: Vec<f64> = (0..2001).map(|i| i as f64 * 1e-3).collect();
/// let w: Vec<Vec3> = t.iter().map(|&t| Vec3::new(30.0, 20.0 * t, -10.0 + 5.0 * t * t)).collect();
/// let a: Vec<Vec3> = t.iter().map(|&t| Vec3::new(0.0, 20.0, 10.0 * t)).collect();
/// let s: Vec<_> = w.iter().map(hat_squared).collect();
/// let est = fused(&t, &s, &a, &FusedOptions::default()).unwrap();
/// assert!((est.omega[2000] - w[2000]).norm() < 1e-6 * w[2000].norm());
/// ```
pub fn fused(
    t: &[f64],
    sym_p: &[Mat3],
    alpha: &[Vec3],
    opts: &FusedOptions,
) -> Result<FusedEstimate, OmegaError> {
    let s: Vec<Sym3> = sym_p.iter().map(Sym3::from_mat).collect();
    let mut alpha = alpha.to_vec();
    let (mut omega, mut quality) = (Vec::new(), Vec::new());
    let fit = fused_in_place(
        FusedSeries {
            t,
            sym_p: &s,
            alpha: &mut alpha,
            omega: &mut omega,
            quality: &mut quality,
            specific_force: None,
        },
        opts,
        &mut FusedWorkspace::default(),
        |_, _, _| {},
    )?;
    Ok(FusedEstimate {
        fit,
        omega,
        alpha,
        quality,
    })
}

/// The start both estimators share ([`FusedRecorder::new`], [`fused_partial_with_rates`]): at
/// least [`MIN_FUSED_SAMPLES`] samples, the times checked once ([`checked_uniform_step`]), the
/// workspace's fit subsample and cell moments emptied. Returns the uniform step (`None`: times
/// not uniform).
fn begin(t: &[f64], ws: &mut FusedWorkspace) -> Result<Option<f64>, OmegaError> {
    let n = t.len();
    if n < MIN_FUSED_SAMPLES {
        return Err(OmegaError::TooFewSamples {
            method: "the fused estimator",
            needed: MIN_FUSED_SAMPLES,
            found: n,
        });
    }
    let step = checked_uniform_step(t)?;
    ws.fit_idx.clear();
    ws.fit_t.clear();
    ws.fit_s.clear();
    ws.fit_i.clear();
    ws.d2.clear();
    ws.moments.clear();
    ws.rate_moments.clear();
    Ok(step)
}

/// The smoother's filters over the cells in `ws` (built first), with the rate rows (their sums
/// per cell in `ws.rate_sums`) when `rates` is given: the corrections into `ws.corr`, the rate
/// channels' biases and their standard deviations into `ws.rate_bias`, `ws.rate_bias_sd`.
fn run_filters(
    t: &[f64],
    noise: &NoiseLevels,
    ws: &mut FusedWorkspace,
    rates: Option<&RateInput<'_>>,
) {
    ws.rate_bias.clear();
    ws.rate_bias_sd.clear();
    match rates {
        None => filter(t, noise, ws),
        Some(rates) => {
            let mut sds = std::mem::take(&mut ws.rate_bias_sd);
            ws.rate_bias = rates::filter_rates(t, noise, ws, rates, &mut sds);
            ws.rate_bias_sd = sds;
        }
    }
}

/// No smoother ran: no corrections (ω is the fit's).
fn without_smoother(ws: &mut FusedWorkspace) {
    ws.cells.clear();
    ws.corr.clear();
    ws.corr_info.clear();
}

/// The series of one record for [`fused_in_place`]: inputs, and outputs written in place.
#[derive(Debug)]
pub struct FusedSeries<'a> {
    /// Sample times (s), strictly increasing.
    pub t: &'a [f64],
    /// `sym P` at every sample (1/s²).
    pub sym_p: &'a [Sym3],
    /// α at every sample in (rad/s²); the bias-corrected α out.
    pub alpha: &'a mut [Vec3],
    /// ω at every sample out (rad/s; cleared first, its capacity reused).
    pub omega: &'a mut Vec<Vec3>,
    /// The per-sample quality out (cleared first; left empty when [`FusedOptions::quality`] is
    /// off).
    pub quality: &'a mut Vec<f64>,
    /// The specific force at any body point at every sample (m/s²), for the sign of ω from
    /// gravity when α leaves it open; `None` to use α alone.
    pub specific_force: Option<&'a [Vec3]>,
}

/// The fused estimator writing into the caller's buffers ([`FusedSeries`]). With the same
/// `workspace` and buffers across calls on records of similar length, nothing is allocated.
/// Results equal [`fused`]'s bit for bit; this is [`FusedRecorder`] fed from the slices.
///
/// `sink(k, ω, α)` is called for every sample in order, from the pass that writes ω and the
/// bias-corrected α, so a caller can derive more per-sample outputs (the orientation, say) while
/// the sample is in cache. On an error the output buffers hold unspecified values.
///
/// # Errors
/// As [`fused`].
pub fn fused_in_place(
    series: FusedSeries<'_>,
    opts: &FusedOptions,
    ws: &mut FusedWorkspace,
    sink: impl FnMut(usize, &Vec3, &Vec3),
) -> Result<FusedFit, OmegaError> {
    let FusedSeries {
        t,
        sym_p,
        alpha,
        omega,
        quality,
        specific_force,
    } = series;
    check_len("sym P", t.len(), sym_p.len())?;
    check_len("alpha", t.len(), alpha.len())?;
    let mut rec = FusedRecorder::new(t, opts, ws)?;
    for (s, a) in sym_p.iter().zip(alpha.iter()) {
        rec.push(s, a);
    }
    rec.solve(alpha, omega, Some(sym_p), quality, specific_force, sink)
}
