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

use crate::ArrayGeometry;
use gyrofree_record::{Readings, STANDARD_GRAVITY};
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
        (readings.t()[n - 1] - readings.t()[0]) / (n - 1) as f64
    } else {
        f64::INFINITY
    };
    let w = ((opts.window / dt).round() as usize).max(8);
    if n < w {
        return Err(CalibrationError::TooShort { record, samples: n });
    }
    let windows = n / w;
    let row = |s: usize| &readings.values()[s * k..(s + 1) * k];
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

/// Relative size below which an eigenvalue of the gauge-fixed normal matrix carries no
/// information (the records do not determine that direction).
const NO_INFORMATION: f64 = 1e-9;

/// The covariance of a fit whose data rows are the first `rows` of `j`, in the subspace where
/// the `count` three-vectors starting at `first` sum to zero (the gauge: a common turn or shift),
/// scaled by `s2`: `B V Λ⁻¹ Vᵀ Bᵀ s2` over the informative eigen-directions of `Bᵀ JᵀJ B`, B an
/// orthonormal basis of that subspace; and per parameter whether it moves along a direction the
/// records carry no information on (its standard deviation is then unknown, not zero). Gauge
/// rows in `j` are ignored.
fn gauge_fixed_cov(
    j: &DMatrix<f64>,
    rows: usize,
    first: usize,
    count: usize,
    s2: f64,
) -> (DMatrix<f64>, Vec<bool>) {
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
    let e = nalgebra::SymmetricEigen::new(reduced);
    let largest = e.eigenvalues.iter().copied().fold(0.0, f64::max);
    let mut inv = DMatrix::zeros(null.len(), null.len());
    let mut blind = vec![0.0; np];
    for (i, &l) in e.eigenvalues.iter().enumerate() {
        let v = e.eigenvectors.column(i);
        if l > NO_INFORMATION * largest && l > 0.0 {
            inv += v * v.transpose() / l;
        } else {
            // A direction without information: every parameter it moves is undetermined.
            let dir = &b * v;
            for (p, d) in dir.iter().enumerate() {
                blind[p] += d * d;
            }
        }
    }
    let cov = &b * inv * b.transpose() * s2;
    (cov, blind.iter().map(|&w| w > 1e-6).collect())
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

mod rest;
pub use rest::calibrate_rest;
mod dynamic;
pub use dynamic::{DynamicOptions, calibrate_positions};
#[cfg(test)]
mod tests;
