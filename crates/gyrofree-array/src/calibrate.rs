//! Calibration of an array from its own records (THEORY §8b): the rest stage.
//!
//! A channel reads `m = g · n̂·f*(X̂) + o` with gain g, offset o, its sensor's axes turned by a
//! small rotation `R_s` (`n̂ = R_s n`). At rest `f* = Qᵀ(−g_vec)` is the same vector `u_j`
//! (|u_j| = standard gravity) at every sensor, so rest poses in several orientations fix, per
//! channel, g and o, and per sensor `R_s` up to one common rotation (the choice of body frame:
//! pinned by a zero mean rotation correction). Unknowns: 2 per channel, 3 per sensor, 2 per pose
//! (the direction of gravity); solved by Levenberg–Marquardt on the weighted residuals of the
//! pose means, standard deviations from the normal equations.
//!
//! Positions are not observable at rest (no rotation, no P): they are left nominal and the result
//! says so.

use crate::{ArrayGeometry, Readings, STANDARD_GRAVITY};
use gyrofree_so3::{Mat3, Vec3};
use nalgebra::{DMatrix, DVector};

/// Options of [`calibrate_rest`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestOptions {
    /// Magnitude of gravity, m/s² (default standard gravity).
    pub gravity: f64,
    /// Length of the windows rest is detected on, s (default 0.05).
    pub window: f64,
    /// Levenberg–Marquardt iteration limit (default 100).
    pub max_iterations: usize,
}

impl Default for RestOptions {
    fn default() -> Self {
        Self {
            gravity: STANDARD_GRAVITY,
            window: 0.05,
            max_iterations: 100,
        }
    }
}

/// One rest interval of a record: the mean and the standard deviation of the mean per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct RestPose {
    /// Index of the record among the inputs.
    pub record: usize,
    /// First and one-past-last sample.
    pub samples: (usize, usize),
    /// Mean reading per channel, m/s².
    pub mean: Vec<f64>,
    /// Standard deviation of that mean per channel, m/s².
    pub sigma: Vec<f64>,
}

/// A fitted parameter: its correction from the nominal value and its standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// Its standard deviation from the normal equations.
    pub std: f64,
}

/// What calibration found for one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelCalibration {
    /// The channel's column.
    pub column: String,
    /// Gain (nominal 1).
    pub gain: Estimate,
    /// Offset, m/s² (nominal 0).
    pub offset: Estimate,
}

/// What calibration found for one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorCalibration {
    /// The sensor's name.
    pub name: String,
    /// The turn of its axes, rotation vector (rad, body frame), with standard deviations.
    pub rotation: [Estimate; 3],
    /// Its position shift (m), when the records determine it.
    pub shift: Option<[Estimate; 3]>,
}

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The calibrated geometry: axes turned, gains and offsets set, positions as determined.
    pub geometry: ArrayGeometry,
    /// Per channel, in the geometry's order.
    pub channels: Vec<ChannelCalibration>,
    /// Per sensor, in order of first appearance.
    pub sensors: Vec<SensorCalibration>,
    /// The rest poses used.
    pub poses: Vec<RestPose>,
    /// Root-mean-square of the pose residuals over their standard deviations, before (nominal)
    /// and after.
    pub rest_rms: (f64, f64),
    /// What the records could not determine (left nominal), one sentence each.
    pub undetermined: Vec<String>,
}

impl Calibration {
    /// The nominal geometry taken as it is (no rest record): gains, offsets and turns left
    /// nominal with unknown (NaN) standard deviations and said so in
    /// [`Calibration::undetermined`]; [`calibrate_positions`] can start from it.
    #[must_use]
    pub fn nominal(geometry: &ArrayGeometry) -> Self {
        let unknown = |value: f64| Estimate {
            value,
            std: f64::NAN,
        };
        let (names, _) = sensors(geometry);
        Self {
            geometry: geometry.clone(),
            channels: geometry
                .channels
                .iter()
                .map(|c| ChannelCalibration {
                    column: c.column.clone(),
                    gain: unknown(c.gain),
                    offset: unknown(c.offset),
                })
                .collect(),
            sensors: names
                .into_iter()
                .map(|name| SensorCalibration {
                    name,
                    rotation: [unknown(0.0); 3],
                    shift: None,
                })
                .collect(),
            poses: Vec::new(),
            rest_rms: (f64::NAN, f64::NAN),
            undetermined: vec![
                "gains, offsets and sensor turns: no rest record (rest poses in several orientations fix them); left nominal".into(),
                "sensor positions: no record with rotation; left nominal".into(),
            ],
        }
    }
}

/// Why a calibration cannot be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// A record of a different array.
    #[error("record {record}: {found} channels, the array has {expected}")]
    Channels {
        /// Index of the record.
        record: usize,
        /// Channels of the record.
        found: usize,
        /// Channels of the array.
        expected: usize,
    },
    /// A record without a rest interval.
    #[error(
        "record {record}: no rest interval found (the readings never stay constant for {window} s with a specific force of {gravity} m/s² ± 10 %)"
    )]
    NoRest {
        /// Index of the record.
        record: usize,
        /// Window length, s.
        window: f64,
        /// Gravity, m/s².
        gravity: f64,
    },
    /// Rest poses that do not orient gravity in enough directions.
    #[error(
        "{poses} rest pose(s) found, orienting gravity along {spread}: at least 3 orientations not in one plane are needed (turn the body so gravity points along each body axis, say)"
    )]
    TooFewOrientations {
        /// Poses found.
        poses: usize,
        /// Description of their spread.
        spread: String,
    },
    /// An ω estimate whose length is not the record's.
    #[error("record {record}: {found} values of ω for {expected} samples")]
    OmegaLength {
        /// Index of the record.
        record: usize,
        /// Values given.
        found: usize,
        /// Samples of the record.
        expected: usize,
    },
    /// A record with fewer samples than a window.
    #[error("record {record}: {samples} samples, shorter than one rest window")]
    TooShort {
        /// Index of the record.
        record: usize,
        /// Samples.
        samples: usize,
    },
}

/// The rest intervals of a record: windows of `window` s in which every channel stays within
/// three times the record's quietest noise level, and the readings fit one gravity vector
/// (`|u|` within 10 % of `gravity`, residual under 5 % of it), merged when consecutive.
///
/// # Errors
/// [`CalibrationError::TooShort`].
pub fn rest_poses(
    geometry: &ArrayGeometry,
    record: usize,
    readings: &Readings,
    opts: &RestOptions,
) -> Result<Vec<RestPose>, CalibrationError> {
    let k = geometry.len();
    let n = readings.len();
    let dt = if n > 1 {
        (readings.t[n - 1] - readings.t[0]) / (n - 1) as f64
    } else {
        f64::INFINITY
    };
    let w = ((opts.window / dt).round() as usize).max(8);
    if n < w {
        return Err(CalibrationError::TooShort { record, samples: n });
    }
    let windows = n / w;
    let row = |s: usize| &readings.values[s * k..(s + 1) * k];
    // Per window: the largest channel std and the mean.
    let mut stats = Vec::with_capacity(windows);
    for i in 0..windows {
        let (a, b) = (i * w, (i + 1) * w);
        let mut mean = vec![0.0; k];
        for s in a..b {
            for (m, v) in mean.iter_mut().zip(row(s)) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= w as f64);
        let worst = mean
            .iter()
            .enumerate()
            .map(|(c, m)| {
                ((a..b).map(|s| (row(s)[c] - m).powi(2)).sum::<f64>() / (w - 1) as f64).sqrt()
            })
            .fold(0.0, f64::max);
        stats.push((worst, mean));
    }
    let mut sorted: Vec<f64> = stats.iter().map(|s| s.0).collect();
    sorted.sort_by(f64::total_cmp);
    let quiet = sorted[sorted.len() / 20];
    let limit = (3.0 * quiet).max(1e-9 * opts.gravity);
    // The directions as a least-squares map from a gravity vector to the readings.
    let nmat = DMatrix::from_fn(k, 3, |r, c| geometry.channels[r].direction[c]);
    let pinv = nmat.clone().pseudo_inverse(1e-12).ok();
    let fits_gravity = |mean: &[f64]| -> bool {
        let Some(p) = &pinv else { return false };
        let m = DVector::from_column_slice(mean);
        let u = p * &m;
        let resid = (&nmat * &u - &m).norm() / (k as f64).sqrt();
        (u.norm() - opts.gravity).abs() <= 0.1 * opts.gravity && resid <= 0.05 * opts.gravity
    };
    let mut poses = Vec::new();
    let mut i = 0;
    while i < windows {
        if !(stats[i].0 <= limit && fits_gravity(&stats[i].1)) {
            i += 1;
            continue;
        }
        let start = i;
        while i < windows && stats[i].0 <= limit && fits_gravity(&stats[i].1) {
            i += 1;
        }
        let (a, b) = (start * w, i * w);
        let len = (b - a) as f64;
        let mut mean = vec![0.0; k];
        for s in a..b {
            for (m, v) in mean.iter_mut().zip(row(s)) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= len);
        let sigma = (0..k)
            .map(|c| {
                let var = (a..b).map(|s| (row(s)[c] - mean[c]).powi(2)).sum::<f64>()
                    / (len - 1.0).max(1.0);
                (var / len).sqrt()
            })
            .collect();
        poses.push(RestPose {
            record,
            samples: (a, b),
            mean,
            sigma,
        });
    }
    Ok(poses)
}

/// The covariance of a fit whose data rows are the first `rows` of `j`, in the subspace where
/// the `count` three-vectors starting at `first` sum to zero (the gauge: a common turn or shift),
/// scaled by `s2`: `B (Bᵀ JᵀJ B)⁻¹ Bᵀ s2`, B an orthonormal basis of that subspace. Gauge rows in
/// `j` are ignored.
fn gauge_fixed_cov(
    j: &DMatrix<f64>,
    rows: usize,
    first: usize,
    count: usize,
    s2: f64,
) -> DMatrix<f64> {
    let np = j.ncols();
    let jd = j.rows(0, rows);
    let h = jd.transpose() * jd;
    let c: DMatrix<f64> = DMatrix::from_fn(3, np, |a, p| {
        if p >= first && p < first + 3 * count && (p - first) % 3 == a {
            1.0
        } else {
            0.0
        }
    });
    // Basis of {x : C x = 0}: the eigenvectors of CᵀC with eigenvalue 0.
    let ctc: DMatrix<f64> = c.transpose() * &c;
    let eig = nalgebra::SymmetricEigen::new(ctc);
    let null: Vec<usize> = (0..np)
        .filter(|&i| eig.eigenvalues[i].abs() < 1e-9)
        .collect();
    let b = DMatrix::from_fn(np, null.len(), |p, q| eig.eigenvectors[(p, null[q])]);
    let reduced = b.transpose() * h * &b;
    match reduced.try_inverse() {
        Some(inv) => &b * inv * b.transpose() * s2,
        None => DMatrix::zeros(np, np),
    }
}

/// The sensors' names in order of first appearance, and the sensor of each channel.
fn sensors(geometry: &ArrayGeometry) -> (Vec<String>, Vec<usize>) {
    let mut names: Vec<String> = Vec::new();
    let of = geometry
        .channels
        .iter()
        .map(|c| {
            names
                .iter()
                .position(|s| *s == c.sensor)
                .unwrap_or_else(|| {
                    names.push(c.sensor.clone());
                    names.len() - 1
                })
        })
        .collect();
    (names, of)
}

/// How [`least_squares`] runs.
struct Lm {
    max_iterations: usize,
    /// Initial damping.
    lambda: f64,
    /// Largest |step component| (a trust region; infinite for none).
    max_step: f64,
    /// Stop when a step improves the cost by less than this fraction.
    rel_tol: f64,
    /// Finite-difference step of parameter value x.
    h: fn(f64) -> f64,
}

/// Forward-difference Jacobian of `f` at `x` (`r0 = f(x)`), the columns on every core; a column
/// where `f` fails stays zero.
fn fd_jacobian<F>(f: &F, x: &DVector<f64>, r0: &DVector<f64>, h: fn(f64) -> f64) -> DMatrix<f64>
where
    F: Fn(&DVector<f64>) -> Option<DVector<f64>> + Sync,
{
    use rayon::prelude::*;
    let np = x.len();
    let cols: Vec<Option<DVector<f64>>> = (0..np)
        .into_par_iter()
        .map(|p| {
            let step = h(x[p]);
            let mut xp = x.clone();
            xp[p] += step;
            f(&xp).map(|rp| (rp - r0) / step)
        })
        .collect();
    let mut j = DMatrix::zeros(r0.len(), np);
    for (p, c) in cols.into_iter().enumerate() {
        if let Some(c) = c {
            j.set_column(p, &c);
        }
    }
    j
}

/// Levenberg–Marquardt on `f` from `x` with residuals `r = f(x)`: damped Gauss–Newton steps
/// (capped at `lm.max_step`), kept only when the cost falls. Returns the solution and its
/// residuals.
fn least_squares<F>(
    f: &F,
    mut x: DVector<f64>,
    mut r: DVector<f64>,
    lm: &Lm,
) -> (DVector<f64>, DVector<f64>)
where
    F: Fn(&DVector<f64>) -> Option<DVector<f64>> + Sync,
{
    let np = x.len();
    let mut cost = r.norm_squared();
    let mut lambda = lm.lambda;
    for _ in 0..lm.max_iterations {
        let j = fd_jacobian(f, &x, &r, lm.h);
        let jtj = j.transpose() * &j;
        let jtr = j.transpose() * &r;
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for d in 0..np {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(mut step) = a.cholesky().map(|c| c.solve(&(-&jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let norm = step.amax();
            if norm > lm.max_step {
                step *= lm.max_step / norm;
            }
            let xt = &x + &step;
            if let Some(rt) = f(&xt) {
                let ct = rt.norm_squared();
                if ct.is_finite() && ct < cost {
                    let rel = (cost - ct) / cost.max(f64::MIN_POSITIVE);
                    x = xt;
                    r = rt;
                    cost = ct;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = rel > lm.rel_tol;
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (x, r)
}

/// `exp(hat(r))`.
fn rotation(r: &Vec3) -> Mat3 {
    let th = r.norm();
    let k = gyrofree_so3::hat(r);
    if th < 1e-12 {
        return Mat3::identity() + k;
    }
    Mat3::identity() + k * (th.sin() / th) + k * k * ((1.0 - th.cos()) / (th * th))
}

/// Two unit vectors orthogonal to `u` and to each other.
fn tangent_basis(u: &Vec3) -> (Vec3, Vec3) {
    let a = if u.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = u.cross(&a).normalize();
    (e1, u.cross(&e1).normalize())
}

struct RestProblem<'a> {
    geometry: &'a ArrayGeometry,
    poses: &'a [RestPose],
    /// Sensor of each channel.
    sensor_of: Vec<usize>,
    sensors: usize,
    /// The nominal gravity direction of each pose and its tangent basis.
    base: Vec<(Vec3, Vec3, Vec3)>,
    gravity: f64,
    weight_floor: f64,
}

impl RestProblem<'_> {
    fn k(&self) -> usize {
        self.geometry.len()
    }

    fn params(&self) -> usize {
        2 * self.k() + 3 * self.sensors + 2 * self.poses.len()
    }

    /// (gain, offset, rotations, gravity vectors) of a parameter vector.
    fn unpack(&self, x: &DVector<f64>) -> (Vec<f64>, Vec<f64>, Vec<Mat3>, Vec<Vec3>) {
        let k = self.k();
        let gains = (0..k).map(|c| 1.0 + x[c]).collect();
        let offsets = (0..k).map(|c| x[k + c]).collect();
        let rots = (0..self.sensors)
            .map(|s| {
                let i = 2 * k + 3 * s;
                rotation(&Vec3::new(x[i], x[i + 1], x[i + 2]))
            })
            .collect();
        let us = self
            .base
            .iter()
            .enumerate()
            .map(|(j, (u0, e1, e2))| {
                let i = 2 * k + 3 * self.sensors + 2 * j;
                (u0 + e1 * x[i] + e2 * x[i + 1]).normalize() * self.gravity
            })
            .collect();
        (gains, offsets, rots, us)
    }

    /// Weighted residuals: one per (pose, channel), then three rows pinning the mean rotation.
    fn residuals(&self, x: &DVector<f64>) -> DVector<f64> {
        let k = self.k();
        let (g, o, r, u) = self.unpack(x);
        let mut out = DVector::zeros(self.poses.len() * k + 3);
        for (j, p) in self.poses.iter().enumerate() {
            for c in 0..k {
                let ch = &self.geometry.channels[c];
                let n = r[self.sensor_of[c]] * ch.direction;
                let model = g[c] * n.dot(&u[j]) + o[c];
                out[j * k + c] = (p.mean[c] - model) / p.sigma[c].max(self.weight_floor);
            }
        }
        // Σ_s r_s = 0, weighted far above the data.
        let w = 1e3 / self.weight_floor;
        for a in 0..3 {
            out[self.poses.len() * k + a] =
                w * (0..self.sensors).map(|s| x[2 * k + 3 * s + a]).sum::<f64>();
        }
        out
    }
}

/// Record `i` has the array's `k` channels.
fn same_channels(i: usize, r: &Readings, k: usize) -> Result<(), CalibrationError> {
    if r.channels == k {
        Ok(())
    } else {
        Err(CalibrationError::Channels {
            record: i,
            found: r.channels,
            expected: k,
        })
    }
}

/// The rest stage: gains, offsets and sensor turns from rest poses found in `records` (each
/// a record of `nominal`'s channels, raw readings in m/s²). Positions stay nominal.
///
/// # Errors
/// [`CalibrationError::Channels`] for a record of another array, [`CalibrationError::NoRest`]
/// for a record with no rest interval, [`CalibrationError::TooFewOrientations`] when the poses
/// do not orient gravity along 3 directions out of one plane.
pub fn calibrate_rest(
    nominal: &ArrayGeometry,
    records: &[&Readings],
    opts: &RestOptions,
) -> Result<Calibration, CalibrationError> {
    let k = nominal.len();
    let mut poses = Vec::new();
    for (i, r) in records.iter().enumerate() {
        same_channels(i, r, k)?;
        let p = rest_poses(nominal, i, r, opts)?;
        if p.is_empty() {
            return Err(CalibrationError::NoRest {
                record: i,
                window: opts.window,
                gravity: opts.gravity,
            });
        }
        poses.extend(p);
    }
    // The nominal gravity direction of each pose.
    let nmat = DMatrix::from_fn(k, 3, |r, c| nominal.channels[r].direction[c]);
    let pinv = nmat
        .pseudo_inverse(1e-12)
        .unwrap_or_else(|_| DMatrix::zeros(3, k));
    let dirs: Vec<Vec3> = poses
        .iter()
        .map(|p| {
            let u = &pinv * DVector::from_column_slice(&p.mean);
            Vec3::new(u[0], u[1], u[2]).normalize()
        })
        .collect();
    let spread = {
        let m = DMatrix::from_fn(dirs.len(), 3, |r, c| dirs[r][c]);
        let sv = m.singular_values();
        let smax = sv.max();
        sv.iter().filter(|&&s| s > 0.15 * smax).count()
    };
    if poses.len() < 3 || spread < 3 {
        return Err(CalibrationError::TooFewOrientations {
            poses: poses.len(),
            spread: match spread {
                0 | 1 => "one direction".into(),
                2 => "directions in one plane".into(),
                _ => "3 directions".into(),
            },
        });
    }
    let (sensor_names, sensor_of) = sensors(nominal);
    let sigma_all: Vec<f64> = poses.iter().flat_map(|p| p.sigma.iter().copied()).collect();
    let mut sorted = sigma_all.clone();
    sorted.sort_by(f64::total_cmp);
    let weight_floor = (sorted[sorted.len() / 2] * 1e-3).max(1e-12 * opts.gravity);
    let problem = RestProblem {
        geometry: nominal,
        poses: &poses,
        sensor_of,
        sensors: sensor_names.len(),
        base: dirs
            .iter()
            .map(|u| {
                let (e1, e2) = tangent_basis(u);
                (*u, e1, e2)
            })
            .collect(),
        gravity: opts.gravity,
        weight_floor,
    };
    let np = problem.params();
    let x0 = DVector::zeros(np);
    let r0 = problem.residuals(&x0);
    let data_rows = poses.len() * k;
    let rms = |r: &DVector<f64>| (r.rows(0, data_rows).norm_squared() / data_rows as f64).sqrt();
    let before = rms(&r0);
    let f = |x: &DVector<f64>| Some(problem.residuals(x));
    let rest_h: fn(f64) -> f64 = |x| 1e-7 * (1.0 + x.abs());
    let lm = Lm {
        max_iterations: opts.max_iterations,
        lambda: 1e-3,
        max_step: f64::INFINITY,
        rel_tol: 1e-15,
        h: rest_h,
    };
    let (x, r) = least_squares(&f, x0, r0, &lm);
    let after = rms(&r);
    // Standard deviations: (JᵀJ)⁻¹ scaled by the reduced χ² when the fit is worse than its
    // weights say.
    let j = fd_jacobian(&f, &x, &r, rest_h);
    let dof = data_rows.saturating_sub(np - 2 * poses.len() + 3).max(1);
    let chi2 = r.rows(0, data_rows).norm_squared() / dof as f64;
    let cov = gauge_fixed_cov(&j, data_rows, 2 * k, problem.sensors, chi2.max(1.0));
    let est = |i: usize, value: f64| Estimate {
        value,
        std: cov[(i, i)].max(0.0).sqrt(),
    };
    let (gains, offsets, rots, _) = problem.unpack(&x);
    let channels: Vec<ChannelCalibration> = (0..k)
        .map(|c| ChannelCalibration {
            column: nominal.channels[c].column.clone(),
            gain: est(c, gains[c]),
            offset: est(k + c, offsets[c]),
        })
        .collect();
    let sensors = sensor_names
        .iter()
        .enumerate()
        .map(|(s, name)| SensorCalibration {
            name: name.clone(),
            rotation: std::array::from_fn(|a| est(2 * k + 3 * s + a, x[2 * k + 3 * s + a])),
            shift: None,
        })
        .collect();
    let mut geometry = nominal.clone();
    for (c, ch) in geometry.channels.iter_mut().enumerate() {
        ch.direction = (rots[problem.sensor_of[c]] * ch.direction).normalize();
        ch.gain = gains[c];
        ch.offset = offsets[c];
    }
    Ok(Calibration {
        geometry,
        channels,
        sensors,
        poses,
        rest_rms: (before, after),
        undetermined: vec![
            "sensor positions: a body at rest has no rotation, so rest records cannot place the sensors; left nominal".into(),
        ],
    })
}

/// Options of [`calibrate_positions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicOptions {
    /// At most this many sample triples per record enter the fit (evenly spaced among the
    /// samples of largest |ω|).
    pub max_samples: usize,
    /// Levenberg–Marquardt iteration limit.
    pub max_iterations: usize,
    /// Largest position step per iteration, m (a trust region: the cost is far from quadratic
    /// beyond a few millimetres).
    pub max_step: f64,
    /// Half the baseline of the central difference of ω, s (default 1 ms).
    pub derivative_span: f64,
}

impl Default for DynamicOptions {
    fn default() -> Self {
        Self {
            max_samples: 1500,
            max_iterations: 60,
            max_step: 2e-3,
            derivative_span: 1e-3,
        }
    }
}

/// One sample group of a dynamic record: the calibrated readings at k − 2L … k + 2L and the
/// time L samples span.
struct Triple {
    /// Readings at k − 2L, k − L, k, k + L, k + 2L.
    rows: [Vec<f64>; 5],
    h: f64,
    /// ω at sample k with its sign carried continuously along the record (nominal geometry):
    /// the roots are aligned with it.
    reference: Vec3,
}

/// The drift-free per-sample residual of THEORY §8b at sample k: `sym P − hat(ω)²` with ω the
/// closest skew square of sym P (6 weighted components), and α − dω/dt with dω/dt the
/// fourth-order central difference of the roots over ±2L samples, their signs carried from
/// sample k (3 components), all over |sym P| at k (scale-free: no fit gains by inflating the
/// array).
fn triple_residual(rec: &crate::Reconstructor, tr: &Triple, out: &mut Vec<f64>) {
    let f: [crate::AccelerationField; 5] =
        std::array::from_fn(|i| rec.reconstruct(&tr.rows[i]).unwrap_or_default());
    let root = |i: usize| gyrofree_so3::roots::skew_square_approx(&f[i].sym_p());
    let align = |x: Vec3, to: &Vec3| if x.dot(to) < 0.0 { -x } else { x };
    let w = align(root(2).omega, &tr.reference);
    let ws: [Vec3; 5] = std::array::from_fn(|i| align(root(i).omega, &w));
    let alpha = f[2].alpha();
    // Fourth-order central difference: (−ω(+2L) + 8ω(+L) − 8ω(−L) + ω(−2L)) / (12 L Δt).
    let dw = (ws[0] - ws[1] * 8.0 + ws[3] * 8.0 - ws[4]) / (12.0 * tr.h);
    let sym = f[2].sym_p();
    let r = sym - gyrofree_so3::hat_squared(&w);
    // Relative to |sym P| at the sample: absolute residuals would all shrink as the positions
    // grow (P ∝ 1/size), and the fit would inflate the array.
    let scale = 1.0 / sym.norm().max(f64::MIN_POSITIVE);
    out.extend(
        [
            r[(0, 0)],
            r[(1, 1)],
            r[(2, 2)],
            r[(0, 1)] * std::f64::consts::SQRT_2,
            r[(0, 2)] * std::f64::consts::SQRT_2,
            r[(1, 2)] * std::f64::consts::SQRT_2,
        ]
        .map(|x| x * scale),
    );
    out.extend((alpha - dw).iter().map(|x| x * scale));
}

/// The dynamic stage: sensor positions from records with rotation, the rest stage's gains,
/// offsets and turns held (`rest` is [`calibrate_rest`]'s result; the records are raw readings
/// in m/s² of its array). The shifts have zero mean over the sensors (a common shift is the
/// choice of origin). Gauss–Newton with Levenberg–Marquardt damping and a trust region from the
/// nominal positions, on the drift-free residual of THEORY §8b, each kind weighted by its median
/// size at the start. `omega` holds, per record, an estimate of ω at every sample (the fused
/// method's with the rest-calibrated geometry, say): only its sign is used, to orient the square
/// roots of sym P (a sign carried sample to sample breaks where |ω| passes near zero, and a sign
/// chosen per sample from α biases the fit where α is small).
///
/// # Errors
/// [`CalibrationError::Channels`] for a record of another array; [`CalibrationError::TooShort`]
/// for a record of fewer than 3 samples; [`CalibrationError::OmegaLength`] when an ω estimate
/// does not cover its record.
pub fn calibrate_positions(
    rest: &Calibration,
    records: &[&Readings],
    omega: &[&[Vec3]],
    opts: &DynamicOptions,
) -> Result<Calibration, CalibrationError> {
    let geo0 = &rest.geometry;
    let k = geo0.len();
    let mut triples = Vec::new();
    for (i, r) in records.iter().enumerate() {
        same_channels(i, r, k)?;
        let n = r.len();
        if n < 3 {
            return Err(CalibrationError::TooShort {
                record: i,
                samples: n,
            });
        }
        let mut values = r.values.clone();
        geo0.calibrate_readings(&mut values);
        // The derivative's baseline: ±`derivative_span` (at least one sample), so that the
        // noise of dω/dt (and the bias it brings into the fit) stays small.
        let dt = (r.t[n - 1] - r.t[0]) / (n - 1) as f64;
        let lag = ((opts.derivative_span / dt).round() as usize).clamp(1, ((n - 1) / 4).max(1));
        let row = |s: usize| values[s * k..(s + 1) * k].to_vec();
        // The samples of largest |ω|² = −tr(sym P)/2 (nominal positions), evenly thinned.
        let rec = crate::Reconstructor::new(geo0).map_err(|_| CalibrationError::TooShort {
            record: i,
            samples: n,
        })?;
        let reference = omega.get(i).copied().unwrap_or(&[]);
        if reference.len() != n {
            return Err(CalibrationError::OmegaLength {
                record: i,
                found: reference.len(),
                expected: n,
            });
        }
        let mut w2: Vec<(f64, usize)> = (2 * lag..n.saturating_sub(2 * lag))
            .map(|s| {
                let f = rec
                    .reconstruct(&values[s * k..(s + 1) * k])
                    .unwrap_or_default();
                (-0.5 * f.sym_p().trace(), s)
            })
            .collect();
        w2.sort_by(|a, b| b.0.total_cmp(&a.0));
        w2.truncate(w2.len().div_ceil(2));
        w2.sort_by_key(|x| x.1);
        let step = w2.len().div_ceil(opts.max_samples.max(1)).max(1);
        for &(_, s) in w2.iter().step_by(step) {
            let h = 0.5 * (r.t[s + lag] - r.t[s - lag]);
            triples.push(Triple {
                rows: [
                    row(s - 2 * lag),
                    row(s - lag),
                    row(s),
                    row(s + lag),
                    row(s + 2 * lag),
                ],
                h,
                reference: reference[s],
            });
        }
    }
    let (sensor_names, sensor_of) = sensors(geo0);
    let ns = sensor_names.len();
    let np = 3 * ns;
    let geometry_at = |x: &DVector<f64>| {
        let mut g = geo0.clone();
        for (c, ch) in g.channels.iter_mut().enumerate() {
            let s = sensor_of[c];
            ch.position += Vec3::new(x[3 * s], x[3 * s + 1], x[3 * s + 2]);
        }
        g
    };
    // Raw residuals at x (form, then α parts per triple).
    let raw = |x: &DVector<f64>| -> Option<Vec<f64>> {
        let rec = crate::Reconstructor::new(&geometry_at(x)).ok()?;
        let mut out = Vec::with_capacity(triples.len() * 9);
        for t in &triples {
            triple_residual(&rec, t, &mut out);
        }
        Some(out)
    };
    let Some(r0) = raw(&DVector::zeros(np)) else {
        return Ok(rest.clone());
    };
    let median_abs = |range: std::ops::Range<usize>| {
        let mut v: Vec<f64> = r0
            .chunks(9)
            .flat_map(|c| c[range.clone()].iter().map(|x| x.abs()))
            .collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(1.0).max(1e-300)
    };
    let (wf, wa) = (1.0 / median_abs(0..6), 1.0 / median_abs(6..9));
    let gauge = 1e3 * wf.max(wa);
    let residuals = |x: &DVector<f64>| -> Option<DVector<f64>> {
        let r = raw(x)?;
        let mut out = DVector::zeros(r.len() + 3);
        for (i, v) in r.iter().enumerate() {
            out[i] = v * if i % 9 < 6 { wf } else { wa };
        }
        for a in 0..3 {
            out[r.len() + a] = gauge * (0..ns).map(|s| x[3 * s + a]).sum::<f64>();
        }
        Some(out)
    };
    let x0 = DVector::zeros(np);
    let Some(r0) = residuals(&x0) else {
        return Ok(rest.clone());
    };
    let dynamic_h: fn(f64) -> f64 = |_| 1e-7;
    let lm = Lm {
        max_iterations: opts.max_iterations,
        lambda: 1e-2,
        max_step: opts.max_step,
        rel_tol: 1e-12,
        h: dynamic_h,
    };
    let (x, r) = least_squares(&residuals, x0, r0, &lm);
    let j = fd_jacobian(&residuals, &x, &r, dynamic_h);
    let rows = r.len() - 3;
    let s2 = r.rows(0, rows).norm_squared() / (rows.saturating_sub(np - 3)).max(1) as f64;
    let cov = gauge_fixed_cov(&j, rows, 0, ns, s2);
    let mut out = rest.clone();
    out.geometry = geometry_at(&x);
    for (s, sensor) in out.sensors.iter_mut().enumerate() {
        sensor.shift = Some(std::array::from_fn(|a| Estimate {
            value: x[3 * s + a],
            std: cov[(3 * s + a, 3 * s + a)].max(0.0).sqrt(),
        }));
    }
    out.undetermined
        .retain(|u| !u.starts_with("sensor positions"));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Noise-free: positions alone wrong (no turns, unit gains): the dynamic stage lands on the
    /// true shifts.
    #[test]
    fn positions_alone_are_recovered_exactly_from_exact_data() {
        let pos = [
            Vec3::new(0.012, 0.0, 0.0),
            Vec3::new(-0.01, 0.016, 0.002),
            Vec3::new(-0.01, -0.016, 0.002),
            Vec3::new(-0.004, 0.0, 0.022),
        ];
        let nominal = ArrayGeometry::triads("t", &pos, &[Mat3::identity(); 4], Vec3::zeros());
        let shifts = [
            Vec3::new(0.8e-3, -0.3e-3, 0.2e-3),
            Vec3::new(-0.5e-3, 0.6e-3, -0.1e-3),
            Vec3::new(0.1e-3, -0.4e-3, 0.5e-3),
            Vec3::new(-0.4e-3, 0.1e-3, -0.6e-3),
        ];
        let mut rng = gyrofree_truth::SplitMix64::new(4);
        let motion = gyrofree_truth::ClosedFormMotion::random(&mut rng, 30.0, 25.0, 20.0, false);
        let n = 5000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
        let g = Vec3::new(0.0, 0.0, -STANDARD_GRAVITY);
        let mut values = Vec::new();
        for &ti in &t {
            let st = motion.state(ti);
            for (c, ch) in nominal.channels.iter().enumerate() {
                values.push(
                    ch.direction
                        .dot(&st.specific_force(&(ch.position + shifts[c / 3]), &g)),
                );
            }
        }
        let rec = Readings::new(t, values, 12);
        let rest = Calibration {
            geometry: nominal.clone(),
            channels: vec![],
            sensors: (0..4)
                .map(|i| SensorCalibration {
                    name: format!("s{i}"),
                    rotation: [Estimate::default(); 3],
                    shift: None,
                })
                .collect(),
            poses: vec![],
            rest_rms: (0.0, 0.0),
            undetermined: vec![],
        };
        let omega: Vec<Vec3> = rec.t.iter().map(|&t| motion.state(t).omega).collect();
        let cal =
            calibrate_positions(&rest, &[&rec], &[&omega], &DynamicOptions::default()).unwrap();
        for (s, sensor) in cal.sensors.iter().enumerate() {
            let got = sensor.shift.unwrap().map(|e| e.value);
            let err = (Vec3::from(got) - shifts[s]).norm();
            eprintln!("s{s}: {:?} error {:.2e} m", got, err);
            assert!(err < 1e-6, "s{s}: {err:e}");
        }
    }
}
