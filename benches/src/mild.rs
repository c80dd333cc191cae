//! Mild impacts read by an array and a gyroscope (issue "A gyroscope that is right is never
//! overruled"): the simulator's motions of a head struck lightly — a blow and the neck's
//! rebound, peak |ω| from 1.5 to 30 rad/s, 6–60 g —, 100 ms at 10 kHz starting with 10 ms at
//! rest (the neck holds the head up against gravity), read by the built-in mouthguard array (`fixtures/arrays/mouthguard-tetra.json`, noise
//! 0.5 m/s², bias ±0.2 m/s² per channel) and a triaxial gyroscope on the body axes (noise
//! 0.017 rad/s, a 34.9 rad/s range, bias ±`rate_bias` per axis). Without the rest (`rest`
//! false; `mild_bench` with `MILD_NO_REST` set) the blow comes at the first sample (no rest to
//! measure the bias on).

use gyrofree::Kinematics;
use gyrofree::array::ArrayGeometry;
use gyrofree::record::Readings;
use gyrofree_so3::Vec3;
use gyrofree_truth::SplitMix64;
use std::path::Path;

/// Gyroscope noise, rad/s.
pub const RATE_NOISE: f64 = 0.017;

/// Gyroscope range, rad/s (2000 °/s).
pub const RATE_RANGE: f64 = 34.906_585_039_886_59;

/// One mild impact: the array, the readings and the truth at the reference point.
pub struct Mild {
    /// The array (mouthguard + gyroscope).
    pub array: ArrayGeometry,
    /// The readings (accelerometers, then the gyroscope's three channels).
    pub readings: Readings,
    /// The truth.
    pub truth: Kinematics,
    /// The gyroscope's readings as ω (its axes are the body's).
    pub gyro: Vec<Vec3>,
    /// The peak |ω| of the truth, rad/s.
    pub peak_omega: f64,
}

/// The mouthguard array with a gyroscope (`bias_sd` written when given, rad/s).
#[must_use]
pub fn array(bias_sd: Option<f64>) -> ArrayGeometry {
    let text = gyrofree_io::builtin::ARRAY_JSON;
    let mut v: serde_json::Value = serde_json::from_str(text).expect("the built-in array");
    let mut gyro = serde_json::json!({
        "name": "g", "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "range": RATE_RANGE
    });
    if let Some(sd) = bias_sd {
        gyro["bias_sd"] = serde_json::json!(sd);
    }
    v["rate_unit"] = serde_json::json!("rad/s");
    v["rate_sensors"] = serde_json::json!([gyro]);
    gyrofree_io::array_from_str(&v.to_string(), Path::new("mouthguard-gyro.json"))
        .expect("the mouthguard array with a gyroscope")
}

/// The mild impact of `seed` aiming at a peak |ω| of `target` rad/s; gyroscope bias ±`rate_bias`;
/// with `rest`, 10–20 ms at rest before the blow.
///
/// # Panics
/// On a simulator error (the scenario is built here and valid).
#[must_use]
pub fn build(seed: u64, target: f64, rate_bias: f64, rest: bool, geo: &ArrayGeometry) -> Mild {
    let mut rng = SplitMix64::new(0x6d69_6c64 ^ seed);
    let dir = |rng: &mut SplitMix64| {
        let v = Vec3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        v / v.norm().max(1e-9)
    };
    let inertia = 0.02;
    let blow = rng.uniform(0.006, 0.016);
    let start = rng.uniform(0.010, 0.020) * f64::from(u8::from(rest));
    // A haversine torque of peak T over d changes ω by ≈ T d / (2 I).
    let torque = dir(&mut rng) * (2.0 * inertia * target / blow);
    let rebound_delay = rng.uniform(0.015, 0.035);
    let rebound = rng.uniform(0.02, 0.04);
    let back = -torque * (rng.uniform(0.5, 0.9) * blow / rebound);
    let force = dir(&mut rng) * (4.5 * 9.80665 * rng.uniform(5.0, 50.0));
    let cg = geo.reference_point();
    let json = serde_json::json!({
        "body": { "mass": 4.5, "inertia": [[0.016, 0, 0], [0, 0.024, 0], [0, 0, 0.022]],
                  "center_of_mass": [cg.x, cg.y, cg.z] },
        "duration": 0.1, "time_step": 1e-5, "sample_rate": 10000,
        "loads": [
            { "kind": "torque", "frame": "body", "shape": "haversine", "start": start,
              "duration": blow, "peak": [torque.x, torque.y, torque.z] },
            { "kind": "torque", "frame": "body", "shape": "haversine",
              "start": start + rebound_delay, "duration": rebound,
              "peak": [back.x, back.y, back.z] },
            { "kind": "force", "frame": "body", "shape": "half_sine", "start": start,
              "duration": blow, "peak": [force.x, force.y, force.z] },
            { "kind": "force", "frame": "space", "shape": "rectangle", "start": 0.0,
              "duration": 0.1, "peak": [0.0, 0.0, 4.5 * 9.80665] }
        ],
        "sensor_errors": { "noise_std": 0.5, "bias": 0.2, "rate_noise_std": RATE_NOISE,
                           "rate_bias": rate_bias, "seed": seed }
    });
    let sc = gyrofree_io::scenario_from_str(&json.to_string(), Path::new("mild.json"))
        .expect("a valid scenario");
    let (tr, rec) = gyrofree::simulate_record(&sc, geo).expect("simulated");
    let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
    let gyro = rec
        .readings
        .rates()
        .chunks_exact(3)
        .map(|g| Vec3::new(g[0], g[1], g[2]))
        .collect();
    let peak_omega = truth.omega.iter().map(|w| w.norm()).fold(0.0, f64::max);
    Mild {
        array: geo.clone(),
        readings: rec.readings,
        truth,
        gyro,
        peak_omega,
    }
}

/// The peak |ω error| of `omega` against the truth.
#[must_use]
pub fn peak_error(omega: &[Vec3], truth: &[Vec3]) -> f64 {
    omega
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max)
}

/// The RMS over samples and axes of `estimate − gyro` less its mean per axis, over samples
/// where the gyroscope is not saturated, in units of the gyroscope's noise.
#[must_use]
pub fn departure(estimate: &[Vec3], gyro: &[Vec3]) -> f64 {
    let keep: Vec<usize> = (0..gyro.len())
        .filter(|&k| gyro[k].iter().all(|v| v.abs() < RATE_RANGE))
        .collect();
    if keep.is_empty() {
        return 0.0;
    }
    let n = keep.len() as f64;
    let mean: Vec3 = keep.iter().map(|&k| estimate[k] - gyro[k]).sum::<Vec3>() / n;
    let ss: f64 = keep
        .iter()
        .map(|&k| (estimate[k] - gyro[k] - mean).norm_squared())
        .sum();
    (ss / (3.0 * n)).sqrt() / RATE_NOISE
}

/// `geo` with its gyroscope's x and y axes swapped (a wrong array file).
#[must_use]
pub fn swapped(geo: &ArrayGeometry) -> ArrayGeometry {
    let mut spec = serde_json::to_value(geo.to_spec()).expect("an array spec");
    let axes = &mut spec["rate_sensors"][0]["axes"];
    let (x, y) = (axes[0].clone(), axes[1].clone());
    axes[0] = y;
    axes[1] = x;
    gyrofree_io::array_from_str(&spec.to_string(), Path::new("swapped.json"))
        .expect("the swapped array")
}
