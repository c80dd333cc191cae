//! The fused estimator on arrays that observe α but only some components of sym P (the 3-2-2-2
//! package observes the three products ω_iω_j, i ≠ j): THEORY §8a.

use super::{
    Cell, Fitted, FusedFit, FusedOptions, FusedSeries, FusedWorkspace, Mat3, NoiseLevels,
    OmegaError, Problem, RateInput, Sym3, V12, Vec3, W2, check_len, d_hat_squared,
    for_each_correction, sign, unpack, with_omega0,
};
use crate::integrate::cumulative_into;
use gyrofree_stats::MEDIAN_CHI2;

/// The fused estimator when only the components of sym P flagged in `observed` (xx, yy, zz, xy,
/// xz, yz) are measured: ω(0), the α bias and the offsets of the observed components are fitted
/// to those components only, then the smoother corrects ω with them (each cell linearised at
/// the fitted ω). The components not observed are ignored in `series.sym_p`; the quality is
/// `‖(sym P − S₀ − hat(ω)²)_observed‖_F / (|ω|² + rms)`.
///
/// Unlike [`fused_in_place`](super::fused_in_place) this keeps `∫α` per sample (one more vector per sample); partial
/// arrays are the exception, and their records are short.
///
/// # Errors
/// As [`fused`](super::fused); [`OmegaError::NothingObserved`] when no component of sym P is observed.
///
/// # Examples
/// ```
/// use gyrofree_omega::fused::{fused_partial, FusedOptions, FusedSeries, FusedWorkspace};
/// use gyrofree_so3::{Sym3, Vec3};
/// // ω(t) = (3 + 40 t, −2 + 10 t², 5): only the products ω_iω_j (i ≠ j) are observed.
/// let t: Vec<f64> = (0..2001).map(|i| i as f64 * 1e-4).collect();
/// let w: Vec<Vec3> = t.iter().map(|&t| Vec3::new(3.0 + 40.0 * t, -2.0 + 10.0 * t * t, 5.0)).collect();
/// let mut a: Vec<Vec3> = t.iter().map(|&t| Vec3::new(40.0, 20.0 * t, 0.0)).collect();
/// let s: Vec<Sym3> = w.iter().map(Sym3::hat_squared).map(|s| Sym3 { xx: 0.0, yy: 0.0, zz: 0.0, ..s }).collect();
/// let (mut omega, mut quality) = (Vec::new(), Vec::new());
/// let series = FusedSeries { t: &t, sym_p: &s, alpha: &mut a, omega: &mut omega, quality: &mut quality, specific_force: None };
/// let mask = [false, false, false, true, true, true];
/// fused_partial(series, mask, &FusedOptions::default(), &mut FusedWorkspace::default(), |_, _, _| {}).unwrap();
/// assert!((omega[2000] - w[2000]).norm() < 1e-6);
/// ```
pub fn fused_partial(
    series: FusedSeries<'_>,
    observed: [bool; 6],
    opts: &FusedOptions,
    ws: &mut FusedWorkspace,
    sink: impl FnMut(usize, &Vec3, &Vec3),
) -> Result<FusedFit, OmegaError> {
    fused_partial_with_rates(series, observed, opts, ws, None, sink)
}

/// [`fused_partial`] with angular-rate rows in the smoother (as [`FusedRecorder::with_rates`](super::FusedRecorder::with_rates)
/// adds them for a complete array): the rate channels' biases are fitted too
/// ([`FusedWorkspace::rate_biases`]).
///
/// # Errors
/// As [`fused_partial`]; [`OmegaError::LengthMismatch`] when `rates` does not hold a row per
/// sample.
pub fn fused_partial_with_rates(
    series: FusedSeries<'_>,
    observed: [bool; 6],
    opts: &FusedOptions,
    ws: &mut FusedWorkspace,
    rates: Option<RateInput<'_>>,
    mut sink: impl FnMut(usize, &Vec3, &Vec3),
) -> Result<FusedFit, OmegaError> {
    let FusedSeries {
        t,
        sym_p,
        alpha,
        omega,
        quality,
        specific_force,
    } = series;
    let n = t.len();
    super::begin(t, ws)?;
    check_len("sym P", n, sym_p.len())?;
    check_len("alpha", n, alpha.len())?;
    let m_obs = observed.iter().filter(|&&b| b).count();
    if m_obs == 0 {
        return Err(OmegaError::NothingObserved);
    }
    if let Some(index) = sym_p.iter().position(|s| !s.is_finite()) {
        return Err(OmegaError::NonFinite {
            index,
            what: "sym P",
        });
    }
    crate::check_finite_vec("alpha", alpha)?;
    // ∫α at every sample (kept: the cells and the final pass need it).
    let mut integral = std::mem::take(&mut ws.integral);
    cumulative_into(t, alpha, &mut integral)?;
    if integral
        .last()
        .is_some_and(|x| x.iter().any(|c| !c.is_finite()))
    {
        return Err(OmegaError::NonFinite {
            index: n - 1,
            what: "∫α (overflow)",
        });
    }
    let stride = n.div_ceil(opts.max_fit_samples.max(8));
    for k in (0..n).step_by(stride) {
        ws.fit_idx.push(k);
        ws.fit_t.push(t[k] - t[0]);
        ws.fit_s.push(sym_p[k]);
        ws.fit_i.push(integral[k]);
    }
    let solved = fit_observed(t, &integral, observed, opts, specific_force, ws);
    let (fitted, b, s0) = (&solved.fitted, solved.fitted.b, solved.fitted.s0);
    let noise = noise_levels(sym_p, alpha, observed, &solved, ws);
    if opts.smooth {
        linear_cells(t, sym_p, &integral, observed, fitted, opts, ws);
        let rates = rates.filter(|r| r.channels() > 0);
        if let Some(rates) = &rates {
            rates.check(n)?;
            rate_sums(t, &integral, fitted, rates, ws);
        }
        super::run_filters(t, &noise, ws, rates.as_ref());
    } else {
        super::without_smoother(ws);
    }
    // One pass writes ω = ω_fit + δ, the bias-corrected α and the quality.
    quality.clear();
    if opts.quality {
        quality.reserve(n);
    }
    omega.clear();
    omega.reserve(n);
    let floor = fitted.floor;
    for_each_correction(&ws.cells, &ws.corr, n, |k, c| {
        let w = fitted.omega(&integral[k], t[k]) + c;
        omega.push(w);
        let a = alpha[k] - b;
        alpha[k] = a;
        if opts.quality {
            let r = sym_p[k] - s0 - Sym3::hat_squared(&w);
            quality.push(r.masked_norm_squared(&observed).sqrt() / (w.norm_squared() + floor));
        }
        sink(k, &w, &a);
    });
    ws.integral = integral;
    let sd = |var: f64| if opts.smooth { var.sqrt() } else { 0.0 };
    Ok(solved.report(
        s0.masked(&observed).to_mat(),
        sd(noise.sym_var),
        sd(noise.alpha_var),
    ))
}

/// The fit of ω(0), the α bias and the observed offsets to the fitted subsample in `ws`, from
/// ω(0) = 0 (a body struck at rest) and, at the fitted sample where the observed part is
/// largest, every ω that fits it (each sign); the sign settled with gravity when
/// `specific_force` is given.
fn fit_observed(
    t: &[f64],
    integral: &[Vec3],
    observed: [bool; 6],
    opts: &FusedOptions,
    specific_force: Option<&[Vec3]>,
    ws: &mut FusedWorkspace,
) -> sign::Solved {
    let (n, t0) = (t.len(), t[0]);
    let (fine, coarse, coarse_step) =
        Problem::fine_and_coarse(&ws.fit_t, &ws.fit_s, &ws.fit_i, opts, observed);
    let best = (0..ws.fit_s.len())
        .max_by(|&a, &b| {
            ws.fit_s[a]
                .masked_norm_squared(&observed)
                .total_cmp(&ws.fit_s[b].masked_norm_squared(&observed))
        })
        .unwrap_or(0);
    let best_i = ws.fit_idx[best];
    let i_star = ws.fit_i[best];
    let mut seeds = vec![V12::zeros()];
    for w in sample_roots(&ws.fit_s[best], &observed) {
        for sign in [1.0, -1.0] {
            seeds.push(with_omega0(&V12::zeros(), &(w * sign - i_star)));
        }
    }
    let best_coarse = seeds
        .iter()
        .map(|s| coarse.solve(*s))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((V12::zeros(), f64::INFINITY, 0));
    let segments = &mut ws.segments;
    sign::Solved::new(
        &fine,
        best_coarse,
        coarse_step,
        (i_star, t[best_i] - t0),
        t0,
        opts.omega0_hint.as_ref(),
        |x, mirror| {
            let f = specific_force.filter(|f| f.len() == n)?;
            let b = unpack(x).1;
            sign::segments(t, f, |k| integral[k] - b * (t[k] - t0), segments);
            Some(sign::gravity_margin(
                segments,
                &unpack(x).0,
                &unpack(mirror).0,
            ))
        },
    )
}

/// The smoother's noise levels from the record's high-frequency content: second differences of
/// the observed components (white noise: variance 6σ²) and of α, centred on the fitted samples;
/// never below what the fit leaves per observed component.
fn noise_levels(
    sym_p: &[Sym3],
    alpha: &[Vec3],
    observed: [bool; 6],
    solved: &sign::Solved,
    ws: &mut FusedWorkspace,
) -> NoiseLevels {
    let n = sym_p.len();
    let m_obs = observed.iter().filter(|&&b| b).count();
    ws.scratch.clear();
    for &k in &ws.fit_idx {
        if k == 0 || k + 1 >= n {
            continue;
        }
        let d = sym_p[k + 1] - sym_p[k] * 2.0 + sym_p[k - 1];
        ws.scratch.push(d.masked_norm_squared(&observed));
        let da = alpha[k + 1] - alpha[k] * 2.0 + alpha[k - 1];
        ws.d2.push(da.norm_squared());
    }
    let median = gyrofree_stats::median;
    let amax = alpha.iter().map(|a| a.norm()).fold(0.0, f64::max);
    let rms = solved.rms_residual;
    NoiseLevels {
        sym_var: (median(&mut ws.scratch) / (6.0 * MEDIAN_CHI2[m_obs - 1]))
            .max(rms * rms / m_obs as f64)
            .max((1e-14 * solved.scale).powi(2))
            .max(f64::MIN_POSITIVE),
        alpha_var: (median(&mut ws.d2) / (6.0 * MEDIAN_CHI2[2]))
            .max((1e-14 * amax).powi(2))
            .max(f64::MIN_POSITIVE),
    }
}

/// The smoother's cells linearised at the fitted ω: per cell `Σ HᵀWH` and `Σ HᵀW(z − hat(f)²)`
/// over the observed components, into `ws.cells`.
fn linear_cells(
    t: &[f64],
    sym_p: &[Sym3],
    integral: &[Vec3],
    observed: [bool; 6],
    fitted: &Fitted,
    opts: &FusedOptions,
    ws: &mut FusedWorkspace,
) {
    let n = t.len();
    let s0 = fitted.s0;
    ws.cells.clear();
    let cell = n.div_ceil(opts.max_smooth_cells.max(1)).max(1);
    for start in (0..n).step_by(cell) {
        let end = (start + cell).min(n);
        let (mut hh, mut hr) = (Mat3::zeros(), Vec3::zeros());
        for k in start..end {
            let f = fitted.omega(&integral[k], t[k]);
            let r = (sym_p[k] - s0 - Sym3::hat_squared(&f)).components();
            let d = d_hat_squared(&f);
            for c in (0..6).filter(|&c| observed[c]) {
                hh += d[c] * d[c].transpose() * W2[c];
                hr += d[c] * (W2[c] * r[c]);
            }
        }
        ws.cells.push(Cell {
            start,
            n: end - start,
            linear: Some((hh, hr)),
            ..Cell::default()
        });
    }
}

/// The rate rows' sums per cell (valid readings and `Σ (r − n·ω_fit)`), from the stored ∫α,
/// into `ws.rate_sums`.
fn rate_sums(
    t: &[f64],
    integral: &[Vec3],
    fitted: &Fitted,
    rates: &RateInput<'_>,
    ws: &mut FusedWorkspace,
) {
    let r = rates.channels();
    ws.rate_sums.clear();
    ws.rate_sums.resize(ws.cells.len() * r, (0.0, 0.0));
    for (c, cell) in ws.cells.iter().enumerate() {
        for k in cell.start..cell.start + cell.n {
            let f = fitted.omega(&integral[k], t[k]);
            for i in 0..r {
                if rates.valid[k * r + i] {
                    let slot = &mut ws.rate_sums[c * r + i];
                    slot.0 += 1.0;
                    slot.1 += rates.values[k * r + i] - rates.directions[i].dot(&f);
                }
            }
        }
    }
}

/// The ω (up to sign) that fit one sample's observed components: Gauss–Newton on
/// `Σ_obs W2 (s_c − hat(ω)²_c)²` from the six axis directions at the sample's scale, the
/// distinct minima kept (the closed form `|ω_x| = √(s_xy s_xz / s_yz)` … of the 3-2-2-2 package
/// is among them when it exists).
fn sample_roots(s: &Sym3, observed: &[bool; 6]) -> Vec<Vec3> {
    let sc = s.components();
    let size = (0..6)
        .filter(|&c| observed[c])
        .map(|c| sc[c].abs())
        .fold(0.0, f64::max)
        .sqrt();
    if size.is_nan() || size <= 0.0 {
        return vec![];
    }
    let cost = |w: &Vec3| (*s - Sym3::hat_squared(w)).masked_norm_squared(observed);
    let mut starts: Vec<Vec3> = (0..3)
        .flat_map(|i| {
            let mut e = Vec3::zeros();
            e[i] = size;
            let mut f = Vec3::repeat(size * 0.5);
            f[i] = -size * 0.5;
            [e, f]
        })
        .collect();
    // The closed form when only the off-diagonal products are seen and they allow it.
    let (xy, xz, yz) = (s.xy, s.xz, s.yz);
    if observed[3] && observed[4] && observed[5] && xy * xz * yz > 0.0 {
        let wx = (xy * xz / yz).sqrt();
        starts.push(Vec3::new(wx, xy / wx, xz / wx));
    }
    let mut roots: Vec<(Vec3, f64)> = Vec::new();
    for start in starts {
        let mut w = start;
        let mut c = cost(&w);
        let mut lambda = 1e-3;
        for _ in 0..100 {
            let r = (*s - Sym3::hat_squared(&w)).components();
            let d = d_hat_squared(&w);
            let (mut a, mut g) = (Mat3::zeros(), Vec3::zeros());
            for k in (0..6).filter(|&k| observed[k]) {
                a += d[k] * d[k].transpose() * W2[k];
                g += d[k] * (W2[k] * r[k]);
            }
            let mut improved = false;
            for _ in 0..20 {
                let mut damped = a;
                for i in 0..3 {
                    damped[(i, i)] += lambda * a[(i, i)].max(1e-12 * size * size);
                }
                let Some(step) = damped.try_inverse().map(|m| m * g) else {
                    lambda *= 10.0;
                    continue;
                };
                let trial = w + step;
                let tc = cost(&trial);
                if tc < c {
                    (w, c) = (trial, tc);
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = true;
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        let same = roots
            .iter()
            .any(|(r, _)| (r - w).norm() < 1e-6 * size || (r + w).norm() < 1e-6 * size);
        if !same {
            roots.push((w, c));
        }
    }
    // The three that fit best (distinct up to sign; the closed form of the 3-2-2-2 package is
    // among them when it exists): the sign and the fit choose among them later.
    roots.sort_by(|a, b| a.1.total_cmp(&b.1));
    roots.truncate(3);
    roots.into_iter().map(|(w, _)| w).collect()
}
