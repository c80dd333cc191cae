//! Readers and writers of the file formats of FORMATS.md: array file, scenario file, data CSV and
//! kinematics CSV. Readers parse as they read (the text is never held whole in memory) and name
//! the file, line and column of every error; writers are atomic (temporary file, then rename).

use crate::{Error, Kinematics};
use gyrofree_array::ArrayGeometry;
use gyrofree_sim::Scenario;
use gyrofree_so3::Vec3;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Channel readings of an array, in SI units (m/s²), as read from a data file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Readings {
    /// Sample times, s (strictly increasing).
    pub t: Vec<f64>,
    /// Readings, sample-major: `values[s·K + k]` is channel `k` of sample `s`, m/s².
    pub values: Vec<f64>,
    /// Channels per sample, K.
    pub channels: usize,
}

impl Readings {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when there is no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

fn read_text(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))
}

/// Reads and validates an array file.
///
/// # Errors
/// [`Error::Io`] or [`Error::Array`] naming the file (and line/column or field).
pub fn read_array(path: &Path) -> Result<ArrayGeometry, Error> {
    ArrayGeometry::from_json_str(&read_text(path)?).map_err(|source| Error::Array {
        path: path.to_owned(),
        source,
    })
}

/// Reads and validates a scenario file.
///
/// # Errors
/// [`Error::Io`] or [`Error::Scenario`] naming the file (and line/column or field).
pub fn read_scenario(path: &Path) -> Result<Scenario, Error> {
    Scenario::from_json_str(&read_text(path)?).map_err(|source| Error::Scenario {
        path: path.to_owned(),
        source,
    })
}

/// Line-by-line CSV reading with `#` comments, optional CRLF and 1-based line numbers.
struct CsvLines<R> {
    reader: R,
    buf: String,
    line: usize,
    path: PathBuf,
}

impl<R: BufRead> CsvLines<R> {
    fn new(reader: R, path: &Path) -> Self {
        Self {
            reader,
            buf: String::with_capacity(512),
            line: 0,
            path: path.to_owned(),
        }
    }

    /// The next non-comment, non-blank line (without its line ending) with its 1-based number, or
    /// `None` at the end.
    fn next_line(&mut self) -> Result<Option<(usize, &str)>, Error> {
        loop {
            self.buf.clear();
            let n = self.reader.read_line(&mut self.buf).map_err(|e| {
                Error::csv(&self.path, self.line + 1, None, format!("cannot read: {e}"))
            })?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            let l = self.buf.trim_end_matches(['\n', '\r']);
            if l.trim().is_empty() || l.starts_with('#') {
                continue;
            }
            // Re-borrow: the trimmed slice of the buffer.
            let len = l.len();
            return Ok(Some((self.line, &self.buf[..len])));
        }
    }
}

/// Powers of ten exactly representable as `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path: a decimal `[+-]digits[.digits][(e|E)[+-]digits]` whose significand fits
/// in 2⁵³ and whose power of ten is at most 22 in magnitude is `m · 10ᵉ` or `m / 10⁻ᵉ` with both
/// operands exact, so one IEEE operation rounds it correctly — the same `f64` as `str::parse`.
/// Anything else returns `None` (and goes to `str::parse`).
fn parse_fast(s: &[u8]) -> Option<f64> {
    let (neg, mut i) = match s.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let mut m: u64 = 0;
    let mut digits = 0u32;
    let mut exp: i32 = 0;
    let start = i;
    while i < s.len() && s[i].is_ascii_digit() {
        if m == 0 && s[i] == b'0' {
            i += 1;
            continue;
        }
        m = m.checked_mul(10)?.checked_add(u64::from(s[i] - b'0'))?;
        digits += 1;
        i += 1;
    }
    let int_end = i;
    if i < s.len() && s[i] == b'.' {
        i += 1;
        while i < s.len() && s[i].is_ascii_digit() {
            if !(m == 0 && s[i] == b'0') {
                m = m.checked_mul(10)?.checked_add(u64::from(s[i] - b'0'))?;
                digits += 1;
            }
            exp -= 1;
            i += 1;
        }
        if i == int_end + 1 && int_end == start {
            return None; // "." alone
        }
    } else if int_end == start {
        return None;
    }
    if i < s.len() && (s[i] == b'e' || s[i] == b'E') {
        i += 1;
        let (eneg, j) = match s.get(i)? {
            b'-' => (true, i + 1),
            b'+' => (false, i + 1),
            _ => (false, i),
        };
        i = j;
        let es = i;
        let mut e: i32 = 0;
        while i < s.len() && s[i].is_ascii_digit() {
            e = e.checked_mul(10)?.checked_add(i32::from(s[i] - b'0'))?;
            i += 1;
        }
        if i == es {
            return None;
        }
        exp = exp.checked_add(if eneg { -e } else { e })?;
    }
    if i != s.len() || digits > 19 || m >= 1 << 53 {
        return None;
    }
    let v = m as f64;
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&exp) {
        v * POW10[exp as usize]
    } else if (-22..0).contains(&exp) {
        v / POW10[(-exp) as usize]
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

fn parse_value(path: &Path, line: usize, column: &str, field: &str) -> Result<f64, Error> {
    let field = field.trim();
    if let Some(v) = parse_fast(field.as_bytes()) {
        return Ok(v);
    }
    let v: f64 = field.parse().map_err(|_| {
        Error::csv(
            path,
            line,
            Some(column),
            format!("cannot parse {:?} as a number", field.trim()),
        )
    })?;
    if !v.is_finite() {
        return Err(Error::csv(
            path,
            line,
            Some(column),
            format!("value {v} is not finite"),
        ));
    }
    Ok(v)
}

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
    std::thread::scope(|s| {
        let prefetch = Prefetch::spawn(s, reader);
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
    ) -> Self {
        let (tx, rx) = std::sync::mpsc::sync_channel(4);
        let (back, returned) = std::sync::mpsc::channel::<Vec<u8>>();
        s.spawn(move || {
            loop {
                let mut v = returned.try_recv().unwrap_or_default();
                v.resize(PREFETCH_CHUNK, 0);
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
        let line = strip_cr(&buf[..nl]);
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
    let find = |name: &str| -> Result<usize, Error> {
        header.iter().position(|h| h == name).ok_or_else(|| {
            Error::csv(
                path,
                header_line,
                Some(name),
                "missing column in the header",
            )
        })
    };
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
            out.t.extend_from_slice(&part.t);
            out.values.extend_from_slice(&part.values);
        }
        next_line += block_lines;
        buf.drain(..end);
    }
    Ok(out)
}

/// Writes a file atomically: `write` fills a temporary file beside `path`, which is renamed over
/// `path` only when everything succeeded; on any error the temporary file is removed and `path`
/// is left untouched.
///
/// # Errors
/// [`Error::Io`] naming `path`, or the error of `write`.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), Error> {
    write_atomic_file(path, |f| {
        let mut w = BufWriter::with_capacity(1 << 20, f.try_clone()?);
        write(&mut w)?;
        w.flush()
    })
}

/// Appends the shortest decimal representation of `x` that reads back to the same `f64` (zmij:
/// positional for moderate magnitudes, exponent form otherwise, so no value prints hundreds of
/// digits). Non-finite values are written as `NaN`/`inf` by the caller's choice only: the writers
/// of this module refuse them before writing.
pub fn push_f64(out: &mut String, x: f64) {
    let mut b = zmij::Buffer::new();
    out.push_str(b.format(x));
}

/// Appends `values` as one CSV row (comma separated, shortest round-trip digits, newline).
pub fn push_row(out: &mut String, values: &[f64]) {
    let mut b = zmij::Buffer::new();
    for (j, v) in values.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        out.push_str(b.format(*v));
    }
    out.push('\n');
}

/// The kinematics CSV header (FORMATS.md); an optional `quality` column may follow.
pub const KINEMATICS_HEADER: &str =
    "t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag";

/// Rows formatted per block by each of the two writer threads.
const WRITE_BLOCK: usize = 8192;

/// Writes a kinematics CSV atomically, every value at full precision (see
/// [`write_kinematics_to`] for how rows are formatted and written).
///
/// # Errors
/// [`Error::Record`] naming the sample and quantity when a value is not finite (nothing is
/// written); [`Error::Io`] naming the file.
pub fn write_kinematics(path: &Path, k: &Kinematics) -> Result<(), Error> {
    check_finite_kinematics(k)?;
    write_atomic_file(path, |f| write_kinematics_to(&mut &*f, k))
}

/// Like [`write_atomic`] but hands the temporary `File` itself to `write` (for positional writes).
fn write_atomic_file(
    path: &Path,
    write: impl FnOnce(&File) -> std::io::Result<()>,
) -> Result<(), Error> {
    let (tmp, dir_ok) = temporary_beside(path);
    let result = (|| {
        dir_ok?;
        let f = File::create(&tmp)?;
        write(&f)?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, &e)
    })
}

/// The temporary file beside `path` used for atomic writes.
fn temporary_beside(path: &Path) -> (PathBuf, std::io::Result<()>) {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ok = if name.is_empty() {
        Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        ))
    } else {
        Ok(())
    };
    (dir.join(format!(".{name}.tmp-{}", std::process::id())), ok)
}

/// Writes a kinematics CSV to any writer: two threads format blocks of rows while a third writes
/// the previous ones, in order.
///
/// # Errors
/// The writer's I/O errors.
pub fn write_kinematics_to(w: &mut (impl Write + Send), k: &Kinematics) -> std::io::Result<()> {
    use std::sync::mpsc;
    let header = format!(
        "{KINEMATICS_HEADER}{}\n",
        if k.quality.is_some() { ",quality" } else { "" }
    );
    let n = k.t.len();
    // Two threads format blocks of rows while a third writes the previous ones, in order; the
    // strings travel back for reuse so no block allocates anew.
    let (to_writer, from_formatters) = mpsc::sync_channel::<String>(4);
    let (recycle, recycled) = mpsc::channel::<String>();
    std::thread::scope(|s| {
        let writer = s.spawn(move || -> std::io::Result<()> {
            w.write_all(header.as_bytes())?;
            for block in from_formatters {
                let r = w.write_all(block.as_bytes());
                let _ = recycle.send(block);
                r?;
            }
            Ok(())
        });
        let take = || recycled.try_recv().unwrap_or_default();
        let mut start = 0;
        let mut failed = false;
        while start < n && !failed {
            let mid = (start + WRITE_BLOCK).min(n);
            let end = (mid + WRITE_BLOCK).min(n);
            let (mut a, mut b) = (take(), take());
            a.clear();
            b.clear();
            std::thread::scope(|s2| {
                let h = s2.spawn(|| format_kinematics_rows(k, mid..end, &mut b));
                format_kinematics_rows(k, start..mid, &mut a);
                h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
            });
            // A send fails only when the writer stopped on an error, reported below.
            failed = to_writer.send(a).is_err() || to_writer.send(b).is_err();
            start = end;
        }
        drop(to_writer);
        writer
            .join()
            .unwrap_or_else(|p| std::panic::resume_unwind(p))
    })
}

fn check_finite_kinematics(k: &Kinematics) -> Result<(), Error> {
    let bad = |what: &str, i: usize| {
        Err(Error::Record(format!(
            "sample {} (t = {}): {what} is not finite; nothing was written",
            i + 1,
            k.t.get(i).copied().unwrap_or(f64::NAN)
        )))
    };
    for i in 0..k.t.len() {
        if !k.t[i].is_finite() {
            return bad("t", i);
        }
        if k.omega[i].iter().any(|x| !x.is_finite()) {
            return bad("omega", i);
        }
        if k.alpha[i].iter().any(|x| !x.is_finite()) {
            return bad("alpha", i);
        }
        if k.orientation[i].iter().any(|x| !x.is_finite()) {
            return bad("orientation", i);
        }
        if k.acc[i].iter().any(|x| !x.is_finite()) {
            return bad("acc", i);
        }
    }
    Ok(())
}

fn format_kinematics_rows(k: &Kinematics, rows: std::ops::Range<usize>, out: &mut String) {
    let quality = k.quality.as_ref();
    for i in rows {
        let acc = k.acc[i];
        let vals = [
            k.t[i],
            k.omega[i].x,
            k.omega[i].y,
            k.omega[i].z,
            k.alpha[i].x,
            k.alpha[i].y,
            k.alpha[i].z,
            k.orientation[i][0],
            k.orientation[i][1],
            k.orientation[i][2],
            k.orientation[i][3],
            acc.x,
            acc.y,
            acc.z,
            acc.norm(),
        ];
        match quality {
            Some(q) => {
                let mut row = [0.0; 16];
                row[..15].copy_from_slice(&vals);
                row[15] = q[i];
                push_row(out, &row);
            }
            None => push_row(out, &vals),
        }
    }
}

/// Reads a kinematics CSV (the columns of FORMATS.md in any order; others ignored).
///
/// # Errors
/// [`Error::Io`]; [`Error::Csv`] naming the line and column.
pub fn read_kinematics(path: &Path) -> Result<Kinematics, Error> {
    let file = File::open(path).map_err(|e| Error::io(path, &e))?;
    let mut lines = CsvLines::new(BufReader::with_capacity(1 << 20, file), path);
    let (header_line, header): (usize, Vec<String>) = match lines.next_line()? {
        Some((n, h)) => (n, h.split(',').map(|s| s.trim().to_owned()).collect()),
        None => return Err(Error::csv(path, 1, None, "empty file: no header line")),
    };
    let names: Vec<&str> = KINEMATICS_HEADER.split(',').collect();
    let mut slot = vec![usize::MAX; header.len()];
    for (j, n) in names.iter().enumerate() {
        let i = header.iter().position(|h| h == n).ok_or_else(|| {
            Error::csv(path, header_line, Some(n), "missing column in the header")
        })?;
        slot[i] = j;
    }
    let mut k = Kinematics::default();
    let mut row = [0.0f64; 15];
    let mut prev_t = f64::NEG_INFINITY;
    while let Some((line_no, l)) = lines.next_line()? {
        let mut seen = 0;
        for (i, field) in l.split(',').enumerate() {
            if i < slot.len() && slot[i] != usize::MAX {
                row[slot[i]] = parse_value(path, line_no, &header[i], field)?;
                seen += 1;
            }
        }
        if seen < names.len() {
            return Err(Error::csv(
                path,
                line_no,
                None,
                format!("row has too few fields ({seen} of {} needed)", names.len()),
            ));
        }
        if row[0] <= prev_t {
            return Err(Error::csv(
                path,
                line_no,
                Some("t"),
                format!("time {} does not increase (previous {prev_t})", row[0]),
            ));
        }
        prev_t = row[0];
        k.t.push(row[0]);
        k.omega.push(Vec3::new(row[1], row[2], row[3]));
        k.alpha.push(Vec3::new(row[4], row[5], row[6]));
        k.orientation.push([row[7], row[8], row[9], row[10]]);
        k.acc.push(Vec3::new(row[11], row[12], row[13]));
    }
    Ok(k)
}

/// Writes a data CSV (`t`, then one column per channel in the array's `acceleration_unit`, then
/// `clipped`: 1 where any channel of the sample saturated) atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_data(
    path: &Path,
    geometry: &ArrayGeometry,
    t: &[f64],
    values_si: &[f64],
    clipped: &[bool],
) -> Result<(), Error> {
    let k = geometry.len();
    write_atomic(path, |w| {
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

/// Writes text (a JSON document, say) atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_text(path: &Path, text: &str) -> Result<(), Error> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyrofree_so3::Mat3;

    #[test]
    fn fast_path_equals_std_parse() {
        let mut state = 12345u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut checked = 0;
        for _ in 0..200_000 {
            let bits = next();
            let x = f64::from_bits(bits);
            if !x.is_finite() {
                continue;
            }
            let scaled = (next() % 1000) as f64 / 7.0 - 70.0;
            for text in [
                format!("{x}"),
                format!("{x:e}"),
                format!("{scaled:.7}"),
                format!("{scaled:.6e}"),
                format!("{:.3E}", scaled * 1e5),
                format!("{}", (next() % 100_000) as f64 * 1e-4),
            ] {
                let want: f64 = text.parse().unwrap();
                if let Some(got) = parse_fast(text.as_bytes()) {
                    assert_eq!(got.to_bits(), want.to_bits(), "{text}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 500_000, "fast path taken only {checked} times");
        for bad in [
            "", "-", ".", "e5", "1e", "1.2.3", "0x10", "1e+", "--1", "1,0", " 1",
        ] {
            assert!(parse_fast(bad.as_bytes()).is_none(), "{bad:?}");
        }
        for (text, want) in [
            ("-0.0", -0.0f64),
            ("+1.5", 1.5),
            ("007", 7.0),
            ("1.e2", 100.0),
            (".5", 0.5),
            ("1E-22", 1e-22),
        ] {
            assert_eq!(
                parse_fast(text.as_bytes()).map(f64::to_bits),
                Some(want.to_bits()),
                "{text}"
            );
        }
    }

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

#[cfg(test)]
mod format_tests {
    use super::push_f64;

    #[test]
    fn shortest_representation_round_trips() {
        let mut state = 99u64;
        let mut s = String::new();
        for k in 0..300_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = if k % 2 == 0 {
                f64::from_bits(state)
            } else {
                (state >> 11) as f64 / (1u64 << 40) as f64 - 1000.0
            };
            if !x.is_finite() {
                continue;
            }
            s.clear();
            push_f64(&mut s, x);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x:e} printed as {s}");
            assert!(s.len() <= 24, "{s}");
        }
        for (x, want) in [
            (0.0, "0.0"),
            (0.1, "0.1"),
            (1.0, "1.0"),
            (-2.5e-7, "-2.5e-7"),
        ] {
            s.clear();
            push_f64(&mut s, x);
            assert_eq!(s, want);
        }
    }
}
