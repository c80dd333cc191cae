//! Angular velocity and orientation from the acceleration field (THEORY §4–§5).
//!
//! Inputs are series of `sym P` and `α = vee(skew P)` (from `gyrofree-array`) at sample times `t`:
//!
//! - [`sqrt`] — **Algorithm I**, the square root of `sym P = Ω²`: the exact path and the robust
//!   approximant, with the sign carried continuously along a record and samples below the noise
//!   floor flagged (streaming, constant memory);
//! - [`integrate`] — **Algorithm II**, `ω = ω(0) + ∫α`: trapezoid for any sampling (streaming) and a
//!   fourth-order rule for uniform sampling (batch);
//! - [`fused`] — the **fused estimator**: needs no ω(0), resolves the sign from the record, removes a
//!   constant α bias and sym-P offset, reports a per-sample quality (it needs the whole record, in
//!   two passes: [`fused::FusedRecorder`] streams the first with memory independent of the length);
//! - [`orientation`] — `Q̇ = QΩ` with the exponential map, second and fourth order (streaming).
//!
//! Streaming and batch forms give identical results where both exist.

mod error;
pub mod fused;
pub mod integrate;
pub mod orientation;
pub mod sqrt;

pub use error::OmegaError;

use gyrofree_so3::Vec3;

pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), OmegaError> {
    if expected == found {
        Ok(())
    } else {
        Err(OmegaError::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}

pub(crate) fn check_times(t: &[f64]) -> Result<(), OmegaError> {
    gyrofree_record::SampleTimes::new(t)?;
    Ok(())
}

pub(crate) fn check_finite_vec(what: &'static str, v: &[Vec3]) -> Result<(), OmegaError> {
    match v.iter().position(|x| x.iter().any(|c| !c.is_finite())) {
        Some(index) => Err(OmegaError::NonFinite { index, what }),
        None => Ok(()),
    }
}
