//! Writing kinematics as an ISO-MME test: the `.mme`, `.chn` and channel files, folder or zip.

use super::{ArrayGeometry, Error, Kinematics, Path, Test, Vec3, format_err};
use std::io::Write;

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
    Ok(meta_of(&Test::open(path)?, geometry))
}

/// The [`Meta`] of an open test.
pub(super) fn meta_of(test: &Test, geometry: &ArrayGeometry) -> Meta {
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
    m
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

/// Channel files of an output test: ω, α and the specific force, each X, Y, Z and R.
pub const OUTPUT_CHANNELS: usize = 12;

/// The files of an output test `name` beside its `.mme`, relative to it: `Channel/NAME.chn`,
/// then `Channel/NAME.001` … `.012` — the one naming the writer and the commands' guard share.
#[must_use]
pub fn channel_file_names(name: &str) -> Vec<String> {
    std::iter::once(format!("Channel/{name}.chn"))
        .chain((1..=OUTPUT_CHANNELS).map(|i| format!("Channel/{name}.{i:03}")))
        .collect()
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
            .any(|w| ((w[1] - w[0]) - dt).abs() > gyrofree_record::UNIFORM_TOLERANCE * dt.abs())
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
    let names = channel_file_names(name);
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
            files.push((names[number].clone(), f));
        }
    }
    files.insert(1, (names[0].clone(), chn));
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
    let mut files = output_files(&name, kin, meta, cfc).map_err(|m| format_err(out, m))?;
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
    // The `.mme` file is written under the name asked for (`DUMMY.MME` stays upper case).
    if let (Some(first), Some(asked)) = (files.first_mut(), out.file_name()) {
        first.0 = asked.to_string_lossy().into_owned();
    }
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
