//! `gyrofree export` of a 10⁵-sample record (5 s at 20 kHz) as a user runs it: the kinematics
//! file read, gravity removed and the frame applied (`prescribed_motion`), the file written — for
//! each target. The target of issue #27 is under 0.2 s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrofree::Kinematics;
use gyrofree::so3::{UnitQuaternion, Vec3};
use gyrofree_io::{ExportOptions, ExportTarget, Units};
use std::hint::black_box;

/// A record at rest for 20 ms, then turning and translating smoothly (values of every sign and
/// magnitude, as the number formatting meets them).
fn kinematics(n: usize) -> Kinematics {
    let dt = 5e-5;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let moving = |t: f64| if t < 0.02 { 0.0 } else { (t - 0.02).min(1.0) };
    let omega: Vec<Vec3> = t
        .iter()
        .map(|&t| {
            let s = moving(t);
            Vec3::new(
                30.0 * (40.0 * s).sin(),
                -12.0 * s,
                5.0 * (7.0 * s).cos() * s,
            )
        })
        .collect();
    let alpha = omega.iter().map(|w| 1e3 * w.yzx()).collect();
    let mut q = UnitQuaternion::IDENTITY;
    let g = Vec3::new(0.0, 0.0, -9.80665);
    let mut orientation = Vec::with_capacity(n);
    let mut acc = Vec::with_capacity(n);
    for (i, w) in omega.iter().enumerate() {
        orientation.push(q.wxyz());
        let r = q.to_matrix();
        let a_space = Vec3::new(200.0, -50.0, 80.0) * moving(t[i]).sin();
        acc.push(r.transpose() * (a_space - g));
        q = (q * UnitQuaternion::exp(&(w * dt))).with_non_negative_w();
    }
    Kinematics {
        t,
        omega,
        alpha,
        orientation,
        acc,
        ..Kinematics::default()
    }
}

fn bench(c: &mut Criterion) {
    let n = 100_000;
    let dir = tempfile::tempdir().unwrap();
    let kin_path = dir.path().join("k.csv");
    gyrofree_io::write_kinematics(&kin_path, &kinematics(n)).unwrap();
    let mut g = c.benchmark_group("export");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    for (name, target) in [
        ("lsdyna", ExportTarget::LsDyna),
        ("abaqus", ExportTarget::Abaqus),
        ("mat", ExportTarget::Mat),
    ] {
        let out = dir.path().join(format!("out.{name}"));
        let options = ExportOptions {
            target,
            units: Units::MmMsKg,
            ..ExportOptions::default()
        };
        g.bench_function(format!("{name}_100k_samples_read_convert_write"), |b| {
            b.iter(|| {
                let kin = gyrofree_io::read_kinematics(black_box(&kin_path)).unwrap();
                let m = gyrofree::prescribed_motion(
                    &kin,
                    &gyrofree::so3::Mat3::identity(),
                    "the body frame",
                    &gyrofree::MotionOptions::default(),
                )
                .unwrap();
                gyrofree_io::write_export(&out, &[m], &options).unwrap();
            })
        });
    }
    // The parts, for where the time goes.
    g.bench_function("read_kinematics_100k_samples", |b| {
        b.iter(|| gyrofree_io::read_kinematics(black_box(&kin_path)).unwrap())
    });
    let kin = gyrofree_io::read_kinematics(&kin_path).unwrap();
    let frame = gyrofree::so3::Mat3::identity();
    g.bench_function("prescribed_motion_100k_samples", |b| {
        b.iter(|| {
            gyrofree::prescribed_motion(
                black_box(&kin),
                &frame,
                "body",
                &gyrofree::MotionOptions::default(),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
