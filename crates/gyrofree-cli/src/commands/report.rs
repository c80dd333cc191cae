//! `gyrofree report`: one HTML page with the measures and plots of a kinematics file.

use crate::cli::ReportArgs;
use crate::error::CliError;
use crate::guard::refuse_overwriting;
use gyrofree::metrics::MeasureOptions;
use gyrofree_io::{read_array, read_kinematics, write_text};
use gyrofree_report::{ReportInput, Trace, render_html, write_pngs};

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
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    let kin = read_kinematics(&a.kinematics)?;
    let truth = a.truth.as_ref().map(|p| read_kinematics(p)).transpose()?;
    let others = a
        .compare
        .iter()
        .map(|p| read_kinematics(p))
        .collect::<Result<Vec<_>, _>>()?;
    let frame = match &a.array {
        Some(p) => read_array(p)?.anatomical_from_body(),
        None => gyrofree::so3::Mat3::identity(),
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
    };
    let html = render_html(&input).map_err(|e| CliError::Usage(e.to_string()))?;
    if let Some(dir) = &a.png {
        std::fs::create_dir_all(dir).map_err(|e| gyrofree_io::Error::io(dir, &e))?;
        write_pngs(&input, dir).map_err(|e| CliError::Usage(format!("{}: {e}", dir.display())))?;
    }
    write_text(&a.out, &html)?;
    Ok(())
}
