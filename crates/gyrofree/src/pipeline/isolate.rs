//! Which sensor does not fit the others (THEORY §8f, "isolation"): each sensor left out in
//! turn, the motion estimated from the others, the record's consistency judged without it,
//! and the odd one's fault identified against the others' motion.
//!
//! The others must still determine the motion. When they determine α on their own (five of six
//! triads), a pipeline of their channels estimates it. When they need the rigid model to (three
//! of four triads: 9 readings, 12 unknowns of P and q, but only α and q per sample given ω), the
//! left-out sensor's readings are replaced by what the others' motion predicts for them and the
//! whole array estimated again, until ω settles: each round moves the estimate to what the
//! others alone say (an EM iteration; its fixed point uses nothing of the left-out sensor).
//!
//! The examined samples of the run are used (every sample when the quality was asked for or the
//! record has at most `DIAGNOSTIC_SAMPLES`), with the run's noise levels: a sensor is judged by
//! the same yardstick with or without it.

mod hypotheses;

use super::{Method, Options, Pipeline, Reconstruction};
use crate::health::identify::{self, Fault, FaultKind, Motion};
use gyrofree_array::{ArrayGeometry, Channel};
use gyrofree_so3::{Mat3, Sym3, Vec3, hat, hat_squared};

/// Most rounds of the leave-out estimate by substitution (three per accelerated step).
pub(crate) const LEAVE_OUT_ROUNDS: usize = 36;

/// A record's warning estimates the leave-out motion of every sensor of an array of at most
/// this many; of a larger one, of this many, those whose directions in parity space explain
/// most of the record's parity.
pub(crate) const SCREENED: usize = 6;

/// SQUAREM's step is at most this many plain rounds long.
pub(crate) const MAX_STEP: f64 = 50.0;

/// A leave-out round stops when ω changes by less than this share of its largest magnitude.
const SETTLED: f64 = 1e-6;

/// The Euclidean norm.
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// One sensor's part in a record's consistency.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFinding {
    /// The sensor's name.
    pub name: String,
    /// Its channels (indices into the array's accelerometer channels).
    pub channels: Vec<usize>,
    /// The record's consistency figure with this sensor left out (`None`: the others do not
    /// determine the motion, or leave nothing to test).
    pub figure_without: Option<f64>,
    /// The fault identified, for the sensor that does not fit the others.
    pub fault: Option<Fault>,
}

/// Where a channel sat on a rail in a record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailSpan {
    /// The rail's value (m/s²; its sign tells the side).
    pub value: f64,
    /// The first sample on it.
    pub first: usize,
    /// The last sample on it.
    pub last: usize,
    /// How many samples sat on it.
    pub samples: usize,
}

/// The sensor that does not fit the others, when the record is not rigid (`figure` above
/// [`crate::FIGURE_LIMIT`]) and one stands out: its index in the findings.
#[must_use]
pub fn suspect(findings: &[SensorFinding], figure: f64) -> Option<usize> {
    if figure <= crate::FIGURE_LIMIT {
        return None;
    }
    let mut order: Vec<(usize, f64)> = findings
        .iter()
        .enumerate()
        .filter_map(|(i, f)| f.figure_without.map(|g| (i, g)))
        .collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (best, g) = *order.first()?;
    let second = order.get(1).map_or(f64::INFINITY, |x| x.1);
    // Without it the record is consistent, or it explains most of the misfit and clearly more
    // than any other.
    let clear = g <= crate::FIGURE_LIMIT || (g < 0.5 * figure && g < 0.5 * second);
    clear.then_some(best)
}

/// The motion of a leave-out estimate at the examined samples.
#[derive(Clone)]
struct LeftOut {
    omega: Vec<Vec3>,
    /// The posterior information of `omega` (empty: not known).
    omega_info: Vec<Sym3>,
    s0: Sym3,
    p: Vec<Mat3>,
    q: Vec<Vec3>,
}

impl Pipeline {
    /// The sensors of the array: the channels grouped by their sensor's name, in file order.
    pub(crate) fn sensors(&self) -> Vec<(String, Vec<usize>)> {
        let mut out: Vec<(String, Vec<usize>)> = Vec::new();
        for (c, ch) in self.array.accel.iter().enumerate() {
            match out.iter_mut().find(|(n, _)| *n == ch.sensor) {
                Some((_, v)) => v.push(c),
                None => out.push((ch.sensor.clone(), vec![c])),
            }
        }
        out
    }

    /// After a run into `out`: each sensor's figure without it (every sensor left out when
    /// `every`, else those the parity screens first) and the one that does not fit the others,
    /// with its fault.
    pub(crate) fn isolate(
        &self,
        out: &Reconstruction,
        every: bool,
    ) -> (Vec<SensorFinding>, Option<usize>) {
        let sensors = self.sensors();
        // Every sensor left out in turn (`every`), or those whose directions in parity space
        // explain most of the record's parity first.
        let exact: Vec<usize> = if every || sensors.len() <= SCREENED {
            (0..sensors.len()).collect()
        } else {
            let screen = self.parity_screen(&sensors);
            let mut order: Vec<usize> = (0..sensors.len()).collect();
            order.sort_by(|&a, &b| screen[b].total_cmp(&screen[a]));
            order.into_iter().take(SCREENED).collect()
        };
        let mut findings: Vec<SensorFinding> = sensors
            .iter()
            .map(|(name, chans)| SensorFinding {
                name: name.clone(),
                channels: chans.clone(),
                figure_without: None,
                fault: None,
            })
            .collect();
        let mut motions: Vec<Option<LeftOut>> = (0..sensors.len()).map(|_| None).collect();
        let mut substituted = vec![false; sensors.len()];
        for &i in &exact {
            let left = self.leave_out(&sensors[i].1);
            findings[i].figure_without = left
                .as_ref()
                .and_then(|(l, _)| self.figure_without(l, &sensors[i].1));
            substituted[i] = left.as_ref().is_some_and(|(_, s)| *s);
            motions[i] = left.map(|(l, _)| l);
        }
        let figure = out.diagnostics.figure();
        let mut chosen = suspect(&findings, figure);
        let mut fault = None;
        // A channel on a rail is its own fault (`mark_rails`): no other is tried for it.
        let no_rails = self.run.rails.iter().all(Option::is_none);
        // Where the others need the rigid model their motion is rough: when no sensor stands
        // out by it, the sensors' faults are tried on the whole array.
        if chosen.is_none() && figure > crate::FIGURE_LIMIT && no_rails {
            let tried: Vec<(usize, &[usize])> = exact
                .iter()
                .filter(|&&i| substituted[i])
                .map(|&i| (i, sensors[i].1.as_slice()))
                .collect();
            if let Some(h) = self.best_hypothesis(&tried, figure) {
                let chans = &sensors[h.sensor].1;
                // The leave-out again, from what the corrected motion predicts the sensor reads
                // (nearer its fixed point than the readings): the better of the two is kept.
                let again = self
                    .substituted_leave_out(chans, self.predicted(&h.motion, chans))
                    .and_then(|left| self.figure_without(&left, chans));
                if let Some(g) = again
                    && findings[h.sensor].figure_without.is_none_or(|f| g < f)
                {
                    findings[h.sensor].figure_without = Some(g);
                }
                chosen = Some(h.sensor);
                fault = Some(h.fault);
            }
        }
        // The named sensor's fault tried on the whole array first (a leave-out's motion, rough
        // by substitution or from fewer sensors, sizes it less well).
        if let Some(i) = chosen
            && fault.is_none()
            && no_rails
        {
            fault = self.explaining_fault(i, &sensors[i].1, figure);
        }
        if let Some(i) = chosen {
            findings[i].fault = fault.or_else(|| {
                motions[i]
                    .as_ref()
                    .and_then(|m| self.identify_sensor(m, &findings[i].channels))
            });
        }
        // A rail the saturation rule found is the fault of its sensor, whatever else fits.
        self.mark_rails(&mut findings);
        (findings, chosen)
    }

    /// Per sensor, the share of the record's parity (its time-varying part) that its channels'
    /// directions in parity space explain.
    fn parity_screen(&self, sensors: &[(String, Vec<usize>)]) -> Vec<f64> {
        let parity = &self.run.health.parity;
        let (channels, k) = (parity.channels(), parity.width());
        let p = &self.run.health.p;
        let m = p.len().checked_div(k).unwrap_or(0);
        if m == 0 || parity.dim == 0 {
            return vec![0.0; sensors.len()];
        }
        let mut mean = vec![0.0; k];
        for row in p.chunks_exact(k) {
            for (a, v) in mean.iter_mut().zip(row) {
                *a += v / m as f64;
            }
        }
        let total: f64 = p
            .chunks_exact(k)
            .map(|row| {
                row.iter()
                    .zip(&mean)
                    .map(|(v, a)| (v - a).powi(2))
                    .sum::<f64>()
            })
            .sum();
        sensors
            .iter()
            .map(|(_, chans)| {
                // The channels' directions in parity space.
                let dirs: Vec<Vec<f64>> = chans
                    .iter()
                    .map(|&c| {
                        let mut e = vec![0.0; channels];
                        e[c] = 1.0;
                        let mut out = vec![0.0; k];
                        parity.sample(&e, &Sym3::default(), &mut out);
                        out
                    })
                    .collect();
                let n = dirs.len();
                let g = nalgebra::DMatrix::from_fn(n, n, |a, b| {
                    dirs[a]
                        .iter()
                        .zip(&dirs[b])
                        .map(|(x, y)| x * y)
                        .sum::<f64>()
                });
                let Some(ginv) = crate::health::gram_pseudo_inverse(g, 1e-10) else {
                    return 0.0;
                };
                let mut explained = 0.0;
                for row in p.chunks_exact(k) {
                    let b = nalgebra::DVector::from_fn(n, |a, _| {
                        dirs[a]
                            .iter()
                            .zip(row.iter().zip(&mean))
                            .map(|(d, (v, mu))| d * (v - mu))
                            .sum::<f64>()
                    });
                    explained += (b.transpose() * &ginv * &b)[(0, 0)];
                }
                explained / total.max(f64::MIN_POSITIVE)
            })
            .collect()
    }

    /// The record's consistency with the channels `chans` left out, given the others' motion.
    fn figure_without(&self, left: &LeftOut, chans: &[usize]) -> Option<f64> {
        self.figure_of(&self.array.accel, &self.run.diag_rows, left, chans)
    }

    /// The options of a leave-out estimate: the fused method, nothing judged.
    fn leave_out_options(&self) -> Options {
        Options {
            method: Method::Fused,
            skip_quality: true,
            uncertainty: false,
            skip_isolation: true,
            ..self.options
        }
    }

    /// The array of `channels` with the array's rate channels.
    fn array_of(&self, name: &str, channels: Vec<Channel>) -> Option<ArrayGeometry> {
        ArrayGeometry::from_channels(name, channels, self.array.reference_point)
            .ok()
            .and_then(|g| {
                g.with_rate_channels(
                    self.array.geometry.rate_channels().to_vec(),
                    self.array.geometry.rate_scale(),
                )
                .ok()
            })
    }

    /// The motion from every sensor but the channels `chans`, at the examined samples, and
    /// whether it needed the substitution (the others do not determine α on their own).
    fn leave_out(&self, chans: &[usize]) -> Option<(LeftOut, bool)> {
        let k = self.array.accel.len();
        let t = &self.run.diag_times;
        let m = t.len();
        if m < gyrofree_omega::fused::MIN_FUSED_SAMPLES || self.run.diag_rows.len() != m * k {
            return None;
        }
        let others: Vec<Channel> = self
            .array
            .accel
            .iter()
            .enumerate()
            .filter(|(c, _)| !chans.contains(c))
            .map(|(_, ch)| ch.clone())
            .collect();
        let sub = self.array_of("left out", others);
        // The others determine α on their own: their pipeline.
        if let Some(sub) = sub.as_ref()
            && let Ok(mut p) =
                Pipeline::new(sub, self.leave_out_options()).map(Pipeline::on_calibrated_readings)
            && p.array
                .parts
                .as_ref()
                .is_some_and(|a| !a.projector.is_partial())
        {
            let rows: Vec<f64> = self
                .run
                .diag_rows
                .chunks_exact(k)
                .flat_map(|r| {
                    r.iter()
                        .enumerate()
                        .filter(|(c, _)| !chans.contains(c))
                        .map(|(_, v)| *v)
                })
                .collect();
            let rec = p.run_borrowed(t, &rows, &self.run.diag_rates).ok()?;
            let s0 = rec.offsets.map_or(Sym3::default(), |o| o.sym_offset);
            let omega = rec.kinematics.omega;
            let mut cov = Vec::new();
            p.run.fused.omega_information(m, 1, &mut cov);
            return Some((self.motion_given(&omega, cov, s0, chans), false));
        }
        let start = self.predicted_from_rows(chans);
        self.substituted_leave_out(chans, start)
            .map(|left| (left, true))
    }

    /// The others' motion when they need the rigid model: the channels `chans` substituted by
    /// what the estimate predicts for them (from `start`, their readings at first) and the array
    /// estimated again until ω settles, the rounds accelerated by SQUAREM (Varadhan & Roland
    /// 2008: two rounds give a step's direction and its curvature, the step is taken with the
    /// length that cancels the slow mode, then one plain round steadies it).
    fn substituted_leave_out(&self, chans: &[usize], start: Vec<f64>) -> Option<LeftOut> {
        let t = &self.run.diag_times;
        let m = t.len();
        let rates = &self.run.diag_rates;
        let mut p = self.clone().on_calibrated_readings();
        p.options = self.leave_out_options();
        let mut rows = self.run.diag_rows.clone();
        let mut round = |x: &[f64], rows: &mut Vec<f64>| -> Option<(Vec<f64>, LeftOut)> {
            self.substitute(rows, chans, x);
            let rec = p.run_borrowed(t, rows, rates).ok()?;
            let s0 = rec.offsets.map_or(Sym3::default(), |o| o.sym_offset);
            let omega = rec.kinematics.omega;
            let mut cov = Vec::new();
            p.run.fused.omega_information(m, 1, &mut cov);
            let motion = self.motion_given(&omega, cov, s0, chans);
            Some((self.predicted(&motion, chans), motion))
        };
        let mut x = start;
        let mut best: Option<LeftOut> = None;
        for _ in 0..LEAVE_OUT_ROUNDS / 3 {
            let (x1, _) = round(&x, &mut rows)?;
            let (x2, m2) = round(&x1, &mut rows)?;
            let r: Vec<f64> = x1.iter().zip(&x).map(|(a, b)| a - b).collect();
            let v: Vec<f64> = x2
                .iter()
                .zip(&x1)
                .zip(&x)
                .map(|((c, b), a)| c - 2.0 * b + a)
                .collect();
            let (nr, nv) = (norm(&r), norm(&v));
            let step = if nv > 0.0 { -(nr / nv) } else { -1.0 };
            let step = step.clamp(-MAX_STEP, -1.0);
            let xs: Vec<f64> = x
                .iter()
                .zip(&r)
                .zip(&v)
                .map(|((a, r), v)| a - 2.0 * step * r + step * step * v)
                .collect();
            let (x3, m3) = match round(&xs, &mut rows) {
                Some(y) => y,
                None => (x2.clone(), m2),
            };
            let change = norm(&x3.iter().zip(&x).map(|(a, b)| a - b).collect::<Vec<_>>());
            let scale = norm(&x3).max(f64::MIN_POSITIVE);
            x = x3;
            best = Some(m3);
            if change <= SETTLED * scale {
                break;
            }
        }
        best
    }

    /// The accelerometer channels and the examined readings with `correction` made to the
    /// sensor `chans` (its axes turned, its position moved, a channel's readings divided by its
    /// gain, two columns swapped); `None` for a fault neither corrects.
    fn corrected(
        &self,
        correction: &identify::Correction,
        chans: &[usize],
    ) -> Option<(Vec<Channel>, Vec<f64>)> {
        use identify::Correction;
        let k = self.array.accel.len();
        let mut channels = self.array.accel.clone();
        let mut rows = self.run.diag_rows.clone();
        match *correction {
            Correction::None => return None,
            Correction::Turn(r) => {
                for &c in chans {
                    channels[c].direction = r * channels[c].direction;
                }
            }
            Correction::Move(d) => {
                for &c in chans {
                    channels[c].position += d;
                }
            }
            Correction::Gain(c, g) => {
                for row in rows.chunks_exact_mut(k) {
                    row[c] /= g;
                }
            }
            Correction::Swap(a, b) => {
                for row in rows.chunks_exact_mut(k) {
                    row.swap(a, b);
                }
            }
        }
        Some((channels, rows))
    }

    /// The readings of channels `chans` at the examined samples, as `x` (sample-major, the
    /// channels in order), into `rows`.
    fn substitute(&self, rows: &mut [f64], chans: &[usize], x: &[f64]) {
        let k = self.array.accel.len();
        let n = chans.len();
        for (j, row) in rows.chunks_exact_mut(k).enumerate() {
            for (i, &c) in chans.iter().enumerate() {
                row[c] = x[j * n + i];
            }
        }
    }

    /// What a motion predicts the channels `chans` read at the examined samples.
    fn predicted(&self, motion: &LeftOut, chans: &[usize]) -> Vec<f64> {
        let mut out = Vec::with_capacity(motion.p.len() * chans.len());
        for j in 0..motion.p.len() {
            for &c in chans {
                let ch = &self.array.accel[c];
                out.push(ch.direction.dot(&(motion.p[j] * ch.position + motion.q[j])));
            }
        }
        out
    }

    /// The channels `chans` as read at the examined samples.
    fn predicted_from_rows(&self, chans: &[usize]) -> Vec<f64> {
        let k = self.array.accel.len();
        self.run
            .diag_rows
            .chunks_exact(k)
            .flat_map(|row| chans.iter().map(|&c| row[c]))
            .collect()
    }

    /// α and q at each examined sample from every channel but `chans` given ω and S₀ (weighted
    /// least squares, each channel by its noise level), and P there.
    fn motion_given(
        &self,
        omega: &[Vec3],
        omega_info: Vec<Sym3>,
        s0: Sym3,
        chans: &[usize],
    ) -> LeftOut {
        let k = self.array.accel.len();
        let s0m = s0.to_mat();
        let mut p = Vec::with_capacity(omega.len());
        let mut q = Vec::with_capacity(omega.len());
        for (row, w) in self.run.diag_rows.chunks_exact(k).zip(omega) {
            let sym = hat_squared(w) + s0m;
            let mut ata = nalgebra::SMatrix::<f64, 6, 6>::zeros();
            let mut atb = nalgebra::SVector::<f64, 6>::zeros();
            for (c, ch) in self.array.accel.iter().enumerate() {
                if chans.contains(&c) {
                    continue;
                }
                let wt = 1.0 / self.run.noise.yardstick[c].powi(2);
                let a = ch.position.cross(&ch.direction);
                let n = ch.direction;
                let r =
                    nalgebra::SVector::<f64, 6>::from_column_slice(&[a.x, a.y, a.z, n.x, n.y, n.z]);
                let b = row[c] - n.dot(&(sym * ch.position));
                ata += r * r.transpose() * wt;
                atb += r * b * wt;
            }
            let sol = ata
                .try_inverse()
                .map_or(nalgebra::SVector::<f64, 6>::zeros(), |inv| inv * atb);
            let alpha = Vec3::new(sol[0], sol[1], sol[2]);
            p.push(hat(&alpha) + sym);
            q.push(Vec3::new(sol[3], sol[4], sol[5]));
        }
        LeftOut {
            omega: omega.to_vec(),
            omega_info,
            s0,
            p,
            q,
        }
    }

    /// The fault of the sensor `chans` against the others' motion.
    fn identify_sensor(&self, left: &LeftOut, chans: &[usize]) -> Option<Fault> {
        let m = left.p.len();
        let include: Vec<bool> = self
            .run
            .health
            .include
            .iter()
            .copied()
            .chain(std::iter::repeat(true))
            .take(m)
            .collect();
        identify::identify(
            &self.array.accel,
            chans,
            &self.run.diag_rows,
            &Motion {
                p: &left.p,
                q: &left.q,
                dt: self.examined_step(),
                stride: self.run.diag_stride,
            },
            &self.run.noise.yardstick,
            &include,
        )
    }

    /// The spacing of the examined samples (s; 1 with fewer than two).
    fn examined_step(&self) -> f64 {
        let t = &self.run.diag_times;
        let n = t.len();
        if n > 1 {
            (t[n - 1] - t[0]) / (n - 1) as f64
        } else {
            1.0
        }
    }

    /// The sensors with a channel on a rail get `saturation` as their fault.
    fn mark_rails(&self, findings: &mut [SensorFinding]) {
        for (c, rail) in self.run.rails.iter().enumerate() {
            let Some(rail) = rail else { continue };
            let rail = &rail.value;
            if let Some(f) = findings.iter_mut().find(|f| f.channels.contains(&c)) {
                f.fault = Some(Fault {
                    kind: FaultKind::Saturation,
                    channel: Some(self.array.accel[c].column.clone()),
                    size: *rail,
                    sd: 0.0,
                    unit: "m/s^2",
                    axis: None,
                    correction: identify::Correction::None,
                });
            }
        }
    }
}

/// Per accelerometer channel, the rail it sat on in a record whose saturated samples are
/// `clipped` (`values`: the readings, `k` channels a sample): into `rails`, `None` where none.
pub(super) fn rail_spans(
    rails: &mut Vec<Option<RailSpan>>,
    clipped: Option<&super::clipping::Clipped>,
    values: &[f64],
    k: usize,
) {
    rails.clear();
    rails.resize(k, None);
    let Some(c) = clipped else { return };
    for (s, chs) in &c.samples {
        for &ch in chs {
            match &mut rails[ch] {
                Some(r) => {
                    r.last = *s;
                    r.samples += 1;
                }
                slot @ None => {
                    *slot = Some(RailSpan {
                        value: values[s * k + ch],
                        first: *s,
                        last: *s,
                        samples: 1,
                    });
                }
            }
        }
    }
}
