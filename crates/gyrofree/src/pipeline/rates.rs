//! Angular-rate sensors in the pipeline (FORMATS "Angular-rate sensors", THEORY §4c):
//!
//! - **rates only** — an array whose rate sensors observe all of ω and whose accelerometers
//!   determine only the specific force at one point (one triad: a mouthguard, a dummy head's CG
//!   triad): ω from the rate channels by least squares over the unsaturated ones, α by
//!   five-point central differences of ω (fourth order; three-point on non-uniform times), and
//!   the specific force at the reference point by the rigid transfer
//!   `a_ref = a_s + α × r + ω × (ω × r)` solved over every unclipped accelerometer channel;
//! - **fused with an array that observes α** — the fused estimator's smoother takes the rate rows
//!   (`gyrofree_omega::fused::RateInput`) and fits a bias per rate channel; saturated readings
//!   are left out and the array bridges their interval.
//!
//! Either way a saturated rate channel is reported: the interval, and whether the accelerometers
//! bridged it.

use super::Method;
use gyrofree_array::{ArrayGeometry, AxisSolver, Channel, RateChannel};
use gyrofree_record::LineMap;
use gyrofree_so3::{Vec3, hat, hat_squared};

/// The rate channels of an array, factored.
#[derive(Debug, Clone)]
pub(super) struct RateSetup {
    pub(super) channels: Vec<RateChannel>,
    pub(super) directions: Vec<Vec3>,
    /// Each channel's a-priori bias variance, (rad/s)² (the array file's `bias_sd`, squared).
    pub(super) bias_var: Vec<f64>,
    pub(super) solver: AxisSolver,
}

impl RateSetup {
    /// The rate channels of `geometry`, `None` when it has none.
    pub(super) fn new(geometry: &ArrayGeometry) -> Option<Self> {
        let channels = geometry.rate_channels().to_vec();
        if channels.is_empty() {
            return None;
        }
        Some(Self {
            directions: channels.iter().map(|c| c.direction).collect(),
            bias_var: channels.iter().map(|c| c.bias_sd * c.bias_sd).collect(),
            solver: AxisSolver::new(channels.iter().map(|c| c.direction).collect()),
            channels,
        })
    }

    /// Rate channels per sample.
    pub(super) fn len(&self) -> usize {
        self.channels.len()
    }

    /// Per reading, whether it carries information: not clipped
    /// ([`RateChannel::clipped`](gyrofree_array::RateChannel::clipped)). Returns, per channel, what clipped: `(samples, first sample,
    /// last sample, intervals)` (`samples` 0 when none), from the same pass.
    pub(super) fn valid_into(&self, rates: &[f64], valid: &mut Vec<bool>) -> Vec<Clipping> {
        let r = self.len();
        valid.clear();
        let mut clipping = vec![Clipping::default(); r];
        if self.channels.iter().all(|c| c.range.is_none()) {
            valid.resize(rates.len(), true);
            return clipping;
        }
        valid.reserve(rates.len());
        let mut previous = vec![true; r];
        for (k, row) in rates.chunks_exact(r).enumerate() {
            for (i, (v, c)) in row.iter().zip(&self.channels).enumerate() {
                let ok = !c.clipped(*v);
                valid.push(ok);
                if !ok {
                    let s = &mut clipping[i];
                    if s.samples == 0 {
                        s.first = k;
                    }
                    s.samples += 1;
                    s.last = k;
                    s.intervals += usize::from(previous[i]);
                }
                previous[i] = ok;
            }
        }
        clipping
    }
}

/// What one rate channel's saturation covered in a record.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Clipping {
    /// Samples at or beyond the range (0: none).
    pub(super) samples: usize,
    /// The first and the last of them.
    pub(super) first: usize,
    pub(super) last: usize,
    /// Separate runs of them.
    pub(super) intervals: usize,
}

/// The specific force at the reference point from accelerometers that determine it at one point
/// only, given ω and α: `m_k = n_k · (a_ref + (hat(α) + hat(ω)²) r_k)`, `r_k = X_k − ref`, solved by
/// least squares over the unclipped channels.
#[derive(Debug, Clone)]
pub(super) struct PointForce {
    /// The channels' directions, factored.
    solver: AxisSolver,
    offsets: Vec<Vec3>,
    /// The channels' ranges, m/s² (raw), gains and offsets, to find clipped readings.
    channels: Vec<Channel>,
}

impl PointForce {
    /// Factors the accelerometer channels of `geometry`; `None` when their directions do not
    /// span ℝ³ (then they determine the specific force nowhere).
    pub(super) fn new(geometry: &ArrayGeometry) -> Option<Self> {
        let reference = geometry.reference_point();
        let solver = Self::solver(geometry);
        solver.spans_all().then(|| Self {
            solver,
            offsets: geometry
                .channels()
                .iter()
                .map(|c| c.position - reference)
                .collect(),
            channels: geometry.channels().to_vec(),
        })
    }

    fn solver(geometry: &ArrayGeometry) -> AxisSolver {
        AxisSolver::new(geometry.channels().iter().map(|c| c.direction).collect())
    }

    /// The dimension the accelerometer directions of `geometry` span.
    pub(super) fn rank(geometry: &ArrayGeometry) -> usize {
        Self::solver(geometry).rank()
    }

    /// The specific force at the reference point for readings `m` (m/s², calibrated), ω and α;
    /// `None` when the unclipped channels no longer span ℝ³.
    fn solve(&self, m: &[f64], w: &Vec3, a: &Vec3) -> Option<Vec3> {
        let p = hat(a) + hat_squared(w);
        let c = &self.channels;
        self.solver.solve(
            |k| m[k] - c[k].direction.dot(&(p * self.offsets[k])),
            |k| !c[k].clipped(m[k]),
        )
    }
}

/// α from ω by differentiation: five-point central differences (fourth order) on uniform times
/// (one-sided five-point rules at the two first and last samples), three-point (second order)
/// on non-uniform times or fewer than five samples.
pub(super) fn differentiate(t: &[f64], w: &[Vec3], out: &mut Vec<Vec3>) {
    let n = t.len();
    out.clear();
    if n < 2 {
        out.resize(n, Vec3::zeros());
        return;
    }
    // Uniform as everything else in the pipeline calls times uniform (`SampleTimes`).
    let step = (n >= 5).then(|| super::shared::uniform_step(t)).flatten();
    let h = step.unwrap_or((t[n - 1] - t[0]) / (n - 1) as f64);
    if step.is_some() {
        let c = 1.0 / (12.0 * h);
        out.push((w[0] * -25.0 + w[1] * 48.0 - w[2] * 36.0 + w[3] * 16.0 - w[4] * 3.0) * c);
        out.push((w[0] * -3.0 - w[1] * 10.0 + w[2] * 18.0 - w[3] * 6.0 + w[4]) * c);
        for k in 2..n - 2 {
            out.push((w[k - 2] - w[k - 1] * 8.0 + w[k + 1] * 8.0 - w[k + 2]) * c);
        }
        let m = n - 1;
        out.push((w[m] * 3.0 + w[m - 1] * 10.0 - w[m - 2] * 18.0 + w[m - 3] * 6.0 - w[m - 4]) * c);
        out.push(
            (w[m] * 25.0 - w[m - 1] * 48.0 + w[m - 2] * 36.0 - w[m - 3] * 16.0 + w[m - 4] * 3.0)
                * c,
        );
        return;
    }
    // Three-point Lagrange derivative at every sample (the end ones one-sided).
    let d3 = |i0: usize, at: usize| {
        let (x0, x1, x2) = (t[i0], t[i0 + 1], t[i0 + 2]);
        let x = t[at];
        let l0 = (2.0 * x - x1 - x2) / ((x0 - x1) * (x0 - x2));
        let l1 = (2.0 * x - x0 - x2) / ((x1 - x0) * (x1 - x2));
        let l2 = (2.0 * x - x0 - x1) / ((x2 - x0) * (x2 - x1));
        w[i0] * l0 + w[i0 + 1] * l1 + w[i0 + 2] * l2
    };
    if n == 2 {
        let d = (w[1] - w[0]) / (t[1] - t[0]);
        out.extend([d, d]);
        return;
    }
    for k in 0..n {
        let i0 = k.saturating_sub(1).min(n - 3);
        out.push(d3(i0, k));
    }
}

/// The rate channels' warnings of a record: which saturated, and — where the fused method used
/// them (`unused_by` `None`) — whether they disagree with the array beyond their noise (ω and
/// the fitted `biases`); otherwise that the method `unused_by` did not use them.
pub(super) fn rate_warnings(
    setup: &RateSetup,
    clipping: &[Clipping],
    (rates, valid, noise_var): (&[f64], &[bool], &[f64]),
    (omega, biases): (&[Vec3], &[f64]),
    (t, lines): (&[f64], &LineMap),
    unused_by: Option<Method>,
) -> Vec<String> {
    let mut out = saturation_warnings(setup, clipping, t, lines, unused_by.is_none());
    match unused_by {
        None => out.extend(disagreement(setup, rates, valid, omega, biases, noise_var)),
        Some(method) => out.push(format!(
            "the rate channels are not used by the {} method: ω comes from the accelerometers alone (the fused method uses them)",
            method.name()
        )),
    }
    out
}

/// The saturation warnings of the rate channels, one per channel that clips: its column, the
/// interval (times and the first line), the samples clipped, the range, and whether the
/// accelerometers bridged it.
fn saturation_warnings(
    setup: &RateSetup,
    clipping: &[Clipping],
    t: &[f64],
    lines: &LineMap,
    bridged: bool,
) -> Vec<String> {
    let mut out = Vec::new();
    for (c, s) in setup.channels.iter().zip(clipping) {
        if s.samples == 0 {
            continue;
        }
        let range = c.range.unwrap_or(f64::INFINITY);
        out.push(format!(
            "rate channel {} saturates ({} of {} samples at or beyond its range, {:.4} rad/s) between t = {} s and t = {} s ({}, {} interval{}): {}",
            c.column,
            s.samples,
            t.len(),
            range,
            t[s.first],
            t[s.last],
            lines.describe(s.first),
            s.intervals,
            if s.intervals == 1 { "" } else { "s" },
            if bridged {
                "ω there comes from the accelerometer array"
            } else {
                "not bridged (the accelerometers do not determine α): ω there is the clipped reading, a lower bound of its magnitude"
            }
        ));
    }
    out
}

/// The rate-only chain's per-sample outputs: ω, α and the specific force at the reference point.
pub(super) struct RateOnly<'a> {
    pub(super) setup: &'a RateSetup,
    pub(super) point: &'a PointForce,
}

impl RateOnly<'_> {
    /// ω (least squares over the valid channels; the clipped readings themselves where the valid
    /// ones do not span ℝ³), then α, then the specific force. An error gives the first sample
    /// whose unclipped accelerometer channels do not span ℝ³.
    pub(super) fn run(
        &self,
        t: &[f64],
        values: &[f64],
        rates: &[f64],
        valid: &[bool],
        (omega, alpha, acc): (&mut Vec<Vec3>, &mut Vec<Vec3>, &mut Vec<Vec3>),
    ) -> Result<(), usize> {
        let r = self.setup.len();
        let k = self.point.channels.len();
        omega.clear();
        omega.reserve(t.len());
        for (row, ok) in rates.chunks_exact(r).zip(valid.chunks_exact(r)) {
            let w = self
                .setup
                .solver
                .solve(|i| row[i], |i| ok[i])
                .or_else(|| self.setup.solver.solve(|i| row[i], |_| true))
                .unwrap_or_else(Vec3::zeros);
            omega.push(w);
        }
        differentiate(t, omega, alpha);
        acc.clear();
        acc.reserve(t.len());
        for (s, m) in values.chunks_exact(k).enumerate() {
            let f = self.point.solve(m, &omega[s], &alpha[s]).ok_or(s)?;
            acc.push(f);
        }
        Ok(())
    }
}

/// The disagreement test's false-alarm chance on a correct record, all rate channels together.
pub(super) const DISAGREEMENT_FALSE_ALARM: f64 = crate::health::FALSE_ALARM;

/// The relative variance of a white-noise variance estimated as the median of `m` squared
/// second differences is this over `m` (the median's asymptotic variance for χ²₁,
/// `p(1 − p) / (f(q)² q²)` at the median `q`, doubled for the correlation −2/3 of neighbouring
/// second differences).
pub(super) const MEDIAN_VARIANCE_SPREAD: f64 = 2.0 * 5.44;

/// The warning that a rate channel disagrees with the array beyond what both know: per channel
/// the residual `r − n·ω − b` of the joint estimate (ω and the biases fitted with the array's
/// information weighed against the gyroscope's noise and bias prior, so where the array knows
/// little ω follows the gyroscope and the residual is its noise) over its valid readings (at
/// most [`crate::diagnostics::DIAGNOSTIC_SAMPLES`], evenly spaced), as `Σ e² / σ²` — a χ²
/// variable of as many degrees as readings on a correct record —, above its threshold for
/// [`DISAGREEMENT_FALSE_ALARM`] (shared by the channels), widened by the uncertainty of σ²
/// itself (estimated from the channel's own readings, [`MEDIAN_VARIANCE_SPREAD`]), and above
/// 1 % of the channel's largest valid |reading| (the model's own tolerance).
fn disagreement(
    setup: &RateSetup,
    rates: &[f64],
    valid: &[bool],
    omega: &[Vec3],
    biases: &[f64],
    noise_var: &[f64],
) -> Option<String> {
    let r = setup.len();
    // Per channel Σe², the count and the largest valid |reading|, over at most
    // DIAGNOSTIC_SAMPLES evenly spaced samples (an RMS needs no more).
    let mut acc = vec![(0.0, 0usize, 0.0f64); r];
    let step = omega
        .len()
        .div_ceil(crate::diagnostics::DIAGNOSTIC_SAMPLES)
        .max(1);
    for (k, w) in omega.iter().enumerate().step_by(step) {
        for (i, a) in acc.iter_mut().enumerate() {
            if valid[k * r + i] {
                let x = rates[k * r + i];
                let e = x - setup.directions[i].dot(w) - biases.get(i).copied().unwrap_or(0.0);
                a.0 += e * e;
                a.1 += 1;
                a.2 = a.2.max(x.abs());
            }
        }
    }
    let mut worst: Option<(usize, f64, f64)> = None;
    let p = DISAGREEMENT_FALSE_ALARM / r as f64;
    let z = gyrofree_stats::chi2_quantile(1, 2.0 * p).sqrt();
    let n = omega.len();
    for (i, &(sum2, count, top)) in acc.iter().enumerate() {
        if count == 0 {
            continue;
        }
        let var = noise_var[i];
        let triples = n
            .saturating_sub(2)
            .clamp(1, gyrofree_omega::fused::RATE_NOISE_SAMPLES);
        let widen = 1.0 + z * (MEDIAN_VARIANCE_SPREAD / triples as f64).sqrt();
        let limit = gyrofree_stats::chi2_quantile(count, p) * widen;
        let rms = (sum2 / count as f64).sqrt();
        let figure = (sum2 / var.max(f64::MIN_POSITIVE) / limit).min(rms / (0.01 * top));
        if figure > 1.0 && worst.is_none_or(|(_, f, _)| figure > f) {
            worst = Some((i, figure, rms));
        }
    }
    let (i, _, rms) = worst?;
    Some(format!(
        "the rate channel {} disagrees with the accelerometer array beyond its noise (RMS residual {:.4} rad/s against a noise of {:.4} rad/s): wrong rate axes or a wrong rate_unit in the array file are the usual cause",
        setup.channels[i].column,
        rms,
        noise_var[i].sqrt()
    ))
}

/// Each rate channel's bias measured on the record's first `rest` samples (the body at rest:
/// ω = 0), the mean of its valid readings there, with that mean's variance (its noise
/// variance `noise` over their count); `None` without a rest, or when a channel has no valid
/// reading in it.
fn rest_biases(
    setup: &RateSetup,
    (rates, valid, noise): (&[f64], &[bool], &[f64]),
    rest: usize,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let r = setup.len();
    if rest == 0 || r == 0 || rates.len() < rest * r || valid.len() < rest * r || noise.len() < r {
        return None;
    }
    (0..r)
        .map(|i| {
            let (sum, count) = (0..rest)
                .filter(|&s| valid[s * r + i])
                .fold((0.0, 0usize), |(a, c), s| (a + rates[s * r + i], c + 1));
            (count > 0).then(|| (sum / count as f64, noise[i] / count as f64))
        })
        .collect::<Option<Vec<_>>>()
        .map(|v| v.into_iter().unzip())
}

impl super::Pipeline {
    /// The chain of an array whose rate sensors give ω and whose accelerometers give the
    /// specific force at one point.
    pub(super) fn rate_only_chain(
        &mut self,
        values: &[f64],
        rates: &[f64],
        out: &mut super::Reconstruction,
    ) -> Result<(), crate::Error> {
        use crate::Error;
        let (Some(setup), Some(point)) = (&self.array.rates, &self.array.point) else {
            return Err(Error::Unobservable {
                path: None,
                message: "the array has neither accelerometers that determine α nor rate sensors that observe ω".into(),
            });
        };
        let k = &mut out.kinematics;
        let n = k.t.len();
        let dt = super::shared::uniform_step(&k.t);
        let mut noise = crate::noise::NoiseModel::default();
        noise.estimate(values, self.array.accel_channels, dt, &mut self.run.scratch);
        // Where the record starts at rest the rate channels read their biases there: measured,
        // they leave the noise of their mean, not the a-priori bias, in ω.
        let rest = self.rest_samples((values, &noise.yardstick), rates, dt);
        let (measured, bias_var) = rest_biases(
            setup,
            (rates, &self.run.rate_valid, &self.run.rate_noise),
            rest,
        )
        .map_or_else(|| (None, setup.bias_var.clone()), |(b, v)| (Some(b), v));
        let unbiased: Option<Vec<f64>> = measured.map(|b| {
            rates
                .chunks_exact(setup.len())
                .flat_map(|row| row.iter().zip(&b).map(|(x, bi)| x - bi))
                .collect()
        });
        let chain = RateOnly { setup, point };
        chain
            .run(
                &k.t,
                values,
                unbiased.as_deref().unwrap_or(rates),
                &self.run.rate_valid,
                (&mut k.omega, &mut k.alpha, &mut k.acc),
            )
            .map_err(|s| Error::ClippedAccelerometers {
                path: None,
                where_: k.lines.describe(s),
                t: k.t[s],
            })?;
        let mut integ = gyrofree_omega::orientation::OrientationIntegrator::new(self.options.order);
        k.orientation.clear();
        k.orientation.reserve(n);
        for ((&tk, w), a) in k.t.iter().zip(&k.omega).zip(&k.alpha) {
            k.orientation.push(integ.push_quaternion(tk, w, a));
        }
        // No redundancy to test a rigid motion against: the quality is 0 throughout.
        k.quality = (!self.options.skip_quality).then(|| vec![0.0; n]);
        let mut warnings =
            saturation_warnings(setup, &self.run.rate_clipping, &k.t, &k.lines, false);
        if self.options.method != super::Method::Fused {
            warnings.push(format!(
                "the {} method is not used: ω comes from the rate sensors (the accelerometers do not determine α)",
                self.options.method.name()
            ));
        }
        out.diagnostics = crate::diagnostics::Diagnostics {
            channel_noise: noise.rms(),
            examined: n,
            warnings,
            ..crate::diagnostics::Diagnostics::default()
        };
        out.sign_margin = None;
        out.posterior = self.options.uncertainty.then(|| {
            let rows = crate::uncertainty::chain::RateRows {
                directions: &setup.directions,
                valid: &self.run.rate_valid,
                noise_var: &self.run.rate_noise,
                bias_var: &bias_var,
                rest,
            };
            let sigma = super::shared::floored(&noise.sigma);
            let var = sigma.iter().map(|s| s * s).sum::<f64>() / sigma.len().max(1) as f64;
            crate::uncertainty::rate_only(&rows, n, Vec3::repeat(var))
        });
        k.sd = out.posterior.as_ref().map(|p| p.standard_deviations(&k.t));
        super::check_finite(k)
    }
}
