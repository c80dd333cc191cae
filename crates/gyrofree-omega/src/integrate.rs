//! Algorithm II: `ω(t) = ω(0) + ∫₀ᵗ α dτ` (THEORY §4), by the trapezoid rule for any sampling and a
//! fourth-order rule for uniform sampling.

use crate::{OmegaError, check_times};
use gyrofree_record::SampleTimes;
use gyrofree_so3::Vec3;

pub use gyrofree_record::UNIFORM_TOLERANCE;

/// The common sample interval when `t` is finite, increasing and uniform within
/// [`UNIFORM_TOLERANCE`], else `None` (see [`SampleTimes`]).
#[must_use]
pub fn uniform_step(t: &[f64]) -> Option<f64> {
    SampleTimes::new(t).ok().and_then(|s| s.uniform_step())
}

/// The time check and [`uniform_step`] in one pass over `t`.
pub(crate) fn checked_uniform_step(t: &[f64]) -> Result<Option<f64>, OmegaError> {
    Ok(SampleTimes::new(t)?.uniform_step())
}

/// The cumulative rules of this module one sample at a time: `step(k, …)`, called for
/// `k = 0, 1, …, n − 1` in order, returns `Iₖ = ∫₀^{tₖ} α`, reading α through `a(j)` at
/// `j ∈ k − 2 … k + 1` (`0 … 3` at k = 1, `n − 4 … n − 1` at the last sample) and the intervals
/// through `dt(k) = tₖ − tₖ₋₁`. The one arithmetic behind [`cumulative`] and the fused
/// estimator's passes, so they agree bit for bit.
#[derive(Debug, Clone)]
pub(crate) struct CumulativeSteps {
    /// `Some(h/24)` for the fourth-order rule (uniform, n ≥ 4), `None` for the trapezoid.
    fourth: Option<f64>,
    acc: Vec3,
}

impl CumulativeSteps {
    /// The fourth-order rule of step `h` when given one, else the trapezoid.
    pub(crate) fn new(uniform_h: Option<f64>) -> Self {
        Self {
            fourth: uniform_h.map(|h| h / 24.0),
            acc: Vec3::zeros(),
        }
    }

    /// Whether this is the fourth-order rule (so step k needs α up to k + 1, or 3 at k = 1).
    pub(crate) fn is_fourth_order(&self) -> bool {
        self.fourth.is_some()
    }

    /// The same rule from the start again (`I₀ = 0`).
    pub(crate) fn restart(&self) -> Self {
        Self {
            fourth: self.fourth,
            acc: Vec3::zeros(),
        }
    }

    /// The last value returned (0 before the first step).
    pub(crate) fn current(&self) -> Vec3 {
        self.acc
    }

    #[inline]
    pub(crate) fn step(
        &mut self,
        k: usize,
        n: usize,
        a: impl Fn(usize) -> Vec3,
        dt: impl Fn(usize) -> f64,
    ) -> Vec3 {
        if k > 0 {
            self.acc += match self.fourth {
                Some(c) if k == 1 => Self::first(a(0), a(1), a(2), a(3)) * c,
                Some(c) if k == n - 1 => Self::last(a(n - 4), a(n - 3), a(n - 2), a(n - 1)) * c,
                Some(c) => Self::interior(a(k - 2), a(k - 1), a(k), a(k + 1)) * c,
                None => (a(k - 1) + a(k)) * (0.5 * dt(k)),
            };
        }
        self.acc
    }

    /// `∫₀¹` in units of h/24.
    #[inline]
    fn first(a0: Vec3, a1: Vec3, a2: Vec3, a3: Vec3) -> Vec3 {
        a0 * 9.0 + a1 * 19.0 - a2 * 5.0 + a3
    }

    /// `∫ₖ^{k+1}` from `αₖ₋₁ … αₖ₊₂`, in units of h/24.
    #[inline]
    fn interior(am: Vec3, a0: Vec3, a1: Vec3, a2: Vec3) -> Vec3 {
        (a0 + a1) * 13.0 - am - a2
    }

    /// `∫_{n−2}^{n−1}` from the last four samples, in units of h/24.
    #[inline]
    fn last(a0: Vec3, a1: Vec3, a2: Vec3, a3: Vec3) -> Vec3 {
        a0 - a1 * 5.0 + a2 * 19.0 + a3 * 9.0
    }
}

/// Cumulative trapezoid integral `I₀ = 0`, `Iₖ₊₁ = Iₖ + (tₖ₊₁ − tₖ)(αₖ + αₖ₊₁)/2` (second order).
#[must_use]
pub fn cumulative_trapezoid(t: &[f64], alpha: &[Vec3]) -> Vec<Vec3> {
    let mut out = Vec::new();
    steps_into(
        CumulativeSteps::new(None),
        alpha,
        |k| t[k] - t[k - 1],
        &mut out,
    );
    out
}

/// `out = [I₀, …, I_{n−1}]` by `steps` with the intervals `dt(k) = tₖ − tₖ₋₁` (cleared first).
fn steps_into(
    mut steps: CumulativeSteps,
    alpha: &[Vec3],
    dt: impl Fn(usize) -> f64,
    out: &mut Vec<Vec3>,
) {
    let n = alpha.len();
    out.clear();
    out.reserve(n);
    match steps.fourth {
        Some(c) if n >= 4 => fourth_order_into(c, alpha, out),
        _ => out.extend((0..n).map(|k| steps.step(k, n, |j| alpha[j], &dt))),
    }
}

/// [`CumulativeSteps`]' fourth-order rule over a whole record (n ≥ 4, `c = h/24`) as a plain loop
/// over windows: the same arithmetic, with no per-sample branch or bounds check.
fn fourth_order_into(c: f64, alpha: &[Vec3], out: &mut Vec<Vec3>) {
    let n = alpha.len();
    let mut acc = Vec3::zeros();
    out.push(acc);
    acc += CumulativeSteps::first(alpha[0], alpha[1], alpha[2], alpha[3]) * c;
    out.push(acc);
    for w in alpha.windows(4) {
        acc += CumulativeSteps::interior(w[0], w[1], w[2], w[3]) * c;
        out.push(acc);
    }
    acc += CumulativeSteps::last(alpha[n - 4], alpha[n - 3], alpha[n - 2], alpha[n - 1]) * c;
    out.push(acc);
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
    let uniform = (alpha.len() >= 4).then_some(h);
    // The trapezoid fallback on the grid tₖ = k h.
    let dt = |k: usize| k as f64 * h - (k - 1) as f64 * h;
    steps_into(CumulativeSteps::new(uniform), alpha, dt, &mut out);
    out
}

/// The cumulative integral of α, fourth order when `t` is uniform and has ≥ 4 samples, else the
/// trapezoid rule.
///
/// # Errors
/// [`OmegaError::LengthMismatch`], [`OmegaError::Times`], [`OmegaError::NonFinite`].
pub fn cumulative(t: &[f64], alpha: &[Vec3]) -> Result<Vec<Vec3>, OmegaError> {
    let mut out = Vec::new();
    cumulative_into(t, alpha, &mut out)?;
    Ok(out)
}

/// [`cumulative`] into a caller's buffer (cleared first; its capacity is reused). α's finiteness
/// is checked through the integral itself: a non-finite α makes every later partial sum
/// non-finite, so only a non-finite last value calls for a scan (which names the first bad
/// sample).
///
/// # Errors
/// As [`cumulative`].
pub fn cumulative_into(t: &[f64], alpha: &[Vec3], out: &mut Vec<Vec3>) -> Result<(), OmegaError> {
    let uniform = checked_uniform_step(t)?.filter(|_| t.len() >= 4);
    crate::check_len("alpha", t.len(), alpha.len())?;
    steps_into(
        CumulativeSteps::new(uniform),
        alpha,
        |k| t[k] - t[k - 1],
        out,
    );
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
            Err(OmegaError::Times(gyrofree_record::TimeError::NonFinite {
                index: 9,
                ..
            }))
        ));
        bad[9] = bad[8];
        assert!(matches!(
            checked_uniform_step(&bad),
            Err(OmegaError::Times(
                gyrofree_record::TimeError::NotIncreasing { index: 9, .. }
            ))
        ));
        bad[9] = 4.5;
        bad[19] = f64::INFINITY;
        assert!(matches!(
            checked_uniform_step(&bad),
            Err(OmegaError::Times(gyrofree_record::TimeError::NonFinite {
                index: 19,
                ..
            }))
        ));
    }
}
