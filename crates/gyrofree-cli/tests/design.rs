//! `gyrofree design` as a user calls it (FORMATS.md "Array design"): the mouthguard and helmet
//! fixtures, the figures it prints, the array file it writes — every position on the surface
//! (by the test's own plane-and-barycentric distance to the STL's facets), the spacing kept —
//! and bad input refused with exit 2 and nothing written.

mod common;

use common::{fixture, run, s, stderr, tmp};
use gyrofree::so3::Vec3;

/// The facets of an ASCII STL (the test's own reader).
fn facets(path: &std::path::Path) -> Vec<[Vec3; 3]> {
    let text = std::fs::read_to_string(path).unwrap();
    let v: Vec<Vec3> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("vertex "))
        .map(|l| {
            let x: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            Vec3::new(x[0], x[1], x[2])
        })
        .collect();
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The distance from `p` to the nearest facet whose plane it projects into (barycentric
/// coordinates within the triangle, to 10⁻⁹).
fn distance_to_facets(p: &Vec3, facets: &[[Vec3; 3]]) -> f64 {
    let mut best = f64::INFINITY;
    for [a, b, c] in facets {
        let (u, v) = (b - a, c - a);
        let n = u.cross(&v);
        if n.norm() == 0.0 {
            continue;
        }
        let n = n.normalize();
        let h = (p - a).dot(&n);
        let q = p - n * h - a;
        let (uu, uv, vv) = (u.dot(&u), u.dot(&v), v.dot(&v));
        let (qu, qv) = (q.dot(&u), q.dot(&v));
        let det = uu * vv - uv * uv;
        let (l1, l2) = ((vv * qu - uv * qv) / det, (uu * qv - uv * qu) / det);
        if l1 >= -1e-9 && l2 >= -1e-9 && l1 + l2 <= 1.0 + 1e-9 {
            best = best.min(h.abs());
        }
    }
    best
}

fn positions(array: &std::path::Path) -> Vec<Vec3> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(array).unwrap()).unwrap();
    let unit = if v["length_unit"] == "mm" { 1e-3 } else { 1.0 };
    v["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let p = &s["position"];
            Vec3::new(
                p[0].as_f64().unwrap(),
                p[1].as_f64().unwrap(),
                p[2].as_f64().unwrap(),
            ) * unit
        })
        .collect()
}

#[test]
fn four_triads_on_the_mouthguard_beat_the_built_in_array() {
    let surface = fixture("surfaces/mouthguard.stl");
    let out = tmp("design-mouthguard").join("design-mouthguard.json");
    let o = run(&[
        "design",
        "--surface",
        s(&surface),
        "--triads",
        "4",
        "--start",
        s(&fixture("arrays/mouthguard-tetra.json")),
        "--out",
        s(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "bound_omega",
        "bound_alpha",
        "start_bound_omega",
        "start_bound_alpha",
        "condition",
        "min_spacing_mm",
    ] {
        assert!(v[key].is_number(), "{key}: {v}");
    }
    let ratio = v["bound_omega"].as_f64().unwrap() / v["start_bound_omega"].as_f64().unwrap();
    assert!(ratio <= 0.8, "designed / built-in bound on ω {ratio:.3}");
    let f = facets(&surface);
    let p = positions(&out);
    assert_eq!(p.len(), 4);
    for x in &p {
        let d = distance_to_facets(x, &f);
        assert!(d <= 1e-5, "a sensor {d:e} m from the surface");
    }
    for (i, a) in p.iter().enumerate() {
        for b in &p[i + 1..] {
            assert!((a - b).norm() >= 5e-3 - 1e-12, "spacing {}", (a - b).norm());
        }
    }
    // The array file reads as any other (reconstruct's reader).
    gyrofree_io::read_array(&out).unwrap();
    // The same call, the same array.
    let again = tmp("design-mouthguard-2").join("design-mouthguard-2.json");
    let o2 = run(&[
        "design",
        "--surface",
        s(&surface),
        "--triads",
        "4",
        "--out",
        s(&again),
    ]);
    assert!(o2.status.success(), "{}", stderr(&o2));
    assert_eq!(positions(&again), p);
}

#[test]
fn nine_single_axis_sensors_on_the_helmet_determine_alpha() {
    let surface = fixture("surfaces/helmet.stl");
    let out = tmp("design-helmet").join("design-helmet.json");
    let o = run(&[
        "design",
        "--surface",
        s(&surface),
        "--single",
        "9",
        "--min-spacing",
        "20",
        "--out",
        s(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["bound_omega"].as_f64().unwrap().is_finite());
    assert!(v["start_bound_omega"].is_null());
    let f = facets(&surface);
    let p = positions(&out);
    assert_eq!(p.len(), 9);
    for x in &p {
        assert!(distance_to_facets(x, &f) <= 1e-5);
    }
    // The reconstruction of a simulated impact read by it (a partial array): ω within 3× the
    // design's bound (RMS; measured 0.045 rad/s over 5 impacts against a bound of 0.047).
    let array = gyrofree_io::read_array(&out).unwrap();
    let mut sc = gyrofree_io::builtin::scenario();
    sc.sensor_errors.noise_std = 0.5;
    let (tr, readings) = gyrofree::simulate_readings(&sc, &array).unwrap();
    let rec = gyrofree::Pipeline::new(&array, gyrofree::Options::default())
        .unwrap()
        .run(readings)
        .unwrap();
    let n = tr.samples.len() as f64;
    let rms = (rec
        .kinematics
        .omega
        .iter()
        .zip(&tr.samples)
        .map(|(w, s)| (w - s.omega).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    let bound = v["bound_omega"].as_f64().unwrap();
    assert!(
        rms <= 3.0 * bound,
        "RMS ω error {rms} against the bound {bound}"
    );
}

#[test]
fn bad_design_requests_exit_2_and_write_nothing() {
    let surface = fixture("surfaces/mouthguard.stl");
    let empty = tmp("design-empty").join("design-empty.stl");
    std::fs::write(&empty, "solid empty\nendsolid empty\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--triads".into(), "3".into()], "cannot determine α"),
        (vec!["--single".into(), "6".into()], "cannot determine α"),
        // The band: no site from which all three body axes' lines meet it again.
        (vec!["--single".into(), "9".into()], "body axes"),
        (
            vec![
                "--triads".into(),
                "4".into(),
                "--min-spacing".into(),
                "200".into(),
            ],
            "spacing",
        ),
    ];
    for (extra, says) in cases {
        let out = tmp("design-refused").join("design-refused.json");
        let _ = std::fs::remove_file(&out);
        let mut args = vec!["design", "--surface", s(&surface), "--out", s(&out)];
        args.extend(extra.iter().map(String::as_str));
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        assert!(stderr(&o).contains(says), "{extra:?}: {}", stderr(&o));
        assert!(!out.exists(), "{extra:?} wrote a file");
    }
    // A scenario given as a motion is an input: --out may not overwrite it; a noise that is
    // not positive is refused naming the flag.
    let dir = tmp("design-motion");
    let scenario = dir.join("impact.json");
    std::fs::copy(fixture("scenarios/helmet-impact.json"), &scenario).unwrap();
    let before = std::fs::read(&scenario).unwrap();
    let o = run(&[
        "design",
        "--surface",
        s(&surface),
        "--triads",
        "4",
        "--motion",
        s(&scenario),
        "--out",
        s(&scenario),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&scenario).unwrap(), before);
    let o = run(&[
        "design",
        "--surface",
        s(&surface),
        "--triads",
        "4",
        "--noise",
        "0",
        "--out",
        s(&dir.join("x.json")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--noise"), "{}", stderr(&o));
    let out = tmp("design-refused-empty").join("design-refused-empty.json");
    let o = run(&[
        "design",
        "--surface",
        s(&empty),
        "--triads",
        "4",
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("design-empty.stl"), "{}", stderr(&o));
    assert!(!out.exists());
}
