//! ISO-MME (ISO/TS 13499) tests: the exchange format of crash-test data.
//!
//! ```text
//! TEST/  or  TEST.zip
//!   TEST.mme            "Key :Value" lines (every key kept)
//!   Channel/            (any case)
//!     TEST.chn          "Number of channels :N", "Name of channel 001 :<16-char code>[ / text]"
//!     TEST.001 …        "Key :Value" header lines, then one value per line (NOVALUE = missing)
//! ```
//!
//! A test is given as its `.mme` file, its folder or a `.zip` of it. Text is UTF-8 (a byte-order
//! mark is skipped) or, when it is not valid UTF-8, Windows-1252 (a superset of ISO-8859-1 in
//! its printable range); CRLF or LF. Channels are read on demand ([`Test::read_channel`]) and
//! parsed as they are read: no channel file is held in memory, only its values. Every error names the file (`TEST.003`, or
//! `TEST.zip/Channel/TEST.003` inside an archive) and the line or the key.

use crate::error::Error;
use crate::number::{parse_fast, quote};
use gyrofree_array::ArrayGeometry;
use gyrofree_record::Kinematics;
use gyrofree_record::{LineMap, Readings};
use gyrofree_so3::Vec3;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest channel file read, bytes (a channel of 10⁷ samples at 20 bytes a line fits); a larger
/// file, or a zip entry that expands past it, is refused naming the cap. Channel files are
/// parsed as they are read: this bounds the time spent, not the memory held.
pub const MAX_CHANNEL_FILE: u64 = 256 << 20;

/// Most samples in one channel (2²⁴: 128 MB of values); a channel with more is refused naming
/// the cap and the line (a zip entry of short lines never costs more than this in memory).
pub const MAX_CHANNEL_SAMPLES: usize = 1 << 24;

/// Largest `.mme` or `.chn` file read, bytes (keys only: a few kilobytes in practice).
pub const MAX_KEYS_FILE: u64 = 16 << 20;

/// Longest line of a `.mme`, `.chn` or channel file (a `Key :Value` or a value), bytes.
pub const MAX_HEADER_LINE: usize = 64 << 10;

/// `true` when `path` names an ISO-MME test: a `.mme` or `.zip` file, or a folder holding a
/// `.mme` file.
#[must_use]
pub fn is_test(path: &Path) -> bool {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("mme" | "zip") => true,
        _ => path.is_dir(),
    }
}

/// `true` when an output path asks for an ISO-MME test (`NAME.mme` or `NAME.zip`).
#[must_use]
pub fn is_output(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mme") || e.eq_ignore_ascii_case("zip"))
}

/// The `.mme` file of a test given as a folder or as the file itself (`None` otherwise, or
/// when a folder holds no single `.mme`): what an output must not replace.
#[must_use]
pub fn mme_path(path: &Path) -> Option<PathBuf> {
    if is_mme(path) {
        return Some(path.to_owned());
    }
    let mut found = mme_files(path).ok()?;
    (found.len() == 1).then(|| found.remove(0))
}

fn is_mme(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("mme"))
}

/// The `.mme` files in folder `dir`, sorted.
fn mme_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && is_mme(p))
        .collect();
    found.sort();
    Ok(found)
}

mod channel;
mod keys;
mod read;
mod test;
#[cfg(test)]
mod tests;
mod write;

pub use keys::{Dimension, Entry, decode, find, parse_keys, unit};
pub(crate) use read::declare_classes;
pub use read::{read_data, read_series, read_test};
pub use test::{ChannelEntry, ChannelFile, Test, code_matches};
pub use write::{
    Meta, OUTPUT_CHANNELS, channel_file_names, class_letter, meta, output_files, write_test,
};

fn mme_err(path: &Path, line: usize, key: Option<&str>, message: impl Into<String>) -> Error {
    Error::Mme {
        path: path.to_owned(),
        line,
        key: key.map(str::to_owned),
        message: message.into(),
    }
}

fn format_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Io {
        path: path.to_owned(),
        kind: std::io::ErrorKind::InvalidData,
        message: message.into(),
    }
}

/// Reads at most `cap` bytes; more is refused naming the cap (a zip entry that expands past it
/// stops there, never filling memory).
fn read_capped(mut r: impl Read, path: &Path, cap: u64) -> Result<Vec<u8>, Error> {
    let mut buf = Vec::new();
    (&mut r)
        .take(cap + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(path, &e))?;
    if buf.len() as u64 > cap {
        return Err(format_err(
            path,
            format!(
                "larger than {} MB, the cap for this ISO-MME file",
                cap >> 20
            ),
        ));
    }
    Ok(buf)
}

/// Refuses a header line longer than [`MAX_HEADER_LINE`] in `bytes` (a header), naming it.
fn check_header_lines(bytes: &[u8], path: &Path) -> Result<(), Error> {
    match bytes
        .split(|&b| b == b'\n')
        .position(|line| line.len() > MAX_HEADER_LINE)
    {
        Some(i) => Err(long_line(
            path,
            i + 1,
            bytes.split(|&b| b == b'\n').nth(i).unwrap_or_default(),
        )),
        None => Ok(()),
    }
}

/// The error of a line past [`MAX_HEADER_LINE`] at `line` of `path` (the one message for every
/// ISO-MME file, read whole or as a stream), naming its key when the line (of which `start` is
/// the beginning) starts with a `Key :` of at most 80 characters.
fn long_line(path: &Path, line: usize, start: &[u8]) -> Error {
    let key = start
        .iter()
        .take(81)
        .position(|&b| b == b':')
        .and_then(|i| std::str::from_utf8(&start[..i]).ok())
        .map(str::trim)
        .filter(|k| !k.is_empty());
    mme_err(
        path,
        line,
        key,
        format!(
            "a line longer than the {} KB cap for a line of an ISO-MME file",
            MAX_HEADER_LINE >> 10
        ),
    )
}

/// A `.mme` or `.chn` file read (capped), its lines checked, decoded.
fn read_keys_text(r: impl Read, path: &Path) -> Result<String, Error> {
    let bytes = read_capped(r, path, MAX_KEYS_FILE)?;
    check_header_lines(&bytes, path)?;
    Ok(decode(&bytes))
}

fn lower(s: &str) -> String {
    s.to_ascii_lowercase()
}
