//! The chain's judgement of a record (THEORY §8f): which examined samples the consistency test
//! takes (not a clipped one, not the ends a declared filter's undoing left raw), how their
//! noise is correlated and raised at the ends, then [`health::detect`].

use super::clipping::Clipped;
use crate::health;
use crate::noise::{NoiseModel, yardstick};

/// The consistency test of `record` (the pipeline's examined samples), its inputs set in
/// `work` from the noise model and the clipped samples; `per_sample` receives each examined
/// sample's figure.
pub(super) fn judge(
    work: &mut health::Workspace,
    record: &health::Record<'_>,
    noise: &NoiseModel,
    clipped: Option<&Clipped>,
    n: usize,
    per_sample: Option<&mut Vec<f64>>,
) -> health::Detection {
    let stride = record.stride.max(1);
    let examined = record.rows.len() / record.channels.len().max(1);
    work.include.clear();
    work.include.resize(examined, true);
    if let Some(c) = clipped {
        // A clipped sample's readings measure the clipping, which is reported as such.
        for (s, _) in &c.samples {
            if s % stride == 0
                && let Some(x) = work.include.get_mut(s / stride)
            {
                *x = false;
            }
        }
    }
    if let Some((_, guard)) = noise.declared_guard {
        // A declared filter undone: where its padding left the raw noise at the ends, the
        // undoing is not to be judged.
        for (j, x) in work.include.iter_mut().enumerate() {
            let s = j * stride;
            if s < guard || s + guard >= n {
                *x = false;
            }
        }
    }
    work.factor.clear();
    match (noise.shown_class, noise.correlated) {
        (Some(ratio), true) => {
            yardstick::correlation_into(ratio, stride, &mut work.correlation.r);
            work.factor
                .extend((0..examined).map(|j| noise.factor(j * stride, n)));
        }
        _ => {
            work.correlation.set_white();
            work.factor.resize(examined, 1.0);
        }
    }
    health::detect(record, &[], work, per_sample)
}
