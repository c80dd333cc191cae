//! Peak |P X + q| over 10⁶ points × 1000 samples: the kernel with the best instruction set on both
//! cores, and the baseline (SSE2) kernel on both cores and on one, in the same run.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrofree_array::AccelerationField;
use gyrofree_array::field::{Isa, Points, peak_field_with};
use gyrofree_so3::{Mat3, Vec3};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let n = 1_000_000;
    let pts: Vec<Vec3> = (0..n)
        .map(|i| {
            let u = i as f64;
            Vec3::new((u * 0.37).sin(), (u * 0.91).cos(), (u * 0.13).sin()) * 0.08
        })
        .collect();
    let points = Points::from_vecs(&pts);
    let samples: Vec<AccelerationField> = (0..1000)
        .map(|k| {
            let s = k as f64 * 1e-3;
            AccelerationField {
                p: Mat3::new(
                    -900.0,
                    3000.0 * s.sin(),
                    10.0,
                    -2900.0,
                    -400.0,
                    50.0,
                    20.0,
                    10.0 * s,
                    -800.0,
                ),
                q: Vec3::new(300.0 * s.cos(), -20.0, 9.81),
            }
        })
        .collect();
    let t: Vec<f64> = (0..1000).map(|k| k as f64 * 5e-5).collect();
    let mut g = c.benchmark_group("field_1e6_points_x_1000_samples");
    g.sample_size(10);
    g.throughput(Throughput::Elements((n * 1000) as u64));
    let best = Isa::detect();
    g.bench_function(format!("{best:?}_two_cores"), |b| {
        b.iter(|| peak_field_with(black_box(&points), &samples, &t, best, true))
    });
    if best != Isa::Avx2Fma && Isa::Avx2Fma.supported() {
        g.bench_function("Avx2Fma_two_cores", |b| {
            b.iter(|| peak_field_with(black_box(&points), &samples, &t, Isa::Avx2Fma, true))
        });
    }
    g.bench_function("Baseline_two_cores", |b| {
        b.iter(|| peak_field_with(black_box(&points), &samples, &t, Isa::Baseline, true))
    });
    g.bench_function("Baseline_one_core", |b| {
        b.iter(|| peak_field_with(black_box(&points), &samples, &t, Isa::Baseline, false))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
