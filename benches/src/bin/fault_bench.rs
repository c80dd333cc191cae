//! The benchmark of planted faults (`gyrofree_benches::faults`): every motion, array, condition
//! and fault over a number of seeds, reconstructed with the default method; prints, per motion
//! and condition, the harmful faults, how many were warned, named and identified, and the
//! correct records that drew a warning.
//!
//! `cargo run --release -p gyrofree-benches --bin fault_bench [SEEDS]`

use gyrofree::{Options, Pipeline};
use gyrofree_benches::faults::{Case, Condition, Fault, Motion, build, peak_error};

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let verbose = std::env::var("VERBOSE").is_ok();
    if std::env::var("CORRECT").is_ok() {
        // Correct records only: every motion (the 50 s slow one too), condition and array.
        let mut warned = 0;
        let mut total = 0;
        for motion in [
            Motion::Impact,
            Motion::Tumble,
            Motion::Slow,
            Motion::LongSlow,
        ] {
            if std::env::var("MOTION")
                .is_ok_and(|m| !format!("{motion:?}").eq_ignore_ascii_case(&m))
            {
                continue;
            }
            for condition in Condition::ALL {
                if !condition.carried_at(motion.sample_rate()) {
                    continue;
                }
                for triads in [4, 6] {
                    for seed in 0..seeds {
                        let b = build(&Case {
                            motion,
                            triads,
                            condition,
                            fault: None,
                            seed: 100 + seed,
                        });
                        let mut p = Pipeline::new(&b.array, Options::default()).unwrap();
                        let rec = p.run(b.readings.clone()).unwrap();
                        total += 1;
                        if !rec.diagnostics.warnings.is_empty() {
                            warned += 1;
                            println!(
                                "FALSE {motion:?} {condition:?} {triads} {seed}: {:?}",
                                rec.diagnostics.warnings
                            );
                        }
                    }
                }
            }
        }
        println!("correct records {total}, warned {warned}");
        return;
    }
    if let Ok(spec) = std::env::var("CASE") {
        debug_case(&spec);
        return;
    }
    if std::env::var("STATS").is_ok() {
        for motion in [
            Motion::Impact,
            Motion::Tumble,
            Motion::Slow,
            Motion::LongSlow,
        ] {
            for seed in 0..seeds {
                let b = build(&Case {
                    motion,
                    triads: 4,
                    condition: Condition::Raw,
                    fault: None,
                    seed,
                });
                let w = b.truth.omega.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let a = b.truth.alpha.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let f = b.truth.acc.iter().map(|v| v.norm()).fold(0.0, f64::max) / 9.80665;
                println!(
                    "{motion:?} {seed}: |w| {w:.1} |a| {a:.0} pla {f:.1} g, n {}",
                    b.truth.t.len()
                );
            }
        }
        return;
    }
    let mut total = [0usize; 4];
    let mut kinds = [0usize; 2];
    let mut sizes = [0usize; 2];
    let only_motion = std::env::var("MOTION").ok();
    let only_condition = std::env::var("COND").ok();
    for motion in [Motion::Impact, Motion::Tumble, Motion::Slow] {
        if only_motion
            .as_ref()
            .is_some_and(|m| !format!("{motion:?}").eq_ignore_ascii_case(m))
        {
            continue;
        }
        for condition in Condition::ALL {
            if only_condition
                .as_ref()
                .is_some_and(|c| !format!("{condition:?}").eq_ignore_ascii_case(c))
            {
                continue;
            }
            let mut line = [0usize; 6];
            for triads in [4, 6] {
                for seed in 0..seeds {
                    let base = Case {
                        motion,
                        triads,
                        condition,
                        fault: None,
                        seed,
                    };
                    let good = build(&base);
                    let mut p = Pipeline::new(&good.array, Options::default()).unwrap();
                    let rec = p.run(good.readings.clone()).unwrap();
                    let e0 = peak_error(&rec.kinematics.omega, &good.truth.omega);
                    if !rec.diagnostics.warnings.is_empty() {
                        line[4] += 1;
                        if verbose {
                            println!(
                                "FALSE {motion:?} {condition:?} {triads} {seed}: {:?}",
                                rec.diagnostics.warnings
                            );
                        }
                    }
                    line[5] += 1;
                    for fault in Fault::ALL.into_iter().chain([Fault::ClipDeclared(0.6)]) {
                        let case = Case {
                            fault: Some(fault),
                            ..base
                        };
                        let b = build(&case);
                        let mut p = Pipeline::new(&b.array, Options::default()).unwrap();
                        let Ok(rec) = p.run(b.readings.clone()) else {
                            continue;
                        };
                        let e1 = peak_error(&rec.kinematics.omega, &b.truth.omega);
                        if matches!(fault, Fault::Clip(_) | Fault::ClipDeclared(_))
                            && std::env::var("CLIP").is_ok()
                        {
                            let pl = b.planted.as_ref().unwrap();
                            let named = pl
                                .clipped
                                .iter()
                                .filter(|c| {
                                    rec.diagnostics
                                        .warnings
                                        .iter()
                                        .any(|w| w.contains(c.as_str()))
                                })
                                .count();
                            let missed: Vec<(String, usize)> = pl
                                .clipped
                                .iter()
                                .filter(|c| {
                                    !rec.diagnostics
                                        .warnings
                                        .iter()
                                        .any(|w| w.contains(c.as_str()))
                                })
                                .map(|c| {
                                    let ci = b
                                        .true_array
                                        .channels()
                                        .iter()
                                        .position(|x| &x.column == c)
                                        .unwrap();
                                    let k = b.true_array.len();
                                    let vals: Vec<f64> = b
                                        .readings
                                        .values()
                                        .iter()
                                        .skip(ci)
                                        .step_by(k)
                                        .copied()
                                        .collect();
                                    let top = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                                    (c.clone(), vals.iter().filter(|v| v.abs() == top).count())
                                })
                                .collect();
                            println!(
                                "CLIP {motion:?} {condition:?} {triads} {seed} {fault:?}: {named}/{} named, error {:.1}x missed {missed:?}",
                                pl.clipped.len(),
                                e1 / e0.max(1e-12)
                            );
                        }
                        let harmful = e1 > 2.0 * e0 && e1 > 0.01;
                        if !harmful {
                            continue;
                        }
                        line[0] += 1;
                        let warned = !rec.diagnostics.warnings.is_empty();
                        line[1] += usize::from(warned);
                        let pl = b.planted.as_ref().unwrap();
                        let named = rec.diagnostics.warnings.iter().any(|w| {
                            pl.sensor
                                .as_ref()
                                .is_some_and(|s| w.contains(&format!("sensor {s} ")))
                                || (!pl.clipped.is_empty()
                                    && pl.clipped.iter().all(|c| w.contains(c.as_str())))
                        });
                        line[2] += usize::from(named);
                        // The identified kind and size, on the suspect the isolation named.
                        let found = rec.diagnostics.sensors.iter().find_map(|f| {
                            f.fault
                                .clone()
                                .filter(|_| pl.sensor.as_deref() == Some(f.name.as_str()))
                        });
                        if let Some(f) = &found {
                            let kind_ok = f.kind.name() == pl.kind;
                            kinds[0] += usize::from(kind_ok);
                            if kind_ok && pl.size > 0.0 {
                                sizes[1] += 1;
                                sizes[0] +=
                                    usize::from((f.size.abs() - pl.size).abs() <= 2.0 * f.sd);
                            }
                            if verbose && !kind_ok {
                                println!(
                                    "KIND {motion:?} {condition:?} {triads} {seed} {fault:?}: found {} {:.2} ± {:.2}",
                                    f.kind.name(),
                                    f.size,
                                    f.sd
                                );
                            }
                            if verbose
                                && kind_ok
                                && pl.size > 0.0
                                && (f.size.abs() - pl.size).abs() > 2.0 * f.sd
                            {
                                println!(
                                    "SIZE {motion:?} {condition:?} {triads} {seed} {fault:?}: {:.3} ± {:.3} vs {}",
                                    f.size, f.sd, pl.size
                                );
                            }
                        }
                        kinds[1] += 1;
                        if std::env::var_os("RANK").is_some() && warned && !named {
                            let mut ranked: Vec<(String, f64)> = rec
                                .diagnostics
                                .sensors
                                .iter()
                                .map(|f| (f.name.clone(), f.figure_without.unwrap_or(f64::NAN)))
                                .collect();
                            ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
                            println!(
                                "RANK {motion:?} {condition:?} {triads} {seed} {fault:?} planted {:?} figure {:.1}: {ranked:?}",
                                pl.sensor,
                                rec.diagnostics.figure()
                            );
                        }
                        if verbose && warned && !named {
                            println!(
                                "UNNAMED {motion:?} {condition:?} {triads} {seed} {fault:?}: {:?}",
                                rec.diagnostics.warnings
                            );
                        }
                        if verbose && !warned {
                            println!(
                                "SILENT {motion:?} {condition:?} {triads} {seed} {fault:?}: e {e1:.4} vs {e0:.4} fig {:.2}",
                                rec.diagnostics.figure()
                            );
                        }
                    }
                }
            }
            println!(
                "{motion:?} {condition:?}: harmful {} warned {} named {} | correct {} warned {}",
                line[0], line[1], line[2], line[5], line[4]
            );
            total[0] += line[0];
            total[1] += line[1];
            total[2] += line[2];
            total[3] += line[4];
        }
    }
    println!(
        "total harmful {} warned {} named {}; false alarms {}",
        total[0], total[1], total[2], total[3]
    );
    println!(
        "kind right {} of {}; size within 2 sd {} of {}",
        kinds[0], kinds[1], sizes[0], sizes[1]
    );
}

/// Prints one case's diagnostics (`CASE=motion,condition,triads,seed[,fault index]`).
#[allow(dead_code)]
pub fn debug_case(spec: &str) {
    let f: Vec<&str> = spec.split(',').collect();
    let motion = match f[0] {
        "impact" => Motion::Impact,
        "tumble" => Motion::Tumble,
        "slow" => Motion::Slow,
        _ => Motion::LongSlow,
    };
    let condition = Condition::ALL
        .into_iter()
        .find(|c| format!("{c:?}").eq_ignore_ascii_case(f[1]))
        .unwrap();
    let triads: usize = f[2].parse().unwrap();
    let seed: u64 = f[3].parse().unwrap();
    let fault = f.get(4).map(|i| Fault::ALL[i.parse::<usize>().unwrap()]);
    let b = build(&Case {
        motion,
        triads,
        condition,
        fault,
        seed,
    });
    let mut p = Pipeline::new(&b.array, Options::default()).unwrap();
    let rec = p.run(b.readings.clone()).unwrap();
    let e = peak_error(&rec.kinematics.omega, &b.truth.omega);
    println!(
        "{:?}\nerror {e:.4} planted {:?}",
        rec.diagnostics, b.planted
    );
    if std::env::var("CHECK").is_ok() {
        let (_, findings) = p.check(b.readings.clone()).unwrap();
        for f in findings {
            println!(
                "{} without {:?} fault {:?}",
                f.name,
                f.figure_without,
                f.fault.map(|x| (x.kind, x.size, x.sd))
            );
        }
    }
    if std::env::var("INTEG").is_ok() {
        let (t, w, a) = (&b.truth.t, &b.truth.omega, &b.truth.alpha);
        let mut acc = w[0];
        let mut worst: f64 = 0.0;
        for i in 1..t.len() {
            acc += (a[i] + a[i - 1]) * 0.5 * (t[i] - t[i - 1]);
            worst = worst.max((acc - w[i]).norm());
        }
        println!("max |ω0 + ∫α − ω| over the truth: {worst:.3e}");
    }
    if let Ok(path) = std::env::var("DUMP") {
        let k = b.readings.channels();
        let mut text = String::new();
        for (i, t) in b.readings.t().iter().enumerate() {
            text.push_str(&format!("{t}"));
            for v in &b.readings.values()[i * k..(i + 1) * k] {
                text.push_str(&format!(",{v}"));
            }
            text.push('\n');
        }
        std::fs::write(path, text).unwrap();
    }
    if std::env::var("TRACE").is_ok() {
        for i in (0..b.truth.t.len()).step_by(40) {
            println!(
                "t {:.4} w {:?} truth {:?}",
                b.truth.t[i],
                rec.kinematics.omega[i].as_slice(),
                b.truth.omega[i].as_slice()
            );
        }
    }
}
