//! A channel file parsed as it is read: no channel file is ever held in memory, only its
//! values, and every cap ([`MAX_CHANNEL_FILE`], [`MAX_CHANNEL_SAMPLES`], [`MAX_HEADER_LINE`],
//! [`MAX_KEYS_FILE`] for the header) is checked while reading, so a zip entry that expands to
//! gigabytes costs at most the cap's worth of values.

use super::{
    ChannelFile, Entry, Error, MAX_CHANNEL_FILE, MAX_CHANNEL_SAMPLES, MAX_HEADER_LINE,
    MAX_KEYS_FILE, Path, PathBuf, Read, decode, find, format_err, long_line, mme_err, parse_fast,
    parse_keys, quote,
};
use std::io::BufRead;

/// Where a channel file is: opened by whichever thread parses it (a zip archive is opened again
/// there, so that channels of one archive can be parsed side by side).
#[derive(Debug, Clone)]
pub(super) enum ChannelSource {
    /// A file in a test's `Channel/` folder.
    File(PathBuf),
    /// An entry of a zip archive.
    Zip {
        /// The archive.
        archive: PathBuf,
        /// The entry's full name in it.
        entry: String,
    },
}

impl ChannelSource {
    /// Opens and parses the channel file; `shown` is its name in messages, `code` its `.chn`
    /// code.
    ///
    /// # Errors
    /// As [`parse_channel`]; [`Error::Io`] naming the file when it cannot be opened.
    pub(super) fn parse(&self, shown: PathBuf, code: &str) -> Result<ChannelFile, Error> {
        match self {
            Self::File(p) => {
                let f = std::fs::File::open(p).map_err(|e| Error::io(p, &e))?;
                parse_channel(shown, code, f)
            }
            Self::Zip { archive, entry } => {
                let f = std::fs::File::open(archive).map_err(|e| Error::io(archive, &e))?;
                let mut zip = zip::ZipArchive::new(f)
                    .map_err(|e| format_err(archive, format!("not a readable zip archive: {e}")))?;
                let r = zip
                    .by_name(entry)
                    .map_err(|e| format_err(&shown, e.to_string()))?;
                parse_channel(shown, code, r)
            }
        }
    }
}

/// A channel file's reader: buffered, and stopping one byte past [`MAX_CHANNEL_FILE`].
type Capped<R> = std::io::BufReader<std::io::Take<R>>;

/// One line (its end included) read into `buf` (cleared first): the bytes read, 0 at the end.
/// A line longer than [`MAX_HEADER_LINE`] is refused naming `file` and `line` — it is never
/// read whole — and so is the line that reaches past [`MAX_CHANNEL_FILE`].
fn read_line<R: Read>(
    r: &mut Capped<R>,
    buf: &mut Vec<u8>,
    file: &Path,
    line: usize,
) -> Result<usize, Error> {
    buf.clear();
    let limit = MAX_HEADER_LINE as u64 + 2;
    let n = r
        .by_ref()
        .take(limit)
        .read_until(b'\n', buf)
        .map_err(|e| Error::io(file, &e))?;
    if r.get_ref().limit() == 0 && r.buffer().is_empty() {
        // All of the cap and one byte more consumed: the file is larger than the cap.
        return Err(format_err(
            file,
            format!(
                "larger than {} MB, the cap for a channel file (reading stopped there)",
                MAX_CHANNEL_FILE >> 20
            ),
        ));
    }
    let body = buf.strip_suffix(b"\n").unwrap_or(buf);
    let body = body.strip_suffix(b"\r").unwrap_or(body);
    if body.len() > MAX_HEADER_LINE {
        return Err(long_line(file, line, body));
    }
    Ok(n)
}

/// Parses a channel file from `r` as it is read: the header's `Key :Value` lines up to the
/// first line without `:`, then one value per line (bytes parsed directly: values are ASCII).
///
/// # Errors
/// [`Error::Csv`] naming `file` and the line for a value that is not a number, a missing or
/// malformed header key (`Time of first sample`, `Sampling interval`, `Number of samples`), a
/// sample count that differs from the header's, a line past [`MAX_HEADER_LINE`] or a channel past
/// [`MAX_CHANNEL_SAMPLES`]; [`Error::Io`] naming `file` for a read error or a file past
/// [`MAX_CHANNEL_FILE`] (reading stops there).
pub(super) fn parse_channel(
    file: PathBuf,
    chn_code: &str,
    r: impl Read,
) -> Result<ChannelFile, Error> {
    let mut r: Capped<_> = std::io::BufReader::with_capacity(1 << 16, r.take(MAX_CHANNEL_FILE + 1));
    let mut line = Vec::new();
    let mut header_bytes = Vec::new();
    let mut line_no = 0;
    let mut data_line = None;
    // The header: lines up to the first non-blank line without ':'.
    while read_line(&mut r, &mut line, &file, line_no + 1)? > 0 {
        line_no += 1;
        let blank = line.iter().all(u8::is_ascii_whitespace);
        if !blank && !line.contains(&b':') {
            data_line = Some(line_no);
            break;
        }
        if (header_bytes.len() + line.len()) as u64 > MAX_KEYS_FILE {
            return Err(mme_err(
                &file,
                line_no,
                None,
                format!(
                    "a header larger than {} MB, the cap for a channel file's keys",
                    MAX_KEYS_FILE >> 20
                ),
            ));
        }
        header_bytes.extend_from_slice(&line);
    }
    let header_text = decode(&header_bytes);
    drop(header_bytes);
    let (header, _) = parse_keys(&header_text, false);
    let key = |k: &str| find(&header, k);
    let code = key("Channel code").map_or(chn_code.to_owned(), |e| e.value.clone());
    let unit = key("Unit").map_or(String::new(), |e| e.value.clone());
    let reference = key("Reference channel")
        .map(|e| e.value.clone())
        .filter(|v| {
            !v.eq_ignore_ascii_case("implicit")
                && !v.is_empty()
                && !v.eq_ignore_ascii_case("novalue")
        });
    let (t0, dt) = times_of(&file, &header, reference.as_ref())?;
    let declared = key("Number of samples");
    let expected = declared
        .map(|n| {
            n.value.trim().parse::<usize>().map_err(|_| {
                mme_err(
                    &file,
                    n.line,
                    Some("Number of samples"),
                    format!("cannot read {}", quote(&n.value)),
                )
            })
        })
        .transpose()?;
    let first_line = data_line.unwrap_or(line_no + 1);
    let (values, missing) = if data_line.is_some() {
        read_values(&mut r, &mut line, &file, first_line, expected)?
    } else {
        (Vec::new(), None)
    };
    if let (Some(want), Some(n)) = (expected, declared)
        && want != values.len()
    {
        return Err(mme_err(
            &file,
            n.line,
            Some("Number of samples"),
            format!(
                "the header says {want} samples, the file has {}",
                values.len()
            ),
        ));
    }
    Ok(ChannelFile {
        code,
        header,
        unit,
        t0,
        dt,
        values,
        missing,
        file,
        first_line,
        reference,
    })
}

/// A header key's value as a finite number (`None`: absent or NOVALUE); an error naming the
/// key's line when it is not a number.
fn header_number(file: &Path, header: &[Entry], k: &str) -> Result<Option<f64>, Error> {
    find(header, k)
        .filter(|e| !e.value.eq_ignore_ascii_case("novalue"))
        .map(|e| {
            e.value
                .trim_start_matches(':')
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    mme_err(
                        file,
                        e.line,
                        Some(k),
                        format!("cannot read {} as a number", quote(&e.value)),
                    )
                })
        })
        .transpose()
}

/// The channel's implicit times: `(time of first sample, sampling interval)`, NaN for both
/// when the channel names a reference channel (its times are that one's).
fn times_of(
    file: &Path,
    header: &[Entry],
    reference: Option<&String>,
) -> Result<(f64, f64), Error> {
    let t0 = header_number(file, header, "Time of first sample")?;
    let dt = header_number(file, header, "Sampling interval")?;
    Ok(match (t0, dt, reference) {
        (Some(t0), Some(dt), _) if dt > 0.0 => (t0, dt),
        (_, Some(dt), None) if dt <= 0.0 => {
            let e = find(header, "Sampling interval").map_or(0, |e| e.line);
            return Err(mme_err(
                file,
                e,
                Some("Sampling interval"),
                format!("{dt} is not positive"),
            ));
        }
        (_, _, Some(_)) => (f64::NAN, f64::NAN),
        _ => {
            let missing = if t0.is_none() {
                "Time of first sample"
            } else {
                "Sampling interval"
            };
            return Err(mme_err(
                file,
                1,
                Some(missing),
                "missing key (needed for implicit times)",
            ));
        }
    })
}

/// The values of a channel's data lines, the first (`first_line`) already in `line`: NaN for
/// NOVALUE (the first such line returned too), else finite numbers, at most
/// [`MAX_CHANNEL_SAMPLES`]. Trusts no declared count (`expected`): reserves at most a million
/// values up front (`Number of samples :99999999999` reserves nothing large); the vector grows
/// with the lines actually read.
fn read_values<R: Read>(
    r: &mut Capped<R>,
    line: &mut Vec<u8>,
    file: &Path,
    first_line: usize,
    expected: Option<usize>,
) -> Result<(Vec<f64>, Option<usize>), Error> {
    let mut values = Vec::with_capacity(expected.unwrap_or(0).min(1 << 20));
    let mut missing = None;
    let mut at = first_line;
    loop {
        let v = line.trim_ascii();
        if !v.is_empty() {
            if values.len() >= MAX_CHANNEL_SAMPLES {
                return Err(mme_err(
                    file,
                    at,
                    None,
                    format!("more than {MAX_CHANNEL_SAMPLES} samples, the cap for a channel"),
                ));
            }
            if values.len() == values.capacity() {
                // Doubling, but never past the cap: a channel's values never hold more
                // than MAX_CHANNEL_SAMPLES of room.
                let room = values
                    .len()
                    .max(1 << 10)
                    .min(MAX_CHANNEL_SAMPLES - values.len());
                values.reserve_exact(room);
            }
            values.push(value(v, file, at, &mut missing)?);
        }
        at += 1;
        if read_line(r, line, file, at)? == 0 {
            break;
        }
    }
    Ok((values, missing))
}

/// The value of a data line `v` (trimmed, not empty) at `line`: NaN for NOVALUE (its first line
/// kept in `missing`), else a finite number.
fn value(v: &[u8], file: &Path, line: usize, missing: &mut Option<usize>) -> Result<f64, Error> {
    if let Some(x) = parse_fast(v) {
        return Ok(x);
    }
    if v.eq_ignore_ascii_case(b"novalue") {
        missing.get_or_insert(line);
        return Ok(f64::NAN);
    }
    std::str::from_utf8(v)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|x| x.is_finite())
        .ok_or_else(|| {
            mme_err(
                file,
                line,
                None,
                format!(
                    "cannot read {} as a number",
                    quote(&String::from_utf8_lossy(v))
                ),
            )
        })
}
