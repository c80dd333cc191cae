//! `gyrofree metrics`: the head-impact measures of a kinematics file, or of any CSV with t and
//! some of ω, α and the specific force.

use super::{print_measures, print_measures_header};
use crate::cli::MetricsArgs;
use crate::stdout::{Stdout, outln};
use gyrofree::metrics::{BricConstants, MeasureOptions};
use gyrofree_io::{read_array, read_series};
use std::io::Read as _;

/// Above this sampling interval (s) the sample-point HIC search can be well below the exact one.
const HIC_COARSE_STEP: f64 = 1e-4;

/// `true` when the first line of the CSV at `path` names the `_sd` columns of
/// `reconstruct --uncertainty` (not for other formats, nor when the file cannot be read: the
/// reader reports that).
fn has_sd_columns(path: &std::path::Path) -> bool {
    use std::io::BufRead;
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut first = String::new();
    let mut r = std::io::BufReader::new(f).take(1 << 16);
    r.read_line(&mut first).is_ok() && first.split(',').any(|c| c.trim() == "omega_x_sd")
}

pub fn run(a: &MetricsArgs, out: &mut Stdout) -> super::Result {
    let series = read_series(&a.kinematics)?;
    if has_sd_columns(&a.kinematics) {
        super::warn(&format!(
            "{}: its _sd columns are each sample's standard deviation; the measures' own figures need how the errors are correlated in time, which the file does not hold: batch --uncertainty (or Python gf.metrics on the reconstruction) gives them",
            a.kinematics.display()
        ));
    }
    let frame = match &a.array {
        Some(p) => read_array(p)?.anatomical_from_body(),
        None => gyrofree::so3::Mat3::identity(),
    };
    let bric = match a.bric_critical {
        Some(c) => BricConstants::Custom([c.x, c.y, c.z]),
        None => a.bric,
    };
    let options = MeasureOptions {
        bric,
        damage_convention: a.damage_convention,
        damage_window: a.damage_window,
        hic_interpolate: a.hic_interpolate,
        hic_windows_ms: a.hic_window.clone(),
    };
    let has_acc = series.acc.is_some() || series.acc_mag.is_some();
    if has_acc && !a.hic_interpolate {
        let coarsest = series.t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        if coarsest > HIC_COARSE_STEP * (1.0 + 1e-9) {
            super::warn(&format!(
                "{}: sampling interval up to {:.3} ms (above 0.1 ms): HIC over sample points can come out up to 10 % low; --hic-interpolate gives the exact maximum",
                a.kinematics.display(),
                coarsest * 1e3
            ));
        }
    }
    let m = gyrofree::series_measures(
        &series,
        &frame,
        &options,
        a.omega_cfc,
        gyrofree::metrics::filter::Padding::default(),
    )?;
    if a.json {
        let json = serde_json::to_string_pretty(&m).unwrap_or_else(|e| unreachable!("{e}"));
        outln!(out, "{json}");
    } else {
        print_measures_header(out, false);
        print_measures(out, "record", &m, None, false);
        let c = m.bric_critical;
        outln!(
            out,
            "\nPLA is the peak specific force at the reference point (gravity not removed); 3 ms: cumulative clip; BrIC with the {} constants ({}, {}, {} rad/s); DAMAGE in the {} convention; HIC {}; α: {}",
            m.bric_constants.name().to_uppercase(),
            c[0],
            c[1],
            c[2],
            m.damage_convention.name(),
            if m.hic_interpolated {
                "with interpolated window ends"
            } else {
                "over sample points"
            },
            m.alpha_source
        );
        for note in [&m.hic15_note, &m.hic36_note].into_iter().flatten() {
            outln!(out, "note: {note}");
        }
    }
    Ok(())
}
