//! The JSON inputs of FORMATS.md: the array file and the scenario file.
//!
//! Each file is read up to a size cap (a JSON document is small; an endless or huge file is
//! refused instead of filling memory), parsed by serde into the crate's spec types, then
//! validated by the owning crate; every error names the file.

use crate::Error;
use gyrofree_array::{ArrayGeometry, ArraySpec};
#[cfg(feature = "sim")]
use gyrofree_sim::Scenario;
use std::io::Read;
use std::path::Path;

/// The largest JSON file read, bytes.
pub const MAX_JSON_BYTES: u64 = 256 << 20;

/// Reads a whole text file of at most `cap` bytes.
pub(crate) fn read_text_capped(path: &Path, cap: u64) -> Result<String, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
    let mut text = String::new();
    let n = file
        .take(cap + 1)
        .read_to_string(&mut text)
        .map_err(|e| Error::io(path, &e))?;
    if n as u64 > cap {
        return Err(Error::io(
            path,
            &std::io::Error::new(
                std::io::ErrorKind::FileTooLarge,
                format!("file larger than {} MB", cap >> 20),
            ),
        ));
    }
    Ok(text)
}

fn json_error(path: &Path, e: &serde_json::Error) -> Error {
    // serde's message without its own " at line L column C" (the error has them), and with any
    // long token from the file (a field name, a string value) shortened, so 50 MB are not echoed.
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let text = text.strip_suffix(&suffix).unwrap_or(&text);
    let message = crate::number::shorten_tokens(text);
    Error::Json {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message,
    }
}

/// Parses and validates the text of an array file; `path` names it in errors.
///
/// # Errors
/// [`Error::Json`] for malformed JSON or unknown fields, [`Error::Array`] for invalid values.
pub fn array_from_str(text: &str, path: &Path) -> Result<ArrayGeometry, Error> {
    let spec: ArraySpec = serde_json::from_str(text).map_err(|e| json_error(path, &e))?;
    ArrayGeometry::from_spec(&spec).map_err(|source| Error::Array {
        path: path.to_owned(),
        source,
    })
}

/// Parses and validates the text of a scenario file (feature `sim`); `path` names it in errors.
///
/// # Errors
/// [`Error::Json`] for malformed JSON or unknown fields, [`Error::Scenario`] for invalid values.
#[cfg(feature = "sim")]
pub fn scenario_from_str(text: &str, path: &Path) -> Result<Scenario, Error> {
    let scenario: Scenario = serde_json::from_str(text).map_err(|e| json_error(path, &e))?;
    scenario.validate().map_err(|source| Error::Scenario {
        path: path.to_owned(),
        source,
    })?;
    Ok(scenario)
}

/// Reads and validates an array file.
///
/// # Errors
/// [`Error::Io`], [`Error::Json`] or [`Error::Array`] naming the file (and line/column or field).
pub fn read_array(path: &Path) -> Result<ArrayGeometry, Error> {
    array_from_str(&read_text_capped(path, MAX_JSON_BYTES)?, path)
}

/// Reads and validates a scenario file (feature `sim`).
///
/// # Errors
/// [`Error::Io`], [`Error::Json`] or [`Error::Scenario`] naming the file (and line/column or field).
#[cfg(feature = "sim")]
pub fn read_scenario(path: &Path) -> Result<Scenario, Error> {
    scenario_from_str(&read_text_capped(path, MAX_JSON_BYTES)?, path)
}

/// The text of an array file for `geometry` (pretty JSON, a final newline), as
/// [`read_array`] reads it back.
#[must_use]
pub fn array_to_string(geometry: &ArrayGeometry) -> String {
    let mut text = serde_json::to_string_pretty(&geometry.to_spec())
        .unwrap_or_else(|e| unreachable!("an array spec always serialises: {e}"));
    text.push('\n');
    text
}

/// Writes `geometry` as an array file at `path`, atomically; refuses a geometry the readers
/// would refuse (it is validated again from the text that would be written).
///
/// # Errors
/// [`Error::Array`] naming `path` when the text does not read back as a valid array (nothing is
/// written); [`Error::Io`] naming the file.
pub fn write_array(path: &Path, geometry: &ArrayGeometry) -> Result<(), Error> {
    let text = array_to_string(geometry);
    array_from_str(&text, path)?;
    crate::write_text(path, &text)
}
