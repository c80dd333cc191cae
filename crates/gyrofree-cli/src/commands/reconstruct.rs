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
    let (array, array_path, _) = super::resolve_array(a.array.as_deref(), &a.data, &a.exclude)?;
    let options = Options {
        method: a.method,
        omega0: a.omega0,
        skip_quality: !a.quality,
        uncertainty: a.uncertainty,
        ..Options::default()
    };
    // The array is factored once, before the (large) data file is read.
    let mut pipeline = Pipeline::new(&array, options).map_err(|e| e.in_file(Some(&array_path)))?;
    super::warn_conditioning(&pipeline, &array_path);
    let OpenedRecord {
        mut readings,
        origin,
    } = open_record(&a.data, &array)?;
    super::declare_input_cfc(&mut readings, a.input_cfc);
    let (kin, warnings) = pipeline.run_filtered(readings, a.cfc, a.output_cfc, a.padding)?;
    warn_all(&warnings);
    super::warn_diagnostics(&kin.diagnostics, &a.data);
    if a.uncertainty && !is_csv(&a.out) {
        eprintln!(
            "warning: {}: an ISO-MME test has no channels for standard deviations; --uncertainty is written to CSV outputs only",
            a.out.display()
        );
    }
    let cfc = a.output_cfc.map(|c| c.number() as u32);
    write_output(&a.out, &kin.kinematics, &origin, cfc)?;
    Ok(())
}

/// `true` unless `out` names an ISO-MME test (`.mme` or `.zip`).
fn is_csv(out: &std::path::Path) -> bool {
    !out.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mme") || e.eq_ignore_ascii_case("zip"))
}
