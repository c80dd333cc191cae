//! Jacobi elliptic functions by the arithmetic–geometric mean and descending Landen transformation
//! (DLMF §22.20(ii)), parameter `m = k²` in `[0, 1]`.

use std::f64::consts::FRAC_PI_2;

/// `(sn, cn, dn)(u | m)` for `0 ≤ m ≤ 1`, accurate to a few ulps for moderate `u`.
///
/// ```text
/// a₀ = 1, b₀ = √(1−m), c₀ = √m;  aₙ₊₁ = (aₙ+bₙ)/2, bₙ₊₁ = √(aₙbₙ), cₙ₊₁ = (aₙ−bₙ)/2
/// φ_N = 2ᴺ a_N u;  φₙ₋₁ = (φₙ + arcsin(cₙ sin φₙ / aₙ)) / 2
/// sn = sin φ₀,  cn = cos φ₀,  dn = cos φ₀ / cos(φ₁ − φ₀)
/// ```
///
/// # Examples
/// ```
/// let (sn, cn, dn) = gyrofree_truth::jacobi::sn_cn_dn(0.7, 0.0);
/// assert!((sn - 0.7f64.sin()).abs() < 1e-16 && (cn - 0.7f64.cos()).abs() < 1e-16 && dn == 1.0);
/// ```
#[must_use]
pub fn sn_cn_dn(u: f64, m: f64) -> (f64, f64, f64) {
    let m = m.clamp(0.0, 1.0);
    if m == 0.0 {
        return (u.sin(), u.cos(), 1.0);
    }
    if m == 1.0 {
        let s = 1.0 / u.cosh();
        return (u.tanh(), s, s);
    }
    let mut a = [0.0f64; 32];
    let mut c = [0.0f64; 32];
    a[0] = 1.0;
    let mut b = (1.0 - m).sqrt();
    c[0] = m.sqrt();
    let mut n = 0;
    while n < 31 && c[n].abs() > f64::EPSILON * a[n] {
        a[n + 1] = 0.5 * (a[n] + b);
        c[n + 1] = 0.5 * (a[n] - b);
        b = (a[n] * b).sqrt();
        n += 1;
    }
    let mut phi = 2f64.powi(n as i32) * a[n] * u;
    let mut phi_prev = phi;
    for j in (1..=n).rev() {
        phi_prev = phi;
        phi = 0.5 * (phi + (c[j] * phi.sin() / a[j]).asin());
    }
    let (sn, cn) = phi.sin_cos();
    let dn = if n == 0 {
        1.0
    } else {
        cn / (phi_prev - phi).cos()
    };
    (sn, cn, dn)
}

/// The complete elliptic integral of the first kind `K(m) = π / (2 AGM(1, √(1−m)))`, `0 ≤ m < 1`.
///
/// # Examples
/// ```
/// assert!((gyrofree_truth::jacobi::complete_k(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-16);
/// ```
#[must_use]
pub fn complete_k(m: f64) -> f64 {
    let mut a = 1.0f64;
    let mut b = (1.0 - m).sqrt();
    for _ in 0..64 {
        if (a - b).abs() <= f64::EPSILON * a {
            break;
        }
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
    }
    FRAC_PI_2 / a
}
