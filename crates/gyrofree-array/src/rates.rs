//! Angular-rate sensors of the array file (FORMATS.md, "Angular-rate sensors"): gyroscope axes
//! read ω directly, the same everywhere on a rigid body, so a rate sensor has no position.

use crate::ArrayError;
use crate::spec::{
    axis_columns, check_gains_and_offsets, check_range, drop_nominal, unit_axis_and_column,
};
use gyrofree_so3::{Mat3, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// One angular-rate sensor as written in the array file. Units are the file's (`rate_unit`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateSensorSpec {
    /// Sensor name, unique in the array (accelerometers included).
    pub name: String,
    /// 1 to 3 unit sensing directions in the body frame.
    pub axes: Vec<[f64; 3]>,
    /// Data-file column of each axis; default `<name>_x`, `<name>_y`, `<name>_z` in order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// |reading| at which a channel saturates (readings at or beyond it are clipped), in
    /// `rate_unit`; none when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<f64>,
    /// Per-axis gain (default 1): reading used = (raw − offset) / gain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain: Option<Vec<f64>>,
    /// Per-axis offset (default 0), in `rate_unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<Vec<f64>>,
    /// The a-priori standard deviation of the bias, one number or one per axis, in `rate_unit`
    /// (default [`DEFAULT_BIAS_SD`] rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_sd: Option<BiasSd>,
}

/// A rate sensor's a-priori bias standard deviation as the array file writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BiasSd {
    /// The same for every axis.
    One(f64),
    /// One per axis, in the order of `axes`.
    PerAxis(Vec<f64>),
}

/// The a-priori standard deviation of a rate channel's bias when the array file gives none,
/// rad/s (2.86 °/s): the turn-on bias of a factory-calibrated MEMS gyroscope.
pub const DEFAULT_BIAS_SD: f64 = 0.05;

/// One angular-rate channel in SI: it reads `direction · ω` (rad/s).
#[derive(Debug, Clone, PartialEq)]
pub struct RateChannel {
    /// Name of the sensor the channel belongs to.
    pub sensor: String,
    /// Data-file column.
    pub column: String,
    /// Unit sensing direction, body frame.
    pub direction: Vec3,
    /// Gain (1 for an ideal channel): reading used = (raw − offset) / gain.
    pub gain: f64,
    /// Offset, rad/s.
    pub offset: f64,
    /// |raw reading| at which the channel saturates, rad/s (`None`: never).
    pub range: Option<f64>,
    /// A-priori standard deviation of the channel's bias, rad/s.
    pub bias_sd: f64,
}

impl RateChannel {
    /// `true` when the reading `reading` (rad/s, calibrated: `(raw − offset) / gain`, as the
    /// pipeline holds it once a run has started) came from a raw value at or beyond the channel's range: it says nothing
    /// about ω but its sign and a lower bound. The one test of a rate range.
    #[inline]
    #[must_use]
    pub fn clipped(&self, reading: f64) -> bool {
        self.range
            .is_some_and(|r| (reading * self.gain + self.offset).abs() >= r)
    }
}

/// The rate channels of `specs` in SI (`scale`: rad/s per `rate_unit`), their names and columns
/// checked unique against those already `taken` by the accelerometers.
pub(crate) fn rate_channels(
    specs: &[RateSensorSpec],
    scale: f64,
    names: &mut HashSet<String>,
    columns: &mut HashSet<String>,
) -> Result<Vec<RateChannel>, ArrayError> {
    let mut out = Vec::new();
    for (si, s) in specs.iter().enumerate() {
        let path = format!("rate_sensors[{si}] (\"{}\")", s.name);
        if s.name.is_empty() {
            return Err(ArrayError::EmptyRateName { sensor: si });
        }
        if !names.insert(s.name.clone()) {
            return Err(ArrayError::DuplicateSensor {
                name: s.name.clone(),
            });
        }
        let cols = axis_columns(&path, &s.name, &s.axes, s.columns.as_ref())?;
        check_gains_and_offsets(&path, &s.gain, &s.offset, s.axes.len(), "rate_unit")?;
        let range = check_range(s.range, || format!("{path}.range"))?;
        let bias_sd = check_bias_sd(&path, s.bias_sd.as_ref(), s.axes.len())?;
        for (ai, axis) in s.axes.iter().enumerate() {
            let (direction, col) =
                unit_axis_and_column(&path, &s.name, ai, axis, &cols[ai], columns)?;
            out.push(RateChannel {
                sensor: s.name.clone(),
                column: col,
                direction,
                gain: s.gain.as_ref().map_or(1.0, |g| g[ai]),
                offset: s.offset.as_ref().map_or(0.0, |o| o[ai]) * scale,
                range: range.map(|r| r * scale),
                bias_sd: bias_sd.as_ref().map_or(DEFAULT_BIAS_SD, |b| b[ai] * scale),
            });
        }
    }
    Ok(out)
}

/// A validated `bias_sd`: positive and finite, one per axis (in the file's unit).
fn check_bias_sd(
    path: &str,
    bias_sd: Option<&BiasSd>,
    axes: usize,
) -> Result<Option<Vec<f64>>, ArrayError> {
    let values = match bias_sd {
        None => return Ok(None),
        Some(BiasSd::One(v)) => vec![*v; axes],
        Some(BiasSd::PerAxis(v)) => {
            if v.len() != axes {
                return Err(ArrayError::CountMismatch {
                    sensor: path.to_owned(),
                    what: "bias_sd",
                    found: v.len(),
                    axes,
                });
            }
            v.clone()
        }
    };
    if let Some(i) = values.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        let field = match bias_sd {
            Some(BiasSd::PerAxis(_)) => format!("{path}.bias_sd[{i}]"),
            _ => format!("{path}.bias_sd"),
        };
        return Err(ArrayError::OutOfRange {
            field,
            value: values[i],
            rule: "a bias_sd must be positive and finite (the a-priori standard deviation of the rate sensor's bias, in the array's rate_unit)",
        });
    }
    Ok(Some(values))
}

/// The rate sensors of a geometry as the array file writes them (`scale`: rad/s per unit).
pub(crate) fn rate_specs(channels: &[RateChannel], scale: f64) -> Vec<RateSensorSpec> {
    let mut sensors: Vec<RateSensorSpec> = Vec::new();
    for c in channels {
        let i = match sensors.iter().position(|s| s.name == c.sensor) {
            Some(i) => i,
            None => {
                sensors.push(RateSensorSpec {
                    name: c.sensor.clone(),
                    axes: vec![],
                    columns: Some(vec![]),
                    range: c.range.map(|r| r / scale),
                    gain: Some(vec![]),
                    offset: Some(vec![]),
                    bias_sd: Some(BiasSd::PerAxis(vec![])),
                });
                sensors.len() - 1
            }
        };
        let s = &mut sensors[i];
        s.axes.push(c.direction.into());
        s.columns
            .get_or_insert_with(Vec::new)
            .push(c.column.clone());
        s.gain.get_or_insert_with(Vec::new).push(c.gain);
        s.offset.get_or_insert_with(Vec::new).push(c.offset / scale);
        if let Some(BiasSd::PerAxis(v)) = &mut s.bias_sd {
            v.push(c.bias_sd / scale);
        }
    }
    for s in &mut sensors {
        drop_nominal(&mut s.gain, &mut s.offset);
        s.bias_sd = match s.bias_sd.take() {
            Some(BiasSd::PerAxis(v)) if v.iter().all(|&b| b == DEFAULT_BIAS_SD / scale) => None,
            Some(BiasSd::PerAxis(v)) if v.iter().all(|&b| b == v[0]) => Some(BiasSd::One(v[0])),
            other => other,
        };
    }
    sensors
}

/// A vector from its components along unit directions by least squares: ω from one sample's
/// rate readings (the rate channels' directions), or the specific force at a point from
/// accelerometer readings with the rest of the field removed (the accelerometers' directions).
/// The directions are factored once; a solve over a subset of them factors that subset.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSolver {
    /// `(GᵀG)⁻¹` of the directions `G` (rows), when they span ℝ³.
    normal_inverse: Option<Mat3>,
    /// The directions.
    directions: Vec<Vec3>,
    /// The dimension the directions span (0 to 3).
    rank: usize,
}

impl AxisSolver {
    /// Factors `directions`.
    #[must_use]
    pub fn new(directions: Vec<Vec3>) -> Self {
        let gram: Mat3 = directions.iter().map(|d| d * d.transpose()).sum();
        let sv = gram.singular_values();
        let top = sv.max();
        let rank = sv.iter().filter(|&&s| s > 1e-9 * top.max(1e-300)).count();
        Self {
            normal_inverse: if rank == 3 { gram.try_inverse() } else { None },
            directions,
            rank,
        }
    }

    /// The dimension the directions span: 3 when they determine a vector.
    #[must_use]
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// `true` when the directions span ℝ³ (for rate channels: they observe all of ω).
    #[must_use]
    pub fn spans_all(&self) -> bool {
        self.normal_inverse.is_some()
    }

    /// The vector whose component along direction `i` is `value(i)`, by least squares over the
    /// directions where `valid(i)` holds: `None` when those do not span ℝ³.
    #[must_use]
    pub fn solve(
        &self,
        value: impl Fn(usize) -> f64,
        valid: impl Fn(usize) -> bool,
    ) -> Option<Vec3> {
        let mut rhs = Vec3::zeros();
        let mut all = true;
        let mut gram = Mat3::zeros();
        for (i, d) in self.directions.iter().enumerate() {
            if valid(i) {
                rhs += d * value(i);
                gram += d * d.transpose();
            } else {
                all = false;
            }
        }
        if all {
            return self.normal_inverse.map(|m| m * rhs);
        }
        let sv = gram.singular_values();
        if sv.min() <= 1e-9 * sv.max().max(1e-300) {
            return None;
        }
        gram.try_inverse().map(|m| m * rhs)
    }
}

#[cfg(test)]
mod tests {
    use crate::{ArrayGeometry, ArraySpec, BiasSd, DEFAULT_BIAS_SD};

    fn geometry(rate_unit: &str, bias_sd: &str) -> ArrayGeometry {
        let json = format!(
            r#"{{ "name": "m", "sensors": [ {{ "name": "a", "position": [0, 0, 0],
              "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]] }} ], "rate_unit": "{rate_unit}",
              "rate_sensors": [ {{ "name": "g", "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
              {bias_sd} }} ] }}"#
        );
        let spec: ArraySpec = serde_json::from_str(&json).unwrap();
        ArrayGeometry::from_spec(&spec).unwrap()
    }

    /// `bias_sd` in the file's unit becomes rad/s per channel (default 0.05 rad/s) and is
    /// written back as given: absent at the default, one number when the axes agree, per axis
    /// otherwise.
    #[test]
    fn bias_sd_is_read_in_the_rate_unit_and_written_back() {
        let sds = |g: &ArrayGeometry| {
            g.rate_channels()
                .iter()
                .map(|c| c.bias_sd)
                .collect::<Vec<_>>()
        };
        let g = geometry("rad/s", "");
        assert_eq!(sds(&g), vec![DEFAULT_BIAS_SD; 3]);
        assert_eq!(g.to_spec().rate_sensors[0].bias_sd, None);
        let g = geometry("deg/s", r#", "bias_sd": 2.0"#);
        let want = 2.0f64.to_radians();
        assert!(sds(&g).iter().all(|s| (s - want).abs() < 1e-15));
        assert_eq!(g.to_spec().rate_sensors[0].bias_sd, Some(BiasSd::One(2.0)));
        let g = geometry("rad/s", r#", "bias_sd": [0.01, 0.02, 0.03]"#);
        assert_eq!(sds(&g), vec![0.01, 0.02, 0.03]);
        assert_eq!(
            g.to_spec().rate_sensors[0].bias_sd,
            Some(BiasSd::PerAxis(vec![0.01, 0.02, 0.03]))
        );
    }
}
