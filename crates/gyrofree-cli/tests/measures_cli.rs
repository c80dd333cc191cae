//! `gyrofree metrics` options and `gyrofree filter` as a user calls them: the JSON keys of the
//! reference conventions, records that were not reconstructed (ω only, |a| only), notes and
//! warnings, and the filter against the `reconstruct --cfc` path and its −3 dB point.

mod common;
use common::*;

use std::path::Path;
use std::process::Output;

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The demo's files (truth.csv, data.csv, array.json, kin_fused.csv).
fn demo(d: &Path) {
    let o = run(&["demo", "--out-dir", s(d)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn metrics_json_carries_the_conventions_and_the_new_measures() {
    let d = tmp("json");
    demo(&d);
    let truth = d.join("truth.csv");
    let v = json(&run(&["metrics", s(&truth), "--json"]));
    assert_eq!(v["damage_convention"], "reference");
    assert_eq!(v["bric_constants"], "mps");
    assert_eq!(v["hic_interpolated"], false);
    for key in [
        "clip3ms_g",
        "clip3ms_continuous_g",
        "damage",
        "bric",
        "hic15",
    ] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key}: {v}");
    }
    assert!(v["clip3ms_g"].as_f64() >= v["clip3ms_continuous_g"].as_f64());
    assert!(v["clip3ms_g"].as_f64() <= v["pla_g"].as_f64());
    let as_is = json(&run(&[
        "metrics",
        s(&truth),
        "--json",
        "--damage-convention",
        "as-is",
    ]));
    assert_eq!(as_is["damage_convention"], "as-is");
    assert_ne!(as_is["damage"], v["damage"]);
    let avg = json(&run(&["metrics", s(&truth), "--json", "--bric", "average"]));
    assert_eq!(avg["bric_constants"], "average");
    assert_eq!(
        avg["bric_critical"],
        serde_json::json!([66.25, 56.45, 42.87])
    );
    let custom = json(&run(&[
        "metrics",
        s(&truth),
        "--json",
        "--bric-critical",
        "30,40,50",
    ]));
    assert_eq!(custom["bric_constants"], "custom");
    assert_eq!(
        custom["bric_critical"],
        serde_json::json!([30.0, 40.0, 50.0])
    );
    let windows = json(&run(&[
        "metrics",
        s(&truth),
        "--json",
        "--hic-window",
        "8",
        "--hic-window",
        "3",
        "--hic-interpolate",
        "--damage-window",
        "0.01,0.05",
    ]));
    for key in ["hic8", "hic8_t1", "hic8_t2", "hic3", "hic3_t1", "hic3_t2"] {
        assert!(windows[key].as_f64().is_some(), "{key}: {windows}");
    }
    assert!(windows["hic8"].as_f64() <= windows["hic15"].as_f64());
    assert_eq!(windows["hic_interpolated"], true);
    assert_eq!(windows["damage_window"], serde_json::json!([0.01, 0.05]));
    // The interpolated HIC is never below the sample-point one.
    assert!(windows["hic15"].as_f64() >= v["hic15"].as_f64());
    // Bad option values are usage errors naming the flag.
    for bad in [
        vec!["--bric-critical", "1,0,2"],
        vec!["--damage-window", "0.05,0.01"],
        vec!["--hic-window", "0"],
        vec!["--damage-convention", "upside-down"],
    ] {
        let mut args = vec!["metrics", s(&truth)];
        args.extend(bad.iter().copied());
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(bad[0]),
            "{bad:?}"
        );
    }
}

#[test]
fn metrics_of_records_that_were_not_reconstructed() {
    let d = tmp("partial");
    demo(&d);
    let truth = std::fs::read_to_string(d.join("truth.csv")).unwrap();
    let rows: Vec<Vec<&str>> = truth.lines().map(|l| l.split(',').collect()).collect();
    // A gyroscope's record: t and ω only.
    let gyro: String = rows
        .iter()
        .map(|r| format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]))
        .collect();
    std::fs::write(d.join("gyro.csv"), gyro).unwrap();
    let v = json(&run(&["metrics", s(&d.join("gyro.csv")), "--json"]));
    for key in ["pla_g", "hic15", "hic36", "clip3ms_g"] {
        assert!(v[key].is_null(), "{key}: {v}");
    }
    assert!(v["prv"].as_f64().is_some() && v["bric"].as_f64().is_some());
    assert!(v["pra"].as_f64().is_some() && v["damage"].as_f64().is_some());
    assert!(
        v["alpha_source"].as_str().unwrap().contains("CFC 180"),
        "{v}"
    );
    let full = json(&run(&["metrics", s(&d.join("truth.csv")), "--json"]));
    assert_eq!(v["prv"], full["prv"]);
    assert_eq!(v["bric"], full["bric"]);
    // α derived from a CFC 180 ω: close to the true α of this smooth impact.
    let (pra, pra_true) = (v["pra"].as_f64().unwrap(), full["pra"].as_f64().unwrap());
    assert!(
        (pra - pra_true).abs() < 0.1 * pra_true,
        "{pra} vs {pra_true}"
    );
    let table = run(&["metrics", s(&d.join("gyro.csv"))]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains('–'), "{text}");
    // |a| only: PLA, HIC and the clip; no ω or α measures.
    let mag: String = rows
        .iter()
        .map(|r| format!("{},{}\n", r[0], r[14]))
        .collect();
    std::fs::write(d.join("mag.csv"), mag).unwrap();
    let m = json(&run(&["metrics", s(&d.join("mag.csv")), "--json"]));
    assert_eq!(m["pla_g"], full["pla_g"]);
    assert_eq!(m["hic15"], full["hic15"]);
    assert!(m["prv"].is_null() && m["bric"].is_null() && m["damage"].is_null());
    // A group with a missing component names it.
    let broken: String = rows
        .iter()
        .map(|r| format!("{},{},{}\n", r[0], r[1], r[2]))
        .collect();
    std::fs::write(d.join("broken.csv"), broken).unwrap();
    let o = run(&["metrics", s(&d.join("broken.csv"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("\"omega_z\""));
}

#[test]
fn short_records_are_noted_and_coarse_ones_warned() {
    let d = tmp("short");
    demo(&d);
    let truth = std::fs::read_to_string(d.join("truth.csv")).unwrap();
    // The first 10 ms at 20 kHz: shorter than both HIC windows.
    let short: String = truth.lines().take(202).map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("short.csv"), short).unwrap();
    let v = json(&run(&["metrics", s(&d.join("short.csv")), "--json"]));
    assert!(
        v["hic15_note"]
            .as_str()
            .unwrap()
            .contains("shorter than the 15 ms window"),
        "{v}"
    );
    assert!(v["hic36_note"].as_str().is_some());
    // Every 4th row: 0.2 ms sampling draws the HIC warning, unless interpolated.
    let coarse: String = truth
        .lines()
        .enumerate()
        .filter(|(i, _)| *i == 0 || i % 4 == 1)
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    std::fs::write(d.join("coarse.csv"), coarse).unwrap();
    let o = run(&["metrics", s(&d.join("coarse.csv"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("warning") && err.contains("--hic-interpolate"),
        "{err}"
    );
    let o = run(&["metrics", s(&d.join("coarse.csv")), "--hic-interpolate"]);
    assert!(o.status.success() && o.stderr.is_empty());
}

#[test]
fn filter_equals_the_reconstruct_cfc_path_and_has_its_minus_3db_point() {
    let d = tmp("filter");
    demo(&d);
    // gyrofree filter on the raw channels, then reconstruct, equals reconstruct --cfc.
    let filtered = d.join("data_cfc.csv");
    let o = run(&[
        "filter",
        "--cfc",
        "600",
        "--data",
        s(&d.join("data.csv")),
        "--out",
        s(&filtered),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let raw = std::fs::read_to_string(d.join("data.csv")).unwrap();
    let out = std::fs::read_to_string(&filtered).unwrap();
    assert_eq!(raw.lines().count(), out.lines().count());
    assert_eq!(raw.lines().next(), out.lines().next());
    let a = d.join("via_filter.csv");
    let b = d.join("via_cfc.csv");
    let array = d.join("array.json");
    assert!(
        run(&[
            "reconstruct",
            "--array",
            s(&array),
            "--data",
            s(&filtered),
            "--out",
            s(&a),
            // The channels reach reconstruct filtered: declared, they are modelled as
            // `--cfc` models its own filtering.
            "--input-cfc",
            "600"
        ])
        .status
        .success()
    );
    assert!(
        run(&[
            "reconstruct",
            "--array",
            s(&array),
            "--data",
            s(&d.join("data.csv")),
            "--out",
            s(&b),
            "--cfc",
            "600"
        ])
        .status
        .success()
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // --columns: only those change; the clipped flags (an integer column) stay as written.
    let one = d.join("one.csv");
    assert!(
        run(&[
            "filter",
            "--cfc",
            "60",
            "--data",
            s(&d.join("data.csv")),
            "--out",
            s(&one),
            "--columns",
            "s0_x"
        ])
        .status
        .success()
    );
    let one = std::fs::read_to_string(&one).unwrap();
    for (r, f) in raw.lines().zip(one.lines()).skip(1) {
        let (r, f): (Vec<&str>, Vec<&str>) = (r.split(',').collect(), f.split(',').collect());
        assert_eq!(r[0], f[0]);
        assert_eq!(r[2..], f[2..]);
    }
    // A sine at the design's −3 dB frequency comes out at 10^(−3/20) of its amplitude.
    let fs = 10_000.0;
    let f3 = gyrofree::metrics::filter::minus_3db_frequency(
        gyrofree::metrics::filter::Cfc::Cfc180,
        1.0 / fs,
    );
    let mut text = String::from("t,x\n");
    for i in 0..20_000 {
        let t = f64::from(i) / fs;
        text.push_str(&format!(
            "{t},{}\n",
            (2.0 * std::f64::consts::PI * f3 * t).sin()
        ));
    }
    std::fs::write(d.join("sine.csv"), text).unwrap();
    let o = run(&[
        "filter",
        "--cfc",
        "180",
        "--data",
        s(&d.join("sine.csv")),
        "--out",
        s(&d.join("sine_f.csv")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let peak = std::fs::read_to_string(d.join("sine_f.csv"))
        .unwrap()
        .lines()
        .skip(5000)
        .take(10_000)
        .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    let want = 10f64.powf(-3.0 / 20.0);
    assert!(
        (peak - want).abs() < 0.005 * want,
        "{peak} vs {want} at {f3} Hz"
    );
    // Non-uniform times name the line.
    std::fs::write(
        d.join("jitter.csv"),
        "t,x\n0,1\n0.001,2\n# c\n0.0025,3\n0.003,4\n",
    )
    .unwrap();
    let o = run(&[
        "filter",
        "--cfc",
        "60",
        "--data",
        s(&d.join("jitter.csv")),
        "--out",
        s(&d.join("j.csv")),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("jitter.csv") && err.contains("line 5"),
        "{err}"
    );
    // The output naming the input is refused.
    let o = run(&[
        "filter",
        "--cfc",
        "60",
        "--data",
        s(&d.join("jitter.csv")),
        "--out",
        s(&d.join("jitter.csv")),
    ]);
    assert_eq!(o.status.code(), Some(2));
}
