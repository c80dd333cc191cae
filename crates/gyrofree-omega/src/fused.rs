//! The fused estimator (THEORY §4, beyond the research note): ω from the integral of skew P,
//! with ω(0), a constant α bias and a constant sym-P offset fitted so that `hat(ω)² = sym P`
//! along the whole record.
//!
//! # Method
//! With `I(t) = ∫₀ᵗ α dτ` (fourth-order rule on uniform sampling), the model is
//!
//! ```text
//! ω(t) = ω₀ + I(t) − b t                      (b: constant bias of α)
//! sym P(t) ≈ S₀ + hat(ω(t))²                  (S₀: constant symmetric offset from channel biases)
//! minimise  Σₜ ‖sym P(t) − S₀ − hat(ω(t))²‖²_F  over (ω₀, b, S₀) ∈ ℝ³ × ℝ³ × Sym₃ (12 unknowns)
//! ```
//!
//! by Levenberg–Marquardt from the two Algorithm-I seeds `±ω_I(t*)` at the sample `t*` of largest
//! `|ω|`; the better of the two minima is kept. A single sample cannot fix the sign of ω (ω and −ω
//! give the same Ω²), but a record can, as soon as α is not zero throughout: the two branches then
//! fit differently, and [`FusedFit::sign_margin`] (the cost with ω mirrored at `t*` over the best
//! cost) says by how much.
//!
//! # Assumptions
//! - channel biases are constant over the record (so the α bias and the sym-P offset are);
//! - the record is one rigid motion, sampled fast enough for the quadrature of α;
//! - α is not identically zero (otherwise the sign of a constant spin is unobservable: the margin
//!   is then ≈ 1, and the fit still returns a valid ±ω).
//!
//! The fit needs the whole record (a batch method); it uses at most
//! [`FusedOptions::max_fit_samples`] evenly spaced samples, while `I(t)` is always integrated at the
//! full rate, so long records cost O(N) plus a bounded fit.

use crate::integrate::cumulative;
use crate::{OmegaError, check_len, check_times};
use gyrofree_so3::{Mat3, Vec3, hat_squared, roots::skew_square_approx, sym};
use nalgebra::{SMatrix, SVector};

type M12 = SMatrix<f64, 12, 12>;
type V12 = SVector<f64, 12>;

/// Options of the fused estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedOptions {
    /// Fit a constant bias of α (3 unknowns).
    pub fit_alpha_bias: bool,
    /// Fit a constant offset of sym P (6 unknowns).
    pub fit_sym_offset: bool,
    /// At most this many (evenly spaced) samples enter the fit.
    pub max_fit_samples: usize,
    /// Levenberg–Marquardt iteration limit per seed.
    pub max_iterations: usize,
    /// After the fit, smooth ω with a two-filter (forward–backward) extended Kalman smoother that
    /// uses `hat(ω)² = sym P − S₀` at every sample, so integration noise does not accumulate.
    pub smooth: bool,
    /// Compute the per-sample [`FusedEstimate::quality`] (left empty when `false`).
    pub quality: bool,
}

impl Default for FusedOptions {
    fn default() -> Self {
        Self {
            fit_alpha_bias: true,
            fit_sym_offset: true,
            max_fit_samples: 20_000,
            max_iterations: 200,
            smooth: true,
            quality: true,
        }
    }
}

/// The fitted constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedFit {
    /// ω at the first sample (rad/s, body frame).
    pub omega0: Vec3,
    /// Constant bias removed from α (rad/s²).
    pub alpha_bias: Vec3,
    /// Constant offset removed from sym P (1/s²).
    pub sym_offset: Mat3,
    /// Root-mean-square residual `‖sym P − S₀ − hat(ω)²‖_F` over the fitted samples (1/s²).
    pub rms_residual: f64,
    /// Cost of the same fit with ω mirrored at the sample of largest |ω| (`ω(t*) → −ω(t*)`), over
    /// the best cost: ≫ 1 when the record fixes the sign, ≈ 1 when it cannot (α ≈ 0 throughout).
    pub sign_margin: f64,
    /// Samples used in the fit.
    pub samples_used: usize,
    /// Levenberg–Marquardt iterations of the kept branch.
    pub iterations: usize,
    /// Estimated noise std of each weighted sym-P component (1/s²), used by the smoother (0 when
    /// not smoothing).
    pub sym_noise: f64,
    /// Estimated white-noise std of α per sample (rad/s²), used by the smoother.
    pub alpha_noise: f64,
}

/// The fused estimate over a record.
#[derive(Debug, Clone, PartialEq)]
pub struct FusedEstimate {
    /// The fitted constants.
    pub fit: FusedFit,
    /// ω at every sample (rad/s).
    pub omega: Vec<Vec3>,
    /// α with the fitted bias removed (rad/s²).
    pub alpha: Vec<Vec3>,
    /// Per-sample quality: `‖sym P − S₀ − hat(ω)²‖_F / (|ω|² + rms_residual)` — about 1 or below
    /// where the record is consistent with a rigid motion, large where it is not. Empty when
    /// [`FusedOptions::quality`] is off.
    pub quality: Vec<f64>,
}

const W_OFF: f64 = std::f64::consts::SQRT_2;
/// (row, col, weight) of the 6 independent components of a symmetric matrix, weighted so the sum
/// of squares is the Frobenius norm.
const COMPONENTS: [(usize, usize, f64); 6] = [
    (0, 0, 1.0),
    (1, 1, 1.0),
    (2, 2, 1.0),
    (0, 1, W_OFF),
    (0, 2, W_OFF),
    (1, 2, W_OFF),
];

/// `d hat(ω)²_c / dω` for each component c.
fn d_hat_squared(w: &Vec3) -> [[f64; 3]; 6] {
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

struct Problem<'a> {
    t: Vec<f64>,
    s: Vec<Mat3>,
    integral: Vec<Vec3>,
    opts: &'a FusedOptions,
}

fn unpack(x: &V12) -> (Vec3, Vec3, Mat3) {
    let w0 = Vec3::new(x[0], x[1], x[2]);
    let b = Vec3::new(x[3], x[4], x[5]);
    let s0 = Mat3::new(x[6], x[9], x[10], x[9], x[7], x[11], x[10], x[11], x[8]);
    (w0, b, s0)
}

impl Problem<'_> {
    fn active(&self) -> [bool; 12] {
        let mut a = [true; 12];
        for item in a.iter_mut().take(6).skip(3) {
            *item = self.opts.fit_alpha_bias;
        }
        for item in a.iter_mut().skip(6) {
            *item = self.opts.fit_sym_offset;
        }
        a
    }

    fn cost(&self, x: &V12) -> f64 {
        let (w0, b, s0) = unpack(x);
        self.t
            .iter()
            .zip(&self.s)
            .zip(&self.integral)
            .map(|((&t, s), i)| (s - s0 - hat_squared(&(w0 + i - b * t))).norm_squared())
            .sum()
    }

    /// JᵀJ and Jᵀr at `x`, with the cost. Each residual row is `[g, −t g, −w e_c]` with
    /// `g = −w ∂hat(ω)²_c/∂ω`, so per sample only `M = Σ_c g gᵀ` (3×3), `Σ_c g r_c` and the six
    /// `g_c` are accumulated into the blocks of JᵀJ.
    fn normal_equations(&self, x: &V12) -> (M12, V12, f64) {
        let (w0, b, s0) = unpack(x);
        let mut aa = Mat3::zeros(); // Σ M
        let mut ab = Mat3::zeros(); // Σ t M
        let mut bb = Mat3::zeros(); // Σ t² M
        let mut ra = Vec3::zeros(); // Σ Σ_c g r_c
        let mut rb = Vec3::zeros(); // Σ t Σ_c g r_c
        let mut ga = [Vec3::zeros(); 6]; // Σ g_c w_c
        let mut gb = [Vec3::zeros(); 6]; // Σ t g_c w_c
        let mut rs = [0.0; 6]; // Σ w_c r_c
        let mut cost = 0.0;
        for ((&t, s), i) in self.t.iter().zip(&self.s).zip(&self.integral) {
            let w = w0 + i - b * t;
            let r = s - s0 - hat_squared(&w);
            let d = d_hat_squared(&w);
            let mut m = Mat3::zeros();
            let mut gr = Vec3::zeros();
            for (c, &(ri, ci, wt)) in COMPONENTS.iter().enumerate() {
                let rc = wt * r[(ri, ci)];
                cost += rc * rc;
                let g = Vec3::new(d[c][0], d[c][1], d[c][2]) * (-wt);
                m += g * g.transpose();
                gr += g * rc;
                ga[c] += g * wt;
                gb[c] += g * (wt * t);
                rs[c] += wt * rc;
            }
            aa += m;
            ab += m * t;
            bb += m * (t * t);
            ra += gr;
            rb += gr * t;
        }
        let mut jtj = M12::zeros();
        let mut jtr = V12::zeros();
        for i in 0..3 {
            for j in 0..3 {
                jtj[(i, j)] = aa[(i, j)];
                jtj[(i, 3 + j)] = -ab[(i, j)];
                jtj[(3 + i, j)] = -ab[(i, j)];
                jtj[(3 + i, 3 + j)] = bb[(i, j)];
            }
            jtr[i] = ra[i];
            jtr[3 + i] = -rb[i];
        }
        for c in 0..6 {
            // Row of S₀_c is −w_c: cross terms with ω₀ are −Σ g w_c, with b +Σ t g w_c.
            for k in 0..3 {
                jtj[(k, 6 + c)] = -ga[c][k];
                jtj[(6 + c, k)] = -ga[c][k];
                jtj[(3 + k, 6 + c)] = gb[c][k];
                jtj[(6 + c, 3 + k)] = gb[c][k];
            }
            let wc = COMPONENTS[c].2;
            jtj[(6 + c, 6 + c)] = wc * wc * self.t.len() as f64;
            jtr[6 + c] = -rs[c];
        }
        (jtj, jtr, cost)
    }

    /// Levenberg–Marquardt from `x`; returns the solution, its cost and the iterations.
    fn solve(&self, mut x: V12) -> (V12, f64, usize) {
        let active = self.active();
        let mut lambda = 1e-3;
        let mut cost = self.cost(&x);
        let mut iters = 0;
        for it in 0..self.opts.max_iterations {
            iters = it + 1;
            let (jtj, jtr, c) = self.normal_equations(&x);
            cost = c;
            if cost == 0.0 {
                break;
            }
            let mut improved = false;
            for _ in 0..30 {
                let mut a = jtj;
                for k in 0..12 {
                    if active[k] {
                        a[(k, k)] += lambda * jtj[(k, k)].max(1e-300);
                    } else {
                        for j in 0..12 {
                            a[(k, j)] = 0.0;
                            a[(j, k)] = 0.0;
                        }
                        a[(k, k)] = 1.0;
                    }
                }
                let mut g = -jtr;
                for k in 0..12 {
                    if !active[k] {
                        g[k] = 0.0;
                    }
                }
                let Some(step) = a.cholesky().map(|ch| ch.solve(&g)) else {
                    lambda *= 10.0;
                    continue;
                };
                let trial = x + step;
                let tc = self.cost(&trial);
                if tc.is_finite() && tc < cost {
                    let rel_change = (cost - tc) / cost;
                    x = trial;
                    cost = tc;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = true;
                    if rel_change < 1e-14 || step.norm() <= 1e-15 * x.norm() {
                        return (x, cost, iters);
                    }
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        (x, cost, iters)
    }
}

/// Runs the fused estimator over a record of `sym P` and α samples at times `t`.
///
/// # Errors
/// [`OmegaError::TooFewSamples`] below 8 samples, and the input errors of
/// [`crate::integrate::cumulative`] and of mismatched lengths or non-finite `sym P`.
///
/// # Examples
/// ```
/// use gyrofree_omega::fused::{fused, FusedOptions};
/// use gyrofree_so3::{hat, hat_squared, sym, Vec3};
/// // A body spinning with ω(t) = (30, 20 t, −10 + 5 t²): α = (0, 20, 10 t).
/// let t: Vec<f64> = (0..2001).map(|i| i as f64 * 1e-3).collect();
/// let w: Vec<Vec3> = t.iter().map(|&t| Vec3::new(30.0, 20.0 * t, -10.0 + 5.0 * t * t)).collect();
/// let a: Vec<Vec3> = t.iter().map(|&t| Vec3::new(0.0, 20.0, 10.0 * t)).collect();
/// let s: Vec<_> = w.iter().map(hat_squared).collect();
/// let est = fused(&t, &s, &a, &FusedOptions::default()).unwrap();
/// assert!((est.omega[2000] - w[2000]).norm() < 1e-6 * w[2000].norm());
/// ```
pub fn fused(
    t: &[f64],
    sym_p: &[Mat3],
    alpha: &[Vec3],
    opts: &FusedOptions,
) -> Result<FusedEstimate, OmegaError> {
    let n = t.len();
    if n < 8 {
        return Err(OmegaError::TooFewSamples {
            method: "the fused estimator",
            needed: 8,
            found: n,
        });
    }
    check_times(t)?;
    check_len("sym P", n, sym_p.len())?;
    for (i, s) in sym_p.iter().enumerate() {
        if s.iter().any(|x| !x.is_finite()) {
            return Err(OmegaError::NonFinite {
                index: i,
                what: "sym P",
            });
        }
    }
    let integral = cumulative(t, alpha)?;
    let t0 = t[0];
    let stride = n.div_ceil(opts.max_fit_samples.max(8));
    let idx: Vec<usize> = (0..n).step_by(stride).collect();
    let problem = Problem {
        t: idx.iter().map(|&i| t[i] - t0).collect(),
        s: idx.iter().map(|&i| sym(&sym_p[i])).collect(),
        integral: idx.iter().map(|&i| integral[i]).collect(),
        opts,
    };
    // Seeds: Algorithm I at the sample of largest |ω|, both signs.
    let (best_i, best) = idx
        .iter()
        .map(|&i| (i, skew_square_approx(&sym_p[i])))
        .max_by(|a, b| a.1.mu.total_cmp(&b.1.mu))
        .unwrap_or((0, skew_square_approx(&sym_p[0])));
    let seed = |sign: f64| {
        let w0 = best.omega * sign - integral[best_i];
        let mut x = V12::zeros();
        x[0] = w0.x;
        x[1] = w0.y;
        x[2] = w0.z;
        x
    };
    // The two sign branches are independent fits: one thread each.
    let mut runs = std::thread::scope(|s| {
        let h = s.spawn(|| problem.solve(seed(-1.0)));
        let plus = problem.solve(seed(1.0));
        vec![
            plus,
            h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
        ]
    });
    runs.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, cost, iterations) = runs[0];
    let (w0, b, s0) = unpack(&x);
    // Sign diagnostic: the same fit with ω mirrored at t* (ω(t*) → −ω(t*)).
    let t_star = t[best_i] - t0;
    let w_star = w0 + integral[best_i] - b * t_star;
    let w0_mirror = -w_star - integral[best_i] + b * t_star;
    let mut mirror = x;
    mirror[0] = w0_mirror.x;
    mirror[1] = w0_mirror.y;
    mirror[2] = w0_mirror.z;
    let other = problem.cost(&mirror);
    let sign_margin = if cost > 0.0 {
        other / cost
    } else if other > 0.0 {
        f64::INFINITY
    } else {
        1.0
    };
    let rms_residual = (cost / problem.t.len() as f64).sqrt();
    let alpha_c: Vec<Vec3> = alpha.iter().map(|a| a - b).collect();
    let mut omega: Vec<Vec3> = (0..n).map(|i| w0 + integral[i] - b * (t[i] - t0)).collect();
    let mut noise = None;
    if opts.smooth {
        let mut nz = NoiseLevels::estimate(&problem.s, &alpha_c);
        // The fit's own residual bounds how well the model explains sym P (quadrature, rounding):
        // never trust a single component more than that.
        nz.sym_var = nz.sym_var.max(rms_residual * rms_residual / 6.0);
        omega = smooth(t, sym_p, &s0, &omega, &nz);
        noise = Some(nz);
    }
    let quality = (0..if opts.quality { n } else { 0 })
        .map(|i| {
            let w = omega[i];
            let r = (sym(&sym_p[i]) - s0 - hat_squared(&w)).norm();
            r / (w.norm_squared() + rms_residual).max(f64::MIN_POSITIVE)
        })
        .collect();
    Ok(FusedEstimate {
        fit: FusedFit {
            omega0: w0,
            alpha_bias: b,
            sym_offset: s0,
            rms_residual,
            sign_margin,
            samples_used: problem.t.len(),
            iterations,
            sym_noise: noise.map_or(0.0, |n| n.sym_var.sqrt()),
            alpha_noise: noise.map_or(0.0, |n| n.alpha_var.sqrt()),
        },
        omega,
        alpha: alpha_c,
        quality,
    })
}

/// Noise levels of the smoother, estimated from the record itself.
#[derive(Debug, Clone, Copy, PartialEq)]
struct NoiseLevels {
    /// Variance of each Frobenius-weighted sym-P component: the approximant's residual lives in
    /// the 3-dimensional normal space of the skew squares, so `E[residual²] ≈ 3 σ²`.
    sym_var: f64,
    /// Variance of white noise in α: second differences of white noise have variance 6σ², while
    /// a smooth α contributes only O(Δt⁴).
    alpha_var: f64,
}

impl NoiseLevels {
    /// Robust (median-based) estimates: a χ²₃ variable has median ≈ 2.366 times its mean/3, and
    /// medians ignore the few samples where a real signal (an impact's onset) dominates.
    fn estimate(sym_samples: &[Mat3], alpha: &[Vec3]) -> Self {
        const MEDIAN_CHI2_3: f64 = 2.365_973_884_375_338;
        let median = |mut v: Vec<f64>| -> f64 {
            if v.is_empty() {
                return 0.0;
            }
            let mid = v.len() / 2;
            *v.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let scale = sym_samples.iter().map(|s| s.norm()).fold(0.0, f64::max);
        let r2: Vec<f64> = sym_samples
            .iter()
            .map(|s| skew_square_approx(s).residual.powi(2))
            .collect();
        let sym_var = (median(r2) / MEDIAN_CHI2_3)
            .max((1e-14 * scale).powi(2))
            .max(f64::MIN_POSITIVE);
        let amax = alpha.iter().map(|a| a.norm()).fold(0.0, f64::max);
        let d2: Vec<f64> = alpha
            .windows(3)
            .map(|w| (w[2] - w[1] * 2.0 + w[0]).norm_squared())
            .collect();
        let alpha_var = (median(d2) / (6.0 * MEDIAN_CHI2_3))
            .max((1e-14 * amax).powi(2))
            .max(f64::MIN_POSITIVE);
        Self { sym_var, alpha_var }
    }
}

/// One measurement update in information form with `z = sym P − S₀ ≈ hat(ω)²`:
///
/// ```text
/// H = ∂ hat(ω)²/∂ω (6×3, Frobenius-weighted rows),   Λ⁺ = P⁻⁻¹ + Hᵀ H / r
/// ω⁺ = ω⁻ + Λ⁺⁻¹ Hᵀ (z − hat(ω⁻)²) / r
/// ```
fn update(w: &Vec3, p: &Mat3, z: &Mat3, r: f64) -> (Vec3, Mat3) {
    let d = d_hat_squared(w);
    let h2 = hat_squared(w);
    let mut hth = Mat3::zeros();
    let mut htr = Vec3::zeros();
    for (c, &(ri, ci, wt)) in COMPONENTS.iter().enumerate() {
        let row = Vec3::new(d[c][0], d[c][1], d[c][2]) * wt;
        hth += row * row.transpose();
        htr += row * (wt * (z[(ri, ci)] - h2[(ri, ci)]));
    }
    let Some(p_inv) = p.try_inverse() else {
        return (*w, *p);
    };
    let lambda = p_inv + hth / r;
    match lambda.try_inverse() {
        Some(p_new) => {
            // Trust region: hat(ω)² is quadratic, so near ω = 0 a Gauss–Newton step can leap far
            // beyond the prior; limit it to 3 prior standard deviations (Mahalanobis).
            let mut step = p_new * htr / r;
            let m = step.dot(&(p_inv * step)).max(0.0).sqrt();
            if m > MAX_STEP_SIGMA {
                step *= MAX_STEP_SIGMA / m;
            }
            (w + step, sym(&p_new))
        }
        None => (*w, *p),
    }
}

/// Largest smoother update, in prior standard deviations.
const MAX_STEP_SIGMA: f64 = 3.0;

/// The smoother runs on at most this many grid points; longer records are smoothed on every m-th
/// sample and the correction `ω_s − ω_fit` is interpolated linearly in between (it varies on the
/// time scale of the integration noise, not of the motion).
pub const MAX_SMOOTH_POINTS: usize = 250_000;

/// Two-filter extended Kalman smoother of ω: a forward and a backward filter, each predicting with
/// the increments of the fitted ω (the fourth-order integral of the bias-corrected α; process noise
/// `σ_α² Δt²` per sample step) and updating with `hat(ω)² = sym P − S₀`, combined at every grid
/// point as `Λ_s = Λ_f + Λ_b`, `ω_s = Λ_s⁻¹(Λ_f ω_f + Λ_b ω_b)` (the backward filter's prediction,
/// so no measurement counts twice). Both start from the fitted ω with a prior covariance of 10³
/// process-noise steps.
fn smooth(t: &[f64], sym_p: &[Mat3], s0: &Mat3, fit: &[Vec3], noise: &NoiseLevels) -> Vec<Vec3> {
    let n = t.len();
    let stride = n.div_ceil(MAX_SMOOTH_POINTS).max(1);
    let mut grid: Vec<usize> = (0..n).step_by(stride).collect();
    if grid.last() != Some(&(n - 1)) {
        grid.push(n - 1);
    }
    let m = grid.len();
    let r = noise.sym_var;
    let q_between = |j: usize| {
        let (a, b) = (grid[j - 1], grid[j]);
        let dt = (t[b] - t[a]) / (b - a) as f64;
        noise.alpha_var * dt * dt * (b - a) as f64
    };
    let h_mean = (t[n - 1] - t[0]) / (n - 1).max(1) as f64;
    let p0 = Mat3::identity() * (noise.alpha_var * h_mean * h_mean * 1e3).max(f64::MIN_POSITIVE);
    let z = |k: usize| sym(&sym_p[k]) - s0;
    // The forward and backward filters are independent until they are combined: run them on two
    // threads. Each stores its estimate and information matrix at every grid point (the backward
    // one before its own measurement, so no measurement counts twice).
    let forward = || {
        let mut out: Vec<(Vec3, Mat3)> = Vec::with_capacity(m);
        let (mut w, mut p) = update(&fit[grid[0]], &p0, &z(grid[0]), r);
        out.push((w, p.try_inverse().unwrap_or_else(Mat3::zeros)));
        for j in 1..m {
            w += fit[grid[j]] - fit[grid[j - 1]];
            p += Mat3::identity() * q_between(j);
            (w, p) = update(&w, &p, &z(grid[j]), r);
            out.push((w, p.try_inverse().unwrap_or_else(Mat3::zeros)));
        }
        out
    };
    let backward = || {
        let mut out: Vec<(Vec3, Mat3)> = vec![(Vec3::zeros(), Mat3::zeros()); m];
        let (mut wb, mut pb) = (fit[n - 1], p0);
        for j in (0..m).rev() {
            out[j] = (wb, pb.try_inverse().unwrap_or_else(Mat3::zeros));
            if j > 0 {
                (wb, pb) = update(&wb, &pb, &z(grid[j]), r);
                wb -= fit[grid[j]] - fit[grid[j - 1]];
                pb += Mat3::identity() * q_between(j);
            }
        }
        out
    };
    let (fwd, bwd) = if m > 4096 {
        std::thread::scope(|s| {
            let h = s.spawn(backward);
            let f = forward();
            (f, h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
        })
    } else {
        (forward(), backward())
    };
    let corr: Vec<Vec3> = (0..m)
        .map(|j| {
            let ((wf, lf), (wb, lb)) = (fwd[j], bwd[j]);
            let smoothed = match (lf + lb).try_inverse() {
                Some(ps) => ps * (lf * wf + lb * wb),
                None => wf,
            };
            smoothed - fit[grid[j]]
        })
        .collect();
    // Interpolate the correction to every sample.
    let mut out = Vec::with_capacity(n);
    for j in 0..m {
        let (a, ca) = (grid[j], corr[j]);
        if j + 1 == m {
            out.push(fit[a] + ca);
            break;
        }
        let (b, cb) = (grid[j + 1], corr[j + 1]);
        for (k, f) in fit[a..b].iter().enumerate() {
            let u = k as f64 / (b - a) as f64;
            out.push(f + ca * (1.0 - u) + cb * u);
        }
    }
    out
}
