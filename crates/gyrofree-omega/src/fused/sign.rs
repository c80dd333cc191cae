//! The sign of ω when α does not fix it: the evidence of gravity (THEORY §4, "sign").
//!
//! The specific force at a body point, `f = Qᵀ(a − g)`, turns in the body frame as
//! `ḟ = −ω × f + Qᵀ ȧ`. When the rotation is steady (the only case where α leaves the sign open),
//! the translational part `Qᵀ a` of a point on a rigid body is, to first order, a constant `A` in
//! the body frame (the centripetal acceleration of a point off the spin axis, or zero), so
//! `ḟ = −ω × (f − A)`: gravity, `f − A = −Qᵀ g`, turns about ω, and `−ω` turns it the other
//! way. Over segments of the record, integrated so that no noise is differentiated,
//!
//! ```text
//! r_j = Δf_j + ∫_j ω × f dt − (∫_j ω dt) × A,     E(ω) = min_A Σ_j |r_j|²
//! ```
//!
//! and `E(mirrored ω) / E(ω)` is the gravity margin. A spin about the vertical leaves gravity
//! fixed in the body and gives no evidence (margin ≈ 1).

use super::{Fitted, FusedFit, Mat3, Problem, Sym3, V12, Vec3, unpack, with_omega0};

/// Sign margins at or above this say the sign is fixed (by α, or by gravity).
pub const SIGN_MARGIN_CLEAR: f64 = 1.5;

/// What fixed the sign of ω in the fused estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SignEvidence {
    /// α (the integral of skew P), through `hat(ω)² = sym P` along the record.
    #[default]
    Alpha,
    /// Gravity turning in the body frame (the record's α left it open).
    Gravity,
    /// The caller's ω(0) ([`FusedOptions::omega0_hint`](super::FusedOptions::omega0_hint)): the record fixed no sign.
    Hint,
    /// Nothing: the two signs fit the record equally well (a steady spin about the vertical,
    /// say); the + branch at the sample of largest |ω| of the Algorithm I seed is returned.
    Undetermined,
}

/// Integrated sums of one segment of the record, from which `r_j` follows for any ω(0):
/// with `ω = ω₀ + u`, `∫ω × f = ω₀ × F + U`, `∫ω = ω₀ T + W`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Segment {
    df: Vec3,
    f: Vec3,
    uf: Vec3,
    u: Vec3,
    t: f64,
}

/// Up to this many segments.
const SEGMENTS: usize = 64;

/// The segments of a record with `u(k)` the fitted ω minus ω(0) at sample k (called in order)
/// and `f` the specific force at any body point.
pub(super) fn segments(
    t: &[f64],
    f: &[Vec3],
    mut u: impl FnMut(usize) -> Vec3,
    out: &mut Vec<Segment>,
) {
    out.clear();
    let n = t.len().min(f.len());
    if n < 2 {
        return;
    }
    let m = SEGMENTS.min((n - 1) / 2).max(1);
    let len = (n - 1).div_ceil(m);
    let mut prev_u = u(0);
    let mut seg = Segment::default();
    let mut start = 0;
    for k in 1..n {
        let uk = u(k);
        let h = t[k] - t[k - 1];
        seg.f += (f[k] + f[k - 1]) * (0.5 * h);
        seg.uf += (uk.cross(&f[k]) + prev_u.cross(&f[k - 1])) * (0.5 * h);
        seg.u += (uk + prev_u) * (0.5 * h);
        seg.t += h;
        prev_u = uk;
        if k - start == len || k == n - 1 {
            seg.df = f[k] - f[start];
            out.push(seg);
            seg = Segment::default();
            start = k;
        }
    }
}

/// `E(ω₀) = min_A Σ_j |Δf_j + ∫ω × f − (∫ω) × A|²`.
pub(super) fn gravity_cost(segments: &[Segment], w0: &Vec3) -> f64 {
    // r_j = c_j − hat(W_j) A with c_j = Δf_j + ω₀ × F_j + U_j and W_j = ω₀ T_j + W_j(u).
    let row = |s: &Segment| {
        (
            s.df + w0.cross(&s.f) + s.uf,
            gyrofree_so3::hat(&(w0 * s.t + s.u)),
        )
    };
    let (mut m, mut v) = (Mat3::zeros(), Vec3::zeros());
    for (c, h) in segments.iter().map(row) {
        m += h.transpose() * h;
        v += h.transpose() * c;
    }
    let a = m
        .svd(true, true)
        .solve(&v, 1e-12 * m.norm())
        .unwrap_or_else(|_| Vec3::zeros());
    segments
        .iter()
        .map(row)
        .map(|(c, h)| (c - h * a).norm_squared())
        .sum()
}

/// The gravity margin `(E(other) + ε) / (E(best) + ε)` of ω(0) `w0` against `w0_mirror`, and
/// whether the mirror fits gravity better; ε the round-off level of the segments.
pub(super) fn gravity_margin(segments: &[Segment], w0: &Vec3, w0_mirror: &Vec3) -> (f64, bool) {
    let e = gravity_cost(segments, w0);
    let em = gravity_cost(segments, w0_mirror);
    let scale = segments
        .iter()
        .map(|s| s.f.norm() / s.t.max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max);
    let eps = segments.len() as f64 * (1e-10 * scale).powi(2) + f64::MIN_POSITIVE;
    let (best, other) = if em < e { (em, e) } else { (e, em) };
    ((other + eps) / (best + eps), em < e)
}

/// The sign decision: α's margin when it is clear, else gravity's, else the caller's hint.
/// Returns (flip to the mirror branch, reported margin, evidence).
pub(super) fn decide(
    alpha_margin: f64,
    gravity: Option<(f64, bool)>,
    hint: Option<&Vec3>,
    w0: &Vec3,
    w0_mirror: &Vec3,
) -> (bool, f64, SignEvidence) {
    if alpha_margin >= SIGN_MARGIN_CLEAR {
        return (false, alpha_margin, SignEvidence::Alpha);
    }
    let gm = gravity.map_or(1.0, |g| g.0);
    let margin = alpha_margin.max(gm);
    if let Some((g, mirror_better)) = gravity
        && g >= SIGN_MARGIN_CLEAR
    {
        return (mirror_better, margin, SignEvidence::Gravity);
    }
    if let Some(h) = hint {
        let flip = (w0_mirror - h).norm() < (w0 - h).norm();
        return (flip, margin, SignEvidence::Hint);
    }
    (false, margin, SignEvidence::Undetermined)
}

/// The fit after the sign decision.
pub(super) struct Settled {
    pub(super) x: V12,
    pub(super) cost: f64,
    pub(super) iterations: usize,
    /// The other branch (ω mirrored at the pivot sample).
    pub(super) mirror: V12,
    pub(super) margin: f64,
    pub(super) evidence: SignEvidence,
    pub(super) gravity_margin: Option<f64>,
}

/// A fit refined on every fitted sample, its sign settled, and its constants: what the complete
/// and the partial estimator share between their seeds and their smoothers.
pub(super) struct Solved {
    pub(super) settled: Settled,
    pub(super) fitted: Fitted,
    /// Root-mean-square residual of the fit over the fitted samples.
    pub(super) rms_residual: f64,
    /// How many samples the fit used.
    pub(super) samples_used: usize,
    /// The largest ‖sym P‖ of the fitted samples.
    pub(super) scale: f64,
}

impl Solved {
    /// The coarse problem's best fit `coarse` refined on every sample of `fine` (when the coarse
    /// problem took every `coarse_step`-th), its sign settled ([`settle`], with the largest
    /// ‖sym P‖ of the fitted samples as the scale), and the constants of the result (times from
    /// `t0`).
    pub(super) fn new(
        fine: &Problem<'_>,
        (mut x, mut cost, mut iterations): (V12, f64, usize),
        coarse_step: usize,
        pivot: (Vec3, f64),
        t0: f64,
        hint: Option<&Vec3>,
        gravity: impl FnOnce(&V12, &V12) -> Option<(f64, bool)>,
    ) -> Self {
        if coarse_step > 1 {
            let (xf, cf, itf) = fine.solve(x);
            (x, cost, iterations) = (xf, cf, iterations + itf);
        }
        let samples_used = fine.len();
        let scale = fine.s.iter().map(Sym3::norm).fold(0.0, f64::max);
        let settled = settle(fine, (x, cost, iterations), pivot, scale, hint, gravity);
        let rms_residual = (settled.cost / samples_used as f64).sqrt();
        Self {
            fitted: Fitted::new(t0, &settled.x, rms_residual),
            settled,
            rms_residual,
            samples_used,
            scale,
        }
    }

    /// The estimator's report of this fit, with the sym P offset and the noise levels the caller
    /// settled.
    pub(super) fn report(&self, sym_offset: Mat3, sym_noise: f64, alpha_noise: f64) -> FusedFit {
        FusedFit {
            omega0: self.fitted.w0,
            alpha_bias: self.fitted.b,
            sym_offset,
            rms_residual: self.rms_residual,
            sign_margin: self.settled.margin,
            sign_evidence: self.settled.evidence,
            gravity_margin: self.settled.gravity_margin,
            mirror_omega0: unpack(&self.settled.mirror).0,
            samples_used: self.samples_used,
            iterations: self.settled.iterations,
            sym_noise,
            alpha_noise,
        }
    }
}

/// Decides the sign of a fit `(x, cost, iterations)` of `problem`: α's margin (the same fit with
/// ω mirrored at the pivot sample, `ω(t*) → −ω(t*)`, `i_star` the integral of α there and
/// `t_star` its time from the first sample), else gravity's — `gravity(x, mirror)` gives
/// `(margin, mirror fits better)` when the caller has the specific force — else the hint. A
/// flip refits from the mirror.
pub(super) fn settle(
    problem: &Problem<'_>,
    (mut x, mut cost, mut iterations): (V12, f64, usize),
    (i_star, t_star): (Vec3, f64),
    scale: f64,
    hint: Option<&Vec3>,
    gravity: impl FnOnce(&V12, &V12) -> Option<(f64, bool)>,
) -> Settled {
    let mirror_of = |x: &V12| {
        let (w0, b, _) = unpack(x);
        let w_star = w0 + i_star - b * t_star;
        with_omega0(x, &(-w_star - i_star + b * t_star))
    };
    let mut mirror = mirror_of(&x);
    let alpha_margin = margin(cost, problem.cost(&mirror), problem.len(), scale);
    let gravity = if alpha_margin < SIGN_MARGIN_CLEAR {
        gravity(&x, &mirror)
    } else {
        None
    };
    let (flip, margin, evidence) = decide(
        alpha_margin,
        gravity,
        hint,
        &unpack(&x).0,
        &unpack(&mirror).0,
    );
    if flip {
        let (xf, cf, itf) = problem.solve(mirror);
        mirror = mirror_of(&xf);
        (x, cost, iterations) = (xf, cf, iterations + itf);
    }
    Settled {
        x,
        cost,
        iterations,
        mirror,
        margin,
        evidence,
        gravity_margin: gravity.map(|g| g.0),
    }
}

/// The sign margin `(other + ε) / (best + ε)`, ε the round-off level of `samples` residuals of
/// sym P of magnitude `scale`, so exact records whose two branches both fit to round-off give 1,
/// not a ratio of rounding errors.
pub(super) fn margin(best: f64, other: f64, samples: usize, scale: f64) -> f64 {
    let eps = samples as f64 * (1e-12 * scale).powi(2) + f64::MIN_POSITIVE;
    (other + eps) / (best + eps)
}
