//! Two rules the array chain and the rates-only chain share (a module of their own, so that
//! neither chain module depends on the other): the uniform sampling step, and noise levels
//! floored at round-off.

use gyrofree_record::SampleTimes;

/// Channel noise levels for the uncertainty, each at least round-off of a unit reading (a record
/// without noise still has its floating-point error).
pub(super) fn floored(sigma: &[f64]) -> Vec<f64> {
    sigma.iter().map(|s| s.max(f64::EPSILON)).collect()
}

/// The sampling interval of uniformly sampled times, as [`SampleTimes`] defines uniform (the
/// J211 filters' and the fused estimator's definition); `None` otherwise.
pub(super) fn uniform_step(t: &[f64]) -> Option<f64> {
    SampleTimes::new(t).ok()?.uniform_step()
}
