//! DTS SLICEWare CSV exports (FORMATS.md "DTS SLICEWare CSV exports"): a header block of rows
//! `key,value per channel,…` from `Headers` to `Data Starts Here`, the column heading
//! `Time,Chan 0:<S/N>,…`, then one row per sample (times in s). Each channel carries its own unit,
//! filter class and, for values in counts, its zero and scale.

use crate::Error;
use crate::number::quote;
use gyrofree_array::ArrayGeometry;
use gyrofree_record::Readings;
use std::path::Path;

/// The first field of a DTS export's first line.
const FIRST_KEY: &str = "Headers";
/// The row that ends the header block.
const DATA_STARTS: &str = "Data Starts Here";
/// The longest header block read, in lines.
const MAX_HEADER_LINES: usize = 1000;

/// An error of the header block at `line`, in `row` when one is to blame.
fn dts_error(path: &Path, line: usize, row: Option<&str>, message: impl Into<String>) -> Error {
    Error::Dts {
        path: path.to_owned(),
        line,
        row: row.map(ToOwned::to_owned),
        message: message.into(),
    }
}

/// Standard gravity, m/s² per g.
const G: f64 = 9.80665;

/// `true` when `path` is a regular file whose first line starts with the field `Headers` (a UTF-8
/// byte order mark allowed): a DTS SLICEWare CSV export. Only the first bytes are read; other
/// files (FIFOs, standard input) are never sniffed.
#[must_use]
pub fn is_dts(path: &Path) -> bool {
    use std::io::Read;
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut head = [0u8; 16];
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) | Err(_) => break,
            Ok(k) => n += k,
        }
    }
    let bytes = head[..n]
        .strip_prefix(b"\xEF\xBB\xBF")
        .unwrap_or(&head[..n]);
    bytes.starts_with(FIRST_KEY.as_bytes())
        && matches!(
            bytes.get(FIRST_KEY.len()),
            Some(b',' | b'\r' | b'\n') | None
        )
}

/// What a channel's `Engineering Unit` says.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unit {
    /// An acceleration, m/s² per unit.
    Acceleration(f64),
    /// An angular rate, rad/s per unit.
    Rate(f64),
    /// ADC counts: engineering units are `(counts − zero) × scale`.
    Counts,
}

/// A unit's text (trimmed, any case) as a [`Unit`].
fn unit(text: &str) -> Option<Unit> {
    let t = text.trim().to_ascii_lowercase();
    Some(match t.as_str() {
        "g" | "gs" | "g's" => Unit::Acceleration(G),
        "m/s^2" | "m/s2" | "m/s²" | "m/sec^2" | "m/sec2" | "msec2" => Unit::Acceleration(1.0),
        "deg/sec" | "deg/s" | "°/s" | "dps" | "deg/sec." => {
            Unit::Rate(std::f64::consts::PI / 180.0)
        }
        "rad/s" | "rad/sec" => Unit::Rate(1.0),
        "counts" | "count" | "cnts" | "cnt" | "adc" => Unit::Counts,
        _ => return None,
    })
}

/// One channel of a DTS export.
#[derive(Debug, Clone, PartialEq)]
pub struct DtsChannel {
    /// Its column heading (`Chan 3:6DX1234-AC3`).
    pub heading: String,
    /// `ISO Channel Code` (empty when the export has no such row).
    pub iso_code: String,
    /// `Channel Description` (empty when none).
    pub description: String,
    /// `Engineering Unit`, trimmed.
    pub unit: String,
    /// `Software Filter (SAE Class)`, trimmed (empty when none).
    pub software_filter: String,
    /// `Hardware AA Filter (-3dB)`, Hz, when given as a number.
    pub aa_filter: Option<f64>,
    /// `Data Zero (CNTS)` (0 when none).
    pub zero: f64,
    /// `Scale Factor (EU/CNT)` (1 when none).
    pub scale: f64,
}

impl DtsChannel {
    /// Whether the array's column name `name` names this channel: its ISO code (any case), its
    /// description or its heading.
    #[must_use]
    pub fn is_named(&self, name: &str) -> bool {
        let name = name.trim();
        (!self.iso_code.is_empty() && self.iso_code.eq_ignore_ascii_case(name))
            || (!self.description.is_empty() && self.description == name)
            || self.heading == name
    }
}

/// The header block of a DTS export.
#[derive(Debug, Clone, PartialEq)]
pub struct DtsHeader {
    /// `Test ID` (empty when none).
    pub test_id: String,
    /// `Sample Rate (Hz)`.
    pub sample_rate: f64,
    /// The channels, in the file's order.
    pub channels: Vec<DtsChannel>,
    /// The line of the column heading (1-based); data rows follow it.
    pub heading_line: usize,
    /// The lines of the `Engineering Unit` and `Sample Rate (Hz)` rows, for messages.
    pub unit_line: usize,
    /// See `unit_line`.
    pub rate_line: usize,
}

/// The fields of a CSV line, trimmed, with empty trailing fields (trailing commas) dropped.
fn fields(line: &str) -> Vec<&str> {
    let mut f: Vec<&str> = line.split(',').map(str::trim).collect();
    while f.len() > 1 && f.last().is_some_and(|s| s.is_empty()) {
        f.pop();
    }
    f
}

/// Splits the first `n` lines off `text` one at a time: `(line number, line without its end,
/// the byte offset after it)`.
fn lines_with_offsets(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8], usize)> {
    let mut pos = 0;
    let mut no = 0;
    std::iter::from_fn(move || {
        if pos >= bytes.len() {
            return None;
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |e| pos + e);
        let line = &bytes[pos..end];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        pos = (end + 1).min(bytes.len());
        no += 1;
        Some((no, line, pos))
    })
}

/// Reads the header block of a DTS export (the whole file in `bytes`): the header and the byte
/// offset of the first data row.
///
/// # Errors
/// [`Error::Csv`] naming the line and row: a block with no `Data Starts Here` row or no heading
/// after it (cut), a row with another channel count than the heading, no `Sample Rate (Hz)` or
/// `Engineering Unit` row, a sample rate that is not a positive number.
pub fn read_header(path: &Path, bytes: &[u8]) -> Result<(DtsHeader, usize), Error> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut rows: Vec<(usize, String, Vec<String>)> = Vec::new();
    let mut started = false;
    let mut last_line = 0;
    for (no, line, after) in lines_with_offsets(bytes) {
        last_line = no;
        if no > MAX_HEADER_LINES {
            break;
        }
        let text = std::str::from_utf8(line)
            .map_err(|_| dts_error(path, no, None, "the DTS header is not valid UTF-8 text"))?;
        let f = fields(text);
        if !started {
            if f.first().is_some_and(|k| *k == DATA_STARTS) {
                started = true;
            } else if !text.trim().is_empty() {
                rows.push((
                    no,
                    f[0].to_owned(),
                    f[1..].iter().map(|s| (*s).to_owned()).collect(),
                ));
            }
            continue;
        }
        if text.trim().is_empty() {
            continue;
        }
        // The column heading: Time, then one per channel.
        let heading: Vec<String> = f[1..].iter().map(|s| (*s).to_owned()).collect();
        if heading.is_empty() {
            return Err(dts_error(
                path,
                no,
                None,
                "the DTS column heading (Time,Chan 0:…) names no channel",
            ));
        }
        let header = header_of(path, &rows, heading, no)?;
        return Ok((header, after));
    }
    let what = if started {
        "the DTS export ends after its Data Starts Here row: no column heading (Time,Chan 0:…), no data"
    } else {
        "the DTS header block is cut: no Data Starts Here row"
    };
    Err(dts_error(path, last_line.max(1), None, what))
}

/// The header of the block's `rows` (line, key, per-channel values) and the `heading`'s channels.
fn header_of(
    path: &Path,
    rows: &[(usize, String, Vec<String>)],
    heading: Vec<String>,
    heading_line: usize,
) -> Result<DtsHeader, Error> {
    let n = heading.len();
    let row = |key: &str| rows.iter().find(|(_, k, _)| k.eq_ignore_ascii_case(key));
    row_lengths(path, rows, n, heading_line)?;
    let per_channel = |key: &str| -> Vec<String> {
        row(key).map_or_else(
            || vec![String::new(); n],
            |(_, _, v)| {
                (0..n)
                    .map(|i| v.get(i).cloned().unwrap_or_default())
                    .collect()
            },
        )
    };
    let (sample_rate, rate_line) = sample_rate_of(path, rows, heading_line)?;
    if row("Engineering Unit").is_none() {
        return Err(dts_error(
            path,
            heading_line,
            Some("Engineering Unit"),
            "the DTS header has no Engineering Unit row: the channels' units are unknown",
        ));
    }
    let number = |key: &str, default: f64| -> Result<Vec<f64>, Error> {
        let Some((line, _, _)) = row(key) else {
            return Ok(vec![default; n]);
        };
        per_channel(key)
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if v.is_empty() {
                    return Ok(default);
                }
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        dts_error(
                            path,
                            *line,
                            Some(key),
                            format!(
                                "channel {} ({}): {} is not a number",
                                i,
                                heading[i],
                                quote(v)
                            ),
                        )
                    })
            })
            .collect()
    };
    let zero = number("Data Zero (CNTS)", 0.0)?;
    let scale = number("Scale Factor (EU/CNT)", 1.0)?;
    let iso = per_channel("ISO Channel Code");
    let description = per_channel("Channel Description");
    let unit = per_channel("Engineering Unit");
    let software = per_channel("Software Filter (SAE Class)");
    let aa = per_channel("Hardware AA Filter (-3dB)");
    let channels = (0..n)
        .map(|i| DtsChannel {
            heading: heading[i].clone(),
            iso_code: iso[i].clone(),
            description: description[i].clone(),
            unit: unit[i].clone(),
            software_filter: software[i].clone(),
            aa_filter: aa[i]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0),
            zero: zero[i],
            scale: scale[i],
        })
        .collect();
    Ok(DtsHeader {
        test_id: per_channel("Test ID").first().cloned().unwrap_or_default(),
        sample_rate,
        channels,
        heading_line,
        unit_line: row("Engineering Unit").map_or(heading_line, |r| r.0),
        rate_line,
    })
}

/// Every per-channel row of the header holds one value per channel of the `n` the column
/// heading (at `heading_line`) names (the block's first row, `Headers`, and rows that hold
/// nothing are left alone).
fn row_lengths(
    path: &Path,
    rows: &[(usize, String, Vec<String>)],
    n: usize,
    heading_line: usize,
) -> Result<(), Error> {
    for (line, key, values) in rows {
        if key == FIRST_KEY || values.is_empty() {
            continue;
        }
        if values.len() != n && values.len() > 1 {
            return Err(dts_error(
                path,
                *line,
                Some(key),
                format!(
                    "the row has {} channel values, the column heading (line {heading_line}) {n} channels",
                    values.len()
                ),
            ));
        }
    }
    Ok(())
}

/// The header's sample rate (Hz, positive) and its line.
fn sample_rate_of(
    path: &Path,
    rows: &[(usize, String, Vec<String>)],
    heading_line: usize,
) -> Result<(f64, usize), Error> {
    let row = rows
        .iter()
        .find(|(_, k, _)| k.eq_ignore_ascii_case("Sample Rate (Hz)"));
    let Some((rate_line, _, rate_values)) = row else {
        return Err(dts_error(
            path,
            heading_line,
            Some("Sample Rate (Hz)"),
            "the DTS header has no Sample Rate (Hz) row",
        ));
    };
    let sample_rate = rate_values
        .first()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| {
            dts_error(
                path,
                *rate_line,
                Some("Sample Rate (Hz)"),
                format!(
                    "{} is not a positive sample rate",
                    quote(rate_values.first().map_or("", String::as_str))
                ),
            )
        })?;
    Ok((sample_rate, *rate_line))
}

/// A channel's software filter class: `Ok(None)` for none (`NONE`, empty, `0`), `Ok(Some)` for
/// a J211 class, `Err(text)` otherwise.
fn software_class(text: &str) -> Result<Option<f64>, String> {
    match text.trim().to_ascii_uppercase().as_str() {
        "" | "NONE" | "0" | "NOVALUE" => Ok(None),
        "60" | "CFC60" | "CFC 60" => Ok(Some(60.0)),
        "180" | "CFC180" | "CFC 180" => Ok(Some(180.0)),
        "600" | "CFC600" | "CFC 600" => Ok(Some(600.0)),
        "1000" | "CFC1000" | "CFC 1000" => Ok(Some(1000.0)),
        _ => Err(text.trim().to_owned()),
    }
}

/// The channel of `header` that the array's column `name` reads, or an error naming what the
/// export holds.
fn find_channel(path: &Path, header: &DtsHeader, name: &str) -> Result<usize, Error> {
    header
        .channels
        .iter()
        .position(|c| c.is_named(name))
        .ok_or_else(|| {
            let held: Vec<String> = header
                .channels
                .iter()
                .map(|c| {
                    if c.iso_code.is_empty() {
                        c.heading.clone()
                    } else {
                        format!("{} ({})", c.iso_code, c.heading)
                    }
                })
                .collect();
            dts_error(
                path,
                header.heading_line,
                None,
                format!(
                    "the array's column {} names no channel of this DTS export (by ISO code, description or heading); it holds {}",
                    quote(name),
                    held.join(", ")
                ),
            )
        })
}

/// Reads a DTS SLICEWare CSV export for `geometry` (FORMATS.md "DTS SLICEWare CSV exports"):
/// each array column found by the channel's ISO code, description or heading; each channel
/// converted from its own unit (g, m/s², deg/s, rad/s; counts by its zero and scale, in g for
/// an `AC` ISO code and deg/s for an `AV` one); the sample rate checked against the times; the
/// accelerometer channels' software filter class declared on the readings as ISO-MME's
/// `Channel frequency class` is; a hardware anti-alias filter below the band of CFC 1000 (or of
/// the declared class), 1.65 × the class, noted. The readings stay raw: the array's gains and
/// offsets are the pipeline's to apply.
///
/// # Errors
/// [`Error::Io`]; [`Error::Csv`] naming the file, the line and the row or channel: the header's
/// ([`read_header`]), an array column no channel carries, an unknown unit or one of the wrong
/// kind for its sensor, a data row with too few fields or a value that is not a number, times
/// that do not increase, a sample rate the times contradict.
pub fn read_dts(path: &Path, geometry: &ArrayGeometry) -> Result<Readings, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    let (header, offset) = read_header(path, &bytes)?;
    let body = &bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes)[offset..];
    let unit_line = header.unit_line;
    let columns = geometry.columns();
    let rate_columns = geometry.rate_columns();
    let (k_acc, k_rate) = (columns.len(), rate_columns.len());
    let mut slot = vec![usize::MAX; header.channels.len() + 1];
    slot[0] = 0;
    let mut scales = Vec::with_capacity(k_acc + k_rate);
    // Per channel read: the DTS channel, and for counts (zero, SI per count).
    let mut counts: Vec<Option<(f64, f64)>> = Vec::with_capacity(k_acc + k_rate);
    let mut used = Vec::with_capacity(k_acc + k_rate);
    for (k, name) in columns.iter().chain(&rate_columns).enumerate() {
        let j = find_channel(path, &header, name)?;
        let c = &header.channels[j];
        let (scale, count) = scale_of(path, unit_line, c, name, k >= k_acc)?;
        if slot[j + 1] != usize::MAX {
            return Err(dts_error(
                path,
                header.heading_line,
                None,
                format!(
                    "channel {} is named by two of the array's columns",
                    c.heading
                ),
            ));
        }
        slot[j + 1] = 1 + k;
        scales.push(scale);
        counts.push(count);
        used.push(j);
    }
    let mut names = vec!["Time".to_owned()];
    names.extend(header.channels.iter().map(|c| c.heading.clone()));
    let (t, mut values, lines) =
        crate::data::parse_rows(path, names, slot, scales, body, header.heading_line + 1)?;
    let kk = k_acc + k_rate;
    for (k, count) in counts.iter().enumerate() {
        if let Some((zero, per)) = count {
            for v in values.iter_mut().skip(k).step_by(kk.max(1)) {
                *v = (*v - zero) * per;
            }
        }
    }
    check_rate(path, &header, &t)?;
    let mut readings = crate::data::assemble(geometry, t, values, k_rate, path.to_owned(), lines)
        .map_err(|e| {
        Error::io(
            path,
            &std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        )
    })?;
    let classes: Vec<(String, Result<Option<f64>, String>)> = used[..k_acc]
        .iter()
        .map(|&j| {
            let c = &header.channels[j];
            (c.heading.clone(), software_class(&c.software_filter))
        })
        .collect();
    crate::isomme::declare_classes(&mut readings, &classes);
    let band_class = readings
        .filters()
        .iter()
        .copied()
        .reduce(f64::min)
        .unwrap_or(1000.0);
    let low: Vec<String> = used
        .iter()
        .filter_map(|&j| {
            let c = &header.channels[j];
            c.aa_filter
                .filter(|&aa| aa < 1.65 * band_class)
                .map(|aa| format!("{} {aa} Hz", c.heading))
        })
        .collect();
    if !low.is_empty() {
        readings.push_note(format!(
            "the hardware anti-alias filter (-3 dB) of {} is below the band of CFC {band_class} ({:.0} Hz): the record holds less than that class passes",
            low.join(", "),
            1.65 * band_class
        ));
    }
    Ok(readings)
}

/// How the channel `c` (the array's column `name`, an angular rate when `is_rate`) is read:
/// its scale to SI and, for counts, `(zero, SI per count)`; an error naming the header's unit
/// row (`unit_line`) when its unit is not one gyrofree reads or not the array's dimension.
fn scale_of(
    path: &Path,
    unit_line: usize,
    c: &DtsChannel,
    name: &str,
    is_rate: bool,
) -> Result<(f64, Option<(f64, f64)>), Error> {
    let bad_unit = |why: &str| {
        dts_error(
            path,
            unit_line,
            Some("Engineering Unit"),
            format!(
                "channel {} ({}) has unit {}: {why}",
                c.heading,
                if c.iso_code.is_empty() {
                    name
                } else {
                    c.iso_code.as_str()
                },
                quote(&c.unit)
            ),
        )
    };
    Ok(match (unit(&c.unit), is_rate) {
        (None, _) => {
            return Err(bad_unit(
                "not a unit gyrofree reads (g, m/s^2, deg/sec, deg/s, rad/s, counts)",
            ));
        }
        (Some(Unit::Acceleration(s)), false) | (Some(Unit::Rate(s)), true) => (s, None),
        (Some(Unit::Acceleration(_)), true) => {
            return Err(bad_unit(
                "an acceleration, but the array reads it as an angular rate",
            ));
        }
        (Some(Unit::Rate(_)), false) => {
            return Err(bad_unit(
                "an angular rate, but the array reads it as an acceleration",
            ));
        }
        (Some(Unit::Counts), _) => {
            // The engineering unit of counts: the dimension the sensor reads.
            let si = if is_rate {
                std::f64::consts::PI / 180.0
            } else {
                G
            };
            (1.0, Some((c.zero, c.scale * si)))
        }
    })
}

/// The `Sample Rate (Hz)` against the times: their mean step within 0.1 % of its inverse.
fn check_rate(path: &Path, header: &DtsHeader, t: &[f64]) -> Result<(), Error> {
    let n = t.len();
    if n < 2 {
        return Ok(());
    }
    let step = (t[n - 1] - t[0]) / (n - 1) as f64;
    let rate = 1.0 / step;
    if (rate - header.sample_rate).abs() <= 1e-3 * header.sample_rate {
        return Ok(());
    }
    Err(dts_error(
        path,
        header.rate_line,
        Some("Sample Rate (Hz)"),
        format!(
            "the header says {} Hz, the times {rate:.6} Hz (a mean step of {step:e} s over {n} rows)",
            header.sample_rate
        ),
    ))
}
