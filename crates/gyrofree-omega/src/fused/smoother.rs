//! The two-filter smoother of ω on cells with exact sufficient statistics.

use super::{Fitted, FusedWorkspace, Mat3, NoiseLevels, Sym3, Vec3, hth_sym};

/// Exact sufficient statistics of a cell's measurements for a common correction `δ`: with
/// `ωₖ = fₖ + δ` (`fₖ` the fitted ω) and `Zₖ = zₖ − tr(zₖ) I`, `zₖ = sym Pₖ − S₀`, the sums
/// `Σ HₖᵀHₖ` and `Σ Hₖᵀ(zₖ − hat(ωₖ)²)` of the Gauss–Newton step at any `δ` are polynomials in `δ`
/// whose coefficients are these sums.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Cell {
    /// First sample.
    pub(super) start: usize,
    /// Samples.
    pub(super) n: usize,
    /// Σ f.
    pub(super) f: Vec3,
    /// Σ f fᵀ.
    pub(super) ff: Sym3,
    /// Σ |f|² f.
    pub(super) f3: Vec3,
    /// Σ Z.
    pub(super) z: Sym3,
    /// Σ Z f.
    pub(super) zf: Vec3,
    /// A cell linearised at the fitted ω (partial arrays): `Σ HᵀWH` and `Σ HᵀW(z − hat(f)²)`
    /// over the observed components, so the step at `δ` is `(HH, Hr − HH δ)`.
    pub(super) linear: Option<(Mat3, Vec3)>,
}

/// The sums of `sym P` over a cell that the first pass can form before the fit: with
/// `s′ = s − tr(s) I`, `u = I − I_ref`, `τ′ = t − t_ref` (the cell's first sample as reference, so
/// the sums stay well conditioned however long the record), and `f = f_ref + u − b τ′`,
/// `Σ Z f = (Σ s′) f_ref + Σ s′u − (Σ s′τ′) b − S₀′ Σ f` and `Σ Z = Σ s′ − n S₀′`.
/// The same references give the sums of the fitted ω without another pass: with
/// `g = u − b τ′`, `Σf = n f_ref + Σg` and `Σffᵀ`, `Σ|f|²f` follow from the moments of (u, τ′)
/// up to third order kept here.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct CellMoments {
    pub(super) i_ref: Vec3,
    pub(super) t_ref: f64,
    /// Σ s.
    pub(super) s: Sym3,
    /// Σ s′ u.
    pub(super) su: Vec3,
    /// Σ s′ τ′.
    pub(super) st: Sym3,
    /// Σ u, Σ τ′, Σ u uᵀ, Σ u τ′, Σ τ′².
    pub(super) u: Vec3,
    pub(super) t1: f64,
    pub(super) uu: Sym3,
    pub(super) ut: Vec3,
    pub(super) t2: f64,
    /// Σ |u|² u, Σ |u|² τ′, Σ τ′ u uᵀ, Σ τ′² u, Σ τ′³.
    pub(super) u3: Vec3,
    pub(super) u2t: f64,
    pub(super) tuu: Sym3,
    pub(super) t2u: Vec3,
    pub(super) t3: f64,
}

impl CellMoments {
    /// Adds sample `(s, I, t)`.
    #[inline]
    pub(super) fn add(&mut self, s: &Sym3, i: &Vec3, t: f64) {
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
    pub(super) fn omega_sums(&self, n: f64, f_ref: &Vec3, b: &Vec3) -> (Vec3, Sym3, Vec3) {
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
    pub(super) fn normal(&self, d: &Vec3) -> (Mat3, Vec3) {
        let (hh, hr) = self.normal_sym(d);
        (hh.to_mat(), hr)
    }

    /// [`Cell::normal`] with `Σ HᵀH` by its six components.
    pub(super) fn normal_sym(&self, d: &Vec3) -> (Sym3, Vec3) {
        if let Some((hh, hr)) = self.linear {
            return (Sym3::from_mat(&hh), hr - hh * d);
        }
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
        (hth_sym(w2, &ww), zw * 2.0 - w2w * 4.0)
    }
}

/// One measurement update of a cell in information form with `z = sym P − S₀ ≈ hat(ω)²`:
///
/// ```text
/// Λ⁺ = P⁻¹ + Σ HᵀH / r,   δ⁺ = δ + (Λ⁺)⁻¹ Σ Hᵀ(z − hat(ω)²) / r
/// ```
///
/// Returns `(δ⁺, P⁺, Λ⁺, P⁻¹)`, symmetric matrices by their six components.
pub(super) fn update(
    d: &Vec3,
    p: &Sym3,
    cell: &Cell,
    r: f64,
    at: Option<&Vec3>,
) -> (Vec3, Sym3, Sym3, Sym3) {
    let Some(p_inv) = sym_inverse(p) else {
        return (*d, *p, Sym3::default(), Sym3::default());
    };
    // Linearised at `at` (the last pass's smoothed correction) or at the prediction: the
    // innovation at `d` of `hat(ω)²` linearised at x is `Σ Hᵀρ(x) + Σ HᵀH (x − d)`.
    let (hh, hr) = match at {
        None => cell.normal_sym(d),
        Some(x) => {
            let (hh, hr) = cell.normal_sym(x);
            (hh, hr + hh.mul_vec(&(x - d)))
        }
    };
    let ir = 1.0 / r;
    let lambda = p_inv + hh * ir;
    match sym_inverse(&lambda) {
        Some(p_new) => {
            // Trust region: hat(ω)² is quadratic, so near ω = 0 a Gauss–Newton step can leap far
            // beyond the prior; limit it to 3 prior standard deviations (Mahalanobis).
            let mut step = p_new.mul_vec(&(hr * ir));
            let m = step.dot(&p_inv.mul_vec(&step)).max(0.0).sqrt();
            if m > MAX_STEP_SIGMA {
                step *= MAX_STEP_SIGMA / m;
            }
            (d + step, p_new, lambda, p_inv)
        }
        None => (*d, *p, p_inv, p_inv),
    }
}

/// The inverse of a symmetric 3×3 matrix by its six cofactors ([`Sym3::inverse`]); `None` when
/// the determinant is 0.
pub(super) fn sym_inverse(m: &Sym3) -> Option<Sym3> {
    m.inverse()
}

/// Largest smoother update, in prior standard deviations.
pub(super) const MAX_STEP_SIGMA: f64 = 3.0;

/// The cells' sums of ω_fit and sym P (`m` samples each), all from the first pass's moments,
/// into `ws.cells`.
pub(super) fn build_cells(n: usize, fitted: &Fitted, m: usize, ws: &mut FusedWorkspace) {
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
}

/// Two-filter extended Kalman smoother of ω: a forward and a backward filter of the correction
/// `δ = ω − ω_fit` (a random walk: process noise `σ_α² Δt²` per sample step, since ω_fit already
/// follows the increments of the bias-corrected α), each updating with `hat(ω)² = sym P − S₀`
/// cell by cell, combined at every cell as `Λ_s = Λ_f + Λ_b`, `δ_s = Λ_s⁻¹(Λ_f δ_f + Λ_b δ_b)`
/// (the backward filter's prediction, so no measurement counts twice). Both start from `δ = 0`
/// with a prior covariance of 10³ process-noise steps. Runs over the cells in `ws.cells`
/// ([`build_cells`]), the combined corrections into `ws.corr` (for [`for_each_correction`]).
pub(super) fn filter(t: &[f64], noise: &NoiseLevels, ws: &mut FusedWorkspace) {
    if filter_at(t, noise, ws, false).disagreement <= RELINEARISE_CHI2 {
        return;
    }
    for _ in 0..MAX_RELINEARISATIONS {
        ws.lin.clear();
        ws.lin.extend_from_slice(&ws.corr);
        if filter_at(t, noise, ws, true).step < RELINEARISE_STEP {
            break;
        }
    }
}

/// What one pass of the filters found.
struct Pass {
    /// The largest forward–backward disagreement of a cell (χ² with 3 degrees of freedom).
    disagreement: f64,
    /// The largest change of a cell's correction from its linearisation point, in posterior
    /// standard deviations (0 on the first pass).
    step: f64,
}

/// Above this χ²₃ of a cell's forward and backward estimates against their covariances (the
/// upper 10⁻⁶ quantile) the one linearisation has failed somewhere (on a slow record the filters
/// can lose the branch of `hat(ω)²` near ω = 0 and go on confident) and the smoother is
/// relinearised at its own corrections until they settle (an iterated extended smoother).
pub(super) const RELINEARISE_CHI2: f64 = 30.66;

/// At most this many relinearised passes.
pub(super) const MAX_RELINEARISATIONS: usize = 40;

/// The passes stop when no cell's correction moves by more than this many of its posterior
/// standard deviations.
pub(super) const RELINEARISE_STEP: f64 = 0.05;

fn filter_at(t: &[f64], noise: &NoiseLevels, ws: &mut FusedWorkspace, iterated: bool) -> Pass {
    let n = t.len();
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
    let p0 = Sym3::scalar((noise.alpha_var * h_mean * h_mean * 1e3).max(f64::MIN_POSITIVE));
    // The forward filter ((δ, Λ) after each cell's update) and the backward one (its prediction
    // (δ, Λ) at each cell, before the cell's update) in one loop: two independent chains of
    // dependent 3×3 steps, which the processor overlaps.
    ws.forward.clear();
    ws.backward.clear();
    ws.backward.resize(nc, (Vec3::zeros(), Sym3::default()));
    let (mut d, mut p) = (Vec3::zeros(), p0);
    let (mut db, mut pb) = (Vec3::zeros(), p0);
    for (j, cell) in cells.iter().enumerate() {
        if j > 0 {
            p += Sym3::scalar(q_between(j));
        }
        let (dn, pn, lambda, _) = update(&d, &p, cell, r, iterated.then(|| &ws.lin[j]));
        (d, p) = (dn, pn);
        ws.forward.push((d, lambda));
        let jb = nc - 1 - j;
        let (dbn, pbn, _, lb) = update(&db, &pb, &cells[jb], r, iterated.then(|| &ws.lin[jb]));
        ws.backward[jb] = (db, lb);
        if jb > 0 {
            (db, pb) = (dbn, pbn + Sym3::scalar(q_between(jb)));
        }
    }
    // Combined: Λ_s = Λ_f + Λ_b, δ_s = Λ_s⁻¹(Λ_f δ_f + Λ_b δ_b); the disagreement
    // (δ_f − δ_b)ᵀ (Λ_f⁻¹ + Λ_b⁻¹)⁻¹ (δ_f − δ_b) with (Λ_f⁻¹ + Λ_b⁻¹)⁻¹ = Λ_f Λ_s⁻¹ Λ_b.
    let mut pass = Pass {
        disagreement: 0.0,
        step: 0.0,
    };
    ws.corr.clear();
    ws.corr_info.clear();
    for (j, (&(df, lf), &(db, lb))) in ws.forward.iter().zip(&ws.backward).enumerate() {
        let ls = lf + lb;
        ws.corr_info.push(ls);
        let c = match sym_inverse(&ls) {
            Some(ps) => {
                let e = df - db;
                let chi2 = lf.mul_vec(&e).dot(&ps.mul_vec(&lb.mul_vec(&e)));
                pass.disagreement = pass.disagreement.max(chi2);
                ps.mul_vec(&(lf.mul_vec(&df) + lb.mul_vec(&db)))
            }
            None => df,
        };
        if iterated {
            let m = c - ws.lin[j];
            pass.step = pass.step.max(m.dot(&ls.mul_vec(&m)).max(0.0).sqrt());
        }
        ws.corr.push(c);
    }
    pass
}

/// Calls `f(k, δₖ)` for every sample `k < n` in order, with the correction `δ` of the cells
/// interpolated linearly between cell centres (constant beyond the first and last centres; zero
/// when there are no cells). Segment j runs from the first sample at or after centre j to the
/// last before centre j + 1.
pub(super) fn for_each_correction(
    cells: &[Cell],
    corr: &[Vec3],
    n: usize,
    mut f: impl FnMut(usize, Vec3),
) {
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
