//! `gyrofree field`: the peak of the acceleration field at every node of a point set or mesh.

use crate::cli::FieldArgs;
use crate::error::CliError;
use gyrofree::array::field::Points;
use gyrofree::so3::Vec3;
use gyrofree::{Options, Pipeline};
use gyrofree_io::open_record;
use gyrofree_io::refuse_overwriting;

pub fn run(a: &FieldArgs) -> super::Result {
    let ext = a
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "vtk" && ext != "csv" {
        return Err(CliError::Usage(format!(
            "{}: output must end in .vtk or .csv",
            a.out.display()
        )));
    }
    let mut inputs = vec![
        ("--data", a.data.as_path()),
        ("--points", a.points.as_path()),
    ];
    inputs.extend(a.array.as_deref().map(|p| ("--array", p)));
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    let (array, array_path, _) = super::resolve_array(a.array.as_deref(), &a.data, &[])?;
    // The array is factored once, before the (large) data file is read.
    let mut pipeline =
        Pipeline::new(&array, Options::default()).map_err(|e| e.in_file(Some(&array_path)))?;
    super::warn_conditioning(&pipeline, &array_path);
    let mesh = gyrofree_mesh::read_mesh(&a.points)?;
    let scale = a.unit.metres();
    let body: Vec<Vec3> = mesh.points.iter().map(|p| p * scale).collect();
    let points = Points::from_vecs(&body);
    let readings = open_record(&a.data, &array)?.readings;
    let peaks = pipeline.field_peaks(&readings, &points, a.gravity_removed)?;
    if ext == "vtk" {
        gyrofree_mesh::write_field_vtk(&a.out, &mesh, &peaks.peak, &peaks.t_peak)?;
    } else {
        gyrofree_mesh::write_field_csv(&a.out, &mesh, &peaks.peak, &peaks.t_peak)?;
    }
    Ok(())
}
