//! Square roots of symmetric tensors: the skew roots of hat(ω)² return ±hat(ω) to ≤ 1e-13 relative
//! for |ω| from 1e-6 to 1e4; the skew-square approximant is exact on exact input and no small random
//! perturbation lowers its residual on noisy input; the real-root existence test on constructed
//! cases; and every error variant of the crate is produced.

use gyrofree_so3::roots::{
    real_sqrt, real_sqrt_existence, skew_roots_exact, skew_square_approx,
    skew_square_approx_checked, sqrt_psd,
};
use gyrofree_so3::{Mat3, Rotation, So3Error, Vec3, hat_squared};
use proptest::prelude::*;

fn closest(roots: [Vec3; 2], truth: &Vec3) -> Vec3 {
    if (roots[0] - truth).norm() <= (roots[1] - truth).norm() {
        roots[0]
    } else {
        roots[1]
    }
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 2000,
        // Failures are persisted beside this file (roots.proptest-regressions) and replayed.
        ..ProptestConfig::default()
    }
}

#[test]
fn skew_roots_over_magnitudes() {
    let dirs = [
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(-0.1, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let mut worst = 0.0f64;
    for d in dirs {
        for k in -6..=4 {
            let w = d.normalize() * 10f64.powi(k);
            let pair = skew_roots_exact(&hat_squared(&w), 1e-12).unwrap();
            let rel = (closest(pair.roots(), &w) - w).norm() / w.norm();
            worst = worst.max(rel);
            let appr = skew_square_approx(&hat_squared(&w));
            let rel_a = (closest([appr.omega, -appr.omega], &w) - w).norm() / w.norm();
            assert!(
                rel_a <= 1e-13,
                "approximant, |ω| = 1e{k}: relative error {rel_a:e}"
            );
        }
    }
    assert!(worst <= 1e-13, "worst relative error {worst:e}");
}

#[test]
fn zero_tensor_has_zero_root() {
    let pair = skew_roots_exact(&Mat3::zeros(), 1e-12).unwrap();
    assert_eq!(pair.omega, Vec3::zeros());
    let a = skew_square_approx(&Mat3::zeros());
    assert_eq!(a.mu, 0.0);
}

#[test]
fn existence_on_constructed_cases() {
    let d = |a: f64, b: f64, c: f64| Mat3::from_diagonal(&Vec3::new(a, b, c));
    assert!(
        real_sqrt_existence(&d(-1.0, -1.0, 2.0), 1e-12)
            .unwrap()
            .exists
    );
    assert!(
        !real_sqrt_existence(&d(-1.0, 2.0, 3.0), 1e-12)
            .unwrap()
            .exists
    );
    assert!(
        !real_sqrt_existence(&d(-1.0, -1.0, -1.0), 1e-12)
            .unwrap()
            .exists
    );
    assert!(
        !real_sqrt_existence(&d(-1.0, -2.0, 3.0), 1e-12)
            .unwrap()
            .exists
    );
    assert!(
        real_sqrt_existence(&d(0.0, 2.0, 3.0), 1e-12)
            .unwrap()
            .exists
    );
    // A rotated case: R diag(−4, −4, 9) Rᵀ has the root; its square reproduces it.
    let r = Rotation::exp(&Vec3::new(0.3, -1.1, 0.7));
    let s = r.matrix() * d(-4.0, -4.0, 9.0) * r.matrix().transpose();
    let root = real_sqrt(&s, 1e-12).unwrap();
    assert!(
        (root * root - s).norm() < 1e-13 * s.norm(),
        "{:e}",
        (root * root - s).norm()
    );
    // The skew square of any ω has the root hat(ω) family: spectrum {0, −μ², −μ²}.
    let s = hat_squared(&Vec3::new(1.0, -2.0, 0.5));
    let root = real_sqrt(&s, 1e-12).unwrap();
    assert!((root * root - s).norm() < 1e-13 * s.norm());
}

#[test]
fn psd_root_is_unique_and_symmetric() {
    let r = Rotation::exp(&Vec3::new(0.9, 0.2, -0.4));
    let build =
        |d: [f64; 3]| r.matrix() * Mat3::from_diagonal(&Vec3::from(d)) * r.matrix().transpose();
    let root = sqrt_psd(&build([9.0, 4.0, 1.0]), 1e-12).unwrap();
    assert!((root - root.transpose()).norm() < 1e-15);
    let err = (root - build([3.0, 2.0, 1.0])).norm();
    assert!(err < 1e-14, "{err:e}");
    // A singular PSD tensor: the rounding ε‖S‖ of the zero eigenvalue becomes √(ε‖S‖) in the root,
    // the intrinsic conditioning of √ at 0.
    let root = sqrt_psd(&build([9.0, 4.0, 0.0]), 1e-12).unwrap();
    let err = (root - build([3.0, 2.0, 0.0])).norm();
    assert!(err < 4.0 * (f64::EPSILON * 9.0).sqrt(), "{err:e}");
}

#[test]
fn every_error_variant_is_produced() {
    let d = |a: f64, b: f64, c: f64| Mat3::from_diagonal(&Vec3::new(a, b, c));
    match sqrt_psd(&d(1.0, -1.0, 2.0), 1e-12) {
        Err(So3Error::NotPositiveSemidefinite { eigenvalues, .. }) => {
            assert_eq!(eigenvalues, [2.0, 1.0, -1.0])
        }
        other => panic!("{other:?}"),
    }
    match skew_roots_exact(&d(-1.0, -2.0, 0.0), 1e-10) {
        Err(So3Error::NotSquareOfSkew {
            eigenvalues,
            residual,
            ..
        }) => {
            assert_eq!(eigenvalues, [0.0, -1.0, -2.0]);
            assert!(residual > 0.1);
        }
        other => panic!("{other:?}"),
    }
    match real_sqrt(&d(-1.0, 2.0, 3.0), 1e-12) {
        Err(So3Error::NoRealSquareRoot { eigenvalues, .. }) => {
            assert_eq!(eigenvalues, [3.0, 2.0, -1.0])
        }
        other => panic!("{other:?}"),
    }
    let asym = Mat3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(matches!(
        sqrt_psd(&asym, 1e-12),
        Err(So3Error::NotSymmetric { .. })
    ));
    let nan = d(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        skew_roots_exact(&nan, 1e-12),
        Err(So3Error::NonFinite { .. })
    ));
    assert!(matches!(
        skew_square_approx_checked(&nan),
        Err(So3Error::NonFinite { .. })
    ));
    assert!(matches!(
        Rotation::from_matrix(d(2.0, 1.0, 1.0), 1e-12),
        Err(So3Error::NotRotation { .. })
    ));
    // Messages name the numbers.
    let msg = sqrt_psd(&d(1.0, -1.0, 2.0), 1e-12).unwrap_err().to_string();
    assert!(msg.contains("-1"), "{msg}");
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_skew_roots(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, e in -6i32..=4) {
        let d = Vec3::new(x, y, z);
        prop_assume!(d.norm() > 1e-2);
        let w = d.normalize() * 10f64.powi(e) * (1.0 + x.abs());
        let pair = skew_roots_exact(&hat_squared(&w), 1e-12).unwrap();
        let rel = (closest(pair.roots(), &w) - w).norm() / w.norm();
        prop_assert!(rel <= 1e-13, "relative error {:e}", rel);
    }

    #[test]
    fn approximant_is_locally_optimal(
        x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0,
        n in proptest::array::uniform6(-1.0f64..1.0),
        p in proptest::array::uniform3(-1.0f64..1.0),
    ) {
        let w = Vec3::new(x, y, z) * 30.0;
        let noise = Mat3::new(n[0], n[1], n[2], n[1], n[3], n[4], n[2], n[4], n[5]) * 5.0;
        let s = hat_squared(&w) + noise;
        let a = skew_square_approx(&s);
        for scale in [1e-2, 1e-4] {
            let perturbed = a.omega + Vec3::from(p) * scale;
            let r = (s - hat_squared(&perturbed)).norm();
            prop_assert!(r >= a.residual * (1.0 - 1e-12), "perturbed residual {} < {}", r, a.residual);
        }
    }
}

/// The residual without an eigen-decomposition equals the eigen-based one on 20 000 tensors:
/// `hat(ω)²` of every size plus noise from 1e-12 to 10 of |ω|², and pure noise (a body at rest,
/// where the two may differ in how they split near-equal eigenvalues but not in size); on exact
/// `hat(ω)²` it is round-off.
#[test]
fn skew_square_residual_equals_the_eigen_based_one() {
    use gyrofree_so3::roots::skew_square_residual;
    let mut s = 3u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for case in 0..20_000 {
        let w = Vec3::new(rnd(), rnd(), rnd()) * 10f64.powf(3.0 * rnd());
        let level = w.norm_squared() * 10f64.powf(-12.0 + 13.0 * (rnd() * 0.5 + 0.5));
        let e = Mat3::new(
            rnd(),
            rnd(),
            rnd(),
            rnd(),
            rnd(),
            rnd(),
            rnd(),
            rnd(),
            rnd(),
        ) * level;
        let m = if case % 10 == 0 {
            e
        } else {
            hat_squared(&w) + e
        };
        let fast = skew_square_residual(&m);
        let full = skew_square_approx(&m).residual;
        let scale = m.norm();
        if case % 10 == 0 {
            assert!(
                fast <= 2.0 * full + 1e-12 * scale && full <= 2.0 * fast + 1e-12 * scale,
                "case {case}: {fast} vs {full}"
            );
        } else {
            assert!(
                (fast - full).abs() <= 1e-6 * full + 1e-13 * scale,
                "case {case}: {fast} vs {full} ({m})"
            );
        }
    }
    let exact = hat_squared(&Vec3::new(30.0, -12.0, 7.0));
    assert!(skew_square_residual(&exact) < 1e-13 * exact.norm());
}
