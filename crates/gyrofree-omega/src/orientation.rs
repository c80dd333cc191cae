//! Orientation from `Q̇ = Q Ω` on SO(3) with the exponential map (THEORY §5).
//!
//! The state is the unit quaternion of `Q`: one step `Qₖ₊₁ = Qₖ exp(hat(θₖ))` is the Hamilton
//! product `qₖ₊₁ = qₖ ⊗ (cos(θ/2), sin(θ/2) θ̂)`, the same map as the matrix exponential in 16
//! multiplications instead of 27, and a step's half-angle sine and cosine come from their Taylor
//! series (exact to round-off) when `θ/2 < 0.1`. Never re-normalised: `|q| − 1`, and with it
//! `QᵀQ − I`, is pure round-off.

use gyrofree_so3::{Mat3, Rotation, Vec3};

/// Order of the orientation update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Order {
    /// `θₖ = Δt (ωₖ + ωₖ₊₁)/2`.
    Second,
    /// `θₖ = Δt (ωₖ + ωₖ₊₁)/2 + Δt² (αₖ − αₖ₊₁)/12 + Δt² (ωₖ × ωₖ₊₁)/12` (Magnus with Hermite
    /// interpolation; uses α, which P gives for free).
    #[default]
    Fourth,
}

/// The rotation vector of one step from `(ωₖ, αₖ)` to `(ωₖ₊₁, αₖ₊₁)` over `dt`.
#[inline]
#[must_use]
pub fn step_vector(dt: f64, w0: &Vec3, a0: &Vec3, w1: &Vec3, a1: &Vec3, order: Order) -> Vec3 {
    let mid = (w0 + w1) * (0.5 * dt);
    match order {
        Order::Second => mid,
        Order::Fourth => mid + ((a0 - a1) + w0.cross(w1)) * (dt * dt / 12.0),
    }
}

/// The unit quaternion `[w, x, y, z]` of `exp(hat(θ))`: `(cos h, sin h · θ/|θ|)` with `h = |θ|/2`.
/// Below `h = 10⁻³` both come from their series in `h²` up to `h⁴`, below `h = 0.1` up to `h¹⁰`
/// (the first omitted terms are below 2·10⁻²¹ relative either way), above from `sin_cos`.
#[inline]
#[must_use]
pub fn exp_quaternion(theta: &Vec3) -> [f64; 4] {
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
                    - h2 * (1.0 / 5_040.0 - h2 * (1.0 / 362_880.0 - h2 * (1.0 / 39_916_800.0)))));
        (c, s)
    } else {
        let h = h2.sqrt();
        let (sin, cos) = h.sin_cos();
        (cos, sin / h)
    };
    let s = 0.5 * s; // sin h / |θ|
    [c, s * theta.x, s * theta.y, s * theta.z]
}

/// The Hamilton product `a ⊗ b` of quaternions `[w, x, y, z]` (`R(a ⊗ b) = R(a) R(b)`).
#[inline]
#[must_use]
pub fn quaternion_product(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

/// The rotation matrix of a quaternion `[w, x, y, z]`, as is (not re-normalised).
#[must_use]
fn quaternion_matrix(q: &[f64; 4]) -> Mat3 {
    let [w, x, y, z] = *q;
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

/// Streaming orientation integrator, `Qₖ₊₁ = Qₖ exp(hat(θₖ))`, starting from `Q = I` at the first
/// sample. Never re-normalised: the error of `QᵀQ − I` is pure round-off.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationIntegrator {
    q: [f64; 4],
    order: Order,
    prev: Option<(f64, Vec3, Vec3)>,
}

impl OrientationIntegrator {
    /// Starts at `Q = I`.
    #[must_use]
    pub fn new(order: Order) -> Self {
        Self {
            q: [1.0, 0.0, 0.0, 0.0],
            order,
            prev: None,
        }
    }

    /// Takes the sample `(t, ω, α)` and returns `Q(t)` as the quaternion `[w, x, y, z]`, sign
    /// chosen so that `w ≥ 0` (the integrator's own state keeps its continuous sign).
    #[inline]
    pub fn push_quaternion(&mut self, t: f64, omega: &Vec3, alpha: &Vec3) -> [f64; 4] {
        if let Some((t0, w0, a0)) = self.prev {
            let theta = step_vector(t - t0, &w0, &a0, omega, alpha, self.order);
            self.q = quaternion_product(&self.q, &exp_quaternion(&theta));
        }
        self.prev = Some((t, *omega, *alpha));
        if self.q[0] < 0.0 {
            self.q.map(|c| -c)
        } else {
            self.q
        }
    }

    /// Takes the sample `(t, ω, α)` and returns `Q(t)`.
    pub fn push(&mut self, t: f64, omega: &Vec3, alpha: &Vec3) -> Rotation {
        let q = self.push_quaternion(t, omega, alpha);
        Rotation::from_matrix_unchecked(quaternion_matrix(&q))
    }
}

/// Orientation along a record (the streaming integrator applied sample by sample).
#[must_use]
pub fn integrate_orientation(
    t: &[f64],
    omega: &[Vec3],
    alpha: &[Vec3],
    order: Order,
) -> Vec<Rotation> {
    let mut it = OrientationIntegrator::new(order);
    t.iter()
        .zip(omega)
        .zip(alpha)
        .map(|((&t, w), a)| it.push(t, w, a))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_quaternion_is_the_matrix_exponential_on_both_branches() {
        for scale in [
            1e-300, 1e-8, 1.999e-3, 2.001e-3, 0.05, 0.1999, 0.2001, 0.7, 2.0, 3.1,
        ] {
            let th = Vec3::new(0.6, -0.48, 0.64) * scale; // |θ| = scale
            let q = exp_quaternion(&th);
            let r = quaternion_matrix(&q);
            let want = Rotation::exp(&th);
            assert!(
                (r - want.matrix()).norm() <= 4e-16,
                "|θ| = {scale}: {:e}",
                (r - want.matrix()).norm()
            );
            let n: f64 = q.iter().map(|c| c * c).sum();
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
        let r = quaternion_matrix(&quaternion_product(
            &exp_quaternion(&a),
            &exp_quaternion(&b),
        ));
        let want = Rotation::exp(&a) * Rotation::exp(&b);
        assert!((r - want.matrix()).norm() <= 1e-15);
    }

    #[test]
    fn output_sign_has_non_negative_w() {
        let mut it = OrientationIntegrator::new(Order::Second);
        // A spin of 1.5 π over the record: the state's w turns negative, the output's does not.
        let w = Vec3::new(0.0, 0.0, 1.5 * std::f64::consts::PI);
        let mut last = [0.0; 4];
        for k in 0..=1000 {
            last = it.push_quaternion(f64::from(k) * 1e-3, &w, &Vec3::zeros());
            assert!(last[0] >= 0.0);
        }
        let want = Rotation::exp(&w).quaternion_wxyz();
        for (a, b) in last.iter().zip(want) {
            assert!((a - b).abs() <= 1e-13, "{last:?} vs {want:?}");
        }
    }
}
