//! A record's health, sensor by sensor (`gyrofree check`, Python `gf.check`): each channel's
//! noise level and quantisation step, where it sat on a rail, the record's consistency figure
//! with every sensor and with each one left out, the fault of the sensor that does not fit the
//! others with its size and standard deviation, and the verdict. The report derives
//! `Serialize` in the shape of FORMATS.md "Checking a record"; the callers choose the format.

use crate::health::identify::{Correction, Fault};
use crate::{Error, FIGURE_LIMIT, Options, Pipeline, Reconstruction, SensorFinding};
use gyrofree_array::ArrayGeometry;
use gyrofree_record::Readings;
use serde::Serialize;

/// The health of one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    /// The record as a whole.
    pub record: RecordHealth,
    /// One entry per sensor: accelerometer sensors in the array file's order, then the rate
    /// sensors.
    pub sensors: Vec<SensorHealth>,
}

/// The record's consistency and what it was judged with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordHealth {
    /// The consistency figure with every sensor.
    pub figure: f64,
    /// The figure above which the record is inconsistent.
    pub threshold: f64,
    /// `consistent`, `inconsistent`, or `undetermined` (the array leaves nothing to test).
    pub verdict: &'static str,
    /// The J211 class (Hz) the channels are filtered with, declared or recognised; `null`: none.
    pub input_filter: Option<f64>,
    /// Where the array came from: `file` (an array file), `iso` (the channels' ISO codes).
    pub array: &'static str,
}

/// One sensor's part.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorHealth {
    /// The sensor's name.
    pub name: String,
    /// Its channels' columns.
    pub channels: Vec<String>,
    /// Per channel, its white noise level (the array's unit: acceleration, or `rate_unit`).
    pub noise: Vec<f64>,
    /// Per channel, the quantisation step its readings sit on (`null`: none).
    pub step: Vec<Option<f64>>,
    /// The channels that sat on a rail.
    pub saturated: Vec<Saturated>,
    /// The record's figure with this sensor left out (`null`: the others do not determine the
    /// motion, or leave nothing to test).
    pub figure_without: Option<f64>,
    /// The fault identified (`null`: none).
    pub fault: Option<FaultReport>,
}

/// A channel on a rail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Saturated {
    /// Its column.
    pub channel: String,
    /// `+` (its largest value) or `-` (its smallest).
    pub rail: &'static str,
    /// The first and last time on it (s).
    pub t_first: f64,
    /// The last time on it (s).
    pub t_last: f64,
    /// Samples on it.
    pub samples: usize,
}

/// A fault as `gyrofree check --json` gives it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultReport {
    /// `orientation`, `position`, `gain`, `polarity`, `swapped_axes`, `delay`, `saturation`,
    /// `dead` or `loose`.
    pub kind: &'static str,
    /// The channel (or the pair `s1_x,s1_y` of swapped axes); `null` for the whole sensor.
    pub channel: Option<String>,
    /// The size, in `unit`.
    pub size: f64,
    /// One standard deviation of the size.
    pub sd: f64,
    /// `deg`, `mm`, `%`, `samples`, the acceleration unit of a rail, or empty.
    pub unit: String,
    /// The turn's axis or the offset's direction (body frame); `null` otherwise.
    pub axis: Option<[f64; 3]>,
}

/// `x` with 3 significant digits (as `gyrofree check` prints its numbers).
#[must_use]
pub fn three_significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

impl SensorHealth {
    /// Each channel's noise level with 3 significant digits.
    #[must_use]
    pub fn noise_in_words(&self) -> Vec<String> {
        self.noise.iter().map(|&x| three_significant(x)).collect()
    }

    /// Each channel's quantisation step with 3 significant digits, `–` where none was found.
    #[must_use]
    pub fn step_in_words(&self) -> Vec<String> {
        self.step
            .iter()
            .map(|q| q.map_or_else(|| "–".to_owned(), three_significant))
            .collect()
    }

    /// The figure without this sensor with 2 decimals, `–` where there is none.
    #[must_use]
    pub fn figure_without_in_words(&self) -> String {
        self.figure_without
            .map_or_else(|| "–".to_owned(), |f| format!("{f:.2}"))
    }

    /// The fault identified in words ([`FaultReport::in_words`]), `–` where there is none.
    #[must_use]
    pub fn fault_in_words(&self) -> String {
        self.fault
            .as_ref()
            .map_or_else(|| "–".to_owned(), FaultReport::in_words)
    }
}

impl Saturated {
    /// The rail in words: `s1_x + 0.0125–0.0180 s`.
    #[must_use]
    pub fn in_words(&self) -> String {
        format!(
            "{} {} {}–{} s",
            self.channel,
            self.rail,
            three_significant(self.t_first),
            three_significant(self.t_last)
        )
    }
}

impl FaultReport {
    /// The fault in words: its kind, its channel, and its size ± sd in its unit
    /// (`gain s1_y 9.87 ± 0.412 %`).
    #[must_use]
    pub fn in_words(&self) -> String {
        let ch = self
            .channel
            .as_deref()
            .map(|c| format!(" {c}"))
            .unwrap_or_default();
        if self.unit.is_empty() {
            format!("{}{ch}", self.kind)
        } else {
            format!(
                "{}{ch} {} ± {} {}",
                self.kind,
                three_significant(self.size),
                three_significant(self.sd),
                self.unit
            )
        }
    }

    fn new(f: &Fault, acceleration_scale: f64) -> Self {
        let (size, sd, unit) = if f.unit == "m/s^2" {
            (
                f.size / acceleration_scale,
                f.sd / acceleration_scale,
                if acceleration_scale == 1.0 {
                    "m/s^2"
                } else {
                    "g"
                }
                .to_owned(),
            )
        } else {
            (f.size, f.sd, f.unit.to_owned())
        };
        Self {
            kind: f.kind.name(),
            channel: f.channel.clone(),
            size,
            sd,
            unit,
            axis: f.axis,
        }
    }
}

/// What [`check_record`] gives: the report, the reconstruction it judged, and the findings the
/// fixed array file is made from.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The report.
    pub report: CheckReport,
    /// The record's reconstruction (every sample examined).
    pub reconstruction: Reconstruction,
    /// Each accelerometer sensor's finding.
    pub findings: Vec<SensorFinding>,
}

/// The health of `readings` read with `geometry` (`array`: where the geometry came from, as
/// the report says it). `options` set the method; every sample is examined.
///
/// # Errors
/// As [`Pipeline::new`] and [`Pipeline::run`].
pub fn check_record(
    geometry: &ArrayGeometry,
    options: Options,
    readings: Readings,
    array: &'static str,
) -> Result<Checked, Error> {
    let source = readings.source().map(std::path::Path::to_path_buf);
    let mut pipeline =
        Pipeline::new(geometry, options).map_err(|e| e.in_file(source.as_deref()))?;
    let (rec, findings) = pipeline.check(readings)?;
    let scale = geometry.acceleration_scale();
    let t = &rec.kinematics.t;
    let (noise, steps) = pipeline.channel_noise();
    let rails = pipeline.rails();
    let d = &rec.diagnostics;
    let verdict = if d.parity_dim == 0 {
        "undetermined"
    } else if d.is_rigid() {
        "consistent"
    } else {
        "inconsistent"
    };
    let channels = geometry.channels();
    let mut sensors: Vec<SensorHealth> = findings
        .iter()
        .map(|f| SensorHealth {
            name: f.name.clone(),
            channels: f
                .channels
                .iter()
                .map(|&c| channels[c].column.clone())
                .collect(),
            noise: f
                .channels
                .iter()
                .map(|&c| noise.get(c).copied().unwrap_or(0.0) / scale)
                .collect(),
            step: f
                .channels
                .iter()
                .map(|&c| {
                    steps
                        .get(c)
                        .copied()
                        .filter(|&q| q > 0.0)
                        .map(|q| q / scale)
                })
                .collect(),
            saturated: f
                .channels
                .iter()
                .filter_map(|&c| {
                    rails.get(c).copied().flatten().map(|r| Saturated {
                        channel: channels[c].column.clone(),
                        rail: if r.value >= 0.0 { "+" } else { "-" },
                        t_first: t.get(r.first).copied().unwrap_or(0.0),
                        t_last: t.get(r.last).copied().unwrap_or(0.0),
                        samples: r.samples,
                    })
                })
                .collect(),
            figure_without: f.figure_without,
            fault: f.fault.as_ref().map(|x| FaultReport::new(x, scale)),
        })
        .collect();
    // The rate sensors: their channels and noise (ω's own sensors are judged by the
    // disagreement test, not left out).
    let rate_noise = pipeline.rate_noise_levels();
    let rate_scale = geometry.rate_scale();
    let mut by_sensor: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, rc) in geometry.rate_channels().iter().enumerate() {
        match by_sensor.iter_mut().find(|(n, _)| *n == rc.sensor) {
            Some((_, v)) => v.push(i),
            None => by_sensor.push((rc.sensor.clone(), vec![i])),
        }
    }
    for (name, idx) in by_sensor {
        let rcs = geometry.rate_channels();
        sensors.push(SensorHealth {
            name,
            channels: idx.iter().map(|&i| rcs[i].column.clone()).collect(),
            noise: idx
                .iter()
                .map(|&i| rate_noise.get(i).copied().unwrap_or(0.0).max(0.0).sqrt() / rate_scale)
                .collect(),
            step: idx.iter().map(|_| None).collect(),
            saturated: Vec::new(),
            figure_without: None,
            fault: None,
        });
    }
    let report = CheckReport {
        record: RecordHealth {
            figure: d.figure(),
            threshold: FIGURE_LIMIT,
            verdict,
            input_filter: d.input_filter,
            array,
        },
        sensors,
    };
    Ok(Checked {
        report,
        reconstruction: rec,
        findings,
    })
}

/// The array file with the faults of `findings` corrected (a sensor's axes turned back, its
/// position moved, a channel's gain set or its axis reversed, two columns swapped back);
/// `None` when no finding carries a correction of the file.
#[must_use]
pub fn fixed_geometry(
    geometry: &ArrayGeometry,
    findings: &[SensorFinding],
) -> Option<ArrayGeometry> {
    let mut channels = geometry.channels().to_vec();
    let mut changed = false;
    for f in findings {
        let Some(fault) = &f.fault else { continue };
        match fault.correction {
            Correction::None => {}
            Correction::Turn(r) => {
                for &c in &f.channels {
                    channels[c].direction = r * channels[c].direction;
                }
                changed = true;
            }
            Correction::Move(d) => {
                for &c in &f.channels {
                    channels[c].position += d;
                }
                changed = true;
            }
            Correction::Gain(c, g) if g < 0.0 => {
                channels[c].direction = -channels[c].direction;
                changed = true;
            }
            Correction::Gain(c, g) => {
                channels[c].gain *= g;
                changed = true;
            }
            Correction::Swap(a, b) => {
                let ca = channels[a].column.clone();
                channels[a].column = channels[b].column.clone();
                channels[b].column = ca;
                changed = true;
            }
        }
    }
    if !changed {
        return None;
    }
    let mut spec = geometry.to_spec();
    let fixed = ArrayGeometry::from_channels(geometry.name(), channels, geometry.reference_point())
        .ok()?
        .to_spec();
    // The corrected sensors, in the array file's own form (units, rate sensors and frame kept).
    spec.sensors = fixed.sensors;
    spec.length_unit = fixed.length_unit;
    spec.acceleration_unit = fixed.acceleration_unit;
    ArrayGeometry::from_spec(&spec).ok()
}

/// The entries of `v` where `keep` is true.
fn pick<T>(v: &mut Option<Vec<T>>, keep: &[bool]) {
    if let Some(v) = v.as_mut() {
        let mut i = 0;
        v.retain(|_| {
            i += 1;
            keep.get(i - 1).copied().unwrap_or(true)
        });
    }
}

/// The array without the sensors or channels `names` (a sensor's name, an accelerometer or
/// rate channel's column such as `s1_y`): the array file's own form with them taken out.
///
/// # Errors
/// [`Error::Unobservable`] naming a name that is no sensor or channel of the array, or saying
/// what the rest no longer determines (checked as [`Pipeline::new`] would).
pub fn exclude(geometry: &ArrayGeometry, names: &[String]) -> Result<ArrayGeometry, Error> {
    if names.is_empty() {
        return Ok(geometry.clone());
    }
    let mut spec = geometry.to_spec();
    for name in names {
        let known = spec.sensors.iter().any(|s| {
            s.name == *name
                || s.columns
                    .as_ref()
                    .is_some_and(|c| c.iter().any(|x| x == name))
        }) || spec.rate_sensors.iter().any(|s| {
            s.name == *name
                || s.columns
                    .as_ref()
                    .is_some_and(|c| c.iter().any(|x| x == name))
        });
        if !known {
            return Err(Error::Unobservable {
                path: None,
                message: format!(
                    "excluded {name}: the array has no sensor or channel of that name"
                ),
            });
        }
    }
    let drop = |n: &String| names.contains(n);
    spec.sensors.retain(|s| !drop(&s.name));
    for s in &mut spec.sensors {
        let Some(cols) = s.columns.clone() else {
            continue;
        };
        let keep: Vec<bool> = cols.iter().map(|c| !drop(c)).collect();
        let mut axes = Some(std::mem::take(&mut s.axes));
        pick(&mut axes, &keep);
        s.axes = axes.unwrap_or_default();
        pick(&mut s.columns, &keep);
        pick(&mut s.axis_positions, &keep);
        pick(&mut s.gain, &keep);
        pick(&mut s.offset, &keep);
    }
    spec.sensors.retain(|s| !s.axes.is_empty());
    spec.rate_sensors.retain(|s| !drop(&s.name));
    let out = ArrayGeometry::from_spec(&spec).map_err(Error::array)?;
    Pipeline::new(&out, Options::default()).map_err(|e| match e {
        Error::Array { .. } | Error::Unobservable { .. } => Error::Unobservable {
            path: None,
            message: format!(
                "with {} left out, the rest of the array no longer determines the motion: {e}",
                names.join(", ")
            ),
        },
        other => other,
    })?;
    Ok(out)
}
