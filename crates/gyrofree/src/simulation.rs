//! Simulation support (cargo feature `sim`): the demo's built-in inputs, simulated readings and
//! the ground truth as kinematics. The pipeline itself never needs the simulator.

use crate::{Error, Kinematics};
use gyrofree_array::{ArrayGeometry, Readings};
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
        source: None,
        lines: gyrofree_array::LineMap::default(),
        sign_margin: None,
        diagnostics: None,
    }
}

/// The built-in scenario and array of `gyrofree demo` (the fixtures `helmet-impact.json` and
/// `mouthguard-tetra.json`, compiled in).
pub mod builtin {
    use gyrofree_array::{ArrayGeometry, ArraySpec};
    use gyrofree_sim::Scenario;

    /// Text of the built-in scenario file.
    pub const SCENARIO_JSON: &str = include_str!("../../../fixtures/scenarios/helmet-impact.json");
    /// Text of the built-in array file.
    pub const ARRAY_JSON: &str = include_str!("../../../fixtures/arrays/mouthguard-tetra.json");

    /// The built-in helmet impact: 4.5 kg head, 60 ms at 20 kHz, realistic sensor errors.
    #[must_use]
    pub fn scenario() -> Scenario {
        let s: Scenario = serde_json::from_str(SCENARIO_JSON)
            .unwrap_or_else(|e| unreachable!("built-in scenario: {e}"));
        s.validate()
            .unwrap_or_else(|e| unreachable!("built-in scenario: {e}"));
        s
    }

    /// The built-in mouthguard four-triad array (≈ 3 cm baseline, sensors rotated arbitrarily).
    #[must_use]
    pub fn array() -> ArrayGeometry {
        let spec: ArraySpec = serde_json::from_str(ARRAY_JSON)
            .unwrap_or_else(|e| unreachable!("built-in array: {e}"));
        ArrayGeometry::from_spec(&spec).unwrap_or_else(|e| unreachable!("built-in array: {e}"))
    }
}
