use crate::{Mat3, So3Error, Vec3, hat, hat_squared};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion};

/// An element of SO(3), stored as its 3×3 matrix `R` (`RᵀR = I`, `det R = 1`).
///
/// In gyrofree a rotation usually maps body to space: `x = R X`. Composition is matrix
/// multiplication (`a * b` applies `b` first), the inverse is the transpose.
///
/// # Examples
/// ```
/// use gyrofree_so3::{Rotation, Vec3};
/// let r = Rotation::exp(&Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
/// let v = r * Vec3::new(1.0, 0.0, 0.0);
/// approx::assert_relative_eq!(v, Vec3::new(0.0, 1.0, 0.0), epsilon = 1e-15);
/// approx::assert_relative_eq!((r * r.inverse()).matrix(), &nalgebra::Matrix3::identity(), epsilon = 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    m: Mat3,
}

impl Default for Rotation {
    fn default() -> Self {
        Self::identity()
    }
}

/// `sin(x)/x`, exact at `x = 0`. Below |x| = 0.05 by its Taylor series to x⁸ (the first omitted
/// term, x¹⁰/11!, is below 3·10⁻²¹: exact in f64), which is cheaper than `sin` for the small
/// per-step angles of orientation integration.
#[inline]
fn sinc(x: f64) -> f64 {
    let x2 = x * x;
    if x2 < 0.0025 {
        1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0)))
    } else {
        x.sin() / x
    }
}

impl Rotation {
    /// The identity rotation.
    #[must_use]
    pub fn identity() -> Self {
        Self {
            m: Mat3::identity(),
        }
    }

    /// The exponential map `exp(hat(θ))`, in half-angle Rodrigues form (THEORY §6):
    ///
    /// ```text
    /// exp(hat(θ)) = I + a Θ + b Θ²,   Θ = hat(θ),  θ = |θ|,
    /// a = sin θ / θ,   b = ½ (sin(θ/2) / (θ/2))²
    /// ```
    ///
    /// No cancellation at any angle; only `θ = 0` needs a special case (`a = 1`, `b = ½`).
    ///
    /// # Examples
    /// ```
    /// use gyrofree_so3::{Rotation, Vec3};
    /// let r = Rotation::exp(&Vec3::new(0.3, -0.2, 0.1));
    /// approx::assert_relative_eq!(r.log(), Vec3::new(0.3, -0.2, 0.1), epsilon = 1e-15);
    /// ```
    #[must_use]
    pub fn exp(theta: &Vec3) -> Self {
        let angle = theta.norm();
        let a = sinc(angle);
        let h = sinc(0.5 * angle);
        let b = 0.5 * h * h;
        Self {
            m: Mat3::identity() + hat(theta) * a + hat_squared(theta) * b,
        }
    }

    /// The logarithm: the rotation vector `θ` with `exp(hat(θ)) = self` and `|θ| ≤ π`.
    ///
    /// Computed through the unit quaternion (largest-pivot extraction) as
    /// `θ = 2 atan2(|v|, w) v/|v|` with `w ≥ 0`, accurate from 0 up to and including π. At exactly
    /// π both `±θ` are logarithms; which one is returned depends on rounding.
    #[must_use]
    pub fn log(&self) -> Vec3 {
        let [w, x, y, z] = self.quaternion_wxyz();
        let v = Vec3::new(x, y, z);
        let n = v.norm();
        if n == 0.0 {
            return Vec3::zeros();
        }
        v * (2.0 * n.atan2(w) / n)
    }

    /// The rotation angle in `[0, π]`, accurate at every angle (`2 atan2(|v|, w)`).
    #[must_use]
    pub fn angle(&self) -> f64 {
        let [w, x, y, z] = self.quaternion_wxyz();
        2.0 * Vec3::new(x, y, z).norm().atan2(w)
    }

    /// The unit quaternion `[w, x, y, z]` of this rotation with `w ≥ 0`, extracted by the
    /// largest-pivot (Shepperd) method, so no component is computed from a small difference.
    #[must_use]
    pub fn quaternion_wxyz(&self) -> [f64; 4] {
        let m = &self.m;
        let (m00, m11, m22) = (m[(0, 0)], m[(1, 1)], m[(2, 2)]);
        let tr = m00 + m11 + m22;
        let mut q = if tr >= m00 && tr >= m11 && tr >= m22 {
            let s = 2.0 * (1.0 + tr).sqrt(); // 4w
            [
                0.25 * s,
                (m[(2, 1)] - m[(1, 2)]) / s,
                (m[(0, 2)] - m[(2, 0)]) / s,
                (m[(1, 0)] - m[(0, 1)]) / s,
            ]
        } else if m00 >= m11 && m00 >= m22 {
            let s = 2.0 * (1.0 + m00 - m11 - m22).sqrt(); // 4x
            [
                (m[(2, 1)] - m[(1, 2)]) / s,
                0.25 * s,
                (m[(0, 1)] + m[(1, 0)]) / s,
                (m[(0, 2)] + m[(2, 0)]) / s,
            ]
        } else if m11 >= m22 {
            let s = 2.0 * (1.0 + m11 - m00 - m22).sqrt(); // 4y
            [
                (m[(0, 2)] - m[(2, 0)]) / s,
                (m[(0, 1)] + m[(1, 0)]) / s,
                0.25 * s,
                (m[(1, 2)] + m[(2, 1)]) / s,
            ]
        } else {
            let s = 2.0 * (1.0 + m22 - m00 - m11).sqrt(); // 4z
            [
                (m[(1, 0)] - m[(0, 1)]) / s,
                (m[(0, 2)] + m[(2, 0)]) / s,
                (m[(1, 2)] + m[(2, 1)]) / s,
                0.25 * s,
            ]
        };
        if q[0] < 0.0 {
            q.iter_mut().for_each(|c| *c = -*c);
        }
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        q.map(|c| c / n)
    }

    /// The rotation of a unit quaternion `[w, x, y, z]` (normalised first; an error if it is zero
    /// or not finite).
    ///
    /// # Errors
    /// [`So3Error::NonFinite`] for a non-finite or zero quaternion.
    pub fn from_quaternion_wxyz(q: [f64; 4]) -> Result<Self, So3Error> {
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        if !n.is_finite() || n == 0.0 {
            return Err(So3Error::NonFinite {
                what: "quaternion (zero or non-finite norm)",
            });
        }
        let uq =
            UnitQuaternion::new_unchecked(Quaternion::new(q[0] / n, q[1] / n, q[2] / n, q[3] / n));
        Ok(Self::from(uq))
    }

    /// A rotation from a matrix, checked: `‖RᵀR − I‖_F ≤ tolerance` and `det R > 0`.
    ///
    /// # Errors
    /// [`So3Error::NonFinite`] or [`So3Error::NotRotation`].
    pub fn from_matrix(m: Mat3, tolerance: f64) -> Result<Self, So3Error> {
        if m.iter().any(|x| !x.is_finite()) {
            return Err(So3Error::NonFinite {
                what: "rotation matrix",
            });
        }
        let orthogonality_error = (m.transpose() * m - Mat3::identity()).norm();
        let determinant = m.determinant();
        if orthogonality_error > tolerance || determinant <= 0.0 {
            return Err(So3Error::NotRotation {
                orthogonality_error,
                determinant,
                tolerance,
            });
        }
        Ok(Self { m })
    }

    /// A rotation from a matrix the caller guarantees to be in SO(3); not checked.
    #[must_use]
    pub fn from_matrix_unchecked(m: Mat3) -> Self {
        Self { m }
    }

    /// The rotation matrix.
    #[must_use]
    pub fn matrix(&self) -> &Mat3 {
        &self.m
    }

    /// The inverse rotation (the transpose).
    #[must_use]
    pub fn inverse(&self) -> Self {
        Self {
            m: self.m.transpose(),
        }
    }

    /// `‖RᵀR − I‖_F`: how far the stored matrix is from orthogonal (round-off diagnostics).
    #[must_use]
    pub fn orthogonality_error(&self) -> f64 {
        (self.m.transpose() * self.m - Mat3::identity()).norm()
    }

    /// The angle between two rotations, `|log(aᵀ b)|`, accurate at every angle.
    #[must_use]
    pub fn angle_to(&self, other: &Self) -> f64 {
        (self.inverse() * *other).angle()
    }
}

impl std::ops::Mul for Rotation {
    type Output = Rotation;
    /// Composition: `(a * b) v = a (b v)`.
    fn mul(self, rhs: Rotation) -> Rotation {
        Rotation { m: self.m * rhs.m }
    }
}

impl std::ops::Mul<Vec3> for Rotation {
    type Output = Vec3;
    /// Action on a vector: `R v`.
    fn mul(self, rhs: Vec3) -> Vec3 {
        self.m * rhs
    }
}

impl From<UnitQuaternion<f64>> for Rotation {
    fn from(q: UnitQuaternion<f64>) -> Self {
        Self {
            m: q.to_rotation_matrix().into_inner(),
        }
    }
}

impl From<Rotation> for UnitQuaternion<f64> {
    fn from(r: Rotation) -> Self {
        let [w, x, y, z] = r.quaternion_wxyz();
        UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z))
    }
}

impl From<Rotation3<f64>> for Rotation {
    fn from(r: Rotation3<f64>) -> Self {
        Self { m: r.into_inner() }
    }
}

impl From<Rotation> for Rotation3<f64> {
    fn from(r: Rotation) -> Self {
        Rotation3::from_matrix_unchecked(r.m)
    }
}
