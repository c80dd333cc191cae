//! What the chain's modules share (a module of their own, so that none depends on another):
//! the uniform sampling step and noise levels floored at round-off (both chains), and the
//! fused estimator's first pass on stored sym P and α (the chain, the clipped samples' refit,
//! the judgement of another method's record).

use crate::Error;
use gyrofree_omega::fused::{FusedOptions, FusedRecorder, FusedWorkspace, RateInput};
use gyrofree_record::SampleTimes;
use gyrofree_so3::{Sym3, Vec3};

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

/// The fused estimator's first pass over a record at times `t`, with its rate rows if any,
/// fed here from `stored` sym P and α (else by the projection pass).
pub(super) fn recorder<'a>(
    t: &'a [f64],
    fopts: &FusedOptions,
    ws: &'a mut FusedWorkspace,
    rates: Option<RateInput<'a>>,
    stored: Option<(&[Sym3], &[Vec3])>,
) -> Result<FusedRecorder<'a>, Error> {
    let mut rec = FusedRecorder::new(t, fopts, ws)?;
    if let Some(r) = rates {
        rec = rec.with_rates(r)?;
    }
    if let Some((sym, alpha)) = stored {
        for (s, a) in sym.iter().zip(alpha) {
            rec.push(s, a);
        }
    }
    Ok(rec)
}
