//! `gyrofree reconstruct`: readings in, kinematics out.

use super::warn_all;
use crate::cli::ReconstructArgs;
use gyrofree::{Options, Pipeline};
use gyrofree_io::refuse_overwriting;
use gyrofree_io::{OpenedRecord, open_record, write_output};

pub fn run(a: &ReconstructArgs) -> super::Result {
    let mut inputs = vec![("--data", a.data.as_path())];
    inputs.extend(a.array.as_deref().map(|p| ("--array", p)));
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    let (array, array_path, _) =
        super::resolve_array(a.array.as_deref(), &a.data, &a.exclude.names)?;
    let options = Options::asked(a.run.method, a.omega0, a.quality, a.uncertainty);
    // The array is factored once, before the (large) data file is read.
    let mut pipeline = Pipeline::new(&array, options).map_err(|e| e.in_file(Some(&array_path)))?;
    super::warn_conditioning(&pipeline, &array_path);
    let OpenedRecord {
        mut readings,
        origin,
    } = open_record(&a.data, &array)?;
    super::declare_input_cfc(&mut readings, a.run.input_cfc);
    if !is_csv(&a.out) {
        uniform_for_isomme(&readings, &a.data, &a.out)?;
    }
    let (kin, warnings) =
        pipeline.run_filtered(readings, a.run.cfc, a.run.output_cfc, a.run.padding)?;
    warn_all(&warnings);
    super::warn_diagnostics(&kin.diagnostics, &a.data);
    if a.uncertainty && !is_csv(&a.out) {
        eprintln!(
            "warning: {}: an ISO-MME test has no channels for standard deviations; --uncertainty is written to CSV outputs only",
            a.out.display()
        );
    }
    let cfc = a.run.output_cfc.map(|c| c.number() as u32);
    write_output(&a.out, &kin.kinematics, &origin, cfc)?;
    Ok(())
}

/// `true` unless `out` names an ISO-MME test (`.mme` or `.zip`).
fn is_csv(out: &std::path::Path) -> bool {
    !out.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mme") || e.eq_ignore_ascii_case("zip"))
}

/// An ISO-MME output needs uniformly sampled times (its channels give a first time and an
/// interval): refused before the reconstruction, naming the data file and its first uneven line.
fn uniform_for_isomme(
    readings: &gyrofree::Readings,
    data: &std::path::Path,
    out: &std::path::Path,
) -> super::Result {
    let t = readings.t();
    // The readings' times were checked increasing when they were read.
    let Some(k) = gyrofree::record::SampleTimes::new(t)
        .ok()
        .and_then(|s| s.first_uneven())
    else {
        return Ok(());
    };
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    Err(crate::error::CliError::Usage(format!(
        "{}: {}: the times are not uniformly sampled (a step of {:e} s there, {dt:e} s on average), which the ISO-MME output {} needs (its channels give a first time and one interval); write a CSV output instead",
        data.display(),
        readings.lines().describe(k),
        t[k] - t[k - 1],
        out.display()
    )))
}
