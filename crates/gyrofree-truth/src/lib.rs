//! Ground truths that no integrator produced (THEORY §8), for testing every other crate:
//!
//! - [`ClosedFormMotion`]: a smooth rigid motion `x = Q(t) X + c(t)` built from elementary rotations
//!   and harmonic/polynomial scalar functions with exact derivatives, so `ω`, `α`, `P = QᵀQ̈` and
//!   `q = Qᵀc̈` are exact at any `t` (THEORY eq. 1–2);
//! - [`jacobi`]: Jacobi elliptic functions sn, cn, dn by the AGM / descending Landen algorithm
//!   (DLMF §22.20) and the complete elliptic integral K(m);
//! - [`tops`]: the torque-free symmetric top (ω and Q in closed form) and the asymmetric top
//!   (Landau & Lifshitz §37, ω in Jacobi functions);
//! - [`coverage`]: how well an estimate's error bars cover a truth.
//!
//! Nothing here integrates an ODE.

pub mod coverage;
pub mod jacobi;
mod motion;
pub mod tops;

pub use motion::{ClosedFormMotion, MotionState, Scalar, SplitMix64};
