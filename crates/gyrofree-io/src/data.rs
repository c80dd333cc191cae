//! The data CSV of FORMATS.md: what the sensors read, one column per channel.

use crate::Error;
use crate::atomic::Outputs;
use crate::error::require_column;
use crate::number::{parse_fast, parse_value, push_f64};
use gyrofree_array::{ArrayGeometry, LineMap, Readings};
use std::fs::File;
use std::io::Write;
use std::path::Path;

/// Reads the data CSV of FORMATS.md for `geometry`: header first, `t` strictly increasing, one
/// column per channel (other columns ignored, not parsed), values in the array's
/// `acceleration_unit`, converted to m/s².
///
/// The file is read in blocks of a few megabytes (never whole), each block parsed by two threads.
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

/// One parsed block: times, values (SI), the line of its first row and the lines it spans.
struct Parsed {
    /// The line of each row (relative to the part's own numbering until shifted).
    rows: LineMap,
    t: Vec<f64>,
    values: Vec<f64>,
    first_line: usize,
    lines: usize,
}

fn is_skipped(line: &[u8]) -> bool {
    line.first() == Some(&b'#') || line.iter().all(u8::is_ascii_whitespace)
}

fn strip_cr(line: &[u8]) -> &[u8] {
    line.strip_suffix(b"\r").unwrap_or(line)
}

impl DataLayout<'_> {
    /// Parses complete lines (`bytes` ends at a line end or the end of the file); the first line is
    /// line `first_line` of the file.
    fn parse(&self, bytes: &[u8], first_line: usize) -> Result<Parsed, Error> {
        let k = self.channels;
        let approx_rows = bytes.len() / (8 * (k + 1)).max(1);
        let mut out = Parsed {
            rows: LineMap::default(),
            t: Vec::with_capacity(approx_rows),
            values: Vec::with_capacity(approx_rows * k),
            first_line: 0,
            lines: 0,
        };
        let mut row = vec![0.0; k + 1];
        let mut prev_t = f64::NEG_INFINITY;
        let len = bytes.len();
        let mut pos = 0;
        let mut i = 0; // line index within the block
        // One pass over the bytes: each line is cut into fields as it is scanned, and only the
        // needed fields are parsed.
        while pos < len {
            let line_no = first_line + i;
            i += 1;
            let start = pos;
            let end = bytes[pos..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(len, |e| pos + e);
            pos = end + 1;
            let line = strip_cr(&bytes[start..end]);
            if is_skipped(line) {
                continue;
            }
            if out.t.is_empty() {
                out.first_line = line_no;
            }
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
            let t = row[0];
            if t <= prev_t {
                return Err(Error::csv(
                    self.path,
                    line_no,
                    Some("t"),
                    format!("time {t} does not increase (previous {prev_t})"),
                ));
            }
            prev_t = t;
            out.rows.push(out.t.len(), line_no);
            out.t.push(t);
            out.values.extend(row[1..].iter().map(|v| v * self.scale));
        }
        out.lines = i;
        Ok(out)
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
    read_data_blocks(reader, path, geometry, size, BLOCK)
}

/// The block reader behind [`read_data`], with the block size as a parameter (tests use tiny
/// blocks to exercise every boundary).
fn read_data_blocks<R: std::io::Read + Send>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
    block_size: usize,
) -> Result<Readings, Error> {
    // A reader thread prefetches the next megabytes while the current block is parsed.
    // Small files (a season's impact records are ~100 KB) get small buffers: no megabytes
    // zero-filled per record.
    let chunk = if size > 0 {
        (size + 1).clamp(4096, PREFETCH_CHUNK)
    } else {
        PREFETCH_CHUNK
    };
    std::thread::scope(|s| {
        let prefetch = Prefetch::spawn(s, reader, chunk);
        parse_blocks(prefetch, path, geometry, size, block_size)
    })
}

/// Chunks read ahead by the prefetch thread.
const PREFETCH_CHUNK: usize = 1 << 20;

/// A `Read` fed by a thread that reads the underlying reader ahead, in chunks; buffers are
/// returned to it for reuse.
struct Prefetch {
    rx: std::sync::mpsc::Receiver<std::io::Result<Vec<u8>>>,
    back: std::sync::mpsc::Sender<Vec<u8>>,
    cur: Vec<u8>,
    pos: usize,
}

impl Prefetch {
    fn spawn<'s, R: std::io::Read + Send + 's>(
        s: &'s std::thread::Scope<'s, '_>,
        mut reader: R,
        chunk: usize,
    ) -> Self {
        let (tx, rx) = std::sync::mpsc::sync_channel(4);
        let (back, returned) = std::sync::mpsc::channel::<Vec<u8>>();
        s.spawn(move || {
            loop {
                let mut v = returned.try_recv().unwrap_or_default();
                v.resize(chunk, 0);
                match reader.read(&mut v) {
                    Ok(0) => break,
                    Ok(n) => {
                        v.truncate(n);
                        if tx.send(Ok(v)).is_err() {
                            break;
                        }
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        break;
                    }
                }
            }
        });
        Self {
            rx,
            back,
            cur: Vec::new(),
            pos: 0,
        }
    }
}

impl std::io::Read for Prefetch {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.pos == self.cur.len() {
            match self.rx.recv() {
                Ok(Ok(v)) => {
                    let old = std::mem::replace(&mut self.cur, v);
                    let _ = self.back.send(old);
                    self.pos = 0;
                }
                Ok(Err(e)) => return Err(e),
                Err(_) => return Ok(0),
            }
        }
        let n = out.len().min(self.cur.len() - self.pos);
        out[..n].copy_from_slice(&self.cur[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

fn parse_blocks<R: std::io::Read>(
    mut reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
    size: usize,
    block_size: usize,
) -> Result<Readings, Error> {
    // A block at most the file's size (when known), so a small file is not read into a
    // zero-filled 8 MB buffer.
    let block_size = if size > 0 {
        block_size.min(size + 1).max(4096)
    } else {
        block_size
    };
    let mut buf: Vec<u8> = Vec::with_capacity(block_size + 4096);
    let mut eof = false;
    // The block grows (doubling) while a single line does not fit in it.
    let mut want = block_size;
    let fill =
        |buf: &mut Vec<u8>, reader: &mut R, eof: &mut bool, want: usize| -> Result<(), Error> {
            while buf.len() < want && !*eof {
                let start = buf.len();
                buf.resize(start + (want - start).max(want.min(65536)), 0);
                let n = reader
                    .read(&mut buf[start..])
                    .map_err(|e| Error::io(path, &e))?;
                buf.truncate(start + n);
                if n == 0 {
                    *eof = true;
                }
            }
            Ok(())
        };
    // Header: the first non-comment, non-blank line.
    let mut line_no = 0usize;
    let header: Vec<String>;
    let header_line;
    loop {
        fill(&mut buf, &mut reader, &mut eof, want)?;
        let Some(nl) = buf
            .iter()
            .position(|&b| b == b'\n')
            .or(if eof && !buf.is_empty() {
                Some(buf.len())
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
            if want >= MAX_LINE {
                return Err(Error::csv(
                    path,
                    line_no + 1,
                    None,
                    "header line longer than 256 MB",
                ));
            }
            want *= 2;
            continue;
        };
        line_no += 1;
        let mut line = strip_cr(&buf[..nl]);
        if line_no == 1 {
            // A UTF-8 byte-order mark (Excel writes one) is not part of the first column's name.
            line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
        }
        if !is_skipped(line) {
            let text = std::str::from_utf8(line)
                .map_err(|_| Error::csv(path, line_no, None, "header is not valid UTF-8 text"))?;
            header = text.split(',').map(|s| s.trim().to_owned()).collect();
            header_line = line_no;
            buf.drain(..(nl + 1).min(buf.len()));
            break;
        }
        buf.drain(..(nl + 1).min(buf.len()));
    }
    let find = |name: &str| require_column(&header, name, path, header_line);
    let mut slot = vec![usize::MAX; header.len()];
    slot[find("t")?] = 0;
    for (ch, c) in geometry.channels.iter().enumerate() {
        slot[find(&c.column)?] = 1 + ch;
    }
    let last_needed = slot.iter().rposition(|&s| s != usize::MAX).unwrap_or(0);
    let layout = DataLayout {
        path,
        header,
        slot,
        last_needed,
        channels: geometry.len(),
        scale: geometry.acceleration_scale,
    };
    let mut out = Readings {
        t: Vec::new(),
        values: Vec::new(),
        channels: geometry.len(),
        source: Some(path.to_owned()),
        lines: LineMap::default(),
    };
    let mut next_line = line_no + 1;
    loop {
        fill(&mut buf, &mut reader, &mut eof, want)?;
        if buf.is_empty() {
            break;
        }
        let end = if eof {
            buf.len()
        } else {
            match buf.iter().rposition(|&b| b == b'\n') {
                Some(i) => i + 1,
                None if want < MAX_LINE => {
                    want *= 2;
                    continue;
                }
                None => return Err(Error::csv(path, next_line, None, "line longer than 256 MB")),
            }
        };
        want = block_size;
        let block = &buf[..end];
        // Two halves split at a line end, parsed in parallel.
        let mid = block[..block.len() / 2]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let (a, b) = block.split_at(mid);
        // Half B is parsed with line numbers relative to its start; they are shifted by the lines
        // of half A afterwards (so no thread has to count lines first).
        let (ra, rb) = std::thread::scope(|s| {
            let hb = s.spawn(|| layout.parse(b, 0));
            let ra = layout.parse(a, next_line);
            (ra, hb.join())
        });
        let rb = rb.unwrap_or_else(|p| std::panic::resume_unwind(p));
        let ra = ra?;
        let offset = next_line + ra.lines;
        let mut rb = rb.map_err(|e| e.shift_line(offset))?;
        rb.first_line += offset;
        let b_rows = std::mem::take(&mut rb.rows);
        rb.rows.extend_shifted(&b_rows, 0, offset);
        let block_lines = ra.lines + rb.lines;
        if out.t.is_empty() && size > 0 && !eof {
            // Reserve for the whole file from the first block's density of rows (+5 %).
            let rows = ra.t.len() + rb.t.len();
            let est = (size as f64 / block.len() as f64 * rows as f64 * 1.05) as usize;
            out.t.reserve(est);
            out.values.reserve(est * geometry.len());
        }
        for part in [ra, rb] {
            if let (Some(&first), Some(&last)) = (part.t.first(), out.t.last())
                && first <= last
            {
                return Err(Error::csv(
                    path,
                    part.first_line,
                    Some("t"),
                    format!("time {first} does not increase (previous {last})"),
                ));
            }
            out.lines.extend_shifted(&part.rows, out.t.len(), 0);
            out.t.extend_from_slice(&part.t);
            out.values.extend_from_slice(&part.values);
        }
        next_line += block_lines;
        buf.drain(..end);
    }
    // The array's per-channel gains and offsets (FORMATS.md), when it has any.
    geometry.calibrate_readings(&mut out.values);
    Ok(out)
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

    #[test]
    fn every_block_size_reads_the_same() {
        let g = geometry();
        for crlf in [false, true] {
            let text = csv(200, crlf);
            let whole =
                read_data_blocks(text.as_bytes(), Path::new("d.csv"), &g, 0, 1 << 20).unwrap();
            assert_eq!(whole.len(), 200);
            assert_eq!(whole.values[12 * 5 + 3], 2.5 + 3.0);
            for block in [200usize, 333, 1024, 4096] {
                let r =
                    read_data_blocks(text.as_bytes(), Path::new("d.csv"), &g, text.len(), block)
                        .unwrap();
                assert_eq!(r, whole, "block {block}");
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
                let e = read_data_blocks(text.as_bytes(), Path::new("d.csv"), &g, 0, block)
                    .unwrap_err()
                    .to_string();
                assert!(
                    e.starts_with("d.csv: ") && e.contains(&want),
                    "block {block}: got {e:?}, want {want:?}"
                );
            }
        }
        let e = read_data_blocks("t,a\n1,2\n".as_bytes(), Path::new("d.csv"), &g, 0, 64)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1, column \"s0_x\": missing column"), "{e}");
        let e = read_data_blocks(
            "# only comments\n".as_bytes(),
            Path::new("d.csv"),
            &g,
            0,
            64,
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
        let r = read_data_blocks(text.as_bytes(), Path::new("d.csv"), &g, 0, 1 << 20).unwrap();
        assert_eq!(r.values[1], 1.0 * gyrofree_array::STANDARD_GRAVITY);
    }
}
