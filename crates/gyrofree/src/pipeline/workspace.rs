//! One record's buffers in a [`Pipeline`](super::Pipeline): everything a run writes and the
//! next run reuses (so a batch allocates nothing per record once the buffers have grown).

use super::{clipping, rates};
use crate::pipeline::RailSpan;
use gyrofree_omega::fused::FusedWorkspace;
use gyrofree_so3::{Sym3, Vec3};

/// A pipeline's per-run buffers: the estimators' workspaces, the rate channels' validity and
/// noise, the examined samples the consistency test and the isolation read, and the fused
/// estimate another method is judged against.
#[derive(Debug, Clone)]
pub(super) struct Workspace {
    /// Per accelerometer channel, its extremes over a record (reused).
    pub(super) clip_scratch: Vec<clipping::Extremes>,
    /// Per channel, the sd of its noise's fourth difference, then of its filtered noise (a
    /// filtered record's flat rails).
    pub(super) flat_sd: Vec<f64>,
    /// Per rate reading, whether it is below its channel's range (one run's).
    pub(super) rate_valid: Vec<bool>,
    /// White-noise variance of each rate channel, (rad/s)² (one run's).
    pub(super) rate_noise: Vec<f64>,
    /// What each rate channel's saturation covered (one run's).
    pub(super) rate_clipping: Vec<rates::Clipping>,
    /// sym P at every sample (the integrate and sqrt methods' input).
    pub(super) sym_p: Vec<Sym3>,
    /// Per sample, whether Algorithm I took its root (sqrt method; else ω carried by ∫α).
    pub(super) root_trusted: Vec<bool>,
    /// The fused estimator's workspace (its fit subsample, cells and filters).
    pub(super) fused: FusedWorkspace,
    /// Scratch values of the noise estimators (one stage at a time: the noise pass, the
    /// plain estimators' noise, the rate channels' levels).
    pub(super) scratch: Vec<f64>,
    /// The channels' noise, sym P and the redundant-channel residual at the examined samples.
    pub(super) noise: crate::noise::NoiseModel,
    /// sym P at the examined samples.
    pub(super) diag_sym: Vec<Sym3>,
    /// The readings at the examined samples (the consistency test's input).
    pub(super) diag_rows: Vec<f64>,
    /// The consistency test's buffers.
    pub(super) health: crate::health::Workspace,
    /// The examined samples' times, rate readings and spacing (samples of the record).
    pub(super) diag_times: Vec<f64>,
    pub(super) diag_rates: Vec<f64>,
    pub(super) diag_stride: usize,
    /// ω at the examined samples and the sym-P offset the record was judged with.
    pub(super) diag_omega: Vec<Vec3>,
    /// The posterior information of the judged ω at the examined samples (empty: not known).
    pub(super) diag_omega_info: Vec<Sym3>,
    pub(super) diag_s0: Sym3,
    /// Per accelerometer channel, the rail it sat on in the last record (`None`: none).
    pub(super) rails: Vec<Option<RailSpan>>,
    /// The fused estimate a record of another method is judged against (ω, α, quality).
    pub(super) judge_omega: Vec<Vec3>,
    pub(super) judge_alpha: Vec<Vec3>,
    pub(super) judge_quality: Vec<f64>,
    /// A borrowed record's readings and its rate readings with the array's gains and offsets
    /// applied (an array with some; reused).
    pub(super) calibrated: Vec<f64>,
    pub(super) calibrated_rates: Vec<f64>,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            clip_scratch: Vec::new(),
            flat_sd: Vec::new(),
            rate_valid: Vec::new(),
            rate_noise: Vec::new(),
            rate_clipping: Vec::new(),
            sym_p: Vec::new(),
            root_trusted: Vec::new(),
            fused: FusedWorkspace::default(),
            scratch: Vec::new(),
            noise: crate::noise::NoiseModel::default(),
            diag_sym: Vec::new(),
            diag_rows: Vec::new(),
            health: crate::health::Workspace::default(),
            diag_times: Vec::new(),
            diag_rates: Vec::new(),
            diag_stride: 1,
            diag_omega: Vec::new(),
            diag_omega_info: Vec::new(),
            diag_s0: Sym3::default(),
            rails: Vec::new(),
            judge_omega: Vec::new(),
            judge_alpha: Vec::new(),
            judge_quality: Vec::new(),
            calibrated: Vec::new(),
            calibrated_rates: Vec::new(),
        }
    }
}
