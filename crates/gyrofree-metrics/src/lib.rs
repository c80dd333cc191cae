//! Head-impact measures and SAE J211/1 channel filters (docs/METRICS.md), with no I/O.
//!
//! - [`filter`]: CFC 60/180/600/1000 Butterworth filters run forward then backward (zero phase),
//!   with selectable end padding and a warning below 10 × CFC sampling;
//! - [`peak`]: PLA, PRV, PRA with their times;
//! - [`hic`]: HIC15/HIC36 by a pruned windowed search on the trapezoid prefix sums (identical to
//!   the exhaustive search, [`hic::hic_naive`]);
//! - [`hic::hic_interpolated`]: HIC with the window ends anywhere (exact for a signal linear
//!   between samples);
//! - [`clip`]: the 3 ms clip, cumulative and continuous, exact for a linear signal;
//! - [`bric`]: BrIC with the MPS, CSDM, average or custom critical values, in the anatomical
//!   frame;
//! - [`damage`]: DAMAGE by an exact discretisation for piecewise-linear α, in the developers'
//!   reference convention or as is, optionally over an evaluation window;
//! - [`measures_of`]: every measure a record's inputs allow ([`Measures`]);
//! - [`differentiate_j1727`]: α from ω by the SAE J1727 five-point differentiation.

pub mod choice;
pub mod clip;
pub mod damage;
pub mod filter;
pub mod hic;

pub use damage::DamageConvention;

use gyrofree_so3::{Mat3, Vec3};
use serde::Serialize;

/// Standard gravity, m/s².
pub const G: f64 = gyrofree_record::STANDARD_GRAVITY;

/// Errors of the measures and filters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// Series of different lengths.
    #[error("series lengths differ: {what} has {found} samples, expected {expected}")]
    LengthMismatch {
        /// Which series.
        what: &'static str,
        /// Expected.
        expected: usize,
        /// Found.
        found: usize,
    },
    /// Too few samples.
    #[error("{what} needs at least {needed} samples, got {found}")]
    TooFewSamples {
        /// Which measure.
        what: &'static str,
        /// Minimum.
        needed: usize,
        /// Found.
        found: usize,
    },
    /// A non-finite value, or a non-positive sample interval.
    #[error("sample {}: {message}", index + 1)]
    BadSample {
        /// Sample index (0-based).
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// Times that are not uniformly spaced where a method needs a constant step.
    #[error("{what} needs uniformly sampled times (and at least 2 samples)")]
    NonUniformTimes {
        /// Which method.
        what: &'static str,
    },
    /// Sample times that are not finite and strictly increasing.
    #[error(transparent)]
    Times(#[from] gyrofree_record::TimeError),
    /// An unknown channel frequency class.
    #[error("unknown channel frequency class {0} (expected 60, 180, 600 or 1000)")]
    UnknownCfc(u32),
}

/// A series of `n` values has one per time.
fn check_length(t: &[f64], n: usize, what: &'static str) -> Result<(), MetricsError> {
    if t.len() == n {
        Ok(())
    } else {
        Err(MetricsError::LengthMismatch {
            what,
            expected: t.len(),
            found: n,
        })
    }
}

/// An acceleration series for a measure (HIC, the 3 ms clips): [`check_series`], and every value
/// finite.
pub(crate) fn check_acceleration(t: &[f64], a: &[f64]) -> Result<(), MetricsError> {
    check_series(t, a.len(), "acceleration")?;
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(MetricsError::BadSample {
            index: i,
            message: "acceleration is not finite".into(),
        });
    }
    Ok(())
}

/// [`check_length`] and the times checked ([`gyrofree_record::SampleTimes`]).
pub(crate) fn check_series(t: &[f64], n: usize, what: &'static str) -> Result<(), MetricsError> {
    check_length(t, n, what)?;
    gyrofree_record::SampleTimes::new(t)?;
    Ok(())
}

/// A peak value and its time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// The peak value.
    pub value: f64,
    /// Its time, s (the first sample where it occurs).
    pub time: f64,
}

/// The peak of `values` over the record, with its time.
#[must_use]
pub fn peak(t: &[f64], values: impl IntoIterator<Item = f64>) -> Peak {
    let mut best = Peak {
        value: f64::NEG_INFINITY,
        time: f64::NAN,
    };
    for (ti, v) in t.iter().zip(values) {
        if v > best.value {
            best = Peak {
                value: v,
                time: *ti,
            };
        }
    }
    if best.value == f64::NEG_INFINITY {
        best.value = 0.0;
        best.time = t.first().copied().unwrap_or(0.0);
    }
    best
}

/// Which BrIC critical angular velocities to use.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BricConstants {
    /// MPS-based: ωxC, ωyC, ωzC = 66.30, 53.80, 41.50 rad/s (default).
    #[default]
    Mps,
    /// CSDM-based: 66.20, 59.10, 44.25 rad/s.
    Csdm,
    /// The average of the two, 66.25, 56.45, 42.87 rad/s (crashmetrics' default).
    Average,
    /// Given by the user (rad/s, each positive and finite).
    Custom([f64; 3]),
}

impl crate::choice::Choice for BricConstants {
    const KIND: &'static str = "constants";
    const ALL: &'static [Self] = &[Self::Mps, Self::Csdm, Self::Average];

    fn name(self) -> &'static str {
        Self::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            Self::Mps => "MPS-based critical velocities 66.30, 53.80, 41.50 rad/s",
            Self::Csdm => "CSDM-based 66.20, 59.10, 44.25 rad/s",
            Self::Average => "the average of the two, 66.25, 56.45, 42.87 rad/s",
            Self::Custom(_) => "critical velocities given by the user",
        }
    }
}

impl BricConstants {
    /// The critical values (rad/s) about x, y, z of the anatomical frame.
    #[must_use]
    pub fn critical(self) -> [f64; 3] {
        match self {
            Self::Mps => [66.30, 53.80, 41.50],
            Self::Csdm => [66.20, 59.10, 44.25],
            Self::Average => [66.25, 56.45, 42.87],
            Self::Custom(c) => c,
        }
    }

    /// The name used on the command line and in the JSON (`mps`, `csdm`, `average`, `custom`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Mps => "mps",
            Self::Csdm => "csdm",
            Self::Average => "average",
            Self::Custom(_) => "custom",
        }
    }
}

impl Serialize for BricConstants {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// BrIC = √Σ (ωᵢ/ωᵢC)², with ωᵢ the peak |ωᵢ(t)| per axis of the anatomical frame
/// (`ω_anat = anatomical_from_body · ω_body`).
///
/// # Examples
/// ```
/// use gyrofree_metrics::{bric, BricConstants};
/// use gyrofree_so3::{Mat3, Vec3};
/// let w = [Vec3::new(66.30, 0.0, 0.0)];
/// assert!((bric(&w, &Mat3::identity(), BricConstants::Mps) - 1.0).abs() < 1e-15);
/// ```
#[must_use]
pub fn bric(omega_body: &[Vec3], anatomical_from_body: &Mat3, constants: BricConstants) -> f64 {
    let mut peaks = [0.0f64; 3];
    for w in omega_body {
        let a = anatomical_from_body * w;
        for i in 0..3 {
            peaks[i] = peaks[i].max(a[i].abs());
        }
    }
    let c = constants.critical();
    (0..3)
        .map(|i| (peaks[i] / c[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// How the measures are computed (every choice appears in [`Measures`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasureOptions {
    /// The BrIC critical values.
    pub bric: BricConstants,
    /// How α drives the DAMAGE model.
    pub damage_convention: DamageConvention,
    /// DAMAGE evaluation window `[t0, t1]`, s (default: the whole record).
    pub damage_window: Option<(f64, f64)>,
    /// HIC with the window ends anywhere, the signal linear between samples (exact), instead of
    /// the search over sample points.
    pub hic_interpolate: bool,
    /// Further HIC windows, ms (each adds `hic<MS>`, `hic<MS>_t1`, `hic<MS>_t2`).
    pub hic_windows_ms: Vec<u32>,
}

impl Default for MeasureOptions {
    fn default() -> Self {
        Self {
            bric: BricConstants::Mps,
            damage_convention: DamageConvention::Reference,
            damage_window: None,
            hic_interpolate: false,
            hic_windows_ms: Vec::new(),
        }
    }
}

/// The series a record provides: times and any of the specific force at the reference point
/// (vectors, or only its magnitude), ω and α (body frame). A measure whose input is absent is
/// `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct MeasureInputs<'a> {
    /// Sample times, s.
    pub t: &'a [f64],
    /// Specific force at the reference point, body frame, m/s².
    pub acc: Option<&'a [Vec3]>,
    /// Its magnitude, m/s², when only that is given.
    pub acc_mag: Option<&'a [f64]>,
    /// Angular velocity, body frame, rad/s.
    pub omega: Option<&'a [Vec3]>,
    /// Angular acceleration, body frame, rad/s².
    pub alpha: Option<&'a [Vec3]>,
}

/// A HIC value over one window length, with its window, or `None` without acceleration input.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HicResult {
    /// HIC.
    pub value: Option<f64>,
    /// Window start, s.
    pub t1: Option<f64>,
    /// Window end, s.
    pub t2: Option<f64>,
    /// Set when the record is shorter than the window (HIC over what there is).
    pub note: Option<String>,
}

/// The standard measures of one record (the keys of `gyrofree metrics --json`; `None` is
/// `null` there: the record lacks that measure's input).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measures {
    /// Peak linear acceleration at the reference point, g.
    pub pla_g: Option<f64>,
    /// Its time, s.
    pub pla_time: Option<f64>,
    /// What PLA is the peak of (`"specific_force"`: gravity not removed).
    pub pla_source: &'static str,
    /// Peak resultant angular velocity, rad/s.
    pub prv: Option<f64>,
    /// Its time, s.
    pub prv_time: Option<f64>,
    /// Peak resultant angular acceleration, rad/s².
    pub pra: Option<f64>,
    /// Its time, s.
    pub pra_time: Option<f64>,
    /// Where α came from: `"input"`, or how it was derived from ω.
    pub alpha_source: String,
    /// HIC over 15 ms windows.
    pub hic15: Option<f64>,
    /// Its window start, s.
    pub hic15_t1: Option<f64>,
    /// Its window end, s.
    pub hic15_t2: Option<f64>,
    /// Set when the record is shorter than 15 ms.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hic15_note: Option<String>,
    /// HIC over 36 ms windows.
    pub hic36: Option<f64>,
    /// Its window start, s.
    pub hic36_t1: Option<f64>,
    /// Its window end, s.
    pub hic36_t2: Option<f64>,
    /// Set when the record is shorter than 36 ms.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hic36_note: Option<String>,
    /// Whether HIC windows end anywhere (signal linear between samples) or on samples.
    pub hic_interpolated: bool,
    /// `hic<MS>`, `hic<MS>_t1`, `hic<MS>_t2` (and `hic<MS>_note`) of each further window.
    #[serde(flatten)]
    pub hic_windows: std::collections::BTreeMap<String, serde_json_free::Value>,
    /// The 3 ms clip, cumulative (g).
    pub clip3ms_g: Option<f64>,
    /// The 3 ms clip over one continuous interval (g).
    pub clip3ms_continuous_g: Option<f64>,
    /// BrIC.
    pub bric: Option<f64>,
    /// The BrIC constant set used (`mps`, `csdm`, `average`, `custom`).
    pub bric_constants: BricConstants,
    /// The critical values used, rad/s.
    pub bric_critical: [f64; 3],
    /// DAMAGE.
    pub damage: Option<f64>,
    /// The DAMAGE convention (`reference` or `as-is`).
    pub damage_convention: DamageConvention,
    /// The DAMAGE evaluation window, s, when one was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damage_window: Option<[f64; 2]>,
}

/// Values of the further HIC keys (numbers, `null` or a note), without a JSON dependency.
pub mod serde_json_free {
    /// A number, nothing, or a text.
    #[derive(Debug, Clone, PartialEq, serde::Serialize)]
    #[serde(untagged)]
    pub enum Value {
        /// A number.
        Number(f64),
        /// `null`.
        Null,
        /// A text.
        Text(String),
    }

    impl From<Option<f64>> for Value {
        fn from(v: Option<f64>) -> Self {
            v.map_or(Self::Null, Self::Number)
        }
    }
}

/// HIC over each window (one pass over the record for the sample-point search).
fn hic_all(
    t: &[f64],
    a_g: &[f64],
    windows: &[f64],
    interpolate: bool,
) -> Result<Vec<HicResult>, MetricsError> {
    let values = if interpolate {
        windows
            .iter()
            .map(|&w| hic::hic_interpolated(t, a_g, w))
            .collect::<Result<Vec<_>, _>>()?
    } else {
        hic::hic_windows(t, a_g, windows)?
    };
    Ok(values
        .into_iter()
        .zip(windows)
        .map(|(h, &w)| hic_result(t, h, w))
        .collect())
}

fn hic_result(t: &[f64], h: hic::Hic, window: f64) -> HicResult {
    let span = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    let note = (span < window * (1.0 - 1e-9)).then(|| {
        format!(
            "record of {:.3} ms is shorter than the {:.0} ms window: HIC over the whole record",
            span * 1e3,
            window * 1e3
        )
    });
    HicResult {
        value: Some(h.value),
        t1: Some(h.t1),
        t2: Some(h.t2),
        note,
    }
}

/// Computes every measure of docs/METRICS.md a record's inputs allow: PLA and HIC from the
/// specific force at the reference point (its norm in g), PRV and BrIC from ω, PRA and DAMAGE
/// from α; the rotation to the anatomical frame applies to BrIC and DAMAGE.
///
/// # Errors
/// [`MetricsError`] for mismatched lengths, non-increasing times or fewer than 2 samples.
pub fn measures_of(
    inputs: &MeasureInputs<'_>,
    anatomical_from_body: &Mat3,
    options: &MeasureOptions,
    alpha_source: &str,
) -> Result<Measures, MetricsError> {
    let t = inputs.t;
    if t.len() < 2 {
        return Err(MetricsError::TooFewSamples {
            what: "the measures",
            needed: 2,
            found: t.len(),
        });
    }
    gyrofree_record::SampleTimes::new(t)?;
    let a_g: Option<Vec<f64>> = match (inputs.acc, inputs.acc_mag) {
        (Some(acc), _) => {
            check_length(t, acc.len(), "acc")?;
            Some(acc.iter().map(|a| a.norm() / G).collect())
        }
        (None, Some(m)) => {
            check_length(t, m.len(), "acc_mag")?;
            Some(m.iter().map(|a| a / G).collect())
        }
        (None, None) => None,
    };
    if let Some(w) = inputs.omega {
        check_length(t, w.len(), "omega")?;
    }
    if let Some(a) = inputs.alpha {
        check_length(t, a.len(), "alpha")?;
    }
    let pla = a_g.as_ref().map(|a| peak(t, a.iter().copied()));
    let prv = inputs.omega.map(|w| peak(t, w.iter().map(|x| x.norm())));
    let pra = inputs.alpha.map(|a| peak(t, a.iter().map(|x| x.norm())));
    let interp = options.hic_interpolate;
    let windows: Vec<f64> = [0.015, 0.036]
        .into_iter()
        .chain(
            options
                .hic_windows_ms
                .iter()
                .map(|&ms| f64::from(ms) * 1e-3),
        )
        .collect();
    let mut hics = match &a_g {
        Some(a) => hic_all(t, a, &windows, interp)?,
        None => vec![HicResult::default(); windows.len()],
    }
    .into_iter();
    let h15 = hics.next().unwrap_or_default();
    let h36 = hics.next().unwrap_or_default();
    let mut hic_windows = std::collections::BTreeMap::new();
    for (&ms, h) in options.hic_windows_ms.iter().zip(hics) {
        hic_windows.insert(format!("hic{ms}"), h.value.into());
        hic_windows.insert(format!("hic{ms}_t1"), h.t1.into());
        hic_windows.insert(format!("hic{ms}_t2"), h.t2.into());
        if let Some(n) = h.note {
            hic_windows.insert(format!("hic{ms}_note"), serde_json_free::Value::Text(n));
        }
    }
    let (clip, clip_cont) = match &a_g {
        Some(a) => (
            clip::clip_cumulative(t, a, clip::CLIP_DURATION)?,
            clip::clip_continuous(t, a, clip::CLIP_DURATION)?,
        ),
        None => (None, None),
    };
    let bric_value = inputs
        .omega
        .map(|w| bric(w, anatomical_from_body, options.bric));
    let damage_value = match inputs.alpha {
        Some(alpha) => {
            let anat: Vec<Vec3> = alpha.iter().map(|a| anatomical_from_body * a).collect();
            Some(damage::damage_with(
                t,
                &anat,
                options.damage_convention,
                options.damage_window,
            )?)
        }
        None => None,
    };
    Ok(Measures {
        pla_g: pla.map(|p| p.value),
        pla_time: pla.map(|p| p.time),
        pla_source: "specific_force",
        prv: prv.map(|p| p.value),
        prv_time: prv.map(|p| p.time),
        pra: pra.map(|p| p.value),
        pra_time: pra.map(|p| p.time),
        alpha_source: alpha_source.to_owned(),
        hic15: h15.value,
        hic15_t1: h15.t1,
        hic15_t2: h15.t2,
        hic15_note: h15.note,
        hic36: h36.value,
        hic36_t1: h36.t1,
        hic36_t2: h36.t2,
        hic36_note: h36.note,
        hic_interpolated: interp,
        hic_windows,
        clip3ms_g: clip,
        clip3ms_continuous_g: clip_cont,
        bric: bric_value,
        bric_constants: options.bric,
        bric_critical: options.bric.critical(),
        damage: damage_value,
        damage_convention: options.damage_convention,
        damage_window: options.damage_window.map(|(a, b)| [a, b]),
    })
}

/// [`measures_of`] a complete kinematics record (acc, ω and α all present) with the default
/// options but the BrIC set.
///
/// # Errors
/// As [`measures_of`].
pub fn measures(
    t: &[f64],
    acc: &[Vec3],
    omega: &[Vec3],
    alpha: &[Vec3],
    anatomical_from_body: &Mat3,
    constants: BricConstants,
) -> Result<Measures, MetricsError> {
    measures_of(
        &MeasureInputs {
            t,
            acc: Some(acc),
            acc_mag: None,
            omega: Some(omega),
            alpha: Some(alpha),
        },
        anatomical_from_body,
        &MeasureOptions {
            bric: constants,
            ..MeasureOptions::default()
        },
        "input",
    )
}

/// α from ω by the SAE J1727 differentiation: the five-point central difference
/// `(f₋₂ − 8f₋₁ + 8f₁ − f₂) / 12h` inside, the one-sided five-point formulas at the first and last
/// two samples (all fourth order), for uniformly sampled ω (at least 5 samples).
///
/// # Errors
/// [`MetricsError::NonUniformTimes`] or [`MetricsError::TooFewSamples`].
///
/// # Examples
/// ```
/// use gyrofree_so3::Vec3;
/// // ω = (t³, 0, 0): the five-point formulas are exact for cubics.
/// let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.01).collect();
/// let w: Vec<Vec3> = t.iter().map(|&x| Vec3::new(x * x * x, 0.0, 0.0)).collect();
/// let a = gyrofree_metrics::differentiate_j1727(&t, &w).unwrap();
/// for (ti, ai) in t.iter().zip(&a) {
///     assert!((ai.x - 3.0 * ti * ti).abs() < 1e-10, "{ti}: {}", ai.x);
/// }
/// ```
pub fn differentiate_j1727(t: &[f64], omega: &[Vec3]) -> Result<Vec<Vec3>, MetricsError> {
    check_series(t, omega.len(), "omega")?;
    let n = t.len();
    if n < 5 {
        return Err(MetricsError::TooFewSamples {
            what: "the SAE J1727 differentiation",
            needed: 5,
            found: n,
        });
    }
    let h = gyrofree_record::SampleTimes::new(t)?.uniform_step().ok_or(
        MetricsError::NonUniformTimes {
            what: "the SAE J1727 differentiation",
        },
    )?;
    let f = omega;
    let d = 12.0 * h;
    Ok((0..n)
        .map(|i| match i {
            0 => (-25.0 * f[0] + 48.0 * f[1] - 36.0 * f[2] + 16.0 * f[3] - 3.0 * f[4]) / d,
            1 => (-3.0 * f[0] - 10.0 * f[1] + 18.0 * f[2] - 6.0 * f[3] + f[4]) / d,
            i if i == n - 2 => {
                (3.0 * f[n - 1] + 10.0 * f[n - 2] - 18.0 * f[n - 3] + 6.0 * f[n - 4] - f[n - 5]) / d
            }
            i if i == n - 1 => {
                (25.0 * f[n - 1] - 48.0 * f[n - 2] + 36.0 * f[n - 3] - 16.0 * f[n - 4]
                    + 3.0 * f[n - 5])
                    / d
            }
            i => (f[i - 2] - 8.0 * f[i - 1] + 8.0 * f[i + 1] - f[i + 2]) / d,
        })
        .collect())
}
