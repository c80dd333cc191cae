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

fn parse_value(path: &Path, line: usize, column: &str, field: &str) -> Result<f64, Error> {
    let v: f64 = field.trim().parse().map_err(|_| {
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
/// # Errors
/// [`Error::Io`]; [`Error::Csv`] naming the line and column for a missing column, a row with too
/// few fields, an unparsable or non-finite value, or a time that does not increase.
pub fn read_data(path: &Path, geometry: &ArrayGeometry) -> Result<Readings, Error> {
    let file = File::open(path).map_err(|e| Error::io(path, &e))?;
    read_data_from(BufReader::with_capacity(1 << 20, file), path, geometry)
}

/// [`read_data`] from any buffered reader (`path` is used in messages only).
///
/// # Errors
/// As [`read_data`].
pub fn read_data_from<R: BufRead>(
    reader: R,
    path: &Path,
    geometry: &ArrayGeometry,
) -> Result<Readings, Error> {
    let mut lines = CsvLines::new(reader, path);
    let (header_line, header): (usize, Vec<String>) = match lines.next_line()? {
        Some((n, h)) => (n, h.split(',').map(|s| s.trim().to_owned()).collect()),
        None => return Err(Error::csv(path, 1, None, "empty file: no header line")),
    };
    let k = geometry.len();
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
    let t_col = find("t")?;
    // slot[i] = where field i goes: 0 = t, 1 + k = channel k, usize::MAX = ignored.
    let mut slot = vec![usize::MAX; header.len()];
    slot[t_col] = 0;
    for (ch, c) in geometry.channels.iter().enumerate() {
        let i = find(&c.column)?;
        slot[i] = 1 + ch;
    }
    let last_needed = slot.iter().rposition(|&s| s != usize::MAX).unwrap_or(0);
    let scale = geometry.acceleration_scale;
    let mut out = Readings {
        t: Vec::new(),
        values: Vec::new(),
        channels: k,
    };
    let mut row = vec![0.0; k + 1];
    let mut prev_t = f64::NEG_INFINITY;
    while let Some((line_no, l)) = lines.next_line()? {
        let mut fields = 0;
        for (i, field) in l.split(',').enumerate() {
            fields = i + 1;
            if i > last_needed {
                break;
            }
            let s = slot[i];
            if s != usize::MAX {
                row[s] = parse_value(path, line_no, &header[i], field)?;
            }
        }
        if fields <= last_needed {
            return Err(Error::csv(
                path,
                line_no,
                Some(&header[fields.min(header.len() - 1)]),
                format!("row has {fields} fields, the header {}", header.len()),
            ));
        }
        let t = row[0];
        if t <= prev_t {
            return Err(Error::csv(
                path,
                line_no,
                Some("t"),
                format!("time {t} does not increase (previous {prev_t})"),
            ));
        }
        prev_t = t;
        out.t.push(t);
        out.values.extend(row[1..].iter().map(|v| v * scale));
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
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let f = File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        write(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, &e)
    })
}

/// Appends the shortest decimal representation of `x` that reads back to the same `f64`
/// (positional for 1e-5 ≤ |x| < 1e16, exponent form otherwise, so no value prints hundreds of
/// digits).
pub fn push_f64(out: &mut String, x: f64) {
    use std::fmt::Write as _;
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
}

/// The kinematics CSV header (FORMATS.md), plus the optional `quality` column.
pub const KINEMATICS_HEADER: &str =
    "t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag";

/// Writes a kinematics CSV atomically, every value at full precision.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_kinematics(path: &Path, k: &Kinematics) -> Result<(), Error> {
    write_atomic(path, |w| write_kinematics_to(w, k))
}

/// Writes a kinematics CSV to any writer.
///
/// # Errors
/// The writer's I/O errors.
pub fn write_kinematics_to(w: &mut impl Write, k: &Kinematics) -> std::io::Result<()> {
    let quality = k.quality.as_ref();
    writeln!(
        w,
        "{KINEMATICS_HEADER}{}",
        if quality.is_some() { ",quality" } else { "" }
    )?;
    let mut line = String::with_capacity(512);
    for i in 0..k.t.len() {
        line.clear();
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
        for (j, v) in vals.iter().enumerate() {
            if j > 0 {
                line.push(',');
            }
            push_f64(&mut line, *v);
        }
        if let Some(q) = quality {
            line.push(',');
            push_f64(&mut line, q[i]);
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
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
