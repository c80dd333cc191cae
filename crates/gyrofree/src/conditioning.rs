//! SAE J211 filtering of records: raw channels before reconstruction, or outputs after it.

use crate::Error;
use gyrofree_metrics::MetricsError;
use gyrofree_metrics::filter::{Cfc, LowRateWarning, Padding, filter};
use gyrofree_record::Kinematics;
use gyrofree_record::Readings;
use gyrofree_record::SampleTimes;
use gyrofree_so3::Vec3;
use std::path::Path;

pub(crate) fn step(t: &[f64]) -> Result<f64, Error> {
    SampleTimes::new(t)
        .map_err(MetricsError::from)?
        .uniform_step()
        .ok_or_else(|| {
            MetricsError::NonUniformTimes {
                what: "CFC filtering",
            }
            .into()
        })
}

/// Filters every accelerometer channel of `readings` in place with the J211 class `cfc` (zero
/// phase, ends padded as `padding` says; [`Padding::default`] is a 10 ms odd extension). Rate
/// channels are left as read: their saturation is judged on the readings as recorded. Returns the low-rate warning when the sampling is below 10 × CFC.
///
/// # Errors
/// [`Error::Metrics`] for non-uniform sampling or non-finite values, naming the source file.
pub fn filter_readings(
    readings: &mut Readings,
    cfc: Cfc,
    padding: Padding,
) -> Result<Option<LowRateWarning>, Error> {
    let source = readings.source().map(Path::to_path_buf);
    filter_readings_inner(readings, cfc, padding).map_err(|e| e.in_file(source.as_deref()))
}

fn filter_readings_inner(
    readings: &mut Readings,
    cfc: Cfc,
    padding: Padding,
) -> Result<Option<LowRateWarning>, Error> {
    let dt = step(readings.t())?;
    let k = readings.channels();
    let n = readings.len();
    let mut warning = None;
    let mut column = vec![0.0; n];
    for ch in 0..k {
        for (s, c) in column.iter_mut().enumerate() {
            *c = readings.values()[s * k + ch];
        }
        let (y, w) = filter(&column, dt, cfc, padding)?;
        warning = warning.or(w);
        for (s, v) in y.into_iter().enumerate() {
            readings.values_mut()[s * k + ch] = v;
        }
    }
    readings.push_filter(cfc.number());
    Ok(warning)
}

pub(crate) fn filter_vectors(
    v: &mut [Vec3],
    dt: f64,
    cfc: Cfc,
    padding: Padding,
) -> Result<Option<LowRateWarning>, Error> {
    let mut warning = None;
    for axis in 0..3 {
        let x: Vec<f64> = v.iter().map(|w| w[axis]).collect();
        let (y, w) = filter(&x, dt, cfc, padding)?;
        warning = warning.or(w);
        for (o, yi) in v.iter_mut().zip(y) {
            o[axis] = yi;
        }
    }
    Ok(warning)
}

/// Filters ω, α and the specific force of a kinematics record in place (orientation untouched).
///
/// # Errors
/// [`Error::Metrics`] for non-uniform sampling, naming the source file.
pub fn filter_kinematics(
    kin: &mut Kinematics,
    cfc: Cfc,
    padding: Padding,
) -> Result<Option<LowRateWarning>, Error> {
    let source = kin.source.clone();
    let named = |e: Error| e.in_file(source.as_deref());
    let dt = step(&kin.t).map_err(named)?;
    let w1 = filter_vectors(&mut kin.omega, dt, cfc, padding).map_err(named)?;
    let w2 = filter_vectors(&mut kin.alpha, dt, cfc, padding).map_err(named)?;
    let w3 = filter_vectors(&mut kin.acc, dt, cfc, padding).map_err(named)?;
    Ok(w1.or(w2).or(w3))
}

/// Van Cittert steps that undo a declared filter (THEORY §8d).
pub(crate) const UNFILTER_ITERATIONS: usize = 30;

/// The record's channels (sample-major, `k` per sample, interval `dt`) with the J211 filters
/// `classes` (Hz, in order, ends padded as [`Padding::default`]) undone where they left the
/// signal above the noise: [`UNFILTER_ITERATIONS`] Van Cittert steps `x ← x + (y − F x)` per
/// channel, F the filters in turn. A filter passes the noise the sensors added before it and the
/// signal alike, so what it attenuated comes back with its own noise and no more; what it
/// attenuated below `1/UNFILTER_ITERATIONS` stays filtered.
pub(crate) fn unfilter(values: &mut [f64], k: usize, dt: f64, classes: &[f64]) {
    let n = values.len() / k.max(1);
    for ch in 0..k {
        let y: Vec<f64> = (0..n).map(|s| values[s * k + ch]).collect();
        let mut x = y.clone();
        for _ in 0..UNFILTER_ITERATIONS {
            let fx = filter_in_turn(x.clone(), dt, classes);
            for ((x, f), y) in x.iter_mut().zip(&fx).zip(&y) {
                *x += y - f;
            }
        }
        for (s, v) in x.into_iter().enumerate() {
            values[s * k + ch] = v;
        }
    }
}

/// ω, α and the specific force of `k` filtered with the J211 classes `classes` (Hz, in order,
/// [`Padding::default`]): the motion as the declared filter would show it.
pub(crate) fn refilter(k: &mut Kinematics, dt: f64, classes: &[f64]) {
    for series in [&mut k.omega, &mut k.alpha, &mut k.acc] {
        for axis in 0..3 {
            let x = filter_in_turn(series.iter().map(|v| v[axis]).collect(), dt, classes);
            for (v, y) in series.iter_mut().zip(x) {
                v[axis] = y;
            }
        }
    }
}

/// `x` filtered with the J211 classes `classes` (Hz) in turn, ends padded as
/// [`Padding::default`].
pub(crate) fn filter_in_turn(mut x: Vec<f64>, dt: f64, classes: &[f64]) -> Vec<f64> {
    for &class in classes {
        x = gyrofree_metrics::filter::filter_class(&x, dt, class, Padding::default());
    }
    x
}
