//! How far a record is from a rigid motion, and what fixed the sign of ω (THEORY §8f,
//! "detection").
//!
//! The figure is the consistency test's ([`crate::health`]): the readings' parity — what a
//! rigid motion with the estimated ω leaves unexplained, whitened by each channel's own noise
//! level — summed over windows of every dyadic length, each window's sum over its threshold,
//! the thresholds set so that a correct record of any length is flagged with chance at most
//! [`crate::FALSE_ALARM`]. A figure above [`FIGURE_LIMIT`] (1) is a warning; the quality
//! column is, per sample, the largest figure of the windows that hold it.

use crate::health::Detection;
use gyrofree_omega::fused::{FusedFit, SignEvidence};
use gyrofree_record::LineMap;
use gyrofree_so3::Sym3;

/// A figure above this warns: the record departs from every rigid motion beyond its noise.
pub const FIGURE_LIMIT: f64 = 1.0;

/// At most this many evenly spaced samples are examined when the quality column is not asked
/// for.
pub const DIAGNOSTIC_SAMPLES: usize = 20_000;

/// The start of the warning that a record does not fit a rigid motion (no sensor stands out).
pub const RIGID_WARNING: &str = "the record does not fit a rigid motion";

/// The start of the warning that the sign of ω is undetermined (callers may add how to give
/// ω(0) in their own terms).
pub const SIGN_WARNING: &str = "the sign of ω is undetermined";

/// A rotation whose observed sym P peaks above this many times its noise is visible: only then
/// is its sign worth a warning.
const SIGN_VISIBILITY: f64 = 5.0;

/// How well a record fits a rigid motion, and what fixed the sign of ω.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Diagnostics {
    /// Channel noise std estimated from the record's high-frequency content, root mean square
    /// over the channels (m/s²).
    pub channel_noise: f64,
    /// The class number (Hz) of the low-pass filter the record declares, else the one its
    /// channels' noise shows (`None`: white noise).
    pub input_filter: Option<f64>,
    /// The expected Frobenius norm of the sym-P noise over the observed components (1/s²).
    pub sym_noise: f64,
    /// The record's consistency figure: above [`FIGURE_LIMIT`] its readings depart from every
    /// rigid motion beyond their noise.
    pub consistency: f64,
    /// Parity components per sample the test had (0: the array leaves nothing to test).
    pub parity_dim: usize,
    /// The sample at the middle of the window with the largest figure.
    pub worst_index: usize,
    /// Time of `worst_index`.
    pub worst_time: f64,
    /// The first and last time of the window with the largest figure (s).
    pub worst_span: (f64, f64),
    /// Samples examined (all of them when the quality was asked for).
    pub examined: usize,
    /// What fixed the sign of ω (fused method only).
    pub sign_evidence: Option<SignEvidence>,
    /// The gravity margin, when α left the sign open and gravity was consulted.
    pub gravity_margin: Option<f64>,
    /// The warnings, one line each (without the `warning: ` prefix).
    pub warnings: Vec<String>,
    /// For a record that does not fit a rigid motion, each sensor's part: the figure without
    /// it and, for the one that does not fit the others, its fault (empty for a rigid record).
    pub sensors: Vec<crate::SensorFinding>,
    /// The sensor (or, for a fault of one channel, the channel) that does not fit the others.
    pub suspect: Option<String>,
}

impl Diagnostics {
    /// The record's consistency figure ([`Diagnostics::consistency`]).
    #[must_use]
    pub fn figure(&self) -> f64 {
        self.consistency
    }

    /// `true` when the record fits a rigid motion within its noise (no figure above
    /// [`FIGURE_LIMIT`]).
    #[must_use]
    pub fn is_rigid(&self) -> bool {
        self.figure() <= FIGURE_LIMIT
    }
}

/// The inputs of [`diagnose`].
pub(crate) struct Inputs<'a> {
    pub(crate) t: &'a [f64],
    pub(crate) lines: &'a LineMap,
    /// Examined samples: `k · stride`.
    pub(crate) stride: usize,
    /// The consistency test's result (over the examined samples).
    pub(crate) detection: &'a Detection,
    /// Samples the test examined.
    pub(crate) examined: usize,
    /// sym P at the examined samples.
    pub(crate) sym: &'a [Sym3],
    pub(crate) observed: [bool; 6],
    /// The noise's Frobenius norm in the observed sym-P components (1/s²).
    pub(crate) sym_noise: f64,
    /// RMS over the channels of their noise levels.
    pub(crate) channel_noise: f64,
    /// The class of the filter the record declares or shows (Hz).
    pub(crate) input_filter: Option<f64>,
    pub(crate) fit: Option<&'a FusedFit>,
}

/// The figures, the warnings and, when `quality` is given (every sample examined), the
/// per-sample quality.
pub(crate) fn diagnose(inp: &Inputs<'_>, quality: Option<&mut Vec<f64>>) -> Diagnostics {
    let det = inp.detection;
    let n = inp.t.len();
    let at = |j: usize| (j * inp.stride).min(n.saturating_sub(1));
    let (a, b) = det.worst;
    let mut d = Diagnostics {
        channel_noise: inp.channel_noise,
        input_filter: inp.input_filter,
        sym_noise: inp.sym_noise,
        consistency: det.figure,
        parity_dim: det.dim,
        examined: inp.examined,
        sign_evidence: inp.fit.map(|f| f.sign_evidence),
        gravity_margin: inp.fit.and_then(|f| f.gravity_margin),
        ..Diagnostics::default()
    };
    if n > 0 {
        d.worst_index = at((a + b.max(a + 1) - 1) / 2);
        d.worst_time = inp.t[d.worst_index];
        d.worst_span = (inp.t[at(a)], inp.t[at(b.max(a + 1) - 1)]);
    }
    if let Some(q) = quality {
        // The detection wrote each sample's figure (every sample is examined then).
        q.resize(n, 0.0);
        q.iter_mut().for_each(|f| *f /= FIGURE_LIMIT);
    }
    if !d.is_rigid() {
        let where_ = inp.lines.describe(d.worst_index);
        d.warnings.push(format!(
            "{RIGID_WARNING}: figure {:.1} (above 1: beyond what the noise, σ ≈ {:.3} m/s² per channel, explains), worst from t = {} to {} s ({where_}); likely causes: a sensor's position, orientation or scale in the array file is wrong, a sensor is loose or saturated",
            d.consistency,
            d.channel_noise,
            gyrofree_record::describe_time(d.worst_span.0),
            gyrofree_record::describe_time(d.worst_span.1),
        ));
    }
    if let Some(fit) = inp.fit {
        let observed_peak = inp
            .sym
            .iter()
            .map(|s| s.masked_norm_squared(&inp.observed))
            .fold(0.0, f64::max)
            .sqrt();
        // Only a rotation the data show above their noise has a sign worth warning about.
        let visible = observed_peak > SIGN_VISIBILITY * (inp.sym_noise + 1e-6);
        if fit.sign_evidence == SignEvidence::Undetermined && visible {
            d.warnings.push(format!(
                "{SIGN_WARNING}: neither α nor gravity fixes it (sign margin {:.3}; a steady spin about the vertical?), so ω may be mirrored; give ω at the first sample with the right sign (the omega0 option, rad/s, body frame)",
                fit.sign_margin
            ));
        }
    }
    d
}
