//! Per-sample costs of α, Algorithm I (exact and approximant), Algorithm II (fourth order), the
//! fused estimator and an orientation step, and the whole chain from raw readings to (α, ω, Q,
//! specific force at the reference point) over a 10⁶-sample record in memory. The target
//! is per core: run pinned, `taskset -c 0 cargo bench -p gyrofree-benches --bench omega`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrofree::{Method, Options, Pipeline, Readings, Reconstruction};
use gyrofree_omega::fused::{FusedOptions, FusedSeries, FusedWorkspace, fused, fused_in_place};
use gyrofree_omega::integrate::cumulative_fourth_order;
use gyrofree_omega::orientation::{Order, OrientationIntegrator};
use gyrofree_so3::{Mat3, Sym3, Vec3, hat, hat_squared, roots, sym, vee};
use std::hint::black_box;

const N: usize = 1_000_000;
const FS: f64 = 20_000.0;

/// A smooth, spinning motion: ω(t), α(t) in closed form.
fn motion(t: f64) -> (Vec3, Vec3) {
    let w = Vec3::new(
        20.0 * (7.0 * t).sin() + 5.0,
        15.0 * (3.0 * t).cos(),
        -10.0 + 8.0 * (11.0 * t).sin(),
    );
    let a = Vec3::new(
        140.0 * (7.0 * t).cos(),
        -45.0 * (3.0 * t).sin(),
        88.0 * (11.0 * t).cos(),
    );
    (w, a)
}

fn bench(c: &mut Criterion) {
    let t: Vec<f64> = (0..N).map(|i| i as f64 / FS).collect();
    let (w, a): (Vec<Vec3>, Vec<Vec3>) = t.iter().map(|&t| motion(t)).unzip();
    let p: Vec<Mat3> = w
        .iter()
        .zip(&a)
        .map(|(w, a)| hat_squared(w) + hat(a))
        .collect();
    let s: Vec<Mat3> = p.iter().map(sym).collect();

    let mut g = c.benchmark_group("omega_per_sample");
    g.throughput(Throughput::Elements(1));
    let mut i = 0usize;
    let mut next = || {
        i = (i + 1) % 4096;
        i
    };
    g.bench_function("alpha_vee_skew_p", |b| {
        b.iter(|| vee(black_box(&p[next()])))
    });
    g.bench_function("algorithm_one_exact", |b| {
        b.iter(|| roots::skew_roots_exact(black_box(&s[next()]), 1e-10))
    });
    g.bench_function("algorithm_one_approximant", |b| {
        b.iter(|| roots::skew_square_approx(black_box(&s[next()])))
    });
    let mut o = OrientationIntegrator::new(Order::Fourth);
    let mut k = 0usize;
    g.bench_function("orientation_step_fourth_order", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            o.push(t[k], &w[k], &a[k])
        })
    });
    g.finish();

    let mut g = c.benchmark_group("omega_record_1e6");
    g.sample_size(10);
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("algorithm_two_fourth_order", |b| {
        b.iter(|| cumulative_fourth_order(1.0 / FS, black_box(&a)))
    });
    g.bench_function("fused", |b| {
        b.iter(|| fused(&t, black_box(&s), &a, &FusedOptions::default()))
    });
    let s6: Vec<Sym3> = s.iter().map(Sym3::from_mat).collect();
    let (mut ws, mut alpha, mut omega, mut quality) =
        (FusedWorkspace::default(), a.clone(), Vec::new(), Vec::new());
    g.bench_function("fused_in_place_reused_buffers", |b| {
        b.iter(|| {
            alpha.copy_from_slice(&a);
            fused_in_place(
                FusedSeries {
                    t: &t,
                    sym_p: black_box(&s6),
                    alpha: &mut alpha,
                    omega: &mut omega,
                    quality: &mut quality,
                    specific_force: None,
                },
                &FusedOptions {
                    quality: false,
                    ..FusedOptions::default()
                },
                &mut ws,
                |_, _, _| {},
            )
            .unwrap()
        })
    });
    // Whole chain from raw readings of the mouthguard array.
    let array = gyrofree_io::builtin::array();
    let ref_q = Vec3::new(1.0, -2.0, 9.0);
    let mut values = Vec::with_capacity(N * array.len());
    for pk in &p {
        values.extend(array.ideal_readings(pk, &ref_q));
    }
    let readings = Readings::new(t.clone(), values, array.len()).unwrap();
    // The chain as a caller processing record after record runs it: one thread, the pipeline
    // (factored array, buffers) and the output reused (no allocation, no page faults), with and
    // without the quality figure; and a fresh output per call for comparison.
    for method in [Method::Fused, Method::Integrate] {
        for skip_quality in [true, false] {
            let opts = Options {
                method,
                skip_quality,
                ..Options::default()
            };
            let mut pipeline = Pipeline::new(&array, opts).unwrap();
            let mut out = Reconstruction::default();
            let name = if skip_quality {
                format!("whole_chain_{method}")
            } else {
                format!("whole_chain_{method}_with_quality")
            };
            g.bench_function(name, |b| {
                b.iter(|| {
                    pipeline.run_into(black_box(&readings), &mut out).unwrap();
                });
            });
        }
        let opts = Options {
            method,
            ..Options::default()
        };
        let mut pipeline = Pipeline::new(&array, opts).unwrap();
        g.bench_function(format!("whole_chain_{method}_fresh_allocation"), |b| {
            b.iter(|| {
                let mut out = Reconstruction::default();
                pipeline.run_into(black_box(&readings), &mut out).unwrap();
                out
            });
        });
    }
    // The fused chain with a triaxial gyroscope (range 25 rad/s: the record's |ω| passes it
    // often, so the clipped readings are found and left out) against the same chain without,
    // in the same run (the target: ≤ 1.5× per sample).
    {
        let gyro: Vec<gyrofree::array::RateChannel> = ["x", "y", "z"]
            .iter()
            .zip([Vec3::x(), Vec3::y(), Vec3::z()])
            .map(|(c, d)| gyrofree::array::RateChannel {
                sensor: "g".into(),
                column: format!("g_{c}"),
                direction: d,
                gain: 1.0,
                offset: 0.0,
                range: Some(25.0),
                bias_sd: gyrofree::array::DEFAULT_BIAS_SD,
            })
            .collect();
        let with_gyro = array.clone().with_rate_channels(gyro, 1.0).unwrap();
        let rates: Vec<f64> = w
            .iter()
            .flat_map(|w| {
                [
                    w.x.clamp(-25.0, 25.0),
                    w.y.clamp(-25.0, 25.0),
                    w.z.clamp(-25.0, 25.0),
                ]
            })
            .collect();
        let gyro_readings = readings.clone().with_rates(rates, 3).unwrap();
        let opts = Options {
            skip_quality: true,
            ..Options::default()
        };
        let mut pipeline = Pipeline::new(&with_gyro, opts).unwrap();
        let mut out = Reconstruction::default();
        g.bench_function("whole_chain_fused_with_gyroscope", |b| {
            b.iter(|| {
                pipeline
                    .run_into(black_box(&gyro_readings), &mut out)
                    .unwrap();
            });
        });
    }
    // For scale: the fused chain's memory traffic with no arithmetic to speak of — copy t, read
    // the readings and write two 3-vectors per sample, then read α and t and write ω, α and a
    // quaternion per sample (into reused buffers, like the chain).
    let k = array.len();
    let (mut tt, mut a1, mut f1, mut w1, mut q1) = (
        Vec::with_capacity(N),
        Vec::with_capacity(N),
        Vec::with_capacity(N),
        Vec::with_capacity(N),
        Vec::with_capacity(N),
    );
    g.bench_function("memory_traffic_of_the_fused_chain", |b| {
        b.iter(|| {
            tt.clear();
            tt.extend_from_slice(black_box(readings.t()));
            a1.clear();
            f1.clear();
            for r in black_box(readings.values()).chunks_exact(k) {
                let x: f64 = r.iter().sum();
                a1.push(Vec3::new(x, r[1], r[2]));
                f1.push(Vec3::new(r[3], x, r[5]));
            }
            w1.clear();
            q1.clear();
            for (a, &tk) in a1.iter_mut().zip(&tt) {
                w1.push(*a * tk);
                *a *= 0.5;
                q1.push([tk, a.x, a.y, a.z]);
            }
            black_box((&w1, &q1, &f1));
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
