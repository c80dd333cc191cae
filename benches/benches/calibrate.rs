//! Calibration of the mouthguard array from 12 rest records (0.5 s at 1 kHz) and a 5,000-sample
//! tumble (0.5 s at 10 kHz), closed-form readings with noise 0.05 m/s² (issue "Calibrating a
//! real array": well under a second).

use criterion::{Criterion, criterion_group, criterion_main};
use gyrofree_array::ArrayGeometry;
use gyrofree_array::calibrate::{DynamicOptions, RestOptions, calibrate_positions, calibrate_rest};
use gyrofree_record::{Readings, STANDARD_GRAVITY};
use gyrofree_so3::{Mat3, Rotation, Vec3};
use gyrofree_truth::{ClosedFormMotion, MotionState, SplitMix64};
use std::hint::black_box;

fn record(
    geo: &ArrayGeometry,
    turns: &[Vec3],
    rate: f64,
    n: usize,
    rng: &mut SplitMix64,
    state: impl Fn(f64) -> MotionState,
) -> Readings {
    let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    let g = Vec3::new(0.0, 0.0, -STANDARD_GRAVITY);
    let mut values = Vec::with_capacity(n * geo.len());
    for &ti in &t {
        let st = state(ti);
        for (c, ch) in geo.channels().iter().enumerate() {
            let d = Rotation::exp(&turns[c / 3]).matrix() * ch.direction;
            let shift = Vec3::new(1e-3, -0.5e-3, 0.7e-3) * if c / 3 % 2 == 0 { 1.0 } else { -1.0 };
            let gain = if c % 2 == 0 { 1.02 } else { 0.98 };
            values.push(
                gain * d.dot(&st.specific_force(&(ch.position + shift), &g))
                    + 0.3
                    + rng.gaussian(0.05),
            );
        }
    }
    Readings::new(t, values, geo.len()).unwrap()
}

fn bench(c: &mut Criterion) {
    let geo = gyrofree_io::builtin::array();
    let mut rng = SplitMix64::new(1);
    let turns: Vec<Vec3> = (0..4)
        .map(|_| rng.vec3(1.0).normalize() * 2f64.to_radians())
        .collect();
    let rests: Vec<Readings> = (0..12)
        .map(|_| {
            let q = rng.rotation();
            let m = ClosedFormMotion {
                q0: q,
                axes: [Vec3::x(), Vec3::y(), Vec3::z()],
                angles: Default::default(),
                translation: Default::default(),
            };
            record(&geo, &turns, 1000.0, 500, &mut rng, |t| m.state(t))
        })
        .collect();
    let motion = ClosedFormMotion::random(&mut rng, 30.0, 25.0, 20.0, false);
    let tumble = record(&geo, &turns, 10_000.0, 5000, &mut rng, |t| motion.state(t));
    let _ = Mat3::identity();
    let mut g = c.benchmark_group("calibrate");
    g.sample_size(10);
    g.bench_function("rest_12_poses", |b| {
        b.iter(|| {
            black_box(
                calibrate_rest(
                    &geo,
                    &rests.iter().collect::<Vec<_>>(),
                    &RestOptions::default(),
                )
                .unwrap(),
            )
        })
    });
    let rest = calibrate_rest(
        &geo,
        &rests.iter().collect::<Vec<_>>(),
        &RestOptions::default(),
    )
    .unwrap();
    // The sign reference: ω by the fused method with the rest-calibrated geometry (timed too).
    let omega_of = |rest: &gyrofree_array::calibrate::Calibration| {
        gyrofree::Pipeline::new(&rest.geometry, gyrofree::Options::default())
            .unwrap()
            .run(tumble.clone())
            .unwrap()
            .kinematics
            .omega
    };
    g.bench_function("positions_5000_sample_tumble", |b| {
        b.iter(|| {
            let omega = omega_of(&rest);
            black_box(
                calibrate_positions(&rest, &[&tumble], &[&omega], &DynamicOptions::default())
                    .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
