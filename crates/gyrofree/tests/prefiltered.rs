//! Records filtered before they reached us (THEORY §8d): correct arrays draw no rigid-consistency
//! warning whatever the filtering (CFC 1000, 600, 180, nothing declared), a declared CFC 60
//! costs at most twice the unfiltered record's ω error against the truth filtered the same way,
//! and a sensor turned by 3° is still caught on a CFC 180 record.
//!
//! The records come from the simulator (it shares no code with the noise model or the
//! estimator); the filter is the J211 one of `gyrofree filter`, which defines "filtered the same
//! way" for the truth.

mod common;
use common::{fixture, rotation_about, spec};

use gyrofree::array::ArrayGeometry;
use gyrofree::metrics::filter::{Cfc, Padding, filter};
use gyrofree::record::Readings;
use gyrofree::sim::Scenario;
use gyrofree::so3::Vec3;
use gyrofree::{Options, Pipeline, Reconstruction, filter_readings, simulate_readings};
use std::path::Path;

/// The fixture arrays: four triads, six triads, the 3-2-2-2 package (partial).
const ARRAYS: [&str; 3] = [
    "mouthguard-tetra",
    "helmet-six-triad",
    "nine-accelerometer-3222",
];

/// Three noisy impacts: the fixture's helmet impact with other torques, durations, noise levels
/// and seeds.
fn impacts() -> Vec<Scenario> {
    let base = gyrofree_io::scenario_from_str(
        &fixture("scenarios/helmet-impact.json"),
        Path::new("s.json"),
    )
    .unwrap();
    let torques = [
        [40.0, -90.0, 60.0],
        [-120.0, 30.0, 80.0],
        [70.0, 110.0, -50.0],
    ];
    let durations = [0.012, 0.008, 0.015];
    let noise = [0.5, 1.0, 0.3];
    (0..3)
        .map(|i| {
            let mut s = base.clone();
            s.loads[0].peak = torques[i];
            s.loads[0].duration = durations[i];
            s.sensor_errors.noise_std = noise[i];
            s.sensor_errors.seed = 7 * (i as u64 + 1);
            s
        })
        .collect()
}

fn run(geo: &ArrayGeometry, readings: &Readings) -> Reconstruction {
    Pipeline::new(geo, Options::default())
        .unwrap()
        .run(readings.clone())
        .unwrap()
}

/// The readings filtered with `cfc` as a plain CSV would bring them: nothing declared.
fn prefiltered(readings: &Readings, cfc: Cfc) -> Readings {
    let mut r = readings.clone();
    filter_readings(&mut r, cfc, Padding::default()).unwrap();
    r.set_filters(Vec::new());
    r
}

fn rigid_warnings(rec: &Reconstruction) -> Vec<&String> {
    rec.diagnostics
        .warnings
        .iter()
        .filter(|w| {
            w.contains("does not fit a rigid motion") || w.contains("does not fit the others")
        })
        .collect()
}

/// The largest |ω − ω_truth| over the largest |ω_truth|.
fn peak_error(omega: &[Vec3], truth: &[Vec3]) -> f64 {
    let e = omega
        .iter()
        .zip(truth)
        .map(|(w, t)| (w - t).norm())
        .fold(0.0, f64::max);
    e / truth.iter().map(Vec3::norm).fold(0.0, f64::max)
}

#[test]
fn prefiltered_records_of_correct_arrays_do_not_warn() {
    for aname in ARRAYS {
        let geo = ArrayGeometry::from_spec(&spec(aname)).unwrap();
        for (i, sc) in impacts().iter().enumerate() {
            let (_, readings) = simulate_readings(sc, &geo).unwrap();
            for cfc in [Cfc::Cfc1000, Cfc::Cfc600, Cfc::Cfc180] {
                let rec = run(&geo, &prefiltered(&readings, cfc));
                let d = &rec.diagnostics;
                let q = rec.kinematics.quality.as_ref().unwrap();
                let qmax = q.iter().copied().fold(0.0, f64::max);
                eprintln!(
                    "{aname} impact {i} CFC {}: quality ≤ {qmax:.2}, filter seen {:?} Hz, σ {:.3}",
                    cfc.number(),
                    d.input_filter.map(|f| f.round()),
                    d.channel_noise
                );
                assert!(rigid_warnings(&rec).is_empty(), "{:?}", d.warnings);
                // The quality keeps its meaning: ≤ 1 where the record is consistent.
                assert!(qmax <= 1.0, "{qmax}");
                // The filter is recognised within ±15 % of its class (measured: 1022, 603, 182
                // Hz for CFC 1000, 600, 180 — the classes' 1.65 × 3 dB points, 1.2–2.2 % off):
                // a CFC 600 record read as 1000 fails here (a factor 2 let it pass).
                let seen = d.input_filter.expect("a filter is recognised");
                assert!(
                    (seen - cfc.number()).abs() <= 0.15 * cfc.number(),
                    "CFC {} seen as {seen}",
                    cfc.number()
                );
            }
        }
    }
}

#[test]
fn a_declared_cfc_60_costs_at_most_twice_the_unfiltered_error() {
    for aname in ARRAYS {
        let geo = ArrayGeometry::from_spec(&spec(aname)).unwrap();
        for (i, sc) in impacts().iter().enumerate() {
            let (trajectory, readings) = simulate_readings(sc, &geo).unwrap();
            let truth = gyrofree::truth_kinematics(&trajectory, &geo.reference_point());
            let plain = run(&geo, &readings);
            let e0 = peak_error(&plain.kinematics.omega, &truth.omega);
            // The truth filtered as the channels are.
            let dt = truth.t[1] - truth.t[0];
            let mut truth60 = truth.omega.clone();
            for axis in 0..3 {
                let x: Vec<f64> = truth.omega.iter().map(|w| w[axis]).collect();
                let (y, _) = filter(&x, dt, Cfc::Cfc60, Padding::default()).unwrap();
                for (w, v) in truth60.iter_mut().zip(y) {
                    w[axis] = v;
                }
            }
            let mut filtered = prefiltered(&readings, Cfc::Cfc60);
            let undeclared = run(&geo, &filtered);
            filtered.set_filters(vec![60.0]);
            let declared = run(&geo, &filtered);
            let e_u = peak_error(&undeclared.kinematics.omega, &truth60);
            let e_d = peak_error(&declared.kinematics.omega, &truth60);
            eprintln!(
                "{aname} impact {i}: unfiltered {e0:.2e}; CFC 60 declared {e_d:.2e} ({:.2}×), undeclared {e_u:.2e} ({:.2}×, {} warning(s))",
                e_d / e0,
                e_u / e0,
                rigid_warnings(&undeclared).len()
            );
            assert!(
                rigid_warnings(&declared).is_empty(),
                "{:?}",
                declared.diagnostics.warnings
            );
            assert!(e_d <= 2.0 * e0, "{e_d} vs {e0}");
            let declared_class = declared.diagnostics.input_filter.unwrap();
            assert!((declared_class - 60.0).abs() < 1e-9, "{declared_class}");
        }
    }
}

#[test]
fn a_sensor_turned_by_three_degrees_is_caught_on_a_cfc_180_record() {
    let truth_spec = spec("mouthguard-tetra");
    let truth = ArrayGeometry::from_spec(&truth_spec).unwrap();
    let mut wrong = truth_spec.clone();
    let r = rotation_about(Vec3::new(1.0, 1.0, 0.3), 3.0);
    for a in &mut wrong.sensors[2].axes {
        let v = r * Vec3::from(*a);
        *a = [v.x, v.y, v.z];
    }
    let geo = ArrayGeometry::from_spec(&wrong).unwrap();
    for (i, sc) in impacts().iter().enumerate() {
        let (_, readings) = simulate_readings(sc, &truth).unwrap();
        let unfiltered = run(&geo, &readings).diagnostics.figure();
        let mut filtered = prefiltered(&readings, Cfc::Cfc180);
        let plain = run(&geo, &filtered);
        filtered.set_filters(vec![180.0]);
        let declared = run(&geo, &filtered);
        eprintln!(
            "impact {i}: turned sensor figure unfiltered {unfiltered:.1}, CFC 180 {:.1}, declared {:.1}",
            plain.diagnostics.figure(),
            declared.diagnostics.figure()
        );
        for rec in [&plain, &declared] {
            assert_eq!(
                rigid_warnings(rec).len(),
                1,
                "{:?}",
                rec.diagnostics.warnings
            );
            let q = rec.kinematics.quality.as_ref().unwrap();
            assert!(q[rec.diagnostics.worst_index] > 1.0);
        }
    }
}

/// A declared filter on times that are not uniform cannot be undone: reconstructed as it is, with
/// a warning saying so (never a panic, never NaN).
#[test]
fn a_declared_filter_on_uneven_times_is_reported_not_undone() {
    let geo = ArrayGeometry::from_spec(&spec("mouthguard-tetra")).unwrap();
    let (_, readings) = simulate_readings(&impacts()[0], &geo).unwrap();
    let mut t = readings.t().to_vec();
    for (i, x) in t.iter_mut().enumerate() {
        *x += if i % 2 == 1 { 1e-6 } else { 0.0 };
    }
    let mut uneven = Readings::new(t, readings.values().to_vec(), readings.channels()).unwrap();
    uneven.set_filters(vec![180.0]);
    let rec = run(&geo, &uneven);
    assert!(
        rec.diagnostics
            .warnings
            .iter()
            .any(|w| w.contains("not uniform") && w.contains("not undone")),
        "{:?}",
        rec.diagnostics.warnings
    );
    assert!(
        rec.kinematics
            .omega
            .iter()
            .all(|w| w.iter().all(|x| x.is_finite()))
    );
}
