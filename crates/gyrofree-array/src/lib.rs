//! Accelerometer-array geometry and the reconstruction of the acceleration field.
//!
//! From the readings of an accelerometer array at one instant this crate recovers the two tensors
//! that give the specific force everywhere on a rigid body (THEORY eq. 1–4):
//!
//! ```text
//! f*(X) = P X + q_f,     mₖ = nₖ · (P Xₖ + q_f) + eₖ        (channel k at Xₖ, direction nₖ)
//! ```
//!
//! - [`ArrayGeometry`]: the array file of FORMATS.md (serde), validated, in SI units;
//! - [`Reconstructor`]: the general linear model for any channel set, factored once by SVD (faer)
//!   into a 12×K matrix, with a batch API that allocates nothing per sample;
//! - [`four_triad_field`]: the research note's reciprocal-vector method with the corrected P;
//! - [`NoiseGain`]: standard deviations of P, α and the specific force per unit channel noise;
//! - [`Observability`]: which parts an incomplete array (a 3-2-2-2 package, say) determines.

pub mod calibrate;
mod error;
pub mod field;
mod geometry;
mod kernels;
mod rates;
mod reconstruct;
mod spec;
mod theta;
mod units;

pub use error::ArrayError;
pub use geometry::{ArrayGeometry, ArraySpec, Channel, SensorSpec};
pub use spec::{AXIS_UNIT_TOLERANCE, GAIN_RANGE, OFFSET_LIMIT};

pub use rates::{AxisSolver, BiasSd, DEFAULT_BIAS_SD, RateChannel, RateSensorSpec};
pub use reconstruct::{
    AccelerationField, CONDITION_LIMIT, CONDITION_WARNING, MIN_BASELINE, NoiseGain, Observability,
    RANK_TOLERANCE, Reconstructor, SampleProjector, four_triad_field,
};
pub use theta::UNKNOWNS;
pub use units::{AccelerationUnit, LengthUnit, RateUnit};
