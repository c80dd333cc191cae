//! STL, ASCII or binary (told apart by content); shared vertices merged.

use crate::{Location, Mesh, MeshError, Topology, err, index_of, number};
use gyrofree_so3::Vec3;
use std::collections::HashMap;
use std::path::Path;

fn at_byte(path: &Path, offset: usize, message: impl Into<String>) -> MeshError {
    MeshError::Syntax {
        path: path.to_owned(),
        at: Location::Byte(offset),
        column: None,
        message: message.into(),
    }
}

pub(crate) fn read(path: &Path, bytes: &[u8]) -> Result<Mesh, MeshError> {
    let binary_len = |n: usize| 84 + 50 * n;
    let count = bytes
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    // A file of exactly 84 + 50 n bytes, n from its header, is binary even when its 80-byte
    // header starts with "solid" (many exporters write that); otherwise "solid" and valid text
    // mean ASCII.
    let exact_binary = count.is_some_and(|n| n > 0 && bytes.len() == binary_len(n));
    let looks_ascii = !exact_binary
        && bytes.trim_ascii_start().starts_with(b"solid")
        && std::str::from_utf8(bytes).is_ok_and(|t| t.contains("facet") || t.contains("endsolid"));
    if looks_ascii {
        read_ascii(path, bytes)
    } else {
        read_binary(path, bytes, count)
    }
}

/// A binary STL (`count`: the triangles its header announces, `None` when it is shorter than
/// the header).
fn read_binary(path: &Path, bytes: &[u8], count: Option<usize>) -> Result<Mesh, MeshError> {
    let binary_len = |n: usize| 84 + 50 * n;
    let Some(n) = count else {
        return Err(at_byte(
            path,
            bytes.len(),
            format!(
                "binary STL truncated in the header: {} of 84 bytes",
                bytes.len()
            ),
        ));
    };
    if bytes.len() < binary_len(n) {
        let complete = (bytes.len() - 84) / 50;
        return Err(at_byte(
            path,
            bytes.len(),
            format!(
                "binary STL truncated: header announces {n} triangles ({} bytes), triangle {} is incomplete",
                binary_len(n),
                complete + 1
            ),
        ));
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
                return Err(at_byte(path, o, "binary STL: non-finite vertex"));
            }
            face.push(index_of(&mut map, &mut points, p));
        }
        faces.push(face);
    }
    Ok(Mesh {
        points,
        topology: Topology::Polygons(faces),
    })
}

/// An ASCII STL: facets of `outer loop` … `endloop`, ended by `endsolid`.
fn read_ascii(path: &Path, bytes: &[u8]) -> Result<Mesh, MeshError> {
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
    if faces.is_empty() && !in_loop {
        return Err(err(path, 1, "ASCII STL with no facets"));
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
