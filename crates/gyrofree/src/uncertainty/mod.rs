//! Uncertainty of a reconstruction (THEORY §8e): one standard deviation of ω, α and the specific
//! force per sample, and draws of whole trajectories from the estimate's distribution for the
//! measures' figures.
//!
//! The noise is the record's own: each accelerometer channel's white-noise level (from its
//! fourth differences, which a smooth motion does not reach, or for a filtered record the noise
//! model's level before the filter — not the diagnostics' residual), carried through the array's least squares to the covariance of one
//! sample's `(sym P, α, f*)`. What comes of it depends on the method:
//! - `fused`: the posterior of the joint model of THEORY §8c (ω at every sample, the α bias, the
//!   sym-P offset, a bias per rate channel) linearised at the estimate, from a block-tridiagonal
//!   covariance recursion over at most [`chain::MAX_CELLS`] cells; α's figure adds the bias's,
//!   ω's the sign decision's where its margin is small;
//! - `integrate`: a random walk from the given ω(0), which is taken as exact, and the drift of
//!   the α bias the channels' biases leave (the level the record's fused fit shows, through
//!   the array's α rows: Algorithm II fits no bias), the specific force their offset;
//! - `sqrt`: each sample's own linearised square root (samples are solved independently), and
//!   the constant offsets the channels' biases leave in every sample's α, sym P (carried into ω
//!   through each sample's square root) and specific force, at the same level;
//! - a rate-only array: each sample's least squares over its valid rate channels, α's figure that
//!   of the differentiation.
//!
//! The specific force carries its white noise and the offset the channels' biases leave in it,
//! at the level the record's fused fit shows through its other constants (a constant channel
//! bias is indistinguishable from a constant acceleration: only that level bounds it).

pub(crate) mod chain;
mod draws;

pub use draws::{DEFAULT_DRAWS, MeasureUncertainty, measures_with_uncertainty};

use chain::{OmegaPosterior, chol3};
use gyrofree_record::StandardDeviations;
use gyrofree_so3::{Mat3, Vec3};

/// Where ω's figure comes from.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum OmegaPart {
    /// The fused estimator's posterior.
    Fused(OmegaPosterior),
    /// ω = ω(0) + ∫α with ω(0) exact: its error is the integral of α's — white noise, and a
    /// constant α bias of this covariance ((rad/s²)², the level the channels' biases show in the
    /// record), which drifts ω by `b (t − t₀)`.
    Walk(Mat3),
    /// Each sample on its own: the lower Cholesky factor of its covariance.
    PerSample(Vec<Mat3>),
    /// Algorithm I: each sample's own square root (the lower Cholesky factor of its white
    /// covariance), and the constant offsets the channels' biases leave in every sample's α
    /// and sym P, which the square root carries into ω through each sample's gain.
    SquareRoot {
        chol: Vec<Mat3>,
        /// Per sample, `(DᵀWD + I/σ_s)⁻¹ DᵀW`: ω's change per unit of each sym-P component.
        gain: Vec<[[f64; 6]; 3]>,
        /// A square root of the covariance of the offsets (α, sym P, specific force).
        offsets: Box<Offsets>,
        /// The centre of the measures' draws: the record's fused ω (`None`: none, the
        /// estimate smoothed).
        centre: Option<Vec<Vec3>>,
    },
}

/// The distribution of one reconstruction's errors, linearised at the estimate: what
/// [`crate::Reconstruction::posterior`] keeps so that the measures' figures can be drawn
/// ([`measures_with_uncertainty`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Posterior {
    pub(crate) omega: OmegaPart,
    /// Lower Cholesky factor of one sample's `(α, f*)` white-noise covariance (6×6), unfiltered.
    pub(crate) white: nalgebra::SMatrix<f64, 6, 6>,
    /// The sign decision: the probability that the other branch is the true one, and the shift
    /// to it (`ω_other = ω − shift`).
    pub(crate) sign: Option<(f64, Vec3)>,
    /// Covariance of a constant offset of the specific force (m/s²)²: the channels' biases
    /// (which no record separates from a constant acceleration) at the level the record shows
    /// them through the fitted α bias and sym-P offset (fused method; zero otherwise).
    pub(crate) acc_offset: Mat3,
    /// α comes from differentiating ω (rate-only arrays): its errors are ω's differentiated.
    pub(crate) alpha_from_omega: bool,
    /// J211 classes (Hz) the outputs were filtered with after the reconstruction, in order.
    pub(crate) filters: Vec<f64>,
    /// The sampling interval the filters ran at.
    pub(crate) dt: Option<f64>,
    /// The strongest filter's odd-padding end factors: the variance of a white series' filtered
    /// value at sample k from either end over the interior's (k < its length).
    pub(crate) ends: Vec<f64>,
}

/// The per-sample covariance of `(sym P, α, f*)` split as the figures use it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SampleNoise {
    pub(crate) sym: [[f64; 6]; 6],
    pub(crate) alpha: Mat3,
    /// `(α, f*)` jointly.
    pub(crate) white: nalgebra::SMatrix<f64, 6, 6>,
}

impl SampleNoise {
    /// No noise at all.
    fn zero() -> Self {
        Self {
            sym: [[0.0; 6]; 6],
            alpha: Mat3::zeros(),
            white: nalgebra::SMatrix::zeros(),
        }
    }

    /// From the projector's 12×12 output covariance (sym P, α, f*).
    pub(crate) fn from_covariance(c: &[[f64; 12]; 12]) -> Self {
        Self {
            sym: std::array::from_fn(|i| std::array::from_fn(|j| c[i][j])),
            alpha: Mat3::from_fn(|i, j| c[6 + i][6 + j]),
            white: nalgebra::SMatrix::from_fn(|i, j| c[6 + i][6 + j]),
        }
    }
}

/// Most samples per channel [`channel_levels`] reads (evenly spaced runs of five).
const LEVEL_SAMPLES: usize = 20_000;

/// Each channel's white-noise std from its fourth differences at lag 1
/// (`x_{i−2} − 4x_{i−1} + 6x_i − 4x_{i+1} + x_{i+2}`, variance 70σ² for white noise), robustly
/// (their median absolute value over 0.6745): a smooth motion contributes `h⁴ x⁗`, far below
/// any sensor's noise at impact sampling rates, so an exact record gets its round-off and not
/// the motion's curvature; a kink of the motion moves the median by a few samples only. Each
/// level is at least the round-off of the channel's largest reading. `values` is sample-major,
/// `k` channels per sample.
pub(crate) fn channel_levels(values: &[f64], k: usize) -> Vec<f64> {
    let n = values.len() / k.max(1);
    let at = |s: usize, c: usize| values[s * k + c];
    let runs = n.saturating_sub(4);
    let stride = runs.div_ceil(LEVEL_SAMPLES).max(1);
    let mut d = Vec::with_capacity(runs / stride + 1);
    (0..k)
        .map(|c| {
            d.clear();
            let mut top = 0.0f64;
            for s in (2..n.saturating_sub(2)).step_by(stride) {
                let x = [
                    at(s - 2, c),
                    at(s - 1, c),
                    at(s, c),
                    at(s + 1, c),
                    at(s + 2, c),
                ];
                d.push((x[0] - 4.0 * x[1] + 6.0 * x[2] - 4.0 * x[3] + x[4]).abs());
                top = top.max(x[2].abs());
            }
            let floor = top.max(1.0) * f64::EPSILON;
            if d.is_empty() {
                return floor;
            }
            let m = crate::noise::median(&mut d);
            (m / (0.674_489_750_196_081_7 * 70f64.sqrt())).max(floor)
        })
        .collect()
}

/// The lower Cholesky factor of a symmetric positive semi-definite 6×6.
pub(crate) fn chol6(m: &nalgebra::SMatrix<f64, 6, 6>) -> nalgebra::SMatrix<f64, 6, 6> {
    let r = chain::psd_root(&nalgebra::DMatrix::from_fn(6, 6, |i, j| m[(i, j)]));
    nalgebra::SMatrix::from_fn(|i, j| r[(i, j)])
}

/// The probability that the other sign branch is the true one, from the fit's margin (the cost
/// with ω mirrored over the best): with `dof` residual components of unit variance the costs
/// differ by `(margin − 1)·dof` in χ², a likelihood ratio of `exp(−Δχ²/2)`.
pub(crate) fn sign_probability(margin: f64, dof: f64) -> f64 {
    if !margin.is_finite() {
        return 0.0;
    }
    let d = ((margin - 1.0).max(0.0) * dof * 0.5).min(700.0);
    1.0 / (1.0 + d.exp())
}

fn sqrt3(v: Vec3) -> Vec3 {
    v.map(|x| x.max(0.0).sqrt())
}

impl Posterior {
    /// The per-sample standard deviations of a record at times `t`.
    pub(crate) fn standard_deviations(&self, t: &[f64]) -> StandardDeviations {
        let n = t.len();
        let gain = white_gain(&self.filters, self.dt);
        let w = &self.white;
        let c = w * w.transpose();
        let alpha_white = Vec3::new(c[(0, 0)], c[(1, 1)], c[(2, 2)]) * gain;
        let sign_var = self.sign.map_or(Vec3::zeros(), |(p, shift)| {
            shift.component_mul(&shift) * (p * (1.0 - p))
        });
        // A filter leaves more of the noise at the ends (odd padding): the white parts there.
        let end = |k: usize| {
            let from_end = k.min(n.saturating_sub(1).saturating_sub(k));
            self.ends.get(from_end).copied().unwrap_or(1.0)
        };
        let white_acc = Vec3::new(c[(3, 3)], c[(4, 4)], c[(5, 5)]) * gain;
        let o = &self.acc_offset;
        let offset = Vec3::new(o[(0, 0)], o[(1, 1)], o[(2, 2)]);
        let mut out = StandardDeviations {
            omega: Vec::with_capacity(n),
            alpha: Vec::with_capacity(n),
            acc: (0..n).map(|k| sqrt3(white_acc * end(k) + offset)).collect(),
        };
        match &self.omega {
            OmegaPart::Fused(p) => {
                let bias = Vec3::new(
                    p.constants[(0, 0)],
                    p.constants[(1, 1)],
                    p.constants[(2, 2)],
                );
                for k in 0..n {
                    let cv = &p.cov[k / p.m];
                    out.omega.push(sqrt3(
                        Vec3::new(cv[(0, 0)], cv[(1, 1)], cv[(2, 2)]) + sign_var,
                    ));
                }
                out.alpha = (0..n).map(|k| sqrt3(alpha_white * end(k) + bias)).collect();
            }
            OmegaPart::Walk(bias) => {
                // Trapezoid sums of white α noise: h²(k − ½) per unit variance after k steps;
                // the bias drifts ω by b (t − t₀) and shifts α by b.
                let var = Vec3::new(c[(0, 0)], c[(1, 1)], c[(2, 2)]);
                let b = Vec3::new(bias[(0, 0)], bias[(1, 1)], bias[(2, 2)]);
                let mut acc_var = 0.0;
                for k in 0..n {
                    if k > 0 {
                        let h = t[k] - t[k - 1];
                        acc_var += h * h * if k == 1 { 0.5 } else { 1.0 };
                    }
                    let span = t[k] - t[0];
                    out.omega.push(sqrt3(var * acc_var + b * (span * span)));
                }
                out.alpha = (0..n).map(|k| sqrt3(alpha_white * end(k) + b)).collect();
            }
            OmegaPart::SquareRoot {
                chol,
                gain,
                offsets,
                ..
            } => {
                let c = offsets.as_ref() * offsets.transpose();
                for (lk, g) in chol.iter().zip(gain) {
                    let cv = lk * lk.transpose();
                    // The offset's part: g C_ss gᵀ on the diagonal.
                    let from_offset = Vec3::from_fn(|a, _| {
                        (0..6)
                            .map(|i| {
                                (0..6)
                                    .map(|j| g[a][i] * c[(3 + i, 3 + j)] * g[a][j])
                                    .sum::<f64>()
                            })
                            .sum()
                    });
                    out.omega.push(sqrt3(
                        Vec3::new(cv[(0, 0)], cv[(1, 1)], cv[(2, 2)]) + from_offset + sign_var,
                    ));
                }
                let bias = Vec3::new(c[(0, 0)], c[(1, 1)], c[(2, 2)]);
                out.alpha = (0..n).map(|k| sqrt3(alpha_white * end(k) + bias)).collect();
                let f = Vec3::new(c[(9, 9)], c[(10, 10)], c[(11, 11)]);
                out.acc = (0..n)
                    .map(|k| sqrt3(white_acc * end(k) + offset + f))
                    .collect();
            }
            OmegaPart::PerSample(l) => {
                for lk in l {
                    let cv = lk * lk.transpose();
                    out.omega.push(sqrt3(
                        Vec3::new(cv[(0, 0)], cv[(1, 1)], cv[(2, 2)]) + sign_var,
                    ));
                }
                if self.alpha_from_omega {
                    // Central differences of white ω noise: var(α) = (var ω_{k−1} + var ω_{k+1}) / 4h².
                    for k in 0..n {
                        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                        let h = (t[b] - t[a]).max(f64::MIN_POSITIVE);
                        let va = out.omega[a].component_mul(&out.omega[a]);
                        let vb = out.omega[b].component_mul(&out.omega[b]);
                        out.alpha.push(sqrt3((va + vb) / (h * h)));
                    }
                } else {
                    out.alpha = (0..n).map(|k| sqrt3(alpha_white * end(k))).collect();
                }
            }
        }
        out
    }

    /// Records that the outputs were filtered with the J211 class `class` (Hz) at interval `dt`.
    pub(crate) fn push_filter(&mut self, class: f64, dt: f64) {
        self.filters.push(class);
        self.dt = Some(dt);
        let strongest = self.filters.iter().copied().fold(f64::INFINITY, f64::min);
        self.ends = crate::noise::end_factors(strongest * dt);
    }
}

/// The variance a white series keeps through the J211 filters `classes` in turn (zero phase, at
/// interval `dt`): `Σ h_k²` of their impulse response, measured by filtering an impulse.
pub(crate) fn white_gain(classes: &[f64], dt: Option<f64>) -> f64 {
    let Some(dt) = dt.filter(|_| !classes.is_empty()) else {
        return 1.0;
    };
    let n = 4001;
    let mut x = vec![0.0; n];
    x[n / 2] = 1.0;
    let y = crate::conditioning::filter_in_turn(x, dt, classes);
    y.iter().map(|v| v * v).sum::<f64>().min(1.0)
}

/// What the fused fit found, for the posterior.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FitSummary<'a> {
    /// The sign margin.
    pub(crate) margin: f64,
    /// The sign was given (`--omega0` picked it where the record fixes none): taken as exact.
    pub(crate) sign_given: bool,
    /// Samples in the fit.
    pub(crate) samples: usize,
    /// The fitted α bias and sym-P offset.
    pub(crate) alpha_bias: Vec3,
    pub(crate) sym_offset: Mat3,
    /// Per channel, the projector's coefficients of (sym P, α, f*).
    pub(crate) columns: &'a [[f64; 12]],
}

/// The covariance of the specific force's constant offset from channel biases: with biases
/// independent across channels at a common level β², the fitted constants `v = (b, S₀)` are
/// `G β` plus their estimation error, so `E vᵀ(GGᵀ)⁻¹v = β² d + tr((GGᵀ)⁻¹ Cov v)` (d = their
/// number) gives β², and the offset `G_f β` has covariance `β² G_f G_fᵀ`.
fn offset_covariance(fit: &FitSummary<'_>, p: &OmegaPosterior, observed: [bool; 6]) -> Mat3 {
    let beta2 = bias_level(fit, p, observed);
    let gf = nalgebra::DMatrix::from_fn(3, fit.columns.len(), |r, k| fit.columns[k][9 + r]);
    let c = &gf * gf.transpose() * beta2;
    Mat3::from_fn(|i, j| c[(i, j)])
}

/// The channels' common bias level β² ((m/s²)²) the fitted constants show, as
/// [`offset_covariance`] says.
fn bias_level(fit: &FitSummary<'_>, p: &OmegaPosterior, observed: [bool; 6]) -> f64 {
    let obs: Vec<usize> = (0..6).filter(|&i| observed[i]).collect();
    let d = 3 + obs.len();
    // Rows of G: α (outputs 6..8), then the observed sym components.
    let rows: Vec<usize> = (6..9).chain(obs.iter().copied()).collect();
    let g = nalgebra::DMatrix::from_fn(d, fit.columns.len(), |r, k| fit.columns[k][rows[r]]);
    let s = fit.sym_offset;
    let sym = [
        s[(0, 0)],
        s[(1, 1)],
        s[(2, 2)],
        s[(0, 1)],
        s[(0, 2)],
        s[(1, 2)],
    ];
    let v = nalgebra::DVector::from_fn(d, |r, _| {
        if r < 3 {
            fit.alpha_bias[r]
        } else {
            sym[obs[r - 3]]
        }
    });
    let ggt_inv = chain::spd_inverse(&(&g * g.transpose()));
    let cov_v = p.constants.view((0, 0), (d, d));
    let signal = (v.transpose() * &ggt_inv * &v)[(0, 0)];
    let noise = (&ggt_inv * cov_v).trace();
    ((signal - noise) / d as f64).max(0.0)
}

/// Builds the posterior of a fused estimate.
pub(crate) fn fused(
    model: &chain::Model<'_>,
    noise: &SampleNoise,
    fit: &FitSummary<'_>,
) -> Posterior {
    // A complete array without rate sensors: the estimate's constants are its fit's.
    let fitted = (model.rates.is_none() && model.observed.iter().all(|&o| o)).then(|| {
        let stride = model.t.len().div_ceil(fit.samples.max(1)).max(1);
        let c = chain::fit_covariance(model, stride);
        nalgebra::DMatrix::from_fn(9, 9, |i, j| c[(3 + i, 3 + j)])
    });
    let p = chain::posterior(model, fitted.as_ref());
    let sign = sign_term(
        model.omega,
        (!fit.sign_given).then_some(fit.margin),
        fit.samples,
    );
    let acc_offset = offset_covariance(fit, &p, model.observed);
    Posterior {
        acc_offset,
        omega: OmegaPart::Fused(p),
        white: chol6(&noise.white),
        sign,
        alpha_from_omega: false,
        filters: Vec::new(),
        dt: None,
        ends: Vec::new(),
    }
}

/// The sign term of a fit whose margin is below [`gyrofree_omega::fused::SIGN_MARGIN_CLEAR`].
fn sign_term(omega: &[Vec3], margin: Option<f64>, fitted: usize) -> Option<(f64, Vec3)> {
    let margin = margin?;
    if margin >= gyrofree_omega::fused::SIGN_MARGIN_CLEAR {
        return None;
    }
    let peak = omega
        .iter()
        .copied()
        .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))?;
    let p = sign_probability(margin, 6.0 * fitted as f64);
    (p > 0.0).then_some((p, peak * 2.0))
}

impl Posterior {
    /// A posterior with ω's part `omega`, the white noise of `noise`, and nothing else (no sign
    /// term, no offset of the specific force, no filter).
    fn plain(omega: OmegaPart, noise: &SampleNoise) -> Self {
        Self {
            omega,
            white: chol6(&noise.white),
            sign: None,
            alpha_from_omega: false,
            filters: Vec::new(),
            dt: None,
            ends: Vec::new(),
            acc_offset: Mat3::zeros(),
        }
    }
}

/// The posterior of Algorithm II from an exact ω(0) on a record at times `t`: its random walk,
/// the drift of the α bias the channels' biases leave, and the offset they leave in the specific
/// force, at the level the record's fused fit (`judge`: its constants and ω) shows
/// ([`offsets_covariance`]; none without a fit).
pub(crate) fn integrated(
    noise: &SampleNoise,
    t: &[f64],
    judge: Option<(&gyrofree_omega::fused::FusedFit, &[Vec3])>,
    observed: [bool; 6],
    columns: &[[f64; 12]],
) -> Posterior {
    let c = judge_offsets(noise, t, judge, observed, columns);
    let block = |r: usize| Mat3::from_fn(|i, j| c[(r + i, r + j)]);
    Posterior {
        acc_offset: block(9),
        ..walk(noise, block(0))
    }
}

/// [`offsets_covariance`] at the level a fused fit of the record (`judge`: its constants and ω)
/// shows; zero without a fit.
fn judge_offsets(
    noise: &SampleNoise,
    t: &[f64],
    judge: Option<(&gyrofree_omega::fused::FusedFit, &[Vec3])>,
    observed: [bool; 6],
    columns: &[[f64; 12]],
) -> Offsets {
    judge.map_or_else(Offsets::zeros, |(f, omega)| {
        let model = chain::Model {
            t,
            omega,
            sym_cov: noise.sym,
            alpha_cov: noise.alpha,
            observed,
            rates: None,
        };
        offsets_covariance(
            &model,
            &FitSummary {
                margin: f.sign_margin,
                sign_given: false,
                samples: f.samples_used,
                alpha_bias: f.alpha_bias,
                sym_offset: f.sym_offset,
                columns,
            },
        )
    })
}

/// The posterior of Algorithm II from an exact ω(0), its α carrying a constant bias of
/// covariance `bias` ((rad/s²)²; zero when none is known).
pub(crate) fn walk(noise: &SampleNoise, bias: Mat3) -> Posterior {
    Posterior::plain(OmegaPart::Walk(bias), noise)
}

/// The posterior of Algorithm I: each sample's linearised square root, `(DᵀWD)⁻¹` with D the
/// derivative of `sym(hat(ω)²)` at the estimate, and the constant offsets of α and sym P that
/// the channels' biases leave — Algorithm I fits none, so every sample carries them — at the
/// level the record's fused fit (`judge`) shows ([`offsets_covariance`]; none without a fit).
/// Samples whose root Algorithm I did not take (`trusted` false: below its noise floor) carry ω
/// by ∫α, and their error is the carried one ([`carried`]). The draws of the measures are centred
/// on the fused fit's ω where there is one (a smooth estimate of the truth, so that the draws'
/// shift of a peak is the bias of the root's peak).
pub(crate) fn square_root(
    (omega, alpha, trusted): (&[Vec3], &[Vec3], &[bool]),
    noise: &SampleNoise,
    observed: [bool; 6],
    t: &[f64],
    judge: Option<(&gyrofree_omega::fused::FusedFit, &[Vec3])>,
    columns: &[[f64; 12]],
) -> Posterior {
    let (mut cov, mut gain): (Vec<Mat3>, Vec<[[f64; 6]; 3]>) = omega
        .iter()
        .map(|w| square_root_gain(w, noise, observed))
        .unzip();
    let c = judge_offsets(noise, t, judge, observed, columns);
    if trusted.len() == omega.len() && alpha.len() == omega.len() && t.len() == omega.len() {
        let alpha_bias = Mat3::from_fn(|i, j| c[(i, j)]);
        carried(
            (omega, alpha, trusted, t),
            (noise.alpha, alpha_bias),
            &mut cov,
            &mut gain,
        );
    }
    let chol = cov.iter().map(chol3).collect();
    let offsets = Box::new(symmetric_root(&c));
    let centre = judge
        .map(|(_, w)| w.to_vec())
        .filter(|w| w.len() == omega.len() && w.iter().all(|v| v.iter().all(|x| x.is_finite())));
    Posterior::plain(
        OmegaPart::SquareRoot {
            chol,
            gain,
            offsets,
            centre,
        },
        noise,
    )
}

/// Roots after a stretch of carried samples that [`carried`] compares the carried ω with.
pub(crate) const CARRIED_CHECK: usize = 200;

/// The error of Algorithm I's samples below its noise floor (THEORY §8e). There ω is the
/// previous sample's carried by the trapezoid integral of α, so over a stretch of them the error
/// is a constant — the one it started from: the initial guess's, or the last root's — plus the
/// integral of α's noise (`alpha_noise` per sample) and bias (`alpha_bias`: a drift `b Δt`).
/// Where roots follow the stretch (from sample `e`), the constant is measured: ω carried on by
/// ∫α past `e` against the taken roots of the next [`CARRIED_CHECK`] samples, each weighed by
/// its covariance and the walk since `e` (`ĉ` and its covariance `V`); at a sample k of the
/// stretch, `ĉ ĉᵀ + V + Σ_α h² (e − k) + B (t_e − t_k)²`, with no gain on the sym-P offsets (the
/// roots compared hold them). A stretch to the record's end carries the last root's covariance
/// and gain with the walk and drift since. A record with no root taken keeps each sample's
/// information-only figure ([`information_only`]).
fn carried(
    (omega, alpha, trusted, t): (&[Vec3], &[Vec3], &[bool], &[f64]),
    (alpha_noise, alpha_bias): (Mat3, Mat3),
    cov: &mut [Mat3],
    gain: &mut [[[f64; 6]; 3]],
) {
    let n = omega.len();
    // The walk of α's white noise over `steps` trapezoid steps spanning `span` seconds.
    let walk = |span: f64, steps: usize| {
        let h = span / steps.max(1) as f64;
        alpha_noise * (h * h * steps as f64) + alpha_bias * (span * span)
    };
    let mut s = 0;
    while s < n {
        if trusted[s] {
            s += 1;
            continue;
        }
        let e = (s..n).find(|&k| trusted[k]).unwrap_or(n);
        let measured = (e < n).then(|| {
            let (mut info, mut score) = (Mat3::zeros(), Vec3::zeros());
            let mut carried = omega[e - 1];
            for k in e..(e + CARRIED_CHECK).min(n) {
                let h = t[k] - t[k - 1];
                carried += (alpha[k - 1] + alpha[k]) * (0.5 * h);
                if !trusted[k] {
                    continue;
                }
                let c = cov[k] + walk(t[k] - t[e - 1], k + 1 - e);
                if let Some(w) = c.try_inverse() {
                    info += w;
                    score += w * (carried - omega[k]);
                }
            }
            info.try_inverse().map(|v| {
                let c = v * score;
                c * c.transpose() + v
            })
        });
        match measured.flatten() {
            Some(base) => {
                for k in s..e {
                    cov[k] = base + walk(t[e - 1] - t[k], e - 1 - k);
                    gain[k] = [[0.0; 6]; 3];
                }
            }
            None if s > 0 => {
                let j = s - 1;
                let (cj, gj) = (cov[j], gain[j]);
                for k in s..e {
                    cov[k] = cj + walk(t[k] - t[j], k - j);
                    gain[k] = gj;
                }
            }
            None => {}
        }
        s = e;
    }
}

/// The covariance of the constant offsets the channels' biases put into every sample of a method
/// that fits no constant: α's three, sym P's six (xx, yy, zz, xy, xz, yz), the specific force's
/// three.
pub(crate) type Offsets = nalgebra::SMatrix<f64, 12, 12>;

/// A square root L (L Lᵀ = C) of a covariance of [`Offsets`], its null directions (a zero bias
/// level) given zero: symmetric, for draws that need no triangle.
fn symmetric_root(c: &Offsets) -> Offsets {
    let e = nalgebra::SymmetricEigen::new(*c);
    let root = Offsets::from_diagonal(&e.eigenvalues.map(|l| l.max(0.0).sqrt()));
    e.eigenvectors * root * e.eigenvectors.transpose()
}

/// [`Offsets`] at the level a fused fit of the record shows: `β² G Gᵀ` over the projector's α,
/// sym and specific-force rows, β² as [`offset_covariance`] has it.
pub(crate) fn offsets_covariance(model: &chain::Model<'_>, fit: &FitSummary<'_>) -> Offsets {
    let fitted = (model.rates.is_none() && model.observed.iter().all(|&o| o)).then(|| {
        let stride = model.t.len().div_ceil(fit.samples.max(1)).max(1);
        let c = chain::fit_covariance(model, stride);
        nalgebra::DMatrix::from_fn(9, 9, |i, j| c[(3 + i, 3 + j)])
    });
    let p = chain::posterior(model, fitted.as_ref());
    let beta2 = bias_level(fit, &p, model.observed);
    // Rows: α (outputs 6..9), sym P (0..6), the specific force (9..12).
    let row = |r: usize| match r {
        0..3 => 6 + r,
        3..9 => r - 3,
        _ => r,
    };
    let g = nalgebra::DMatrix::from_fn(12, fit.columns.len(), |r, k| fit.columns[k][row(r)]);
    let c = &g * g.transpose() * beta2;
    Offsets::from_fn(|i, j| c[(i, j)])
}

/// One sample's square root linearised: its covariance and its gain on the sym-P components
/// (zero on those not observed). Where `|ω|²` stands clear of the noise (above
/// [`ROOT_CLEAR`] σ_s) the gain is that of Algorithm I's own estimator — the axis of the largest
/// eigenvalue of sym P and `|ω|² = (λ₁ − tr)/2`, so `δω = v (vᵀδS v − tr δS)/(4μ) + (I − vvᵀ) δS
/// v/μ` (v = ω/μ, μ = |ω|), which weighs the components as the eigen-decomposition does, not as
/// a least-squares fit would, and is noisier than `(DᵀWD)⁻¹` — and the covariance `K C Kᵀ`;
/// below, the least-squares figure with its prior ([`information_only`]), where Algorithm I
/// carries ω by the integral of α.
fn square_root_gain(w: &Vec3, noise: &SampleNoise, observed: [bool; 6]) -> (Mat3, [[f64; 6]; 3]) {
    let obs: Vec<usize> = (0..6).filter(|&i| observed[i]).collect();
    let ns = obs.len();
    let cs = nalgebra::DMatrix::from_fn(ns, ns, |a, b| noise.sym[obs[a]][obs[b]]);
    let sigma_s = (cs.trace() / ns.max(1) as f64).sqrt();
    let mu2 = w.norm_squared();
    let mut gain = [[0.0; 6]; 3];
    if ns == 6 && mu2 > ROOT_CLEAR * sigma_s {
        let mu = mu2.sqrt();
        let v = w / mu;
        let perp = Mat3::identity() - v * v.transpose();
        for c in 0..6 {
            let mut e = Mat3::zeros();
            let (i, j) = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)][c];
            e[(i, j)] = 1.0;
            e[(j, i)] = 1.0;
            let dw = v * ((v.dot(&(e * v)) - e.trace()) / (4.0 * mu)) + perp * (e * v) / mu;
            for a in 0..3 {
                gain[a][c] = dw[a];
            }
        }
        let cov = Mat3::from_fn(|a, b| {
            (0..6)
                .map(|i| {
                    (0..6)
                        .map(|j| gain[a][i] * noise.sym[i][j] * gain[b][j])
                        .sum::<f64>()
                })
                .sum()
        });
        return (cov, gain);
    }
    let wm = chain::spd_inverse(&cs);
    let d = chain::d_of(w);
    let dm = nalgebra::DMatrix::from_fn(ns, 3, |a, c| d[obs[a]][c]);
    let cov = information_only(w, noise, observed);
    let k = nalgebra::DMatrix::from_fn(3, 3, |a, b| cov[(a, b)]) * dm.transpose() * wm;
    for (a, row) in gain.iter_mut().enumerate() {
        for (j, &i) in obs.iter().enumerate() {
            row[i] = k[(a, j)];
        }
    }
    (cov, gain)
}

/// `|ω|²` above this many standard deviations σ_s of a sym-P component: Algorithm I's root is
/// linear in the noise there (its eigenvalue gap `|ω|²` ≫ the noise).
pub(crate) const ROOT_CLEAR: f64 = 10.0;

/// `(DᵀWD + I/σ_s)⁻¹` at ω for the sym rows of one sample. The linearisation fails as ω → 0,
/// where `hat(ω)²` sinks below the noise: there the figure is the size of ω whose square is the
/// noise's std σ_s (the typical sym-P component's), which the prior `I/σ_s` sets.
fn information_only(w: &Vec3, noise: &SampleNoise, observed: [bool; 6]) -> Mat3 {
    let obs: Vec<usize> = (0..6).filter(|&i| observed[i]).collect();
    let ns = obs.len();
    let cs = nalgebra::DMatrix::from_fn(ns, ns, |a, b| noise.sym[obs[a]][obs[b]]);
    let sigma_s = (cs.trace() / ns.max(1) as f64)
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let wm = chain::spd_inverse(&cs);
    let d = chain::d_of(w);
    let dm = nalgebra::DMatrix::from_fn(ns, 3, |a, c| d[obs[a]][c]);
    let info = dm.transpose() * wm * dm;
    let info = Mat3::from_fn(|a, b| info[(a, b)]) + Mat3::identity() / sigma_s;
    info.try_inverse()
        .unwrap_or_else(|| Mat3::identity() * sigma_s)
}

/// The posterior of a rate-only array: each sample's least squares over its valid rate channels
/// (`(Σ n nᵀ/σ²)⁻¹`), α that of the differentiation, the specific force the triad's noise.
pub(crate) fn rate_only(rates: &chain::RateRows<'_>, samples: usize, acc_var: Vec3) -> Posterior {
    let r = rates.directions.len();
    let per: Vec<Mat3> = (0..samples)
        .map(|k| {
            // ω = (GᵀWG)⁻¹ GᵀW r from the valid channels: its error is the noise's and the
            // biases' (each `bias_var`, the same on every sample).
            let mut info = Mat3::identity() * 1e-6;
            for i in 0..r {
                if rates.valid[k * r + i] {
                    let nv = rates.directions[i];
                    info += nv * nv.transpose() / rates.noise_var[i].max(f64::MIN_POSITIVE);
                }
            }
            let Some(cov) = info.try_inverse() else {
                return chol3(&(Mat3::identity() * 1e6));
            };
            let mut from_bias = Mat3::zeros();
            for i in 0..r {
                if rates.valid[k * r + i] {
                    let g = cov * rates.directions[i] / rates.noise_var[i].max(f64::MIN_POSITIVE);
                    from_bias += g * g.transpose() * rates.bias_var[i];
                }
            }
            chol3(&(cov + from_bias))
        })
        .collect();
    let mut white = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        white[(3 + i, 3 + i)] = acc_var[i].max(0.0).sqrt();
    }
    Posterior {
        white,
        alpha_from_omega: true,
        ..Posterior::plain(OmegaPart::PerSample(per), &SampleNoise::zero())
    }
}
