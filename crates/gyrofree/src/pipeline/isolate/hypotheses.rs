//! Which fault of which sensor makes the record rigid again (THEORY §8f, "hypotheses"): a
//! generalized likelihood ratio test over the faults an array file or its readings can have.
//!
//! Where the others need the rigid model to determine the motion (three of four triads: the
//! whole array is then determined sample by sample, and only ω's dynamics test it), the
//! leave-out by substitution converges slowly and its motion is too rough to size a fault
//! against. Each sensor's faults are tried on the whole array instead: a channel reversed, two
//! channels swapped (no size: corrected and judged), a channel's gain, the sensor's position and
//! its axes (sized by Gauss–Newton on the record's parity series: each model's correction the
//! one whose whole-array estimate leaves the least parity, its Jacobian by finite differences
//! of whole-array runs). The sensor one of whose faults, corrected, leaves less than
//! [`EXPLAINS`] of the record's figure and of any other sensor's best is the odd one.

use super::LeftOut;
use crate::health::identify::{self, Correction, Fault, FaultKind};
use crate::health::{self, Record};
use crate::pipeline::Pipeline;
use gyrofree_array::Channel;
use gyrofree_so3::{Rotation, Sym3, Vec3};
use nalgebra::{DMatrix, DVector};

/// Gauss–Newton steps of a sized fault model.
pub(crate) const FIT_STEPS: usize = 4;

/// Examined samples a block of the sized fault's sandwich covariance spans (longer than the
/// residual's correlation).
pub(crate) const BLOCK: usize = 50;

/// Of one sensor's fault models, those whose corrected figure is within this factor of the
/// least are told apart by their parameters (the fewest is the fault: a reversed channel, not a
/// turn that mimics it).
pub(crate) const CLOSE: f64 = 1.1;

/// A sensor's fault explains the record when, corrected, it leaves less than this share of the
/// record's figure and of any other sensor's best (the leave-out's rule, [`super::suspect`]).
pub(crate) const EXPLAINS: f64 = 0.5;

/// A sized fault is one only when its size is this unlikely under no fault: the chance of
/// `θᵀ C⁻¹ θ` beyond χ²'s quantile on the model's parameters (0.0455, two standard deviations
/// of one parameter). A size within it is the estimate's own scatter, or the method's misfit
/// (a correct record's integrate run sized a "gain" of +0.043 ± 0.038 %).
pub(crate) const SIZE_TAIL: f64 = 0.0455;

/// The fault of one sensor that explains the record best.
pub(super) struct Hypothesis {
    /// The sensor's index in the array's sensors.
    pub(super) sensor: usize,
    /// The fault with its size.
    pub(super) fault: Fault,
    /// The record's figure with the fault corrected.
    pub(super) figure: f64,
    /// The motion of the whole array with the fault corrected.
    pub(super) motion: LeftOut,
}

/// Whether the size `theta` of covariance `cov` is beyond [`SIZE_TAIL`] of no fault.
fn significant(theta: &[f64], cov: &DMatrix<f64>) -> bool {
    let theta = DVector::from_column_slice(theta);
    cov.clone().cholesky().is_some_and(|c| {
        let d2 = theta.dot(&c.solve(&theta));
        d2 > gyrofree_stats::chi2_quantile(theta.len(), SIZE_TAIL)
    })
}

/// A fault model with a size: how its parameters correct the array or the readings.
#[derive(Clone, Copy)]
enum Model {
    /// Channel `c` reads `1 + θ` times the truth.
    Gain(usize),
    /// The sensor sits `θ` (m) from where the file says.
    Position,
    /// The sensor's axes are turned by `exp(hat θ)` from the file's.
    Orientation,
}

impl Model {
    fn parameters(self) -> usize {
        match self {
            Self::Gain(_) => 1,
            Self::Position | Self::Orientation => 3,
        }
    }

    /// The finite-difference step of each parameter (a 0.1 % gain, 0.1 mm, 1 mrad).
    fn step(self) -> f64 {
        match self {
            Self::Gain(_) => 1e-3,
            Self::Position => 1e-4,
            Self::Orientation => 1e-3,
        }
    }

    fn correction(self, theta: &[f64]) -> Correction {
        match self {
            Self::Gain(c) => Correction::Gain(c, 1.0 + theta[0]),
            Self::Position => Correction::Move(Vec3::new(theta[0], theta[1], theta[2])),
            Self::Orientation => {
                Correction::Turn(*Rotation::exp(&Vec3::new(theta[0], theta[1], theta[2])).matrix())
            }
        }
    }

    /// The kind of fault the model is.
    fn kind(self) -> FaultKind {
        match self {
            Self::Gain(_) => FaultKind::Gain,
            Self::Position => FaultKind::Position,
            Self::Orientation => FaultKind::Orientation,
        }
    }

    /// The channel it concerns (a gain's).
    fn channel(self) -> Option<usize> {
        match self {
            Self::Gain(c) => Some(c),
            Self::Position | Self::Orientation => None,
        }
    }
}

/// One whole-array run with a correction made to a sensor: the corrected accelerometer
/// channels and examined readings, and the motion.
struct Corrected {
    channels: Vec<Channel>,
    rows: Vec<f64>,
    motion: LeftOut,
}

impl Pipeline {
    /// The sensor one of whose faults explains the record (`figure` its figure as it is), of
    /// the sensors `tried` (`(index, channels)`): its corrected figure below [`EXPLAINS`] of
    /// the record's and of the best of any other sensor's. `None` when no sensor stands out so.
    pub(super) fn best_hypothesis(
        &self,
        tried: &[(usize, &[usize])],
        figure: f64,
    ) -> Option<Hypothesis> {
        let base = self.residual_of(&self.run_with(&Correction::None, &[])?)?;
        let mut best: Vec<Hypothesis> = tried
            .iter()
            .filter_map(|&(i, chans)| self.sensor_hypothesis(i, chans, &base.0, base.1))
            .collect();
        best.sort_by(|a, b| a.figure.total_cmp(&b.figure));
        let mut best = best.into_iter();
        let first = best.next()?;
        let second = best.next().map_or(f64::INFINITY, |h| h.figure);
        (first.figure < EXPLAINS * figure && first.figure < EXPLAINS * second).then_some(first)
    }

    /// The fault of the sensor `chans` (index `sensor`), which the leave-out by substitution
    /// named, tried on the whole array: the one that leaves the least of the record's misfit
    /// once corrected, when it leaves less than [`EXPLAINS`] of `figure` (the rough leave-out
    /// motion sizes no fault as well).
    pub(super) fn explaining_fault(
        &self,
        sensor: usize,
        chans: &[usize],
        figure: f64,
    ) -> Option<Fault> {
        let (base, width) = self.residual_of(&self.run_with(&Correction::None, &[])?)?;
        self.sensor_hypothesis(sensor, chans, &base, width)
            .filter(|h| h.figure < EXPLAINS * figure)
            .map(|h| h.fault)
    }

    /// The fault of the sensor `chans` that leaves the least of the record's misfit once
    /// corrected (`base`: the parity residual as the record is); of models within [`CLOSE`] of
    /// the least, the one of fewest parameters.
    fn sensor_hypothesis(
        &self,
        sensor: usize,
        chans: &[usize],
        base: &[f64],
        width: usize,
    ) -> Option<Hypothesis> {
        let fault = |kind, params: Vec<f64>, cov: Vec<f64>, on| {
            identify::sized(
                kind,
                params,
                cov,
                on,
                &self.array.accel,
                self.examined_step(),
            )
        };
        // (parameters, fault, its whole-array run when the fit made it already)
        let mut tried: Vec<(usize, Fault, Option<Corrected>)> = Vec::new();
        for (i, &c) in chans.iter().enumerate() {
            tried.push((
                0,
                fault(FaultKind::Polarity, vec![], vec![], (Some(c), None)),
                None,
            ));
            for &d in &chans[i + 1..] {
                let swap = fault(FaultKind::SwappedAxes, vec![], vec![], (Some(c), Some(d)));
                tried.push((0, swap, None));
            }
        }
        let models = chans
            .iter()
            .map(|&c| Model::Gain(c))
            .chain([Model::Position, Model::Orientation]);
        for model in models {
            if let Some((theta, cov, run)) = self.fit_model(model, chans, base, width) {
                if !significant(&theta, &cov) {
                    continue;
                }
                let cov = cov.as_slice().to_vec();
                let sized = fault(model.kind(), theta, cov, (model.channel(), None));
                tried.push((model.parameters(), sized, run));
            }
        }
        let found: Vec<(usize, Hypothesis)> = tried
            .into_iter()
            .filter_map(|(parameters, fault, run)| {
                let run = run.or_else(|| self.run_with(&fault.correction, chans))?;
                let figure = self.figure_of(&run.channels, &run.rows, &run.motion, &[])?;
                let motion = run.motion;
                Some((
                    parameters,
                    Hypothesis {
                        sensor,
                        fault,
                        figure,
                        motion,
                    },
                ))
            })
            .collect();
        let least = found
            .iter()
            .map(|(_, h)| h.figure)
            .fold(f64::INFINITY, f64::min);
        found
            .into_iter()
            .filter(|(_, h)| h.figure <= CLOSE * least)
            .min_by(|a, b| a.0.cmp(&b.0).then(a.1.figure.total_cmp(&b.1.figure)))
            .map(|(_, h)| h)
    }

    /// The parameters of `model` on the sensor `chans` that make the whole array's parity
    /// residual least (Gauss–Newton from no fault, `base` the residual there with `width`
    /// values a sample, [`FIT_STEPS`] steps), with their covariance: the sandwich
    /// `(JᵀJ)⁻¹ (Σ_b s_b s_bᵀ) (JᵀJ)⁻¹` over blocks of [`BLOCK`] samples, `s_b = Σ Jᵀ r` over a
    /// block (the residual is correlated over time by the filters and the estimate of ω: no
    /// white-noise figure covers it).
    fn fit_model(
        &self,
        model: Model,
        chans: &[usize],
        base: &[f64],
        width: usize,
    ) -> Option<(Vec<f64>, DMatrix<f64>, Option<Corrected>)> {
        let k = model.parameters();
        let h = model.step();
        let mut theta = vec![0.0; k];
        let mut r = DVector::from_column_slice(base);
        let mut jtj = DMatrix::zeros(k, k);
        let mut j = DMatrix::zeros(r.len(), k);
        let mut last = None;
        for _ in 0..FIT_STEPS {
            for a in 0..k {
                let mut moved = theta.clone();
                moved[a] += h;
                let ra = self
                    .residual_of(&self.run_with(&model.correction(&moved), chans)?)?
                    .0;
                if ra.len() != r.len() {
                    return None;
                }
                for (row, (x, y)) in ra.iter().zip(r.iter()).enumerate() {
                    j[(row, a)] = (x - y) / h;
                }
            }
            jtj = j.transpose() * &j;
            let step = jtj.clone().cholesky()?.solve(&(-(j.transpose() * &r)));
            let next: Vec<f64> = theta.iter().zip(step.iter()).map(|(t, s)| t + s).collect();
            let run = self.run_with(&model.correction(&next), chans)?;
            let rn = self.residual_of(&run)?.0;
            if rn.len() != r.len() || rn.iter().any(|x| !x.is_finite()) {
                return None;
            }
            let rn = DVector::from_vec(rn);
            if rn.norm_squared() >= r.norm_squared() {
                break;
            }
            theta = next;
            r = rn;
            last = Some(run);
        }
        let rows = BLOCK * width.max(1);
        let mut meat = DMatrix::zeros(k, k);
        for start in (0..r.len()).step_by(rows) {
            let len = rows.min(r.len() - start);
            let score = j.rows(start, len).transpose() * r.rows(start, len);
            meat += &score * score.transpose();
        }
        let bread = jtj.try_inverse()?;
        let cov = &bread * meat * &bread;
        Some((theta, cov, last))
    }

    /// The whole array's run with `correction` made to the sensor `chans` (none: as the record
    /// is — a fused run on the examined samples like the corrected ones, so that their parity
    /// residuals differ by the correction alone).
    fn run_with(&self, correction: &Correction, chans: &[usize]) -> Option<Corrected> {
        let (channels, rows) = match correction {
            Correction::None => (self.array.accel.clone(), self.run.diag_rows.clone()),
            c => self.corrected(c, chans)?,
        };
        let motion = self.whole_array_motion(&channels, &rows, chans)?;
        Some(Corrected {
            channels,
            rows,
            motion,
        })
    }

    /// The parity residual of a run's examined samples ([`health::parity_residual`]) and the
    /// parity's width.
    fn residual_of(&self, run: &Corrected) -> Option<(Vec<f64>, usize)> {
        let mut work = self.run.health.clone();
        health::parity_residual(
            &self.record_of(&run.channels, &run.rows, &run.motion),
            &mut work,
        )
    }

    /// The fused estimate of the whole array `channels` reading `rows` at the examined samples:
    /// its ω, and α and q at each sample from the sensors but `chans` given it.
    fn whole_array_motion(
        &self,
        channels: &[Channel],
        rows: &[f64],
        chans: &[usize],
    ) -> Option<LeftOut> {
        let t = &self.run.diag_times;
        let geometry = self.array_of("corrected", channels.to_vec())?;
        let mut p = Pipeline::new(&geometry, self.leave_out_options())
            .ok()?
            .on_calibrated_readings();
        let rec = p.run_borrowed(t, rows, &self.run.diag_rates).ok()?;
        let s0 = rec.offsets.map_or(Sym3::default(), |o| o.sym_offset);
        let mut info = Vec::new();
        p.run.fused.omega_information(t.len(), 1, &mut info);
        Some(self.motion_given(&rec.kinematics.omega, info, s0, chans))
    }

    /// The consistency test's record of `channels` reading `rows`, judged with `motion`.
    fn record_of<'a>(
        &'a self,
        channels: &'a [Channel],
        rows: &'a [f64],
        motion: &'a LeftOut,
    ) -> Record<'a> {
        Record {
            channels,
            sigma: &self.run.noise.yardstick,
            rows,
            omega: &motion.omega,
            stride: 1,
            s0: motion.s0,
            omega_info: &motion.omega_info,
        }
    }

    /// The record's consistency figure of `channels` reading `rows` at the examined samples,
    /// given `motion`'s ω, with the channels `left_out` left out.
    pub(super) fn figure_of(
        &self,
        channels: &[Channel],
        rows: &[f64],
        motion: &LeftOut,
        left_out: &[usize],
    ) -> Option<f64> {
        let mut mask = vec![false; channels.len()];
        for &c in left_out {
            mask[c] = true;
        }
        let mut work = self.run.health.clone();
        let d = health::detect(
            &self.record_of(channels, rows, motion),
            &mask,
            &mut work,
            None,
        );
        (d.dim > 0).then_some(d.figure)
    }
}
