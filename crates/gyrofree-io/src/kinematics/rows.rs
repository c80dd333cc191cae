//! The rows of a kinematics file, parsed in blocks by two threads.

use crate::Error;
use crate::number::parse_value;
use std::path::Path;

/// Rows per block of [`read_kinematics`].
pub(super) const ROW_BLOCK: usize = 8192;
/// Values per parsed row: the 15 columns, `quality`, the nine standard deviations.
pub(super) const ROW_WIDTH: usize = 25;

/// The fields of a kinematics file's rows, by column slot.
pub(super) struct RowParser<'a> {
    pub(super) path: &'a Path,
    pub(super) header: &'a [String],
    pub(super) slot: &'a [usize],
    pub(super) needed: usize,
}

impl RowParser<'_> {
    /// The rows `ranges` of `text` (line number, start, end) into `rows`, [`ROW_WIDTH`] values
    /// each, by two threads for a large block; on failure, the first bad row in file order (its
    /// index: the rows before it are parsed) and its error.
    pub(super) fn parse(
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
            let mut seen = 0;
            for (i, field) in text[start..end].split(',').enumerate() {
                if i < self.slot.len() && self.slot[i] != usize::MAX {
                    row[self.slot[i]] = parse_value(self.path, line_no, &self.header[i], field)
                        .map_err(|e| (index, e))?;
                    seen += 1;
                }
            }
            if seen < self.needed {
                return Err((
                    index,
                    Error::csv(
                        self.path,
                        line_no,
                        None,
                        format!("row has too few fields ({seen} of {} needed)", self.needed),
                    ),
                ));
            }
        }
        Ok(())
    }
}
