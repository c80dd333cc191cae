//! Mild impacts read by the mouthguard array and a gyroscope (`gyrofree_benches::mild`; the
//! simulator's motions, independent of the estimator): the gyroscope that reads right is never
//! overruled.

use gyrofree::{Options, Pipeline};
use gyrofree_benches::mild::{RATE_NOISE, array, build, departure, peak_error, swapped};

/// Peak |ω| targets from 1.5 to 30 rad/s, evenly in log.
fn target(i: u64, records: u64) -> f64 {
    1.5 * 20.0f64.powf(i as f64 / (records - 1) as f64)
}

/// 20 mild and strong impacts (peak |ω| 1.3–35 rad/s), an unbiased gyroscope in range: the
/// fused peak ω error is at most 2× the gyroscope's own on ≥ 90 % of the records and 3× on all
/// (measured: at most 0.31× — the rest at the start measures the bias), the estimate departs
/// from the gyroscope's readings less a constant by at most 2 σ of its noise (RMS; measured
/// ≤ 1.0 σ), and no record draws a warning (measured: none; before the bias prior, 18 of 20
/// "the rate channel … disagrees" and 9.3–28× the gyroscope's error below 6 rad/s).
#[test]
fn an_unbiased_gyroscope_is_never_overruled() {
    let geo = array(None);
    let records = 20;
    let mut within2 = 0;
    for i in 0..records {
        let m = build(i, target(i, records), 0.0, true, &geo);
        let out = Pipeline::new(&geo, Options::default())
            .unwrap()
            .run(m.readings.clone())
            .unwrap();
        let fused = peak_error(&out.kinematics.omega, &m.truth.omega);
        let gyro = peak_error(&m.gyro, &m.truth.omega);
        let dep = departure(&out.kinematics.omega, &m.gyro);
        println!(
            "record {i}: peak |ω| {:.2} rad/s, fused {fused:.4}, gyroscope {gyro:.4} ({:.2}×), departure {dep:.2} σ",
            m.peak_omega,
            fused / gyro
        );
        within2 += usize::from(fused <= 2.0 * gyro);
        assert!(fused <= 3.0 * gyro, "record {i}: {fused} vs {gyro}");
        assert!(dep <= 2.0, "record {i}: departure {dep} σ");
        assert!(
            out.diagnostics.warnings.is_empty(),
            "record {i}: {:?}",
            out.diagnostics.warnings
        );
    }
    assert!(
        within2 * 10 >= 9 * records as usize,
        "{within2} of {records}"
    );
}

/// A gyroscope biased by ±0.05 rad/s per axis on records that start with 10–20 ms at rest: each
/// bias recovered within 2 sd of the estimate's own figure, and the ω error as with the same
/// record's unbiased gyroscope (peak within 1.25× of it plus 0.1 σ of the gyroscope's noise).
#[test]
fn a_biased_gyroscope_is_measured_at_rest() {
    let geo = array(None);
    let records = 10;
    for i in 0..records {
        let biased = build(i, target(i, records), 0.05, true, &geo);
        let unbiased = build(i, target(i, records), 0.0, true, &geo);
        let run = |m: &gyrofree_benches::mild::Mild| {
            Pipeline::new(&geo, Options::default())
                .unwrap()
                .run(m.readings.clone())
                .unwrap()
        };
        let (b, u) = (run(&biased), run(&unbiased));
        let offsets = b.offsets.as_ref().unwrap();
        assert!(
            offsets.rest_samples >= 90,
            "record {i}: rest {}",
            offsets.rest_samples
        );
        let n = biased.truth.t.len() as f64;
        for a in 0..3 {
            // The truth's bias: the readings' mean departure from the true ω (noise / √n off).
            let truth = (0..biased.gyro.len())
                .map(|k| biased.gyro[k][a] - biased.truth.omega[k][a])
                .sum::<f64>()
                / n;
            let (got, sd) = (offsets.rate_bias[a], offsets.rate_bias_sd[a]);
            println!("record {i} axis {a}: bias {got:.4} ± {sd:.4} rad/s, truth {truth:.4}");
            assert!((got - truth).abs() <= 2.0 * sd, "record {i} axis {a}");
            assert!(sd < 0.2 * 0.05, "record {i} axis {a}: sd {sd}");
        }
        let (eb, eu) = (
            peak_error(&b.kinematics.omega, &biased.truth.omega),
            peak_error(&u.kinematics.omega, &unbiased.truth.omega),
        );
        println!("record {i}: peak ω error biased {eb:.4}, unbiased {eu:.4} rad/s");
        assert!(
            eb <= 1.25 * eu + 0.1 * RATE_NOISE,
            "record {i}: {eb} vs {eu}"
        );
    }
}

/// The gyroscope's x and y axes swapped in the array file draw the warning that names a rate
/// channel on records whose motion tells the axes apart (peak |ω| from 2 rad/s).
#[test]
fn swapped_gyroscope_axes_are_named() {
    let geo = array(None);
    let wrong = swapped(&geo);
    let records = 10;
    let mut named = 0;
    for i in 0..records {
        let m = build(i, 2.0 * 15.0f64.powf(i as f64 / 9.0), 0.0, true, &geo);
        let out = Pipeline::new(&wrong, Options::default())
            .unwrap()
            .run(m.readings.clone())
            .unwrap();
        let w = &out.diagnostics.warnings;
        named += usize::from(w.iter().any(|m| m.contains("the rate channel g_")));
    }
    println!("swapped axes named on {named} of {records} records");
    assert!(named >= 9, "{named} of {records}");
}
