//! The Head Injury Criterion:
//!
//! ```text
//! HIC_W = max over t₁ < t₂, t₂ − t₁ ≤ W of (t₂ − t₁) · [ (1/(t₂ − t₁)) ∫_{t₁}^{t₂} a dt ]^2.5
//!       = (C₂ − C₁)^2.5 / (t₂ − t₁)^1.5,      C = trapezoid prefix integral of a (in g)
//! ```
//!
//! over every pair of samples. [`hic`] visits, for each start sample, only the ends within W, and
//! skips a start outright when even `W · max(a)^2.5` over its window cannot beat the best so far
//! (the window maximum kept by a monotonic deque). The ends of a start are then bisected, left
//! half first, and a range j₀ ..= j₁ is skipped when its bound cannot beat: `min(t[j₁] − t[i],
//! W) · max(a)^2.5` and, for a ≥ 0, `(C[j₁] − C[i])^2.5 / (t[j₀] − t[i])^1.5`, against the best so
//! far and a value a coarse grid of pairs reaches first (a pair below a reachable value is not
//! the maximum); ranges of at most 16 ends that survive are evaluated whole. [`hic_naive`] tries every pair. Both evaluate the same expression, the pairs that can
//! matter in the same order, so their results are identical.

use crate::MetricsError;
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
    let mean = area / d;
    // mean^1.5 as mean·√mean: the same value to an ulp, several times faster than powf.
    area * mean * mean.sqrt()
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

/// What both searches start from: the input checked, an empty best window at the first sample,
/// the prefix integral and the window length with its tolerance.
fn start(t: &[f64], a: &[f64], window: f64) -> Result<(Hic, Vec<f64>, f64), MetricsError> {
    crate::check_acceleration(t, a)?;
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
    Ok(hic_windows(t, a, &[window])?[0])
}

/// [`hic`] for several window lengths in one pass over the record (each result identical to
/// [`hic`] of that window: the same pairs visited in the same order, the first maximum kept).
/// A start is skipped only when no window can beat its best from it.
///
/// # Errors
/// As [`hic`].
pub fn hic_windows(t: &[f64], a: &[f64], windows: &[f64]) -> Result<Vec<Hic>, MetricsError> {
    let longest = windows.iter().copied().fold(0.0, f64::max);
    let (best0, c, _) = start(t, a, longest)?;
    let w: Vec<f64> = windows
        .iter()
        .map(|x| x * (1.0 + WINDOW_TOLERANCE))
        .collect();
    let mut best = vec![best0; windows.len()];
    let n = t.len();
    if n < 2 || windows.is_empty() {
        return Ok(best);
    }
    let wmax = w.iter().copied().fold(0.0, f64::max);
    // A value some window reaches, per window length: any pair of a coarse grid. A pair below
    // it cannot be the maximum (nor tie with it), so it need not be visited; pairs at or above
    // it are visited in the naive order, so the first maximum is still the one kept.
    let floor = reachable(t, &c, &w);
    // Both bounds below assume a nondecreasing prefix integral (a ≥ 0, as a resultant is).
    let positive = a.iter().all(|&x| x >= 0.0);
    let cannot_beat = |bound: f64, k: usize, best: &[Hic]| {
        let b = bound * (1.0 + 1e-12);
        b <= best[k].value || b < floor[k] * (1.0 - 1e-12)
    };
    let mut end = 0usize; // last index within the longest window of the current start
    let mut top = WindowMax::new(a); // the largest of a over [i, end]
    let mut stack: Vec<(usize, usize)> = Vec::new(); // ranges of ends still to visit
    for i in 0..n - 1 {
        while end + 1 < n && t[end + 1] - t[i] <= wmax {
            end += 1;
        }
        let amax = top.over(i, end);
        if end <= i {
            continue;
        }
        let peak = amax * amax * amax.sqrt();
        // Any window from i has average ≤ amax and length ≤ min(W, t[end] − t[i]).
        let hopeless = w
            .iter()
            .enumerate()
            .all(|(k, &wk)| cannot_beat((t[end] - t[i]).min(wk) * peak, k, &best));
        if hopeless {
            continue;
        }
        // The ends i + 1 ..= end by bisection, left half first (so the pairs are visited in the
        // naive order): a range is skipped when no window of it that fits a length can beat that
        // length's best. Over ends j₀ ..= j₁ the value is at most `min(d₁, W_k) · max(a)^2.5`
        // (d₁ = t[j₁] − t[i]: the mean is at most the largest sample) and, for a ≥ 0, at most
        // `(C[j₁] − C[i])^2.5 / (t[j₀] − t[i])^1.5` (the largest area over the shortest length).
        stack.clear();
        stack.push((i + 1, end));
        while let Some((j0, j1)) = stack.pop() {
            let (d0, d1) = (t[j0] - t[i], t[j1] - t[i]);
            let area_bound = if positive {
                let area = c[j1] - c[i];
                let mean = area / d0;
                if area > 0.0 {
                    area * mean * mean.sqrt()
                } else {
                    0.0
                }
            } else {
                f64::INFINITY
            };
            let skip = w.iter().enumerate().all(|(k, &wk)| {
                d0 > wk || cannot_beat(area_bound.min(d1.min(wk) * peak), k, &best)
            });
            if skip {
                continue;
            }
            if j1 - j0 >= BLOCK {
                let mid = j0 + (j1 - j0) / 2;
                stack.push((mid + 1, j1));
                stack.push((j0, mid));
                continue;
            }
            for j in j0..=j1 {
                let d = t[j] - t[i];
                let v = value(&c, t, i, j);
                for (wk, b) in w.iter().zip(best.iter_mut()) {
                    if d <= *wk && v > b.value {
                        *b = Hic {
                            value: v,
                            t1: t[i],
                            t2: t[j],
                        };
                    }
                }
            }
        }
    }
    Ok(best)
}

/// The largest value of a series over a window whose ends only move forward, by a monotonic
/// deque (O(1) amortised per step).
struct WindowMax<'a> {
    a: &'a [f64],
    /// Indices in the window, their values decreasing.
    deque: VecDeque<usize>,
    /// Indices below this have entered the deque.
    pushed: usize,
}

impl<'a> WindowMax<'a> {
    fn new(a: &'a [f64]) -> Self {
        Self {
            a,
            deque: VecDeque::new(),
            pushed: 0,
        }
    }

    /// `max(0, a[lo..=hi])`; `lo` and `hi` never decrease from one call to the next.
    fn over(&mut self, lo: usize, hi: usize) -> f64 {
        let a = self.a;
        while self.pushed <= hi.min(a.len().saturating_sub(1)) {
            let k = self.pushed;
            while self.deque.back().is_some_and(|&j| a[j] <= a[k]) {
                self.deque.pop_back();
            }
            self.deque.push_back(k);
            self.pushed += 1;
        }
        while self.deque.front().is_some_and(|&j| j < lo) {
            self.deque.pop_front();
        }
        self.deque.front().map_or(0.0, |&j| a[j]).max(0.0)
    }
}

/// Ends per block of [`hic_interpolated`]' bound; [`hic_windows`] evaluates a range of ends
/// once bisection has narrowed it to at most this many.
const BLOCK: usize = 16;

/// Per window length `w[k]`, the largest value over a coarse grid of pairs (8 steps per longest
/// window, 64 N / W pairs): a value the search is sure to reach.
fn reachable(t: &[f64], c: &[f64], w: &[f64]) -> Vec<f64> {
    let n = t.len();
    let wmax = w.iter().copied().fold(0.0, f64::max);
    let span = (t[n - 1] - t[0]).max(f64::MIN_POSITIVE);
    let per_window = (wmax / span * (n - 1) as f64).max(1.0);
    let step = ((per_window / 8.0) as usize).max(1);
    let mut out = vec![0.0; w.len()];
    for i in (0..n).step_by(step) {
        for j in (i + step..n).step_by(step) {
            let d = t[j] - t[i];
            if d > wmax {
                break;
            }
            let v = value(c, t, i, j);
            for (o, &wk) in out.iter_mut().zip(w) {
                if d <= wk && v > *o {
                    *o = v;
                }
            }
        }
    }
    out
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

/// The integral of `a` (linear between samples) from `t[0]` to `x` in segment `k`.
#[inline]
fn integral_at(c: &[f64], t: &[f64], a: &[f64], k: usize, x: f64) -> f64 {
    let u = x - t[k];
    let s = (a[k + 1] - a[k]) / (t[k + 1] - t[k]);
    c[k] + a[k] * u + 0.5 * s * u * u
}

/// The real roots of `A x² + B x + C = 0` (a linear or constant equation when `A` vanishes).
fn quadratic_roots(qa: f64, qb: f64, qc: f64) -> [Option<f64>; 2] {
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    if scale == 0.0 {
        return [None, None];
    }
    if qa.abs() <= 1e-14 * scale {
        return [(qb != 0.0).then(|| -qc / qb), None];
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return [None, None];
    }
    // The stable pair: q = −(B + sign(B)√disc)/2, roots q/A and C/q.
    let sign = if qb >= 0.0 { 1.0 } else { -1.0 };
    let q = -0.5 * (qb + sign * disc.sqrt());
    let r1 = q / qa;
    let r2 = if q == 0.0 { r1 } else { qc / q };
    [Some(r1), Some(r2)]
}

/// HIC over windows of at most `window` seconds with the end points anywhere: `a` (g) linear
/// between samples, the exact maximum of `S^2.5 / d^1.5` (S the area, d the length). On each
/// pair of segments holding `t₁` and `t₂` the maximum of this smooth function over the feasible
/// polygon is at a vertex, at a critical point of an edge (an end at a sample: a quadratic in
/// the other end; the diagonal `d = W`: `a(t₁) = a(t₂)`), or at an interior critical point
/// (`a(t₁) = a(t₂) = 0.6 S/d`: a quadratic after substitution), so all of them are evaluated.
/// Starts each segment only when `W · max(a)^2.5` over its reach can beat the best so far, skips
/// the first two end segments when their length times their largest sample's power cannot, and
/// (a ≥ 0) blocks of 16 further end segments whose largest area over their shortest length cannot.
///
/// Equals [`hic`] when the maximum falls on samples, and is never below it.
///
/// # Errors
/// As [`hic`].
///
/// # Examples
/// ```
/// // A triangle of peak 100 g and half-width 5 ms, sampled only at its corners: the exact HIC
/// // of the whole triangle is (8T/7)(5P/7)^2.5.
/// let t = [0.0, 0.005, 0.010, 0.020];
/// let a = [0.0, 100.0, 0.0, 0.0];
/// let h = gyrofree_metrics::hic::hic_interpolated(&t, &a, 0.015).unwrap();
/// let want = 8.0 * 0.005 / 7.0 * (5.0 * 100.0f64 / 7.0).powf(2.5);
/// assert!((h.value - want).abs() < 1e-9 * want, "{} vs {want}", h.value);
/// ```
pub fn hic_interpolated(t: &[f64], a: &[f64], window: f64) -> Result<Hic, MetricsError> {
    // The sample-point search checks the input and gives the best to beat.
    let mut best = hic(t, a, window)?;
    let (c, w) = (prefix(t, a), window * (1.0 + WINDOW_TOLERANCE));
    let n = t.len();
    let positive = a.iter().all(|&x| x >= 0.0);
    if n < 2 {
        return Ok(best);
    }
    let f = |k1: usize, x1: f64, k2: usize, x2: f64| -> f64 {
        let d = x2 - x1;
        if !(d > 0.0 && d <= w) {
            return 0.0;
        }
        let s = integral_at(&c, t, a, k2, x2) - integral_at(&c, t, a, k1, x1);
        if s <= 0.0 {
            return 0.0;
        }
        let mean = s / d;
        s * mean * mean.sqrt()
    };
    let take = |best: &mut Hic, k1: usize, x1: f64, k2: usize, x2: f64| {
        let in1 = x1 >= t[k1] && x1 <= t[k1 + 1];
        let in2 = x2 >= t[k2] && x2 <= t[k2 + 1];
        if in1 && in2 {
            let v = f(k1, x1, k2, x2);
            if v > best.value {
                *best = Hic {
                    value: v,
                    t1: x1,
                    t2: x2,
                };
            }
        }
    };
    let mut jmax = 0usize;
    let mut top = WindowMax::new(a); // the largest sample over [i, jmax + 1]
    for i in 0..n - 1 {
        // Segments j whose start lies within W of this segment's end.
        jmax = jmax.max(i);
        while jmax + 2 < n && t[jmax + 1] - t[i + 1] <= w {
            jmax += 1;
        }
        let amax = top.over(i, jmax + 1);
        let reach = (t[jmax + 1] - t[i]).min(w);
        if reach * amax * amax * amax.sqrt() * (1.0 + 1e-12) <= best.value {
            continue;
        }
        let mut j = i;
        while j <= jmax {
            // For a ≥ 0, the segments j..=j1 hold no window with more area than
            // C[j1 + 1] − C[i] or shorter than t[j] − t[i + 1]: a block whose bound cannot beat
            // the best is skipped (from the third segment on, where that length is positive).
            if positive && j >= i + 2 {
                let j1 = (j + BLOCK - 1).min(jmax);
                let (area, d) = (c[j1 + 1] - c[i], t[j] - t[i + 1]);
                let mean = area / d;
                if area <= 0.0 || area * mean * mean.sqrt() * (1.0 + 1e-12) <= best.value {
                    j = j1 + 1;
                    continue;
                }
            } else if j < i + 2 {
                // A window inside segments i..=j is no longer than t[j + 1] − t[i] and its
                // mean is at most the largest sample there.
                let top = a[i..=j + 1].iter().copied().fold(0.0, f64::max);
                if (t[j + 1] - t[i]).min(w) * top * top * top.sqrt() * (1.0 + 1e-12) <= best.value {
                    j += 1;
                    continue;
                }
            }
            let cands = pair_candidates(t, a, &c, window, (i, j));
            for &(x1, x2) in cands.as_slice() {
                take(&mut best, i, x1, j, x2);
            }
            j += 1;
        }
    }
    Ok(best)
}

/// The candidate windows `(t₁, t₂)` with t₁ on segment `i` and t₂ on segment `j` (`c` the
/// prefix integrals): the vertices of the rectangle and of the diagonal d = W, the stationary
/// points on its edges and diagonal, and the interior ones.
fn pair_candidates(
    t: &[f64],
    a: &[f64],
    c: &[f64],
    window: f64,
    (i, j): (usize, usize),
) -> Candidates {
    let (ti, ai) = (t[i], a[i]);
    let si = (a[i + 1] - a[i]) / (t[i + 1] - t[i]);
    let ci = c[i];
    let (tj, aj) = (t[j], a[j]);
    let sj = (a[j + 1] - a[j]) / (t[j + 1] - t[j]);
    let cj = c[j];
    let mut cands = Candidates::default();
    // Vertices of the rectangle and of the diagonal d = W.
    for x1 in [ti, t[i + 1]] {
        for x2 in [tj, t[j + 1]] {
            cands.push((x1, x2));
        }
        cands.push((x1, x1 + window));
    }
    for x2 in [tj, t[j + 1]] {
        cands.push((x2 - window, x2));
    }
    // Edges t₁ = x1: 2.5 a(t₂) d = 1.5 S, a quadratic in u = t₂ − t_j.
    for x1 in [ti, t[i + 1]] {
        let e = tj - x1;
        let i1 = integral_at(c, t, a, i, x1);
        let roots = quadratic_roots(1.75 * sj, aj + 2.5 * sj * e, 2.5 * aj * e - 1.5 * (cj - i1));
        for u in roots.into_iter().flatten() {
            cands.push((x1, tj + u));
        }
    }
    // Edges t₂ = x2: 2.5 a(t₁) d = 1.5 S, a quadratic in v = t₁ − t_i.
    for x2 in [tj, t[j + 1]] {
        let fl = x2 - ti;
        let i2 = integral_at(c, t, a, j, x2);
        let roots = quadratic_roots(
            -1.75 * si,
            2.5 * si * fl - ai,
            2.5 * ai * fl - 1.5 * (i2 - ci),
        );
        for v in roots.into_iter().flatten() {
            cands.push((ti + v, x2));
        }
    }
    // The diagonal d = W: a(t₁ + W) = a(t₁).
    if si != sj {
        let v = (aj + sj * (ti + window - tj) - ai) / (si - sj);
        cands.push((ti + v, ti + v + window));
    }
    // Interior: a(t₁) = a(t₂) = 0.6 S/d.
    if sj != 0.0 {
        let (p, q) = ((ai - aj) / sj, si / sj);
        let (d0, d1) = (tj - ti + p, q - 1.0);
        let s0 = cj - ci + aj * p + 0.5 * sj * p * p;
        let s1 = aj * q + sj * p * q - ai;
        let s2 = 0.5 * sj * q * q - 0.5 * si;
        let roots = quadratic_roots(
            2.5 * si * d1 - 1.5 * s2,
            2.5 * (ai * d1 + si * d0) - 1.5 * s1,
            2.5 * ai * d0 - 1.5 * s0,
        );
        for v in roots.into_iter().flatten() {
            cands.push((ti + v, tj + p + q * v));
        }
    } else if si != 0.0 {
        // a(t₂) = a_j on the whole segment: t₁ where a(t₁) = a_j, then an edge problem.
        let x1 = ti + (aj - ai) / si;
        if x1 >= ti && x1 <= t[i + 1] {
            let e = tj - x1;
            let i1 = integral_at(c, t, a, i, x1);
            let roots = quadratic_roots(0.0, aj, 2.5 * aj * e - 1.5 * (cj - i1));
            for u in roots.into_iter().flatten() {
                cands.push((x1, tj + u));
            }
        }
    }
    cands
}

/// The candidate windows of one pair of segments (at most 19: 8 vertices, 4 + 4 on the edges,
/// the diagonal's, 2 interior), without allocating.
struct Candidates {
    xs: [(f64, f64); 24],
    len: usize,
}

impl Default for Candidates {
    fn default() -> Self {
        Self {
            xs: [(0.0, 0.0); 24],
            len: 0,
        }
    }
}

impl Candidates {
    fn push(&mut self, x: (f64, f64)) {
        if self.len < self.xs.len() {
            self.xs[self.len] = x;
            self.len += 1;
        }
    }

    fn as_slice(&self) -> &[(f64, f64)] {
        &self.xs[..self.len]
    }
}
