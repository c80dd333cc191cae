//! `reconstruct` on records that do not fit a rigid motion and on the 3-2-2-2 package, as a
//! user runs it: `warning:` lines on stderr, exit 0, the quality column above 1 there.

mod common;
use common::{fixture, run, simulate, tmp};

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_turned_sensor_in_the_array_file_warns_and_the_right_file_does_not() {
    let d = tmp("turned");
    let right = fixture("arrays/mouthguard-tetra.json");
    let data = d.join("d.csv");
    simulate(&fixture("scenarios/helmet-impact.json"), &right, &data);
    let out = d.join("k.csv");
    let args = |array: &std::path::Path| {
        [
            "reconstruct".to_owned(),
            "--array".into(),
            s(array).into(),
            "--data".into(),
            s(&data).into(),
            "--out".into(),
            s(&out).into(),
            "--quality".into(),
        ]
    };
    let o = run(&args(&right).each_ref().map(String::as_str));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "the right file warns");
    // Sensor s2's axes turned by 3° about z (the sensor is where the file says, turned).
    let text = std::fs::read_to_string(&right).unwrap();
    let mut v: serde_json_lite::Value = serde_json_lite::parse(&text);
    let (c, sn) = (3f64.to_radians().cos(), 3f64.to_radians().sin());
    v.turn_axes("s2", c, sn);
    let wrong = d.join("wrong.json");
    std::fs::write(&wrong, v.to_string()).unwrap();
    let o = run(&args(&wrong).each_ref().map(String::as_str));
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 1, "{e}");
    assert!(lines[0].starts_with("warning: "), "{e}");
    assert!(
        lines[0].contains("d.csv: sensor s2 does not fit the others"),
        "{e}"
    );
    assert!(lines[0].contains("(orientation)"), "{e}");
    assert!(lines[0].contains("gyrofree check gives the details"), "{e}");
    let kin = std::fs::read_to_string(&out).unwrap();
    let qmax = kin
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(qmax > 1.0, "{qmax}");
}

#[test]
fn the_nine_accelerometer_package_reconstructs_and_sqrt_is_refused() {
    let d = tmp("nine");
    let array = fixture("arrays/nine-accelerometer-3222.json");
    let (data, truth, out) = (d.join("d.csv"), d.join("t.csv"), d.join("k.csv"));
    let o = run(&[
        "simulate",
        "--scenario",
        s(&fixture("scenarios/fast-tumble.json")),
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--truth",
        s(&truth),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let o = run(&["compare", s(&out), s(&truth)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let omega: f64 = text
        .lines()
        .find(|l| l.contains("\"omega\""))
        .and_then(|l| l.split(':').nth(1))
        .map(|x| x.trim().trim_end_matches(',').parse().unwrap())
        .unwrap();
    assert!(omega < 1e-5, "{text}");
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&data),
        "--out",
        s(&d.join("sqrt.csv")),
        "--method",
        "sqrt",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("sqrt method needs all of sym P") && e.contains("fused"),
        "{e}"
    );
    assert!(!d.join("sqrt.csv").exists());
}

/// A minimal JSON value for editing the fixture (the test crate has no JSON dependency).
mod serde_json_lite {
    pub struct Value(String);

    pub fn parse(text: &str) -> Value {
        Value(text.to_owned())
    }

    impl Value {
        /// Turns the axes of the sensor named `name` about the body z axis by the angle of
        /// cosine `c`, sine `s`.
        pub fn turn_axes(&mut self, name: &str, c: f64, s: f64) {
            let at = self.0.find(&format!("\"name\": \"{name}\"")).unwrap();
            let start = at + self.0[at..].find("\"axes\"").unwrap();
            let open = start + self.0[start..].find('[').unwrap();
            // The matching closing bracket of the axes list.
            let mut depth = 0;
            let mut end = open;
            for (i, ch) in self.0[open..].char_indices() {
                match ch {
                    '[' => depth += 1,
                    ']' => {
                        depth -= 1;
                        if depth == 0 {
                            end = open + i + 1;
                            break;
                        }
                    }
                    _ => {}
                }
            }
            let numbers: Vec<f64> = self.0[open..end]
                .split(|ch: char| ch == '[' || ch == ']' || ch == ',' || ch.is_whitespace())
                .filter(|x| !x.is_empty())
                .map(|x| x.parse().unwrap())
                .collect();
            assert_eq!(numbers.len() % 3, 0);
            let turned: Vec<String> = numbers
                .chunks(3)
                .map(|v| {
                    format!(
                        "[{}, {}, {}]",
                        c * v[0] - s * v[1],
                        s * v[0] + c * v[1],
                        v[2]
                    )
                })
                .collect();
            self.0
                .replace_range(open..end, &format!("[{}]", turned.join(", ")));
        }
    }

    impl std::fmt::Display for Value {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(&self.0)
        }
    }
}

/// A record filtered before `reconstruct` reads it (here by `gyrofree filter`, as a DAQ export
/// would be): no false alarm at CFC 180 with nothing declared, none at CFC 60 with `--input-cfc
/// 60`; `batch` and `calibrate` take the flag; a class that is not J211's is refused (exit 2,
/// naming it).
#[test]
fn prefiltered_records_as_a_user_gives_them() {
    let d = tmp("prefiltered");
    let array = fixture("arrays/helmet-six-triad.json");
    let data = d.join("d.csv");
    simulate(&fixture("scenarios/helmet-impact.json"), &array, &data);
    let out = d.join("k.csv");
    for (cfc, declare) in [("180", false), ("60", true)] {
        let filtered = d.join(format!("d{cfc}.csv"));
        let o = run(&[
            "filter",
            "--cfc",
            cfc,
            "--data",
            s(&data),
            "--out",
            s(&filtered),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let mut args = vec![
            "reconstruct",
            "--array",
            s(&array),
            "--data",
            s(&filtered),
            "--out",
            s(&out),
            "--quality",
        ];
        if declare {
            args.extend(["--input-cfc", cfc]);
        }
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(stderr(&o), "", "CFC {cfc}");
        let kin = std::fs::read_to_string(&out).unwrap();
        assert!(kin.lines().next().unwrap().ends_with(",quality"));
        let qmax = kin
            .lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        assert!(qmax <= 1.0, "CFC {cfc}: quality {qmax}");
    }
    let summary = d.join("s.csv");
    let o = run(&[
        "batch",
        "--array",
        s(&array),
        "--out",
        s(&summary),
        "--input-cfc",
        "60",
        s(&d.join("d60.csv")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&[
        "reconstruct",
        "--array",
        s(&array),
        "--data",
        s(&d.join("d60.csv")),
        "--out",
        s(&d.join("k2.csv")),
        "--input-cfc",
        "100",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--input-cfc") && stderr(&o).contains("100"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("k2.csv").exists());
}
