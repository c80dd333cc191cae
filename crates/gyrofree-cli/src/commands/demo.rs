//! `gyrofree demo`: the built-in impact, simulated, reconstructed by every method, compared.

use super::{print_measures, print_measures_header, progress};
use crate::cli::DemoArgs;
use crate::stdout::{Stdout, outln};
use gyrofree::metrics::MeasureOptions;
use gyrofree::record::STANDARD_GRAVITY;
use gyrofree::so3::Vec3;
use gyrofree::{Kinematics, Method, Options, Pipeline, Reconstruction, compare, truth_kinematics};
use gyrofree_io::builtin;
use gyrofree_io::{Outputs, stage_data, stage_kinematics, stage_text};

fn peaks(k: &Kinematics) -> (f64, f64, f64) {
    let m = |v: &[Vec3]| v.iter().map(|x| x.norm()).fold(0.0, f64::max);
    (m(&k.acc) / STANDARD_GRAVITY, m(&k.omega), m(&k.alpha))
}

pub fn run(a: &DemoArgs, out: &mut Stdout) -> super::Result {
    let scenario = builtin::scenario();
    let array = builtin::array();
    let mut bar = progress("simulating");
    let tr = gyrofree::sim::simulate_with_progress(&scenario, &mut bar)
        .map_err(|source| gyrofree::Error::Scenario { path: None, source })?;
    let rec = gyrofree::sim::record(&tr, &array, &scenario.sensor_errors);
    let readings = &rec.readings;
    let truth = truth_kinematics(&tr, &array.reference_point());
    print_header(out, &scenario, &array, readings, &truth);
    // One factorisation of the array serves every method.
    let mut pipeline = Pipeline::new(&array, Options::default())?;
    let mut results = Vec::new();
    let mut fused_sd = None;
    for method in Method::ALL {
        // As `reconstruct` writes it by default (no quality column), so the files match.
        pipeline.set_options(Options {
            method,
            skip_quality: true,
            uncertainty: true,
            ..Options::default()
        });
        let mut rec = Reconstruction::default();
        pipeline.run_into(readings, &mut rec)?;
        super::warn_diagnostics(
            &rec.diagnostics,
            std::path::Path::new(&format!("demo ({method})")),
        );
        let frame = array.anatomical_from_body();
        let figures = match &rec.posterior {
            Some(p) => Some(gyrofree::measures_with_uncertainty(
                &rec.kinematics,
                p,
                &frame,
                &MeasureOptions::default(),
                gyrofree::DEFAULT_DRAWS,
            )?),
            None => None,
        };
        // The files as `reconstruct` writes them by default (no sd columns); the fused record's
        // sd kept for the report's bands.
        let mut kin = rec.kinematics;
        if method == Method::Fused {
            fused_sd.clone_from(&kin.sd);
        }
        kin.sd = None;
        let c = compare(&kin, &truth)?;
        let (pla, prv, pra) = peaks(&kin);
        outln!(
            out,
            "{:<10} {pla:>9.2} {prv:>11.2} {pra:>12.0} {:>8.3}% {:>8.3}% {:>8.3}% {:>12.3}",
            method.to_string(),
            100.0 * c.omega,
            100.0 * c.alpha,
            100.0 * c.acc,
            1e3 * c.orientation_rad
        );
        results.push((method, kin, figures));
    }
    outln!(
        out,
        "\nerrors: peak error norm over peak true norm (ω, α, acc); peak orientation angle (Q)"
    );
    outln!(
        out,
        "integrate starts from ω(0) = 0 (the truth here); sqrt from the + sign; fused needs neither"
    );
    outln!(
        out,
        "\nhead-impact measures (PLA of the specific force; 3 ms cumulative clip; BrIC with the MPS constants; DAMAGE in the reference convention),\nestimates ± one standard deviation, bias-corrected as `batch --uncertainty` reports them:"
    );
    print_measures_header(out, true);
    let frame = array.anatomical_from_body();
    print_measures(
        out,
        "truth",
        &gyrofree::kinematics_measures(&truth, &frame, &MeasureOptions::default())?,
        None,
        true,
    );
    for (method, kin, figures) in &results {
        let plain;
        let (m, sd) = match figures {
            Some((m, sd)) => (m, Some(sd)),
            None => {
                plain = gyrofree::kinematics_measures(kin, &frame, &MeasureOptions::default())?;
                (&plain, None)
            }
        };
        print_measures(out, &method.to_string(), m, sd, true);
    }
    if let Some(dir) = &a.out_dir {
        write_files(out, dir, (&array, &rec), &truth, &results, fused_sd)?;
    }
    Ok(())
}

/// What one method gave: its kinematics and, where its posterior gave them, the measures ± sd.
type MethodResult = (
    Method,
    Kinematics,
    Option<(gyrofree::metrics::Measures, gyrofree::MeasureUncertainty)>,
);

/// The demo's files in `dir` (created when missing), all of them or none: the scenario and
/// array, the data, the truth, each method's kinematics and the report page (the fused record
/// with its sd, `fused_sd`, for the bands; the readings judged as `gyrofree check` judges them
/// for the page's table).
fn write_files(
    out: &mut Stdout,
    dir: &std::path::Path,
    (array, rec): (&gyrofree::array::ArrayGeometry, &gyrofree::sim::Record),
    truth: &Kinematics,
    results: &[MethodResult],
    fused_sd: Option<gyrofree::record::StandardDeviations>,
) -> super::Result {
    let readings = &rec.readings;
    let frame = array.anatomical_from_body();
    std::fs::create_dir_all(dir).map_err(|e| gyrofree_io::Error::io(dir, &e))?;
    // All the files or none: staged, then renamed together.
    let mut files = Outputs::new();
    stage_text(
        &mut files,
        &dir.join("scenario.json"),
        builtin::SCENARIO_JSON,
    )?;
    stage_text(&mut files, &dir.join("array.json"), builtin::ARRAY_JSON)?;
    stage_data(
        &mut files,
        &dir.join("data.csv"),
        array,
        readings,
        &rec.clipped,
        &rec.rate_clipped,
    )?;
    stage_kinematics(&mut files, &dir.join("truth.csv"), truth)?;
    for (method, kin, _) in results {
        stage_kinematics(&mut files, &dir.join(format!("kin_{method}.csv")), kin)?;
    }
    // The fused record with its figures: bands from its sd, measures ± sd.
    let fused_kin = Kinematics {
        sd: fused_sd,
        ..results[0].1.clone()
    };
    let frame_measures =
        gyrofree::kinematics_measures(&results[0].1, &frame, &MeasureOptions::default())?;
    let figures = results[0].2.as_ref().map(|(m, sd)| (m, sd));
    let primary = &fused_kin;
    let labels: Vec<String> = results.iter().map(|(m, _, _)| m.to_string()).collect();
    // The readings judged as `gyrofree check` judges them, for the page's table.
    let checked = gyrofree::check_record(array, Options::default(), readings.clone(), "file")?;
    let report = gyrofree_report::render_html(&gyrofree_report::ReportInput {
        title: "gyrofree demo: built-in helmet impact, every method against the truth".into(),
        primary: gyrofree_report::Trace {
            label: &labels[0],
            kin: primary,
        },
        method: Some(labels[0].clone()),
        array: Some(format!(
            "the built-in mouthguard array, array.json ({})",
            super::array_in_words(array)
        )),
        measures: &frame_measures,
        truth: Some(gyrofree_report::Trace {
            label: "truth",
            kin: truth,
        }),
        others: results[1..]
            .iter()
            .zip(&labels[1..])
            .map(|((_, k, _), l)| gyrofree_report::Trace { label: l, kin: k })
            .collect(),
        measure_sd: figures,
        check: Some(&checked.report),
    })
    .map_err(|e| crate::error::CliError::Usage(e.to_string()))?;
    stage_text(&mut files, &dir.join("report.html"), &report)?;
    files.commit()?;
    outln!(
        out,
        "\nwrote scenario.json, array.json, data.csv, truth.csv, kin_<method>.csv and report.html to {}",
        dir.display()
    );
    outln!(
        out,
        "rerun by hand:\n  gyrofree simulate --scenario {d}/scenario.json --array {d}/array.json --data {d}/data.csv --truth {d}/truth.csv\n  gyrofree reconstruct --array {d}/array.json --data {d}/data.csv --out {d}/kin_fused.csv\n  gyrofree compare {d}/kin_fused.csv {d}/truth.csv",
        d = dir.display()
    );
    Ok(())
}

/// The demo's first lines: the record, and the table's header with the truth's peaks.
fn print_header(
    out: &mut Stdout,
    scenario: &gyrofree::sim::Scenario,
    array: &gyrofree::array::ArrayGeometry,
    readings: &gyrofree::Readings,
    truth: &Kinematics,
) {
    let e = &scenario.sensor_errors;
    outln!(
        out,
        "gyrofree demo: built-in helmet impact read by the built-in mouthguard array"
    );
    outln!(
        out,
        "  {} samples at {} Hz over {} s; {} channels; sensor noise {} m/s², bias ±{} m/s² per channel (seed {})",
        readings.len(),
        scenario.sample_rate,
        scenario.duration,
        array.len(),
        e.noise_std,
        e.bias,
        e.seed
    );
    outln!(
        out,
        "  peaks are of the specific force at the reference point (gravity not removed)\n"
    );
    outln!(
        out,
        "{:<10} {:>9} {:>11} {:>12} {:>9} {:>9} {:>9} {:>12}",
        "",
        "PLA [g]",
        "PRV [rad/s]",
        "PRA [rad/s²]",
        "ω err",
        "α err",
        "acc err",
        "Q err [mrad]"
    );
    let (pla, prv, pra) = peaks(truth);
    outln!(
        out,
        "{:<10} {pla:>9.2} {prv:>11.2} {pra:>12.0} {:>9} {:>9} {:>9} {:>12}",
        "truth",
        "–",
        "–",
        "–",
        "–"
    );
}
