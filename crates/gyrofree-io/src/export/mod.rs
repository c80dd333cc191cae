//! `gyrofree export`: kinematics into the inputs of brain models (FORMATS.md, "Export to brain
//! models") — an LS-DYNA keyword deck ([`lsdyna`]), an Abaqus input fragment ([`abaqus`]) and a
//! MAT-file level 5 with the struct array `impact` ([`mat`]).
//!
//! The writers take [`PrescribedMotion`]s (the engine's `prescribed_motion` makes them: frame
//! applied, gravity removed, SI units) and scale them to the model's units; every written file
//! says in its header what frame, units, source record and gravity handling it holds.

pub mod abaqus;
pub mod lsdyna;
pub mod mat;

use crate::{Error, Outputs};
use gyrofree_record::PrescribedMotion;
use gyrofree_so3::Mat3;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::str::FromStr;

/// A bad export option: which option (`to`, `units`, `axes`, `rotation`, `part`,
/// `first_curve`, `node`, as Python names them; the command line's flag is `--` and the name
/// with `-` for `_`) and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{option}: {message}")]
pub struct OptionError {
    /// The option's name.
    pub option: &'static str,
    /// What is wrong.
    pub message: String,
}

fn bad(option: &'static str, message: impl Into<String>) -> OptionError {
    OptionError {
        option,
        message: message.into(),
    }
}

/// The model a file is written for (`--to`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportTarget {
    /// LS-DYNA keyword input (`lsdyna`).
    LsDyna,
    /// Abaqus input (`abaqus`).
    Abaqus,
    /// MAT-file level 5, struct array `impact` (`mat`).
    Mat,
}

impl FromStr for ExportTarget {
    type Err = OptionError;
    fn from_str(s: &str) -> Result<Self, OptionError> {
        match s {
            "lsdyna" => Ok(Self::LsDyna),
            "abaqus" => Ok(Self::Abaqus),
            "mat" => Ok(Self::Mat),
            _ => Err(bad(
                "to",
                format!(
                    "unknown target {}: one of lsdyna, abaqus, mat",
                    crate::number::quote(s)
                ),
            )),
        }
    }
}

/// The model's unit system (`--units`): time and length scaled, angles in radians, mass
/// unused (the motion is kinematic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    /// Metre, second, kilogram (`m-s-kg`).
    #[default]
    MSKg,
    /// Millimetre, millisecond, kilogram (`mm-ms-kg`).
    MmMsKg,
    /// Millimetre, second, tonne (`mm-s-t`).
    MmST,
}

impl FromStr for Units {
    type Err = OptionError;
    fn from_str(s: &str) -> Result<Self, OptionError> {
        match s {
            "m-s-kg" => Ok(Self::MSKg),
            "mm-ms-kg" => Ok(Self::MmMsKg),
            "mm-s-t" => Ok(Self::MmST),
            _ => Err(bad(
                "units",
                format!(
                    "unknown unit system {}: one of m-s-kg, mm-ms-kg, mm-s-t",
                    crate::number::quote(s)
                ),
            )),
        }
    }
}

impl Units {
    /// The name as `--units` takes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::MSKg => "m-s-kg",
            Self::MmMsKg => "mm-ms-kg",
            Self::MmST => "mm-s-t",
        }
    }

    /// Model time units per second.
    #[must_use]
    pub fn per_second(self) -> f64 {
        match self {
            Self::MmMsKg => 1e3,
            Self::MSKg | Self::MmST => 1.0,
        }
    }

    /// Model length units per metre.
    #[must_use]
    pub fn per_metre(self) -> f64 {
        match self {
            Self::MSKg => 1.0,
            Self::MmMsKg | Self::MmST => 1e3,
        }
    }

    /// (time, length) unit names.
    fn names(self) -> (&'static str, &'static str) {
        match self {
            Self::MSKg => ("s", "m"),
            Self::MmMsKg => ("ms", "mm"),
            Self::MmST => ("s", "mm"),
        }
    }

    /// The scales of (time, angular velocity, angular acceleration, acceleration) from SI.
    fn scales(self) -> Scales {
        let ts = self.per_second();
        Scales {
            t: ts,
            omega: 1.0 / ts,
            alpha: 1.0 / (ts * ts),
            acc: self.per_metre() / (ts * ts),
        }
    }

    /// One header line: what every number is in.
    fn describe(self) -> String {
        let (t, l) = self.names();
        format!(
            "units {}: time {t}, length {l}, angles rad; angular velocity rad/{t}, angular acceleration rad/{t}^2, acceleration {l}/{t}^2",
            self.name()
        )
    }
}

#[derive(Debug, Clone, Copy)]
struct Scales {
    t: f64,
    omega: f64,
    alpha: f64,
    acc: f64,
}

/// How rotations are prescribed (`--rotation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RotationAs {
    /// Angular velocity (LS-DYNA VAD 0, Abaqus `TYPE=VELOCITY`).
    #[default]
    Velocity,
    /// Angular acceleration (LS-DYNA VAD 1, Abaqus `TYPE=ACCELERATION`).
    Acceleration,
}

impl RotationAs {
    /// What the rotation curves hold.
    fn quantity(self) -> &'static str {
        match self {
            Self::Velocity => "angular velocity",
            Self::Acceleration => "angular acceleration",
        }
    }
}

/// The rotation series `o.rotation` asks for (ω or α), its scale from SI to the model's units,
/// and its unit there.
fn rotation_series<'m>(
    m: &'m PrescribedMotion,
    o: &ExportOptions,
) -> (&'m [gyrofree_so3::Vec3], f64, String) {
    let s = o.units.scales();
    let (t_unit, _) = o.units.names();
    match o.rotation {
        RotationAs::Velocity => (&m.omega, s.omega, format!("rad/{t_unit}")),
        RotationAs::Acceleration => (&m.alpha, s.alpha, format!("rad/{t_unit}^2")),
    }
}

impl FromStr for RotationAs {
    type Err = OptionError;
    fn from_str(s: &str) -> Result<Self, OptionError> {
        match s {
            "velocity" => Ok(Self::Velocity),
            "acceleration" => Ok(Self::Acceleration),
            _ => Err(bad(
                "rotation",
                format!(
                    "unknown {}: velocity or acceleration",
                    crate::number::quote(s)
                ),
            )),
        }
    }
}

/// `--axes=MAP`: output axis `i` is the signed input axis named `i`-th, e.g. `-y,x,z` (output
/// x = −input y, y = input x, z = input z). Only rotations are accepted: a map that mirrors
/// (determinant −1) would turn a right-handed frame into a left-handed one, where no model's
/// axes are, and reverse the sense of every rotation.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisMap {
    matrix: Mat3,
    text: String,
}

impl Default for AxisMap {
    fn default() -> Self {
        Self {
            matrix: Mat3::identity(),
            text: "x,y,z".to_owned(),
        }
    }
}

impl FromStr for AxisMap {
    type Err = OptionError;
    fn from_str(s: &str) -> Result<Self, OptionError> {
        let err = |m: String| bad("axes", format!("{}: {m}", crate::number::quote(s)));
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(err(format!(
                "{} entries; a map is three signed axes, e.g. -y,x,z",
                parts.len()
            )));
        }
        let mut matrix = Mat3::zeros();
        let mut used = [false; 3];
        for (row, p) in parts.iter().enumerate() {
            let (sign, axis) = match p.as_bytes() {
                [b'-', a] => (-1.0, *a),
                [b'+', a] | [a] => (1.0, *a),
                _ => {
                    return Err(err(format!(
                        "entry {} is {}: one of x, y, z with an optional sign",
                        row + 1,
                        crate::number::quote(p)
                    )));
                }
            };
            let col = match axis.to_ascii_lowercase() {
                b'x' => 0,
                b'y' => 1,
                b'z' => 2,
                _ => {
                    return Err(err(format!(
                        "entry {} is {}: one of x, y, z with an optional sign",
                        row + 1,
                        crate::number::quote(p)
                    )));
                }
            };
            if used[col] {
                return Err(err(format!(
                    "axis {} appears twice: not a signed permutation",
                    char::from(axis.to_ascii_lowercase())
                )));
            }
            used[col] = true;
            matrix[(row, col)] = sign;
        }
        if matrix.determinant() < 0.0 {
            return Err(err(
                "a mirror (determinant -1): it makes a left-handed frame and reverses every rotation; flip one more axis"
                    .to_owned(),
            ));
        }
        Ok(Self {
            matrix,
            text: parts.join(","),
        })
    }
}

impl AxisMap {
    /// The matrix taking input components to output components.
    #[must_use]
    pub fn matrix(&self) -> Mat3 {
        self.matrix
    }

    /// `true` for `x,y,z`.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.matrix == Mat3::identity()
    }

    /// The map as given, normalised (`-y,x,z`).
    #[must_use]
    pub fn text(&self) -> &str {
        &self.text
    }
}

/// The output frame: the rotation taking body-frame components to output components and its
/// description for the header — the body frame, or the SAE J211 head frame when
/// `anatomical` gives an array's `anatomical_from_body` (and the array file's name), then
/// `axes`.
#[must_use]
pub fn output_frame(anatomical: Option<(&Mat3, &str)>, axes: &AxisMap) -> (Mat3, String) {
    let (base, mut name) = match anatomical {
        Some((r, array)) => (
            *r,
            format!("the SAE J211 head frame (anatomical_from_body of {array})"),
        ),
        None => (
            Mat3::identity(),
            "the body frame of the array (the kinematics file's axes)".to_owned(),
        ),
    };
    if !axes.is_identity() {
        let m = axes.matrix();
        let of = |row: usize| -> String {
            let col = (0..3).find(|&c| m[(row, c)] != 0.0).unwrap_or(row);
            let sign = if m[(row, col)] < 0.0 { "-" } else { "" };
            format!("{sign}{}", ["x", "y", "z"][col])
        };
        name.push_str(&format!(
            " with its axes mapped by --axes={} (output x = {}, y = {}, z = {})",
            axes.text(),
            of(0),
            of(1),
            of(2)
        ));
    }
    (axes.matrix() * base, name)
}

/// What `gyrofree export` writes, besides the motions.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// The model's format.
    pub target: ExportTarget,
    /// The model's units (LS-DYNA and Abaqus; the MAT-file's layout fixes its own: s, rad/s,
    /// rad/s², g).
    pub units: Units,
    /// Rotations as velocity or acceleration (LS-DYNA and Abaqus).
    pub rotation: RotationAs,
    /// LS-DYNA: the rigid part driven (`--part`, ≥ 1).
    pub part: u64,
    /// LS-DYNA: the first curve's LCID (`--first-curve`, ≥ 1); the others follow.
    pub first_curve: u64,
    /// Abaqus: the node or node set driven (`--node`).
    pub node: String,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            target: ExportTarget::LsDyna,
            units: Units::MSKg,
            rotation: RotationAs::Velocity,
            part: 1,
            first_curve: 1001,
            node: "HEAD_REF".to_owned(),
        }
    }
}

/// Largest id LS-DYNA's 10-column integer fields hold (a Fortran default integer).
const MAX_ID: u64 = i32::MAX as u64;

impl ExportOptions {
    /// Checks the ids and the node name against what the target's format can hold.
    ///
    /// # Errors
    /// [`OptionError`] naming `part`, `first_curve` or `node`.
    pub fn validate(&self) -> Result<(), OptionError> {
        if self.part == 0 || self.part > MAX_ID {
            return Err(bad(
                "part",
                format!("{} is not a part id (1 to {MAX_ID})", self.part),
            ));
        }
        if self.first_curve == 0 || self.first_curve + 5 > MAX_ID {
            return Err(bad(
                "first_curve",
                format!(
                    "{} is not a curve id that leaves room for six curves (1 to {})",
                    self.first_curve,
                    MAX_ID - 5
                ),
            ));
        }
        let n = &self.node;
        let ok_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.');
        if n.is_empty()
            || n.len() > 80
            || !n.chars().all(ok_char)
            || !n.starts_with(|c: char| c.is_ascii_alphanumeric())
        {
            return Err(bad(
                "node",
                format!(
                    "{} is not an Abaqus node number or set name (letters, digits, _ - ., at most 80, starting with a letter or digit)",
                    crate::number::quote(n)
                ),
            ));
        }
        Ok(())
    }
}

/// The lines every written file begins with (without the format's comment marker): source,
/// frame, units, gravity handling, how rotations are prescribed (`None` where the file holds both
/// ω and α) and the body's turn.
fn header_lines(
    m: &PrescribedMotion,
    units_line: &str,
    rotation: Option<RotationAs>,
) -> Vec<String> {
    let mut lines = Vec::new();
    let source = m.source.as_ref().map_or_else(
        || "a record made in memory".to_owned(),
        |p| p.display().to_string(),
    );
    // One line per field, whatever the file name holds.
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| if c.is_control() { '?' } else { c })
            .collect()
    };
    let (t0, t1) = (m.t[0], m.t[m.t.len() - 1]);
    lines.push(format!(
        "source: {} ({} sample{}, t = {} to {} s as recorded)",
        clean(&source),
        m.len(),
        if m.len() == 1 { "" } else { "s" },
        t0,
        t1
    ));
    lines.push(format!("frame: {}", clean(&m.frame)));
    lines.push(units_line.to_owned());
    lines.push(match (&m.acc, m.gravity) {
        (Some(_), Some(g)) => format!(
            "gravity: removed from the translations: g = ({:.6}, {:.6}, {:.6}) m/s^2 in the body frame at the first sample, found over the first {} ms at rest (as field --gravity-removed)",
            g.x,
            g.y,
            g.z,
            gyrofree_record::describe_time(1e3 * gyrofree_record::REST_WINDOW)
        ),
        _ => "gravity: no translations written (--no-translation): the model's translation is not prescribed".to_owned(),
    });
    let turn = format!(
        "the body turns up to {:.2} deg from its first orientation",
        m.max_turn.to_degrees()
    );
    lines.push(match rotation {
        Some(r) => format!("rotations prescribed as {}; {turn}", r.quantity()),
        None => turn,
    });
    lines
}

/// Refuses what no model can take: an empty motion, non-finite values, times not increasing.
fn check(path: &Path, motions: &[PrescribedMotion]) -> Result<(), Error> {
    let fail = |message: String| Error::Export {
        path: path.to_owned(),
        message,
    };
    if motions.is_empty() {
        return Err(fail("no record to export".to_owned()));
    }
    for m in motions {
        let name = m
            .source
            .as_ref()
            .map_or_else(|| "a record".to_owned(), |p| p.display().to_string());
        if m.is_empty() {
            return Err(fail(format!("{name}: the record has no samples")));
        }
        let n = m.len();
        if m.omega.len() != n || m.alpha.len() != n || m.acc.as_ref().is_some_and(|a| a.len() != n)
        {
            return Err(fail(format!("{name}: columns of unequal length")));
        }
        if let Some(k) =
            (1..n).find(|&k| m.t[k].partial_cmp(&m.t[k - 1]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(fail(format!(
                "{name}: sample {} (t = {} s) does not follow the one before in time",
                k + 1,
                m.t[k]
            )));
        }
        let finite = |v: &gyrofree_so3::Vec3| v.iter().all(|x| x.is_finite());
        if let Some(k) = (0..n).find(|&k| {
            !m.t[k].is_finite()
                || !finite(&m.omega[k])
                || !finite(&m.alpha[k])
                || m.acc.as_ref().is_some_and(|a| !finite(&a[k]))
        }) {
            return Err(fail(format!(
                "{name}: sample {} (t = {} s) is not finite",
                k + 1,
                m.t[k]
            )));
        }
    }
    Ok(())
}

/// Stages the export of `motions` at `path` in `outputs` (written when they are committed).
///
/// # Errors
/// [`Error::Export`] naming `path`: an empty motion, times that do not increase, a value that is
/// not finite (or not finite once scaled to the model's units), more than one record for a
/// target that drives one body (LS-DYNA, Abaqus), a MAT-file variable over 4 GiB;
/// [`Error::Io`] with the operating system's error. Nothing is written then.
pub fn stage_export(
    outputs: &mut Outputs,
    path: &Path,
    motions: &[PrescribedMotion],
    options: &ExportOptions,
) -> Result<(), Error> {
    check(path, motions)?;
    let fail = |message: String| Error::Export {
        path: path.to_owned(),
        message,
    };
    if options.target != ExportTarget::Mat && motions.len() > 1 {
        return Err(fail(format!(
            "{} records given: an {} file drives one body with one record (the MAT-file takes many)",
            motions.len(),
            match options.target {
                ExportTarget::LsDyna => "LS-DYNA",
                _ => "Abaqus",
            }
        )));
    }
    let bytes = match options.target {
        ExportTarget::LsDyna => lsdyna::deck(&motions[0], options).map_err(fail)?,
        ExportTarget::Abaqus => abaqus::input(&motions[0], options).map_err(fail)?,
        ExportTarget::Mat => mat::file(motions).map_err(fail)?,
    };
    outputs.stage(path, |w| w.write_all(&bytes))
}

/// Writes the export of `motions` at `path` atomically (see [`stage_export`]).
///
/// # Errors
/// As [`stage_export`].
pub fn write_export(
    path: &Path,
    motions: &[PrescribedMotion],
    options: &ExportOptions,
) -> Result<(), Error> {
    let mut outputs = Outputs::new();
    stage_export(&mut outputs, path, motions, options)?;
    outputs.commit()
}

/// A scaled value that overflowed (1e300 m/s² in mm/ms²): refused, not written as `inf`.
fn scaled(x: f64, scale: f64, what: &str, k: usize) -> Result<f64, String> {
    let y = x * scale;
    if y.is_finite() {
        Ok(y)
    } else {
        Err(format!(
            "{what} at sample {} overflows in the model's units",
            k + 1
        ))
    }
}

/// Appends `lines` as comment lines with `marker` (`$ ` or `** `).
fn push_comments(out: &mut String, marker: &str, lines: &[String]) {
    for l in lines {
        let _ = writeln!(out, "{marker}{l}");
    }
}

#[cfg(test)]
mod tests;
