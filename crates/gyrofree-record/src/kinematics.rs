//! The motion as a kinematics file holds it, and the series a measures record may hold.

use crate::LineMap;
use gyrofree_so3::Vec3;
use std::path::PathBuf;

/// The reconstructed (or true) motion, one entry per sample: the kinematics file of FORMATS.md.
///
/// It carries only what a file holds (and where the file was); what a run of the pipeline
/// learns besides — diagnostics, the sign margin — is in the pipeline's `Reconstruction`.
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
    /// Per-sample rigid-consistency figure (≤ 1 where the record fits a rigid motion within its
    /// noise), when it was asked for or read from a file that has the column.
    pub quality: Option<Vec<f64>>,
    /// One standard deviation of ω, α and the specific force per sample, when it was asked for
    /// (`reconstruct --uncertainty`) or read from a file that has the `_sd` columns.
    pub sd: Option<StandardDeviations>,
    /// The file the record was read from, or whose readings it was reconstructed from (`None`
    /// for a record made in memory), so that errors about it name the file.
    pub source: Option<PathBuf>,
    /// The line of the source file of each sample (empty for a record made in memory).
    pub lines: LineMap,
}

impl Kinematics {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when there is no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// One standard deviation of each component of ω (rad/s), α (rad/s²) and the specific force
/// (m/s²) per sample: the columns `omega_*_sd`, `alpha_*_sd`, `acc_*_sd` of a kinematics file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StandardDeviations {
    /// Of ω, rad/s.
    pub omega: Vec<Vec3>,
    /// Of α, rad/s².
    pub alpha: Vec<Vec3>,
    /// Of the specific force at the reference point, m/s².
    pub acc: Vec<Vec3>,
}

/// Time series a measures record may hold (a kinematics file, or any CSV with `t` and some of
/// ω, α and the specific force, from a gyroscope say).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Specific force at the reference point, body frame, m/s².
    pub acc: Option<Vec<Vec3>>,
    /// Its magnitude only, m/s².
    pub acc_mag: Option<Vec<f64>>,
    /// Angular velocity, body frame, rad/s.
    pub omega: Option<Vec<Vec3>>,
    /// Angular acceleration, body frame, rad/s².
    pub alpha: Option<Vec<Vec3>>,
    /// The file it was read from.
    pub source: Option<PathBuf>,
}

impl From<&Kinematics> for Series {
    fn from(k: &Kinematics) -> Self {
        Self {
            t: k.t.clone(),
            acc: Some(k.acc.clone()),
            acc_mag: None,
            omega: Some(k.omega.clone()),
            alpha: Some(k.alpha.clone()),
            source: k.source.clone(),
        }
    }
}
