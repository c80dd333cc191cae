//! The 3 ms clips in linear time against the searches they replaced, kept here as oracles: the
//! continuous clip's sweep against the scan of every window's samples (O(N·W)), the cumulative
//! clip's bracket narrowing against the bisection over the sorted sample values (O(N log N)):
//! equal values on thousands of random, noisy, plateau, multi-pulse and irregularly sampled
//! records at several rates; and the sweep against a brute force over window starts on a fine
//! grid, which shares none of the candidate analysis.

use gyrofree_metrics::clip::{CLIP_DURATION, clip_continuous, clip_cumulative};

/// a at time `x` (linear between samples; `k` is the segment with `t[k] ≤ x ≤ t[k+1]`).
fn value_at(t: &[f64], a: &[f64], k: usize, x: f64) -> f64 {
    if k + 1 >= t.len() {
        return a[t.len() - 1];
    }
    let f = ((x - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
    a[k] + f * (a[k + 1] - a[k])
}

/// The segment holding `x` (`t[k] ≤ x ≤ t[k+1]`), for `x` inside the record.
fn segment(t: &[f64], x: f64) -> usize {
    t.partition_point(|&ti| ti <= x)
        .saturating_sub(1)
        .min(t.len().saturating_sub(2))
}

/// The minimum of a over `[x, x + d]`.
fn window_min(t: &[f64], a: &[f64], x: f64, d: f64) -> f64 {
    let (k0, k1) = (segment(t, x), segment(t, x + d));
    let mut m = value_at(t, a, k0, x).min(value_at(t, a, k1, x + d));
    for k in k0 + 1..=k1 {
        if t[k] > x && t[k] < x + d {
            m = m.min(a[k]);
        }
    }
    m
}

/// The continuous clip as the sample-by-sample scan computed it before the sweep: every
/// breakpoint's window scanned whole (O(N·W)).
fn oracle(t: &[f64], a: &[f64], duration: f64) -> Option<f64> {
    let n = t.len();
    if n < 2 || t[n - 1] - t[0] < duration {
        return None;
    }
    let (start, end) = (t[0], t[n - 1] - duration);
    // Breakpoints of t₁: samples and samples − D, inside [start, end].
    let mut xs: Vec<f64> = t
        .iter()
        .flat_map(|&tk| [tk, tk - duration])
        .filter(|&x| x >= start && x <= end)
        .chain([start, end])
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut best = f64::NEG_INFINITY;
    for w in xs.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        // A window starting in [x0, x1] has its minimum at most a(t₁) ≤ the larger end of that
        // segment: nothing here can beat the best so far.
        let k = segment(t, x0);
        if a[k].max(a[(k + 1).min(n - 1)]) <= best {
            continue;
        }
        best = best.max(window_min(t, a, x0, duration));
        if x1 <= x0 {
            continue;
        }
        // On (x0, x1) both ends stay in one segment each and the inside samples do not change:
        // the crossings of a(x), a(x + D) and the inside minimum are the other candidates.
        let mid = 0.5 * (x0 + x1);
        let (k0, k1) = (segment(t, mid), segment(t, mid + duration));
        let s0 = (a[k0 + 1] - a[k0]) / (t[k0 + 1] - t[k0]);
        let s1 = (a[k1 + 1] - a[k1]) / (t[k1 + 1] - t[k1]);
        let l0 = |x: f64| a[k0] + s0 * (x - t[k0]);
        let l1 = |x: f64| a[k1] + s1 * (x + duration - t[k1]);
        let inside = (k0 + 1..=k1)
            .filter(|&k| t[k] > mid && t[k] < mid + duration)
            .map(|k| a[k])
            .fold(f64::INFINITY, f64::min);
        let mut cands = Vec::with_capacity(3);
        if s0 != s1 {
            // l0(x) = l1(x)
            cands.push((a[k1] + s1 * (duration - t[k1]) - a[k0] + s0 * t[k0]) / (s0 - s1));
        }
        if inside.is_finite() {
            if s0 != 0.0 {
                cands.push(t[k0] + (inside - a[k0]) / s0);
            }
            if s1 != 0.0 {
                cands.push(t[k1] - duration + (inside - a[k1]) / s1);
            }
        }
        for x in cands {
            if x > x0 && x < x1 {
                best = best.max(l0(x).min(l1(x)).min(inside));
            }
        }
    }
    best = best.max(window_min(t, a, end, duration));
    Some(best)
}

/// xorshift64*: uniform in [0, 1).
fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Record `seed` of the random set: 20–420 samples at 1, 3.3, 10 or 20 kHz (every fifth
/// irregularly sampled), one to three pulses, with noise, rounded to plateaus, with spikes or
/// clean.
fn record(seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut u = rng(seed + 1);
    let rate = [1_000.0, 10_000.0, 20_000.0, 3_300.0][(seed % 4) as usize];
    let n = 20 + (u() * 400.0) as usize;
    let irregular = seed.is_multiple_of(5);
    let mut t = Vec::with_capacity(n);
    let mut x = 0.0;
    for _ in 0..n {
        t.push(x);
        x += if irregular {
            (0.2 + 1.6 * u()) / rate
        } else {
            1.0 / rate
        };
    }
    let kind = seed % 4;
    let pulses: Vec<(f64, f64, f64)> = (0..1 + (u() * 3.0) as usize)
        .map(|_| (u() * x, 0.001 + 0.01 * u(), 20.0 + 150.0 * u()))
        .collect();
    let a: Vec<f64> = t
        .iter()
        .map(|&ti| {
            let mut v: f64 = pulses
                .iter()
                .map(|&(c, w, p)| {
                    let z = (ti - c) / w;
                    if z.abs() < 1.0 {
                        p * (1.0 - z * z)
                    } else {
                        0.0
                    }
                })
                .sum();
            match kind {
                0 => v += 5.0 * u(),                           // noise
                1 => v = (v / 10.0).round() * 10.0,            // plateaus
                2 => v += if u() < 0.02 { 60.0 } else { 0.0 }, // spikes
                _ => {}
            }
            v
        })
        .collect();
    (t, a)
}

#[test]
fn the_sweep_equals_the_scan_on_random_records() {
    let mut compared = 0;
    for seed in 0..3000u64 {
        let (t, a) = record(seed);
        let (Some(sweep), Some(scan)) = (
            clip_continuous(&t, &a, CLIP_DURATION).unwrap(),
            oracle(&t, &a, CLIP_DURATION),
        ) else {
            assert!(clip_continuous(&t, &a, CLIP_DURATION).unwrap().is_none());
            assert!(oracle(&t, &a, CLIP_DURATION).is_none());
            continue;
        };
        assert!(
            (sweep - scan).abs() <= 1e-12 * scan.abs().max(1.0),
            "seed {seed}: sweep {sweep} vs scan {scan}"
        );
        compared += 1;
    }
    assert!(compared > 2500, "{compared}");
}

/// `|{t : a(t) ≥ level}|` for a linear between samples.
fn measure_above(t: &[f64], a: &[f64], level: f64) -> f64 {
    (0..t.len() - 1)
        .map(|k| {
            let (a0, a1, h) = (a[k], a[k + 1], t[k + 1] - t[k]);
            if a0 >= level && a1 >= level {
                h
            } else if a0 < level && a1 < level {
                0.0
            } else if a0 >= level {
                (a0 - level) / (a0 - a1) * h
            } else {
                (a1 - level) / (a1 - a0) * h
            }
        })
        .sum()
}

/// The cumulative clip as it was found before: bisection over the sorted distinct sample values
/// for the bracket where m crosses D, every step a whole pass (O(N log N)).
fn cumulative_oracle(t: &[f64], a: &[f64], duration: f64) -> Option<f64> {
    if t.len() < 2 || t[t.len() - 1] - t[0] < duration {
        return None;
    }
    let mut levels = a.to_vec();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let (mut lo, mut hi) = (0usize, levels.len() - 1);
    if measure_above(t, a, levels[hi]) >= duration {
        return Some(levels[hi]);
    }
    while hi - lo > 1 {
        let mid = usize::midpoint(lo, hi);
        if measure_above(t, a, levels[mid]) >= duration {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (l0, l1) = (levels[lo], levels[hi]);
    let (m0, m1) = (measure_above(t, a, l0), measure_above(t, a, l1));
    Some(if m0 > m1 {
        l0 + (l1 - l0) * (m0 - duration) / (m0 - m1)
    } else {
        l0
    })
}

#[test]
fn the_cumulative_narrowing_equals_the_sorted_bisection_on_random_records() {
    let mut compared = 0;
    let mut identical = 0;
    for seed in 0..3000u64 {
        let (t, a) = record(seed);
        // Also negative levels: a signed channel, not only a resultant.
        let signed: Vec<f64> = a.iter().map(|v| v - 30.0).collect();
        for a in [a, signed] {
            let (Some(fast), Some(slow)) = (
                clip_cumulative(&t, &a, CLIP_DURATION).unwrap(),
                cumulative_oracle(&t, &a, CLIP_DURATION),
            ) else {
                assert!(clip_cumulative(&t, &a, CLIP_DURATION).unwrap().is_none());
                assert!(cumulative_oracle(&t, &a, CLIP_DURATION).is_none());
                continue;
            };
            assert!(
                (fast - slow).abs() <= 1e-12 * slow.abs().max(1.0),
                "seed {seed}: {fast} vs {slow}"
            );
            compared += 1;
            identical += usize::from(fast.to_bits() == slow.to_bits());
        }
    }
    assert!(compared > 5000, "{compared}");
    // The same bracket, so the same interpolation: bit for bit but where rounding put m(L)
    // on the other side of D.
    assert!(
        identical * 100 >= compared * 99,
        "{identical} of {compared}"
    );
}

/// An oracle that shares nothing with the sweep's candidate analysis: the minimum of a over
/// `[x, x + D]` at window starts on a grid 1/64 of the shortest sample interval apart (and at
/// every sample and sample − D), its largest value a lower bound of the clip, and that plus the
/// largest slope times the grid step an upper one. The sweep lies between on 400 random records.
#[test]
fn the_sweep_lies_within_a_brute_force_over_window_starts() {
    for seed in 0..400 {
        let (t, a) = record(seed);
        let n = t.len();
        let Some(clip) = clip_continuous(&t, &a, CLIP_DURATION).unwrap() else {
            continue;
        };
        let (start, end) = (t[0], t[n - 1] - CLIP_DURATION);
        let dt_min = t
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let h = dt_min / 64.0;
        let slope = t
            .windows(2)
            .zip(a.windows(2))
            .map(|(tw, aw)| ((aw[1] - aw[0]) / (tw[1] - tw[0])).abs())
            .fold(0.0, f64::max);
        let steps = ((end - start) / h).ceil() as usize;
        let mut lower = f64::NEG_INFINITY;
        let starts = (0..=steps)
            .map(|i| (start + i as f64 * h).min(end))
            .chain(t.iter().flat_map(|&tk| [tk, tk - CLIP_DURATION]))
            .filter(|&x| x >= start && x <= end);
        for x in starts {
            lower = lower.max(window_min(&t, &a, x, CLIP_DURATION));
        }
        let scale = a.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        assert!(
            clip >= lower - 1e-9 * scale && clip <= lower + slope * h + 1e-9 * scale,
            "record {seed}: sweep {clip}, brute force in [{lower}, {}]",
            lower + slope * h
        );
    }
}
