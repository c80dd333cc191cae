//! `gyrofree.export`: kinematics into the input of a brain model, as `gyrofree export` writes it.

use crate::input_error;
use gyrofree::Kinematics;
use gyrofree::so3::{Mat3, Vec3};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::path::PathBuf;

/// One record of `export`: a kinematics file's path, or a kinematics' (t, omega, alpha, acc,
/// orientation) arrays.
fn export_record(r: &Bound<'_, PyAny>, index: usize) -> PyResult<(Kinematics, Option<PathBuf>)> {
    if let Ok((t, omega, alpha, acc, orientation)) = r.extract::<(
        PyReadonlyArray1<'_, f64>,
        PyReadonlyArray2<'_, f64>,
        PyReadonlyArray2<'_, f64>,
        PyReadonlyArray2<'_, f64>,
        PyReadonlyArray2<'_, f64>,
    )>() {
        let t = t.as_slice().map_err(input_error)?.to_vec();
        let n = t.len();
        let rows = |a: &PyReadonlyArray2<'_, f64>, name: &str, w: usize| -> PyResult<Vec<f64>> {
            if a.shape() != [n, w] {
                return Err(input_error(format!(
                    "record {}: {name} has shape {:?}, expected ({n}, {w})",
                    index + 1,
                    a.shape()
                )));
            }
            Ok(a.as_slice().map_err(input_error)?.to_vec())
        };
        let v3 = |v: Vec<f64>| -> Vec<Vec3> {
            v.chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]))
                .collect()
        };
        let kin = Kinematics {
            t,
            omega: v3(rows(&omega, "omega", 3)?),
            alpha: v3(rows(&alpha, "alpha", 3)?),
            acc: v3(rows(&acc, "acc", 3)?),
            orientation: rows(&orientation, "orientation", 4)?
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect(),
            ..Kinematics::default()
        };
        return Ok((kin, None));
    }
    let path: PathBuf = r.extract().map_err(|_| {
        input_error(format!(
            "record {}: a gyrofree.Kinematics or the path of a kinematics file, got {}",
            index + 1,
            r.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    Ok((
        gyrofree_io::read_kinematics(&path).map_err(input_error)?,
        Some(path),
    ))
}

/// Writes kinematics as the input of a brain model (see `gyrofree.export`).
#[pyfunction]
#[pyo3(signature = (path, records, to, units, axes, anatomical, array_name, array_path, rotation, translation, part, first_curve, node, fixed_axes = false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn _export(
    py: Python<'_>,
    path: PathBuf,
    records: Vec<Bound<'_, PyAny>>,
    to: &str,
    units: &str,
    axes: Option<&str>,
    anatomical: Option<[[f64; 3]; 3]>,
    array_name: Option<String>,
    array_path: Option<PathBuf>,
    rotation: &str,
    translation: bool,
    part: i64,
    first_curve: i64,
    node: String,
    fixed_axes: bool,
) -> PyResult<()> {
    use gyrofree_io::{AxisMap, ExportOptions};
    let option = |e: gyrofree_io::OptionError| input_error(e);
    let options = ExportOptions {
        target: to.parse().map_err(option)?,
        units: units.parse().map_err(option)?,
        rotation: rotation.parse().map_err(option)?,
        part: u64::try_from(part).unwrap_or(0),
        first_curve: u64::try_from(first_curve).unwrap_or(0),
        node,
    };
    options.validate().map_err(option)?;
    let axes: AxisMap = match axes {
        Some(a) => a.parse().map_err(option)?,
        None => AxisMap::default(),
    };
    if records.is_empty() {
        return Err(input_error("export: no record given"));
    }
    if options.target != gyrofree_io::ExportTarget::Mat && records.len() > 1 {
        return Err(input_error(format!(
            "{} records given: to=\"{to}\" drives one body with one record (to=\"mat\" takes many)",
            records.len()
        )));
    }
    // The same guard as the command line's: the output names no input.
    let mut kins = Vec::with_capacity(records.len());
    let mut paths = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let (kin, p) = export_record(r, i)?;
        paths.extend(p);
        kins.push(kin);
    }
    let mut inputs: Vec<(&str, &std::path::Path)> =
        paths.iter().map(|p| ("kin", p.as_path())).collect();
    if let Some(p) = &array_path {
        inputs.push(("array", p));
    }
    gyrofree_io::refuse_overwriting(&inputs, &[("path", &path)]).map_err(input_error)?;
    let frame_matrix = anatomical.map(|r| Mat3::from_fn(|i, j| r[i][j]));
    let (frame, frame_name) = gyrofree_io::export::output_frame(
        frame_matrix
            .as_ref()
            .map(|m| (m, array_name.as_deref().unwrap_or("the array"))),
        &axes,
    );
    py.detach(|| {
        let motions = kins
            .iter()
            .map(|kin| {
                let options = gyrofree::MotionOptions {
                    translation,
                    fixed_axes,
                };
                gyrofree::prescribed_motion(kin, &frame, &frame_name, &options).map_err(|e| match e
                {
                    gyrofree::Error::NotAtRest { .. } => {
                        format!("{e}; to export the rotations only, give translation=False")
                    }
                    e => e.to_string(),
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        gyrofree_io::write_export(&path, &motions, &options).map_err(|e| e.to_string())
    })
    .map_err(input_error)
}
