//! Arrays with angular-rate sensors at the command line: bad rate sensors refused with the file
//! and field named (exit 2, nothing written), and a simulated mouthguard (one triad + a clipping
//! gyroscope in deg/s) through `simulate`, `reconstruct` and `metrics`.

mod common;
use common::*;

const MOUTHGUARD: &str = r#"{
  "name": "mouthguard", "acceleration_unit": "g", "reference_point": [0.05, 0.0, 0.0],
  "sensors": [ { "name": "a", "position": [0.0, 0.0, 0.0],
    "axes": [[0.8, 0.6, 0.0], [-0.6, 0.8, 0.0], [0.0, 0.0, 1.0]] } ],
  "rate_unit": "deg/s",
  "rate_sensors": [ { "name": "g",
    "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "range": 500 } ]
}"#;

/// Exit 2, one line naming `want` (the file and the field), and no output file.
fn refused(o: &std::process::Output, out: &std::path::Path, want: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    let e = stderr(o);
    for w in want {
        assert!(e.contains(w), "{e:?} lacks {w:?}");
    }
    assert!(!out.exists());
}

/// A rate sensor with no axes, a range ≤ 0, a one-triad array whose rate sensors observe only
/// two axes, a `bias_sd` of 0, of two values for three axes or negative: exit 2 naming the
/// array file and the field (or what is missing).
#[test]
fn bad_rate_sensors_are_refused_naming_the_file_and_field() {
    let d = tmp("rates-bad");
    let data = d.join("d.csv");
    std::fs::write(&data, "t,a_x,a_y,a_z,g_x,g_y,g_z\n0,0,0,1,0,0,0\n").unwrap();
    let out = d.join("k.csv");
    let cases = [
        (
            MOUTHGUARD.replace(
                r#""axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "range""#,
                r#""axes": [], "range""#,
            ),
            vec![
                "a.json",
                "rate_sensors[0] (\"g\").axes",
                "needs 1 to 3 axes, found 0",
            ],
        ),
        (
            MOUTHGUARD.replace(r#""range": 500"#, r#""range": 0"#),
            vec!["a.json", "rate_sensors[0] (\"g\").range = 0", "positive"],
        ),
        (
            MOUTHGUARD.replace(r#""range": 500"#, r#""range": -5"#),
            vec!["a.json", "rate_sensors[0] (\"g\").range = -5"],
        ),
        (
            MOUTHGUARD.replace(
                r#""axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "range""#,
                r#""axes": [[1, 0, 0], [0, 1, 0]], "range""#,
            ),
            vec!["a.json", "only 2 of the three components of ω"],
        ),
        (
            MOUTHGUARD.replace(r#""range": 500"#, r#""range": 500, "bias_sd": 0"#),
            vec!["a.json", "rate_sensors[0] (\"g\").bias_sd = 0", "positive"],
        ),
        (
            MOUTHGUARD.replace(r#""range": 500"#, r#""range": 500, "bias_sd": [1, 2]"#),
            vec!["a.json", "rate_sensors[0] (\"g\")", "bias_sd"],
        ),
        (
            MOUTHGUARD.replace(r#""range": 500"#, r#""range": 500, "bias_sd": [1, -2, 3]"#),
            vec!["a.json", "rate_sensors[0] (\"g\").bias_sd[1] = -2"],
        ),
    ];
    for (json, want) in cases {
        let array = d.join("a.json");
        std::fs::write(&array, json).unwrap();
        let o = reconstruct(&array, &data, &out, &[]);
        refused(&o, &out, &want);
    }
}

/// A mouthguard struck hard enough (850 °/s) that its 500 °/s gyroscope clips: `simulate` writes the rate
/// columns in deg/s clipped at the range, `reconstruct` runs on one triad, says which channel
/// saturates and that nothing bridged it (one triad does not determine α), and `metrics` takes
/// the result.
#[test]
fn a_mouthguard_with_a_clipping_gyroscope_runs_end_to_end() {
    let d = tmp("rates-mouthguard");
    let array = d.join("mg.json");
    std::fs::write(&array, MOUTHGUARD).unwrap();
    let data = d.join("d.csv");
    simulate(&fixture("scenarios/helmet-impact.json"), &array, &data);
    let text = std::fs::read_to_string(&data).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(header, "t,a_x,a_y,a_z,g_x,g_y,g_z,clipped");
    let peak = text
        .lines()
        .skip(1)
        .flat_map(|l| {
            l.split(',')
                .skip(4)
                .take(3)
                .map(|v| v.parse::<f64>().unwrap().abs())
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    assert!((peak - 500.0).abs() <= 1e-9, "{peak}");
    let out = d.join("k.csv");
    let o = reconstruct(&array, &data, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let saturated: Vec<&str> = e
        .lines()
        .filter(|l| l.contains(": rate channel g_"))
        .collect();
    assert_eq!(saturated.len(), 3, "{e}");
    for l in saturated {
        assert!(
            l.starts_with("warning: ") && l.contains("d.csv") && l.contains("not bridged"),
            "{l}"
        );
    }
    let o = run(&["metrics", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A rate reading beyond any motion (1e300 rad/s) is refused at its own line, not where the
/// differences or the orientation would first overflow (they spread it to its neighbours).
#[test]
fn an_overflowing_rate_reading_is_refused_at_its_line() {
    let d = tmp("rates-huge");
    let array = d.join("mg.json");
    std::fs::write(&array, MOUTHGUARD).unwrap();
    let mut text = String::from("t,a_x,a_y,a_z,g_x,g_y,g_z\n");
    for i in 0..40 {
        let g = if i == 20 { "1e300" } else { "0" };
        text.push_str(&format!("{},0,0,1,0,{g},0\n", i as f64 * 1e-3));
    }
    let data = d.join("d.csv");
    std::fs::write(&data, text).unwrap();
    let out = d.join("k.csv");
    let o = reconstruct(&array, &data, &out, &[]);
    refused(&o, &out, &["d.csv", "line 22", "angular-rate reading"]);
}
