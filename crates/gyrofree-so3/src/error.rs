/// Errors of the SO(3) and square-root routines. Each variant carries the numbers a user needs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum So3Error {
    /// The input contains NaN or an infinity.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A matrix offered as a rotation is not orthogonal with determinant +1.
    #[error(
        "matrix is not a rotation: ‖RᵀR − I‖ = {orthogonality_error:e}, det R = {determinant} (tolerance {tolerance:e})"
    )]
    NotRotation {
        /// Frobenius norm of `RᵀR − I`.
        orthogonality_error: f64,
        /// Determinant of the matrix.
        determinant: f64,
        /// Tolerance applied.
        tolerance: f64,
    },
    /// A symmetric tensor has a negative eigenvalue beyond the tolerance, so it has no PSD root.
    #[error(
        "tensor is not positive semi-definite: eigenvalues {eigenvalues:?} (tolerance {tolerance:e})"
    )]
    NotPositiveSemidefinite {
        /// Eigenvalues, descending.
        eigenvalues: [f64; 3],
        /// Absolute tolerance applied to the smallest eigenvalue.
        tolerance: f64,
    },
    /// A symmetric tensor is not the square `Ω²` of a skew tensor (spectrum not `{0, −μ², −μ²}`).
    #[error(
        "tensor is not the square of a skew tensor: eigenvalues {eigenvalues:?}, residual {residual:e} (tolerance {tolerance:e})"
    )]
    NotSquareOfSkew {
        /// Eigenvalues, descending.
        eigenvalues: [f64; 3],
        /// Frobenius residual ‖S − hat(ω)²‖ of the exact-path candidate.
        residual: f64,
        /// Absolute tolerance applied to the residual.
        tolerance: f64,
    },
    /// A symmetric tensor has no real square root: a negative eigenvalue of odd multiplicity.
    #[error(
        "tensor has no real square root: negative eigenvalue(s) of odd multiplicity in {eigenvalues:?} (tolerance {tolerance:e})"
    )]
    NoRealSquareRoot {
        /// Eigenvalues, descending.
        eigenvalues: [f64; 3],
        /// Absolute tolerance used to decide equality and sign of eigenvalues.
        tolerance: f64,
    },
    /// The input tensor is not symmetric within the tolerance.
    #[error("tensor is not symmetric: ‖A − Aᵀ‖ = {asymmetry:e} (tolerance {tolerance:e})")]
    NotSymmetric {
        /// Frobenius norm of `A − Aᵀ`.
        asymmetry: f64,
        /// Absolute tolerance applied.
        tolerance: f64,
    },
}
