//! The acceleration field over many points: analytic fields (a body spinning at constant ω about an
//! axis through the origin has |f| = |ω|² r on a cylinder of radius r; a pure translation gives a
//! uniform field; a random closed-form motion matches eq. (1) evaluated directly at random points),
//! every instruction set agrees, and every mesh format reads back what an independent writer in
//! this test wrote, while malformed files give errors naming the file and line or byte offset.

use gyrofree::array::AccelerationField;
use gyrofree::array::field::{Isa, Points, peak_field, peak_field_with};
use gyrofree::so3::{Mat3, Vec3, hat_squared};
use gyrofree_mesh::{Topology, read_mesh};
use gyrofree_truth::{ClosedFormMotion, SplitMix64};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gyrofree-field-tests-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn spinning_body_gives_omega_squared_r_on_a_cylinder() {
    let axis = Vec3::new(1.0, 2.0, -0.5).normalize();
    let w = 37.0;
    let f = AccelerationField {
        p: hat_squared(&(axis * w)),
        q: Vec3::zeros(),
    };
    let e1 = axis.cross(&Vec3::x()).normalize();
    let e2 = axis.cross(&e1);
    let r = 0.07;
    let pts: Vec<Vec3> = (0..5000)
        .map(|i| {
            let phi = i as f64 * 0.37;
            let h = (i % 50) as f64 * 0.01 - 0.25;
            axis * h + (e1 * phi.cos() + e2 * phi.sin()) * r
        })
        .collect();
    let t: Vec<f64> = (0..40).map(|k| k as f64 * 1e-4).collect();
    let out = peak_field(&Points::from_vecs(&pts), &vec![f; t.len()], &t);
    for (i, p) in out.peak.iter().enumerate() {
        assert!(
            (p - w * w * r).abs() < 1e-12 * w * w * r,
            "point {i}: {p} vs {}",
            w * w * r
        );
    }
}

#[test]
fn pure_translation_gives_a_uniform_field() {
    let t: Vec<f64> = (0..100).map(|k| k as f64 * 1e-3).collect();
    let fields: Vec<AccelerationField> = t
        .iter()
        .map(|&t| AccelerationField {
            p: Mat3::zeros(),
            q: Vec3::new(100.0 * (30.0 * t).sin(), 5.0, -9.8 * t),
        })
        .collect();
    let peak_q = fields.iter().map(|f| f.q.norm()).fold(0.0, f64::max);
    let pts: Vec<Vec3> = (0..777)
        .map(|i| Vec3::new(i as f64 * 1e-3, -(i as f64) * 2e-3, 0.1))
        .collect();
    let out = peak_field(&Points::from_vecs(&pts), &fields, &t);
    assert!(out.peak.iter().all(|p| (p - peak_q).abs() < 1e-12 * peak_q));
    assert!(out.t_peak.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn random_motion_matches_equation_one_at_random_points() {
    let mut rng = SplitMix64::new(77);
    let m = ClosedFormMotion::random(&mut rng, 40.0, 150.0, 400.0, false);
    let g = Vec3::new(0.0, 0.0, -9.80665);
    let t: Vec<f64> = (0..600).map(|k| k as f64 * 5e-5).collect();
    let states: Vec<_> = t.iter().map(|&t| m.state(t)).collect();
    let fields: Vec<AccelerationField> = states
        .iter()
        .map(|s| AccelerationField {
            p: s.p,
            q: s.q.transpose() * (s.acceleration - g),
        })
        .collect();
    let pts: Vec<Vec3> = (0..3000).map(|_| rng.vec3(0.1)).collect();
    let points = Points::from_vecs(&pts);
    let fast = peak_field(&points, &fields, &t);
    for (i, x) in pts.iter().enumerate() {
        // Eq. (1) directly: Qᵀ(Q̈ X + c̈ − g), no P, no reconstruction.
        let (best, tb) = states.iter().zip(&t).fold((0.0f64, 0.0), |acc, (s, &tk)| {
            let f = (s.q.transpose() * (s.q_ddot * x + s.acceleration - g)).norm();
            if f > acc.0 { (f, tk) } else { acc }
        });
        assert!(
            (fast.peak[i] - best).abs() <= 1e-12 * best,
            "point {i}: {} vs {best}",
            fast.peak[i]
        );
        assert!(
            (fast.t_peak[i] - tb).abs() <= 1e-4,
            "point {i}: time {} vs {tb}",
            fast.t_peak[i]
        );
    }
    for isa in [Isa::Baseline, Isa::Avx2Fma, Isa::Avx512] {
        if !isa.supported() {
            println!("skipped: this CPU lacks {isa:?}, its kernel was not compared");
            continue;
        }
        for parallel in [false, true] {
            let o = peak_field_with(&points, &fields, &t, isa, parallel);
            for (a, b) in o.peak.iter().zip(&fast.peak) {
                assert!((a - b).abs() <= 1e-13 * b, "{isa:?}: {a} vs {b}");
            }
        }
    }
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// An independent writer: a tetrahedron in every format.
fn tetra() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    (
        vec![
            [0.0, 0.0, 0.0],
            [0.03, 0.0, 0.0],
            [0.0, 0.03, 0.0],
            [0.0, 0.0, 0.03],
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}

#[test]
fn every_mesh_format_reads_back() {
    let (v, f) = tetra();
    let csv = format!(
        "# nodes\nid,x,y,z\n{}",
        v.iter()
            .enumerate()
            .map(|(i, p)| format!("{i},{},{},{}\n", p[0], p[1], p[2]))
            .collect::<String>()
    );
    let obj = format!(
        "# tetra\n{}{}",
        v.iter()
            .map(|p| format!("v {} {} {}\n", p[0], p[1], p[2]))
            .collect::<String>(),
        f.iter()
            .map(|t| format!("f {}/1 {}//2 {}\n", t[0] + 1, t[1] + 1, t[2] + 1))
            .collect::<String>()
    );
    let stl_ascii = format!(
        "solid t\n{}endsolid t\n",
        f.iter()
            .map(|t| format!(
                "facet normal 0 0 0\nouter loop\n{}endloop\nendfacet\n",
                t.iter()
                    .map(|&i| format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]))
                    .collect::<String>()
            ))
            .collect::<String>()
    );
    let mut stl_bin = vec![0u8; 80];
    stl_bin.extend_from_slice(&(f.len() as u32).to_le_bytes());
    for t in &f {
        stl_bin.extend_from_slice(&[0u8; 12]);
        for &i in t {
            for c in v[i] {
                stl_bin.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        stl_bin.extend_from_slice(&[0u8; 2]);
    }
    let points_block = v
        .iter()
        .map(|p| format!("{} {} {}\n", p[0], p[1], p[2]))
        .collect::<String>();
    let vtk_poly = format!(
        "# vtk DataFile Version 3.0\ntetra\nASCII\nDATASET POLYDATA\nPOINTS 4 double\n{points_block}POLYGONS 4 16\n{}",
        f.iter()
            .map(|t| format!("3 {} {} {}\n", t[0], t[1], t[2]))
            .collect::<String>()
    );
    let vtk_ug = format!(
        "# vtk DataFile Version 3.0\ntetra\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n{points_block}CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nPOINT_DATA 4\n"
    );
    for (name, bytes) in [
        ("t.csv", csv.into_bytes()),
        ("t.obj", obj.into_bytes()),
        ("ta.stl", stl_ascii.into_bytes()),
        ("tb.stl", stl_bin),
        ("tp.vtk", vtk_poly.into_bytes()),
        ("tu.vtk", vtk_ug.into_bytes()),
    ] {
        let m = read_mesh(&write(name, &bytes)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.points.len(), 4, "{name}");
        // STL has no vertex list: its nodes come in the order the facets meet them.
        let stl = name.ends_with(".stl");
        let node = |i: usize| if stl { [0usize, 2, 1, 3][i] } else { i };
        for (i, b) in v.iter().enumerate() {
            // Binary STL stores f32.
            let a = m.points[node(i)];
            assert!((a - Vec3::from(*b)).norm() < 1e-9, "{name}: {a:?} vs {b:?}");
        }
        match (&m.topology, name) {
            (Topology::Points, "t.csv") => {}
            (Topology::Polygons(p), _) if name != "tu.vtk" && name != "t.csv" => {
                assert_eq!(p.len(), 4, "{name}");
                assert_eq!(p[3], vec![node(1), node(2), node(3)], "{name}");
            }
            (Topology::Unstructured { cells, types }, "tu.vtk") => {
                assert_eq!(cells, &vec![vec![0, 1, 2, 3]]);
                assert_eq!(types, &vec![10]);
            }
            (t, _) => panic!("{name}: topology {t:?}"),
        }
    }
}

#[test]
fn malformed_meshes_are_named_errors() {
    let (v, _) = tetra();
    let mut stl_bin = vec![0u8; 80];
    stl_bin.extend_from_slice(&4u32.to_le_bytes());
    stl_bin.extend_from_slice(&[0u8; 120]); // 2.4 triangles of 4
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("short.stl", stl_bin, "byte offset 204: binary STL truncated"),
        ("open.stl", b"solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n".to_vec(), "truncated"),
        ("badv.stl", b"solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 x\n".to_vec(), "line 4: cannot parse \"x\""),
        ("idx.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(), "line 4: face index 9 out of range"),
        ("coord.obj", b"v 0 0\n".to_vec(), "line 1: vertex needs 3 coordinates"),
        ("trunc.vtk", format!("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 4 double\n{} {} {}\n", v[0][0], v[0][1], v[0][2]).into_bytes(), "truncated"),
        ("bin.vtk", b"# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\n".to_vec(), "line 3: only ASCII"),
        ("cell.vtk", b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1 double\n0 0 0\nPOLYGONS 1 4\n3 0 1 2\n".to_vec(), "line 8: point index 1 out of range"),
        ("missing.csv", b"x,y\n1,2\n".to_vec(), "line 1, column \"z\": missing column"),
        ("nan.csv", b"x,y,z\n1,2,3\n1,inf,3\n".to_vec(), "line 3, column \"y\""),
        ("empty.obj", b"# nothing\n".to_vec(), "no points"),
    ];
    for (name, bytes, want) in cases {
        let e = read_mesh(&write(name, &bytes)).unwrap_err().to_string();
        assert!(
            e.contains(name) && e.contains(want),
            "{name}: {e:?} lacks {want:?}"
        );
    }
    let e = read_mesh(&write("x.ply", b"ply\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown point-file type"), "{e}");
}

#[test]
fn absurd_counts_do_not_allocate_and_empty_records_are_errors() {
    let e = read_mesh(&write("huge.vtk", b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1000000000000 double\n0 0 0\n")).unwrap_err().to_string();
    assert!(e.contains("huge.vtk") && e.contains("truncated"), "{e}");
    let e = read_mesh(&write("huge2.vtk", b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1 double\n0 0 0\nPOLYGONS 1000000000000 4\n3 0 0 0\n")).unwrap_err().to_string();
    assert!(e.contains("huge2.vtk"), "{e}");
    let geo = gyrofree_io::builtin::array();
    let empty = gyrofree::Readings::new(vec![], vec![], geo.len()).unwrap();
    let pts = Points::from_vecs(&[Vec3::zeros()]);
    let mut pipeline = gyrofree::Pipeline::new(&geo, gyrofree::Options::default()).unwrap();
    let e = pipeline
        .field_peaks(&empty, &pts, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no samples"), "{e}");
}
