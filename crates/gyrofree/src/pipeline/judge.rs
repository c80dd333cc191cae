//! The chain's judgement of a record (THEORY §8f): which examined samples the consistency test
//! takes (not a clipped one, not the ends a declared filter's undoing left raw), how their
//! noise is correlated and raised at the ends, then [`health::detect`].

use super::clipping::Clipped;
use super::shared::recorder;
use super::{ArrayParts, Pipeline};
use crate::Error;
use crate::diagnostics::{self, Diagnostics, diagnose};
use crate::health;
use crate::noise::{NoiseModel, yardstick};
use gyrofree_omega::fused::{FusedFit, FusedOptions, FusedWorkspace, RateInput};
use gyrofree_record::LineMap;
use gyrofree_so3::{Sym3, Vec3};

/// The consistency test of `record` (the pipeline's examined samples), its inputs set in
/// `work` from the noise model and the clipped samples; `per_sample` receives each examined
/// sample's figure.
pub(super) fn judge(
    work: &mut health::Workspace,
    record: &health::Record<'_>,
    noise: &NoiseModel,
    clipped: Option<&Clipped>,
    n: usize,
    per_sample: Option<&mut Vec<f64>>,
) -> health::Detection {
    let stride = record.stride.max(1);
    let examined = record.rows.len() / record.channels.len().max(1);
    work.include.clear();
    work.include.resize(examined, true);
    if let Some(c) = clipped {
        // A clipped sample's readings measure the clipping, which is reported as such.
        for (s, _) in &c.samples {
            if s % stride == 0
                && let Some(x) = work.include.get_mut(s / stride)
            {
                *x = false;
            }
        }
    }
    if let Some((_, guard)) = noise.declared_guard {
        // A declared filter undone: where its padding left the raw noise at the ends, the
        // undoing is not to be judged.
        for (j, x) in work.include.iter_mut().enumerate() {
            let s = j * stride;
            if s < guard || s + guard >= n {
                *x = false;
            }
        }
    }
    work.factor.clear();
    match (noise.shown_class, noise.correlated) {
        (Some(ratio), true) => {
            yardstick::correlation_into(ratio, stride, &mut work.correlation.r);
            work.factor
                .extend((0..examined).map(|j| noise.factor(j * stride, n)));
        }
        _ => {
            work.correlation.set_white();
            work.factor.resize(examined, 1.0);
        }
    }
    health::detect(record, &[], work, per_sample)
}

/// The fused fit a record of another method is judged against, from its stored sym P and α
/// (`alpha` copied into the first of `out`, the fit's ω into the second): `None` when the fit
/// fails (the record is then judged against the method's own ω). A partial array's (`observed`
/// its observed sym-P components, `acc` its specific force for ω's sign) is its fused partial
/// fit, as the fused method's.
pub(super) fn judge_fit(
    (t, sym_p, alpha): (&[f64], &[Sym3], &[Vec3]),
    partial: Option<([bool; 6], &[Vec3])>,
    (fopts, rates): (&FusedOptions, Option<RateInput<'_>>),
    fused: &mut FusedWorkspace,
    (judge_alpha, judge_omega, judge_quality): (&mut Vec<Vec3>, &mut Vec<Vec3>, &mut Vec<f64>),
) -> Result<Option<FusedFit>, Error> {
    judge_alpha.clear();
    judge_alpha.extend_from_slice(alpha);
    if let Some((observed, acc)) = partial {
        return Ok(gyrofree_omega::fused::fused_partial_with_rates(
            gyrofree_omega::fused::FusedSeries {
                t,
                sym_p,
                alpha: judge_alpha,
                omega: judge_omega,
                quality: judge_quality,
                specific_force: Some(acc),
            },
            observed,
            fopts,
            fused,
            rates,
            |_, _, _| {},
        )
        .ok());
    }
    let rec = recorder(t, fopts, fused, rates, Some((sym_p, alpha)))?;
    Ok(rec
        .solve(
            judge_alpha,
            judge_omega,
            None,
            judge_quality,
            None,
            |_, _, _| {},
        )
        .ok())
}

/// The fitted sym-P offset of the observed components (a partial array's fit leaves the others
/// undetermined: 0 there); 0 without a fit.
pub(super) fn observed_offset(fitted: Option<&FusedFit>, observed: [bool; 6]) -> Sym3 {
    fitted.map_or(Sym3::default(), |f| {
        Sym3::from_mat(&f.sym_offset).masked(&observed)
    })
}

impl Pipeline {
    /// The judgement of a record against its judged ω — the fused fit of another method's
    /// record (`against`, its ω in the workspace) or the output's own ω with the fitted offset of
    /// the observed components (`own`) — at the examined samples, with that ω's own uncertainty
    /// (the smoother's information, where it ran: the test must not take an estimate's error
    /// for the readings'); then the diagnostics.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn diagnose_record(
        &mut self,
        parts: &ArrayParts,
        (stride, observed, keep_sym): (usize, [bool; 6], bool),
        own: (&[Vec3], Sym3),
        against: Option<&FusedFit>,
        clipped: Option<&Clipped>,
        (t, lines, dt): (&[f64], &LineMap, Option<f64>),
        fitted: Option<&FusedFit>,
        mut per_sample: Option<&mut Vec<f64>>,
    ) -> Diagnostics {
        let n = t.len();
        let (omega, s0) = match against {
            Some(fit) => (
                self.run.judge_omega.as_slice(),
                Sym3::from_mat(&fit.sym_offset),
            ),
            None => own,
        };
        let examined = self.run.diag_rows.len() / self.array.accel.len().max(1);
        self.run.diag_omega.clear();
        self.run
            .diag_omega
            .extend(omega.iter().step_by(stride.max(1)));
        self.run.diag_s0 = s0;
        self.run
            .fused
            .omega_information(n, stride, &mut self.run.diag_omega_info);
        if self.run.diag_omega_info.len() != examined {
            self.run.diag_omega_info.clear();
        }
        let detection = judge(
            &mut self.run.health,
            &health::Record {
                channels: &self.array.accel,
                sigma: &self.run.noise.yardstick,
                rows: &self.run.diag_rows,
                omega,
                stride,
                s0,
                omega_info: &self.run.diag_omega_info,
            },
            &self.run.noise,
            clipped,
            n,
            per_sample.as_deref_mut(),
        );
        let sym_noise = {
            let noise = parts.projector.output_noise(&self.run.noise.yardstick);
            (0..6)
                .filter(|&c| observed[c])
                .map(|c| Sym3::FROBENIUS_WEIGHTS[c] * noise[c] * noise[c])
                .sum::<f64>()
                .sqrt()
        };
        let channel_noise = (self.run.noise.yardstick.iter().map(|s| s * s).sum::<f64>()
            / self.run.noise.yardstick.len().max(1) as f64)
            .sqrt();
        diagnose(
            &diagnostics::Inputs {
                t,
                lines,
                stride,
                detection: &detection,
                examined,
                sym: if keep_sym {
                    &self.run.sym_p
                } else {
                    &self.run.diag_sym
                },
                observed,
                sym_noise,
                channel_noise,
                input_filter: self.run.noise.shown_class.zip(dt).map(|(c, dt)| c / dt),
                fit: fitted,
            },
            per_sample,
        )
    }
}
