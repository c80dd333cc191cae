//! Orientation from `Q̇ = Q Ω` on SO(3) with the exponential map (THEORY §5).
//!
//! The state is the unit quaternion of `Q`: one step `Qₖ₊₁ = Qₖ exp(hat(θₖ))` is the Hamilton
//! product `qₖ₊₁ = qₖ ⊗ (cos(θ/2), sin(θ/2) θ̂)`, the same map as the matrix exponential in 16
//! multiplications instead of 27, and a step's half-angle sine and cosine come from their Taylor
//! series (exact to round-off) when `θ/2 < 0.1`. Never re-normalised: `|q| − 1`, and with it
//! `QᵀQ − I`, is pure round-off.

use gyrofree_so3::{Rotation, UnitQuaternion, Vec3};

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

/// Streaming orientation integrator, `Qₖ₊₁ = Qₖ exp(hat(θₖ))`, starting from `Q = I` at the first
/// sample. Never re-normalised: the error of `QᵀQ − I` is pure round-off.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationIntegrator {
    q: UnitQuaternion,
    order: Order,
    prev: Option<(f64, Vec3, Vec3)>,
}

impl OrientationIntegrator {
    /// Starts at `Q = I`.
    #[must_use]
    pub fn new(order: Order) -> Self {
        Self {
            q: UnitQuaternion::IDENTITY,
            order,
            prev: None,
        }
    }

    /// Takes the sample `(t, ω, α)` and returns `Q(t)` as the quaternion `[w, x, y, z]`, sign
    /// chosen so that `w ≥ 0` (the integrator's own state keeps its continuous sign).
    #[inline(always)]
    pub fn push_quaternion(&mut self, t: f64, omega: &Vec3, alpha: &Vec3) -> [f64; 4] {
        if let Some((t0, w0, a0)) = self.prev {
            let theta = step_vector(t - t0, &w0, &a0, omega, alpha, self.order);
            self.q = self.q * UnitQuaternion::exp(&theta);
        }
        self.prev = Some((t, *omega, *alpha));
        self.q.with_non_negative_w().wxyz()
    }

    /// Takes the sample `(t, ω, α)` and returns `Q(t)`.
    pub fn push(&mut self, t: f64, omega: &Vec3, alpha: &Vec3) -> Rotation {
        let q = self.push_quaternion(t, omega, alpha);
        Rotation::from_matrix_unchecked(UnitQuaternion::from_wxyz(q).to_matrix())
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
