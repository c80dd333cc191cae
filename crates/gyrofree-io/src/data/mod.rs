//! The data CSV of FORMATS.md: what the sensors read, one column per channel.

use crate::Error;
use crate::atomic::Outputs;
use crate::error::require_column;
use crate::number::{parse_fast, parse_value, push_f64, scan_decimal};
use gyrofree_array::ArrayGeometry;
use gyrofree_record::{LineMap, Readings};
use std::fs::File;
use std::path::Path;

/// Reads the data CSV of FORMATS.md for `geometry`: header first, `t` strictly increasing, one
/// column per channel (other columns ignored, not parsed), values in the array's
/// `acceleration_unit`, converted to m/s², and the rate columns of its rate sensors in its
/// `rate_unit`, converted to rad/s (the readings' rates).
///
/// A file under one block (8 MiB) is read whole; a larger one in blocks of that size by a
/// reader thread, each block
/// parsed by two threads; a row of numbers is read in one pass over its bytes (other lines, and
/// numbers with more than 19 digits or exponents past ±22, by `str::parse`, with the same result).
///
/// # Errors
/// [`Error::Io`]; [`Error::Csv`] naming the line and column for a missing column, a row with too
/// few fields, an unparsable or non-finite value, or a time that does not increase.
///
/// This reads CSV only; [`crate::read_data`] (and [`crate::open_record`]) take any input form.
pub fn read_data(path: &Path, geometry: &ArrayGeometry) -> Result<Readings, Error> {
    let file = File::open(path).map_err(|e| Error::io(path, &e))?;
    let size = file.metadata().map_or(0, |m| m.len() as usize);
    read_data_sized(file, path, geometry, size)
}

/// Size of the blocks [`read_data`] reads and parses at a time.
const BLOCK: usize = 8 << 20;
/// Longest line accepted.
const MAX_LINE: usize = 256 << 20;

/// How the fields of a data row map to outputs.
struct DataLayout<'a> {
    path: &'a Path,
    header: Vec<String>,
    /// `slot[i]`: 0 = t, 1 + k = channel k, `usize::MAX` = ignored.
    slot: Vec<usize>,
    last_needed: usize,
    /// Channels read: the accelerometers', then the rate channels.
    channels: usize,
    /// SI units per file unit of each channel read.
    scales: Vec<f64>,
}

/// Rows parsed from a part of the file: times, values (SI) and the line of each row.
#[derive(Default)]
struct Parsed {
    t: Vec<f64>,
    values: Vec<f64>,
    /// The line of each row (relative to the part's own numbering until shifted).
    rows: LineMap,
}

impl Parsed {
    fn clear(&mut self) {
        self.t.clear();
        self.values.clear();
        self.rows = LineMap::default();
    }
}

fn is_skipped(line: &[u8]) -> bool {
    line.first() == Some(&b'#') || line.iter().all(u8::is_ascii_whitespace)
}

/// The position of the first line end of `bytes` at or after `from` (`bytes.len()` when there
/// is none).
fn line_end(bytes: &[u8], from: usize) -> usize {
    bytes[from..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |e| from + e)
}

fn strip_cr(line: &[u8]) -> &[u8] {
    line.strip_suffix(b"\r").unwrap_or(line)
}

impl DataLayout<'_> {
    /// Parses complete lines (`bytes` ends at a line end or the end of the file), the first being
    /// line `first_line`, appending the rows to `out` (times after `prev_t`); returns the number
    /// of lines.
    fn parse_into(
        &self,
        bytes: &[u8],
        first_line: usize,
        out: &mut Parsed,
        prev_t: f64,
    ) -> Result<usize, Error> {
        let mut row = vec![0.0; self.channels + 1];
        let mut prev_t = prev_t;
        let len = bytes.len();
        let mut pos = 0;
        let mut i = 0; // line index within the block
        while pos < len {
            let line_no = first_line + i;
            i += 1;
            // The common row (numbers the fast path reads, separated by commas) in one pass;
            // anything else (comments, blank lines, spaces, other number forms, errors) by the
            // general path below, which re-reads the line.
            let fast = if bytes[pos] == b'#' {
                None
            } else {
                self.fast_row(bytes, pos, &mut row)
            };
            if let Some(next) = fast {
                pos = next;
            } else {
                let start = pos;
                let end = line_end(bytes, pos);
                pos = end + 1;
                let line = strip_cr(&bytes[start..end]);
                if is_skipped(line) {
                    continue;
                }
                self.general_row(line, line_no, &mut row)?;
            }
            let t = row[0];
            if t <= prev_t {
                return Err(self.not_increasing(line_no, t, prev_t));
            }
            prev_t = t;
            out.rows.push(out.t.len(), line_no);
            out.t.push(t);
            out.values
                .extend(row[1..].iter().zip(&self.scales).map(|(v, k)| v * k));
        }
        Ok(i)
    }

    /// The row starting at `bytes[pos]` when every needed field is a number of the fast path
    /// ([`scan_decimal`]) followed directly by a comma or the line end: the row's values in
    /// `row` and the position after its line end; `None` for any other line.
    #[inline]
    fn fast_row(&self, bytes: &[u8], mut pos: usize, row: &mut [f64]) -> Option<usize> {
        let len = bytes.len();
        for (f, &s) in self.slot[..=self.last_needed].iter().enumerate() {
            if s == usize::MAX {
                while pos < len && bytes[pos] != b',' && bytes[pos] != b'\n' {
                    pos += 1;
                }
            } else {
                let (v, used) = scan_decimal(&bytes[pos..])?;
                row[s] = v;
                pos += used;
            }
            let last = f == self.last_needed;
            match bytes.get(pos) {
                Some(b',') if !last => pos += 1,
                Some(b',') => {
                    // Columns after the last needed one are not read.
                    return Some((line_end(bytes, pos) + 1).min(len));
                }
                Some(b'\n') if last => return Some(pos + 1),
                None if last => return Some(len),
                Some(b'\r') if last && matches!(bytes.get(pos + 1), None | Some(b'\n')) => {
                    return Some((pos + 2).min(len));
                }
                _ => return None,
            }
        }
        None
    }

    /// A data line (without its line end) by the general path: every field trimmed, numbers
    /// other than the fast path's by `str::parse`, errors naming line and column.
    fn general_row(&self, line: &[u8], line_no: usize, row: &mut [f64]) -> Result<(), Error> {
        let mut fields = 0;
        let mut f_start = 0;
        let n = line.len();
        while f_start <= n {
            let f = fields;
            let f_end = line[f_start..]
                .iter()
                .position(|&b| b == b',')
                .map_or(n, |e| f_start + e);
            fields += 1;
            if f > self.last_needed {
                break;
            }
            let s = self.slot[f];
            if s != usize::MAX {
                row[s] = self.value(line_no, f, &line[f_start..f_end])?;
            }
            f_start = f_end + 1;
        }
        if fields <= self.last_needed {
            return Err(Error::csv(
                self.path,
                line_no,
                Some(&self.header[fields]),
                format!("row has {fields} fields, the header {}", self.header.len()),
            ));
        }
        Ok(())
    }

    /// The error of a time `t` on `line` that does not increase over the previous one.
    fn not_increasing(&self, line: usize, t: f64, previous: f64) -> Error {
        Error::csv(
            self.path,
            line,
            Some("t"),
            format!("time {t} does not increase (previous {previous})"),
        )
    }

    fn value(&self, line: usize, field_index: usize, field: &[u8]) -> Result<f64, Error> {
        if let Some(v) = parse_fast(field.trim_ascii()) {
            return Ok(v);
        }
        let column = &self.header[field_index];
        let text = std::str::from_utf8(field).map_err(|_| {
            Error::csv(
                self.path,
                line,
                Some(column),
                "value is not valid UTF-8 text",
            )
        })?;
        parse_value(self.path, line, column, text)
    }
}

mod blocks;
pub use blocks::read_data_from;
use blocks::read_data_sized;
pub(crate) use blocks::{assemble, parse_rows};
mod write;
pub use write::{stage_data, write_data};
#[cfg(test)]
mod tests;
