//! `gyrofree check` as a user runs it (FORMATS.md "Checking a record"): the table and the JSON
//! keys, the faulty sensor and its fault, `--fixed-array` (the corrected file reads the record
//! as consistent; refused when nothing is identified), `--exclude` (left out, or refused when
//! the rest no longer determines the motion), and the batch summary's `suspect` column.

mod common;
use common::{fixture, run, s, simulate, stderr, tmp};
use std::path::{Path, PathBuf};

/// The helmet impact read by the mouthguard array, and the array file with two of sensor s1's
/// columns swapped.
fn record(name: &str) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let d = tmp(name);
    let right = fixture("arrays/mouthguard-tetra.json");
    let data = d.join("d.csv");
    simulate(&fixture("scenarios/helmet-impact.json"), &right, &data);
    let text = std::fs::read_to_string(&right).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["sensors"][1]["columns"] = serde_json::json!(["s1_y", "s1_x", "s1_z"]);
    let wrong = d.join("swapped.json");
    std::fs::write(&wrong, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    (d, right, wrong, data)
}

fn check_json(array: &Path, data: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["check", "--array", s(array), "--data", s(data), "--json"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn a_swapped_pair_is_found_named_and_fixed() {
    let (d, right, wrong, data) = record("swapped");
    // The right file: consistent, no fault anywhere.
    let good = check_json(&right, &data, &[]);
    assert_eq!(good["record"]["verdict"], "consistent", "{good}");
    assert!(good["record"]["figure"].as_f64().unwrap() <= 1.0);
    assert_eq!(good["record"]["threshold"], 1.0);
    assert_eq!(good["record"]["array"], "file");
    assert!(good["record"]["input_filter"].is_null());
    let sensors = good["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 4);
    for x in sensors {
        let keys: Vec<&str> = x.as_object().unwrap().keys().map(String::as_str).collect();
        for k in [
            "name",
            "channels",
            "noise",
            "step",
            "saturated",
            "figure_without",
            "fault",
        ] {
            assert!(keys.contains(&k), "{k} missing: {x}");
        }
        assert!(x["fault"].is_null(), "{x}");
        // The simulator's noise, 0.5 m/s², measured per channel.
        for n in x["noise"].as_array().unwrap() {
            let n = n.as_f64().unwrap();
            assert!((0.4..0.7).contains(&n), "{x}");
        }
    }
    // Two columns swapped: inconsistent, s1 blamed with the pair.
    let bad = check_json(&wrong, &data, &[]);
    assert_eq!(bad["record"]["verdict"], "inconsistent", "{bad}");
    let s1 = bad["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["name"] == "s1")
        .unwrap();
    assert!(s1["figure_without"].as_f64().unwrap() <= 1.0, "{s1}");
    assert_eq!(s1["fault"]["kind"], "swapped_axes", "{s1}");
    assert_eq!(s1["fault"]["channel"], "s1_y,s1_x", "{s1}");
    // The table names the fault and the verdict.
    let o = run(&["check", "--array", s(&wrong), "--data", s(&data)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("swapped_axes s1_y,s1_x"), "{table}");
    assert!(table.contains("verdict: inconsistent"), "{table}");
    // reconstruct names the sensor and the fault in its warning.
    let o = run(&[
        "reconstruct",
        "--array",
        s(&wrong),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("d.csv: sensor s1 does not fit the others: its channels s1_y,s1_x are swapped"),
        "{e}"
    );
    assert!(e.contains("gyrofree check gives the details"), "{e}");
    // The fixed file reads the record as consistent; nothing to fix is refused.
    let fixed = d.join("fixed.json");
    check_json(&wrong, &data, &["--fixed-array", s(&fixed)]);
    let again = check_json(&fixed, &data, &[]);
    assert_eq!(again["record"]["verdict"], "consistent", "{again}");
    let o = run(&[
        "check",
        "--array",
        s(&right),
        "--data",
        s(&data),
        "--fixed-array",
        s(&d.join("none.json")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("nothing in the array file"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("none.json").exists());
}

#[test]
fn exclude_leaves_a_sensor_out_or_says_why_it_cannot() {
    let (d, _right, wrong, data) = record("exclude");
    // Four triads less one do not determine α on their own: refused, nothing written.
    let out = d.join("k.csv");
    let o = run(&[
        "reconstruct",
        "--array",
        s(&wrong),
        "--data",
        s(&data),
        "--out",
        s(&out),
        "--exclude",
        "s1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no longer determines the motion"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    // A single channel: the rest (eleven channels) still determines it.
    let o = run(&[
        "check",
        "--array",
        s(&wrong),
        "--data",
        s(&data),
        "--exclude",
        "s9_x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("s9_x"), "{}", stderr(&o));
    // The six-triad helmet less one sensor reconstructs.
    let helmet = fixture("arrays/helmet-six-triad.json");
    let hdata = d.join("h.csv");
    simulate(&fixture("scenarios/helmet-impact.json"), &helmet, &hdata);
    let o = run(&[
        "reconstruct",
        "--array",
        s(&helmet),
        "--data",
        s(&hdata),
        "--out",
        s(&out),
        "--exclude",
        "t4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists());
}

#[test]
fn the_batch_summary_names_the_suspect() {
    let (d, _right, wrong, data) = record("suspect");
    let summary = d.join("s.csv");
    let o = run(&[
        "batch",
        "--array",
        s(&wrong),
        "--out",
        s(&summary),
        s(&data),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&summary).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == "suspect").unwrap();
    assert_eq!(header[i - 1], "warnings");
    assert_eq!(header[i + 1], "error");
    let row = lines.next().unwrap();
    assert!(row.contains(",s1,"), "{row}");
}

/// `report --data` shows the check's table: one row per sensor, the swapped pair of s1 named
/// with its kind in s1's row, the verdict with its exact figure — the same as `check --json`
/// gives — and the page names the array file it was judged with.
#[test]
fn the_report_shows_the_checks_table() {
    let (d, _, wrong, data) = record("report-check");
    let kin = d.join("k.csv");
    let o = run(&[
        "reconstruct",
        "--array",
        s(&wrong),
        "--data",
        s(&data),
        "--out",
        s(&kin),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = d.join("r.html");
    let o = run(&[
        "report",
        s(&kin),
        "--array",
        s(&wrong),
        "--data",
        s(&data),
        "--out",
        s(&page),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    let json = check_json(&wrong, &data, &[]);
    assert!(html.contains("<h2>Check of the record</h2>"));
    for x in json["sensors"].as_array().unwrap() {
        let name = x["name"].as_str().unwrap();
        let row = html
            .lines()
            .find(|l| l.starts_with(&format!("<tr data-sensor=\"{name}\">")))
            .unwrap_or_else(|| panic!("no row for {name}"));
        if name == "s1" {
            assert!(row.contains("swapped_axes s1_y,s1_x"), "{row}");
        } else {
            assert!(row.ends_with("<td>–</td></tr>"), "{row}");
        }
    }
    // The verdict with its exact figure (serde_json reads the last digit of a JSON number to
    // within an ulp: compared as numbers).
    let figure = json["record"]["figure"].as_f64().unwrap();
    let verdict = html
        .lines()
        .find(|l| l.contains("id=\"check-verdict\""))
        .expect("a verdict");
    assert!(
        verdict.contains("data-verdict=\"inconsistent\""),
        "{verdict}"
    );
    let shown: f64 = verdict
        .split("data-figure=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .and_then(|x| x.parse().ok())
        .expect("a figure");
    assert!(
        (shown - figure).abs() <= 1e-12 * figure,
        "{shown} vs {figure}"
    );
    assert!(html.contains("array: swapped.json (4 sensors, 12 accelerometer channels)"));
    // Without --data there is no table; --input-cfc needs --data.
    let plain = d.join("p.html");
    let o = run(&["report", s(&kin), "--out", s(&plain)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !std::fs::read_to_string(&plain)
            .unwrap()
            .contains("Check of the record")
    );
    let o = run(&[
        "report",
        s(&kin),
        "--input-cfc",
        "180",
        "--out",
        s(&d.join("q.html")),
    ]);
    assert_eq!(o.status.code(), Some(2));
}
