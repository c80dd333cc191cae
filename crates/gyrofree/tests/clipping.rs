//! Saturated accelerometer channels: a noisy impact read by four and by six triads whose
//! channels clip at ±50 g (range not declared in the array file), against the same records
//! unclipped.

mod common;
use common::fixture;

use gyrofree::array::ArrayGeometry;
use gyrofree::{Options, Pipeline};
use std::path::Path;

fn array(p: &str) -> ArrayGeometry {
    gyrofree_io::array_from_str(&fixture(p), Path::new(p)).unwrap()
}

/// Peak ω error of the fused reconstruction of the helmet impact (noise 0.5 m/s², bias 0.2) with
/// the channels clipped at `range` m/s² (0: none), the clipped samples, the most channels
/// clipped at once, and the warnings; readings quantised to a step of `lsb` m/s² (0: none).
fn run_q(
    geo: &ArrayGeometry,
    range: f64,
    seed: u64,
    load: f64,
    lsb: f64,
) -> (f64, usize, usize, Vec<String>) {
    let mut sc =
        gyrofree_io::scenario_from_str(&fixture("scenarios/helmet-impact.json"), Path::new("s"))
            .unwrap();
    for l in &mut sc.loads {
        l.peak = l.peak.map(|x| x * load);
    }
    sc.sensor_errors.range = range;
    sc.sensor_errors.seed = seed;
    sc.sensor_errors.lsb = lsb;
    let (tr, rec) = gyrofree::simulate_record(&sc, geo).unwrap();
    let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
    let k = geo.len();
    let per_sample: Vec<usize> = rec
        .clipped
        .chunks(k)
        .map(|c| c.iter().filter(|&&x| x).count())
        .collect();
    let out = Pipeline::new(geo, Options::default())
        .unwrap()
        .run(rec.readings)
        .unwrap();
    let err = out
        .kinematics
        .omega
        .iter()
        .zip(&truth.omega)
        .map(|(w, t)| (w - t).norm())
        .fold(0.0, f64::max);
    (
        err,
        per_sample.iter().filter(|&&c| c > 0).count(),
        per_sample.into_iter().max().unwrap_or(0),
        out.diagnostics.warnings,
    )
}

/// [`run_q`] of readings as read (no quantisation).
fn run(geo: &ArrayGeometry, range: f64, seed: u64, load: f64) -> (f64, usize, usize, Vec<String>) {
    run_q(geo, range, seed, load, 0.0)
}

/// Channels clipped at ±50 g, the range not declared: found by their repeated extremes, left
/// out of their samples' solve, and reported as saturation (never as a record that does not fit
/// a rigid motion). Peak ω error at most 1.5× the same record's unclipped, four triads and six
/// (measured 0.93–1.26× and 0.77–1.12×), on impacts whose clipping leaves at least six channels
/// per sample (up to 4 of 12 and 11 of 18 channels clipped at once here); the same with the
/// readings quantised to 0.05 m/s² (a 16-bit converter), where two equal neighbours are normal
/// and only the rail is saturation. (With the clipped readings used as read, the
/// first four-triad case errs by 52 rad/s, 658×.) Seven of twelve channels at once (the
/// unscaled impact on four triads) leave one direction of α to interpolation: 4.8–23× there, not
/// asserted.
#[test]
fn clipped_accelerometers_are_left_out_and_reported() {
    for (name, limit, cases) in [
        (
            "arrays/mouthguard-tetra.json",
            1.5,
            &[(2, 0.8), (3, 0.7), (4, 0.6)][..],
        ),
        (
            "arrays/helmet-six-triad.json",
            1.5,
            &[(1, 1.0), (2, 0.8), (3, 0.7), (4, 0.6)][..],
        ),
    ] {
        let geo = array(name);
        for (&(seed, load), lsb) in cases.iter().flat_map(|c| [(c, 0.0), (c, 0.05)]) {
            let (e0, _, _, w0) = run_q(&geo, 0.0, seed, load, lsb);
            let (e1, n, most, w) = run_q(&geo, 50.0 * 9.80665, seed, load, lsb);
            println!(
                "{name}, load ×{load}, lsb {lsb}: peak ω error {e0:.4} unclipped, {e1:.4} clipped ({:.2}×; {n} samples clipped, up to {most} channels at once)",
                e1 / e0
            );
            assert!(n > 50, "{name}: {n} clipped samples");
            assert!(e1 <= limit * e0, "{name} ×{load}: {e1} vs {e0}");
            assert!(!w0.iter().any(|m| m.contains("saturate")), "{w0:?}");
            assert_eq!(w.len(), 1, "{name} ×{load}: {w:?}");
            assert!(
                w[0].starts_with("accelerometer channels saturate")
                    && w[0].contains("on a rail")
                    && w[0].contains("left out of those samples' solve"),
                "{w:?}"
            );
        }
    }
}

/// A declared `range` (in the array's unit) is used as such: the warning says the channels
/// reached it.
#[test]
fn a_declared_range_is_used() {
    let text = fixture("arrays/mouthguard-tetra.json")
        .replace(r#""name": "s0","#, r#""name": "s0", "range": 490.3325,"#)
        .replace(r#""name": "s1","#, r#""name": "s1", "range": 490.3325,"#)
        .replace(r#""name": "s2","#, r#""name": "s2", "range": 490.3325,"#)
        .replace(r#""name": "s3","#, r#""name": "s3", "range": 490.3325,"#);
    let geo = gyrofree_io::array_from_str(&text, Path::new("a.json")).unwrap();
    assert!(geo.channels().iter().all(|c| c.range == Some(490.3325)));
    let (e0, _, _, _) = run(&geo, 0.0, 2, 0.8);
    let (e1, _, _, w) = run(&geo, 490.3325, 2, 0.8);
    println!("declared range: {:.2}× the unclipped peak ω error", e1 / e0);
    assert!(e1 <= 1.5 * e0, "{e1} vs {e0}");
    assert!(
        w[0].contains("at its range") && !w[0].contains("repeats"),
        "{w:?}"
    );
}

/// The longest run of consecutive clipped samples of each channel of a simulated record.
fn rail_lengths(clipped: &[bool], k: usize) -> Vec<usize> {
    (0..k)
        .map(|c| {
            let (mut best, mut run) = (0, 0);
            for row in clipped.chunks(k) {
                run = if row[c] { run + 1 } else { 0 };
                best = best.max(run);
            }
            best
        })
        .collect()
}

/// Sensors that clip, and a recorder that filters at CFC 600 after them (nothing declared): a
/// filter leaves no value held twice, but the rail had no noise and the filter makes none, so
/// where a rail outlasts the filter's reach the readings are flat. On the helmet impact clipped
/// at ±50 g, four and six triads: every channel whose rail lasted 90 samples or more (4.5 ms) is
/// named as saturated, and the same records unclipped draw no saturation warning.
#[test]
fn rails_a_filter_rounded_off_are_found() {
    use gyrofree::metrics::filter::Cfc;
    for (name, seed, load) in [
        ("arrays/mouthguard-tetra.json", 2, 0.8),
        ("arrays/helmet-six-triad.json", 2, 0.8),
        ("arrays/helmet-six-triad.json", 4, 0.6),
    ] {
        let geo = array(name);
        let k = geo.len();
        let run_filtered = |range: f64| {
            let mut sc = gyrofree_io::scenario_from_str(
                &fixture("scenarios/helmet-impact.json"),
                Path::new("s"),
            )
            .unwrap();
            for l in &mut sc.loads {
                l.peak = l.peak.map(|x| x * load);
            }
            sc.sensor_errors.range = range;
            sc.sensor_errors.seed = seed;
            let (_, rec) = gyrofree::simulate_record(&sc, &geo).unwrap();
            let mut readings = rec.readings;
            gyrofree::filter_readings(&mut readings, Cfc::Cfc600, Default::default()).unwrap();
            readings.set_filters(Vec::new());
            let out = Pipeline::new(&geo, Options::default())
                .unwrap()
                .run(readings)
                .unwrap();
            (rail_lengths(&rec.clipped, k), out.diagnostics.warnings)
        };
        let (_, w0) = run_filtered(0.0);
        assert!(!w0.iter().any(|m| m.contains("saturate")), "{w0:?}");
        let (rails, w) = run_filtered(50.0 * 9.80665);
        let saturation = w.iter().find(|m| m.contains("saturate"));
        println!("{name} seed {seed}: rails {rails:?}; {saturation:?}");
        let long: Vec<&str> = rails
            .iter()
            .zip(geo.channels())
            .filter(|(r, _)| **r >= 90)
            .map(|(_, c)| c.column.as_str())
            .collect();
        assert!(!long.is_empty(), "{name}: {rails:?}");
        for c in long {
            assert!(
                saturation.is_some_and(|m| m.contains(&format!("{c} (on a rail)"))),
                "{name} seed {seed}: {c} not named: {w:?}"
            );
        }
    }
}
