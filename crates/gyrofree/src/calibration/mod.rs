//! An array calibrated from its own records (THEORY §8b): the workflow of `gyrofree calibrate`
//! and of Python's `gf.calibrate`, as one library call.
//!
//! Rest records (the body still in three or more orientations) give the gains, offsets and
//! sensor turns, and the rate channels' offsets (ω = 0 at rest); records with rotation then give
//! the sensor positions and the rate channels' gains (against the accelerometers' ω), each record's ω taken
//! from the fused method with the rest-calibrated geometry (its sign orients the dynamic stage's
//! square roots). The records are raw: read them with [`raw_geometry`] of the nominal array.

mod rates;

use crate::{Error, Options, Pipeline};
use gyrofree_array::ArrayGeometry;
use gyrofree_array::calibrate::{
    Calibration, CalibrationError, DynamicOptions, RestOptions, calibrate_positions, calibrate_rest,
};
use gyrofree_record::Readings;
use serde::Serialize;
use std::path::Path;

/// A record turns when `|ω|² = −tr(sym P)/2` over it departs from rest by this many standard
/// errors (its noise from the successive differences): it varies beyond its noise, or — once
/// rest poses have removed the channels' offsets, which put a constant into it — its mean
/// stands above zero. A body at rest gives standard normals there; any turn that carries
/// information on the positions far more.
pub const ROTATION_SIGMAS: f64 = 8.0;

/// Whether a record turns ([`ROTATION_SIGMAS`]): `|ω|² = −tr(sym P)/2` of the array `geometry`
/// (its readings calibrated with it), σ² its white noise from the median of its squared
/// successive differences; its variance over σ² is above 1 by more than the threshold's
/// standard errors (`√(2/n)`), or, when `offsets_known`, its mean over `σ/√n` is above the
/// threshold.
fn turns(geometry: &ArrayGeometry, record: &Readings, offsets_known: bool) -> bool {
    let (z_mean, z_var) = rotation_z(geometry, record);
    z_var > ROTATION_SIGMAS || (offsets_known && z_mean > ROTATION_SIGMAS)
}

/// The two departures of [`turns`], in standard errors: of the mean from zero, of the variance
/// from the noise's.
fn rotation_z(geometry: &ArrayGeometry, record: &Readings) -> (f64, f64) {
    let Ok(rec) = gyrofree_array::Reconstructor::new(geometry) else {
        return (0.0, 0.0);
    };
    let k = geometry.len();
    let mut values = record.values().to_vec();
    geometry.calibrate_readings(&mut values);
    let q: Vec<f64> = values
        .chunks_exact(k.max(1))
        .map(|row| {
            rec.reconstruct(row)
                .map_or(0.0, |f| -0.5 * f.sym_p().trace())
        })
        .collect();
    let n = q.len();
    if n < 3 {
        return (0.0, 0.0);
    }
    let mut d2: Vec<f64> = q.windows(2).map(|w| (w[1] - w[0]).powi(2)).collect();
    // Successive differences of white noise have twice its variance.
    let var = (gyrofree_stats::median(&mut d2) / gyrofree_stats::MEDIAN_CHI2_1 / 2.0)
        .max(f64::MIN_POSITIVE);
    let mean = q.iter().sum::<f64>() / n as f64;
    let spread = q.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (
        mean / (var / n as f64).sqrt(),
        (spread / var - 1.0) / (2.0 / n as f64).sqrt(),
    )
}

/// The nominal geometry without its gains and offsets: what raw records are read with.
#[must_use]
pub fn raw_geometry(nominal: &ArrayGeometry) -> ArrayGeometry {
    nominal.without_gains_and_offsets()
}

/// An array calibrated from its records, with what the records determined.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayCalibration {
    /// The calibrated array: the nominal one's name, units, reference point and frame, with the
    /// fitted gains, offsets, axes and positions; validated.
    pub geometry: ArrayGeometry,
    /// The fit: estimates with standard deviations, rest poses, what was left nominal.
    pub calibration: Calibration,
    /// The report (`calibrate --json`, Python's dict).
    pub report: CalibrationReport,
}

/// What `calibrate --json` prints. A standard deviation the records did not determine (a
/// quantity left nominal) is `None` (JSON `null`), never NaN or a zero.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// Per channel, in the array's order.
    pub channels: Vec<ChannelReport>,
    /// Per angular-rate channel, in the array's order (offsets in its `rate_unit`); absent
    /// without rate channels.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rate_channels: Vec<ChannelReport>,
    /// Per sensor.
    pub sensors: Vec<SensorReport>,
    /// Rest poses found in the rest records.
    pub rest_poses: usize,
    /// Root-mean-square of the rest residuals over their noise with the nominal array.
    pub rest_rms_before: Option<f64>,
    /// The same with the calibrated array.
    pub rest_rms_after: Option<f64>,
    /// What the records could not determine (left nominal), one sentence each.
    pub undetermined: Vec<String>,
    /// Each record's rigid-consistency figure before and after.
    pub records: Vec<RecordReport>,
}

/// One channel's gain and offset (m/s² for an accelerometer, the array's `rate_unit` for a rate
/// channel).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(missing_docs)]
pub struct ChannelReport {
    pub column: String,
    pub gain: f64,
    pub gain_std: Option<f64>,
    pub offset: f64,
    pub offset_std: Option<f64>,
}

/// One sensor's turn (degrees, rotation vector) and position shift (mm; `None` when the records
/// did not determine it).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(missing_docs)]
pub struct SensorReport {
    pub name: String,
    pub turn_deg: [f64; 3],
    pub turn_std_deg: [Option<f64>; 3],
    pub shift_mm: Option<[f64; 3]>,
    pub shift_std_mm: Option<[Option<f64>; 3]>,
}

/// One record's figure (the rigid-consistency figure of `reconstruct`) with the nominal and the
/// calibrated array.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordReport {
    /// The record's file (empty for a record made in memory).
    pub file: String,
    /// `"static"` or `"dynamic"`.
    pub kind: &'static str,
    /// The figure with the nominal array.
    pub figure_before: Option<f64>,
    /// The figure with the calibrated array.
    pub figure_after: Option<f64>,
}

fn known(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Calibrates `nominal` from raw rest records `statics` and records with rotation `dynamics`
/// (read with [`raw_geometry`]). With no rest record the gains, offsets and turns stay
/// nominal (and are said to be undetermined); with no dynamic record, the positions.
///
/// # Errors
/// [`Error::Calibration`] when there is no record or the records cannot give a calibration
/// (naming the record's file where one is at fault); [`Error::Array`] when the fit does not
/// give a valid array; the pipeline's errors for a dynamic record it cannot reconstruct.
pub fn calibrate_array(
    nominal: &ArrayGeometry,
    statics: &[Readings],
    dynamics: &[Readings],
) -> Result<ArrayCalibration, Error> {
    if statics.is_empty() && dynamics.is_empty() {
        return Err(Error::Calibration {
            path: None,
            message: "no records: rest poses in 3 or more orientations fix the gains, offsets and sensor turns; records with rotation fix the sensor positions".into(),
        });
    }
    let raw = raw_geometry(nominal);
    let rest = if statics.is_empty() {
        Calibration::nominal(&raw)
    } else {
        calibrate_rest(
            &raw,
            &statics.iter().collect::<Vec<_>>(),
            &RestOptions::default(),
        )
        .map_err(|e| naming(&e, statics, "rest"))?
    };
    // The rate channels' offsets from the rest poses (ω = 0 there).
    let mut rate_fits = rates::offsets(raw.rate_channels(), statics, &rest.poses);
    let split = Turning::of(&rest.geometry, dynamics, !statics.is_empty());
    let (mut cal, omega) = positions(rest, &split.turning)?;
    if let Some(note) = split.note(!split.turning.is_empty()) {
        cal.undetermined
            .retain(|u| !u.starts_with("sensor positions"));
        cal.undetermined.push(note);
    }
    // The rate channels' gains from the records with rotation, then all into the geometry.
    rates::gains(
        raw.rate_channels(),
        &split.turning,
        &omega,
        omega_scale_std(&cal),
        &mut rate_fits,
    );
    let (rate_channels, rate_report) = rates::apply(&cal.geometry, &rate_fits);
    let with_rates = cal
        .geometry
        .clone()
        .with_rate_channels(rate_channels, cal.geometry.rate_scale())
        .map_err(Error::array)?;
    // The calibrated file: the nominal one's name, units, reference point and frame kept; never
    // an array the readers would refuse (a fit gone non-finite, say).
    let mut spec = with_rates.to_spec();
    nominal.name().clone_into(&mut spec.name);
    let geometry = ArrayGeometry::from_spec(&spec).map_err(Error::array)?;
    let figures = statics
        .iter()
        .map(|r| (r, "static"))
        .chain(dynamics.iter().map(|r| (r, "dynamic")))
        .map(|(r, kind)| RecordReport {
            file: r
                .source()
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            kind,
            figure_before: figure(&raw, r),
            figure_after: figure(&geometry, r),
        })
        .collect();
    let mut report = report(&cal, figures);
    report.rate_channels = rate_report;
    report
        .undetermined
        .extend(rates::undetermined(raw.rate_channels(), &rate_fits));
    Ok(ArrayCalibration {
        geometry,
        calibration: cal,
        report,
    })
}

/// The dynamic records split by whether they turn: positions need rotation, so a record that
/// does not turn carries nothing on them (fitting it would move the sensors on noise) and is
/// left out of their fit.
struct Turning {
    /// The records that turn, in their order.
    turning: Vec<Readings>,
    /// The files of those that do not.
    still: Vec<String>,
    /// The accelerometers do not determine sym P (one triad, or too few axes): they see no
    /// rotation at all, and the positions of one sensor have nothing to be placed against.
    blind: bool,
}

impl Turning {
    fn of(geometry: &ArrayGeometry, dynamics: &[Readings], offsets_known: bool) -> Self {
        let blind = gyrofree_array::Reconstructor::new(geometry).is_err();
        let (turning, still): (Vec<&Readings>, Vec<&Readings>) = dynamics
            .iter()
            .partition(|r| !blind && turns(geometry, r, offsets_known));
        Self {
            turning: turning.into_iter().cloned().collect(),
            still: still
                .iter()
                .map(|r| {
                    r.source()
                        .map_or_else(|| "a record".to_owned(), |p| p.display().to_string())
                })
                .collect(),
            blind,
        }
    }

    /// What the report says of the positions when some record did not turn (`fitted`: others
    /// did and placed them).
    fn note(&self, fitted: bool) -> Option<String> {
        if self.still.is_empty() {
            return None;
        }
        let still = self.still.join(", ");
        Some(if self.blind {
            format!(
                "sensor positions: the accelerometers alone do not determine sym P (one triad, or too few axes), so no record ({still}) shows them the rotation that places sensors against each other; left as given",
            )
        } else {
            let fitted = if fitted {
                "placed from the other records only"
            } else {
                "left as given"
            };
            format!(
                "sensor positions: {still} {} not turn (|ω|² = −tr(sym P)/2 within {ROTATION_SIGMAS} standard errors of rest), and positions are unobservable without rotation; {fitted}",
                if self.still.len() == 1 { "does" } else { "do" }
            )
        })
    }
}

/// The positions fitted to the records that turn (`rest` as it is with none), with each
/// record's ω. The accelerometers alone give that ω (the rate channels, raw, would pull it):
/// they are dropped for it.
fn positions(
    rest: Calibration,
    dynamics: &[Readings],
) -> Result<(Calibration, Vec<Vec<gyrofree_so3::Vec3>>), Error> {
    if dynamics.is_empty() {
        return Ok((rest, Vec::new()));
    }
    let accelerometers = rest
        .geometry
        .clone()
        .with_rate_channels(Vec::new(), 1.0)
        .map_err(Error::array)?;
    let omega: Vec<Vec<gyrofree_so3::Vec3>> = dynamics
        .iter()
        .map(|r| {
            let mut r = r.clone();
            let _ = r.take_rates();
            let source = r.source().map(Path::to_path_buf);
            let omega = Pipeline::new(&accelerometers, QUIET)
                .and_then(|mut p| p.run(r))
                .map(|out| out.kinematics.omega)
                .map_err(|e| e.in_file(source.as_deref()))?;
            Ok(omega)
        })
        .collect::<Result<_, Error>>()?;
    let cal = calibrate_positions(
        &rest,
        &dynamics.iter().collect::<Vec<_>>(),
        &omega.iter().map(Vec::as_slice).collect::<Vec<_>>(),
        &DynamicOptions::default(),
    )
    .map_err(|e| naming(&e, dynamics, "dynamic"))?;
    Ok((cal, omega))
}

/// The relative scale error of the accelerometers' ω, which the rate channels' gains inherit:
/// ω ∝ √P, so half an accelerometer gain's (the RMS of their standard deviations, a
/// conservative figure: it does not average over the channels).
fn omega_scale_std(cal: &Calibration) -> f64 {
    let known_gain_var: Vec<f64> = cal
        .channels
        .iter()
        .map(|c| c.gain.std * c.gain.std)
        .filter(|v| v.is_finite())
        .collect();
    if known_gain_var.is_empty() {
        0.0
    } else {
        0.5 * (known_gain_var.iter().sum::<f64>() / known_gain_var.len() as f64).sqrt()
    }
}

/// The pipeline's options in the calibration: the records' figures (every sample examined, as
/// `reconstruct --quality` examines them) and ω are what it needs, not each sample's quality nor
/// which sensor a nominal file's record blames.
const QUIET: Options = Options {
    skip_isolation: true,
    method: crate::Method::Fused,
    omega0: None,
    order: gyrofree_omega::orientation::Order::Fourth,
    skip_quality: true,
    uncertainty: false,
    examine_every_sample: true,
};

/// The rigid-consistency figure of a raw record read with `geometry`.
fn figure(geometry: &ArrayGeometry, raw: &Readings) -> Option<f64> {
    let out = Pipeline::new(geometry, QUIET).ok()?.run(raw.clone()).ok()?;
    known(out.diagnostics.figure())
}

/// A calibration error naming the record at fault, or the records of the stage.
fn naming(e: &CalibrationError, records: &[Readings], stage: &str) -> Error {
    let name = |i: usize| {
        records
            .get(i)
            .and_then(|r| r.source().map(Path::to_path_buf))
    };
    match e {
        CalibrationError::Channels { record, .. }
        | CalibrationError::NoRest { record, .. }
        | CalibrationError::TooShort { record, .. }
        | CalibrationError::OmegaLength { record, .. } => {
            let text = e.to_string();
            let rest = text.split_once(": ").map_or(text.as_str(), |(_, r)| r);
            Error::Calibration {
                path: name(*record),
                message: rest.to_owned(),
            }
        }
        _ => {
            let files: Vec<String> = records
                .iter()
                .filter_map(|r| r.source().map(|p| p.display().to_string()))
                .collect();
            Error::Calibration {
                path: None,
                message: format!("the {stage} records ({}): {e}", files.join(", ")),
            }
        }
    }
}

fn report(cal: &Calibration, records: Vec<RecordReport>) -> CalibrationReport {
    let deg = 180.0 / std::f64::consts::PI;
    CalibrationReport {
        channels: cal
            .channels
            .iter()
            .map(|c| ChannelReport {
                column: c.column.clone(),
                gain: c.gain.value,
                gain_std: known(c.gain.std),
                offset: c.offset.value,
                offset_std: known(c.offset.std),
            })
            .collect(),
        rate_channels: Vec::new(),
        sensors: cal
            .sensors
            .iter()
            .map(|s| SensorReport {
                name: s.name.clone(),
                turn_deg: s.rotation.map(|e| e.value * deg),
                turn_std_deg: s.rotation.map(|e| known(e.std * deg)),
                shift_mm: s.shift.map(|v| v.map(|e| e.value * 1e3)),
                shift_std_mm: s.shift.map(|v| v.map(|e| known(e.std * 1e3))),
            })
            .collect(),
        rest_poses: cal.poses.len(),
        rest_rms_before: known(cal.rest_rms.0),
        rest_rms_after: known(cal.rest_rms.1),
        undetermined: cal.undetermined.clone(),
        records,
    }
}
