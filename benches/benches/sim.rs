//! Simulator throughput: the bare rigid-body step (both schemes) and a step followed by the
//! readings of a four-triad array with noise.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrofree_array::ArrayGeometry;
use gyrofree_sim::{
    Frame, InitialConditions, Integrator, Load, LoadKind, RigidBody, Scheme, SensorErrors,
    SensorModel, Shape,
};
use gyrofree_so3::{Mat3, Rotation, Vec3};
use std::hint::black_box;

fn integrator(scheme: Scheme) -> Integrator {
    let body = RigidBody::new(
        4.5,
        Mat3::from_diagonal(&Vec3::new(0.016, 0.024, 0.022)),
        Vec3::zeros(),
    )
    .expect("valid body");
    let loads = vec![Load {
        kind: LoadKind::Torque,
        frame: Frame::Body,
        shape: Shape::Haversine,
        start: 0.0,
        duration: 1e9,
        peak: [40.0, -15.0, 90.0],
    }];
    Integrator::new(
        body,
        loads,
        Vec3::new(0.0, 0.0, -9.80665),
        1e-6,
        scheme,
        &InitialConditions {
            orientation: Rotation::identity(),
            omega: Vec3::new(10.0, -5.0, 20.0),
            velocity: Vec3::zeros(),
        },
    )
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_step");
    g.throughput(Throughput::Elements(1));
    for scheme in [Scheme::ExplicitLsv, Scheme::SplittingDlm] {
        let mut it = integrator(scheme);
        g.bench_function(format!("bare_{scheme:?}"), |b| {
            b.iter(|| black_box(&mut it).step())
        });
    }
    let pos = [
        Vec3::zeros(),
        Vec3::x() * 0.03,
        Vec3::y() * 0.03,
        Vec3::z() * 0.03,
    ];
    let geo = ArrayGeometry::triads("t", &pos, &[Mat3::identity(); 4], Vec3::zeros());
    let errors = SensorErrors {
        noise_std: 0.5,
        bias: 0.2,
        seed: 1,
        ..SensorErrors::default()
    };
    let mut model = SensorModel::new(&geo, &errors);
    let mut it = integrator(Scheme::ExplicitLsv);
    let mut out = vec![0.0; 12];
    let mut clipped = vec![false; 12];
    let com = Vec3::zeros();
    let grav = Vec3::new(0.0, 0.0, -9.80665);
    g.bench_function("step_with_four_triad_readings", |b| {
        b.iter(|| {
            it.step();
            model.read_into(&it.kinematics(), &com, &grav, &mut out, &mut clipped);
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
