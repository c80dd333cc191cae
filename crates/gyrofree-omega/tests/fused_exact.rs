//! The fused estimator on exact data from closed-form motions of a body already spinning at
//! |ω(0)| ≈ 100 rad/s, not told ω(0): ω(t) within 1e-6 relative (to the peak |ω|) with the right
//! sign, for several seeds and motions; the fitted bias and offset vanish; the sign margin is large.

use gyrofree_omega::fused::{FusedOptions, fused};
use gyrofree_so3::{Mat3, Vec3, sym};
use gyrofree_truth::{ClosedFormMotion, SplitMix64};

/// The fused estimate on the exact record of `m` at times `t`, and its peak ω error over the
/// peak true |ω|.
fn fused_on(
    m: &ClosedFormMotion,
    t: &[f64],
    opts: &FusedOptions,
) -> (gyrofree_omega::fused::FusedEstimate, f64) {
    let s: Vec<_> = t.iter().map(|&t| m.state(t)).collect();
    let symp: Vec<Mat3> = s.iter().map(|s| sym(&s.p)).collect();
    let alpha: Vec<Vec3> = s.iter().map(|s| s.alpha).collect();
    let est = fused(t, &symp, &alpha, opts).unwrap();
    let peak = s.iter().map(|s| s.omega.norm()).fold(0.0, f64::max);
    let err = est
        .omega
        .iter()
        .zip(&s)
        .map(|(w, s)| (w - s.omega).norm())
        .fold(0.0, f64::max)
        / peak;
    (est, err)
}

#[test]
fn spinning_body_without_omega0() {
    for seed in [1u64, 2, 3, 4, 5, 6] {
        let mut rng = SplitMix64::new(seed);
        let mut m = ClosedFormMotion::random(&mut rng, 40.0, 120.0, 300.0, false);
        m.angles[seed as usize % 3].c1 += 90.0;
        let n = 1201;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / 20_000.0).collect();
        let w0 = m.state(0.0).omega.norm();
        assert!((60.0..160.0).contains(&w0), "seed {seed}: |ω(0)| = {w0}");
        let (est, err) = fused_on(&m, &t, &FusedOptions::default());
        eprintln!(
            "seed {seed}: |ω(0)| {w0:.1} rad/s, peak error {err:e} relative, sign margin {:e}, bias {:e}, iterations {}",
            est.fit.sign_margin,
            est.fit.alpha_bias.norm(),
            est.fit.iterations
        );
        assert!(err <= 1e-6, "seed {seed}: relative error {err:e}");
        assert!(
            est.fit.sign_margin > 1e3,
            "seed {seed}: sign margin {}",
            est.fit.sign_margin
        );
        assert!(est.quality.iter().all(|q| *q < 1e-3));
    }
}

#[test]
fn too_short_and_bad_records_are_errors() {
    let t = [0.0, 1.0, 2.0];
    let e = fused(
        &t,
        &[Mat3::zeros(); 3],
        &[Vec3::zeros(); 3],
        &FusedOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("at least 8"), "{e}");
    let t: Vec<f64> = (0..10).map(f64::from).collect();
    let mut s = vec![Mat3::zeros(); 10];
    s[4][(0, 0)] = f64::NAN;
    let e = fused(&t, &s, &[Vec3::zeros(); 10], &FusedOptions::default()).unwrap_err();
    assert!(e.to_string().contains("sample 5"), "{e}");
    let mut t2 = t.clone();
    t2[6] = t2[5];
    let e = fused(
        &t2,
        &[Mat3::zeros(); 10],
        &[Vec3::zeros(); 10],
        &FusedOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("does not increase"), "{e}");
    let e = fused(
        &t,
        &[Mat3::zeros(); 9],
        &[Vec3::zeros(); 10],
        &FusedOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("lengths differ"), "{e}");
}

#[test]
fn body_at_rest_gives_zero_not_nan() {
    let t: Vec<f64> = (0..100).map(|i| f64::from(i) * 1e-3).collect();
    let est = fused(
        &t,
        &[Mat3::zeros(); 100],
        &[Vec3::zeros(); 100],
        &FusedOptions::default(),
    )
    .unwrap();
    assert!(est.omega.iter().all(|w| w.norm() == 0.0));
    assert!(est.quality.iter().all(|q| q.is_finite()));
}

/// The streaming form: a non-finite α or sym P is named by its first sample, a record pushed
/// short is an error, and pushed in full it equals the batch call (no sym P kept: no quality).
#[test]
fn recorder_errors_and_equals_the_batch_form() {
    use gyrofree_omega::fused::{FusedRecorder, FusedWorkspace};
    use gyrofree_so3::{Sym3, hat_squared};
    let t: Vec<f64> = (0..400).map(|i| f64::from(i) * 1e-3).collect();
    let w: Vec<Vec3> = t
        .iter()
        .map(|&t| Vec3::new(20.0, 30.0 * t, -5.0 + 40.0 * t * t))
        .collect();
    let a: Vec<Vec3> = t.iter().map(|&t| Vec3::new(0.0, 30.0, 80.0 * t)).collect();
    let s: Vec<Sym3> = w.iter().map(|w| Sym3::from_mat(&hat_squared(w))).collect();
    let mut ws = FusedWorkspace::default();
    let run = |s: &[Sym3], a: &[Vec3], pushed: usize, ws: &mut FusedWorkspace| {
        let mut omega = Vec::new();
        let mut alpha = a.to_vec();
        let mut rec = FusedRecorder::new(&t, &FusedOptions::default(), ws)?;
        for (s, a) in s.iter().zip(a).take(pushed) {
            rec.push(s, a);
        }
        rec.solve(
            &mut alpha,
            &mut omega,
            None,
            &mut Vec::new(),
            None,
            |_, _, _| {},
        )?;
        Ok::<_, gyrofree_omega::OmegaError>(omega)
    };
    let mut bad = a.clone();
    bad[123].y = f64::INFINITY;
    bad[200].x = f64::NAN;
    let e = run(&s, &bad, 400, &mut ws).unwrap_err();
    assert!(e.to_string().contains("sample 124: alpha"), "{e}");
    let mut bad = s.clone();
    bad[17].xz = f64::NAN;
    let e = run(&bad, &a, 400, &mut ws).unwrap_err();
    assert!(e.to_string().contains("sample 18: sym P"), "{e}");
    let e = run(&s, &a, 399, &mut ws).unwrap_err();
    assert!(e.to_string().contains("lengths differ"), "{e}");
    let omega = run(&s, &a, 400, &mut ws).unwrap();
    let m: Vec<Mat3> = s.iter().map(Sym3::to_mat).collect();
    let batch = fused(&t, &m, &a, &FusedOptions::default()).unwrap();
    assert_eq!(omega, batch.omega);
    assert!((omega[399] - w[399]).norm() <= 1e-9 * w[399].norm());
}

/// Jittered sample times (not uniform: the trapezoid path of both passes) and a record long
/// enough for cells of several samples (20 000 samples with at most 2 000 cells): exact data
/// still give ω to within the trapezoid rule's error, with the right sign.
#[test]
fn jittered_times_and_long_cells() {
    let mut rng = SplitMix64::new(11);
    let mut m = ClosedFormMotion::random(&mut rng, 40.0, 120.0, 300.0, false);
    m.angles[1].c1 += 90.0;
    let n = 20_000;
    let t: Vec<f64> = (0..n)
        .map(|i| (i as f64 + 0.3 * (i as f64 * 1.7).sin()) / 20_000.0)
        .collect();
    let opts = FusedOptions {
        max_smooth_cells: 2_000,
        ..FusedOptions::default()
    };
    let (_, err) = fused_on(&m, &t, &opts);
    eprintln!("jittered times, cells of 10: peak error {err:e} of the peak |ω|");
    assert!(err <= 1e-5, "{err:e}");
}
