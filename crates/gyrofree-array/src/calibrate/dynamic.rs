//! The dynamic stage: sensor positions from records with rotation.

use super::rest::same_channels;
use super::{
    ArrayGeometry, Calibration, CalibrationError, DVector, Estimate, Lm, Readings, Vec3,
    fd_jacobian, gauge_fixed_cov, least_squares, sensors,
};

/// Options of [`calibrate_positions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicOptions {
    /// At most this many sample triples per record enter the fit (evenly spaced among the
    /// samples of largest |ω|).
    pub max_samples: usize,
    /// Levenberg–Marquardt iteration limit.
    pub max_iterations: usize,
    /// Largest position step per iteration, m (a trust region: the cost is far from quadratic
    /// beyond a few millimetres).
    pub max_step: f64,
    /// Half the baseline of the central difference of ω, s (default 1 ms).
    pub derivative_span: f64,
}

impl Default for DynamicOptions {
    fn default() -> Self {
        Self {
            max_samples: 1500,
            max_iterations: 60,
            max_step: 2e-3,
            derivative_span: 1e-3,
        }
    }
}

/// One sample group of a dynamic record: the calibrated readings at k − 2L … k + 2L and the
/// time L samples span.
struct Triple {
    /// Readings at k − 2L, k − L, k, k + L, k + 2L.
    rows: [Vec<f64>; 5],
    h: f64,
    /// ω at sample k with its sign carried continuously along the record (nominal geometry):
    /// the roots are aligned with it.
    reference: Vec3,
}

/// The drift-free per-sample residual of THEORY §8b at sample k: `sym P − hat(ω)²` with ω the
/// closest skew square of sym P (6 weighted components), and α − dω/dt with dω/dt the
/// fourth-order central difference of the roots over ±2L samples, their signs carried from
/// sample k (3 components), all over |sym P| at k (scale-free: no fit gains by inflating the
/// array).
fn triple_residual(rec: &crate::Reconstructor, tr: &Triple, out: &mut Vec<f64>) {
    let f: [crate::AccelerationField; 5] =
        std::array::from_fn(|i| rec.reconstruct(&tr.rows[i]).unwrap_or_default());
    let root = |i: usize| gyrofree_so3::roots::skew_square_approx(&f[i].sym_p());
    let align = |x: Vec3, to: &Vec3| if x.dot(to) < 0.0 { -x } else { x };
    let w = align(root(2).omega, &tr.reference);
    let ws: [Vec3; 5] = std::array::from_fn(|i| align(root(i).omega, &w));
    let alpha = f[2].alpha();
    // Fourth-order central difference: (−ω(+2L) + 8ω(+L) − 8ω(−L) + ω(−2L)) / (12 L Δt).
    let dw = (ws[0] - ws[1] * 8.0 + ws[3] * 8.0 - ws[4]) / (12.0 * tr.h);
    let sym = f[2].sym_p();
    let r = sym - gyrofree_so3::hat_squared(&w);
    // Relative to |sym P| at the sample: absolute residuals would all shrink as the positions
    // grow (P ∝ 1/size), and the fit would inflate the array.
    let scale = 1.0 / sym.norm().max(f64::MIN_POSITIVE);
    out.extend(
        [
            r[(0, 0)],
            r[(1, 1)],
            r[(2, 2)],
            r[(0, 1)] * std::f64::consts::SQRT_2,
            r[(0, 2)] * std::f64::consts::SQRT_2,
            r[(1, 2)] * std::f64::consts::SQRT_2,
        ]
        .map(|x| x * scale),
    );
    out.extend((alpha - dw).iter().map(|x| x * scale));
}

/// The dynamic stage: sensor positions from records with rotation, the rest stage's gains,
/// offsets and turns held (`rest` is [`calibrate_rest`](super::calibrate_rest)'s result; the records are raw readings
/// in m/s² of its array). The shifts have zero mean over the sensors (a common shift is the
/// choice of origin). Gauss–Newton with Levenberg–Marquardt damping and a trust region from the
/// nominal positions, on the drift-free residual of THEORY §8b, each kind weighted by its median
/// size at the start. `omega` holds, per record, an estimate of ω at every sample (the fused
/// method's with the rest-calibrated geometry, say): only its sign is used, to orient the square
/// roots of sym P (a sign carried sample to sample breaks where |ω| passes near zero, and a sign
/// chosen per sample from α biases the fit where α is small).
///
/// # Errors
/// [`CalibrationError::Channels`] for a record of another array; [`CalibrationError::TooShort`]
/// for a record of fewer than 3 samples; [`CalibrationError::OmegaLength`] when an ω estimate
/// does not cover its record.
pub fn calibrate_positions(
    rest: &Calibration,
    records: &[&Readings],
    omega: &[&[Vec3]],
    opts: &DynamicOptions,
) -> Result<Calibration, CalibrationError> {
    let geo0 = &rest.geometry;
    let mut triples = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let reference = omega.get(i).copied().unwrap_or(&[]);
        triples.extend(record_triples(geo0, i, r, reference, opts)?);
    }
    let (sensor_names, sensor_of) = sensors(geo0);
    let ns = sensor_names.len();
    let np = 3 * ns;
    let geometry_at = |x: &DVector<f64>| {
        let mut g = geo0.clone();
        for (c, ch) in g.channels.iter_mut().enumerate() {
            let s = sensor_of[c];
            ch.position += Vec3::new(x[3 * s], x[3 * s + 1], x[3 * s + 2]);
        }
        g
    };
    // Raw residuals at x (form, then α parts per triple).
    let raw = |x: &DVector<f64>| -> Option<Vec<f64>> {
        let rec = crate::Reconstructor::new(&geometry_at(x)).ok()?;
        let mut out = Vec::with_capacity(triples.len() * 9);
        for t in &triples {
            triple_residual(&rec, t, &mut out);
        }
        Some(out)
    };
    let Some(r0) = raw(&DVector::zeros(np)) else {
        return Ok(rest.clone());
    };
    let median_abs = |range: std::ops::Range<usize>| {
        let mut v: Vec<f64> = r0
            .chunks(9)
            .flat_map(|c| c[range.clone()].iter().map(|x| x.abs()))
            .collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(1.0).max(1e-300)
    };
    let (wf, wa) = (1.0 / median_abs(0..6), 1.0 / median_abs(6..9));
    let gauge = 1e3 * wf.max(wa);
    let residuals = |x: &DVector<f64>| -> Option<DVector<f64>> {
        let r = raw(x)?;
        let mut out = DVector::zeros(r.len() + 3);
        for (i, v) in r.iter().enumerate() {
            out[i] = v * if i % 9 < 6 { wf } else { wa };
        }
        for a in 0..3 {
            out[r.len() + a] = gauge * (0..ns).map(|s| x[3 * s + a]).sum::<f64>();
        }
        Some(out)
    };
    let x0 = DVector::zeros(np);
    let Some(r0) = residuals(&x0) else {
        return Ok(rest.clone());
    };
    let dynamic_h: fn(f64) -> f64 = |_| 1e-7;
    let lm = Lm {
        max_iterations: opts.max_iterations,
        lambda: 1e-2,
        max_step: opts.max_step,
        rel_tol: 1e-12,
        h: dynamic_h,
    };
    let (x, r) = least_squares(&residuals, x0, r0, &lm);
    let j = fd_jacobian(&residuals, &x, &r, dynamic_h);
    let rows = r.len() - 3;
    let s2 = r.rows(0, rows).norm_squared() / (rows.saturating_sub(np - 3)).max(1) as f64;
    let (cov, blind) = gauge_fixed_cov(&j, rows, 0, ns, s2);
    let mut out = rest.clone();
    out.geometry = geometry_at(&x);
    let mut unplaced = Vec::new();
    for (s, sensor) in out.sensors.iter_mut().enumerate() {
        if (0..3).any(|a| blind[3 * s + a]) {
            unplaced.push(sensor.name.clone());
        }
        sensor.shift = Some(std::array::from_fn(|a| Estimate {
            value: x[3 * s + a],
            std: if blind[3 * s + a] {
                f64::NAN
            } else {
                cov[(3 * s + a, 3 * s + a)].max(0.0).sqrt()
            },
        }));
    }
    if !unplaced.is_empty() {
        out.undetermined.push(format!(
            "positions of {}: the records with rotation carry no information on them (standard deviations unknown)",
            unplaced.join(", ")
        ));
    }
    out.undetermined
        .retain(|u| !u.starts_with("sensor positions"));
    Ok(out)
}

/// The sample groups record `i` (`r`, raw readings of `geometry`'s array) enters the fit with:
/// its samples of largest |ω|² = −tr(sym P)/2 (nominal positions), evenly thinned to
/// `opts.max_samples`, each with `reference`'s ω there.
fn record_triples(
    geometry: &ArrayGeometry,
    i: usize,
    r: &Readings,
    reference: &[Vec3],
    opts: &DynamicOptions,
) -> Result<Vec<Triple>, CalibrationError> {
    let k = geometry.len();
    same_channels(i, r, k)?;
    let n = r.len();
    if n < 3 {
        return Err(CalibrationError::TooShort {
            record: i,
            samples: n,
        });
    }
    let mut values = r.values().to_vec();
    geometry.calibrate_readings(&mut values);
    // The derivative's baseline: ±`derivative_span` (at least one sample), so that the
    // noise of dω/dt (and the bias it brings into the fit) stays small.
    let dt = (r.t()[n - 1] - r.t()[0]) / (n - 1) as f64;
    let lag = ((opts.derivative_span / dt).round() as usize).clamp(1, ((n - 1) / 4).max(1));
    let row = |s: usize| values[s * k..(s + 1) * k].to_vec();
    let rec = crate::Reconstructor::new(geometry).map_err(|_| CalibrationError::TooShort {
        record: i,
        samples: n,
    })?;
    if reference.len() != n {
        return Err(CalibrationError::OmegaLength {
            record: i,
            found: reference.len(),
            expected: n,
        });
    }
    let mut w2: Vec<(f64, usize)> = (2 * lag..n.saturating_sub(2 * lag))
        .map(|s| {
            let f = rec
                .reconstruct(&values[s * k..(s + 1) * k])
                .unwrap_or_default();
            (-0.5 * f.sym_p().trace(), s)
        })
        .collect();
    w2.sort_by(|a, b| b.0.total_cmp(&a.0));
    w2.truncate(w2.len().div_ceil(2));
    w2.sort_by_key(|x| x.1);
    let step = w2.len().div_ceil(opts.max_samples.max(1)).max(1);
    Ok(w2
        .iter()
        .step_by(step)
        .map(|&(_, s)| Triple {
            rows: [
                row(s - 2 * lag),
                row(s - lag),
                row(s),
                row(s + lag),
                row(s + 2 * lag),
            ],
            h: 0.5 * (r.t()[s + lag] - r.t()[s - lag]),
            reference: reference[s],
        })
        .collect())
}
