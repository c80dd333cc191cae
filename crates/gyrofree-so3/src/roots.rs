//! Square roots of real symmetric 3×3 tensors (research note, Appendices A/B; THEORY §4, §6).
//!
//! - [`sqrt_psd`]: the unique symmetric positive semi-definite root of a PSD tensor;
//! - [`skew_roots_exact`]: the ± pair of skew roots of `S = Ω²` with no eigensolver;
//! - [`skew_square_approx`]: the Frobenius-best approximant of a noisy `S` by the square of a skew
//!   tensor (Wan, Grossman-Ponemon, Kesari 2025);
//! - [`real_sqrt_existence`] / [`real_sqrt`]: whether any real square root exists (each negative
//!   eigenvalue of even multiplicity) and one such root.
//!
//! Eigen-decompositions use nalgebra's `SymmetricEigen` (Jacobi-free symmetric QR) on the symmetric
//! part, sorted descending ([`symmetric_eigen`]). Tolerances are *relative*: an absolute tolerance
//! `tol = relative_tolerance · ‖S‖` is applied, with `‖S‖` the Frobenius norm (for the eigenvalue
//! tests, the largest |eigenvalue|, which is the spectral norm).

use crate::{Mat3, So3Error, Sym3, Vec3, hat_squared, sym};

/// Default relative tolerance of the root tests: `1e-10 · ‖S‖`.
pub const DEFAULT_RELATIVE_TOLERANCE: f64 = 1e-10;

fn check_finite(s: &Mat3) -> Result<(), So3Error> {
    if s.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(So3Error::NonFinite {
            what: "symmetric tensor",
        })
    }
}

fn check_symmetric(s: &Mat3, relative_tolerance: f64) -> Result<(), So3Error> {
    let asymmetry = (s - s.transpose()).norm();
    let tolerance = relative_tolerance * s.norm();
    if asymmetry > tolerance {
        return Err(So3Error::NotSymmetric {
            asymmetry,
            tolerance,
        });
    }
    Ok(())
}

/// Eigen-decomposition of `sym(S)`: eigenvalues `λ₁ ≥ λ₂ ≥ λ₃` and the matrix whose columns are the
/// matching orthonormal eigenvectors, `sym(S) = V diag(λ) Vᵀ`.
///
/// # Examples
/// ```
/// use gyrofree_so3::{roots::symmetric_eigen, Mat3};
/// let (l, _v) = symmetric_eigen(&Mat3::from_diagonal(&[2.0, -1.0, 5.0].into()));
/// assert_eq!(l, [5.0, 2.0, -1.0]);
/// ```
#[must_use]
pub fn symmetric_eigen(s: &Mat3) -> ([f64; 3], Mat3) {
    let e = nalgebra::SymmetricEigen::new(sym(s));
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let values = idx.map(|i| e.eigenvalues[i]);
    let vectors = Mat3::from_columns(&idx.map(|i| e.eigenvectors.column(i).into_owned()));
    (values, vectors)
}

/// The unique symmetric positive semi-definite square root of a PSD tensor:
///
/// ```text
/// S = V diag(λ) Vᵀ, λᵢ ≥ 0   ⇒   √S = V diag(√λ) Vᵀ,   (√S)² = S
/// ```
///
/// Eigenvalues in `[−tol, 0)` (round-off) are treated as 0, `tol = relative_tolerance · max|λ|`.
///
/// # Errors
/// [`So3Error::NonFinite`], [`So3Error::NotSymmetric`] (beyond `relative_tolerance · ‖S‖`), or
/// [`So3Error::NotPositiveSemidefinite`] with the eigenvalues.
///
/// # Examples
/// ```
/// use gyrofree_so3::{roots::sqrt_psd, Mat3};
/// let s = Mat3::new(4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0);
/// let r = sqrt_psd(&s, 1e-12).unwrap();
/// approx::assert_relative_eq!(r * r, s, epsilon = 1e-13);
/// ```
pub fn sqrt_psd(s: &Mat3, relative_tolerance: f64) -> Result<Mat3, So3Error> {
    check_finite(s)?;
    check_symmetric(s, relative_tolerance)?;
    let (l, v) = symmetric_eigen(s);
    let tolerance = relative_tolerance * l[0].abs().max(l[2].abs());
    if l[2] < -tolerance {
        return Err(So3Error::NotPositiveSemidefinite {
            eigenvalues: l,
            tolerance,
        });
    }
    let d = Vec3::from(l.map(|x| x.max(0.0).sqrt()));
    Ok(v * Mat3::from_diagonal(&d) * v.transpose())
}

/// The ± pair of skew square roots `±hat(ω)` of `S = hat(ω)²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkewRootPair {
    /// One root's axial vector; the other root is `−omega`. `|omega| = μ`.
    pub omega: Vec3,
    /// Frobenius residual `‖S − hat(ω)²‖` of the returned root.
    pub residual: f64,
}

impl SkewRootPair {
    /// Both roots' axial vectors, `[ω, −ω]`.
    #[must_use]
    pub fn roots(&self) -> [Vec3; 2] {
        [self.omega, -self.omega]
    }
}

/// The ± pair of skew roots of `S = Ω²` by the exact shortcut of THEORY §4, with no eigensolver:
///
/// ```text
/// S = ω⊗ω − |ω|² I   ⇒   ω⊗ω = S − ½ tr(S) I
/// j = argmaxⱼ (ω⊗ω)ⱼⱼ,   ω = ± colⱼ(ω⊗ω) / √(ω⊗ω)ⱼⱼ
/// ```
///
/// The candidate is then verified: `‖S − hat(ω)²‖_F ≤ relative_tolerance · ‖S‖_F`. `S = 0` gives
/// `ω = 0`.
///
/// # Errors
/// [`So3Error::NonFinite`], or [`So3Error::NotSquareOfSkew`] carrying the eigenvalues of `S` (computed
/// only on this error path) when the spectrum is not `{0, −μ², −μ²}` within the tolerance.
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat_squared, roots::skew_roots_exact, Vec3};
/// let w = Vec3::new(3.0, -20.0, 7.5);
/// let pair = skew_roots_exact(&hat_squared(&w), 1e-12).unwrap();
/// let best = if (pair.omega - w).norm() < (pair.omega + w).norm() { pair.omega } else { -pair.omega };
/// approx::assert_relative_eq!(best, w, max_relative = 1e-14);
/// ```
pub fn skew_roots_exact(s: &Mat3, relative_tolerance: f64) -> Result<SkewRootPair, So3Error> {
    check_finite(s)?;
    let outer = s - Mat3::identity() * (0.5 * s.trace());
    let diag = [outer[(0, 0)], outer[(1, 1)], outer[(2, 2)]];
    let j = if diag[0] >= diag[1] && diag[0] >= diag[2] {
        0
    } else if diag[1] >= diag[2] {
        1
    } else {
        2
    };
    let d = diag[j];
    let omega = if d > 0.0 {
        outer.column(j).into_owned() / d.sqrt()
    } else {
        Vec3::zeros()
    };
    let residual = (s - hat_squared(&omega)).norm();
    let tolerance = relative_tolerance * s.norm();
    if residual > tolerance {
        return Err(So3Error::NotSquareOfSkew {
            eigenvalues: symmetric_eigen(s).0,
            residual,
            tolerance,
        });
    }
    Ok(SkewRootPair { omega, residual })
}

/// The Frobenius-best approximant of a symmetric tensor by the square of a skew tensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkewSquareApprox {
    /// Unit axis (eigenvector of the largest eigenvalue). Its sign is arbitrary.
    pub axis: Vec3,
    /// `μ = |ω| ≥ 0`.
    pub mu: f64,
    /// `ω = μ · axis` (one of the pair `±ω`).
    pub omega: Vec3,
    /// `‖sym(S) − hat(ω)²‖_F`, the distance from `sym(S)` to the set of skew squares.
    pub residual: f64,
    /// Eigenvalues of `sym(S)`, descending.
    pub eigenvalues: [f64; 3],
}

/// The Frobenius-best approximant of `sym(S)` by a square `hat(ω)²` of a skew tensor (Wan,
/// Grossman-Ponemon, Kesari 2025; THEORY §4):
///
/// ```text
/// λ₁ ≥ λ₂ ≥ λ₃ eigenvalues of sym(S),   axis = eigenvector of λ₁,
/// μ² = max(0, −(λ₂ + λ₃)/2),             ω = μ · axis
/// ```
///
/// Exact (`residual ≈ 0`) when `S` is a skew square. On non-finite input the result carries NaN; use
/// [`skew_square_approx_checked`] for user data.
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat_squared, roots::skew_square_approx, Vec3};
/// let w = Vec3::new(1.0, 2.0, -2.0);
/// let a = skew_square_approx(&hat_squared(&w));
/// approx::assert_relative_eq!(a.mu, 3.0, max_relative = 1e-14);
/// assert!(a.residual < 1e-13);
/// ```
#[must_use]
pub fn skew_square_approx(s: &Mat3) -> SkewSquareApprox {
    let (l, v) = symmetric_eigen(s);
    let axis = v.column(0).into_owned();
    let mu = (-(l[1] + l[2]) * 0.5).max(0.0).sqrt();
    let omega = axis * mu;
    let residual = (sym(s) - hat_squared(&omega)).norm();
    SkewSquareApprox {
        axis,
        mu,
        omega,
        residual,
        eigenvalues: l,
    }
}

/// The residual `‖sym S − hat(ω)²‖_F` of [`skew_square_approx`] without an eigen-decomposition
/// (several times cheaper, for callers that need only it): the largest eigenvalue λ₁ by Newton's
/// method on the characteristic polynomial from a point above it — Samuelson's bound, exact where
/// λ₂ = λ₃ as on a skew square, where that is provably above λ₁ (right of the inflection, the
/// cubic and its slope positive), else a Gershgorin bound — (monotone: the cubic is convex and
/// increasing there), its eigenvector from the cross products of the rows of
/// `S − λ₁ I`, and `ω = μ v₁` with `μ² = max(0, −(tr S − λ₁)/2)`. The residual is formed from the
/// matrix, not from eigenvalue differences, so on an exact `hat(ω)²` it is round-off of `|ω|²`.
/// Equal to [`skew_square_approx`]'s residual to round-off where λ₁ is simple; where it is not
/// (a body at rest: every eigenvalue noise), a residual of the same size.
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat_squared, roots::{skew_square_approx, skew_square_residual}, Mat3, Vec3};
/// let s = hat_squared(&Vec3::new(1.0, 2.0, -2.0)) + Mat3::new(0.1, 0.02, 0.0, 0.02, -0.05, 0.03, 0.0, 0.03, 0.07);
/// let r = skew_square_residual(&s);
/// approx::assert_relative_eq!(r, skew_square_approx(&s).residual, max_relative = 1e-12);
/// assert!(skew_square_residual(&hat_squared(&Vec3::new(1.0, 2.0, -2.0))) < 1e-13);
/// ```
#[must_use]
pub fn skew_square_residual(s: &Mat3) -> f64 {
    skew_square_residual_sym(&Sym3::from_mat(s))
}

/// [`skew_square_residual`] of a symmetric matrix given by its six components (what the fused
/// estimator keeps per sample), without forming a 3×3 matrix.
///
/// # Examples
/// ```
/// use gyrofree_so3::{Sym3, Vec3, roots::skew_square_residual_sym};
/// assert!(skew_square_residual_sym(&Sym3::hat_squared(&Vec3::new(1.0, 2.0, -2.0))) < 1e-13);
/// ```
#[must_use]
pub fn skew_square_residual_sym(a: &Sym3) -> f64 {
    let Sym3 {
        xx,
        yy,
        zz,
        xy,
        xz,
        yz,
    } = *a;
    let c1 = xx + yy + zz;
    let c2 = xx * yy + xx * zz + yy * zz - xy * xy - xz * xz - yz * yz;
    let c3 = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
    let p = |x: f64| ((x - c1) * x + c2) * x - c3;
    let dp = |x: f64| (3.0 * x - 2.0 * c1) * x + c2;
    let gershgorin = (xx + xy.abs() + xz.abs())
        .max(yy + xy.abs() + yz.abs())
        .max(zz + xz.abs() + yz.abs());
    // Samuelson's bound λ₁ ≤ m + √(2/3 · Σ(λ − m)²), m = tr S / 3, is attained where λ₂ = λ₃, as
    // on a skew square: near one, Newton starts within the noise's square of λ₁. Raised by a
    // few ulps of ‖S‖ against rounding, and used only where it provably lies above λ₁: right of
    // the inflection point m with p and p′ positive (left of λ₁ but right of m, p′ < 0 or p ≤ 0).
    let norm2 = a.norm_squared();
    let dev2 = (norm2 - c1 * c1 / 3.0).max(0.0);
    let samuelson = c1 / 3.0 + (2.0 / 3.0 * dev2).sqrt() + 1e-15 * norm2.sqrt();
    let above = samuelson < gershgorin
        && samuelson >= c1 / 3.0
        && p(samuelson) > 0.0
        && dp(samuelson) > 0.0;
    let mut x = if above { samuelson } else { gershgorin };
    for _ in 0..100 {
        let d = dp(x);
        // Stops where the slope is no longer positive (or NaN) or the step no longer descends.
        let next = x - p(x) / d;
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
            || next.partial_cmp(&x) != Some(std::cmp::Ordering::Less)
        {
            break;
        }
        x = next;
    }
    let l1 = x;
    // The eigenvector of λ₁: the largest cross product of two rows of S − λ₁ I.
    let rows = [
        Vec3::new(xx - l1, xy, xz),
        Vec3::new(xy, yy - l1, yz),
        Vec3::new(xz, yz, zz - l1),
    ];
    let crosses = [
        rows[0].cross(&rows[1]),
        rows[0].cross(&rows[2]),
        rows[1].cross(&rows[2]),
    ];
    let mut v = crosses[0];
    for c in &crosses[1..] {
        if c.norm_squared() > v.norm_squared() {
            v = *c;
        }
    }
    let mu2 = (-(c1 - l1) * 0.5).max(0.0);
    let n2 = v.norm_squared();
    // ω = μ u with u the unit eigenvector, as in `skew_square_approx`.
    let hat2 = if n2 > 0.0 && mu2 > 0.0 {
        Sym3::hat_squared(&(v * (mu2.sqrt() / n2.sqrt())))
    } else {
        Sym3::default()
    };
    (*a - hat2).norm()
}

/// [`skew_square_approx`] with a finiteness check.
///
/// # Errors
/// [`So3Error::NonFinite`] when `S` holds NaN or an infinity.
pub fn skew_square_approx_checked(s: &Mat3) -> Result<SkewSquareApprox, So3Error> {
    check_finite(s)?;
    Ok(skew_square_approx(s))
}

/// Whether a real symmetric tensor has a real square root, and the decomposition used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealSqrtExistence {
    /// `true` iff every negative eigenvalue has even multiplicity (within the tolerance).
    pub exists: bool,
    /// Eigenvalues, descending.
    pub eigenvalues: [f64; 3],
    /// Orthonormal eigenvectors (columns), in the order of `eigenvalues`.
    pub eigenvectors: Mat3,
    /// Absolute tolerance used: eigenvalues below `−tolerance` count as negative, and two negative
    /// eigenvalues within `tolerance` of each other count as one of multiplicity two.
    pub tolerance: f64,
}

/// Decides whether `S` (symmetric) has a real square root `R` (`R² = S`, `R` not necessarily
/// symmetric): true iff each negative eigenvalue has even multiplicity (note, Appendix A).
///
/// In 3-D that means: no negative eigenvalue, or exactly two equal negative ones. The tolerance is
/// `relative_tolerance · max|λ|`.
///
/// # Errors
/// [`So3Error::NonFinite`], [`So3Error::NotSymmetric`].
///
/// # Examples
/// ```
/// use gyrofree_so3::{roots::real_sqrt_existence, Mat3};
/// let yes = real_sqrt_existence(&Mat3::from_diagonal(&[-1.0, -1.0, 2.0].into()), 1e-12).unwrap();
/// let no = real_sqrt_existence(&Mat3::from_diagonal(&[-1.0, 2.0, 3.0].into()), 1e-12).unwrap();
/// assert!(yes.exists && !no.exists);
/// ```
pub fn real_sqrt_existence(
    s: &Mat3,
    relative_tolerance: f64,
) -> Result<RealSqrtExistence, So3Error> {
    check_finite(s)?;
    check_symmetric(s, relative_tolerance)?;
    let (l, v) = symmetric_eigen(s);
    let tolerance = relative_tolerance * l[0].abs().max(l[2].abs());
    let negatives = l.iter().filter(|&&x| x < -tolerance).count();
    let exists = match negatives {
        0 => true,
        2 => (l[1] - l[2]).abs() <= tolerance,
        _ => false,
    };
    Ok(RealSqrtExistence {
        exists,
        eigenvalues: l,
        eigenvectors: v,
        tolerance,
    })
}

/// One real square root `R` of a symmetric `S` (`R² = S`) when it exists:
///
/// ```text
/// no negative eigenvalue:           R = √S (the PSD root)
/// λ₂ = λ₃ = −μ² < 0, λ₁ ≥ 0:        R = √λ₁ e₁e₁ᵀ + μ (e₃e₂ᵀ − e₂e₃ᵀ)
/// ```
///
/// # Errors
/// [`So3Error::NoRealSquareRoot`] when none exists, and the errors of [`real_sqrt_existence`].
///
/// # Examples
/// ```
/// use gyrofree_so3::{roots::real_sqrt, Mat3};
/// let s = Mat3::from_diagonal(&[-4.0, 9.0, -4.0].into());
/// let r = real_sqrt(&s, 1e-12).unwrap();
/// approx::assert_relative_eq!(r * r, s, epsilon = 1e-13);
/// ```
pub fn real_sqrt(s: &Mat3, relative_tolerance: f64) -> Result<Mat3, So3Error> {
    let e = real_sqrt_existence(s, relative_tolerance)?;
    if !e.exists {
        return Err(So3Error::NoRealSquareRoot {
            eigenvalues: e.eigenvalues,
            tolerance: e.tolerance,
        });
    }
    let l = e.eigenvalues;
    let v = e.eigenvectors;
    let col = |i: usize| v.column(i).into_owned();
    if l[2] >= -e.tolerance {
        let d = Vec3::from(l.map(|x| x.max(0.0).sqrt()));
        return Ok(v * Mat3::from_diagonal(&d) * v.transpose());
    }
    let (e1, e2, e3) = (col(0), col(1), col(2));
    let mu = (-(l[1] + l[2]) * 0.5).sqrt();
    Ok(e1 * e1.transpose() * l[0].max(0.0).sqrt()
        + (e3 * e2.transpose() - e2 * e3.transpose()) * mu)
}
