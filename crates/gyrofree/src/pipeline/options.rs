//! The pipeline's options, and the one way a run's options are made from what a user asks
//! (the command line's `reconstruct` and `batch`, and Python's `reconstruct`).

use super::Method;
use gyrofree_omega::orientation::Order;
use gyrofree_so3::Vec3;

/// Pipeline options.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Options {
    /// How ω is obtained.
    pub method: Method,
    /// ω at the first sample for [`Method::Integrate`] (default 0), the initial sign guess of
    /// [`Method::Sqrt`], and for [`Method::Fused`] the sign of ω when the record fixes none
    /// (neither α nor gravity: a steady spin about the vertical).
    pub omega0: Option<Vec3>,
    /// Order of the orientation integration (default fourth).
    pub order: Order,
    /// Skip the per-sample quality figure ([`gyrofree_record::Kinematics::quality`] is then `None`).
    pub skip_quality: bool,
    /// Compute one standard deviation of ω, α and the specific force per sample
    /// ([`gyrofree_record::Kinematics::sd`]) and keep the estimate's distribution ([`super::Reconstruction::posterior`])
    /// for the measures' figures (THEORY §8e).
    pub uncertainty: bool,
    /// Do not look for the sensor that does not fit the others when a record is not rigid
    /// (the warning then says only that the record does not fit).
    pub skip_isolation: bool,
    /// Examine every sample, as the quality column does, even when it is skipped: the record's
    /// figure ([`crate::Diagnostics::consistency`]) is then the largest value the column would
    /// hold, found without every sample's own (the batch's `quality_max`). Otherwise a record
    /// without the column longer than [`crate::DIAGNOSTIC_SAMPLES`] is examined at evenly spaced
    /// samples.
    pub examine_every_sample: bool,
}

impl Options {
    /// The options of a reconstruction as a user asks for it: `method`, `omega0`, the quality
    /// column when `quality`, the figures when `uncertainty`; the rest at their defaults (the
    /// fourth-order orientation, the isolation of a sensor that does not fit).
    #[must_use]
    pub fn asked(method: Method, omega0: Option<Vec3>, quality: bool, uncertainty: bool) -> Self {
        Self {
            method,
            omega0,
            skip_quality: !quality,
            uncertainty,
            ..Self::default()
        }
    }
}
