//! The fused estimator on noisy records: the simulator's helmet impact (independent of this crate)
//! read by the ≈ 3 cm mouthguard four-triad array at 20 kHz with seeded channel noise 0.5 m/s² and
//! per-channel bias 0.2 m/s², reconstructed by `gyrofree-array`. Its peak ω error is at most half
//! that of Algorithm II given the true ω(0), on the 60 ms impact and on a 2 s record, and it does
//! not grow with record length, while Algorithm II's drift does.

use gyrofree_array::{AccelerationField, ArrayGeometry, Reconstructor};
use gyrofree_omega::fused::{FusedOptions, fused};
use gyrofree_omega::integrate::{Rule, integrate_alpha};
use gyrofree_sim::{Scenario, record, simulate};
use gyrofree_so3::{Mat3, Vec3};

fn fixture(path: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/../../fixtures/{path}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// (peak fused error, peak Algorithm II error, peak |ω|) for a record of `duration` seconds.
fn errors(duration: f64, seed: u64) -> (f64, f64, f64) {
    let (f, i, peak, _) = errors_with(duration, seed, &FusedOptions::default());
    (f, i, peak)
}

/// As [`errors`] with the fused options given, and the rms fused error last.
fn errors_with(duration: f64, seed: u64, opts: &FusedOptions) -> (f64, f64, f64, f64) {
    let mut sc =
        serde_json::from_str::<Scenario>(&fixture("scenarios/helmet-impact.json")).unwrap();
    sc.duration = duration;
    sc.sensor_errors.seed = seed;
    assert_eq!(sc.sensor_errors.noise_std, 0.5);
    assert_eq!(sc.sensor_errors.bias, 0.2);
    let geo = ArrayGeometry::from_spec(
        &serde_json::from_str(&fixture("arrays/mouthguard-tetra.json")).unwrap(),
    )
    .unwrap();
    let tr = simulate(&sc).unwrap();
    let rec = record(&tr, &geo, &sc.sensor_errors);
    let r = Reconstructor::new(&geo).unwrap();
    let mut fields = vec![AccelerationField::default(); rec.readings.t().len()];
    r.reconstruct_into(rec.readings.values(), &mut fields)
        .unwrap();
    let symp: Vec<Mat3> = fields.iter().map(|f| f.sym_p()).collect();
    let alpha: Vec<Vec3> = fields.iter().map(|f| f.alpha()).collect();
    let est = fused(rec.readings.t(), &symp, &alpha, opts).unwrap();
    let w2 = integrate_alpha(
        rec.readings.t(),
        &alpha,
        &tr.samples[0].omega,
        Rule::FourthOrder,
    )
    .unwrap();
    let peak_err = |w: &[Vec3]| {
        w.iter()
            .zip(&tr.samples)
            .map(|(w, s)| (w - s.omega).norm())
            .fold(0.0, f64::max)
    };
    let peak = tr
        .samples
        .iter()
        .map(|s| s.omega.norm())
        .fold(0.0, f64::max);
    let rms = (est
        .omega
        .iter()
        .zip(&tr.samples)
        .map(|(w, s)| (w - s.omega).norm_squared())
        .sum::<f64>()
        / est.omega.len() as f64)
        .sqrt();
    (peak_err(&est.omega), peak_err(&w2), peak, rms)
}

#[test]
fn fused_beats_algorithm_two_and_does_not_drift() {
    let seeds = [1u64, 2, 3, 4, 5, 6, 7, 8];
    let (mut mean60, mut mean2) = (0.0, 0.0);
    for seed in seeds {
        let (f60, i60, peak) = errors(0.06, seed);
        let (f2, i2, _) = errors(2.0, seed);
        eprintln!(
            "seed {seed}: peak |ω| {peak:.2} rad/s; 60 ms: fused {:.3} %, Algorithm II {:.3} %; 2 s: fused {:.3} %, Algorithm II {:.3} %",
            100.0 * f60 / peak,
            100.0 * i60 / peak,
            100.0 * f2 / peak,
            100.0 * i2 / peak
        );
        assert!(
            f60 <= 0.5 * i60,
            "seed {seed}, 60 ms: fused {f60} vs Algorithm II {i60}"
        );
        assert!(
            f2 <= 0.5 * i2,
            "seed {seed}, 2 s: fused {f2} vs Algorithm II {i2}"
        );
        assert!(
            i2 > 5.0 * i60,
            "seed {seed}: Algorithm II did not drift ({i60} → {i2})"
        );
        mean60 += f60 / seeds.len() as f64;
        mean2 += f2 / seeds.len() as f64;
    }
    eprintln!("mean peak fused error: 60 ms {mean60:.4} rad/s, 2 s {mean2:.4} rad/s");
    // No growth with record length (33× longer): the mean peak error over the seeds does not rise.
    assert!(
        mean2 <= mean60 * 1.1,
        "fused error grew from {mean60} to {mean2}"
    );
}

/// Long records are smoothed on cells of consecutive samples (exact sufficient statistics, the
/// correction interpolated between cell centres): on the 2 s record (40 000 samples), cells of
/// 63 samples (3 ms) change the peak error by under 5 % and the rms error by under 2 % against
/// one cell per sample.
#[test]
fn smoothing_on_cells_keeps_the_accuracy() {
    for seed in [1u64, 2, 3] {
        let per_sample = FusedOptions {
            max_smooth_cells: 1_000_000,
            ..FusedOptions::default()
        };
        let cells = FusedOptions {
            max_smooth_cells: 640,
            ..FusedOptions::default()
        };
        let (p1, _, _, r1) = errors_with(2.0, seed, &per_sample);
        let (p63, _, _, r63) = errors_with(2.0, seed, &cells);
        eprintln!(
            "seed {seed}: peak {p1:.4} → {p63:.4} rad/s, rms {r1:.4} → {r63:.4} rad/s (1 → 63 samples per cell)"
        );
        assert!(
            (p63 - p1).abs() <= 0.05 * p1,
            "seed {seed}: peak {p1} → {p63}"
        );
        assert!(
            (r63 - r1).abs() <= 0.02 * r1,
            "seed {seed}: rms {r1} → {r63}"
        );
    }
}
