//! Symmetric 3×3 tensors stored by their six independent components.

use crate::{Mat3, Vec3};

/// A symmetric 3×3 tensor by its six independent components (48 bytes instead of a [`Mat3`]'s
/// 72: records of `sym P` keep one per sample).
///
/// ```text
///        ⎡ xx  xy  xz ⎤
///  S  =  ⎢ xy  yy  yz ⎥
///        ⎣ xz  yz  zz ⎦
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sym3 {
    /// `S₁₁`.
    pub xx: f64,
    /// `S₂₂`.
    pub yy: f64,
    /// `S₃₃`.
    pub zz: f64,
    /// `S₁₂ = S₂₁`.
    pub xy: f64,
    /// `S₁₃ = S₃₁`.
    pub xz: f64,
    /// `S₂₃ = S₃₂`.
    pub yz: f64,
}

impl Sym3 {
    /// The symmetric part `sym(A) = (A + Aᵀ)/2` of any 3×3 matrix.
    ///
    /// # Examples
    /// ```
    /// use gyrofree_so3::{sym, Mat3, Sym3};
    /// let a = Mat3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0);
    /// assert_eq!(Sym3::from_mat(&a).to_mat(), sym(&a));
    /// ```
    #[inline]
    #[must_use]
    pub fn from_mat(a: &Mat3) -> Self {
        Self {
            xx: a[(0, 0)],
            yy: a[(1, 1)],
            zz: a[(2, 2)],
            xy: 0.5 * (a[(0, 1)] + a[(1, 0)]),
            xz: 0.5 * (a[(0, 2)] + a[(2, 0)]),
            yz: 0.5 * (a[(1, 2)] + a[(2, 1)]),
        }
    }

    /// The full matrix.
    #[inline]
    #[must_use]
    pub fn to_mat(&self) -> Mat3 {
        Mat3::new(
            self.xx, self.xy, self.xz, //
            self.xy, self.yy, self.yz, //
            self.xz, self.yz, self.zz,
        )
    }

    /// `hat(ω)² = ω ⊗ ω − |ω|² I`, with the diagonal formed as `−(ωⱼ² + ωₖ²)` (no cancellation),
    /// equal component for component to [`crate::hat_squared`].
    #[inline]
    #[must_use]
    pub fn hat_squared(w: &Vec3) -> Self {
        let (x, y, z) = (w.x, w.y, w.z);
        Self {
            xx: -(y * y + z * z),
            yy: -(x * x + z * z),
            zz: -(x * x + y * y),
            xy: x * y,
            xz: x * z,
            yz: y * z,
        }
    }

    /// `ω ⊗ ω`.
    #[inline]
    #[must_use]
    pub fn outer(w: &Vec3) -> Self {
        Self {
            xx: w.x * w.x,
            yy: w.y * w.y,
            zz: w.z * w.z,
            xy: w.x * w.y,
            xz: w.x * w.z,
            yz: w.y * w.z,
        }
    }

    /// `c I`.
    #[inline]
    #[must_use]
    pub fn scalar(c: f64) -> Self {
        Self {
            xx: c,
            yy: c,
            zz: c,
            ..Self::default()
        }
    }

    /// The trace.
    #[inline]
    #[must_use]
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }

    /// The weight of each component (xx, yy, zz, xy, xz, yz) in the squared Frobenius norm.
    pub const FROBENIUS_WEIGHTS: [f64; 6] = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];

    /// The components in the order xx, yy, zz, xy, xz, yz.
    #[inline]
    #[must_use]
    pub fn components(&self) -> [f64; 6] {
        [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz]
    }

    /// The components flagged in `mask` (xx, yy, zz, xy, xz, yz), the others 0: what a partial
    /// array determines of sym P.
    #[inline]
    #[must_use]
    pub fn masked(&self, mask: &[bool; 6]) -> Self {
        let c = self.components();
        let at = |i: usize| if mask[i] { c[i] } else { 0.0 };
        Self {
            xx: at(0),
            yy: at(1),
            zz: at(2),
            xy: at(3),
            xz: at(4),
            yz: at(5),
        }
    }

    /// The squared Frobenius norm over the components flagged in `mask` (xx, yy, zz, xy, xz,
    /// yz): what a partial array observes of sym P.
    #[inline]
    #[must_use]
    pub fn masked_norm_squared(&self, mask: &[bool; 6]) -> f64 {
        let c = self.components();
        (0..6)
            .filter(|&i| mask[i])
            .map(|i| Self::FROBENIUS_WEIGHTS[i] * c[i] * c[i])
            .sum()
    }

    /// The squared Frobenius norm `Σᵢⱼ Sᵢⱼ²` (off-diagonal components count twice).
    #[inline]
    #[must_use]
    pub fn norm_squared(&self) -> f64 {
        self.xx * self.xx
            + self.yy * self.yy
            + self.zz * self.zz
            + 2.0 * (self.xy * self.xy + self.xz * self.xz + self.yz * self.yz)
    }

    /// The Frobenius norm.
    #[inline]
    #[must_use]
    pub fn norm(&self) -> f64 {
        self.norm_squared().sqrt()
    }

    /// The product `S v`.
    #[inline]
    #[must_use]
    pub fn mul_vec(&self, v: &Vec3) -> Vec3 {
        Vec3::new(
            self.xx * v.x + self.xy * v.y + self.xz * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.xz * v.x + self.yz * v.y + self.zz * v.z,
        )
    }

    /// The quadratic form `vᵀ S v`.
    #[inline]
    #[must_use]
    pub fn quadratic(&self, v: &Vec3) -> f64 {
        v.dot(&self.mul_vec(v))
    }

    /// The inverse by the six cofactors; `None` when the determinant is 0.
    #[inline]
    #[must_use]
    pub fn inverse(&self) -> Option<Self> {
        let Self {
            xx: a,
            xy: b,
            xz: c,
            yy: d,
            yz: e,
            zz: f,
        } = *self;
        let (c00, c01, c02) = (d * f - e * e, c * e - b * f, b * e - c * d);
        let det = a * c00 + b * c01 + c * c02;
        if det == 0.0 {
            return None;
        }
        let r = 1.0 / det;
        Some(Self {
            xx: c00 * r,
            xy: c01 * r,
            xz: c02 * r,
            yy: (a * f - c * c) * r,
            yz: (b * c - a * e) * r,
            zz: (a * d - b * b) * r,
        })
    }

    /// The solution x of `S x = b` ([`Sym3::inverse`]); `None` when S is singular or x is not
    /// finite.
    #[inline]
    #[must_use]
    pub fn solve(&self, b: &Vec3) -> Option<Vec3> {
        self.inverse()
            .map(|i| i.mul_vec(b))
            .filter(|x| x.iter().all(|v| v.is_finite()))
    }

    /// `true` when every component is finite.
    #[inline]
    #[must_use]
    pub fn is_finite(&self) -> bool {
        (self.xx + self.yy + self.zz + self.xy + self.xz + self.yz).is_finite()
            || [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz]
                .iter()
                .all(|c| c.is_finite())
    }
}

impl std::ops::Add for Sym3 {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }
}

impl std::ops::AddAssign for Sym3 {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl std::ops::Sub for Sym3 {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            xx: self.xx - o.xx,
            yy: self.yy - o.yy,
            zz: self.zz - o.zz,
            xy: self.xy - o.xy,
            xz: self.xz - o.xz,
            yz: self.yz - o.yz,
        }
    }
}

impl std::ops::Mul<f64> for Sym3 {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        Self {
            xx: self.xx * c,
            yy: self.yy * c,
            zz: self.zz * c,
            xy: self.xy * c,
            xz: self.xz * c,
            yz: self.yz * c,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{hat_squared, sym};

    #[test]
    fn masked_keeps_the_flagged_components_and_zeroes_the_others() {
        let s = Sym3 {
            xx: 1.0,
            yy: -2.0,
            zz: 3.0,
            xy: 4.0,
            xz: -5.0,
            yz: 6.0,
        };
        let mask = [false, true, false, true, false, true];
        let m = s.masked(&mask);
        assert_eq!(m.components(), [0.0, -2.0, 0.0, 4.0, 0.0, 6.0]);
        assert_eq!(m.norm_squared(), s.masked_norm_squared(&mask));
        assert_eq!(s.masked(&[true; 6]), s);
    }

    #[test]
    fn agrees_with_the_matrix_forms() {
        let a = Mat3::new(1.0, -2.0, 3.5, 4.0, 5.0, -6.0, 7.0, 8.0, 10.0);
        let s = Sym3::from_mat(&a);
        assert_eq!(s.to_mat(), sym(&a));
        assert_eq!(s.norm_squared(), sym(&a).norm_squared());
        assert_eq!(s.trace(), a.trace());
        let v = Vec3::new(0.3, -1.1, 2.0);
        approx::assert_relative_eq!(s.mul_vec(&v), sym(&a) * v, epsilon = 1e-15);
        approx::assert_relative_eq!(s.quadratic(&v), v.dot(&(sym(&a) * v)), epsilon = 1e-13);
        let x = s.solve(&v).unwrap();
        approx::assert_relative_eq!(sym(&a) * x, v, epsilon = 1e-12);
        let singular = Sym3 {
            zz: 0.0,
            xz: 0.0,
            yz: 0.0,
            ..Sym3::scalar(1.0)
        };
        assert_eq!(singular.solve(&v), None);
        assert_eq!(Sym3::hat_squared(&v).to_mat(), hat_squared(&v));
        assert_eq!(Sym3::outer(&v).to_mat(), v * v.transpose());
        assert_eq!(
            (s + Sym3::scalar(2.0) - s * 0.5).to_mat(),
            sym(&a) + Mat3::identity() * 2.0 - sym(&a) * 0.5
        );
        let mut t = s;
        t += s;
        assert_eq!(t, s * 2.0);
    }

    #[test]
    fn finiteness() {
        assert!(Sym3::scalar(1e308).is_finite()); // the sum overflows, the components do not
        assert!(
            !Sym3 {
                yz: f64::NAN,
                ..Sym3::default()
            }
            .is_finite()
        );
        assert!(
            !Sym3 {
                xx: f64::INFINITY,
                ..Sym3::default()
            }
            .is_finite()
        );
    }
}
