//! Reading a test's channels as readings (the array's columns) or as measure series.

use super::{
    ArrayGeometry, ChannelFile, Dimension, Error, LineMap, Meta, Path, Readings, Test, Vec3, find,
    format_err, mme_err, quote, unit,
};

/// A channel's values in SI after checking its unit is `want` (taken out of `ch`, scaled in
/// place): NOVALUE is an error naming the channel file and line.
pub(super) fn si_values(ch: &mut ChannelFile, want: Dimension) -> Result<Vec<f64>, Error> {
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
    let mut values = std::mem::take(&mut ch.values);
    for x in &mut values {
        *x *= k;
    }
    Ok(values)
}

fn unit_line(ch: &ChannelFile) -> usize {
    find(&ch.header, "Unit").map_or(1, |e| e.line)
}

/// The times of a channel: `t0 + i·Δt`, or the named reference channel's values.
pub(super) fn times(test: &mut Test, ch: &ChannelFile, n: usize) -> Result<Vec<f64>, Error> {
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
            let mut tc = test.read_channel(idx)?;
            let t = si_values(&mut tc, Dimension::Time)?;
            // Explicit times are checked where they are: the time channel's file and line.
            if let Err(e) = gyrofree_record::SampleTimes::new(&t) {
                let index = match e {
                    gyrofree_record::TimeError::NonFinite { index, .. }
                    | gyrofree_record::TimeError::NotIncreasing { index, .. } => index,
                    _ => 0,
                };
                return Err(mme_err(
                    &tc.file,
                    tc.first_line + index,
                    None,
                    format!("times: {e}"),
                ));
            }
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
    read_test(path, geometry).map(|(r, _)| r)
}

/// [`read_data`] and the test's [`Meta`] (what an output test takes from it), from one opening
/// of the test.
///
/// # Errors
/// As [`read_data`].
pub fn read_test(path: &Path, geometry: &ArrayGeometry) -> Result<(Readings, Meta), Error> {
    let mut test = Test::open(path)?;
    let meta = super::write::meta_of(&test, geometry);
    // The accelerometer columns, then the rate columns (ISO-MME `…AV…` channels, each in its
    // own unit of angular velocity).
    let k_acc = geometry.len();
    let columns: Vec<&str> = geometry
        .columns()
        .into_iter()
        .chain(geometry.rate_columns())
        .collect();
    let k = columns.len();
    let dimension = |col: usize| {
        if col < k_acc {
            Dimension::Acceleration
        } else {
            Dimension::AngularVelocity
        }
    };
    let mut picked: Vec<usize> = Vec::with_capacity(k);
    for c in &columns {
        let i = test.find_channel(c).map_err(|m| {
            format_err(path, format!("array column {}: {m} (the array file's columns must name the test's channels by their 16-character codes)", quote(c)))
        })?;
        // Two columns reading one channel (`…ACXA` and `…ACX?`) would count one sensor twice.
        if let Some(j) = picked.iter().position(|&p| p == i) {
            return Err(format_err(
                path,
                format!(
                    "array columns {} and {} both read channel {}: each channel may be read once",
                    quote(columns[j]),
                    quote(c),
                    quote(&test.channels[i].code)
                ),
            ));
        }
        picked.push(i);
    }
    // Channel files are read and parsed as they are read by other threads, two at a time (at
    // most two channels' values beside the merged ones), then merged sample-major.
    let mut merged = Merged {
        k,
        values: Vec::new(),
        first: None,
        classes: Vec::new(),
        k_acc,
    };
    std::thread::scope(|scope| -> Result<(), Error> {
        type Parsed = Result<(ChannelFile, Vec<f64>), Error>;
        let mut pending: std::collections::VecDeque<(
            usize,
            std::thread::ScopedJoinHandle<'_, Parsed>,
        )> = std::collections::VecDeque::new();
        let join = |h: std::thread::ScopedJoinHandle<'_, Parsed>| {
            h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))
        };
        for (col, &i) in picked.iter().enumerate() {
            let (file, code, source) = test.channel_source(i)?;
            let parse = std::thread::Builder::new()
                .spawn_scoped(scope, move || {
                    let mut ch = source.parse(file, &code)?;
                    let v = si_values(&mut ch, dimension(col))?;
                    Ok((ch, v))
                })
                .map_err(|e| Error::io(path, &e))?;
            pending.push_back((col, parse));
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
    let Merged {
        values,
        first,
        classes,
        ..
    } = merged;
    let first = first.ok_or_else(|| format_err(path, "the array reads no channel"))?;
    let t = times(&mut test, &first, values.len() / k.max(1))?;
    let source = first.file.clone();
    let mut lines = LineMap::default();
    lines.push(0, first.first_line);
    gyrofree_record::SampleTimes::new(&t)
        .map_err(|e| format_err(&source, format!("times: {e}")))?;
    let mut readings = crate::data::assemble(geometry, t, values, k - k_acc, source.clone(), lines)
        .map_err(|e| format_err(&source, e))?;
    declare_classes(&mut readings, &classes);
    Ok((readings, meta))
}

/// What an accelerometer channel's `Channel frequency class` says: `Ok(None)` unfiltered or not
/// given (`0`, `NOVALUE`, empty), `Ok(Some(class))` for an SAE J211 class (a number, or the
/// ISO/TS 13499 letter A = 1000, B = 600, C = 180, D = 60), `Err(text)` for anything else.
fn frequency_class(ch: &ChannelFile) -> Result<Option<f64>, String> {
    let Some(e) = find(&ch.header, "Channel frequency class") else {
        return Ok(None);
    };
    let v = e.value.trim();
    let class = match v.to_ascii_uppercase().as_str() {
        "" | "0" | "NOVALUE" => return Ok(None),
        "A" | "1000" => 1000.0,
        "B" | "600" => 600.0,
        "C" | "180" => 180.0,
        "D" | "60" => 60.0,
        _ => return Err(v.to_owned()),
    };
    Ok(Some(class))
}

/// The accelerometer channels' declared classes on the readings: one class for all is the
/// record's filter; channels that differ draw a warning and the lowest class declared (the
/// strongest filter) models them all; a class that is not J211's draws a warning and is not
/// modelled.
pub(crate) fn declare_classes(
    readings: &mut Readings,
    classes: &[(String, Result<Option<f64>, String>)],
) {
    let mut declared: Vec<f64> = Vec::new();
    for (code, c) in classes {
        match c {
            Ok(Some(v)) => declared.push(*v),
            Ok(None) => {}
            Err(text) => readings.push_note(format!(
                "channel {code} declares channel frequency class {}, not an SAE J211 class (60, 180, 600, 1000 or A–D): its filter is not modelled (give --input-cfc)",
                quote(text)
            )),
        }
    }
    let Some(lowest) = declared.iter().copied().reduce(f64::min) else {
        return;
    };
    let all_same = classes
        .iter()
        .all(|(_, c)| matches!(c, Ok(Some(v)) if *v == lowest));
    if !all_same {
        let list: Vec<String> = classes
            .iter()
            .map(|(code, c)| match c {
                Ok(Some(v)) => format!("{code} {v}"),
                Ok(None) => format!("{code} none"),
                Err(t) => format!("{code} {t}"),
            })
            .collect();
        readings.push_note(format!(
            "the accelerometer channels differ in channel frequency class ({}): all are modelled as filtered with CFC {lowest}, the strongest; give --input-cfc to say otherwise",
            list.join(", ")
        ));
    }
    readings.push_filter(lowest);
}

/// Channels merged into sample-major values, checked against the first one merged.
struct Merged {
    k: usize,
    values: Vec<f64>,
    /// The first channel merged (its values taken out).
    first: Option<ChannelFile>,
    /// Each accelerometer channel's code and declared frequency class.
    classes: Vec<(String, Result<Option<f64>, String>)>,
    /// Accelerometer columns (the first `k_acc`).
    k_acc: usize,
}

impl Merged {
    fn add(&mut self, col: usize, ch: ChannelFile, v: &[f64]) -> Result<(), Error> {
        let k = self.k;
        if col < self.k_acc {
            self.classes.push((ch.code.clone(), frequency_class(&ch)));
        }
        match &self.first {
            None => {
                self.values = vec![0.0; v.len() * k];
                // Its values were taken by `si_values`: what is kept is its header.
                self.first = Some(ch);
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
    first: &ChannelFile,
    n0: usize,
    ch: &ChannelFile,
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
        Some(("Reference channel", {
            let shown = |r: &Option<String>| {
                r.as_deref()
                    .map_or_else(|| "none (implicit times)".to_owned(), quote)
            };
            format!(
                "{}, {} has {}",
                shown(&ch.reference),
                f.code,
                shown(&f.reference)
            )
        }))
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
pub fn read_series(path: &Path) -> Result<gyrofree_record::Series, Error> {
    let mut test = Test::open(path)?;
    let mut series = gyrofree_record::Series {
        source: Some(path.to_owned()),
        ..gyrofree_record::Series::default()
    };
    let mut reference: Option<ChannelFile> = None;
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
            let mut ch = test.read_channel(i)?;
            let v = si_values(&mut ch, dim)?;
            match &reference {
                None => {
                    series.t = times(&mut test, &ch, v.len())?;
                    reference = Some(ch);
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
    // Later errors about the series (times a measure cannot use) name its first channel file.
    if let Some(r) = &reference {
        series.source = Some(r.file.clone());
    }
    if series.omega.is_none() && series.alpha.is_none() && series.acc.is_none() {
        return Err(format_err(
            path,
            "no head channels: expected ??HEAD0000??AVX? (…Y, …Z), ??HEAD0000??AAX? or ??HEAD0000??ACX?",
        ));
    }
    Ok(series)
}
