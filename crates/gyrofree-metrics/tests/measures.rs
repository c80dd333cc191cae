//! The reference values of docs/METRICS.md (HIC of a half-sine and of a sampled rectangle, CFC 1000
//! coefficients at 10 kHz) and the defining properties of every measure: filter DC gain 1, zero
//! phase and −3 dB point (measured on sines against the design, within 0.5 %); HIC of a constant
//! and fast = naive on random records; DAMAGE convergence and the uncoupled y axis against the
//! closed-form damped-oscillator step response; BrIC arithmetic with both constant sets.

use gyrofree_metrics::damage::{DAMPING_A1, STIFFNESS, damage, displacement};
use gyrofree_metrics::filter::{Cfc, Padding, coefficients, filter, minus_3db_frequency};
use gyrofree_metrics::hic::{hic, hic_naive};
use gyrofree_metrics::{BricConstants, bric};
use gyrofree_so3::{Mat3, Vec3};
use std::f64::consts::PI;

fn grid(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

#[test]
fn hic_reference_values() {
    let t = grid(501, 1e-4);
    let half_sine: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t <= 0.01 {
                100.0 * (PI * t / 0.01).sin()
            } else {
                0.0
            }
        })
        .collect();
    for w in [0.015, 0.036] {
        let h = hic(&t, &half_sine, w).unwrap();
        eprintln!(
            "half-sine HIC{}: {} on [{}, {}]",
            (w * 1e3).round(),
            h.value,
            h.t1,
            h.t2
        );
        assert!((h.value - 414.465).abs() < 5e-4, "{h:?}");
        assert!(
            (h.t1 - 0.0016).abs() < 1e-9 && (h.t2 - 0.0084).abs() < 1e-9,
            "{h:?}"
        );
    }
    let rect: Vec<f64> = t
        .iter()
        .map(|&t| {
            if (0.005 - 1e-9..0.017 - 1e-9).contains(&t) {
                60.0
            } else {
                0.0
            }
        })
        .collect();
    let h = hic(&t, &rect, 0.015).unwrap();
    eprintln!("rectangle HIC15: {h:?}");
    assert!((h.value - 331.837).abs() < 5e-4, "{h:?}");
}

#[test]
fn hic_of_a_constant_and_fast_equals_naive() {
    let t = grid(2001, 1e-4);
    for a in [1.0, 37.5, 120.0] {
        let v = vec![a; t.len()];
        for w in [0.015, 0.036] {
            let h = hic(&t, &v, w).unwrap();
            let want = w * f64::powf(a, 2.5);
            assert!(
                (h.value - want).abs() <= 1e-9 * want,
                "A = {a}, W = {w}: {} vs {want}",
                h.value
            );
        }
    }
    let mut s = 7u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..20 {
        let n = 300 + case * 37;
        let dt = if case % 2 == 0 { 1e-4 } else { 5e-5 };
        let mut tt = grid(n, dt);
        if case % 3 == 0 {
            // Non-uniform sampling.
            for (i, x) in tt.iter_mut().enumerate() {
                *x += 0.3 * dt * ((i * 7919) % 13) as f64 / 13.0;
            }
        }
        let a: Vec<f64> = (0..n)
            .map(|i| 80.0 * rnd() * (1.0 + (i as f64 * 0.05).sin()))
            .collect();
        for w in [0.015, 0.036] {
            let f = hic(&tt, &a, w).unwrap();
            let g = hic_naive(&tt, &a, w).unwrap();
            assert_eq!(f, g, "case {case}, W = {w}");
        }
        // Several windows in one pass: each identical to its own exhaustive search.
        let ws = [0.036, 0.003, 0.015, 0.008];
        let all = gyrofree_metrics::hic::hic_windows(&tt, &a, &ws).unwrap();
        for (w, h) in ws.iter().zip(&all) {
            assert_eq!(*h, hic_naive(&tt, &a, *w).unwrap(), "case {case}, W = {w}");
        }
    }
}

#[test]
fn cfc_coefficients_at_10_khz() {
    let c = coefficients(Cfc::Cfc1000, 1e-4);
    assert!((c.a0 - 0.2192314172190).abs() < 1e-12, "{c:?}");
    assert!((c.b1 - 0.311896544996).abs() < 1e-12, "{c:?}");
    assert!((c.b2 - -0.188822213872).abs() < 1e-12, "{c:?}");
    assert_eq!(c.a1, 2.0 * c.a0);
    assert_eq!(c.a2, c.a0);
}

#[test]
fn filter_dc_gain_zero_phase_and_warning() {
    let dt = 1e-4;
    for cfc in [Cfc::Cfc60, Cfc::Cfc180, Cfc::Cfc600, Cfc::Cfc1000] {
        for pad in [Padding::None, Padding::Mirror(0.01), Padding::Odd(0.01)] {
            let (y, _) = filter(&vec![3.5; 2000], dt, cfc, pad).unwrap();
            assert!(
                y.iter().all(|v| (v - 3.5).abs() < 1e-12),
                "{cfc:?} {pad:?}: DC gain"
            );
        }
        // A symmetric pulse in the middle stays symmetric about its centre.
        let n = 4001;
        let x: Vec<f64> = (0..n)
            .map(|i| (-((i as f64 - 2000.0) / 40.0).powi(2)).exp())
            .collect();
        let (y, _) = filter(&x, dt, cfc, Padding::default()).unwrap();
        let asym = (0..2000)
            .map(|k| (y[2000 - k] - y[2000 + k]).abs())
            .fold(0.0, f64::max);
        assert!(asym < 1e-12, "{cfc:?}: asymmetry {asym:e}");
        let peak = y
            .iter()
            .enumerate()
            .fold((0, f64::MIN), |a, (i, &v)| if v > a.1 { (i, v) } else { a })
            .0;
        assert_eq!(peak, 2000, "{cfc:?}: the peak moved");
    }
    let (_, w) = filter(&[0.0; 100], 1.0 / 5000.0, Cfc::Cfc1000, Padding::None).unwrap();
    assert!(w.is_some_and(|w| w.to_string().contains("below 10 × CFC")));
    let (_, w) = filter(&[0.0; 100], 1e-4, Cfc::Cfc1000, Padding::None).unwrap();
    assert!(w.is_none());
    assert!(filter(&[0.0, f64::NAN], 1e-4, Cfc::Cfc60, Padding::None).is_err());
    assert!(Cfc::from_number(100).is_err());
}

/// The forward–backward amplitude at `f`, measured on a long sine (middle third, no padding
/// effects) — independent of the analytic response.
fn measured_gain(cfc: Cfc, dt: f64, f: f64) -> f64 {
    let n = ((30.0 / f) / dt).round() as usize + 2000;
    let x: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * f * i as f64 * dt).sin())
        .collect();
    let (y, _) = filter(&x, dt, cfc, Padding::Odd(0.01)).unwrap();
    let (a, b) = (n / 3, 2 * n / 3);
    // Least-squares amplitude against sin and cos of the same frequency.
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, yi) in y.iter().enumerate().take(b).skip(a) {
        let (s, c) = (2.0 * PI * f * i as f64 * dt).sin_cos();
        ss += s * s;
        sc += s * c;
        cc += c * c;
        ys += yi * s;
        yc += yi * c;
    }
    let det = ss * cc - sc * sc;
    let p = (ys * cc - yc * sc) / det;
    let q = (yc * ss - ys * sc) / det;
    (p * p + q * q).sqrt()
}

#[test]
fn minus_3db_points() {
    let target = 10f64.powf(-3.0 / 20.0);
    let cases = [
        (Cfc::Cfc60, 1e-4, 99.9),
        (Cfc::Cfc180, 1e-4, 300.2),
        (Cfc::Cfc600, 1e-4, 1017.0),
        (Cfc::Cfc1000, 1e-4, 1750.0),
        (Cfc::Cfc1000, 5e-5, 1686.0),
    ];
    for (cfc, dt, quoted) in cases {
        let design = minus_3db_frequency(cfc, dt);
        assert!(
            (design / quoted - 1.0).abs() < 0.005,
            "{cfc:?} at {} Hz: design {design} vs {quoted}",
            1.0 / dt
        );
        // Measured: bisection on the gain of filtered sines.
        let (mut lo, mut hi) = (0.5 * design, 1.5 * design);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if measured_gain(cfc, dt, mid) > target {
                lo = mid
            } else {
                hi = mid
            }
        }
        let measured = 0.5 * (lo + hi);
        eprintln!(
            "{cfc:?} at {} Hz: −3 dB design {design:.2} Hz, measured {measured:.2} Hz",
            1.0 / dt
        );
        assert!(
            (measured / design - 1.0).abs() < 0.005,
            "{cfc:?}: measured {measured} vs design {design}"
        );
    }
    // Far above CFC the point tends to 1.667·CFC.
    let f = minus_3db_frequency(Cfc::Cfc60, 1e-6);
    assert!((f / (1.667 * 60.0) - 1.0).abs() < 0.005, "{f}");
}

#[test]
fn damage_y_axis_matches_the_closed_form_step_response() {
    let dt = 1e-4;
    let t = grid(3001, dt);
    let a_step = 2500.0;
    let alpha: Vec<Vec3> = t.iter().map(|_| Vec3::new(0.0, a_step, 0.0)).collect();
    let d = displacement(&t, &alpha).unwrap();
    let k = STIFFNESS[1];
    let wn = k.sqrt();
    let zeta = DAMPING_A1 * k / (2.0 * wn);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let mut worst = 0.0f64;
    for (ti, di) in t.iter().zip(&d) {
        let exact = a_step / k
            * (1.0
                - (-zeta * wn * ti).exp()
                    * ((wd * ti).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * ti).sin()));
        worst = worst.max((di.y - exact).abs());
        // y is uncoupled: x and z stay zero up to the rounding of the modal basis.
        assert!(
            di.x.abs() < 1e-12 * a_step / k && di.z.abs() < 1e-12 * a_step / k,
            "coupling into x/z: {di:?}"
        );
    }
    eprintln!(
        "DAMAGE y-axis step response: max error {worst:e} m (static {:e} m)",
        a_step / k
    );
    assert!(worst < 1e-12 * a_step / k, "{worst:e}");
}

#[test]
fn damage_converges_under_step_refinement() {
    // A two-axis haversine α pulse, sampled at 2.5, 5, 10, 20 kHz.
    let pulse = |t: f64| -> Vec3 {
        let s = if (0.002..0.014).contains(&t) {
            (PI * (t - 0.002) / 0.012).sin().powi(2)
        } else {
            0.0
        };
        Vec3::new(4000.0, 0.0, -2500.0) * s
    };
    let values: Vec<f64> = [4e-4f64, 2e-4, 1e-4, 5e-5, 2.5e-5]
        .iter()
        .map(|&dt| {
            let t = grid((0.05 / dt).round() as usize + 1, dt);
            let a: Vec<Vec3> = t.iter().map(|&t| pulse(t)).collect();
            damage(&t, &a).unwrap()
        })
        .collect();
    let diffs: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    eprintln!("DAMAGE under refinement: {values:?}, successive differences {diffs:?}");
    for w in diffs.windows(2) {
        assert!(w[1] < 0.6 * w[0], "no convergence: {diffs:?}");
    }
    assert!(diffs[diffs.len() - 1] < 1e-4 * values[values.len() - 1]);
}

#[test]
fn bric_both_constant_sets() {
    let w = vec![Vec3::new(10.0, -20.0, 5.0), Vec3::new(-30.0, 12.0, -25.0)];
    let mps = bric(&w, &Mat3::identity(), BricConstants::Mps);
    let want =
        ((30.0f64 / 66.30).powi(2) + (20.0f64 / 53.80).powi(2) + (25.0f64 / 41.50).powi(2)).sqrt();
    assert!((mps - want).abs() < 1e-15, "{mps} vs {want}");
    let csdm = bric(&w, &Mat3::identity(), BricConstants::Csdm);
    let want =
        ((30.0f64 / 66.20).powi(2) + (20.0f64 / 59.10).powi(2) + (25.0f64 / 44.25).powi(2)).sqrt();
    assert!((csdm - want).abs() < 1e-15);
    // The anatomical frame matters: swapping x and z (a proper rotation about y by 90°).
    let r = Mat3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    let rotated = bric(&w, &r, BricConstants::Mps);
    let want =
        ((25.0f64 / 66.30).powi(2) + (20.0f64 / 53.80).powi(2) + (30.0f64 / 41.50).powi(2)).sqrt();
    assert!((rotated - want).abs() < 1e-15);
}

/// The pruned search against the exhaustive one on 3000 records of every kind a resultant takes
/// — noise, plateaus (exact ties), several pulses, a pulse on noise, steps — and signed series
/// (a pulse on a negative offset: the bounds for a ≥ 0 do not hold there), at 1, 10 and 20 kHz,
/// with HIC15 and HIC36 in one pass: the same value and the same window (the first maximum).
#[test]
fn hic_pruned_equals_the_exhaustive_search_on_many_kinds_of_record() {
    let mut s = 11u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..3000 {
        let dt = [1e-3, 1e-4, 5e-5][case % 3];
        let n = 60 + (rnd() * 340.0) as usize;
        let tt = grid(n, dt);
        let kind = case % 6;
        let centre = rnd() * n as f64;
        let width = 5.0 + rnd() * 80.0;
        let a: Vec<f64> = (0..n)
            .map(|i| {
                let x = i as f64;
                let pulse = |c: f64, w: f64, h: f64| {
                    let u = (x - c) / w;
                    if u.abs() < 1.0 {
                        h * (0.5 + 0.5 * (PI * u).cos())
                    } else {
                        0.0
                    }
                };
                match kind {
                    0 => 80.0 * rnd(),
                    1 => {
                        if (x - centre).abs() < width {
                            60.0
                        } else {
                            5.0
                        }
                    }
                    2 => pulse(centre, width, 90.0) + pulse(centre * 0.4, width * 0.5, 70.0),
                    3 => pulse(centre, width, 120.0) + 3.0 * rnd(),
                    4 => pulse(centre, width, 100.0) - 20.0 + 10.0 * rnd(),
                    _ => {
                        if x > centre {
                            40.0
                        } else {
                            0.0
                        }
                    }
                }
            })
            .collect();
        let ws = [0.015, 0.036];
        let all = gyrofree_metrics::hic::hic_windows(&tt, &a, &ws).unwrap();
        for (w, h) in ws.iter().zip(&all) {
            assert_eq!(
                *h,
                hic_naive(&tt, &a, *w).unwrap(),
                "case {case} (kind {kind}), W = {w}"
            );
        }
    }
}
