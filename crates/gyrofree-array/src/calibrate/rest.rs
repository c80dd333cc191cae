//! The rest stage: gains, offsets and sensor turns from records at rest in several orientations.

use super::{
    ArrayGeometry, Calibration, CalibrationError, ChannelCalibration, DMatrix, DVector, Estimate,
    Lm, Mat3, Readings, RestOptions, RestPose, SensorCalibration, Vec3, fd_jacobian,
    gauge_fixed_cov, least_squares, rest_poses, rotation, sensors, tangent_basis,
};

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
pub(super) fn same_channels(i: usize, r: &Readings, k: usize) -> Result<(), CalibrationError> {
    if r.channels() == k {
        Ok(())
    } else {
        Err(CalibrationError::Channels {
            record: i,
            found: r.channels(),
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
    let poses = rest_poses_of(nominal, records, opts)?;
    let dirs = gravity_directions(nominal, &poses)?;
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
    let (cov, blind) = gauge_fixed_cov(&j, data_rows, 2 * k, problem.sensors, chi2.max(1.0));
    let est = |i: usize, value: f64| Estimate {
        value,
        std: if blind[i] {
            f64::NAN
        } else {
            cov[(i, i)].max(0.0).sqrt()
        },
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
    let undetermined = undetermined(nominal, &sensor_names, &blind, poses.len());
    Ok(Calibration {
        geometry,
        channels,
        sensors,
        poses,
        rest_rms: (before, after),
        undetermined,
    })
}

/// The rest poses of every record, refused when a record is of another array or has none.
fn rest_poses_of(
    nominal: &ArrayGeometry,
    records: &[&Readings],
    opts: &RestOptions,
) -> Result<Vec<RestPose>, CalibrationError> {
    let mut poses = Vec::new();
    for (i, r) in records.iter().enumerate() {
        same_channels(i, r, nominal.len())?;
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
    Ok(poses)
}

/// The nominal gravity direction of each pose (the channels' means through the nominal axes'
/// pseudo-inverse), refused unless there are 3 poses and they span 3 directions.
fn gravity_directions(
    nominal: &ArrayGeometry,
    poses: &[RestPose],
) -> Result<Vec<Vec3>, CalibrationError> {
    let k = nominal.len();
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
    Ok(dirs)
}

/// What the rest stage leaves undetermined: the positions always, and the parameters (gains,
/// offsets, turns, in the fit's order) the `poses` poses carry no information on (`blind`).
fn undetermined(
    nominal: &ArrayGeometry,
    sensor_names: &[String],
    blind: &[bool],
    poses: usize,
) -> Vec<String> {
    let k = nominal.len();
    let mut u = vec![
        "sensor positions: a body at rest has no rotation, so rest records cannot place the sensors; left nominal".to_owned(),
    ];
    let names: Vec<String> = blind
        .iter()
        .enumerate()
        .filter(|&(_, &b)| b)
        .map(|(i, _)| match i {
            i if i < k => format!("{} gain", nominal.channels[i].column),
            i if i < 2 * k => format!("{} offset", nominal.channels[i - k].column),
            i if i < 2 * k + 3 * sensor_names.len() => {
                let s = (i - 2 * k) / 3;
                format!(
                    "{} turn about {}",
                    sensor_names[s],
                    ["x", "y", "z"][(i - 2 * k) % 3]
                )
            }
            _ => String::new(),
        })
        .filter(|n| !n.is_empty())
        .collect();
    if !names.is_empty() {
        u.push(format!(
            "{}: the {poses} rest orientations carry no information on them (standard deviations unknown; more orientations, not in one plane, determine them)",
            names.join(", "),
        ));
    }
    u
}
