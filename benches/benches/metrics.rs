//! HIC15 on a 100 000-sample record (pruned search and, for scale, the same on a 20 000-sample
//! record by the naive O(N²) search) and CFC filtering of 10⁶ samples.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrofree_metrics::clip::{CLIP_DURATION, clip_continuous, clip_cumulative};
use gyrofree_metrics::filter::{Cfc, Padding, filter};
use gyrofree_metrics::hic::{hic, hic_interpolated, hic_naive, hic_windows};
use std::hint::black_box;

/// An impact-like resultant acceleration in g: several half-sine pulses on a noisy floor.
fn record(n: usize, dt: f64) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let mut s = 1u64;
    let a = t
        .iter()
        .map(|&t| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let noise = (s >> 11) as f64 / (1u64 << 53) as f64;
            let phase = (t % 1.0) / 0.012;
            let pulse = if phase < 1.0 {
                80.0 * (std::f64::consts::PI * phase).sin()
            } else {
                0.0
            };
            pulse + 2.0 * noise
        })
        .collect();
    (t, a)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("metrics");
    g.sample_size(10);
    let (t, a) = record(100_000, 1e-4);
    g.throughput(Throughput::Elements(100_000));
    g.bench_function("hic15_100k_samples", |b| {
        b.iter(|| hic(black_box(&t), black_box(&a), 0.015))
    });
    g.bench_function("hic36_100k_samples", |b| {
        b.iter(|| hic(black_box(&t), black_box(&a), 0.036))
    });
    g.bench_function("hic15_100k_samples_interpolated", |b| {
        b.iter(|| hic_interpolated(black_box(&t), black_box(&a), 0.015))
    });
    g.bench_function("clip3ms_cumulative_100k_samples", |b| {
        b.iter(|| clip_cumulative(black_box(&t), black_box(&a), CLIP_DURATION))
    });
    g.bench_function("clip3ms_continuous_100k_samples", |b| {
        b.iter(|| clip_continuous(black_box(&t), black_box(&a), CLIP_DURATION))
    });
    // The acceptance record: 10⁵ samples at 20 kHz, HIC15 and HIC36 as `metrics` asks
    // for them (one pass; the interpolated search once per window).
    let (t20, a20) = record(100_000, 5e-5);
    g.bench_function("hic15_hic36_100k_samples_20khz", |b| {
        b.iter(|| hic_windows(black_box(&t20), black_box(&a20), &[0.015, 0.036]))
    });
    g.bench_function("hic15_hic36_100k_samples_20khz_interpolated", |b| {
        b.iter(|| {
            (
                hic_interpolated(black_box(&t20), black_box(&a20), 0.015),
                hic_interpolated(black_box(&t20), black_box(&a20), 0.036),
            )
        })
    });
    let (t2, a2) = record(20_000, 1e-4);
    g.throughput(Throughput::Elements(20_000));
    g.bench_function("hic15_20k_samples_naive", |b| {
        b.iter(|| hic_naive(black_box(&t2), black_box(&a2), 0.015))
    });
    let x: Vec<f64> = (0..1_000_000).map(|i| ((i as f64) * 0.001).sin()).collect();
    g.throughput(Throughput::Elements(1_000_000));
    g.bench_function("cfc1000_1e6_samples", |b| {
        b.iter(|| filter(black_box(&x), 1e-4, Cfc::Cfc1000, Padding::default()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
