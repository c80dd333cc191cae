//! The Head Injury Criterion:
//!
//! ```text
//! HIC_W = max over t₁ < t₂, t₂ − t₁ ≤ W of (t₂ − t₁) · [ (1/(t₂ − t₁)) ∫_{t₁}^{t₂} a dt ]^2.5
//!       = (C₂ − C₁)^2.5 / (t₂ − t₁)^1.5,      C = trapezoid prefix integral of a (in g)
//! ```
//!
//! over every pair of samples. [`hic`] visits, for each start sample, only the ends within W, and
//! skips a start outright when even `W · max(a)^2.5` over its window cannot beat the best so far
//! (the window maximum kept by a monotonic deque); [`hic_naive`] tries every pair. Both evaluate
//! the same expression in the same order, so their results are identical.

use crate::{MetricsError, check_series};
use serde::Serialize;
use std::collections::VecDeque;

/// A HIC value and its window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hic {
    /// The HIC value.
    pub value: f64,
    /// Window start, s.
    pub t1: f64,
    /// Window end, s.
    pub t2: f64,
}

fn prefix(t: &[f64], a: &[f64]) -> Vec<f64> {
    let mut c = Vec::with_capacity(a.len());
    let mut acc = 0.0;
    c.push(0.0);
    for i in 1..a.len() {
        acc += 0.5 * (a[i] + a[i - 1]) * (t[i] - t[i - 1]);
        c.push(acc);
    }
    c
}

#[inline]
fn value(c: &[f64], t: &[f64], i: usize, j: usize) -> f64 {
    let area = c[j] - c[i];
    if area <= 0.0 {
        return 0.0;
    }
    let d = t[j] - t[i];
    area * (area / d).powf(1.5)
}

/// Takes the window `(i, j)` when it beats `best` (strictly: the first maximum is kept).
#[inline]
fn consider(best: &mut Hic, c: &[f64], t: &[f64], i: usize, j: usize) {
    let v = value(c, t, i, j);
    if v > best.value {
        *best = Hic {
            value: v,
            t1: t[i],
            t2: t[j],
        };
    }
}

/// Window-length tolerance: a window counts when `t₂ − t₁ ≤ W (1 + 1e-9)` (sample times carry
/// rounding).
const WINDOW_TOLERANCE: f64 = 1e-9;

fn check(t: &[f64], a: &[f64]) -> Result<(), MetricsError> {
    check_series(t, a.len(), "acceleration")?;
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(MetricsError::BadSample {
            index: i,
            message: "acceleration is not finite".into(),
        });
    }
    Ok(())
}

/// What both searches start from: the input checked, an empty best window at the first sample,
/// the prefix integral and the window length with its tolerance.
fn start(t: &[f64], a: &[f64], window: f64) -> Result<(Hic, Vec<f64>, f64), MetricsError> {
    check(t, a)?;
    let t0 = t.first().copied().unwrap_or(0.0);
    let best = Hic {
        value: 0.0,
        t1: t0,
        t2: t0,
    };
    Ok((best, prefix(t, a), window * (1.0 + WINDOW_TOLERANCE)))
}

/// HIC over windows of at most `window` seconds; `a` is the resultant acceleration in g.
///
/// # Errors
/// [`MetricsError`] for mismatched lengths, non-increasing times, non-finite values.
///
/// # Examples
/// ```
/// // A constant 50 g for 0.1 s: HIC15 = 0.015 · 50^2.5.
/// let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-4).collect();
/// let a = vec![50.0; t.len()];
/// let h = gyrofree_metrics::hic::hic(&t, &a, 0.015).unwrap();
/// assert!((h.value - 0.015 * 50f64.powf(2.5)).abs() < 1e-9 * h.value);
/// ```
pub fn hic(t: &[f64], a: &[f64], window: f64) -> Result<Hic, MetricsError> {
    let (mut best, c, w) = start(t, a, window)?;
    let n = t.len();
    if n < 2 {
        return Ok(best);
    }
    let mut end = 0usize; // last index within the window of the current start
    let mut deque: VecDeque<usize> = VecDeque::new(); // indices of a in [i, end], a decreasing
    for i in 0..n - 1 {
        while end + 1 < n && t[end + 1] - t[i] <= w {
            end += 1;
            while deque.back().is_some_and(|&k| a[k] <= a[end]) {
                deque.pop_back();
            }
            deque.push_back(end);
        }
        while deque.front().is_some_and(|&k| k < i) {
            deque.pop_front();
        }
        if end <= i {
            continue;
        }
        let amax = deque.front().map_or(0.0, |&k| a[k]).max(0.0);
        // Any window from i has average ≤ amax and length ≤ t[end] − t[i].
        let bound = (t[end] - t[i]) * amax * amax * amax.sqrt();
        if bound * (1.0 + 1e-12) <= best.value {
            continue;
        }
        for j in i + 1..=end {
            consider(&mut best, &c, t, i, j);
        }
    }
    Ok(best)
}

/// HIC by trying every pair of samples (O(N²)): the reference for [`hic`].
///
/// # Errors
/// As [`hic`].
pub fn hic_naive(t: &[f64], a: &[f64], window: f64) -> Result<Hic, MetricsError> {
    let (mut best, c, w) = start(t, a, window)?;
    let n = t.len();
    for i in 0..n {
        for j in i + 1..n {
            if t[j] - t[i] > w {
                continue;
            }
            consider(&mut best, &c, t, i, j);
        }
    }
    Ok(best)
}
