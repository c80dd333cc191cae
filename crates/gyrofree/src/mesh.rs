//! Point sets and meshes for field evaluation: CSV (`x,y,z`), Wavefront OBJ, STL (ASCII and
//! binary) and legacy VTK (ASCII `POLYDATA` and `UNSTRUCTURED_GRID`) in; CSV or legacy VTK with
//! the input geometry and point data `peak`, `t_peak` out. Every reader names the file and the line
//! (text formats) or byte offset (binary STL) of what is wrong.

use crate::Error;
use crate::io::{push_f64, push_row, write_atomic};
use gyrofree_so3::Vec3;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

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

fn err(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::Csv {
        path: path.to_owned(),
        line,
        column: None,
        message: message.into(),
    }
}

fn finite(path: &Path, line: usize, v: f64, what: &str) -> Result<f64, Error> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(path, line, format!("{what} is not finite")))
    }
}

fn number(path: &Path, line: usize, tok: &str) -> Result<f64, Error> {
    let v: f64 = tok
        .parse()
        .map_err(|_| err(path, line, format!("cannot parse {tok:?} as a number")))?;
    finite(path, line, v, "coordinate")
}

/// Reads points and cells, choosing the format by the file extension (`.csv`, `.obj`, `.stl`,
/// `.vtk`).
///
/// # Errors
/// [`Error::Io`], or [`Error::Csv`] naming the line (or, for binary STL, the byte offset) of a
/// malformed or truncated file; an unknown extension.
pub fn read_mesh(path: &Path) -> Result<Mesh, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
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
        "csv" => read_csv_points(path, text()?)?,
        "obj" => read_obj(path, text()?)?,
        "stl" => read_stl(path, &bytes)?,
        "vtk" => read_vtk(path, text()?)?,
        other => {
            return Err(Error::Record(format!(
                "{}: unknown point-file type {other:?} (expected .csv, .obj, .stl or .vtk)",
                path.display()
            )));
        }
    };
    if mesh.points.is_empty() {
        return Err(err(path, 1, "no points"));
    }
    Ok(mesh)
}

fn read_csv_points(path: &Path, text: &str) -> Result<Mesh, Error> {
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
        cols.iter().position(|c| *c == n).ok_or_else(|| Error::Csv {
            path: path.to_owned(),
            line: hl,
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
            let tok = f.get(i).ok_or_else(|| Error::Csv {
                path: path.to_owned(),
                line: ln,
                column: Some(["x", "y", "z"][k].into()),
                message: format!("row has {} fields, the header {}", f.len(), cols.len()),
            })?;
            v[k] = number(path, ln, tok.trim()).map_err(|_| Error::Csv {
                path: path.to_owned(),
                line: ln,
                column: Some(["x", "y", "z"][k].into()),
                message: format!("cannot parse {:?} as a finite number", tok.trim()),
            })?;
        }
        points.push(Vec3::from(v));
    }
    Ok(Mesh {
        points,
        topology: Topology::Points,
    })
}

fn read_obj(path: &Path, text: &str) -> Result<Mesh, Error> {
    let mut points = Vec::new();
    let mut faces = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let l = raw.split('#').next().unwrap_or("").trim();
        let mut tok = l.split_whitespace();
        match tok.next() {
            Some("v") => {
                let c: Vec<&str> = tok.collect();
                if c.len() < 3 {
                    return Err(err(
                        path,
                        ln,
                        format!("vertex needs 3 coordinates, found {}", c.len()),
                    ));
                }
                points.push(Vec3::new(
                    number(path, ln, c[0])?,
                    number(path, ln, c[1])?,
                    number(path, ln, c[2])?,
                ));
            }
            Some("f") => {
                let mut face = Vec::new();
                for t in tok {
                    let first = t.split('/').next().unwrap_or("");
                    let k: i64 = first
                        .parse()
                        .map_err(|_| err(path, ln, format!("bad face index {t:?}")))?;
                    let n = points.len() as i64;
                    let idx = if k > 0 { k - 1 } else { n + k };
                    if k == 0 || idx < 0 || idx >= n {
                        return Err(err(
                            path,
                            ln,
                            format!("face index {k} out of range (1..={n})"),
                        ));
                    }
                    face.push(idx as usize);
                }
                if face.len() < 3 {
                    return Err(err(path, ln, "face needs at least 3 vertices"));
                }
                faces.push(face);
            }
            _ => {}
        }
    }
    Ok(Mesh {
        points,
        topology: Topology::Polygons(faces),
    })
}

/// Shared vertices of an STL file are merged (exactly equal coordinates), so each node gets one
/// value.
fn index_of(map: &mut HashMap<[u64; 3], usize>, points: &mut Vec<Vec3>, v: Vec3) -> usize {
    *map.entry([v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        .or_insert_with(|| {
            points.push(v);
            points.len() - 1
        })
}

fn read_stl(path: &Path, bytes: &[u8]) -> Result<Mesh, Error> {
    let binary_len = |n: usize| 84 + 50 * n;
    let count = bytes
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let looks_ascii = bytes.trim_ascii_start().starts_with(b"solid")
        && std::str::from_utf8(bytes).is_ok_and(|t| t.contains("facet"));
    if !looks_ascii {
        let Some(n) = count else {
            return Err(err(
                path,
                0,
                format!(
                    "binary STL truncated in the header: {} of 84 bytes (byte offset {})",
                    bytes.len(),
                    bytes.len()
                ),
            ));
        };
        if bytes.len() < binary_len(n) {
            let complete = (bytes.len() - 84) / 50;
            return Err(Error::Record(format!(
                "{}: binary STL truncated at byte offset {}: header announces {n} triangles ({} bytes), triangle {} is incomplete",
                path.display(),
                bytes.len(),
                binary_len(n),
                complete + 1
            )));
        }
        let mut points = Vec::new();
        let mut map = HashMap::new();
        let mut faces = Vec::with_capacity(n);
        for k in 0..n {
            let base = 84 + 50 * k + 12;
            let mut face = Vec::with_capacity(3);
            for v in 0..3 {
                let o = base + 12 * v;
                let f = |j: usize| {
                    f64::from(f32::from_le_bytes([
                        bytes[o + 4 * j],
                        bytes[o + 4 * j + 1],
                        bytes[o + 4 * j + 2],
                        bytes[o + 4 * j + 3],
                    ]))
                };
                let p = Vec3::new(f(0), f(1), f(2));
                if p.iter().any(|c| !c.is_finite()) {
                    return Err(Error::Record(format!(
                        "{}: binary STL: non-finite vertex at byte offset {o}",
                        path.display()
                    )));
                }
                face.push(index_of(&mut map, &mut points, p));
            }
            faces.push(face);
        }
        return Ok(Mesh {
            points,
            topology: Topology::Polygons(faces),
        });
    }
    let text = std::str::from_utf8(bytes).map_err(|_| err(path, 1, "not valid UTF-8 text"))?;
    let mut points = Vec::new();
    let mut map = HashMap::new();
    let mut faces = Vec::new();
    let mut face: Vec<usize> = Vec::new();
    let mut in_loop = false;
    let mut ended = false;
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let mut tok = raw.split_whitespace();
        match tok.next() {
            Some("outer") => {
                in_loop = true;
                face.clear();
            }
            Some("vertex") => {
                if !in_loop {
                    return Err(err(path, ln, "vertex outside an \"outer loop\""));
                }
                let c: Vec<&str> = tok.collect();
                if c.len() != 3 {
                    return Err(err(
                        path,
                        ln,
                        format!("vertex needs 3 coordinates, found {}", c.len()),
                    ));
                }
                let p = Vec3::new(
                    number(path, ln, c[0])?,
                    number(path, ln, c[1])?,
                    number(path, ln, c[2])?,
                );
                face.push(index_of(&mut map, &mut points, p));
            }
            Some("endloop") => {
                if face.len() < 3 {
                    return Err(err(path, ln, format!("facet with {} vertices", face.len())));
                }
                faces.push(std::mem::take(&mut face));
                in_loop = false;
            }
            Some("endsolid") => ended = true,
            _ => {}
        }
    }
    if in_loop || !ended {
        return Err(err(
            path,
            text.lines().count(),
            "ASCII STL truncated: missing \"endloop\"/\"endsolid\"",
        ));
    }
    Ok(Mesh {
        points,
        topology: Topology::Polygons(faces),
    })
}

/// Whitespace tokens with their line numbers.
struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    pos: usize,
    path: &'a Path,
}

impl<'a> Tokens<'a> {
    fn new(path: &'a Path, text: &'a str) -> Self {
        let items = text
            .lines()
            .enumerate()
            .flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t)))
            .collect();
        Self {
            items,
            pos: 0,
            path,
        }
    }
    fn line(&self) -> usize {
        self.items
            .get(self.pos)
            .or(self.items.last())
            .map_or(1, |t| t.0)
    }
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), Error> {
        let t = self.items.get(self.pos).copied().ok_or_else(|| {
            err(
                self.path,
                self.line(),
                format!("file ends where {what} was expected (truncated?)"),
            )
        })?;
        self.pos += 1;
        Ok(t)
    }
    fn count(&mut self, what: &str) -> Result<usize, Error> {
        let (ln, t) = self.next(what)?;
        t.parse()
            .map_err(|_| err(self.path, ln, format!("{what}: {t:?} is not a count")))
    }
    fn number(&mut self, what: &str) -> Result<f64, Error> {
        let (ln, t) = self.next(what)?;
        number(self.path, ln, t)
    }
}

fn read_cells(tk: &mut Tokens<'_>, n: usize, npoints: usize) -> Result<Vec<Vec<usize>>, Error> {
    let mut cells = Vec::with_capacity(n.min(tk.items.len() - tk.pos));
    for _ in 0..n {
        let m = tk.count("cell size")?;
        let mut c = Vec::with_capacity(m.min(tk.items.len() - tk.pos));
        for _ in 0..m {
            let (ln, t) = tk.next("point index")?;
            let i: usize = t
                .parse()
                .map_err(|_| err(tk.path, ln, format!("bad point index {t:?}")))?;
            if i >= npoints {
                return Err(err(
                    tk.path,
                    ln,
                    format!("point index {i} out of range (0..{npoints})"),
                ));
            }
            c.push(i);
        }
        cells.push(c);
    }
    Ok(cells)
}

fn read_vtk(path: &Path, text: &str) -> Result<Mesh, Error> {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or("");
    if !first.starts_with("# vtk DataFile Version") {
        return Err(err(
            path,
            1,
            "not a legacy VTK file (first line must be \"# vtk DataFile Version …\")",
        ));
    }
    let _title = lines
        .next()
        .ok_or_else(|| err(path, 2, "missing title line"))?;
    let format = lines.next().unwrap_or("").trim();
    if format != "ASCII" {
        return Err(err(
            path,
            3,
            format!("only ASCII legacy VTK is read, found {format:?}"),
        ));
    }
    let body: String = text.lines().skip(3).collect::<Vec<_>>().join("\n");
    let mut tk = Tokens::new(path, &body);
    // Token line numbers are relative to line 4 of the file.
    let shift = |e: Error| e.shift_line(3);
    (|| {
        let (ln, kw) = tk.next("DATASET")?;
        if kw != "DATASET" {
            return Err(err(path, ln, format!("expected DATASET, found {kw:?}")));
        }
        let (ln, kind) = tk.next("dataset type")?;
        let unstructured = match kind {
            "POLYDATA" => false,
            "UNSTRUCTURED_GRID" => true,
            other => {
                return Err(err(
                    path,
                    ln,
                    format!("dataset {other:?} not supported (POLYDATA or UNSTRUCTURED_GRID)"),
                ));
            }
        };
        let mut points = Vec::new();
        let mut polygons = Vec::new();
        let mut cells = Vec::new();
        let mut types = Vec::new();
        while tk.pos < tk.items.len() {
            let (ln, kw) = tk.next("section")?;
            match kw {
                "POINTS" => {
                    let n = tk.count("number of points")?;
                    let _ty = tk.next("point type")?;
                    // Never trust a count for an allocation: at most what the file can hold.
                    points.reserve(n.min((tk.items.len() - tk.pos) / 3));
                    for _ in 0..n {
                        let x = tk.number("x")?;
                        let y = tk.number("y")?;
                        let z = tk.number("z")?;
                        points.push(Vec3::new(x, y, z));
                    }
                }
                "POLYGONS" | "VERTICES" | "LINES" | "TRIANGLE_STRIPS" if !unstructured => {
                    let n = tk.count("number of cells")?;
                    let _size = tk.count("list size")?;
                    let c = read_cells(&mut tk, n, points.len())?;
                    if kw == "POLYGONS" {
                        polygons = c;
                    }
                }
                "CELLS" if unstructured => {
                    let n = tk.count("number of cells")?;
                    let _size = tk.count("list size")?;
                    cells = read_cells(&mut tk, n, points.len())?;
                }
                "CELL_TYPES" if unstructured => {
                    let n = tk.count("number of cell types")?;
                    for _ in 0..n {
                        let (l2, t) = tk.next("cell type")?;
                        types.push(
                            t.parse()
                                .map_err(|_| err(path, l2, format!("bad cell type {t:?}")))?,
                        );
                    }
                }
                "POINT_DATA" | "CELL_DATA" | "METADATA" | "FIELD" => break,
                other => return Err(err(path, ln, format!("unexpected keyword {other:?}"))),
            }
        }
        if unstructured && cells.len() != types.len() {
            return Err(err(
                path,
                tk.line(),
                format!("{} cells but {} cell types", cells.len(), types.len()),
            ));
        }
        let topology = if unstructured {
            Topology::Unstructured { cells, types }
        } else {
            Topology::Polygons(polygons)
        };
        Ok(Mesh { points, topology })
    })()
    .map_err(shift)
}

/// Writes `x,y,z,peak,t_peak` (coordinates as in the input file) atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_field_csv(
    path: &Path,
    mesh: &Mesh,
    peak: &[f64],
    t_peak: &[f64],
) -> Result<(), Error> {
    write_atomic(path, |w| {
        w.write_all(b"x,y,z,peak,t_peak\n")?;
        let mut line = String::new();
        for ((p, a), t) in mesh.points.iter().zip(peak).zip(t_peak) {
            line.clear();
            push_row(&mut line, &[p.x, p.y, p.z, *a, *t]);
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })
}

fn write_cells(w: &mut impl Write, kw: &str, cells: &[Vec<usize>]) -> std::io::Result<()> {
    let size: usize = cells.iter().map(|c| c.len() + 1).sum();
    writeln!(w, "{kw} {} {size}", cells.len())?;
    for c in cells {
        write!(w, "{}", c.len())?;
        for i in c {
            write!(w, " {i}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// Writes legacy ASCII VTK with the input geometry (as `POLYDATA`, or `UNSTRUCTURED_GRID` when the
/// input was one) and the point data arrays `peak` and `t_peak`, atomically.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_field_vtk(
    path: &Path,
    mesh: &Mesh,
    peak: &[f64],
    t_peak: &[f64],
) -> Result<(), Error> {
    write_atomic(path, |w| {
        writeln!(w, "# vtk DataFile Version 3.0")?;
        writeln!(w, "gyrofree field: peak acceleration and its time")?;
        writeln!(w, "ASCII")?;
        let unstructured = matches!(mesh.topology, Topology::Unstructured { .. });
        writeln!(
            w,
            "DATASET {}",
            if unstructured {
                "UNSTRUCTURED_GRID"
            } else {
                "POLYDATA"
            }
        )?;
        writeln!(w, "POINTS {} double", mesh.points.len())?;
        let mut line = String::new();
        for p in &mesh.points {
            line.clear();
            push_f64(&mut line, p.x);
            line.push(' ');
            push_f64(&mut line, p.y);
            line.push(' ');
            push_f64(&mut line, p.z);
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        match &mesh.topology {
            Topology::Points => {
                let verts: Vec<Vec<usize>> = (0..mesh.points.len()).map(|i| vec![i]).collect();
                write_cells(w, "VERTICES", &verts)?;
            }
            Topology::Polygons(p) => write_cells(w, "POLYGONS", p)?,
            Topology::Unstructured { cells, types } => {
                write_cells(w, "CELLS", cells)?;
                writeln!(w, "CELL_TYPES {}", types.len())?;
                for t in types {
                    writeln!(w, "{t}")?;
                }
            }
        }
        writeln!(w, "POINT_DATA {}", mesh.points.len())?;
        for (name, values) in [("peak", peak), ("t_peak", t_peak)] {
            writeln!(w, "SCALARS {name} double 1")?;
            writeln!(w, "LOOKUP_TABLE default")?;
            for v in values {
                line.clear();
                push_f64(&mut line, *v);
                line.push('\n');
                w.write_all(line.as_bytes())?;
            }
        }
        Ok(())
    })
}
