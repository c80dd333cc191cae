//! The 3-2-2-2 nine-accelerometer package (`fixtures/arrays/nine-accelerometer-3222.json`,
//! reference point away from the origin triad) on closed-form motions: nothing is integrated to
//! make the truth, and the readings are `n · f*(X)` of the exact state, formed here.

use gyrofree::array::ArrayGeometry;
use gyrofree::record::Readings;
use gyrofree::so3::{Mat3, Vec3};
use gyrofree::{Error, Method, Options, Pipeline};
use gyrofree_truth::{ClosedFormMotion, MotionState, Scalar, SplitMix64};
use std::path::Path;

const RATE: f64 = 20_000.0;
const GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.80665);

fn package() -> ArrayGeometry {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/arrays/nine-accelerometer-3222.json");
    gyrofree_io::array_from_str(&std::fs::read_to_string(&p).unwrap(), &p).unwrap()
}

/// A head at rest struck at t = 5 ms: each angle `A (sin ω(t−t₀) − ω(t−t₀))` after t₀ has zero
/// rate at the start; three different axes so every product ω_iω_j is large somewhere.
fn struck_at_rest(t: f64) -> MotionState {
    let start = |amp: f64, w: f64| Scalar {
        c0: 0.0,
        c1: -amp * w,
        c2: 0.0,
        amp,
        freq: w,
        phase: 0.0,
    };
    let m = ClosedFormMotion {
        q0: Mat3::identity(),
        axes: [
            Vec3::new(0.0, 1.0, 0.2).normalize(),
            Vec3::new(0.3, 0.1, 1.0).normalize(),
            Vec3::new(1.0, -0.2, 0.1).normalize(),
        ],
        angles: [start(0.35, 40.0), start(-0.2, 55.0), start(0.12, 70.0)],
        translation: [
            Scalar {
                c2: 150.0,
                ..Scalar::default()
            },
            Scalar {
                amp: -0.02,
                freq: 60.0,
                ..Scalar::default()
            },
            Scalar::default(),
        ],
    };
    let t0 = 0.005;
    if t < t0 {
        // At rest before the blow: the state at the start of the motion, with zero rates.
        let s = m.state(0.0);
        return MotionState {
            q_dot: Mat3::zeros(),
            q_ddot: Mat3::zeros(),
            omega: Vec3::zeros(),
            alpha: Vec3::zeros(),
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
            p: Mat3::zeros(),
            q_acc: Vec3::zeros(),
            ..s
        };
    }
    m.state(t - t0)
}

/// Readings `n · f*(X)` of every channel, the truth per sample.
fn record(
    geo: &ArrayGeometry,
    samples: usize,
    state: impl Fn(f64) -> MotionState,
) -> (Readings, Vec<MotionState>) {
    let t: Vec<f64> = (0..samples).map(|i| i as f64 / RATE).collect();
    let truth: Vec<MotionState> = t.iter().map(|&t| state(t)).collect();
    let values = truth
        .iter()
        .flat_map(|s| {
            geo.channels()
                .iter()
                .map(|c| c.direction.dot(&s.specific_force(&c.position, &GRAVITY)))
        })
        .collect();
    (Readings::new(t, values, geo.len()).unwrap(), truth)
}

fn peak(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, f64::max)
}

/// (peak ω error, peak |ω|, peak α error, peak |α|, peak f* error, peak |f*|).
fn errors(
    kin: &gyrofree::Kinematics,
    truth: &[MotionState],
    x: &Vec3,
) -> (f64, f64, f64, f64, f64, f64) {
    let f = |s: &MotionState| s.specific_force(x, &GRAVITY);
    (
        peak(
            kin.omega
                .iter()
                .zip(truth)
                .map(|(w, s)| (w - s.omega).norm()),
        ),
        peak(truth.iter().map(|s| s.omega.norm())),
        peak(
            kin.alpha
                .iter()
                .zip(truth)
                .map(|(a, s)| (a - s.alpha).norm()),
        ),
        peak(truth.iter().map(|s| s.alpha.norm())),
        peak(kin.acc.iter().zip(truth).map(|(a, s)| (a - f(s)).norm())),
        peak(truth.iter().map(|s| f(s).norm())),
    )
}

#[test]
fn head_struck_at_rest_exact() {
    let geo = package();
    assert!(geo.reference_point().norm() > 0.01);
    let (readings, truth) = record(&geo, 2001, struck_at_rest);
    let mut p = Pipeline::new(&geo, Options::default()).unwrap();
    let kin = p.run(readings).unwrap();
    let (ew, pw, ea, pa, ef, pf) = errors(&kin.kinematics, &truth, &geo.reference_point());
    eprintln!("ω {ew:.3e}/{pw:.1}, α {ea:.3e}/{pa:.1}, f {ef:.3e}/{pf:.1}");
    assert!(pw > 10.0 && pa > 500.0, "{pw} {pa}");
    assert!(ew <= 1e-6 * pw, "ω error {ew:e} of peak {pw}");
    assert!(ea <= 1e-9 * pa, "α error {ea:e} of peak {pa}");
    assert!(ef <= 1e-6 * pf, "specific force error {ef:e} of peak {pf}");
    assert!(kin.sign_margin.unwrap() > 10.0, "{:?}", kin.sign_margin);
}

#[test]
fn tumble_already_spinning_exact() {
    // ω(0) of about 100 rad/s, unknown to the method.
    let geo = package();
    let mut rng = SplitMix64::new(7);
    let m = ClosedFormMotion::random(&mut rng, 100.0, 60.0, 50.0, false);
    let (readings, truth) = record(&geo, 2001, |t| m.state(t));
    let w0 = truth[0].omega.norm();
    assert!(w0 > 50.0, "{w0}");
    let kin = Pipeline::new(&geo, Options::default())
        .unwrap()
        .run(readings)
        .unwrap();
    let (ew, pw, ..) = errors(&kin.kinematics, &truth, &geo.reference_point());
    eprintln!("ω(0) {w0:.1}: ω {ew:.3e}/{pw:.1}");
    assert!(ew <= 1e-6 * pw, "ω error {ew:e} of peak {pw}");
}

#[test]
fn sqrt_is_refused_integrate_runs() {
    let geo = package();
    let (readings, truth) = record(&geo, 2001, struck_at_rest);
    let opts = |method| Options {
        method,
        ..Options::default()
    };
    let err = Pipeline::new(&geo, opts(Method::Sqrt))
        .unwrap()
        .run(readings.clone())
        .unwrap_err();
    assert!(matches!(err, Error::PartialArray { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("fused") && text.contains("integrate"),
        "{text}"
    );
    // integrate from rest: ω from ∫α exactly (the record starts at rest).
    let kin = Pipeline::new(&geo, opts(Method::Integrate))
        .unwrap()
        .run(readings)
        .unwrap();
    let (ew, pw, ..) = errors(&kin.kinematics, &truth, &geo.reference_point());
    assert!(ew <= 1e-6 * pw, "{ew:e} {pw}");
}

#[test]
fn noisy_package_beats_padgaonkar_trapezoid_given_true_omega0() {
    // Noise 0.5 m/s² per sample and a bias of ±0.2 m/s² per channel on a 200 ms record; the
    // classic processing integrates the package's α with the trapezoid rule from the true ω(0).
    // Measured: fused 0.04–0.09 rad/s, trapezoid 1.1–2.2 rad/s over 12 seeds. (On 100 ms the
    // fused error, 0.07–0.39, is at the Cramér–Rao bound of ω(0) for this motion, ≈ 0.18 rad/s,
    // with the bias and the offsets fitted: the package sees ω only through ω_iω_j, i ≠ j.)
    let geo = package();
    let reconstructor = gyrofree::array::Reconstructor::new(&geo).unwrap();
    for seed in 1..=12u64 {
        let (mut readings, truth) = record(&geo, 4001, struck_at_rest);
        let mut rng = SplitMix64::new(seed);
        let k = geo.len();
        let bias: Vec<f64> = (0..k)
            .map(|_| {
                if rng.uniform(0.0, 1.0) < 0.5 {
                    -0.2
                } else {
                    0.2
                }
            })
            .collect();
        for (i, v) in readings.values_mut().iter_mut().enumerate() {
            *v += bias[i % k] + rng.gaussian(0.5);
        }
        let mut fields = vec![Default::default(); readings.len()];
        reconstructor
            .reconstruct_into(readings.values(), &mut fields)
            .unwrap();
        let mut w = truth[0].omega;
        let mut trap_err: f64 = 0.0;
        for i in 1..fields.len() {
            let h = readings.t()[i] - readings.t()[i - 1];
            w += (fields[i - 1].alpha() + fields[i].alpha()) * (0.5 * h);
            trap_err = trap_err.max((w - truth[i].omega).norm());
        }
        let kin = Pipeline::new(&geo, Options::default())
            .unwrap()
            .run(readings)
            .unwrap();
        let (ew, pw, ..) = errors(&kin.kinematics, &truth, &geo.reference_point());
        eprintln!("seed {seed}: fused {ew:.4} trapezoid {trap_err:.4} (peak {pw:.1})");
        assert!(ew <= 0.5 * trap_err, "seed {seed}: {ew} vs {trap_err}");
    }
}

/// A steady spin at `rate` rad/s about the body axis `axis`, the body origin fixed, with
/// gravity; `r0` (the orientation at the start) takes `axis` to the spin axis in space.
fn steady_spin(axis: Vec3, rate: f64, r0: Mat3) -> impl Fn(f64) -> MotionState {
    // Q(t) = R₀ exp(hat(axis) rate t).
    let m = ClosedFormMotion {
        q0: r0,
        axes: [axis, Vec3::x(), Vec3::y()],
        angles: [
            Scalar {
                c1: rate,
                ..Scalar::default()
            },
            Scalar::default(),
            Scalar::default(),
        ],
        translation: [Scalar::default(); 3],
    };
    move |t| m.state(t)
}

fn tetra() -> ArrayGeometry {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/arrays/mouthguard-tetra.json");
    gyrofree_io::array_from_str(&std::fs::read_to_string(&p).unwrap(), &p).unwrap()
}

#[test]
fn steady_spin_sign_from_gravity() {
    let geo = tetra();
    let axis = Vec3::new(0.0, 1.0, 0.0);
    for rate in [30.0, -30.0] {
        // About a horizontal body axis: gravity turns in the body frame.
        let horizontal = Mat3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        assert_eq!(horizontal * axis, Vec3::x());
        let (readings, truth) = record(&geo, 2001, steady_spin(axis, rate, horizontal));
        let kin = Pipeline::new(&geo, Options::default())
            .unwrap()
            .run(readings)
            .unwrap();
        let (ew, pw, ..) = errors(&kin.kinematics, &truth, &geo.reference_point());
        eprintln!("rate {rate}: ω error {ew:.3e} margin {:?}", kin.sign_margin);
        assert!(ew <= 1e-6 * pw, "rate {rate}: {ew:e}");
        assert!(kin.sign_margin.unwrap() >= 1.5, "{:?}", kin.sign_margin);
    }
}
