//! With seeded white channel noise σ, the Monte-Carlo spread of α, of P and of the specific force
//! at the reference point matches the noise-gain prediction `Cov θ = σ² (AᵀA)⁻¹` within 10 %, and
//! the gain falls like 1/baseline. The batch API equals the per-sample one bit for bit.

use gyrofree_array::{AccelerationField, ArrayGeometry, Reconstructor};
use gyrofree_so3::{Mat3, Vec3};
use gyrofree_truth::SplitMix64;

fn mouthguard(scale: f64, rng: &mut SplitMix64) -> ArrayGeometry {
    let pos = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.03, 0.002, -0.004),
        Vec3::new(0.004, 0.028, 0.003),
        Vec3::new(-0.002, 0.005, 0.026),
    ]
    .map(|p| p * scale);
    let axes: Vec<Mat3> = (0..4).map(|_| rng.rotation()).collect();
    ArrayGeometry::triads("mg", &pos, &axes, Vec3::new(0.02, 0.01, 0.05) * scale)
}

#[test]
fn monte_carlo_spread_matches_noise_gain() {
    let mut rng = SplitMix64::new(11);
    let geo = mouthguard(1.0, &mut rng);
    let rec = Reconstructor::new(&geo).unwrap();
    let gain = rec.noise_gain();
    let sigma = 0.5;
    let n = 20_000;
    let p_true = Mat3::new(
        -900.0, 3000.0, 100.0, -2900.0, -400.0, 50.0, 20.0, 10.0, -800.0,
    );
    let q_true = Vec3::new(300.0, -20.0, 9.81);
    let clean = geo.ideal_readings(&p_true, &q_true);
    let mut sum = [0.0f64; 7];
    let mut sum2 = [0.0f64; 7];
    for _ in 0..n {
        let noisy: Vec<f64> = clean.iter().map(|m| m + rng.gaussian(sigma)).collect();
        let f = rec.reconstruct(&noisy).unwrap();
        let a = f.alpha()
            - AccelerationField {
                p: p_true,
                q: q_true,
            }
            .alpha();
        let s = f.at(&geo.reference_point()) - (p_true * geo.reference_point() + q_true);
        let v = [a.x, a.y, a.z, s.x, s.y, s.z, f.p[(0, 1)] - p_true[(0, 1)]];
        for i in 0..7 {
            sum[i] += v[i];
            sum2[i] += v[i] * v[i];
        }
    }
    let predicted = [
        gain.alpha.x,
        gain.alpha.y,
        gain.alpha.z,
        gain.specific_force_at_reference.x,
        gain.specific_force_at_reference.y,
        gain.specific_force_at_reference.z,
        gain.p[(0, 1)],
    ]
    .map(|g| g * sigma);
    for i in 0..7 {
        let mean = sum[i] / n as f64;
        let std = (sum2[i] / n as f64 - mean * mean).sqrt();
        let ratio = std / predicted[i];
        eprintln!(
            "component {i}: measured std {std:.4}, predicted {:.4}, ratio {ratio:.4}",
            predicted[i]
        );
        assert!((ratio - 1.0).abs() < 0.10, "component {i}: ratio {ratio}");
    }
}

#[test]
fn noise_gain_falls_like_one_over_baseline() {
    let g1 = Reconstructor::new(&mouthguard(1.0, &mut SplitMix64::new(4)))
        .unwrap()
        .noise_gain();
    let g2 = Reconstructor::new(&mouthguard(2.0, &mut SplitMix64::new(4)))
        .unwrap()
        .noise_gain();
    let r = g1.alpha.norm() / g2.alpha.norm();
    assert!((r - 2.0).abs() < 1e-9, "α gain ratio {r}");
    assert!((g1.condition - g2.condition).abs() < 1e-9 * g1.condition);
}

#[test]
fn batch_equals_per_sample() {
    let mut rng = SplitMix64::new(8);
    let geo = mouthguard(1.0, &mut rng);
    let rec = Reconstructor::new(&geo).unwrap();
    let n = 100;
    let readings: Vec<f64> = (0..n * geo.len())
        .map(|_| rng.uniform(-100.0, 100.0))
        .collect();
    let mut out = vec![AccelerationField::default(); n];
    rec.reconstruct_into(&readings, &mut out).unwrap();
    for (s, o) in readings.chunks(geo.len()).zip(&out) {
        assert_eq!(rec.reconstruct(s).unwrap(), *o);
    }
    assert!(rec.reconstruct_into(&readings[1..], &mut out).is_err());
}
