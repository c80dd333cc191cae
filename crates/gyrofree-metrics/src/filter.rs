//! SAE J211/1 channel frequency class (CFC) filters.
//!
//! ```text
//! wd = 2π · CFC · 2.0775;  wa = tan(wd T / 2)
//! a0 = wa² / (1 + √2 wa + wa²);  a1 = 2 a0;  a2 = a0
//! b1 = −2 (wa² − 1) / (1 + √2 wa + wa²);  b2 = (−1 + √2 wa − wa²) / (1 + √2 wa + wa²)
//! y[n] = a0 x[n] + a1 x[n−1] + a2 x[n−2] + b1 y[n−1] + b2 y[n−2]
//! ```
//!
//! run forward, then backward over the result (zero phase). Before filtering, the signal is padded
//! at both ends ([`Padding`], default: odd extension of 10 ms, which keeps the level and slope at
//! the ends), and each pass starts from the steady state of its first (padded) sample; the padding
//! is removed afterwards.

use crate::MetricsError;
use std::f64::consts::{PI, SQRT_2};

/// A channel frequency class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cfc {
    /// CFC 60.
    Cfc60,
    /// CFC 180.
    Cfc180,
    /// CFC 600.
    Cfc600,
    /// CFC 1000.
    Cfc1000,
}

impl Cfc {
    /// The class from its number.
    ///
    /// # Errors
    /// [`MetricsError::UnknownCfc`].
    pub fn from_number(n: u32) -> Result<Self, MetricsError> {
        match n {
            60 => Ok(Self::Cfc60),
            180 => Ok(Self::Cfc180),
            600 => Ok(Self::Cfc600),
            1000 => Ok(Self::Cfc1000),
            other => Err(MetricsError::UnknownCfc(other)),
        }
    }

    /// The class number (Hz).
    #[must_use]
    pub fn number(self) -> f64 {
        match self {
            Self::Cfc60 => 60.0,
            Self::Cfc180 => 180.0,
            Self::Cfc600 => 600.0,
            Self::Cfc1000 => 1000.0,
        }
    }
}

/// Filter coefficients of one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// a0 (= a2).
    pub a0: f64,
    /// a1 = 2 a0.
    pub a1: f64,
    /// a2 = a0.
    pub a2: f64,
    /// b1.
    pub b1: f64,
    /// b2.
    pub b2: f64,
}

/// The J211 coefficients for class `cfc` at sampling interval `dt` (s).
///
/// # Examples
/// ```
/// use gyrofree_metrics::filter::{coefficients, Cfc};
/// let c = coefficients(Cfc::Cfc1000, 1e-4);
/// assert!((c.a0 - 0.2192314172190).abs() < 1e-12);
/// ```
#[must_use]
pub fn coefficients(cfc: Cfc, dt: f64) -> Coefficients {
    class_coefficients(cfc.number(), dt)
}

/// The J211 design formulas for any class number `class` (Hz), not only the four classes: the
/// noise model of records filtered by an unknown low-pass filter ([`filter_class`]) searches
/// over them.
#[must_use]
pub fn class_coefficients(class: f64, dt: f64) -> Coefficients {
    let wd = 2.0 * PI * class * 2.0775;
    let wa = (wd * dt / 2.0).tan();
    let den = 1.0 + SQRT_2 * wa + wa * wa;
    let a0 = wa * wa / den;
    Coefficients {
        a0,
        a1: 2.0 * a0,
        a2: a0,
        b1: -2.0 * (wa * wa - 1.0) / den,
        b2: (-1.0 + SQRT_2 * wa - wa * wa) / den,
    }
}

/// How the ends are padded before filtering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Padding {
    /// No padding (each pass starts from the steady state of its first sample).
    None,
    /// Even (mirror) extension over this many seconds: `x[−k] = x[k]`.
    Mirror(f64),
    /// Odd extension over this many seconds: `x[−k] = 2x[0] − x[k]` (keeps level and slope).
    Odd(f64),
}

/// Length of the padded extension at each end when none is given, s (10 ms).
pub const DEFAULT_PADDING_S: f64 = 0.010;

impl Default for Padding {
    fn default() -> Self {
        Self::Odd(DEFAULT_PADDING_S)
    }
}

impl crate::choice::Choice for Padding {
    const KIND: &'static str = "padding";
    const ALL: &'static [Self] = &[
        Self::Odd(DEFAULT_PADDING_S),
        Self::Mirror(DEFAULT_PADDING_S),
        Self::None,
    ];

    fn name(self) -> &'static str {
        match self {
            Self::Odd(_) => "odd",
            Self::Mirror(_) => "mirror",
            Self::None => "none",
        }
    }

    fn help(self) -> &'static str {
        match self {
            Self::Odd(_) => "10 ms odd extension (keeps level and slope)",
            Self::Mirror(_) => "10 ms even extension",
            Self::None => "no padding",
        }
    }
}

/// A note about the filtering: J211 asks for a sampling rate of at least 10 × CFC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowRateWarning {
    /// Sampling rate, Hz.
    pub sample_rate: f64,
    /// The class.
    pub cfc: f64,
}

impl std::fmt::Display for LowRateWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "sampling rate {} Hz is below 10 × CFC {} (SAE J211/1 asks for at least {} Hz)",
            self.sample_rate,
            self.cfc,
            10.0 * self.cfc
        )
    }
}

fn pass(c: &Coefficients, x: &mut [f64]) {
    let Some(&first) = x.first() else { return };
    // Steady state at the first sample: y = x = first.
    let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
    for v in x.iter_mut() {
        let x0 = *v;
        let y0 = c.a0 * x0 + c.a1 * x1 + c.a2 * x2 + c.b1 * y1 + c.b2 * y2;
        x2 = x1;
        x1 = x0;
        y2 = y1;
        y1 = y0;
        *v = y0;
    }
}

/// Zero-phase J211 filtering of a uniformly sampled channel (interval `dt`, s).
///
/// Returns the filtered samples and a warning when `1/dt < 10 · CFC`.
///
/// # Errors
/// [`MetricsError::BadSample`] for a non-finite sample or a non-positive `dt`.
pub fn filter(
    x: &[f64],
    dt: f64,
    cfc: Cfc,
    padding: Padding,
) -> Result<(Vec<f64>, Option<LowRateWarning>), MetricsError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(MetricsError::BadSample {
            index: 0,
            message: format!("sampling interval {dt} is not positive"),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(MetricsError::BadSample {
            index: i,
            message: "value is not finite".into(),
        });
    }
    let out = filter_class(x, dt, cfc.number(), padding);
    let fs = 1.0 / dt;
    let warning = (fs < 10.0 * cfc.number()).then_some(LowRateWarning {
        sample_rate: fs,
        cfc: cfc.number(),
    });
    Ok((out, warning))
}

/// [`filter`] with the J211 design at any class number `class` (Hz) below `0.24 / dt`, on
/// finite samples at interval `dt` (not checked: the caller's).
#[must_use]
pub fn filter_class(x: &[f64], dt: f64, class: f64, padding: Padding) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let pad_len = |s: f64| ((s / dt).round() as usize).min(n - 1);
    let (pad, odd) = match padding {
        Padding::None => (0, false),
        Padding::Mirror(s) => (pad_len(s), false),
        Padding::Odd(s) => (pad_len(s), true),
    };
    let mut y = Vec::with_capacity(n + 2 * pad);
    for k in (1..=pad).rev() {
        y.push(if odd { 2.0 * x[0] - x[k] } else { x[k] });
    }
    y.extend_from_slice(x);
    for k in 1..=pad {
        let v = x[n - 1 - k];
        y.push(if odd { 2.0 * x[n - 1] - v } else { v });
    }
    let c = class_coefficients(class, dt);
    pass(&c, &mut y);
    y.reverse();
    pass(&c, &mut y);
    y.reverse();
    y.drain(..pad);
    y.truncate(n);
    y
}

/// The amplitude response of the forward–backward filter at frequency `f` (Hz): `|H(e^{iωT})|²`
/// of one pass.
#[must_use]
pub fn response(cfc: Cfc, dt: f64, f: f64) -> f64 {
    let c = coefficients(cfc, dt);
    let w = 2.0 * PI * f * dt;
    let (s1, c1) = w.sin_cos();
    let (s2, c2) = (2.0 * w).sin_cos();
    // N(z) = a0 + a1 z⁻¹ + a2 z⁻², D(z) = 1 − b1 z⁻¹ − b2 z⁻², z = e^{iw}.
    let nr = c.a0 + c.a1 * c1 + c.a2 * c2;
    let ni = -(c.a1 * s1 + c.a2 * s2);
    let dr = 1.0 - c.b1 * c1 - c.b2 * c2;
    let di = c.b1 * s1 + c.b2 * s2;
    (nr * nr + ni * ni) / (dr * dr + di * di)
}

/// The −3 dB frequency (Hz) of the forward–backward filter from its design (bisection on
/// [`response`] = 10^(−3/20)).
#[must_use]
pub fn minus_3db_frequency(cfc: Cfc, dt: f64) -> f64 {
    let target = 10f64.powf(-3.0 / 20.0);
    let (mut lo, mut hi) = (0.0, 0.5 / dt);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if response(cfc, dt, mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
