//! Orientation from `Q̇ = Q Ω` on SO(3) with the exponential map (THEORY §5).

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

/// Streaming orientation integrator, `Qₖ₊₁ = Qₖ exp(hat(θₖ))`, starting from `Q = I` at the first
/// sample. Never re-orthonormalised: the error of `QᵀQ − I` is pure round-off.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationIntegrator {
    q: Mat3,
    order: Order,
    prev: Option<(f64, Vec3, Vec3)>,
}

impl OrientationIntegrator {
    /// Starts at `Q = I`.
    #[must_use]
    pub fn new(order: Order) -> Self {
        Self {
            q: Mat3::identity(),
            order,
            prev: None,
        }
    }

    /// Takes the sample `(t, ω, α)` and returns `Q(t)`.
    pub fn push(&mut self, t: f64, omega: &Vec3, alpha: &Vec3) -> Rotation {
        if let Some((t0, w0, a0)) = self.prev {
            let theta = step_vector(t - t0, &w0, &a0, omega, alpha, self.order);
            self.q *= Rotation::exp(&theta).matrix();
        }
        self.prev = Some((t, *omega, *alpha));
        Rotation::from_matrix_unchecked(self.q)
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
