//! Channel noise that need not be white (THEORY §8d): its level per channel, the low-pass filter
//! that correlated it (recognised from the record), and how that filter's end
//! padding raises it near the record's ends.
//!
//! The level comes from squared second differences `x[s+L] − 2x[s] + x[s−L]` at lags
//! L = 1, 2, 4, …: for noise of autocorrelation R their expectation is `6R(0) − 8R(L) + 2R(2L)`,
//! which is 6σ² at every lag for white noise and, for noise a low-pass filter left correlated,
//! rises with L until the lag passes the correlation length, where it settles at `6R(0)`. A smooth
//! motion adds `O(L⁴)` and the medians ignore an impact's few samples. So the level is the
//! largest of lags 1, 2, 4 (as for white noise), and where lag 2 already shows correlation the
//! lags are followed upwards while they still grow: the plateau is the noise's own variance,
//! whatever the filter.
//!
//! The filter is then the J211 design whose noise gives the same ratio of lag 1 to the plateau
//! (a filter the record declares is undone before the chain: `Pipeline::run`). Near the ends a
//! filter padded by odd extension (the usual choice: `gyrofree filter`, most DAQ software) leaves
//! the raw, unfiltered noise at the first and last samples, decaying over the filter's length;
//! the variance there is computed from the filter's impulse response, as a factor over the
//! interior's ([`NoiseModel::factor`]).

use gyrofree_metrics::filter::{Padding, filter_class};
pub(crate) use gyrofree_stats::{MEDIAN_CHI2_1, median, median_of_squares};

pub(crate) mod yardstick;

/// The noise counts as correlated when lag 2 exceeds lag 1 by this factor (white noise: 1
/// within ≈ 5 % on 4000 samples; CFC 1000 at 20 kHz: 3.9).
const CORRELATED: f64 = 1.5;

/// The lags are followed upwards while each exceeds the previous by this factor.
const GROWS: f64 = 1.15;

/// At most this many evenly spaced samples per lag and channel (the channel budget,
/// [`gyrofree_stats::CHANNEL_NOISE_SAMPLES`]).
pub(crate) const NOISE_SAMPLES: usize = gyrofree_stats::CHANNEL_NOISE_SAMPLES;

/// Lags 1, 2, 4, …, 4096 samples at most.
const LAGS: usize = 13;

/// Class numbers searched, as fractions of the sampling rate: from CFC 10 at 20 kHz to the
/// highest the J211 design allows.
const CLASS_RANGE: (f64, f64) = (5e-4, 0.2);

/// The lowest filter class (Hz) a record's residual may show as its noise's: below the lowest
/// J211 class, CFC 60, with margin. A residual correlated over longer times is a misfit that
/// follows the motion.
const MIN_CLASS_HZ: f64 = 40.0;

/// A filter's end factor below `1 + END_TOLERANCE` is taken as 1 (the interior).
const END_TOLERANCE: f64 = 0.02;

/// The noise of one record's channels.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct NoiseModel {
    /// Per channel, the noise std in the record's interior (m/s², or the channel's unit): for
    /// correlated noise an upper estimate (the motion adds to the lags that reach the plateau).
    pub(crate) sigma: Vec<f64>,
    /// The channels' noise is correlated (filtered before us): the figures take their noise
    /// from the residuals no rigid motion explains ([`NoiseModel::refine`]).
    pub(crate) correlated: bool,
    /// The low-pass filter the model uses, as its class number over the sampling rate (`None`:
    /// white noise, or a filter not recognised).
    pub(crate) class_ratio: Option<f64>,
    /// Variance at sample `k` from either end over the interior's, for `k < head.len()`.
    pub(crate) head: Vec<f64>,
    /// Per channel, the std white noise would have (the largest of lags 1, 2, 4).
    white: Vec<f64>,
    /// The class `head` was computed for.
    head_for: Option<f64>,
    /// Scratch: the channel being examined, contiguous (reused from record to record).
    column: Vec<f64>,
    /// Per channel, the white noise level the consistency test is judged against (m/s²): the
    /// level before any low-pass filter (declared or recognised), never measured on what a
    /// rigid fit leaves, at least the quantisation noise `step/√12` and round-off.
    pub(crate) yardstick: Vec<f64>,
    /// Per channel, the quantisation step its readings sit on (0: none found).
    pub(crate) step: Vec<f64>,
    /// The filter the channels' noise shows when nothing is declared (class over the sampling
    /// rate; `None`: white, or declared).
    pub(crate) shown_class: Option<f64>,
    /// The yardstick was measured from the declared filter ([`NoiseModel::measure_declared`]):
    /// the next estimate keeps it.
    keep_yardstick: bool,
    /// The lowest declared class (over the sampling rate) of the record whose filter was undone
    /// before the chain, and how many samples at each end its undoing leaves unreliable (where
    /// the filter's padding left the raw noise: the filter's end factors' length).
    pub(crate) declared_guard: Option<(f64, usize)>,
}

impl NoiseModel {
    /// The noise variance at sample `k` of `n` over the interior's (≥ 1).
    #[must_use]
    pub(crate) fn factor(&self, k: usize, n: usize) -> f64 {
        let from_end = k.min(n.saturating_sub(1).saturating_sub(k));
        self.head.get(from_end).copied().unwrap_or(1.0)
    }

    /// Root mean square of the channels' std.
    pub(crate) fn rms(&self) -> f64 {
        (self.sigma.iter().map(|s| s * s).sum::<f64>() / self.sigma.len().max(1) as f64).sqrt()
    }

    /// Uses the filter at `class` (over the sampling rate), rounded to 1/48 of a decade so that
    /// records of one filter reuse its end factors.
    fn set_class(&mut self, class: Option<f64>) {
        let class = class.map(|c| {
            let c = c.clamp(CLASS_RANGE.0, CLASS_RANGE.1);
            10f64.powf((c.log10() * 48.0).round() / 48.0)
        });
        if class != self.head_for {
            self.head = class.map_or_else(Vec::new, end_factors);
            self.head_for = class;
        }
        self.class_ratio = class;
    }
}

/// Variances from squared second differences at lags 1, 2, 4, … of the series `x` (each:
/// median / (6 × median of χ²₁), at most [`NOISE_SAMPLES`] evenly spaced samples), as many lags
/// as the series allows (`8 L < n`, at most `lags` ≤ [`LAGS`]).
fn lag_profile(x: &(impl Series + ?Sized), lags: usize, d2: &mut Vec<f64>) -> Profile {
    let mut p = Profile::default();
    for i in 0..lags.min(LAGS) {
        if !lag_differences(x, 1 << i, d2) {
            break;
        }
        p.e[i] = median_of_squares(d2) / (6.0 * MEDIAN_CHI2_1);
        p.len = i + 1;
    }
    p
}

/// The squared second differences of the whole series at `lag` (at most [`NOISE_SAMPLES`]
/// evenly spaced) into `d2`; `false` when the series is too short for the lag (`n ≤ 8 L`).
fn lag_differences(x: &(impl Series + ?Sized), lag: usize, d2: &mut Vec<f64>) -> bool {
    let n = x.len();
    if n <= 8 * lag {
        return false;
    }
    let stride = (n - 2 * lag).div_ceil(NOISE_SAMPLES).max(1);
    second_differences(x, lag, lag..n - lag, stride, d2);
    true
}

/// `lag_profile(x, 3, d2).white()`, the largest of the lag-1, 2 and 4 variances, with a lag's
/// median selected only where it can raise the largest so far: a median is at most `M` when more
/// than half the values are (a count, several times cheaper than a selection). Lag 4 first: a
/// motion raises the longer lags most, so the shorter ones are mostly only counted.
fn white_level(x: &(impl Series + ?Sized), d2: &mut Vec<f64>) -> f64 {
    let mut largest = 0.0f64;
    for i in (0..3).rev() {
        if !lag_differences(x, 1 << i, d2) {
            continue;
        }
        let at_most = d2.iter().filter(|&&v| v <= largest).count();
        if at_most > d2.len() / 2 {
            continue;
        }
        largest = largest.max(median_of_squares(d2));
    }
    largest / (6.0 * MEDIAN_CHI2_1)
}

/// The squares of `x[s + lag] − 2 x[s] + x[s − lag]` for every `stride`-th `s` of `centres`
/// (within `lag..x.len() - lag`), into `d2`.
fn second_differences(
    x: &(impl Series + ?Sized),
    lag: usize,
    centres: std::ops::Range<usize>,
    stride: usize,
    d2: &mut Vec<f64>,
) {
    d2.clear();
    let square = |hi: f64, mid: f64, lo: f64| {
        let v = hi - 2.0 * mid + lo;
        v * v
    };
    if centres.is_empty() {
        return;
    }
    match x.contiguous() {
        Some(x) if stride == 1 => {
            // Three slices zipped: a loop the compiler vectorises.
            let (a, b) = (centres.start, centres.end);
            let (lo, mid, hi) = (&x[a - lag..b - lag], &x[a..b], &x[a + lag..b + lag]);
            d2.extend(
                hi.iter()
                    .zip(mid)
                    .zip(lo)
                    .map(|((&h, &m), &l)| square(h, m, l)),
            );
        }
        _ => d2.extend(
            centres
                .step_by(stride)
                .map(|s| square(x.at(s + lag), x.at(s), x.at(s - lag))),
        ),
    }
}

/// A series as the lag statistics read them: sample by sample, or as one slice when its samples
/// lie side by side ([`Channel`]).
pub(crate) trait Series {
    fn len(&self) -> usize;
    fn at(&self, s: usize) -> f64;
    /// The samples as one slice, when they are.
    fn contiguous(&self) -> Option<&[f64]> {
        None
    }
}

impl Series for [f64] {
    fn len(&self) -> usize {
        <[f64]>::len(self)
    }
    #[inline]
    fn at(&self, s: usize) -> f64 {
        self[s]
    }
    fn contiguous(&self) -> Option<&[f64]> {
        Some(self)
    }
}

/// Samples `start..start + len` of a series.
struct Sub<'a, S: Series + ?Sized> {
    x: &'a S,
    start: usize,
    len: usize,
}

impl<S: Series + ?Sized> Series for Sub<'_, S> {
    fn len(&self) -> usize {
        self.len
    }
    #[inline]
    fn at(&self, s: usize) -> f64 {
        self.x.at(self.start + s)
    }
    fn contiguous(&self) -> Option<&[f64]> {
        self.x
            .contiguous()
            .map(|x| &x[self.start..self.start + self.len])
    }
}

/// One channel of `len` samples `at(s)` for the lag statistics: copied into a column when it
/// has at most [`COLUMN_SAMPLES`] (its statistics then read slices), read in place otherwise
/// (a long record's, of which only evenly spaced samples are read: copying them all would cost
/// more than the statistics).
enum Channel<'a, F> {
    Column(&'a [f64]),
    InPlace { at: F, len: usize },
}

impl<'a, F: Fn(usize) -> f64> Channel<'a, F> {
    /// The channel, copied into `col` (cleared first) when short.
    fn new(len: usize, at: F, col: &'a mut Vec<f64>) -> Self {
        if len > COLUMN_SAMPLES {
            return Self::InPlace { at, len };
        }
        col.clear();
        col.extend((0..len).map(&at));
        Self::Column(col)
    }
}

impl<F: Fn(usize) -> f64> Series for Channel<'_, F> {
    fn len(&self) -> usize {
        match self {
            Self::Column(x) => x.len(),
            Self::InPlace { len, .. } => *len,
        }
    }
    #[inline]
    fn at(&self, s: usize) -> f64 {
        match self {
            Self::Column(x) => x[s],
            Self::InPlace { at, .. } => at(s),
        }
    }
    fn contiguous(&self) -> Option<&[f64]> {
        match self {
            Self::Column(x) => Some(x),
            Self::InPlace { .. } => None,
        }
    }
}

/// Channels of at most this many samples are copied into a column before their statistics.
const COLUMN_SAMPLES: usize = 1 << 15;

/// The quietest of eight blocks of the series (the one with the smallest lag-2 median, at least
/// 64 samples each): noise, not motion, decides whether the channel's noise is correlated
/// wherever the record rests for a while. Returns, for that block, whether lag 2 exceeds lag 1
/// by [`CORRELATED`] and, if so, lag 1 over the block's plateau ([`level`]), from which the
/// filter's class follows: a smooth motion over low noise keeps growing to its own, long time
/// scale, a filter's noise settles within the filter's memory.
fn quiet_block(x: &(impl Series + ?Sized), d2: &mut Vec<f64>) -> Option<f64> {
    let n = x.len();
    let block = (n / 8).max(64);
    // The squared second differences of block start..end at `lag` into d2.
    let block_differences = |lag: usize, start: usize, end: usize, d2: &mut Vec<f64>| {
        let stride = (end - start).div_ceil(NOISE_SAMPLES / 8).max(1);
        second_differences(x, lag, start.max(lag)..end.min(n - lag), stride, d2);
    };
    // (lag-2 median, start, end) of the quietest block so far (lag 1 only for the quietest). A
    // block's median is below the best so far only when more than half its values are: counted
    // first, selected only then.
    let mut best = (f64::INFINITY, 0, 0);
    let mut start = 0;
    while start + 8 < n {
        let end = (start + block).min(n);
        if end - start < 16 {
            break;
        }
        block_differences(2, start, end, d2);
        let below = d2.iter().filter(|&&v| v < best.0).count();
        if below > d2.len() / 2 || d2.is_empty() {
            let e2 = median_of_squares(d2);
            if e2 < best.0 {
                best = (e2, start, end);
            }
        }
        start = end;
    }
    let (e2, start, end) = best;
    if end == 0 {
        return None;
    }
    block_differences(1, start, end, d2);
    let e1 = median_of_squares(d2);
    let ratio = if e1 > 0.0 {
        e2 / e1
    } else if e2 > 0.0 {
        f64::INFINITY
    } else {
        1.0
    };
    if ratio <= CORRELATED {
        return None;
    }
    let p = lag_profile(
        &Sub {
            x,
            start,
            len: end - start,
        },
        LAGS,
        d2,
    );
    Some(level(&p).1.unwrap_or(1.0))
}

/// A lag profile (no allocation: one per channel and record).
#[derive(Debug, Clone, Copy, Default)]
struct Profile {
    e: [f64; LAGS],
    len: usize,
}

impl Profile {
    /// The variance white noise would show: the largest of lags 1, 2, 4.
    fn white(&self) -> f64 {
        self.e[..self.len]
            .iter()
            .take(3)
            .copied()
            .fold(0.0, f64::max)
    }
}

/// The noise variance a lag profile shows, and (when it is correlated: lag 2 above lag 1 by
/// [`CORRELATED`]) lag 1 over it: the lags followed upwards from lag 4 while each grows by
/// [`GROWS`], to the plateau (never below [`Profile::white`]).
fn level(p: &Profile) -> (f64, Option<f64>) {
    let e = &p.e[..p.len];
    let white = p.white();
    let correlated = e.len() > 1 && e[1] > CORRELATED * e[0];
    let mut i = 0;
    while i + 1 < e.len() && e[i + 1] > GROWS * e[i] {
        i += 1;
    }
    let plateau = e[..(i + 2).min(e.len())]
        .iter()
        .copied()
        .fold(white, f64::max);
    let ratio = (correlated && e[0] > 0.0).then(|| e[0] / plateau);
    (plateau, ratio)
}

impl NoiseModel {
    /// The noise model of readings `values` (sample-major, `k` channels) sampled every `dt`
    /// seconds (`None`: not uniformly, no filter is modelled), filtered before us with J211
    /// into `self` (its memory reused). `d2` is
    /// scratch.
    pub(crate) fn estimate(
        &mut self,
        values: &[f64],
        k: usize,
        dt: Option<f64>,
        d2: &mut Vec<f64>,
    ) {
        self.sigma.clear();
        self.white.clear();
        let mut ratios = [0.0; 64];
        let mut correlated = 0;
        let mut col = std::mem::take(&mut self.column);
        let n = values.len() / k.max(1);
        let keep = std::mem::take(&mut self.keep_yardstick);
        if !keep {
            self.step.clear();
            self.declared_guard = None;
        }
        for c in 0..k {
            let channel = Channel::new(n, |s| values[s * k + c], &mut col);
            self.white.push(white_level(&channel, d2).sqrt());
            if let Some(r) = quiet_block(&channel, d2) {
                ratios[correlated % ratios.len()] = r;
                correlated += 1;
            }
            if !keep {
                self.step.push(yardstick::quantisation_step(&channel));
            }
        }
        let dt = dt.filter(|d| d.is_finite() && *d > 0.0);
        // Most channels correlated in their quiet blocks, by a filter at or above MIN_CLASS_HZ
        // (their median lag-1 ratio): else the motion, not a filter, made lag 2 exceed lag 1.
        // (The class table is built on the first record that needs it.)
        let filtered = 2 * correlated >= k.max(1)
            && dt.is_some_and(|dt| {
                recognise(median(&mut ratios[..correlated.min(64)])) / dt >= MIN_CLASS_HZ
            });
        self.correlated = filtered;
        if self.correlated {
            // The longer lags only for correlated noise (a white record costs lags 1, 2, 4).
            for c in 0..k {
                let channel = Channel::new(n, |s| values[s * k + c], &mut col);
                self.sigma
                    .push(level(&lag_profile(&channel, LAGS, d2)).0.sqrt());
            }
        } else {
            self.sigma.clone_from(&self.white);
        }
        if !keep {
            self.yardstick.clear();
            let profiles: Vec<Vec<f64>> = if filtered {
                (0..k)
                    .map(|c| {
                        let channel = Channel::new(n, |s| values[s * k + c], &mut col);
                        yardstick::fourth_profile(&channel, d2)
                    })
                    .collect()
            } else {
                Vec::new()
            };
            // The class from the channels' fourth-difference shapes (their median), taken as
            // the standard J211 class near it.
            let mut classes: Vec<f64> = profiles
                .iter()
                .filter_map(|e4| yardstick::recognise_fourth(e4))
                .collect();
            let shown = (filtered && !classes.is_empty())
                .then(|| median(&mut classes))
                .map(|r| dt.map_or(r, |dt| yardstick::snap_to_class(r / dt) * dt));
            self.set_class(shown);
            self.shown_class = self.class_ratio;
            match self.shown_class {
                Some(ratio) => {
                    let gain = yardstick::noise_gain(ratio);
                    for (c, e4) in profiles.iter().enumerate() {
                        self.yardstick.push(
                            yardstick::white_before_filter(e4, ratio)
                                .unwrap_or(self.sigma[c] / gain.sqrt()),
                        );
                    }
                }
                None => self.yardstick.clone_from(&self.sigma),
            }
            yardstick::floor(&mut self.yardstick, &self.step, values, d2);
        }
        self.column = col;
    }

    /// For a record whose channels were filtered with the J211 classes `declared` (Hz, in turn)
    /// before us, at interval `dt`: the yardstick from the readings as filtered (`values`,
    /// before the filter is undone), each channel's noise level before the filter — its
    /// variance's plateau over the filter's noise gain. The next [`NoiseModel::estimate`] (on
    /// the readings with the filter undone) keeps it.
    pub(crate) fn measure_declared(
        &mut self,
        values: &[f64],
        k: usize,
        dt: f64,
        declared: &[f64],
        d2: &mut Vec<f64>,
    ) {
        let n = values.len() / k.max(1);
        let mut col = std::mem::take(&mut self.column);
        let gain = yardstick::cascade_gain(declared, dt);
        // The declared filter's shape (its lowest class, which dominates a cascade).
        let ratio = declared.iter().copied().fold(f64::INFINITY, f64::min) * dt;
        self.yardstick.clear();
        self.step.clear();
        for c in 0..k {
            let channel = Channel::new(n, |s| values[s * k + c], &mut col);
            let e4 = yardstick::fourth_profile(&channel, d2);
            let level = yardstick::white_before_filter(&e4, ratio)
                .unwrap_or_else(|| (level(&lag_profile(&channel, LAGS, d2)).0 / gain).sqrt());
            self.yardstick.push(level);
            self.step.push(0.0);
        }
        self.column = col;
        yardstick::floor(&mut self.yardstick, &self.step, values, d2);
        self.shown_class = None;
        self.keep_yardstick = true;
        let rounded =
            10f64.powf((ratio.clamp(CLASS_RANGE.0, CLASS_RANGE.1).log10() * 48.0).round() / 48.0);
        let guard = match self.declared_guard {
            Some((r, g)) if r == rounded => g,
            _ => end_factors(rounded).len(),
        };
        self.declared_guard = Some((rounded, guard));
    }
}

/// A filter's reach ends where its response has fallen to this share of its peak.
pub(crate) const REACH_LEVEL: f64 = 1e-3;

impl NoiseModel {
    /// For a record whose noise shows a filter ([`NoiseModel::shown_class`]), what a rail the
    /// filter rounded off is judged by: per channel the sd of its noise's lag-1 fourth
    /// difference, then of its filtered noise, into `out` (the yardstick through the filter's
    /// shape), and the filter's reach — the samples on either side one sample spreads to, where
    /// its response has fallen to [`REACH_LEVEL`] (its poles decay as e^(−4.6 ratio · k)).
    /// `None` (and `out` empty) when the noise shows no filter.
    pub(crate) fn filtered_levels(&self, out: &mut Vec<f64>) -> Option<usize> {
        out.clear();
        let ratio = self.shown_class?;
        let fourth = yardstick::fourth_shape(ratio, 1)[0].max(0.0).sqrt();
        let gain = yardstick::noise_gain(ratio).max(0.0).sqrt();
        out.extend(self.yardstick.iter().map(|y| y * fourth));
        out.extend(self.yardstick.iter().map(|y| y * gain));
        Some(((-REACH_LEVEL.ln() / (4.6 * ratio)).ceil() as usize).clamp(2, 200_000))
    }
}

/// The zero-phase impulse response `g[0..]` (one side; `g[−j] = g[j]`) of the J211 design at
/// class `ratio` × sampling rate, to where its tail is negligible.
pub(crate) fn impulse_response(ratio: f64) -> Vec<f64> {
    // The poles decay as e^(−4.6 ratio · k); forward and backward, the response is negligible
    // (≈ 1e-12) after 10 / ratio samples.
    let w = ((10.0 / ratio).ceil() as usize).clamp(16, 200_000);
    let mut x = vec![0.0; 2 * w + 1];
    x[w] = 1.0;
    let y = filter_class(&x, 1.0, ratio, Padding::None);
    y[w..].to_vec()
}

/// `(6R(0) − 8R(1) + 2R(2)) / 6R(0)` of white noise through the filter at `ratio`: lag 1's
/// second-difference variance over the plateau.
fn lag1_ratio(ratio: f64) -> f64 {
    let g = impulse_response(ratio);
    let r = |lag: usize| -> f64 {
        // R(L) = Σ_j g[j] g[j+L] over j ∈ ℤ, g symmetric.
        let at = |j: i64| g.get(j.unsigned_abs() as usize).copied().unwrap_or(0.0);
        let w = g.len() as i64;
        (-w..w).map(|j| at(j) * at(j + lag as i64)).sum()
    };
    let r0 = r(0);
    (6.0 * r0 - 8.0 * r(1) + 2.0 * r(2)) / (6.0 * r0)
}

/// The class (over the sampling rate) whose noise has lag-1 ratio `target`, the ratio growing
/// with the class: interpolated (in logarithms) in a table of [`lag1_ratio`] over
/// [`CLASS_RANGE`] computed once per process (the bisection it replaces cost milliseconds per
/// record), clamped to the range.
fn recognise(target: f64) -> f64 {
    const POINTS: usize = 161;
    static TABLE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let (lo, hi) = (CLASS_RANGE.0.ln(), CLASS_RANGE.1.ln());
        (0..POINTS)
            .map(|i| {
                let c = (lo + (hi - lo) * i as f64 / (POINTS - 1) as f64).exp();
                (c.ln(), lag1_ratio(c).max(f64::MIN_POSITIVE).ln())
            })
            .collect()
    });
    let y = target.max(f64::MIN_POSITIVE).ln();
    let i = table.partition_point(|&(_, r)| r < y);
    if i == 0 {
        return CLASS_RANGE.0;
    }
    if i >= table.len() {
        return CLASS_RANGE.1;
    }
    let ((c0, r0), (c1, r1)) = (table[i - 1], table[i]);
    let f = if r1 > r0 { (y - r0) / (r1 - r0) } else { 0.0 };
    (c0 + f * (c1 - c0)).exp()
}

/// The variance factor at samples 0, 1, … from an end of white noise filtered at `ratio` with
/// the ends padded by odd extension (`x[−j] = 2x[0] − x[j]`, taken long enough), over the
/// interior's `Σ g²`: output k weighs `x[0]` by `g[k] + 2 Σ_{j>k} g[j]` and `x[j]`, j ≥ 1, by
/// `g[k−j] − g[k+j]`. Stops where the factor is back within [`END_TOLERANCE`] of 1.
pub(crate) fn end_factors(ratio: f64) -> Vec<f64> {
    let g = impulse_response(ratio);
    let w = g.len();
    let at = |j: i64| g.get(j.unsigned_abs() as usize).copied().unwrap_or(0.0);
    let interior: f64 = g[0] * g[0] + 2.0 * g[1..].iter().map(|x| x * x).sum::<f64>();
    // tail[m] = Σ_{j ≥ m} g[j].
    let mut tail = vec![0.0; w + 1];
    for j in (0..w).rev() {
        tail[j] = tail[j + 1] + g[j];
    }
    let mut out = Vec::new();
    for (k, gk) in g.iter().enumerate() {
        let c0 = gk + 2.0 * tail.get(k + 1).copied().unwrap_or(0.0);
        let ki = k as i64;
        let rest: f64 = (1..(k + w) as i64)
            .map(|j| {
                let c = at(ki - j) - at(ki + j);
                c * c
            })
            .sum();
        let f = ((c0 * c0 + rest) / interior).max(1.0);
        if f < 1.0 + END_TOLERANCE {
            break;
        }
        out.push(f);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyrofree_metrics::filter::filter_class;

    /// A deterministic Gaussian sequence (Box–Muller on a linear congruential generator).
    fn gaussian(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| (-2.0 * u().ln()).sqrt() * (2.0 * std::f64::consts::PI * u()).cos())
            .collect()
    }

    #[test]
    fn white_level_equals_the_largest_of_the_three_medians() {
        let mut d2 = Vec::new();
        for (case, n) in [0usize, 9, 17, 20, 33, 100, 1201, 5000, 9000]
            .iter()
            .enumerate()
        {
            let g = gaussian(*n, 40 + case as u64);
            // White noise, a smooth motion on it, and a constant.
            let motion: Vec<f64> = g
                .iter()
                .enumerate()
                .map(|(k, v)| v + (k as f64 * 0.01).sin() * 50.0)
                .collect();
            for x in [g.clone(), motion, vec![3.0; *n]] {
                let want = lag_profile(&x[..], 3, &mut d2).white();
                assert_eq!(
                    white_level(&x[..], &mut d2).to_bits(),
                    want.to_bits(),
                    "n {n}"
                );
                // Read in place (a long record's way) as copied.
                let in_place = Channel::InPlace {
                    at: |s: usize| x[s],
                    len: x.len(),
                };
                assert_eq!(
                    white_level(&in_place, &mut d2).to_bits(),
                    want.to_bits(),
                    "n {n}"
                );
                assert_eq!(
                    quiet_block(&in_place, &mut d2).map(f64::to_bits),
                    quiet_block(&x[..], &mut d2).map(f64::to_bits),
                    "n {n}"
                );
            }
        }
    }

    #[test]
    fn white_noise_is_white_and_filtered_noise_is_measured_before_its_filter() {
        let n = 20_000;
        let x = gaussian(n, 3);
        let mut d2 = Vec::new();
        let mut m = NoiseModel::default();
        m.estimate(&x, 1, Some(5e-5), &mut d2);
        assert!((m.sigma[0] - 1.0).abs() < 0.06, "{m:?}");
        assert!((m.yardstick[0] - 1.0).abs() < 0.06, "{m:?}");
        assert!(m.class_ratio.is_none() && m.head.is_empty() && !m.correlated);
        for class in [1000.0, 600.0, 180.0, 60.0] {
            let y = filter_class(&x, 5e-5, class, Padding::Odd(0.01));
            m.estimate(&y, 1, Some(5e-5), &mut d2);
            assert!(m.correlated, "{class}");
            // The filter is recognised, and the level is the white noise's before it.
            let found = m.class_ratio.unwrap() / 5e-5;
            assert!((found / class - 1.0).abs() < 0.15, "{class}: found {found}");
            assert!(
                (m.yardstick[0] - 1.0).abs() < 0.1,
                "{class}: {}",
                m.yardstick[0]
            );
            // The first sample keeps the raw noise: factor ≈ 1 / Σg².
            let g = yardstick::noise_gain(class * 5e-5);
            assert!(m.head[0] * g > 0.7, "{class}: {}", m.head[0] * g);
        }
    }
}
