//! Records: what the readers fill, the simulator produces, the pipeline consumes and returns, and
//! the writers write — and nothing of how they are computed.
//!
//! | type | what |
//! |---|---|
//! | [`Readings`] | channel readings of an array (times, sample-major values, source file, lines) |
//! | [`LineMap`] | the line of a file each sample came from, for messages |
//! | [`SampleTimes`] | sample times checked once (finite, increasing, uniform step) |
//! | [`Kinematics`] | the motion as a kinematics file holds it (t, ω, α, orientation, specific force, quality) |
//! | [`Series`] | the time series a measures record may hold (a kinematics file or any CSV with `t`) |
//! | [`PrescribedMotion`] | the motion a head model is driven with (`export`: ω, α, acceleration without gravity, output frame) |
//!
//! The layer sits directly above `gyrofree-so3`: the formats (`gyrofree-io`, `gyrofree-mesh`)
//! and the engine (`gyrofree`) both build on it, so a reader or writer needs no part of the
//! pipeline and no simulator.

mod kinematics;
mod motion;
mod readings;
mod times;

pub use kinematics::{Kinematics, Series, StandardDeviations};
pub use motion::PrescribedMotion;
pub use readings::{LayoutError, LineMap, Readings};
pub use times::{SampleTimes, TimeError, UNIFORM_TOLERANCE, describe_time};

/// Length of the pre-event rest window over which gravity is found where it is removed
/// (`field --gravity-removed`, `export`): the body must be at rest there, s.
pub const REST_WINDOW: f64 = 0.010;

/// Standard gravity, m/s² (the unit `g` of array files, data files and the measures).
pub const STANDARD_GRAVITY: f64 = 9.80665;
