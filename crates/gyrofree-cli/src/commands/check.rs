//! `gyrofree check`: a record's health, sensor by sensor (FORMATS.md "Checking a record"). The
//! judgement is the library's ([`gyrofree::check_record`]); this command reads the files,
//! prints the table or the JSON, and writes the corrected array file when asked.

use crate::cli::CheckArgs;
use crate::error::CliError;
use crate::stdout::{Stdout, outln};
use gyrofree::{CheckReport, Options, Saturated, three_significant as sig};
use gyrofree_io::{open_record, refuse_overwriting};

pub fn run(a: &CheckArgs, out: &mut Stdout) -> super::Result {
    let outputs: Vec<(&str, &std::path::Path)> = a
        .fixed_array
        .iter()
        .map(|p| ("--fixed-array", p.as_path()))
        .collect();
    let mut inputs = vec![("--data", a.data.as_path())];
    inputs.extend(a.array.as_deref().map(|p| ("--array", p)));
    refuse_overwriting(&inputs, &outputs)?;
    let (array, _, from_codes) =
        super::resolve_array(a.array.as_deref(), &a.data, &a.exclude.names)?;
    let opened = open_record(&a.data, &array)?;
    let mut readings = opened.readings;
    super::declare_input_cfc(&mut readings, a.input_cfc);
    let checked = gyrofree::check_record(
        &array,
        Options::default(),
        readings,
        if from_codes { "iso" } else { "file" },
    )
    .map_err(|e| e.in_file(Some(&a.data)))?;
    if let Some(path) = &a.fixed_array {
        let Some(fixed) = gyrofree::fixed_geometry(&array, &checked.findings) else {
            return Err(CliError::Usage(format!(
                "--fixed-array {}: nothing in the array file was identified as wrong ({}), so there is nothing to correct",
                path.display(),
                checked.report.record.verdict
            )));
        };
        gyrofree_io::write_array(path, &fixed)?;
    }
    if a.json {
        outln!(
            out,
            "{}",
            serde_json::to_string_pretty(&checked.report).unwrap_or_default()
        );
    } else {
        print_table(out, &checked.report);
    }
    Ok(())
}

fn print_table(out: &mut Stdout, r: &CheckReport) {
    outln!(
        out,
        "{:<8} {:<24} {:<24} {:<16} {:<28} {:>17}  fault",
        "sensor",
        "channels",
        "noise",
        "step",
        "saturated",
        "figure with/without"
    );
    for s in &r.sensors {
        let (noise, step) = (s.noise_in_words(), s.step_in_words());
        let sat: Vec<String> = s.saturated.iter().map(Saturated::in_words).collect();
        let (without, fault) = (s.figure_without_in_words(), s.fault_in_words());
        outln!(
            out,
            "{:<8} {:<24} {:<24} {:<16} {:<28} {:>17}  {fault}",
            s.name,
            s.channels.join(","),
            noise.join(","),
            step.join(","),
            if sat.is_empty() {
                "–".to_owned()
            } else {
                sat.join("; ")
            },
            format!("{:.2} / {without}", r.record.figure),
        );
    }
    let filter = r
        .record
        .input_filter
        .map_or_else(|| "none".to_owned(), |c| format!("CFC {}", sig(c)));
    outln!(
        out,
        "verdict: {} (figure {:.2}, threshold {}; input filter {filter}; array from the {})",
        r.record.verdict,
        r.record.figure,
        r.record.threshold,
        if r.record.array == "iso" {
            "ISO codes"
        } else {
            "array file"
        },
    );
}
