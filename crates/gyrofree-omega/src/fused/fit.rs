//! The fit of ω(0), the α bias and the sym-P offset: the least-squares problem and its solution.

use super::{FusedOptions, M12, Mat3, Sym3, V12, Vec3};

/// `∂ hat(ω)²_c / ∂ω` (unweighted) for the components c = xx, yy, zz, xy, xz, yz.
pub(super) fn d_hat_squared(w: &Vec3) -> [Vec3; 6] {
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
pub(super) const W2: [f64; 6] = Sym3::FROBENIUS_WEIGHTS;

/// `M = 2 a I + 6 F` for a scalar `a` and a symmetric `F`: with `H = ∂ hat(ω)²/∂ω` in the
/// Frobenius metric, `HᵀH = 2|ω|² I + 6 ω ωᵀ`, so sums of `HᵀH` need only `Σ|ω|²` and `Σ ω ωᵀ`.
pub(super) fn hth(a: f64, f: &Sym3) -> Mat3 {
    hth_sym(a, f).to_mat()
}

/// [`hth`] by its six components.
pub(super) fn hth_sym(a: f64, f: &Sym3) -> Sym3 {
    Sym3::scalar(2.0 * a) + *f * 6.0
}

pub(super) struct Problem<'a> {
    pub(super) t: &'a [f64],
    pub(super) s: &'a [Sym3],
    pub(super) integral: &'a [Vec3],
    /// Every `step`-th sample of the slices enters.
    pub(super) step: usize,
    pub(super) opts: &'a FusedOptions,
    /// The components of sym P that enter (xx, yy, zz, xy, xz, yz): all for a complete array.
    pub(super) mask: [bool; 6],
}

/// `x` with its ω(0) part set to `w0`.
pub(super) fn with_omega0(x: &V12, w0: &Vec3) -> V12 {
    let mut out = *x;
    out[0] = w0.x;
    out[1] = w0.y;
    out[2] = w0.z;
    out
}

pub(super) fn unpack(x: &V12) -> (Vec3, Vec3, Sym3) {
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

impl<'a> Problem<'a> {
    /// The fit on every fitted sample (`t`, `s`, `integral`: the subsample, times from the
    /// record's first) and its coarse version on at most [`COARSE_FIT_SAMPLES`] of them (both
    /// sign branches are tried there, the better one refined on all): `(fine, coarse, its step)`.
    pub(super) fn fine_and_coarse(
        t: &'a [f64],
        s: &'a [Sym3],
        integral: &'a [Vec3],
        opts: &'a FusedOptions,
        mask: [bool; 6],
    ) -> (Self, Self, usize) {
        let coarse_step = t.len().div_ceil(COARSE_FIT_SAMPLES).max(1);
        let fine = Problem {
            t,
            s,
            integral,
            step: 1,
            opts,
            mask,
        };
        let coarse = Problem {
            step: coarse_step,
            ..fine
        };
        (fine, coarse, coarse_step)
    }

    pub(super) fn samples(&self) -> impl Iterator<Item = ((&f64, &Sym3), &Vec3)> {
        // By index: a stepped range is a counted loop, where a stepped zip of three slices
        // walked each of them with `nth` (10 % of a batch run).
        let n = self.t.len().min(self.s.len()).min(self.integral.len());
        (0..n)
            .step_by(self.step)
            .map(move |k| ((&self.t[k], &self.s[k]), &self.integral[k]))
    }

    pub(super) fn len(&self) -> usize {
        self.t.len().div_ceil(self.step)
    }

    pub(super) fn active(&self) -> [bool; 12] {
        let mut a = [true; 12];
        for item in a.iter_mut().take(6).skip(3) {
            *item = self.opts.fit_alpha_bias;
        }
        for (item, &m) in a.iter_mut().skip(6).zip(&self.mask) {
            *item = self.opts.fit_sym_offset && m;
        }
        a
    }

    fn is_complete(&self) -> bool {
        self.mask.iter().all(|&m| m)
    }

    /// The prior on the sym-P offset, `‖S₀‖²_F` over the fitted components: one sample's
    /// weight, so an offset is believed only as far as the record needs it. Without it a record
    /// with α ≈ 0 (a body at rest, a steady spin) is fitted equally well by any constant ω with
    /// `S₀ = sym P − hat(ω)²`, and the fit would keep whatever ω its seed had.
    fn prior(&self, s0: &Sym3) -> f64 {
        if self.opts.fit_sym_offset {
            s0.masked_norm_squared(&self.mask)
        } else {
            0.0
        }
    }

    pub(super) fn cost(&self, x: &V12) -> f64 {
        let (_, _, s0) = unpack(x);
        self.data_cost(x) + self.prior(&s0)
    }

    fn data_cost(&self, x: &V12) -> f64 {
        let (w0, b, s0) = unpack(x);
        if !self.is_complete() {
            return self
                .samples()
                .map(|((&t, s), i)| {
                    (*s - s0 - Sym3::hat_squared(&(w0 + i - b * t))).masked_norm_squared(&self.mask)
                })
                .sum();
        }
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
    pub(super) fn normal_equations(&self, x: &V12) -> (M12, V12, f64) {
        let (mut jtj, mut jtr, mut cost) = if self.is_complete() {
            self.data_normal_equations(x)
        } else {
            self.masked_normal_equations(x)
        };
        // The prior's rows √W2_c S₀_c.
        let (_, _, s0) = unpack(x);
        if self.opts.fit_sym_offset {
            let sc = s0.components();
            for c in (0..6).filter(|&c| self.mask[c]) {
                jtj[(6 + c, 6 + c)] += W2[c];
                jtr[6 + c] += W2[c] * sc[c];
            }
            cost += self.prior(&s0);
        }
        (jtj, jtr, cost)
    }

    fn data_normal_equations(&self, x: &V12) -> (M12, V12, f64) {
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
        let rc = sr.components();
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

    /// The normal equations over the observed components only (partial arrays), row by row: the
    /// residual component c has the Jacobian row `[−∂_c, t ∂_c, −e_c]` with `∂_c = ∂hat(ω)²_c/∂ω`.
    fn masked_normal_equations(&self, x: &V12) -> (M12, V12, f64) {
        let (w0, b, s0) = unpack(x);
        let mut jtj = M12::zeros();
        let mut jtr = V12::zeros();
        let mut cost = 0.0;
        for ((&t, s), i) in self.samples() {
            let w = w0 + i - b * t;
            let r = (*s - s0 - Sym3::hat_squared(&w)).components();
            let d = d_hat_squared(&w);
            for c in (0..6).filter(|&c| self.mask[c]) {
                let mut row = [0.0; 12];
                for k in 0..3 {
                    row[k] = -d[c][k];
                    row[3 + k] = t * d[c][k];
                }
                row[6 + c] = -1.0;
                let wc = W2[c];
                cost += wc * r[c] * r[c];
                for a in 0..12 {
                    if row[a] == 0.0 {
                        continue;
                    }
                    jtr[a] += wc * row[a] * r[c];
                    for bb in 0..12 {
                        jtj[(a, bb)] += wc * row[a] * row[bb];
                    }
                }
            }
        }
        (jtj, jtr, cost)
    }

    /// Levenberg–Marquardt from `x`; returns the solution, its cost and the iterations.
    pub(super) fn solve(&self, mut x: V12) -> (V12, f64, usize) {
        let active = self.active();
        let mut lambda = 1e-3;
        // Each iteration's normal equations bring the cost at `x` (no pass of its own).
        let mut cost = f64::NAN;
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
                    if rel_change < ROUNDING || step.norm() <= 1e-15 * x.norm() {
                        return (x, cost, iters);
                    }
                    break;
                }
                // A step that leaves the cost within rounding of where it was: converged. The
                // step is taken (near the minimum the Gauss–Newton step is the better estimate,
                // which the cost can no longer tell); more damping would only repeat this, up to
                // 30 times.
                if tc.is_finite() && tc - cost <= ROUNDING * cost {
                    return (trial, tc, iters);
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        if iters == 0 {
            cost = self.cost(&x);
        }
        (x, cost, iters)
    }
}

/// The relative change of the cost below which a Levenberg–Marquardt step has converged: the
/// rounding of a sum of up to 10⁵ squares.
const ROUNDING: f64 = 1e-14;

/// Both sign branches are fitted on at most this many samples; the better one is then refined on
/// all the fitted samples (from so close a start that it takes a few iterations).
pub(super) const COARSE_FIT_SAMPLES: usize = 400;

/// The fitted constants as the passes over the record use them.
pub(super) struct Fitted {
    pub(super) t0: f64,
    pub(super) w0: Vec3,
    pub(super) b: Vec3,
    pub(super) s0: Sym3,
    /// `max(rms residual, MIN_POSITIVE)`, the quality's floor.
    pub(super) floor: f64,
}

impl Fitted {
    /// The constants of a fit `x` whose residual's root-mean-square is `rms_residual`, times
    /// measured from `t0`.
    pub(super) fn new(t0: f64, x: &V12, rms_residual: f64) -> Self {
        let (w0, b, s0) = unpack(x);
        Self {
            t0,
            w0,
            b,
            s0,
            floor: rms_residual.max(f64::MIN_POSITIVE),
        }
    }

    /// `ω_fit = ω₀ + I − b (t − t₀)`.
    #[inline]
    pub(super) fn omega(&self, integral: &Vec3, t: f64) -> Vec3 {
        self.w0 + integral - self.b * (t - self.t0)
    }

    /// `‖sym P − S₀ − hat(ω)²‖_F / (|ω|² + rms)`.
    #[inline]
    pub(super) fn quality(&self, w: &Vec3, s: &Sym3) -> f64 {
        (*s - self.s0 - Sym3::hat_squared(w)).norm() / (w.norm_squared() + self.floor)
    }
}
