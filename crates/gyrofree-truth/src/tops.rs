//! Torque-free tops in closed form (THEORY §8).

use crate::jacobi::{complete_k, sn_cn_dn};
use gyrofree_so3::{Mat3, Rotation, Vec3};

/// Torque-free symmetric top `J = diag(I⊥, I⊥, I₃)`:
///
/// ```text
/// ω₃ = const,  (ω₁ + iω₂)(t) = (ω₁ + iω₂)(0) e^{iνt},  ν = (I₃ − I⊥) ω₃ / I⊥
/// Q(t) = exp(t hat(L)/I⊥) Q₀ exp(t ω₃ (1 − I₃/I⊥) hat(e₃)),   L = Q₀ J ω(0)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricTop {
    /// Transverse moment I⊥.
    pub i_perp: f64,
    /// Axial moment I₃.
    pub i3: f64,
    /// Body angular velocity at t = 0.
    pub omega0: Vec3,
    /// Orientation (body → space) at t = 0.
    pub q0: Mat3,
}

impl SymmetricTop {
    /// Spatial angular momentum `L = Q₀ J ω(0)` (conserved).
    #[must_use]
    pub fn momentum(&self) -> Vec3 {
        let jw = Vec3::new(
            self.i_perp * self.omega0.x,
            self.i_perp * self.omega0.y,
            self.i3 * self.omega0.z,
        );
        self.q0 * jw
    }

    /// Body angular velocity ω(t).
    #[must_use]
    pub fn omega(&self, t: f64) -> Vec3 {
        let nu = (self.i3 - self.i_perp) * self.omega0.z / self.i_perp;
        let (s, c) = (nu * t).sin_cos();
        Vec3::new(
            self.omega0.x * c - self.omega0.y * s,
            self.omega0.x * s + self.omega0.y * c,
            self.omega0.z,
        )
    }

    /// Orientation Q(t) (body → space).
    #[must_use]
    pub fn orientation(&self, t: f64) -> Mat3 {
        let outer = Rotation::exp(&(self.momentum() * (t / self.i_perp)));
        let inner =
            Rotation::exp(&(Vec3::z() * (t * self.omega0.z * (1.0 - self.i3 / self.i_perp))));
        outer.matrix() * self.q0 * inner.matrix()
    }
}

/// Torque-free asymmetric top, `I₁ < I₂ < I₃`, `ω₂(0) = 0`, `ω₁(0) > 0`, `ω₃(0) > 0`
/// (Landau & Lifshitz §37). With `M² = |Jω|²`, `2E = ω·Jω`:
///
/// ```text
/// M² > 2EI₂:  ω = (a cn, b sn, c dn)(λt | m)
/// M² < 2EI₂:  ω = (a dn, b sn, c cn)(λt | m)
/// ```
/// with the constants of THEORY §8.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AsymmetricTop {
    /// Principal moments `I₁ < I₂ < I₃`.
    pub inertia: [f64; 3],
    a: f64,
    b: f64,
    c: f64,
    /// Time scale λ.
    pub lambda: f64,
    /// Elliptic parameter m.
    pub m: f64,
    high_energy_axis3: bool,
}

impl AsymmetricTop {
    /// The top with `ω(0) = (w1, 0, w3)`, `w1, w3 > 0`. Returns `None` outside that family or when
    /// `M² = 2EI₂` (the separatrix).
    #[must_use]
    pub fn new(inertia: [f64; 3], w1: f64, w3: f64) -> Option<Self> {
        let [i1, i2, i3] = inertia;
        if !(i1 < i2 && i2 < i3 && w1 > 0.0 && w3 > 0.0) {
            return None;
        }
        let m2 = (i1 * w1).powi(2) + (i3 * w3).powi(2);
        let e2 = i1 * w1 * w1 + i3 * w3 * w3;
        let a = ((e2 * i3 - m2) / (i1 * (i3 - i1))).sqrt();
        let c = ((m2 - e2 * i1) / (i3 * (i3 - i1))).sqrt();
        if m2 > e2 * i2 {
            let b = ((e2 * i3 - m2) / (i2 * (i3 - i2))).sqrt();
            let lambda = ((i3 - i2) * (m2 - e2 * i1) / (i1 * i2 * i3)).sqrt();
            let m = (i2 - i1) * (e2 * i3 - m2) / ((i3 - i2) * (m2 - e2 * i1));
            Some(Self {
                inertia,
                a,
                b,
                c,
                lambda,
                m,
                high_energy_axis3: true,
            })
        } else if m2 < e2 * i2 {
            let b = ((m2 - e2 * i1) / (i2 * (i2 - i1))).sqrt();
            let lambda = ((i2 - i1) * (e2 * i3 - m2) / (i1 * i2 * i3)).sqrt();
            let m = (i3 - i2) * (m2 - e2 * i1) / ((i2 - i1) * (e2 * i3 - m2));
            Some(Self {
                inertia,
                a,
                b,
                c,
                lambda,
                m,
                high_energy_axis3: false,
            })
        } else {
            None
        }
    }

    /// Body angular velocity ω(t).
    #[must_use]
    pub fn omega(&self, t: f64) -> Vec3 {
        let (sn, cn, dn) = sn_cn_dn(self.lambda * t, self.m);
        if self.high_energy_axis3 {
            Vec3::new(self.a * cn, self.b * sn, self.c * dn)
        } else {
            Vec3::new(self.a * dn, self.b * sn, self.c * cn)
        }
    }

    /// Period of ω: `4K(m)/λ`.
    #[must_use]
    pub fn period(&self) -> f64 {
        4.0 * complete_k(self.m) / self.lambda
    }

    /// Body angular acceleration from Euler's equations, `α = J⁻¹((Jω) × ω)`.
    #[must_use]
    pub fn alpha(&self, t: f64) -> Vec3 {
        let w = self.omega(t);
        let j = Mat3::from_diagonal(&Vec3::from(self.inertia));
        let jw = j * w;
        Vec3::new(
            jw.y * w.z - jw.z * w.y,
            jw.z * w.x - jw.x * w.z,
            jw.x * w.y - jw.y * w.x,
        )
        .component_div(&Vec3::from(self.inertia))
    }
}
