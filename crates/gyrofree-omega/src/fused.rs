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
//!
//! # Smoother
//! After the fit, a two-filter extended Kalman smoother corrects the integration noise that the fit
//! (three constants for ω) cannot: see [`FusedOptions::smooth`]. On records longer than
//! [`MAX_SMOOTH_CELLS`] samples it works on cells of consecutive samples, each cell contributing
//! all its measurements through exact sufficient statistics, so no sample is discarded.
//!
//! # Cost
//! One thread, O(N) with small constants, in two passes: [`FusedRecorder`] takes the samples in
//! order (integral, fitted subsample, per-cell moments of `sym P`, `∫α` and t), then solves (fit,
//! smoother filters on at most [`MAX_SMOOTH_CELLS`] cells from those moments, one pass writing ω
//! and α with `∫α` re-integrated). Neither `sym P` nor `∫α` is stored per sample (`sym P` only by
//! a caller that wants the quality). [`fused_in_place`] with a reused [`FusedWorkspace`]
//! allocates nothing on repeated calls.

use crate::integrate::{CumulativeSteps, checked_uniform_step};
use crate::{OmegaError, check_len};
use gyrofree_so3::{Mat3, Sym3, Vec3, roots::skew_square_approx};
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
    /// The smoother works on at most this many cells of consecutive samples (default
    /// [`MAX_SMOOTH_CELLS`]); see there.
    pub max_smooth_cells: usize,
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
            max_smooth_cells: MAX_SMOOTH_CELLS,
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

/// Reusable memory of [`fused_in_place`]: the fit subsample, the smoother's cells and filters.
/// Keeping one across calls makes repeated estimates allocation-free.
#[derive(Debug, Clone, Default)]
pub struct FusedWorkspace {
    fit_t: Vec<f64>,
    fit_s: Vec<Sym3>,
    fit_i: Vec<Vec3>,
    fit_idx: Vec<usize>,
    /// `|αₖ₊₁ − 2αₖ + αₖ₋₁|²` centred on the fitted samples.
    d2: Vec<f64>,
    moments: Vec<CellMoments>,
    scratch: Vec<f64>,
    cells: Vec<Cell>,
    forward: Vec<(Vec3, Mat3)>,
    corr: Vec<Vec3>,
}

/// `∂ hat(ω)²_c / ∂ω` (unweighted) for the components c = xx, yy, zz, xy, xz, yz.
fn d_hat_squared(w: &Vec3) -> [Vec3; 6] {
    let (x, y, z) = (w.x, w.y, w.z);
    [
        Vec3::new(0.0, -2.0 * y, -2.0 * z),
        Vec3::new(-2.0 * x, 0.0, -2.0 * z),
        Vec3::new(-2.0 * x, -2.0 * y, 0.0),
        Vec3::new(y, x, 0.0),
        Vec3::new(z, 0.0, x),
        Vec3::new(0.0, z, y),
    ]
}

/// Squared Frobenius weights of the components xx, yy, zz, xy, xz, yz.
const W2: [f64; 6] = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];

fn sym_components(s: &Sym3) -> [f64; 6] {
    [s.xx, s.yy, s.zz, s.xy, s.xz, s.yz]
}

/// `M = 2 a I + 6 F` for a scalar `a` and a symmetric `F`: with `H = ∂ hat(ω)²/∂ω` in the
/// Frobenius metric, `HᵀH = 2|ω|² I + 6 ω ωᵀ`, so sums of `HᵀH` need only `Σ|ω|²` and `Σ ω ωᵀ`.
fn hth(a: f64, f: &Sym3) -> Mat3 {
    (Sym3::scalar(2.0 * a) + *f * 6.0).to_mat()
}

struct Problem<'a> {
    t: &'a [f64],
    s: &'a [Sym3],
    integral: &'a [Vec3],
    /// Every `step`-th sample of the slices enters.
    step: usize,
    opts: &'a FusedOptions,
}

fn unpack(x: &V12) -> (Vec3, Vec3, Sym3) {
    let w0 = Vec3::new(x[0], x[1], x[2]);
    let b = Vec3::new(x[3], x[4], x[5]);
    let s0 = Sym3 {
        xx: x[6],
        yy: x[7],
        zz: x[8],
        xy: x[9],
        xz: x[10],
        yz: x[11],
    };
    (w0, b, s0)
}

impl Problem<'_> {
    fn samples(&self) -> impl Iterator<Item = ((&f64, &Sym3), &Vec3)> {
        self.t
            .iter()
            .zip(self.s)
            .zip(self.integral)
            .step_by(self.step)
    }

    fn len(&self) -> usize {
        self.t.len().div_ceil(self.step)
    }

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
        self.samples()
            .map(|((&t, s), i)| (*s - s0 - Sym3::hat_squared(&(w0 + i - b * t))).norm_squared())
            .sum()
    }

    /// JᵀJ and Jᵀr at `x`, with the cost, in closed form. With `f = ω₀ + I − b t` and the
    /// residual `r = s − S₀ − hat(f)²`, the Jacobian rows are `[−H, t H, −w_c e_c]` and
    ///
    /// ```text
    /// HᵀH = 2|f|² I + 6 f fᵀ,   Hᵀr = 2 (r − tr(r) I) f,   Σ H = H(Σ f)   (H is linear in f)
    /// ```
    ///
    /// so per sample only `|f|²`, `f fᵀ`, `f`, `(r − tr r I) f` and `r`, weighted by 1, t, t², are
    /// summed.
    fn normal_equations(&self, x: &V12) -> (M12, V12, f64) {
        let (w0, b, s0) = unpack(x);
        let (mut a, mut f, mut sf) = ([0.0; 3], [Sym3::default(); 3], [Vec3::zeros(); 2]);
        let (mut g, mut sr, mut cost) = ([Vec3::zeros(); 2], Sym3::default(), 0.0);
        for ((&t, s), i) in self.samples() {
            let w = w0 + i - b * t;
            let r = *s - s0 - Sym3::hat_squared(&w);
            let n2 = w.norm_squared();
            let ff = Sym3::outer(&w);
            let u = r.mul_vec(&w) - w * r.trace();
            cost += r.norm_squared();
            let tt = t * t;
            a[0] += n2;
            a[1] += n2 * t;
            a[2] += n2 * tt;
            f[0] += ff;
            f[1] += ff * t;
            f[2] += ff * tt;
            sf[0] += w;
            sf[1] += w * t;
            g[0] += u;
            g[1] += u * t;
            sr += r;
        }
        let mut jtj = M12::zeros();
        let mut jtr = V12::zeros();
        let (m0, m1, m2) = (hth(a[0], &f[0]), hth(a[1], &f[1]), hth(a[2], &f[2]));
        for i in 0..3 {
            for j in 0..3 {
                jtj[(i, j)] = m0[(i, j)];
                jtj[(i, 3 + j)] = -m1[(i, j)];
                jtj[(3 + i, j)] = -m1[(i, j)];
                jtj[(3 + i, 3 + j)] = m2[(i, j)];
            }
            jtr[i] = -2.0 * g[0][i];
            jtr[3 + i] = 2.0 * g[1][i];
        }
        let (d0, d1) = (d_hat_squared(&sf[0]), d_hat_squared(&sf[1]));
        let rc = sym_components(&sr);
        for c in 0..6 {
            for k in 0..3 {
                jtj[(k, 6 + c)] = W2[c] * d0[c][k];
                jtj[(6 + c, k)] = W2[c] * d0[c][k];
                jtj[(3 + k, 6 + c)] = -W2[c] * d1[c][k];
                jtj[(6 + c, 3 + k)] = -W2[c] * d1[c][k];
            }
            jtj[(6 + c, 6 + c)] = W2[c] * self.len() as f64;
            jtr[6 + c] = -W2[c] * rc[c];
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
/// A convenience form of [`fused_in_place`] (which it calls) that allocates its outputs.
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
    let s: Vec<Sym3> = sym_p.iter().map(Sym3::from_mat).collect();
    let mut alpha = alpha.to_vec();
    let (mut omega, mut quality) = (Vec::new(), Vec::new());
    let fit = fused_in_place(
        FusedSeries {
            t,
            sym_p: &s,
            alpha: &mut alpha,
            omega: &mut omega,
            quality: &mut quality,
        },
        opts,
        &mut FusedWorkspace::default(),
        |_, _, _| {},
    )?;
    Ok(FusedEstimate {
        fit,
        omega,
        alpha,
        quality,
    })
}

/// The series of one record for [`fused_in_place`]: inputs, and outputs written in place.
#[derive(Debug)]
pub struct FusedSeries<'a> {
    /// Sample times (s), strictly increasing.
    pub t: &'a [f64],
    /// `sym P` at every sample (1/s²).
    pub sym_p: &'a [Sym3],
    /// α at every sample in (rad/s²); the bias-corrected α out.
    pub alpha: &'a mut [Vec3],
    /// ω at every sample out (rad/s; cleared first, its capacity reused).
    pub omega: &'a mut Vec<Vec3>,
    /// The per-sample quality out (cleared first; left empty when [`FusedOptions::quality`] is
    /// off).
    pub quality: &'a mut Vec<f64>,
}

/// The fused estimator writing into the caller's buffers ([`FusedSeries`]). With the same
/// `workspace` and buffers across calls on records of similar length, nothing is allocated.
/// Results equal [`fused`]'s bit for bit; this is [`FusedRecorder`] fed from the slices.
///
/// `sink(k, ω, α)` is called for every sample in order, from the pass that writes ω and the
/// bias-corrected α, so a caller can derive more per-sample outputs (the orientation, say) while
/// the sample is in cache. On an error the output buffers hold unspecified values.
///
/// # Errors
/// As [`fused`].
pub fn fused_in_place(
    series: FusedSeries<'_>,
    opts: &FusedOptions,
    ws: &mut FusedWorkspace,
    sink: impl FnMut(usize, &Vec3, &Vec3),
) -> Result<FusedFit, OmegaError> {
    let FusedSeries {
        t,
        sym_p,
        alpha,
        omega,
        quality,
    } = series;
    check_len("sym P", t.len(), sym_p.len())?;
    check_len("alpha", t.len(), alpha.len())?;
    let mut rec = FusedRecorder::new(t, opts, ws)?;
    for (s, a) in sym_p.iter().zip(alpha.iter()) {
        rec.push(s, a);
    }
    rec.solve(alpha, omega, Some(sym_p), quality, sink)
}

/// The fused estimator in two passes over a record, for callers that produce `sym P` and α
/// sample by sample (the pipeline, straight from the readings) and need not store `sym P`.
///
/// **First pass** ([`FusedRecorder::push`], samples in order): integrates α (fourth order on
/// uniform sampling, one sample behind), keeps the fitted subsample (with `I = ∫α` there) and,
/// per smoother cell, the sums `Σ s`, `Σ s′u`, `Σ s′τ′` of `sym P` and the moments of `(u, τ′)`
/// to third order (`s′ = s − tr(s) I`, `u`, `τ′` the integral and time relative to the cell's
/// first sample) — memory O(cells + fitted samples), independent of the record length.
/// **Second pass** ([`FusedRecorder::solve`], given α again): the fit, the smoother's cell sums
/// of the fitted ω from the first pass's moments of (`I`, t), the filters, then one pass writing ω
/// and the bias-corrected α (`I` re-integrated with the first pass's arithmetic, so it is never
/// stored).
///
/// The estimate equals [`fused`]'s (which runs this) bit for bit.
#[derive(Debug)]
pub struct FusedRecorder<'a> {
    t: &'a [f64],
    ws: &'a mut FusedWorkspace,
    opts: FusedOptions,
    /// The integration rule (fourth order on uniform sampling), one sample behind the pushes.
    steps: CumulativeSteps,
    cell: usize,
    stride: usize,
    k: usize,
    /// Next sample to enter the fit (and the next whose integral does), next cell start: counters
    /// instead of divisions in the per-sample path.
    next_fit: usize,
    next_fit_i: usize,
    next_cell: usize,
    alpha: [Vec3; 4],
    sym: [Sym3; 4],
    amax2: f64,
    bad_sym: Option<usize>,
    bad_alpha: Option<usize>,
}

impl<'a> FusedRecorder<'a> {
    /// Starts the first pass over a record with sample times `t`.
    ///
    /// # Errors
    /// [`OmegaError::TooFewSamples`] below 8 samples; [`OmegaError::TimeNotIncreasing`] and
    /// [`OmegaError::NonFinite`] for bad times.
    pub fn new(
        t: &'a [f64],
        opts: &FusedOptions,
        ws: &'a mut FusedWorkspace,
    ) -> Result<Self, OmegaError> {
        let n = t.len();
        if n < 8 {
            return Err(OmegaError::TooFewSamples {
                method: "the fused estimator",
                needed: 8,
                found: n,
            });
        }
        let steps = CumulativeSteps::new(checked_uniform_step(t)?);
        ws.fit_idx.clear();
        ws.fit_t.clear();
        ws.fit_s.clear();
        ws.fit_i.clear();
        ws.d2.clear();
        ws.moments.clear();
        Ok(Self {
            t,
            ws,
            opts: *opts,
            steps,
            cell: n.div_ceil(opts.max_smooth_cells.max(1)).max(1),
            stride: n.div_ceil(opts.max_fit_samples.max(8)),
            k: 0,
            next_fit: 0,
            next_fit_i: 0,
            next_cell: 0,
            alpha: [Vec3::zeros(); 4],
            sym: [Sym3::default(); 4],
            amax2: 0.0,
            bad_sym: None,
            bad_alpha: None,
        })
    }

    /// Takes the next sample's `sym P` and α (samples beyond the record's length are ignored).
    #[inline]
    pub fn push(&mut self, sym_p: &Sym3, alpha: &Vec3) {
        let k = self.k;
        let n = self.t.len();
        if k >= n {
            return;
        }
        self.k += 1;
        if !sym_p.is_finite() {
            self.bad_sym.get_or_insert(k);
        }
        if !(alpha.x + alpha.y + alpha.z).is_finite() && !alpha.iter().all(|c| c.is_finite()) {
            self.bad_alpha.get_or_insert(k);
        }
        self.alpha[k % 4] = *alpha;
        self.sym[k % 4] = *sym_p;
        // k − 1 was fitted (and is not the first sample): the second difference centred on it.
        if k >= 2 && k - 1 + self.stride == self.next_fit {
            let d = self.alpha[k % 4] - self.alpha[(k - 1) % 4] * 2.0 + self.alpha[(k - 2) % 4];
            self.ws.d2.push(d.norm_squared());
        }
        if k == self.next_fit {
            self.next_fit += self.stride;
            self.ws.fit_idx.push(k);
            self.ws.fit_t.push(self.t[k] - self.t[0]);
            self.ws.fit_s.push(*sym_p);
            self.amax2 = self.amax2.max(alpha.norm_squared());
        }
        // The fourth-order rule completes I_{k−1} with α_k (I₁ and I₂ together at k = 3).
        match (self.steps.is_fourth_order(), k) {
            (false, _) | (true, 0) => self.finalize(k),
            (true, 1 | 2) => {}
            (true, 3) => {
                self.finalize(1);
                self.finalize(2);
            }
            (true, _) => self.finalize(k - 1),
        }
    }

    /// `I_j` is complete: integrate it, store it where the fit needs it and add sample j to its
    /// cell's sums.
    #[inline]
    fn finalize(&mut self, j: usize) {
        let (ring, t) = (self.alpha, self.t);
        let i = self
            .steps
            .step(j, t.len(), |m| ring[m % 4], |m| t[m] - t[m - 1]);
        if j == self.next_fit_i {
            self.next_fit_i += self.stride;
            self.ws.fit_i.push(i);
        }
        if j == self.next_cell {
            self.next_cell += self.cell;
            self.ws.moments.push(CellMoments {
                i_ref: i,
                t_ref: self.t[j],
                ..CellMoments::default()
            });
        }
        let s = self.sym[j % 4];
        if let Some(m) = self.ws.moments.last_mut() {
            m.add(&s, &i, self.t[j]);
        }
    }

    /// Ends the first pass and runs the second on `alpha` (the same α, in order, that was pushed):
    /// fit, smoother, then one pass that writes ω into `omega` (cleared first) and the
    /// bias-corrected α into `alpha`, calling `sink(k, ω, α)` for every sample. The quality is
    /// computed into `quality` when [`FusedOptions::quality`] is on and `sym_p` is given
    /// (otherwise `quality` is left empty).
    ///
    /// # Errors
    /// [`OmegaError::LengthMismatch`] when fewer samples were pushed than the record has or the
    /// slices' lengths differ from it; [`OmegaError::NonFinite`] naming the first non-finite
    /// `sym P` or α.
    pub fn solve(
        mut self,
        alpha: &mut [Vec3],
        omega: &mut Vec<Vec3>,
        sym_p: Option<&[Sym3]>,
        quality: &mut Vec<f64>,
        mut sink: impl FnMut(usize, &Vec3, &Vec3),
    ) -> Result<FusedFit, OmegaError> {
        let t = self.t;
        let n = t.len();
        check_len("pushed samples", n, self.k)?;
        check_len("alpha", n, alpha.len())?;
        if let Some(s) = sym_p {
            check_len("sym P", n, s.len())?;
        }
        if let Some(index) = self.bad_sym {
            return Err(OmegaError::NonFinite {
                index,
                what: "sym P",
            });
        }
        if let Some(index) = self.bad_alpha {
            return Err(OmegaError::NonFinite {
                index,
                what: "alpha",
            });
        }
        if self.steps.is_fourth_order() {
            self.finalize(n - 1);
        }
        let opts = self.opts;
        let mut steps = self.steps.restart();
        let ws = self.ws;
        if self.steps.current().iter().any(|c| !c.is_finite()) {
            return Err(OmegaError::NonFinite {
                index: n - 1,
                what: "∫α (overflow)",
            });
        }
        let t0 = t[0];
        // Coarse to fine: both sign branches on at most COARSE_FIT_SAMPLES of the fitted samples,
        // the better one refined on all of them.
        let coarse_step = ws.fit_t.len().div_ceil(COARSE_FIT_SAMPLES).max(1);
        let fine = Problem {
            t: &ws.fit_t,
            s: &ws.fit_s,
            integral: &ws.fit_i,
            step: 1,
            opts: &opts,
        };
        let coarse = Problem {
            step: coarse_step,
            ..fine
        };
        // Seeds: Algorithm I at the sample of largest |ω| (tr hat(ω)² = −2|ω|²), both signs.
        let best = (0..ws.fit_s.len())
            .max_by(|&a, &b| (-ws.fit_s[a].trace()).total_cmp(&-ws.fit_s[b].trace()))
            .unwrap_or(0);
        let best_i = ws.fit_idx[best];
        let i_star = ws.fit_i[best];
        let root = skew_square_approx(&ws.fit_s[best].to_mat());
        let seed = |sign: f64| {
            let w0 = root.omega * sign - i_star;
            let mut x = V12::zeros();
            x[0] = w0.x;
            x[1] = w0.y;
            x[2] = w0.z;
            x
        };
        let plus = coarse.solve(seed(1.0));
        let minus = coarse.solve(seed(-1.0));
        let (mut x, mut cost, mut iterations) = if minus.1 < plus.1 { minus } else { plus };
        if coarse_step > 1 {
            let (xf, cf, itf) = fine.solve(x);
            (x, cost, iterations) = (xf, cf, iterations + itf);
        }
        let problem = fine;
        let (w0, b, s0) = unpack(&x);
        // Sign diagnostic: the same fit with ω mirrored at t* (ω(t*) → −ω(t*)).
        let t_star = t[best_i] - t0;
        let w_star = w0 + i_star - b * t_star;
        let w0_mirror = -w_star - i_star + b * t_star;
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
        let samples_used = problem.len();
        let rms_residual = (cost / samples_used as f64).sqrt();
        let fitted = Fitted {
            t0,
            w0,
            b,
            s0,
            floor: rms_residual.max(f64::MIN_POSITIVE),
        };
        let mut noise = None;
        if opts.smooth {
            let amax = self.amax2.sqrt();
            let mut nz = NoiseLevels::estimate(&ws.fit_s, &mut ws.d2, amax, &mut ws.scratch);
            // The fit's own residual bounds how well the model explains sym P (quadrature,
            // rounding): never trust a single component more than that.
            nz.sym_var = nz.sym_var.max(rms_residual * rms_residual / 6.0);
            smooth(t, &fitted, &nz, self.cell, ws);
            noise = Some(nz);
        } else {
            ws.cells.clear();
            ws.corr.clear();
        }
        // One pass writes ω = ω_fit + δ, the bias-corrected α and the quality.
        quality.clear();
        let sym_q = sym_p.filter(|_| opts.quality);
        if sym_q.is_some() {
            quality.reserve(n);
        }
        omega.clear();
        omega.reserve(n);
        // I is re-integrated from the raw α, read ahead into a ring before α is overwritten.
        let mut ring = [Vec3::zeros(); 8];
        let mut loaded = 0;
        for_each_correction(&ws.cells, &ws.corr, n, |k, c| {
            while loaded <= (k + 2).min(n - 1) {
                ring[loaded % 8] = alpha[loaded];
                loaded += 1;
            }
            let i = steps.step(k, n, |j| ring[j % 8], |j| t[j] - t[j - 1]);
            let w = fitted.omega(&i, t[k]) + c;
            omega.push(w);
            let a = ring[k % 8] - b;
            alpha[k] = a;
            if let Some(s) = sym_q {
                quality.push(fitted.quality(&w, &s[k]));
            }
            sink(k, &w, &a);
        });
        Ok(FusedFit {
            omega0: w0,
            alpha_bias: b,
            sym_offset: s0.to_mat(),
            rms_residual,
            sign_margin,
            samples_used,
            iterations,
            sym_noise: noise.map_or(0.0, |n| n.sym_var.sqrt()),
            alpha_noise: noise.map_or(0.0, |n| n.alpha_var.sqrt()),
        })
    }
}

/// Both sign branches are fitted on at most this many samples; the better one is then refined on
/// all the fitted samples (from so close a start that it takes a few iterations).
const COARSE_FIT_SAMPLES: usize = 2000;

/// The fitted constants as the passes over the record use them.
struct Fitted {
    t0: f64,
    w0: Vec3,
    b: Vec3,
    s0: Sym3,
    /// `max(rms residual, MIN_POSITIVE)`, the quality's floor.
    floor: f64,
}

impl Fitted {
    /// `ω_fit = ω₀ + I − b (t − t₀)`.
    #[inline]
    fn omega(&self, integral: &Vec3, t: f64) -> Vec3 {
        self.w0 + integral - self.b * (t - self.t0)
    }

    /// `‖sym P − S₀ − hat(ω)²‖_F / (|ω|² + rms)`.
    #[inline]
    fn quality(&self, w: &Vec3, s: &Sym3) -> f64 {
        (*s - self.s0 - Sym3::hat_squared(w)).norm() / (w.norm_squared() + self.floor)
    }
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

/// At most this many samples (evenly spaced among the fitted ones) estimate the sym-P noise:
/// the median of 2000 χ²₃ draws is within ≈ 4 % of its value.
const NOISE_SAMPLES: usize = 2000;

impl NoiseLevels {
    /// Robust (median-based) estimates: a χ²₃ variable has median ≈ 2.366 times its mean/3, and
    /// medians ignore the few samples where a real signal (an impact's onset) dominates. The
    /// sym-P level comes from the approximant's residual at up to [`NOISE_SAMPLES`] of the fitted
    /// samples, the α level from second differences of α centred on the fitted samples; both are
    /// floored at 10⁻¹⁴ of the largest fitted |sym P| and |α| (round-off).
    fn estimate(fit_s: &[Sym3], d2: &mut [f64], amax: f64, scratch: &mut Vec<f64>) -> Self {
        const MEDIAN_CHI2_3: f64 = 2.365_973_884_375_338;
        fn median(v: &mut [f64]) -> f64 {
            if v.is_empty() {
                return 0.0;
            }
            let mid = v.len() / 2;
            *v.select_nth_unstable_by(mid, f64::total_cmp).1
        }
        let scale = fit_s.iter().map(Sym3::norm).fold(0.0, f64::max);
        let step = fit_s.len().div_ceil(NOISE_SAMPLES).max(1);
        scratch.clear();
        scratch.extend(
            fit_s
                .iter()
                .step_by(step)
                .map(|s| skew_square_approx(&s.to_mat()).residual.powi(2)),
        );
        let sym_var = (median(scratch) / MEDIAN_CHI2_3)
            .max((1e-14 * scale).powi(2))
            .max(f64::MIN_POSITIVE);
        let alpha_var = (median(d2) / (6.0 * MEDIAN_CHI2_3))
            .max((1e-14 * amax).powi(2))
            .max(f64::MIN_POSITIVE);
        Self { sym_var, alpha_var }
    }
}

/// By default the smoother works on at most this many cells of consecutive samples; a longer
/// record is cut into cells of `⌈N / MAX_SMOOTH_CELLS⌉` samples whose correction `ω − ω_fit` is taken as
/// constant within the cell (it varies on the time scale of the integration noise, not of the
/// motion) and interpolated linearly between cell centres.
pub const MAX_SMOOTH_CELLS: usize = 16_384;

/// Exact sufficient statistics of a cell's measurements for a common correction `δ`: with
/// `ωₖ = fₖ + δ` (`fₖ` the fitted ω) and `Zₖ = zₖ − tr(zₖ) I`, `zₖ = sym Pₖ − S₀`, the sums
/// `Σ HₖᵀHₖ` and `Σ Hₖᵀ(zₖ − hat(ωₖ)²)` of the Gauss–Newton step at any `δ` are polynomials in `δ`
/// whose coefficients are these sums.
#[derive(Debug, Clone, Copy, Default)]
struct Cell {
    /// First sample.
    start: usize,
    /// Samples.
    n: usize,
    /// Σ f.
    f: Vec3,
    /// Σ f fᵀ.
    ff: Sym3,
    /// Σ |f|² f.
    f3: Vec3,
    /// Σ Z.
    z: Sym3,
    /// Σ Z f.
    zf: Vec3,
}

/// The sums of `sym P` over a cell that the first pass can form before the fit: with
/// `s′ = s − tr(s) I`, `u = I − I_ref`, `τ′ = t − t_ref` (the cell's first sample as reference, so
/// the sums stay well conditioned however long the record), and `f = f_ref + u − b τ′`,
/// `Σ Z f = (Σ s′) f_ref + Σ s′u − (Σ s′τ′) b − S₀′ Σ f` and `Σ Z = Σ s′ − n S₀′`.
/// The same references give the sums of the fitted ω without another pass: with
/// `g = u − b τ′`, `Σf = n f_ref + Σg` and `Σffᵀ`, `Σ|f|²f` follow from the moments of (u, τ′)
/// up to third order kept here.
#[derive(Debug, Clone, Copy, Default)]
struct CellMoments {
    i_ref: Vec3,
    t_ref: f64,
    /// Σ s.
    s: Sym3,
    /// Σ s′ u.
    su: Vec3,
    /// Σ s′ τ′.
    st: Sym3,
    /// Σ u, Σ τ′, Σ u uᵀ, Σ u τ′, Σ τ′².
    u: Vec3,
    t1: f64,
    uu: Sym3,
    ut: Vec3,
    t2: f64,
    /// Σ |u|² u, Σ |u|² τ′, Σ τ′ u uᵀ, Σ τ′² u, Σ τ′³.
    u3: Vec3,
    u2t: f64,
    tuu: Sym3,
    t2u: Vec3,
    t3: f64,
}

impl CellMoments {
    /// Adds sample `(s, I, t)`.
    #[inline]
    fn add(&mut self, s: &Sym3, i: &Vec3, t: f64) {
        let sp = *s - Sym3::scalar(s.trace());
        let u = i - self.i_ref;
        let tau = t - self.t_ref;
        let uu = Sym3::outer(&u);
        let u2 = uu.trace();
        let tau2 = tau * tau;
        self.s += *s;
        self.su += sp.mul_vec(&u);
        self.st += sp * tau;
        self.u += u;
        self.t1 += tau;
        self.uu += uu;
        self.ut += u * tau;
        self.t2 += tau2;
        self.u3 += u * u2;
        self.u2t += u2 * tau;
        self.tuu += uu * tau;
        self.t2u += u * tau2;
        self.t3 += tau2 * tau;
    }

    /// `(Σf, Σffᵀ, Σ|f|²f)` over the cell's `n` samples for `f = f_ref + u − b τ′`.
    fn omega_sums(&self, n: f64, f_ref: &Vec3, b: &Vec3) -> (Vec3, Sym3, Vec3) {
        let g = self.u - b * self.t1;
        let sym_outer = |x: &Vec3, y: &Vec3| Sym3 {
            xx: 2.0 * x.x * y.x,
            yy: 2.0 * x.y * y.y,
            zz: 2.0 * x.z * y.z,
            xy: x.x * y.y + y.x * x.y,
            xz: x.x * y.z + y.x * x.z,
            yz: x.y * y.z + y.y * x.z,
        };
        let gg = self.uu - sym_outer(&self.ut, b) + Sym3::outer(b) * self.t2;
        let b2 = b.norm_squared();
        let g3 = self.u3 - b * self.u2t - self.tuu.mul_vec(b) * 2.0
            + b * (2.0 * b.dot(&self.t2u))
            + self.t2u * b2
            - b * (b2 * self.t3);
        let f = f_ref * n + g;
        let ff = Sym3::outer(f_ref) * n + sym_outer(f_ref, &g) + gg;
        let fr2 = f_ref.norm_squared();
        let f3 = f * fr2
            + f_ref * (2.0 * f_ref.dot(&g))
            + gg.mul_vec(f_ref) * 2.0
            + f_ref * gg.trace()
            + g3;
        (f, ff, f3)
    }
}

impl Cell {
    /// `(Σ HᵀH, Σ Hᵀρ)` at the correction `d`, with `HᵀH = 2|ω|² I + 6ωωᵀ` and
    /// `Hᵀρ = 2 Z ω − 4 |ω|² ω`.
    fn normal(&self, d: &Vec3) -> (Mat3, Vec3) {
        let n = self.n as f64;
        let tr = self.ff.trace();
        let fd = self.f.dot(d);
        let dd = d.norm_squared();
        let w2 = tr + 2.0 * fd + n * dd;
        let fdt = Sym3 {
            xx: 2.0 * self.f.x * d.x,
            yy: 2.0 * self.f.y * d.y,
            zz: 2.0 * self.f.z * d.z,
            xy: self.f.x * d.y + d.x * self.f.y,
            xz: self.f.x * d.z + d.x * self.f.z,
            yz: self.f.y * d.z + d.y * self.f.z,
        };
        let ww = self.ff + fdt + Sym3::outer(d) * n;
        let zw = self.zf + self.z.mul_vec(d);
        let w2w = self.f3
            + d * tr
            + self.ff.mul_vec(d) * 2.0
            + d * (2.0 * fd)
            + self.f * dd
            + d * (n * dd);
        (hth(w2, &ww), zw * 2.0 - w2w * 4.0)
    }
}

/// One measurement update of a cell in information form with `z = sym P − S₀ ≈ hat(ω)²`:
///
/// ```text
/// Λ⁺ = P⁻¹ + Σ HᵀH / r,   δ⁺ = δ + (Λ⁺)⁻¹ Σ Hᵀ(z − hat(ω)²) / r
/// ```
///
/// Returns `(δ⁺, P⁺, Λ⁺, P⁻¹)`.
fn update(d: &Vec3, p: &Mat3, cell: &Cell, r: f64) -> (Vec3, Mat3, Mat3, Mat3) {
    let Some(p_inv) = p.try_inverse() else {
        return (*d, *p, Mat3::zeros(), Mat3::zeros());
    };
    let (hh, hr) = cell.normal(d);
    let lambda = p_inv + hh / r;
    match lambda.try_inverse() {
        Some(p_new) => {
            // Trust region: hat(ω)² is quadratic, so near ω = 0 a Gauss–Newton step can leap far
            // beyond the prior; limit it to 3 prior standard deviations (Mahalanobis).
            let mut step = p_new * hr / r;
            let m = step.dot(&(p_inv * step)).max(0.0).sqrt();
            if m > MAX_STEP_SIGMA {
                step *= MAX_STEP_SIGMA / m;
            }
            (d + step, sym_mat(&p_new), lambda, p_inv)
        }
        None => (*d, *p, p_inv, p_inv),
    }
}

fn sym_mat(m: &Mat3) -> Mat3 {
    (m + m.transpose()) * 0.5
}

/// Largest smoother update, in prior standard deviations.
const MAX_STEP_SIGMA: f64 = 3.0;

/// Two-filter extended Kalman smoother of ω: a forward and a backward filter of the correction
/// `δ = ω − ω_fit` (a random walk: process noise `σ_α² Δt²` per sample step, since ω_fit already
/// follows the increments of the bias-corrected α), each updating with `hat(ω)² = sym P − S₀`
/// cell by cell, combined at every cell as `Λ_s = Λ_f + Λ_b`, `δ_s = Λ_s⁻¹(Λ_f δ_f + Λ_b δ_b)`
/// (the backward filter's prediction, so no measurement counts twice). Both start from `δ = 0`
/// with a prior covariance of 10³ process-noise steps. Cells hold `m` samples; leaves the cells
/// and their corrections in `ws` (for [`for_each_correction`]).
fn smooth(t: &[f64], fitted: &Fitted, noise: &NoiseLevels, m: usize, ws: &mut FusedWorkspace) {
    let n = t.len();
    // The cells' sums of ω_fit and sym P, all from the first pass's moments.
    ws.cells.clear();
    let s0p = fitted.s0 - Sym3::scalar(fitted.s0.trace());
    for (c, mo) in ws.moments.iter().enumerate() {
        let start = c * m;
        let end = (start + m).min(n);
        let mut cell = Cell {
            start,
            n: end - start,
            ..Cell::default()
        };
        let f_ref = fitted.omega(&mo.i_ref, mo.t_ref);
        (cell.f, cell.ff, cell.f3) = mo.omega_sums(cell.n as f64, &f_ref, &fitted.b);
        let sp = mo.s - Sym3::scalar(mo.s.trace());
        cell.z = sp - s0p * cell.n as f64;
        cell.zf = sp.mul_vec(&f_ref) + mo.su - mo.st.mul_vec(&fitted.b) - s0p.mul_vec(&cell.f);
        ws.cells.push(cell);
    }
    let cells = &ws.cells;
    let nc = cells.len();
    let r = noise.sym_var;
    // Process noise between the centres of cells j − 1 and j.
    let q_between = |j: usize| {
        let (a, b) = (&cells[j - 1], &cells[j]);
        let last = b.start + b.n - 1;
        let dt = (t[last] - t[a.start]) / (last - a.start) as f64;
        noise.alpha_var * dt * dt * 0.5 * (a.n + b.n) as f64
    };
    let h_mean = (t[n - 1] - t[0]) / (n - 1).max(1) as f64;
    let p0 = Mat3::identity() * (noise.alpha_var * h_mean * h_mean * 1e3).max(f64::MIN_POSITIVE);
    // Forward filter: (δ, Λ) after each cell's update.
    ws.forward.clear();
    let (mut d, mut p) = (Vec3::zeros(), p0);
    for (j, cell) in cells.iter().enumerate() {
        if j > 0 {
            p += Mat3::identity() * q_between(j);
        }
        let (dn, pn, lambda, _) = update(&d, &p, cell, r);
        (d, p) = (dn, pn);
        ws.forward.push((d, lambda));
    }
    // Backward filter, combined on the way with the forward one.
    ws.corr.clear();
    ws.corr.resize(nc, Vec3::zeros());
    let (mut db, mut pb) = (Vec3::zeros(), p0);
    for j in (0..nc).rev() {
        let (df, lf) = ws.forward[j];
        let (dn, pn, _, lb) = update(&db, &pb, &cells[j], r);
        ws.corr[j] = match (lf + lb).try_inverse() {
            Some(ps) => ps * (lf * df + lb * db),
            None => df,
        };
        if j > 0 {
            (db, pb) = (dn, pn + Mat3::identity() * q_between(j));
        }
    }
}

/// Calls `f(k, δₖ)` for every sample `k < n` in order, with the correction `δ` of the cells
/// interpolated linearly between cell centres (constant beyond the first and last centres; zero
/// when there are no cells). Segment j runs from the first sample at or after centre j to the
/// last before centre j + 1.
fn for_each_correction(cells: &[Cell], corr: &[Vec3], n: usize, mut f: impl FnMut(usize, Vec3)) {
    let nc = cells.len();
    if nc == 0 {
        (0..n).for_each(|k| f(k, Vec3::zeros()));
        return;
    }
    let centre = |j: usize| cells[j].start as f64 + 0.5 * (cells[j].n - 1) as f64;
    let first = (centre(0).ceil() as usize).min(n);
    (0..first).for_each(|k| f(k, corr[0]));
    for j in 0..nc {
        let c0 = centre(j);
        let k0 = c0.ceil() as usize;
        if j + 1 == nc {
            (k0..n).for_each(|k| f(k, corr[j]));
            break;
        }
        let c1 = centre(j + 1);
        let (a, b) = (corr[j], corr[j + 1]);
        let slope = (b - a) / (c1 - c0);
        for k in k0..c1.ceil() as usize {
            f(k, a + slope * (k as f64 - c0));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyrofree_so3::hat_squared;

    fn vec_random(k: u32) -> Vec3 {
        let s = f64::from(k);
        Vec3::new(
            (1.3 * s).sin() * 40.0,
            (0.7 * s).cos() * 25.0,
            (2.1 * s + 0.3).sin() * 30.0,
        )
    }

    /// The cell moments give Σf, Σffᵀ and Σ|f|²f of `f = ω₀ + I − b(t − t₀)` as direct sums do,
    /// far into a long record (t ≈ 40 s, |b t| ≈ |ω|).
    #[test]
    fn cell_moments_give_the_fitted_omega_sums() {
        let (w0, b, t0) = (Vec3::new(3.0, -40.0, 12.0), Vec3::new(0.4, -0.3, 0.8), 0.0);
        let fitted = Fitted {
            t0,
            w0,
            b,
            s0: Sym3::default(),
            floor: 1.0,
        };
        let samples: Vec<(f64, Vec3)> = (0..63)
            .map(|k| {
                (
                    40.0 + f64::from(k) * 5e-5,
                    vec_random(k) + Vec3::new(5.0, 2.0, -7.0),
                )
            })
            .collect();
        let mut mo = CellMoments {
            i_ref: samples[0].1,
            t_ref: samples[0].0,
            ..CellMoments::default()
        };
        let (mut f, mut ff, mut f3) = (Vec3::zeros(), Sym3::default(), Vec3::zeros());
        for (t, i) in &samples {
            mo.add(&Sym3::default(), i, *t);
            let w = fitted.omega(i, *t);
            f += w;
            ff += Sym3::outer(&w);
            f3 += w * w.norm_squared();
        }
        let f_ref = fitted.omega(&mo.i_ref, mo.t_ref);
        let (mf, mff, mf3) = mo.omega_sums(63.0, &f_ref, &b);
        assert!((mf - f).norm() <= 1e-13 * f.norm(), "{mf:?} vs {f:?}");
        assert!((mff - ff).norm() <= 1e-13 * ff.norm(), "{mff:?} vs {ff:?}");
        assert!((mf3 - f3).norm() <= 1e-13 * f3.norm(), "{mf3:?} vs {f3:?}");
    }

    /// The second pass re-integrates α bit for bit as the batch rules do, uniform and not.
    #[test]
    fn reintegration_equals_the_cumulative_rules() {
        let t: Vec<f64> = (0..50).map(|i| f64::from(i) * 1e-3).collect();
        let a: Vec<Vec3> = (0..50).map(vec_random).collect();
        let mut tn = t.clone();
        tn[20] += 3e-4;
        for (t, what) in [(t, "uniform"), (tn, "non-uniform")] {
            let mut r = CumulativeSteps::new(crate::integrate::uniform_step(&t)).restart();
            let want = crate::integrate::cumulative(&t, &a).unwrap();
            for (k, w) in want.iter().enumerate() {
                let got = r.step(k, t.len(), |j| a[j], |j| t[j] - t[j - 1]);
                assert_eq!(got, *w, "{what}, sample {k}");
            }
        }
    }

    /// The closed forms `HᵀH = 2|ω|² I + 6ωωᵀ` and `Hᵀρ = 2(ρ − tr ρ I)ω` against the explicit
    /// Frobenius-weighted 6×3 Jacobian.
    #[test]
    fn closed_form_normal_matrices_match_the_jacobian() {
        for k in 0..20 {
            let w = vec_random(k);
            let rho = Sym3::from_mat(&(hat_squared(&vec_random(k + 100)) * 0.01));
            let d = d_hat_squared(&w);
            let rc = sym_components(&rho);
            let (mut hh, mut hr) = (Mat3::zeros(), Vec3::zeros());
            for c in 0..6 {
                hh += d[c] * d[c].transpose() * W2[c];
                hr += d[c] * (W2[c] * rc[c]);
            }
            let want_hh = hth(w.norm_squared(), &Sym3::outer(&w));
            let want_hr = (rho.mul_vec(&w) - w * rho.trace()) * 2.0;
            assert!((hh - want_hh).norm() <= 1e-12 * hh.norm());
            assert!((hr - want_hr).norm() <= 1e-12 * hr.norm());
        }
    }

    /// A cell's statistics at a correction δ give the same Gauss–Newton sums as the samples one
    /// by one.
    #[test]
    fn cell_statistics_are_exact_at_any_correction() {
        let s0 = Sym3::from_mat(&Mat3::new(0.3, 0.1, -0.2, 0.1, -0.4, 0.05, -0.2, 0.05, 0.2));
        let f: Vec<Vec3> = (0..16).map(vec_random).collect();
        let s: Vec<Sym3> = (0..16)
            .map(|k| Sym3::hat_squared(&(vec_random(k) * 1.01)) + s0)
            .collect();
        let mut cell = Cell {
            n: 16,
            ..Cell::default()
        };
        for (f, s) in f.iter().zip(&s) {
            let z = *s - s0;
            let zz = z - Sym3::scalar(z.trace());
            cell.f += f;
            cell.ff += Sym3::outer(f);
            cell.f3 += f * f.norm_squared();
            cell.z += zz;
            cell.zf += zz.mul_vec(f);
        }
        for d in [
            Vec3::zeros(),
            Vec3::new(0.5, -1.0, 2.0),
            Vec3::new(-30.0, 4.0, 1.0),
        ] {
            let (mut hh, mut hr) = (Mat3::zeros(), Vec3::zeros());
            for (f, s) in f.iter().zip(&s) {
                let w = f + d;
                let rho = *s - s0 - Sym3::hat_squared(&w);
                hh += hth(w.norm_squared(), &Sym3::outer(&w));
                hr += (rho.mul_vec(&w) - w * rho.trace()) * 2.0;
            }
            let (ch, cr) = cell.normal(&d);
            assert!((ch - hh).norm() <= 1e-12 * hh.norm(), "{d:?}");
            assert!(
                (cr - hr).norm() <= 1e-10 * hr.norm().max(1.0),
                "{d:?}: {cr:?} vs {hr:?}"
            );
        }
    }
}
