//! SAE J211 filtering of records: raw channels before reconstruction, or outputs after it.

use crate::Error;
use gyrofree_metrics::MetricsError;
use gyrofree_metrics::filter::{Cfc, LowRateWarning, Padding, filter};
use gyrofree_record::Kinematics;
use gyrofree_record::Readings;
use gyrofree_record::SampleTimes;
use gyrofree_so3::{Sym3, Vec3};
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

/// The filtered model of sym P for channels filtered with the J211 classes `classes` (Hz, in
/// order) at sampling interval `dt` (THEORY §8d). Filtering is linear on P but `hat(ω)²` is not:
/// a filtered record's sym P is `F[hat(ω_u)²] + S₀`, ω_u the unfiltered motion, while its α
/// integrates to the filtered ω. Given `omega`, an estimate of the filtered ω, and the
/// record's (filtered) `alpha`, the unfiltered ω is estimated as `ω + ∫(α_u − α)`, α_u
/// recovered from α by [`UNFILTER_ITERATIONS`] Van Cittert steps `α_u ← α_u + (α − F α_u)`
/// (what the filter left above the noise comes back; what it removed does not), and
/// `out[k] = hat(ω_k)² − F[hat(ω_u)²]_k` (ends padded as [`Padding::default`]): adding it to
/// sym P gives what a rigid motion with the filtered ω predicts. `column` is scratch.
pub(crate) fn filtered_model_correction(
    omega: &[Vec3],
    alpha: &[Vec3],
    dt: f64,
    classes: &[f64],
    out: &mut Vec<Sym3>,
    column: &mut Vec<f64>,
) {
    let n = omega.len();
    let apply = |x: &[f64]| -> Vec<f64> {
        let mut y = x.to_vec();
        for &class in classes {
            y = gyrofree_metrics::filter::filter_class(&y, dt, class, Padding::default());
        }
        y
    };
    // The unfiltered ω: ω + ∫(α_u − α), trapezoids.
    let mut unfiltered: Vec<Vec3> = omega.to_vec();
    for axis in 0..3 {
        let a: Vec<f64> = alpha.iter().map(|v| v[axis]).collect();
        let mut u = a.clone();
        for _ in 0..UNFILTER_ITERATIONS {
            let fu = apply(&u);
            for ((u, fu), a) in u.iter_mut().zip(&fu).zip(&a) {
                *u += a - fu;
            }
        }
        let mut acc = 0.0;
        for k in 1..n {
            acc += 0.5 * ((u[k] - a[k]) + (u[k - 1] - a[k - 1])) * dt;
            unfiltered[k][axis] += acc;
        }
    }
    out.clear();
    out.extend(unfiltered.iter().map(Sym3::hat_squared));
    let mut filtered = vec![[0.0; 6]; n];
    for c in 0..6 {
        column.clear();
        column.extend(out.iter().map(|s| s.components()[c]));
        let y = apply(column);
        for (f, v) in filtered.iter_mut().zip(&y) {
            f[c] = *v;
        }
    }
    for ((s, f), w) in out.iter_mut().zip(&filtered).zip(omega) {
        *s = Sym3::hat_squared(w)
            - Sym3 {
                xx: f[0],
                yy: f[1],
                zz: f[2],
                xy: f[3],
                xz: f[4],
                yz: f[5],
            };
    }
}

/// Van Cittert steps that recover the unfiltered α for the filtered model.
pub(crate) const UNFILTER_ITERATIONS: usize = 30;
