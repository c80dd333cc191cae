//! `gyrofree design`: one evaluation of the criterion (the information limit of four triads
//! over the default motions: the built-in impact about each axis, 3 × 1201 samples) — the unit
//! the search spends its time on — and the whole design of four triads on the mouthguard
//! fixture.

use criterion::{Criterion, criterion_group, criterion_main};
use gyrofree::design::{Axis, DesignMotion, Kind, Request, Surface, design, information_limit};
use gyrofree::so3::Vec3;
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let tr = gyrofree::sim::simulate(&gyrofree_io::builtin::scenario()).unwrap();
    let motions = DesignMotion::from_trajectory(&tr)
        .about_each_axis()
        .to_vec();
    let builtin = gyrofree_io::builtin::array();
    let axes: Vec<Axis> = builtin
        .channels()
        .iter()
        .map(|c| Axis {
            position: c.position,
            direction: c.direction,
        })
        .collect();
    let mut g = c.benchmark_group("design");
    g.bench_function("information_limit_4_triads_3x1201_samples", |b| {
        b.iter(|| information_limit(black_box(&axes), &motions, 0.5, None))
    });
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/surfaces/mouthguard.stl");
    let mesh = gyrofree_mesh::read_mesh(&path).unwrap();
    let (tris, points) = mesh.surface(1.0).unwrap();
    let surface = Surface::new(tris, points).unwrap();
    let req = Request {
        surface: &surface,
        kind: Kind::Triads(4),
        rate_sensor: None,
        motions: &motions,
        noise: 0.5,
        start: None,
        min_spacing: 5e-3,
        reference_point: Vec3::zeros(),
        seed: 1,
    };
    g.sample_size(10);
    g.bench_function("design_4_triads_mouthguard", |b| {
        b.iter(|| design(black_box(&req)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
