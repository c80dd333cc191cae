//! Rotations and 3×3 tensor algebra for gyrofree.
//!
//! Everything the other gyrofree crates need about rotations and 3×3 tensors, with no I/O and no
//! panics on user data:
//!
//! - [`hat`] / [`vee`] (the Hodge dual), [`sym`], [`skew`], and [`Sym3`], a symmetric tensor by its
//!   six components;
//! - [`Rotation`]: an element of SO(3) with [`Rotation::exp`] and [`Rotation::log`] accurate at every
//!   angle (half-angle Rodrigues; the logarithm goes through the quaternion, never `acos` alone),
//!   composition, inverse, action on vectors and lossless conversion to and from nalgebra's
//!   `UnitQuaternion` and `Rotation3`;
//! - [`UnitQuaternion`]: `[w, x, y, z]` with the exponential map, the Hamilton product and the
//!   angle between two orientations;
//! - square roots of real symmetric tensors ([`roots`]): the PSD root, the ± pair of skew roots of
//!   `S = Ω²` (exact path, no eigensolver), the Frobenius-best skew-square approximant of a noisy `S`,
//!   and the existence test for a real square root.
//!
//! Conventions (docs/THEORY.md §0): `hat(ω) v = ω × v`, `sym(A) = (A + Aᵀ)/2`, `skew(A) = (A − Aᵀ)/2`.

mod error;
mod quaternion;
pub mod roots;
mod rotation;
mod sym3;

pub use error::So3Error;
pub use quaternion::UnitQuaternion;
pub use rotation::Rotation;
pub use sym3::Sym3;

/// 3-vector of `f64` (nalgebra).
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3×3 matrix of `f64` (nalgebra).
pub type Mat3 = nalgebra::Matrix3<f64>;

/// The skew tensor `Ω = hat(ω)` such that `Ω v = ω × v` for every `v`.
///
/// ```text
///            ⎡  0   −ω₃   ω₂ ⎤
/// hat(ω)  =  ⎢  ω₃   0   −ω₁ ⎥
///            ⎣ −ω₂   ω₁   0  ⎦
/// ```
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat, Vec3};
/// let w = Vec3::new(1.0, -2.0, 0.5);
/// let v = Vec3::new(0.3, 0.1, 4.0);
/// approx::assert_relative_eq!(hat(&w) * v, w.cross(&v), epsilon = 1e-15);
/// ```
#[inline]
#[must_use]
pub fn hat(omega: &Vec3) -> Mat3 {
    Mat3::new(
        0.0, -omega.z, omega.y, //
        omega.z, 0.0, -omega.x, //
        -omega.y, omega.x, 0.0,
    )
}

/// The axial vector of the skew part of `m`: `vee(hat(ω)) = ω`.
///
/// ```text
/// vee(M) = ½ (M₃₂ − M₂₃, M₁₃ − M₃₁, M₂₁ − M₁₂)  = −½ ε : M
/// ```
///
/// For a skew `M` this is the exact inverse of [`hat`]; for any `M` it equals `vee(skew(M))`.
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat, vee, Vec3};
/// let w = Vec3::new(1.0, -2.0, 0.5);
/// assert_eq!(vee(&hat(&w)), w);
/// ```
#[inline]
#[must_use]
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// The symmetric part `sym(A) = (A + Aᵀ)/2`.
///
/// # Examples
/// ```
/// use gyrofree_so3::{sym, skew, Mat3};
/// let a = Mat3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0);
/// assert_eq!(sym(&a) + skew(&a), a);
/// assert_eq!(sym(&a), sym(&a).transpose());
/// ```
#[inline]
#[must_use]
pub fn sym(a: &Mat3) -> Mat3 {
    (a + a.transpose()) * 0.5
}

/// The skew part `skew(A) = (A − Aᵀ)/2`.
///
/// # Examples
/// ```
/// use gyrofree_so3::{skew, Mat3};
/// let a = Mat3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0);
/// assert_eq!(skew(&a), -skew(&a).transpose());
/// ```
#[inline]
#[must_use]
pub fn skew(a: &Mat3) -> Mat3 {
    (a - a.transpose()) * 0.5
}

/// `hat(ω)² = ω ⊗ ω − |ω|² I`, formed directly (no matrix product, exactly symmetric).
///
/// # Examples
/// ```
/// use gyrofree_so3::{hat, hat_squared, Vec3};
/// let w = Vec3::new(0.2, -1.0, 3.0);
/// approx::assert_relative_eq!(hat_squared(&w), hat(&w) * hat(&w), epsilon = 1e-14);
/// ```
#[inline]
#[must_use]
pub fn hat_squared(omega: &Vec3) -> Mat3 {
    let (x, y, z) = (omega.x, omega.y, omega.z);
    // Diagonal formed as −(ωⱼ² + ωₖ²), not ωᵢ² − |ω|², so it has no cancellation.
    let (xy, xz, yz) = (x * y, x * z, y * z);
    Mat3::new(
        -(y * y + z * z),
        xy,
        xz, //
        xy,
        -(x * x + z * z),
        yz, //
        xz,
        yz,
        -(x * x + y * y),
    )
}
