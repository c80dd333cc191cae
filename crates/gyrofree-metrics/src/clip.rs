//! The 3 ms clip: the highest level the resultant acceleration reaches or exceeds for 3 ms,
//! with the signal linear between samples (exact, no grid):
//!
//! ```text
//! cumulative:  max L such that |{t : a(t) ≥ L}| ≥ D          (over possibly separate intervals)
//! continuous:  max over t₁ of min_{t ∈ [t₁, t₁ + D]} a(t)     (one interval)
//! ```
//!
//! with D = 3 ms. For a piecewise-linear a, the measure `m(L) = |{a ≥ L}|` is non-increasing
//! and linear in L between consecutive sample values, so the cumulative clip is found by
//! narrowing a bracket of sample values (median candidate first, the segments that no longer
//! change shape summed: O(N)) and one linear interpolation. The
//! continuous clip is the maximum of `min(a(t₁), a(t₁ + D), min of the samples inside)`, a
//! minimum of functions linear in t₁ between the breakpoints `tₖ` and `tₖ − D`, so it is attained
//! at a breakpoint or where two of them cross.

use crate::MetricsError;

/// The clip duration, s.
pub const CLIP_DURATION: f64 = 0.003;

/// `|{t : a(t) ≥ level}|` for a linear between samples.
fn measure_above(t: &[f64], a: &[f64], level: f64) -> f64 {
    let mut m = 0.0;
    for k in 0..t.len().saturating_sub(1) {
        let (a0, a1) = (a[k], a[k + 1]);
        m += share_above(a0.min(a1), a0.max(a1), t[k + 1] - t[k], level);
    }
    m
}

/// The time a segment of length `h` whose values run linearly between `min` and `max` spends at
/// or above `level`.
#[inline]
fn share_above(min: f64, max: f64, h: f64, level: f64) -> f64 {
    if level <= min {
        h
    } else if level >= max {
        0.0
    } else {
        // One end above: the part above is a fraction of the segment.
        (max - level) / (max - min) * h
    }
}

/// The cumulative 3 ms clip (g if `a` is in g); `None` for a record shorter than `duration`.
///
/// # Errors
/// [`MetricsError`] for mismatched lengths, bad times or non-finite values.
///
/// # Examples
/// ```
/// // A triangle of peak 60 g and half-width 10 ms: above L for 2·10 ms·(1 − L/60); = 3 ms at
/// // L = 60·(1 − 3/20) = 51 g.
/// let t = [0.0, 0.010, 0.020];
/// let a = [0.0, 60.0, 0.0];
/// let c = gyrofree_metrics::clip::clip_cumulative(&t, &a, 0.003).unwrap().unwrap();
/// assert!((c - 51.0).abs() < 1e-12);
/// ```
pub fn clip_cumulative(t: &[f64], a: &[f64], duration: f64) -> Result<Option<f64>, MetricsError> {
    crate::check_acceleration(t, a)?;
    let n = t.len();
    if n < 2 || t[n - 1] - t[0] < duration {
        return Ok(None);
    }
    let top = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if measure_above(t, a, top) >= duration {
        return Ok(Some(top));
    }
    // Invariant: m(lo) ≥ D > m(hi), lo and hi sample values (m(min a) is the whole record).
    let mut lo = a.iter().copied().fold(f64::INFINITY, f64::min);
    let mut hi = top;
    // The sample values strictly between lo and hi, and the segments whose share of m is not
    // yet one linear function of L on (lo, hi): those with an end value strictly inside. The
    // others are summed: `fixed` (a segment wholly above hi) plus `a_sum − b_sum · L` (a segment
    // spanning the interval: h (max − L)/(max − min)); one above lo's bound only contributes 0.
    // Each step evaluates m at the median candidate and halves the candidates; the segments
    // still open are at most twice as many: O(N) in all.
    let mut cands: Vec<f64> = a.iter().copied().filter(|&v| v > lo && v < hi).collect();
    let mut open: Vec<(f64, f64, f64)> = (0..n - 1)
        .map(|k| (a[k].min(a[k + 1]), a[k].max(a[k + 1]), t[k + 1] - t[k]))
        .collect();
    let (mut fixed, mut a_sum, mut b_sum) = (0.0, 0.0, 0.0);
    loop {
        open.retain(|&(min, max, h)| {
            let inside = (min > lo && min < hi) || (max > lo && max < hi);
            if !inside {
                if min >= hi {
                    fixed += h;
                } else if min <= lo && max >= hi && max > min {
                    a_sum += h * max / (max - min);
                    b_sum += h / (max - min);
                }
            }
            inside
        });
        cands.retain(|&v| v > lo && v < hi);
        if cands.is_empty() {
            break;
        }
        let mid = cands.len() / 2;
        let level = *cands.select_nth_unstable_by(mid, f64::total_cmp).1;
        let m = fixed
            + (a_sum - b_sum * level)
            + open
                .iter()
                .map(|&(min, max, h)| share_above(min, max, h, level))
                .sum::<f64>();
        if m >= duration {
            lo = level;
        } else {
            hi = level;
        }
    }
    let (m0, m1) = (measure_above(t, a, lo), measure_above(t, a, hi));
    // m is linear in L on [lo, hi] (consecutive sample values): solve m(L) = D.
    Ok(Some(if m0 > m1 {
        lo + (hi - lo) * (m0 - duration) / (m0 - m1)
    } else {
        lo
    }))
}

/// a at time `x` (linear between samples; `k` is the segment with `t[k] ≤ x ≤ t[k+1]`).
fn value_at(t: &[f64], a: &[f64], k: usize, x: f64) -> f64 {
    if k + 1 >= t.len() {
        return a[t.len() - 1];
    }
    let f = ((x - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
    a[k] + f * (a[k + 1] - a[k])
}

/// The continuous 3 ms clip (one interval); `None` for a record shorter than `duration`.
///
/// # Errors
/// As [`clip_cumulative`].
///
/// # Examples
/// ```
/// // Two 2 ms plateaus at 80 g: the continuous clip is lower than the cumulative one.
/// let t = [0.0, 0.001, 0.003, 0.004, 0.010, 0.011, 0.013, 0.014];
/// let a = [0.0, 80.0, 80.0, 0.0, 0.0, 80.0, 80.0, 0.0];
/// let cont = gyrofree_metrics::clip::clip_continuous(&t, &a, 0.003).unwrap().unwrap();
/// let cum = gyrofree_metrics::clip::clip_cumulative(&t, &a, 0.003).unwrap().unwrap();
/// assert!((cont - 40.0).abs() < 1e-9 && cum > 79.0);
/// ```
pub fn clip_continuous(t: &[f64], a: &[f64], duration: f64) -> Result<Option<f64>, MetricsError> {
    crate::check_acceleration(t, a)?;
    let n = t.len();
    if n < 2 || t[n - 1] - t[0] < duration {
        return Ok(None);
    }
    let (start, end) = (t[0], t[n - 1] - duration);
    // Breakpoints of t₁: the samples and the samples − D inside [start, end], both sorted: one
    // merge.
    let mut xs: Vec<f64> = Vec::with_capacity(2 * n + 2);
    let (mut i, mut j) = (0, 0);
    let shifted = |j: usize| t[j] - duration;
    while i < n || j < n {
        let x = if j >= n || (i < n && t[i] <= shifted(j)) {
            i += 1;
            t[i - 1]
        } else {
            j += 1;
            shifted(j - 1)
        };
        if x >= start && x <= end && xs.last().is_none_or(|&l| x > l) {
            xs.push(x);
        }
    }
    if xs.last().is_none_or(|&l| end > l) {
        xs.push(end);
    }
    // One sweep: each window's ends advance through the segments, and the samples strictly
    // inside it are a sliding window whose minimum a monotone deque keeps (each sample enters
    // and leaves it once): O(N) after the merge.
    let mut inside = MinDeque::default();
    let (mut k0, mut k1) = (0usize, 0usize);
    let (mut enter, mut best) = (0usize, f64::NEG_INFINITY);
    let advance = |k: &mut usize, x: f64| {
        while *k + 2 < n && t[*k + 1] <= x {
            *k += 1;
        }
    };
    for w in xs.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        // On (x0, x1) both ends stay in one segment each and the samples inside do not change;
        // at x0 the window's minimum is that of its ends and of those same samples (the one
        // sample the open window at x0 lacks, at x0 + D, is its end).
        let mid = 0.5 * (x0 + x1);
        while enter < n && t[enter] < mid + duration {
            inside.push(enter, a[enter]);
            enter += 1;
        }
        inside.pop_through(|k| t[k] <= mid);
        let inner = inside.min();
        advance(&mut k0, x0);
        advance(&mut k1, x0 + duration);
        best = best.max(
            value_at(t, a, k0, x0)
                .min(value_at(t, a, k1, x0 + duration))
                .min(inner),
        );
        // A window starting in (x0, x1) has its minimum at most max(a) over that segment:
        // nothing there can beat the best so far.
        let (m0, m1) = (k0, k1);
        if a[m0].max(a[(m0 + 1).min(n - 1)]) <= best || x1 <= x0 {
            continue;
        }
        let mut k0m = m0;
        let mut k1m = m1;
        advance(&mut k0m, mid);
        advance(&mut k1m, mid + duration);
        let s0 = (a[k0m + 1] - a[k0m]) / (t[k0m + 1] - t[k0m]);
        let s1 = (a[k1m + 1] - a[k1m]) / (t[k1m + 1] - t[k1m]);
        let l0 = |x: f64| a[k0m] + s0 * (x - t[k0m]);
        let l1 = |x: f64| a[k1m] + s1 * (x + duration - t[k1m]);
        // The crossings of a(x), a(x + D) and the inside minimum are the other candidates.
        let mut cands = [f64::NAN; 3];
        if s0 != s1 {
            // l0(x) = l1(x)
            cands[0] = (a[k1m] + s1 * (duration - t[k1m]) - a[k0m] + s0 * t[k0m]) / (s0 - s1);
        }
        if inner.is_finite() {
            if s0 != 0.0 {
                cands[1] = t[k0m] + (inner - a[k0m]) / s0;
            }
            if s1 != 0.0 {
                cands[2] = t[k1m] - duration + (inner - a[k1m]) / s1;
            }
        }
        for x in cands {
            if x > x0 && x < x1 {
                best = best.max(l0(x).min(l1(x)).min(inner));
            }
        }
    }
    // The last start: its window ends at the record's end.
    let x = end;
    while enter < n && t[enter] < x + duration {
        inside.push(enter, a[enter]);
        enter += 1;
    }
    inside.pop_through(|k| t[k] <= x);
    advance(&mut k0, x);
    advance(&mut k1, x + duration);
    best = best.max(
        value_at(t, a, k0, x)
            .min(value_at(t, a, k1, x + duration))
            .min(inside.min()),
    );
    Ok(Some(best))
}

/// A sliding minimum: indices with increasing values, pushed at the back, dropped at the front.
#[derive(Default)]
struct MinDeque {
    items: std::collections::VecDeque<(usize, f64)>,
}

impl MinDeque {
    fn push(&mut self, k: usize, v: f64) {
        while self.items.back().is_some_and(|&(_, b)| b >= v) {
            self.items.pop_back();
        }
        self.items.push_back((k, v));
    }

    /// Drops the front entries whose index satisfies `gone` (the indices leave in order).
    fn pop_through(&mut self, gone: impl Fn(usize) -> bool) {
        while self.items.front().is_some_and(|&(k, _)| gone(k)) {
            self.items.pop_front();
        }
    }

    /// The minimum (`+∞` when empty).
    fn min(&self) -> f64 {
        self.items.front().map_or(f64::INFINITY, |&(_, v)| v)
    }
}
