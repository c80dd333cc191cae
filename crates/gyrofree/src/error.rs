use std::path::{Path, PathBuf};

/// Errors of the pipeline and file formats: all are the user's input (bad files, arrays, records);
/// every variant that comes from a file names it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file that cannot be opened, read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// An invalid array file, or a geometry that cannot reconstruct.
    #[error("{}: {source}", if path.as_os_str().is_empty() { "array".into() } else { path.display().to_string() })]
    Array {
        /// The file (empty for an in-memory geometry).
        path: PathBuf,
        /// What is wrong.
        source: gyrofree_array::ArrayError,
    },
    /// An invalid scenario file.
    #[error("{}: {source}", path.display())]
    Scenario {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: gyrofree_sim::SimError,
    },
    /// A malformed CSV file.
    #[error("{}: line {line}{}: {message}", path.display(), column.as_ref().map(|c| format!(", column \"{c}\"")).unwrap_or_default())]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The column, when one is to blame.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A record the chosen method cannot process (too short, say).
    #[error("{0}")]
    Record(String),
    /// Angular-velocity or orientation input errors.
    #[error(transparent)]
    Omega(#[from] gyrofree_omega::OmegaError),
}

impl Error {
    /// The same error with its CSV line number moved by `by` (for text parsed in parts).
    pub(crate) fn shift_line(self, by: usize) -> Self {
        match self {
            Self::Csv {
                path,
                line,
                column,
                message,
            } => Self::Csv {
                path,
                line: line + by,
                column,
                message,
            },
            other => other,
        }
    }

    pub(crate) fn io(path: &Path, e: &std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            message: e.to_string(),
        }
    }

    pub(crate) fn csv(
        path: &Path,
        line: usize,
        column: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        Self::Csv {
            path: path.to_owned(),
            line,
            column: column.map(str::to_owned),
            message: message.into(),
        }
    }
}
