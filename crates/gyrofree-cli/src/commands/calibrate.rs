//! `gyrofree calibrate`: an array's gains, offsets, sensor turns and positions from its own
//! records (THEORY §8b). The workflow is the library's ([`gyrofree::calibrate_array`]); this
//! command reads the files, writes the array with [`gyrofree_io::write_array`] and prints.

use crate::cli::CalibrateArgs;
use crate::error::CliError;
use crate::stdout::{Stdout, outln};
use gyrofree::record::Readings;
use gyrofree::{CalibrationReport, calibrate_array, raw_geometry};
use gyrofree_io::refuse_overwriting;
use std::path::{Path, PathBuf};

pub fn run(a: &CalibrateArgs, out: &mut Stdout) -> super::Result {
    let mut inputs: Vec<(&str, &Path)> = a
        .array
        .as_deref()
        .map(|p| ("--array", p))
        .into_iter()
        .collect();
    inputs.extend(a.statics.iter().map(|p| ("--static", p.as_path())));
    inputs.extend(a.dynamics.iter().map(|p| ("--dynamic", p.as_path())));
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    if a.statics.is_empty() && a.dynamics.is_empty() {
        return Err(CliError::Usage(
            "no records: give --static records (rest poses in 3 or more orientations fix the gains, offsets and sensor turns) and/or --dynamic records (rotation fixes the sensor positions)".into(),
        ));
    }
    let first = a.statics.iter().chain(&a.dynamics).next();
    let (nominal, _, _) = super::resolve_array(
        a.array.as_deref(),
        first.map_or(Path::new(""), PathBuf::as_path),
        &a.exclude.names,
    )?;
    // The records are raw: read with the nominal geometry stripped of gains and offsets.
    let raw = raw_geometry(&nominal);
    let read = |p: &PathBuf| {
        gyrofree_io::open_record(p, &raw).map(|r| {
            let mut readings = r.readings;
            super::declare_input_cfc(&mut readings, a.input_cfc);
            readings
        })
    };
    let statics: Vec<Readings> = a.statics.iter().map(read).collect::<Result<_, _>>()?;
    let dynamics: Vec<Readings> = a.dynamics.iter().map(read).collect::<Result<_, _>>()?;
    let cal = calibrate_array(&nominal, &statics, &dynamics)?;
    gyrofree_io::write_array(&a.out, &cal.geometry)?;
    if a.json {
        outln!(
            out,
            "{}",
            serde_json::to_string_pretty(&cal.report).unwrap_or_default()
        );
    } else {
        print_table(out, &cal.report);
    }
    Ok(())
}

/// `value±std` with `digits` decimals, or `value (nominal)` when the records did not determine
/// it.
fn with_std(value: f64, std: Option<f64>, digits: usize, sign: bool) -> String {
    match (std, sign) {
        (Some(s), true) => format!("{value:+.digits$}±{s:.digits$}"),
        (Some(s), false) => format!("{value:.digits$}±{s:.digits$}"),
        (None, true) => format!("{value:+.digits$} (nominal)"),
        (None, false) => format!("{value:.digits$} (nominal)"),
    }
}

fn print_table(out: &mut Stdout, r: &CalibrationReport) {
    let rms = |x: Option<f64>| x.map_or_else(|| "–".to_owned(), |v| format!("{v:.3}"));
    outln!(
        out,
        "{} rest poses; rest residual (over its noise) rms {} → {}",
        r.rest_poses,
        rms(r.rest_rms_before),
        rms(r.rest_rms_after)
    );
    outln!(
        out,
        "\n{:<24} {:>24} {:>26}",
        "channel",
        "gain ± std",
        "offset [m/s²] ± std"
    );
    for c in &r.channels {
        let std = |s: Option<f64>| s.map_or_else(|| "nominal".to_owned(), |v| format!("{v:.2e}"));
        outln!(
            out,
            "{:<24} {:>13.6} ± {:>8} {:>15.5} ± {:>8}",
            c.column,
            c.gain,
            std(c.gain_std),
            c.offset,
            std(c.offset_std)
        );
    }
    outln!(
        out,
        "\n{:<16} {:>44} {:>44}",
        "sensor",
        "turn [deg] (x, y, z) ± std",
        "shift [mm] (x, y, z) ± std"
    );
    for s in &r.sensors {
        let turn: Vec<String> = (0..3)
            .map(|i| with_std(s.turn_deg[i], s.turn_std_deg[i], 4, true))
            .collect();
        let shift = match (s.shift_mm, s.shift_std_mm) {
            (Some(v), Some(sd)) => (0..3)
                .map(|i| with_std(v[i], sd[i], 3, true))
                .collect::<Vec<_>>()
                .join(" "),
            _ => "nominal".to_owned(),
        };
        outln!(out, "{:<16} {:>44} {:>44}", s.name, turn.join(" "), shift);
    }
    for u in &r.undetermined {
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
    for rec in &r.records {
        outln!(
            out,
            "{:<40} {:>8} {:>16} {:>16}",
            rec.file,
            rec.kind,
            f(&rec.figure_before),
            f(&rec.figure_after)
        );
    }
    outln!(
        out,
        "\n(figure: the rigid-consistency figure of `reconstruct`; above {} it warns)",
        gyrofree::FIGURE_LIMIT
    );
}
