//! Errors of an estimate against a truth (the `gyrofree compare` JSON).

use crate::Error;
use gyrofree_record::Kinematics;
use gyrofree_so3::{UnitQuaternion, Vec3};
use serde::Serialize;

/// Errors of an estimate against a truth sampled at the same times.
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

/// Compares an estimate with a truth sampled at the same times (to 1e-9 of the record's span).
///
/// # Errors
/// [`Error::CompareLength`], [`Error::CompareTime`] or [`Error::CompareEmpty`], naming both
/// records' files.
pub fn compare(estimate: &Kinematics, truth: &Kinematics) -> Result<Comparison, Error> {
    let (estimate_path, truth_path) = (estimate.source.clone(), truth.source.clone());
    if estimate.t.len() != truth.t.len() {
        return Err(Error::CompareLength {
            estimate_path,
            truth_path,
            estimate: estimate.t.len(),
            truth: truth.t.len(),
        });
    }
    if estimate.t.is_empty() {
        return Err(Error::CompareEmpty {
            path: estimate_path,
        });
    }
    let span = (truth.t[truth.t.len() - 1] - truth.t[0])
        .abs()
        .max(f64::MIN_POSITIVE);
    for (i, (&a, &b)) in estimate.t.iter().zip(&truth.t).enumerate() {
        if (a - b).abs() > 1e-9 * span.max(a.abs()) {
            return Err(Error::CompareTime {
                estimate_path,
                truth_path,
                where_: estimate.lines.describe(i),
                estimate: a,
                truth: b,
            });
        }
    }
    let angle = estimate
        .orientation
        .iter()
        .zip(&truth.orientation)
        .map(|(a, b)| UnitQuaternion::from_wxyz(*a).angle_to(&UnitQuaternion::from_wxyz(*b)))
        .fold(0.0, f64::max);
    Ok(Comparison {
        omega: peak_ratio(&estimate.omega, &truth.omega),
        alpha: peak_ratio(&estimate.alpha, &truth.alpha),
        acc: peak_ratio(&estimate.acc, &truth.acc),
        orientation_rad: angle,
        samples: estimate.t.len(),
    })
}
