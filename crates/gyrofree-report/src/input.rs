//! What a report is given: the records, their measures and how they were obtained, and the
//! errors of rendering it.

use gyrofree::Kinematics;
use gyrofree::metrics::Measures;

/// Errors of rendering a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A record with fewer than 2 samples or times that differ from the primary record's.
    #[error("{0}")]
    Record(String),
    /// The plotting library failed (a bug, or a PNG that cannot be written).
    #[error("plot {plot}: {message}")]
    Plot {
        /// Which plot.
        plot: String,
        /// What failed.
        message: String,
    },
}

/// One record shown in the report.
#[derive(Debug, Clone, Copy)]
pub struct Trace<'a> {
    /// Its name in legends and tables (a file name, a method).
    pub label: &'a str,
    /// The record.
    pub kin: &'a Kinematics,
}

/// What a report shows.
#[derive(Debug, Clone)]
pub struct ReportInput<'a> {
    /// The page title.
    pub title: String,
    /// The primary record (its measures are tabulated, its HIC15 window shaded).
    pub primary: Trace<'a>,
    /// How the primary record was obtained, when known (a method name).
    pub method: Option<String>,
    /// The array the primary record was read with, or whose anatomical frame its measures are
    /// in, in words (its file, its sensors), when known.
    pub array: Option<String>,
    /// The primary record's measures (as `metrics --json`).
    pub measures: &'a Measures,
    /// The ground truth, when there is one: every other record's errors are against it.
    pub truth: Option<Trace<'a>>,
    /// Other records overlaid (compared with the truth if there is one, else with the primary).
    pub others: Vec<Trace<'a>>,
    /// The primary record's measures with their uncertainty — bias-corrected values and one
    /// standard deviation each, as `batch --uncertainty` reports them — when they were drawn
    /// where the record was reconstructed (a kinematics file alone cannot give them: its `_sd`
    /// columns do not say how the errors are correlated in time). Shown in a table of their own.
    pub measure_sd: Option<(&'a Measures, &'a gyrofree::MeasureUncertainty)>,
    /// `gyrofree check`'s judgement of the readings the primary record was reconstructed from,
    /// when they were at hand: shown as its table.
    pub check: Option<&'a gyrofree::CheckReport>,
}
