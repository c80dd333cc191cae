//! The rest stage of calibration on closed-form rest records: a true array that differs from the
//! nominal file by 2° turns per sensor, 2 % gains, 0.3 m/s² offsets (and 1 mm shifts, which rest
//! cannot see), 12 rest orientations of 0.5 s at 1 kHz, noise 0.05 m/s². Every recovered gain,
//! offset and turn lies within 3 of its reported standard deviations of the truth; positions stay
//! nominal and the result says so; bad input is a clear error.

use gyrofree_array::ArrayGeometry;
use gyrofree_array::calibrate::{CalibrationError, RestOptions, calibrate_rest};
use gyrofree_record::{Readings, STANDARD_GRAVITY};
use gyrofree_so3::{Mat3, Rotation, Vec3};
use gyrofree_truth::SplitMix64;

fn nominal() -> ArrayGeometry {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures/arrays/mouthguard-tetra.json"),
    )
    .unwrap();
    ArrayGeometry::from_spec(&serde_json::from_str(&text).unwrap()).unwrap()
}

/// The true array's errors: per sensor a turn (rad, rotation vector), per channel gain, offset.
struct Truth {
    turns: Vec<Vec3>,
    gains: Vec<f64>,
    offsets: Vec<f64>,
}

fn truth(rng: &mut SplitMix64, geo: &ArrayGeometry) -> Truth {
    let sensors = 4;
    Truth {
        turns: (0..sensors)
            .map(|_| {
                let v = rng.vec3(1.0);
                v.normalize() * 2f64.to_radians()
            })
            .collect(),
        gains: (0..geo.len())
            .map(|_| {
                1.0 + if rng.uniform(0.0, 1.0) < 0.5 {
                    -0.02
                } else {
                    0.02
                }
            })
            .collect(),
        offsets: (0..geo.len())
            .map(|_| {
                if rng.uniform(0.0, 1.0) < 0.5 {
                    -0.3
                } else {
                    0.3
                }
            })
            .collect(),
    }
}

fn sensor_index(geo: &ArrayGeometry, c: usize) -> usize {
    let mut names: Vec<&str> = Vec::new();
    for ch in &geo.channels()[..=c] {
        if !names.contains(&ch.sensor.as_str()) {
            names.push(&ch.sensor);
        }
    }
    names.len() - 1
}

/// Raw readings of the true array at rest in orientation `q` (body → space), `n` samples at
/// `rate`.
fn rest_record(
    rng: &mut SplitMix64,
    geo: &ArrayGeometry,
    tr: &Truth,
    q: &Mat3,
    n: usize,
    noise: f64,
) -> Readings {
    let f = q.transpose() * Vec3::new(0.0, 0.0, STANDARD_GRAVITY);
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let mut values = Vec::with_capacity(n * geo.len());
    for _ in 0..n {
        for (c, ch) in geo.channels().iter().enumerate() {
            let r = Rotation::exp(&tr.turns[sensor_index(geo, c)]);
            let d = r.matrix() * ch.direction;
            values.push(tr.gains[c] * d.dot(&f) + tr.offsets[c] + rng.gaussian(noise));
        }
    }
    Readings::new(t, values, geo.len()).unwrap()
}

/// The true turns expressed in the calibration's frame: `R̄ᵀ R_s` with R̄ the rotation that
/// makes their logarithms sum to zero (the common turn is the body frame's, not an error).
fn turns_in_calibrated_frame(turns: &[Vec3]) -> Vec<Vec3> {
    let mut mean = Mat3::identity();
    for _ in 0..20 {
        let logs: Vec<Vec3> = turns
            .iter()
            .map(|r| {
                Rotation::from_matrix_unchecked(mean.transpose() * Rotation::exp(r).matrix()).log()
            })
            .collect();
        let avg = logs.iter().sum::<Vec3>() / logs.len() as f64;
        mean *= Rotation::exp(&avg).matrix();
    }
    turns
        .iter()
        .map(|r| {
            Rotation::from_matrix_unchecked(mean.transpose() * Rotation::exp(r).matrix()).log()
        })
        .collect()
}

#[test]
fn rest_records_recover_gains_offsets_and_turns_within_three_sigma() {
    let geo = nominal();
    let mut rng = SplitMix64::new(11);
    let tr = truth(&mut rng, &geo);
    let records: Vec<Readings> = (0..12)
        .map(|_| {
            let q = rng.rotation();
            rest_record(&mut rng, &geo, &tr, &q, 500, 0.05)
        })
        .collect();
    let refs: Vec<&Readings> = records.iter().collect();
    let cal = calibrate_rest(&geo, &refs, &RestOptions::default()).unwrap();
    assert_eq!(cal.poses.len(), 12);
    eprintln!(
        "rest rms before {:.1}, after {:.3}",
        cal.rest_rms.0, cal.rest_rms.1
    );
    assert!(
        cal.rest_rms.1 < 2.0 && cal.rest_rms.0 > 100.0,
        "{:?}",
        cal.rest_rms
    );
    let mut worst: f64 = 0.0;
    for (c, ch) in cal.channels.iter().enumerate() {
        for (est, truth) in [(ch.gain, tr.gains[c]), (ch.offset, tr.offsets[c])] {
            let z = (est.value - truth).abs() / est.std;
            worst = worst.max(z);
            assert!(
                z <= 3.0,
                "{}: {} ± {} vs {truth}",
                ch.column,
                est.value,
                est.std
            );
        }
        assert!(ch.gain.std < 1e-3 && ch.offset.std < 0.02, "{ch:?}");
    }
    let want = turns_in_calibrated_frame(&tr.turns);
    for (s, sensor) in cal.sensors.iter().enumerate() {
        for (a, e) in sensor.rotation.iter().enumerate() {
            let z = (e.value - want[s][a]).abs() / e.std;
            worst = worst.max(z);
            assert!(
                z <= 3.0,
                "{} turn[{a}]: {} ± {} vs {}",
                sensor.name,
                e.value,
                e.std,
                want[s][a]
            );
        }
        assert!(sensor.shift.is_none());
    }
    eprintln!("worst |error| / std: {worst:.2}");
    assert!(cal.undetermined.iter().any(|u| u.contains("positions")));
    // The calibrated geometry keeps the nominal positions.
    for (a, b) in cal.geometry.channels().iter().zip(geo.channels()) {
        assert_eq!(a.position, b.position);
    }
}

#[test]
fn several_rest_intervals_in_one_record_are_found() {
    // Three orientations in one record, joined by 0.2 s of motion (readings sweeping between).
    let geo = nominal();
    let mut rng = SplitMix64::new(3);
    let tr = truth(&mut rng, &geo);
    let qs: Vec<Mat3> = (0..4).map(|_| rng.rotation()).collect();
    let parts: Vec<Readings> = qs
        .iter()
        .map(|q| rest_record(&mut rng, &geo, &tr, q, 500, 0.05))
        .collect();
    let k = geo.len();
    let mut values = Vec::new();
    for (i, p) in parts.iter().enumerate() {
        values.extend_from_slice(p.values());
        if let Some(next) = parts.get(i + 1) {
            for s in 0..200 {
                let w = s as f64 / 200.0;
                let swing = (std::f64::consts::PI * w).sin() * 20.0;
                for c in 0..k {
                    values.push(p.values()[c] * (1.0 - w) + next.values()[c] * w + swing);
                }
            }
        }
    }
    let n = values.len() / k;
    let r = Readings::new((0..n).map(|i| i as f64 * 1e-3).collect(), values, k).unwrap();
    let poses =
        gyrofree_array::calibrate::rest_poses(&geo, 0, &r, &RestOptions::default()).unwrap();
    assert_eq!(
        poses.len(),
        4,
        "{:?}",
        poses.iter().map(|p| p.samples).collect::<Vec<_>>()
    );
    let cal = calibrate_rest(&geo, &[&r], &RestOptions::default()).unwrap();
    assert_eq!(cal.poses.len(), 4);
}

#[test]
fn bad_input_says_what_is_missing() {
    let geo = nominal();
    let mut rng = SplitMix64::new(5);
    let tr = truth(&mut rng, &geo);
    // No rest: readings that keep changing.
    let n = 500;
    let moving = Readings::new(
        (0..n).map(|i| i as f64 * 1e-3).collect(),
        (0..n * geo.len())
            .map(|i| (i as f64 * 0.37).sin() * 30.0)
            .collect(),
        geo.len(),
    )
    .unwrap();
    let err = calibrate_rest(&geo, &[&moving], &RestOptions::default()).unwrap_err();
    assert!(
        matches!(err, CalibrationError::NoRest { record: 0, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("no rest interval"));
    // Two orientations only (and the same one twice): too few.
    let q = rng.rotation();
    let a = rest_record(&mut rng, &geo, &tr, &q, 500, 0.05);
    let b = rest_record(&mut rng, &geo, &tr, &Mat3::identity(), 500, 0.05);
    let err = calibrate_rest(&geo, &[&a, &b, &a], &RestOptions::default()).unwrap_err();
    assert!(
        matches!(err, CalibrationError::TooFewOrientations { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("at least 3 orientations"), "{err}");
    // A record of another array.
    let other = Readings::new(vec![0.0, 1e-3], vec![0.0; 2 * 9], 9).unwrap();
    let err = calibrate_rest(&geo, &[&other], &RestOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            CalibrationError::Channels {
                found: 9,
                expected: 12,
                ..
            }
        ),
        "{err}"
    );
}
