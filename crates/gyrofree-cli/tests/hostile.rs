//! The hostile cases of "Nothing lost, nothing crashes": outputs that name inputs, devices and
//! links, several outputs at once, signals while writing, closed pipes and full disks, endless or
//! huge inputs, overflowing values, ill-conditioned arrays, duplicate columns, byte-order marks,
//! STL corner cases, long fields and usage errors. Each test states the behaviour it checks.

mod common;
use common::*;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// Every file of `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let bytes = if e.file_type().unwrap().is_file() {
                std::fs::read(e.path()).unwrap()
            } else {
                Vec::new()
            };
            (e.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    v.sort();
    v
}

/// Exit 2 with one line on stderr containing every `want`.
fn assert_refused(o: &Output, want: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "more than one line: {err}"
    );
    for w in want {
        assert!(err.contains(w), "stderr {err:?} lacks {w:?}");
    }
}

/// A small data file of the mouthguard fixture array (simulated, 2 ms).
fn small_data(dir: &Path) -> (PathBuf, PathBuf) {
    let scenario = dir.join("sc.json");
    let text = std::fs::read_to_string(fixture("scenarios/helmet-impact.json"))
        .unwrap()
        .replace("\"duration\": 0.06", "\"duration\": 0.002");
    std::fs::write(&scenario, text).unwrap();
    let array = dir.join("a.json");
    std::fs::copy(fixture("arrays/mouthguard-tetra.json"), &array).unwrap();
    let data = dir.join("d.csv");
    simulate(&scenario, &array, &data);
    (array, data)
}

#[test]
fn an_output_that_names_an_input_is_refused_before_anything_is_touched() {
    let d = tmp("same-file");
    let (array, data) = small_data(&d);
    std::os::unix::fs::symlink(&data, d.join("link.csv")).unwrap();
    std::fs::hard_link(&data, d.join("hard.csv")).unwrap();
    let before = snapshot(&d);
    for out in [
        "d.csv",
        "./d.csv",
        "link.csv",
        "hard.csv",
        "../same-file/d.csv",
        "a.json",
    ] {
        let o = run_in(
            &d,
            &[
                "reconstruct",
                "--array",
                "a.json",
                "--data",
                "d.csv",
                "--out",
                out,
            ],
        );
        assert_refused(&o, &["same file", "refusing"]);
        assert_eq!(snapshot(&d), before, "--out {out} changed the folder");
    }
    // simulate: an output naming the scenario, the array or the other output.
    for (data_out, truth_out) in [
        ("sc.json", "t.csv"),
        ("o.csv", "a.json"),
        ("o.csv", "o.csv"),
    ] {
        let o = run_in(
            &d,
            &[
                "simulate",
                "--scenario",
                "sc.json",
                "--array",
                "a.json",
                "--data",
                data_out,
                "--truth",
                truth_out,
            ],
        );
        assert_refused(&o, &["same file"]);
        assert_eq!(snapshot(&d), before, "{data_out} / {truth_out}");
    }
    // field: the output naming the points or the data.
    std::fs::write(d.join("p.csv"), "x,y,z\n0,0,0\n").unwrap();
    let before = snapshot(&d);
    for out in ["p.csv", "d.csv"] {
        let o = run_in(
            &d,
            &[
                "field", "--array", "a.json", "--data", "d.csv", "--points", "p.csv", "--out", out,
            ],
        );
        assert_refused(&o, &["same file"]);
        assert_eq!(snapshot(&d), before, "field --out {out}");
    }
    let _ = (array, data);
}

#[test]
fn devices_links_and_standard_output_are_written_in_place() {
    let d = tmp("devices");
    let (array, data) = small_data(&d);
    // A character device is written directly: /dev/null stays a device.
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        "/dev/null",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // `-` is standard output.
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("t,omega_x"));
    // A link to a regular file: the file is replaced, the link stays a link.
    std::fs::write(d.join("target.csv"), "old").unwrap();
    std::os::unix::fs::symlink("target.csv", d.join("out-link.csv")).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&d.join("out-link.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::symlink_metadata(d.join("out-link.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(d.join("target.csv"))
            .unwrap()
            .starts_with("t,omega_x")
    );
    // A link to a device: the device is written, nothing is created beside the link.
    std::os::unix::fs::symlink("/dev/null", d.join("null-link")).unwrap();
    let before = snapshot(&d);
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&d.join("null-link")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(snapshot(&d).len(), before.len());
    assert!(
        std::fs::symlink_metadata(d.join("null-link"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
}

#[test]
fn several_outputs_are_written_all_or_none() {
    let d = tmp("all-or-none");
    let (array, _) = small_data(&d);
    std::fs::write(d.join("data.csv"), "previous data").unwrap();
    // The truth goes into a folder that does not exist: its staging fails, so the data file,
    // staged first, must not replace the previous one.
    let before = snapshot(&d);
    let o = run(&[
        "simulate",
        "--scenario",
        s(&d.join("sc.json")),
        "--array",
        s(&array),
        "--data",
        s(&d.join("data.csv")),
        "--truth",
        s(&d.join("missing/truth.csv")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        snapshot(&d),
        before,
        "a file changed or a temporary was left"
    );
    // demo --out-dir into a folder where one name is taken by a folder: nothing is written.
    let out = d.join("demo");
    std::fs::create_dir_all(out.join("truth.csv")).unwrap();
    std::fs::write(out.join("array.json"), "previous").unwrap();
    let before = snapshot(&out);
    let o = run(&["demo", "--out-dir", s(&out)]);
    assert_ne!(o.status.code(), Some(0));
    assert_eq!(snapshot(&out), before, "demo wrote part of its files");
}

#[test]
fn a_signal_while_writing_removes_the_temporary_file() {
    let d = tmp("signal");
    // A record long enough that writing its kinematics takes a while: 4·10⁵ samples.
    let (array, data) = still_record(&d, 400_000);
    for (signal, code) in [(libc_sigint(), 130), (libc_sigterm(), 143)] {
        let out = d.join("kin.csv");
        let mut child = reconstruct_command(&array, &data, &out)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for the temporary file to appear, then signal.
        let start = std::time::Instant::now();
        let seen = loop {
            let tmp_exists = std::fs::read_dir(&d).unwrap().any(|e| {
                e.unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with(".kin.csv.")
            });
            if tmp_exists {
                break true;
            }
            if start.elapsed().as_secs() > 60 || child.try_wait().unwrap().is_some() {
                break false;
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        };
        if !seen {
            let _ = child.wait();
            println!("skipped: the write finished before the test saw its temporary file");
            continue;
        }
        let _ = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        if status.success() {
            println!("skipped: the write finished before the signal arrived");
            continue;
        }
        assert_eq!(status.code(), Some(code), "signal {signal}: {err}");
        let left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".kin.csv."))
            .collect();
        assert!(left.is_empty(), "left behind: {left:?}");
        assert!(!out.exists(), "a half-written output appeared");
    }
}

/// The mouthguard array and a record of `samples` samples of a body at rest (10 kHz), in `dir`.
fn still_record(dir: &Path, samples: u32) -> (PathBuf, PathBuf) {
    let array = dir.join("a.json");
    std::fs::copy(fixture("arrays/mouthguard-tetra.json"), &array).unwrap();
    let mut text = String::from("t,s0_x,s0_y,s0_z,s1_x,s1_y,s1_z,s2_x,s2_y,s2_z,s3_x,s3_y,s3_z\n");
    for i in 0..samples {
        let t = f64::from(i) * 1e-4;
        text.push_str(&format!(
            "{t},0.1,0.2,9.8,0.1,0.2,9.8,0.1,0.2,9.8,0.1,0.2,9.8\n"
        ));
    }
    let data = dir.join("d.csv");
    std::fs::write(&data, text).unwrap();
    (array, data)
}

fn libc_sigint() -> i32 {
    2
}

fn libc_sigterm() -> i32 {
    15
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_disk_is_one_line() {
    let d = tmp("pipes");
    let (array, data) = small_data(&d);
    let kin = d.join("k.csv");
    let o = reconstruct(&array, &data, &kin, &[]);
    assert!(o.status.success());
    let commands: Vec<Vec<String>> = vec![
        vec!["metrics".into(), s(&kin).into()],
        vec!["metrics".into(), s(&kin).into(), "--json".into()],
        vec!["compare".into(), s(&kin).into(), s(&kin).into()],
        vec!["demo".into()],
        vec![
            "reconstruct".into(),
            "--array".into(),
            s(&array).into(),
            "--data".into(),
            s(&data).into(),
            "--out".into(),
            "-".into(),
        ],
    ];
    for args in &commands {
        // The reader goes away at once: the first write gets EPIPE.
        let mut child = bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let status = child.wait().unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert_eq!(status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        // A full disk: one line, exit 1.
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = bin().args(args).stdout(full).output().unwrap();
        let err = stderr(&o);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        if args[0] == "reconstruct" {
            // --out - : the write error is the output's, named, exit 2.
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        } else {
            assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
            assert!(err.contains("cannot write to standard output"), "{err}");
        }
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn scenarios_too_large_for_memory_are_refused_naming_the_fields() {
    let d = tmp("huge-scenario");
    let text = r#"{"body": {"mass": 4.5, "inertia": [[0.016,0,0],[0,0.024,0],[0,0,0.022]]},
        "duration": 1e12, "time_step": 1e3, "sample_rate": 1e-3}"#;
    std::fs::write(d.join("sc.json"), text).unwrap();
    let o = run(&[
        "simulate",
        "--scenario",
        s(&d.join("sc.json")),
        "--array",
        s(&fixture("arrays/mouthguard-tetra.json")),
        "--data",
        s(&d.join("o.csv")),
    ]);
    assert_refused(&o, &["sc.json", "duration, sample_rate", "limit"]);
    // Many channels of a long record: refused before the readings are allocated.
    let text = r#"{"body": {"mass": 4.5, "inertia": [[0.016,0,0],[0,0.024,0],[0,0,0.022]]},
        "duration": 2000, "time_step": 1e-5, "sample_rate": 100000}"#;
    std::fs::write(d.join("long.json"), text).unwrap();
    let o = run(&[
        "simulate",
        "--scenario",
        s(&d.join("long.json")),
        "--array",
        s(&fixture("arrays/helmet-six-triad.json")),
        "--data",
        s(&d.join("o.csv")),
    ]);
    assert_refused(&o, &["long.json", "duration, sample_rate"]);
}

#[test]
fn endless_and_huge_inputs_are_refused_within_a_cap() {
    let d = tmp("endless");
    // An endless line (/dev/zero) as a kinematics file.
    let o = run(&["metrics", "/dev/zero"]);
    assert_refused(&o, &["/dev/zero", "line 1", "longer than 256 MB"]);
    // As an array file and a scenario file.
    let o = run(&[
        "reconstruct",
        "--array",
        "/dev/zero",
        "--data",
        "d.csv",
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_refused(&o, &["/dev/zero", "larger than 256 MB"]);
    let o = run(&[
        "simulate",
        "--scenario",
        "/dev/zero",
        "--array",
        s(&fixture("arrays/mouthguard-tetra.json")),
        "--data",
        s(&d.join("o.csv")),
    ]);
    assert_refused(&o, &["/dev/zero", "larger than 256 MB"]);
    // As a mesh.
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.stl")).unwrap();
    let o = run(&[
        "field",
        "--array",
        s(&fixture("arrays/mouthguard-tetra.json")),
        "--data",
        "d.csv",
        "--points",
        s(&d.join("zero.stl")),
        "--out",
        s(&d.join("f.csv")),
    ]);
    assert_refused(&o, &["zero.stl", "larger than 512 MB"]);
}

#[test]
fn overflowing_values_are_refused_naming_the_input_and_line() {
    let d = tmp("overflow");
    let (array, _) = small_data(&d);
    // Readings of 1e300 m/s² from line 4 on: field and reconstruct refuse at that line.
    let mut text = String::from("t,s0_x,s0_y,s0_z,s1_x,s1_y,s1_z,s2_x,s2_y,s2_z,s3_x,s3_y,s3_z\n");
    text.push_str("# a comment line\n");
    for i in 0..40 {
        let v = if i >= 1 { "1e300" } else { "9.8" };
        text.push_str(&format!(
            "{},{v},{v},{v},{v},-{v},{v},-{v},{v},{v},{v},{v},-{v}\n",
            f64::from(i) * 1e-4
        ));
    }
    std::fs::write(d.join("big.csv"), &text).unwrap();
    std::fs::write(d.join("p.csv"), "x,y,z\n0,0,0\n0.1,0,0\n").unwrap();
    let o = run(&[
        "field",
        "--array",
        s(&array),
        "--data",
        s(&d.join("big.csv")),
        "--points",
        s(&d.join("p.csv")),
        "--out",
        s(&d.join("f.csv")),
    ]);
    assert_refused(&o, &["big.csv", "line 4", "overflows"]);
    assert!(!d.join("f.csv").exists());
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&d.join("big.csv")),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_refused(&o, &["big.csv", "line 4", "overflows"]);
    assert!(!d.join("k.csv").exists());
    // A scenario spinning at 1e300 rad/s: simulate refuses naming the scenario.
    let text = r#"{"body": {"mass": 4.5, "inertia": [[0.016,0,0],[0,0.024,0],[0,0,0.022]]},
        "initial": {"omega": [1e300, 0, 0]},
        "duration": 0.001, "time_step": 1e-5, "sample_rate": 10000}"#;
    std::fs::write(d.join("spin.json"), text).unwrap();
    let o = run(&[
        "simulate",
        "--scenario",
        s(&d.join("spin.json")),
        "--array",
        s(&array),
        "--data",
        s(&d.join("o.csv")),
    ]);
    assert_refused(&o, &["spin.json", "sample 2 (t = 0.0001 s)", "not finite"]);
    assert!(!d.join("o.csv").exists());
}

fn tetra_with_fourth_sensor_at(z: f64) -> String {
    format!(
        r#"{{"sensors": [
        {{"name": "s0", "position": [0, 0, 0], "axes": [[1,0,0],[0,1,0],[0,0,1]]}},
        {{"name": "s1", "position": [0.03, 0, 0], "axes": [[1,0,0],[0,1,0],[0,0,1]]}},
        {{"name": "s2", "position": [0, 0.03, 0], "axes": [[1,0,0],[0,1,0],[0,0,1]]}},
        {{"name": "s3", "position": [0.01, 0.01, {z}], "axes": [[1,0,0],[0,1,0],[0,0,1]]}}]}}"#
    )
}

#[test]
fn ill_conditioned_arrays_are_refused_or_warned_with_figures() {
    let d = tmp("conditioning");
    let (_, data) = small_data(&d);
    let refuse = d.join("flat.json");
    std::fs::write(&refuse, tetra_with_fourth_sensor_at(1e-9)).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&refuse),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_refused(
        &o,
        &["flat.json", "ill-conditioned", "condition number", "limit"],
    );
    let tiny = d.join("tiny.json");
    std::fs::write(
        &tiny,
        tetra_with_fourth_sensor_at(1e-20)
            .replace("0.03", "1e-20")
            .replace("0.01", "1e-20"),
    )
    .unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&tiny),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // 0.1 mm off the plane: accepted, with a warning that gives the noise gain.
    let warn = d.join("warn.json");
    std::fs::write(&warn, tetra_with_fourth_sensor_at(0.0001)).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&warn),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning") && err.contains("condition number 400") && err.contains("rad/s²"),
        "{err}"
    );
    // The fixtures' arrays are well conditioned: no warning.
    let o = run(&[
        "reconstruct",
        "--array",
        s(&fixture("arrays/mouthguard-tetra.json")),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert!(
        o.status.success() && stderr(&o).is_empty(),
        "{}",
        stderr(&o)
    );
}

#[test]
fn duplicate_columns_and_byte_order_marks() {
    let d = tmp("columns");
    let (array, data) = small_data(&d);
    let text = std::fs::read_to_string(&data).unwrap();
    // A channel column twice, and t twice.
    let header = text.lines().next().unwrap().to_owned();
    let dup = text.replacen(&header, &format!("{header},s1_y"), 1);
    std::fs::write(d.join("dup.csv"), dup).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&d.join("dup.csv")),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_refused(&o, &["dup.csv", "line 1", "\"s1_y\"", "twice"]);
    let dup_t = text.replacen(&header, &format!("{header},t"), 1);
    std::fs::write(d.join("dupt.csv"), dup_t).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&d.join("dupt.csv")),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_refused(&o, &["dupt.csv", "\"t\"", "twice"]);
    // A UTF-8 BOM before the header (Excel): accepted, the same result.
    std::fs::write(d.join("bom.csv"), format!("\u{feff}{text}")).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&d.join("bom.csv")),
        "--out",
        s(&d.join("k_bom.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert!(o.status.success());
    let kin = std::fs::read(d.join("k.csv")).unwrap();
    assert_eq!(std::fs::read(d.join("k_bom.csv")).unwrap(), kin);
    // The kinematics reader and the points reader take a BOM too.
    let mut bom_kin = "\u{feff}".as_bytes().to_vec();
    bom_kin.extend_from_slice(&kin);
    std::fs::write(d.join("kb.csv"), bom_kin).unwrap();
    let o = run(&["metrics", s(&d.join("kb.csv"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(d.join("p.csv"), "\u{feff}x,y,z\n0,0,0\n").unwrap();
    let o = run(&[
        "field",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--points",
        s(&d.join("p.csv")),
        "--out",
        s(&d.join("f.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn stl_corner_cases() {
    let d = tmp("stl");
    let (array, data) = small_data(&d);
    // A valid binary STL whose header starts with "solid": read as binary.
    let mut b = vec![b' '; 80];
    b[..11].copy_from_slice(b"solid exprt");
    b.extend_from_slice(&1u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 12]);
    for v in [[0.0f32, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.01, 0.0]] {
        for c in v {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    b.extend_from_slice(&[0u8; 2]);
    std::fs::write(d.join("solid.stl"), &b).unwrap();
    let o = run(&[
        "field",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--points",
        s(&d.join("solid.stl")),
        "--out",
        s(&d.join("f.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("f.csv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    // An empty ASCII STL: "no facets".
    std::fs::write(d.join("empty.stl"), "solid e\nendsolid e\n").unwrap();
    let o = run(&[
        "field",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--points",
        s(&d.join("empty.stl")),
        "--out",
        s(&d.join("f2.csv")),
    ]);
    assert_refused(&o, &["empty.stl", "no facets"]);
    // A truncated binary STL: a byte offset, never "line 0".
    std::fs::write(d.join("short.stl"), &b[..100]).unwrap();
    let o = run(&[
        "field",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--points",
        s(&d.join("short.stl")),
        "--out",
        s(&d.join("f3.csv")),
    ]);
    assert_refused(&o, &["short.stl", "byte offset 100"]);
    assert!(!stderr(&o).contains("line 0"));
}

#[test]
fn long_fields_are_quoted_short_and_usage_errors_are_clear() {
    let d = tmp("messages");
    let (array, data) = small_data(&d);
    let text = std::fs::read_to_string(&data).unwrap();
    let long = "x".repeat(5_000_000);
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[2] = lines[2].replacen(',', &format!(",{long}X,"), 1);
    let bad: String = lines.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("long.csv"), bad).unwrap();
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&d.join("long.csv")),
        "--out",
        s(&d.join("k.csv")),
    ]);
    assert_refused(&o, &["long.csv", "line 3", "bytes)"]);
    assert!(
        stderr(&o).len() < 400,
        "{} bytes of message",
        stderr(&o).len()
    );
    // --cfc -60: the class is invalid (not "unexpected argument").
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&d.join("k.csv")),
        "--cfc",
        "-60",
    ]);
    assert_refused(&o, &["-60", "channel frequency class"]);
    // No subcommand: says one is needed and lists them.
    let o = run(&[]);
    assert_refused(
        &o,
        &["subcommand", "demo", "reconstruct", "metrics", "field"],
    );
}

#[test]
fn compare_mismatches_name_both_files() {
    let d = tmp("compare");
    let (array, data) = small_data(&d);
    let k1 = d.join("k1.csv");
    let o = reconstruct(&array, &data, &k1, &[]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&k1).unwrap();
    let shorter: String = text.lines().take(10).map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("k2.csv"), shorter).unwrap();
    let o = run(&["compare", s(&k1), s(&d.join("k2.csv"))]);
    assert_refused(&o, &["k1.csv", "k2.csv"]);
    // Same length, one time moved (the 3rd row, line 4 of the file): both files and the line.
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let (t3, rest) = lines[3].split_once(',').unwrap();
    let moved = t3.parse::<f64>().unwrap() + 1e-6;
    lines[3] = format!("{moved},{rest}");
    let moved_text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("k3.csv"), moved_text).unwrap();
    let o = run(&["compare", s(&k1), s(&d.join("k3.csv"))]);
    assert_refused(&o, &["k1.csv", "k3.csv", "line 4"]);
}

/// A gain of 0 or −1, or an offset of 1e308, is refused as the array file's value that it is,
/// naming the field and the rule (f85aa45 called a zero gain "not finite" and blamed the offset
/// on the data file's line 2).
#[test]
fn out_of_range_gains_and_offsets_are_named_as_such() {
    let d = tmp("gain-range");
    let (array, data) = small_data(&d);
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&array).unwrap()).unwrap();
    for (what, value, rule) in [
        ("gain", 0.0, "between 1e-6 and 1e6"),
        ("gain", -1.0, "between 1e-6 and 1e6"),
        ("offset", 1e308, "within ±1e6"),
    ] {
        let mut v = spec.clone();
        v["sensors"][0][what] = serde_json::json!([value, 0.5, 0.5]);
        if what == "gain" {
            v["sensors"][0][what] = serde_json::json!([value, 1.0, 1.0]);
        }
        let bad = d.join("bad.json");
        std::fs::write(&bad, v.to_string()).unwrap();
        let o = run(&[
            "reconstruct",
            "--array",
            s(&bad),
            "--data",
            s(&data),
            "--out",
            s(&d.join("k.csv")),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(e.contains(&format!("{what}[0]")) && e.contains(rule), "{e}");
        assert!(
            e.contains("bad.json") && !e.contains("d.csv") && !e.contains("not finite"),
            "{e}"
        );
    }
}

/// SIGTERM at many moments of a folder-form ISO-MME output (13 files staged one after the
/// other): never a temporary left in the folder or its `Channel/` (f85aa45 left
/// `Channel/.H.00N.*.tmp` in about half the kills: a temporary created but not yet registered
/// when the handler ran).
#[test]
fn sigterm_during_a_folder_form_output_leaves_no_temporary() {
    let d = tmp("signal-mme");
    let (array, data) = still_record(&d, 200_000);
    let out_dir = d.join("out");
    let temporaries = |dir: &Path| -> Vec<String> {
        let mut left = Vec::new();
        for sub in [dir.to_owned(), dir.join("Channel")] {
            if let Ok(entries) = std::fs::read_dir(&sub) {
                left.extend(
                    entries
                        .flatten()
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .filter(|n| n.starts_with('.')),
                );
            }
        }
        left
    };
    let mut signalled = 0;
    for attempt in 0..16u64 {
        let _ = std::fs::remove_dir_all(&out_dir);
        std::fs::create_dir_all(&out_dir).unwrap();
        let out = out_dir.join("H.mme");
        let mut child = reconstruct_command(&array, &data, &out)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Once the first temporary exists, wait a little longer each attempt, then signal.
        let start = std::time::Instant::now();
        while temporaries(&out_dir).is_empty()
            && child.try_wait().unwrap().is_none()
            && start.elapsed().as_secs() < 60
        {
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        std::thread::sleep(std::time::Duration::from_millis(attempt * 3));
        let _ = Command::new("kill")
            .args(["-15", &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        if status.code() == Some(143) {
            signalled += 1;
        }
        let left = temporaries(&out_dir);
        assert!(left.is_empty(), "attempt {attempt}: left behind {left:?}");
    }
    println!("{signalled} of 16 runs ended by the signal");
    assert!(
        signalled > 0,
        "every run finished before its signal: nothing was tested"
    );
}
