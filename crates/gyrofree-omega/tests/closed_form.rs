//! Angular velocity and orientation against closed-form motions with exact derivatives (no
//! integrator, no simulator):
//! - Algorithm I on exact data: |ω − ω_true| ≤ 1e-9·|ω_true| for one of the two signs wherever
//!   |ω_true|² ≥ 10⁻³‖P‖; the continuous-sign tracker keeps the truth's sign through a record whose
//!   |ω| stays away from zero, started with the right sign;
//! - Algorithm II: convergence orders 2 (trapezoid) and 4 (fourth-order rule), error ratios ≈ 4 and
//!   ≈ 16 on halving Δt (within 15 %);
//! - orientation: orders 2 and 4 likewise; the fourth-order result errs by ≤ 1e-8 rad after 60 ms at
//!   20 kHz with |ω| ≈ 60 rad/s and |α| ≈ 8000 rad/s²; QᵀQ stays I to round-off over 10⁶ steps.

use gyrofree_omega::integrate::{Rule, integrate_alpha};
use gyrofree_omega::orientation::{Order, OrientationIntegrator, integrate_orientation};
use gyrofree_omega::sqrt::{omega_pair_exact, sqrt_record};
use gyrofree_so3::{Mat3, Rotation, Vec3, sym};
use gyrofree_truth::{ClosedFormMotion, MotionState, SplitMix64};

fn states(m: &ClosedFormMotion, dt: f64, n: usize) -> (Vec<f64>, Vec<MotionState>) {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let s = t.iter().map(|&t| m.state(t)).collect();
    (t, s)
}

#[test]
fn algorithm_one_exact_path_on_exact_data() {
    let mut rng = SplitMix64::new(17);
    let mut worst = 0.0f64;
    let mut checked = 0;
    for _ in 0..20 {
        let m = ClosedFormMotion::random(&mut rng, 50.0, 150.0, 300.0, false);
        for k in 0..200 {
            let s = m.state(k as f64 * 5e-4);
            if s.omega.norm_squared() < 1e-3 * s.p.norm() {
                continue;
            }
            let [a, b] = omega_pair_exact(&sym(&s.p), 1e-8).unwrap();
            let e = (a - s.omega).norm().min((b - s.omega).norm()) / s.omega.norm();
            worst = worst.max(e);
            checked += 1;
        }
    }
    eprintln!("Algorithm I exact path: worst relative error {worst:e} over {checked} samples");
    assert!(checked > 1000);
    assert!(worst <= 1e-9, "worst relative error {worst:e}");
}

#[test]
fn algorithm_one_tracker_keeps_the_sign() {
    let mut rng = SplitMix64::new(23);
    for case in 0..10 {
        // A motion with a large constant spin rate so |ω| stays away from zero.
        let mut m = ClosedFormMotion::random(&mut rng, 30.0, 80.0, 100.0, false);
        m.angles[0].c1 = 80.0;
        let (t, s) = states(&m, 5e-5, 2000);
        let min_w = s
            .iter()
            .map(|s| s.omega.norm())
            .fold(f64::INFINITY, f64::min);
        assert!(min_w > 5.0, "case {case}: |ω| reaches {min_w}");
        let symp: Vec<Mat3> = s.iter().map(|s| sym(&s.p)).collect();
        let alpha: Vec<Vec3> = s.iter().map(|s| s.alpha).collect();
        let out = sqrt_record(
            &t,
            &symp,
            &alpha,
            &(s[0].omega * 1.2 + Vec3::new(1.0, -1.0, 0.5)),
        );
        for (i, (o, st)) in out.iter().zip(&s).enumerate() {
            assert!(o.trusted, "case {case}, sample {i} untrusted");
            let e = (o.omega - st.omega).norm() / st.omega.norm();
            assert!(
                e < 1e-9,
                "case {case}, sample {i}: relative error {e:e} (sign flip?)"
            );
        }
    }
}

#[test]
fn algorithm_one_flags_samples_below_the_noise_floor() {
    // ω = 0 exactly, sym P pure noise (|S| ≈ 1e-4 1/s²): every sample is below the record's
    // noise floor, untrusted, and holds the prediction ω_prev + α Δt = ω_prev exactly (α = 0),
    // so ω stays the truth, 0, exactly. (Were a noise root trusted, |ω| ≤ √(2 ‖S‖_F).)
    let mut rng = SplitMix64::new(5);
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
    let symp: Vec<Mat3> = t
        .iter()
        .map(|_| {
            let v = rng.vec3(1e-2);
            let u = rng.vec3(1e-2);
            sym(&(v * u.transpose()))
        })
        .collect();
    let alpha = vec![Vec3::zeros(); t.len()];
    let out = sqrt_record(&t, &symp, &alpha, &Vec3::zeros());
    let trusted = out.iter().filter(|o| o.trusted).count();
    assert_eq!(trusted, 0, "{trusted} of 100 noise-only samples trusted");
    let bound = symp
        .iter()
        .map(|s| (2.0 * s.norm()).sqrt())
        .fold(0.0, f64::max);
    let mut prev = Vec3::zeros();
    for (i, o) in out.iter().enumerate() {
        assert!(o.omega.iter().all(|x| x.is_finite()));
        if !o.trusted {
            assert_eq!(
                o.omega, prev,
                "sample {i}: untrusted but not the prediction"
            );
        }
        assert!(
            o.omega.norm() <= bound,
            "sample {i}: |ω| {} > {bound}",
            o.omega.norm()
        );
        prev = o.omega;
    }
    assert!(out.iter().all(|o| o.omega == Vec3::zeros()));
}

/// A motion with |ω| ≈ 60 rad/s and |α| ≈ 8000 rad/s² over 60 ms (starts at Q = I).
fn impact_motion() -> ClosedFormMotion {
    let mut rng = SplitMix64::new(31);
    ClosedFormMotion::random(&mut rng, 45.0, 130.0, 500.0, true)
}

fn ratios(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| w[0] / w[1]).collect()
}

#[test]
fn algorithm_two_orders_two_and_four() {
    let m = impact_motion();
    let t_end = 0.06;
    for (rule, want) in [(Rule::Trapezoid, 4.0), (Rule::FourthOrder, 16.0)] {
        let errors: Vec<f64> = [600usize, 1200, 2400, 4800]
            .iter()
            .map(|&n| {
                let (t, s) = states(&m, t_end / n as f64, n + 1);
                let alpha: Vec<Vec3> = s.iter().map(|s| s.alpha).collect();
                let w = integrate_alpha(&t, &alpha, &s[0].omega, rule).unwrap();
                w.iter()
                    .zip(&s)
                    .map(|(w, s)| (w - s.omega).norm())
                    .fold(0.0, f64::max)
            })
            .collect();
        let r = ratios(&errors);
        eprintln!("Algorithm II {rule:?}: errors {errors:?}, ratios {r:?}");
        for x in r {
            assert!(
                (x / want - 1.0).abs() <= 0.15,
                "{rule:?}: ratio {x} (want {want})"
            );
        }
    }
}

#[test]
fn orientation_orders_two_and_four() {
    let m = impact_motion();
    let t_end = 0.06;
    let peak_w = (0..=600)
        .map(|i| m.state(i as f64 * 1e-4).omega.norm())
        .fold(0.0, f64::max);
    let peak_a = (0..=600)
        .map(|i| m.state(i as f64 * 1e-4).alpha.norm())
        .fold(0.0, f64::max);
    eprintln!("impact motion: peak |ω| {peak_w:.1} rad/s, peak |α| {peak_a:.0} rad/s²");
    assert!((40.0..90.0).contains(&peak_w) && (5000.0..12000.0).contains(&peak_a));
    let q0 = m.state(0.0).q;
    for (order, want) in [(Order::Second, 4.0), (Order::Fourth, 16.0)] {
        let mut errors = Vec::new();
        for n in [300usize, 600, 1200, 2400] {
            let (t, s) = states(&m, t_end / n as f64, n + 1);
            let w: Vec<Vec3> = s.iter().map(|s| s.omega).collect();
            let a: Vec<Vec3> = s.iter().map(|s| s.alpha).collect();
            let q = integrate_orientation(&t, &w, &a, order);
            let truth = Rotation::from_matrix_unchecked(q0.transpose() * s[n].q);
            errors.push(q[n].angle_to(&truth));
        }
        let r = ratios(&errors);
        eprintln!("orientation {order:?}: errors {errors:?}, ratios {r:?}");
        for x in r {
            assert!(
                (x / want - 1.0).abs() <= 0.15,
                "{order:?}: ratio {x} (want {want})"
            );
        }
    }
    // 20 kHz over 60 ms: 1200 steps.
    let (t, s) = states(&m, 5e-5, 1201);
    let w: Vec<Vec3> = s.iter().map(|s| s.omega).collect();
    let a: Vec<Vec3> = s.iter().map(|s| s.alpha).collect();
    let q = integrate_orientation(&t, &w, &a, Order::Fourth);
    let truth = Rotation::from_matrix_unchecked(q0.transpose() * s[1200].q);
    let err = q[1200].angle_to(&truth);
    eprintln!("fourth-order orientation at 20 kHz after 60 ms: {err:e} rad");
    assert!(err <= 1e-8, "{err:e} rad");
}

#[test]
fn orientation_stays_orthogonal_over_a_million_steps() {
    let mut it = OrientationIntegrator::new(Order::Fourth);
    let mut worst = 0.0f64;
    let dt = 5e-5;
    let mut q = Rotation::identity();
    for k in 0..1_000_000u32 {
        let t = f64::from(k) * dt;
        let w = Vec3::new(40.0 * (t * 3.0).sin(), 25.0, -30.0 * (t * 2.0).cos());
        let a = Vec3::new(120.0 * (t * 3.0).cos(), 0.0, 60.0 * (t * 2.0).sin());
        q = it.push(t, &w, &a);
        if k % 10_000 == 0 {
            worst = worst.max(q.orthogonality_error());
        }
    }
    worst = worst.max(q.orthogonality_error());
    eprintln!("‖QᵀQ − I‖ over 10⁶ steps: max {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}
