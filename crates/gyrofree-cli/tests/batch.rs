//! `gyrofree batch`: one row per record in input order, errors only on the broken records (exit
//! 2, the summary still written), the measures of each good row equal to the single-file
//! `reconstruct` + `metrics`, identical summaries with --jobs 1 and 2, JSON with the same keys,
//! and the kinematics of each record written on request.

mod common;
use common::*;
use std::path::{Path, PathBuf};

const COLUMNS: &str = "file,samples,rate_hz,duration_s,pla_g,pla_t,prv,prv_t,pra,pra_t,hic15,hic15_t1,hic15_t2,hic36,bric,damage,quality_max,sign_margin,warnings,suspect,error";

/// The library's reconstruction of `data` read by `array`, with the default options (the
/// quality column included).
fn library(array: &Path, data: &Path) -> gyrofree::Reconstruction {
    let geo = gyrofree_io::read_array(array).unwrap();
    let readings = gyrofree_io::read_data(data, &geo).unwrap();
    gyrofree::Pipeline::new(&geo, gyrofree::Options::default())
        .unwrap()
        .run(readings)
        .unwrap()
}

#[test]
fn mixed_records_give_one_row_each_and_good_rows_equal_the_single_file_commands() {
    let d = tmp("mixed");
    let o = run(&["demo", "--out-dir", s(&d.join("demo"))]);
    assert!(o.status.success());
    let data = std::fs::read_to_string(d.join("demo/data.csv")).unwrap();
    let array = d.join("demo/array.json");
    let recs = d.join("recs");
    std::fs::create_dir_all(&recs).unwrap();
    std::fs::write(recs.join("01_good.csv"), &data).unwrap();
    // A second good record: the first 30 ms.
    let short: String = data.lines().take(602).map(|l| format!("{l}\n")).collect();
    std::fs::write(recs.join("02_short.csv"), short).unwrap();
    let mut lines: Vec<String> = data.lines().map(str::to_owned).collect();
    lines[10] = lines[10]
        .replacen(',', ",NaN,", 1)
        .replacen(",NaN,", ",", 0);
    let parts: Vec<&str> = lines[10].split(',').collect();
    lines[10] = format!("{},NaN,{}", parts[0], parts[2..].join(","));
    std::fs::write(recs.join("03_nan.csv"), lines.join("\n") + "\n").unwrap();
    std::fs::write(recs.join("04_missing.csv"), "t,s0_x\n0,1\n").unwrap();
    std::fs::write(recs.join("05_empty.csv"), "").unwrap();
    std::fs::create_dir_all(recs.join("06_unreadable.csv")).unwrap();
    let sum = d.join("sum.csv");
    let o = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&sum),
        "--jobs",
        "2",
        s(&recs),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The message names the first three failed files and how many more.
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("4 of 6 records failed ("), "{e}");
    for name in ["03_nan.csv", "04_missing.csv", "05_empty.csv", "and 1 more"] {
        assert!(e.contains(name), "{e} lacks {name}");
    }
    let text = std::fs::read_to_string(&sum).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], COLUMNS);
    assert_eq!(rows.len(), 7, "{text}");
    let names = [
        "01_good",
        "02_short",
        "03_nan",
        "04_missing",
        "05_empty",
        "06_unreadable",
    ];
    for (row, name) in rows[1..].iter().zip(names) {
        assert!(row.contains(name), "{row}");
        let ok = name == "01_good" || name == "02_short";
        assert_eq!(row.ends_with(','), ok, "{row}");
    }
    assert!(rows[3].contains("line 11"), "{}", rows[3]);
    assert!(rows[4].contains("missing column"), "{}", rows[4]);
    // The good rows equal reconstruct + metrics of the same file.
    for (i, name) in [(1, "01_good.csv"), (2, "02_short.csv")] {
        let kin = d.join(format!("k_{name}"));
        assert!(
            run(&[
                "reconstruct",
                "--array",
                s(&array),
                "--data",
                s(&recs.join(name)),
                "--out",
                s(&kin)
            ])
            .status
            .success()
        );
        let m: serde_json::Value = serde_json::from_slice(
            &run(&["metrics", s(&kin), "--json", "--array", s(&array)]).stdout,
        )
        .unwrap();
        let fields: Vec<&str> = rows[i].split(',').collect();
        for (col, key) in [
            (4, "pla_g"),
            (5, "pla_time"),
            (6, "prv"),
            (7, "prv_time"),
            (8, "pra"),
            (9, "pra_time"),
            (10, "hic15"),
            (11, "hic15_t1"),
            (12, "hic15_t2"),
            (13, "hic36"),
            (14, "bric"),
            (15, "damage"),
        ] {
            let got: f64 = fields[col].parse().unwrap();
            assert_eq!(got, m[key].as_f64().unwrap(), "{name} {key}");
        }
        // quality_max and sign_margin as the library gives them for the same file: the largest
        // per-sample figure and the fit's sign margin, exactly; the demo impact read by its own
        // array is a rigid motion (every figure ≤ 1) whose α fixes the sign of ω clearly.
        let rec = library(&array, &recs.join(name));
        let q = rec.kinematics.quality.as_ref().unwrap();
        let quality_max = q.iter().copied().fold(0.0, f64::max);
        let margin = rec.sign_margin.unwrap();
        eprintln!("{name}: quality_max {quality_max}, sign margin {margin}");
        assert_eq!(fields[16].parse::<f64>().unwrap(), quality_max, "{name}");
        assert_eq!(fields[17].parse::<f64>().unwrap(), margin, "{name}");
        assert!(
            quality_max > 0.0 && quality_max <= 1.0,
            "{name}: {quality_max}"
        );
        assert!(margin > 100.0, "{name}: {margin}");
    }
    // --jobs 1 gives the same summary; JSON has the same keys.
    let one = d.join("one.csv");
    let _ = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&one),
        "--jobs",
        "1",
        s(&recs),
    ]);
    assert_eq!(std::fs::read_to_string(&one).unwrap(), text);
    let js = d.join("sum.json");
    let _ = run(&["batch", "--array", s(&array), "--out", s(&js), s(&recs)]);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 6);
    for o in list {
        let keys: Vec<&str> = o.as_object().unwrap().keys().map(String::as_str).collect();
        for k in COLUMNS.split(',') {
            assert!(keys.contains(&k), "{k}");
        }
    }
    assert!(list[0]["error"].is_null() && list[2]["error"].is_string());
    // Only good records: exit 0; kinematics written, named after the inputs.
    let kd = d.join("kin");
    let o = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&d.join("good.csv")),
        "--kinematics-dir",
        s(&kd),
        s(&recs.join("01_good.csv")),
        s(&recs.join("02_short.csv")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(kd.join("01_good.csv")).unwrap(),
        std::fs::read(d.join("k_01_good.csv")).unwrap()
    );
    // A kinematics folder that would overwrite an input is refused.
    let o = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&d.join("x.csv")),
        "--kinematics-dir",
        s(&recs),
        s(&recs.join("01_good.csv")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("same file"));
}

/// `--kinematics-dir K m/r.csv m/r.zip` (and names differing only in case) would write both
/// records to `K/r.csv`: refused before anything is written, the folder not even created.
/// A record longer than the samples examined without the quality column
/// ([`gyrofree::DIAGNOSTIC_SAMPLES`]): the batch examines every sample, and its `quality_max`
/// is the largest value of the quality column the library gives for the same file, exactly.
#[test]
fn a_long_records_quality_max_is_the_largest_per_sample_quality() {
    let d = tmp("long");
    let mut sc: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("scenarios/helmet-impact.json")).unwrap(),
    )
    .unwrap();
    sc["duration"] = 1.1.into();
    sc["time_step"] = 1e-5.into();
    std::fs::write(d.join("sc.json"), sc.to_string()).unwrap();
    let array = fixture("arrays/mouthguard-tetra.json");
    let data = d.join("long.csv");
    simulate(&d.join("sc.json"), &array, &data);
    let sum = d.join("sum.csv");
    let o = run(&["batch", "--array", s(&array), "--out", s(&sum), s(&data)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&sum).unwrap();
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    let rec = library(&array, &data);
    assert!(rec.kinematics.len() > gyrofree::DIAGNOSTIC_SAMPLES);
    let q = rec.kinematics.quality.as_ref().unwrap();
    let quality_max = q.iter().copied().fold(0.0, f64::max);
    assert!(quality_max > 0.0);
    assert_eq!(row[16].parse::<f64>().unwrap(), quality_max);
}

#[test]
fn kinematics_files_that_would_collide_are_refused_before_writing() {
    let d = tmp("batch-collide");
    let m = d.join("m");
    std::fs::create_dir_all(&m).unwrap();
    let array = fixture("isomme/dummy-head-array.json");
    std::fs::copy(fixture("isomme/dummy-head.csv"), m.join("r.csv")).unwrap();
    std::fs::copy(fixture("isomme/dummy-head.zip"), m.join("r.zip")).unwrap();
    std::fs::copy(fixture("isomme/dummy-head.csv"), m.join("R.CSV")).unwrap();
    let k = d.join("K");
    let summary = d.join("sum.csv");
    let batch = |inputs: &[&str]| {
        let paths: Vec<std::path::PathBuf> = inputs.iter().map(|i| m.join(i)).collect();
        let mut args = vec!["batch", "--array", s(&array), "--out", s(&summary)];
        args.extend(["--kinematics-dir", s(&k)]);
        args.extend(paths.iter().map(|p| s(p)));
        run(&args)
    };
    for pair in [["r.csv", "r.zip"], ["r.csv", "R.CSV"]] {
        let o = batch(&pair);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("would both write"), "{}", stderr(&o));
        assert!(!k.exists(), "the kinematics folder was created");
        assert!(!summary.exists(), "the summary was written");
    }
    // Alone, the test is written under its documented name.
    let o = batch(&["r.zip"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(k.join("r.csv").is_file());
}

/// A FIFO named like a record in an input folder is not opened (f85aa45 blocked on it forever):
/// its row says it was skipped, the good record's row is complete, the run ends (exit 2: a row
/// carries an error).
#[test]
fn a_fifo_in_an_input_folder_is_skipped_not_waited_for() {
    let d = tmp("batch-fifo");
    let recs = demo_records(&d, &["a.csv"]);
    let made = std::process::Command::new("mkfifo")
        .arg(recs.join("p.csv"))
        .status()
        .unwrap();
    assert!(made.success());
    let sum = d.join("sum.csv");
    let mut child = bin()
        .args([
            "batch",
            "--array",
            s(&d.join("demo/array.json")),
            "--out",
            s(&sum),
            s(&recs),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            let _ = child.kill();
            panic!("batch still waiting on the FIFO after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(2));
    let text = std::fs::read_to_string(&sum).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 3, "{text}");
    assert!(
        rows[1].contains("a.csv") && rows[1].ends_with(','),
        "{}",
        rows[1]
    );
    assert!(
        rows[2].contains("p.csv") && rows[2].contains("not a regular file"),
        "{}",
        rows[2]
    );
}

/// `--jobs 1024` under a 3 GiB address-space limit: capped (4 workers per core, one per
/// record), so no thread spawn fails and nothing panics (f85aa45 panicked); `--jobs -1` is a
/// usage error that names `--jobs`.
#[test]
fn many_jobs_are_capped_and_bad_jobs_are_named() {
    let d = tmp("batch-jobs");
    let recs = demo_records(&d, &["r0.csv", "r1.csv", "r2.csv"]);
    let array = d.join("demo/array.json");
    let sum = d.join("sum.csv");
    let o = run_limited(
        3000000,
        &[
            "batch",
            "--array",
            s(&array),
            "--out",
            s(&sum),
            "--jobs",
            "1024",
            s(&recs),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&sum).unwrap().lines().count(), 4);
    let o = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&sum),
        "--jobs",
        "-1",
        s(&recs),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--jobs"), "{}", stderr(&o));
}

/// `demo --out-dir DIR/demo`, and its data file copied to `DIR/recs/<name>` for each name.
fn demo_records(dir: &Path, names: &[&str]) -> PathBuf {
    let o = run(&["demo", "--out-dir", s(&dir.join("demo"))]);
    assert!(o.status.success());
    let recs = dir.join("recs");
    std::fs::create_dir_all(&recs).unwrap();
    for n in names {
        std::fs::copy(dir.join("demo/data.csv"), recs.join(n)).unwrap();
    }
    recs
}
