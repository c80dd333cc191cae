//! The built-in inputs of `gyrofree demo`: the helmet-impact scenario (feature `sim`) and the
//! mouthguard four-triad array, compiled in from `builtin/` beside this crate's sources (copies
//! of `fixtures/scenarios/helmet-impact.json` and `fixtures/arrays/mouthguard-tetra.json`; a
//! test keeps them equal).

use gyrofree_array::ArrayGeometry;
use std::path::Path;

/// Text of the built-in scenario file.
#[cfg(feature = "sim")]
pub const SCENARIO_JSON: &str = include_str!("../builtin/helmet-impact.json");
/// Text of the built-in array file.
pub const ARRAY_JSON: &str = include_str!("../builtin/mouthguard-tetra.json");

/// The built-in helmet impact: 4.5 kg head, 60 ms at 20 kHz, realistic sensor errors.
#[cfg(feature = "sim")]
#[must_use]
pub fn scenario() -> gyrofree_sim::Scenario {
    crate::scenario_from_str(SCENARIO_JSON, Path::new("built-in scenario"))
        .unwrap_or_else(|e| unreachable!("{e}"))
}

/// The built-in mouthguard four-triad array (≈ 3 cm baseline, sensors rotated arbitrarily).
#[must_use]
pub fn array() -> ArrayGeometry {
    crate::array_from_str(ARRAY_JSON, Path::new("built-in array"))
        .unwrap_or_else(|e| unreachable!("{e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The compiled-in copies are the fixtures, byte for byte, and both parse.
    #[test]
    fn builtin_inputs_are_the_fixtures() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let fixture = |p: &str| std::fs::read_to_string(root.join(p)).unwrap();
        assert_eq!(ARRAY_JSON, fixture("fixtures/arrays/mouthguard-tetra.json"));
        assert_eq!(
            SCENARIO_JSON,
            fixture("fixtures/scenarios/helmet-impact.json")
        );
        assert_eq!(array().len(), 12);
        assert!(scenario().duration > 0.0);
    }
}
