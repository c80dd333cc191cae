//! Saturated accelerometer channels (THEORY §4d): found, left out of their samples' solve, and
//! reported.
//!
//! A channel is saturated at a sample when its raw reading is at or beyond the sensor's declared
//! `range`, or — undeclared — when it sits on a rail: a value at the channel's extreme (its
//! largest or its smallest) that the readings came to and left, held there for consecutive
//! samples, and that they pile up on. Continuous readings never repeat a value but on a rail:
//! two consecutive samples at the extreme, or three anywhere, more than at the next value
//! inward, are one (a channel constant over the whole record is no rail: whether it is dead is
//! for the consistency test and the identification of faults).
//! Quantised readings (on the grid the noise model found) repeat every value, the peak's
//! neighbours as much as the peak — a repeat alone is no evidence: there the rail needs
//! [`RAIL_RUN`] consecutive samples and more than [`PILE_UP`] times as many samples as the next
//! value inward. A signal that reaches its peak passes through the values next to it as often
//! as through the peak; a clipped sensor stays on the rail while the signal would have gone
//! beyond it. A run from the record's first sample is not a rail when most channels hold their
//! first value there too (a body at rest, read exactly).
//! Every sample at the rail value is then taken as saturated, runs of one included.
//! A record filtered after the sensors clipped (its noise shows a low-pass filter) holds no
//! value twice: the filter rounds the rail off. But the rail had no noise, and a filter makes
//! none: where the rail lasted longer than the filter's reach, the readings are flat — their
//! fourth differences below [`FLAT_LEVEL`] of the noise's for [`FLAT_RUN`] samples and more,
//! which filtered noise never is — at the channel's extreme (within [`FLAT_EDGE`] of its
//! range: the filter rings past the rail). Those samples, and the filter's reach on either
//! side, are saturated.
//!
//! At a sample with saturated channels the array's pseudo-inverse would spread the clipped values
//! over P and q. Instead, given ω, the field there has six unknowns, α and q:
//! `m_k − n_k·(hat(ω)² X_k) = (X_k × n_k)·α + n_k·q`, solved by least squares over the unclipped
//! channels (a four-triad array rides through up to six clipped channels at once; with fewer
//! than six independent channels left, the directions of α they leave open are interpolated from
//! the neighbouring samples). ω comes from the fused estimator in rounds: first on α and sym P
//! bridged linearly across each clipped interval, then, until ω at the clipped samples changes by
//! less than 10⁻⁴ of its peak there (at most [`MAX_ROUNDS`]), on α from the six-unknown solve
//! and sym P set to `hat(ω)² + S₀` there (neutral for the fit and the smoother); the final ω
//! gives the final α and specific force there.

use super::shared::recorder;
use crate::Error;
use gyrofree_array::Channel;
use gyrofree_omega::fused::{FusedOptions, FusedWorkspace, RateInput};
use gyrofree_so3::{Mat3, Sym3, Vec3, hat, hat_squared};

/// The saturated readings of a record: per sample with any, its index and the channels.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Clipped {
    /// `(sample, channels saturated there)`, by sample.
    pub(super) samples: Vec<(usize, Vec<usize>)>,
    /// Per channel, whether its saturation was declared (`range`) or found (repeated extreme).
    pub(super) declared: Vec<bool>,
}

/// The saturated readings of `values` (sample-major, calibrated, m/s²) for `channels`; `None`
/// when there are none. One pass for the extremes, how many samples sit on each and the
/// declared ranges; the runs and the next values inward only on channels whose extreme is held
/// by two samples or more (a rail needs that: continuous readings seldom do).
pub(super) fn detect(
    values: &[f64],
    channels: &[Channel],
    (steps, smoothed): (&[f64], Option<&Smoothed<'_>>),
    scratch: &mut Vec<Extremes>,
) -> Option<Clipped> {
    let k = channels.len();
    let n = values.len().checked_div(k).unwrap_or(0);
    if n == 0 {
        return None;
    }
    // Per channel, what marks a saturated reading (nothing is allocated for a record without
    // saturation beyond the per-channel figures).
    scratch.clear();
    scratch.resize(k, Extremes::default());
    let e = scratch;
    // One pass over the rows (row-major, as the readings lie): each channel's extremes and
    // the samples on them, and whether a declared range was reached.
    let ranges = channels.iter().any(|c| c.range.is_some());
    for (s, row) in values.chunks_exact(k).enumerate() {
        for (&v, x) in row.iter().zip(e.iter_mut()) {
            x.push(v, s);
        }
        if ranges {
            for ((&v, ch), x) in row.iter().zip(channels).zip(e.iter_mut()) {
                x.reached |= ch.clipped(v);
            }
        }
    }
    // The runs on the extremes and the next values inward, where an extreme is held twice.
    for (c, x) in e.iter_mut().enumerate() {
        if !x.reached && x.hi != x.lo && x.held.iter().any(|&h| h >= 2) {
            for (s, &v) in values.iter().skip(c).step_by(k).enumerate() {
                x.top.push(v, s, |a, b| a > b);
                x.bottom.push(v, s, |a, b| a < b);
            }
        }
    }
    // A record read exactly from a body at rest: most channels (three in four) repeat their
    // first value — a value held from the first sample is then the rest, not a rail.
    let rest = 4 * e.iter().filter(|x| x.lead >= 2).count() >= 3 * k;
    let mut rules: Vec<(usize, Rule)> = Vec::new();
    for (c, x) in e.iter().enumerate() {
        if x.reached {
            rules.push((c, Rule::Range));
            continue;
        }
        if x.hi == x.lo {
            continue;
        }
        let quantised = steps.get(c).is_some_and(|&q| q > 0.0);
        for side in [&x.top, &x.bottom] {
            if side.is_rail(quantised, !rest) {
                rules.push((c, Rule::Extreme(side.value)));
            }
        }
        if let Some(sm) = smoothed.filter(|_| !quantised) {
            let at = |s: usize| values[s * k + c];
            let level = |v: &[f64]| FLAT_LEVEL * v.get(c).copied().unwrap_or(0.0);
            for (a, b) in flat_rails(at, n, (level(sm.sd4), level(sm.sd)), (x.hi, x.lo), rest) {
                let interval = (a.saturating_sub(sm.reach), (b + sm.reach).min(n));
                rules.push((c, Rule::Interval(interval.0, interval.1)));
            }
        }
    }
    if rules.is_empty() {
        return None;
    }
    let mut declared = vec![false; k];
    let mut samples: Vec<(usize, Vec<usize>)> = Vec::new();
    for s in 0..n {
        let mut chs = Vec::new();
        for &(c, rule) in &rules {
            let v = values[s * k + c];
            let hit = match rule {
                Rule::Range => channels[c].clipped(v),
                Rule::Extreme(x) => v.to_bits() == x.to_bits(),
                Rule::Interval(a, b) => (a..b).contains(&s),
            };
            if hit && !chs.contains(&c) {
                chs.push(c);
                declared[c] = matches!(rule, Rule::Range);
            }
        }
        if !chs.is_empty() {
            chs.sort_unstable();
            samples.push((s, chs));
        }
    }
    Some(Clipped { samples, declared })
}

/// A filtered record's noise, which tells a rail the filter rounded off: per channel the
/// standard deviation of its noise's fourth difference at lag 1, and the filter's reach (the
/// samples on either side a clipped sample spreads to).
#[derive(Debug, Clone, Copy)]
pub(super) struct Smoothed<'a> {
    /// Per channel, the sd of its noise's fourth difference and of its filtered noise.
    pub(super) sd4: &'a [f64],
    pub(super) sd: &'a [f64],
    pub(super) reach: usize,
}

/// Fewest consecutive flat fourth differences on a rail a filter rounded off.
pub(crate) const FLAT_RUN: usize = 8;

/// A fourth difference is flat below this share of the noise's standard deviation.
pub(crate) const FLAT_LEVEL: f64 = 0.03;

/// A flat run is a rail when its mean lies within this share of the channel's range from an
/// extreme (a filter's ringing overshoots the rail by a few per cent).
pub(crate) const FLAT_EDGE: f64 = 0.1;

/// A channel whose fourth differences outside its flat runs are flat on more than this share
/// of the samples shows no noise to be flat against (an exact record, a smooth one whose level
/// is its own curvature): it has no flat rail. Filtered noise is flat on about 1 % of them.
pub(crate) const NOISELESS_SHARE: f64 = 0.05;

/// The flat runs of the channel `x` (`n` samples, extremes `hi` and `lo`) at an extreme: the
/// samples `[a, b)` whose fourth differences stay below `level` for [`FLAT_RUN`] samples and more
/// and whose middle half's values lie within `spread` (a smooth peak curves there; a rail does
/// not), a run from the first sample of a body at rest (`rest`) being its rest, not a rail; none
/// where the channel shows no noise elsewhere ([`NOISELESS_SHARE`]).
fn flat_rails(
    x: impl Fn(usize) -> f64,
    n: usize,
    (level, spread): (f64, f64),
    (hi, lo): (f64, f64),
    rest: bool,
) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    if n < FLAT_RUN + 4 || level <= 0.0 {
        return out;
    }
    let d4 = |s: usize| x(s - 2) - 4.0 * x(s - 1) + 6.0 * x(s) - 4.0 * x(s + 1) + x(s + 2);
    let edge = FLAT_EDGE * (hi - lo);
    let mut start = None;
    // Flat differences in short runs, and differences outside the long ones.
    let (mut stray, mut outside) = (0usize, 0usize);
    // Differences at 2 ..= n − 3; one more step closes the last run.
    for s in 2..n - 1 {
        let flat = s < n - 2 && d4(s).abs() < level;
        match (flat, start) {
            (true, None) => start = Some(s),
            (false, Some(a)) => {
                start = None;
                if s - a < FLAT_RUN {
                    stray += s - a;
                    outside += s - a + 1;
                    continue;
                }
                outside += 1;
                // The samples the run's differences read.
                let (a, b) = (a - 2, s + 2);
                let mean = (a..b).map(&x).sum::<f64>() / (b - a) as f64;
                let quarter = (b - a) / 4;
                let (top, bottom) = (a + quarter..b - quarter)
                    .map(&x)
                    .fold((f64::NEG_INFINITY, f64::INFINITY), |(t, u), v| {
                        (t.max(v), u.min(v))
                    });
                let level_run = top - bottom <= spread;
                if level_run && (mean >= hi - edge || mean <= lo + edge) && !(a == 0 && rest) {
                    out.push((a, b));
                }
            }
            (false, None) => outside += usize::from(s < n - 2),
            (true, Some(_)) => {}
        }
    }
    if stray as f64 > NOISELESS_SHARE * outside.max(1) as f64 {
        out.clear();
    }
    out
}

/// Fewest consecutive samples on a rail, for readings on a quantisation grid (continuous
/// readings never repeat a value but on a rail: two are enough there).
pub(crate) const RAIL_RUN: usize = 3;

/// A rail of quantised readings holds more than this many times the samples of the value next
/// to it.
pub(crate) const PILE_UP: f64 = 2.0;

/// One side of a channel's range over a record: its extreme value, how many samples sat on it,
/// the longest run on it that the readings came to and left (a run at the record's first or
/// last sample, a record starting at rest, does not count), and the next value inward with its
/// count.
#[derive(Debug, Clone, Copy)]
pub(super) struct Side {
    value: f64,
    count: usize,
    /// Length and first sample of the current run on `value`.
    run: usize,
    run_start: usize,
    longest: usize,
    /// The longest run, the record's ends included.
    longest_any: usize,
    /// The length of the run from the first sample, once it ended.
    first_run: usize,
    next: f64,
    next_count: usize,
}

impl Side {
    fn new(start: f64) -> Self {
        Self {
            value: start,
            count: 0,
            run: 0,
            run_start: 0,
            longest: 0,
            longest_any: 0,
            first_run: 0,
            next: start,
            next_count: 0,
        }
    }

    /// Sample `s`, `v`; `beyond(a, b)` when a lies beyond b on this side.
    #[inline]
    fn push(&mut self, v: f64, s: usize, beyond: impl Fn(f64, f64) -> bool) {
        // Almost every sample lies inside the next value inward: one comparison, and the
        // current run (if any) ends.
        if beyond(self.next, v) {
            if self.run > 0 {
                self.close_run();
            }
            return;
        }
        if v == self.value {
            self.count += 1;
            if self.run == 0 {
                self.run_start = s;
            }
            self.run += 1;
            self.longest_any = self.longest_any.max(self.run);
            return;
        }
        self.close_run();
        if beyond(v, self.value) {
            // A new extreme: the old one becomes the next value inward.
            (self.next, self.next_count) = (self.value, self.count);
            (self.value, self.count, self.run, self.run_start) = (v, 1, 1, s);
            (self.longest, self.longest_any, self.first_run) = (0, 1, 0);
        } else if v == self.next {
            self.next_count += 1;
        } else if beyond(v, self.next) {
            (self.next, self.next_count) = (v, 1);
        }
    }

    /// Ends the current run: it counts unless it began at the first sample.
    fn close_run(&mut self) {
        if self.run > 0 && self.run_start > 0 {
            self.longest = self.longest.max(self.run);
        } else if self.run > 0 {
            self.first_run = self.run;
        }
        self.run = 0;
    }

    /// Samples on the extreme in a run from the first sample.
    fn held_from_start(&self) -> usize {
        if self.run_start == 0 {
            self.run.max(self.first_run)
        } else {
            self.first_run
        }
    }

    /// The readings sit on this extreme as on a rail (`quantised`: they lie on a grid; `ends`:
    /// a run from the first sample or to the last counts — else it is a body at rest read
    /// exactly).
    fn is_rail(&self, quantised: bool, ends: bool) -> bool {
        let (longest, count) = if ends {
            (self.longest_any, self.count)
        } else {
            (self.longest, self.count - self.held_from_start())
        };
        if quantised {
            longest >= RAIL_RUN
                && count >= RAIL_RUN
                && count as f64 > PILE_UP * self.next_count as f64
        } else {
            (longest >= 2 || count >= 3) && count > self.next_count
        }
    }
}

/// One channel's sides over a record, and whether a declared range was reached (the reusable
/// scratch of [`detect`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Extremes {
    hi: f64,
    lo: f64,
    /// How many samples from the first repeat its value (within 10⁻⁹ of it: exact readings of
    /// a body at rest carry round-off).
    lead: usize,
    first: f64,
    /// Samples at `hi` and at `lo`.
    held: [usize; 2],
    /// The sides, followed only where an extreme is held twice ([`detect`]).
    top: Side,
    bottom: Side,
    reached: bool,
}

impl Default for Extremes {
    fn default() -> Self {
        Self {
            hi: f64::NEG_INFINITY,
            lo: f64::INFINITY,
            lead: 0,
            first: f64::NAN,
            held: [0; 2],
            top: Side::new(f64::NEG_INFINITY),
            bottom: Side::new(f64::INFINITY),
            reached: false,
        }
    }
}

impl Extremes {
    /// Sample `s` of the channel, `v`.
    #[inline]
    fn push(&mut self, v: f64, s: usize) {
        if s == 0 {
            self.first = v;
        }
        if self.lead == s && (v - self.first).abs() <= 1e-9 * self.first.abs().max(1.0) {
            self.lead += 1;
        }
        if v > self.hi {
            (self.hi, self.held[0]) = (v, 1);
        } else if v == self.hi {
            self.held[0] += 1;
        }
        if v < self.lo {
            (self.lo, self.held[1]) = (v, 1);
        } else if v == self.lo {
            self.held[1] += 1;
        }
    }
}

/// What marks a channel's saturated readings.
#[derive(Debug, Clone, Copy)]
enum Rule {
    /// The declared range ([`Channel::clipped`](gyrofree_array::Channel::clipped)).
    Range,
    /// The repeated extreme value (bitwise).
    Extreme(f64),
    /// The samples `[a, b)`: a rail a filter rounded off.
    Interval(usize, usize),
}

/// The six-unknown solve of one sample: α and q from the readings `m` of the channels not in
/// `clipped`, given ω. With a `prior` α, the directions of α the unclipped channels leave open
/// (fewer than six independent ones) take the prior's value: the least-squares cost gets
/// `μ ‖α − prior‖²` with `μ` 10⁻⁶ of the data's mean curvature, which changes nothing the data
/// determine. `None` when the channels do not determine α and q and no prior is given.
pub(super) fn solve_given_omega(
    channels: &[Channel],
    m: &[f64],
    clipped: &[usize],
    w: &Vec3,
    prior: Option<&Vec3>,
) -> Option<(Vec3, Vec3)> {
    let w2 = hat_squared(w);
    let mut ata = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    let mut atb = nalgebra::SVector::<f64, 6>::zeros();
    for (c, ch) in channels.iter().enumerate() {
        if clipped.contains(&c) {
            continue;
        }
        let x = ch.position;
        let nk = ch.direction;
        let a = x.cross(&nk);
        let row =
            nalgebra::SVector::<f64, 6>::from_column_slice(&[a.x, a.y, a.z, nk.x, nk.y, nk.z]);
        let b = m[c] - nk.dot(&(w2 * x));
        ata += row * row.transpose();
        atb += row * b;
    }
    let sv = ata.singular_values();
    let determined = sv.min() > 1e-10 * sv.max().max(f64::MIN_POSITIVE);
    match (determined, prior) {
        (true, _) => {}
        (false, None) => return None,
        (false, Some(p)) => {
            let mu = 1e-6 * ata.trace() / 6.0;
            let mu = if mu > 0.0 { mu } else { 1.0 };
            for a in 0..3 {
                ata[(a, a)] += mu;
                atb[a] += mu * p[a];
            }
            // q keeps a tiny weight too, so a sample with almost nothing left stays solvable.
            for a in 3..6 {
                ata[(a, a)] += 1e-12 * mu;
            }
        }
    }
    let sol = ata.cholesky()?.solve(&atb);
    Some((
        Vec3::new(sol[0], sol[1], sol[2]),
        Vec3::new(sol[3], sol[4], sol[5]),
    ))
}

/// The weights of linear interpolation at sample `s` between the samples `before` and `after`
/// it (held at the nearer one when only one exists; `None` without either).
fn between(
    s: usize,
    before: Option<usize>,
    after: Option<usize>,
) -> Option<((usize, f64), (usize, f64))> {
    match (before, after) {
        (Some(p), Some(q)) => {
            let f = (s - p) as f64 / (q - p) as f64;
            Some(((p, 1.0 - f), (q, f)))
        }
        (Some(p), None) => Some(((p, 1.0), (p, 0.0))),
        (None, Some(q)) => Some(((q, 1.0), (q, 0.0))),
        (None, None) => None,
    }
}

/// α and sym P bridged linearly across each run of clipped samples (held at the record's ends),
/// for the estimator's first round.
pub(super) fn bridge(clipped: &Clipped, alpha: &mut [Vec3], sym: &mut [Sym3]) {
    let n = alpha.len();
    let bad: Vec<usize> = clipped.samples.iter().map(|(s, _)| *s).collect();
    let mut i = 0;
    while i < bad.len() {
        let a = bad[i];
        let mut b = a;
        while i + 1 < bad.len() && bad[i + 1] == b + 1 {
            i += 1;
            b = bad[i];
        }
        let before = a.checked_sub(1);
        let after = (b + 1 < n).then_some(b + 1);
        for s in a..=b {
            let Some((wa, wb)) = between(s, before, after) else {
                continue;
            };
            alpha[s] = alpha[wa.0] * wa.1 + alpha[wb.0] * wb.1;
            sym[s] = sym[wa.0] * wa.1 + sym[wb.0] * wb.1;
        }
        i += 1;
    }
}

/// The six-unknown solve at every clipped sample given `omega`: α there into `alpha`, sym P into
/// `sym` as `hat(ω)² + S₀` (neutral for the estimator), the specific force at `reference` into
/// `acc`, α less `alpha_bias`. Samples whose unclipped channels leave directions of α open take
/// them from α interpolated linearly in time between the nearest determined samples. Returns the
/// number of such samples.
#[allow(clippy::too_many_arguments)]
pub(super) fn resolve(
    clipped: &Clipped,
    channels: &[Channel],
    rows: &[f64],
    omega: &[Vec3],
    s0: &Sym3,
    reference: &Vec3,
    alpha_bias: Vec3,
    alpha: &mut [Vec3],
    sym: Option<&mut [Sym3]>,
    acc: &mut [Vec3],
) -> usize {
    let k = channels.len();
    let mut sym = sym;
    let mut set = |s: usize, a: Vec3, q: Vec3, alpha: &mut [Vec3]| {
        let w = omega[s];
        alpha[s] = a - alpha_bias;
        if let Some(sym) = sym.as_deref_mut() {
            sym[s] = Sym3::hat_squared(&w) + *s0;
        }
        let p: Mat3 = hat(&a) + hat_squared(&w);
        acc[s] = p * reference + q;
    };
    // First the samples the unclipped channels determine.
    let mut open = Vec::new();
    let mut known = vec![true; alpha.len()];
    for (j, (s, chs)) in clipped.samples.iter().enumerate() {
        let m = &rows[j * k..(j + 1) * k];
        match solve_given_omega(channels, m, chs, &omega[*s], None) {
            Some((a, q)) => set(*s, a + alpha_bias, q, alpha),
            None => {
                open.push(j);
                known[*s] = false;
            }
        }
    }
    // Then the others, with the open directions from α interpolated between determined samples.
    let n = alpha.len();
    for &j in &open {
        let (s, chs) = &clipped.samples[j];
        let before = (0..*s).rev().find(|&i| known[i]);
        let after = (*s + 1..n).find(|&i| known[i]);
        let raw = |i: usize| alpha[i] + alpha_bias;
        let prior = between(*s, before, after)
            .map_or(raw(*s), |(wa, wb)| raw(wa.0) * wa.1 + raw(wb.0) * wb.1);
        let m = &rows[j * k..(j + 1) * k];
        if let Some((a, q)) = solve_given_omega(channels, m, chs, &omega[*s], Some(&prior)) {
            set(*s, a, q, alpha);
        }
    }
    open.len()
}

/// The saturation warning: the channels, the interval, the samples and the most channels at
/// once, and what was done.
pub(super) fn warning(
    clipped: &Clipped,
    channels: &[Channel],
    t: &[f64],
    where_first: &str,
    left_out: bool,
    undetermined: usize,
) -> String {
    let mut names: Vec<usize> = clipped
        .samples
        .iter()
        .flat_map(|(_, c)| c.iter().copied())
        .collect();
    names.sort_unstable();
    names.dedup();
    let list: Vec<String> = names
        .iter()
        .map(|&c| {
            format!(
                "{} ({})",
                channels[c].column,
                if clipped.declared[c] {
                    "at its range"
                } else {
                    "on a rail"
                }
            )
        })
        .collect();
    let first = clipped.samples.first().map_or(0, |x| x.0);
    let last = clipped.samples.last().map_or(0, |x| x.0);
    let most = clipped.samples.iter().map(|x| x.1.len()).max().unwrap_or(0);
    let done = if !left_out {
        "they were used as read (only the fused method on an array that determines all of sym P leaves them out)".to_owned()
    } else if undetermined == 0 {
        "left out of those samples' solve (α and the specific force there from the other channels given ω)".to_owned()
    } else {
        format!(
            "left out of those samples' solve; at {undetermined} samples fewer than six independent channels were left, and the directions of α they leave open are interpolated from the neighbouring samples"
        )
    };
    format!(
        "accelerometer channels saturate: {} — {} samples between t = {} s and t = {} s ({where_first}), up to {most} channel{} at once: {done}",
        list.join(", "),
        clipped.samples.len(),
        t[first],
        t[last],
        if most == 1 { "" } else { "s" },
    )
}

/// Most rounds of the estimator on the clipped samples' solve.
pub(super) const MAX_ROUNDS: usize = 8;

/// The rounds diverge when ω at the clipped samples grows past this many times the largest
/// |ω| of the samples with no clipped channel (a fast spin clipped over most of its turns feeds
/// the centripetal terms of a wrong ω back into α): the last round that did not is kept.
pub(super) const DIVERGED: f64 = 4.0;

/// What the refit of a record's clipped samples reads: its times, the fused options and rate
/// rows, the accelerometer channels, their readings at the clipped samples (`rows`, one row
/// each) and the reference point.
pub(super) struct Refit<'a> {
    pub(super) t: &'a [f64],
    pub(super) fopts: &'a FusedOptions,
    pub(super) rates: Option<RateInput<'a>>,
    pub(super) channels: &'a [Channel],
    pub(super) rows: &'a [f64],
    pub(super) reference_point: &'a Vec3,
}

/// The clipped samples solved again: round 1, ω from α and sym P bridged across the clipped
/// intervals ([`bridge`]); then rounds of α and the specific force there from the unclipped
/// channels given that ω (sym P neutral, [`resolve`]) and ω again from them, until ω there
/// settles (at most [`MAX_ROUNDS`]). Returns how many samples the unclipped channels left
/// undetermined.
pub(super) fn refit(
    clipped: &Clipped,
    r: &Refit<'_>,
    fused: &mut FusedWorkspace,
    sym_p: &mut [Sym3],
    alpha: &mut [Vec3],
    acc: &mut [Vec3],
) -> Result<usize, Error> {
    bridge(clipped, alpha, sym_p);
    let (mut w1, mut a1, mut q1) = (Vec::new(), Vec::new(), Vec::new());
    let mut undetermined = 0;
    // The clipped samples' α, sym P and specific force that last gave an ω in bounds with the
    // count of samples left undetermined there, and those bounds (from the first round's ω).
    let at = |alpha: &[Vec3], sym_p: &[Sym3], acc: &[Vec3]| -> Vec<(Vec3, Sym3, Vec3)> {
        clipped
            .samples
            .iter()
            .map(|(s, _)| (alpha[*s], sym_p[*s], acc[*s]))
            .collect()
    };
    let mut kept = (at(alpha, sym_p, acc), undetermined);
    let mut bound = f64::INFINITY;
    let mut previous: Option<Vec<Vec3>> = None;
    for round in 0..MAX_ROUNDS {
        a1.clear();
        a1.extend_from_slice(alpha);
        let rec = recorder(r.t, r.fopts, fused, r.rates, Some((&*sym_p, &*alpha)))?;
        let fit1 = rec.solve(&mut a1, &mut w1, None, &mut q1, Some(&*acc), |_, _, _| {})?;
        let now = omega_at(clipped, &w1);
        let peak_clipped = now.iter().map(Vec3::norm).fold(0.0, f64::max);
        if round == 0 {
            let mut free = vec![true; w1.len()];
            clipped.samples.iter().for_each(|(s, _)| free[*s] = false);
            let peak = w1
                .iter()
                .zip(&free)
                .filter(|(_, f)| **f)
                .map(|(w, _)| w.norm())
                .fold(0.0, f64::max);
            bound = DIVERGED * peak.max(peak_clipped);
        } else if peak_clipped.is_nan() || peak_clipped > bound {
            for ((s, _), (a, p, f)) in clipped.samples.iter().zip(&kept.0) {
                (alpha[*s], sym_p[*s], acc[*s]) = (*a, *p, *f);
            }
            undetermined = kept.1;
            break;
        }
        // This state gave an ω in bounds.
        kept = (at(alpha, sym_p, acc), undetermined);
        undetermined = resolve(
            clipped,
            r.channels,
            r.rows,
            &w1,
            &Sym3::from_mat(&fit1.sym_offset),
            r.reference_point,
            Vec3::zeros(),
            alpha,
            Some(&mut *sym_p),
            acc,
        );
        if previous.is_some_and(|p| settled(&p, &now)) {
            break;
        }
        previous = Some(now);
    }
    Ok(undetermined)
}

/// ω at the clipped samples.
pub(super) fn omega_at(clipped: &Clipped, omega: &[Vec3]) -> Vec<Vec3> {
    clipped.samples.iter().map(|(s, _)| omega[*s]).collect()
}

/// `true` when ω at the clipped samples changed by less than 10⁻⁴ of its largest magnitude
/// there between two rounds.
pub(super) fn settled(before: &[Vec3], after: &[Vec3]) -> bool {
    let scale = after.iter().map(|w| w.norm()).fold(0.0, f64::max);
    before
        .iter()
        .zip(after)
        .all(|(a, b)| (a - b).norm() <= 1e-4 * scale.max(f64::MIN_POSITIVE))
}
