//! LS-DYNA keyword input: `*DEFINE_CURVE` per degree of freedom and
//! `*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL` for a rigid part, in the fixed columns LS-DYNA
//! reads (10-column card fields, 20-column curve points).

use super::{ExportOptions, RotationAs, header_lines, push_comments, rotation_series, scaled};
use gyrofree_record::PrescribedMotion;
use gyrofree_so3::Vec3;
use std::fmt::Write as _;

/// Width of a curve point's field.
const POINT: usize = 20;

/// `x` right-aligned in 20 columns in scientific notation with a two-digit exponent (three
/// beyond 1e±99): 13 significant digits, 12 beyond e±99 — relative rounding ≤ 5e-13 (5e-12
/// there), so a curve reproduces its values to far better than 1e-9 of their peak.
///
/// Between 1e-99 and 1e99 the digits come from one scaling and one rounding to a 13-digit
/// integer (within an ulp or two of the exact decimal: at most one unit of the 13th digit at a
/// tie); elsewhere, and for zero, from the standard library's exact formatting.
pub(crate) fn push_point(out: &mut String, x: f64, scratch: &mut String) {
    let a = x.abs();
    if (1e-99..1e99).contains(&a) {
        let scaled = |e: i32| -> f64 {
            let k = 12 - e;
            if k >= 0 { a * pow10(k) } else { a / pow10(-k) }
        };
        let mut e = a.log10().floor() as i32;
        let mut m = scaled(e).round();
        if m >= 1e13 {
            e += 1;
            m = scaled(e).round();
        } else if m < 1e12 {
            e -= 1;
            m = scaled(e).round();
        }
        // A mantissa at the edge after the correction (9.9999999999995 rounding up) is 1e13.
        if m >= 1e13 {
            e += 1;
            m = 1e12;
        }
        if e.abs() < 100 {
            let digits = m as u64;
            let mut buf = [b' '; POINT];
            let mut pos = POINT;
            let mut put = |b: u8| {
                pos -= 1;
                buf[pos] = b;
            };
            let ea = e.unsigned_abs();
            put(b'0' + (ea % 10) as u8);
            put(b'0' + (ea / 10) as u8);
            put(if e < 0 { b'-' } else { b'+' });
            put(b'e');
            let mut d = digits;
            for _ in 0..12 {
                put(b'0' + (d % 10) as u8);
                d /= 10;
            }
            put(b'.');
            put(b'0' + d as u8);
            if x < 0.0 {
                put(b'-');
            }
            // ASCII only.
            out.push_str(std::str::from_utf8(&buf).unwrap_or_default());
            return;
        }
    }
    let exponent_of = |s: &str| -> (usize, i32) {
        let at = s.find('e').unwrap_or(s.len());
        (
            at,
            s.get(at + 1..).and_then(|e| e.parse().ok()).unwrap_or(0),
        )
    };
    scratch.clear();
    let _ = write!(scratch, "{x:.12e}");
    let (mut at, mut e) = exponent_of(scratch);
    if e.abs() >= 100 {
        // One digit less of mantissa for the exponent's third.
        scratch.clear();
        let _ = write!(scratch, "{x:.11e}");
        (at, e) = exponent_of(scratch);
    }
    let digits = if e.abs() >= 100 { 3 } else { 2 };
    for _ in at + 2 + digits..POINT {
        out.push(' ');
    }
    out.push_str(&scratch[..at]);
    out.push('e');
    out.push(if e < 0 { '-' } else { '+' });
    let _ = write!(out, "{:0digits$}", e.unsigned_abs());
}

/// `10^k` for `0 ≤ k ≤ 120`, correctly rounded (parsed once).
fn pow10(k: i32) -> f64 {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..=120)
            .map(|k| format!("1e{k}").parse().unwrap_or(f64::INFINITY))
            .collect()
    });
    table[k.clamp(0, 120) as usize]
}

/// The deck for `m` (see the module's documentation).
pub(super) fn deck(m: &PrescribedMotion, o: &ExportOptions) -> Result<Vec<u8>, String> {
    let s = o.units.scales();
    let curves = curves_of(m, o);
    let mut out = String::with_capacity(64 * m.len() * curves.len() + 4096);
    out.push_str("*KEYWORD\n");
    let keyword = if m.fixed_axes {
        "*BOUNDARY_PRESCRIBED_MOTION_RIGID"
    } else {
        "*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL"
    };
    let lines = deck_comments(m, o, curves.len(), keyword);
    push_comments(&mut out, "$ ", &lines);
    // The abscissae, formatted once for all the curves.
    let mut scratch = String::new();
    let mut times = String::with_capacity(POINT * m.len());
    for (k, &t) in m.t.iter().enumerate() {
        push_point(&mut times, scaled(t, s.t, "the time", k)?, &mut scratch);
    }
    // The curves' points, half of the curves on a second thread.
    let format = |curve: &Curve<'_>| -> Result<String, String> {
        let mut text = String::with_capacity((2 * POINT + 1) * curve.values.len());
        let mut scratch = String::new();
        for (k, v) in curve.values.iter().enumerate() {
            text.push_str(&times[k * POINT..(k + 1) * POINT]);
            let y = scaled(v[curve.axis], curve.scale, &curve.what, k)?;
            push_point(&mut text, y, &mut scratch);
            text.push('\n');
        }
        Ok(text)
    };
    let (even, odd) = std::thread::scope(|sc| {
        let odd = sc.spawn(|| {
            curves
                .iter()
                .skip(1)
                .step_by(2)
                .map(format)
                .collect::<Vec<_>>()
        });
        let even: Vec<_> = curves.iter().step_by(2).map(format).collect();
        (even, odd.join())
    });
    let odd = odd.unwrap_or_else(|_| curves.iter().skip(1).step_by(2).map(format).collect());
    let mut even = even.into_iter();
    let mut odd = odd.into_iter();
    for (c, curve) in curves.iter().enumerate() {
        let lcid = o.first_curve + c as u64;
        out.push_str("*DEFINE_CURVE\n");
        let _ = writeln!(out, "$ {lcid}: {}", curve.what);
        out.push_str(
            "$#    lcid      sidr       sfa       sfo      offa      offo    dattyp     lcint\n",
        );
        let _ = writeln!(
            out,
            "{lcid:>10}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}",
            0, "1.0", "1.0", "0.0", "0.0", 0, 0
        );
        out.push_str("$#                a1                  o1\n");
        let points = if c % 2 == 0 { even.next() } else { odd.next() };
        out.push_str(&points.unwrap_or_else(|| Ok(String::new()))?);
    }
    for (c, curve) in curves.iter().enumerate() {
        let lcid = o.first_curve + c as u64;
        out.push_str(keyword);
        out.push('\n');
        out.push_str(
            "$#     pid       dof       vad      lcid        sf       vid     death     birth\n",
        );
        let _ = writeln!(
            out,
            "{:>10}{:>10}{:>10}{lcid:>10}{:>10}{:>10}{:>10}{:>10}",
            o.part, curve.dof, curve.vad, "1.0", 0, "1.00E+28", "0.0"
        );
    }
    out.push_str("*END\n");
    Ok(out.into_bytes())
}

/// The deck's curves: the rotation about each axis (DOF 5, 6, 7) and, where the motion has one,
/// the acceleration along each (DOF 1, 2, 3), in the export's units.
fn curves_of<'a>(m: &'a PrescribedMotion, o: &ExportOptions) -> Vec<Curve<'a>> {
    let s = o.units.scales();
    let (t_unit, l_unit) = o.units.names();
    let rotation_vad = match o.rotation {
        RotationAs::Velocity => 0,
        RotationAs::Acceleration => 1,
    };
    let (rot_values, rot_scale, rot_unit) = rotation_series(m, o);
    // The axes the motion is along: the part's, or the model's global ones (`--fixed-axes`).
    let axes = if m.fixed_axes { "global" } else { "local" };
    let mut curves: Vec<Curve<'_>> = (0..3)
        .map(|axis| Curve {
            dof: 5 + axis as u32,
            vad: rotation_vad,
            values: rot_values,
            axis,
            scale: rot_scale,
            what: format!(
                "{} about {axes} {}, {rot_unit}",
                o.rotation.quantity(),
                AXES[axis]
            ),
        })
        .collect();
    if let Some(acc) = &m.acc {
        curves.extend((0..3).map(|axis| Curve {
            dof: 1 + axis as u32,
            vad: 1,
            values: acc,
            axis,
            scale: s.acc,
            what: format!(
                "acceleration without gravity along {axes} {}, {l_unit}/{t_unit}^2",
                AXES[axis]
            ),
        }));
    }
    curves
}

/// The deck's header comments: what it is, the motion's frame and units, which curves the
/// `keyword` applies and what the model must have.
fn deck_comments(
    m: &PrescribedMotion,
    o: &ExportOptions,
    curves: usize,
    keyword: &str,
) -> Vec<String> {
    let mut lines = vec![format!(
        "gyrofree {} export: prescribed motion of rigid part {} (LS-DYNA keyword input)",
        env!("CARGO_PKG_VERSION"),
        o.part
    )];
    lines.extend(header_lines(m, &o.units.describe(), Some(o.rotation)));
    let last = o.first_curve + curves as u64 - 1;
    lines.push(format!(
        "curves {}-{last}: abscissa time, ordinate {}; {keyword} applies them {}",
        o.first_curve,
        if m.acc.is_some() {
            "rotations (DOF 5, 6, 7) then translations (DOF 1, 2, 3)"
        } else {
            "rotations (DOF 5, 6, 7)"
        },
        if m.fixed_axes {
            "about and along the global axes (the frame above at the first sample)"
        } else {
            "about and along the part's local axes"
        }
    ));
    lines.push(format!(
        "check: the part is rigid (*MAT_RIGID) and {} the frame above; the analysis starts at time 0",
        if m.fixed_axes {
            "the model's global axes are"
        } else {
            "its local axes are"
        }
    ));
    lines
}

const AXES: [&str; 3] = ["x", "y", "z"];

struct Curve<'a> {
    dof: u32,
    vad: u32,
    values: &'a [Vec3],
    axis: usize,
    scale: f64,
    what: String,
}
