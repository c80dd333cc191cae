use crate::Method;
use std::path::{Path, PathBuf};

/// `"<file>: "` when the record came from a file, else nothing.
fn at(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

/// Errors of the pipeline: all are the user's input (arrays, records). Each carries the file the
/// record came from (`path`, `None` for a record made in memory) and the numbers a user needs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A design problem (`gyrofree design`) that has no answer: what is wrong with it.
    #[error("{0}")]
    Design(String),
    /// A geometry that cannot reconstruct P and q.
    #[error("{}{source}", at(path))]
    Array {
        /// The array file, when the geometry came from one.
        path: Option<PathBuf>,
        /// What is wrong.
        source: gyrofree_array::ArrayError,
    },
    /// An array whose accelerometers do not determine α and whose rate sensors do not observe all
    /// of ω (or whose accelerometers do not even determine the specific force at one point).
    #[error("{}{message}", at(path))]
    Unobservable {
        /// The array file, when the geometry came from one.
        path: Option<PathBuf>,
        /// What is missing, in the user's terms.
        message: String,
    },
    /// A sample whose unclipped accelerometer channels no longer determine the specific force.
    #[error(
        "{}{where_} (t = {t} s): with the clipped accelerometer channels left out, the others do not determine the specific force at one point",
        at(path)
    )]
    ClippedAccelerometers {
        /// The data file.
        path: Option<PathBuf>,
        /// The sample's line (or index).
        where_: String,
        /// Its time, s.
        t: f64,
    },
    /// Readings whose rate-channel count differs from the array's.
    #[error(
        "{}the readings have {found} angular-rate channels per sample, the array {expected}",
        at(path)
    )]
    RateChannelCount {
        /// The data file.
        path: Option<PathBuf>,
        /// Rate channels of the array.
        expected: usize,
        /// Rate channels of the readings.
        found: usize,
    },
    /// Readings whose channel count differs from the array's.
    #[error(
        "{}the readings have {found} channels per sample, the array {expected}",
        at(path)
    )]
    ChannelCount {
        /// The data file.
        path: Option<PathBuf>,
        /// Channels of the array.
        expected: usize,
        /// Channels of the readings.
        found: usize,
    },
    /// Readings whose value count is not samples × channels.
    #[error(
        "{}{values} values do not make {samples} samples of {channels} channels",
        at(path)
    )]
    Layout {
        /// The data file.
        path: Option<PathBuf>,
        /// Values found.
        values: usize,
        /// Samples (times) found.
        samples: usize,
        /// Channels per sample.
        channels: usize,
    },
    /// A record whose columns differ in length (a record made in memory).
    #[error(
        "{}the record's {column} has {found} entries for {samples} samples",
        at(path)
    )]
    ColumnLength {
        /// The record's file.
        path: Option<PathBuf>,
        /// Which column.
        column: &'static str,
        /// Entries found.
        found: usize,
        /// Samples (times).
        samples: usize,
    },
    /// A record with no sample.
    #[error("{}the record has no samples", at(path))]
    EmptyRecord {
        /// The data file.
        path: Option<PathBuf>,
    },
    /// A record too short for the method.
    #[error(
        "{}the record has {found} sample(s); the {method} method needs at least {needed}",
        at(path)
    )]
    TooFewSamples {
        /// The data file.
        path: Option<PathBuf>,
        /// The method asked for.
        method: Method,
        /// Samples needed.
        needed: usize,
        /// Samples found.
        found: usize,
    },
    /// A method that needs all of sym P, asked of an array that observes only part of it.
    #[error(
        "{}the {method} method needs all of sym P, and this array observes only {observable}; use the fused (default) or integrate method",
        at(path)
    )]
    PartialArray {
        /// The array file.
        path: Option<PathBuf>,
        /// The method asked for.
        method: Method,
        /// What the array observes.
        observable: gyrofree_array::Observability,
    },
    /// A record the angular-velocity or orientation routines reject (times, non-finite values).
    #[error("{}{source}", at(path))]
    Omega {
        /// The data file.
        path: Option<PathBuf>,
        /// What is wrong.
        source: gyrofree_omega::OmegaError,
    },
    /// A record the filters or the measures reject.
    #[error("{}{source}", at(path))]
    Metrics {
        /// The file of the record.
        path: Option<PathBuf>,
        /// What is wrong.
        source: gyrofree_metrics::MetricsError,
    },
    /// A value that overflows: not finite, or beyond [`crate::VALUE_LIMIT`] (no motion comes
    /// near it, and squares of larger values overflow).
    #[error(
        "{}{where_} (t = {} s): {quantity} overflows (not finite, or beyond {:e}): the readings are too large to reconstruct; nothing was written",
        at(path),
        gyrofree_record::describe_time(*t),
        crate::VALUE_LIMIT
    )]
    NonFinite {
        /// The data file.
        path: Option<PathBuf>,
        /// `line N` of the data file, or `sample N` (1-based) of a record made in memory.
        where_: String,
        /// Time of the sample, s.
        t: f64,
        /// Which quantity.
        quantity: &'static str,
    },
    /// Gravity removal needs the body at rest over the first [`crate::REST_WINDOW`] seconds.
    #[error(
        "{}gravity removal needs the body at rest over the first {} ms (specific force ≈ 1 g, steady); found |f| = {specific_force:.3} m/s², its 1 ms means departing from it by up to {spread:.3} m/s²",
        at(path), window * 1e3
    )]
    NotAtRest {
        /// The data file.
        path: Option<PathBuf>,
        /// The rest window, s.
        window: f64,
        /// Mean specific force over the window, m/s².
        specific_force: f64,
        /// Largest deviation of a 1 ms mean ([`crate::REST_BLOCK`]) from it, m/s².
        spread: f64,
    },
    /// Two records compared that differ in length.
    #[error("{}the estimate has {estimate} samples, the truth {truth}{}", at(estimate_path), truth_path.as_ref().map(|p| format!(" ({})", p.display())).unwrap_or_default())]
    CompareLength {
        /// The estimate's file.
        estimate_path: Option<PathBuf>,
        /// The truth's file.
        truth_path: Option<PathBuf>,
        /// Samples of the estimate.
        estimate: usize,
        /// Samples of the truth.
        truth: usize,
    },
    /// Two records compared whose sample times differ.
    #[error("{}{where_}: time {estimate} in the estimate, {truth} in the truth{}", at(estimate_path), truth_path.as_ref().map(|p| format!(" ({})", p.display())).unwrap_or_default())]
    CompareTime {
        /// The estimate's file.
        estimate_path: Option<PathBuf>,
        /// The truth's file.
        truth_path: Option<PathBuf>,
        /// `line N` of the estimate's file, or `sample N` (1-based) of a record made in memory.
        where_: String,
        /// Time in the estimate, s.
        estimate: f64,
        /// Time in the truth, s.
        truth: f64,
    },
    /// Nothing to compare.
    #[error("{}no samples to compare", at(path))]
    CompareEmpty {
        /// The estimate's file.
        path: Option<PathBuf>,
    },
    /// Records that cannot give a calibration (none, too few rest poses, a record of the wrong
    /// width).
    #[error("{}{message}", at(path))]
    Calibration {
        /// The record's file, when one record is at fault.
        path: Option<PathBuf>,
        /// What is wrong.
        message: String,
    },
    /// An invalid scenario (simulation support).
    #[cfg(feature = "sim")]
    #[error("{}{source}", at(path))]
    Scenario {
        /// The scenario file, when there is one.
        path: Option<PathBuf>,
        /// What is wrong.
        source: gyrofree_sim::SimError,
    },
}

impl Error {
    /// The same error naming `path` as the file it concerns, unless it already names one.
    #[must_use]
    pub fn in_file(mut self, file: Option<&Path>) -> Self {
        let Some(file) = file else { return self };
        let slot = match &mut self {
            Self::Array { path, .. }
            | Self::Unobservable { path, .. }
            | Self::ClippedAccelerometers { path, .. }
            | Self::RateChannelCount { path, .. }
            | Self::ChannelCount { path, .. }
            | Self::Layout { path, .. }
            | Self::EmptyRecord { path }
            | Self::ColumnLength { path, .. }
            | Self::TooFewSamples { path, .. }
            | Self::PartialArray { path, .. }
            | Self::Omega { path, .. }
            | Self::Metrics { path, .. }
            | Self::NotAtRest { path, .. }
            | Self::NonFinite { path, .. }
            | Self::CompareEmpty { path }
            | Self::Calibration { path, .. } => path,
            Self::CompareLength { estimate_path, .. } | Self::CompareTime { estimate_path, .. } => {
                estimate_path
            }
            #[cfg(feature = "sim")]
            Self::Scenario { path, .. } => path,
            Self::Design(_) => return self,
        };
        if slot.is_none() {
            *slot = Some(file.to_owned());
        }
        self
    }

    pub(crate) fn array(source: gyrofree_array::ArrayError) -> Self {
        Self::Array { path: None, source }
    }
}

impl From<gyrofree_omega::OmegaError> for Error {
    fn from(source: gyrofree_omega::OmegaError) -> Self {
        Self::Omega { path: None, source }
    }
}

impl From<gyrofree_metrics::MetricsError> for Error {
    fn from(source: gyrofree_metrics::MetricsError) -> Self {
        Self::Metrics { path: None, source }
    }
}
