//! The information limit of an array on a motion (THEORY §8c), from the readings themselves so
//! that partial arrays (single-axis sensors) are bounded too.
//!
//! Per sample k a channel of direction n at X reads `n·((hat(α_k + b) + s(ω_k) + S₀) X + q_k)`
//! plus white noise σ, with `α_k = (ω_{k+1} − ω_k)/h`, `s(ω) = hat(ω)²`, the constants b (α bias)
//! and S₀ (sym-P offset) and the specific force q_k a nuisance of every sample. Eliminating q_k
//! (projecting the readings off the channels' directions) leaves the static 9 × 9 information
//! `F = Xᵀ W_q X` of `[α + b; s + S₀]`, the same at every sample; the motion enters only through
//! `∂s/∂ω` at the true ω. The Fisher matrix over every ω_k and the constants is then
//! block-tridiagonal plus a dense border: its inverse's diagonal blocks come from a forward Schur
//! recursion and a backward sweep, the constants' part from their Schur complement. A rate
//! sensor (a gyroscope triad) adds the rows `ω_k + b_g` with noise σ_g and a bias prior.

use crate::health::parity::{motion_coefficients, sym_coefficients};
use gyrofree_so3::Vec3;
use nalgebra::{Matrix3, Matrix6, SMatrix, SymmetricEigen};

type M9 = SMatrix<f64, 9, 9>;
type M3x6 = SMatrix<f64, 3, 6>;
type M6x3 = SMatrix<f64, 6, 3>;
/// The constants: b (3), S₀ (6), the rate biases (3).
const NC: usize = 12;
type M3c = SMatrix<f64, 3, NC>;
type Mc = SMatrix<f64, NC, NC>;

/// One accelerometer channel: where it sits and what it senses (unit), body frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Position (m).
    pub position: Vec3,
    /// Unit sensing direction.
    pub direction: Vec3,
}

/// A gyroscope triad's noise (rad/s per channel) and bias prior (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateSensor {
    /// White noise per channel, rad/s.
    pub noise: f64,
    /// A-priori standard deviation of each channel's bias, rad/s.
    pub bias_sd: f64,
}

/// The static information of an array: `F = Xᵀ W_q X` of `[α; sym P]` with q eliminated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Static {
    pub(crate) f: M9,
}

/// The coefficients of α (`(X × n)`, the parity's motion coefficients without q's) and of the
/// six sym-P components in `n·(P X)`.
fn coefficients(a: &Axis) -> ([f64; 3], [f64; 6]) {
    let m = motion_coefficients(&a.direction, &a.position);
    (
        [m[0], m[1], m[2]],
        sym_coefficients(&a.direction, &a.position),
    )
}

impl Static {
    /// The array's static information at channel noise `sigma` (m/s²).
    pub(crate) fn new(axes: &[Axis], sigma: f64) -> Self {
        let mut xx = M9::zeros();
        let mut xn = SMatrix::<f64, 9, 3>::zeros();
        let mut nn = Matrix3::zeros();
        for a in axes {
            let (ca, cs) = coefficients(a);
            let row = SMatrix::<f64, 9, 1>::from_iterator(ca.into_iter().chain(cs));
            xx += row * row.transpose();
            xn += row * a.direction.transpose();
            nn += a.direction * a.direction.transpose();
        }
        let nn_inv = pseudo_inverse(&nn);
        let f = (xx - xn * nn_inv * xn.transpose()) / (sigma * sigma);
        Self { f }
    }

    fn gaa(&self) -> Matrix3<f64> {
        self.f.fixed_view::<3, 3>(0, 0).into_owned()
    }
    fn gas(&self) -> M3x6 {
        self.f.fixed_view::<3, 6>(0, 3).into_owned()
    }
    fn gss(&self) -> Matrix6<f64> {
        self.f.fixed_view::<6, 6>(3, 3).into_owned()
    }

    /// α's information once whatever the readings see of sym P is taken out (its Schur
    /// complement): the array determines α when it is positive definite.
    pub(crate) fn alpha_information(&self) -> Matrix3<f64> {
        let gas = self.gas();
        self.gaa() - gas * pseudo_inverse(&self.gss()) * gas.transpose()
    }

    /// Whether the array determines α at every sample, whatever ω is: α's information is
    /// positive definite, its smallest eigenvalue above 10⁻⁹ of the largest.
    pub(crate) fn determines_alpha(&self) -> bool {
        let e = SymmetricEigen::new(self.alpha_information()).eigenvalues;
        let top = e.iter().copied().fold(0.0, f64::max);
        top > 0.0 && e.iter().all(|&l| l > 1e-9 * top)
    }

    /// The static surrogate of the bound: the A-criterion `tr F⁻¹` of `[α; sym P]` (infinite for
    /// an array that leaves a direction of them unseen).
    pub(crate) fn surrogate(&self) -> f64 {
        let e = SymmetricEigen::new(self.f);
        let top = e.eigenvalues.iter().copied().fold(0.0, f64::max);
        if top <= 0.0 {
            return f64::INFINITY;
        }
        e.eigenvalues
            .iter()
            .map(|&l| if l > 1e-12 * top { 1.0 / l } else { 1e12 / top })
            .sum()
    }
}

/// The pseudo-inverse of a symmetric positive semi-definite D × D matrix (the health
/// module's, eigenvalues below 10⁻¹² of the largest taken as zero); NaN where it has none (a
/// non-finite entry), so the bound it enters is refused.
fn pseudo_inverse<const D: usize>(m: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
    let dynamic = nalgebra::DMatrix::from_fn(D, D, |r, c| m[(r, c)]);
    crate::health::gram_pseudo_inverse(dynamic, 1e-12).map_or_else(
        || SMatrix::<f64, D, D>::from_element(f64::NAN),
        |p| SMatrix::<f64, D, D>::from_fn(|r, c| p[(r, c)]),
    )
}

/// `∂ s(ω) / ∂ω`, s by its components (xx, yy, zz, xy, xz, yz).
fn d_sym(w: &Vec3) -> M6x3 {
    let (x, y, z) = (w.x, w.y, w.z);
    M6x3::from_row_slice(&[
        0.0,
        -2.0 * y,
        -2.0 * z,
        -2.0 * x,
        0.0,
        -2.0 * z,
        -2.0 * x,
        -2.0 * y,
        0.0,
        y,
        x,
        0.0,
        z,
        0.0,
        x,
        0.0,
        z,
        y,
    ])
}

/// The sums over samples of the per-sample bounds: `Σ tr Cov(ω_k)`, `Σ tr Cov(α_k)` and the
/// samples counted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Sums {
    pub(crate) omega: f64,
    pub(crate) alpha: f64,
    pub(crate) samples: usize,
}

/// The bound's buffers, reused from motion to motion.
#[derive(Debug, Clone, Default)]
pub(crate) struct Work {
    diag: Vec<Matrix3<f64>>,
    upper: Vec<Matrix3<f64>>,
    cross: Vec<M3c>,
    sig_inv: Vec<Matrix3<f64>>,
    y: Vec<M3c>,
    x: Vec<M3c>,
    g: Vec<Matrix3<f64>>,
    /// The blocks `Cov(ω_k, ω_{k+1})` of A⁻¹.
    off: Vec<Matrix3<f64>>,
}

/// Adds the bound of one motion (true ω at every sample, step `h` s) to `sums`; `None` when the
/// Fisher matrix is singular (the design does not determine ω).
pub(crate) fn add_motion(
    st: &Static,
    rate: Option<&RateSensor>,
    omega: &[Vec3],
    h: f64,
    work: &mut Work,
    sums: &mut Sums,
) -> Option<()> {
    let n = omega.len();
    if n < 2 {
        return Some(());
    }
    let (gaa, gas, gss) = (st.gaa(), st.gas(), st.gss());
    let ih = 1.0 / h;
    let Work {
        diag,
        upper,
        cross,
        sig_inv,
        y,
        x,
        g,
        off,
    } = work;
    diag.clear();
    diag.resize(n, Matrix3::zeros());
    upper.clear();
    upper.resize(n, Matrix3::zeros());
    cross.clear();
    cross.resize(n, M3c::zeros());
    let mut e = Mc::zeros();
    // Per sample (but the last, which has no α): the blocks of M_kᵀ F M_k with
    // M_k = [[−I/h, I/h, I, 0], [D_k, 0, 0, I]] over (ω_k, ω_{k+1}, b, S₀).
    let mut e_acc = M9::zeros();
    for k in 0..n - 1 {
        let d = d_sym(&omega[k]);
        let gas_d = gas * d; // 3×3
        let dt_gss = d.transpose() * gss; // 3×6
        diag[k] += gaa * (ih * ih) - (gas_d + gas_d.transpose()) * ih + dt_gss * d;
        diag[k + 1] += gaa * (ih * ih);
        upper[k] += -gaa * (ih * ih) + gas_d.transpose() * ih;
        // (ω_k, b) and (ω_k, S₀).
        let cb = -gaa * ih + gas_d.transpose();
        let cs = -gas * ih + dt_gss;
        let cb1 = gaa * ih;
        let cs1 = gas * ih;
        for r in 0..3 {
            for c in 0..3 {
                cross[k][(r, c)] += cb[(r, c)];
                cross[k + 1][(r, c)] += cb1[(r, c)];
            }
            for c in 0..6 {
                cross[k][(r, 3 + c)] += cs[(r, c)];
                cross[k + 1][(r, 3 + c)] += cs1[(r, c)];
            }
        }
        e_acc += st.f;
    }
    e.fixed_view_mut::<9, 9>(0, 0).copy_from(&e_acc);
    match rate {
        Some(g) => {
            let w = 1.0 / (g.noise * g.noise);
            for k in 0..n {
                diag[k] += Matrix3::identity() * w;
                for i in 0..3 {
                    cross[k][(i, 9 + i)] += w;
                }
            }
            for i in 0..3 {
                e[(9 + i, 9 + i)] += w * n as f64 + 1.0 / (g.bias_sd * g.bias_sd);
            }
        }
        None => {
            // No rate biases: their block decoupled.
            for i in 0..3 {
                e[(9 + i, 9 + i)] = 1.0;
            }
        }
    }
    recursion((diag, upper, cross), (sig_inv, y), (x, g, off))?;
    let mut btab = Mc::zeros();
    for k in 0..n {
        btab += cross[k].transpose() * x[k];
    }
    let schur = e - btab;
    let schur = (schur + schur.transpose()) * 0.5;
    let s_inv = pseudo_inverse(&schur);
    let cov = |a: usize, b: usize| x[a] * s_inv * x[b].transpose();
    for k in 0..n {
        let ckk = g[k] + cov(k, k);
        sums.omega += ckk.trace();
        if k + 1 < n {
            let c1 = g[k + 1] + cov(k + 1, k + 1);
            let ck1 = off[k] + cov(k, k + 1);
            sums.alpha += (ckk + c1 - ck1 - ck1.transpose()).trace() * ih * ih;
        }
    }
    sums.samples += n;
    (sums.omega.is_finite() && sums.alpha.is_finite()).then_some(())
}

/// The block-tridiagonal information of ω (`diag`, `upper`) with its coupling to the constants
/// (`cross`) solved: forward Schur recursion (`Σ_k⁻¹`, `y_k`), then backward `x = A⁻¹ B`, the
/// diagonal blocks `g` of A⁻¹ and the next-diagonal ones `off`. `None` when a block is singular.
fn recursion(
    (diag, upper, cross): (&[Matrix3<f64>], &[Matrix3<f64>], &[M3c]),
    (sig_inv, y): (&mut Vec<Matrix3<f64>>, &mut Vec<M3c>),
    (x, g, off): (
        &mut Vec<M3c>,
        &mut Vec<Matrix3<f64>>,
        &mut Vec<Matrix3<f64>>,
    ),
) -> Option<()> {
    let n = diag.len();
    sig_inv.clear();
    y.clear();
    for k in 0..n {
        let mut s = diag[k];
        let mut yk = cross[k];
        if k > 0 {
            let ut_si = upper[k - 1].transpose() * sig_inv[k - 1];
            s -= ut_si * upper[k - 1];
            yk -= ut_si * y[k - 1];
        }
        let si = s.try_inverse()?;
        if !si.iter().all(|v| v.is_finite()) {
            return None;
        }
        sig_inv.push(si);
        y.push(yk);
    }
    // Backward: x = A⁻¹ B, the diagonal blocks g of A⁻¹ and the next-diagonal ones.
    x.clear();
    x.resize(n, M3c::zeros());
    g.clear();
    g.resize(n, Matrix3::zeros());
    x[n - 1] = sig_inv[n - 1] * y[n - 1];
    g[n - 1] = sig_inv[n - 1];
    off.clear();
    off.resize(n, Matrix3::zeros());
    for k in (0..n - 1).rev() {
        x[k] = sig_inv[k] * (y[k] - upper[k] * x[k + 1]);
        let l = sig_inv[k] * upper[k];
        g[k] = sig_inv[k] + l * g[k + 1] * l.transpose();
        off[k] = -l * g[k + 1];
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> Vec<Axis> {
        let p = [
            Vec3::new(0.03, 0.0, 0.0),
            Vec3::new(-0.01, 0.03, 0.0),
            Vec3::new(-0.01, -0.03, 0.0),
            Vec3::new(0.0, 0.0, 0.04),
        ];
        p.iter()
            .flat_map(|x| {
                [Vec3::x(), Vec3::y(), Vec3::z()].map(|d| Axis {
                    position: *x,
                    direction: d,
                })
            })
            .collect()
    }

    /// The closed form of a spin at rest in ω: with α's rows only (no sym-P sensitivity at ω = 0),
    /// ω_k is the integral of α from an unknown start and the bound grows with it; at ω ≠ 0 it
    /// is finite, falls with the noise and with a larger array (σ / baseline).
    #[test]
    fn the_bound_scales_with_the_noise_and_the_baseline() {
        let omega: Vec<Vec3> = (0..200)
            .map(|k| Vec3::new(20.0 + 0.1 * k as f64, 5.0, -3.0))
            .collect();
        let bound = |axes: &[Axis], sigma: f64| {
            let st = Static::new(axes, sigma);
            let mut s = Sums::default();
            add_motion(&st, None, &omega, 1e-4, &mut Work::default(), &mut s).unwrap();
            (s.omega / s.samples as f64).sqrt()
        };
        let a = tetra();
        let b1 = bound(&a, 0.5);
        let b2 = bound(&a, 1.0);
        assert!((b2 / b1 - 2.0).abs() < 1e-9, "{b1} {b2}");
        let doubled: Vec<Axis> = a
            .iter()
            .map(|x| Axis {
                position: x.position * 2.0,
                ..*x
            })
            .collect();
        // Twice the baseline: every coefficient of α and sym P doubles, so the bound halves.
        assert!((bound(&doubled, 0.5) / b1 - 0.5).abs() < 1e-9);
        assert!(Static::new(&a, 0.5).determines_alpha());
        // Three triads on a line do not determine α about that line.
        let line: Vec<Axis> = a
            .iter()
            .map(|x| Axis {
                position: Vec3::new(x.position.x, 0.0, 0.0),
                ..*x
            })
            .collect();
        assert!(!Static::new(&line, 0.5).determines_alpha());
    }
}
