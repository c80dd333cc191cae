//! `gyrofree report`: one HTML page with the measures and plots of a kinematics file.

use crate::cli::ReportArgs;
use crate::error::CliError;
use gyrofree::metrics::MeasureOptions;
use gyrofree_io::refuse_overwriting;
use gyrofree_io::{Outputs, read_array, read_kinematics, stage_text};
use gyrofree_report::{PNG_NAMES, ReportInput, Trace, render_html, render_pngs};
use std::io::Write as _;

fn label(p: &std::path::Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

pub fn run(a: &ReportArgs) -> super::Result {
    let mut inputs = vec![("KIN.csv", a.kinematics.as_path())];
    if let Some(t) = &a.truth {
        inputs.push(("--truth", t.as_path()));
    }
    inputs.extend(a.compare.iter().map(|p| ("--compare", p.as_path())));
    if let Some(p) = &a.array {
        inputs.push(("--array", p.as_path()));
    }
    if let Some(p) = &a.data {
        inputs.push(("--data", p.as_path()));
    }
    // Every file the command may write, the PNGs of every plot it can have included.
    let pngs: Vec<std::path::PathBuf> = a
        .png
        .iter()
        .flat_map(|dir| PNG_NAMES.iter().map(move |n| dir.join(n)))
        .collect();
    let mut outputs = vec![("--out", a.out.as_path())];
    outputs.extend(pngs.iter().map(|p| ("--png", p.as_path())));
    refuse_overwriting(&inputs, &outputs)?;
    let kin = read_kinematics(&a.kinematics)?;
    let truth = a.truth.as_ref().map(|p| read_kinematics(p)).transpose()?;
    let others = a
        .compare
        .iter()
        .map(|p| read_kinematics(p))
        .collect::<Result<Vec<_>, _>>()?;
    // The array: a file, or the ISO codes of a DTS export or ISO-MME test (`--array` naming
    // one, or `--data` without `--array`).
    let file = a.array.as_deref().filter(|p| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    });
    let codes = match (&a.array, file) {
        (Some(p), None) => Some(p.as_path()),
        (None, _) => a.data.as_deref(),
        _ => None,
    };
    let geometry = match (file, codes) {
        (Some(p), _) => Some((read_array(p)?, label(p))),
        (None, Some(p)) => Some((
            gyrofree_io::iso_array(p)?,
            format!("the ISO codes of {}", label(p)),
        )),
        (None, None) => None,
    };
    let (frame, array) = match &geometry {
        Some((g, whose)) => (
            g.anatomical_from_body(),
            format!("{whose} ({})", super::array_in_words(g)),
        ),
        None => (
            gyrofree::so3::Mat3::identity(),
            "none given (the measures are in the kinematics' own axes)".to_owned(),
        ),
    };
    let checked = match (&a.data, &geometry) {
        (Some(data), Some((g, _))) => {
            let mut readings = gyrofree_io::open_record(data, g)?.readings;
            super::declare_input_cfc(&mut readings, a.input_cfc);
            let from = if file.is_some() { "file" } else { "iso" };
            Some(
                gyrofree::check_record(g, gyrofree::Options::default(), readings, from)
                    .map_err(|e| e.in_file(Some(data)))?,
            )
        }
        _ => None,
    };
    let measures = gyrofree::kinematics_measures(&kin, &frame, &MeasureOptions::default())?;
    let primary_label = label(&a.kinematics);
    let truth_label = a.truth.as_deref().map(label);
    let other_labels: Vec<String> = a.compare.iter().map(|p| label(p)).collect();
    let input = ReportInput {
        title: a
            .title
            .clone()
            .unwrap_or_else(|| format!("gyrofree report: {primary_label}")),
        primary: Trace {
            label: &primary_label,
            kin: &kin,
        },
        method: None,
        array: Some(array),
        measures: &measures,
        truth: truth
            .as_ref()
            .zip(truth_label.as_deref())
            .map(|(k, l)| Trace { label: l, kin: k }),
        others: others
            .iter()
            .zip(&other_labels)
            .map(|(k, l)| Trace { label: l, kin: k })
            .collect(),
        measure_sd: None,
        check: checked.as_ref().map(|c| &c.report),
    };
    let html = render_html(&input).map_err(|e| CliError::Usage(e.to_string()))?;
    let pngs = match &a.png {
        Some(dir) => render_pngs(&input)
            .map_err(|e| CliError::Usage(format!("{}: {e}", dir.display())))?
            .into_iter()
            .map(|(name, bytes)| (dir.join(name), bytes))
            .collect(),
        None => Vec::new(),
    };
    write_page(&a.out, &html, a.png.as_deref(), &pngs)
}

/// The page (`out`) and the PNGs (into `png`, created when missing) together: all of them, or
/// none (an output that fails, a full disk, leaves every previous file as it was and no PNG
/// behind).
fn write_page(
    out: &std::path::Path,
    html: &str,
    png: Option<&std::path::Path>,
    pngs: &[(std::path::PathBuf, Vec<u8>)],
) -> super::Result {
    let created = match png {
        Some(dir) if !dir.exists() => {
            std::fs::create_dir_all(dir).map_err(|e| gyrofree_io::Error::io(dir, &e))?;
            Some(dir.to_owned())
        }
        _ => None,
    };
    let written = (|| {
        let mut files = Outputs::new();
        for (path, bytes) in pngs {
            files.stage(path, |w| w.write_all(bytes))?;
        }
        stage_text(&mut files, out, html)?;
        files.commit()
    })();
    if written.is_err()
        && let Some(dir) = created
    {
        let _ = std::fs::remove_dir(dir);
    }
    written?;
    Ok(())
}
