use std::path::{Path, PathBuf};

/// Errors of the file formats: every variant names the file, and the line and column (CSV), the
/// line and column (JSON syntax) or the field (validation) where the input is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file that cannot be opened, read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error kind.
        kind: std::io::ErrorKind,
        /// The operating system's message.
        message: String,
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
    /// A malformed ISO-MME file: the line, and the header key when one is to blame.
    #[error("{}: line {line}{}: {message}", path.display(), key.as_ref().map(|k| format!(", key \"{k}\"")).unwrap_or_default())]
    Mme {
        /// The file (`TEST.003`, or `TEST.zip/Channel/TEST.003` inside an archive).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The header key, when one is to blame.
        key: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A malformed DTS SLICEWare export's header block: the line, and the header row when one
    /// is to blame (its data rows' errors are [`Error::Csv`]).
    #[error("{}: line {line}{}: {message}", path.display(), row.as_ref().map(|r| format!(", row \"{r}\"")).unwrap_or_default())]
    Dts {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The header row (`Engineering Unit`, say), when one is to blame.
        row: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// Malformed JSON, a wrong type, a missing or an unknown field (serde's message names it).
    #[error("{}: line {line}, column {column}: {message}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// A well-formed array file whose values are invalid.
    #[error("{}: {source}", path.display())]
    Array {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: gyrofree_array::ArrayError,
    },
    /// A well-formed scenario file whose values are invalid (feature `sim`).
    #[cfg(feature = "sim")]
    #[error("{}: {source}", path.display())]
    Scenario {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: gyrofree_sim::SimError,
    },
    /// A value to be written that is not finite: nothing was written.
    #[error("{}: line {line} (t = {} s): {quantity} is not finite; nothing was written", path.display(), gyrofree_record::describe_time(*t))]
    NonFinite {
        /// The file that was to be written.
        path: PathBuf,
        /// The line the value would have been on (the header is line 1).
        line: usize,
        /// Time of the sample.
        t: f64,
        /// Which quantity.
        quantity: &'static str,
    },
    /// What cannot be exported as asked (FORMATS.md, "Export to brain models"): `path` is the
    /// output.
    #[error("{}: {message}; nothing was written", path.display())]
    Export {
        /// The output file.
        path: PathBuf,
        /// What is wrong, naming the record.
        message: String,
    },
    /// An output that names an input or another output of the same command: nothing was read
    /// or written.
    #[error("{} ({output_flag}) is the same file as the {what} {} ({other_flag}): refusing to overwrite it; nothing was read or written", output.display(), other.display())]
    SameFile {
        /// The output.
        output: PathBuf,
        /// Its flag (or option).
        output_flag: String,
        /// The input or output it names.
        other: PathBuf,
        /// Its flag (or option).
        other_flag: String,
        /// `input` or `output`.
        what: &'static str,
    },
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

    /// An I/O error of `path`.
    #[must_use]
    pub fn io(path: &Path, e: &std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            kind: e.kind(),
            message: e.to_string(),
        }
    }

    /// A CSV error at 1-based `line` of `path`, in `column` when one is to blame.
    #[must_use]
    pub fn csv(path: &Path, line: usize, column: Option<&str>, message: impl Into<String>) -> Self {
        Self::Csv {
            path: path.to_owned(),
            line,
            column: column.map(|c| {
                let q = crate::number::quote(c);
                // The quoted form without its quotes (the message adds its own).
                if q.len() >= 2 && q.starts_with('"') && q.ends_with('"') {
                    c.to_owned()
                } else {
                    q
                }
            }),
            message: message.into(),
        }
    }
}

/// The index of column `name` in a CSV header: `None` when absent, an error naming the column
/// when the header names it twice (the header is on `line` of `path`).
pub(crate) fn find_column(
    header: &[String],
    name: &str,
    path: &Path,
    line: usize,
) -> Result<Option<usize>, Error> {
    let mut at = header
        .iter()
        .enumerate()
        .filter(|(_, h)| *h == name)
        .map(|(i, _)| i);
    let first = at.next();
    if let (Some(i), Some(j)) = (first, at.next()) {
        return Err(Error::csv(
            path,
            line,
            Some(name),
            format!(
                "the header names this column twice (fields {} and {})",
                i + 1,
                j + 1
            ),
        ));
    }
    Ok(first)
}

/// [`find_column`] for a column that must be there.
pub(crate) fn require_column(
    header: &[String],
    name: &str,
    path: &Path,
    line: usize,
) -> Result<usize, Error> {
    find_column(header, name, path, line)?
        .ok_or_else(|| Error::csv(path, line, Some(name), "missing column in the header"))
}
