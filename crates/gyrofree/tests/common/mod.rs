//! Closed-form motions and their exact readings, shared by the tests of this crate: nothing is
//! integrated to make the truth.
#![allow(dead_code)]

use gyrofree::array::ArrayGeometry;
use gyrofree::record::Readings;
use gyrofree::so3::{Mat3, Vec3};
use gyrofree_truth::{ClosedFormMotion, MotionState, Scalar};

pub const RATE: f64 = 20_000.0;
pub const GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.80665);

/// A head at rest struck at t = 5 ms: each angle `A (sin ω(t−t₀) − ω(t−t₀))` after t₀ has zero
/// rate at the start; three different axes so every product ω_iω_j is large somewhere.
pub fn struck(t: f64) -> MotionState {
    struck_motion().state(t)
}

/// The blow of [`struck_at_rest`] as a closed-form motion from its first instant (zero rate
/// there, smooth after).
pub fn struck_motion() -> ClosedFormMotion {
    let start = |amp: f64, w: f64| Scalar {
        c0: 0.0,
        c1: -amp * w,
        c2: 0.0,
        amp,
        freq: w,
        phase: 0.0,
    };
    ClosedFormMotion {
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
    }
}

/// A head at rest struck at t = 5 ms (the blow of [`struck_motion`]; α is continuous there, its
/// rate of change is not).
pub fn struck_at_rest(t: f64) -> MotionState {
    let m = struck_motion();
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
pub fn record(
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

pub fn peak(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, f64::max)
}

/// (peak ω error, peak |ω|, peak α error, peak |α|, peak f* error, peak |f*|).
pub fn errors(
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

/// The readings of [`record`] with the array's rate channels reading `n · ω` (rad/s) exactly.
pub fn record_with_rates(
    geo: &ArrayGeometry,
    samples: usize,
    state: impl Fn(f64) -> MotionState,
) -> (Readings, Vec<MotionState>) {
    let (r, truth) = record(geo, samples, state);
    let rates = truth
        .iter()
        .flat_map(|s| {
            geo.rate_channels()
                .iter()
                .map(|c| c.direction.dot(&s.omega))
        })
        .collect();
    let k = geo.rate_channels().len();
    (r.with_rates(rates, k).unwrap(), truth)
}

/// A fixture file of the workspace (`fixtures/PATH`) as text.
pub fn fixture(path: &str) -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures")
            .join(path),
    )
    .unwrap()
}

/// The fixture array `fixtures/arrays/NAME.json`.
pub fn spec(name: &str) -> gyrofree::array::ArraySpec {
    serde_json::from_str(&fixture(&format!("arrays/{name}.json"))).unwrap()
}

/// The rotation by `deg` degrees about `axis` (Rodrigues).
pub fn rotation_about(axis: Vec3, deg: f64) -> Mat3 {
    let a = axis.normalize() * deg.to_radians();
    let (s, c) = (a.norm().sin(), a.norm().cos());
    let k = gyrofree::so3::hat(&a.normalize());
    Mat3::identity() + k * s + k * k * (1.0 - c)
}
