//! The end-to-end pipeline: readings → (P, q) → α, ω, Q, specific force at the reference point.

use crate::{Error, Readings};
use gyrofree_array::{AccelerationField, ArrayGeometry, Reconstructor};
use gyrofree_omega::fused::{FusedOptions, FusedRecorder, FusedWorkspace};
use gyrofree_omega::integrate::cumulative_into;
use gyrofree_omega::orientation::{Order, OrientationIntegrator};
use gyrofree_omega::sqrt::sqrt_record;
use gyrofree_sim::{Scenario, Trajectory};
use gyrofree_so3::{Mat3, Rotation, Sym3, Vec3};
use serde::Serialize;
use std::borrow::Cow;
use std::path::PathBuf;

/// How ω is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The fused estimator: needs no ω(0), resolves the sign, removes constant biases.
    #[default]
    Fused,
    /// Algorithm II: integrate α from `omega0` (default 0, a body at rest).
    Integrate,
    /// Algorithm I: the square root of sym P with the sign carried continuously.
    Sqrt,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fused" => Ok(Self::Fused),
            "integrate" => Ok(Self::Integrate),
            "sqrt" => Ok(Self::Sqrt),
            other => Err(format!(
                "unknown method {other:?} (expected fused, integrate or sqrt)"
            )),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Fused => "fused",
            Self::Integrate => "integrate",
            Self::Sqrt => "sqrt",
        })
    }
}

/// Pipeline options.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Options {
    /// How ω is obtained.
    pub method: Method,
    /// ω at the first sample for [`Method::Integrate`] (default 0) and the initial sign guess of
    /// [`Method::Sqrt`]; ignored by [`Method::Fused`].
    pub omega0: Option<Vec3>,
    /// Order of the orientation integration (default fourth).
    pub order: Order,
    /// Skip the per-sample quality figure ([`Kinematics::quality`] is then `None`).
    pub skip_quality: bool,
}

/// The reconstructed motion, one entry per sample (the kinematics file of FORMATS.md).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Kinematics {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Body-frame angular velocity, rad/s.
    pub omega: Vec<Vec3>,
    /// Body-frame angular acceleration, rad/s².
    pub alpha: Vec<Vec3>,
    /// Orientation (body → space) as `[w, x, y, z]` with `w ≥ 0`; identity at the first sample.
    pub orientation: Vec<[f64; 4]>,
    /// Specific force at the reference point, body frame, m/s².
    pub acc: Vec<Vec3>,
    /// Per-sample consistency `‖sym P − S₀ − hat(ω)²‖ / (|ω|² + rms)` (≲ 1 where the record is
    /// consistent with a rigid motion), when the method gives one.
    pub quality: Option<Vec<f64>>,
}

/// Reconstructs the motion from a record of readings (the one call for library users).
///
/// # Errors
/// [`Error::Array`] when the geometry cannot determine P and q; [`Error::Record`] for a record too
/// short for the method; [`Error::Omega`] for invalid series.
pub fn reconstruct(
    geometry: &ArrayGeometry,
    readings: &Readings,
    options: &Options,
) -> Result<Kinematics, Error> {
    let mut out = Kinematics::default();
    reconstruct_into(
        geometry,
        readings,
        options,
        &mut Workspace::default(),
        &mut out,
    )?;
    Ok(out)
}

/// [`reconstruct`] taking the readings by value, so their memory is released as soon as the
/// acceleration field has been extracted and their times become the output's (the command line
/// uses this on large records).
///
/// # Errors
/// As [`reconstruct`].
pub fn reconstruct_owned(
    geometry: &ArrayGeometry,
    readings: Readings,
    options: &Options,
) -> Result<Kinematics, Error> {
    let mut out = Kinematics::default();
    let rec = check_record(geometry, &readings)?;
    let Readings { t, values, .. } = readings;
    out.t = t;
    run(
        &rec,
        geometry,
        Cow::Owned(values),
        options,
        &mut Workspace::default(),
        &mut out,
    )?;
    Ok(out)
}

/// Reusable memory of the whole chain (`sym P` per sample and the fused estimator's workspace).
/// A caller that reconstructs many records passes the same workspace and output to
/// [`reconstruct_into`], which then allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    sym_p: Vec<Sym3>,
    fused: FusedWorkspace,
}

/// [`reconstruct`] into a reused output and workspace: every buffer of `out` is overwritten (its
/// capacity reused), so repeated calls on records of similar length allocate nothing. One thread.
/// On an error `out` holds unspecified values.
///
/// # Errors
/// As [`reconstruct`].
///
/// # Examples
/// ```
/// use gyrofree::{builtin, reconstruct, reconstruct_into, simulate_readings};
/// use gyrofree::{Kinematics, Options, Workspace};
/// let array = builtin::array();
/// let (_, readings) = simulate_readings(&builtin::scenario(), &array).unwrap();
/// let (mut ws, mut out) = (Workspace::default(), Kinematics::default());
/// for _ in 0..2 {
///     reconstruct_into(&array, &readings, &Options::default(), &mut ws, &mut out).unwrap();
/// }
/// assert_eq!(out, reconstruct(&array, &readings, &Options::default()).unwrap());
/// ```
pub fn reconstruct_into(
    geometry: &ArrayGeometry,
    readings: &Readings,
    options: &Options,
    ws: &mut Workspace,
    out: &mut Kinematics,
) -> Result<(), Error> {
    let rec = check_record(geometry, readings)?;
    out.t.clear();
    out.t.extend_from_slice(&readings.t);
    run(
        &rec,
        geometry,
        Cow::Borrowed(&readings.values),
        options,
        ws,
        out,
    )
}

fn array_error(source: gyrofree_array::ArrayError) -> Error {
    Error::Array {
        path: PathBuf::new(),
        source,
    }
}

fn check_record(geometry: &ArrayGeometry, readings: &Readings) -> Result<Reconstructor, Error> {
    let rec = Reconstructor::new(geometry).map_err(array_error)?;
    let n = readings.len();
    let k = geometry.len();
    if readings.channels != k || readings.values.len() != n * k {
        return Err(Error::Record(format!(
            "readings have {} channels × {} samples, the array {} channels",
            readings.channels, n, k
        )));
    }
    if n < 2 {
        return Err(Error::Record(format!(
            "the record has {n} sample(s); at least 2 are needed"
        )));
    }
    Ok(rec)
}

/// The chain on a record whose times are already in `out.t`: the readings go through the
/// projected kernel once (`sym P`, α and the specific force at the reference point per sample; for
/// the fused method straight into its first pass, `sym P` kept only for the quality), are
/// released, and the estimator's passes write ω, α, Q and the quality.
fn run(
    rec: &Reconstructor,
    geometry: &ArrayGeometry,
    values: Cow<'_, [f64]>,
    options: &Options,
    ws: &mut Workspace,
    out: &mut Kinematics,
) -> Result<(), Error> {
    let n = out.t.len();
    let projector = rec.projector(&geometry.reference_point);
    let Kinematics {
        t,
        omega,
        alpha,
        orientation,
        acc,
        quality,
    } = out;
    let mut q = quality.take().unwrap_or_default();
    q.clear();
    orientation.clear();
    alpha.clear();
    alpha.reserve(n);
    acc.clear();
    acc.reserve(n);
    ws.sym_p.clear();
    let keep_sym = !options.skip_quality || options.method != Method::Fused;
    if keep_sym {
        ws.sym_p.reserve(n);
    }
    let mut integ = OrientationIntegrator::new(options.order);
    let fused = options.method == Method::Fused;
    if fused && n < 8 {
        return Err(Error::Record(format!(
            "the record has {n} samples; the fused method needs at least 8 (use --method integrate)"
        )));
    }
    let fopts = FusedOptions {
        quality: !options.skip_quality,
        ..FusedOptions::default()
    };
    // The fused method takes the samples straight into its first pass.
    let mut recorder = if fused {
        Some(FusedRecorder::new(t, &fopts, &mut ws.fused)?)
    } else {
        None
    };
    projector
        .project_each(&values, |s, a, f| {
            if let Some(r) = recorder.as_mut() {
                r.push(&s, &a);
            }
            alpha.push(a);
            acc.push(f);
            if keep_sym {
                ws.sym_p.push(s);
            }
        })
        .map_err(array_error)?;
    drop(values);
    if let Some(recorder) = recorder {
        orientation.reserve(n);
        recorder.solve(
            alpha,
            omega,
            keep_sym.then_some(ws.sym_p.as_slice()),
            &mut q,
            |k, w, a| orientation.push(integ.push_quaternion(t[k], w, a)),
        )?;
    } else {
        if options.method == Method::Integrate {
            let w0 = options.omega0.unwrap_or_else(Vec3::zeros);
            cumulative_into(t, alpha, omega)?;
            omega.iter_mut().for_each(|w| *w += w0);
        } else {
            let guess = options.omega0.unwrap_or_else(Vec3::zeros);
            let sym: Vec<Mat3> = ws.sym_p.iter().map(Sym3::to_mat).collect();
            omega.clear();
            omega.extend(sqrt_record(t, &sym, alpha, &guess).iter().map(|s| s.omega));
        }
        orientation.extend(
            t.iter()
                .zip(omega.iter())
                .zip(alpha.iter())
                .map(|((&tk, w), a)| integ.push_quaternion(tk, w, a)),
        );
        if !options.skip_quality {
            consistency(&ws.sym_p, omega, &mut q);
        }
    }
    *quality = (!options.skip_quality).then_some(q);
    Ok(())
}

/// `‖sym P − hat(ω)²‖ / (|ω|² + rms)` per sample, into `out`.
fn consistency(sym_p: &[Sym3], omega: &[Vec3], out: &mut Vec<f64>) {
    out.clear();
    out.extend(
        sym_p
            .iter()
            .zip(omega)
            .map(|(s, w)| (*s - Sym3::hat_squared(w)).norm()),
    );
    let rms = (out.iter().map(|x| x * x).sum::<f64>() / out.len().max(1) as f64).sqrt();
    for (r, w) in out.iter_mut().zip(omega) {
        *r /= (w.norm_squared() + rms).max(f64::MIN_POSITIVE);
    }
}

/// Simulates a scenario and reads it with an array (sensor errors from the scenario).
///
/// # Errors
/// [`Error::Scenario`] for an invalid scenario.
pub fn simulate_readings(
    scenario: &Scenario,
    geometry: &ArrayGeometry,
) -> Result<(Trajectory, Readings), Error> {
    let (tr, rec) = simulate_record(scenario, geometry)?;
    Ok((
        tr,
        Readings {
            t: rec.t,
            values: rec.values,
            channels: rec.channels,
        },
    ))
}

/// Simulates a scenario and records the array with its saturation flags.
///
/// # Errors
/// [`Error::Scenario`] for an invalid scenario.
pub fn simulate_record(
    scenario: &Scenario,
    geometry: &ArrayGeometry,
) -> Result<(Trajectory, gyrofree_sim::Record), Error> {
    let tr = gyrofree_sim::simulate(scenario).map_err(|source| Error::Scenario {
        path: PathBuf::new(),
        source,
    })?;
    let rec = gyrofree_sim::record(&tr, geometry, &scenario.sensor_errors);
    Ok((tr, rec))
}

/// The ground truth of a trajectory as kinematics: ω, α, Q relative to the first sample, and the
/// specific force at `reference_point` (body coordinates).
#[must_use]
pub fn truth_kinematics(trajectory: &Trajectory, reference_point: &Vec3) -> Kinematics {
    let q0 = trajectory
        .samples
        .first()
        .map_or_else(Mat3::identity, |s| s.orientation);
    let s = &trajectory.samples;
    Kinematics {
        t: s.iter().map(|k| k.t).collect(),
        omega: s.iter().map(|k| k.omega).collect(),
        alpha: s.iter().map(|k| k.alpha).collect(),
        orientation: s
            .iter()
            .map(|k| {
                Rotation::from_matrix_unchecked(q0.transpose() * k.orientation).quaternion_wxyz()
            })
            .collect(),
        acc: (0..s.len())
            .map(|i| trajectory.specific_force_at(i, reference_point))
            .collect(),
        quality: None,
    }
}

/// Errors of an estimate against a truth (the `gyrofree compare` JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Comparison {
    /// Peak |ω − ω_true| over peak |ω_true|.
    pub omega: f64,
    /// Peak |α − α_true| over peak |α_true|.
    pub alpha: f64,
    /// Peak |acc − acc_true| over peak |acc_true|.
    pub acc: f64,
    /// Peak angle between the estimated and true orientation, rad.
    pub orientation_rad: f64,
    /// Samples compared.
    pub samples: usize,
}

fn peak_ratio(a: &[Vec3], b: &[Vec3]) -> f64 {
    let err = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    let peak = b.iter().map(|y| y.norm()).fold(0.0, f64::max);
    if peak > 0.0 { err / peak } else { err }
}

/// Compares an estimate with a truth sampled at the same times.
///
/// # Errors
/// [`Error::Record`] when the records differ in length or in their sample times.
pub fn compare(estimate: &Kinematics, truth: &Kinematics) -> Result<Comparison, Error> {
    if estimate.t.len() != truth.t.len() {
        return Err(Error::Record(format!(
            "the estimate has {} samples, the truth {}",
            estimate.t.len(),
            truth.t.len()
        )));
    }
    if estimate.t.is_empty() {
        return Err(Error::Record("no samples to compare".into()));
    }
    let span = (truth.t[truth.t.len() - 1] - truth.t[0])
        .abs()
        .max(f64::MIN_POSITIVE);
    for (i, (a, b)) in estimate.t.iter().zip(&truth.t).enumerate() {
        if (a - b).abs() > 1e-9 * span.max(a.abs()) {
            return Err(Error::Record(format!(
                "sample {}: time {a} in the estimate, {b} in the truth",
                i + 1
            )));
        }
    }
    let angle = estimate
        .orientation
        .iter()
        .zip(&truth.orientation)
        .map(|(a, b)| quaternion_angle(a, b))
        .fold(0.0, f64::max);
    Ok(Comparison {
        omega: peak_ratio(&estimate.omega, &truth.omega),
        alpha: peak_ratio(&estimate.alpha, &truth.alpha),
        acc: peak_ratio(&estimate.acc, &truth.acc),
        orientation_rad: angle,
        samples: estimate.t.len(),
    })
}

/// The angle of `a⁻¹ b` for quaternions `[w, x, y, z]`, from the product `r = ā b`:
/// `2 atan2(|r_v|, |r_w|)` (accurate for tiny and large angles alike).
fn quaternion_angle(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let (aw, av) = (a[0], Vec3::new(a[1], a[2], a[3]));
    let (bw, bv) = (b[0], Vec3::new(b[1], b[2], b[3]));
    let rw = aw * bw + av.dot(&bv);
    let rv = bv * aw - av * bw - av.cross(&bv);
    2.0 * rv.norm().atan2(rw.abs())
}

/// Length of the pre-event rest window used to find gravity for `--gravity-removed`, s.
pub const REST_WINDOW: f64 = 0.010;

/// The peak magnitude of the field at every point over the record, and its time (THEORY eq. 1):
/// the specific force `P X + q_f`, or with `gravity_removed` the acceleration `P X + q_f + Qᵀg`.
///
/// Gravity removal needs the orientation (the fused reconstruction) and the gravity direction,
/// taken from the first [`REST_WINDOW`] seconds, where the body must be at rest (there
/// `f* = −Qᵀg`). `points` are body coordinates in metres.
///
/// # Errors
/// [`Error::Array`] when the geometry cannot determine P and q; [`Error::Record`] for records the
/// fused method cannot process (with `gravity_removed`) or when the rest window is not at rest.
pub fn field_peaks(
    geometry: &ArrayGeometry,
    readings: &Readings,
    points: &gyrofree_array::field::Points,
    gravity_removed: bool,
) -> Result<gyrofree_array::field::PeakField, Error> {
    let rec = Reconstructor::new(geometry).map_err(|source| Error::Array {
        path: PathBuf::new(),
        source,
    })?;
    let n = readings.len();
    if n == 0 {
        return Err(Error::Record("the record has no samples".into()));
    }
    let mut fields = vec![AccelerationField::default(); n];
    rec.reconstruct_into(&readings.values, &mut fields)
        .map_err(|source| Error::Array {
            path: PathBuf::new(),
            source,
        })?;
    if gravity_removed {
        let kin = reconstruct(geometry, readings, &Options::default())?;
        let q: Vec<Mat3> = kin
            .orientation
            .iter()
            .map(|w| {
                Rotation::from_quaternion_wxyz(*w)
                    .map(|r| *r.matrix())
                    .unwrap_or_else(|_| Mat3::identity())
            })
            .collect();
        let t0 = readings.t[0];
        let rest: Vec<usize> = (0..n)
            .take_while(|&i| readings.t[i] - t0 <= REST_WINDOW)
            .collect();
        let g_space: Vec3 = rest
            .iter()
            .fold(Vec3::zeros(), |acc, &i| acc - q[i] * kin.acc[i])
            / rest.len().max(1) as f64;
        // The body must be at rest there: the spread of the specific force stays small.
        let spread = rest
            .iter()
            .map(|&i| (q[i] * kin.acc[i] + g_space).norm())
            .fold(0.0, f64::max);
        if g_space.norm() < 1.0 || spread > 0.2 * g_space.norm() {
            return Err(Error::Record(format!(
                "--gravity-removed needs the body at rest over the first {} ms (specific force ≈ 1 g, steady); found |f| = {:.3} m/s² with spread {:.3} m/s²",
                REST_WINDOW * 1e3,
                g_space.norm(),
                spread
            )));
        }
        for (f, qi) in fields.iter_mut().zip(&q) {
            f.q += qi.transpose() * g_space;
        }
    }
    Ok(gyrofree_array::field::peak_field(
        points,
        &fields,
        &readings.t,
    ))
}
