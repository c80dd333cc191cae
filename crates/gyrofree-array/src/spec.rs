//! The array file's validators, shared by the accelerometers' geometry and the rate sensors:
//! axes and columns, gains and offsets, ranges, and their limits.

use crate::ArrayError;
use gyrofree_so3::Vec3;
use std::collections::HashSet;

/// Tolerance on `|axis| − 1` in the array file.
pub const AXIS_UNIT_TOLERANCE: f64 = 1e-6;

/// The gains an array file may give (reading used = (raw − offset) / gain).
pub const GAIN_RANGE: (f64, f64) = (1e-6, 1e6);

/// The largest offset magnitude an array file may give, in its acceleration unit.
pub const OFFSET_LIMIT: f64 = 1e6;

pub(crate) fn finite3(v: &[f64; 3], field: impl FnOnce() -> String) -> Result<Vec3, ArrayError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec3::from(*v))
    } else {
        Err(ArrayError::NonFinite { field: field() })
    }
}

/// A sensor's columns (given, or `<name>_x/_y/_z` for its axes), after checking it has 1 to 3
/// axes and one column per axis (`path` names the sensor in messages).
pub(crate) fn axis_columns(
    path: &str,
    name: &str,
    axes: &[[f64; 3]],
    columns: Option<&Vec<String>>,
) -> Result<Vec<String>, ArrayError> {
    if axes.is_empty() || axes.len() > 3 {
        return Err(ArrayError::AxisCount {
            sensor: path.to_owned(),
            found: axes.len(),
        });
    }
    let cols: Vec<String> = match columns {
        Some(c) => c.clone(),
        None => ["x", "y", "z"]
            .iter()
            .take(axes.len())
            .map(|c| format!("{name}_{c}"))
            .collect(),
    };
    if cols.len() != axes.len() {
        return Err(ArrayError::CountMismatch {
            sensor: path.to_owned(),
            what: "columns",
            found: cols.len(),
            axes: axes.len(),
        });
    }
    Ok(cols)
}

/// Axis `ai` of sensor `name` as a unit direction (finite, unit within [`AXIS_UNIT_TOLERANCE`]) and
/// its column (not empty, not `t`, not taken by another channel: added to `taken`).
pub(crate) fn unit_axis_and_column(
    path: &str,
    name: &str,
    ai: usize,
    axis: &[f64; 3],
    column: &str,
    taken: &mut HashSet<String>,
) -> Result<(Vec3, String), ArrayError> {
    let d = finite3(axis, || format!("{path}.axes[{ai}]"))?;
    let norm = d.norm();
    if (norm - 1.0).abs() > AXIS_UNIT_TOLERANCE {
        return Err(ArrayError::NonUnitAxis {
            sensor: name.to_owned(),
            axis: ai,
            norm,
        });
    }
    if column.is_empty() || column == "t" {
        return Err(ArrayError::InvalidColumn {
            sensor: path.to_owned(),
            axis: ai,
            name: column.to_owned(),
        });
    }
    if !taken.insert(column.to_owned()) {
        return Err(ArrayError::DuplicateColumn {
            column: column.to_owned(),
        });
    }
    Ok((d / norm, column.to_owned()))
}

/// A sensor's `gain` and `offset` as an array file writes them: left out when every axis has the
/// nominal value (1 and 0).
pub(crate) fn drop_nominal(gain: &mut Option<Vec<f64>>, offset: &mut Option<Vec<f64>>) {
    if gain.as_ref().is_some_and(|g| g.iter().all(|&x| x == 1.0)) {
        *gain = None;
    }
    if offset.as_ref().is_some_and(|o| o.iter().all(|&x| x == 0.0)) {
        *offset = None;
    }
}

/// Checks a sensor's optional per-axis `gain` and `offset` (`path` names it, `unit` is the
/// offset's unit in messages): one value per axis, finite, the gain within [`GAIN_RANGE`], the
/// offset within ±[`OFFSET_LIMIT`].
pub(crate) fn check_gains_and_offsets(
    path: &str,
    gain: &Option<Vec<f64>>,
    offset: &Option<Vec<f64>>,
    axes: usize,
    unit: &str,
) -> Result<(), ArrayError> {
    for (what, v) in [("gain", gain), ("offset", offset)] {
        let Some(v) = v else { continue };
        if v.len() != axes {
            return Err(ArrayError::CountMismatch {
                sensor: path.to_owned(),
                what,
                found: v.len(),
                axes,
            });
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(ArrayError::NonFinite {
                field: format!("{path}.{what}[{i}]"),
            });
        }
        // No sensor is this far from nominal: such a value would turn every reading into an
        // overflow blamed on the data file.
        let bad = if what == "gain" {
            v.iter()
                .position(|x| !(GAIN_RANGE.0..=GAIN_RANGE.1).contains(x))
        } else {
            v.iter().position(|x| x.abs() > OFFSET_LIMIT)
        };
        if let Some(i) = bad {
            return Err(ArrayError::OutOfRange {
                field: format!("{path}.{what}[{i}]"),
                value: v[i],
                rule: if what == "gain" {
                    "a gain must be between 1e-6 and 1e6 (reading used = (raw − offset) / gain)"
                } else if unit == "rate_unit" {
                    "an offset must be within ±1e6 in the array's rate_unit"
                } else {
                    "an offset must be within ±1e6 in the array's acceleration unit"
                },
            });
        }
    }
    Ok(())
}

/// A validated range: positive and finite, in the file's unit (`None` stays `None`).
pub(crate) fn check_range(
    range: Option<f64>,
    field: impl FnOnce() -> String,
) -> Result<Option<f64>, ArrayError> {
    match range {
        Some(r) if !(r.is_finite() && r > 0.0) => Err(ArrayError::OutOfRange {
            field: field(),
            value: r,
            rule: "a range must be positive and finite (the |reading| at which a channel saturates)",
        }),
        other => Ok(other),
    }
}
