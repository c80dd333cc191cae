//! Torque-free, the spatial angular momentum `Q J ω` is conserved to ≤ 1e-12 relative over 10⁶
//! steps by both schemes; a torque pulse changes it by exactly the trapezoid integral of the
//! spatial torque over the steps (to round-off: ≤ 1e-13 of |L| after 1000 steps).

#[path = "common_mod/mod.rs"]
mod common;

use gyrofree_sim::{Frame, Load, LoadKind, Scheme, Shape};
use gyrofree_so3::Vec3;

fn drift(scheme: Scheme, steps: usize) -> f64 {
    let mut it = common::integrator(
        [1.0, 2.0, 3.0],
        Vec3::new(0.2, 0.0, 1.0),
        0.01,
        scheme,
        vec![],
    );
    let l0 = it.spatial_momentum();
    let mut worst = 0.0f64;
    for i in 0..steps {
        it.step();
        if i % 1000 == 0 {
            worst = worst.max((it.spatial_momentum() - l0).norm() / l0.norm());
        }
    }
    worst.max((it.spatial_momentum() - l0).norm() / l0.norm())
}

#[test]
fn explicit_lsv_conserves_spatial_momentum_over_a_million_steps() {
    let d = drift(Scheme::ExplicitLsv, 1_000_000);
    eprintln!("explicit LSV: max relative momentum error over 10⁶ steps = {d:e}");
    assert!(d <= 1e-12, "relative momentum error {d:e}");
}

#[test]
fn splitting_conserves_spatial_momentum_over_a_million_steps() {
    let d = drift(Scheme::SplittingDlm, 1_000_000);
    eprintln!("DLM splitting: max relative momentum error over 10⁶ steps = {d:e}");
    assert!(d <= 1e-12, "relative momentum error {d:e}");
}

#[test]
fn torque_pulse_changes_momentum_by_trapezoid_integral() {
    for frame in [Frame::Space, Frame::Body] {
        let load = Load {
            kind: LoadKind::Torque,
            frame,
            shape: Shape::Haversine,
            start: 0.01,
            duration: 0.05,
            peak: [3.0, -1.0, 2.0],
        };
        let dt = 1e-4;
        let mut it = common::integrator(
            [1.0, 2.0, 3.0],
            Vec3::new(1.0, 0.5, -2.0),
            dt,
            Scheme::ExplicitLsv,
            vec![load.clone()],
        );
        let l0 = it.spatial_momentum();
        let spatial_torque = |it: &gyrofree_sim::Integrator, t: f64| -> Vec3 {
            let v = load.value(t);
            match frame {
                Frame::Space => v,
                Frame::Body => it.state().orientation * v,
            }
        };
        let mut integral = Vec3::zeros();
        for _ in 0..1000 {
            let before = spatial_torque(&it, it.state().t);
            it.step();
            let after = spatial_torque(&it, it.state().t);
            integral += (before + after) * (0.5 * dt);
        }
        let change = it.spatial_momentum() - l0;
        // Round-off accumulates relative to the momentum carried, |L|.
        let err = (change - integral).norm() / l0.norm().max(integral.norm());
        eprintln!("{frame:?} torque: |ΔL − ∫trapezoid| / |L| = {err:e}");
        assert!(err < 1e-13, "{frame:?}: {err:e}");
        // The pulse integral itself is ½ peak · duration for a haversine.
        if frame == Frame::Space {
            let exact = Vec3::from(load.peak) * (0.5 * load.duration);
            assert!((integral - exact).norm() < 1e-6 * exact.norm());
        }
    }
}
