/// Errors of the angular-velocity and orientation routines.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OmegaError {
    /// Input series of different lengths.
    #[error("series lengths differ: {what} has {found} samples, expected {expected}")]
    LengthMismatch {
        /// Which series.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// Too few samples for the method.
    #[error("{method} needs at least {needed} samples, got {found}")]
    TooFewSamples {
        /// Method name.
        method: &'static str,
        /// Minimum.
        needed: usize,
        /// Found.
        found: usize,
    },
    /// Sample times that are not finite and strictly increasing.
    #[error(transparent)]
    Times(#[from] gyrofree_record::TimeError),
    /// A non-finite value in an input series.
    #[error("sample {}: {what} is not finite", index + 1)]
    NonFinite {
        /// 0-based sample index (the message counts from 1).
        index: usize,
        /// Which quantity.
        what: &'static str,
    },
    /// A partial array's mask that observes no component of sym P.
    #[error("the fused estimator needs at least one observed component of sym P")]
    NothingObserved,
}
