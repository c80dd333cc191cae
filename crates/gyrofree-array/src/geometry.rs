//! The array file of FORMATS.md and the validated geometry it describes.

use crate::ArrayError;
use crate::rates::{RateChannel, RateSensorSpec, rate_channels, rate_specs};
use crate::spec::{
    axis_columns, check_gains_and_offsets, check_range, drop_nominal, finite3, unit_axis_and_column,
};
use crate::units::{AccelerationUnit, LengthUnit, RateUnit};
use gyrofree_record::STANDARD_GRAVITY;
use gyrofree_so3::{Mat3, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// One sensor as written in the array file (FORMATS.md). Units are the file's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Sensor name, unique in the array.
    pub name: String,
    /// Body-frame position of the sensor.
    pub position: [f64; 3],
    /// 1 to 3 unit sensing directions in the body frame (need not be orthogonal).
    pub axes: Vec<[f64; 3]>,
    /// Data-file column of each axis; default `<name>_x`, `<name>_y`, `<name>_z` in order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// Optional per-axis positions (one per axis), for offsets inside a package.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_positions: Option<Vec<[f64; 3]>>,
    /// Optional per-axis gain (one per axis, default 1): reading used = (raw − offset) / gain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain: Option<Vec<f64>>,
    /// Optional per-axis offset (one per axis, default 0), in the array's acceleration unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<Vec<f64>>,
    /// Optional |reading| at which the sensor's channels saturate, in the array's acceleration
    /// unit: clipped samples are left out of that sample's solve.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
}

/// The array file (FORMATS.md), as written. Unknown fields are an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArraySpec {
    /// Array name.
    #[serde(default)]
    pub name: String,
    /// `"m/s^2"` (default) or `"g"`.
    #[serde(default)]
    pub acceleration_unit: AccelerationUnit,
    /// `"m"` (default) or `"mm"`.
    #[serde(default)]
    pub length_unit: LengthUnit,
    /// Where outputs report the specific force; default the origin.
    #[serde(default)]
    pub reference_point: [f64; 3],
    /// Rotation from the body frame to the head's anatomical frame of SAE J211 (+x forward, +y right
    /// ear, +z down), as a 3×3 matrix given by rows: `x_anat = R x_body`. Default identity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anatomical_from_body: Option<[[f64; 3]; 3]>,
    /// The sensors.
    pub sensors: Vec<SensorSpec>,
    /// `"rad/s"` (default) or `"deg/s"`: the unit of the rate columns.
    #[serde(default, skip_serializing_if = "is_default_rate_unit")]
    pub rate_unit: RateUnit,
    /// The angular-rate sensors (gyroscopes), if any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rate_sensors: Vec<RateSensorSpec>,
}

fn is_default_rate_unit(u: &RateUnit) -> bool {
    *u == RateUnit::default()
}

/// One sensing channel: a position and unit direction in the body frame (SI), read from a column.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Name of the sensor the channel belongs to.
    pub sensor: String,
    /// Data-file column.
    pub column: String,
    /// Body-frame position, m.
    pub position: Vec3,
    /// Unit sensing direction, body frame.
    pub direction: Vec3,
    /// Gain of the channel (1 for an ideal one): reading used = (raw − offset) / gain.
    pub gain: f64,
    /// Offset of the channel, m/s² (0 for an ideal one).
    pub offset: f64,
    /// |raw reading| at which the channel saturates, m/s² (`None`: never, or undeclared).
    pub range: Option<f64>,
}

impl Channel {
    /// `true` when the reading `reading` (m/s², calibrated: `(raw − offset) / gain`, as the
    /// pipeline holds it once a run has started) came from a raw value at or beyond the channel's declared range. The one
    /// test of an accelerometer range (the range is the sensor's, on its raw output).
    #[inline]
    #[must_use]
    pub fn clipped(&self, reading: f64) -> bool {
        self.range
            .is_some_and(|r| (reading * self.gain + self.offset).abs() >= r)
    }
}

/// A validated array geometry in SI units. Its fields are read through accessors and set only by
/// the constructors ([`ArrayGeometry::from_spec`], [`ArrayGeometry::from_channels`],
/// [`ArrayGeometry::triads`]), which validate them: no caller can give a channel a zero gain or
/// a non-unit axis after the fact.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayGeometry {
    /// Array name.
    pub(crate) name: String,
    /// Channels in file order.
    pub(crate) channels: Vec<Channel>,
    /// Reference point (m, body frame) where outputs report the specific force.
    pub(crate) reference_point: Vec3,
    /// Factor converting the data file's readings to m/s² (1 or 9.80665).
    pub(crate) acceleration_scale: f64,
    /// Rotation body → anatomical frame (identity unless the file gives one).
    pub(crate) anatomical_from_body: Mat3,
    /// Angular-rate channels in file order (none for an accelerometer-only array).
    pub(crate) rate_channels: Vec<RateChannel>,
    /// Factor converting the data file's rate readings to rad/s (1 or π/180).
    pub(crate) rate_scale: f64,
}

impl ArrayGeometry {
    /// Validates a spec and converts it to SI: unit axes (within 1e-6), finite numbers, unique sensor
    /// names and columns, known units, at least one sensor.
    ///
    /// Observability (12 independent channels, non-coplanar geometry) is checked when a
    /// [`crate::Reconstructor`] is built.
    ///
    /// # Errors
    /// [`ArrayError::NonFinite`], [`ArrayError::NonUnitAxis`],
    /// [`ArrayError::DuplicateSensor`], [`ArrayError::DuplicateColumn`], [`ArrayError::NoSensors`], [`ArrayError::AxisCount`], [`ArrayError::CountMismatch`], ….
    pub fn from_spec(spec: &ArraySpec) -> Result<Self, ArrayError> {
        let acceleration_scale = spec.acceleration_unit.scale();
        let length_scale = spec.length_unit.scale();
        let reference_point =
            finite3(&spec.reference_point, || "reference_point".into())? * length_scale;
        let anatomical_from_body = match &spec.anatomical_from_body {
            None => Mat3::identity(),
            Some(rows) => {
                let m = Mat3::from_fn(|i, j| rows[i][j]);
                gyrofree_so3::Rotation::from_matrix(m, 1e-6)
                    .map_err(|source| ArrayError::AnatomicalFrame { source })?
                    .matrix()
                    .to_owned()
            }
        };
        if spec.sensors.is_empty() {
            return Err(ArrayError::NoSensors);
        }
        let mut names = HashSet::new();
        let mut columns = HashSet::new();
        let mut channels = Vec::new();
        for (si, s) in spec.sensors.iter().enumerate() {
            let path = format!("sensors[{si}] (\"{}\")", s.name);
            if s.name.is_empty() {
                return Err(ArrayError::EmptyName { sensor: si });
            }
            if !names.insert(s.name.clone()) {
                return Err(ArrayError::DuplicateSensor {
                    name: s.name.clone(),
                });
            }
            let position = finite3(&s.position, || format!("{path}.position"))? * length_scale;
            let cols = axis_columns(&path, &s.name, &s.axes, s.columns.as_ref())?;
            if let Some(ap) = &s.axis_positions
                && ap.len() != s.axes.len()
            {
                return Err(ArrayError::CountMismatch {
                    sensor: path,
                    what: "axis_positions",
                    found: ap.len(),
                    axes: s.axes.len(),
                });
            }
            check_gains_and_offsets(
                &path,
                &s.gain,
                &s.offset,
                s.axes.len(),
                "the array's acceleration unit",
            )?;
            let range = check_range(s.range, || format!("{path}.range"))?;
            for (ai, axis) in s.axes.iter().enumerate() {
                let (direction, col) =
                    unit_axis_and_column(&path, &s.name, ai, axis, &cols[ai], &mut columns)?;
                let p = match &s.axis_positions {
                    Some(ap) => {
                        finite3(&ap[ai], || format!("{path}.axis_positions[{ai}]"))? * length_scale
                    }
                    None => position,
                };
                channels.push(Channel {
                    sensor: s.name.clone(),
                    column: col,
                    position: p,
                    direction,
                    gain: s.gain.as_ref().map_or(1.0, |g| g[ai]),
                    offset: s.offset.as_ref().map_or(0.0, |o| o[ai]) * acceleration_scale,
                    range: range.map(|r| r * acceleration_scale),
                });
            }
        }
        let rate_scale = spec.rate_unit.scale();
        let rate_channels =
            rate_channels(&spec.rate_sensors, rate_scale, &mut names, &mut columns)?;
        Ok(Self {
            name: spec.name.clone(),
            channels,
            reference_point,
            acceleration_scale,
            anatomical_from_body,
            rate_channels,
            rate_scale,
        })
    }

    /// Builds a geometry directly from SI channels (library use; directions are normalised).
    ///
    /// # Errors
    /// [`ArrayError::NonFinite`] or [`ArrayError::NonUnitAxis`] for a zero direction.
    pub fn from_channels(
        name: &str,
        channels: Vec<Channel>,
        reference_point: Vec3,
    ) -> Result<Self, ArrayError> {
        let mut out = Vec::with_capacity(channels.len());
        for (i, mut c) in channels.into_iter().enumerate() {
            if c.position
                .iter()
                .chain(c.direction.iter())
                .any(|x| !x.is_finite())
                || !c.offset.is_finite()
                || !(c.gain.is_finite() && c.gain > 0.0)
            {
                return Err(ArrayError::NonFinite {
                    field: format!("channels[{i}]"),
                });
            }
            let n = c.direction.norm();
            if n == 0.0 {
                return Err(ArrayError::NonUnitAxis {
                    sensor: c.sensor,
                    axis: i,
                    norm: n,
                });
            }
            c.direction /= n;
            out.push(c);
        }
        Ok(Self {
            name: name.into(),
            channels: out,
            reference_point,
            acceleration_scale: 1.0,
            anatomical_from_body: Mat3::identity(),
            rate_channels: Vec::new(),
            rate_scale: 1.0,
        })
    }

    /// A four-triad (or n-triad) array with orthonormal axes `space_from_sensor` at `positions`,
    /// columns `s{i}_x/y/z` (library and test use).
    #[must_use]
    pub fn triads(name: &str, positions: &[Vec3], axes: &[Mat3], reference_point: Vec3) -> Self {
        let mut channels = Vec::new();
        for (i, (p, n)) in positions.iter().zip(axes).enumerate() {
            for (a, c) in ["x", "y", "z"].iter().enumerate() {
                channels.push(Channel {
                    sensor: format!("s{i}"),
                    column: format!("s{i}_{c}"),
                    position: *p,
                    direction: n.column(a).into_owned(),
                    gain: 1.0,
                    offset: 0.0,
                    range: None,
                });
            }
        }
        Self {
            name: name.into(),
            channels,
            reference_point,
            acceleration_scale: 1.0,
            anatomical_from_body: Mat3::identity(),
            rate_channels: Vec::new(),
            rate_scale: 1.0,
        }
    }

    /// The array's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The channels in file order.
    #[must_use]
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The reference point (m, body frame) where outputs report the specific force.
    #[must_use]
    pub fn reference_point(&self) -> Vec3 {
        self.reference_point
    }

    /// The factor converting the data file's readings to m/s² (1 for m/s², 9.80665 for g).
    #[must_use]
    pub fn acceleration_scale(&self) -> f64 {
        self.acceleration_scale
    }

    /// The rotation body → anatomical frame (identity unless the file gives one).
    #[must_use]
    pub fn anatomical_from_body(&self) -> Mat3 {
        self.anatomical_from_body
    }

    /// The same array under another name (a calibrated file keeps the nominal one's name).
    #[must_use]
    pub fn with_name(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// The data-file columns in channel order.
    #[must_use]
    pub fn columns(&self) -> Vec<&str> {
        self.channels.iter().map(|c| c.column.as_str()).collect()
    }

    /// The angular-rate channels in file order (empty for an accelerometer-only array).
    #[must_use]
    pub fn rate_channels(&self) -> &[RateChannel] {
        &self.rate_channels
    }

    /// The data-file columns of the rate channels, in order.
    #[must_use]
    pub fn rate_columns(&self) -> Vec<&str> {
        self.rate_channels
            .iter()
            .map(|c| c.column.as_str())
            .collect()
    }

    /// The factor converting the data file's rate readings to rad/s (1 for rad/s, π/180 for
    /// deg/s).
    #[must_use]
    pub fn rate_scale(&self) -> f64 {
        self.rate_scale
    }

    /// The same array with angular-rate channels (SI: directions, offsets and ranges in rad/s),
    /// read in `scale` units (library and test use: directions are normalised).
    ///
    /// # Errors
    /// [`ArrayError::NonFinite`], [`ArrayError::NonUnitAxis`] for a zero direction,
    /// [`ArrayError::OutOfRange`] for a range that is not positive.
    pub fn with_rate_channels(
        mut self,
        channels: Vec<RateChannel>,
        scale: f64,
    ) -> Result<Self, ArrayError> {
        for (i, c) in channels.iter().enumerate() {
            if c.direction.iter().any(|x| !x.is_finite())
                || !c.offset.is_finite()
                || !(c.gain.is_finite() && c.gain > 0.0)
            {
                return Err(ArrayError::NonFinite {
                    field: format!("rate_channels[{i}]"),
                });
            }
            if c.direction.norm() == 0.0 {
                return Err(ArrayError::NonUnitAxis {
                    sensor: c.sensor.clone(),
                    axis: i,
                    norm: 0.0,
                });
            }
            check_range(c.range, || format!("rate_channels[{i}].range"))?;
        }
        self.rate_channels = channels;
        for c in &mut self.rate_channels {
            c.direction /= c.direction.norm();
        }
        self.rate_scale = scale;
        Ok(self)
    }

    /// Applies the rate channels' gains and offsets to raw rate readings in rad/s (sample-major,
    /// one value per rate channel): `reading = (raw − offset) / gain`.
    pub fn calibrate_rates(&self, values: &mut [f64]) {
        let k = self.rate_channels.len();
        if k == 0 || !self.rates_calibrated() {
            return;
        }
        for row in values.chunks_exact_mut(k) {
            for (v, c) in row.iter_mut().zip(&self.rate_channels) {
                *v = (*v - c.offset) / c.gain;
            }
        }
    }

    /// `true` when some rate channel has a gain other than 1 or an offset other than 0.
    #[must_use]
    pub fn rates_calibrated(&self) -> bool {
        self.rate_channels
            .iter()
            .any(|c| c.gain != 1.0 || c.offset != 0.0)
    }

    /// `true` when some channel has a gain other than 1 or an offset other than 0.
    #[must_use]
    pub fn is_calibrated(&self) -> bool {
        self.channels
            .iter()
            .any(|c| c.gain != 1.0 || c.offset != 0.0)
    }

    /// The same array with every channel's gain 1 and offset 0: what raw records (the input of
    /// calibration) are read with.
    #[must_use]
    pub fn without_gains_and_offsets(&self) -> Self {
        let mut g = self.clone();
        for c in &mut g.channels {
            c.gain = 1.0;
            c.offset = 0.0;
        }
        for c in &mut g.rate_channels {
            c.gain = 1.0;
            c.offset = 0.0;
        }
        g
    }

    /// Applies the channels' gains and offsets to raw readings in m/s² (sample-major, one value
    /// per channel): `reading = (raw − offset) / gain`. Does nothing for an uncalibrated array.
    pub fn calibrate_readings(&self, values: &mut [f64]) {
        self.per_channel(values, |v, c| (v - c.offset) / c.gain);
    }

    /// The inverse of [`ArrayGeometry::calibrate_readings`]: what a calibrated array's sensors
    /// read raw, `raw = gain · reading + offset` (the simulator's readings made raw).
    pub fn uncalibrate_readings(&self, values: &mut [f64]) {
        self.per_channel(values, |v, c| v * c.gain + c.offset);
    }

    /// `f(value, its channel)` on every value of sample-major readings of a calibrated array.
    fn per_channel(&self, values: &mut [f64], f: impl Fn(f64, &Channel) -> f64) {
        if !self.is_calibrated() || self.channels.is_empty() {
            return;
        }
        for row in values.chunks_exact_mut(self.channels.len()) {
            for (v, c) in row.iter_mut().zip(&self.channels) {
                *v = f(*v, c);
            }
        }
    }

    /// Number of channels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// `true` when the geometry has no channel.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// Ideal channel readings (m/s²) of the field `f*(X) = P X + q`: `mₖ = nₖ · (P Xₖ + q)` (eq. 3).
    #[must_use]
    pub fn ideal_readings(&self, p: &Mat3, q: &Vec3) -> Vec<f64> {
        self.channels
            .iter()
            .map(|c| c.direction.dot(&(p * c.position + q)))
            .collect()
    }

    /// The array spec (SI units) that reproduces this geometry, for writing an array file.
    #[must_use]
    pub fn to_spec(&self) -> ArraySpec {
        let mut sensors: Vec<SensorSpec> = Vec::new();
        for c in &self.channels {
            let idx = sensors.iter().position(|s| s.name == c.sensor);
            let i = match idx {
                Some(i) => i,
                None => {
                    sensors.push(SensorSpec {
                        name: c.sensor.clone(),
                        position: c.position.into(),
                        axes: vec![],
                        columns: Some(vec![]),
                        axis_positions: Some(vec![]),
                        gain: Some(vec![]),
                        offset: Some(vec![]),
                        range: c.range.map(|r| r / self.acceleration_scale),
                    });
                    sensors.len() - 1
                }
            };
            let s = &mut sensors[i];
            s.axes.push(c.direction.into());
            if let Some(cols) = s.columns.as_mut() {
                cols.push(c.column.clone());
            }
            if let Some(ap) = s.axis_positions.as_mut() {
                ap.push(c.position.into());
            }
            if let Some(g) = s.gain.as_mut() {
                g.push(c.gain);
            }
            if let Some(o) = s.offset.as_mut() {
                o.push(c.offset / self.acceleration_scale);
            }
        }
        for s in &mut sensors {
            if let Some(ap) = &s.axis_positions
                && ap.iter().all(|p| *p == s.position)
            {
                s.axis_positions = None;
            }
            drop_nominal(&mut s.gain, &mut s.offset);
        }
        let a = &self.anatomical_from_body;
        ArraySpec {
            name: self.name.clone(),
            acceleration_unit: if self.acceleration_scale == STANDARD_GRAVITY {
                AccelerationUnit::StandardGravity
            } else {
                AccelerationUnit::MetresPerSecondSquared
            },
            length_unit: LengthUnit::Metres,
            reference_point: self.reference_point.into(),
            anatomical_from_body: if *a == Mat3::identity() {
                None
            } else {
                Some([0, 1, 2].map(|i| [a[(i, 0)], a[(i, 1)], a[(i, 2)]]))
            },
            sensors,
            rate_unit: if self.rate_scale == 1.0 {
                RateUnit::RadiansPerSecond
            } else {
                RateUnit::DegreesPerSecond
            },
            rate_sensors: rate_specs(&self.rate_channels, self.rate_scale),
        }
    }
}
