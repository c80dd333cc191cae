//! The real `gyrofree` binary on the fixtures and on bad inputs: exit codes (0 / 2), one clear line
//! on stderr naming the file and line/column/field, and no output file left behind on failure.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::Output;

/// Asserts exit code 2, exactly one line on stderr containing every `want`, and no file in `dir`
/// other than the `keep` ones.
fn assert_bad(out: &Output, want: &[&str], dir: &Path, keep: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "more than one line: {err}"
    );
    for w in want {
        assert!(err.contains(w), "stderr {err:?} lacks {w:?}");
    }
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            keep.contains(&name.as_str()),
            "left behind: {name} (stderr {err})"
        );
    }
}

#[test]
fn demo_runs_and_prints_the_table() {
    let out = run(&["demo"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for w in [
        "PLA [g]",
        "PRV [rad/s]",
        "PRA [rad/s²]",
        "truth",
        "fused",
        "integrate",
        "sqrt",
    ] {
        assert!(text.contains(w), "{w} missing from\n{text}");
    }
}

/// Every `value ± sd` the demo prints for the measures covers the truth within 3 sd, for every
/// method (#41: the square root's DAMAGE was 10 sd off and its BrIC 3, the channels' biases
/// left out of its draws).
#[test]
fn the_demos_figures_cover_the_truth() {
    let out = run(&["demo"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let table: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.contains("estimates ± one standard deviation"))
        .skip(2)
        .take(4)
        .collect();
    // Each row: its name, then per measure `value` or `value ± sd`.
    let parse = |line: &str| -> (String, Vec<(f64, Option<f64>)>) {
        let mut tokens = line.split_whitespace();
        let name = tokens.next().unwrap().to_owned();
        let mut cells = Vec::new();
        let rest: Vec<&str> = tokens.collect();
        let mut i = 0;
        while i < rest.len() {
            let v: f64 = rest[i].parse().unwrap();
            if rest.get(i + 1) == Some(&"±") {
                cells.push((v, Some(rest[i + 2].parse().unwrap())));
                i += 3;
            } else {
                cells.push((v, None));
                i += 1;
            }
        }
        (name, cells)
    };
    let (name, truth) = parse(table[0]);
    assert_eq!(name, "truth", "{text}");
    let mut checked = 0;
    for line in &table[1..] {
        let (method, cells) = parse(line);
        assert_eq!(cells.len(), truth.len(), "{line}");
        for (k, ((v, sd), (t, _))) in cells.iter().zip(&truth).enumerate() {
            if let Some(sd) = sd {
                assert!(
                    (v - t).abs() <= 3.0 * sd.max(1e-12),
                    "{method} measure {k}: {v} ± {sd} against the truth {t}\n{text}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "{checked} figures\n{text}");
}

#[test]
fn demo_out_dir_lets_every_step_be_rerun() {
    let d = tmp("demo");
    let out = run(&["demo", "--out-dir", s(&d)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "scenario.json",
        "array.json",
        "data.csv",
        "truth.csv",
        "kin_fused.csv",
        "kin_integrate.csv",
        "kin_sqrt.csv",
    ] {
        assert!(d.join(f).exists(), "{f}");
    }
    let out = run(&[
        "simulate",
        "--scenario",
        s(&d.join("scenario.json")),
        "--array",
        s(&d.join("array.json")),
        "--data",
        s(&d.join("data2.csv")),
        "--truth",
        s(&d.join("truth2.csv")),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(d.join("data.csv")).unwrap(),
        std::fs::read(d.join("data2.csv")).unwrap()
    );
    assert_eq!(
        std::fs::read(d.join("truth.csv")).unwrap(),
        std::fs::read(d.join("truth2.csv")).unwrap()
    );
    for m in ["fused", "integrate", "sqrt"] {
        let k = d.join(format!("k_{m}.csv"));
        let out = run(&[
            "reconstruct",
            "--array",
            s(&d.join("array.json")),
            "--data",
            s(&d.join("data.csv")),
            "--out",
            s(&k),
            "--method",
            m,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            std::fs::read(&k).unwrap(),
            std::fs::read(d.join(format!("kin_{m}.csv"))).unwrap(),
            "{m}"
        );
    }
    let out = run(&[
        "compare",
        s(&d.join("kin_fused.csv")),
        s(&d.join("truth.csv")),
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The figures as computed here from the two files (peak error norm over peak true norm;
    // the largest angle between the orientations, 2 atan2(|vec(q̄ q_true)|, |w|)): `compare`
    // must give them, and the fused estimate on the noisy demo impact is within 2 % (ω), 3 %
    // (α), 2 % (specific force) and 10 mrad of the truth.
    let read = |p: &std::path::Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (est, truth) = (read(&d.join("kin_fused.csv")), read(&d.join("truth.csv")));
    assert_eq!(est.len(), truth.len());
    let norm =
        |r: &[f64], c: usize| (r[c] * r[c] + r[c + 1] * r[c + 1] + r[c + 2] * r[c + 2]).sqrt();
    let ratio = |c: usize| {
        let (mut err, mut peak) = (0.0f64, 0.0f64);
        for (e, t) in est.iter().zip(&truth) {
            let d: Vec<f64> = (0..3).map(|i| e[c + i] - t[c + i]).collect();
            err = err.max(norm(&d, 0));
            peak = peak.max(norm(t, c));
        }
        err / peak
    };
    let angle = est
        .iter()
        .zip(&truth)
        .map(|(e, t)| {
            // conj(q_e) · q_t, q = (w, x, y, z) at columns 7..11.
            let (a, b) = (&e[7..11], &t[7..11]);
            let w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
            let x = a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
            let y = a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1];
            let z = a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0];
            2.0 * (x * x + y * y + z * z).sqrt().atan2(w.abs())
        })
        .fold(0.0, f64::max);
    for (key, want, bound) in [
        ("omega", ratio(1), 0.02),
        ("alpha", ratio(4), 0.03),
        ("acc", ratio(11), 0.02),
        ("orientation_rad", angle, 0.01),
    ] {
        let got = v[key].as_f64().unwrap_or(f64::NAN);
        assert!(
            (got - want).abs() <= 1e-9 * want.max(1e-12),
            "{key}: compare {got}, the files {want}"
        );
        assert!(got <= bound, "{key}: {got} > {bound}");
    }
}

#[test]
fn kinematics_file_has_the_contract_header() {
    let d = tmp("header");
    let out = run(&[
        "simulate",
        "--scenario",
        s(&fixture("scenarios/torque-free-spin.json")),
        "--array",
        s(&fixture("arrays/helmet-six-triad.json")),
        "--data",
        s(&d.join("data.csv")),
        "--truth",
        s(&d.join("truth.csv")),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let k = d.join("kin.csv");
    let out = run(&[
        "reconstruct",
        "--array",
        s(&fixture("arrays/helmet-six-triad.json")),
        "--data",
        s(&d.join("data.csv")),
        "--out",
        s(&k),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&k).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag"), "{header}");
    // First sample: Q = I, q_w ≥ 0 everywhere.
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(&first[7..11], &[1.0, 0.0, 0.0, 0.0]);
    for l in text.lines().skip(1) {
        let qw: f64 = l.split(',').nth(7).unwrap().parse().unwrap();
        assert!(qw >= 0.0);
    }
    let truth = std::fs::read_to_string(d.join("truth.csv")).unwrap();
    assert!(truth.starts_with("t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag"));
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_data_files_fail_cleanly() {
    let d = tmp("bad-data");
    let array = fixture("arrays/mouthguard-tetra.json");
    let data = d.join("good.csv");
    assert!(
        run(&[
            "simulate",
            "--scenario",
            s(&fixture("scenarios/helmet-impact.json")),
            "--array",
            s(&array),
            "--data",
            s(&data)
        ])
        .status
        .success()
    );
    let good = std::fs::read_to_string(&data).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let edit = |line: usize, f: &dyn Fn(&str) -> String| -> String {
        lines
            .iter()
            .enumerate()
            .map(|(i, l)| if i + 1 == line { f(l) } else { (*l).to_owned() })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    let set = |i: usize, v: &'static str| {
        move |l: &str| {
            let mut f: Vec<&str> = l.split(',').collect();
            f[i] = v;
            f.join(",")
        }
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "missing.csv",
            edit(1, &|l| l.replace("s2_y", "s2_q")),
            vec!["missing.csv: line 1, column \"s2_y\": missing column"],
        ),
        (
            "unparsable.csv",
            edit(40, &set(5, "1.2.3")),
            vec!["unparsable.csv: line 40, column \"s1_y\": cannot parse \"1.2.3\""],
        ),
        (
            "nonfinite.csv",
            edit(41, &set(2, "nan")),
            vec!["nonfinite.csv: line 41, column \"s0_y\"", "not finite"],
        ),
        (
            "time.csv",
            edit(50, &set(0, "0.001")),
            vec!["time.csv: line 50, column \"t\": time 0.001 does not increase"],
        ),
        (
            "short.csv",
            edit(60, &|l| l.split(',').take(4).collect::<Vec<_>>().join(",")),
            vec!["short.csv: line 60", "row has 4 fields"],
        ),
        (
            "empty.csv",
            String::new(),
            vec!["empty.csv: line 1", "no header"],
        ),
        (
            "tiny.csv",
            lines[..4].join("\n") + "\n",
            vec!["tiny.csv", "at least 8"],
        ),
    ];
    for (name, text, want) in cases {
        let input = write(&d, name, &text);
        let out_path = d.join("out.csv");
        // What the folder holds before the run: anything else after it (the output, a
        // temporary file) was left behind.
        let keep: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        let out = reconstruct(&array, &input, &out_path, &[]);
        let keep: Vec<&str> = keep.iter().map(String::as_str).collect();
        assert_bad(&out, &want, &d, &keep);
    }
}

#[test]
fn bad_arrays_scenarios_and_usage_fail_cleanly() {
    let d = tmp("bad-json");
    let good_array = std::fs::read_to_string(fixture("arrays/mouthguard-tetra.json")).unwrap();
    let good_scenario = std::fs::read_to_string(fixture("scenarios/helmet-impact.json")).unwrap();
    let coplanar = r#"{"sensors":[
        {"name":"a","position":[0,0,0],"axes":[[1,0,0],[0,1,0],[0,0,1]]},
        {"name":"b","position":[0.03,0,0],"axes":[[1,0,0],[0,1,0],[0,0,1]]},
        {"name":"c","position":[0,0.03,0],"axes":[[1,0,0],[0,1,0],[0,0,1]]},
        {"name":"d","position":[0.03,0.03,0],"axes":[[1,0,0],[0,1,0],[0,0,1]]}]}"#;
    let arrays = [
        (
            "unknown.json",
            good_array.replacen("\"name\"", "\"nmae\"", 1),
            vec!["unknown.json: line", "unknown field `nmae`"],
        ),
        (
            "unit.json",
            good_array.replace("\"m/s^2\"", "\"furlong\""),
            vec![
                "unit.json: line ",
                "acceleration_unit: unknown unit \"furlong\"",
            ],
        ),
        (
            "coplanar.json",
            coplanar.to_owned(),
            vec![
                "coplanar.json: array cannot determine P and q",
                "singular values",
            ],
        ),
        (
            // The 3-2-2-2 package with one arm sensor missing: α_x is no longer observable.
            "nine.json",
            r#"{"sensors":[
              {"name":"o","position":[0,0,0],"axes":[[1,0,0],[0,1,0],[0,0,1]]},
              {"name":"x","position":[0.05,0,0],"axes":[[0,1,0],[0,0,1]]},
              {"name":"y","position":[0,0.05,0],"axes":[[1,0,0],[0,0,1]]},
              {"name":"z","position":[0,0,0.05],"axes":[[1,0,0]]}]}"#
                .to_owned(),
            vec!["nine.json: 8 channels", "observable: alpha [y z]"],
        ),
    ];
    let data = write(&d, "data.csv", "t,s0_x\n0,1\n");
    for (name, text, want) in arrays {
        let a = write(&d, name, &text);
        let out = run(&[
            "reconstruct",
            "--array",
            s(&a),
            "--data",
            s(&data),
            "--out",
            s(&d.join("out.csv")),
        ]);
        let keep = [
            "data.csv",
            "unknown.json",
            "unit.json",
            "coplanar.json",
            "nine.json",
        ];
        assert_bad(&out, &want, &d, &keep);
    }
    let scenarios = [
        (
            "spd.json",
            good_scenario.replacen("0.016,", "-0.016,", 1),
            vec!["spd.json: body.inertia: not positive definite"],
        ),
        (
            "step.json",
            good_scenario.replace("\"time_step\": 1e-06", "\"time_step\": 3e-06"),
            vec!["step.json: time_step"],
        ),
        (
            "field.json",
            good_scenario.replacen("\"gravity\"", "\"gravty\"", 1),
            vec!["field.json: line", "unknown field `gravty`"],
        ),
    ];
    for (name, text, want) in scenarios {
        assert!(text != good_scenario, "{name}: the edit did not apply");
        let sc = write(&d, name, &text);
        let out = run(&[
            "simulate",
            "--scenario",
            s(&sc),
            "--array",
            s(&fixture("arrays/mouthguard-tetra.json")),
            "--data",
            s(&d.join("o.csv")),
            "--truth",
            s(&d.join("t.csv")),
        ]);
        let keep = [
            "data.csv",
            "unknown.json",
            "unit.json",
            "coplanar.json",
            "nine.json",
            "spd.json",
            "step.json",
            "field.json",
        ];
        assert_bad(&out, &want, &d, &keep);
    }
    let usage: [(&[&str], &str); 6] = [
        (
            &[
                "reconstruct",
                "--array",
                "a.json",
                "--data",
                "d.csv",
                "--out",
                "k.csv",
                "--method",
                "magic",
            ],
            "invalid value 'magic' for '--method <METHOD>' [possible values: fused, integrate, sqrt]",
        ),
        (
            &[
                "reconstruct",
                "--array",
                "a.json",
                "--data",
                "d.csv",
                "--out",
                "k.csv",
                "--omega0",
                "1,2",
            ],
            "WX,WY,WZ",
        ),
        (
            &[
                "reconstruct",
                "--array",
                "/nonexistent/a.json",
                "--data",
                "d.csv",
                "--out",
                "k.csv",
            ],
            "/nonexistent/a.json",
        ),
        (&["frobnicate"], "frobnicate"),
        (&["reconstruct", "--data", "d.csv"], "--out"),
        (
            &["reconstruct", "--data", "d.csv", "--out", "k.csv"],
            "--array is needed",
        ),
    ];
    for (args, want) in usage {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    for sub in [
        "demo",
        "simulate",
        "reconstruct",
        "compare",
        "metrics",
        "field",
    ] {
        let out = run(&[sub, "--help"]);
        assert!(
            out.status.success() && !out.stdout.is_empty(),
            "{sub} --help"
        );
    }
}

#[test]
fn omega0_is_used_by_integrate() {
    let d = tmp("omega0");
    let array = fixture("arrays/helmet-six-triad.json");
    let data = d.join("data.csv");
    let truth = d.join("truth.csv");
    assert!(
        run(&[
            "simulate",
            "--scenario",
            s(&fixture("scenarios/torque-free-spin.json")),
            "--array",
            s(&array),
            "--data",
            s(&data),
            "--truth",
            s(&truth)
        ])
        .status
        .success()
    );
    let k = d.join("k.csv");
    let out = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&k),
        "--method",
        "integrate",
        "--omega0",
        "20,5,-30",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run(&["compare", s(&k), s(&truth)]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["omega"].as_f64().unwrap() < 1e-6, "{v}");
}

#[test]
fn metrics_json_has_the_contract_keys_and_cfc_options_work() {
    let d = tmp("metrics");
    assert!(run(&["demo", "--out-dir", s(&d)]).status.success());
    let out = run(&["metrics", s(&d.join("truth.csv")), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "pla_g", "pla_time", "prv", "prv_time", "pra", "pra_time", "hic15", "hic15_t1", "hic15_t2",
        "hic36", "hic36_t1", "hic36_t2", "bric", "damage",
    ] {
        let x = v[key].as_f64().unwrap_or(f64::NAN);
        assert!(x.is_finite(), "{key}: {v}");
    }
    assert_eq!(v["bric_constants"], "mps");
    let pla = v["pla_g"].as_f64().unwrap();
    assert!((50.0..100.0).contains(&pla), "{pla}");
    let out = run(&[
        "metrics",
        s(&d.join("truth.csv")),
        "--bric",
        "csdm",
        "--json",
    ]);
    let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(w["bric_constants"], "csdm");
    assert_ne!(w["bric"], v["bric"]);
    let out = run(&["metrics", s(&d.join("truth.csv"))]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("HIC15") && text.contains("DAMAGE") && text.contains("MPS"),
        "{text}"
    );
    // Filtering before and after reconstruction.
    let k = d.join("kf.csv");
    let out = run(&[
        "reconstruct",
        "--array",
        s(&d.join("array.json")),
        "--data",
        s(&d.join("data.csv")),
        "--out",
        s(&k),
        "--cfc",
        "1000",
        "--output-cfc",
        "600",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run(&["compare", s(&k), s(&d.join("truth.csv"))]);
    let c: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(c["omega"].as_f64().unwrap() < 0.02, "{c}");
    let out = run(&[
        "reconstruct",
        "--array",
        s(&d.join("array.json")),
        "--data",
        s(&d.join("data.csv")),
        "--out",
        s(&k),
        "--cfc",
        "100",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("channel frequency class"));
    let out = run(&["metrics", s(&d.join("nonexistent.csv"))]);
    assert_eq!(out.status.code(), Some(2));
    // The demo prints the measures.
    let out = run(&["demo"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("HIC15") && text.contains("BrIC") && text.contains("DAMAGE"),
        "{text}"
    );
}

#[test]
fn field_writes_vtk_and_csv_and_rejects_bad_meshes() {
    let d = tmp("field");
    assert!(run(&["demo", "--out-dir", s(&d)]).status.success());
    let obj = d.join("head.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 30 0 0\nv 0 30 0\nv -65 0 45\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let vtk = d.join("head-peak.vtk");
    let out = run(&[
        "field",
        "--array",
        s(&d.join("array.json")),
        "--data",
        s(&d.join("data.csv")),
        "--points",
        s(&obj),
        "--out",
        s(&vtk),
        "--unit",
        "mm",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&vtk).unwrap();
    for w in [
        "DATASET POLYDATA",
        "POINTS 4 double",
        "POLYGONS 2 8",
        "POINT_DATA 4",
        "SCALARS peak double 1",
        "SCALARS t_peak double 1",
    ] {
        assert!(text.contains(w), "{w} missing:\n{text}");
    }
    let csv = d.join("head-peak.csv");
    let out = run(&[
        "field",
        "--array",
        s(&d.join("array.json")),
        "--data",
        s(&d.join("data.csv")),
        "--points",
        s(&obj),
        "--out",
        s(&csv),
        "--unit",
        "mm",
    ]);
    assert!(out.status.success());
    let rows: Vec<String> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(rows[0], "x,y,z,peak,t_peak");
    // The reference point (−65, 0, 45) mm: its peak is the fused PLA of the demo.
    let last: Vec<f64> = rows[4].split(',').map(|x| x.parse().unwrap()).collect();
    let kin = std::fs::read_to_string(d.join("kin_fused.csv")).unwrap();
    let pla = kin
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(14).unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!((last[3] - pla).abs() < 1e-9 * pla, "{} vs {pla}", last[3]);
    // Bad mesh, bad output type, and a free-falling record with --gravity-removed.
    let bad = d.join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    let (array, data, o_vtk, o_txt) = (
        d.join("array.json"),
        d.join("data.csv"),
        d.join("o.vtk"),
        d.join("o.txt"),
    );
    let before: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    for (args, want) in [
        (
            vec!["--points", s(&bad), "--out", s(&o_vtk)],
            "bad.obj: line 2: face index 2 out of range",
        ),
        (
            vec!["--points", s(&obj), "--out", s(&o_txt)],
            "must end in .vtk or .csv",
        ),
        (
            vec!["--points", s(&obj), "--out", s(&o_vtk), "--gravity-removed"],
            "at rest over the first 10 ms",
        ),
    ] {
        let mut full = vec!["field", "--array", s(&array), "--data", s(&data)];
        full.extend(args);
        let out = run(&full);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "{err:?} lacks {want:?}");
    }
    let after: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(before.len(), after.len(), "an output was left behind");
}

/// `--uncertainty` as a user calls it: `reconstruct` appends the nine `_sd` columns after
/// `quality`, positive and finite; `metrics` on that file warns that it cannot give the measures'
/// figures; `batch` adds the seven `<measure>_sd` columns after `damage` (CSV and JSON); an ISO-MME
/// output says the sd go to CSV only.
#[test]
fn uncertainty_columns_as_a_user_gets_them() {
    let d = tmp("uncertainty");
    let demo = d.join("demo");
    assert!(run(&["demo", "--out-dir", s(&demo)]).status.success());
    let (array, data) = (demo.join("array.json"), demo.join("data.csv"));
    let kin = d.join("k.csv");
    let o = reconstruct(&array, &data, &kin, &["--uncertainty", "--quality"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&kin).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let want: Vec<String> = ["omega", "alpha", "acc"]
        .iter()
        .flat_map(|q| ["x", "y", "z"].map(|a| format!("{q}_{a}_sd")))
        .collect();
    assert_eq!(header[15], "quality");
    assert_eq!(
        header[16..].to_vec(),
        want.iter().map(String::as_str).collect::<Vec<_>>()
    );
    for line in text.lines().skip(1) {
        for v in line.split(',').skip(16) {
            let x: f64 = v.parse().unwrap();
            assert!(x.is_finite() && x > 0.0, "{line}");
        }
    }
    let o = run(&["metrics", s(&kin)]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("_sd columns"), "{}", stderr(&o));
    let sd_keys = [
        "pla_g_sd",
        "prv_sd",
        "pra_sd",
        "hic15_sd",
        "hic36_sd",
        "bric_sd",
        "damage_sd",
    ];
    for ext in ["csv", "json"] {
        let out = d.join(format!("b.{ext}"));
        let o = run(&[
            "batch",
            "--array",
            s(&array),
            "--out",
            s(&out),
            "--uncertainty",
            s(&data),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        if ext == "csv" {
            let cols: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            let at = cols.iter().position(|c| *c == "damage").unwrap();
            assert_eq!(cols[at + 1..at + 8].to_vec(), sd_keys);
        } else {
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            for k in sd_keys {
                assert!(v[0][k].as_f64().unwrap() > 0.0, "{k}: {v}");
            }
        }
    }
    let o = reconstruct(&array, &data, &d.join("k.mme"), &["--uncertainty"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("CSV outputs only"), "{}", stderr(&o));
}
