//! The reconstruction chain of one record, in order:
//!
//! 0. the channels' noise model (white level, quantisation step, filter) and the saturated
//!    accelerometer channels, from the raw readings;
//! 1. [`Plan`]: what the method and the array need kept (sym P for all samples or only at the
//!    examined ones, the fused method streaming or not) — a record with saturated channels
//!    under the fused method keeps sym P for all and does not stream;
//! 2. `examine`: the diagnostics' inputs from the raw readings (the redundant-channel residual,
//!    sym P at the examined samples);
//! 3. `project`: the readings through the projected kernel once (sym P, α and the specific
//!    force at the reference point), the fused method's first pass fed on the way, overflows
//!    refused at their first sample; the readings are released after it;
//! 4. `estimate`: ω and the orientation by the chosen method;
//! 5. `complete`: a partial array's specific force completed from hat(ω)²;
//! 6. the diagnostics and the quality column (the record's consistency test and, when it fails,
//!    the isolation of `isolate.rs`, after the chain), then the final finiteness check.

use super::clipping;
use super::judge::{judge_fit, observed_offset};
use super::rates::rate_warnings;
use super::shared::{floored, recorder, uniform_step};
use super::{
    ArrayParts, Method, Options, Pipeline, Reconstruction, check_finite, overflows, overflows3,
};
use crate::Error;
use crate::diagnostics::DIAGNOSTIC_SAMPLES;
use crate::uncertainty;
use gyrofree_array::SampleProjector;
use gyrofree_omega::fused::{
    FusedFit, FusedOptions, FusedRecorder, FusedSeries, FusedWorkspace, RateInput,
    fused_partial_with_rates, rate_noise,
};
use gyrofree_omega::integrate::cumulative_into;
use gyrofree_omega::orientation::OrientationIntegrator;
use gyrofree_omega::sqrt::sqrt_record_into;
use gyrofree_record::{Kinematics, LineMap};
use gyrofree_so3::{Sym3, Vec3};
use std::borrow::Cow;

/// What one record's run keeps, decided from the method and the array after the noise pass (and
/// widened when the record has saturated channels), before the kernel pass.
#[derive(Debug, Clone, Copy)]
struct Plan {
    /// A partial array (sym P not fully observed: completed from hat(ω)²).
    partial: bool,
    /// The sym-P components the array observes.
    observed: [bool; 6],
    /// The fused method on a complete array: samples go straight into its first pass.
    streaming: bool,
    /// sym P is kept for every sample (the quality column, or a method that needs it).
    keep_sym: bool,
    /// Every `stride`-th sample is examined by the diagnostics.
    stride: usize,
}

/// What [`Pipeline::prepare`] found before the kernel pass.
struct Prepared {
    /// The uniform sampling step (`None`: not uniform).
    dt: Option<f64>,
    /// The saturated accelerometer channels.
    clipped: Option<clipping::Clipped>,
    /// The channels' white noise for the uncertainty (when asked).
    levels: Option<Vec<f64>>,
    plan: Plan,
    /// The fused method on a complete array solves the clipped samples again.
    fix_clipped: bool,
}

/// What [`Pipeline::estimate_omega`] gives: the fused fit (fused method), whether the pass
/// checked the outputs finite, and the clipped samples the unclipped channels left undetermined.
struct Estimated {
    fitted: Option<FusedFit>,
    checked_in_pass: Option<bool>,
    undetermined: usize,
}

/// The fused estimator's options in the chain: no quality of its own (the pipeline's comes from
/// the diagnostics), the given ω(0) as the hint of its sign.
fn fused_options(options: &Options) -> FusedOptions {
    FusedOptions {
        quality: false,
        omega0_hint: options.omega0,
        ..FusedOptions::default()
    }
}

/// The rate rows of the fused estimator (`None` without rate channels).
fn rate_input<'a>(
    setup: Option<&'a super::rates::RateSetup>,
    (values, valid, noise_var): (&'a [f64], &'a [bool], &'a [f64]),
    rest: usize,
) -> Option<RateInput<'a>> {
    setup.map(|setup| RateInput {
        directions: &setup.directions,
        values,
        valid,
        noise_var,
        bias_var: &setup.bias_var,
        rest,
    })
}

/// The per-sample outputs the stages write (the kinematics' columns but its times).
struct Series<'a> {
    omega: &'a mut Vec<Vec3>,
    alpha: &'a mut Vec<Vec3>,
    orientation: &'a mut Vec<[f64; 4]>,
    acc: &'a mut Vec<Vec3>,
}

/// Where ω comes from, with what each estimator borrows for the projection pass. One lives on
/// the stack per run: boxing the large variant would allocate on every record (the reused
/// pipeline allocates nothing).
#[allow(clippy::large_enum_variant)]
enum Estimator<'a> {
    /// The fused estimator fed during the projection (complete arrays).
    Streaming(FusedRecorder<'a>),
    /// The fused estimator on stored sym P (partial arrays).
    Partial(&'a mut FusedWorkspace),
    /// Algorithm II or I (its scratch, and which samples Algorithm I took the root of).
    Plain(&'a mut Vec<f64>, &'a mut Vec<bool>),
}

impl Pipeline {
    /// The chain on a record whose times are already in `out.kinematics.t`, with its rate
    /// readings `rates` (empty without rate sensors).
    pub(super) fn chain(
        &mut self,
        values: Cow<'_, [f64]>,
        rates: &[f64],
        out: &mut Reconstruction,
    ) -> Result<(), Error> {
        // A rate reading past VALUE_LIMIT (1e300 rad/s, say) is refused at its own sample, before
        // differences or the smoother spread it to its neighbours.
        if let Some(i) = rates.iter().position(|&x| overflows(x)) {
            let s = i / self.rate_channels().max(1);
            let k = &out.kinematics;
            return Err(Error::NonFinite {
                path: None,
                where_: k.lines.describe(s),
                t: k.t[s],
                quantity: "an angular-rate reading",
            });
        }
        // The rate channels' gains and offsets, where the array has some: the one place.
        let mut calibrated_rates = std::mem::take(&mut self.run.calibrated_rates);
        let rates = if self.array.calibrates.1 {
            calibrated_rates.clear();
            calibrated_rates.extend_from_slice(rates);
            self.array.geometry.calibrate_rates(&mut calibrated_rates);
            &calibrated_rates
        } else {
            rates
        };
        let result = self.chain_calibrated(values, rates, out);
        self.run.calibrated_rates = calibrated_rates;
        result
    }

    /// [`Pipeline::chain`] on calibrated rate readings.
    fn chain_calibrated(
        &mut self,
        values: Cow<'_, [f64]>,
        rates: &[f64],
        out: &mut Reconstruction,
    ) -> Result<(), Error> {
        match &self.array.rates {
            Some(setup) => {
                self.run.rate_clipping = setup.valid_into(rates, &mut self.run.rate_valid);
                self.run.rate_noise = rate_noise(rates, &self.run.rate_valid, setup.len());
            }
            None => {
                self.run.rate_valid.clear();
                self.run.rate_noise.clear();
                self.run.rate_clipping.clear();
            }
        }
        let Some(parts) = self.array.parts.take() else {
            return self.rate_only_chain(&values, rates, out);
        };
        let result = self.array_chain(&parts, values, rates, out);
        self.array.parts = Some(parts);
        result
    }

    /// The chain of an array that determines α (with its rate rows, if any, in the fused
    /// estimator): the record examined ([`Pipeline::prepare`]), projected, ω estimated (the
    /// clipped samples solved again), then judged, its posterior and its warnings.
    fn array_chain(
        &mut self,
        parts: &ArrayParts,
        values: Cow<'_, [f64]>,
        rates: &[f64],
        out: &mut Reconstruction,
    ) -> Result<(), Error> {
        let options = self.options;
        let Prepared {
            dt,
            clipped,
            levels,
            plan,
            fix_clipped,
        } = self.prepare(parts, &values, rates, &out.kinematics.t)?;
        let Reconstruction {
            kinematics: k,
            diagnostics: out_diagnostics,
            sign_margin,
            posterior,
            offsets,
        } = out;
        *sign_margin = None;
        let Kinematics {
            t,
            omega,
            alpha,
            orientation,
            acc,
            quality,
            lines,
            sd,
            ..
        } = k;
        let mut series = Series {
            omega,
            alpha,
            orientation,
            acc,
        };
        let mut q = quality.take().unwrap_or_default();
        q.clear();
        let fopts = fused_options(&options);
        // Where the record starts at rest, ω = 0 there measures the rate biases.
        let rest_samples = self.rest_samples((&values, &self.run.noise.yardstick), rates, dt);
        // The fused method uses the rate rows on every array it runs on.
        let fuses_rates = options.method == Method::Fused && self.array.rates.is_some();
        let Estimated {
            fitted,
            checked_in_pass,
            undetermined,
        } = self.estimate_omega(
            parts,
            values,
            (rates, rest_samples),
            (plan, clipped.as_ref().filter(|_| fix_clipped)),
            (t, lines),
            &mut series,
            &mut q,
            &fopts,
        )?;
        *sign_margin = fitted.as_ref().map(|f| f.sign_margin);
        *offsets = fitted.as_ref().map(|f| {
            // The rate biases the fused method's smoother fitted.
            let fw = &self.run.fused;
            let biases = fuses_rates.then(|| (fw.rate_biases(), fw.rate_bias_sds()));
            super::Offsets::of_fit(f, biases, rest_samples)
        });
        if plan.partial {
            complete(&parts.projector, &mut series);
        }
        // The record is judged against the best rigid motion its readings allow — the fused
        // estimate — whatever method gave the output (Algorithms I and II leave the channel
        // biases in ω, which the judgement of the readings must not blame on them). A record of
        // another method is judged against a fused fit of its own (whose constants also give
        // the channels' bias level an integration carries into ω unseen).
        let judge_fit = self.judge_fit_of(
            plan.partial.then_some((plan.observed, &series.acc[..])),
            (t, series.alpha),
            (rates, rest_samples),
            &fopts,
        )?;
        *out_diagnostics = self.diagnose_record(
            parts,
            (plan.stride, plan.observed, plan.keep_sym),
            (
                series.omega,
                observed_offset(fitted.as_ref(), plan.observed),
            ),
            judge_fit.as_ref(),
            clipped.as_ref(),
            (t, lines, dt),
            fitted.as_ref(),
            (!options.skip_quality).then_some(&mut q),
        );
        *quality = (!options.skip_quality).then_some(q);
        *posterior = levels.map(|levels| {
            self.posterior_of(
                parts,
                &levels,
                (t, dt),
                (series.omega, series.alpha, plan.observed),
                (fitted.as_ref(), judge_fit.as_ref()),
                rest_samples,
            )
        });
        *sd = posterior.as_ref().map(|p| p.standard_deviations(t));
        self.push_warnings(
            &mut out_diagnostics.warnings,
            clipped.as_ref().map(|c| (c, fix_clipped, undetermined)),
            (t, lines),
            (rates, series.omega),
        );
        if checked_in_pass == Some(false) && !plan.partial && k.quality.is_none() && !fix_clipped {
            return Ok(());
        }
        check_finite(k)
    }

    /// Stage 0: the channels' noise first (its quantisation steps tell a rail from a repeated
    /// value), then the saturated accelerometer channels, as the plan depends on them (the
    /// fused method on a complete array leaves them out, which needs sym P kept); the white
    /// noise levels of the uncertainty; the plan; the examined samples (readings, times, rate
    /// rows) and the rails.
    fn prepare(
        &mut self,
        parts: &ArrayParts,
        values: &[f64],
        rates: &[f64],
        t: &[f64],
    ) -> Result<Prepared, Error> {
        let options = self.options;
        let dt = uniform_step(t);
        self.run.noise.estimate(
            values,
            parts.reconstructor.channels(),
            dt,
            &mut self.run.scratch,
        );
        // A filter the noise shows: a rail it rounded off is flat beyond that noise.
        let reach = self.run.noise.filtered_levels(&mut self.run.flat_sd);
        let smoothed = reach.map(|reach| {
            let (sd4, sd) = self.run.flat_sd.split_at(self.run.noise.yardstick.len());
            clipping::Smoothed { sd4, sd, reach }
        });
        let clipped = clipping::detect(
            values,
            &self.array.accel,
            (&self.run.noise.step, smoothed.as_ref()),
            &mut self.run.clip_scratch,
        );
        // The channels' white noise for the uncertainty (THEORY §8e): from fourth differences,
        // which a smooth motion does not reach, or — for noise a filter correlated — the noise
        // model's level before the filter (its yardstick).
        let levels = options.uncertainty.then(|| {
            if self.run.noise.correlated {
                floored(&self.run.noise.yardstick)
            } else {
                uncertainty::channel_levels(values, parts.reconstructor.channels())
            }
        });
        let mut plan = self.plan(parts, t.len())?;
        let fix_clipped = clipped.is_some() && options.method == Method::Fused && !plan.partial;
        if fix_clipped {
            plan = Plan {
                streaming: false,
                keep_sym: true,
                stride: 1,
                ..plan
            };
        }
        self.examine(parts, values, plan)?;
        let rc = self.rate_channels();
        self.run.diag_times.clear();
        self.run.diag_times.extend(t.iter().step_by(plan.stride));
        self.run.diag_rates.clear();
        if rc > 0 {
            for row in rates.chunks_exact(rc).step_by(plan.stride) {
                self.run.diag_rates.extend_from_slice(row);
            }
        }
        super::isolate::rail_spans(
            &mut self.run.rails,
            clipped.as_ref(),
            values,
            self.array.accel.len(),
        );
        Ok(Prepared {
            dt,
            clipped,
            levels,
            plan,
            fix_clipped,
        })
    }

    /// Stages 3 and 4: the kernel pass into the estimator the plan chose — the clipped samples
    /// (`clipped`, when the fused method solves them again) solved again first —, then ω (and
    /// the clipped samples' final α and specific force from it).
    #[allow(clippy::too_many_arguments)]
    fn estimate_omega(
        &mut self,
        parts: &ArrayParts,
        values: Cow<'_, [f64]>,
        (rates, rest_samples): (&[f64], usize),
        (plan, clipped): (Plan, Option<&clipping::Clipped>),
        (t, lines): (&[f64], &LineMap),
        series: &mut Series<'_>,
        q: &mut Vec<f64>,
        fopts: &FusedOptions,
    ) -> Result<Estimated, Error> {
        let options = self.options;
        let rate_input = rate_input(
            self.array.rates.as_ref(),
            (rates, &self.run.rate_valid, &self.run.rate_noise),
            rest_samples,
        );
        let fix_clipped = clipped.is_some();
        let mut estimator = if fix_clipped {
            // Fed after the clipped samples are solved again (below).
            Estimator::Plain(&mut self.run.scratch, &mut self.run.root_trusted)
        } else if plan.streaming {
            Estimator::Streaming(recorder(t, fopts, &mut self.run.fused, rate_input, None)?)
        } else if options.method == Method::Fused {
            Estimator::Partial(&mut self.run.fused)
        } else {
            Estimator::Plain(&mut self.run.scratch, &mut self.run.root_trusted)
        };
        project(
            &parts.projector,
            &values,
            plan,
            &mut estimator,
            (t, lines),
            series,
            &mut self.run.sym_p,
        )?;
        let mut undetermined = 0;
        let mut clip_rows = Vec::new();
        if let Some(c) = clipped {
            let k_ch = self.array.accel.len();
            for (s, _) in &c.samples {
                clip_rows.extend_from_slice(&values[s * k_ch..(s + 1) * k_ch]);
            }
        }
        drop(values);
        if let Some(c) = clipped {
            undetermined = clipping::refit(
                c,
                &clipping::Refit {
                    t,
                    fopts,
                    rates: rate_input,
                    channels: &self.array.accel,
                    rows: &clip_rows,
                    reference_point: &self.array.reference_point,
                },
                &mut self.run.fused,
                &mut self.run.sym_p,
                series.alpha,
                series.acc,
            )?;
            let stored = Some((self.run.sym_p.as_slice(), series.alpha.as_slice()));
            estimator =
                Estimator::Streaming(recorder(t, fopts, &mut self.run.fused, rate_input, stored)?);
        }
        let mut integ = OrientationIntegrator::new(options.order);
        let (fitted, checked_in_pass) = estimate(
            estimator,
            t,
            series,
            &self.run.sym_p,
            q,
            plan.observed,
            fopts,
            options,
            &mut integ,
            rate_input,
        )?;
        if let (Some(c), Some(f)) = (clipped, &fitted) {
            // The final ω gives the final α (bias removed, as elsewhere) and specific force.
            clipping::resolve(
                c,
                &self.array.accel,
                &clip_rows,
                series.omega,
                &Sym3::from_mat(&f.sym_offset),
                &self.array.reference_point,
                f.alpha_bias,
                series.alpha,
                None,
                series.acc,
            );
        }
        Ok(Estimated {
            fitted,
            checked_in_pass,
            undetermined,
        })
    }

    /// The record is judged against the best rigid motion its readings allow — the fused
    /// estimate — whatever method gave the output (Algorithms I and II leave the channel biases
    /// in ω, which the judgement of the readings must not blame on them): a record of another
    /// method on a complete array gets a fused fit of its own from its stored sym P and α
    /// (whose constants also give the channels' bias level an integration carries into ω
    /// unseen), its ω into the workspace; a partial array's (`partial`: its observed sym-P
    /// components and specific force) is its fused partial fit; `None` for the fused method or
    /// when that fit fails.
    fn judge_fit_of(
        &mut self,
        partial: Option<([bool; 6], &[Vec3])>,
        (t, alpha): (&[f64], &[Vec3]),
        (rates, rest_samples): (&[f64], usize),
        fopts: &FusedOptions,
    ) -> Result<Option<FusedFit>, Error> {
        if self.options.method == Method::Fused
            || t.len() < gyrofree_omega::fused::MIN_FUSED_SAMPLES
            || self.run.sym_p.len() != t.len()
        {
            return Ok(None);
        }
        judge_fit(
            (t, &self.run.sym_p, alpha),
            partial,
            (
                fopts,
                rate_input(
                    self.array.rates.as_ref(),
                    (rates, &self.run.rate_valid, &self.run.rate_noise),
                    rest_samples,
                ),
            ),
            &mut self.run.fused,
            (
                &mut self.run.judge_alpha,
                &mut self.run.judge_omega,
                &mut self.run.judge_quality,
            ),
        )
    }

    /// The record's warnings of saturation: the accelerometer channels' (`clipped`, whether
    /// the fused method solved them again and how many samples stayed undetermined) and the
    /// rate channels' (with their disagreement with the array, where the fused method used them).
    fn push_warnings(
        &self,
        warnings: &mut Vec<String>,
        clipped: Option<(&clipping::Clipped, bool, usize)>,
        (t, lines): (&[f64], &LineMap),
        (rates, omega): (&[f64], &[Vec3]),
    ) {
        if let Some((c, fix_clipped, undetermined)) = clipped {
            let first = c.samples.first().map_or(0, |x| x.0);
            warnings.push(clipping::warning(
                c,
                &self.array.accel,
                t,
                &lines.describe(first),
                fix_clipped,
                undetermined,
            ));
        }
        if let Some(setup) = &self.array.rates {
            let method = self.options.method;
            warnings.extend(rate_warnings(
                setup,
                &self.run.rate_clipping,
                (rates, &self.run.rate_valid, &self.run.rate_noise),
                (omega, self.run.fused.rate_biases()),
                (t, lines),
                // The fused method uses them; any other does not.
                Some(method).filter(|&m| m != Method::Fused),
            ));
        }
    }

    /// Stage 1: what the run keeps. A partial array cannot take Algorithm I.
    fn plan(&self, parts: &ArrayParts, n: usize) -> Result<Plan, Error> {
        let method = self.options.method;
        let partial = parts.projector.is_partial();
        if partial && method == Method::Sqrt {
            return Err(Error::PartialArray {
                path: None,
                method,
                observable: parts.reconstructor.observability(),
            });
        }
        let streaming = method == Method::Fused && !partial;
        // Every sample examined: sym P is kept as the estimator forms it (not formed again).
        let keep_sym =
            !self.options.skip_quality || !streaming || self.options.examine_every_sample;
        let stride = if keep_sym {
            1
        } else {
            n.div_ceil(DIAGNOSTIC_SAMPLES).max(1)
        };
        Ok(Plan {
            partial,
            observed: parts.reconstructor.observability().sym_p,
            streaming,
            keep_sym,
            stride,
        })
    }

    /// Stage 2: the diagnostics' inputs from the raw readings (the noise per channel is estimated
    /// before the plan): for arrays
    /// with redundant channels the part no rigid field explains, at the examined samples; sym P
    /// there when it is not kept for all (one row each, so the record's pass stays as it is).
    fn examine(&mut self, parts: &ArrayParts, values: &[f64], plan: Plan) -> Result<(), Error> {
        let k_ch = parts.reconstructor.channels();
        self.run.diag_rows.clear();
        for row in values.chunks_exact(k_ch).step_by(plan.stride) {
            self.run.diag_rows.extend_from_slice(row);
        }
        self.run.diag_stride = plan.stride;
        let diag_sym = &mut self.run.diag_sym;
        diag_sym.clear();
        if !plan.keep_sym {
            for row in values.chunks_exact(k_ch).step_by(plan.stride) {
                parts
                    .projector
                    .project_each(row, |s, _, _| diag_sym.push(s))
                    .map_err(Error::array)?;
            }
        }
        Ok(())
    }
}

/// Stage 3: the kernel pass. α and the specific force go to `k`, sym P to `sym_p` when the plan
/// keeps it, every sample to a streaming estimator. Readings so large that the field overflows
/// (1e300 m/s², say) are refused at the first such sample, before the estimators spread the
/// overflow over the record.
fn project(
    projector: &SampleProjector,
    values: &[f64],
    plan: Plan,
    estimator: &mut Estimator<'_>,
    (t, lines): (&[f64], &LineMap),
    series: &mut Series<'_>,
    sym_p: &mut Vec<Sym3>,
) -> Result<(), Error> {
    let n = t.len();
    let (alpha, acc) = (&mut *series.alpha, &mut *series.acc);
    alpha.clear();
    alpha.reserve(n);
    acc.clear();
    acc.reserve(n);
    sym_p.clear();
    if plan.keep_sym {
        sym_p.reserve(n);
    }
    let mut recorder = match estimator {
        Estimator::Streaming(r) => Some(r),
        _ => None,
    };
    let mut any_big = false;
    projector
        .project_each(values, |s, a, f| {
            if let Some(r) = recorder.as_mut() {
                r.push(&s, &a);
            }
            // The overflow search below only runs when this pass met an overflow.
            any_big |= overflows3(&a) | overflows3(&f);
            alpha.push(a);
            acc.push(f);
            if plan.keep_sym {
                any_big |= s.components().iter().fold(false, |b, &x| b | overflows(x));
                sym_p.push(s);
            }
        })
        .map_err(Error::array)?;
    if !any_big {
        return Ok(());
    }
    let big = |v: &Vec3| v.iter().any(|x| overflows(*x));
    let first = (0..n).find(|&i| {
        big(&alpha[i])
            || big(&acc[i])
            || sym_p
                .get(i)
                .is_some_and(|s| s.components().iter().any(|x| overflows(*x)))
    });
    match first {
        Some(i) => Err(overflow(lines, t, i)),
        None => Ok(()),
    }
}

fn overflow(lines: &LineMap, t: &[f64], i: usize) -> Error {
    Error::NonFinite {
        path: None,
        where_: lines.describe(i),
        t: t[i],
        quantity: "the acceleration field",
    }
}

/// Stage 4: ω and the orientation. Returns the fused fit (fused method) and, when the
/// estimator's last pass saw every output value, whether one of them was not finite.
#[allow(clippy::too_many_arguments)]
fn estimate(
    estimator: Estimator<'_>,
    t: &[f64],
    series: &mut Series<'_>,
    sym_p: &[Sym3],
    q: &mut Vec<f64>,
    observed: [bool; 6],
    fopts: &FusedOptions,
    options: Options,
    integ: &mut OrientationIntegrator,
    rates: Option<RateInput<'_>>,
) -> Result<(Option<FusedFit>, Option<bool>), Error> {
    let n = t.len();
    let Series {
        omega,
        alpha,
        orientation,
        acc,
    } = series;
    orientation.clear();
    orientation.reserve(n);
    match estimator {
        Estimator::Streaming(recorder) => {
            let acc_ro: &[Vec3] = acc;
            let mut any_non_finite = false;
            let fit = recorder.solve(alpha, omega, None, q, Some(acc_ro), |i, w, a| {
                let o = integ.push_quaternion(t[i], w, a);
                // The final check only runs when this pass met a non-finite value.
                any_non_finite |= non_finite3(w)
                    | non_finite3(a)
                    | non_finite3(&acc_ro[i])
                    | !(o[0].is_finite() & o[1].is_finite() & o[2].is_finite() & o[3].is_finite());
                orientation.push(o);
            })?;
            Ok((Some(fit), Some(any_non_finite)))
        }
        Estimator::Partial(ws) => {
            let fit = fused_partial_with_rates(
                FusedSeries {
                    t,
                    sym_p,
                    alpha,
                    omega,
                    quality: q,
                    specific_force: Some(acc),
                },
                observed,
                fopts,
                ws,
                rates,
                |i, w, a| orientation.push(integ.push_quaternion(t[i], w, a)),
            )?;
            Ok((Some(fit), None))
        }
        Estimator::Plain(scratch, trusted) => {
            let guess = options.omega0.unwrap_or_else(Vec3::zeros);
            trusted.clear();
            if options.method == Method::Integrate {
                cumulative_into(t, alpha, omega)?;
                omega.iter_mut().for_each(|w| *w += guess);
            } else {
                omega.clear();
                omega.reserve(n);
                trusted.reserve(n);
                sqrt_record_into(t, sym_p, alpha, &guess, scratch, |s| {
                    omega.push(s.omega);
                    trusted.push(s.trusted);
                })?;
            }
            orientation.extend(
                t.iter()
                    .zip(omega.iter())
                    .zip(alpha.iter())
                    .map(|((&tk, w), a)| integ.push_quaternion(tk, w, a)),
            );
            Ok((None, None))
        }
    }
}

/// Stage 5: a partial array's specific force lacks the unobserved part of sym P times the
/// reference point: completed from hat(ω)² of the estimate.
fn complete(projector: &SampleProjector, series: &mut Series<'_>) {
    for (f, w) in series.acc.iter_mut().zip(series.omega.iter()) {
        if let Some((_, _, df)) = projector.completion(w) {
            *f += df;
        }
    }
}

/// `true` when a component of `v` is not finite (without a branch).
#[inline]
fn non_finite3(v: &Vec3) -> bool {
    !(v.x.is_finite() & v.y.is_finite() & v.z.is_finite())
}
