//! One module per subcommand; each takes its parsed arguments and returns a [`CliError`].

pub mod batch;
pub mod calibrate;
pub mod check;
pub mod compare;
pub mod demo;
pub mod design;
pub mod export;
pub mod field;
pub mod filter;
pub mod metrics;
pub mod reconstruct;
pub mod report;
pub mod simulate;

use crate::error::CliError;
use crate::stdout::{Stdout, outln};
use gyrofree::metrics::Measures;
use std::io::IsTerminal;

/// The result of a command.
pub type Result = std::result::Result<(), CliError>;

/// Progress on stderr, only when it is a terminal.
pub fn progress(label: &str) -> impl FnMut(f64) {
    let tty = std::io::stderr().is_terminal();
    let label = label.to_owned();
    let mut last = -1i32;
    move |fraction: f64| {
        if !tty {
            return;
        }
        let pct = (fraction * 100.0).floor() as i32;
        if pct != last {
            last = pct;
            eprint!("\r{label} {pct:3}%");
            if pct >= 100 {
                eprintln!();
            }
        }
    }
}

/// A warning on stderr when the array amplifies the sensor noise much.
pub fn warn_conditioning(pipeline: &gyrofree::Pipeline, array: &std::path::Path) {
    if let Some(w) = pipeline
        .reconstructor()
        .and_then(|r| r.conditioning_warning())
    {
        warn(&format!("{}: {w}", array.display()));
    }
}

/// One warning on stderr: a line starting with `warning: ` (FORMATS.md).
pub fn warn(message: &str) {
    eprintln!("warning: {message}");
}

/// The filters' low-rate warnings on stderr.
pub fn warn_all(warnings: &[gyrofree::metrics::filter::LowRateWarning]) {
    for w in warnings {
        warn(&w.to_string());
    }
}

/// The diagnostics' warnings of a reconstructed record (it does not fit a rigid motion, the
/// sign of ω is undetermined), each naming the data file.
pub fn warn_diagnostics(diagnostics: &gyrofree::Diagnostics, data: &std::path::Path) {
    for w in &diagnostics.warnings {
        let how = if w.starts_with(gyrofree::SIGN_WARNING) {
            "; on the command line: --omega0 WX,WY,WZ"
        } else {
            ""
        };
        warn(&format!("{}: {w}{how}", data.display()));
    }
}

/// The header of the measures table.
pub fn print_measures_header(out: &mut Stdout, with_sd: bool) {
    const LABELS: [&str; 8] = [
        "PLA [g]",
        "PRV [rad/s]",
        "PRA [rad/s²]",
        "HIC15",
        "HIC36",
        "3 ms [g]",
        "BrIC",
        "DAMAGE",
    ];
    // The widths of print_measures' cells (value ± sd wider).
    let widths = if with_sd {
        [15, 15, 15, 15, 15, 9, 15, 17]
    } else {
        [9, 11, 12, 9, 9, 9, 7, 8]
    };
    let mut line = format!("{:<10}", "");
    for (label, w) in LABELS.iter().zip(widths) {
        line.push_str(&format!(" {label:>w$}"));
    }
    outln!(out, "{line}");
}

/// A value with `digits` decimals, or `–` when the record lacks its input.
fn cell(v: Option<f64>, width: usize, digits: usize) -> String {
    v.map_or_else(
        || format!("{:>width$}", "–"),
        |x| format!("{x:>width$.digits$}"),
    )
}

/// A value ± its standard deviation with `digits` decimals in `width` characters (the value
/// alone, or `–`, when there is no sd).
fn cell_sd(v: Option<f64>, sd: Option<f64>, width: usize, digits: usize) -> String {
    match (v, sd) {
        (Some(x), Some(s)) => format!("{:>width$}", format!("{x:.digits$} ± {s:.digits$}")),
        _ => cell(v, width, digits),
    }
}

/// One row of the measures table; with `sd`, each measure as value ± one standard deviation
/// (the table of [`print_measures_header`] with `with_sd`).
pub fn print_measures(
    out: &mut Stdout,
    label: &str,
    m: &Measures,
    sd: Option<&gyrofree::MeasureUncertainty>,
    with_sd: bool,
) {
    if with_sd {
        let s = sd.copied().unwrap_or_default();
        outln!(
            out,
            "{label:<10} {} {} {} {} {} {} {} {}",
            cell_sd(m.pla_g, s.pla_g, 15, 2),
            cell_sd(m.prv, s.prv, 15, 2),
            cell_sd(m.pra, s.pra, 15, 0),
            cell_sd(m.hic15, s.hic15, 15, 1),
            cell_sd(m.hic36, s.hic36, 15, 1),
            cell(m.clip3ms_g, 9, 2),
            cell_sd(m.bric, s.bric, 15, 3),
            cell_sd(m.damage, s.damage, 17, 4)
        );
        return;
    }
    outln!(
        out,
        "{label:<10} {} {} {} {} {} {} {} {}",
        cell(m.pla_g, 9, 2),
        cell(m.prv, 11, 2),
        cell(m.pra, 12, 0),
        cell(m.hic15, 9, 2),
        cell(m.hic36, 9, 2),
        cell(m.clip3ms_g, 9, 2),
        cell(m.bric, 7, 3),
        cell(m.damage, 8, 4)
    );
}

/// The array file `path` with the sensors or channels of `--exclude` left out.
pub(crate) fn array_without(
    path: &std::path::Path,
    exclude: &[String],
) -> std::result::Result<gyrofree::array::ArrayGeometry, CliError> {
    let array = gyrofree_io::read_array(path)?;
    Ok(gyrofree::exclude(&array, exclude).map_err(|e| e.in_file(Some(path)))?)
}

/// An array in words for a page or a table: its sensors and channels, e.g. `4 sensors, 12
/// accelerometer channels, 3 angular-rate channels`.
pub(crate) fn array_in_words(geometry: &gyrofree::array::ArrayGeometry) -> String {
    let mut sensors: Vec<&str> = geometry
        .channels()
        .iter()
        .map(|c| c.sensor.as_str())
        .collect();
    sensors.sort_unstable();
    sensors.dedup();
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let mut words = format!(
        "{}, {}",
        plural(sensors.len(), "sensor"),
        plural(geometry.len(), "accelerometer channel")
    );
    if !geometry.rate_channels().is_empty() {
        words.push_str(&format!(
            ", {}",
            plural(geometry.rate_channels().len(), "angular-rate channel")
        ));
    }
    words
}

/// The array of a command that reads `data`: the `--array` file less `--exclude`, or — when it
/// is left out — the one the ISO codes of a DTS export or an ISO-MME test imply
/// ([`gyrofree_io::iso_array`]). Returns the geometry, the file messages about it name (the
/// array file, or the data), and whether it came from the codes.
pub(crate) fn resolve_array(
    array: Option<&std::path::Path>,
    data: &std::path::Path,
    exclude: &[String],
) -> std::result::Result<(gyrofree::array::ArrayGeometry, std::path::PathBuf, bool), CliError> {
    match array {
        Some(path) => Ok((array_without(path, exclude)?, path.to_owned(), false)),
        None => {
            let geometry = gyrofree_io::iso_array(data)?;
            let geometry =
                gyrofree::exclude(&geometry, exclude).map_err(|e| e.in_file(Some(data)))?;
            Ok((geometry, data.to_owned(), true))
        }
    }
}

/// `--input-cfc`: the channels were filtered with this class before they were read (over what
/// the file declares).
pub(crate) fn declare_input_cfc(
    readings: &mut gyrofree::Readings,
    cfc: Option<gyrofree::metrics::filter::Cfc>,
) {
    if let Some(c) = cfc {
        readings.set_filters(vec![c.number()]);
    }
}
