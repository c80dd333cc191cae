//! What is wrong with a sensor that does not fit the others (THEORY §8f, "identification").
//!
//! Given the motion the other sensors give (per sample P and q, hence the field `f = P X + q`
//! at each of the odd sensor's channels and the reading `r = n·f` the array file predicts),
//! each fault is a small model of how the readings `m` depart from `r`, fitted by weighted
//! least squares with a constant bias per channel (a bias is no fault: the estimate absorbs it):
//!
//! | kind | readings | parameters |
//! |---|---|---|
//! | `orientation` | `(R n)·f`, R = exp(hat θ) | θ (3), Gauss–Newton |
//! | `position` | `n·(P (X + δ) + q)` | δ (3) |
//! | `gain` | `(1 + g) n·f` on one channel | g |
//! | `polarity` | `−n·f` on one channel | none |
//! | `swapped_axes` | `n_b·f` on channel a and `n_a·f` on b | none |
//! | `delay` | `n·f(t − τ)` on every channel | τ |
//! | `dead` | a constant | none |
//!
//! The kind with the smallest cost `χ² + p ln N` (Schwarz's criterion: p parameters, N
//! readings) is the fault; a sensor that none of them explains to within a tenth of its misfit
//! is `loose` (it moves on its own). The size's standard deviation is the fit's, its residual's
//! variance and correlation over time included (the other sensors' motion is not exact either).

use super::lsq::{inside_shift, least_squares, shifted};
use gyrofree_array::Channel;
use gyrofree_so3::{Mat3, Rotation, Vec3};

/// A sensor is explained by a fault when the fault's model leaves at most this share of the
/// misfit without one.
pub(crate) const EXPLAINED: f64 = 0.5;

/// … or at most this many times the readings' count in χ² (what their noise alone leaves).
pub(crate) const NOISE_ONLY: f64 = 1.5;

/// A gain fitted below this (−100 %) is a reversed channel.
pub(crate) const REVERSED: f64 = -1.0;

/// A dead channel moves by less than this share of its largest |reading|, where the motion
/// would move it by more than [`DEAD_MOTION`] times its noise.
pub(crate) const DEAD_SPREAD: f64 = 1e-9;

/// See [`DEAD_SPREAD`].
pub(crate) const DEAD_MOTION: f64 = 10.0;

/// A fault found in one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    /// What is wrong.
    pub kind: FaultKind,
    /// The channel it concerns (`gain`, `polarity`, `dead`, `saturation`), or the pair
    /// (`swapped_axes`: `s1_x,s1_y`); `None` for a fault of the whole sensor.
    pub channel: Option<String>,
    /// Its size in [`Fault::unit`] (0 for `polarity`, `swapped_axes`, `dead`, `loose`).
    pub size: f64,
    /// One standard deviation of the size.
    pub sd: f64,
    /// The unit of the size: `deg`, `mm`, `%`, `samples`, the array's acceleration unit for a
    /// rail, or empty.
    pub unit: &'static str,
    /// The turn's axis (`orientation`) or the offset's direction (`position`), body frame.
    pub axis: Option<[f64; 3]>,
    /// The correction the array file needs: the sensor's axes turned by this rotation
    /// (`orientation`), its position moved by this offset in metres (`position`), the channel's
    /// gain multiplied by this factor (`gain`, `polarity`: −1).
    pub correction: Correction,
}

/// The correction of an array file a fault calls for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Correction {
    /// Nothing in the array file (a delay, a rail, a dead or loose sensor).
    None,
    /// Turn the sensor's axes by this rotation (body frame).
    Turn(Mat3),
    /// Move the sensor by this offset (m, body frame).
    Move(Vec3),
    /// Multiply the channel's gain by this factor (−1: reverse its axis).
    Gain(usize, f64),
    /// Swap the columns of these two channels.
    Swap(usize, usize),
}

/// The kinds of fault `gyrofree check` names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// The sensor's axes are turned from where the array file says.
    Orientation,
    /// The sensor sits elsewhere than the array file says.
    Position,
    /// A channel reads a fraction too much or too little.
    Gain,
    /// A channel reads reversed.
    Polarity,
    /// Two of the sensor's channels are swapped in the array file.
    SwappedAxes,
    /// The sensor's channels are late (or early).
    Delay,
    /// A channel sits on a rail.
    Saturation,
    /// A channel does not change.
    Dead,
    /// The sensor moves on its own: none of the models explains it.
    Loose,
}

impl FaultKind {
    /// The kind as `gyrofree check` and its JSON name it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Orientation => "orientation",
            Self::Position => "position",
            Self::Gain => "gain",
            Self::Polarity => "polarity",
            Self::SwappedAxes => "swapped_axes",
            Self::Delay => "delay",
            Self::Saturation => "saturation",
            Self::Dead => "dead",
            Self::Loose => "loose",
        }
    }
}

impl Fault {
    /// The fault in words, for a warning: `its y channel reads reversed (polarity)`.
    #[must_use]
    pub fn words(&self) -> String {
        let ch = self.channel.as_deref().unwrap_or("");
        let (size, sd) = (self.size, self.sd);
        // The size to the decimals its standard deviation's two first digits need (one at
        // least, three at most): `10.13 ± 0.03 %`, not `10.1 ± 0.0 %`.
        let decimals = if sd > 0.0 && sd.is_finite() {
            (1.0 - sd.log10().floor()).clamp(1.0, 3.0) as usize
        } else {
            1
        };
        let signed = |x: f64| format!("{x:+.decimals$} ± {sd:.decimals$}");
        let plain = |x: f64| format!("{x:.decimals$} ± {sd:.decimals$}");
        match self.kind {
            FaultKind::Orientation => format!(
                "its axes are turned by {}° from the array file's (orientation)",
                plain(size)
            ),
            FaultKind::Position => format!(
                "it sits {} mm from the array file's position (position)",
                plain(size)
            ),
            FaultKind::Gain => format!("its channel {ch} reads {} % (gain)", signed(size)),
            FaultKind::Polarity => format!("its channel {ch} reads reversed (polarity)"),
            FaultKind::SwappedAxes => {
                format!("its channels {ch} are swapped in the array file (swapped axes)")
            }
            FaultKind::Delay => format!("its channels are {} samples late (delay)", signed(size)),
            FaultKind::Saturation => format!("its channel {ch} sits on a rail (saturation)"),
            FaultKind::Dead => format!("its channel {ch} does not change (dead)"),
            FaultKind::Loose => {
                "it moves on its own: no fault of the file explains it (loose)".to_owned()
            }
        }
    }
}

/// The motion the other sensors give, at the examined samples.
pub(crate) struct Motion<'a> {
    /// `P = hat(α) + hat(ω)² + S₀` per sample.
    pub(crate) p: &'a [Mat3],
    /// The specific force at the origin per sample.
    pub(crate) q: &'a [Vec3],
    /// The interval between examined samples (s), and how many record samples it spans.
    pub(crate) dt: f64,
    pub(crate) stride: usize,
}

/// One model's fit.
struct Fit {
    kind: FaultKind,
    cost: f64,
    chi2: f64,
    params: Vec<f64>,
    cov: Vec<f64>,
    channel: Option<usize>,
    other: Option<usize>,
}

/// The fault of the sensor whose channels are `sensor` (indices into `channels`), from its
/// readings at the examined samples (`rows`, every channel of each), the others' motion, the
/// channels' noise levels and which samples count. `None` when nothing is examined.
pub(crate) fn identify(
    channels: &[Channel],
    sensor: &[usize],
    rows: &[f64],
    motion: &Motion<'_>,
    sigma: &[f64],
    include: &[bool],
) -> Option<Fault> {
    let m = motion.p.len();
    if sensor.is_empty() || m < 8 {
        return None;
    }
    let mut c = Candidates::new(channels, sensor, rows, motion, sigma, include);
    let chi2_none = least_squares(&c.y0, &c.no_design(), &c.w, include, 0).1;
    c.gains_and_polarities();
    c.swaps();
    c.position();
    c.delay();
    c.orientation();
    c.dead(sigma);
    c.choose(chi2_none)
}

/// The fault models of one sensor fitted against the others' motion: the prediction `r = n·f`
/// of each of its channels, the readings less it (`y0`), their weights, and the fits so far.
struct Candidates<'a> {
    channels: &'a [Channel],
    sensor: &'a [usize],
    rows: &'a [f64],
    motion: &'a Motion<'a>,
    include: &'a [bool],
    /// Per channel of the sensor, 1/σ².
    w: Vec<f64>,
    /// Per channel of the sensor, the predicted readings.
    r: Vec<Vec<f64>>,
    /// Per channel of the sensor, the readings less the prediction.
    y0: Vec<Vec<f64>>,
    /// Readings that count, and Schwarz's penalty per parameter `ln N`.
    n_read: f64,
    penalty: f64,
    fits: Vec<Fit>,
}

impl<'a> Candidates<'a> {
    fn new(
        channels: &'a [Channel],
        sensor: &'a [usize],
        rows: &'a [f64],
        motion: &'a Motion<'a>,
        sigma: &[f64],
        include: &'a [bool],
    ) -> Self {
        let n_read = (include.iter().filter(|&&x| x).count() * sensor.len()) as f64;
        let mut c = Self {
            channels,
            sensor,
            rows,
            motion,
            include,
            w: sensor.iter().map(|&c| 1.0 / sigma[c].powi(2)).collect(),
            r: Vec::new(),
            y0: Vec::new(),
            n_read,
            penalty: n_read.max(2.0).ln(),
            fits: Vec::new(),
        };
        c.r = sensor
            .iter()
            .map(|&ch| c.predicted(ch, &channels[ch].direction))
            .collect();
        c.y0 = sensor
            .iter()
            .zip(&c.r)
            .map(|(&ch, rc)| (0..rc.len()).map(|j| c.reading(ch, j) - rc[j]).collect())
            .collect();
        c
    }

    /// Examined samples.
    fn m(&self) -> usize {
        self.motion.p.len()
    }

    /// The field at channel `c`'s position at examined sample `j`.
    fn field(&self, c: usize, j: usize) -> Vec3 {
        self.motion.p[j] * self.channels[c].position + self.motion.q[j]
    }

    fn reading(&self, c: usize, j: usize) -> f64 {
        self.rows[j * self.channels.len() + c]
    }

    /// Channel `c`'s readings were its axis `n`.
    fn predicted(&self, c: usize, n: &Vec3) -> Vec<f64> {
        (0..self.m()).map(|j| n.dot(&self.field(c, j))).collect()
    }

    /// A design without columns (a model with no parameter).
    fn no_design(&self) -> Vec<Vec<Vec<f64>>> {
        vec![Vec::new(); self.sensor.len()]
    }

    fn push(
        &mut self,
        kind: FaultKind,
        (params, chi2, cov): (Vec<f64>, f64, Vec<f64>),
        channel: Option<usize>,
        other: Option<usize>,
    ) {
        let p = params.len() as f64;
        // A model the readings cannot size (its normal equations singular: a gain of a channel
        // the motion leaves still) identifies nothing.
        if cov.iter().any(|x| !x.is_finite()) || params.iter().any(|x| !x.is_finite()) {
            return;
        }
        self.fits.push(Fit {
            kind,
            cost: chi2 + p * self.penalty,
            chi2,
            params,
            cov,
            channel,
            other,
        });
    }

    /// Gain and polarity, channel by channel.
    fn gains_and_polarities(&mut self) {
        let (m, include) = (self.m(), self.include);
        for (i, &c) in self.sensor.iter().enumerate() {
            let mut design = self.no_design();
            design[i] = vec![self.r[i].clone()];
            for (d, other) in design.iter_mut().enumerate() {
                if d != i {
                    *other = vec![vec![0.0; m]];
                }
            }
            let gain = least_squares(&self.y0, &design, &self.w, include, 1);
            self.push(FaultKind::Gain, gain, Some(c), None);
            let mut y = self.y0.clone();
            y[i] = (0..m).map(|j| self.y0[i][j] + 2.0 * self.r[i][j]).collect();
            let reversed = least_squares(&y, &self.no_design(), &self.w, include, 0);
            self.push(FaultKind::Polarity, reversed, Some(c), None);
        }
    }

    /// Two channels swapped.
    fn swaps(&mut self) {
        let (m, sensor) = (self.m(), self.sensor);
        for a in 0..sensor.len() {
            for b in a + 1..sensor.len() {
                let (ca, cb) = (sensor[a], sensor[b]);
                let mut y = self.y0.clone();
                let ra = self.predicted(ca, &self.channels[cb].direction);
                let rb = self.predicted(cb, &self.channels[ca].direction);
                y[a] = (0..m).map(|j| self.reading(ca, j) - ra[j]).collect();
                y[b] = (0..m).map(|j| self.reading(cb, j) - rb[j]).collect();
                let fit = least_squares(&y, &self.no_design(), &self.w, self.include, 0);
                self.push(FaultKind::SwappedAxes, fit, Some(ca), Some(cb));
            }
        }
    }

    /// Position: n·(P δ).
    fn position(&mut self) {
        let m = self.m();
        let design: Vec<Vec<Vec<f64>>> = self
            .sensor
            .iter()
            .map(|&c| {
                (0..3)
                    .map(|a| {
                        (0..m)
                            .map(|j| (self.motion.p[j].transpose() * self.channels[c].direction)[a])
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let fit = least_squares(&self.y0, &design, &self.w, self.include, 3);
        self.push(FaultKind::Position, fit, None, None);
    }

    /// Delay: Gauss–Newton on τ, the readings the predicted ones shifted, `r(t − τ)` (cubic
    /// interpolation between the examined samples), each step linear in `−Δτ dr/dt` — the first
    /// step alone is the first-order model, which misses a 2-sample delay by 2–5 %.
    fn delay(&mut self) {
        let (m, dt, include) = (self.m(), self.motion.dt, self.include);
        let mut tau = 0.0;
        let mut last = None;
        for _ in 0..4 {
            let shift = tau / dt;
            let moved: Vec<Vec<f64>> = self.r.iter().map(|rc| shifted(rc, shift)).collect();
            let y: Vec<Vec<f64>> = self
                .sensor
                .iter()
                .zip(&moved)
                .map(|(&c, rc)| (0..m).map(|j| self.reading(c, j) - rc[j]).collect())
                .collect();
            let design: Vec<Vec<Vec<f64>>> = moved
                .iter()
                .map(|rc| {
                    vec![
                        (0..m)
                            .map(|j| {
                                let (a, b) = (j.saturating_sub(1), (j + 1).min(m - 1));
                                -(rc[b] - rc[a]) / ((b - a).max(1) as f64 * dt)
                            })
                            .collect(),
                    ]
                })
                .collect();
            let inside: Vec<bool> = include
                .iter()
                .enumerate()
                .map(|(j, &x)| x && inside_shift(j, m, shift))
                .collect();
            let (params, chi2, cov) = least_squares(&y, &design, &self.w, &inside, 1);
            // Compared with the other models over all the samples they fit: the left-out ends
            // counted at the mean residual of the rest.
            let used = inside.iter().filter(|&&x| x).count().max(1) as f64;
            let chi2 = chi2 * include.iter().filter(|&&x| x).count() as f64 / used;
            let step = params.first().copied().unwrap_or(0.0);
            if !step.is_finite() {
                break;
            }
            tau += step;
            last = Some((chi2, cov));
            if step.abs() < 1e-6 * dt {
                break;
            }
        }
        if let Some((chi2, cov)) = last {
            self.push(FaultKind::Delay, (vec![tau], chi2, cov), None, None);
        }
    }

    /// Orientation: Gauss–Newton on θ, the readings (R n)·f.
    fn orientation(&mut self) {
        let m = self.m();
        let mut turn = Mat3::identity();
        let mut last = None;
        for _ in 0..4 {
            let dirs: Vec<Vec3> = self
                .sensor
                .iter()
                .map(|&c| turn * self.channels[c].direction)
                .collect();
            let y: Vec<Vec<f64>> = self
                .sensor
                .iter()
                .zip(&dirs)
                .map(|(&c, n)| {
                    let rc = self.predicted(c, n);
                    (0..m).map(|j| self.reading(c, j) - rc[j]).collect()
                })
                .collect();
            let design: Vec<Vec<Vec<f64>>> = self
                .sensor
                .iter()
                .zip(&dirs)
                .map(|(&c, n)| {
                    (0..3)
                        .map(|a| (0..m).map(|j| n.cross(&self.field(c, j))[a]).collect())
                        .collect()
                })
                .collect();
            let (params, chi2, cov) = least_squares(&y, &design, &self.w, self.include, 3);
            let step = Vec3::new(params[0], params[1], params[2]);
            turn = *Rotation::exp(&step).matrix() * turn;
            last = Some((chi2, cov));
            if step.norm() < 1e-9 {
                break;
            }
        }
        if let Some((chi2, cov)) = last {
            let theta = Rotation::from_matrix_unchecked(turn).log();
            let fit = (theta.as_slice().to_vec(), chi2, cov);
            self.push(FaultKind::Orientation, fit, None, None);
        }
    }

    /// A dead channel: constant where the motion moves it.
    fn dead(&mut self, sigma: &[f64]) {
        let m = self.m();
        for (i, &c) in self.sensor.iter().enumerate() {
            let vals: Vec<f64> = (0..m)
                .filter(|&j| self.include[j])
                .map(|j| self.reading(c, j))
                .collect();
            let spread = vals.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - vals.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            let r = &self.r[i];
            let moves = r.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - r.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            if spread <= DEAD_SPREAD * vals.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-300)
                && moves > DEAD_MOTION * sigma[c]
            {
                self.fits.push(Fit {
                    kind: FaultKind::Dead,
                    cost: f64::NEG_INFINITY,
                    chi2: 0.0,
                    params: Vec::new(),
                    cov: Vec::new(),
                    channel: Some(c),
                    other: None,
                });
            }
        }
    }

    /// The fault: the model of least cost, unless it is no better than none (`chi2_none`) by a
    /// parameter's worth; `loose` when even it leaves the misfit unexplained.
    fn choose(&self, chi2_none: f64) -> Option<Fault> {
        let fits = &self.fits;
        let mut best = fits.iter().min_by(|a, b| a.cost.total_cmp(&b.cost))?;
        // A gain below −100 % reverses the channel: that is its polarity (no sensor reads a fraction
        // of the truth with the sign turned), whatever the others' motion leaves of the size.
        if best.kind == FaultKind::Gain
            && best.params.first().is_some_and(|&g| g < REVERSED)
            && let Some(p) = fits
                .iter()
                .find(|f| f.kind == FaultKind::Polarity && f.channel == best.channel)
        {
            best = p;
        }
        // A model no better than none by at least one parameter's worth (a polarity or gain of a
        // channel that reads ≈ 0 throughout) identifies nothing.
        if best.kind != FaultKind::Dead && best.cost + self.penalty >= chi2_none {
            return None;
        }
        // Explained: the best model removes at least half the misfit, or leaves no more than the
        // noise would.
        let explained = best.kind == FaultKind::Dead
            || best.chi2 <= EXPLAINED * chi2_none
            || best.chi2 <= NOISE_ONLY * self.n_read;
        if !explained {
            return Some(Fault {
                kind: FaultKind::Loose,
                channel: None,
                size: 0.0,
                sd: 0.0,
                unit: "",
                axis: None,
                correction: Correction::None,
            });
        }
        let sample = self.motion.dt / self.motion.stride.max(1) as f64;
        Some(describe(best, self.channels, sample))
    }
}

/// A fault of `kind` sized by `params` (covariance `cov`, row-major) on channel `channel` and,
/// for a swap, `other` (indices into `channels`; `None` for a fault of the whole sensor), in
/// the units `gyrofree check` reports, `sample` the record's sample spacing (s) a delay is counted in: how any fit
/// of a fault model, here or on the whole array, is described.
pub(crate) fn sized(
    kind: FaultKind,
    params: Vec<f64>,
    cov: Vec<f64>,
    (channel, other): (Option<usize>, Option<usize>),
    channels: &[Channel],
    sample: f64,
) -> Fault {
    let fit = Fit {
        kind,
        cost: 0.0,
        chi2: 0.0,
        params,
        cov,
        channel,
        other,
    };
    describe(&fit, channels, sample)
}

/// The fault a fit found, in the units `gyrofree check` reports (`sample`: the record's sample
/// spacing, s).
fn describe(fit: &Fit, channels: &[Channel], sample: f64) -> Fault {
    let name = |c: Option<usize>| c.map(|c| channels[c].column.clone());
    let var = |i: usize| {
        fit.cov
            .get(i * fit.params.len() + i)
            .copied()
            .unwrap_or(0.0)
    };
    let vector = || Vec3::new(fit.params[0], fit.params[1], fit.params[2]);
    let along = |v: &Vec3| -> f64 {
        // The variance of |v| along its own direction (any, for v = 0).
        let u = v.try_normalize(0.0).unwrap_or_else(Vec3::x);
        let mut s = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                s += u[a] * u[b] * fit.cov[a * 3 + b];
            }
        }
        s.max(0.0).sqrt()
    };
    let (size, sd, unit, axis, correction) = match fit.kind {
        FaultKind::Orientation => {
            let th = vector();
            let a = th.norm();
            let axis = if a > 0.0 { th / a } else { Vec3::x() };
            (
                a.to_degrees(),
                along(&th).to_degrees(),
                "deg",
                Some([axis.x, axis.y, axis.z]),
                Correction::Turn(*Rotation::exp(&th).matrix()),
            )
        }
        FaultKind::Position => {
            let d = vector();
            let n = d.norm();
            let axis = if n > 0.0 { d / n } else { Vec3::x() };
            (
                n * 1e3,
                along(&d) * 1e3,
                "mm",
                Some([axis.x, axis.y, axis.z]),
                Correction::Move(d),
            )
        }
        FaultKind::Gain => (
            fit.params[0] * 100.0,
            var(0).max(0.0).sqrt() * 100.0,
            "%",
            None,
            Correction::Gain(fit.channel.unwrap_or(0), 1.0 + fit.params[0]),
        ),
        FaultKind::Polarity => (
            0.0,
            0.0,
            "",
            None,
            Correction::Gain(fit.channel.unwrap_or(0), -1.0),
        ),
        FaultKind::SwappedAxes => (
            0.0,
            0.0,
            "",
            None,
            Correction::Swap(fit.channel.unwrap_or(0), fit.other.unwrap_or(0)),
        ),
        FaultKind::Delay => (
            fit.params[0] / sample,
            var(0).max(0.0).sqrt() / sample,
            "samples",
            None,
            Correction::None,
        ),
        _ => (0.0, 0.0, "", None, Correction::None),
    };
    let channel = match fit.kind {
        FaultKind::SwappedAxes => Some(format!(
            "{},{}",
            name(fit.channel).unwrap_or_default(),
            name(fit.other).unwrap_or_default()
        )),
        _ => name(fit.channel),
    };
    Fault {
        kind: fit.kind,
        channel,
        size,
        sd,
        unit,
        axis,
        correction,
    }
}

#[cfg(test)]
mod tests {
    use super::super::lsq::shifted;
    use super::{FaultKind, Motion, identify};
    use gyrofree_array::ArrayGeometry;
    use gyrofree_so3::{Mat3, Vec3, hat, hat_squared};

    #[test]
    fn a_cubic_is_shifted_exactly_and_integer_shifts_are_the_samples() {
        let v: Vec<f64> = (0..40)
            .map(|j| f64::from(j).powi(3) * 1e-3 - f64::from(j))
            .collect();
        let s = shifted(&v, 2.0);
        assert_eq!(&s[2..], &v[..38]);
        let f = shifted(&v, 0.3);
        for (j, got) in f.iter().enumerate().take(37).skip(3) {
            let x = j as f64 - 0.3;
            let want = x.powi(3) * 1e-3 - x;
            assert!((got - want).abs() < 1e-12, "{j}: {got} vs {want}");
        }
    }

    /// A closed-form motion (ω and α in closed form, ω̇ = α), four triads, exact readings with
    /// sensor s0's three channels 2 samples late: identified as a delay of 2 samples to 10⁻³
    /// (the first-order model `−τ dr/dt` alone gave 1.95–1.98 on the benchmark's impacts).
    #[test]
    fn a_two_sample_delay_is_sized_in_closed_form() {
        let positions = [
            Vec3::new(0.03, 0.0, 0.0),
            Vec3::new(-0.015, 0.03, 0.0),
            Vec3::new(-0.015, -0.03, 0.01),
            Vec3::new(0.0, 0.0, 0.04),
        ];
        let geo = ArrayGeometry::triads("t", &positions, &[Mat3::identity(); 4], Vec3::zeros());
        let channels = geo.channels();
        let dt = 1e-4;
        let omega = |t: f64| {
            Vec3::new(
                20.0 * (40.0 * t).sin(),
                5.0 + 30.0 * t,
                -8.0 * (25.0 * t).cos(),
            )
        };
        let alpha = |t: f64| Vec3::new(800.0 * (40.0 * t).cos(), 30.0, 200.0 * (25.0 * t).sin());
        let q = |t: f64| Vec3::new(9.0 * (30.0 * t).sin(), 2.0, 9.8 + t);
        let p = |t: f64| hat(&alpha(t)) + hat_squared(&omega(t));
        let m = 600;
        let times: Vec<f64> = (0..m).map(|j| j as f64 * dt).collect();
        let ps: Vec<Mat3> = times.iter().map(|&t| p(t)).collect();
        let qs: Vec<Vec3> = times.iter().map(|&t| q(t)).collect();
        let k = channels.len();
        let mut rows = vec![0.0; m * k];
        for (j, &t) in times.iter().enumerate() {
            for (c, ch) in channels.iter().enumerate() {
                let at = if c < 3 { t - 2.0 * dt } else { t };
                rows[j * k + c] = ch.direction.dot(&(p(at) * ch.position + q(at)));
            }
        }
        let fault = identify(
            channels,
            &[0, 1, 2],
            &rows,
            &Motion {
                p: &ps,
                q: &qs,
                dt,
                stride: 1,
            },
            &[0.01; 12],
            &vec![true; m],
        )
        .expect("a fault");
        assert_eq!(fault.kind, FaultKind::Delay, "{fault:?}");
        assert!((fault.size - 2.0).abs() < 1e-3, "{fault:?}");
    }
}
