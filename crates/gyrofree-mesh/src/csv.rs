//! CSV point sets (`x,y,z` columns, others ignored, `#` comments) in; `x,y,z,peak,t_peak` out.

use crate::{Location, Mesh, MeshError, Topology, check_values, err, number};
use gyrofree_io::number::quote;
use gyrofree_io::{push_row, write_atomic};
use gyrofree_so3::Vec3;
use std::io::Write;
use std::path::Path;

pub(crate) fn read(path: &Path, text: &str) -> Result<Mesh, MeshError> {
    // A UTF-8 byte-order mark (Excel writes one) is not part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
    let (hl, header) = lines
        .by_ref()
        .find(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'))
        .ok_or_else(|| err(path, 1, "empty file: no header line"))?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |n: &str| {
        cols.iter()
            .position(|c| *c == n)
            .ok_or_else(|| MeshError::Syntax {
                path: path.to_owned(),
                at: Location::Line(hl),
                column: Some(n.to_owned()),
                message: "missing column in the header".into(),
            })
    };
    let idx = [find("x")?, find("y")?, find("z")?];
    let mut points = Vec::new();
    for (ln, l) in lines {
        if l.trim().is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        let mut v = [0.0; 3];
        for (k, &i) in idx.iter().enumerate() {
            let tok = f.get(i).ok_or_else(|| MeshError::Syntax {
                path: path.to_owned(),
                at: Location::Line(ln),
                column: Some(["x", "y", "z"][k].into()),
                message: format!("row has {} fields, the header {}", f.len(), cols.len()),
            })?;
            v[k] = number(path, ln, tok.trim()).map_err(|_| MeshError::Syntax {
                path: path.to_owned(),
                at: Location::Line(ln),
                column: Some(["x", "y", "z"][k].into()),
                message: format!("cannot parse {} as a finite number", quote(tok.trim())),
            })?;
        }
        points.push(Vec3::from(v));
    }
    Ok(Mesh {
        points,
        topology: Topology::Points,
    })
}

/// Writes `x,y,z,peak,t_peak` (coordinates as in the input file) atomically.
///
/// # Errors
/// [`MeshError::BadValues`] when `peak` or `t_peak` does not have one finite value per point
/// (nothing is written); [`MeshError::Io`] naming the file.
pub fn write_field_csv(
    path: &Path,
    mesh: &Mesh,
    peak: &[f64],
    t_peak: &[f64],
) -> Result<(), MeshError> {
    check_values(path, mesh, peak, t_peak)?;
    Ok(write_atomic(path, |w| {
        w.write_all(b"x,y,z,peak,t_peak\n")?;
        let mut line = Vec::new();
        for ((p, a), t) in mesh.points.iter().zip(peak).zip(t_peak) {
            line.clear();
            push_row(&mut line, &[p.x, p.y, p.z, *a, *t]);
            w.write_all(&line)?;
        }
        Ok(())
    })?)
}
