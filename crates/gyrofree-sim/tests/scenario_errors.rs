//! Bad scenarios give errors that name the field: non-SPD or non-symmetric inertia, principal
//! moments violating the triangle inequality, a time step that does not divide the sample interval,
//! unknown fields and enum values, non-positive durations, negative sensor errors.

use gyrofree_sim::Scenario;

fn with(body: &str, rest: &str) -> String {
    format!(
        r#"{{"body": {body}, "duration": 0.01, "time_step": 1e-5, "sample_rate": 1000 {rest}}}"#
    )
}

const BODY: &str = r#"{"mass": 4.5, "inertia": [[0.016,0,0],[0,0.024,0],[0,0,0.022]]}"#;

#[test]
fn errors_name_the_field() {
    let cases = [
        (
            with(r#"{"mass": 1, "inertia": [[1,0,0],[0,-1,0],[0,0,1]]}"#, ""),
            "body.inertia: not positive definite",
        ),
        (
            with(r#"{"mass": 1, "inertia": [[1,0.5,0],[0,1,0],[0,0,1]]}"#, ""),
            "body.inertia: not symmetric",
        ),
        (
            with(r#"{"mass": 1, "inertia": [[1,0,0],[0,1,0],[0,0,5]]}"#, ""),
            "triangle inequality",
        ),
        (
            with(r#"{"mass": 0, "inertia": [[1,0,0],[0,1,0],[0,0,1]]}"#, ""),
            "body.mass",
        ),
        (
            with(BODY, "").replace("1e-5", "3e-5"),
            "time_step: 0.00003 s does not divide",
        ),
        (with(BODY, r#", "colour": 1"#), "unknown field `colour`"),
        (with(BODY, r#", "scheme": "rk4""#), "unknown variant `rk4`"),
        (
            with(
                BODY,
                r#", "loads": [{"kind":"torque","frame":"body","shape":"square","start":0,"duration":1,"peak":[1,0,0]}]"#,
            ),
            "unknown variant `square`",
        ),
        (
            with(
                BODY,
                r#", "loads": [{"kind":"torque","frame":"body","shape":"haversine","start":0,"duration":0,"peak":[1,0,0]}]"#,
            ),
            "loads[0].duration",
        ),
        (
            with(BODY, r#", "sensor_errors": {"noise_std": -1}"#),
            "sensor_errors.noise_std",
        ),
        (
            with(BODY, r#", "initial": {"orientation": [0,0,0,0]}"#),
            "initial.orientation",
        ),
        (
            with(BODY, "").replace("\"duration\": 0.01", "\"duration\": -1"),
            "duration: must be positive",
        ),
        ("{\"body\": ".to_string(), "line 1 column"),
    ];
    for (text, want) in cases {
        let err = parse(&text).unwrap_err();
        assert!(
            err.contains(want),
            "for {text}\n  got: {err}\n  want: {want}"
        );
    }
    assert!(parse(&with(BODY, "")).is_ok());
}

#[test]
fn fixtures_are_valid_and_realistic() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let sc = parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let tr = gyrofree_sim::simulate(&sc).unwrap();
        assert!(
            tr.samples
                .iter()
                .all(|s| s.omega.iter().all(|x| x.is_finite()))
        );
        n += 1;
    }
    assert!(n >= 3);
    // The helmet impact is in the range the issue asks for.
    let sc = parse(&std::fs::read_to_string(format!("{dir}/helmet-impact.json")).unwrap()).unwrap();
    let tr = gyrofree_sim::simulate(&sc).unwrap();
    let peak =
        |f: &dyn Fn(&gyrofree_sim::TrueState) -> f64| tr.samples.iter().map(f).fold(0.0, f64::max);
    let g = gyrofree_record::STANDARD_GRAVITY;
    let pla = peak(&|s| (s.acceleration - tr.gravity).norm()) / g;
    let prv = peak(&|s| s.omega.norm());
    let pra = peak(&|s| s.alpha.norm());
    eprintln!("helmet impact: PLA {pla:.1} g, PRV {prv:.1} rad/s, PRA {pra:.0} rad/s²");
    assert!((50.0..=100.0).contains(&pla), "PLA {pla} g");
    assert!((20.0..=50.0).contains(&prv), "PRV {prv}");
    assert!((3000.0..=8000.0).contains(&pra), "PRA {pra}");
    assert_eq!(tr.samples.len(), 1201);
}

/// Parses and validates a scenario's JSON text, as the file reader does.
fn parse(text: &str) -> Result<Scenario, String> {
    let s: Scenario = serde_json::from_str(text).map_err(|e| e.to_string())?;
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}
