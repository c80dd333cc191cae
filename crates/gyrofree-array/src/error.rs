/// Errors of array loading, validation and reconstruction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ArrayError {
    /// An `anatomical_from_body` that is not a rotation (within 1e-6).
    #[error("anatomical_from_body: {source}")]
    AnatomicalFrame {
        /// Why it is not a rotation.
        source: gyrofree_so3::So3Error,
    },
    /// An array file with no sensor.
    #[error("sensors: no sensors")]
    NoSensors,
    /// A sensor with an empty name.
    #[error("sensors[{sensor}].name: empty name")]
    EmptyName {
        /// 0-based sensor index.
        sensor: usize,
    },
    /// A rate sensor with an empty name.
    #[error("rate_sensors[{sensor}].name: empty name")]
    EmptyRateName {
        /// 0-based rate sensor index.
        sensor: usize,
    },
    /// A sensor with no axis or more than three.
    #[error("{sensor}.axes: needs 1 to 3 axes, found {found}")]
    AxisCount {
        /// The sensor, as `sensors[i] ("name")`.
        sensor: String,
        /// Axes found.
        found: usize,
    },
    /// `columns` or `axis_positions` whose length differs from the number of axes.
    #[error("{sensor}.{what}: {found} {} for {axes} axes", if *what == "columns" { "columns" } else { "positions" })]
    CountMismatch {
        /// The sensor, as `sensors[i] ("name")`.
        sensor: String,
        /// `columns`, `axis_positions`, `gain`, `offset` or `bias_sd`.
        what: &'static str,
        /// Entries found.
        found: usize,
        /// Axes of the sensor.
        axes: usize,
    },
    /// A column name that is empty or `t`.
    #[error("{sensor}.columns[{axis}]: invalid column name {name:?}")]
    InvalidColumn {
        /// The sensor, as `sensors[i] ("name")`.
        sensor: String,
        /// 0-based axis index.
        axis: usize,
        /// The name.
        name: String,
    },
    /// NaN or an infinity in a numeric field.
    #[error("{field}: value is not finite")]
    NonFinite {
        /// Path of the field.
        field: String,
    },
    /// A finite value outside what the field allows (a gain of 0 or below).
    #[error("{field} = {value}: {rule}")]
    OutOfRange {
        /// Path of the field.
        field: String,
        /// The value.
        value: f64,
        /// What the field must be.
        rule: &'static str,
    },
    /// A sensing axis whose length is not 1 within 1e-6.
    #[error("sensor \"{sensor}\": axes[{axis}] has length {norm} (must be 1 within 1e-6)")]
    NonUnitAxis {
        /// Sensor name.
        sensor: String,
        /// Axis index within the sensor.
        axis: usize,
        /// Its length.
        norm: f64,
    },
    /// Two sensors with the same name.
    #[error("duplicate sensor name \"{name}\"")]
    DuplicateSensor {
        /// The repeated name.
        name: String,
    },
    /// Two channels reading the same data column.
    #[error("duplicate data column \"{column}\"")]
    DuplicateColumn {
        /// The repeated column.
        column: String,
    },
    /// Fewer than the 12 channels needed to determine P (9) and q (3).
    #[error(
        "{channels} channels: at least 12 are needed to determine P and q; observable: {observable}"
    )]
    TooFewChannels {
        /// Channels in the array.
        channels: usize,
        /// Which parts the channels do determine.
        observable: crate::Observability,
    },
    /// The geometry cannot determine all of P and q.
    #[error(
        "array cannot determine P and q: design matrix rank {rank} of 12, singular values {singular_values:?}, condition number {condition:e}; sensor positions spread {position_spread:?} m (coplanar or collinear sensors give zeros); observable: {observable}"
    )]
    Unobservable {
        /// Numerical rank of the 12-column design matrix.
        rank: usize,
        /// Its singular values, descending.
        singular_values: Vec<f64>,
        /// σ_max / σ_min.
        condition: f64,
        /// Singular values of the centred position matrix (m).
        position_spread: [f64; 3],
        /// Which parts are observable.
        observable: crate::Observability,
    },
    /// A geometry that determines P and q only with a noise gain too large to use.
    #[error(
        "array too ill-conditioned to reconstruct: condition number {condition:.3e} of the scaled design matrix (limit {limit:e}), singular values {singular_values:?}; sensor positions spread {position_spread:?} m (nearly coplanar or collinear sensors)"
    )]
    IllConditioned {
        /// σ_max / σ_min of the scaled, centred design matrix.
        condition: f64,
        /// The limit, [`crate::CONDITION_LIMIT`].
        limit: f64,
        /// Its singular values, descending.
        singular_values: Vec<f64>,
        /// Singular values of the centred position matrix (m).
        position_spread: [f64; 3],
    },
    /// Sensors so close together that P cannot be resolved.
    #[error(
        "sensor positions spread only {spread:e} m (at least {min:e} m is needed to resolve the rotation from the readings)"
    )]
    BaselineTooSmall {
        /// Largest singular value of the centred positions, m.
        spread: f64,
        /// The minimum, [`crate::MIN_BASELINE`].
        min: f64,
    },
    /// Four sensor positions with (near) zero volume `V = ΔX¹·(ΔX²×ΔX³)`.
    #[error("coplanar sensors: volume {volume:e} m³ (tolerance {tolerance:e})")]
    CoplanarSensors {
        /// The volume found.
        volume: f64,
        /// The tolerance applied.
        tolerance: f64,
    },
    /// A buffer of the wrong length was passed to a batch routine.
    #[error("buffer length {found} does not match {expected}")]
    BufferLength {
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
}
