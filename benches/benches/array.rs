//! Per-sample reconstruction throughput (4 and 6 triads, 10⁶ samples in memory) against a plain
//! loop that only reads the same inputs and writes the same number of outputs (memory bound).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrofree_array::{AccelerationField, ArrayGeometry, Reconstructor};
use gyrofree_so3::{Mat3, Rotation, Vec3};
use std::hint::black_box;

const SAMPLES: usize = 1_000_000;

fn geometry(n: usize) -> ArrayGeometry {
    let pos: Vec<Vec3> = (0..n)
        .map(|i| {
            let t = i as f64;
            Vec3::new((t * 1.3).sin(), (t * 2.1).cos(), (t * 0.7 + 0.3).sin()) * 0.03
        })
        .collect();
    let axes: Vec<Mat3> = (0..n)
        .map(|i| *Rotation::exp(&Vec3::new(0.3 * i as f64, 1.0, -0.5)).matrix())
        .collect();
    ArrayGeometry::triads("bench", &pos, &axes, Vec3::zeros())
}

/// Reads every input and writes one 12-value output per sample, doing no arithmetic to speak of.
fn memory_bound(readings: &[f64], k: usize, out: &mut [AccelerationField]) {
    for (s, o) in readings.chunks_exact(k).zip(out.iter_mut()) {
        let sum: f64 = s.iter().sum();
        o.p = Mat3::from_element(sum);
        o.q = Vec3::from_element(sum);
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("reconstruct");
    g.sample_size(20);
    g.throughput(Throughput::Elements(SAMPLES as u64));
    for triads in [4usize, 6] {
        let geo = geometry(triads);
        let rec = Reconstructor::new(&geo).expect("bench geometry is well posed");
        let k = geo.len();
        let readings: Vec<f64> = (0..SAMPLES * k)
            .map(|i| ((i % 97) as f64) * 0.37 - 15.0)
            .collect();
        let mut out = vec![AccelerationField::default(); SAMPLES];
        g.bench_function(format!("{triads}_triads"), |b| {
            b.iter(|| rec.reconstruct_into(black_box(&readings), black_box(&mut out)))
        });
        g.bench_function(format!("{triads}_triads_memory_bound_loop"), |b| {
            b.iter(|| memory_bound(black_box(&readings), k, black_box(&mut out)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
