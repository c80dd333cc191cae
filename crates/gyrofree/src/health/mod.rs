//! Whether a record's readings are what its array file says (THEORY §8f): detection of any
//! departure from a rigid motion beyond the record's noise, as a test with a stated false-alarm
//! chance per record.
//!
//! - [`parity`]: per sample, what the readings leave unexplained by a rigid motion with the
//!   estimated ω, whitened by each channel's own noise level (the noise model's yardstick);
//! - [`scan`]: the parity summed over windows of every dyadic length, each against its noise,
//!   the thresholds shared by the record's windows so that a correct record of any length is
//!   flagged with chance at most [`FALSE_ALARM`].

pub mod identify;
mod lsq;
pub(crate) mod parity;
pub(crate) mod scan;

use gyrofree_array::Channel;
use gyrofree_so3::{Sym3, Vec3};
use parity::Parity;
use scan::{Correlation, OmegaError, Scan, ScanWork, scan};

/// The chance that a correct record (rigid, its array file right) is flagged, per record.
/// Bonferroni's sharing makes the real chance lower (the windows overlap).
pub const FALSE_ALARM: f64 = 1e-4;

/// The relative error allowed in `hat(ω)²` as model error rather than inconsistency: 0.05 %
/// of `|hat(ω)²|`, above the quadrature error of ω at 20 kHz (≈ 10⁻⁶ on the fixtures) and of
/// the 4th-order rule down to ≈ 10 kHz, below what a sensor turned by 1° or a scale error of
/// 0.5 % produce during a motion.
pub const MODEL_TOLERANCE: f64 = 5e-4;

/// The pseudo-inverse of a symmetric positive semi-definite matrix (a Gram matrix), its
/// eigenvalues below `rel_tol` times the largest taken as zero; `None` when an entry is not
/// finite or the eigen-decomposition does not converge in 200 sweeps (nalgebra's own
/// `pseudo_inverse` never returns on a NaN).
pub(crate) fn gram_pseudo_inverse(
    m: nalgebra::DMatrix<f64>,
    rel_tol: f64,
) -> Option<nalgebra::DMatrix<f64>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let e = nalgebra::SymmetricEigen::try_new(m, f64::EPSILON, 200)?;
    let top = e.eigenvalues.iter().copied().fold(0.0, f64::max);
    let inv = e.eigenvalues.map(|l| {
        if l > rel_tol * top && l > 0.0 {
            1.0 / l
        } else {
            0.0
        }
    });
    let v = &e.eigenvectors;
    Some(v * nalgebra::DMatrix::from_diagonal(&inv) * v.transpose())
}

/// The inputs of [`detect`] for one record.
pub(crate) struct Record<'a> {
    /// The accelerometer channels.
    pub(crate) channels: &'a [Channel],
    /// Per channel, its noise level (the yardstick).
    pub(crate) sigma: &'a [f64],
    /// The readings at the examined samples (sample-major, every channel).
    pub(crate) rows: &'a [f64],
    /// ω at every sample, and every how many samples one is examined.
    pub(crate) omega: &'a [Vec3],
    pub(crate) stride: usize,
    /// The fitted sym-P offset.
    pub(crate) s0: Sym3,
    /// Per examined sample, the posterior information of `omega` there (its covariance's
    /// inverse, (rad/s)⁻²); empty: ω taken as exact.
    pub(crate) omega_info: &'a [Sym3],
}

/// The test's buffers and the record's per-sample inputs, reused from record to record.
#[derive(Debug, Clone, Default)]
pub(crate) struct Workspace {
    /// The parity operator and the parity series (one vector of every channel per examined
    /// sample) of the last test.
    pub(crate) parity: Parity,
    pub(crate) p: Vec<f64>,
    tol: Vec<f64>,
    /// Per examined sample, whether it is tested (false: a clipped sample).
    pub(crate) include: Vec<bool>,
    /// Per examined sample, its noise variance over the interior's (≥ 1).
    pub(crate) factor: Vec<f64>,
    /// How the noise of consecutive examined samples is correlated.
    pub(crate) correlation: Correlation,
    scan: ScanWork,
    /// The examined samples' ω, and the parity's sensitivity to an error of ω.
    omega: Vec<Vec3>,
    sensitivity: Vec<f64>,
}

/// The test's result on one record.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Detection {
    /// The record's figure: above 1 the readings depart from every rigid motion beyond their
    /// noise (0 when the array leaves nothing to test).
    pub(crate) figure: f64,
    /// The examined samples `[first, last)` where the departure is largest.
    pub(crate) worst: (usize, usize),
    /// Degrees of freedom of the parity per sample (0: nothing to test).
    pub(crate) dim: usize,
}

/// The parity of `r`'s channels but those `left_out` at its `m` examined samples into `p` (one
/// vector of the parity's width a sample, each channel over its noise level) and each sample's
/// model tolerance into `tol`; `false` when the channels leave nothing to test.
fn fill_parity(
    r: &Record<'_>,
    left_out: &[bool],
    parity: &mut Parity,
    p: &mut Vec<f64>,
    tol: &mut Vec<f64>,
    m: usize,
) -> bool {
    if !parity.set(r.channels, r.sigma, left_out) {
        return false;
    }
    let (k, width) = (parity.channels(), parity.width());
    p.clear();
    p.resize(m * width, 0.0);
    tol.clear();
    // By index: a stepped iterator over ω walks it with `nth` at every sample.
    let stride = r.stride.max(1);
    let samples = (r.rows.len() / k.max(1))
        .min(m)
        .min(r.omega.len().div_ceil(stride));
    for (j, (row, out)) in r
        .rows
        .chunks_exact(k)
        .zip(p.chunks_exact_mut(width))
        .take(samples)
        .enumerate()
    {
        let h = Sym3::hat_squared(&r.omega[j * stride]);
        parity.sample(row, &(h + r.s0), out);
        tol.push(parity.sym_gain * MODEL_TOLERANCE * h.norm());
    }
    true
}

/// The parity series of `r` (every channel, [`fill_parity`]) at the examined samples the
/// workspace's `include` counts, less its mean (a constant is no fault: the channels' biases
/// put one there): the residual whose squares a fault's correction is fitted to make least.
/// `None` when the channels leave nothing to test; else the residual and the parity's width
/// (its values per sample).
pub(crate) fn parity_residual(r: &Record<'_>, work: &mut Workspace) -> Option<(Vec<f64>, usize)> {
    let m = work.include.len();
    let all = vec![false; r.channels.len()];
    if !fill_parity(r, &all, &mut work.parity, &mut work.p, &mut work.tol, m) {
        return None;
    }
    let width = work.parity.width();
    let rows: Vec<&[f64]> = work
        .p
        .chunks_exact(width)
        .zip(&work.include)
        .filter(|(_, keep)| **keep)
        .map(|(row, _)| row)
        .collect();
    let n = rows.len().max(1) as f64;
    let mut mean = vec![0.0; width];
    for row in &rows {
        for (a, v) in mean.iter_mut().zip(*row) {
            *a += v / n;
        }
    }
    Some((
        rows.iter()
            .flat_map(|row| row.iter().zip(&mean).map(|(v, a)| v - a))
            .collect(),
        width,
    ))
}

/// The consistency test of one record (the workspace's `include`, `factor` and `correlation`
/// set for it, one entry per examined sample); `per_sample` receives each examined sample's
/// figure.
pub(crate) fn detect(
    r: &Record<'_>,
    left_out: &[bool],
    work: &mut Workspace,
    per_sample: Option<&mut Vec<f64>>,
) -> Detection {
    let Workspace {
        parity,
        p,
        tol,
        include,
        factor,
        correlation,
        scan: scan_work,
        omega,
        sensitivity,
    } = work;
    let m = include.len();
    if !fill_parity(r, left_out, parity, p, tol, m) {
        if let Some(q) = per_sample {
            q.clear();
            q.resize(m, 0.0);
        }
        return Detection::default();
    }
    let width = parity.width();
    // ω is an estimate: where its error is known, a window's parity is judged with the part
    // that error puts there.
    let uncertain = (r.omega_info.len() == m).then(|| {
        omega.clear();
        omega.extend(r.omega.iter().step_by(r.stride.max(1)).take(m));
        parity.omega_sensitivity(sensitivity);
        OmegaError {
            omega,
            info: r.omega_info,
            sensitivity,
        }
    });
    let Scan { figure, worst } = scan(
        p,
        width,
        parity.dim,
        include,
        tol,
        factor,
        correlation,
        uncertain.as_ref(),
        FALSE_ALARM,
        per_sample,
        scan_work,
    );
    Detection {
        figure,
        worst,
        dim: parity.dim,
    }
}

#[cfg(test)]
mod tests {
    use super::gram_pseudo_inverse;
    use nalgebra::DMatrix;

    #[test]
    fn the_pseudo_inverse_of_a_gram_matrix_and_of_one_with_a_nan() {
        // Rank 2 in three dimensions: the pseudo-inverse's defining identities.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 0.5, -1.0, 3.0, 0.25]);
        let g = &a * a.transpose();
        let p = gram_pseudo_inverse(g.clone(), 1e-12).unwrap();
        assert!((&g * &p * &g - &g).norm() < 1e-10 * g.norm());
        assert!((&p * &g * &p - &p).norm() < 1e-10 * p.norm());
        // A NaN: refused, where nalgebra's own pseudo-inverse would not return.
        let mut bad = g;
        bad[(1, 1)] = f64::NAN;
        assert!(gram_pseudo_inverse(bad, 1e-12).is_none());
    }
}
