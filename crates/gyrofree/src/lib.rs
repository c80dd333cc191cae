//! gyrofree: rigid-body motion from accelerometer arrays alone.
//!
//! Four or more triaxial accelerometers fixed to a body give its acceleration field
//! `f*(X) = P X + q` everywhere (THEORY §1–§3); from `P` come the angular acceleration, the angular
//! velocity and the orientation (THEORY §4–§5). This crate is the one-call pipeline and the file
//! formats of FORMATS.md; the algebra lives in the member crates, re-exported here:
//!
//! | module | crate |
//! |---|---|
//! | [`so3`] | rotations, hat/vee, square roots of symmetric tensors |
//! | [`array`](mod@array) | array geometry, reconstruction of P and q, noise gain |
//! | [`omega`] | Algorithms I and II, the fused estimator, orientation |
//! | [`sim`] | rigid-body simulator and sensor model (ground truth) |
//! | [`metrics`] | head-impact measures and SAE J211 filters |
//!
//! # Examples
//! Simulate the built-in impact, read it with the built-in mouthguard array, reconstruct:
//! ```
//! use gyrofree::{builtin, reconstruct, compare, truth_kinematics, Method, Options};
//! let scenario = builtin::scenario();
//! let array = builtin::array();
//! let (trajectory, readings) = gyrofree::simulate_readings(&scenario, &array).unwrap();
//! let kin = reconstruct(&array, &readings, &Options { method: Method::Fused, ..Options::default() }).unwrap();
//! let truth = truth_kinematics(&trajectory, &array.reference_point);
//! let errors = compare(&kin, &truth).unwrap();
//! assert!(errors.omega < 0.02, "{errors:?}");
//! ```

mod conditioning;
mod error;
pub mod io;
pub mod mesh;
mod pipeline;

pub use conditioning::{filter_kinematics, filter_readings, kinematics_measures};
pub use error::Error;
pub use io::Readings;
pub use pipeline::{
    Comparison, Kinematics, Method, Options, REST_WINDOW, Workspace, compare, field_peaks,
    reconstruct, reconstruct_into, reconstruct_owned, simulate_readings, truth_kinematics,
};

pub use gyrofree_array as array;
pub use gyrofree_metrics as metrics;
pub use gyrofree_omega as omega;
pub use gyrofree_sim as sim;
pub use gyrofree_so3 as so3;

/// The built-in scenario and array of `gyrofree demo` (the fixtures `helmet-impact.json` and
/// `mouthguard-tetra.json`, compiled in).
pub mod builtin {
    use gyrofree_array::ArrayGeometry;
    use gyrofree_sim::Scenario;

    /// Text of the built-in scenario file.
    pub const SCENARIO_JSON: &str = include_str!("../../../fixtures/scenarios/helmet-impact.json");
    /// Text of the built-in array file.
    pub const ARRAY_JSON: &str = include_str!("../../../fixtures/arrays/mouthguard-tetra.json");

    /// The built-in helmet impact: 4.5 kg head, 60 ms at 20 kHz, realistic sensor errors.
    #[must_use]
    pub fn scenario() -> Scenario {
        Scenario::from_json_str(SCENARIO_JSON)
            .unwrap_or_else(|e| unreachable!("built-in scenario: {e}"))
    }

    /// The built-in mouthguard four-triad array (≈ 3 cm baseline, sensors rotated arbitrarily).
    #[must_use]
    pub fn array() -> ArrayGeometry {
        ArrayGeometry::from_json_str(ARRAY_JSON)
            .unwrap_or_else(|e| unreachable!("built-in array: {e}"))
    }
}
