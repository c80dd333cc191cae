//! Algorithm II: `ω(t) = ω(0) + ∫₀ᵗ α dτ` (THEORY §4), by the trapezoid rule for any sampling and a
//! fourth-order rule for uniform sampling.

use crate::{OmegaError, check_times};
use gyrofree_so3::Vec3;

/// Relative tolerance on the sample intervals for a record to count as uniformly sampled.
pub const UNIFORM_TOLERANCE: f64 = 1e-6;

/// The common sample interval when `t` is uniform within [`UNIFORM_TOLERANCE`], else `None`.
#[must_use]
pub fn uniform_step(t: &[f64]) -> Option<f64> {
    if t.len() < 2 {
        return None;
    }
    let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    // Branch-free so it vectorises; a NaN fails the comparison, so it is not uniform.
    let tol = UNIFORM_TOLERANCE * h;
    let ok = t
        .windows(2)
        .fold(true, |ok, w| ok & (((w[1] - w[0]) - h).abs() <= tol));
    ok.then_some(h)
}

/// [`crate::check_times`] and [`uniform_step`] in one pass over `t` (records of ≥ 2 samples).
pub(crate) fn checked_uniform_step(t: &[f64]) -> Result<Option<f64>, OmegaError> {
    if t.len() < 2 {
        check_times(t)?;
        return Ok(None);
    }
    let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let tol = UNIFORM_TOLERANCE * h;
    // Byte flags AND-ed without branches, so the loop vectorises (NaN fails both comparisons).
    let (mut inc, mut uni) = (1u8, 1u8);
    for (a, b) in t.iter().zip(&t[1..]) {
        let d = b - a;
        inc &= u8::from(d > 0.0);
        uni &= u8::from((d - h).abs() <= tol);
    }
    let (increasing, uniform) = (inc == 1, uni == 1);
    if !(increasing && t[0].is_finite() && t[t.len() - 1].is_finite()) {
        check_times(t)?;
    }
    Ok(uniform.then_some(h))
}

/// Cumulative trapezoid integral `I₀ = 0`, `Iₖ₊₁ = Iₖ + (tₖ₊₁ − tₖ)(αₖ + αₖ₊₁)/2` (second order).
#[must_use]
pub fn cumulative_trapezoid(t: &[f64], alpha: &[Vec3]) -> Vec<Vec3> {
    let mut out = Vec::new();
    trapezoid_into(t, alpha, &mut out);
    out
}

fn trapezoid_into(t: &[f64], alpha: &[Vec3], out: &mut Vec<Vec3>) {
    out.clear();
    out.reserve(alpha.len());
    let mut acc = Vec3::zeros();
    for (i, a) in alpha.iter().enumerate() {
        if i > 0 {
            acc += (alpha[i - 1] + a) * (0.5 * (t[i] - t[i - 1]));
        }
        out.push(acc);
    }
}

/// Cumulative fourth-order integral on a uniform grid of step `h`: each interval integrates the
/// cubic through the four nearest samples,
///
/// ```text
/// ∫ₖ^{k+1} ≈ h/24 (−αₖ₋₁ + 13αₖ + 13αₖ₊₁ − αₖ₊₂)           (interior)
/// ∫₀¹      ≈ h/24 (9α₀ + 19α₁ − 5α₂ + α₃)                    (first interval)
/// ∫_{n−2}^{n−1} ≈ h/24 (α_{n−4} − 5α_{n−3} + 19α_{n−2} + 9α_{n−1})   (last interval)
/// ```
///
/// Local error O(h⁵), global O(h⁴). With fewer than 4 samples it falls back to the trapezoid.
#[must_use]
pub fn cumulative_fourth_order(h: f64, alpha: &[Vec3]) -> Vec<Vec3> {
    let mut out = Vec::new();
    fourth_order_into(h, alpha, &mut out);
    out
}

fn fourth_order_into(h: f64, alpha: &[Vec3], out: &mut Vec<Vec3>) {
    let n = alpha.len();
    if n < 4 {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        return trapezoid_into(&t, alpha, out);
    }
    out.clear();
    out.reserve(n);
    let c = h / 24.0;
    let mut acc = Vec3::zeros();
    out.push(acc);
    acc += (alpha[0] * 9.0 + alpha[1] * 19.0 - alpha[2] * 5.0 + alpha[3]) * c;
    out.push(acc);
    for w in alpha.windows(4) {
        acc += ((w[1] + w[2]) * 13.0 - w[0] - w[3]) * c;
        out.push(acc);
    }
    acc += (alpha[n - 4] - alpha[n - 3] * 5.0 + alpha[n - 2] * 19.0 + alpha[n - 1] * 9.0) * c;
    out.push(acc);
}

/// The cumulative integral of α, fourth order when `t` is uniform and has ≥ 4 samples, else the
/// trapezoid rule.
///
/// # Errors
/// [`OmegaError::LengthMismatch`], [`OmegaError::TimeNotIncreasing`], [`OmegaError::NonFinite`].
pub fn cumulative(t: &[f64], alpha: &[Vec3]) -> Result<Vec<Vec3>, OmegaError> {
    let mut out = Vec::new();
    cumulative_into(t, alpha, &mut out)?;
    Ok(out)
}

/// [`cumulative`] into a caller's buffer (cleared first; its capacity is reused).
///
/// # Errors
/// As [`cumulative`].
pub fn cumulative_into(t: &[f64], alpha: &[Vec3], out: &mut Vec<Vec3>) -> Result<(), OmegaError> {
    check_times(t)?;
    cumulative_checked_times(t, alpha, out)
}

/// [`cumulative_into`] for times already checked. α's finiteness is checked through the integral
/// itself: a non-finite α makes every later partial sum non-finite, so only a non-finite last
/// value calls for a scan (which names the first bad sample).
pub(crate) fn cumulative_checked_times(
    t: &[f64],
    alpha: &[Vec3],
    out: &mut Vec<Vec3>,
) -> Result<(), OmegaError> {
    crate::check_len("alpha", t.len(), alpha.len())?;
    match uniform_step(t) {
        Some(h) if t.len() >= 4 => fourth_order_into(h, alpha, out),
        _ => trapezoid_into(t, alpha, out),
    }
    if out.last().is_some_and(|x| x.iter().any(|c| !c.is_finite())) {
        crate::check_finite_vec("alpha", alpha)?;
        return Err(OmegaError::NonFinite {
            index: alpha.len() - 1,
            what: "∫α (overflow)",
        });
    }
    Ok(())
}

/// Integration rule of Algorithm II.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rule {
    /// Trapezoid, any sampling (second order).
    Trapezoid,
    /// Fourth order on uniform sampling, trapezoid otherwise.
    #[default]
    FourthOrder,
}

/// Algorithm II: `ω(tₖ) = ω(0) + ∫₀^{tₖ} α dτ`.
///
/// # Errors
/// As [`cumulative`].
///
/// # Examples
/// ```
/// use gyrofree_omega::integrate::{integrate_alpha, Rule};
/// use gyrofree_so3::Vec3;
/// let t: Vec<f64> = (0..101).map(|i| i as f64 * 0.01).collect();
/// let alpha: Vec<Vec3> = t.iter().map(|&t| Vec3::new(2.0 * t, 0.0, 1.0)).collect();
/// let w = integrate_alpha(&t, &alpha, &Vec3::zeros(), Rule::FourthOrder).unwrap();
/// approx::assert_relative_eq!(w[100], Vec3::new(1.0, 0.0, 1.0), epsilon = 1e-12);
/// ```
pub fn integrate_alpha(
    t: &[f64],
    alpha: &[Vec3],
    omega0: &Vec3,
    rule: Rule,
) -> Result<Vec<Vec3>, OmegaError> {
    match rule {
        Rule::FourthOrder => {
            let mut w = cumulative(t, alpha)?;
            for x in &mut w {
                *x += omega0;
            }
            Ok(w)
        }
        Rule::Trapezoid => {
            check_times(t)?;
            crate::check_len("alpha", t.len(), alpha.len())?;
            crate::check_finite_vec("alpha", alpha)?;
            // The streaming integrator itself, so batch and streaming agree bit for bit.
            let mut it = TrapezoidIntegrator::new(*omega0);
            Ok(t.iter().zip(alpha).map(|(&t, &a)| it.push(t, a)).collect())
        }
    }
}

/// Streaming Algorithm II by the trapezoid rule, constant memory: identical to
/// [`integrate_alpha`] with [`Rule::Trapezoid`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrapezoidIntegrator {
    omega: Vec3,
    last: Option<(f64, Vec3)>,
}

impl TrapezoidIntegrator {
    /// Starts from `ω(0) = omega0`.
    #[must_use]
    pub fn new(omega0: Vec3) -> Self {
        Self {
            omega: omega0,
            last: None,
        }
    }

    /// Takes the sample `(t, α)` and returns ω at `t`.
    pub fn push(&mut self, t: f64, alpha: Vec3) -> Vec3 {
        if let Some((t0, a0)) = self.last {
            self.omega += (a0 + alpha) * (0.5 * (t - t0));
        }
        self.last = Some((t, alpha));
        self.omega
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_pass_time_check_and_uniformity() {
        let t: Vec<f64> = (0..20).map(|i| f64::from(i) * 0.5).collect();
        assert_eq!(checked_uniform_step(&t), Ok(Some(0.5)));
        let mut u = t.clone();
        u[7] += 0.1;
        assert_eq!(checked_uniform_step(&u), Ok(None));
        let mut bad = t.clone();
        bad[9] = f64::NAN;
        assert!(matches!(
            checked_uniform_step(&bad),
            Err(OmegaError::NonFinite { index: 9, .. })
        ));
        bad[9] = bad[8];
        assert!(matches!(
            checked_uniform_step(&bad),
            Err(OmegaError::TimeNotIncreasing { index: 9, .. })
        ));
        bad[9] = 4.5;
        bad[19] = f64::INFINITY;
        assert!(matches!(
            checked_uniform_step(&bad),
            Err(OmegaError::NonFinite { index: 19, .. })
        ));
    }
}
