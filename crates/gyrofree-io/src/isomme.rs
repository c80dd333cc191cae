//! ISO-MME (ISO/TS 13499) tests: the exchange format of crash-test data.
//!
//! ```text
//! TEST/  or  TEST.zip
//!   TEST.mme            "Key :Value" lines (every key kept)
//!   Channel/            (any case)
//!     TEST.chn          "Number of channels :N", "Name of channel 001 :<16-char code>[ / text]"
//!     TEST.001 …        "Key :Value" header lines, then one value per line (NOVALUE = missing)
//! ```
//!
//! A test is given as its `.mme` file, its folder or a `.zip` of it. Text is UTF-8 (a byte-order
//! mark is skipped) or, when it is not valid UTF-8, Windows-1252 (a superset of ISO-8859-1 in
//! its printable range); CRLF or LF. Channels are read one at a time ([`Test::read_channel`]):
//! at most one channel file is in memory. Every error names the file (`TEST.003`, or
//! `TEST.zip/Channel/TEST.003` inside an archive) and the line or the key.

use crate::error::Error;
use crate::number::{parse_fast, quote};
use gyrofree::Kinematics;
use gyrofree_array::{ArrayGeometry, LineMap, Readings};
use gyrofree_so3::Vec3;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Largest `.mme`, `.chn` or channel file read, bytes.
const MAX_FILE: u64 = 1 << 30;

/// `true` when `path` names an ISO-MME test: a `.mme` or `.zip` file, or a folder holding a
/// `.mme` file.
#[must_use]
pub fn is_test(path: &Path) -> bool {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("mme" | "zip") => true,
        _ => path.is_dir(),
    }
}

/// `true` when an output path asks for an ISO-MME test (`NAME.mme` or `NAME.zip`).
#[must_use]
pub fn is_output(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mme") || e.eq_ignore_ascii_case("zip"))
}

/// The `.mme` file of a test given as a folder or as the file itself (`None` otherwise, or
/// when a folder holds no single `.mme`): what an output must not replace.
#[must_use]
pub fn mme_path(path: &Path) -> Option<PathBuf> {
    if is_mme(path) {
        return Some(path.to_owned());
    }
    let mut found = mme_files(path).ok()?;
    (found.len() == 1).then(|| found.remove(0))
}

fn is_mme(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("mme"))
}

/// The `.mme` files in folder `dir`, sorted.
fn mme_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && is_mme(p))
        .collect();
    found.sort();
    Ok(found)
}

/// One `Key :Value` line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The key, trimmed.
    pub key: String,
    /// The value, trimmed.
    pub value: String,
    /// 1-based line of the file.
    pub line: usize,
}

/// Text of an ISO-MME file: UTF-8 without its byte-order mark, else Windows-1252.
#[must_use]
pub fn decode(bytes: &[u8]) -> String {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => s.to_owned(),
        Err(_) => encoding_rs::WINDOWS_1252
            .decode_without_bom_handling(bytes)
            .0
            .into_owned(),
    }
}

/// The `Key :Value` lines of `text` (blank lines skipped; a line without `:` is a key with an
/// empty value), and the 1-based line where the first line without `:` stands when
/// `stop_at_data` (a channel file's first value), else `None`.
#[must_use]
pub fn parse_keys(text: &str, stop_at_data: bool) -> (Vec<Entry>, Option<usize>) {
    let mut out = Vec::new();
    for (i, line) in text.split('\n').enumerate() {
        let line = line.strip_suffix('\r').unwrap_or(line);
        if line.trim().is_empty() {
            continue;
        }
        match line.split_once(':') {
            Some((k, v)) => out.push(Entry {
                key: k.trim().to_owned(),
                value: v.trim().to_owned(),
                line: i + 1,
            }),
            None if stop_at_data => return (out, Some(i + 1)),
            None => out.push(Entry {
                key: line.trim().to_owned(),
                value: String::new(),
                line: i + 1,
            }),
        }
    }
    (out, None)
}

/// The value of `key` (compared ignoring case and runs of spaces).
#[must_use]
pub fn find<'a>(entries: &'a [Entry], key: &str) -> Option<&'a Entry> {
    let norm = |s: &str| {
        s.split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
            .to_ascii_lowercase()
    };
    let want = norm(key);
    entries.iter().find(|e| norm(&e.key) == want)
}

/// What a unit measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// m/s², g.
    Acceleration,
    /// rad/s, deg/s.
    AngularVelocity,
    /// rad/s², deg/s².
    AngularAcceleration,
    /// s, ms.
    Time,
}

impl std::fmt::Display for Dimension {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Acceleration => "an acceleration",
            Self::AngularVelocity => "an angular velocity",
            Self::AngularAcceleration => "an angular acceleration",
            Self::Time => "a time",
        })
    }
}

/// The dimension and SI factor of a unit as tools write it (`m/s**2`, `m/s^2`, `m/s2`,
/// `m / s2`, `g`, `g0`, `gn`, `rad/s`, `deg/s`, `rad/s**2`, …); `None` for anything else.
#[must_use]
pub fn unit(text: &str) -> Option<(Dimension, f64)> {
    let u: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_lowercase()
        .replace("**", "^")
        .replace("sec", "s")
        .replace('²', "^2")
        .replace('°', "deg");
    let squared = |base: &str| [format!("{base}^2"), format!("{base}2")];
    let deg = std::f64::consts::PI / 180.0;
    for (base, dim, k) in [
        ("m/s", Dimension::Acceleration, 1.0),
        ("mm/s", Dimension::Acceleration, 1e-3),
        ("rad/s", Dimension::AngularAcceleration, 1.0),
        ("deg/s", Dimension::AngularAcceleration, deg),
    ] {
        if squared(base).contains(&u) {
            return Some((dim, k));
        }
    }
    match u.as_str() {
        "g" | "g0" | "gn" | "g's" | "gs" => Some((Dimension::Acceleration, 9.806_65)),
        "rad/s" => Some((Dimension::AngularVelocity, 1.0)),
        "deg/s" | "degree/s" | "degrees/s" => Some((Dimension::AngularVelocity, deg)),
        "s" => Some((Dimension::Time, 1.0)),
        "ms" => Some((Dimension::Time, 1e-3)),
        _ => None,
    }
}

/// A channel as the `.chn` file lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelEntry {
    /// Its number (`001` → 1).
    pub number: usize,
    /// The 16-character channel code.
    pub code: String,
    /// The text after ` / `, if any.
    pub text: String,
}

/// One channel read in full.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The channel code (from the channel file's header, else the `.chn`).
    pub code: String,
    /// The header's `Key :Value` lines.
    pub header: Vec<Entry>,
    /// Unit text as written.
    pub unit: String,
    /// Time of the first sample, s.
    pub t0: f64,
    /// Sampling interval, s.
    pub dt: f64,
    /// The values as written, in the channel's unit (NaN for NOVALUE).
    pub values: Vec<f64>,
    /// The line of the first NOVALUE, if any.
    pub missing: Option<usize>,
    /// The file, for messages.
    pub file: PathBuf,
    /// The line of the first value.
    pub first_line: usize,
    /// The channel code of the times when they are explicit (`Reference channel`).
    pub reference: Option<String>,
}

enum Store {
    Dir(PathBuf),
    Zip {
        archive: Box<zip::ZipArchive<std::fs::File>>,
        path: PathBuf,
        /// Entry names in the channel folder.
        names: Vec<String>,
        dir: String,
    },
}

/// An opened ISO-MME test: its `.mme` keys and its channel list; channels are read on demand.
pub struct Test {
    /// The test's name (the `.mme` file's stem).
    pub name: String,
    /// The path given.
    pub source: PathBuf,
    /// The `.mme` file's `Key :Value` lines.
    pub keys: Vec<Entry>,
    /// The channels of the `.chn` file.
    pub channels: Vec<ChannelEntry>,
    store: Store,
    /// The channel files present (names).
    files: Vec<String>,
}

impl std::fmt::Debug for Test {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Test")
            .field("name", &self.name)
            .field("source", &self.source)
            .field("channels", &self.channels)
            .finish_non_exhaustive()
    }
}

fn mme_err(path: &Path, line: usize, key: Option<&str>, message: impl Into<String>) -> Error {
    Error::Mme {
        path: path.to_owned(),
        line,
        key: key.map(str::to_owned),
        message: message.into(),
    }
}

fn format_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Io {
        path: path.to_owned(),
        kind: std::io::ErrorKind::InvalidData,
        message: message.into(),
    }
}

fn read_capped(mut r: impl Read, path: &Path) -> Result<Vec<u8>, Error> {
    let mut buf = Vec::new();
    (&mut r)
        .take(MAX_FILE + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(path, &e))?;
    if buf.len() as u64 > MAX_FILE {
        return Err(format_err(
            path,
            format!("larger than {} MB", MAX_FILE >> 20),
        ));
    }
    Ok(buf)
}

fn lower(s: &str) -> String {
    s.to_ascii_lowercase()
}

impl Test {
    /// Opens the test at `path`: its `.mme` file, its folder, or a `.zip` of it.
    ///
    /// # Errors
    /// [`Error::Io`] naming the path when no (or more than one) `.mme` file, no channel folder
    /// or no `.chn` file is found, or a file cannot be read; [`Error::Csv`] naming the `.chn`
    /// file and line for a malformed channel list.
    pub fn open(path: &Path) -> Result<Self, Error> {
        let ext = path.extension().map(|e| lower(&e.to_string_lossy()));
        if ext.as_deref() == Some("zip") {
            return Self::open_zip(path);
        }
        let mme = if ext.as_deref() == Some("mme") {
            path.to_owned()
        } else {
            let mut found = mme_files(path).map_err(|e| Error::io(path, &e))?;
            match found.len() {
                1 => found.remove(0),
                0 => {
                    return Err(format_err(
                        path,
                        "no .mme file in this folder: not an ISO-MME test",
                    ));
                }
                _ => {
                    return Err(format_err(
                        path,
                        format!(
                            "{} .mme files in this folder: give one of them",
                            found.len()
                        ),
                    ));
                }
            }
        };
        let file = std::fs::File::open(&mme).map_err(|e| Error::io(&mme, &e))?;
        let keys = parse_keys(&decode(&read_capped(file, &mme)?), false).0;
        let dir = mme.parent().unwrap_or(Path::new("."));
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let name = mme
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let chan_dir = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, &e))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .find(|p| {
                p.is_dir()
                    && p.file_name()
                        .is_some_and(|n| lower(&n.to_string_lossy()) == "channel")
            })
            .ok_or_else(|| format_err(&mme, "no Channel folder beside the .mme file"))?;
        let mut files: Vec<String> = std::fs::read_dir(&chan_dir)
            .map_err(|e| Error::io(&chan_dir, &e))?
            .filter_map(Result::ok)
            .filter(|e| e.path().is_file())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut test = Self {
            name,
            source: path.to_owned(),
            keys,
            channels: Vec::new(),
            store: Store::Dir(chan_dir),
            files,
        };
        test.read_chn()?;
        Ok(test)
    }

    fn open_zip(path: &Path) -> Result<Self, Error> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
        let mut archive = zip::ZipArchive::new(file)
            .map_err(|e| format_err(path, format!("not a readable zip archive: {e}")))?;
        let names: Vec<String> = archive
            .file_names()
            .filter_map(Result::ok)
            .map(|n| n.into_owned())
            .collect();
        let mut mmes: Vec<&String> = names
            .iter()
            .filter(|n| lower(n).ends_with(".mme") && !n.ends_with('/'))
            .collect();
        mmes.sort();
        let mme = match mmes.len() {
            1 => mmes[0].clone(),
            0 => {
                return Err(format_err(
                    path,
                    "no .mme file in the archive: not an ISO-MME test",
                ));
            }
            n => return Err(format_err(path, format!("{n} .mme files in the archive"))),
        };
        let prefix = mme
            .rsplit_once('/')
            .map_or(String::new(), |(p, _)| format!("{p}/"));
        let name = mme
            .rsplit('/')
            .next()
            .unwrap_or(&mme)
            .rsplit_once('.')
            .map_or(mme.clone(), |(s, _)| s.to_owned());
        let shown = path.join(&mme);
        let keys = {
            let f = archive
                .by_name(&mme)
                .map_err(|e| format_err(&shown, e.to_string()))?;
            parse_keys(&decode(&read_capped(f, &shown)?), false).0
        };
        let dir = names
            .iter()
            .filter_map(|n| n.strip_prefix(&prefix))
            .filter_map(|rest| rest.split_once('/').map(|(d, _)| d))
            .find(|d| lower(d) == "channel")
            .map(|d| format!("{prefix}{d}/"))
            .ok_or_else(|| {
                format_err(
                    path,
                    "no Channel folder in the archive beside the .mme file",
                )
            })?;
        let files: Vec<String> = names
            .iter()
            .filter_map(|n| n.strip_prefix(&dir))
            .filter(|rest| !rest.is_empty() && !rest.contains('/'))
            .map(str::to_owned)
            .collect();
        let mut test = Self {
            name,
            source: path.to_owned(),
            keys,
            channels: Vec::new(),
            store: Store::Zip {
                archive: Box::new(archive),
                path: path.to_owned(),
                names,
                dir,
            },
            files,
        };
        test.read_chn()?;
        Ok(test)
    }

    /// The path shown in messages for the channel-folder file `name`.
    fn shown(&self, name: &str) -> PathBuf {
        match &self.store {
            Store::Dir(d) => d.join(name),
            Store::Zip { path, dir, .. } => path.join(dir).join(name),
        }
    }

    /// The bytes of the channel-folder file `name`.
    fn read_file(&mut self, name: &str) -> Result<Vec<u8>, Error> {
        let shown = self.shown(name);
        match &mut self.store {
            Store::Dir(d) => {
                let p = d.join(name);
                let f = std::fs::File::open(&p).map_err(|e| Error::io(&p, &e))?;
                read_capped(f, &p)
            }
            Store::Zip {
                archive,
                dir,
                names,
                ..
            } => {
                let full = format!("{dir}{name}");
                if !names.contains(&full) {
                    return Err(format_err(&shown, "missing from the archive"));
                }
                let f = archive
                    .by_name(&full)
                    .map_err(|e| format_err(&shown, e.to_string()))?;
                read_capped(f, &shown)
            }
        }
    }

    fn read_chn(&mut self) -> Result<(), Error> {
        let stem = lower(&self.name);
        let chn = self
            .files
            .iter()
            .filter(|f| lower(f).ends_with(".chn"))
            .min_by_key(|f| lower(f) != format!("{stem}.chn"))
            .cloned()
            .ok_or_else(|| format_err(&self.shown(""), "no .chn file in the Channel folder"))?;
        let shown = self.shown(&chn);
        let text = decode(&self.read_file(&chn)?);
        let (entries, _) = parse_keys(&text, false);
        let mut channels = Vec::new();
        for e in &entries {
            let k = lower(&e.key);
            if let Some(num) = k.strip_prefix("name of channel") {
                let number: usize = num.trim().parse().map_err(|_| {
                    mme_err(
                        &shown,
                        e.line,
                        None,
                        format!("cannot read the channel number in {}", quote(&e.key)),
                    )
                })?;
                let (code, text) = e
                    .value
                    .split_once('/')
                    .map_or((e.value.trim(), ""), |(c, t)| (c.trim(), t.trim()));
                channels.push(ChannelEntry {
                    number,
                    code: code.to_owned(),
                    text: text.to_owned(),
                });
            }
        }
        if let Some(n) = find(&entries, "Number of channels") {
            let want: usize = n.value.parse().map_err(|_| {
                mme_err(
                    &shown,
                    n.line,
                    None,
                    format!("Number of channels: cannot read {}", quote(&n.value)),
                )
            })?;
            if want != channels.len() {
                return Err(mme_err(
                    &shown,
                    n.line,
                    None,
                    format!(
                        "Number of channels is {want}, but {} channels are named",
                        channels.len()
                    ),
                ));
            }
        }
        self.channels = channels;
        Ok(())
    }

    /// The file name of channel number `number` (`TEST.003`), found ignoring case.
    fn channel_file(&self, number: usize) -> Option<String> {
        let want = format!("{}.{number:03}", lower(&self.name));
        self.files
            .iter()
            .find(|f| lower(f) == want)
            .or_else(|| {
                let ext = format!(".{number:03}");
                self.files.iter().find(|f| lower(f).ends_with(&ext))
            })
            .cloned()
    }

    /// Reads channel `index` of [`Test::channels`] whole.
    ///
    /// # Errors
    /// [`Error::Io`] for a missing or unreadable file; [`Error::Csv`] naming the channel file
    /// and line for a value that is not a number, a missing or malformed header key (`Time of
    /// first sample`, `Sampling interval`, `Number of samples`), or a sample count that differs
    /// from the header's.
    pub fn read_channel(&mut self, index: usize) -> Result<Channel, Error> {
        let (file, code, bytes) = self.channel_bytes(index)?;
        parse_channel(file, &code, &bytes)
    }

    /// The file (as shown in messages), the `.chn` code and the bytes of channel `index`.
    fn channel_bytes(&mut self, index: usize) -> Result<(PathBuf, String, Vec<u8>), Error> {
        let entry = self.channels[index].clone();
        let name = self.channel_file(entry.number).ok_or_else(|| {
            format_err(
                &self.shown(&format!("{}.{:03}", self.name, entry.number)),
                format!(
                    "channel {:03} ({}) is listed in the .chn file but its file is missing",
                    entry.number, entry.code
                ),
            )
        })?;
        let file = self.shown(&name);
        let bytes = self.read_file(&name)?;
        Ok((file, entry.code, bytes))
    }

    /// The index in [`Test::channels`] of the one channel matching `pattern` (a 16-character
    /// code, `?` matching any character; case ignored).
    ///
    /// # Errors
    /// A message saying that no channel, or which several, match.
    pub fn find_channel(&self, pattern: &str) -> Result<usize, String> {
        let matching: Vec<usize> = (0..self.channels.len())
            .filter(|&i| code_matches(pattern, &self.channels[i].code))
            .collect();
        match matching.as_slice() {
            [i] => Ok(*i),
            [] => Err(format!("no channel of the test matches {}", quote(pattern))),
            many => Err(format!(
                "{} channels match {}: {}",
                many.len(),
                quote(pattern),
                many.iter()
                    .map(|&i| self.channels[i].code.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}

/// Parses a channel file: the header's `Key :Value` lines up to the first line without `:`,
/// then one value per line (bytes parsed directly: values are ASCII).
fn parse_channel(file: PathBuf, chn_code: &str, bytes: &[u8]) -> Result<Channel, Error> {
    // The header: lines up to the first non-blank line without ':'.
    let mut header_end = bytes.len();
    let mut data_line = None;
    let mut pos = 0;
    let mut line_no = 0;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |e| pos + e);
        line_no += 1;
        let line = &bytes[pos..end];
        let blank = line.iter().all(u8::is_ascii_whitespace);
        if !blank && !line.contains(&b':') {
            header_end = pos;
            data_line = Some(line_no);
            break;
        }
        pos = end + 1;
    }
    let header_text = decode(&bytes[..header_end.min(bytes.len())]);
    let (header, _) = parse_keys(&header_text, false);
    let key = |k: &str| find(&header, k);
    let number = |k: &str| -> Result<Option<f64>, Error> {
        key(k)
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
                            &file,
                            e.line,
                            Some(k),
                            format!("cannot read {} as a number", quote(&e.value)),
                        )
                    })
            })
            .transpose()
    };
    let code = key("Channel code").map_or(chn_code.to_owned(), |e| e.value.clone());
    let unit = key("Unit").map_or(String::new(), |e| e.value.clone());
    let reference = key("Reference channel")
        .map(|e| e.value.clone())
        .filter(|v| {
            !v.eq_ignore_ascii_case("implicit")
                && !v.is_empty()
                && !v.eq_ignore_ascii_case("novalue")
        });
    let t0 = number("Time of first sample")?;
    let dt = number("Sampling interval")?;
    let (t0, dt) = match (t0, dt, &reference) {
        (Some(t0), Some(dt), _) if dt > 0.0 => (t0, dt),
        (_, Some(dt), None) if dt <= 0.0 => {
            let e = key("Sampling interval").map_or(0, |e| e.line);
            return Err(mme_err(
                &file,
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
                &file,
                1,
                Some(missing),
                "missing key (needed for implicit times)",
            ));
        }
    };
    let expected = key("Number of samples")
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
    let mut values = Vec::with_capacity(expected.unwrap_or(0).min(1 << 28));
    let mut missing = None;
    if data_line.is_some() {
        for (line, raw) in (first_line..).zip(bytes[header_end..].split(|&b| b == b'\n')) {
            let v = raw.trim_ascii();
            if !v.is_empty() {
                if let Some(x) = parse_fast(v) {
                    values.push(x);
                } else if v.eq_ignore_ascii_case(b"novalue") {
                    missing.get_or_insert(line);
                    values.push(f64::NAN);
                } else {
                    let x = std::str::from_utf8(v)
                        .ok()
                        .and_then(|s| s.parse::<f64>().ok())
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            mme_err(
                                &file,
                                line,
                                None,
                                format!(
                                    "cannot read {} as a number",
                                    quote(&String::from_utf8_lossy(v))
                                ),
                            )
                        })?;
                    values.push(x);
                }
            }
        }
    }
    if let (Some(want), Some(n)) = (expected, key("Number of samples"))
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
    Ok(Channel {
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

/// `true` when `code` matches `pattern` (`?` any character, case ignored, same length).
#[must_use]
pub fn code_matches(pattern: &str, code: &str) -> bool {
    let (p, c): (Vec<char>, Vec<char>) = (pattern.chars().collect(), code.chars().collect());
    p.len() == c.len()
        && p.iter()
            .zip(&c)
            .all(|(a, b)| *a == '?' || a.eq_ignore_ascii_case(b))
}

/// A channel's values in SI after checking its unit is `want`: NOVALUE is an error naming the
/// channel file and line.
fn si_values(ch: &Channel, want: Dimension) -> Result<Vec<f64>, Error> {
    let (dim, k) = unit(&ch.unit).ok_or_else(|| {
        mme_err(
            &ch.file,
            unit_line(ch),
            Some("Unit"),
            format!("unknown unit {} (expected {want})", quote(&ch.unit)),
        )
    })?;
    if dim != want {
        return Err(mme_err(
            &ch.file,
            unit_line(ch),
            Some("Unit"),
            format!("{} is {dim}, not {want}", quote(&ch.unit)),
        ));
    }
    if let Some(line) = ch.missing {
        return Err(mme_err(&ch.file, line, None, "NOVALUE inside the record"));
    }
    Ok(ch.values.iter().map(|x| x * k).collect())
}

fn unit_line(ch: &Channel) -> usize {
    find(&ch.header, "Unit").map_or(1, |e| e.line)
}

/// The times of a channel: `t0 + i·Δt`, or the named reference channel's values.
fn times(test: &mut Test, ch: &Channel, n: usize) -> Result<Vec<f64>, Error> {
    match &ch.reference {
        None => Ok((0..n).map(|i| ch.t0 + i as f64 * ch.dt).collect()),
        Some(code) => {
            let idx = test.find_channel(code).map_err(|m| {
                mme_err(
                    &ch.file,
                    find(&ch.header, "Reference channel").map_or(1, |e| e.line),
                    Some("Reference channel"),
                    m,
                )
            })?;
            let tc = test.read_channel(idx)?;
            let t = si_values(&tc, Dimension::Time)?;
            if t.len() != n {
                return Err(mme_err(
                    &tc.file,
                    tc.first_line,
                    None,
                    format!(
                        "the time channel has {} samples, {} has {n}",
                        t.len(),
                        ch.code
                    ),
                ));
            }
            Ok(t)
        }
    }
}

/// Reads the channels of an ISO-MME test that `geometry`'s `columns` name (16-character codes,
/// `?` wildcards matching exactly one channel) as [`Readings`] in SI (each channel converted from
/// its own unit; the array's `acceleration_unit` does not apply). `source` is the first channel's
/// file and `lines` its lines, so later errors about a sample name them.
///
/// # Errors
/// As [`Test::open`] and [`Test::read_channel`]; an error naming the array column when no or
/// several channels match it; naming the channel file and its `Unit` line for a unit that is
/// not an acceleration; naming the key when the channels' first time, interval or length differ;
/// NOVALUE inside the record naming the channel file and line.
pub fn read_data(path: &Path, geometry: &ArrayGeometry) -> Result<Readings, Error> {
    let mut test = Test::open(path)?;
    let columns = geometry.columns();
    let k = columns.len();
    let mut picked = Vec::with_capacity(k);
    for c in &columns {
        let i = test.find_channel(c).map_err(|m| {
            format_err(path, format!("array column {}: {m} (the array file's columns must name the test's channels by their 16-character codes)", quote(c)))
        })?;
        picked.push(i);
    }
    // Channel files are read in order by this thread and parsed two at a time by others
    // (at most three channels in memory), then merged sample-major.
    let mut merged = Merged {
        k,
        values: Vec::new(),
        first: None,
    };
    std::thread::scope(|scope| -> Result<(), Error> {
        type Parsed = Result<(Channel, Vec<f64>), Error>;
        let mut pending: std::collections::VecDeque<(
            usize,
            std::thread::ScopedJoinHandle<'_, Parsed>,
        )> = std::collections::VecDeque::new();
        let join = |h: std::thread::ScopedJoinHandle<'_, Parsed>| {
            h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
        };
        for (col, &i) in picked.iter().enumerate() {
            let (file, code, bytes) = test.channel_bytes(i)?;
            pending.push_back((
                col,
                scope.spawn(move || {
                    let ch = parse_channel(file, &code, &bytes)?;
                    let v = si_values(&ch, Dimension::Acceleration)?;
                    Ok((ch, v))
                }),
            ));
            if pending.len() >= 2
                && let Some((c, h)) = pending.pop_front()
            {
                let (ch, v) = join(h)?;
                merged.add(c, ch, &v)?;
            }
        }
        while let Some((c, h)) = pending.pop_front() {
            let (ch, v) = join(h)?;
            merged.add(c, ch, &v)?;
        }
        Ok(())
    })?;
    let Merged { values, first, .. } = merged;
    let first = first.ok_or_else(|| format_err(path, "the array reads no channel"))?;
    let t = times(&mut test, &first, values.len() / k.max(1))?;
    let source = Some(first.file.clone());
    let mut lines = LineMap::default();
    lines.push(0, first.first_line);
    gyrofree_so3::SampleTimes::new(&t)
        .map_err(|e| format_err(source.as_deref().unwrap_or(path), format!("times: {e}")))?;
    let mut values = values;
    geometry.calibrate_readings(&mut values);
    Ok(Readings {
        t,
        values,
        channels: k,
        source,
        lines,
    })
}

/// Channels merged into sample-major values, checked against the first one merged.
struct Merged {
    k: usize,
    values: Vec<f64>,
    /// The first channel merged (its values dropped).
    first: Option<Channel>,
}

impl Merged {
    fn add(&mut self, col: usize, ch: Channel, v: &[f64]) -> Result<(), Error> {
        let k = self.k;
        match &self.first {
            None => {
                self.values = vec![0.0; v.len() * k];
                self.first = Some(Channel {
                    values: Vec::new(),
                    ..ch.clone()
                });
            }
            Some(f) => same_sampling(
                f,
                self.values.len() / k.max(1),
                &ch,
                v.len(),
                "the array uses",
            )?,
        }
        for (s, x) in v.iter().enumerate() {
            self.values[s * k + col] = *x;
        }
        Ok(())
    }
}

/// Checks that `ch` (with `n` values) shares the first time, the interval, the time reference
/// and the length of `first` (with `n0`): an error naming `ch`'s file, the line of the key that
/// differs, and what: "every channel {purpose} must share …".
fn same_sampling(
    first: &Channel,
    n0: usize,
    ch: &Channel,
    n: usize,
    purpose: &str,
) -> Result<(), Error> {
    let f = first;
    let differ = if n != n0 {
        Some((
            "Number of samples",
            format!("{n} samples, {} has {n0}", f.code),
        ))
    } else if ch.reference != f.reference {
        Some((
            "Reference channel",
            format!("{:?}, {} has {:?}", ch.reference, f.code, f.reference),
        ))
    } else if ch.reference.is_none() && !same(ch.t0, f.t0, f.dt) {
        Some((
            "Time of first sample",
            format!("{} s, {} has {} s", ch.t0, f.code, f.t0),
        ))
    } else if ch.reference.is_none() && !same(ch.dt, f.dt, f.dt * 1e-6) {
        Some((
            "Sampling interval",
            format!("{} s, {} has {} s", ch.dt, f.code, f.dt),
        ))
    } else {
        None
    };
    match differ {
        Some((key, what)) => Err(mme_err(
            &ch.file,
            find(&ch.header, key).map_or(1, |e| e.line),
            Some(key),
            format!(
                "{what}: every channel {purpose} must share the first time, the interval and the length"
            ),
        )),
        None => Ok(()),
    }
}

fn same(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol.abs() * 1e-6 + f64::EPSILON * a.abs().max(b.abs())
}

/// Reads the head-centre-of-gravity channels of a test (`??HEAD0000??AV?`, `…AA?`, `…AC?` with
/// directions X, Y, Z; each group optional, ambiguity an error) as a measures series in SI.
///
/// # Errors
/// As [`read_data`]; when a group is partial or no group is present.
pub fn read_series(path: &Path) -> Result<gyrofree::Series, Error> {
    let mut test = Test::open(path)?;
    let mut series = gyrofree::Series {
        source: Some(path.to_owned()),
        ..gyrofree::Series::default()
    };
    let mut reference: Option<Channel> = None;
    let groups = [
        ("AV", Dimension::AngularVelocity),
        ("AA", Dimension::AngularAcceleration),
        ("AC", Dimension::Acceleration),
    ];
    for (g, (dim_code, dim)) in groups.into_iter().enumerate() {
        let pats = ["X", "Y", "Z"].map(|d| format!("??HEAD0000??{dim_code}{d}?"));
        let found: Vec<Result<usize, String>> = pats.iter().map(|p| test.find_channel(p)).collect();
        if found.iter().all(Result::is_err)
            && found
                .iter()
                .all(|r| r.as_ref().is_err_and(|m| m.starts_with("no channel")))
        {
            continue;
        }
        let mut comps = Vec::with_capacity(3);
        for (p, r) in pats.iter().zip(found) {
            let i = r.map_err(|m| format_err(path, format!("{}: {m}", quote(p))))?;
            let ch = test.read_channel(i)?;
            let v = si_values(&ch, dim)?;
            match &reference {
                None => {
                    series.t = times(&mut test, &ch, v.len())?;
                    reference = Some(Channel {
                        values: Vec::new(),
                        ..ch.clone()
                    });
                }
                Some(f) => same_sampling(f, series.t.len(), &ch, v.len(), "of the head's series")?,
            }
            comps.push(v);
        }
        let vecs: Vec<Vec3> = (0..series.t.len())
            .map(|s| Vec3::new(comps[0][s], comps[1][s], comps[2][s]))
            .collect();
        match g {
            0 => series.omega = Some(vecs),
            1 => series.alpha = Some(vecs),
            _ => series.acc = Some(vecs),
        }
    }
    if series.omega.is_none() && series.alpha.is_none() && series.acc.is_none() {
        return Err(format_err(
            path,
            "no head channels: expected ??HEAD0000??AVX? (…Y, …Z), ??HEAD0000??AAX? or ??HEAD0000??ACX?",
        ));
    }
    Ok(series)
}

/// What an output test takes from the input: its `.mme` keys and the object, position and dummy
/// of its channel codes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Meta {
    /// The input's `.mme` keys (none for a CSV input).
    pub keys: Vec<(String, String)>,
    /// Test object (first character of a code).
    pub object: char,
    /// Position (second character).
    pub position: char,
    /// Dummy type (fine location 3, characters 11–12).
    pub dummy: String,
}

impl Default for Meta {
    fn default() -> Self {
        Self {
            keys: Vec::new(),
            object: '1',
            position: '1',
            dummy: "00".into(),
        }
    }
}

/// The [`Meta`] of an input test whose channels `geometry` reads (the first code its columns
/// match).
///
/// # Errors
/// As [`Test::open`].
pub fn meta(path: &Path, geometry: &ArrayGeometry) -> Result<Meta, Error> {
    let test = Test::open(path)?;
    let code = geometry
        .columns()
        .iter()
        .find_map(|c| test.find_channel(c).ok())
        .map(|i| test.channels[i].code.clone())
        .unwrap_or_default();
    let chars: Vec<char> = code.chars().collect();
    let mut m = Meta {
        keys: test
            .keys
            .iter()
            .map(|e| (e.key.clone(), e.value.clone()))
            .collect(),
        ..Meta::default()
    };
    if chars.len() == 16 {
        m.object = chars[0];
        m.position = chars[1];
        m.dummy = chars[10..12].iter().collect();
    }
    Ok(m)
}

/// The filter-class letter of a CFC (ISO/TS 13499): 1000 → A, 600 → B, 180 → C, 60 → D;
/// `0` for no filter.
#[must_use]
pub fn class_letter(cfc: Option<u32>) -> char {
    match cfc {
        Some(1000) => 'A',
        Some(600) => 'B',
        Some(180) => 'C',
        Some(60) => 'D',
        Some(_) => 'X',
        None => '0',
    }
}

fn key_line(out: &mut String, key: &str, value: &str) {
    use std::fmt::Write as _;
    let _ = writeln!(out, "{key:<28}:{value}");
}

/// The files of an output test for `kin`: (relative name, contents) — `NAME.mme`,
/// `Channel/NAME.chn`, `Channel/NAME.001` … `.012` with ω, α and the specific force at the
/// reference point (X, Y, Z and the resultant R) in rad/s, rad/s², m/s².
///
/// # Errors
/// A message when the times are not uniform (ISO-MME's implicit times need them) or a value is
/// not finite.
pub fn output_files(
    name: &str,
    kin: &Kinematics,
    meta: &Meta,
    cfc: Option<u32>,
) -> Result<Vec<(String, String)>, String> {
    let n = kin.len();
    let dt = if n > 1 {
        (kin.t[n - 1] - kin.t[0]) / (n - 1) as f64
    } else {
        0.0
    };
    if n > 1
        && kin
            .t
            .windows(2)
            .any(|w| ((w[1] - w[0]) - dt).abs() > gyrofree_so3::UNIFORM_TOLERANCE * dt.abs())
    {
        return Err("ISO-MME output needs uniformly sampled times".into());
    }
    let class = class_letter(cfc);
    let mut mme = String::new();
    let mut carried = false;
    for (k, v) in &meta.keys {
        if k.eq_ignore_ascii_case("Data source") {
            continue;
        }
        key_line(&mut mme, k, v);
        carried = true;
    }
    if !carried {
        key_line(&mut mme, "Data format edition number", "1.6");
        key_line(&mut mme, "Laboratory name", "NOVALUE");
        key_line(&mut mme, "Test number", name);
    }
    key_line(&mut mme, "Data source", "calculation");
    let mut files = vec![(format!("{name}.mme"), mme)];
    let mut chn = String::new();
    key_line(&mut chn, "Instrumentation standard", "NOVALUE");
    key_line(&mut chn, "Number of channels", "12");
    let groups: [(&str, &str, &str, &[Vec3]); 3] = [
        ("AV", "rad/s", "angular velocity", &kin.omega),
        ("AA", "rad/s**2", "angular acceleration", &kin.alpha),
        ("AC", "m/s**2", "specific force", &kin.acc),
    ];
    let mut number = 0;
    for (dim, unit_text, what, series) in groups {
        for (d, dir) in ["X", "Y", "Z", "R"].iter().enumerate() {
            number += 1;
            let code = format!(
                "{}{}HEAD0000{}{dim}{dir}{class}",
                meta.object, meta.position, meta.dummy
            );
            key_line(
                &mut chn,
                &format!("Name of channel {number:03}"),
                &format!("{code} / head {what} {dir} at the reference point"),
            );
            let mut f = String::with_capacity(n * 24 + 512);
            key_line(
                &mut f,
                "Name of the channel",
                &format!("head {what} {dir} at the reference point"),
            );
            key_line(&mut f, "Channel code", &code);
            key_line(&mut f, "Unit", unit_text);
            key_line(&mut f, "Reference system", "body");
            key_line(&mut f, "Data source", "calculation");
            key_line(
                &mut f,
                "Channel frequency class",
                &cfc.map_or("NOVALUE".into(), |c| c.to_string()),
            );
            let mut t0 = String::new();
            crate::number::push_f64(&mut t0, kin.t.first().copied().unwrap_or(0.0));
            key_line(&mut f, "Time of first sample", &t0);
            let mut h = String::new();
            crate::number::push_f64(&mut h, dt);
            key_line(&mut f, "Sampling interval", &h);
            key_line(&mut f, "Reference channel", "implicit");
            key_line(&mut f, "Number of samples", &n.to_string());
            for (s, v) in series.iter().enumerate() {
                let x = if d == 3 { v.norm() } else { v[d] };
                if !x.is_finite() {
                    return Err(format!("{code}: sample {} is not finite", s + 1));
                }
                crate::number::push_f64(&mut f, x);
                f.push('\n');
            }
            files.push((format!("Channel/{name}.{number:03}"), f));
        }
    }
    files.insert(1, (format!("Channel/{name}.chn"), chn));
    Ok(files)
}

/// Writes `kin` as an ISO-MME test at `out` (`NAME.mme` with a `Channel` folder beside it, or
/// `NAME.zip`), all files or none.
///
/// # Errors
/// [`Error::Io`] naming the output.
pub fn write_test(
    out: &Path,
    kin: &Kinematics,
    meta: &Meta,
    cfc: Option<u32>,
) -> Result<(), Error> {
    let name = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .ok_or_else(|| format_err(out, "an ISO-MME output needs a file name"))?;
    let files = output_files(&name, kin, meta, cfc).map_err(|m| format_err(out, m))?;
    let zip = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("zip"));
    if zip {
        return crate::atomic::write_atomic(out, |w| {
            let mut z = zip::ZipWriter::new_stream(w);
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated);
            z.add_directory("Channel/", opts)
                .map_err(std::io::Error::other)?;
            for (fname, text) in &files {
                z.start_file(fname.as_str(), opts)
                    .map_err(std::io::Error::other)?;
                z.write_all(text.as_bytes())?;
            }
            z.finish().map_err(std::io::Error::other)?;
            Ok(())
        });
    }
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let chan = dir.join("Channel");
    let created = !chan.exists();
    std::fs::create_dir_all(&chan).map_err(|e| Error::io(&chan, &e))?;
    let mut outputs = crate::atomic::Outputs::new();
    let result = (|| {
        for (fname, text) in &files {
            crate::atomic::stage_text(&mut outputs, &dir.join(fname), text)?;
        }
        outputs.commit()
    })();
    if result.is_err() && created {
        let _ = std::fs::remove_dir(&chan);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_as_tools_write_them() {
        for u in [
            "m/s**2", "m/s^2", "m/s2", "m / s2", "M/S**2", "m/sec^2", "m/s²",
        ] {
            assert_eq!(unit(u), Some((Dimension::Acceleration, 1.0)), "{u}");
        }
        for u in ["g", "g0", "gn", "G"] {
            assert_eq!(unit(u), Some((Dimension::Acceleration, 9.80665)), "{u}");
        }
        assert_eq!(unit("rad/s"), Some((Dimension::AngularVelocity, 1.0)));
        let deg = std::f64::consts::PI / 180.0;
        assert_eq!(unit("deg/s"), Some((Dimension::AngularVelocity, deg)));
        assert_eq!(unit("°/s"), Some((Dimension::AngularVelocity, deg)));
        for u in ["rad/s**2", "rad/s^2", "rad / s2"] {
            assert_eq!(unit(u), Some((Dimension::AngularAcceleration, 1.0)), "{u}");
        }
        assert_eq!(
            unit("deg/s**2"),
            Some((Dimension::AngularAcceleration, deg))
        );
        assert_eq!(unit("N"), None);
        assert_eq!(unit(""), None);
    }

    #[test]
    fn keys_and_data_lines() {
        let text = "Channel code   :11HEAD0000H3ACXA\r\nUnit :m/s**2\r\n\r\nComment : a : b\r\n0.5\r\nNOVALUE\r\n";
        let (keys, data) = parse_keys(text, true);
        assert_eq!(keys.len(), 3);
        assert_eq!(keys[0].value, "11HEAD0000H3ACXA");
        assert_eq!(keys[2].key, "Comment");
        assert_eq!(keys[2].value, "a : b");
        assert_eq!(keys[2].line, 4);
        assert_eq!(data, Some(5));
        assert_eq!(find(&keys, "channel   CODE").unwrap().line, 1);
    }

    #[test]
    fn windows_1252_and_bom() {
        assert_eq!(decode(b"Lab :Pr\xfcfstand"), "Lab :Prüfstand");
        assert_eq!(decode(b"\xEF\xBB\xBFLab :x"), "Lab :x");
        assert_eq!(decode("Lab :Süd".as_bytes()), "Lab :Süd");
        // 0x80 is the euro sign in Windows-1252 (undefined in ISO-8859-1).
        assert_eq!(decode(b"Cost :\x80"), "Cost :€");
    }

    #[test]
    fn wildcards_match_one_code() {
        assert!(code_matches("??HEAD0000??AVX?", "11HEAD0000H3AVXA"));
        assert!(code_matches("11head0000h3avxa", "11HEAD0000H3AVXA"));
        assert!(!code_matches("??HEAD0000??AVX", "11HEAD0000H3AVXA"));
        assert!(!code_matches("??HEAD0000??AVY?", "11HEAD0000H3AVXA"));
        assert_eq!(class_letter(Some(180)), 'C');
        assert_eq!(class_letter(None), '0');
    }

    #[test]
    fn explicit_times_from_the_reference_channel() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir_all(d.join("channel")).unwrap();
        std::fs::write(d.join("T.mme"), "Test number :T\n").unwrap();
        std::fs::write(
            d.join("channel/T.chn"),
            "Number of channels :2\nName of channel 001 :11HEAD0000H3ACXA / x\nName of channel 002 :11TIME0000000000 / time\n",
        )
        .unwrap();
        std::fs::write(
            d.join("channel/t.001"),
            "Channel code :11HEAD0000H3ACXA\r\nUnit :g\r\nReference channel :11TIME0000000000\r\nNumber of samples :3\r\n1\r\n2\r\n-3.5\r\n",
        )
        .unwrap();
        std::fs::write(
            d.join("channel/T.002"),
            "Channel code :11TIME0000000000\nUnit :ms\nTime of first sample :0\nSampling interval :1\n0\n0.5\n2\n",
        )
        .unwrap();
        let mut test = Test::open(d).unwrap();
        assert_eq!(test.channels.len(), 2);
        let ch = test.read_channel(0).unwrap();
        assert_eq!(ch.reference.as_deref(), Some("11TIME0000000000"));
        let t = times(&mut test, &ch, 3).unwrap();
        assert_eq!(t, vec![0.0, 0.5e-3, 2e-3]);
        assert_eq!(
            si_values(&ch, Dimension::Acceleration).unwrap()[2],
            -3.5 * 9.80665
        );
    }
}
