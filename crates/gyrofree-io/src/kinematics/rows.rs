//! The rows of a kinematics file, parsed in blocks by two threads.

use crate::Error;
use crate::number::{parse_value_std, scan_decimal};
use std::path::Path;

/// Rows per block of [`read_kinematics`].
const ROW_BLOCK: usize = 8192;
/// Values per parsed row: the 15 columns, `quality`, the nine standard deviations.
const ROW_WIDTH: usize = 25;

/// The fields of a kinematics file's rows, by column slot.
pub(super) struct RowParser<'a> {
    pub(super) path: &'a Path,
    pub(super) header: &'a [String],
    pub(super) slot: &'a [usize],
    pub(super) needed: usize,
}

impl RowParser<'_> {
    /// Every remaining row of `lines`, in blocks of [`ROW_BLOCK`] whose fields two threads parse
    /// (the parsing is most of a read: 17-digit fields take the standard library's parser),
    /// its time (slot 0) checked to increase, handed to `take` in file order with its line
    /// number; a bad row is reported after `take` saw the rows before it, as a reader line by
    /// line would report them.
    pub(super) fn read<R: std::io::BufRead>(
        &self,
        lines: &mut super::CsvLines<R>,
        mut take: impl FnMut(usize, &[f64]),
    ) -> Result<(), Error> {
        let mut prev_t = f64::NEG_INFINITY;
        let mut text = String::new();
        let mut ranges: Vec<(usize, usize, usize)> = Vec::with_capacity(ROW_BLOCK);
        let mut rows = Vec::new();
        let mut more = true;
        while more {
            text.clear();
            ranges.clear();
            while ranges.len() < ROW_BLOCK {
                match lines.next_line()? {
                    Some((line_no, l)) => {
                        let start = text.len();
                        text.push_str(l);
                        ranges.push((line_no, start, text.len()));
                    }
                    None => {
                        more = false;
                        break;
                    }
                }
            }
            let (good, failure) = match self.parse(&text, &ranges, &mut rows) {
                Ok(()) => (ranges.len(), None),
                Err((i, e)) => (i, Some(e)),
            };
            for (row, &(line_no, _, _)) in rows.chunks_exact(ROW_WIDTH).zip(&ranges).take(good) {
                if row[0] <= prev_t {
                    return Err(Error::csv(
                        self.path,
                        line_no,
                        Some("t"),
                        format!("time {} does not increase (previous {prev_t})", row[0]),
                    ));
                }
                prev_t = row[0];
                take(line_no, row);
            }
            if let Some(e) = failure {
                return Err(e);
            }
        }
        Ok(())
    }

    /// The rows `ranges` of `text` (line number, start, end) into `rows`, [`ROW_WIDTH`] values
    /// each, by two threads for a large block; on failure, the first bad row in file order (its
    /// index: the rows before it are parsed) and its error.
    fn parse(
        &self,
        text: &str,
        ranges: &[(usize, usize, usize)],
        rows: &mut Vec<f64>,
    ) -> Result<(), (usize, Error)> {
        rows.clear();
        rows.resize(ranges.len() * ROW_WIDTH, 0.0);
        if ranges.len() < 1024 {
            return self.parse_into(text, ranges, rows);
        }
        let half = ranges.len() / 2;
        let (first, second) = rows.split_at_mut(half * ROW_WIDTH);
        let (a, b) = std::thread::scope(|s| {
            let other = s.spawn(|| self.parse_into(text, &ranges[half..], second));
            let mine = self.parse_into(text, &ranges[..half], first);
            (mine, other.join())
        });
        a?;
        match b {
            Ok(r) => r.map_err(|(i, e)| (half + i, e)),
            Err(_) => self
                .parse_into(text, &ranges[half..], second)
                .map_err(|(i, e)| (half + i, e)),
        }
    }

    fn parse_into(
        &self,
        text: &str,
        ranges: &[(usize, usize, usize)],
        rows: &mut [f64],
    ) -> Result<(), (usize, Error)> {
        for (index, (&(line_no, start, end), row)) in ranges
            .iter()
            .zip(rows.chunks_exact_mut(ROW_WIDTH))
            .enumerate()
        {
            let line = &text[start..end];
            let bytes = line.as_bytes();
            let mut seen = 0;
            let mut fields = 0;
            let mut pos = 0;
            // Field by field: a needed one by the exact fast path where it is a plain decimal
            // followed by the comma or the line's end (no search for the comma, no trimming),
            // any other by the standard parser on the field up to the next comma.
            loop {
                let i = fields;
                fields += 1;
                let slot = self.slot.get(i).copied().unwrap_or(usize::MAX);
                let fast = (slot != usize::MAX)
                    .then(|| scan_decimal(&bytes[pos..]))
                    .flatten()
                    .filter(|&(_, used)| matches!(bytes.get(pos + used), None | Some(b',')));
                let field_end = match fast {
                    Some((_, used)) => pos + used,
                    None => bytes[pos..]
                        .iter()
                        .position(|&b| b == b',')
                        .map_or(bytes.len(), |k| pos + k),
                };
                if slot != usize::MAX {
                    let field = &line[pos..field_end];
                    row[slot] = match fast {
                        Some((v, _)) => v,
                        // The fast path gave up on this field: spaces, a 17-digit significand,
                        // another form or no number (the standard parser says which).
                        None => parse_value_std(self.path, line_no, &self.header[i], field)
                            .map_err(|e| (index, e))?,
                    };
                    seen += 1;
                }
                if field_end >= bytes.len() {
                    break;
                }
                pos = field_end + 1;
            }
            if seen < self.needed {
                // The first needed column the row does not reach.
                let missing = (fields..self.slot.len()).find(|&i| self.slot[i] != usize::MAX);
                return Err((
                    index,
                    Error::csv(
                        self.path,
                        line_no,
                        missing.map(|i| self.header[i].as_str()),
                        format!("row has {fields} fields, the header {}", self.header.len()),
                    ),
                ));
            }
        }
        Ok(())
    }
}
