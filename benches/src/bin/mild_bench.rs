//! Mild impacts with an array and a gyroscope (`gyrofree_benches::mild`): per record the peak ω
//! error of the fused estimate against the gyroscope's alone, the estimate's departure from the
//! gyroscope (less a constant) in units of its noise, and the warnings.
//!
//! `cargo run --release -p gyrofree-benches --bin mild_bench [RECORDS]` (env `RATE_BIAS`, rad/s;
//! `BIAS_SD` writes `bias_sd` into the array file; `SWAP` reads the records with the
//! gyroscope's x and y axes swapped in the file).

use gyrofree::{Options, Pipeline};
use gyrofree_benches::mild::{array, build, departure, peak_error};

fn main() {
    let records: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let rate_bias: f64 = std::env::var("RATE_BIAS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let bias_sd = std::env::var("BIAS_SD").ok().and_then(|s| s.parse().ok());
    // MILD_NO_REST=1: the blow at the first sample (no rest to measure the gyroscope's bias on).
    let rest = std::env::var_os("MILD_NO_REST").is_none();
    let geo = array(bias_sd);
    // SWAP=1: the array file read with the gyroscope's x and y axes swapped (a wrong file).
    let read_as = if std::env::var("SWAP").is_ok() {
        gyrofree_benches::mild::swapped(&geo)
    } else {
        geo.clone()
    };
    let (mut within2, mut within3, mut warned, mut worst) = (0, 0, 0, 0.0f64);
    let mut covered = [0.0; 3];
    for seed in 0..records {
        let target = 1.5 * (20.0f64).powf(seed as f64 / (records.max(2) - 1) as f64);
        let m = build(seed, target, rate_bias, rest, &geo);
        let options = Options {
            uncertainty: true,
            ..Options::default()
        };
        let mut p = Pipeline::new(&read_as, options).unwrap();
        let out = p.run(m.readings.clone()).unwrap();
        let fused = peak_error(&out.kinematics.omega, &m.truth.omega);
        let gyro = peak_error(&m.gyro, &m.truth.omega);
        let ratio = fused / gyro;
        within2 += usize::from(ratio <= 2.0);
        within3 += usize::from(ratio <= 3.0);
        worst = worst.max(ratio);
        let dep = departure(&out.kinematics.omega, &m.gyro);
        // ω within 2 sd, per axis over samples.
        if let Some(sd) = &out.kinematics.sd {
            for (a, c) in covered.iter_mut().enumerate() {
                let inside = (0..m.truth.t.len())
                    .filter(|&k| {
                        (out.kinematics.omega[k][a] - m.truth.omega[k][a]).abs()
                            <= 2.0 * sd.omega[k][a]
                    })
                    .count();
                *c += inside as f64 / m.truth.t.len() as f64;
            }
        }
        let w = &out.diagnostics.warnings;
        warned += usize::from(!w.is_empty());
        println!(
            "seed {seed:2} peak {:6.2} rad/s: fused {fused:.4} gyro {gyro:.4} ({ratio:5.2}x) departure {dep:.2} sd {}",
            m.peak_omega,
            if w.is_empty() {
                String::new()
            } else {
                format!("{w:?}")
            }
        );
    }
    println!(
        "ω within 2 sd (x, y, z, mean over records): {:.3} {:.3} {:.3}",
        covered[0] / records as f64,
        covered[1] / records as f64,
        covered[2] / records as f64
    );
    println!(
        "records {records}: fused within 2x of the gyroscope {within2}, 3x {within3}, worst {worst:.2}x, warned {warned}"
    );
}
