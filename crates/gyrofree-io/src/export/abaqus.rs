//! Abaqus input: one `*AMPLITUDE` per degree of freedom (time, value pairs, four per line) and
//! `*BOUNDARY, TYPE=VELOCITY|ACCELERATION, AMPLITUDE=…` on a reference node or node set, DOF 4,
//! 5, 6 for rotations and 1, 2, 3 for translations. Amplitudes and boundary conditions are both
//! step data here: the file is included inside the dynamic `*STEP`.

use super::{ExportOptions, RotationAs, header_lines, push_comments, rotation_series, scaled};
use crate::number::push_f64;
use gyrofree_record::PrescribedMotion;
use gyrofree_so3::Vec3;
use std::fmt::Write as _;

/// Time, value pairs per data line (Abaqus reads up to four; lines stay under 256 characters).
const PAIRS: usize = 4;

/// The input for `m` (see the module's documentation).
pub(super) fn input(m: &PrescribedMotion, o: &ExportOptions) -> Result<Vec<u8>, String> {
    let s = o.units.scales();
    let (t_unit, l_unit) = o.units.names();
    let (rot_values, rot_scale, rot_unit) = rotation_series(m, o);
    let (rot_type, rot_name) = match o.rotation {
        RotationAs::Velocity => ("VELOCITY", "OMEGA"),
        RotationAs::Acceleration => ("ACCELERATION", "ALPHA"),
    };
    let mut dofs: Vec<Dof<'_>> = (0..3)
        .map(|axis| Dof {
            dof: 4 + axis,
            kind: rot_type,
            name: format!("GYROFREE_{rot_name}_{}", AXES[axis]),
            values: rot_values,
            axis,
            scale: rot_scale,
            what: format!("rotation about {}, {rot_unit}", AXES[axis]),
        })
        .collect();
    if let Some(acc) = &m.acc {
        dofs.extend((0..3).map(|axis| Dof {
            dof: 1 + axis,
            kind: "ACCELERATION",
            name: format!("GYROFREE_ACC_{}", AXES[axis]),
            values: acc,
            axis,
            scale: s.acc,
            what: format!(
                "acceleration without gravity along {}, {l_unit}/{t_unit}^2",
                AXES[axis]
            ),
        }));
    }
    let mut out = String::with_capacity(48 * m.len() * dofs.len() + 4096);
    let mut lines = vec![format!(
        "gyrofree {} export: prescribed motion of node or set {} (Abaqus input; include it inside the dynamic *STEP)",
        env!("CARGO_PKG_VERSION"),
        o.node
    )];
    lines.extend(header_lines(m, &o.units.describe(), Some(o.rotation)));
    lines.push(if m.fixed_axes {
        "Abaqus applies nodal boundary conditions along the global axes (or a *TRANSFORM's at the node): the amplitudes are components along the frame's axes at the first sample, fixed in space, so align the model's global axes with them".to_owned()
    } else {
        format!(
            "Abaqus applies nodal boundary conditions along the global axes (or a *TRANSFORM's at the node), which do not turn with the head: the amplitudes are components in the frame above, equal to those along the model's axes while the head has turned little (here up to {:.2} deg; --fixed-axes writes them along fixed axes)",
            m.max_turn.to_degrees()
        )
    });
    push_comments(&mut out, "** ", &lines);
    // The times, printed once for all the amplitudes: (start, end) of each in `printed`.
    let mut printed = String::with_capacity(12 * m.len());
    let mut times = Vec::with_capacity(m.len());
    for (k, &t) in m.t.iter().enumerate() {
        let start = printed.len();
        push_f64(&mut printed, scaled(t, s.t, "the time", k)?);
        times.push((start, printed.len()));
    }
    for d in &dofs {
        let _ = writeln!(out, "** {}: {}", d.name, d.what);
        let _ = writeln!(out, "*AMPLITUDE, NAME={}, DEFINITION=TABULAR", d.name);
        for (k, v) in d.values.iter().enumerate() {
            let y = scaled(v[d.axis], d.scale, &d.what, k)?;
            if k % PAIRS != 0 {
                out.push_str(", ");
            }
            out.push_str(&printed[times[k].0..times[k].1]);
            out.push_str(", ");
            push_f64(&mut out, y);
            if k % PAIRS == PAIRS - 1 || k + 1 == d.values.len() {
                out.push('\n');
            }
        }
    }
    for d in &dofs {
        let _ = writeln!(out, "*BOUNDARY, TYPE={}, AMPLITUDE={}", d.kind, d.name);
        let _ = writeln!(out, "{}, {}, {}, 1.0", o.node, d.dof, d.dof);
    }
    Ok(out.into_bytes())
}

const AXES: [&str; 3] = ["X", "Y", "Z"];

struct Dof<'a> {
    dof: usize,
    kind: &'static str,
    name: String,
    values: &'a [Vec3],
    axis: usize,
    scale: f64,
    what: String,
}
