//! `gyrofree export`: kinematics files into the input of a brain model.

use crate::cli::ExportArgs;
use crate::error::CliError;
use gyrofree_io::refuse_overwriting;
use gyrofree_io::{AxisMap, ExportOptions, ExportTarget, Units, read_array, read_kinematics};
use std::path::Path;

/// A head that turns more than this, rad, gets a warning for Abaqus (nodal boundary conditions
/// along fixed axes).
const ABAQUS_TURN_WARNING: f64 = 5.0 * std::f64::consts::PI / 180.0;

pub fn run(a: &ExportArgs) -> super::Result {
    let options = ExportOptions {
        target: a.to,
        units: a.units,
        rotation: a.rotation,
        part: a.part,
        first_curve: a.first_curve,
        node: a.node.clone(),
    };
    options
        .validate()
        .map_err(|e| CliError::Usage(format!("--{}: {}", e.option.replace('_', "-"), e.message)))?;
    if a.to != ExportTarget::Mat && a.inputs.len() > 1 {
        return Err(CliError::Usage(format!(
            "{} kinematics files given: --to {} drives one body with one record (--to mat takes many)",
            a.inputs.len(),
            if a.to == ExportTarget::LsDyna {
                "lsdyna"
            } else {
                "abaqus"
            }
        )));
    }
    let mut inputs: Vec<(&str, &Path)> = a.inputs.iter().map(|p| ("KIN", p.as_path())).collect();
    if let Some(p) = &a.array {
        inputs.push(("--array", p));
    }
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    let array = a.array.as_ref().map(|p| read_array(p)).transpose()?;
    let anatomical = array.as_ref().map(|g| g.anatomical_from_body());
    let array_name = a.array.as_ref().map(|p| p.display().to_string());
    let (frame, frame_name) = gyrofree_io::export::output_frame(
        anatomical.as_ref().zip(array_name.as_deref()),
        a.axes.as_ref().unwrap_or(&AxisMap::default()),
    );
    let mut motions = Vec::with_capacity(a.inputs.len());
    for p in &a.inputs {
        let kin = read_kinematics(p)?;
        let options = gyrofree::MotionOptions {
            translation: !a.no_translation,
            fixed_axes: a.fixed_axes,
        };
        let motion = gyrofree::prescribed_motion(&kin, &frame, &frame_name, &options).map_err(
            |e| match e {
                gyrofree::Error::NotAtRest { .. } => CliError::Usage(format!(
                    "{e}; to export the rotations only, give --no-translation"
                )),
                e => e.into(),
            },
        )?;
        motions.push(motion);
    }
    if a.to == ExportTarget::Mat && a.units != Units::MSKg {
        eprintln!(
            "warning: --units {} does not apply to --to mat: the MAT-file's layout fixes s, rad/s, rad/s^2 and g",
            a.units.name()
        );
    }
    for m in &motions {
        let name = m.source.as_deref().unwrap_or(Path::new("")).display();
        if a.to != ExportTarget::Mat && m.t[0] < 0.0 {
            eprintln!(
                "warning: {name}: the record begins at t = {} s; an analysis that starts at time 0 does not see the samples before it",
                m.t[0]
            );
        }
        if a.to == ExportTarget::Abaqus && !m.fixed_axes && m.max_turn > ABAQUS_TURN_WARNING {
            eprintln!(
                "warning: {name}: the head turns up to {:.1} deg; Abaqus applies nodal boundary conditions along fixed axes, so the body-frame components drive it only approximately (--fixed-axes writes them along fixed axes)",
                m.max_turn.to_degrees()
            );
        }
    }
    gyrofree_io::write_export(&a.out, &motions, &options)?;
    Ok(())
}
