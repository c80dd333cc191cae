//! The data CSV of FORMATS.md: what the sensors read, one column per channel.

use crate::Error;
use crate::atomic::Outputs;
use crate::error::require_column;
use crate::number::{parse_fast, parse_value, push_f64, scan_decimal};
use gyrofree_array::{ArrayGeometry, LineMap, Readings};
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// Reads the data CSV of FORMATS.md for `geometry`: header first, `t` strictly increasing, one
/// column per channel (other columns ignored, not parsed), values in the array's
/// `acceleration_unit`, converted to m/s².
///
/// The file is read in blocks of a few megabytes (never whole) by a reader thread, each block
/// parsed by two threads; a row of numbers is read in one pass over its bytes (other lines, and
/// numbers with more than 19 digits or exponents past ±22, by `str::parse`, with the same result).
///
/// # Errors
/// [`Error::Io`]; [`Error::Csv`] naming the line and column for a missing column, a row with too
/// few fields, an unparsable or non-finite value, or a time that does not increase.
pub fn read_data(path: &Path, geometry: &ArrayGeometry) -> Result<Readings, Error> {
    if crate::isomme::is_test(path) {
        return crate::isomme::read_data(path, geometry);
    }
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
    channels: usize,
    scale: f64,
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
            out.values.extend(row[1..].iter().map(|v| v * self.scale));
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

/// [`read_data`] from any reader (`path` is used in messages only).
///
/// # Errors
/// As [`read_data`].
pub fn read_data_from<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
) -> Result<Readings, Error> {
    read_data_sized(reader, path, geometry, 0)
}

/// [`read_data_from`] with the total size in bytes when known (0 if not), to reserve the output once.
fn read_data_sized<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
) -> Result<Readings, Error> {
    read_data_blocks(reader, path, geometry, size, BLOCK, PARALLEL_BLOCK)
}

/// The block reader behind [`read_data`], with the block size and the smallest block parsed by
/// two threads as parameters (tests use tiny blocks to exercise every boundary).
///
/// A reader thread reads the file ahead in blocks (straight into reused buffers); each block's
/// complete lines are parsed by two threads taking pieces of it in turn ([`Rows::parse`]), and
/// the incomplete last line is carried to the next block.
fn read_data_blocks<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
    block_size: usize,
    parallel_from: usize,
) -> Result<Readings, Error> {
    // Small files (a season's impact records are ~100 KB) get small buffers: no megabytes
    // zero-filled per record.
    let block_size = if size > 0 {
        block_size.min(size + 1).max(4096.min(block_size))
    } else {
        block_size
    };
    std::thread::scope(|s| {
        let blocks = Blocks::spawn(s, reader, block_size);
        parse_blocks(blocks, path, geometry, size, parallel_from)
    })
}

/// Blocks of the file, read ahead by a thread; buffers are returned to it for reuse.
struct Blocks {
    rx: std::sync::mpsc::Receiver<std::io::Result<Vec<u8>>>,
    back: std::sync::mpsc::Sender<Vec<u8>>,
}

impl Blocks {
    fn spawn<'s, R: std::io::Read + Send + 's>(
        s: &'s std::thread::Scope<'s, '_>,
        mut reader: R,
        block_size: usize,
    ) -> Self {
        let (tx, rx) = std::sync::mpsc::sync_channel(2);
        let (back, returned) = std::sync::mpsc::channel::<Vec<u8>>();
        s.spawn(move || {
            loop {
                let mut v = returned.try_recv().unwrap_or_default();
                // A reused buffer is zero-filled only past what it held before.
                v.resize(block_size, 0);
                let mut n = 0;
                let result = loop {
                    if n == v.len() {
                        break Ok(());
                    }
                    match reader.read(&mut v[n..]) {
                        Ok(0) => break Ok(()),
                        Ok(k) => n += k,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(e) => break Err(e),
                    }
                };
                v.truncate(n);
                let last = n < block_size || result.is_err();
                let sent = match result {
                    Ok(()) if n > 0 => tx.send(Ok(v)),
                    Ok(()) => Ok(()),
                    Err(e) => tx.send(Err(e)),
                };
                if last || sent.is_err() {
                    break;
                }
            }
        });
        Self { rx, back }
    }

    /// The next block (`None` at the end of the file).
    fn next(&self) -> Option<std::io::Result<Vec<u8>>> {
        self.rx.recv().ok()
    }

    fn give_back(&self, v: Vec<u8>) {
        let _ = self.back.send(v);
    }
}

/// Blocks smaller than this are parsed by one thread.
const PARALLEL_BLOCK: usize = 1 << 20;

/// The parsing state across blocks: the rows so far, the next line's number, and each parsing
/// thread's buffers for the piece it parses (reused from piece to piece).
struct Rows<'a> {
    layout: DataLayout<'a>,
    out: Parsed,
    next_line: usize,
    pieces: [Parsed; 2],
    /// Blocks from this size on are parsed by two threads.
    parallel_from: usize,
}

/// The smallest piece of a block a parsing thread takes at a time.
const MIN_PIECE: usize = 64 << 10;
/// Pieces a block is cut into (at most).
const PIECES: usize = 16;

impl Rows<'_> {
    /// Parses complete lines (`bytes` ends at a line end or the end of the file).
    ///
    /// A large block is cut into pieces at line ends; two threads take the pieces in order as
    /// they are free, parse each into their own buffers (line numbers relative to the piece) and
    /// take turns appending them to the rows, in order, shifting the line numbers by the lines
    /// before. While one appends, the other parses: no thread waits for a half that happened to
    /// be slower, and the first error in the file is the one reported.
    fn parse(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if bytes.len() < self.parallel_from {
            let prev = self.out.t.last().copied().unwrap_or(f64::NEG_INFINITY);
            self.next_line += self
                .layout
                .parse_into(bytes, self.next_line, &mut self.out, prev)?;
            return Ok(());
        }
        let target = (bytes.len() / PIECES).max(MIN_PIECE.min(self.parallel_from));
        let mut cuts = vec![0];
        let mut at = 0;
        while at < bytes.len() {
            let from = (at + target).min(bytes.len());
            at = (line_end(bytes, from) + 1).min(bytes.len());
            cuts.push(at);
        }
        let Self {
            layout,
            out,
            next_line,
            pieces: [first, second],
            ..
        } = self;
        // The rows so far and the next line's number, which the pieces are shifted by.
        let mut appended = (out, *next_line);
        let result = crate::ordered::in_order(
            cuts.len() - 1,
            &mut appended,
            [first, second],
            |i, local: &mut Parsed| {
                local.clear();
                layout.parse_into(&bytes[cuts[i]..cuts[i + 1]], 0, local, f64::NEG_INFINITY)
            },
            |(out, next_line), parsed, local| {
                let offset = *next_line;
                let lines = parsed.map_err(|e| e.shift_line(offset))?;
                if let (Some(&first), Some(&last)) = (local.t.first(), out.t.last())
                    && first <= last
                {
                    let line = local.rows.line(0).map_or(offset, |l| l + offset);
                    return Err(layout.not_increasing(line, first, last));
                }
                let samples = out.t.len();
                out.rows.extend_shifted(&local.rows, samples, offset);
                out.t.extend_from_slice(&local.t);
                out.values.extend_from_slice(&local.values);
                *next_line += lines;
                Ok(())
            },
        );
        *next_line = appended.1;
        result
    }
}

fn parse_blocks(
    blocks: Blocks,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
    parallel_from: usize,
) -> Result<Readings, Error> {
    let io = |e: std::io::Error| Error::io(path, &e);
    // Header: the first non-comment, non-blank line (whole lines gathered until there is one).
    let mut head: Vec<u8> = Vec::new();
    let mut line_no = 0usize;
    let mut pos = 0;
    let mut eof = false;
    let header: Vec<String>;
    let header_line;
    loop {
        let Some(nl) = head[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|i| pos + i)
            .or(if eof && pos < head.len() {
                Some(head.len())
            } else {
                None
            })
        else {
            if eof {
                return Err(Error::csv(
                    path,
                    line_no.max(1),
                    None,
                    "empty file: no header line",
                ));
            }
            if head.len() - pos > MAX_LINE {
                return Err(Error::csv(
                    path,
                    line_no + 1,
                    None,
                    "header line longer than 256 MB",
                ));
            }
            match blocks.next() {
                Some(block) => {
                    let block = block.map_err(io)?;
                    if head.is_empty() {
                        head = block;
                    } else {
                        head.extend_from_slice(&block);
                        blocks.give_back(block);
                    }
                }
                None => eof = true,
            }
            continue;
        };
        line_no += 1;
        let mut line = strip_cr(&head[pos..nl]);
        if line_no == 1 {
            // A UTF-8 byte-order mark (Excel writes one) is not part of the first column's name.
            line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
        }
        pos = (nl + 1).min(head.len());
        if !is_skipped(line) {
            let text = std::str::from_utf8(line)
                .map_err(|_| Error::csv(path, line_no, None, "header is not valid UTF-8 text"))?;
            header = text.split(',').map(|s| s.trim().to_owned()).collect();
            header_line = line_no;
            break;
        }
    }
    let find = |name: &str| require_column(&header, name, path, header_line);
    let mut slot = vec![usize::MAX; header.len()];
    slot[find("t")?] = 0;
    for (ch, c) in geometry.channels.iter().enumerate() {
        slot[find(&c.column)?] = 1 + ch;
    }
    let last_needed = slot.iter().rposition(|&s| s != usize::MAX).unwrap_or(0);
    let mut rows = Rows {
        layout: DataLayout {
            path,
            header,
            slot,
            last_needed,
            channels: geometry.len(),
            scale: geometry.acceleration_scale,
        },
        out: Parsed::default(),
        next_line: line_no + 1,
        pieces: [Parsed::default(), Parsed::default()],
        parallel_from,
    };
    // The incomplete last line of the bytes seen so far.
    let mut carry: Vec<u8> = Vec::new();
    let mut reserved = false;
    let mut feed = |rows: &mut Rows<'_>, data: &[u8], eof: bool| -> Result<(), Error> {
        let mut data = data;
        if !carry.is_empty() {
            match data.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    carry.extend_from_slice(&data[..=i]);
                    data = &data[i + 1..];
                    rows.parse(&carry)?;
                    carry.clear();
                }
                None => {
                    carry.extend_from_slice(data);
                    if carry.len() > MAX_LINE {
                        return Err(Error::csv(
                            path,
                            rows.next_line,
                            None,
                            "line longer than 256 MB",
                        ));
                    }
                    if eof {
                        rows.parse(&carry)?;
                        carry.clear();
                    }
                    return Ok(());
                }
            }
        }
        let end = if eof {
            data.len()
        } else {
            data.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
        };
        carry.extend_from_slice(&data[end..]);
        rows.parse(&data[..end])?;
        if !reserved && size > 0 && !eof && end > 0 {
            // Reserve for the whole file from the first block's density of rows (+5 %).
            reserved = true;
            let est = (size as f64 / end as f64 * rows.out.t.len() as f64 * 1.05) as usize;
            rows.out.t.reserve(est.saturating_sub(rows.out.t.len()));
            rows.out
                .values
                .reserve((est * geometry.len()).saturating_sub(rows.out.values.len()));
        }
        Ok(())
    };
    if !eof {
        feed(&mut rows, &head[pos..], false)?;
        blocks.give_back(head);
        while let Some(block) = blocks.next() {
            let block = block.map_err(io)?;
            feed(&mut rows, &block, false)?;
            blocks.give_back(block);
        }
        feed(&mut rows, &[], true)?;
    } else {
        feed(&mut rows, &head[pos..], true)?;
    }
    let Parsed {
        t,
        mut values,
        rows: lines,
    } = rows.out;
    // The array's per-channel gains and offsets (FORMATS.md), when it has any.
    geometry.calibrate_readings(&mut values);
    Ok(Readings {
        t,
        values,
        channels: geometry.len(),
        source: Some(path.to_owned()),
        lines,
    })
}

/// Writes a data CSV (`t`, then one column per channel in the array's `acceleration_unit`, then
/// `clipped`: 1 where any channel of the sample saturated) atomically. `values_si` are readings
/// as used (m/s²); for an array with gains and offsets the file holds them raw,
/// `gain · reading + offset`, as its sensors would read them.
///
/// # Errors
/// [`Error::NonFinite`] naming the line of the first non-finite time or reading (nothing is
/// written); [`Error::Io`] naming the file.
pub fn write_data(
    path: &Path,
    geometry: &ArrayGeometry,
    t: &[f64],
    values_si: &[f64],
    clipped: &[bool],
) -> Result<(), Error> {
    let mut outputs = Outputs::new();
    stage_data(&mut outputs, path, geometry, t, values_si, clipped)?;
    outputs.commit()
}

/// [`write_data`] into a set of outputs renamed together.
///
/// # Errors
/// As [`write_data`].
pub fn stage_data(
    outputs: &mut Outputs,
    path: &Path,
    geometry: &ArrayGeometry,
    t: &[f64],
    values_si: &[f64],
    clipped: &[bool],
) -> Result<(), Error> {
    let k = geometry.len();
    let n = t.len();
    // A calibrated array's file holds what its sensors read raw (gain · reading + offset), so
    // that read_data gives the readings back.
    let raw;
    let values_si = if geometry.is_calibrated() {
        let mut v = values_si.to_vec();
        geometry.uncalibrate_readings(&mut v);
        raw = v;
        raw.as_slice()
    } else {
        values_si
    };
    if values_si.len() != n * k || clipped.len() != n * k {
        return Err(Error::io(
            path,
            &std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "{} values and {} flags do not make {n} samples of {k} channels",
                    values_si.len(),
                    clipped.len()
                ),
            ),
        ));
    }
    for (i, &ti) in t.iter().enumerate() {
        let bad = |quantity| {
            Err(Error::NonFinite {
                path: path.to_owned(),
                line: i + 2,
                t: ti,
                quantity,
            })
        };
        if !ti.is_finite() {
            return bad("t");
        }
        if values_si[i * k..(i + 1) * k].iter().any(|v| !v.is_finite()) {
            return bad("a reading");
        }
    }
    outputs.stage(path, |w| {
        let mut line = String::from("t");
        for c in &geometry.channels {
            line.push(',');
            line.push_str(&c.column);
        }
        line.push_str(",clipped\n");
        w.write_all(line.as_bytes())?;
        for (i, &ti) in t.iter().enumerate() {
            line.clear();
            push_f64(&mut line, ti);
            for v in &values_si[i * k..(i + 1) * k] {
                line.push(',');
                push_f64(&mut line, v / geometry.acceleration_scale);
            }
            let any = clipped[i * k..(i + 1) * k].iter().any(|&c| c);
            line.push_str(if any { ",1\n" } else { ",0\n" });
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyrofree_so3::{Mat3, Vec3};

    fn geometry() -> ArrayGeometry {
        let pos = [Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()];
        ArrayGeometry::triads("t", &pos, &[Mat3::identity(); 4], Vec3::zeros())
    }

    fn csv(rows: usize, crlf: bool) -> String {
        let g = geometry();
        let nl = if crlf { "\r\n" } else { "\n" };
        let mut s = format!("# a comment{nl}extra,t,{},more{nl}", g.columns().join(","));
        for i in 0..rows {
            if i % 7 == 3 {
                s.push_str(&format!("# comment in the data{nl}{nl}"));
            }
            let vals: Vec<String> = (0..12)
                .map(|k| format!("{}", i as f64 * 0.5 + k as f64))
                .collect();
            s.push_str(&format!(
                "x,{},{},not-a-number{nl}",
                i as f64 * 0.001,
                vals.join(",")
            ));
        }
        s
    }

    /// The one-pass row reader gives what the general path gives, value for value and error for
    /// error, on rows of every form: numbers it reads and numbers it leaves to `str::parse`,
    /// spaces, empty and extra fields, CR LF, a missing line end at the end.
    #[test]
    fn fast_rows_equal_the_general_path() {
        use rand_xoshiro::SplitMix64;
        use rand_xoshiro::rand_core::{Rng, SeedableRng};
        let header: Vec<String> = ["skip", "t", "a", "b", "c", "more"]
            .iter()
            .map(|s| (*s).to_owned())
            .collect();
        let layout = DataLayout {
            path: Path::new("d.csv"),
            header: header.clone(),
            slot: vec![usize::MAX, 0, 1, 3, 2, usize::MAX],
            last_needed: 4,
            channels: 3,
            scale: 1.0,
        };
        let forms: [&dyn Fn(f64) -> String; 12] = [
            &|x| format!("{x}"),
            &|x| format!("{x:e}"),
            &|x| format!("{x:.6e}"),
            &|x| format!("{x:.3E}"),
            &|x| format!("{x:+.4}"),
            &|x| format!(" {x:.2}"),
            &|x| format!("{x:.2} "),
            &|x| format!("{:.25}", x * 1e-9),
            &|_| "1e400".to_owned(),
            &|_| "0x1F".to_owned(),
            &|_| String::new(),
            &|x| format!("{x:.1}\t"),
        ];
        let mut rng = SplitMix64::seed_from_u64(7);
        let mut fast_taken = 0;
        for case in 0..20_000 {
            let mut fields: Vec<String> = Vec::new();
            let n_fields = 4 + (rng.next_u64() % 4) as usize; // 4..7: some rows too short
            for f in 0..n_fields {
                let x = (rng.next_u64() % 2_000_001) as f64 / 1000.0 - 1000.0;
                let form = rng.next_u64() % 40;
                let text = if f == 1 {
                    format!("{}", case as f64 * 1e-3)
                } else if form < forms.len() as u64 {
                    forms[form as usize](x)
                } else {
                    format!("{x}")
                };
                fields.push(text);
            }
            let mut line = fields.join(",");
            let ending = ["\n", "\r\n", ""][(rng.next_u64() % 3) as usize];
            line.push_str(ending);
            let bytes = line.as_bytes();
            let mut fast_row = vec![f64::NAN; 4];
            let fast = layout.fast_row(bytes, 0, &mut fast_row);
            let mut general = vec![f64::NAN; 4];
            let body = strip_cr(bytes.strip_suffix(b"\n").unwrap_or(bytes));
            let want = layout.general_row(body, 9, &mut general);
            if let Some(next) = fast {
                fast_taken += 1;
                assert_eq!(next, bytes.len(), "{line:?}");
                assert!(want.is_ok(), "{line:?}: the general path says {want:?}");
                let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast_row), bits(&general), "{line:?}");
            }
            // Whole blocks: the fast and the general path together equal the general path alone.
            let mut p = Parsed::default();
            let parsed = layout
                .parse_into(bytes, 9, &mut p, f64::NEG_INFINITY)
                .map(|_| p);
            match (parsed, want) {
                (Ok(p), Ok(())) => {
                    let mut got = p.t.clone();
                    got.extend_from_slice(&p.values);
                    let exp = general.clone();
                    assert_eq!(
                        got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                        exp.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                        "{line:?}"
                    );
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{line:?}"),
                (a, b) => panic!("{line:?}: block {:?}, general {b:?}", a.map(|p| p.values)),
            }
        }
        assert!(fast_taken > 2_000, "fast path taken {fast_taken} times");
    }

    #[test]
    fn every_block_size_reads_the_same() {
        let g = geometry();
        for crlf in [false, true] {
            let text = csv(200, crlf);
            let whole = read_data_blocks(
                text.as_bytes(),
                Path::new("d.csv"),
                &g,
                0,
                1 << 20,
                usize::MAX,
            )
            .unwrap();
            assert_eq!(whole.len(), 200);
            assert_eq!(whole.values[12 * 5 + 3], 2.5 + 3.0);
            for block in [200usize, 333, 1024, 4096, 1 << 20] {
                for parallel_from in [usize::MAX, 1, 150, 700] {
                    let r = read_data_blocks(
                        text.as_bytes(),
                        Path::new("d.csv"),
                        &g,
                        text.len(),
                        block,
                        parallel_from,
                    )
                    .unwrap();
                    assert_eq!(r, whole, "block {block}, parallel from {parallel_from}");
                }
            }
        }
    }

    #[test]
    fn errors_name_line_and_column_at_any_block_size() {
        let g = geometry();
        let base = csv(100, false);
        let lines: Vec<&str> = base.lines().collect();
        // Line numbers are 1-based; line 60 of the file is a data row.
        let target = 62;
        assert!(!lines[target - 1].starts_with('#') && !lines[target - 1].is_empty());
        let mutate = |f: &dyn Fn(&str) -> String| -> String {
            lines
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    if i + 1 == target {
                        f(l)
                    } else {
                        (*l).to_owned()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n")
                + "\n"
        };
        let set = |i: usize, v: &'static str| {
            move |l: &str| {
                let mut f: Vec<&str> = l.split(',').collect();
                f[i] = v;
                f.join(",")
            }
        };
        let cases: Vec<(String, String)> = vec![
            (
                mutate(&set(2, "abc")),
                format!("line {target}, column \"s0_x\": cannot parse \"abc\""),
            ),
            (
                mutate(&set(3, "inf")),
                format!("line {target}, column \"s0_y\": value inf is not finite"),
            ),
            (
                mutate(&set(4, "NaN")),
                format!("line {target}, column \"s0_z\": value NaN is not finite"),
            ),
            (
                mutate(&|l: &str| l.split(',').take(5).collect::<Vec<_>>().join(",")),
                format!("line {target}, column \"s1_x\": row has 5 fields"),
            ),
            (
                mutate(&set(1, "0.0001")),
                format!("line {target}, column \"t\": time 0.0001 does not increase"),
            ),
        ];
        for (text, want) in cases {
            for block in [64usize, 150, 1 << 20] {
                for parallel_from in [usize::MAX, 1, 100, 2000] {
                    let e = read_data_blocks(
                        text.as_bytes(),
                        Path::new("d.csv"),
                        &g,
                        0,
                        block,
                        parallel_from,
                    )
                    .unwrap_err()
                    .to_string();
                    assert!(
                        e.starts_with("d.csv: ") && e.contains(&want),
                        "block {block}, parallel from {parallel_from}: got {e:?}, want {want:?}"
                    );
                }
            }
        }
        let e = read_data_blocks("t,a\n1,2\n".as_bytes(), Path::new("d.csv"), &g, 0, 64, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1, column \"s0_x\": missing column"), "{e}");
        let e = read_data_blocks(
            "# only comments\n".as_bytes(),
            Path::new("d.csv"),
            &g,
            0,
            64,
            1,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("empty file"), "{e}");
    }

    #[test]
    fn units_convert_once() {
        let mut g = geometry();
        g.acceleration_scale = gyrofree_array::STANDARD_GRAVITY;
        let text = csv(3, false);
        let r = read_data_blocks(text.as_bytes(), Path::new("d.csv"), &g, 0, 1 << 20, 1).unwrap();
        assert_eq!(r.values[1], 1.0 * gyrofree_array::STANDARD_GRAVITY);
    }
}
