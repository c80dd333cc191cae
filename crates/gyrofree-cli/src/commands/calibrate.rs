//! `gyrofree calibrate`: an array's gains, offsets, sensor turns and positions from its own
//! records (THEORY §8b).

use crate::cli::CalibrateArgs;
use crate::error::CliError;
use crate::guard::refuse_overwriting;
use crate::stdout::{Stdout, outln};
use gyrofree::array::calibrate::{
    Calibration, CalibrationError, DynamicOptions, RestOptions, calibrate_positions, calibrate_rest,
};
use gyrofree::array::{ArrayGeometry, Readings};
use gyrofree::{Options, Pipeline};
use std::path::{Path, PathBuf};

/// The rigid-consistency figure of a record (raw readings) read with `geometry`.
fn figure(geometry: &ArrayGeometry, raw: &Readings) -> Option<f64> {
    let mut r = raw.clone();
    geometry.calibrate_readings(&mut r.values);
    let kin = Pipeline::new(geometry, Options::default())
        .ok()?
        .run(r)
        .ok()?;
    kin.diagnostics.map(|d| d.figure())
}

fn error_naming(
    e: CalibrationError,
    statics: &[PathBuf],
    dynamics: &[PathBuf],
    dynamic: bool,
) -> CliError {
    let files = if dynamic { dynamics } else { statics };
    let name = |i: usize| {
        files
            .get(i)
            .map_or_else(String::new, |p| p.display().to_string())
    };
    CliError::Usage(match &e {
        CalibrationError::Channels { record, .. }
        | CalibrationError::NoRest { record, .. }
        | CalibrationError::TooShort { record, .. }
        | CalibrationError::OmegaLength { record, .. } => {
            let text = e.to_string();
            let rest = text.split_once(": ").map_or(text.as_str(), |(_, r)| r);
            format!("{}: {rest}", name(*record))
        }
        _ => format!(
            "{} ({}): {e}",
            if dynamic { "--dynamic" } else { "--static" },
            files
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

pub fn run(a: &CalibrateArgs, out: &mut Stdout) -> super::Result {
    let mut inputs: Vec<(&str, &Path)> = vec![("--array", &a.array)];
    inputs.extend(a.statics.iter().map(|p| ("--static", p.as_path())));
    inputs.extend(a.dynamics.iter().map(|p| ("--dynamic", p.as_path())));
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    if a.statics.is_empty() && a.dynamics.is_empty() {
        return Err(CliError::Usage(
            "no records: give --static records (rest poses in 3 or more orientations fix the gains, offsets and sensor turns) and/or --dynamic records (rotation fixes the sensor positions)".into(),
        ));
    }
    let nominal = gyrofree_io::read_array(&a.array)?;
    // The records are raw: read them with the nominal geometry stripped of gains and offsets.
    let mut raw_geometry = nominal.clone();
    for c in &mut raw_geometry.channels {
        c.gain = 1.0;
        c.offset = 0.0;
    }
    let read = |p: &PathBuf| gyrofree_io::read_data(p, &raw_geometry);
    let statics: Vec<Readings> = a.statics.iter().map(read).collect::<Result<_, _>>()?;
    let dynamics: Vec<Readings> = a.dynamics.iter().map(read).collect::<Result<_, _>>()?;
    let rest = if statics.is_empty() {
        Calibration::nominal(&raw_geometry)
    } else {
        calibrate_rest(
            &raw_geometry,
            &statics.iter().collect::<Vec<_>>(),
            &RestOptions::default(),
        )
        .map_err(|e| error_naming(e, &a.statics, &a.dynamics, false))?
    };
    let cal = if dynamics.is_empty() {
        rest
    } else {
        // Each record's ω by the fused method with the rest-calibrated geometry: its sign
        // orients the dynamic stage's square roots.
        let omega: Vec<Vec<gyrofree::so3::Vec3>> = dynamics
            .iter()
            .zip(&a.dynamics)
            .map(|(r, p)| {
                let mut r = r.clone();
                rest.geometry.calibrate_readings(&mut r.values);
                Pipeline::new(&rest.geometry, Options::default())
                    .and_then(|mut pl| pl.run(r))
                    .map(|k| k.omega)
                    .map_err(|e| CliError::Pipeline(e.in_file(Some(p))))
            })
            .collect::<Result<_, _>>()?;
        calibrate_positions(
            &rest,
            &dynamics.iter().collect::<Vec<_>>(),
            &omega.iter().map(Vec::as_slice).collect::<Vec<_>>(),
            &DynamicOptions::default(),
        )
        .map_err(|e| error_naming(e, &a.statics, &a.dynamics, true))?
    };
    // The calibrated file: the nominal one's name, units, reference point and frame kept.
    let mut spec = cal.geometry.to_spec();
    spec.name = nominal.name.clone();
    // Never write a file the readers would refuse (a fit gone non-finite, say).
    ArrayGeometry::from_spec(&spec).map_err(|e| {
        CliError::Usage(format!(
            "{}: the calibration did not give a valid array ({e}); nothing was written",
            a.out.display()
        ))
    })?;
    let mut text =
        serde_json::to_string_pretty(&spec).map_err(|e| CliError::Usage(e.to_string()))?;
    text.push('\n');
    gyrofree_io::write_text(&a.out, &text)?;
    let records: Vec<(&Path, &Readings, &str)> = a
        .statics
        .iter()
        .zip(&statics)
        .map(|(p, r)| (p.as_path(), r, "static"))
        .chain(
            a.dynamics
                .iter()
                .zip(&dynamics)
                .map(|(p, r)| (p.as_path(), r, "dynamic")),
        )
        .collect();
    let figures: Vec<(Option<f64>, Option<f64>)> = records
        .iter()
        .map(|(_, r, _)| (figure(&raw_geometry, r), figure(&cal.geometry, r)))
        .collect();
    if a.json {
        print_json(out, &cal, &records, &figures);
    } else {
        print_table(out, &cal, &records, &figures);
    }
    Ok(())
}

/// A number, or null when unknown (NaN standard deviations of what was left nominal).
fn num(x: Option<f64>) -> serde_json::Value {
    x.filter(|v| v.is_finite())
        .map_or(serde_json::Value::Null, |v| v.into())
}

fn print_json(
    out: &mut Stdout,
    cal: &Calibration,
    records: &[(&Path, &Readings, &str)],
    figures: &[(Option<f64>, Option<f64>)],
) {
    use serde_json::json;
    let channels: Vec<_> = cal
        .channels
        .iter()
        .map(|c| {
            json!({"column": c.column, "gain": c.gain.value, "gain_std": c.gain.std,
                   "offset": c.offset.value, "offset_std": c.offset.std})
        })
        .collect();
    let deg = 180.0 / std::f64::consts::PI;
    let sensors: Vec<_> = cal
        .sensors
        .iter()
        .map(|s| {
            json!({
                "name": s.name,
                "turn_deg": s.rotation.map(|e| e.value * deg),
                "turn_std_deg": s.rotation.map(|e| e.std * deg),
                "shift_mm": s.shift.map(|v| v.map(|e| e.value * 1e3)),
                "shift_std_mm": s.shift.map(|v| v.map(|e| e.std * 1e3)),
            })
        })
        .collect();
    let recs: Vec<_> = records
        .iter()
        .zip(figures)
        .map(|((p, _, kind), (b, a))| {
            json!({"file": p.display().to_string(), "kind": kind,
                   "figure_before": num(*b), "figure_after": num(*a)})
        })
        .collect();
    let v = json!({
        "channels": channels,
        "sensors": sensors,
        "rest_poses": cal.poses.len(),
        "rest_rms_before": cal.rest_rms.0,
        "rest_rms_after": cal.rest_rms.1,
        "undetermined": cal.undetermined,
        "records": recs,
    });
    outln!(
        out,
        "{}",
        serde_json::to_string_pretty(&v).unwrap_or_default()
    );
}

fn print_table(
    out: &mut Stdout,
    cal: &Calibration,
    records: &[(&Path, &Readings, &str)],
    figures: &[(Option<f64>, Option<f64>)],
) {
    outln!(
        out,
        "{} rest poses; rest residual (over its noise) rms {:.3} → {:.3}",
        cal.poses.len(),
        cal.rest_rms.0,
        cal.rest_rms.1
    );
    outln!(
        out,
        "\n{:<24} {:>12} {:>10} {:>14} {:>10}",
        "channel",
        "gain",
        "± std",
        "offset [m/s²]",
        "± std"
    );
    for c in &cal.channels {
        outln!(
            out,
            "{:<24} {:>12.6} {:>10.2e} {:>14.5} {:>10.2e}",
            c.column,
            c.gain.value,
            c.gain.std,
            c.offset.value,
            c.offset.std
        );
    }
    let deg = 180.0 / std::f64::consts::PI;
    outln!(
        out,
        "\n{:<16} {:>32} {:>32}",
        "sensor",
        "turn [deg] (x, y, z) ± std",
        "shift [mm] (x, y, z) ± std"
    );
    for s in &cal.sensors {
        let turn = s
            .rotation
            .map(|e| format!("{:+.4}±{:.4}", e.value * deg, e.std * deg))
            .join(" ");
        let shift = s.shift.map_or_else(
            || "nominal".to_owned(),
            |v| {
                v.map(|e| format!("{:+.3}±{:.3}", e.value * 1e3, e.std * 1e3))
                    .join(" ")
            },
        );
        outln!(out, "{:<16} {:>32} {:>32}", s.name, turn, shift);
    }
    for u in &cal.undetermined {
        outln!(out, "\nnot determined: {u}");
    }
    outln!(
        out,
        "\n{:<40} {:>8} {:>16} {:>16}",
        "record",
        "kind",
        "figure nominal",
        "figure calibrated"
    );
    let f = |x: &Option<f64>| x.map_or_else(|| "–".to_owned(), |v| format!("{v:.3}"));
    for ((p, _, kind), (b, a)) in records.iter().zip(figures) {
        outln!(
            out,
            "{:<40} {:>8} {:>16} {:>16}",
            p.display().to_string(),
            kind,
            f(b),
            f(a)
        );
    }
    outln!(
        out,
        "\n(figure: the rigid-consistency figure of `reconstruct`; above {} it warns)",
        gyrofree::FIGURE_LIMIT
    );
}
