//! ISO-MME in and out, as a user runs it, on the fixtures written by the peer library pyisomme
//! (`fixtures/isomme/make_fixture.py`): the test as its `.mme` file, its folder and a `.zip`,
//! re-encoded in Windows-1252 with CRLF; our ISO-MME output read back; the measures of both;
//! bad tests refused naming the channel file and line or key.

mod common;
use common::{fixture, reconstruct, run, run_limited, s, stderr, tmp};
use std::path::{Path, PathBuf};

/// The rows of a CSV file (header dropped) as numbers.
fn rows(p: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// Largest |a − b| over every value, relative to the largest |b| of its column.
fn max_rel_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    let cols = b[0].len();
    (0..cols)
        .map(|c| {
            let scale = b.iter().map(|r| r[c].abs()).fold(1e-300, f64::max);
            a.iter()
                .zip(b)
                .map(|(x, y)| (x[c] - y[c]).abs() / scale)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

fn iso_array() -> PathBuf {
    fixture("isomme/dummy-head-array.json")
}

/// The fixture test copied into `dir`, its `.mme` and channel files passed through `edit`.
fn copy_test(dir: &Path, edit: impl Fn(&str, Vec<u8>) -> Vec<u8>) -> PathBuf {
    let src = fixture("isomme/dummy-head");
    let dst = dir.join("dummy-head");
    std::fs::create_dir_all(dst.join("Channel")).unwrap();
    for rel in std::fs::read_dir(src.join("Channel"))
        .unwrap()
        .map(|e| format!("Channel/{}", e.unwrap().file_name().to_string_lossy()))
        .chain(["DUMMY.mme".to_owned()])
    {
        let bytes = std::fs::read(src.join(&rel)).unwrap();
        std::fs::write(dst.join(&rel), edit(&rel, bytes)).unwrap();
    }
    dst
}

#[test]
fn a_peer_written_test_reconstructs_as_its_values_in_csv() {
    let d = tmp("peer");
    let csv_out = d.join("csv.csv");
    let o = reconstruct(
        &fixture("arrays/nine-accelerometer-3222.json"),
        &fixture("isomme/dummy-head.csv"),
        &csv_out,
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let want = rows(&csv_out);
    // Windows-1252 text with CRLF line ends, as other tools write it.
    let latin = copy_test(&d, |_, bytes| {
        let text = String::from_utf8(bytes).unwrap();
        let (enc, _, bad) = encoding_lite::to_windows_1252(&text.replace('\n', "\r\n"));
        assert!(!bad);
        enc
    });
    assert!(std::str::from_utf8(&std::fs::read(latin.join("DUMMY.mme")).unwrap()).is_err());
    for data in [
        fixture("isomme/dummy-head/DUMMY.mme"),
        fixture("isomme/dummy-head"),
        fixture("isomme/dummy-head.zip"),
        latin.clone(),
    ] {
        let out = d.join("iso.csv");
        let o = reconstruct(&iso_array(), &data, &out, &[]);
        assert!(o.status.success(), "{}: {}", data.display(), stderr(&o));
        assert_eq!(stderr(&o), "");
        let got = rows(&out);
        let diff = max_rel_diff(&got, &want);
        eprintln!("{}: {diff:e}", data.display());
        assert!(diff <= 1e-12, "{}: {diff:e}", data.display());
    }
}

#[test]
fn our_iso_mme_output_reads_back_and_measures_as_the_csv_output() {
    let d = tmp("out");
    let data = fixture("isomme/dummy-head");
    let csv = d.join("k.csv");
    let o = reconstruct(&iso_array(), &data, &csv, &["--output-cfc", "180"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let kin = rows(&csv);
    for out in [d.join("OUT.mme"), d.join("OUT.zip")] {
        let o = reconstruct(&iso_array(), &data, &out, &["--output-cfc", "180"]);
        assert!(o.status.success(), "{}", stderr(&o));
        // The measures read the AV, AA and AC channels back: equal to the CSV output's.
        let m_iso = run(&["metrics", s(&out), "--json"]);
        let m_csv = run(&["metrics", s(&csv), "--json"]);
        assert!(m_iso.status.success(), "{}", stderr(&m_iso));
        assert_eq!(
            String::from_utf8_lossy(&m_iso.stdout),
            String::from_utf8_lossy(&m_csv.stdout),
            "{}",
            out.display()
        );
    }
    // The folder form: OUT.mme and Channel/OUT.chn, OUT.001 … OUT.012; codes from the input's
    // object, position and dummy, class C for CFC 180; the input's keys carried.
    let chn = std::fs::read_to_string(d.join("Channel/OUT.chn")).unwrap();
    assert!(chn.contains("Number of channels          :12"), "{chn}");
    for code in ["11HEAD0000H3AVXC", "11HEAD0000H3AARC", "11HEAD0000H3ACZC"] {
        assert!(chn.contains(code), "{code}: {chn}");
    }
    let mme = std::fs::read_to_string(d.join("OUT.mme")).unwrap();
    assert!(
        mme.contains("Prüfstand Süd") && mme.contains("Data source                 :calculation")
    );
    let ch1 = std::fs::read_to_string(d.join("Channel/OUT.001")).unwrap();
    assert!(ch1.contains("Unit                        :rad/s\n"));
    // Values print so they read back to the same f64: the first ω_x equals the CSV's.
    let first: f64 = ch1
        .lines()
        .find(|l| !l.contains(':'))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(first.to_bits(), kin[0][1].to_bits());
}

#[test]
fn bad_tests_are_refused_naming_the_channel_file_and_line_or_key() {
    let d = tmp("bad");
    type Edit = Box<dyn Fn(&str, Vec<u8>) -> Vec<u8>>;
    let on = |file: &'static str, f: fn(String) -> String| -> Edit {
        Box::new(move |rel: &str, bytes: Vec<u8>| {
            if rel.ends_with(file) {
                f(String::from_utf8(bytes).unwrap()).into_bytes()
            } else {
                bytes
            }
        })
    };
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "corrupt value",
            on("DUMMY.003", |t| t.replacen("\n0.", "\n0.1x", 1)),
            vec!["DUMMY.003: line 13", "cannot read \"0.1x"],
        ),
        (
            "missing channel",
            on("DUMMY.chn", |t| {
                t.replace("11HEADCZ00H3ACYA", "11HEADCZ00H3FOYA")
            }),
            vec![
                "array column \"11HEADCZ00H3ACYA\"",
                "no channel of the test matches",
            ],
        ),
        (
            "not an acceleration",
            on("DUMMY.005", |t| t.replace(":m / s2\n", ":deg/s\n")),
            vec![
                "DUMMY.005: line 6, key \"Unit\"",
                "angular velocity, not an acceleration",
            ],
        ),
        (
            "different sampling",
            on("DUMMY.007", |t| {
                t.lines()
                    .map(|l| {
                        if l.starts_with("Sampling interval") {
                            "Sampling interval           :0.0001".to_owned()
                        } else {
                            l.to_owned()
                        }
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
            }),
            vec!["DUMMY.007: line 2, key \"Sampling interval\"", "must share"],
        ),
        (
            "NOVALUE inside",
            on("DUMMY.002", |t| {
                t.replacen("\n0.035960\n", "\nNOVALUE\n", 1)
            }),
            vec!["DUMMY.002: line 13: NOVALUE inside the record"],
        ),
        (
            "sample count",
            on("DUMMY.004", |t| {
                t.replace(
                    "Number of samples           :1201",
                    "Number of samples           :1200",
                )
            }),
            vec![
                "DUMMY.004: line",
                "key \"Number of samples\"",
                "1200 samples, the file has 1201",
            ],
        ),
    ];
    for (what, edit, want) in cases {
        let case = d.join(what.replace(' ', "-"));
        std::fs::create_dir_all(&case).unwrap();
        let test = copy_test(&case, edit);
        let out = case.join("k.csv");
        let o = reconstruct(&iso_array(), &test, &out, &[]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {e}");
        assert_eq!(e.lines().count(), 1, "{what}: {e}");
        for w in want {
            assert!(e.contains(w), "{what}: want {w:?} in {e}");
        }
        assert!(!out.exists(), "{what}");
    }
    // An output that would replace the input test's .mme is refused before anything is read.
    let test = copy_test(&d.join("same"), |_, b| b);
    let o = reconstruct(&iso_array(), &test, &test.join("DUMMY.mme"), &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
}

/// Windows-1252 encoding of the few non-ASCII characters the fixture has (the test crate has
/// no encoding dependency).
mod encoding_lite {
    pub fn to_windows_1252(text: &str) -> (Vec<u8>, (), bool) {
        let mut out = Vec::new();
        let mut bad = false;
        for c in text.chars() {
            match c as u32 {
                0..=0x7F | 0xA0..=0xFF => out.push(c as u32 as u8),
                _ => bad = true,
            }
        }
        (out, (), bad)
    }
}

/// Every file of a folder, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// An ISO-MME output never replaces a file of the input test: not its `.mme` under another
/// case of the extension (`DUMMY.MME`), not its channel files (the output's `Channel/NAME.00N`),
/// not a channel file given as the input. Each is refused before anything is written, and the
/// input test is left byte for byte as it was.
#[test]
fn an_output_test_never_replaces_a_file_of_the_input_test() {
    let d = tmp("iso-guard");
    let t = d.join("T");
    copy_dir(&fixture("isomme/dummy-head"), &t);
    let array = fixture("isomme/dummy-head-array.json");
    let mme = std::fs::read_dir(&t)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "mme"))
        .unwrap();
    let stem = mme.file_stem().unwrap().to_str().unwrap().to_owned();
    let before = snapshot(&t);
    let channel = t.join("Channel").join(format!("{stem}.001"));
    assert!(channel.is_file());
    for (data, out) in [
        (t.clone(), t.join(format!("{stem}.MME"))),
        (t.clone(), t.join(format!("{stem}.mme"))),
        (mme.clone(), t.join(format!("{stem}.mme"))),
        (channel.clone(), t.join(format!("{stem}.MME"))),
    ] {
        let o = reconstruct(&array, &data, &out, &[]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{} → {}: {}",
            data.display(),
            out.display(),
            stderr(&o)
        );
        assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
        assert_eq!(
            snapshot(&t),
            before,
            "{} → {} changed the input",
            data.display(),
            out.display()
        );
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        let q = to.join(e.file_name());
        if p.is_dir() {
            copy_dir(&p, &q);
        } else {
            std::fs::copy(&p, &q).unwrap();
        }
    }
}

/// A declared sample count is not trusted: `Number of samples :99999999999` in a 30 KB channel
/// file, read under a 1.5 GiB address-space limit, is refused naming the key (f85aa45 reserved
/// 2 GiB up front and aborted).
#[test]
fn a_huge_declared_sample_count_reserves_nothing_and_is_refused() {
    let d = tmp("iso-count");
    let t = d.join("T");
    copy_dir(&fixture("isomme/dummy-head"), &t);
    let ch = t.join("Channel/DUMMY.001");
    let text = std::fs::read_to_string(&ch).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("Number of samples"))
        .unwrap()
        .to_owned();
    let (key, _) = line.split_once(':').unwrap();
    std::fs::write(&ch, text.replace(&line, &format!("{key}:99999999999"))).unwrap();
    let array = fixture("isomme/dummy-head-array.json");
    let out = d.join("k.csv");
    let o = run_limited(
        1500000,
        &[
            "reconstruct",
            "--array",
            s(&array),
            "--data",
            s(&t),
            "--out",
            s(&out),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("Number of samples"), "{}", stderr(&o));
    assert!(stderr(&o).contains("DUMMY.001"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// A test reads its own channel list and channel files only: with `DUMMY.chn` or `DUMMY.006`
/// missing, or all of the test's files missing, another test's `OTHER.chn` / `OTHER.006` in the
/// same `Channel/` folder is not taken (f85aa45 used them, exit 0; a70361e still took a folder's
/// only `.chn`); of two tests whose names differ only in case, each reads its own
/// files (f85aa45 gave `h.mme` the channels of `H.mme`).
#[test]
fn a_test_reads_only_its_own_channel_files() {
    let d = tmp("iso-own");
    let array = fixture("isomme/dummy-head-array.json");
    let with_other = |name: &str| {
        let t = d.join(name);
        copy_dir(&fixture("isomme/dummy-head"), &t);
        let ch = t.join("Channel");
        for e in std::fs::read_dir(&ch).unwrap().flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if let Some(rest) = n.strip_prefix("DUMMY.") {
                std::fs::copy(e.path(), ch.join(format!("OTHER.{rest}"))).unwrap();
            }
        }
        t
    };
    let a = with_other("A");
    std::fs::remove_file(a.join("Channel/DUMMY.chn")).unwrap();
    let b = with_other("B");
    std::fs::remove_file(b.join("Channel/DUMMY.006")).unwrap();
    // Only another test's files in Channel/ (its OTHER.chn the folder's one .chn): not this
    // test's.
    let c = with_other("C");
    for e in std::fs::read_dir(c.join("Channel")).unwrap().flatten() {
        if e.file_name().to_string_lossy().starts_with("DUMMY.") {
            std::fs::remove_file(e.path()).unwrap();
        }
    }
    for (t, want) in [(&a, "DUMMY.chn"), (&b, "006"), (&c, "no DUMMY.chn")] {
        let out = d.join("k.csv");
        let o = reconstruct(&array, t, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(want), "{}", stderr(&o));
        assert!(!out.exists());
    }
    // H.mme and h.mme side by side (our own output tests, h filtered at CFC 60): each test's
    // measures are those of the same test alone in a folder.
    let u = d.join("U");
    std::fs::create_dir_all(&u).unwrap();
    let src = fixture("isomme/dummy-head.zip");
    let write = |out: &Path, cfc: Option<&str>| {
        let mut args = vec![
            "reconstruct",
            "--array",
            s(&array),
            "--data",
            s(&src),
            "--out",
            s(out),
        ];
        if let Some(c) = cfc {
            args.extend(["--output-cfc", c]);
        }
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    write(&u.join("H.mme"), None);
    write(&u.join("h.mme"), Some("60"));
    let alone = d.join("alone");
    std::fs::create_dir_all(&alone).unwrap();
    write(&alone.join("h.mme"), Some("60"));
    let metrics = |p: &Path| {
        let o = run(&["metrics", s(p), "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let (side, own) = (metrics(&u.join("h.mme")), metrics(&alone.join("h.mme")));
    assert_eq!(side, own, "h.mme beside H.mme reads other channels");
    assert_ne!(metrics(&u.join("H.mme"))["pla_g"], own["pla_g"]);
}

/// Two array columns that reach one channel (an exact code and a wildcard) are refused naming
/// both (f85aa45 accepted them and counted the sensor twice), as an exact duplicate is.
#[test]
fn two_columns_reading_one_channel_are_refused() {
    let d = tmp("iso-twice");
    let text = std::fs::read_to_string(fixture("isomme/dummy-head-array.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["sensors"][1]["columns"][1] = "11HEAD0000H3ACX?".into();
    let array = d.join("a.json");
    std::fs::write(&array, v.to_string()).unwrap();
    let out = d.join("k.csv");
    let data = fixture("isomme/dummy-head.zip");
    let o = reconstruct(&array, &data, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("11HEAD0000H3ACXA") && e.contains("11HEAD0000H3ACX?") && e.contains("both read"),
        "{e}"
    );
    assert!(!out.exists());
}

/// Header lines and ISO-MME files are capped (FORMATS.md): a 200 KB `Unit` value in a channel
/// file and a 200 KB `Comments` line in the `.mme` are refused naming the file, the line and
/// the cap (f85aa45 held several copies of such a line: 905 MB of memory for a 100 MB `Unit`).
#[test]
fn huge_header_lines_are_refused_naming_the_cap() {
    let d = tmp("iso-caps");
    let array = fixture("isomme/dummy-head-array.json");
    let long = "x".repeat(200 << 10);
    for (file, key) in [("Channel/DUMMY.001", "Unit"), ("DUMMY.mme", "Comments")] {
        let t = d.join(key);
        copy_dir(&fixture("isomme/dummy-head"), &t);
        let p = t.join(file);
        let text = std::fs::read_to_string(&p).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        let at = lines.iter().position(|l| l.starts_with(key)).unwrap_or(1);
        lines.insert(at + 1, format!("{key:<28}:{long}"));
        std::fs::write(&p, lines.join("\r\n") + "\r\n").unwrap();
        let out = d.join("k.csv");
        let o = reconstruct(&array, &t, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(file.rsplit('/').next().unwrap())
                && e.contains(&format!("line {}", at + 2))
                && e.contains("64 KB cap"),
            "{e}"
        );
        assert!(!out.exists());
    }
}

/// `--out X/DUMMY.mme` where `X/Channel` is a link to the input test's `Channel/` would write the
/// input's channel files through the link: refused by identity (device and inode), the input
/// left as it was.
#[test]
fn an_output_through_a_linked_channel_folder_is_refused() {
    let d = tmp("iso-link");
    let t = d.join("T");
    copy_dir(&fixture("isomme/dummy-head"), &t);
    let x = d.join("X");
    std::fs::create_dir_all(&x).unwrap();
    std::os::unix::fs::symlink(t.join("Channel"), x.join("Channel")).unwrap();
    let before = snapshot(&t);
    let array = fixture("isomme/dummy-head-array.json");
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&t),
        "--out",
        s(&x.join("DUMMY.mme")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
    assert_eq!(snapshot(&t), before);
    assert!(!x.join("DUMMY.mme").exists());
}

/// Four zip bombs (a channel entry expanding past the 256 MB cap, in lines of 23 bytes) read by
/// `batch --jobs 4` in an 800 MB address space: every row names the cap, none says "out of
/// memory" — channel files are parsed as they are read, never held (d93d2f4 held each one's
/// 256 MB of bytes beside its values: peak RSS 797 MB against 360 MB, and three of the four rows
/// said "out of memory" under this limit).
#[test]
fn zip_bombs_in_a_batch_are_refused_naming_the_cap_in_bounded_memory() {
    use std::io::Write as _;
    let d = tmp("iso-bombs");
    let src = fixture("isomme/dummy-head");
    let bomb = d.join("bomb0.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&bomb).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut names = vec!["DUMMY.mme".to_owned(), "Channel/DUMMY.chn".to_owned()];
    names.extend((1..=9).map(|i| format!("Channel/DUMMY.{i:03}")));
    for name in &names {
        z.start_file(name.as_str(), opts).unwrap();
        let bytes = std::fs::read(src.join(name)).unwrap();
        if name.ends_with(".001") {
            let text = String::from_utf8(bytes).unwrap();
            for l in text.lines().filter(|l| l.contains(':')) {
                z.write_all(format!("{l}\r\n").as_bytes()).unwrap();
            }
            let block = b"-0.000000000000000001\r\n".repeat(1 << 16);
            for _ in 0..(300 << 20) / block.len() {
                z.write_all(&block).unwrap();
            }
        } else {
            z.write_all(&bytes).unwrap();
        }
    }
    z.finish().unwrap();
    let mut recs = vec![bomb.clone()];
    for i in 1..4 {
        let p = d.join(format!("bomb{i}.zip"));
        std::fs::copy(&bomb, &p).unwrap();
        recs.push(p);
    }
    let sum = d.join("sum.csv");
    let array = fixture("isomme/dummy-head-array.json");
    let mut args = vec![
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&sum),
        "--jobs",
        "4",
    ];
    args.extend(recs.iter().map(|p| s(p)));
    let o = run_limited(800_000, &args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let text = std::fs::read_to_string(&sum).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "{text}");
    for r in rows {
        assert!(
            r.contains("DUMMY.001") && r.contains("larger than 256 MB"),
            "{r}"
        );
    }
}

/// A dummy head's CG triad (in g) and three angular-rate sensors (`…AV…`, in deg/s) written by
/// pyisomme (`fixtures/isomme/make_rate_fixture.py`), read through `--data TEST.zip`: the same
/// kinematics as its values in CSV (accelerations in m/s², rates in the array's deg/s). A rate
/// channel whose unit is an acceleration is refused naming its file, the `Unit` line and both
/// dimensions.
#[test]
fn a_peer_written_dummy_head_with_rate_sensors_reconstructs_as_its_csv() {
    let d = tmp("peer-rates");
    let array = fixture("arrays/dummy-cg-rates.json");
    let (from_csv, from_zip) = (d.join("csv.csv"), d.join("zip.csv"));
    for (data, out) in [
        (fixture("isomme/dummy-rates.csv"), &from_csv),
        (fixture("isomme/dummy-rates.zip"), &from_zip),
    ] {
        let o = reconstruct(&array, &data, out, &[]);
        assert!(o.status.success(), "{}: {}", data.display(), stderr(&o));
        assert_eq!(stderr(&o), "", "{}", data.display());
    }
    let diff = max_rel_diff(&rows(&from_zip), &rows(&from_csv));
    assert!(diff <= 1e-12, "{diff:e}");
    // The same test with the X rate channel's unit turned into an acceleration.
    let t = d.join("T");
    let mut z =
        zip::ZipArchive::new(std::fs::File::open(fixture("isomme/dummy-rates.zip")).unwrap())
            .unwrap();
    z.extract(&t).unwrap();
    let chn = std::fs::read_to_string(t.join("Channel/DUMMYR.chn")).unwrap();
    let number = chn
        .lines()
        .find(|l| l.contains("11HEAD0000H3AVXA"))
        .and_then(|l| l.split(':').next())
        .and_then(|k| k.trim().rsplit(' ').next())
        .unwrap()
        .to_owned();
    let file = t.join(format!("Channel/DUMMYR.{number}"));
    let text = std::fs::read_to_string(&file).unwrap();
    let unit_line = text.lines().position(|l| l.starts_with("Unit")).unwrap() + 1;
    let edited: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with("Unit") {
                format!("{}:g", l.split(':').next().unwrap())
            } else {
                l.to_owned()
            }
        })
        .collect();
    std::fs::write(&file, edited.join("\n") + "\n").unwrap();
    let out = d.join("bad.csv");
    let o = reconstruct(&array, &t, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("DUMMYR.{number}"))
            && e.contains(&format!("line {unit_line}"))
            && e.contains("an acceleration, not an angular velocity"),
        "{e}"
    );
    assert!(!out.exists());
}

/// A channel file whose `Unit` line is 1 MB (past the 64 KB cap for a line): exit 2 naming the
/// channel file, line 6 and the key `Unit` (the key was not named before).
#[test]
fn an_overlong_header_line_names_its_key() {
    let d = tmp("iso-long-key");
    let t = d.join("T");
    copy_dir(&fixture("isomme/dummy-head"), &t);
    let ch = t.join("Channel/DUMMY.001");
    let text = std::fs::read_to_string(&ch).unwrap();
    let long = format!("Unit                        :{}", "g".repeat(1 << 20));
    let text = text.replacen("Unit                        :g", &long, 1);
    std::fs::write(&ch, text).unwrap();
    let out = d.join("k.csv");
    let o = reconstruct(&fixture("isomme/dummy-head-array.json"), &t, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    for want in ["DUMMY.001", "line 6", "key \"Unit\"", "64 KB"] {
        assert!(e.contains(want), "{e} lacks {want}");
    }
    assert!(!out.exists());
}

/// `reconstruct --out H.mme` of a data CSV whose times are not uniform: exit 2 naming the data
/// file and its first uneven line (the message named only H.mme before), nothing written.
#[test]
fn uneven_times_for_an_isomme_output_name_the_data_line() {
    let d = tmp("iso-uneven");
    let data = fixture("isomme/dummy-head.csv");
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    // Line 11 (sample 10) 10 µs late.
    let (t, rest) = lines[10].split_once(',').unwrap();
    let late = t.parse::<f64>().unwrap() + 1e-5;
    lines[10] = format!("{late},{rest}");
    let uneven = d.join("D.csv");
    std::fs::write(&uneven, lines.join("\n") + "\n").unwrap();
    let out = d.join("H.mme");
    let o = reconstruct(
        &fixture("arrays/nine-accelerometer-3222.json"),
        &uneven,
        &out,
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    for want in ["D.csv", "line 11", "not uniformly sampled", "H.mme"] {
        assert!(e.contains(want), "{e} lacks {want}");
    }
    assert!(!out.exists());
    assert!(!d.join("Channel").exists());
}
