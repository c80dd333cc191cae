//! How far a record is from a rigid motion, and what fixed the sign of ω (THEORY §8b,
//! "detection").
//!
//! Two figures per examined sample, each the residual over what the record's noise and a small
//! model tolerance explain:
//!
//! - **form**: `‖(sym P − S₀ − hat(ω)²)_observed‖_F / √(σ_F² + (ε ‖hat(ω)²‖_F)²)`, S₀ the fused
//!   method's fitted sym-P offset (0 for the other methods), σ_F the expected Frobenius norm of
//!   the noise of the observed sym-P components. For every array: a rigid motion has
//!   `sym P − S₀ = hat(ω)²` (eigenvalues 0, −|ω|², −|ω|²) with the ω that integrates α.
//! - **residual** (arrays with more independent channels than unknowns): the part of the
//!   readings no rigid field explains, `‖U⊥ᵀ m‖ / √(σ_r² + (10⁻⁹ ‖m‖)²)`, σ_r² its expectation
//!   for the record's noise.
//!
//! The noise comes from the record itself: per channel, the median of squared second
//! differences at lags 1, 2 and 4 samples (white noise: 6σ² at every lag; noise a filter left
//! correlated over a few samples shows at the longer lags; a smooth motion adds little, and the
//! median ignores an impact's few samples), through the array's noise gain. ε =
//! [`MODEL_TOLERANCE`] covers quadrature and round-off. A figure above [`FIGURE_LIMIT`] at any
//! sample is a warning.

use crate::noise::{NoiseModel, median};
use gyrofree_array::{Reconstructor, SampleProjector};
use gyrofree_omega::fused::{FusedFit, SignEvidence};
use gyrofree_record::LineMap;
use gyrofree_so3::{Sym3, Vec3};

/// A figure above this at any sample warns (white noise alone stays below ≈ 3.7 over 10⁶
/// samples).
pub const FIGURE_LIMIT: f64 = 5.0;

/// Relative part of the form residual taken as model error rather than inconsistency: 0.05 % of
/// `|hat(ω)²|`, above the quadrature error of ω at 20 kHz (≈ 10⁻⁶ on the fixtures) and of the
/// 4th-order rule down to ≈ 10 kHz, below what a sensor turned by 1° or a scale error of 0.5 %
/// produce during a motion. (The redundant-channel residual involves no quadrature: only
/// round-off, 10⁻⁹ of the readings, is allowed there.)
pub const MODEL_TOLERANCE: f64 = 5e-4;

/// At most this many evenly spaced samples are examined when the quality column is not asked
/// for.
pub const DIAGNOSTIC_SAMPLES: usize = 20_000;

/// The start of the warning that the sign of ω is undetermined (callers may add how to give
/// ω(0) in their own terms).
pub const SIGN_WARNING: &str = "the sign of ω is undetermined";

/// Which consistency test a figure comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ConsistencyTest {
    /// `sym P − S₀` against `hat(ω)²`.
    #[default]
    Form,
    /// The readings' part outside every rigid field (arrays with redundant channels).
    Residual,
}

/// How well a record fits a rigid motion, and what fixed the sign of ω.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Diagnostics {
    /// Channel noise std estimated from the record's high-frequency content, root mean square
    /// over the channels (m/s²).
    pub channel_noise: f64,
    /// The class number (Hz) of the low-pass filter the record declares, else the one its
    /// channels' noise shows (`None`: white noise).
    pub input_filter: Option<f64>,
    /// The noise level the form figure is measured against: the expected Frobenius norm of the
    /// sym-P noise over the observed components (1/s²).
    pub sym_noise: f64,
    /// Largest form figure over the examined samples.
    pub form_figure: f64,
    /// Largest residual figure, for arrays with redundant channels.
    pub residual_figure: Option<f64>,
    /// The sample with the largest figure, its time (s) and which test it came from.
    pub worst_index: usize,
    /// Time of `worst_index`.
    pub worst_time: f64,
    /// ConsistencyTest of the largest figure.
    pub worst_test: ConsistencyTest,
    /// Samples examined (all of them when the quality was asked for).
    pub examined: usize,
    /// What fixed the sign of ω (fused method only).
    pub sign_evidence: Option<SignEvidence>,
    /// The gravity margin, when α left the sign open and gravity was consulted.
    pub gravity_margin: Option<f64>,
    /// The warnings, one line each (without the `warning: ` prefix).
    pub warnings: Vec<String>,
}

impl Diagnostics {
    /// The largest figure of either test.
    #[must_use]
    pub fn figure(&self) -> f64 {
        self.form_figure.max(self.residual_figure.unwrap_or(0.0))
    }

    /// `true` when the record fits a rigid motion within its noise (no figure above
    /// [`FIGURE_LIMIT`]).
    #[must_use]
    pub fn is_rigid(&self) -> bool {
        self.figure() <= FIGURE_LIMIT
    }
}

/// The inputs of [`diagnose`].
pub(crate) struct Inputs<'a> {
    pub(crate) t: &'a [f64],
    pub(crate) lines: &'a LineMap,
    pub(crate) omega: &'a [Vec3],
    /// Examined samples: `k · stride`.
    pub(crate) stride: usize,
    /// sym P at the examined samples.
    pub(crate) sym: &'a [Sym3],
    /// `(‖U⊥ᵀ m‖², ‖m‖²)` at the examined samples (empty without redundant channels).
    pub(crate) residual: &'a [(f64, f64)],
    pub(crate) s0: Sym3,
    pub(crate) observed: [bool; 6],
    pub(crate) reconstructor: &'a Reconstructor,
    pub(crate) projector: &'a SampleProjector,
    pub(crate) fit: Option<&'a FusedFit>,
    pub(crate) integrate: bool,
    /// The uniform sampling interval, s (`None`: not uniform).
    pub(crate) dt: Option<f64>,
}

/// The figures, the warnings and, when `quality` is given (every sample examined), the
/// per-sample quality `max(figures) / FIGURE_LIMIT`.
pub(crate) fn diagnose(
    inp: &Inputs<'_>,
    model: &mut NoiseModel,
    scratch: &mut Vec<f64>,
    quality: Option<&mut Vec<f64>>,
) -> Diagnostics {
    let m = inp.sym.len();
    let n = inp.t.len();
    let channel_vars = |model: &NoiseModel| {
        let noise = inp.projector.output_noise(&model.sigma);
        let sym_var: f64 = (0..6)
            .filter(|&c| inp.observed[c])
            .map(|c| Sym3::FROBENIUS_WEIGHTS[c] * noise[c] * noise[c])
            .sum();
        (sym_var, inp.reconstructor.residual_noise2(&model.sigma))
    };
    let (mut sym_var, mut res_var) = channel_vars(model);
    if model.correlated {
        // Filtered noise is as smooth as the motion, so the channels alone cannot tell them
        // apart: the noise is measured on what no rigid motion explains.
        let mut comps = [0usize; 6];
        let d = (0..6).filter(|&c| inp.observed[c]).fold(0, |d, c| {
            comps[d] = c;
            d + 1
        });
        let resid = |j: usize, i: usize| {
            let w = inp.omega[j * inp.stride];
            let c = comps[i];
            let r = (inp.sym[j] - inp.s0 - Sym3::hat_squared(&w)).components()[c];
            r * Sym3::FROBENIUS_WEIGHTS[c].sqrt()
        };
        match model.refine(m, d, inp.stride, resid, inp.dt, scratch) {
            Some(measured) => {
                // The channels' std as the residual measures them (their lags, which the
                // motion also raises, only bound them).
                if sym_var > 0.0 {
                    let scale = (measured / sym_var).sqrt().min(1.0);
                    model.sigma.iter_mut().for_each(|s| *s *= scale);
                    res_var *= scale * scale;
                }
                sym_var = measured;
                let dim = inp.reconstructor.residual_basis().len();
                if dim > 0 && !inp.residual.is_empty() {
                    scratch.clear();
                    scratch.extend(inp.residual.iter().map(|r| r.0));
                    res_var = median(scratch) / chi2_median_over_mean(dim);
                }
            }
            // The residual shows no filter: the channels' noise is white after all.
            None => (sym_var, res_var) = channel_vars(model),
        }
    }
    let mut scale2: f64 = 0.0;
    let mut observed_peak2: f64 = 0.0;
    for s in inp.sym {
        scale2 = scale2.max(s.norm_squared());
        observed_peak2 = observed_peak2.max(s.masked_norm_squared(&inp.observed));
    }
    let floor2 = 1e-18 * scale2 + f64::MIN_POSITIVE;
    let eps2 = MODEL_TOLERANCE * MODEL_TOLERANCE;
    let form = |j: usize| {
        let w = inp.omega[j * inp.stride];
        let r2 = (inp.sym[j] - inp.s0 - Sym3::hat_squared(&w)).masked_norm_squared(&inp.observed);
        let w2 = w.norm_squared();
        let f = model.factor(j * inp.stride, n);
        (r2 / (sym_var * f + eps2 * 2.0 * w2 * w2 + floor2)).sqrt()
    };
    let ls = |j: usize| {
        let f = model.factor(j * inp.stride, n);
        inp.residual
            .get(j)
            .map(|&(r2, m2)| (r2 / (res_var * f + 1e-18 * m2 + f64::MIN_POSITIVE)).sqrt())
    };
    let mut d = Diagnostics {
        channel_noise: model.rms(),
        input_filter: model.class_ratio.zip(inp.dt).map(|(c, dt)| c / dt),
        sym_noise: sym_var.sqrt(),
        examined: m,
        residual_figure: (!inp.residual.is_empty()).then_some(0.0),
        sign_evidence: inp.fit.map(|f| f.sign_evidence),
        gravity_margin: inp.fit.and_then(|f| f.gravity_margin),
        ..Diagnostics::default()
    };
    let mut worst = -1.0;
    let mut q = quality;
    if let Some(q) = q.as_deref_mut() {
        q.clear();
        q.reserve(m);
    }
    for j in 0..m {
        let f = form(j);
        let r = ls(j);
        d.form_figure = d.form_figure.max(f);
        if let (Some(r), Some(best)) = (r, d.residual_figure.as_mut()) {
            *best = best.max(r);
        }
        let (v, test) = match r {
            Some(r) if r > f => (r, ConsistencyTest::Residual),
            _ => (f, ConsistencyTest::Form),
        };
        if v > worst {
            worst = v;
            d.worst_index = j * inp.stride;
            d.worst_test = test;
        }
        if let Some(q) = q.as_deref_mut() {
            q.push(v / FIGURE_LIMIT);
        }
    }
    d.worst_time = inp.t.get(d.worst_index).copied().unwrap_or(0.0);
    if !d.is_rigid() {
        let where_ = inp.lines.describe(d.worst_index);
        let what = match d.worst_test {
            ConsistencyTest::Form => format!(
                "sym P departs from hat(ω)² by {:.1} times what the noise (σ ≈ {:.3} m/s² per channel) and {:.1} % of |ω|² explain",
                d.form_figure,
                d.channel_noise,
                MODEL_TOLERANCE * 100.0
            ),
            ConsistencyTest::Residual => format!(
                "the readings depart from every rigid field by {:.1} times what the noise (σ ≈ {:.3} m/s² per channel) explains",
                d.residual_figure.unwrap_or(0.0),
                d.channel_noise,
            ),
        };
        let omega0 = if inp.integrate {
            ", or the ω(0) integrated from is wrong"
        } else {
            ""
        };
        d.warnings.push(format!(
            "the record does not fit a rigid motion: worst at t = {} s ({where_}), where {what}; likely causes: a sensor's position, orientation or scale in the array file is wrong, a sensor is loose or saturated{omega0}",
            gyrofree_record::describe_time(d.worst_time)
        ));
    }
    if let Some(fit) = inp.fit {
        // Only a rotation the data show above their noise has a sign worth warning about.
        let visible = observed_peak2.sqrt() > FIGURE_LIMIT * (sym_var.sqrt() + 1e-6);
        if fit.sign_evidence == SignEvidence::Undetermined && visible {
            d.warnings.push(format!(
                "{SIGN_WARNING}: neither α nor gravity fixes it (sign margin {:.3}; a steady spin about the vertical?), so ω may be mirrored; give ω at the first sample with the right sign (the omega0 option, rad/s, body frame)",
                fit.sign_margin
            ));
        }
    }
    d
}

/// The median of χ²_d over its mean d (Wilson–Hilferty: `(1 − 2/(9d))³`, within 1 % for d ≥ 1).
fn chi2_median_over_mean(d: usize) -> f64 {
    let d = d.max(1) as f64;
    (1.0 - 2.0 / (9.0 * d)).powi(3)
}
