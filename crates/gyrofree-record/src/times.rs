//! Checked sample times: the one check that every time series of gyrofree goes through.

/// Relative tolerance on the sample intervals for a record to count as uniformly sampled.
pub const UNIFORM_TOLERANCE: f64 = 1e-6;

/// Sample times that are not finite and strictly increasing.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimeError {
    /// A time that is NaN or infinite.
    #[error("sample {}: time {value} is not finite", index + 1)]
    NonFinite {
        /// 0-based sample index (the message counts from 1).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A time not greater than the one before it.
    #[error("sample {}: time {t} does not increase (previous {previous})", index + 1)]
    NotIncreasing {
        /// 0-based sample index.
        index: usize,
        /// Its time.
        t: f64,
        /// The previous time.
        previous: f64,
    },
}

/// Sample times checked once: finite, strictly increasing, with the uniform step known when the
/// intervals are all equal within [`UNIFORM_TOLERANCE`] of their mean.
///
/// # Examples
/// ```
/// use gyrofree_record::SampleTimes;
/// let t = [0.0, 0.5, 1.0, 1.5];
/// assert_eq!(SampleTimes::new(&t).unwrap().uniform_step(), Some(0.5));
/// assert!(SampleTimes::new(&[0.0, 1.0, 0.5]).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleTimes<'a> {
    t: &'a [f64],
    step: Option<f64>,
}

impl<'a> SampleTimes<'a> {
    /// Checks `t` in one pass (byte flags AND-ed without branches, so the loop vectorises; a NaN
    /// fails every comparison) and, only when it fails, finds the first offending sample.
    ///
    /// # Errors
    /// [`TimeError::NonFinite`] or [`TimeError::NotIncreasing`] for the first bad sample.
    pub fn new(t: &'a [f64]) -> Result<Self, TimeError> {
        let ends_finite =
            t.first().is_none_or(|x| x.is_finite()) && t.last().is_none_or(|x| x.is_finite());
        let (increasing, step) = if t.len() < 2 {
            (true, None)
        } else {
            let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
            let tol = UNIFORM_TOLERANCE * h;
            let (mut inc, mut uni) = (1u8, 1u8);
            for (a, b) in t.iter().zip(&t[1..]) {
                let d = b - a;
                inc &= u8::from(d > 0.0);
                uni &= u8::from((d - h).abs() <= tol);
            }
            (inc == 1, (uni == 1).then_some(h))
        };
        // Strictly increasing with finite ends: every time is finite.
        if increasing && ends_finite {
            return Ok(Self { t, step });
        }
        if let Some(index) = t.iter().position(|x| !x.is_finite()) {
            return Err(TimeError::NonFinite {
                index,
                value: t[index],
            });
        }
        let index = t.windows(2).position(|w| w[1] <= w[0]).map_or(0, |i| i + 1);
        Err(TimeError::NotIncreasing {
            index,
            t: t[index],
            previous: t[index.saturating_sub(1)],
        })
    }

    /// The times.
    #[must_use]
    pub fn as_slice(&self) -> &'a [f64] {
        self.t
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when there is no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The common sample interval (s) when the times are uniform (≥ 2 samples), else `None`.
    #[must_use]
    pub fn uniform_step(&self) -> Option<f64> {
        self.step
    }

    /// The first sample whose interval from the one before departs from the mean interval by
    /// more than [`UNIFORM_TOLERANCE`] of it (what makes [`SampleTimes::uniform_step`] `None`);
    /// `None` for uniform times or fewer than 2 samples.
    #[must_use]
    pub fn first_uneven(&self) -> Option<usize> {
        let t = self.t;
        if self.step.is_some() || t.len() < 2 {
            return None;
        }
        let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        t.windows(2)
            .position(|w| ((w[1] - w[0]) - h).abs() > UNIFORM_TOLERANCE * h)
            .map(|i| i + 1)
    }
}

/// A time for messages, as the sample's time reads: rounded to 12 significant digits, then
/// printed shortest, so that a time computed as `i · dt` prints as `14.35`, not
/// `14.350000000000001`.
///
/// # Examples
/// ```
/// use gyrofree_record::describe_time;
/// assert_eq!(describe_time(14.350000000000001), "14.35");
/// assert_eq!(describe_time(0.1 + 0.2), "0.3");
/// assert_eq!(describe_time(-2.5e-5), "-0.000025");
/// assert_eq!(describe_time(0.0), "0");
/// ```
#[must_use]
pub fn describe_time(t: f64) -> String {
    if !t.is_finite() || t == 0.0 {
        return format!("{t}");
    }
    let rounded: f64 = format!("{t:.11e}").parse().unwrap_or(t);
    format!("{rounded}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_bad_sample_is_named() {
        assert_eq!(
            SampleTimes::new(&[0.0, 1.0, 1.0, 0.5]),
            Err(TimeError::NotIncreasing {
                index: 2,
                t: 1.0,
                previous: 1.0
            })
        );
        let e = SampleTimes::new(&[0.0, f64::NAN, 2.0]).unwrap_err();
        assert!(matches!(e, TimeError::NonFinite { index: 1, .. }), "{e}");
        let e = SampleTimes::new(&[0.0, 1.0, f64::INFINITY]).unwrap_err();
        assert!(matches!(e, TimeError::NonFinite { index: 2, .. }), "{e}");
        assert!(SampleTimes::new(&[f64::NAN]).is_err());
    }

    #[test]
    fn uniform_step_within_tolerance_only() {
        let t: Vec<f64> = (0..1000).map(|i| f64::from(i) * 1e-4).collect();
        let s = SampleTimes::new(&t).unwrap();
        assert!((s.uniform_step().unwrap() - 1e-4).abs() < 1e-18);
        let mut j = t.clone();
        j[500] += 1e-9; // 1e-5 of the step: not uniform
        assert_eq!(SampleTimes::new(&j).unwrap().uniform_step(), None);
        let mut k = t;
        k[500] += 1e-11; // 1e-7 of the step: uniform
        assert!(SampleTimes::new(&k).unwrap().uniform_step().is_some());
        assert_eq!(SampleTimes::new(&[]).unwrap().uniform_step(), None);
        assert_eq!(SampleTimes::new(&[3.0]).unwrap().uniform_step(), None);
    }
}
