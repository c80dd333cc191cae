//! Simulation support (cargo feature `sim`): simulated readings and the ground truth as
//! kinematics (the demo's built-in inputs are read by `gyrofree-io`). The pipeline itself never needs the simulator.

use crate::Error;
use gyrofree_array::ArrayGeometry;
use gyrofree_record::Kinematics;
use gyrofree_record::Readings;
use gyrofree_sim::{Record, Scenario, Trajectory};
use gyrofree_so3::{Mat3, Rotation, Vec3};

/// Simulates a scenario and reads it with an array (sensor errors from the scenario).
///
/// # Errors
/// [`Error::Scenario`] for an invalid scenario.
pub fn simulate_readings(
    scenario: &Scenario,
    geometry: &ArrayGeometry,
) -> Result<(Trajectory, Readings), Error> {
    let (tr, rec) = simulate_record(scenario, geometry)?;
    Ok((tr, rec.readings))
}

/// Simulates a scenario and records the array with its saturation flags.
///
/// # Errors
/// [`Error::Scenario`] for an invalid scenario.
pub fn simulate_record(
    scenario: &Scenario,
    geometry: &ArrayGeometry,
) -> Result<(Trajectory, Record), Error> {
    let tr = gyrofree_sim::simulate(scenario)
        .map_err(|source| Error::Scenario { path: None, source })?;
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
        sd: None,
        source: None,
        lines: gyrofree_record::LineMap::default(),
    }
}
