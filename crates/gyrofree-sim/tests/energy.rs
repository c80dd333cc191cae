//! The research note's explicit scheme is not symplectic: its kinetic energy drifts, by the size
//! measured for J = diag(1,2,3), ω(0) = (0.2, 0, 1), Δt = 0.05 (THEORY §7: 0.3 % over the first
//! 2·10⁴ steps, 13.5 % over the last of 2·10⁵). The DLM splitting keeps the energy error bounded
//! over 10⁶ steps: its largest error in the last tenth is no larger than in the first tenth.

#[path = "common_mod/mod.rs"]
mod common;

use gyrofree_sim::Scheme;
use gyrofree_so3::Vec3;

/// Max |E/E₀ − 1| over consecutive windows of `window` steps.
fn energy_errors(scheme: Scheme, steps: usize, window: usize) -> Vec<f64> {
    let mut it = common::integrator(
        [1.0, 2.0, 3.0],
        Vec3::new(0.2, 0.0, 1.0),
        0.05,
        scheme,
        vec![],
    );
    let e0 = it.rotational_energy();
    let mut out = Vec::new();
    let mut worst = 0.0f64;
    for i in 1..=steps {
        it.step();
        worst = worst.max((it.rotational_energy() / e0 - 1.0).abs());
        if i % window == 0 {
            out.push(worst);
            worst = 0.0;
        }
    }
    out
}

#[test]
fn explicit_scheme_energy_drifts_by_the_measured_amount() {
    let w = energy_errors(Scheme::ExplicitLsv, 200_000, 20_000);
    let (first, last) = (w[0], w[w.len() - 1]);
    eprintln!(
        "explicit LSV energy error: first 2·10⁴ steps {:.3} %, last {:.2} %",
        first * 100.0,
        last * 100.0
    );
    assert!((0.0025..0.0035).contains(&first), "first window {first}");
    assert!((0.12..0.15).contains(&last), "last window {last}");
    assert!(
        w.windows(2).all(|p| p[1] >= p[0] * 0.9),
        "drift not monotone: {w:?}"
    );
}

#[test]
fn splitting_energy_error_stays_bounded_over_a_million_steps() {
    let w = energy_errors(Scheme::SplittingDlm, 1_000_000, 100_000);
    let first = w[0];
    let last = w[w.len() - 1];
    let max = w.iter().cloned().fold(0.0, f64::max);
    eprintln!("DLM energy error: first 10⁵ steps {first:e}, last {last:e}, max {max:e}");
    assert!(last <= first * 1.05, "energy error grew: {w:?}");
    assert!(max < 0.01, "energy error {max}");
}
