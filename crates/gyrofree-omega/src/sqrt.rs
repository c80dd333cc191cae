//! Algorithm I: ω from the square root of `sym P = Ω²` (THEORY §4), with the sign carried
//! continuously along a record.

use crate::{OmegaError, check_len};
use gyrofree_so3::{
    Mat3, So3Error, Sym3, Vec3,
    roots::{skew_roots_exact, skew_square_approx},
};

/// A sample is trusted only when `μ² > NOISE_FLOOR_FACTOR · residual`, with `residual` the distance
/// of `sym P` from the nearest skew square: near ω = 0 the axis is undefined and noise dominates
/// (μ ∝ √noise).
pub const NOISE_FLOOR_FACTOR: f64 = 3.0;

/// The ± pair of angular velocities with `hat(ω)² = sym P`, by the exact path (no eigensolver).
///
/// # Errors
/// [`So3Error::NotSquareOfSkew`] when `sym P` is not a skew square within `relative_tolerance`.
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat_squared, Vec3};
/// let w = Vec3::new(10.0, -3.0, 25.0);
/// let [a, b] = gyrofree_omega::sqrt::omega_pair_exact(&hat_squared(&w), 1e-12).unwrap();
/// assert!((a - w).norm().min((b - w).norm()) < 1e-12 * w.norm());
/// ```
pub fn omega_pair_exact(sym_p: &Mat3, relative_tolerance: f64) -> Result<[Vec3; 2], So3Error> {
    Ok(skew_roots_exact(sym_p, relative_tolerance)?.roots())
}

/// One Algorithm-I sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqrtSample {
    /// ω with the sign chosen continuously (rad/s, body frame).
    pub omega: Vec3,
    /// `μ = |ω|` from the approximant.
    pub mu: f64,
    /// Distance of `sym P` from the nearest skew square (1/s²).
    pub residual: f64,
    /// `false` where `|ω|` is below the noise floor: `omega` is then the prediction
    /// `ω_prev + α Δt`, not the root.
    pub trusted: bool,
}

/// Streaming Algorithm I with the sign carried continuously: at each sample the root closest to the
/// prediction `ω_prev + α Δt` is chosen. Constant memory.
#[derive(Debug, Clone, PartialEq)]
pub struct SqrtTracker {
    prev: Option<(f64, Vec3, Vec3)>,
    initial_guess: Vec3,
    noise_floor: f64,
}

impl SqrtTracker {
    /// A tracker whose first sign is the root closest to `initial_guess` (ties and a zero guess
    /// take the root whose largest component is positive).
    #[must_use]
    pub fn new(initial_guess: Vec3) -> Self {
        Self::with_noise_floor(initial_guess, 0.0)
    }

    /// A tracker that also distrusts samples with `μ² ≤ NOISE_FLOOR_FACTOR · noise_floor`, where
    /// `noise_floor` (1/s²) is a record-level noise level of sym P (see [`sqrt_record`]).
    #[must_use]
    pub fn with_noise_floor(initial_guess: Vec3, noise_floor: f64) -> Self {
        Self {
            prev: None,
            initial_guess,
            noise_floor,
        }
    }

    /// Takes the sample `(t, sym P, α)` and returns its ω.
    pub fn push(&mut self, t: f64, sym_p: &Mat3, alpha: &Vec3) -> SqrtSample {
        let a = skew_square_approx(sym_p);
        let prediction = match self.prev {
            Some((t0, w0, a0)) => w0 + (a0 + alpha) * (0.5 * (t - t0)),
            None => self.initial_guess,
        };
        let trusted =
            a.mu * a.mu > NOISE_FLOOR_FACTOR * a.residual.max(self.noise_floor) && a.mu > 0.0;
        let omega = if trusted {
            let w = a.omega;
            let d_plus = (w - prediction).norm_squared();
            let d_minus = (w + prediction).norm_squared();
            if d_plus < d_minus {
                w
            } else if d_minus < d_plus {
                -w
            } else {
                let i = w.iamax();
                if w[i] >= 0.0 { w } else { -w }
            }
        } else if self.prev.is_some() {
            prediction
        } else {
            Vec3::zeros()
        };
        self.prev = Some((t, omega, *alpha));
        SqrtSample {
            omega,
            mu: a.mu,
            residual: a.residual,
            trusted,
        }
    }
}

/// Algorithm I over a record: [`SqrtTracker`] applied sample by sample, with the record's noise
/// floor set to the median distance of sym P from the skew squares (pure noise has μ² of that
/// order, so below it the root is not trusted and the integral of α carries ω instead).
#[must_use]
pub fn sqrt_record(
    t: &[f64],
    sym_p: &[Mat3],
    alpha: &[Vec3],
    initial_guess: &Vec3,
) -> Vec<SqrtSample> {
    let floor = noise_floor(
        sym_p.iter().map(|s| skew_square_approx(s).residual),
        &mut Vec::new(),
    );
    let mut tr = SqrtTracker::with_noise_floor(*initial_guess, floor);
    t.iter()
        .zip(sym_p)
        .zip(alpha)
        .map(|((&t, s), a)| tr.push(t, s, a))
        .collect()
}

/// [`sqrt_record`] on sym P by its six components, each sample handed to `sink` in order; the
/// only memory it uses is `scratch` (one number per sample, reused across calls).
///
/// # Errors
/// [`OmegaError::LengthMismatch`] when the series differ in length.
pub fn sqrt_record_into(
    t: &[f64],
    sym_p: &[Sym3],
    alpha: &[Vec3],
    initial_guess: &Vec3,
    scratch: &mut Vec<f64>,
    mut sink: impl FnMut(SqrtSample),
) -> Result<(), OmegaError> {
    check_len("sym_p", t.len(), sym_p.len())?;
    check_len("alpha", t.len(), alpha.len())?;
    let floor = noise_floor(
        sym_p
            .iter()
            .map(|s| skew_square_approx(&s.to_mat()).residual),
        scratch,
    );
    let mut tr = SqrtTracker::with_noise_floor(*initial_guess, floor);
    for ((&t, s), a) in t.iter().zip(sym_p).zip(alpha) {
        sink(tr.push(t, &s.to_mat(), a));
    }
    Ok(())
}

/// The median of `residuals` (0 for none), using `scratch` as the buffer.
fn noise_floor(residuals: impl Iterator<Item = f64>, scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend(residuals);
    gyrofree_stats::median(scratch)
}
