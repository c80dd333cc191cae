//! Gravity at rest, and the motion a head model is driven with (`gyrofree export`).

use crate::Error;
use gyrofree_record::{Kinematics, PrescribedMotion};
use gyrofree_so3::{Mat3, UnitQuaternion, Vec3};

pub use gyrofree_record::REST_WINDOW;

/// The rest window's blocks, s: at rest the specific force averaged over each stays within 20 %
/// of gravity of its mean over the window (or within five standard deviations of the block
/// mean's noise, where that is more).
pub const REST_BLOCK: f64 = 0.001;

/// Gravity in the space frame (the frame the orientations map to), m/s², from the first
/// [`REST_WINDOW`] seconds of `kin`, where the body must be at rest: there the specific force is
/// `f = −Qᵀg`, so `g = −mean(Q f)`.
///
/// # Errors
/// [`Error::EmptyRecord`]; [`Error::NotAtRest`] when the mean specific force there is not within
/// 20 % of standard gravity (free fall, a body already moving) or its mean over any [`REST_BLOCK`] departs from it by more than 20 % of
/// it and five standard deviations of the block mean's noise (the body moved). Both name `kin`'s source file.
pub fn rest_gravity(kin: &Kinematics) -> Result<Vec3, Error> {
    rest_gravity_with(kin, &rotations(kin))
}

/// [`rest_gravity`] with the record's rotations at hand.
pub(crate) fn rest_gravity_with(kin: &Kinematics, rotations: &[Mat3]) -> Result<Vec3, Error> {
    let n = kin.len().min(rotations.len());
    if n == 0 {
        return Err(Error::EmptyRecord {
            path: kin.source.clone(),
        });
    }
    let t0 = kin.t[0];
    let rest = kin.t[..n]
        .iter()
        .take_while(|&&t| t - t0 <= REST_WINDOW)
        .count()
        .max(1);
    let f_space: Vec<Vec3> = (0..rest).map(|i| rotations[i] * kin.acc[i]).collect();
    // 0 − Σ, not −Σ: a component that is zero stays +0 (bit for bit the sum subtracted in turn).
    let g_space: Vec3 = (Vec3::zeros() - f_space.iter().sum::<Vec3>()) / rest as f64;
    // At rest, the means over blocks of about [`REST_BLOCK`] stay near the window's mean:
    // sensor noise averages out there (a mouthguard's reference point carries several m/s² of
    // it per sample), a motion does not. The blocks are of equal size, and a block mean may
    // depart by five of its own noise's standard deviations (from successive differences) where
    // that is more than 20 % of gravity.
    let span = kin.t[rest - 1] - t0;
    let blocks = ((span / REST_BLOCK).round() as usize).clamp(1, rest);
    let noise2 = if rest > 1 {
        f_space
            .windows(2)
            .map(|w| (w[1] - w[0]).norm_squared())
            .sum::<f64>()
            / (2.0 * (rest - 1) as f64)
    } else {
        0.0
    };
    let mut spread: f64 = 0.0;
    for b in 0..blocks {
        let (start, end) = (b * rest / blocks, (b + 1) * rest / blocks);
        let mean = f_space[start..end].iter().sum::<Vec3>() / (end - start) as f64;
        spread = spread.max((mean + g_space).norm());
    }
    let limit = (0.2 * g_space.norm()).max(5.0 * (noise2 * blocks as f64 / rest as f64).sqrt());
    // About one g (within 20 %: channel biases and gains move it, free fall does not reach it),
    // and steady; NaN fails both comparisons, so it is refused too.
    let g = gyrofree_record::STANDARD_GRAVITY;
    let at_rest = (0.8 * g..=1.2 * g).contains(&g_space.norm()) && spread <= limit;
    if !at_rest {
        return Err(Error::NotAtRest {
            path: kin.source.clone(),
            window: REST_WINDOW,
            specific_force: g_space.norm(),
            spread,
        });
    }
    Ok(g_space)
}

/// The body-to-space rotation of each sample of `kin`.
#[must_use]
pub(crate) fn rotations(kin: &Kinematics) -> Vec<Mat3> {
    kin.orientation
        .iter()
        .map(|w| UnitQuaternion::from_wxyz(*w).to_matrix())
        .collect()
}

/// What [`prescribed_motion`] writes besides ω and α.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MotionOptions {
    /// The reference point's acceleration without gravity (`export` without
    /// `--no-translation`); needs the record to begin at rest.
    pub translation: bool,
    /// Components along axes fixed in space — the output frame at the first sample — instead of
    /// axes that turn with the body (`--fixed-axes`).
    pub fixed_axes: bool,
}

impl Default for MotionOptions {
    fn default() -> Self {
        Self {
            translation: true,
            fixed_axes: false,
        }
    }
}

/// The motion a head model is driven with: ω, α and, with `options.translation`, the
/// acceleration of the reference point without gravity (`f + Qᵀg`, gravity found as
/// [`rest_gravity`] finds it, as `field --gravity-removed` does), each rotated into the output
/// frame by `frame` (a rotation: `anatomical_from_body`, an axis map, or their product),
/// described by `frame_name` in the written file's header. With `options.fixed_axes` the
/// components are along the output frame's axes at the first sample, fixed in space: a body
/// vector `v` becomes `F Q₀ᵀ Q(t) v` (`F` = `frame`); ω and α turn alike (`d(Qω)/dt = Qα`).
///
/// # Errors
/// [`Error::EmptyRecord`]; [`Error::ColumnLength`] for columns of another length than `t`;
/// [`Error::NonFinite`] for a value that is not finite, or a motion that overflows; with
/// `translation`, [`Error::NotAtRest`] for a record that does not begin at rest. Every error
/// names the kinematics file.
pub fn prescribed_motion(
    kin: &Kinematics,
    frame: &Mat3,
    frame_name: &str,
    options: &MotionOptions,
) -> Result<PrescribedMotion, Error> {
    let n = kin.len();
    if n == 0 {
        return Err(Error::EmptyRecord {
            path: kin.source.clone(),
        });
    }
    let columns = [
        ("omega", kin.omega.len()),
        ("alpha", kin.alpha.len()),
        ("acc", kin.acc.len()),
        ("orientation", kin.orientation.len()),
    ];
    if let Some(&(column, found)) = columns.iter().find(|c| c.1 != n) {
        return Err(Error::ColumnLength {
            path: kin.source.clone(),
            column,
            found,
            samples: n,
        });
    }
    let rot = rotations(kin);
    let max_turn = kin
        .orientation
        .first()
        .map(|&q0| {
            let q0 = UnitQuaternion::from_wxyz(q0);
            kin.orientation
                .iter()
                .map(|&q| q0.angle_to(&UnitQuaternion::from_wxyz(q)))
                .fold(0.0, f64::max)
        })
        .unwrap_or(0.0);
    // Body components to output components, per sample.
    let first = rot[0].transpose();
    let to_output = |i: usize| -> Mat3 {
        if options.fixed_axes {
            frame * first * rot[i]
        } else {
            *frame
        }
    };
    let (acc, gravity) = if options.translation {
        let g = rest_gravity_with(kin, &rot)?;
        let acc = (0..n)
            .map(|i| to_output(i) * (kin.acc[i] + rot[i].transpose() * g))
            .collect();
        (Some(acc), Some(first * g))
    } else {
        (None, None)
    };
    let omega: Vec<Vec3> = (0..n).map(|i| to_output(i) * kin.omega[i]).collect();
    let alpha: Vec<Vec3> = (0..n).map(|i| to_output(i) * kin.alpha[i]).collect();
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    let bad = (0..n).find(|&i| {
        !kin.t[i].is_finite()
            || !finite(&omega[i])
            || !finite(&alpha[i])
            || acc.as_ref().is_some_and(|a: &Vec<Vec3>| !finite(&a[i]))
    });
    if let Some(k) = bad {
        return Err(Error::NonFinite {
            path: kin.source.clone(),
            where_: kin.lines.describe(k),
            t: kin.t[k],
            quantity: "the motion to export",
        });
    }
    Ok(PrescribedMotion {
        t: kin.t.clone(),
        omega,
        alpha,
        acc,
        gravity,
        frame: if options.fixed_axes {
            format!("{frame_name}, components along its axes at the first sample, fixed in space")
        } else {
            frame_name.to_owned()
        },
        max_turn,
        source: kin.source.clone(),
        fixed_axes: options.fixed_axes,
    })
}
