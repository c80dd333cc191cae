//! The measures of "Head-impact measures as the reference implementations compute them", each
//! against a truth computed independently here: the DAMAGE step response of a coupled x–z input
//! in the developers' convention from the modal closed form (its own eigen-decomposition, not the
//! crate's discretisation), BrIC with every constant set, the 3 ms clip and the interpolated HIC
//! on pulses known in closed form and on a coarse pulse against a brute-force fine-grid search,
//! and the SAE J1727 derivative on polynomials.

use gyrofree_metrics::clip::{CLIP_DURATION, clip_continuous, clip_cumulative};
use gyrofree_metrics::damage::{BETA, DAMPING_A1, DamageConvention, STIFFNESS, damage_with};
use gyrofree_metrics::hic::{hic, hic_interpolated};
use gyrofree_metrics::{BricConstants, bric, differentiate_j1727};
use gyrofree_so3::{Mat3, Vec3};

fn grid(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

/// β · max‖δ(tₖ)‖ for a constant α step `f` (the model's input), from the closed-form damped
/// response of each mode of K (eigenvectors by nalgebra, independently of the crate).
fn damage_step_closed_form(f: Vec3, t: &[f64]) -> f64 {
    let [kxx, kyy, kzz, kxz] = STIFFNESS;
    let k = Mat3::new(kxx + kxz, 0.0, -kxz, 0.0, kyy, 0.0, -kxz, 0.0, kzz + kxz);
    let eig = nalgebra::SymmetricEigen::new(k);
    let u = eig.eigenvectors.transpose() * f;
    let mut worst = 0.0f64;
    for &ti in t {
        let mut q = Vec3::zeros();
        for m in 0..3 {
            let lambda = eig.eigenvalues[m];
            let wn = lambda.sqrt();
            let zeta = DAMPING_A1 * lambda / (2.0 * wn);
            let wd = wn * (1.0 - zeta * zeta).sqrt();
            q[m] = u[m] / lambda
                * (1.0
                    - (-zeta * wn * ti).exp()
                        * ((wd * ti).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * ti).sin()));
        }
        worst = worst.max((eig.eigenvectors * q).norm());
    }
    BETA * worst
}

#[test]
fn damage_coupled_step_in_the_reference_convention_matches_the_closed_form() {
    let t = grid(2001, 1e-4);
    let alpha = Vec3::new(800.0, 0.0, 600.0); // SAE J211 head frame, rad/s²
    let series = vec![alpha; t.len()];
    let reference = damage_with(&t, &series, DamageConvention::Reference, None).unwrap();
    let as_is = damage_with(&t, &series, DamageConvention::AsIs, None).unwrap();
    let want_ref = damage_step_closed_form(Vec3::new(800.0, 0.0, -600.0), &t);
    let want_as_is = damage_step_closed_form(alpha, &t);
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    eprintln!(
        "coupled step: reference {reference} (closed form {want_ref}), as-is {as_is} ({want_as_is}), differ by {:.1} %",
        100.0 * rel(as_is, reference)
    );
    assert!(
        rel(reference, want_ref) < 1e-10,
        "{reference} vs {want_ref}"
    );
    assert!(rel(as_is, want_as_is) < 1e-10, "{as_is} vs {want_as_is}");
    // The conventions differ on a coupled input (METRICS.md: 17 % on this step) …
    assert!(rel(as_is, reference) > 0.10, "{as_is} vs {reference}");
    // … and agree on uncoupled ones (x alone, z alone: a sign flip of a linear response).
    for single in [
        Vec3::new(800.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 600.0),
        Vec3::new(0.0, 500.0, 0.0),
    ] {
        let s = vec![single; t.len()];
        let r = damage_with(&t, &s, DamageConvention::Reference, None).unwrap();
        let a = damage_with(&t, &s, DamageConvention::AsIs, None).unwrap();
        assert!(rel(r, a) < 1e-12, "{single:?}: {r} vs {a}");
        assert!(rel(r, damage_step_closed_form(single, &t)) < 1e-10);
    }
}

#[test]
fn damage_window_starts_the_model_at_rest_at_its_start() {
    let t = grid(3001, 1e-4);
    // A step that starts at 0.1 s: the window [0.1, 0.3] sees the step from rest at its start.
    let series: Vec<Vec3> = t
        .iter()
        .map(|&x| {
            if x >= 0.1 - 1e-12 {
                Vec3::new(800.0, 0.0, 600.0)
            } else {
                Vec3::zeros()
            }
        })
        .collect();
    let windowed = damage_with(&t, &series, DamageConvention::Reference, Some((0.1, 0.3))).unwrap();
    let shifted: Vec<f64> = t
        .iter()
        .filter(|&&x| (0.1 - 1e-12..=0.3).contains(&x))
        .map(|x| x - t[1000])
        .collect();
    let want = damage_step_closed_form(Vec3::new(800.0, 0.0, -600.0), &shifted);
    assert!(
        (windowed - want).abs() < 1e-10 * want,
        "{windowed} vs {want}"
    );
    assert!(damage_with(&t, &series, DamageConvention::Reference, Some((5.0, 6.0))).is_err());
}

#[test]
fn bric_with_every_constant_set() {
    for (set, c) in [
        (BricConstants::Mps, [66.30, 53.80, 41.50]),
        (BricConstants::Csdm, [66.20, 59.10, 44.25]),
        (BricConstants::Average, [66.25, 56.45, 42.87]),
        (
            BricConstants::Custom([40.0, 50.0, 60.0]),
            [40.0, 50.0, 60.0],
        ),
    ] {
        // Peaks equal to the critical values on each axis, at different times: BrIC = √3.
        let w = vec![
            Vec3::new(c[0], 0.0, 0.0),
            Vec3::new(0.0, -c[1], 0.0),
            Vec3::new(0.0, 0.0, c[2]),
        ];
        let b = bric(&w, &Mat3::identity(), set);
        assert!((b - 3f64.sqrt()).abs() < 1e-15, "{set:?}: {b}");
        assert_eq!(set.critical(), c);
    }
    // The average set is the mean of the other two (to the published rounding).
    let (m, s, a) = (
        BricConstants::Mps.critical(),
        BricConstants::Csdm.critical(),
        BricConstants::Average.critical(),
    );
    for i in 0..3 {
        assert!(
            (0.5 * (m[i] + s[i]) - a[i]).abs() <= 0.005 + 1e-12,
            "axis {i}"
        );
    }
}

#[test]
fn clip_of_pulses_known_in_closed_form() {
    // A constant: the clip is the constant.
    let t = grid(101, 1e-4);
    let c = vec![42.0; t.len()];
    assert_eq!(clip_cumulative(&t, &c, CLIP_DURATION).unwrap(), Some(42.0));
    assert_eq!(clip_continuous(&t, &c, CLIP_DURATION).unwrap(), Some(42.0));
    // A triangle of peak P and half-width T (one interval): both clips are P (1 − D / 2T), on a
    // grid that does not hold the crossing points.
    let (p, half) = (80.0, 0.0071);
    let t = grid(301, 1e-4);
    let tri: Vec<f64> = t
        .iter()
        .map(|&x| (p * (1.0 - (x - 0.0150).abs() / half)).max(0.0))
        .collect();
    // The sampled signal is linear between samples except where the triangle has its corners;
    // sampled at the apex (0.015) and zero outside, so the corners at ±T fall between samples
    // where the sampled signal is below the triangle: the clip is unaffected above the corners.
    let want = p * (1.0 - CLIP_DURATION / (2.0 * half));
    let cum = clip_cumulative(&t, &tri, CLIP_DURATION).unwrap().unwrap();
    let cont = clip_continuous(&t, &tri, CLIP_DURATION).unwrap().unwrap();
    assert!((cum - want).abs() < 1e-9, "{cum} vs {want}");
    assert!((cont - want).abs() < 1e-9, "{cont} vs {want}");
    // Shorter than 3 ms: none.
    assert_eq!(
        clip_cumulative(&t[..20], &tri[..20], CLIP_DURATION).unwrap(),
        None
    );
}

/// The signal of `t`, `a` (linear between samples) on a fine uniform grid.
fn resample(t: &[f64], a: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    let n = ((t[t.len() - 1] - t[0]) / dt).round() as usize + 1;
    let tf: Vec<f64> = (0..n).map(|i| t[0] + i as f64 * dt).collect();
    let af = tf
        .iter()
        .map(|&x| {
            let k = t.partition_point(|&ti| ti <= x).clamp(1, t.len() - 1) - 1;
            let f = ((x - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
            a[k] + f * (a[k + 1] - a[k])
        })
        .collect();
    (tf, af)
}

#[test]
fn coarse_pulses_against_a_brute_force_fine_grid() {
    // A 9-sample pulse at 1 kHz (coarse and irregular), and the fine-grid search on the same
    // piecewise-linear signal: the exact maximum is at most 0.2 % above the grid's, never below.
    let t = [
        0.0, 0.001, 0.0025, 0.0031, 0.004, 0.0052, 0.0061, 0.008, 0.0105,
    ];
    let a = [0.0, 35.0, 92.0, 118.0, 130.0, 96.0, 61.0, 20.0, 0.0];
    let (tf, af) = resample(&t, &a, 1e-6);
    for w in [0.0036, 0.008, 0.015] {
        let exact = hic_interpolated(&t, &a, w).unwrap();
        let grid = hic(&tf, &af, w).unwrap();
        let samples = hic(&t, &a, w).unwrap();
        eprintln!(
            "W = {w}: interpolated {} on [{:.6}, {:.6}], fine grid {}, sample points {}",
            exact.value, exact.t1, exact.t2, grid.value, samples.value
        );
        assert!(
            exact.value >= grid.value * (1.0 - 1e-12),
            "{exact:?} vs {grid:?}"
        );
        assert!(exact.value <= grid.value * 1.002, "{exact:?} vs {grid:?}");
        assert!(exact.value >= samples.value);
        assert!(exact.t2 - exact.t1 <= w * (1.0 + 1e-9));
        // The clips against the fine grid too.
        let cum = clip_cumulative(&t, &a, CLIP_DURATION).unwrap().unwrap();
        let cum_fine = clip_cumulative(&tf, &af, CLIP_DURATION).unwrap().unwrap();
        assert!((cum - cum_fine).abs() < 1e-6 * cum, "{cum} vs {cum_fine}");
        let cont = clip_continuous(&t, &a, CLIP_DURATION).unwrap().unwrap();
        let cont_fine = brute_continuous(&tf, &af, CLIP_DURATION);
        assert!(
            cont >= cont_fine - 1e-9 && cont - cont_fine < 1e-3 * cont,
            "{cont} vs {cont_fine}"
        );
    }
    // A triangle sampled at its corners only: the exact HIC of the whole triangle.
    let (p, half) = (120.0, 0.004);
    let t = [0.0, 0.002, 0.002 + half, 0.002 + 2.0 * half, 0.02];
    let a = [0.0, 0.0, p, 0.0, 0.0];
    let h = hic_interpolated(&t, &a, 0.015).unwrap();
    let want = 8.0 * half / 7.0 * (5.0 * p / 7.0).powf(2.5);
    assert!(
        (h.value - want).abs() < 1e-9 * want,
        "{} vs {want}",
        h.value
    );
    // A constant longer than the window: W·P^2.5, on samples or not.
    let t = grid(41, 1e-3);
    let c = vec![55.0; t.len()];
    let h = hic_interpolated(&t, &c, 0.015).unwrap();
    assert!((h.value - 0.015 * 55f64.powf(2.5)).abs() < 1e-9 * h.value);
}

/// max over t₁ on the grid of the minimum over [t₁, t₁ + D] (grid points only).
fn brute_continuous(t: &[f64], a: &[f64], d: f64) -> f64 {
    let step = t[1] - t[0];
    let m = (d / step).round() as usize;
    (0..t.len() - m)
        .map(|i| a[i..=i + m].iter().copied().fold(f64::INFINITY, f64::min))
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn j1727_derivative_is_exact_on_quartics_and_fourth_order() {
    // The five-point formulas are exact for polynomials of degree ≤ 4.
    let t = grid(30, 2e-3);
    let f = |x: f64| 3.0 - 2.0 * x + 40.0 * x * x - 500.0 * x.powi(3) + 900.0 * x.powi(4);
    let df = |x: f64| -2.0 + 80.0 * x - 1500.0 * x * x + 3600.0 * x.powi(3);
    let w: Vec<Vec3> = t
        .iter()
        .map(|&x| Vec3::new(f(x), -f(x), 2.0 * f(x)))
        .collect();
    let a = differentiate_j1727(&t, &w).unwrap();
    for (x, ai) in t.iter().zip(&a) {
        assert!((ai.x - df(*x)).abs() < 1e-8, "{x}: {} vs {}", ai.x, df(*x));
        assert!((ai.z - 2.0 * df(*x)).abs() < 2e-8);
    }
    // On a sine the error falls 16× per halving of the step.
    let err = |h: f64| {
        let t = grid((0.5 / h) as usize, h);
        let w: Vec<Vec3> = t
            .iter()
            .map(|&x| Vec3::new((20.0 * x).sin(), 0.0, 0.0))
            .collect();
        let a = differentiate_j1727(&t, &w).unwrap();
        t.iter()
            .zip(&a)
            .map(|(x, ai)| (ai.x - 20.0 * (20.0 * x).cos()).abs())
            .fold(0.0, f64::max)
    };
    let (e1, e2) = (err(2e-3), err(1e-3));
    eprintln!("J1727 on a sine: {e1:e} → {e2:e}, ratio {}", e1 / e2);
    assert!((12.0..20.0).contains(&(e1 / e2)), "{e1} {e2}");
}

/// The interpolated search with its block pruning against the brute-force fine grid (5 µs) on 40
/// random coarse records (pulses, plateaus and noise at 1, 2 and 5 kHz): never below the grid's
/// maximum, at most 0.3 % above it, never below the sample points' HIC.
#[test]
fn interpolated_hic_against_a_fine_grid_on_random_records() {
    let mut s = 5u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..40 {
        let dt = [1e-3, 5e-4, 2e-4][case % 3];
        let n = 30 + (rnd() * 60.0) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let centre = rnd() * n as f64;
        let width = 3.0 + rnd() * 15.0;
        let a: Vec<f64> = (0..n)
            .map(|i| {
                let u = (i as f64 - centre) / width;
                let pulse = if u.abs() < 1.0 {
                    100.0 * (0.5 + 0.5 * (std::f64::consts::PI * u).cos())
                } else {
                    0.0
                };
                match case % 4 {
                    0 => pulse,
                    1 => pulse + 10.0 * rnd(),
                    2 => {
                        if u.abs() < 1.0 {
                            70.0
                        } else {
                            2.0
                        }
                    }
                    _ => 60.0 * rnd(),
                }
            })
            .collect();
        let (tf, af) = resample(&t, &a, 5e-6);
        for w in [0.015, 0.036] {
            let exact = hic_interpolated(&t, &a, w).unwrap();
            let grid = hic(&tf, &af, w).unwrap();
            let samples = hic(&t, &a, w).unwrap();
            assert!(
                exact.value >= grid.value * (1.0 - 1e-12),
                "case {case}, W = {w}: {exact:?} vs {grid:?}"
            );
            assert!(
                exact.value <= grid.value * 1.003,
                "case {case}, W = {w}: {exact:?} vs {grid:?}"
            );
            assert!(exact.value >= samples.value, "case {case}");
        }
    }
}
