//! Rigid-consistency diagnostics and the sign of ω: correct arrays (exact data and white noise)
//! never warn; an array file with a sensor turned by 3°, or shifted, warns and the quality
//! exceeds 1 there; a steady spin about the vertical says its sign is undetermined.
//!
//! The records come from the simulator, which shares no code with the diagnostics (they read
//! only the pipeline's reconstruction), and from closed-form spins.

mod common;
use common::{fixture, rotation_about, spec};

use gyrofree::array::ArrayGeometry;
use gyrofree::record::Readings;
use gyrofree::sim::{Scenario, SensorErrors};
use gyrofree::so3::{Mat3, Vec3};
use gyrofree::{
    FIGURE_LIMIT, Method, Options, Pipeline, Reconstruction, SignEvidence, simulate_readings,
};
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    gyrofree_io::scenario_from_str(
        &fixture(&format!("scenarios/{name}.json")),
        Path::new("s.json"),
    )
    .unwrap()
}

fn run(geo: &ArrayGeometry, readings: &Readings, quality: bool) -> Reconstruction {
    run_method(geo, readings, quality, Method::Fused)
}

fn run_method(
    geo: &ArrayGeometry,
    readings: &Readings,
    quality: bool,
    method: Method,
) -> Reconstruction {
    Pipeline::new(
        geo,
        Options {
            skip_quality: !quality,
            method,
            ..Options::default()
        },
    )
    .unwrap()
    .run(readings.clone())
    .unwrap()
}

/// Every method's record is judged against the best rigid motion of its readings (the fused
/// fit): a correct record does not warn under integrate or sqrt either — on the 3-2-2-2
/// package, whose parity tests ω itself, integrate's drift used to be blamed on a sensor
/// ("gain +0.043 ± 0.038 %", figure 1.9 on the helmet impact, 4 × 10⁸ on the tumble).
#[test]
fn correct_arrays_do_not_warn() {
    for sname in ["helmet-impact", "fast-tumble", "torque-free-spin"] {
        for aname in [
            "mouthguard-tetra",
            "helmet-six-triad",
            "nine-accelerometer-3222",
        ] {
            let geo = ArrayGeometry::from_spec(&spec(aname)).unwrap();
            let noisy = scenario(sname);
            let mut exact = noisy.clone();
            exact.sensor_errors = SensorErrors::default();
            for (label, sc) in [("exact", &exact), ("noisy", &noisy)] {
                let (_, readings) = simulate_readings(sc, &geo).unwrap();
                // Algorithm I is refused on a partial array.
                let methods: &[Method] = if aname == "nine-accelerometer-3222" {
                    &[Method::Fused, Method::Integrate]
                } else {
                    &[Method::Fused, Method::Integrate, Method::Sqrt]
                };
                for (&method, quality) in methods.iter().flat_map(|m| [(m, false), (m, true)]) {
                    let kin = run_method(&geo, &readings, quality, method);
                    let d = &kin.diagnostics;
                    eprintln!(
                        "{sname} × {aname} {label} {method}: figure {:.3} ({} parity components), noise {:.3}, sign {:?}",
                        d.figure(),
                        d.parity_dim,
                        d.channel_noise,
                        d.sign_evidence
                    );
                    assert!(
                        d.warnings.is_empty(),
                        "{sname} × {aname} {label} {method}: {:?}",
                        d.warnings
                    );
                    if let Some(q) = &kin.kinematics.quality {
                        assert!(
                            q.iter().all(|&x| x <= 1.0),
                            "{sname} × {aname} {label} {method}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn a_sensor_turned_by_three_degrees_warns() {
    let truth_spec = spec("mouthguard-tetra");
    let truth = ArrayGeometry::from_spec(&truth_spec).unwrap();
    for sname in ["helmet-impact", "fast-tumble"] {
        let mut sc = scenario(sname);
        for errors in [SensorErrors::default(), sc.sensor_errors.clone()] {
            sc.sensor_errors = errors;
            let (_, readings) = simulate_readings(&sc, &truth).unwrap();
            // The right file: no warning.
            let kin = run(&truth, &readings, true);
            assert!(kin.diagnostics.warnings.is_empty());
            // A file in which sensor 2 is turned by 3° about a tilted axis.
            let mut wrong = truth_spec.clone();
            let r = rotation_about(Vec3::new(1.0, 1.0, 0.3), 3.0);
            for a in &mut wrong.sensors[2].axes {
                let v = r * Vec3::from(*a);
                *a = [v.x, v.y, v.z];
            }
            let geo = ArrayGeometry::from_spec(&wrong).unwrap();
            let kin = run(&geo, &readings, true);
            let d = &kin.diagnostics;
            eprintln!(
                "{sname}: turned sensor: figure {:.2} at t = {}",
                d.figure(),
                d.worst_time
            );
            assert_eq!(d.warnings.len(), 1, "{sname}: {:?}", d.warnings);
            // The isolation names the turned sensor and the kind of its fault.
            let w = &d.warnings[0];
            assert!(w.starts_with("sensor s2 does not fit the others"), "{w}");
            assert!(w.contains("(orientation)"), "{w}");
            assert_eq!(d.suspect.as_deref(), Some("s2"));
            let q = kin.kinematics.quality.as_ref().unwrap();
            assert!(q[d.worst_index] > 1.0 && d.figure() > FIGURE_LIMIT);
        }
    }
}

#[test]
fn redundant_channels_catch_a_shifted_sensor() {
    // The six-triad helmet (18 channels): one sensor 4 mm from where the file says.
    let truth_spec = spec("helmet-six-triad");
    let truth = ArrayGeometry::from_spec(&truth_spec).unwrap();
    let sc = scenario("helmet-impact");
    let (_, readings) = simulate_readings(&sc, &truth).unwrap();
    let mut wrong = truth_spec.clone();
    wrong.sensors[4].position[0] += 0.004 / wrong.length_unit.scale();
    let geo = ArrayGeometry::from_spec(&wrong).unwrap();
    let kin = run(&geo, &readings, false);
    let d = &kin.diagnostics;
    eprintln!("shifted: {d:?}");
    assert!(d.figure() > FIGURE_LIMIT, "{d:?}");

    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
}

#[test]
fn sign_of_a_spin_about_the_vertical_is_undetermined() {
    // Four triads, exact data, a steady spin at 30 rad/s about the body y axis held vertical:
    // α = 0 and gravity fixed in the body, so nothing fixes the sign.
    let geo = ArrayGeometry::from_spec(&spec("mouthguard-tetra")).unwrap();
    let w = Vec3::new(0.0, 30.0, 0.0);
    let g_body = Vec3::new(0.0, 9.80665, 0.0); // specific force of gravity: up = +y
    let p = w * w.transpose() - Mat3::identity() * w.norm_squared();
    let t: Vec<f64> = (0..2001).map(|i| i as f64 / 20_000.0).collect();
    let values = t
        .iter()
        .flat_map(|_| {
            geo.channels()
                .iter()
                .map(|c| c.direction.dot(&(p * c.position + g_body)))
        })
        .collect();
    let readings = Readings::new(t, values, geo.len()).unwrap();
    let kin = run(&geo, &readings, false);
    let d = &kin.diagnostics;
    assert_eq!(d.sign_evidence, Some(SignEvidence::Undetermined));
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(
        d.warnings[0].contains("sign of ω is undetermined") && d.warnings[0].contains("omega0")
    );
    assert!((kin.kinematics.omega[1000].norm() - 30.0).abs() < 1e-6);
    // --omega0 with the right sign fixes it, either way.
    for sign in [1.0, -1.0] {
        let kin = Pipeline::new(
            &geo,
            Options {
                omega0: Some(w * sign),
                ..Options::default()
            },
        )
        .unwrap()
        .run(readings.clone())
        .unwrap();
        let d = &kin.diagnostics;
        assert_eq!(d.sign_evidence, Some(SignEvidence::Hint));
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        assert!(
            (kin.kinematics.omega[1000] - w * sign).norm() < 1e-6,
            "{}",
            kin.kinematics.omega[1000]
        );
    }
}
