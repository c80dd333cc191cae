/// Errors of scenario loading, validation and simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// Malformed JSON, a wrong type, an unknown field or enum value (serde's message names it).
    #[error("line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// A field with an invalid value.
    #[error("{field}: {message}")]
    Field {
        /// Path of the field, e.g. `body.inertia`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl SimError {
    pub(crate) fn field(field: &str, message: impl Into<String>) -> Self {
        Self::Field {
            field: field.into(),
            message: message.into(),
        }
    }
}
