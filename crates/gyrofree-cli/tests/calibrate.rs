//! `gyrofree calibrate` as a user runs it: records simulated with a "true" array file whose
//! sensors are turned, shifted and have gains and offsets (simulate writes them raw), calibrated
//! from the nominal file; the calibrated file reads them back as the true one does.

mod common;
use common::{fixture, run, simulate, tmp};
use std::path::{Path, PathBuf};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The nominal mouthguard array with its sensors turned, shifted, and gains and offsets set.
fn true_array(d: &Path) -> PathBuf {
    let nominal = std::fs::read_to_string(fixture("arrays/mouthguard-tetra.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&nominal).unwrap();
    let turns = [
        [1.0, -0.5, 0.3],
        [-0.4, 1.2, 0.6],
        [0.8, 0.9, -1.1],
        [-1.0, 0.2, 0.7],
    ];
    for (i, sensor) in v["sensors"].as_array_mut().unwrap().iter_mut().enumerate() {
        let r = turns[i].map(|x: f64| x * 1.5f64.to_radians());
        let axes: Vec<[f64; 3]> = serde_json::from_value(sensor["axes"].clone()).unwrap();
        let turned: Vec<[f64; 3]> = axes.iter().map(|a| rotate(&r, a)).collect();
        sensor["axes"] = serde_json::to_value(turned).unwrap();
        let mut p: [f64; 3] = serde_json::from_value(sensor["position"].clone()).unwrap();
        p[i % 3] += if i % 2 == 0 { 0.8e-3 } else { -0.8e-3 };
        sensor["position"] = serde_json::to_value(p).unwrap();
        sensor["gain"] = serde_json::json!([1.02, 0.985, 1.01]);
        sensor["offset"] = serde_json::json!([0.3, -0.25, 0.1 * i as f64]);
    }
    let p = d.join("true.json");
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    p
}

/// `exp(hat(r)) a`.
fn rotate(r: &[f64; 3], a: &[f64; 3]) -> [f64; 3] {
    let th = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let k = [r[0] / th, r[1] / th, r[2] / th];
    let dot = k[0] * a[0] + k[1] * a[1] + k[2] * a[2];
    let cross = [
        k[1] * a[2] - k[2] * a[1],
        k[2] * a[0] - k[0] * a[2],
        k[0] * a[1] - k[1] * a[0],
    ];
    let (s, c) = th.sin_cos();
    std::array::from_fn(|i| a[i] * c + cross[i] * s + k[i] * dot * (1.0 - c))
}

/// A body held at rest (a constant supporting force) in orientation `q` for 0.5 s at 1 kHz.
fn rest_scenario(d: &Path, i: usize, q: [f64; 4]) -> PathBuf {
    let text = format!(
        r#"{{"body": {{"mass": 2.0, "inertia": [[0.01,0,0],[0,0.012,0],[0,0,0.014]], "center_of_mass": [0,0,0]}},
        "initial": {{"omega": [0,0,0], "velocity": [0,0,0], "orientation": [{},{},{},{}]}},
        "gravity": [0,0,-9.80665], "duration": 0.5, "time_step": 1e-4, "sample_rate": 1000,
        "loads": [{{"kind": "force", "frame": "space", "shape": "rectangle", "start": 0.0, "duration": 1.0, "peak": [0,0,19.6133]}}],
        "sensor_errors": {{"noise_std": 0.05, "seed": {}}}}}"#,
        q[0],
        q[1],
        q[2],
        q[3],
        i + 1
    );
    let p = d.join(format!("rest{i}.json"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn calibrate_from_simulated_rest_poses_and_a_tumble() {
    let d = tmp("calibrate");
    let truth = true_array(&d);
    let nominal = fixture("arrays/mouthguard-tetra.json");
    // Twelve orientations: the six axes up and down, and six tilted ones.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let qs = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [h, h, 0.0, 0.0],
        [h, -h, 0.0, 0.0],
        [h, 0.0, h, 0.0],
        [h, 0.0, -h, 0.0],
        [0.9, 0.3, 0.3, 0.1],
        [0.5, 0.5, 0.5, 0.5],
        [0.6, -0.2, 0.7, 0.3],
        [0.3, 0.8, -0.4, 0.3],
        [0.2, -0.3, 0.4, 0.84],
        [0.7, 0.1, -0.1, 0.7],
    ];
    let mut statics = Vec::new();
    for (i, q) in qs.iter().enumerate() {
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let sc = rest_scenario(&d, i, q.map(|x| x / n));
        let data = d.join(format!("rest{i}.csv"));
        simulate(&sc, &truth, &data);
        statics.push(data);
    }
    let tumble = d.join("tumble.csv");
    simulate(&fixture("scenarios/fast-tumble.json"), &truth, &tumble);
    let out = d.join("calibrated.json");
    let mut args = vec![
        "calibrate",
        "--array",
        s(&nominal),
        "--out",
        s(&out),
        "--json",
        "--dynamic",
        s(&tumble),
    ];
    for p in &statics {
        args.extend(["--static", s(p)]);
    }
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["rest_poses"], 12);
    assert!(
        report["undetermined"].as_array().unwrap().is_empty(),
        "{report}"
    );
    // Gains and offsets of the true file recovered.
    let cal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    for (cs, ts) in cal["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .zip(t["sensors"].as_array().unwrap())
    {
        for a in 0..3 {
            let (g, tg) = (
                cs["gain"][a].as_f64().unwrap(),
                ts["gain"][a].as_f64().unwrap(),
            );
            let (o, to) = (
                cs["offset"][a].as_f64().unwrap(),
                ts["offset"][a].as_f64().unwrap(),
            );
            assert!((g - tg).abs() < 5e-4, "gain {g} vs {tg}");
            assert!((o - to).abs() < 0.02, "offset {o} vs {to}");
        }
    }
    // The tumble read with the nominal file does not fit a rigid motion; with the calibrated one
    // it does (the report's figures, and reconstruct's warnings).
    let recs = report["records"].as_array().unwrap();
    let tumble_row = recs.iter().find(|r| r["kind"] == "dynamic").unwrap();
    let (before, after) = (
        tumble_row["figure_before"].as_f64().unwrap(),
        tumble_row["figure_after"].as_f64().unwrap(),
    );
    eprintln!("tumble figure: nominal {before:.2}, calibrated {after:.3}");
    assert!(before > 5.0 && after < 5.0, "{before} {after}");
    for (array, warns) in [(&nominal, true), (&out, false)] {
        let o = run(&[
            "reconstruct",
            "--array",
            s(array),
            "--data",
            s(&tumble),
            "--out",
            s(&d.join("k.csv")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(stderr(&o).contains("does not fit"), warns, "{}", stderr(&o));
    }
    // The table form prints the same calibration.
    let again = d.join("again.json");
    let mut args = vec!["calibrate", "--array", s(&nominal), "--out", s(&again)];
    for p in &statics {
        args.extend(["--static", s(p)]);
    }
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("12 rest poses") && table.contains("not determined: sensor positions"),
        "{table}"
    );
    // What the rest records did not determine is printed as nominal, never as ±NaN.
    assert!(!table.contains("NaN"), "{table}");
    assert!(table.contains("nominal"), "{table}");
    // Several files after one --static: the same array file, byte for byte.
    let once = d.join("once.json");
    let mut args = vec![
        "calibrate",
        "--array",
        s(&nominal),
        "--out",
        s(&once),
        "--static",
    ];
    args.extend(statics.iter().map(|p| s(p)));
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&once).unwrap(),
        std::fs::read(&again).unwrap(),
        "--static a b c and --static a --static b --static c differ"
    );
}

#[test]
fn bad_calibration_input_says_what_is_missing() {
    let d = tmp("calibrate-bad");
    let nominal = fixture("arrays/mouthguard-tetra.json");
    let out = d.join("c.json");
    // No record at all.
    let o = run(&["calibrate", "--array", s(&nominal), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no records: give --static"),
        "{}",
        stderr(&o)
    );
    // A record in motion only: no rest interval, naming the file.
    let moving = d.join("moving.csv");
    simulate(&fixture("scenarios/fast-tumble.json"), &nominal, &moving);
    let o = run(&[
        "calibrate",
        "--array",
        s(&nominal),
        "--static",
        s(&moving),
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("moving.csv") && e.contains("no rest interval"),
        "{e}"
    );
    // One orientation only.
    let rest = rest_scenario(&d, 0, [1.0, 0.0, 0.0, 0.0]);
    let data = d.join("rest.csv");
    simulate(&rest, &nominal, &data);
    let o = run(&[
        "calibrate",
        "--array",
        s(&nominal),
        "--static",
        s(&data),
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("at least 3 orientations"),
        "{}",
        stderr(&o)
    );
    // Records of another array.
    let other = d.join("other.csv");
    simulate(&rest, &fixture("arrays/helmet-six-triad.json"), &other);
    let o = run(&[
        "calibrate",
        "--array",
        s(&nominal),
        "--static",
        s(&other),
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("other.csv"), "{}", stderr(&o));
    assert!(!out.exists());
}
