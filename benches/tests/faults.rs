//! The benchmark of planted faults (`gyrofree_benches::faults`), reduced to what a test run can
//! afford: impacts and tumbles of four and six triads, as read, quantised and filtered at CFC
//! 180 (undeclared and declared), one seed. Every harmful fault is warned, the warning names
//! the faulty sensor (or every clipped channel) in at least 90 % of them, the identified kind is
//! right in at least 80 % of those named, and no correct record warns. The whole benchmark (three
//! seeds, slow records, CFC 1000 and 600) is `cargo run --release -p gyrofree-benches --bin
//! fault_bench`; its figures are in docs/PERFORMANCE.md.

use gyrofree::{Options, Pipeline};
use gyrofree_benches::faults::{Case, Condition, Fault, Motion, build, peak_error};

/// A case of the benchmark built and reconstructed with the default options: the built case,
/// its reconstruction and its peak ω error over the peak.
fn run(
    case: &Case,
) -> (
    gyrofree_benches::faults::Built,
    gyrofree::Reconstruction,
    f64,
) {
    let b = build(case);
    let rec = Pipeline::new(&b.array, Options::default())
        .unwrap()
        .run(b.readings.clone())
        .unwrap();
    let e = peak_error(&rec.kinematics.omega, &b.truth.omega);
    (b, rec, e)
}

/// `fault` planted in `base`, when harmful (its peak ω error above twice `e0`, the correct
/// record's, and above 1 % of the peak): the built case and its reconstruction.
fn harmful_case(
    base: &Case,
    fault: Fault,
    e0: f64,
) -> Option<(gyrofree_benches::faults::Built, gyrofree::Reconstruction)> {
    let (b, rec, e1) = run(&Case {
        fault: Some(fault),
        ..*base
    });
    (e1 > 2.0 * e0 && e1 > 0.01).then_some((b, rec))
}

#[test]
fn planted_faults_are_warned_named_and_identified() {
    let (mut harmful, mut warned, mut named, mut kind_right, mut false_alarms) = (0, 0, 0, 0, 0);
    let mut named_sensors = 0;
    let mut report = Vec::new();
    for motion in [Motion::Impact, Motion::Tumble] {
        for condition in [
            Condition::Raw,
            Condition::Rounded,
            Condition::Cfc180,
            Condition::Cfc180Declared,
        ] {
            for triads in [4, 6] {
                let base = Case {
                    motion,
                    triads,
                    condition,
                    fault: None,
                    seed: 0,
                };
                let (_, rec, e0) = run(&base);
                if !rec.diagnostics.warnings.is_empty() {
                    false_alarms += 1;
                    report.push(format!(
                        "false alarm {base:?}: {:?}",
                        rec.diagnostics.warnings
                    ));
                }
                for fault in Fault::ALL {
                    let case = Case {
                        fault: Some(fault),
                        ..base
                    };
                    let Some((b, rec)) = harmful_case(&base, fault, e0) else {
                        continue;
                    };
                    harmful += 1;
                    let d = &rec.diagnostics;
                    warned += usize::from(!d.warnings.is_empty());
                    let p = b.planted.as_ref().unwrap();
                    let is_named = match &p.sensor {
                        Some(s) => d
                            .warnings
                            .iter()
                            .any(|w| w.contains(&format!("sensor {s} "))),
                        None => p
                            .clipped
                            .iter()
                            .all(|c| d.warnings.iter().any(|w| w.contains(c.as_str()))),
                    };
                    named += usize::from(is_named);
                    let found = d
                        .sensors
                        .iter()
                        .find(|f| p.sensor.as_deref() == Some(f.name.as_str()))
                        .and_then(|f| f.fault.as_ref());
                    if is_named && p.sensor.is_some() {
                        named_sensors += 1;
                        let right = found.is_some_and(|f| f.kind.name() == p.kind);
                        kind_right += usize::from(right);
                        if !right {
                            report.push(format!(
                                "{case:?}: found {:?}",
                                found.map(|f| f.kind.name())
                            ));
                        }
                    } else if !is_named {
                        report.push(format!("not named {case:?}: {:?}", d.warnings));
                    }
                }
            }
        }
    }
    eprintln!(
        "harmful {harmful}, warned {warned}, named {named}, kind right {kind_right}, false alarms {false_alarms}\n{}",
        report.join("\n")
    );
    assert_eq!(warned, harmful, "silent harmful faults");
    assert_eq!(false_alarms, 0);
    assert!(10 * named >= 9 * harmful, "named {named} of {harmful}");
    assert!(
        5 * kind_right >= 4 * named_sensors,
        "kind {kind_right} of {named_sensors}"
    );
}

/// A 50 s slow record at 1 kHz whose |ω| stays near 1–4 rad/s for its first 12 s: the
/// smoother's one linearisation lost the branch of `hat(ω)²` there (ω off by up to 4.6 rad/s,
/// a false "does not fit a rigid motion" at figure 6.2); relinearised until its corrections
/// settle (15 passes) it keeps it. Measured: peak ω error 17 % of the peak (was 48 %), no
/// warning. The simulator's truth, not the estimator's.
#[test]
fn a_long_slow_record_keeps_the_branch_of_omega() {
    let b = build(&Case {
        motion: Motion::LongSlow,
        triads: 4,
        condition: Condition::Raw,
        fault: None,
        seed: 101,
    });
    let rec = Pipeline::new(&b.array, Options::default())
        .unwrap()
        .run(b.readings.clone())
        .unwrap();
    let e = peak_error(&rec.kinematics.omega, &b.truth.omega);
    assert!(e < 0.25, "peak ω error {e:.3} of the peak");
    assert!(
        rec.diagnostics.warnings.is_empty(),
        "{:?}",
        rec.diagnostics.warnings
    );
}

/// Correct 50 s slow records at 1 kHz (|ω| ≤ 5 rad/s, 50 000 samples), four and six triads, as
/// read: none warns. The test judged ω̂ as exact, and the smoother's error of ω (≈ 0.02 σ per
/// channel and sample) summed over 2–4 s windows past the threshold: 3 of these 8 warned at
/// figures 1.2–1.5 (two of them blaming a sensor "12.5 mm from its position"). Judged with the
/// smoother's covariance of ω, none does.
#[test]
fn long_slow_correct_records_draw_no_warning() {
    let mut alarms = Vec::new();
    for triads in [4, 6] {
        for seed in 100..104 {
            let case = Case {
                motion: Motion::LongSlow,
                triads,
                condition: Condition::Raw,
                fault: None,
                seed,
            };
            let b = build(&case);
            let rec = Pipeline::new(&b.array, Options::default())
                .unwrap()
                .run(b.readings.clone())
                .unwrap();
            if !rec.diagnostics.warnings.is_empty() {
                alarms.push(format!("{case:?}: {:?}", rec.diagnostics.warnings));
            }
        }
    }
    assert!(alarms.is_empty(), "{alarms:#?}");
}

/// Four triads tumbling (the whole array determined sample by sample: the leave-out by
/// substitution alone named none of the 8 harmful faults of this seed): each sensor's faults
/// corrected and the whole array judged name the sensor of every harmful fault but the clipping
/// (every channel clipped: no one sensor), with the planted kind, and size it to within 5 %.
/// The planted faults are the simulator's, independent of the isolation.
#[test]
fn four_triad_tumbles_are_named_by_their_faults_corrected() {
    let base = Case {
        motion: Motion::Tumble,
        triads: 4,
        condition: Condition::Raw,
        fault: None,
        seed: 1,
    };
    let (_, rec, e0) = run(&base);
    assert!(
        rec.diagnostics.warnings.is_empty(),
        "{:?}",
        rec.diagnostics.warnings
    );
    let (mut harmful, mut named, mut right, mut sized) = (0, 0, 0, 0);
    let mut report = Vec::new();
    for fault in Fault::ALL
        .into_iter()
        .filter(|f| !matches!(f, Fault::Clip(_)))
    {
        let Some((b, rec)) = harmful_case(&base, fault, e0) else {
            continue;
        };
        harmful += 1;
        let p = b.planted.as_ref().unwrap();
        let sensor = p.sensor.as_deref().unwrap();
        let d = &rec.diagnostics;
        if !d
            .warnings
            .iter()
            .any(|w| w.contains(&format!("sensor {sensor} ")))
        {
            report.push(format!("not named {fault:?}: {:?}", d.warnings));
            continue;
        }
        named += 1;
        let found = d
            .sensors
            .iter()
            .find(|f| f.name == sensor)
            .and_then(|f| f.fault.clone());
        match found {
            Some(f) if f.kind.name() == p.kind => {
                right += 1;
                if p.size == 0.0 || (f.size.abs() - p.size).abs() <= 0.05 * p.size {
                    sized += 1;
                } else {
                    report.push(format!("{fault:?} sized {:.3} ± {:.3}", f.size, f.sd));
                }
            }
            other => report.push(format!("{fault:?} found {other:?}")),
        }
    }
    eprintln!(
        "harmful {harmful}, named {named}, kind right {right}, sized {sized}\n{}",
        report.join("\n")
    );
    assert!(harmful >= 8, "{harmful}");
    assert_eq!(named, harmful, "{report:?}");
    assert_eq!(right, named, "{report:?}");
    assert_eq!(sized, right, "{report:?}");
}

/// A fast tumble whose channels clip over most of its turns (the benchmark's four-triad tumble,
/// seed 0, every channel clipped at 60 % of the record's peak reading, six of twelve at once):
/// the rounds of the clipped samples' solve fed the centripetal terms of a wrong ω back into α
/// and grew ω without bound (peak error 1.2·10⁴⁹ times the unclipped record's). The last round
/// that kept ω within 4× the unclipped samples' is kept: ω stays of the motion's size (peak
/// 300 rad/s against 121 — bounded, not right: its error, 2.9 times the peak, is left).
#[test]
fn a_clipped_tumble_keeps_omega_bounded() {
    let (b, rec, e) = run(&Case {
        motion: Motion::Tumble,
        triads: 4,
        condition: Condition::Raw,
        fault: Some(Fault::Clip(0.6)),
        seed: 0,
    });
    let peak = |w: &[gyrofree::so3::Vec3]| w.iter().map(|w| w.norm()).fold(0.0, f64::max);
    let (est, truth) = (peak(&rec.kinematics.omega), peak(&b.truth.omega));
    println!("peak |ω| {est:.1} against {truth:.1} rad/s, peak error {e:.3} of the peak");
    assert!(est < 4.0 * truth, "{est} vs {truth}");
}
