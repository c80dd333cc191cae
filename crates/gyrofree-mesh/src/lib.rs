//! Point sets and meshes for field evaluation: CSV (`x,y,z`), Wavefront OBJ, STL (ASCII and
//! binary) and legacy VTK (ASCII `POLYDATA` and `UNSTRUCTURED_GRID`) in; CSV or legacy VTK with
//! the input geometry and point data `peak`, `t_peak` out. One module per format; every reader
//! names the file and the line (text formats) or byte offset (binary STL) of what is wrong.
//!
//! Readers read the whole file (meshes are random-access: faces index any vertex); the size is
//! capped at [`MAX_MESH_BYTES`] and nothing is allocated from a count in the file before the
//! data behind it has been seen.

mod csv;
mod error;
mod obj;
mod stl;
mod vtk;

pub use csv::write_field_csv;
pub use error::{Location, MeshError};
pub use vtk::write_field_vtk;

use gyrofree_io::number::quote;
use gyrofree_so3::Vec3;
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// The largest point or mesh file read, bytes.
pub const MAX_MESH_BYTES: u64 = 512 << 20;

/// Cells kept from the input, for writing the results back on the same geometry.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Topology {
    /// Points only (CSV).
    #[default]
    Points,
    /// Polygons by point index (OBJ faces, STL triangles, VTK `POLYGONS`).
    Polygons(Vec<Vec<usize>>),
    /// VTK unstructured cells with their VTK cell types.
    Unstructured {
        /// Point indices of each cell.
        cells: Vec<Vec<usize>>,
        /// VTK cell type of each cell.
        types: Vec<u32>,
    },
}

/// Points (in the file's length unit) and the cells that connect them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Node positions, as written in the file.
    pub points: Vec<Vec3>,
    /// The cells.
    pub topology: Topology,
}

/// VTK cell types that are surfaces: triangle, triangle strip, polygon, pixel, quad.
const SURFACE_CELLS: [u32; 5] = [5, 6, 7, 8, 9];

impl Mesh {
    /// What sensors can sit on, times `scale`: the faces as triangles (polygons fanned from
    /// their first corner, strips by consecutive corners, pixels in their corner order 0, 1, 3,
    /// 2) for a mesh, the points for a point set.
    ///
    /// # Errors
    /// A message naming the first VTK cell type that is not a surface cell (a volume).
    pub fn surface(&self, scale: f64) -> Result<(Vec<[Vec3; 3]>, Vec<Vec3>), String> {
        let mut triangles = Vec::new();
        let mut fan = |cell: &[usize]| {
            for w in 1..cell.len().saturating_sub(1) {
                let corner = |i: usize| self.points.get(cell[i]).map(|x| x * scale);
                if let (Some(a), Some(b), Some(c)) = (corner(0), corner(w), corner(w + 1)) {
                    triangles.push([a, b, c]);
                }
            }
        };
        match &self.topology {
            Topology::Points => {
                return Ok((Vec::new(), self.points.iter().map(|x| x * scale).collect()));
            }
            Topology::Polygons(cells) => cells.iter().for_each(|c| fan(c)),
            Topology::Unstructured { cells, types } => {
                if let Some(t) = types.iter().find(|t| !SURFACE_CELLS.contains(t)) {
                    return Err(format!(
                        "the mesh has cells of VTK type {t}, which are not surface cells \
                         (triangles, quads or polygons): sensors sit on a surface"
                    ));
                }
                for (c, t) in cells.iter().zip(types) {
                    match (*t, c.len()) {
                        (8, 4) => fan(&[c[0], c[1], c[3], c[2]]),
                        (6, _) => c.windows(3).for_each(&mut fan),
                        _ => fan(c),
                    }
                }
            }
        }
        Ok((triangles, Vec::new()))
    }
}

pub(crate) fn err(path: &Path, line: usize, message: impl Into<String>) -> MeshError {
    MeshError::Syntax {
        path: path.to_owned(),
        at: Location::Line(line),
        column: None,
        message: message.into(),
    }
}

pub(crate) fn finite(path: &Path, line: usize, v: f64, what: &str) -> Result<f64, MeshError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(path, line, format!("{what} is not finite")))
    }
}

pub(crate) fn number(path: &Path, line: usize, tok: &str) -> Result<f64, MeshError> {
    let v: f64 = tok.parse().map_err(|_| {
        err(
            path,
            line,
            format!("cannot parse {} as a number", quote(tok)),
        )
    })?;
    finite(path, line, v, "coordinate")
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, MeshError> {
    let io = |e: &std::io::Error| MeshError::Io(gyrofree_io::Error::io(path, e));
    let file = std::fs::File::open(path).map_err(|e| io(&e))?;
    let mut bytes = Vec::new();
    file.take(MAX_MESH_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(&e))?;
    if bytes.len() as u64 > MAX_MESH_BYTES {
        return Err(io(&std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!("file larger than {} MB", MAX_MESH_BYTES >> 20),
        )));
    }
    Ok(bytes)
}

/// Reads points and cells, choosing the format by the file extension (`.csv`, `.obj`, `.stl`,
/// `.vtk`).
///
/// # Errors
/// [`MeshError::Io`]; [`MeshError::Syntax`] naming the line (or, for binary STL, the byte
/// offset) of a malformed or truncated file; [`MeshError::UnknownFormat`].
pub fn read_mesh(path: &Path) -> Result<Mesh, MeshError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if !matches!(ext.as_str(), "csv" | "obj" | "stl" | "vtk") {
        return Err(MeshError::UnknownFormat {
            path: path.to_owned(),
            extension: ext,
        });
    }
    let bytes = read_bytes(path)?;
    let text = || {
        std::str::from_utf8(&bytes).map_err(|e| {
            err(
                path,
                1 + bytes[..e.valid_up_to()]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count(),
                "not valid UTF-8 text",
            )
        })
    };
    let mesh = match ext.as_str() {
        "csv" => csv::read(path, text()?)?,
        "obj" => obj::read(path, text()?)?,
        "stl" => stl::read(path, &bytes)?,
        _ => vtk::read(path, text()?)?,
    };
    if mesh.points.is_empty() {
        return Err(err(path, 1, "no points"));
    }
    Ok(mesh)
}

/// Refuses field values that do not fit the mesh or are not finite.
pub(crate) fn check_values(
    path: &Path,
    mesh: &Mesh,
    peak: &[f64],
    t_peak: &[f64],
) -> Result<(), MeshError> {
    let bad = |message: String| {
        Err(MeshError::BadValues {
            path: path.to_owned(),
            message,
        })
    };
    let n = mesh.points.len();
    if peak.len() != n || t_peak.len() != n {
        return bad(format!(
            "{} peaks and {} times for {n} points",
            peak.len(),
            t_peak.len()
        ));
    }
    if let Some(i) = (0..n).find(|&i| !(peak[i].is_finite() && t_peak[i].is_finite())) {
        return bad(format!("point {} has a non-finite peak or time", i + 1));
    }
    if let Some(i) = mesh
        .points
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return bad(format!("point {} has a non-finite coordinate", i + 1));
    }
    Ok(())
}

/// Shared vertices of an STL file are merged (exactly equal coordinates), so each node gets one
/// value.
pub(crate) fn index_of(
    map: &mut HashMap<[u64; 3], usize>,
    points: &mut Vec<Vec3>,
    v: Vec3,
) -> usize {
    *map.entry([v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        .or_insert_with(|| {
            points.push(v);
            points.len() - 1
        })
}

impl MeshError {
    /// The same error with its line number moved by `by` (for text parsed after a preamble).
    pub(crate) fn shift_line(self, by: usize) -> Self {
        match self {
            Self::Syntax {
                path,
                at: Location::Line(n),
                column,
                message,
            } => Self::Syntax {
                path,
                at: Location::Line(n + by),
                column,
                message,
            },
            other => other,
        }
    }
}
