//! MAT-file level 5 (MathWorks, "MAT-File Format", uncompressed, little-endian) with the
//! struct array `impact`, 1 × N, one element per record in order, fields `t` (T × 1, s),
//! `ang_vel` (T × 3, rad/s), `ang_acc` (T × 3, rad/s²) and `lin_acc_CG` (T × 3, g, gravity
//! removed; left out with `--no-translation`) — the layout the deep-learning head model of
//! Zhan et al. reads — and a char row `gyrofree_info` saying source, frame, units and gravity
//! handling of each element.
//!
//! Written here because no maintained crate writes struct arrays; a small module is enough:
//! a 128-byte header, then one `miMATRIX` element per variable, every sub-element padded to
//! 8 bytes.

use super::header_lines;
use gyrofree_record::{PrescribedMotion, STANDARD_GRAVITY};
use gyrofree_so3::Vec3;

const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_STRUCT: u32 = 2;
const MX_CHAR: u32 = 4;
const MX_DOUBLE: u32 = 6;
/// Bytes per field name (with its terminating NUL), as MATLAB writes them.
const NAME_BYTES: usize = 32;

fn pad8(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// Bytes of a matrix element's body (after its tag): flags, dimensions, name.
fn head_bytes(name: &str) -> usize {
    16 + 16 + 8 + pad8(name.len())
}

/// Bytes of a whole `rows × cols` double matrix element, tag included.
fn double_bytes(rows: usize, cols: usize) -> usize {
    8 + head_bytes("") + 8 + 8 * rows * cols
}

fn push_u32(out: &mut Vec<u8>, x: u32) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn push_tag(out: &mut Vec<u8>, kind: u32, bytes: usize) {
    push_u32(out, kind);
    push_u32(out, u32::try_from(bytes).unwrap_or(u32::MAX));
}

fn pad(out: &mut Vec<u8>) {
    out.resize(pad8(out.len()), 0);
}

/// The tag and head of a matrix element of `body` bytes after its tag.
fn push_head(out: &mut Vec<u8>, class: u32, rows: usize, cols: usize, name: &str, body: usize) {
    push_tag(out, MI_MATRIX, body);
    push_tag(out, MI_UINT32, 8);
    push_u32(out, class);
    push_u32(out, 0);
    push_tag(out, MI_INT32, 8);
    push_u32(out, u32::try_from(rows).unwrap_or(u32::MAX));
    push_u32(out, u32::try_from(cols).unwrap_or(u32::MAX));
    push_tag(out, MI_INT8, name.len());
    out.extend_from_slice(name.as_bytes());
    pad(out);
}

/// A `T × 1` or `T × 3` double matrix without a name (a struct field), column-major.
fn push_doubles(out: &mut Vec<u8>, columns: &[&dyn Fn(usize) -> f64], rows: usize) {
    let cols = columns.len();
    push_head(out, MX_DOUBLE, rows, cols, "", double_bytes(rows, cols) - 8);
    push_tag(out, MI_DOUBLE, 8 * rows * cols);
    for c in columns {
        for k in 0..rows {
            out.extend_from_slice(&c(k).to_le_bytes());
        }
    }
}

/// The file for `motions` (see the module's documentation).
pub(super) fn file(motions: &[PrescribedMotion]) -> Result<Vec<u8>, String> {
    let translation = motions.iter().all(|m| m.acc.is_some());
    let mut fields = vec!["t", "ang_vel", "ang_acc"];
    if translation {
        fields.push("lin_acc_CG");
    }
    // The struct's size, to refuse what a level-5 element cannot hold before writing.
    let elements: usize = motions
        .iter()
        .map(|m| double_bytes(m.len(), 1) + (fields.len() - 1) * double_bytes(m.len(), 3))
        .sum();
    let body = head_bytes("impact") + 8 + 8 + pad8(NAME_BYTES * fields.len()) + elements;
    if body > u32::MAX as usize {
        return Err(format!(
            "{} records of {} samples make a struct of {:.1} GiB: a MAT-file level 5 variable holds at most 4 GiB; export fewer records per file",
            motions.len(),
            motions.iter().map(PrescribedMotion::len).sum::<usize>(),
            body as f64 / f64::from(1u32 << 30)
        ));
    }
    let info = info(motions, translation);
    let mut out = Vec::with_capacity(128 + 8 + body + 64 + 2 * info.len());
    let mut text = format!(
        "MATLAB 5.0 MAT-file, written by gyrofree {}: struct array impact (s, rad/s, rad/s^2, g); see gyrofree_info",
        env!("CARGO_PKG_VERSION")
    )
    .into_bytes();
    text.resize(116, b' ');
    out.extend_from_slice(&text);
    out.extend_from_slice(&[0; 8]); // no subsystem data
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");

    push_head(&mut out, MX_STRUCT, 1, motions.len(), "impact", body);
    // Field name length, as a small data element (4 bytes in the tag's second word).
    push_u32(&mut out, (4 << 16) | MI_INT32);
    push_u32(&mut out, NAME_BYTES as u32);
    push_tag(&mut out, MI_INT8, NAME_BYTES * fields.len());
    for f in &fields {
        let mut name = f.as_bytes().to_vec();
        name.resize(NAME_BYTES, 0);
        out.extend_from_slice(&name);
    }
    pad(&mut out);
    for m in motions {
        let n = m.len();
        push_doubles(&mut out, &[&|k| m.t[k]], n);
        let vec3 = |v: &[Vec3], scale: f64, out: &mut Vec<u8>| {
            push_doubles(
                out,
                &[&|k| v[k].x * scale, &|k| v[k].y * scale, &|k| {
                    v[k].z * scale
                }],
                n,
            );
        };
        vec3(&m.omega, 1.0, &mut out);
        vec3(&m.alpha, 1.0, &mut out);
        if let (true, Some(acc)) = (translation, &m.acc) {
            vec3(acc, 1.0 / STANDARD_GRAVITY, &mut out);
        }
    }

    // gyrofree_info: a char row (UTF-16 code units, as MATLAB writes char arrays).
    let units: Vec<u16> = info.encode_utf16().collect();
    let data = 2 * units.len();
    push_head(
        &mut out,
        MX_CHAR,
        1,
        units.len(),
        "gyrofree_info",
        head_bytes("gyrofree_info") + 8 + pad8(data),
    );
    push_tag(&mut out, MI_UINT16, data);
    for u in units {
        out.extend_from_slice(&u.to_le_bytes());
    }
    pad(&mut out);
    Ok(out)
}

/// The description stored as `gyrofree_info`.
fn info(motions: &[PrescribedMotion], translation: bool) -> String {
    let mut s = format!(
        "gyrofree {} export: struct array impact, 1 x {}, one element per record in this order; fields t (T x 1, s), ang_vel (T x 3, rad/s), ang_acc (T x 3, rad/s^2){}\n",
        env!("CARGO_PKG_VERSION"),
        motions.len(),
        if translation {
            ", lin_acc_CG (T x 3, g = 9.80665 m/s^2; acceleration of the reference point without gravity)"
        } else {
            "; no lin_acc_CG (--no-translation)"
        }
    );
    for (i, m) in motions.iter().enumerate() {
        let units = "units: s, rad/s, rad/s^2, g (the MAT-file's layout fixes them)";
        // The MAT-file holds both ω and α: no rotation is "prescribed as" one of them.
        for l in header_lines(m, units, None) {
            s.push_str(&format!("impact({}): {l}\n", i + 1));
        }
    }
    s
}
