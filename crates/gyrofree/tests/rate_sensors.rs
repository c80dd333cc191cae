//! Arrays with angular-rate sensors on closed-form motions (nothing integrated to make the
//! truth; readings `n · f*(X)` and `n · ω` of the exact state, formed here).

use gyrofree::array::ArrayGeometry;
use gyrofree::{Error, Options, Pipeline};
use std::path::Path;

mod common;
use common::*;

fn array(json: &str) -> ArrayGeometry {
    gyrofree_io::array_from_str(json, Path::new("a.json")).unwrap()
}

/// A mouthguard: one triad (axes turned off the body frame) and a gyroscope with its own turned
/// axes; the reference point 5 cm from the triad.
const MOUTHGUARD: &str = r#"{
  "name": "mouthguard", "reference_point": [0.05, 0.0, 0.0],
  "sensors": [ { "name": "a", "position": [0.0, 0.0, 0.0],
    "axes": [[0.8, 0.6, 0.0], [-0.6, 0.8, 0.0], [0.0, 0.0, 1.0]] } ],
  "rate_sensors": [ { "name": "g",
    "axes": [[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]] } ]
}"#;

/// One triad + an exact unclipped gyroscope on an impact at 20 kHz (the record starts with the
/// blow): ω within 1e-9 of its peak (least squares of exact readings), α (five-point differences
/// of ω) and the specific force at the reference point 5 cm away (the rigid transfer) within 1e-4
/// of theirs. (Across a kink of α — `struck_at_rest` at 5 ms — differences of ω err by
/// O(Δt × the jump of α's rate): 4e-4 of the peak there.)
#[test]
fn one_triad_and_an_exact_gyroscope_give_the_motion() {
    let geo = array(MOUTHGUARD);
    let (readings, truth) = record_with_rates(&geo, 1201, struck);
    let mut p = Pipeline::new(&geo, Options::default()).unwrap();
    assert!(p.reconstructor().is_none());
    let out = p.run(readings).unwrap();
    let (ew, w, ea, a, ef, f) = errors(&out.kinematics, &truth, &geo.reference_point());
    println!(
        "one triad + gyroscope: ω {:.1e}, α {:.1e}, specific force {:.1e} of their peaks",
        ew / w,
        ea / a,
        ef / f
    );
    assert!(ew <= 1e-9 * w, "ω error {ew:e} of peak {w}");
    assert!(ea <= 1e-4 * a, "α error {ea:e} of peak {a}");
    assert!(ef <= 1e-4 * f, "specific-force error {ef:e} of peak {f}");
    assert!(
        out.diagnostics.warnings.is_empty(),
        "{:?}",
        out.diagnostics.warnings
    );
}

/// The peak of the field at body points for a one-triad array (no accelerometer field of its
/// own: P = hat(α) + hat(ω)² and q from the reconstruction) equals the closed-form truth's.
#[test]
fn a_one_triad_array_gives_the_field_anywhere() {
    let geo = array(MOUTHGUARD);
    let (readings, truth) = record_with_rates(&geo, 1201, struck);
    let points = [
        gyrofree::so3::Vec3::new(0.1, 0.0, 0.0),
        gyrofree::so3::Vec3::new(-0.05, 0.08, 0.03),
    ];
    let peaks = Pipeline::new(&geo, Options::default())
        .unwrap()
        .field_peaks(
            &readings,
            &gyrofree::array::field::Points::from_vecs(&points),
            false,
        )
        .unwrap();
    for (x, got) in points.iter().zip(&peaks.peak) {
        let want = peak(truth.iter().map(|s| s.specific_force(x, &GRAVITY).norm()));
        assert!((got - want).abs() <= 1e-6 * want, "{x:?}: {got} vs {want}");
    }
}

/// What a one-triad array needs from its rate sensors, said when it is missing: two gyroscope
/// axes leave ω undetermined; rate sensors cannot replace an accelerometer triad's third axis.
#[test]
fn arrays_that_determine_neither_are_refused_saying_what_is_missing() {
    let two_axes = MOUTHGUARD.replace(
        r#""axes": [[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]]"#,
        r#""axes": [[1, 0, 0], [0, 0.6, 0.8]]"#,
    );
    let e = Pipeline::new(&array(&two_axes), Options::default()).unwrap_err();
    assert!(matches!(e, Error::Unobservable { .. }), "{e}");
    let m = e.to_string();
    assert!(m.contains("only 2 of the three components of ω"), "{m}");
    let flat = MOUTHGUARD.replace(
        r#""axes": [[0.8, 0.6, 0.0], [-0.6, 0.8, 0.0], [0.0, 0.0, 1.0]]"#,
        r#""axes": [[0.8, 0.6, 0.0], [-0.6, 0.8, 0.0]]"#,
    );
    let m = Pipeline::new(&array(&flat), Options::default())
        .unwrap_err()
        .to_string();
    assert!(m.contains("span only 2 dimension"), "{m}");
}

/// Four triads 4 cm apart (axes turned) with a triaxial gyroscope clipping at 34.9 rad/s
/// (2000 °/s); `rate_unit` and the gyroscope's range in that unit.
fn clipping_array(rate_unit: &str, with_gyro: bool) -> ArrayGeometry {
    let range = if rate_unit == "deg/s" {
        2000.0
    } else {
        34.906_585_039_886_59
    };
    let gyro = format!(
        r#", "rate_unit": "{rate_unit}", "rate_sensors": [ {{ "name": "g",
        "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "range": {range} }} ]"#
    );
    let json = format!(
        r#"{{ "name": "tetra-gyro", "reference_point": [0.0, 0.0, 0.02],
  "sensors": [
    {{ "name": "s0", "position": [0.04, 0.0, 0.0], "axes": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1]] }},
    {{ "name": "s1", "position": [-0.02, 0.035, 0.0], "axes": [[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]] }},
    {{ "name": "s2", "position": [-0.02, -0.035, 0.0], "axes": [[0, 1, 0], [0.6, 0, 0.8], [0.8, 0, -0.6]] }},
    {{ "name": "s3", "position": [0.0, 0.0, 0.045], "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]] }} ]
  {} }}"#,
        if with_gyro { gyro.as_str() } else { "" }
    );
    array(&json)
}

/// An impact that reaches ≈ 63 rad/s, 60 ms at 20 kHz, with the issue's sensor errors.
fn clipping_scenario(seed: u64) -> gyrofree::sim::Scenario {
    let json = format!(
        r#"{{ "body": {{ "mass": 4.5, "inertia": [[0.016, 0, 0], [0, 0.024, 0], [0, 0, 0.022]] }},
  "duration": 0.06, "time_step": 1e-6, "sample_rate": 20000,
  "loads": [ {{ "kind": "torque", "frame": "body", "shape": "haversine", "start": 0.0147,
    "duration": 0.012, "peak": [60.0, -190.0, 120.0] }} ],
  "sensor_errors": {{ "noise_std": 0.5, "bias": 0.2, "rate_noise_std": 0.017, "rate_bias": 0.05,
    "seed": {seed} }} }}"#
    );
    gyrofree_io::scenario_from_str(&json, Path::new("s.json")).unwrap()
}

/// ω errors of a reconstruction against the truth: the peak over all samples and over those
/// where `keep` holds.
fn peak_errors(
    omega: &[gyrofree::so3::Vec3],
    truth: &[gyrofree::so3::Vec3],
    keep: impl Fn(usize) -> bool,
) -> (f64, f64) {
    let e: Vec<f64> = omega
        .iter()
        .zip(truth)
        .map(|(w, t)| (w - t).norm())
        .collect();
    let all = e.iter().copied().fold(0.0, f64::max);
    let kept = (0..e.len())
        .filter(|&i| keep(i))
        .map(|i| e[i])
        .fold(0.0, f64::max);
    (all, kept)
}

/// ω of a simulated record from its accelerometers alone (read by `accelerometers`, the same
/// array without its rate sensors), and ω as its gyroscope reads it (a triad on the body axes).
fn alone_and_gyroscope(
    rec: &gyrofree::sim::Record,
    accelerometers: &ArrayGeometry,
) -> (Vec<gyrofree::so3::Vec3>, Vec<gyrofree::so3::Vec3>) {
    let plain = gyrofree::record::Readings::new(
        rec.readings.t().to_vec(),
        rec.readings.values().to_vec(),
        accelerometers.len(),
    )
    .unwrap();
    let alone = Pipeline::new(accelerometers, Options::default())
        .unwrap()
        .run(plain)
        .unwrap()
        .kinematics
        .omega;
    let gyro = rec
        .readings
        .rates()
        .chunks_exact(3)
        .map(|g| gyrofree::so3::Vec3::new(g[0], g[1], g[2]))
        .collect();
    (alone, gyro)
}

/// Four triads + a gyroscope clipping at 34.9 rad/s on an impact that peaks at 61.9 rad/s (63 %
/// of the record with a channel clipped; accelerometer noise 0.5 m/s² and bias 0.2 per channel,
/// gyroscope noise 0.017 rad/s and bias 0.05 rad/s per axis), the data file written and read once
/// with the gyroscope in rad/s and once in deg/s: both read the same, ω is bridged through the
/// clipped interval by the array, the fused peak error is below the accelerometers' alone and
/// at most 0.6× the gyroscope's own where it is not saturated, on each of five records; the
/// warnings name the clipped channels and say the array bridged them.
#[test]
fn a_clipping_gyroscope_is_bridged_by_the_array() {
    let dir = tempfile::tempdir().unwrap();
    for seed in 1..=5 {
        let sc = clipping_scenario(seed);
        let geo = clipping_array("rad/s", true);
        let (tr, rec) = gyrofree::simulate_record(&sc, &geo).unwrap();
        let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
        let valid = |i: usize| !rec.rate_clipped[3 * i..3 * i + 3].iter().any(|&x| x);
        let clipped = (0..truth.t.len()).filter(|&i| !valid(i)).count();
        assert!(clipped * 100 >= 60 * truth.t.len(), "{clipped} clipped");
        let mut fused = Vec::new();
        for unit in ["rad/s", "deg/s"] {
            let g = clipping_array(unit, true);
            let p = dir
                .path()
                .join(format!("d{seed}-{}.csv", unit.replace('/', "")));
            gyrofree_io::write_data(&p, &g, &rec.readings, &rec.clipped, &rec.rate_clipped)
                .unwrap();
            let readings = gyrofree_io::read_data(&p, &g).unwrap();
            let out = Pipeline::new(&g, Options::default())
                .unwrap()
                .run(readings)
                .unwrap();
            fused.push(out);
        }
        let scale = fused[0]
            .kinematics
            .omega
            .iter()
            .map(|w| w.norm())
            .fold(0.0, f64::max);
        for (a, b) in fused[0]
            .kinematics
            .omega
            .iter()
            .zip(&fused[1].kinematics.omega)
        {
            assert!((a - b).norm() <= 1e-9 * scale, "rad/s and deg/s differ");
        }
        let (a, gyro_own) = alone_and_gyroscope(&rec, &clipping_array("rad/s", false));
        let (f_all, f_valid) = peak_errors(&fused[0].kinematics.omega, &truth.omega, valid);
        let (a_all, _) = peak_errors(&a, &truth.omega, |_| true);
        let (_, g_valid) = peak_errors(&gyro_own, &truth.omega, valid);
        println!(
            "seed {seed}: peak ω error fused {f_all:.4} rad/s, accelerometers alone {a_all:.4} ({:.2}×), gyroscope where unsaturated {g_valid:.4} (fused there {f_valid:.4}, {:.2}×)",
            f_all / a_all,
            f_valid / g_valid
        );
        assert!(
            f_all < a_all,
            "seed {seed}: fused {f_all} vs accelerometers {a_all}"
        );
        assert!(
            f_valid <= 0.6 * g_valid,
            "seed {seed}: {f_valid} vs gyroscope {g_valid}"
        );
        let w = &fused[1].diagnostics.warnings;
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].contains("g_y saturates") && w[1].contains("g_z saturates"),
            "{w:?}"
        );
        assert!(
            w.iter().all(|m| m.contains("from the accelerometer array")),
            "{w:?}"
        );
    }
}

/// The 3-2-2-2 package (a partial array: α and three products of ω observed) with the same
/// clipping gyroscope: the fused method uses the rate rows there too — on each of three records
/// the peak ω error is below the package's alone and at most 0.6× the gyroscope's own where it
/// is valid.
#[test]
fn a_partial_array_with_a_clipping_gyroscope() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/arrays/nine-accelerometer-3222.json");
    let package = gyrofree_io::array_from_str(&std::fs::read_to_string(&p).unwrap(), &p).unwrap();
    let gyro = clipping_array("rad/s", true).rate_channels().to_vec();
    let geo = package.clone().with_rate_channels(gyro, 1.0).unwrap();
    for seed in 1..=3 {
        let (tr, rec) = gyrofree::simulate_record(&clipping_scenario(seed), &geo).unwrap();
        let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
        let valid = |i: usize| !rec.rate_clipped[3 * i..3 * i + 3].iter().any(|&x| x);
        let fused = Pipeline::new(&geo, Options::default())
            .unwrap()
            .run(rec.readings.clone())
            .unwrap();
        let (alone, gyro_own) = alone_and_gyroscope(&rec, &package);
        let (f_all, f_valid) = peak_errors(&fused.kinematics.omega, &truth.omega, valid);
        let (a_all, _) = peak_errors(&alone, &truth.omega, |_| true);
        let (_, g_valid) = peak_errors(&gyro_own, &truth.omega, valid);
        println!(
            "3-2-2-2 seed {seed}: peak ω error fused {f_all:.4}, package alone {a_all:.4} ({:.2}×), gyroscope where valid {g_valid:.4} (fused {f_valid:.4}, {:.2}×)",
            f_all / a_all,
            f_valid / g_valid
        );
        assert!(f_all < a_all && f_valid <= 0.6 * g_valid, "seed {seed}");
        assert!(
            !fused
                .diagnostics
                .warnings
                .iter()
                .any(|w| w.contains("not used")),
            "{:?}",
            fused.diagnostics.warnings
        );
    }
}

/// The Cramér–Rao bound of ω per sample for the joint model of THEORY §8c, linearised at the true
/// trajectory `omega` (rad/s, sampling step `h`), for the accelerometers of `geo` with white
/// noise `sigma` per channel and, when `gyro` is given, its rate channels (noise `sigma_g`,
/// valid where |n·ω| is below the range): unknowns ω at every sample, the α bias b, the sym-P
/// offset S₀ and one bias per rate channel (with its prior, `bias_sd`). Measurements per sample: `[α; sym P]` with the 9×9
/// covariance the array's least squares gives (α as the forward difference of ω), and the valid
/// rate rows. The Fisher matrix is block-tridiagonal in ω plus the constants: its inverse's
/// diagonal blocks come from a block-tridiagonal Schur recursion and the constants' Schur
/// complement. Returns √tr Cov(ω_k) per sample. Independent of the estimator under test.
fn omega_bound(
    geo: &ArrayGeometry,
    omega: &[gyrofree::so3::Vec3],
    h: f64,
    sigma: f64,
    gyro: Option<(&[gyrofree::array::RateChannel], f64)>,
) -> Vec<f64> {
    use nalgebra::{DMatrix, Matrix3, SMatrix};
    type M9 = SMatrix<f64, 9, 9>;
    // The array's covariance of θ = (P row-major, q), then of z = [vee(skew P); sym P].
    let mut a = DMatrix::<f64>::zeros(geo.len(), 12);
    for (r, c) in geo.channels().iter().enumerate() {
        for i in 0..3 {
            for j in 0..3 {
                a[(r, 3 * i + j)] = c.direction[i] * c.position[j];
            }
            a[(r, 9 + i)] = c.direction[i];
        }
    }
    let cov_theta = (a.transpose() * &a).try_inverse().unwrap() * (sigma * sigma);
    let mut m = DMatrix::<f64>::zeros(9, 12);
    let p = |i: usize, j: usize| 3 * i + j;
    for (row, (i, j)) in [(2, 1), (0, 2), (1, 0)].iter().enumerate() {
        m[(row, p(*i, *j))] = 0.5;
        m[(row, p(*j, *i))] = -0.5;
    }
    for (row, (i, j)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
        .iter()
        .enumerate()
    {
        m[(3 + row, p(*i, *j))] += 0.5;
        m[(3 + row, p(*j, *i))] += 0.5;
    }
    let c9 = &m * cov_theta * m.transpose();
    let w = M9::from_fn(|i, j| c9[(i, j)]).try_inverse().unwrap();
    let n = omega.len();
    let rates = gyro.map_or(0, |(g, _)| g.len());
    let nc = 9 + rates;
    // ∂ sym P / ∂ω (components xx, yy, zz, xy, xz, yz).
    let d = |v: &gyrofree::so3::Vec3| {
        let (x, y, z) = (v.x, v.y, v.z);
        SMatrix::<f64, 6, 3>::from_row_slice(&[
            0.0,
            -2.0 * y,
            -2.0 * z,
            -2.0 * x,
            0.0,
            -2.0 * z,
            -2.0 * x,
            -2.0 * y,
            0.0,
            y,
            x,
            0.0,
            z,
            0.0,
            x,
            0.0,
            z,
            y,
        ])
    };
    // Blocks of the Fisher matrix: diag[k], upper[k] (k, k+1), cross[k] (ω_k × constants), e.
    let mut diag = vec![Matrix3::<f64>::zeros(); n];
    let mut upper = vec![Matrix3::<f64>::zeros(); n];
    let mut cross = vec![DMatrix::<f64>::zeros(3, nc); n];
    let mut e = DMatrix::<f64>::zeros(nc, nc);
    for k in 0..n {
        // z_k's Jacobian over (ω_k, ω_{k+1}, b, S₀): 9 × 15 (the α row only with a successor).
        let mut j = DMatrix::<f64>::zeros(9, 15);
        let dk = d(&omega[k]);
        let has_next = k + 1 < n;
        for i in 0..3 {
            if has_next {
                j[(i, i)] = -1.0 / h;
                j[(i, 3 + i)] = 1.0 / h;
            }
            j[(i, 6 + i)] = 1.0;
        }
        for r in 0..6 {
            for c in 0..3 {
                j[(3 + r, c)] = dk[(r, c)];
            }
            j[(3 + r, 9 + r)] = 1.0;
        }
        let mut wk = DMatrix::<f64>::from_fn(9, 9, |r, c| w[(r, c)]);
        if !has_next {
            // No α row: its rows carry nothing (the sym-P block alone, conditioned on nothing).
            let ss = c9.view((3, 3), (6, 6)).into_owned().try_inverse().unwrap();
            wk.fill(0.0);
            wk.view_mut((3, 3), (6, 6)).copy_from(&ss);
        }
        let f = j.transpose() * wk * &j;
        for r in 0..3 {
            for c in 0..3 {
                diag[k][(r, c)] += f[(r, c)];
                if has_next {
                    diag[k + 1][(r, c)] += f[(3 + r, 3 + c)];
                    upper[k][(r, c)] += f[(r, 3 + c)];
                }
            }
            for c in 0..9 {
                cross[k][(r, c)] += f[(r, 6 + c)];
                if has_next {
                    cross[k + 1][(r, c)] += f[(3 + r, 6 + c)];
                }
            }
        }
        for r in 0..9 {
            for c in 0..9 {
                e[(r, c)] += f[(6 + r, 6 + c)];
            }
        }
        if let Some((g, sg)) = gyro {
            for (i, ch) in g.iter().enumerate() {
                if ch
                    .range
                    .is_some_and(|lim| ch.direction.dot(&omega[k]).abs() >= lim)
                {
                    continue;
                }
                let wg = 1.0 / (sg * sg);
                let nv = ch.direction;
                diag[k] += nv * nv.transpose() * wg;
                for r in 0..3 {
                    cross[k][(r, 9 + i)] += nv[r] * wg;
                }
                e[(9 + i, 9 + i)] += wg;
            }
        }
    }
    // Each rate bias's prior (the array file's `bias_sd`, THEORY §8c).
    if let Some((g, _)) = gyro {
        for (i, ch) in g.iter().enumerate() {
            e[(9 + i, 9 + i)] += 1.0 / (ch.bias_sd * ch.bias_sd);
        }
    }
    // Block-tridiagonal elimination: Σ_k, then A⁻¹B and the diagonal blocks of A⁻¹.
    let mut sig = vec![Matrix3::<f64>::zeros(); n];
    let mut sig_inv = vec![Matrix3::<f64>::zeros(); n];
    for k in 0..n {
        sig[k] = diag[k];
        if k > 0 {
            sig[k] -= upper[k - 1].transpose() * sig_inv[k - 1] * upper[k - 1];
        }
        sig_inv[k] = sig[k].try_inverse().unwrap();
    }
    // y = forward-eliminated B, x = A⁻¹B (in dynamic matrices: 3 × constants).
    let dm = |m: &Matrix3<f64>| DMatrix::<f64>::from_fn(3, 3, |r, c| m[(r, c)]);
    let mut y: Vec<DMatrix<f64>> = Vec::with_capacity(n);
    for k in 0..n {
        let mut yk = cross[k].clone();
        if k > 0 {
            yk -= dm(&(upper[k - 1].transpose() * sig_inv[k - 1])) * &y[k - 1];
        }
        y.push(yk);
    }
    let mut x = vec![DMatrix::<f64>::zeros(3, nc); n];
    for k in (0..n).rev() {
        let mut rhs = y[k].clone();
        if k + 1 < n {
            rhs -= dm(&upper[k]) * &x[k + 1];
        }
        x[k] = dm(&sig_inv[k]) * rhs;
    }
    let mut g = vec![Matrix3::<f64>::zeros(); n];
    g[n - 1] = sig_inv[n - 1];
    for k in (0..n - 1).rev() {
        let l = sig_inv[k] * upper[k];
        g[k] = sig_inv[k] + l * g[k + 1] * l.transpose();
    }
    let mut btab = DMatrix::<f64>::zeros(nc, nc);
    for k in 0..n {
        btab += cross[k].transpose() * &x[k];
    }
    let schur_inv = (e - btab).try_inverse().unwrap();
    (0..n)
        .map(|k| {
            (dm(&g[k]) + &x[k] * &schur_inv * x[k].transpose())
                .trace()
                .sqrt()
        })
        .collect()
}

/// Over 30 records of the clipping-gyroscope impact, the per-sample RMS ω error of the fused
/// method stays within 1.3× the Cramér–Rao bound of the joint model (`omega_bound`) at every
/// sample, with the gyroscope and — the special case without rate rows — without; the gyroscope
/// lowers the bound at its worst sample. (Measured, with the bias prior `bias_sd` = 0.05 rad/s
/// in the bound and the estimate: bound 0.0153 rad/s with the gyroscope, 0.0351 without; RMS
/// over bound 1.02 at the worst sample, 1.06 on average, 1.17 at most; alone 0.91, 1.01, 1.17.)
#[test]
fn rms_error_against_the_information_limit() {
    let geo = clipping_array("rad/s", true);
    let acc_only = clipping_array("rad/s", false);
    let (tr, _) = gyrofree::simulate_record(&clipping_scenario(1), &geo).unwrap();
    let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
    let h = truth.t[1] - truth.t[0];
    let joint = omega_bound(
        &acc_only,
        &truth.omega,
        h,
        0.5,
        Some((geo.rate_channels(), 0.017)),
    );
    let alone = omega_bound(&acc_only, &truth.omega, h, 0.5, None);
    let records = 30;
    let n = truth.t.len();
    let (mut se_joint, mut se_alone) = (vec![0.0; n], vec![0.0; n]);
    for seed in 1..=records {
        let (_, rec) = gyrofree::simulate_record(&clipping_scenario(seed), &geo).unwrap();
        let f = Pipeline::new(&geo, Options::default())
            .unwrap()
            .run(rec.readings.clone())
            .unwrap();
        let (a, _) = alone_and_gyroscope(&rec, &acc_only);
        for k in 0..n {
            se_joint[k] += (f.kinematics.omega[k] - truth.omega[k]).norm_squared();
            se_alone[k] += (a[k] - truth.omega[k]).norm_squared();
        }
    }
    let ratio = |se: &[f64], bound: &[f64]| {
        let r: Vec<f64> = se
            .iter()
            .zip(bound)
            .map(|(s, b)| (s / records as f64).sqrt() / b)
            .collect();
        let worst_bound = bound.iter().copied().fold(0.0, f64::max);
        let worst = (0..n)
            .max_by(|&i, &j| bound[i].total_cmp(&bound[j]))
            .unwrap();
        (
            r.iter().copied().fold(0.0, f64::max),
            r.iter().sum::<f64>() / n as f64,
            worst_bound,
            r[worst],
        )
    };
    let (jmax, jmean, jb, jw) = ratio(&se_joint, &joint);
    let (amax, amean, ab, aw) = ratio(&se_alone, &alone);
    println!(
        "bound at the worst sample: with the gyroscope {jb:.4} rad/s, accelerometers alone {ab:.4}; RMS error over the bound: with {jw:.2} there (mean over samples {jmean:.2}, largest {jmax:.2}), alone {aw:.2} (mean {amean:.2}, largest {amax:.2})"
    );
    assert!(jmax <= 1.3, "with the gyroscope: {jmax}");
    assert!(amax <= 1.3, "accelerometers alone: {amax}");
    assert!(jb < 0.5 * ab, "{jb} vs {ab}");
}

/// Rate sensors that disagree with the array draw the warning that names the usual causes: the
/// gyroscope's data written in deg/s but declared rad/s, or two of its axes swapped in the array
/// file; the correct file draws none.
#[test]
fn rate_sensors_that_disagree_with_the_array_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let sc = clipping_scenario(2);
    let truth_geo = clipping_array("deg/s", true);
    let (_, rec) = gyrofree::simulate_record(&sc, &truth_geo).unwrap();
    let data = dir.path().join("d.csv");
    gyrofree_io::write_data(
        &data,
        &truth_geo,
        &rec.readings,
        &rec.clipped,
        &rec.rate_clipped,
    )
    .unwrap();
    let json_deg = serde_json::to_string(&truth_geo.to_spec()).unwrap();
    let wrong_unit = json_deg.replace(r#""rate_unit":"deg/s""#, r#""rate_unit":"rad/s""#);
    assert_ne!(wrong_unit, json_deg);
    let swapped = json_deg.replace(
        r#""axes":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]],"columns":["g_x""#,
        r#""axes":[[0.0,1.0,0.0],[1.0,0.0,0.0],[0.0,0.0,1.0]],"columns":["g_x""#,
    );
    assert_ne!(swapped, json_deg);
    for (name, json, warns) in [
        ("correct", &json_deg, false),
        ("rad/s", &wrong_unit, true),
        ("swapped", &swapped, true),
    ] {
        let geo = array(json);
        let readings = gyrofree_io::read_data(&data, &geo).unwrap();
        let out = Pipeline::new(&geo, Options::default())
            .unwrap()
            .run(readings)
            .unwrap();
        let w: Vec<&String> = out
            .diagnostics
            .warnings
            .iter()
            .filter(|m| m.contains("disagrees with the accelerometer array"))
            .collect();
        assert_eq!(
            !w.is_empty(),
            warns,
            "{name}: {:?}",
            out.diagnostics.warnings
        );
        if warns {
            assert!(
                w[0].contains("wrong rate axes or a wrong rate_unit"),
                "{w:?}"
            );
        }
    }
}
