//! The constants the fused method fits to a record, as a reconstruction reports them.

use gyrofree_omega::fused::FusedFit;
use gyrofree_so3::{Sym3, Vec3};

/// The constants the fused method fits to a record.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Offsets {
    /// The constant α bias, rad/s².
    pub alpha_bias: Vec3,
    /// The constant sym-P offset the channel biases leave, 1/s².
    pub sym_offset: Sym3,
    /// Each rate channel's bias, rad/s, as the fused method estimated it (its prior, the array
    /// file's `bias_sd`, weighed with the record; empty without rate rows).
    pub rate_bias: Vec<f64>,
    /// The posterior standard deviation of each of `rate_bias`, rad/s.
    pub rate_bias_sd: Vec<f64>,
    /// Samples at the start where the body was found at rest (ω = 0 there, which measures the
    /// rate biases; 0 when it was not, or without rate sensors).
    pub rest_samples: usize,
}

impl Offsets {
    /// The constants of the fused fit `fit`, with the rate channels' fitted biases and their
    /// standard deviations where its smoother had rate rows (`rates`), and the rest found at
    /// the record's start.
    #[must_use]
    pub(crate) fn of_fit(
        fit: &FusedFit,
        rates: Option<(&[f64], &[f64])>,
        rest_samples: usize,
    ) -> Self {
        let (rate_bias, rate_bias_sd) = rates.map_or((Vec::new(), Vec::new()), |(b, sd)| {
            (b.to_vec(), sd.to_vec())
        });
        Self {
            alpha_bias: fit.alpha_bias,
            sym_offset: Sym3::from_mat(&fit.sym_offset),
            rate_bias,
            rate_bias_sd,
            rest_samples,
        }
    }
}
