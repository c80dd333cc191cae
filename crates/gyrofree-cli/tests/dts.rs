//! DTS SLICEWare CSV exports at the command line (FORMATS.md "DTS SLICEWare CSV exports"): the
//! sample export (`fixtures/dts/sample-6dx.csv`: a byte order mark, CRLF, the channels in the
//! recorder's order Z, Y, X, units with trailing spaces, times negative before the trigger) read
//! as an independent parse of its text says, and bad exports refused naming the file, the row and
//! the channel, nothing written.

mod common;
use common::*;
use std::path::Path;

/// The sample's rows parsed here, independently of the reader: times and the six channels as
/// written (deg/sec and g).
fn sample_rows() -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(fixture("dts/sample-6dx.csv")).unwrap();
    let mut lines = text.trim_start_matches('\u{feff}').lines();
    for l in lines.by_ref() {
        if l.starts_with("Time,") {
            break;
        }
    }
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .filter(|f| !f.trim().is_empty())
                .map(|f| f.trim().parse().unwrap())
                .collect()
        })
        .collect()
}

/// `field --raw`-free check of what the reader gives: `reconstruct` of the sample with its array
/// file exits 0, and the readings `gyrofree-io` reads equal the text's values converted (g to
/// m/s², deg/s to rad/s; the array names the channels by ISO code) to 1e-12 relative.
#[test]
fn the_sample_export_reads_as_its_text_says() {
    let d = tmp("dts-sample");
    let out = d.join("k.csv");
    let o = reconstruct(
        &fixture("dts/sample-6dx.array.json"),
        &fixture("dts/sample-6dx.csv"),
        &out,
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let geo = gyrofree_io::read_array(&fixture("dts/sample-6dx.array.json")).unwrap();
    let r = gyrofree_io::read_data(&fixture("dts/sample-6dx.csv"), &geo).unwrap();
    let rows = sample_rows();
    assert_eq!(r.len(), rows.len());
    let g = 9.806_65;
    let deg = std::f64::consts::PI / 180.0;
    for (k, row) in rows.iter().enumerate() {
        assert!((r.t()[k] - row[0]).abs() <= 1e-12);
        // Array columns: AC X, Y, Z (file columns 6, 5, 4) and AV X, Y, Z (3, 2, 1).
        for (a, col) in [6, 5, 4].iter().enumerate() {
            let want = row[*col] * g;
            assert!((r.values()[3 * k + a] - want).abs() <= 1e-12 * want.abs().max(1.0));
        }
        for (a, col) in [3, 2, 1].iter().enumerate() {
            let want = row[*col] * deg;
            assert!((r.rates()[3 * k + a] - want).abs() <= 1e-12 * want.abs().max(1.0));
        }
    }
    assert!(r.filters().is_empty(), "NONE declares no filter");
}

/// The sample with its software filter row saying 600 is read as declared CFC 600; its
/// channels named by description and by heading read the same as by ISO code.
#[test]
fn a_software_filter_class_is_declared_and_channels_go_by_any_name() {
    let d = tmp("dts-names");
    let text = std::fs::read_to_string(fixture("dts/sample-6dx.csv")).unwrap();
    let filtered = text.replace(
        "Software Filter (SAE Class),NONE,NONE,NONE,NONE,NONE,NONE,",
        "Software Filter (SAE Class),600,600,600,600,600,600,",
    );
    assert_ne!(filtered, text);
    let data = d.join("f.csv");
    std::fs::write(&data, filtered).unwrap();
    let geo = gyrofree_io::read_array(&fixture("dts/sample-6dx.array.json")).unwrap();
    let r = gyrofree_io::read_data(&data, &geo).unwrap();
    assert_eq!(r.filters(), &[600.0]);
    let by_iso = gyrofree_io::read_data(&fixture("dts/sample-6dx.csv"), &geo).unwrap();
    let array = std::fs::read_to_string(fixture("dts/sample-6dx.array.json")).unwrap();
    let renamed = array
        .replace("D0HEADCG0000ACXA", "Head CG AC X")
        .replace("D0HEADCG0000ACYA", "Chan 4:6DX1234-AC2")
        .replace("D0HEADCG0000AVZC", "Chan 0:6DX1234-AV3")
        .replace("D0HEADCG0000AVXC", "Head CG AV X");
    let geo2 = gyrofree_io::array_from_str(&renamed, Path::new("a.json")).unwrap();
    let r2 = gyrofree_io::read_data(&fixture("dts/sample-6dx.csv"), &geo2).unwrap();
    assert_eq!(r2.values(), by_iso.values());
    assert_eq!(r2.rates(), by_iso.rates());
}

/// Exports that are cut or malformed: exit 2, one line naming the file, the line and the row or
/// channel, and no output file.
#[test]
fn bad_exports_are_refused_naming_the_row_and_channel() {
    let d = tmp("dts-bad");
    let text = std::fs::read_to_string(fixture("dts/sample-6dx.csv")).unwrap();
    let head_end = text.find("Data Starts Here").unwrap();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "cut",
            text[..head_end].to_owned(),
            vec!["line", "no Data Starts Here row"],
        ),
        (
            "count",
            text.replace(
                "Sensor S/N,6DX1234-AV3,6DX1234-AV2,",
                "Sensor S/N,6DX1234-AV3,",
            ),
            vec!["line 12", "Sensor S/N", "5 channel values", "6 channels"],
        ),
        (
            "no-unit",
            text.replace(
                "Engineering Unit,deg/sec ,deg/sec ,deg/sec ,g ,g ,g ,\r\n",
                "",
            ),
            vec!["Engineering Unit", "no Engineering Unit row"],
        ),
        (
            "unit",
            text.replace(
                "Engineering Unit,deg/sec ,deg/sec ,deg/sec ,g ,g ,g ",
                "Engineering Unit,deg/sec ,deg/sec ,deg/sec ,g ,furlong ,g ",
            ),
            vec![
                "line 15",
                "row \"Engineering Unit\"",
                "Chan 4:6DX1234-AC2",
                "D0HEADCG0000ACYA",
                "\"furlong\"",
            ],
        ),
        (
            "fields",
            text.replace(
                "-0.039900,-0.522790,0.668858,-0.107265,1.018564,0.000689,-0.018888",
                "-0.039900,-0.522790,0.668858",
            ),
            vec!["line 26", "Chan 2:6DX1234-AV1", "row has 3 fields"],
        ),
        (
            "rate",
            text.replace("Sample Rate (Hz),20000,", "Sample Rate (Hz),10000,"),
            vec!["line 6", "Sample Rate (Hz)", "10000 Hz", "20000"],
        ),
    ];
    let array = fixture("dts/sample-6dx.array.json");
    for (name, body, want) in cases {
        assert_ne!(body, text, "{name}: the case changes nothing");
        let data = d.join(format!("{name}.csv"));
        std::fs::write(&data, body).unwrap();
        let out = d.join(format!("{name}-k.csv"));
        let o = reconstruct(&array, &data, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(&format!("{name}.csv")), "{name}: {e}");
        for w in want {
            assert!(e.contains(w), "{name}: {e:?} lacks {w:?}");
        }
        assert_eq!(e.trim().lines().count(), 1, "{name}: {e}");
        assert!(!out.exists(), "{name}");
    }
}

/// Without `--array`: the sample export's ISO codes (one triad and three rate channels at
/// D0HEADCG0000) are the array — ω is then the rate channels, in rad/s, on the codes' axes, less
/// each one's bias measured on the record's rest (1e-12); `check` says the array came from the codes and lists the triad (which the
/// rates-only chain left out of its table before) and the rate sensor; an ISO-MME test with such channels
/// reconstructs as with the array file that only restates them (byte for byte); a data CSV
/// without `--array` is refused saying it is needed.
#[test]
fn no_array_file_is_needed_for_an_iso_coded_triad() {
    let d = tmp("dts-iso");
    let out = d.join("k.csv");
    let o = run(&[
        "reconstruct",
        "--data",
        s(&fixture("dts/sample-6dx.csv")),
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let kin = gyrofree_io::read_kinematics(&out).unwrap();
    let deg = std::f64::consts::PI / 180.0;
    let rows = sample_rows();
    // The record starts at rest: each rate channel's mean there is its bias, subtracted — one
    // constant per axis, a small one.
    let shift: Vec<f64> = [3, 2, 1]
        .iter()
        .enumerate()
        .map(|(a, col)| kin.omega[0][a] - rows[0][*col] * deg)
        .collect();
    assert!(shift.iter().all(|c| c.abs() < 0.01), "{shift:?}");
    for (k, row) in rows.iter().enumerate() {
        // AV X, Y, Z are the file's columns 3, 2, 1.
        for (a, col) in [3, 2, 1].iter().enumerate() {
            let want = row[*col] * deg + shift[a];
            assert!(
                (kin.omega[k][a] - want).abs() <= 1e-12 * want.abs().max(1.0),
                "sample {k} axis {a}: {} vs {want}",
                kin.omega[k][a]
            );
        }
    }
    let o = run(&[
        "check",
        "--data",
        s(&fixture("dts/sample-6dx.csv")),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["record"]["array"], "iso");
    // Both sensors listed: the triad (its noise from its readings) and the rate sensor.
    let sensors = report["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 2, "{sensors:?}");
    assert_eq!(sensors[0]["channels"][0], "D0HEADCG0000ACXA");
    assert!(
        sensors[0]["noise"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v.as_f64().unwrap() > 0.0)
    );
    assert_eq!(sensors[1]["channels"][0], "D0HEADCG0000AVXC");

    let (with, without) = (d.join("with.csv"), d.join("without.csv"));
    let test = fixture("isomme/dummy-rates.zip");
    let o = reconstruct(&fixture("arrays/dummy-cg-rates.json"), &test, &with, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(&["reconstruct", "--data", s(&test), "--out", s(&without)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&with).unwrap(),
        std::fs::read(&without).unwrap()
    );

    let csv = d.join("plain.csv");
    std::fs::write(&csv, "t,a_x\n0,1\n").unwrap();
    let o = run(&[
        "reconstruct",
        "--data",
        s(&csv),
        "--out",
        s(&d.join("x.csv")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--array is needed"), "{}", stderr(&o));
}

/// The report says which array the record was read with — the array file, the ISO codes of the
/// export (when it was reconstructed without `--array`), or none — and `calibrate` needs no array
/// file for an ISO-coded export: the nominal array is the codes' one (its columns the `AC` and
/// `AV` codes), and with one triad it says why positions stay as given (not that the record
/// "does not turn": the sample's head turns at 62 rad/s).
#[test]
fn the_report_and_calibrate_know_the_array_of_the_codes() {
    let d = tmp("dts-report");
    let data = fixture("dts/sample-6dx.csv");
    let kin = d.join("k.csv");
    let o = run(&["reconstruct", "--data", s(&data), "--out", s(&kin)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let page = |extra: &[&str]| {
        let out = d.join("r.html");
        let _ = std::fs::remove_file(&out);
        let mut args = vec!["report", s(&kin), "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read_to_string(&out).unwrap()
    };
    let html = page(&["--array", s(&data)]);
    assert!(
        html.contains("array: the ISO codes of sample-6dx.csv (1 sensor, 3 accelerometer channels, 3 angular-rate channels)"),
        "{html}"
    );
    let file = fixture("dts/sample-6dx.array.json");
    assert!(page(&["--array", s(&file)]).contains("array: sample-6dx.array.json (1 sensor"));
    assert!(page(&[]).contains("array: none given"));
    // --data without --array: judged with the codes' array, its table on the page.
    let html = page(&["--data", s(&data)]);
    assert!(html.contains("array: the ISO codes of sample-6dx.csv"));
    assert!(html.contains("<tr data-sensor=\"D0HEADCG0000\">"), "{html}");
    assert!(html.contains("array from the ISO codes"));

    let cal = d.join("cal.json");
    let o = run(&[
        "calibrate",
        "--dynamic",
        s(&data),
        "--out",
        s(&cal),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let written = gyrofree_io::read_array(&cal).unwrap();
    assert_eq!(
        written.columns(),
        ["D0HEADCG0000ACXA", "D0HEADCG0000ACYA", "D0HEADCG0000ACZA"]
    );
    assert_eq!(
        written.rate_columns(),
        ["D0HEADCG0000AVXC", "D0HEADCG0000AVYC", "D0HEADCG0000AVZC"]
    );
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let why = report["undetermined"].to_string();
    assert!(why.contains("do not determine sym P"), "{why}");
    assert!(!why.contains("not turn"), "{why}");

    // A plain data CSV still needs its array file, and nothing is written.
    let csv = d.join("plain.csv");
    std::fs::write(&csv, "t,a_x\n0,1\n").unwrap();
    let cal2 = d.join("cal2.json");
    let o = run(&["calibrate", "--dynamic", s(&csv), "--out", s(&cal2)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--array is needed"), "{}", stderr(&o));
    assert!(!cal2.exists());
}

/// `batch` over a folder of DTS exports (with the array file, and without it) writes each
/// record's kinematics as `reconstruct` does, byte for byte.
#[test]
fn a_batch_of_exports_equals_reconstruct() {
    let d = tmp("dts-batch");
    let folder = d.join("records");
    std::fs::create_dir_all(&folder).unwrap();
    for name in ["a.csv", "b.csv"] {
        std::fs::copy(fixture("dts/sample-6dx.csv"), folder.join(name)).unwrap();
    }
    let single = d.join("single.csv");
    let array = fixture("dts/sample-6dx.array.json");
    let o = reconstruct(&array, &folder.join("a.csv"), &single, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (with, without) = (d.join("with"), d.join("without"));
    let o = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&d.join("s1.csv")),
        "--kinematics-dir",
        s(&with),
        s(&folder),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(&[
        "batch",
        "--out",
        s(&d.join("s2.csv")),
        "--kinematics-dir",
        s(&without),
        s(&folder),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let want = std::fs::read(&single).unwrap();
    for name in ["a.csv", "b.csv"] {
        assert_eq!(std::fs::read(with.join(name)).unwrap(), want, "{name}");
    }
    let iso_single = d.join("iso.csv");
    let o = run(&[
        "reconstruct",
        "--data",
        s(&folder.join("a.csv")),
        "--out",
        s(&iso_single),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(without.join("b.csv")).unwrap(),
        std::fs::read(&iso_single).unwrap()
    );
}
