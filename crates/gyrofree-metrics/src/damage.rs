//! DAMAGE (Diffuse Axonal Multi-Axis General Evaluation; Gabler et al. 2019):
//!
//! ```text
//! δ̈ + C δ̇ + K δ = α(t),  δ(0) = δ̇(0) = 0,  DAMAGE = β · max_t ‖δ(t)‖
//! K = [[kxx + kxz, 0, −kxz], [0, kyy, 0], [−kxz, 0, kzz + kxz]],  C = a₁ K
//! ```
//!
//! α in the anatomical frame (rad/s²). The model developers' reference implementation
//! (UVA-CAB/DAMAGE `damage.py`, v2.0, April 2025; crashmetrics follows it) drives the model with
//! `F = (α_x, α_y, −α_z)` of the SAE J211 head frame, because the model's x–z coupling is
//! defined in its own frame: that is [`DamageConvention::Reference`], the default;
//! [`DamageConvention::AsIs`] feeds α unchanged (pyisomme, Dynasaur). Because `C = a₁ K`, the modes of K decouple the system into
//! three damped oscillators `q̈ + a₁λ q̇ + λ q = u(t)`, each integrated *exactly* for α linear
//! between samples (the discretisation of the augmented system `[q, q̇, u, u̇]` by its matrix
//! exponential), so the only error is the piecewise-linear reading of α. The peak of ‖δ‖ is taken
//! at the samples.

use crate::{MetricsError, check_series};
use gyrofree_so3::{Mat3, Vec3};
use nalgebra::{Matrix4, Vector2};

/// kxx, kyy, kzz, kxz (N/m, unit masses).
pub const STIFFNESS: [f64; 4] = [32142.0, 23493.0, 16935.0, 1636.3];
/// a₁ (s): C = a₁ K.
pub const DAMPING_A1: f64 = 5.9148e-3;
/// β (1/m).
pub const BETA: f64 = 2.9903;

/// The stiffness matrix K.
#[must_use]
pub fn stiffness() -> Mat3 {
    let [kxx, kyy, kzz, kxz] = STIFFNESS;
    Mat3::new(kxx + kxz, 0.0, -kxz, 0.0, kyy, 0.0, -kxz, 0.0, kzz + kxz)
}

/// One mode's exact one-step maps for step `h`: `s₁ = Φ s₀ + Γ₀ u₀ + Γ₁ (u₁ − u₀)/h`.
struct ModeStep {
    phi: nalgebra::Matrix2<f64>,
    g0: Vector2<f64>,
    g1: Vector2<f64>,
}

fn mode_step(lambda: f64, h: f64) -> ModeStep {
    // Augmented state [q, q̇, u, u̇]: ṡ = A s + B u, u̇ = u̇, ü = 0.
    let m = Matrix4::new(
        0.0,
        1.0,
        0.0,
        0.0, //
        -lambda,
        -DAMPING_A1 * lambda,
        1.0,
        0.0, //
        0.0,
        0.0,
        0.0,
        1.0, //
        0.0,
        0.0,
        0.0,
        0.0,
    ) * h;
    let e = m.exp();
    ModeStep {
        phi: e.fixed_view::<2, 2>(0, 0).into_owned(),
        g0: e.fixed_view::<2, 1>(0, 2).into_owned(),
        g1: e.fixed_view::<2, 1>(0, 3).into_owned(),
    }
}

/// The displacement history δ(tₖ) of the DAMAGE model for α (anatomical frame) sampled at `t`.
///
/// # Errors
/// [`MetricsError`] for mismatched lengths, non-increasing times or non-finite α.
pub fn displacement(t: &[f64], alpha: &[Vec3]) -> Result<Vec<Vec3>, MetricsError> {
    check_series(t, alpha.len(), "alpha")?;
    if let Some(i) = alpha.iter().position(|a| a.iter().any(|x| !x.is_finite())) {
        return Err(MetricsError::BadSample {
            index: i,
            message: "alpha is not finite".into(),
        });
    }
    let eig = nalgebra::SymmetricEigen::new(stiffness());
    let v = eig.eigenvectors;
    let lambdas = eig.eigenvalues;
    let mut out = Vec::with_capacity(t.len());
    let mut s = [Vector2::zeros(); 3];
    let mut steps: Option<(f64, [ModeStep; 3])> = None;
    out.push(Vec3::zeros());
    for k in 1..t.len() {
        let h = t[k] - t[k - 1];
        // A new step only where the interval changes beyond the rounding of the times (at
        // t ≈ 1 s an interval of 50 µs carries ~2e-12 of it): the step of the last interval
        // then differs from the exact one by < 1e-9, far below any other error.
        let fresh = match &steps {
            Some((h0, _)) => (h - h0).abs() > 1e-9 * h0,
            None => true,
        };
        if fresh {
            steps = Some((h, [0, 1, 2].map(|i| mode_step(lambdas[i], h))));
        }
        let Some((_, ms)) = &steps else {
            unreachable!()
        };
        let u0 = v.transpose() * alpha[k - 1];
        let u1 = v.transpose() * alpha[k];
        let mut q = Vec3::zeros();
        for i in 0..3 {
            s[i] = ms[i].phi * s[i] + ms[i].g0 * u0[i] + ms[i].g1 * ((u1[i] - u0[i]) / h);
            q[i] = s[i][0];
        }
        out.push(v * q);
    }
    Ok(out)
}

/// DAMAGE = β · max ‖δ(tₖ)‖ of the model driven by α as given (no sign change: the as-is
/// convention; see [`damage_with`]).
///
/// # Errors
/// As [`displacement`].
pub fn damage(t: &[f64], alpha: &[Vec3]) -> Result<f64, MetricsError> {
    Ok(BETA
        * displacement(t, alpha)?
            .iter()
            .map(|d| d.norm())
            .fold(0.0, f64::max))
}

/// How the SAE J211 angular acceleration drives the DAMAGE model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum DamageConvention {
    /// `F = (α_x, α_y, −α_z)`: the model developers' reference implementation (default).
    #[default]
    #[serde(rename = "reference")]
    Reference,
    /// `F = α`: the K matrix applied to the SAE J211 α unmodified.
    #[serde(rename = "as-is")]
    AsIs,
}

impl crate::choice::Choice for DamageConvention {
    const KIND: &'static str = "convention";
    const ALL: &'static [Self] = &[Self::Reference, Self::AsIs];

    fn name(self) -> &'static str {
        Self::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            Self::Reference => {
                "F = (α_x, α_y, −α_z), the model developers' reference implementation"
            }
            Self::AsIs => "F = α, the SAE J211 α unmodified",
        }
    }
}

impl DamageConvention {
    /// The name used on the command line and in the JSON.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::AsIs => "as-is",
        }
    }
}

/// DAMAGE of α in the SAE J211 head frame with the given convention, over the whole record or
/// over the evaluation window `[t0, t1]` (s; the model starts at rest at the window's first
/// sample and only the samples inside it are used, as the Euro NCAP evaluation window does).
///
/// # Errors
/// As [`displacement`]; [`MetricsError::TooFewSamples`] when the window holds fewer than 2
/// samples.
pub fn damage_with(
    t: &[f64],
    alpha_j211: &[Vec3],
    convention: DamageConvention,
    window: Option<(f64, f64)>,
) -> Result<f64, MetricsError> {
    check_series(t, alpha_j211.len(), "alpha")?;
    let (lo, hi) = match window {
        None => (0, t.len()),
        Some((t0, t1)) => (
            t.partition_point(|&x| x < t0),
            t.partition_point(|&x| x <= t1),
        ),
    };
    if hi.saturating_sub(lo) < 2 {
        return Err(MetricsError::TooFewSamples {
            what: "DAMAGE over its window",
            needed: 2,
            found: hi.saturating_sub(lo),
        });
    }
    let f: Vec<Vec3> = alpha_j211[lo..hi]
        .iter()
        .map(|a| match convention {
            DamageConvention::Reference => Vec3::new(a.x, a.y, -a.z),
            DamageConvention::AsIs => *a,
        })
        .collect();
    damage(&t[lo..hi], &f)
}
