//! Writing data CSVs (what `simulate` writes).

use super::{ArrayGeometry, Error, Outputs, Path, Readings, push_f64};
use std::io::Write;

/// Writes a data CSV (`t`, then one column per channel in the array's `acceleration_unit`, the
/// rate columns in its `rate_unit`, then `clipped`: 1 where any channel of the sample saturated)
/// atomically. `readings` are as used (SI); for an array with gains and offsets the file holds
/// them raw, `gain · reading + offset`, as its sensors would read them. `clipped` flags the
/// accelerometer readings, `rate_clipped` the rate readings (empty: none clipped).
///
/// # Errors
/// [`Error::NonFinite`] naming the line of the first non-finite time or reading (nothing is
/// written); [`Error::Io`] naming the file.
pub fn write_data(
    path: &Path,
    geometry: &ArrayGeometry,
    readings: &Readings,
    clipped: &[bool],
    rate_clipped: &[bool],
) -> Result<(), Error> {
    let mut outputs = Outputs::new();
    stage_data(
        &mut outputs,
        path,
        geometry,
        readings,
        clipped,
        rate_clipped,
    )?;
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
    readings: &Readings,
    clipped: &[bool],
    rate_clipped: &[bool],
) -> Result<(), Error> {
    let (t, values_si) = (readings.t(), readings.values());
    let k = geometry.len();
    let r = geometry.rate_channels().len();
    let n = t.len();
    let rates_raw: Vec<f64> = readings
        .rates()
        .chunks_exact(r.max(1))
        .flat_map(|row| {
            row.iter()
                .zip(geometry.rate_channels())
                .map(|(v, c)| (v * c.gain + c.offset) / geometry.rate_scale())
        })
        .collect();
    if readings.rate_channels() != r || rates_raw.len() != n * r {
        return Err(Error::io(
            path,
            &std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "{} rate readings do not make {n} samples of {r} rate channels",
                    readings.rates().len()
                ),
            ),
        ));
    }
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
        if rates_raw[i * r..(i + 1) * r].iter().any(|v| !v.is_finite()) {
            return bad("a rate reading");
        }
    }
    outputs.stage(path, |w| {
        let mut line = String::from("t");
        for c in geometry
            .columns()
            .into_iter()
            .chain(geometry.rate_columns())
        {
            line.push(',');
            line.push_str(c);
        }
        line.push_str(",clipped\n");
        w.write_all(line.as_bytes())?;
        for (i, &ti) in t.iter().enumerate() {
            line.clear();
            push_f64(&mut line, ti);
            for v in &values_si[i * k..(i + 1) * k] {
                line.push(',');
                push_f64(&mut line, v / geometry.acceleration_scale());
            }
            for v in &rates_raw[i * r..(i + 1) * r] {
                line.push(',');
                push_f64(&mut line, *v);
            }
            let any = clipped[i * k..(i + 1) * k].iter().any(|&c| c)
                || rate_clipped
                    .get(i * r..(i + 1) * r)
                    .is_some_and(|f| f.iter().any(|&c| c));
            line.push_str(if any { ",1\n" } else { ",0\n" });
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })
}
