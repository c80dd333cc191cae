//! The posterior of the fused estimate (THEORY §8e): the joint model of THEORY §8c linearised at
//! the estimate, its information matrix block-tridiagonal in ω (cells of consecutive samples)
//! bordered by the fitted constants, and the covariance recursion that inverts it without ever
//! forming it.

use gyrofree_so3::{Mat3, Vec3};
use nalgebra::{DMatrix, SMatrix, SVector};

/// At most this many cells of consecutive samples carry ω's posterior (so its memory is bounded
/// whatever the record's length); a record with more samples has `⌈N / MAX_CELLS⌉` per cell.
pub(crate) const MAX_CELLS: usize = gyrofree_omega::fused::MAX_SMOOTH_CELLS;

/// Prior standard deviations that only keep the algebra regular where a record carries no
/// information at all (a body at rest and no rate sensor): far beyond any motion, so wherever
/// the record informs, they change nothing. (A rate channel's bias has a real prior, the
/// array file's `bias_sd`: [`RateRows::bias_var`].)
const PRIOR_OMEGA: f64 = 1e3;
const PRIOR_ALPHA_BIAS: f64 = 1e6;
const PRIOR_SYM_OFFSET: f64 = 1e6;

/// Most constants the posterior carries: the α bias, six sym-P offset components and up to seven
/// rate-channel biases.
pub(crate) const NC: usize = 16;

/// The rate rows of the joint model.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RateRows<'a> {
    /// Unit sensitive direction of each rate channel (body frame).
    pub(crate) directions: &'a [Vec3],
    /// Per reading (sample-major), whether it is below its channel's range.
    pub(crate) valid: &'a [bool],
    /// White-noise variance of each channel, (rad/s)².
    pub(crate) noise_var: &'a [f64],
    /// A-priori variance of each channel's bias, (rad/s)².
    pub(crate) bias_var: &'a [f64],
    /// Samples at the start where the body is at rest (rows ω = 0 there, with the variance of
    /// the quietest rate channel, as the estimator takes them).
    pub(crate) rest: usize,
}

/// The joint model of one record, linearised at the estimate.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Model<'a> {
    /// Sample times, s.
    pub(crate) t: &'a [f64],
    /// The estimate of ω (rad/s) the model is linearised at.
    pub(crate) omega: &'a [Vec3],
    /// Covariance of one sample's sym-P components `(xx, yy, zz, xy, xz, yz)`, (1/s²)².
    pub(crate) sym_cov: [[f64; 6]; 6],
    /// Covariance of one sample's α, (rad/s²)².
    pub(crate) alpha_cov: Mat3,
    /// The sym-P components the array observes (the others carry no row and no offset).
    pub(crate) observed: [bool; 6],
    /// Rate rows, when the array has rate sensors.
    pub(crate) rates: Option<RateRows<'a>>,
}

/// The posterior of ω over cells, and of the constants: what the per-sample standard deviations
/// and the draws of whole trajectories need.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct OmegaPosterior {
    /// Samples per cell.
    pub(crate) m: usize,
    /// The constants: the α bias (3), the observed sym-P offset components, a bias per rate
    /// channel.
    pub(crate) nc: usize,
    /// Per cell, `L_j = Σ_j⁻¹ U_j` (U the coupling to the next cell).
    pub(crate) link: Vec<Mat3>,
    /// Per cell, `Σ_j⁻¹` (ω_j's covariance given the later cells).
    pub(crate) conditional: Vec<Mat3>,
    /// Per cell, the 3 × nc block of `A⁻¹B` (row-major): how ω_j moves with the constants.
    pub(crate) x: Vec<f64>,
    /// Per cell, the marginal covariance of ω.
    pub(crate) cov: Vec<Mat3>,
    /// Covariance of the constants (nc × nc).
    pub(crate) constants: DMatrix<f64>,
    /// Its lower Cholesky factor.
    pub(crate) constants_chol: DMatrix<f64>,
}

/// `∂ sym(hat(ω)²) / ∂ω` (rows xx, yy, zz, xy, xz, yz): linear in ω.
pub(crate) fn d_of(w: &Vec3) -> [[f64; 3]; 6] {
    let (x, y, z) = (w.x, w.y, w.z);
    [
        [0.0, -2.0 * y, -2.0 * z],
        [-2.0 * x, 0.0, -2.0 * z],
        [-2.0 * x, -2.0 * y, 0.0],
        [y, x, 0.0],
        [z, 0.0, x],
        [0.0, z, y],
    ]
}

/// The inverse of a symmetric positive semi-definite matrix, regularised where it is singular
/// (a relative ridge, then the pseudo-inverse of its eigen-decomposition).
pub(crate) fn spd_inverse(m: &DMatrix<f64>) -> DMatrix<f64> {
    let s = (m + m.transpose()) * 0.5;
    if let Some(c) = s.clone().cholesky() {
        return c.inverse();
    }
    let e = s.symmetric_eigen();
    let top = e.eigenvalues.iter().copied().fold(0.0, f64::max);
    let floor = top * 1e-14;
    let inv = e.eigenvalues.map(|l| if l > floor { 1.0 / l } else { 0.0 });
    &e.eigenvectors * DMatrix::from_diagonal(&inv) * e.eigenvectors.transpose()
}

fn inverse3(m: &Mat3) -> Mat3 {
    let s = (m + m.transpose()) * 0.5;
    // The closed-form inverse where the matrix is well conditioned (its diagonal positive and
    // the determinant far from zero relative to it), else the regularised one.
    let scale = s[(0, 0)] * s[(1, 1)] * s[(2, 2)];
    if scale > 0.0
        && s.determinant() > 1e-10 * scale
        && let Some(inv) = s.try_inverse()
    {
        return inv;
    }
    match s.cholesky() {
        Some(c) => c.inverse(),
        None => {
            let d = DMatrix::from_fn(3, 3, |i, j| s[(i, j)]);
            let inv = spd_inverse(&d);
            Mat3::from_fn(|i, j| inv[(i, j)])
        }
    }
}

/// A lower-triangular square root `L` (`L Lᵀ = m`) of a symmetric positive semi-definite
/// matrix: its Cholesky factor, or where it is singular a root from its eigen-decomposition
/// (negative rounding clipped to 0).
pub(crate) fn psd_root(m: &DMatrix<f64>) -> DMatrix<f64> {
    let s = (m + m.transpose()) * 0.5;
    if let Some(c) = s.clone().cholesky() {
        return c.l();
    }
    let e = s.symmetric_eigen();
    let root = e.eigenvalues.map(|l| l.max(0.0).sqrt());
    &e.eigenvectors * DMatrix::from_diagonal(&root)
}

/// [`psd_root`] of a 3×3 (its Cholesky factor without allocating where it exists).
pub(crate) fn chol3(m: &Mat3) -> Mat3 {
    let s = (m + m.transpose()) * 0.5;
    if let Some(c) = s.cholesky() {
        return c.l();
    }
    let r = psd_root(&DMatrix::from_fn(3, 3, |i, j| s[(i, j)]));
    Mat3::from_fn(|i, j| r[(i, j)])
}

/// Per-cell sums the information needs.
#[derive(Debug, Clone, Default)]
struct CellSums {
    n: f64,
    /// Mean time of the cell's samples.
    tc: f64,
    sw: Vec3,
    sww: Mat3,
}

/// The covariance of the fused estimator's own constants `(ω₀, b, S₀)` (12×12): its fit
/// minimises `Σ_F ‖sym P_k − S₀ − hat(ω₀ + I_k − b τ_k)²‖²_F` over the fitted samples F (every
/// `stride`-th) with `I` the integral of the measured α, so besides sym P's white noise its
/// residuals carry `D_k w_k`, the integral `w` of α's noise (a random walk, correlated over the
/// whole record). Linearised: `Cov = A⁻¹ (Σ_F J_kᵀ W C_s W J_k + h² Σ_i S_i C_α S_iᵀ) A⁻¹` with
/// `J_k = [D_k, −τ_k D_k, I]`, `W` the Frobenius weights, `A = Σ_F J_kᵀ W J_k` and
/// `S_i = Σ_{k ∈ F, k > i} J_kᵀ W D_k` (a suffix sum: one backward pass). On a short record this
/// is about the joint posterior's; on a long one the random walk makes it larger, and it is what
/// the estimate carries (the smoother corrects ω, not S₀).
pub(crate) fn fit_covariance(model: &Model<'_>, stride: usize) -> SMatrix<f64, 12, 12> {
    let n = model.t.len();
    let h = if n > 1 {
        (model.t[n - 1] - model.t[0]) / (n - 1) as f64
    } else {
        0.0
    };
    let wf = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1.0, 1.0, 1.0, 2.0, 2.0, 2.0]));
    let cs = SMatrix::<f64, 6, 6>::from_fn(|i, j| model.sym_cov[i][j]);
    let wcw = wf * cs * wf;
    let ca = model.alpha_cov;
    // JᵀVJ for J = [D, −τD, I] and a weight V, from VD and DᵀVD.
    let add = |acc: &mut SMatrix<f64, 12, 12>, dvd: &Mat3, vd: &SMatrix<f64, 6, 3>, tau: f64| {
        let mut blk = |r: usize, c: usize, m: &Mat3| {
            let mut v = acc.fixed_view_mut::<3, 3>(r, c);
            v += m;
        };
        blk(0, 0, dvd);
        blk(0, 3, &(dvd * -tau));
        blk(3, 0, &(dvd * -tau));
        blk(3, 3, &(dvd * (tau * tau)));
        let vdt = vd.transpose();
        let mut v = acc.fixed_view_mut::<3, 6>(0, 6);
        v += vdt;
        let mut v = acc.fixed_view_mut::<3, 6>(3, 6);
        v -= vdt * tau;
        let mut v = acc.fixed_view_mut::<6, 3>(6, 0);
        v += vd;
        let mut v = acc.fixed_view_mut::<6, 3>(6, 3);
        v -= vd * tau;
    };
    let (mut a, mut white, mut walk) = (
        SMatrix::<f64, 12, 12>::zeros(),
        SMatrix::<f64, 12, 12>::zeros(),
        SMatrix::<f64, 12, 12>::zeros(),
    );
    let fitted = n.div_ceil(stride.max(1)) as f64;
    {
        let mut v = a.fixed_view_mut::<6, 6>(6, 6);
        v += wf * fitted;
        let mut v = white.fixed_view_mut::<6, 6>(6, 6);
        v += wcw * fitted;
    }
    let mut suffix = SMatrix::<f64, 12, 3>::zeros();
    let stride = stride.max(1);
    // The walk's sum `Σ_i S_i C_α S_iᵀ` is taken once per WALK_BLOCK samples (S changes by one
    // term per sample: the error is of order WALK_BLOCK/N).
    let mut pending = 0.0;
    for k in (0..n).rev() {
        pending += 1.0;
        if pending >= WALK_BLOCK || k == 0 {
            let sc = suffix * ca;
            walk += sc * suffix.transpose() * pending;
            pending = 0.0;
        }
        if k % stride == 0 {
            let d = d_of(&model.omega[k]);
            let dm = SMatrix::<f64, 6, 3>::from_fn(|r, c| d[r][c]);
            let tau = model.t[k] - model.t[0];
            let wd = wf * dm;
            let dwd = dm.transpose() * wd;
            add(&mut a, &dwd, &wd, tau);
            let vd = wcw * dm;
            add(&mut white, &(dm.transpose() * vd), &vd, tau);
            // J_kᵀ W D_k.
            let mut v = suffix.fixed_view_mut::<3, 3>(0, 0);
            v += dwd;
            let mut v = suffix.fixed_view_mut::<3, 3>(3, 0);
            v -= dwd * tau;
            let mut v = suffix.fixed_view_mut::<6, 3>(6, 0);
            v += wd;
        }
    }
    let ai = {
        let d = DMatrix::from_fn(12, 12, |i, j| a[(i, j)]);
        let inv = spd_inverse(&d);
        SMatrix::<f64, 12, 12>::from_fn(|i, j| inv[(i, j)])
    };
    ai * (white + walk * (h * h)) * ai
}

/// Samples per evaluation of the random walk's sum in [`fit_covariance`].
const WALK_BLOCK: f64 = 8.0;

/// Builds the posterior of `model`: the information over cells, then one forward elimination
/// and one backward recursion (O(cells · nc²) operations, O(cells · nc) memory). `fitted`, when
/// given, is the covariance of the estimator's own α bias and sym-P offset (9×9, complete arrays
/// without rate sensors: [`fit_covariance`]'s last nine rows and columns), which then replaces
/// the joint posterior's for them: the estimate carries its fit's errors.
pub(crate) fn posterior(model: &Model<'_>, fitted: Option<&DMatrix<f64>>) -> OmegaPosterior {
    // The recursion in fixed-size blocks just wide enough for the constants (9: no rate sensor
    // on a complete array), padded with zeros.
    let ns = model.observed.iter().filter(|&&o| o).count();
    let r = model.rates.map_or(0, |g| g.directions.len());
    match 3 + ns + r {
        0..=9 => posterior_in::<9>(model, fitted),
        10..=12 => posterior_in::<12>(model, fitted),
        _ => posterior_in::<NC>(model, fitted),
    }
}

/// A cell's `3 × N` block of the recursion.
type Row<const N: usize> = SMatrix<f64, 3, N>;
/// The constants' `N × N` block.
type Square<const N: usize> = SMatrix<f64, N, N>;

/// The sym rows' weight `W` (the inverse of the observed components' covariance), the unit
/// blocks `D_i` (D linear in ω: `D(ω) = Σ ω_i D_i`, observed rows) and `M_il = D_iᵀ W D_l`.
fn sym_weight(
    model: &Model<'_>,
    obs: &[usize],
) -> (DMatrix<f64>, Vec<DMatrix<f64>>, [[Mat3; 3]; 3]) {
    let ns = obs.len();
    let w = spd_inverse(&DMatrix::from_fn(ns, ns, |a, b| {
        model.sym_cov[obs[a]][obs[b]]
    }));
    let d_unit: Vec<DMatrix<f64>> = (0..3)
        .map(|i| {
            let d = d_of(&Vec3::from_fn(|k, _| if k == i { 1.0 } else { 0.0 }));
            DMatrix::from_fn(ns, 3, |a, c| d[obs[a]][c])
        })
        .collect();
    let mut mil = [[Mat3::zeros(); 3]; 3];
    for i in 0..3 {
        for l in 0..3 {
            let p = d_unit[i].transpose() * &w * &d_unit[l];
            mil[i][l] = Mat3::from_fn(|a, b| p[(a, b)]);
        }
    }
    (w, d_unit, mil)
}

/// Per cell of `m` samples: sums of ω, ωωᵀ, its mean time, and per rate channel (the first
/// `r`) its valid readings.
fn cell_sums(model: &Model<'_>, m: usize, cells: usize, r: usize) -> (Vec<CellSums>, Vec<f64>) {
    let mut sums = vec![CellSums::default(); cells];
    let mut counts = vec![0.0; cells * r];
    for (k, (w_k, &t_k)) in model.omega.iter().zip(model.t).enumerate() {
        let c = &mut sums[k / m];
        c.n += 1.0;
        c.tc += t_k;
        c.sw += w_k;
        c.sww += w_k * w_k.transpose();
        if let Some(g) = model.rates {
            for i in 0..r {
                if g.valid[k * r + i] {
                    counts[(k / m) * r + i] += 1.0;
                }
            }
        }
    }
    for c in &mut sums {
        c.tc /= c.n.max(1.0);
    }
    (sums, counts)
}

/// The constants' own block (priors, the offset's rows over all `n` samples, the rate biases'
/// priors and rows, `rate_w` their weights), padded to N.
fn constants_block<const N: usize>(
    model: &Model<'_>,
    (n, ns, r): (usize, usize, usize),
    w: &DMatrix<f64>,
    counts: &[f64],
    rate_w: &[f64],
) -> Square<N> {
    let cells = counts.len().checked_div(r).unwrap_or(0);
    let mut s = Square::<N>::zeros();
    for i in 0..3 {
        s[(i, i)] += PRIOR_ALPHA_BIAS.powi(-2);
    }
    for a in 0..ns {
        s[(3 + a, 3 + a)] += PRIOR_SYM_OFFSET.powi(-2);
        for b in 0..ns {
            s[(3 + a, 3 + b)] += n as f64 * w[(a, b)];
        }
    }
    for i in 0..r {
        let total: f64 = (0..cells).map(|j| counts[j * r + i]).sum();
        let prior = model.rates.map_or(1.0, |g| g.bias_var[i]);
        s[(3 + ns + i, 3 + ns + i)] += 1.0 / prior.max(f64::MIN_POSITIVE) + total * rate_w[i];
    }
    s
}

/// The forward elimination's results per cell: `Σ_j⁻¹`, the coupling `U_j` to the next cell
/// and `y_j` (the constants' block of the cell after elimination).
struct Forward<const N: usize> {
    sig_inv: Vec<Mat3>,
    upper: Vec<Mat3>,
    y: Vec<Row<N>>,
}

/// The constants' covariance from their information `s_nc`; where the estimator's own fit
/// (`fitted`, its α bias and sym-P offset) errs more than the joint posterior says, the fit's
/// matrix replaces the joint one for them: the estimate carries its fit's errors.
fn constants_covariance(s_nc: &DMatrix<f64>, fitted: Option<&DMatrix<f64>>) -> DMatrix<f64> {
    let nc = s_nc.nrows();
    let mut constants = spd_inverse(s_nc);
    if let Some(f) = fitted.filter(|f| f.nrows() <= nc) {
        let d = f.nrows();
        // The fit's errors are not smaller than the joint posterior's: keep, per constant, the
        // larger (the fit's matrix where it dominates).
        let joint = constants.view((0, 0), (d, d)).trace();
        if f.trace() > joint {
            constants.view_mut((0, 0), (d, d)).copy_from(f);
            for i in 0..d {
                for j in d..nc {
                    constants[(i, j)] = 0.0;
                    constants[(j, i)] = 0.0;
                }
            }
        }
    }
    constants
}

/// [`posterior`] with the cells' blocks `3 × N` and the constants' `N × N` (N ≥ their number,
/// at most [`NC`]).
fn posterior_in<const N: usize>(
    model: &Model<'_>,
    fitted: Option<&DMatrix<f64>>,
) -> OmegaPosterior {
    let n = model.t.len();
    let m = n.div_ceil(MAX_CELLS).max(1);
    let cells = n.div_ceil(m);
    let obs: Vec<usize> = (0..6).filter(|&i| model.observed[i]).collect();
    let ns = obs.len();
    // Rate channels beyond the constants' room (more than N − 3 − ns of them) count with known
    // biases: their rows still inform ω.
    let r_all = model.rates.map_or(0, |g| g.directions.len());
    let r = r_all.min(N - 3 - ns);
    let nc = 3 + ns + r;
    let (w, d_unit, mil) = sym_weight(model, &obs);
    let (sums, counts) = cell_sums(model, m, cells, r);
    let rate_w: Vec<f64> = (0..r)
        .map(|i| {
            let v = model.rates.map_or(1.0, |g| g.noise_var[i]);
            1.0 / v.max(f64::MIN_POSITIVE)
        })
        .collect();
    let mut s = constants_block::<N>(model, (n, ns, r), &w, &counts, &rate_w);
    let fw = forward::<N>(
        model,
        (m, ns, r),
        (&w, &d_unit, &mil),
        (&sums, &counts, &rate_w),
        &mut s,
    );
    let constants = constants_covariance(&DMatrix::from_fn(nc, nc, |i, j| s[(i, j)]), fitted);
    let constants_chol = psd_root(&constants);
    let cov_c = Square::<N>::from_fn(|i, j| {
        if i < nc && j < nc {
            constants[(i, j)]
        } else {
            0.0
        }
    });
    let (link, cov, x) = backward::<N>(&fw, &cov_c, nc);
    OmegaPosterior {
        m,
        nc,
        link,
        conditional: fw.sig_inv,
        x,
        cov,
        constants,
        constants_chol,
    }
}

/// Forward elimination over the cells: `Σ_j`, `y_j = B_j − U_{j−1}ᵀ Σ_{j−1}⁻¹ y_{j−1}`, and the
/// constants' block `s` reduced to `S = E − Σ y_jᵀ Σ_j⁻¹ y_j`. Each cell's rows: its prior and
/// rest, the sym rows (`M_il` over its ΣωωᵀΣ, the offset's columns through `D(Σω)ᵀ W`), the rate
/// rows, and the increment rows between cell centres `h Σ (α + b) = ω_{j+1} − ω_j + T b` (noise
/// `T h C_α`).
fn forward<const N: usize>(
    model: &Model<'_>,
    (m, ns, r): (usize, usize, usize),
    (w, d_unit, mil): (&DMatrix<f64>, &[DMatrix<f64>], &[[Mat3; 3]; 3]),
    (sums, counts, rate_w): (&[CellSums], &[f64], &[f64]),
    s: &mut Square<N>,
) -> Forward<N> {
    let n = model.t.len();
    let cells = sums.len();
    let h = if n > 1 {
        (model.t[n - 1] - model.t[0]) / (n - 1) as f64
    } else {
        1.0
    };
    // The rest's rows ω = 0 per cell: the samples of the cell in the rest, over their variance.
    let rest_info = |j: usize| {
        model.rates.map_or(0.0, |g| {
            let inside = g.rest.saturating_sub(j * m).min(m) as f64;
            let var = g
                .noise_var
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
                .max(f64::MIN_POSITIVE);
            inside / var
        })
    };
    // D(Σω)ᵀ W for the offset's columns: linear in Σω, so three 3 × ns blocks.
    let dw_unit: Vec<SMatrix<f64, 3, 6>> = d_unit
        .iter()
        .map(|d| {
            let p = d.transpose() * w;
            SMatrix::<f64, 3, 6>::from_fn(|a, b| if b < ns { p[(a, b)] } else { 0.0 })
        })
        .collect();
    let alpha_info = inverse3(&model.alpha_cov);
    let increment = |j: usize| {
        let tj = sums[j + 1].tc - sums[j].tc;
        (tj, alpha_info / (tj * h).max(f64::MIN_POSITIVE))
    };
    let mut sig_inv: Vec<Mat3> = Vec::with_capacity(cells);
    let mut upper: Vec<Mat3> = Vec::with_capacity(cells);
    let mut y: Vec<Row<N>> = Vec::with_capacity(cells);
    let mut prev: Option<(f64, Mat3)> = None;
    for (j, c) in sums.iter().enumerate() {
        let mut diag = Mat3::identity() * (PRIOR_OMEGA.powi(-2) + rest_info(j));
        for (i, row) in mil.iter().enumerate() {
            for (l, m_il) in row.iter().enumerate() {
                diag += m_il * c.sww[(i, l)];
            }
        }
        let mut cross = Row::<N>::zeros();
        let dws = dw_unit[0] * c.sw[0] + dw_unit[1] * c.sw[1] + dw_unit[2] * c.sw[2];
        for a in 0..3 {
            for b in 0..ns {
                cross[(a, 3 + b)] = dws[(a, b)];
            }
        }
        if let Some(g) = model.rates {
            for i in 0..r {
                let k = counts[j * r + i] * rate_w[i];
                let nv = g.directions[i];
                diag += nv * nv.transpose() * k;
                for a in 0..3 {
                    cross[(a, 3 + ns + i)] += nv[a] * k;
                }
            }
        }
        if let Some((tp, qp)) = prev {
            diag += qp;
            let mut v = cross.fixed_view_mut::<3, 3>(0, 0);
            v += qp * tp;
        }
        let next = (j + 1 < cells).then(|| increment(j));
        if let Some((tj, qj)) = next {
            diag += qj;
            let mut v = cross.fixed_view_mut::<3, 3>(0, 0);
            v -= qj * tj;
            let mut v = s.fixed_view_mut::<3, 3>(0, 0);
            v += qj * (tj * tj);
        }
        if j > 0 {
            let u = upper[j - 1];
            let g: Mat3 = u.transpose() * sig_inv[j - 1];
            diag -= g * u;
            cross -= g * y[j - 1];
        }
        let si = inverse3(&diag);
        *s -= cross.transpose() * si * cross;
        y.push(cross);
        sig_inv.push(si);
        upper.push(next.map_or(Mat3::zeros(), |(_, q)| -q));
        prev = next;
    }
    Forward { sig_inv, upper, y }
}

/// Backward: `x_j = Σ_j⁻¹ (y_j − U_j x_{j+1})`, `G_j = Σ_j⁻¹ + L_j G_{j+1} L_jᵀ`, and
/// `Cov ω_j = G_j + x_j Cov(c) x_jᵀ`: per cell the link `L_j`, the covariance and `x_j` (row
/// major, `3 × nc`).
fn backward<const N: usize>(
    fw: &Forward<N>,
    cov_c: &Square<N>,
    nc: usize,
) -> (Vec<Mat3>, Vec<Mat3>, Vec<f64>) {
    let Forward { sig_inv, upper, y } = fw;
    let cells = sig_inv.len();
    let mut link = vec![Mat3::zeros(); cells];
    let mut cov = vec![Mat3::zeros(); cells];
    let mut x = vec![0.0; cells * 3 * nc];
    let mut g_next = Mat3::zeros();
    let mut x_next = Row::<N>::zeros();
    for j in (0..cells).rev() {
        let si = sig_inv[j];
        let l = si * upper[j];
        let rhs = if j + 1 < cells {
            y[j] - upper[j] * x_next
        } else {
            y[j]
        };
        let xj = si * rhs;
        let g = if j + 1 < cells {
            si + l * g_next * l.transpose()
        } else {
            si
        };
        cov[j] = g + xj * cov_c * xj.transpose();
        for a in 0..3 {
            for b in 0..nc {
                x[j * 3 * nc + a * nc + b] = xj[(a, b)];
            }
        }
        link[j] = l;
        g_next = g;
        x_next = xj;
    }
    (link, cov, x)
}
