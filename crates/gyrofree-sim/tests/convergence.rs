//! Second-order convergence against truths no integrator produced: ω against the asymmetric top
//! (Jacobi elliptic functions, THEORY §8) and Q against the symmetric top's closed-form Q(t)
//! (J = diag(2, 2, 3.5): THEORY's diag(2, 2, 5) violates the triangle inequality of a real body). The
//! error ratio on halving Δt (0.01 → 0.00125, at t = 5) is 4 within 10 %, for both schemes.

#[path = "common_mod/mod.rs"]
mod common;

use gyrofree_sim::Scheme;
use gyrofree_so3::{Mat3, Rotation, Vec3};
use gyrofree_truth::tops::{AsymmetricTop, SymmetricTop};

const T_END: f64 = 5.0;
const STEPS: [f64; 4] = [0.01, 0.005, 0.0025, 0.00125];

fn run(j: [f64; 3], w0: Vec3, dt: f64, scheme: Scheme) -> gyrofree_sim::Integrator {
    let mut it = common::integrator(j, w0, dt, scheme, vec![]);
    let n = (T_END / dt).round() as usize;
    for _ in 0..n {
        it.step();
    }
    it
}

fn check_ratios(label: &str, errors: &[f64]) {
    let ratios: Vec<f64> = errors.windows(2).map(|w| w[0] / w[1]).collect();
    eprintln!("{label}: errors {errors:?}, ratios {ratios:?}");
    for r in ratios {
        assert!(
            (r - 4.0).abs() <= 0.4,
            "{label}: ratio {r} (errors {errors:?})"
        );
    }
}

#[test]
fn omega_converges_at_second_order_to_the_asymmetric_top() {
    let top = AsymmetricTop::new([1.0, 2.0, 3.0], 0.2, 1.0).unwrap();
    for scheme in [Scheme::ExplicitLsv, Scheme::SplittingDlm] {
        let errors: Vec<f64> = STEPS
            .iter()
            .map(|&dt| {
                let it = run([1.0, 2.0, 3.0], Vec3::new(0.2, 0.0, 1.0), dt, scheme);
                let w = it.kinematics().omega;
                // Qᵀ L = J ω holds for any integrator that conserves L.
                let l = it.spatial_momentum();
                let jw = Vec3::new(1.0, 2.0, 3.0).component_mul(&w);
                assert!((it.state().orientation.transpose() * l - jw).norm() < 1e-12);
                (w - top.omega(T_END)).norm()
            })
            .collect();
        check_ratios(&format!("{scheme:?} ω vs asymmetric top"), &errors);
    }
}

#[test]
fn orientation_converges_at_second_order_to_the_symmetric_top() {
    let w0 = Vec3::new(0.3, -0.4, 1.1);
    let top = SymmetricTop {
        i_perp: 2.0,
        i3: 3.5,
        omega0: w0,
        q0: Mat3::identity(),
    };
    for scheme in [Scheme::ExplicitLsv, Scheme::SplittingDlm] {
        let mut werr = Vec::new();
        let errors: Vec<f64> = STEPS
            .iter()
            .map(|&dt| {
                let it = run([2.0, 2.0, 3.5], w0, dt, scheme);
                werr.push((it.kinematics().omega - top.omega(T_END)).norm());
                let q = Rotation::from_matrix_unchecked(it.state().orientation);
                q.angle_to(&Rotation::from_matrix_unchecked(top.orientation(T_END)))
            })
            .collect();
        check_ratios(&format!("{scheme:?} Q vs symmetric top"), &errors);
        check_ratios(&format!("{scheme:?} ω vs symmetric top"), &werr);
    }
}
