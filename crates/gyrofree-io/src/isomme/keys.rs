//! The `Key :Value` lines of `.mme`, `.chn` and channel files, and the units of ISO-MME channels.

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
