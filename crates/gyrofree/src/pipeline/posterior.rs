//! The chain's posterior: the distribution of a reconstruction's errors for its method
//! (THEORY §8e) — the fused estimate's joint model, integrate's walk and drift, sqrt's
//! per-sample roots and offsets — from the record's noise and fits.

use super::{ArrayParts, Method, Pipeline};
use crate::uncertainty::{
    self, Posterior, SampleNoise,
    chain::{Model, RateRows},
};
use gyrofree_omega::fused::{FusedFit, SignEvidence};
use gyrofree_so3::{Mat3, Vec3};

/// What a method's posterior is built from.
pub(super) struct Inputs<'a> {
    pub(super) method: Method,
    pub(super) t: &'a [f64],
    /// The method's ω and α.
    pub(super) omega: &'a [Vec3],
    pub(super) alpha: &'a [Vec3],
    /// Per sample, whether Algorithm I took its root (sqrt; else ω was carried by ∫α).
    pub(super) trusted: &'a [bool],
    /// One sample's `(sym P, α, f*)` noise.
    pub(super) noise: SampleNoise,
    pub(super) observed: [bool; 6],
    /// Per channel, the projector's coefficients of (sym P, α, f*).
    pub(super) columns: &'a [[f64; 12]],
    pub(super) rates: Option<RateRows<'a>>,
    /// The fused fit of the method's own estimate (fused).
    pub(super) fitted: Option<&'a FusedFit>,
    /// The fused fit the record was judged against and its ω (integrate, sqrt: the level of the
    /// channels' biases).
    pub(super) judge: Option<(&'a FusedFit, &'a [Vec3])>,
}

/// The posterior of `m.method`'s estimate.
pub(super) fn of_method(m: &Inputs<'_>) -> Posterior {
    let noise = &m.noise;
    match m.method {
        Method::Fused => {
            let model = Model {
                t: m.t,
                omega: m.omega,
                sym_cov: noise.sym,
                alpha_cov: noise.alpha,
                observed: m.observed,
                rates: m.rates,
            };
            match m.fitted {
                Some(f) => uncertainty::fused(
                    &model,
                    noise,
                    &uncertainty::FitSummary {
                        margin: f.sign_margin,
                        sign_given: f.sign_evidence == SignEvidence::Hint,
                        samples: f.samples_used,
                        alpha_bias: f.alpha_bias,
                        sym_offset: f.sym_offset,
                        columns: m.columns,
                    },
                ),
                None => uncertainty::walk(noise, Mat3::zeros()),
            }
        }
        Method::Integrate => uncertainty::integrated(noise, m.t, m.judge, m.observed, m.columns),
        Method::Sqrt => uncertainty::square_root(
            (m.omega, m.alpha, m.trusted),
            noise,
            m.observed,
            m.t,
            m.judge,
            m.columns,
        ),
    }
}

impl Pipeline {
    /// The posterior of the method's estimate `omega` from the channels' white noise `levels`
    /// (and its own fit, or the fused fit it was judged against); for a record whose noise a
    /// filter correlated (nothing declared), the levels are the white noise's before the filter,
    /// and the outputs' white parts carry the filter (THEORY §8e).
    pub(super) fn posterior_of(
        &self,
        parts: &ArrayParts,
        levels: &[f64],
        (t, dt): (&[f64], Option<f64>),
        (omega, alpha, observed): (&[Vec3], &[Vec3], [bool; 6]),
        (fitted, judge): (Option<&FusedFit>, Option<&FusedFit>),
        rest_samples: usize,
    ) -> Posterior {
        let filtered = self
            .run
            .noise
            .shown_class
            .zip(dt)
            .filter(|_| self.run.noise.correlated)
            .map(|(ratio, dt)| (ratio / dt, dt));
        let rates = self.array.rates.as_ref().map(|setup| RateRows {
            directions: &setup.directions,
            valid: &self.run.rate_valid,
            noise_var: &self.run.rate_noise,
            bias_var: &setup.bias_var,
            rest: rest_samples,
        });
        let mut p = of_method(&Inputs {
            method: self.options.method,
            t,
            omega,
            alpha,
            trusted: &self.run.root_trusted,
            noise: SampleNoise::from_covariance(&parts.projector.output_covariance(levels)),
            observed,
            columns: parts.projector.columns(),
            rates,
            fitted,
            judge: judge.map(|f| (f, self.run.judge_omega.as_slice())),
        });
        if let Some((class, dt)) = filtered {
            p.push_filter(class, dt);
        }
        p
    }
}
