//! The motion a head model is driven with (`gyrofree export`).

use gyrofree_so3::Vec3;
use std::path::PathBuf;

/// The skull's six-degree-of-freedom motion as a finite-element or machine-learning head model
/// takes it: ω, α and the reference point's acceleration without gravity, one entry per sample,
/// in the output frame and SI units (the writers scale them to the model's units).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PrescribedMotion {
    /// Sample times as recorded, s.
    pub t: Vec<f64>,
    /// Angular velocity in the output frame, rad/s.
    pub omega: Vec<Vec3>,
    /// Angular acceleration in the output frame, rad/s².
    pub alpha: Vec<Vec3>,
    /// Acceleration of the reference point without gravity in the output frame, m/s²; `None`
    /// when translations are not exported (`--no-translation`).
    pub acc: Option<Vec<Vec3>>,
    /// Gravity as found at rest, m/s², in the body frame of the first sample (`None` without
    /// translations).
    pub gravity: Option<Vec3>,
    /// What the output frame is, for the header of the written file ("the body frame of the
    /// array", "the SAE J211 head frame (anatomical_from_body of A.json)", with the axis map).
    pub frame: String,
    /// The largest angle the body turned from its first orientation over the record, rad: where
    /// a model applies the motion along fixed axes (Abaqus nodal boundary conditions), the
    /// components equal those about its axes only while this stays small.
    pub max_turn: f64,
    /// The kinematics file the motion came from (`None` for a record made in memory).
    pub source: Option<PathBuf>,
    /// `true` when the components are along axes fixed in space (the output frame at the first
    /// sample), for solvers whose boundary conditions act along fixed axes (Abaqus nodal
    /// boundary conditions, LS-DYNA `*BOUNDARY_PRESCRIBED_MOTION_RIGID`); `false` for axes that
    /// turn with the body (LS-DYNA `…_RIGID_LOCAL`).
    pub fixed_axes: bool,
}

impl PrescribedMotion {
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
