//! Unit quaternions `[w, x, y, z]` (Hamilton convention, `R(a ⊗ b) = R(a) R(b)`): the orientation
//! integrator's state and the kinematics file's orientation.

use crate::{Mat3, Vec3};

/// A unit quaternion `w + x i + y j + z k`. It is kept as computed (never re-normalised to hide
/// drift); [`UnitQuaternion::exp`] and products of unit quaternions stay unit to round-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitQuaternion {
    /// The components `[w, x, y, z]`: private, so that a quaternion is only made by the
    /// constructors below.
    wxyz: [f64; 4],
}

impl UnitQuaternion {
    /// The identity rotation.
    pub const IDENTITY: Self = Self {
        wxyz: [1.0, 0.0, 0.0, 0.0],
    };

    /// The quaternion of components `[w, x, y, z]`, taken as is.
    #[inline]
    #[must_use]
    pub const fn from_wxyz(wxyz: [f64; 4]) -> Self {
        Self { wxyz }
    }

    /// The components `[w, x, y, z]`.
    #[must_use]
    pub const fn wxyz(&self) -> [f64; 4] {
        self.wxyz
    }

    /// `exp(hat(θ))` as a unit quaternion: `(cos h, sin h · θ/|θ|)` with `h = |θ|/2`.
    /// Below `h = 10⁻³` both come from their series in `h²` up to `h⁴`, below `h = 0.1` up to
    /// `h¹⁰` (the first omitted terms are below 2·10⁻²¹ relative either way), above from
    /// `sin_cos`.
    #[inline]
    #[must_use]
    pub fn exp(theta: &Vec3) -> Self {
        let h2 = 0.25 * theta.norm_squared();
        let (c, s) = if h2 < 1e-6 {
            // h < 10⁻³ (the usual step at kHz rates): terms to h⁴; the first omitted < 1.4·10⁻²¹.
            (
                1.0 - h2 * (1.0 / 2.0 - h2 * (1.0 / 24.0)),
                1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0)),
            )
        } else if h2 < 0.01 {
            // cos h = Σ (−h²)ᵏ/(2k)!,  sin h / h = Σ (−h²)ᵏ/(2k+1)!
            let c = 1.0
                - h2 * (1.0 / 2.0
                    - h2 * (1.0 / 24.0
                        - h2 * (1.0 / 720.0 - h2 * (1.0 / 40_320.0 - h2 * (1.0 / 3_628_800.0)))));
            let s = 1.0
                - h2 * (1.0 / 6.0
                    - h2 * (1.0 / 120.0
                        - h2 * (1.0 / 5_040.0
                            - h2 * (1.0 / 362_880.0 - h2 * (1.0 / 39_916_800.0)))));
            (c, s)
        } else {
            let h = h2.sqrt();
            let (sin, cos) = h.sin_cos();
            (cos, sin / h)
        };
        let s = 0.5 * s; // sin h / |θ|
        Self::from_wxyz([c, s * theta.x, s * theta.y, s * theta.z])
    }

    /// The same rotation with `w ≥ 0` (`q` and `−q` are one rotation).
    #[inline]
    #[must_use]
    pub fn with_non_negative_w(self) -> Self {
        if self.wxyz[0] < 0.0 {
            Self::from_wxyz(self.wxyz.map(|c| -c))
        } else {
            self
        }
    }

    /// The conjugate `w − x i − y j − z k` (the inverse rotation of a unit quaternion).
    #[inline]
    #[must_use]
    pub fn conjugate(&self) -> Self {
        let [w, x, y, z] = self.wxyz;
        Self::from_wxyz([w, -x, -y, -z])
    }

    /// The angle of the rotation `self⁻¹ other`, in [0, π]: from `r = self̄ ⊗ other`,
    /// `2 atan2(|r_v|, |r_w|)` (accurate for tiny and large angles alike).
    #[must_use]
    pub fn angle_to(&self, other: &Self) -> f64 {
        let [rw, rx, ry, rz] = (self.conjugate() * *other).wxyz;
        2.0 * Vec3::new(rx, ry, rz).norm().atan2(rw.abs())
    }

    /// The rotation matrix, as is (not re-normalised).
    #[must_use]
    pub fn to_matrix(&self) -> Mat3 {
        let [w, x, y, z] = self.wxyz;
        let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
        let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
        Mat3::new(
            ww + xx - yy - zz,
            2.0 * (xy - wz),
            2.0 * (xz + wy), //
            2.0 * (xy + wz),
            ww - xx + yy - zz,
            2.0 * (yz - wx), //
            2.0 * (xz - wy),
            2.0 * (yz + wx),
            ww - xx - yy + zz,
        )
    }
}

impl std::ops::Mul for UnitQuaternion {
    type Output = Self;

    /// The Hamilton product `a ⊗ b` (`R(a ⊗ b) = R(a) R(b)`).
    #[inline]
    fn mul(self, b: Self) -> Self {
        let [aw, ax, ay, az] = self.wxyz;
        let [bw, bx, by, bz] = b.wxyz;
        Self::from_wxyz([
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rotation;

    #[test]
    fn exp_is_the_matrix_exponential_on_every_branch() {
        for scale in [
            1e-300, 1e-8, 1.999e-3, 2.001e-3, 0.05, 0.1999, 0.2001, 0.7, 2.0, 3.1,
        ] {
            let th = Vec3::new(0.6, -0.48, 0.64) * scale; // |θ| = scale
            let q = UnitQuaternion::exp(&th);
            let r = q.to_matrix();
            // The crate's Rodrigues exponential (half-angle form), to round-off …
            let rodrigues = Rotation::exp(&th);
            assert!(
                (r - rodrigues.matrix()).norm() <= 4e-16,
                "|θ| = {scale}: {:e}",
                (r - rodrigues.matrix()).norm()
            );
            // … and an independent computation: nalgebra's Padé matrix exponential of hat(θ)
            // (its own error is up to 0.44·10⁻¹⁵, PERFORMANCE.md).
            let pade = crate::hat(&th).exp();
            assert!(
                (r - pade).norm() <= 1e-15,
                "|θ| = {scale}: {:e}",
                (r - pade).norm()
            );
            let n: f64 = q.wxyz.iter().map(|c| c * c).sum();
            assert!(
                (n - 1.0).abs() <= 4.5e-16,
                "|θ| = {scale}: |q|² − 1 = {:e}",
                n - 1.0
            );
        }
    }

    #[test]
    fn product_composes_rotations() {
        let (a, b) = (Vec3::new(0.3, -1.2, 0.4), Vec3::new(-2.0, 0.1, 0.9));
        let r = (UnitQuaternion::exp(&a) * UnitQuaternion::exp(&b)).to_matrix();
        let want = Rotation::exp(&a) * Rotation::exp(&b);
        assert!((r - want.matrix()).norm() <= 1e-15);
    }

    #[test]
    fn angle_to_is_the_angle_of_the_relative_rotation() {
        let a = UnitQuaternion::exp(&Vec3::new(0.3, -1.2, 0.4));
        for angle in [0.0, 1e-12, 1e-6, 0.5, 3.0, std::f64::consts::PI - 1e-9] {
            let d = Vec3::new(0.48, 0.6, -0.64) * angle;
            let b = a * UnitQuaternion::exp(&d);
            let got = a.angle_to(&b);
            assert!(
                (got - angle).abs() <= 4e-16 * angle.max(1.0),
                "{angle}: {got}"
            );
            // The sign of either quaternion does not matter.
            let neg = UnitQuaternion::from_wxyz(b.wxyz.map(|c| -c));
            assert!((a.angle_to(&neg) - got).abs() <= 1e-15);
        }
    }
}
