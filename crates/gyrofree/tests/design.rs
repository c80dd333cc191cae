//! The design search against what it claims (issue #44): on the mouthguard fixture, four triads
//! designed no worse than the best of 1000 random valid placements by the criterion, and —
//! judged by the simulator and the fused reconstruction, which the search never sees — a lower
//! RMS ω error than the built-in array over 20 noisy impacts.

use gyrofree::design::{Axis, DesignMotion, Kind, Request, Surface, design, information_limit};
use gyrofree::so3::Vec3;
use gyrofree::{Options, Pipeline, simulate_readings};
use std::path::Path;

fn mouthguard() -> Surface {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/surfaces/mouthguard.stl");
    let mesh = gyrofree_mesh::read_mesh(&path).unwrap();
    let gyrofree_mesh::Topology::Polygons(cells) = &mesh.topology else {
        panic!("an STL is polygons")
    };
    let tris = cells
        .iter()
        .map(|c| [mesh.points[c[0]], mesh.points[c[1]], mesh.points[c[2]]])
        .collect();
    Surface::new(tris, Vec::new()).unwrap()
}

fn demo_motions() -> Vec<DesignMotion> {
    let tr = gyrofree::sim::simulate(&gyrofree_io::builtin::scenario()).unwrap();
    DesignMotion::from_trajectory(&tr)
        .about_each_axis()
        .to_vec()
}

fn triad_axes(p: &[Vec3]) -> Vec<Axis> {
    p.iter()
        .flat_map(|x| {
            [Vec3::x(), Vec3::y(), Vec3::z()].map(|d| Axis {
                position: *x,
                direction: d,
            })
        })
        .collect()
}

#[test]
fn the_designed_mouthguard_array_beats_random_placements_and_the_built_in_one() {
    let surface = mouthguard();
    let motions = demo_motions();
    let builtin = gyrofree_io::builtin::array();
    let req = Request {
        surface: &surface,
        kind: Kind::Triads(4),
        rate_sensor: None,
        motions: &motions,
        noise: 0.5,
        start: Some(&builtin),
        min_spacing: 5e-3,
        reference_point: builtin.reference_point(),
        seed: 1,
    };
    let d = design(&req).unwrap();
    // 1000 random valid placements (the test's own draws: uniform by area on the facets).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/surfaces/mouthguard.stl");
    let mesh = gyrofree_mesh::read_mesh(&path).unwrap();
    let gyrofree_mesh::Topology::Polygons(cells) = &mesh.topology else {
        unreachable!()
    };
    let tris: Vec<[Vec3; 3]> = cells
        .iter()
        .map(|c| [mesh.points[c[0]], mesh.points[c[1]], mesh.points[c[2]]])
        .collect();
    let area = |t: &[Vec3; 3]| 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm();
    let total: f64 = tris.iter().map(area).sum();
    let mut state = 12345u64;
    let mut u = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut best_random = f64::INFINITY;
    let mut drawn = 0;
    while drawn < 1000 {
        let mut p = Vec::new();
        while p.len() < 4 {
            let mut x = u() * total;
            let t = tris
                .iter()
                .find(|t| {
                    x -= area(t);
                    x <= 0.0
                })
                .unwrap_or(&tris[0]);
            let (mut a, mut b) = (u(), u());
            if a + b > 1.0 {
                (a, b) = (1.0 - a, 1.0 - b);
            }
            p.push(t[0] + (t[1] - t[0]) * a + (t[2] - t[0]) * b);
        }
        let spaced = (0..4).all(|i| (i + 1..4).all(|j| (p[i] - p[j]).norm() >= 5e-3));
        if !spaced {
            continue;
        }
        if let Some((w, _)) = information_limit(&triad_axes(&p), &motions, 0.5, None) {
            drawn += 1;
            best_random = best_random.min(w);
        }
    }
    let (start_w, _) = d.start_bound.unwrap();
    eprintln!(
        "designed {:.4}, best of 1000 random {best_random:.4}, built-in {start_w:.4} rad/s",
        d.bound_omega
    );
    assert!(
        d.bound_omega <= best_random,
        "{} > {best_random}",
        d.bound_omega
    );
    assert!(d.bound_omega <= 0.8 * start_w);

    // The simulator and the fused method: 20 noisy impacts, each read by both arrays.
    let rms = |array: &gyrofree::array::ArrayGeometry| {
        let mut pipe = Pipeline::new(array, Options::default()).unwrap();
        let (mut sum, mut n) = (0.0, 0usize);
        for seed in 0..20u64 {
            let mut sc = gyrofree_io::builtin::scenario();
            sc.sensor_errors.seed = 1000 + seed;
            sc.sensor_errors.noise_std = 0.5;
            let (tr, readings) = simulate_readings(&sc, array).unwrap();
            let rec = pipe.run(readings).unwrap();
            for (w, s) in rec.kinematics.omega.iter().zip(&tr.samples) {
                sum += (w - s.omega).norm_squared();
                n += 1;
            }
        }
        (sum / n as f64).sqrt()
    };
    let (designed, built_in) = (rms(&d.array), rms(&builtin));
    eprintln!("fused RMS ω error: designed {designed:.4}, built-in {built_in:.4} rad/s");
    assert!(designed <= 0.85 * built_in, "{designed} vs {built_in}");
}

/// Nine single-axis accelerometers on the helmet fixture (the design's 3-2-2-2 with body-axis
/// arms, which the reconstruction completes) against the 3-2-2-2 layout placed on the same
/// shell by its textbook recipe: its triad at the crown, its three arms along a cube's corner frame there
/// (each 54.7° from the inward normal, so every arm meets the shell again above the rim), each
/// arm's two sensors along the frame's other two axes — the classical package, exactly on the
/// ellipsoid the fixture's mesh is made from.
#[test]
fn nine_single_axis_sensors_on_the_helmet_beat_the_3_2_2_2_layout() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/surfaces/helmet.stl");
    let mesh = gyrofree_mesh::read_mesh(&path).unwrap();
    let (tris, pts) = mesh.surface(1.0).unwrap();
    let surface = Surface::new(tris, pts).unwrap();
    let motions = demo_motions();
    let (a, b, c) = (0.125, 0.100, 0.115);
    let crown = Vec3::new(0.0, 0.0, c);
    // The cube-corner frame about −z: columns e₁, e₂, e₃, each with e·(−z) = 1/√3.
    let down = Vec3::new(0.0, 0.0, -1.0);
    let h = Vec3::new(1.0, 0.0, 0.0);
    let w = down.cross(&h);
    let frame: Vec<Vec3> = (0..3)
        .map(|i| {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
            let horizontal = h * phi.cos() + w * phi.sin();
            (down / 3f64.sqrt() + horizontal * (2.0f64 / 3.0).sqrt()).normalize()
        })
        .collect();
    for i in 0..3 {
        for j in i + 1..3 {
            assert!(frame[i].dot(&frame[j]).abs() < 1e-12);
        }
    }
    // Where the ray from the crown along e meets the ellipsoid again.
    let hit = |e: &Vec3| {
        let q = |v: &Vec3| (v.x / a).powi(2) + (v.y / b).powi(2) + (v.z / c).powi(2);
        let lin =
            2.0 * (crown.x * e.x / (a * a) + crown.y * e.y / (b * b) + crown.z * e.z / (c * c));
        crown + e * (-lin / q(e))
    };
    let mut layout = Vec::new();
    for e in &frame {
        layout.push(Axis {
            position: crown,
            direction: *e,
        });
    }
    for (i, e) in frame.iter().enumerate() {
        let arm = hit(e);
        assert!(arm.z > 0.0, "the arm leaves the shell");
        assert!(surface.distance(&arm) < 2e-3);
        for (j, n) in frame.iter().enumerate() {
            if j != i {
                layout.push(Axis {
                    position: arm,
                    direction: *n,
                });
            }
        }
    }
    let (classical, _) =
        information_limit(&layout, &motions, 0.5, None).expect("3-2-2-2 determines α");
    let req = Request {
        surface: &surface,
        kind: Kind::Single(9),
        rate_sensor: None,
        motions: &motions,
        noise: 0.5,
        start: None,
        min_spacing: 5e-3,
        reference_point: Vec3::zeros(),
        seed: 1,
    };
    let d = design(&req).unwrap();
    eprintln!(
        "helmet, 9 single-axis: designed {:.4}, 3-2-2-2 {classical:.4} rad/s",
        d.bound_omega
    );
    assert!(
        d.bound_omega <= classical,
        "{} > {classical}",
        d.bound_omega
    );
    for ch in d.array.channels() {
        assert!(surface.distance(&ch.position) <= 1e-5);
    }
}
