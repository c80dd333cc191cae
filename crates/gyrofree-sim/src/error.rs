/// Errors of scenario loading, validation and simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A number that must be positive (and finite).
    #[error("{field}: must be positive and finite, got {value}")]
    NotPositive {
        /// Path of the field, e.g. `loads[2].duration`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A number that must be finite and ≥ 0.
    #[error("{field}: must be finite and ≥ 0, got {value}")]
    Negative {
        /// Path of the field, e.g. `sensor_errors.noise_std`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A field with a NaN or an infinity.
    #[error("{field}: not finite")]
    NonFinite {
        /// Path of the field.
        field: String,
    },
    /// An inertia tensor that is not symmetric (to 1e-12 relative).
    #[error("body.inertia: not symmetric (‖J − Jᵀ‖ = {asymmetry:e})")]
    InertiaNotSymmetric {
        /// `‖J − Jᵀ‖_F`.
        asymmetry: f64,
    },
    /// An inertia tensor that is not positive definite.
    #[error("body.inertia: not positive definite: principal moments {moments:?}")]
    InertiaNotPositiveDefinite {
        /// Its principal moments, kg m².
        moments: [f64; 3],
    },
    /// Principal moments no rigid body can have.
    #[error(
        "body.inertia: principal moments {moments:?} violate the triangle inequality I₂ + I₃ ≥ I₁"
    )]
    InertiaTriangle {
        /// Its principal moments, kg m².
        moments: [f64; 3],
    },
    /// An inertia tensor that cannot be inverted.
    #[error("body.inertia: singular")]
    InertiaSingular,
    /// A time step that does not divide the sample interval.
    #[error(
        "time_step: {time_step} s does not divide the sample interval 1/{sample_rate} s (ratio {ratio})"
    )]
    StepDoesNotDivide {
        /// The time step, s.
        time_step: f64,
        /// The sample rate, Hz.
        sample_rate: f64,
        /// `1 / (sample_rate · time_step)`.
        ratio: f64,
    },
    /// More integration steps than the simulator takes.
    #[error("time_step: more than 10⁹ steps requested ({steps:e})")]
    TooManySteps {
        /// `duration / time_step`.
        steps: f64,
    },
    /// A scenario whose ground truth or readings would not fit in memory.
    #[error(
        "duration, sample_rate: {samples:e} samples take {:.3e} bytes (limit {limit} bytes); shorten the duration or lower the sample rate",
        bytes
    )]
    TooLarge {
        /// Output samples.
        samples: f64,
        /// Bytes they would take.
        bytes: f64,
        /// The limit.
        limit: u64,
    },
    /// A simulation that overflowed (ω = 1e300 rad/s, say).
    #[error("the simulated motion is not finite from sample {} (t = {} s) on: the scenario's values are too large to simulate", sample + 1, gyrofree_record::describe_time(*t))]
    Diverged {
        /// 0-based sample index.
        sample: usize,
        /// Its time, s.
        t: f64,
    },
    /// An initial orientation quaternion that is zero or not finite.
    #[error("initial.orientation: {source}")]
    InitialOrientation {
        /// Why it is not a rotation.
        source: gyrofree_so3::So3Error,
    },
}
