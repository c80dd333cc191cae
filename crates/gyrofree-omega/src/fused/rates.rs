//! Angular-rate rows in the fused estimator's smoother (THEORY §4c): a gyroscope channel with
//! direction `n` reads `n·ω + b_g + e` (a constant bias `b_g` per channel, white noise of
//! variance `σ_g²`) where it is not saturated, and nothing where it is.
//!
//! The smoother's state becomes `x = [δ; β; b_g]`: `δ = ω − ω_fit` as before, a correction `β`
//! of the fit's α bias that the rate rows make observable (`δ` then drifts by `−β Δt` between
//! cells), and one bias `b_g` per rate channel, both constant. The fit's sym-P offset is kept
//! (refining it, in the state or by coordinate descent, did not help: THEORY §4c). Per cell the rate rows enter through exact sufficient statistics — for
//! channel `i`, the count `cᵢ` of its valid samples and `Sᵢ = Σ (rᵢ − nᵢ·ω_fit)` over them — so
//! the information they add is `Σᵢ cᵢ/σᵢ² hᵢhᵢᵀ` and the step's right-hand side
//! `Σᵢ (Sᵢ − cᵢ hᵢ·x)/σᵢ² hᵢ`, `hᵢ = [nᵢ; eᵢ]`. The sym-P rows act on `δ` exactly as in the
//! accelerometer-only smoother. Both filters start from `δ = 0` with a broad prior (the fit's
//! ω(0) may be off by more than the accelerometer-only prior allows once a gyroscope can tell)
//! and from `b_g = 0` with each channel's bias prior ([`RateInput::bias_var`]: a weak array
//! cannot move a bias by more than it knows); their combination counts every measurement once.
//! On the samples of a rest at the start ([`RateInput::rest`]) rows `ω = 0` measure the biases.
//!
//! Observability: `δ` and `b_g` enter a rate row only as `n·δ + b_g`; they separate through the
//! sym-P rows (which fix ω absolutely where |ω| is large, up to its sign) and the α increments
//! that carry that knowledge along the record, and through a rest. A record with no motion and
//! no rest leaves the rate biases at their prior; a saturated channel adds nothing, and the estimate bridges
//! its interval from the array.

use super::{
    Cell, CellMoments, Fitted, FusedWorkspace, MAX_STEP_SIGMA, NoiseLevels, OmegaError, Vec3,
    check_len,
};
use nalgebra::{DMatrix, DVector};

/// Angular-rate readings for the fused estimator, one row of `R` values per sample.
#[derive(Debug, Clone, Copy)]
pub struct RateInput<'a> {
    /// Unit sensing direction of each rate channel (body frame), `R` of them.
    pub directions: &'a [Vec3],
    /// The readings, sample-major (`values[k·R + i]`), rad/s, gains and offsets applied.
    pub values: &'a [f64],
    /// Whether each reading carries information (`false` where the channel is saturated),
    /// sample-major like `values`.
    pub valid: &'a [bool],
    /// White-noise variance of each channel, (rad/s)².
    pub noise_var: &'a [f64],
    /// A-priori variance of each channel's bias, (rad/s)²: what is known of it before the
    /// record (the array file's `bias_sd`, squared).
    pub bias_var: &'a [f64],
    /// Samples at the start of the record where the body is known to be at rest (ω = 0 there;
    /// 0 when it is not known to be): there the rate readings measure the biases.
    pub rest: usize,
}

impl RateInput<'_> {
    /// Rate channels per sample.
    #[must_use]
    pub fn channels(&self) -> usize {
        self.directions.len()
    }

    /// Checks the layout against `n` samples.
    ///
    /// # Errors
    /// [`OmegaError::LengthMismatch`] for slices that do not hold `n` rows of `R`.
    pub fn check(&self, n: usize) -> Result<(), OmegaError> {
        let r = self.channels();
        check_len("rate readings", n * r, self.values.len())?;
        check_len("rate validity", n * r, self.valid.len())?;
        check_len("rate noise", r, self.noise_var.len())?;
        check_len("rate bias variance", r, self.bias_var.len())
    }
}

/// At most this many triples estimate a rate channel's noise ([`rate_noise`]): the fused
/// estimator's budget for a noise level, as for sym P and α.
pub const RATE_NOISE_SAMPLES: usize = super::noise::NOISE_SAMPLES;

/// Prior standard deviation of the correction δ when rate rows are present, rad/s: far wider
/// than any fit's error of ω(0), so the gyroscope, not the prior, decides.
const RATE_PRIOR_OMEGA: f64 = 10.0;

/// The smallest standard deviation of a sym-P component and of a rate channel taken by the
/// smoother with rate rows, relative to the record's largest |ω|² and |reading|.
const RELATIVE_FLOOR: f64 = 1e-6;

/// The first pass's sums of one rate channel over one smoother cell, relative to the cell's
/// first sample as [`CellMoments`] takes them: valid samples `c`, `Σ r`, `Σ u`, `Σ τ′`
/// (`u = I − I_ref`, `τ′ = t − t_ref`), so that once the fit is known
/// `Σ (r − n·ω_fit) = Σ r − n·(c f_ref + Σ u − b Σ τ′)` without another pass.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct RateMoments {
    c: f64,
    r: f64,
    u: Vec3,
    tau: f64,
}

/// Adds sample `j` of the rates (its `I` and time given) to the cell moments `m` (one per rate
/// channel, the current cell's).
#[inline]
pub(super) fn add_rate_sample(
    m: &mut [RateMoments],
    rates: &RateInput<'_>,
    j: usize,
    cell: &CellMoments,
    i: &Vec3,
    t: f64,
) {
    let r = m.len();
    let (u, tau) = (i - cell.i_ref, t - cell.t_ref);
    for (ch, slot) in m.iter_mut().enumerate() {
        if rates.valid[j * r + ch] {
            slot.c += 1.0;
            slot.r += rates.values[j * r + ch];
            slot.u += u;
            slot.tau += tau;
        }
    }
}

/// The per-cell sums of the rate rows, `(count, Σ (r − n·ω_fit))` per channel, cell-major, for
/// the smoother's cells merged `group` at a time ([`merge_cells`]), from the first pass's
/// moments (`moments`: one [`CellMoments`] per smoother cell, `rate_moments`: R per cell).
pub(super) fn rate_cells(
    rates: &RateInput<'_>,
    moments: &[CellMoments],
    rate_moments: &[RateMoments],
    fitted: &Fitted,
    group: usize,
    out: &mut Vec<(f64, f64)>,
) {
    let r = rates.channels();
    let nc = moments.len().div_ceil(group.max(1));
    out.clear();
    out.resize(nc * r, (0.0, 0.0));
    for (c, mo) in moments.iter().enumerate() {
        let f_ref = fitted.omega(&mo.i_ref, mo.t_ref);
        for i in 0..r {
            let m = rate_moments[c * r + i];
            let n = rates.directions[i];
            let slot = &mut out[(c / group.max(1)) * r + i];
            slot.0 += m.c;
            slot.1 += m.r - n.dot(&(f_ref * m.c + m.u - fitted.b * m.tau));
        }
    }
}

/// Offset of `β` and `b_g` in the augmented state.
const BETA: usize = 3;
const BIAS: usize = 6;

/// One measurement update of the augmented state `x` with prior covariance `p` by a cell's
/// sym-P rows (variance `r`, on `δ` as in the accelerometer-only smoother) and rate rows
/// (`sums`, one `(count, Σ residual)` per channel), in information form (Gauss–Newton at `x`
/// for the sym-P rows, exact for the linear rate rows). Returns `(x⁺, P⁺, Λ⁺, P⁻¹)`.
fn update_rates(
    x: &DVector<f64>,
    p: &DMatrix<f64>,
    cell: &Cell,
    r: f64,
    sums: &[(f64, f64)],
    rates: &RateInput<'_>,
    rest: Option<(f64, Vec3, f64)>,
) -> (DVector<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let dim = x.len();
    // Covariances and information matrices are symmetric positive definite: Cholesky.
    let Some(p_inv) = p.clone().cholesky().map(|c| c.inverse()) else {
        return (
            x.clone(),
            p.clone(),
            DMatrix::zeros(dim, dim),
            DMatrix::zeros(dim, dim),
        );
    };
    let d = Vec3::new(x[0], x[1], x[2]);
    let (hh, hr) = cell.normal(&d);
    let mut lambda = p_inv.clone();
    let mut v = DVector::zeros(dim);
    for a in 0..3 {
        v[a] = hr[a] / r;
        for b in 0..3 {
            lambda[(a, b)] += hh[(a, b)] / r;
        }
    }
    for (i, &(count, sum)) in sums.iter().enumerate() {
        if count == 0.0 {
            continue;
        }
        let w = 1.0 / rates.noise_var[i];
        let n = rates.directions[i];
        let mut h = DVector::zeros(dim);
        h[0] = n.x;
        h[1] = n.y;
        h[2] = n.z;
        h[BIAS + i] = 1.0;
        let predicted = h.dot(x);
        lambda += &h * h.transpose() * (count * w);
        v += &h * ((sum - count * predicted) * w);
    }
    if let Some((count, mean_fit, var)) = rest {
        // `count` rows `fₖ + δ = 0`: in least squares, `δ = −mean f` with weight count / var.
        for a in 0..3 {
            lambda[(a, a)] += count / var;
            v[a] += (-mean_fit[a] - x[a]) * count / var;
        }
    }
    let Some(p_new) = lambda.clone().cholesky().map(|c| c.inverse()) else {
        return (x.clone(), p.clone(), p_inv.clone(), p_inv);
    };
    let mut step = &p_new * &v;
    // The sym-P rows are quadratic in ω: limit the step to MAX_STEP_SIGMA prior standard
    // deviations (Mahalanobis), as the accelerometer-only smoother does.
    let m = step.dot(&(&p_inv * &step)).max(0.0).sqrt();
    if m > MAX_STEP_SIGMA {
        step *= MAX_STEP_SIGMA / m;
    }
    let p_sym = (&p_new + p_new.transpose()) * 0.5;
    (x + step, p_sym, lambda, p_inv)
}

/// `F P Fᵀ` for the step between cells `Δt` apart (`δ ← δ − Δt β`), `sign` −1 forward and +1
/// backward, plus the process noise `q` on `δ`.
fn propagate(p: &mut DMatrix<f64>, x: &mut DVector<f64>, dt: f64, q: f64, sign: f64) {
    let k = sign * dt;
    let dim = x.len();
    for a in 0..3 {
        x[a] += k * x[BETA + a];
    }
    // Rows then columns: P ← F P, then P ← P Fᵀ.
    for a in 0..3 {
        for c in 0..dim {
            let v = p[(BETA + a, c)];
            p[(a, c)] += k * v;
        }
    }
    for a in 0..3 {
        for rr in 0..dim {
            let v = p[(rr, BETA + a)];
            p[(rr, a)] += k * v;
        }
    }
    for a in 0..3 {
        p[(a, a)] += q;
    }
}

/// The two-filter smoother of [`filter`] with the rate rows: state `[δ; β; b_g]`, the
/// corrections `δ` into `ws.corr` (ω = ω_fit + δ at the cell centre), the smoothed rate
/// biases (rad/s, one per channel) returned and their posterior standard deviations into `sds`
/// (the a-priori ones where the smoother's information cannot be inverted).
pub(super) fn filter_rates(
    t: &[f64],
    noise: &NoiseLevels,
    ws: &mut FusedWorkspace,
    rates: &RateInput<'_>,
    sds: &mut Vec<f64>,
) -> Vec<f64> {
    let nr = rates.channels();
    let dim = BIAS + nr;
    let cells = &ws.cells;
    let sums = &ws.rate_sums;
    let nc = cells.len();
    // Exact readings give a sym-P variance at round-off (10⁻¹⁴ of |sym P|): against the priors
    // that is an information ratio past 10²⁴, where the inversions lose every digit. A floor of
    // 10⁻⁶ of the largest |ω|² keeps the ratio near 10¹² and costs nothing on real records.
    let w2_max = cells
        .iter()
        .map(|c| c.ff.trace() / c.n.max(1) as f64)
        .fold(0.0, f64::max);
    let r = noise.sym_var.max((RELATIVE_FLOOR * w2_max).powi(2));
    let centre = |j: usize| {
        let c = &cells[j];
        0.5 * (t[c.start] + t[c.start + c.n - 1])
    };
    let q_between = |j: usize| {
        let (a, b) = (&cells[j - 1], &cells[j]);
        let last = b.start + b.n - 1;
        let dt = (t[last] - t[a.start]) / (last - a.start) as f64;
        noise.alpha_var * dt * dt * 0.5 * (a.n + b.n) as f64
    };
    let span = (t[t.len() - 1] - t[0]).max(f64::MIN_POSITIVE);
    let mut p0 = DMatrix::zeros(dim, dim);
    for a in 0..3 {
        p0[(a, a)] = RATE_PRIOR_OMEGA * RATE_PRIOR_OMEGA;
        // An α-bias correction that drifts ω by at most the ω prior over the record.
        p0[(BETA + a, BETA + a)] = (RATE_PRIOR_OMEGA / span).powi(2);
    }
    for (a, v) in rates.bias_var.iter().enumerate() {
        p0[(BIAS + a, BIAS + a)] = *v;
    }
    // At rest ω = 0: rows `f + δ = 0` on each sample of a cell that lies in the rest, with the
    // variance of the quietest rate channel (the rest is known to that precision, no better).
    let rest_var = rates
        .noise_var
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(r.sqrt() * f64::EPSILON);
    let rest = |j: usize| {
        let c = &cells[j];
        (c.linear.is_none() && c.start + c.n <= rates.rest).then(|| (c.n as f64, c.f / c.n as f64))
    };
    sds.clear();
    sds.extend(rates.bias_var.iter().map(|v| v.sqrt()));
    let cell_sums = |j: usize| &sums[j * nr..(j + 1) * nr];
    let mut forward: Vec<(DVector<f64>, DMatrix<f64>)> = Vec::with_capacity(nc);
    let (mut x, mut p) = (DVector::zeros(dim), p0.clone());
    for (j, cell) in cells.iter().enumerate() {
        if j > 0 {
            propagate(
                &mut p,
                &mut x,
                centre(j) - centre(j - 1),
                q_between(j),
                -1.0,
            );
        }
        let at_rest = rest(j).map(|(c, f)| (c, f, rest_var));
        let (xn, pn, lambda, _) = update_rates(&x, &p, cell, r, cell_sums(j), rates, at_rest);
        (x, p) = (xn, pn);
        forward.push((x.clone(), lambda));
    }
    ws.corr.clear();
    ws.corr_info.clear();
    ws.corr.resize(nc, Vec3::zeros());
    let mut biases = vec![0.0; nr];
    let (mut xb, mut pb) = (DVector::zeros(dim), p0);
    for j in (0..nc).rev() {
        let (xf, lf) = &forward[j];
        let at_rest = rest(j).map(|(c, f)| (c, f, rest_var));
        let (xn, pn, _, lb) = update_rates(&xb, &pb, &cells[j], r, cell_sums(j), rates, at_rest);
        let combined = (lf + &lb).cholesky();
        let xs = match &combined {
            Some(c) => c.solve(&(lf * xf + &lb * &xb)),
            None => xf.clone(),
        };
        ws.corr[j] = Vec3::new(xs[0], xs[1], xs[2]);
        if j == 0 {
            biases.copy_from_slice(&xs.as_slice()[BIAS..]);
            if let Some(c) = &combined {
                let cov = c.inverse();
                sds.clear();
                sds.extend((BIAS..dim).map(|a| cov[(a, a)].max(0.0).sqrt()));
            }
        }
        if j > 0 {
            (xb, pb) = (xn, pn);
            propagate(
                &mut pb,
                &mut xb,
                centre(j) - centre(j - 1),
                q_between(j),
                1.0,
            );
        }
    }
    biases
}

/// The white-noise variance of each rate channel from its valid readings: the median of squared
/// second differences over (at most 2000 evenly spaced) triples of consecutive valid samples,
/// over 6 (white noise), floored
/// at 10⁻⁶ of the channel's largest |reading|, squared (exact readings would
/// otherwise outweigh every other row by 10²⁴). Channels with fewer than three
/// consecutive valid samples get the floor of all channels.
#[must_use]
pub fn rate_noise(values: &[f64], valid: &[bool], channels: usize) -> Vec<f64> {
    use gyrofree_stats::MEDIAN_CHI2_1;
    let n = values.len().checked_div(channels).unwrap_or(0);
    let mut d2 = Vec::new();
    (0..channels)
        .map(|i| {
            d2.clear();
            let at = |s: usize| s * channels + i;
            let top = (0..n).map(|k| values[at(k)].abs()).fold(0.0f64, f64::max);
            // At most RATE_NOISE_SAMPLES evenly spaced triples: the median of 2000 χ²₁ draws is within
            // a few per cent of its value.
            let step = n.div_ceil(RATE_NOISE_SAMPLES).max(1);
            for k in (1..n.saturating_sub(1)).step_by(step) {
                if valid[at(k - 1)] && valid[at(k)] && valid[at(k + 1)] {
                    let d = values[at(k + 1)] - 2.0 * values[at(k)] + values[at(k - 1)];
                    d2.push(d * d);
                }
            }
            let floor = (RELATIVE_FLOOR * top).powi(2).max(f64::MIN_POSITIVE);
            if d2.is_empty() {
                return floor;
            }
            (gyrofree_stats::median(&mut d2) / (6.0 * MEDIAN_CHI2_1)).max(floor)
        })
        .collect()
}

/// The smoother with rate rows works on at most this many cells: consecutive smoother cells are
/// merged (their sums add), so its cost stays small next to the record's passes.
pub(super) const MAX_RATE_CELLS: usize = 2048;

/// How many consecutive smoother cells [`merge_cells`] merges into one.
pub(super) fn merge_group(cells: &[Cell]) -> usize {
    if cells.iter().any(|c| c.linear.is_some()) {
        1
    } else {
        cells.len().div_ceil(MAX_RATE_CELLS).max(1)
    }
}

/// Merges consecutive cells [`merge_group`] at a time, so that at most [`MAX_RATE_CELLS`] remain:
/// every sum of a cell is over its samples, so a merged cell's sums are the sums of its parts
/// (partial arrays' linear cells are left as they are).
pub(super) fn merge_cells(cells: &mut Vec<Cell>) {
    let g = merge_group(cells);
    if g == 1 {
        return;
    }
    let merged: Vec<Cell> = cells
        .chunks(g)
        .map(|group| {
            let mut c = group[0];
            for x in &group[1..] {
                c.n += x.n;
                c.f += x.f;
                c.ff += x.ff;
                c.f3 += x.f3;
                c.z += x.z;
                c.zf += x.zf;
            }
            c
        })
        .collect();
    *cells = merged;
}
