//! The uncertainty of a reconstruction against the truth of simulated noisy impacts (the
//! simulator integrates the motion; the figures under test come from the record's own noise
//! and the estimator's model, which know nothing of it).

use gyrofree::array::ArrayGeometry;
use gyrofree::metrics::MeasureOptions;
use gyrofree::so3::Vec3;
use gyrofree::{Options, Pipeline};
use std::path::Path;

fn array(json: &str) -> ArrayGeometry {
    gyrofree_io::array_from_str(json, Path::new("a.json")).unwrap()
}

/// Four triads 3–5 cm apart, axes turned.
const TETRA: &str = r#"{ "name": "tetra", "reference_point": [0.0, 0.0, 0.02],
  "sensors": [
    { "name": "s0", "position": [0.04, 0.0, 0.0], "axes": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1]] },
    { "name": "s1", "position": [-0.02, 0.035, 0.0], "axes": [[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]] },
    { "name": "s2", "position": [-0.02, -0.035, 0.0], "axes": [[0, 1, 0], [0.6, 0, 0.8], [0.8, 0, -0.6]] },
    { "name": "s3", "position": [0.0, 0.0, 0.045], "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]] } ] }"#;

/// A noisy impact, 60 ms at 20 kHz (1201 samples): a haversine torque whose direction and size
/// vary with `seed`, channel noise 0.5 m/s² and a bias of `bias` per channel.
fn impact(seed: u64, bias: f64) -> gyrofree::sim::Scenario {
    let s = seed as f64;
    let peak = [
        60.0 + 40.0 * (1.3 * s).sin(),
        -190.0 + 60.0 * (0.7 * s).cos(),
        120.0 * (0.9 * s + 0.4).cos(),
    ];
    let json = format!(
        r#"{{ "body": {{ "mass": 4.5, "inertia": [[0.016, 0, 0], [0, 0.024, 0], [0, 0, 0.022]] }},
  "duration": 0.06, "time_step": 1e-6, "sample_rate": 20000,
  "loads": [ {{ "kind": "torque", "frame": "body", "shape": "haversine", "start": 0.0147,
    "duration": 0.012, "peak": [{}, {}, {}] }},
    {{ "kind": "force", "frame": "body", "shape": "haversine", "start": 0.015,
    "duration": 0.01, "peak": [{}, 300.0, -200.0] }} ],
  "sensor_errors": {{ "noise_std": 0.5, "bias": {bias}, "seed": {seed} }} }}"#,
        peak[0],
        peak[1],
        peak[2],
        400.0 * (0.5 * s).sin()
    );
    gyrofree_io::scenario_from_str(&json, Path::new("s.json")).unwrap()
}

use gyrofree_truth::coverage::{Coverage, median};

/// Prints `c` under `label` and asserts its per-axis shares within 2 sd lie in `shares` and its
/// median sd over median |error| is at most `most`.
fn assert_covered(label: &str, c: &Coverage, shares: std::ops::RangeInclusive<f64>, most: f64) {
    println!(
        "{label}: within 2 sd {:?}, median sd over median |error| {:.2}",
        c.shares(),
        c.ratio()
    );
    for s in c.shares() {
        assert!(shares.contains(&s), "{label}: {:?}", c.shares());
    }
    assert!(c.ratio() <= most, "{label}: {}", c.ratio());
}

fn reconstruct(geo: &ArrayGeometry, rec: &gyrofree::sim::Record) -> gyrofree::Reconstruction {
    let options = Options {
        uncertainty: true,
        ..Options::default()
    };
    Pipeline::new(geo, options)
        .unwrap()
        .run(rec.readings.clone())
        .unwrap()
}

/// On 24 noisy impacts (noise 0.5 m/s², bias 0.2 m/s² per channel, ω(0) not given) the true ω
/// and α lie within 2 sd of the fused estimate on 90–99 % of the samples, per axis, and the
/// specific force on records with noise and no bias; the sd is not inflated (its median at most
/// 2.5× the median absolute error).
#[test]
fn per_sample_figures_cover_the_truth() {
    let geo = array(TETRA);
    let (mut w, mut a, mut f) = (
        Coverage::default(),
        Coverage::default(),
        Coverage::default(),
    );
    for seed in 1..=24 {
        for bias in [0.2, 0.0] {
            let (tr, rec) = gyrofree::simulate_record(&impact(seed, bias), &geo).unwrap();
            let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
            let out = reconstruct(&geo, &rec);
            let k = &out.kinematics;
            let sd = k.sd.as_ref().unwrap();
            if bias > 0.0 {
                w.add(&k.omega, &sd.omega, &truth.omega);
                a.add(&k.alpha, &sd.alpha, &truth.alpha);
            } else {
                f.add(&k.acc, &sd.acc, &truth.acc);
            }
        }
    }
    for (name, c) in [("omega", &w), ("alpha", &a), ("acc", &f)] {
        assert_covered(name, c, 0.90..=0.99, 2.0);
    }
}

/// Per measure (PLA, PRV, PRA, HIC15, BrIC, DAMAGE), over `records` noisy impacts with a bias
/// of 0.2 m/s² per channel reconstructed by `method` with its figures: the share of records whose
/// truth lies within 2 sd of the reported (bias-corrected) value, and the median sd over the
/// median absolute error.
fn measures_coverage(method: gyrofree::Method, records: u64) -> ([f64; 6], [f64; 6]) {
    let geo = array(TETRA);
    let mut inside = [0usize; 6];
    let (mut sds, mut errs) = (vec![Vec::new(); 6], vec![Vec::new(); 6]);
    let anat = geo.anatomical_from_body();
    let opts = MeasureOptions::default();
    let options = Options {
        method,
        uncertainty: true,
        ..Options::default()
    };
    for seed in 1..=records {
        let (tr, rec) = gyrofree::simulate_record(&impact(100 + seed, 0.2), &geo).unwrap();
        let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
        let tm = gyrofree::kinematics_measures(&truth, &anat, &opts).unwrap();
        let out = Pipeline::new(&geo, options)
            .unwrap()
            .run(rec.readings.clone())
            .unwrap();
        let (m, sd) = gyrofree::measures_with_uncertainty(
            &out.kinematics,
            out.posterior.as_ref().unwrap(),
            &anat,
            &opts,
            gyrofree::DEFAULT_DRAWS,
        )
        .unwrap();
        let pick = |x: &gyrofree::metrics::Measures| {
            [x.pla_g, x.prv, x.pra, x.hic15, x.bric, x.damage].map(Option::unwrap)
        };
        let s = [sd.pla_g, sd.prv, sd.pra, sd.hic15, sd.bric, sd.damage].map(Option::unwrap);
        let (v, t) = (pick(&m), pick(&tm));
        for i in 0..6 {
            let e = (v[i] - t[i]).abs();
            inside[i] += usize::from(e <= 2.0 * s[i]);
            sds[i].push(s[i]);
            errs[i].push(e);
        }
    }
    let shares = inside.map(|x| x as f64 / records as f64);
    let ratios = std::array::from_fn(|i| median(sds[i].clone()) / median(errs[i].clone()));
    let names = ["pla_g", "prv", "pra", "hic15", "bric", "damage"];
    for i in 0..6 {
        println!(
            "{method} {}: within 2 sd {:.2}, median sd over median |error| {:.2}",
            names[i], shares[i], ratios[i]
        );
    }
    (shares, ratios)
}

/// Over 40 noisy impacts the true PLA, PRV, PRA, HIC15, BrIC and DAMAGE lie within 2 sd of the
/// fused estimate's (bias-corrected) value in at least 80 % of the records, with the median sd
/// at most 2× the median absolute error. (Measured: 97, 93, 93, 97, 95 and 100 %; median sd
/// over median |error| 1.25–1.82: figures twice too wide fail here.)
#[test]
fn measures_cover_the_truth() {
    let (shares, ratios) = measures_coverage(gyrofree::Method::Fused, 40);
    for i in 0..6 {
        assert!(shares[i] >= 0.8, "{i}: {shares:?}");
        assert!(ratios[i] <= 2.0, "{i}: {ratios:?}");
    }
}

/// The same for `integrate` (from the true ω(0), rest) and `sqrt` on 20 impacts: each draws its
/// measures from its own posterior — integrate's the random walk, the bias drift and the
/// specific force's offset, sqrt's each sample's square root and the constant offsets of α, sym
/// P and the specific force that the channels' biases leave in every sample (Algorithm I fits
/// none), its draws centred on the record's fused ω (a smooth estimate of the truth: the draws'
/// shift of a peak is then the root's own bias). Measured: integrate 85–100 % within 2 sd,
/// ratios 0.97–1.75 (HIC15 was 20 % before the specific force's offset); sqrt PLA 100 %, PRV
/// 100 % (was 70 % with the draws centred on the root smoothed, whose peak the noise still
/// raised — its peak sat 0.1–0.3 % above the truth on every record —, 25 % before), PRA 90 %,
/// HIC15 95 %, BrIC 95 % (58 % at first), DAMAGE 95 % (33 %); ratios 0.95–2.27.
#[test]
fn the_other_methods_measures_cover_the_truth() {
    let (shares, ratios) = measures_coverage(gyrofree::Method::Integrate, 20);
    for i in 0..6 {
        assert!(shares[i] >= 0.8, "integrate {i}: {shares:?}");
        assert!(ratios[i] <= 3.0, "integrate {i}: {ratios:?}");
    }
    let (shares, ratios) = measures_coverage(gyrofree::Method::Sqrt, 20);
    for i in 0..6 {
        assert!(shares[i] >= 0.8, "sqrt {i}: {shares:?}");
        assert!(ratios[i] <= 3.0, "sqrt {i}: {ratios:?}");
    }
}

mod common;

/// Exact readings of a closed-form blow: the figures are round-off (no noise floor of the
/// estimator's own), far below the estimate's own error.
#[test]
fn exact_records_have_round_off_figures() {
    let geo = array(TETRA);
    let (readings, truth) = common::record(&geo, 1201, common::struck_at_rest);
    let options = Options {
        uncertainty: true,
        ..Options::default()
    };
    let out = Pipeline::new(&geo, options).unwrap().run(readings).unwrap();
    let k = &out.kinematics;
    let sd = k.sd.as_ref().unwrap();
    let peak = |v: &[Vec3]| v.iter().map(|x| x.norm()).fold(0.0, f64::max);
    let w = peak(&truth.iter().map(|s| s.omega).collect::<Vec<_>>());
    let a = peak(&truth.iter().map(|s| s.alpha).collect::<Vec<_>>());
    let f = peak(&k.acc);
    let (sw, sa, sf) = (peak(&sd.omega), peak(&sd.alpha), peak(&sd.acc));
    let ew = peak(
        &k.omega
            .iter()
            .zip(&truth)
            .map(|(x, s)| x - s.omega)
            .collect::<Vec<_>>(),
    );
    println!(
        "exact: sd/peak ω {:.2e} α {:.2e} f {:.2e}; ω error/peak {:.2e}",
        sw / w,
        sa / a,
        sf / f,
        ew / w
    );
    assert!(
        sw / w < 1e-9 && sa / a < 1e-9 && sf / f < 1e-9,
        "{sw} {sa} {sf}"
    );
}

/// The fused figure is ω's error's standard deviation: over 200 noisy impacts (bias ±0.2 m/s²)
/// the root mean square of error over sd is 0.9–1.1 per axis and the share within 2 sd 93–97 %
/// (measured 1.006 / 0.984 / 1.035 and 95.3 / 95.8 / 94.0 %). A set of 20 records spreads far
/// wider — on the ten disjoint sets of these 200, 89.1–99.8 % per axis (30 axis-sets of which 3
/// fall below 90 %; 301–320 give 97.0 / 88.6 / 93.2 %) — because each record's error is nearly
/// one trajectory over its 60 ms (its fitted constants' error, about three degrees of freedom
/// per axis: the records' own rms of error over sd spans 0.43–1.45 from the 10th to the 90th
/// percentile): an honest figure cannot hold every small set inside a narrow band.
#[test]
fn the_fused_figure_is_the_errors_standard_deviation() {
    let geo = array(TETRA);
    let mut c = Coverage::default();
    for seed in 1000..1200 {
        let (tr, rec) = gyrofree::simulate_record(&impact(seed, 0.2), &geo).unwrap();
        let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
        let k = reconstruct(&geo, &rec).kinematics;
        c.add(&k.omega, &k.sd.as_ref().unwrap().omega, &truth.omega);
    }
    println!("rms of error over sd {:?}", c.rms_z());
    assert_covered("omega over 200 impacts", &c, 0.93..=0.97, 2.0);
    for z in c.rms_z() {
        assert!((0.9..=1.1).contains(&z), "{:?}", c.rms_z());
    }
}

/// The share of samples within 2 sd of `kin` over records `seeds` of `scenario(seed)` read by
/// `geo` with `options`, per axis of ω, and the ratio of the medians of sd and |error|.
fn omega_coverage(
    geo: &ArrayGeometry,
    options: Options,
    seeds: std::ops::RangeInclusive<u64>,
    scenario: impl Fn(u64) -> gyrofree::sim::Scenario,
) -> ([f64; 3], f64) {
    let mut c = Coverage::default();
    for seed in seeds {
        let (tr, rec) = gyrofree::simulate_record(&scenario(seed), geo).unwrap();
        let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
        let out = Pipeline::new(geo, options)
            .unwrap()
            .run(rec.readings.clone())
            .unwrap();
        let k = &out.kinematics;
        c.add(&k.omega, &k.sd.as_ref().unwrap().omega, &truth.omega);
    }
    (c.shares(), c.ratio())
}

/// `integrate` from the true ω(0) (rest) on records with noise and no bias: its random walk
/// covers the truth; `sqrt` its per-sample figure, and where Algorithm I carries ω by the
/// integral of α instead (small |ω|: before the blow) the carried error, which the roots that
/// follow measure: median sd over median |error| 2.45 (3.1 when those samples had the root's
/// information-only figure, 70–98× their error before the blow), integrate 1.84.
/// `integrate` from the true ω(0) on 40 impacts with noise 0.5 m/s² and bias ±0.2 m/s² per
/// channel: the channels' bias drifts the integral, and its level — the channels' common bias
/// variance the fused fit's constants show (α bias and sym-P offset together), through the
/// array's α rows — is in the figure (measured 95.1 / 97.3 / 96.3 %, ratio 1.89; before: ω within
/// 2 sd on ≈ 12 % of samples).
#[test]
fn integrate_carries_the_channel_bias_drift() {
    let geo = array(TETRA);
    let options = Options {
        method: gyrofree::Method::Integrate,
        uncertainty: true,
        ..Options::default()
    };
    let (shares, ratio) = omega_coverage(&geo, options, 1..=40, |s| impact(s, 0.2));
    println!(
        "integrate, biased: ω within 2 sd {shares:?}, median sd over median |error| {ratio:.2}"
    );
    for s in shares {
        assert!((0.90..=0.99).contains(&s), "{shares:?}");
    }
    assert!(ratio <= 2.5, "{ratio}");
}

#[test]
fn the_other_methods_have_their_own_figures() {
    let geo = array(TETRA);
    for method in [gyrofree::Method::Integrate, gyrofree::Method::Sqrt] {
        let options = Options {
            method,
            uncertainty: true,
            ..Options::default()
        };
        let (shares, ratio) = omega_coverage(&geo, options, 1..=12, |s| impact(s, 0.0));
        println!("{method}: ω within 2 sd {shares:?}, median sd over median |error| {ratio:.2}");
        for s in shares {
            assert!((0.90..=0.99).contains(&s), "{method}: {shares:?}");
        }
        let most = if method == gyrofree::Method::Sqrt {
            2.5
        } else {
            2.0
        };
        assert!(ratio <= most, "{method}: {ratio}");
    }
}

/// Integrate (from the true ω(0)) and sqrt on 20 impacts with noise and bias ±0.2 m/s² per
/// channel: ω, α and the specific force within 2 sd on 90–99 % of the samples per axis, the
/// median sd at most 2.5× the median |error| (the fused method's: the tests above). Measured:
/// integrate ω 91.2 / 97.3 / 94.8 % (ratio 2.16), sqrt ω 95.9–96.5 % (2.19; 3.1 before the
/// carried samples had their own figure), α and the specific force 94.6–95.8 % (1.48–1.52).
#[test]
fn the_other_methods_cover_omega_alpha_and_the_specific_force() {
    let geo = array(TETRA);
    for method in [gyrofree::Method::Integrate, gyrofree::Method::Sqrt] {
        let (mut w, mut a, mut f) = (
            Coverage::default(),
            Coverage::default(),
            Coverage::default(),
        );
        for seed in 301..=320 {
            let (tr, rec) = gyrofree::simulate_record(&impact(seed, 0.2), &geo).unwrap();
            let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
            let options = Options {
                method,
                uncertainty: true,
                omega0: (method == gyrofree::Method::Integrate).then_some(truth.omega[0]),
                ..Options::default()
            };
            let out = Pipeline::new(&geo, options)
                .unwrap()
                .run(rec.readings.clone())
                .unwrap();
            let k = &out.kinematics;
            let sd = k.sd.as_ref().unwrap();
            w.add(&k.omega, &sd.omega, &truth.omega);
            a.add(&k.alpha, &sd.alpha, &truth.alpha);
            f.add(&k.acc, &sd.acc, &truth.acc);
        }
        for (name, c) in [("omega", &w), ("alpha", &a), ("acc", &f)] {
            assert_covered(&format!("{method} {name}"), c, 0.90..=0.99, 2.5);
        }
    }
}

/// One triad and a gyroscope at the head's centre (a 6DX): ω is the gyroscope's (each sample's
/// least squares over its rate channels), on 12 impacts with a gyroscope noise of 0.017 rad/s
/// and bias ±0.05 rad/s, inside its range. A head falling freely into the blow shows no rest:
/// its bias prior of 0.05 rad/s is in the figure, and the error is the bias, which the
/// simulator draws as exactly ±0.05 (not Gaussian), so every sample sits at 0.94 sd (measured
/// 99.9 % within 2 sd, median sd over median |error| 1.06) — no upper bound on the share can
/// hold there. A supported head at rest before the blow (a pendulum or linear impactor) shows
/// the bias at rest: measured there, ω within 2 sd on 90–99 % of the samples (measured
/// 95.6–95.7 %, ratio 1.48; with the prior alone 99.9 %, ratio 1.06, as falling).
#[test]
fn one_triad_and_a_gyroscope_are_covered() {
    let six_dx = array(
        r#"{ "name": "6dx", "acceleration_unit": "m/s^2", "length_unit": "m",
  "reference_point": [0, 0, 0], "rate_unit": "rad/s",
  "sensors": [ { "name": "cg", "position": [0.0, 0.0, 0.0], "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]] } ],
  "rate_sensors": [ { "name": "ars", "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]] } ] }"#,
    );
    let with_rates = |seed: u64| {
        let mut sc = impact(seed, 0.2);
        sc.sensor_errors.rate_noise_std = 0.017;
        sc.sensor_errors.rate_bias = 0.05;
        sc
    };
    let supported = |seed: u64| {
        let mut sc = with_rates(seed);
        sc.loads.push(gyrofree::sim::Load {
            kind: gyrofree::sim::LoadKind::Force,
            frame: gyrofree::sim::Frame::Space,
            shape: gyrofree::sim::Shape::Rectangle,
            start: 0.0,
            duration: 1.0,
            peak: [0.0, 0.0, 4.5 * 9.80665],
        });
        sc
    };
    let options = Options {
        uncertainty: true,
        ..Options::default()
    };
    let (shares, ratio) = omega_coverage(&six_dx, options, 1..=12, with_rates);
    println!("one triad + gyroscope, falling: ω within 2 sd {shares:?}, ratio {ratio:.2}");
    for s in shares {
        assert!(s >= 0.90, "one triad + gyroscope: {shares:?}");
    }
    assert!(ratio <= 2.5, "one triad + gyroscope: {ratio}");
    let (shares, ratio) = omega_coverage(&six_dx, options, 1..=12, supported);
    println!("one triad + gyroscope, supported: ω within 2 sd {shares:?}, ratio {ratio:.2}");
    for s in shares {
        assert!((0.90..=0.99).contains(&s), "supported: {shares:?}");
    }
    assert!(ratio <= 2.5, "supported: {ratio}");
}

/// Four triads with a gyroscope clipping at 34.9 rad/s (the rate rows and their biases in the
/// posterior), and the 3-2-2-2 package (a partial array): the fused figures cover the truth
/// (measured: 91.6–95.2 % with the gyroscope; 97.0–99.3 % for the package, whose figure is a
/// little conservative on x).
#[test]
fn rate_sensors_and_partial_arrays_are_covered() {
    let gyro = array(&TETRA.replace(
        r#""name": "tetra","#,
        r#""name": "tetra-gyro", "rate_unit": "rad/s", "rate_sensors": [ { "name": "g",
        "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "range": 34.906585 } ],"#,
    ));
    let with_rates = |seed: u64| {
        let mut sc = impact(seed, 0.2);
        sc.sensor_errors.rate_noise_std = 0.017;
        sc.sensor_errors.rate_bias = 0.05;
        sc
    };
    let options = Options {
        uncertainty: true,
        ..Options::default()
    };
    let (shares, ratio) = omega_coverage(&gyro, options, 1..=12, with_rates);
    println!("gyroscope: ω within 2 sd {shares:?}, ratio {ratio:.2}");
    for s in shares {
        assert!((0.90..=0.99).contains(&s), "gyroscope: {shares:?}");
    }
    assert!(ratio <= 2.0, "gyroscope: {ratio}");
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/arrays/nine-accelerometer-3222.json");
    let package = gyrofree_io::array_from_str(&std::fs::read_to_string(&p).unwrap(), &p).unwrap();
    let (shares, ratio) = omega_coverage(&package, options, 1..=12, |s| impact(s, 0.2));
    println!("3-2-2-2: ω within 2 sd {shares:?}, ratio {ratio:.2}");
    for s in shares {
        assert!((0.90..=0.995).contains(&s), "3-2-2-2: {shares:?}");
    }
    assert!(ratio <= 2.0, "3-2-2-2: {ratio}");
}

/// A record longer than the posterior's cells (2 s at 20 kHz: 40 001 samples, 3 per cell):
/// still covered.
#[test]
fn long_records_are_covered_on_cells() {
    let geo = array(TETRA);
    let long = |seed: u64| {
        let mut sc = impact(seed, 0.2);
        sc.duration = 2.0;
        sc
    };
    let options = Options {
        uncertainty: true,
        ..Options::default()
    };
    let (shares, ratio) = omega_coverage(&geo, options, 1..=3, long);
    println!("2 s: ω within 2 sd {shares:?}, ratio {ratio:.2}");
    for s in shares {
        assert!((0.90..=0.99).contains(&s), "2 s: {shares:?}");
    }
    assert!(ratio <= 2.0, "2 s: {ratio}");
}

/// Edge cases give finite figures: a body at rest (no information about ω's direction at all:
/// bounded by the priors), and a steady spin whose sign no record can fix (the sign term: ω's
/// sd is then about |ω|, since −ω is as likely).
#[test]
fn rest_and_an_undecided_sign_give_finite_honest_figures() {
    use gyrofree::so3::Mat3;
    let geo = array(TETRA);
    let options = Options {
        uncertainty: true,
        ..Options::default()
    };
    let (rest, _) = common::record(&geo, 200, |_| common::struck_at_rest(0.0));
    let out = Pipeline::new(&geo, options).unwrap().run(rest).unwrap();
    let sd = out.kinematics.sd.clone().unwrap();
    for v in sd.omega.iter().chain(&sd.alpha).chain(&sd.acc) {
        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{v}");
    }
    // Not only finite: the truth (ω = 0, α = 0) lies within 2 sd of the estimate everywhere.
    for (k, (w, s)) in out.kinematics.omega.iter().zip(&sd.omega).enumerate() {
        for a in 0..3 {
            assert!(w[a].abs() <= 2.0 * s[a] + 1e-12, "sample {k}: ω {w} sd {s}");
        }
    }
    for (k, (al, s)) in out.kinematics.alpha.iter().zip(&sd.alpha).enumerate() {
        for a in 0..3 {
            assert!(
                al[a].abs() <= 2.0 * s[a] + 1e-12,
                "sample {k}: α {al} sd {s}"
            );
        }
    }
    // A steady spin about z, gravity along the spin axis: neither α nor gravity fixes the sign.
    let w = Vec3::new(0.0, 0.0, 20.0);
    let p = w * w.transpose() - Mat3::identity() * w.norm_squared();
    let t: Vec<f64> = (0..400).map(|i| f64::from(i) / 20_000.0).collect();
    let values = t
        .iter()
        .flat_map(|_| geo.ideal_readings(&p, &Vec3::new(0.0, 0.0, 9.80665)))
        .collect();
    let readings = gyrofree::record::Readings::new(t, values, geo.len()).unwrap();
    let out = Pipeline::new(&geo, options)
        .unwrap()
        .run(readings.clone())
        .unwrap();
    let margin = out.sign_margin.unwrap();
    let sd = out.kinematics.sd.unwrap();
    println!("steady spin: margin {margin}, ω sd {}", sd.omega[200]);
    assert!(margin < 1.5, "{margin}");
    assert!(
        sd.omega[200].z > 5.0 && sd.omega[200].z.is_finite(),
        "{}",
        sd.omega[200]
    );
    // The sign given by --omega0 is taken as exact.
    let hinted = Options {
        omega0: Some(w),
        ..options
    };
    let out = Pipeline::new(&geo, hinted).unwrap().run(readings).unwrap();
    assert!(out.kinematics.sd.unwrap().omega[200].z < 1e-6);
}

/// Records filtered before gyrofree read them, the filter declared (`--input-cfc`): the figures
/// of the outputs (filtered again) against the truth filtered alike, on 12 impacts without bias.
/// (Measured, per axis: CFC 1000 ω 93.7–97.5 %, α 97.7–98.3 %, f 96.1–97.7 %; CFC 600 ω
/// 91.6–94.3 %, α 92.8–96.4 %, f 89.0–95.9 %; asserted ≥ 88 %, not inflated. CFC 180 and 60 are
/// covered less evenly, 70–99 %: THEORY §8e.)
#[test]
fn declared_filters_are_covered() {
    let geo = array(TETRA);
    for class in [1000, 600] {
        let cfc = gyrofree::metrics::filter::Cfc::from_number(class).unwrap();
        let mut c = [
            Coverage::default(),
            Coverage::default(),
            Coverage::default(),
        ];
        for seed in 1..=12 {
            let (tr, rec) = gyrofree::simulate_record(&impact(seed, 0.0), &geo).unwrap();
            let mut truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
            let mut r = rec.readings.clone();
            gyrofree::filter_readings(&mut r, cfc, Default::default()).unwrap();
            let options = Options {
                uncertainty: true,
                ..Options::default()
            };
            let out = Pipeline::new(&geo, options).unwrap().run(r).unwrap();
            gyrofree::filter_kinematics(&mut truth, cfc, Default::default()).unwrap();
            let k = &out.kinematics;
            let sd = k.sd.as_ref().unwrap();
            c[0].add(&k.omega, &sd.omega, &truth.omega);
            c[1].add(&k.alpha, &sd.alpha, &truth.alpha);
            c[2].add(&k.acc, &sd.acc, &truth.acc);
        }
        for (name, c) in ["omega", "alpha", "acc"].iter().zip(&c) {
            assert_covered(&format!("CFC {class} {name}"), c, 0.88..=0.99, 2.0);
        }
    }
}
