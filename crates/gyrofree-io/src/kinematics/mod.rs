//! The kinematics CSV of FORMATS.md: what `reconstruct` writes and `simulate --truth` writes.

use crate::Error;
use crate::atomic::Outputs;
use crate::error::{find_column, require_column};
use crate::number::push_row;
use gyrofree_record::Kinematics;
use gyrofree_so3::Vec3;
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};

/// Longest line accepted, bytes.
const MAX_LINE: u64 = 256 << 20;

/// Line-by-line CSV reading with `#` comments, optional CRLF and 1-based line numbers.
pub(crate) struct CsvLines<R> {
    reader: R,
    buf: String,
    line: usize,
    path: PathBuf,
}

impl<R: BufRead> CsvLines<R> {
    pub(crate) fn new(reader: R, path: &Path) -> Self {
        Self {
            reader,
            buf: String::with_capacity(512),
            line: 0,
            path: path.to_owned(),
        }
    }

    /// The next non-comment, non-blank line (without its line ending) with its 1-based number, or
    /// `None` at the end.
    pub(crate) fn next_line(&mut self) -> Result<Option<(usize, &str)>, Error> {
        loop {
            self.buf.clear();
            let n = (&mut self.reader)
                .take(MAX_LINE + 1)
                .read_line(&mut self.buf)
                .map_err(|e| {
                    Error::csv(&self.path, self.line + 1, None, format!("cannot read: {e}"))
                })?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            if n as u64 > MAX_LINE {
                return Err(Error::csv(
                    &self.path,
                    self.line,
                    None,
                    format!("line longer than {} MB", MAX_LINE >> 20),
                ));
            }
            let mut l = self.buf.trim_end_matches(['\n', '\r']);
            if self.line == 1 {
                // A UTF-8 byte-order mark (Excel writes one) is not part of the first column.
                l = l.strip_prefix('\u{feff}').unwrap_or(l);
            }
            if l.trim().is_empty() || l.starts_with('#') {
                continue;
            }
            // Re-borrow: the trimmed slice of the buffer.
            let start = self.buf.len() - self.buf.trim_start_matches('\u{feff}').len();
            let start = if self.line == 1 { start } else { 0 };
            let len = l.len();
            return Ok(Some((self.line, &self.buf[start..start + len])));
        }
    }
}

/// The kinematics CSV header (FORMATS.md); an optional `quality` column may follow.
pub const KINEMATICS_HEADER: &str =
    "t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag";

/// The standard-deviation columns (`reconstruct --uncertainty`), after `quality` when both are
/// present.
pub const SD_COLUMNS: [&str; 9] = [
    "omega_x_sd",
    "omega_y_sd",
    "omega_z_sd",
    "alpha_x_sd",
    "alpha_y_sd",
    "alpha_z_sd",
    "acc_x_sd",
    "acc_y_sd",
    "acc_z_sd",
];

/// Rows formatted per block (≈ 0.6 MB of text: a block and the one being written stay in the
/// caches).
const WRITE_BLOCK: usize = 2048;

/// Writes a kinematics CSV atomically, every value at full precision (see
/// [`write_kinematics_to`] for how rows are formatted and written).
///
/// # Errors
/// [`Error::NonFinite`] naming the line and quantity when a value is not finite (nothing is
/// written); [`Error::Io`] naming the file.
pub fn write_kinematics(path: &Path, k: &Kinematics) -> Result<(), Error> {
    let mut out = Outputs::new();
    stage_kinematics(&mut out, path, k)?;
    out.commit()
}

/// [`write_kinematics`] into a set of outputs renamed together.
///
/// # Errors
/// As [`write_kinematics`].
pub fn stage_kinematics(outputs: &mut Outputs, path: &Path, k: &Kinematics) -> Result<(), Error> {
    if !matches!(
        crate::atomic::resolve(path)?,
        crate::atomic::Target::File(_)
    ) {
        // Standard output and devices are written directly: nothing before the whole check.
        check_finite_kinematics(path, k, 0..k.t.len())?;
        return outputs.stage(path, |w| write_kinematics_to(w, k));
    }
    // A file is written to a temporary: each block is checked by the thread that formats it,
    // and a non-finite value stops the writing and removes the temporary.
    let check = |rows| check_finite_kinematics(path, k, rows);
    let mut refused = None;
    let staged = outputs.stage(path, |w| match write_rows(w, k, Some(&check)) {
        Ok(()) => Ok(()),
        Err(WriteError::Io(e)) => Err(e),
        Err(WriteError::Refused(e)) => {
            refused = Some(e);
            Err(std::io::Error::other("a value is not finite"))
        }
    });
    match refused {
        Some(e) => Err(e),
        None => staged,
    }
}

/// Writes a kinematics CSV to any writer. Values are written as they are (non-finite ones as
/// `NaN`/`inf`); [`write_kinematics`] checks them first.
///
/// Rows are formatted in blocks by two threads that take turns at the writer: while one writes
/// its block (the kernel's copy into the page cache), the other formats the next, so both cores
/// work and the blocks reach the writer in order.
///
/// # Errors
/// The writer's I/O errors (the first one; nothing is written after it).
pub fn write_kinematics_to(w: &mut (impl Write + Send), k: &Kinematics) -> std::io::Result<()> {
    write_rows(w, k, None).map_err(|e| match e {
        WriteError::Io(e) => e,
        WriteError::Refused(e) => std::io::Error::other(e.to_string()),
    })
}

/// Why [`write_rows`] stopped.
enum WriteError {
    Io(std::io::Error),
    /// The check refused a block's rows.
    Refused(Error),
}

/// A check of rows before they are written.
type RowCheck<'c> = &'c (dyn Fn(std::ops::Range<usize>) -> Result<(), Error> + Sync);

/// [`write_kinematics_to`], each block passed through `check` (when given) before it is
/// written: the first block refused stops the writing, so no row after it is written either.
fn write_rows(
    w: &mut (impl Write + Send),
    k: &Kinematics,
    check: Option<RowCheck<'_>>,
) -> Result<(), WriteError> {
    let n = k.t.len();
    let checked = |rows: std::ops::Range<usize>| check.map_or(Ok(()), |c| c(rows));
    let io = WriteError::Io;
    w.write_all(KINEMATICS_HEADER.as_bytes()).map_err(io)?;
    if k.quality.is_some() {
        w.write_all(b",quality").map_err(io)?;
    }
    if k.sd.is_some() {
        for c in SD_COLUMNS {
            w.write_all(b",").map_err(io)?;
            w.write_all(c.as_bytes()).map_err(io)?;
        }
    }
    w.write_all(b"\n").map_err(io)?;
    let blocks = n.div_ceil(WRITE_BLOCK);
    let rows = |b: usize| b * WRITE_BLOCK..((b + 1) * WRITE_BLOCK).min(n);
    if blocks <= 1 {
        checked(0..n).map_err(WriteError::Refused)?;
        let mut text = Vec::new();
        format_kinematics_rows(k, 0..n, &mut text);
        return w.write_all(&text).map_err(io);
    }
    // Both threads check and format a block, then take turns at the writer.
    let mut texts = [(); 2].map(|()| Vec::with_capacity(WRITE_BLOCK * 320));
    let [a, b] = &mut texts;
    crate::ordered::in_order(
        blocks,
        w,
        [a, b],
        |block, text: &mut Vec<u8>| {
            text.clear();
            let verdict = checked(rows(block));
            if verdict.is_ok() {
                format_kinematics_rows(k, rows(block), text);
            }
            verdict
        },
        |w, verdict, text| {
            verdict.map_err(WriteError::Refused)?;
            w.write_all(text).map_err(WriteError::Io)
        },
    )
}

/// The first non-finite value of `k` in `rows`, as the error of writing it to `path`.
fn check_finite_kinematics(
    path: &Path,
    k: &Kinematics,
    rows: std::ops::Range<usize>,
) -> Result<(), Error> {
    let bad = |quantity: &'static str, i: usize| {
        Err(Error::NonFinite {
            path: path.to_owned(),
            line: i + 2,
            t: k.t.get(i).copied().unwrap_or(f64::NAN),
            quantity,
        })
    };
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    // One pass without early exit first (it vectorises); the offender's line only when there is
    // one.
    let nf = |x: f64| !x.is_finite();
    let nf3 = |a: bool, v: &Vec3| a | nf(v.x) | nf(v.y) | nf(v.z);
    let r = rows.clone();
    let any = k.t[r.clone()].iter().fold(false, |a, &x| a | nf(x))
        || k.omega[r.clone()].iter().fold(false, nf3)
        || k.alpha[r.clone()].iter().fold(false, nf3)
        || k.acc[r.clone()].iter().fold(false, nf3)
        || k.orientation[r.clone()]
            .iter()
            .fold(false, |a, q| a | nf(q[0]) | nf(q[1]) | nf(q[2]) | nf(q[3]))
        || k.quality
            .iter()
            .flat_map(|q| &q[r.clone()])
            .fold(false, |a, &x| a | nf(x))
        || k.sd.iter().any(|s| {
            [&s.omega, &s.alpha, &s.acc]
                .iter()
                .any(|v| v[r.clone()].iter().fold(false, nf3))
        });
    if !any {
        return Ok(());
    }
    for i in rows {
        if !k.t[i].is_finite() {
            return bad("t", i);
        }
        if !finite(&k.omega[i]) {
            return bad("omega", i);
        }
        if !finite(&k.alpha[i]) {
            return bad("alpha", i);
        }
        if k.orientation[i].iter().any(|x| !x.is_finite()) {
            return bad("orientation", i);
        }
        if !finite(&k.acc[i]) {
            return bad("acc", i);
        }
        if k.quality.as_ref().is_some_and(|q| !q[i].is_finite()) {
            return bad("quality", i);
        }
        if let Some(s) = &k.sd {
            for (v, name) in [
                (&s.omega, "omega_sd"),
                (&s.alpha, "alpha_sd"),
                (&s.acc, "acc_sd"),
            ] {
                if !finite(&v[i]) {
                    return bad(name, i);
                }
            }
        }
    }
    Ok(())
}

fn format_kinematics_rows(k: &Kinematics, rows: std::ops::Range<usize>, out: &mut Vec<u8>) {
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
        let mut row = [0.0; 25];
        row[..15].copy_from_slice(&vals);
        let mut len = 15;
        if let Some(q) = quality {
            row[15] = q[i];
            len = 16;
        }
        if let Some(s) = &k.sd {
            for (j, v) in [s.omega[i], s.alpha[i], s.acc[i]].iter().enumerate() {
                row[len + 3 * j..len + 3 * j + 3].copy_from_slice(v.as_slice());
            }
            len += 9;
        }
        push_row(out, &row[..len]);
    }
}

mod rows;
use rows::RowParser;

/// Reads a kinematics CSV (the columns of FORMATS.md in any order, and `quality` and the nine
/// `_sd` columns when present; others ignored).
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
        let i = require_column(&header, n, path, header_line)?;
        slot[i] = j;
    }
    // The optional quality column (`reconstruct --quality`), the 16th value of a row.
    let quality = header.iter().position(|h| h == "quality");
    if let Some(qi) = quality {
        slot[qi] = 15;
    }
    // The standard deviations: all nine or none.
    let sd_at: Vec<Option<usize>> = SD_COLUMNS
        .iter()
        .map(|c| header.iter().position(|h| h == c))
        .collect();
    let has_sd = sd_at.iter().any(Option::is_some);
    if has_sd {
        for (j, c) in SD_COLUMNS.iter().enumerate() {
            let i = require_column(&header, c, path, header_line)?;
            slot[i] = 16 + j;
        }
    }
    let needed = names.len() + usize::from(quality.is_some()) + if has_sd { 9 } else { 0 };
    let mut sd = gyrofree_record::StandardDeviations::default();
    let mut k = Kinematics {
        source: Some(path.to_owned()),
        ..Kinematics::default()
    };
    let mut q_values = Vec::new();
    let parser = RowParser {
        path,
        header: &header,
        slot: &slot,
        needed,
    };
    parser.read(&mut lines, |line_no, row| {
        k.lines.push(k.t.len(), line_no);
        k.t.push(row[0]);
        k.omega.push(Vec3::new(row[1], row[2], row[3]));
        k.alpha.push(Vec3::new(row[4], row[5], row[6]));
        k.orientation.push([row[7], row[8], row[9], row[10]]);
        k.acc.push(Vec3::new(row[11], row[12], row[13]));
        if quality.is_some() {
            q_values.push(row[15]);
        }
        if has_sd {
            sd.omega.push(Vec3::new(row[16], row[17], row[18]));
            sd.alpha.push(Vec3::new(row[19], row[20], row[21]));
            sd.acc.push(Vec3::new(row[22], row[23], row[24]));
        }
    })?;
    k.quality = quality.map(|_| q_values);
    k.sd = has_sd.then_some(sd);
    Ok(k)
}

/// The column groups a measures file may hold.
const GROUPS: [(&str, [&str; 3]); 3] = [
    ("omega", ["omega_x", "omega_y", "omega_z"]),
    ("alpha", ["alpha_x", "alpha_y", "alpha_z"]),
    ("acc", ["acc_x", "acc_y", "acc_z"]),
];

/// Reads any CSV with a `t` column and any of the groups `omega_x..z`, `alpha_x..z`,
/// `acc_x..z` (or `acc_mag` alone): a kinematics file, or a gyroscope's record. Other columns
/// are ignored.
///
/// # Errors
/// [`Error::Io`]; [`Error::Csv`] naming the line and column (a group with only some of its
/// columns, none of the groups, a bad value, a time that does not increase).
pub fn read_series(path: &Path) -> Result<gyrofree_record::Series, Error> {
    if crate::isomme::is_test(path) {
        return crate::isomme::read_series(path);
    }
    let file = File::open(path).map_err(|e| Error::io(path, &e))?;
    let mut lines = CsvLines::new(BufReader::with_capacity(1 << 20, file), path);
    let (header_line, header): (usize, Vec<String>) = match lines.next_line()? {
        Some((n, h)) => (n, h.split(',').map(|s| s.trim().to_owned()).collect()),
        None => return Err(Error::csv(path, 1, None, "empty file: no header line")),
    };
    let find = |name: &str| find_column(&header, name, path, header_line);
    let t_col = require_column(&header, "t", path, header_line)?;
    let mut groups: [Option<[usize; 3]>; 3] = [None; 3];
    for (g, (_, names)) in GROUPS.iter().enumerate() {
        let cols = [find(names[0])?, find(names[1])?, find(names[2])?];
        match cols {
            [Some(a), Some(b), Some(c)] => groups[g] = Some([a, b, c]),
            [None, None, None] => {}
            _ => {
                let missing = names
                    .iter()
                    .zip(cols)
                    .find(|(_, c)| c.is_none())
                    .map_or("", |(n, _)| *n);
                return Err(Error::csv(
                    path,
                    header_line,
                    Some(missing),
                    "missing column in the header (the other components of its group are there)",
                ));
            }
        }
    }
    let mag_col = if groups[2].is_none() {
        find("acc_mag")?
    } else {
        None
    };
    if groups.iter().all(Option::is_none) && mag_col.is_none() {
        return Err(Error::csv(
            path,
            header_line,
            None,
            "no measures input: the header needs omega_x..z, alpha_x..z, acc_x..z or acc_mag",
        ));
    }
    // Slots: t, the three groups, acc_mag.
    let mut slot = vec![usize::MAX; header.len()];
    slot[t_col] = 0;
    for (g, cols) in groups.iter().enumerate() {
        for (c, &col) in cols.iter().flatten().enumerate() {
            slot[col] = 1 + 3 * g + c;
        }
    }
    if let Some(m) = mag_col {
        slot[m] = 10;
    }
    let needed = slot.iter().filter(|&&s| s != usize::MAX).count();
    let mut t = Vec::new();
    let mut vecs: [Vec<Vec3>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let mut mag = Vec::new();
    let parser = RowParser {
        path,
        header: &header,
        slot: &slot,
        needed,
    };
    parser.read(&mut lines, |_, row| {
        t.push(row[0]);
        for (g, cols) in groups.iter().enumerate() {
            if cols.is_some() {
                let r = &row[1 + 3 * g..4 + 3 * g];
                vecs[g].push(Vec3::new(r[0], r[1], r[2]));
            }
        }
        if mag_col.is_some() {
            mag.push(row[10]);
        }
    })?;
    let [omega, alpha, acc] = vecs;
    Ok(gyrofree_record::Series {
        t,
        omega: groups[0].map(|_| omega),
        alpha: groups[1].map(|_| alpha),
        acc: groups[2].map(|_| acc),
        acc_mag: mag_col.map(|_| mag),
        source: Some(path.to_owned()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(n: usize, quality: bool) -> Kinematics {
        let f = |i: usize, c: f64| ((i as f64) * 0.37 + c).sin() * 10f64.powi((i % 7) as i32 - 3);
        Kinematics {
            t: (0..n).map(|i| i as f64 * 5e-5).collect(),
            omega: (0..n)
                .map(|i| Vec3::new(f(i, 0.), f(i, 1.), f(i, 2.)))
                .collect(),
            alpha: (0..n)
                .map(|i| Vec3::new(f(i, 3.), f(i, 4.), f(i, 5.)))
                .collect(),
            orientation: (0..n)
                .map(|i| [f(i, 6.), f(i, 7.), f(i, 8.), f(i, 9.)])
                .collect(),
            acc: (0..n)
                .map(|i| Vec3::new(f(i, 10.), f(i, 11.), f(i, 12.)))
                .collect(),
            quality: quality.then(|| (0..n).map(|i| f(i, 13.).abs()).collect()),
            ..Kinematics::default()
        }
    }

    /// Every record length around the block size: the two threads' blocks arrive in order, and
    /// the text equals the rows formatted one after the other.
    #[test]
    fn threads_write_the_rows_in_order() {
        for n in [
            0,
            1,
            WRITE_BLOCK - 1,
            WRITE_BLOCK,
            WRITE_BLOCK + 1,
            2 * WRITE_BLOCK,
            5 * WRITE_BLOCK + 17,
        ] {
            for quality in [false, true] {
                let k = record(n, quality);
                let mut want = KINEMATICS_HEADER.as_bytes().to_vec();
                want.extend_from_slice(if quality { b",quality\n" } else { b"\n" });
                format_kinematics_rows(&k, 0..n, &mut want);
                let mut got = Vec::new();
                write_kinematics_to(&mut got, &k).unwrap();
                assert_eq!(got.len(), want.len(), "n = {n}");
                assert!(got == want, "n = {n}");
                assert_eq!(want.iter().filter(|&&b| b == b'\n').count(), n + 1);
            }
        }
    }

    /// Records around the reader's block size read back bit for bit (both readers); a bad field,
    /// a short row or a time that goes back is named by its line whichever thread parsed it,
    /// and the first of two faults in the file is the one reported, as a reader line by line
    /// would report it.
    #[test]
    fn block_reading_keeps_file_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("kin.csv");
        let block = 8192;
        for n in [1, 1023, 1024, block - 1, block, block + 1, 2 * block + 3000] {
            let k = record(n, n % 2 == 0);
            write_kinematics(&path, &k).unwrap();
            let back = read_kinematics(&path).unwrap();
            assert_eq!(
                (back.t == k.t, back.omega == k.omega),
                (true, true),
                "n = {n}"
            );
            assert_eq!((back.acc == k.acc, back.quality == k.quality), (true, true));
            assert_eq!(back.lines.describe(n - 1), format!("line {}", n + 1));
            let series = read_series(&path).unwrap();
            assert_eq!(series.alpha.as_ref(), Some(&k.alpha));
        }
        let n = 2 * block + 3000;
        write_kinematics(&path, &record(n, false)).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let with = |edits: &[(usize, String)]| {
            let mut l: Vec<String> = lines.iter().map(|s| (*s).to_owned()).collect();
            for (at, new) in edits {
                l[*at] = new.clone();
            }
            std::fs::write(&path, l.join("\n") + "\n").unwrap();
        };
        let bad_field = |at: usize| lines[at].replacen(',', ",x", 1);
        let short = |at: usize| lines[at].split(',').take(5).collect::<Vec<_>>().join(",");
        let back_in_time =
            |at: usize| lines[at].replacen(lines[at].split(',').next().unwrap(), "0", 1);
        // Lines (1-based): the header is line 1, row r is line r + 1.
        for (edits, want) in [
            (
                vec![(6000, bad_field(6000))],
                "line 6001, column \"omega_x\"",
            ),
            (
                vec![(block + 6000, short(block + 6000))],
                "line 14193, column \"alpha_y\": row has 5 fields",
            ),
            (
                vec![(300, back_in_time(300)), (6000, bad_field(6000))],
                "line 301, column \"t\": time 0 does not increase",
            ),
            (
                vec![(5000, bad_field(5000)), (7000, back_in_time(7000))],
                "line 5001, column \"omega_x\"",
            ),
        ] {
            with(&edits);
            let e = read_kinematics(&path).unwrap_err().to_string();
            assert!(e.contains(want), "{e} lacks {want}");
            let e = read_series(&path).unwrap_err().to_string();
            assert!(e.contains(want), "series: {e} lacks {want}");
        }
    }

    /// The nine `_sd` columns follow `quality` and read back bit for bit; a file with only some
    /// of them is refused naming the first missing one; a non-finite sd refuses the file.
    #[test]
    fn standard_deviations_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("kin.csv");
        for quality in [false, true] {
            let mut k = record(40, quality);
            let f = |i: usize, c: f64| ((i as f64) * 0.11 + c).cos().abs() * 1e-3;
            k.sd = Some(gyrofree_record::StandardDeviations {
                omega: (0..40)
                    .map(|i| Vec3::new(f(i, 0.), f(i, 1.), f(i, 2.)))
                    .collect(),
                alpha: (0..40)
                    .map(|i| Vec3::new(f(i, 3.), f(i, 4.), f(i, 5.)))
                    .collect(),
                acc: (0..40)
                    .map(|i| Vec3::new(f(i, 6.), f(i, 7.), f(i, 8.)))
                    .collect(),
            });
            write_kinematics(&path, &k).unwrap();
            let text = std::fs::read_to_string(&path).unwrap();
            let header = text.lines().next().unwrap();
            let want = format!(
                "{KINEMATICS_HEADER}{}{}",
                if quality { ",quality" } else { "" },
                SD_COLUMNS.map(|c| format!(",{c}")).concat()
            );
            assert_eq!(header, want);
            let back = read_kinematics(&path).unwrap();
            assert_eq!(back.sd, k.sd);
            assert_eq!(back.quality, k.quality);
            // Drop the alpha_y_sd column: refused, naming it.
            let cut: String = text
                .lines()
                .map(|l| {
                    let mut f: Vec<&str> = l.split(',').collect();
                    let at = f.len() - 5;
                    f.remove(at);
                    f.join(",") + "\n"
                })
                .collect();
            std::fs::write(&path, cut).unwrap();
            let e = read_kinematics(&path).unwrap_err().to_string();
            assert!(e.contains("alpha_y_sd"), "{e}");
            k.sd.as_mut().unwrap().acc[7].x = f64::NAN;
            let e = write_kinematics(&path, &k).unwrap_err().to_string();
            assert!(e.contains("line 9") && e.contains("acc_sd"), "{e}");
        }
    }

    /// A non-finite value anywhere refuses the whole file: the error names the first one in
    /// the file (whichever thread met it), nothing is written, an existing file is untouched;
    /// to a device the check comes before any byte.
    #[test]
    fn a_non_finite_value_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("kin.csv");
        std::fs::write(&path, "previous\n").unwrap();
        let n = 9 * WRITE_BLOCK + 5;
        for bad_rows in [
            vec![0],
            vec![3 * WRITE_BLOCK + 7],
            vec![5 * WRITE_BLOCK + 1, 2 * WRITE_BLOCK + 9],
            vec![n - 1],
        ] {
            let mut k = record(n, true);
            for &r in &bad_rows {
                k.alpha[r].y = f64::NAN;
            }
            k.quality.as_mut().unwrap()[bad_rows[0]] = f64::INFINITY;
            let first = *bad_rows.iter().min().unwrap();
            let e = write_kinematics(&path, &k).unwrap_err().to_string();
            let want = format!(
                "line {} (t = {} s): alpha is not finite; nothing was written",
                first + 2,
                gyrofree_record::describe_time(k.t[first])
            );
            assert!(e.contains(&want), "{e}, want {want}");
            assert_eq!(std::fs::read_to_string(&path).unwrap(), "previous\n");
            let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
            assert_eq!(left.len(), 1, "a temporary was left: {left:?}");
            let e = write_kinematics(Path::new("/dev/null"), &k)
                .unwrap_err()
                .to_string();
            assert!(e.contains(&want), "{e}");
        }
        write_kinematics(&path, &record(n, true)).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), n + 1);
    }

    /// A writer that fails after some bytes: the first error comes back, nothing is written
    /// after it, and neither thread waits forever for a turn.
    #[test]
    fn the_first_write_error_is_returned() {
        struct Failing {
            written: usize,
            limit: usize,
            calls_after_error: usize,
        }
        impl Write for Failing {
            fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
                if self.written >= self.limit {
                    self.calls_after_error += 1;
                    return Err(std::io::Error::other(format!(
                        "disk full at {}",
                        self.written
                    )));
                }
                let n = buf.len().min(self.limit - self.written);
                self.written += n;
                Ok(n)
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let k = record(7 * WRITE_BLOCK, false);
        for limit in [10, 500_000, 1_500_000] {
            let mut w = Failing {
                written: 0,
                limit,
                calls_after_error: 0,
            };
            let e = write_kinematics_to(&mut w, &k).unwrap_err();
            assert_eq!(e.to_string(), format!("disk full at {limit}"));
            assert_eq!(w.calls_after_error, 1, "limit {limit}");
        }
    }
}
