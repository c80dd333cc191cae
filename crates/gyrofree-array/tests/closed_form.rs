//! Reconstruction against closed-form motions (THEORY §8, last bullet), never the simulator:
//! readings from eq. (1)–(3) for random non-coplanar geometries and random sensor orientations give
//! P and q back to ≤ 1e-12 relative; gravity changes q only; the four-triad reciprocal-vector
//! method equals the general SVD path to 1e-12; a six-triad array recovers the same P as each of
//! its four-triad subsets; the research note's printed formula (Psol) misses P by O(1).

use gyrofree_array::{ArrayGeometry, Reconstructor, four_triad_field};
use gyrofree_so3::{Mat3, Vec3};
use gyrofree_truth::{ClosedFormMotion, MotionState, SplitMix64};

const G: [f64; 3] = [0.0, 0.0, -9.80665];

/// A random non-degenerate n-triad array of baseline ~`size` around a random offset.
fn random_array(rng: &mut SplitMix64, n: usize, size: f64) -> (Vec<Vec3>, Vec<Mat3>) {
    loop {
        let offset = rng.vec3(0.1);
        let pos: Vec<Vec3> = (0..n).map(|_| offset + rng.vec3(size)).collect();
        let d = [1, 2, 3].map(|i| pos[i] - pos[0]);
        let vol = d[0].dot(&d[1].cross(&d[2])).abs();
        if vol > 0.05 * size.powi(3) {
            let axes = (0..n).map(|_| rng.rotation()).collect();
            return (pos, axes);
        }
    }
}

/// The exact readings of every channel of `geo` in the state `st` under gravity `g`.
fn exact_readings(geo: &ArrayGeometry, st: &MotionState, g: &Vec3) -> Vec<f64> {
    geo.channels()
        .iter()
        .map(|c| c.direction.dot(&st.specific_force(&c.position, g)))
        .collect()
}

fn rel(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn random_geometries_recover_p_and_q() {
    let mut rng = SplitMix64::new(2024);
    let mut worst_p = 0.0f64;
    let mut worst_q = 0.0f64;
    for case in 0..300 {
        let n = 4 + case % 4;
        let (pos, axes) = random_array(&mut rng, n, 0.03);
        let geo = ArrayGeometry::triads("random", &pos, &axes, Vec3::zeros());
        let rec = Reconstructor::new(&geo).unwrap();
        let motion = ClosedFormMotion::random(&mut rng, 30.0, 200.0, 500.0, false);
        let st = motion.state(rng.uniform(0.0, 0.06));
        let g = Vec3::from(G);
        let readings = exact_readings(&geo, &st, &g);
        let f = rec.reconstruct(&readings).unwrap();
        let q_f = st.q_acc - st.q.transpose() * g;
        worst_p = worst_p.max(rel(&f.p, &st.p));
        worst_q = worst_q.max((f.q - q_f).norm() / q_f.norm());
    }
    assert!(worst_p <= 1e-12, "worst relative P error {worst_p:e}");
    assert!(worst_q <= 1e-12, "worst relative q error {worst_q:e}");
}

#[test]
fn gravity_does_not_change_p() {
    let mut rng = SplitMix64::new(5);
    let (pos, axes) = random_array(&mut rng, 4, 0.03);
    let geo = ArrayGeometry::triads("g", &pos, &axes, Vec3::zeros());
    let rec = Reconstructor::new(&geo).unwrap();
    let st = ClosedFormMotion::random(&mut rng, 20.0, 100.0, 300.0, false).state(0.02);
    let read = |g: Vec3| exact_readings(&geo, &st, &g);
    let with = rec.reconstruct(&read(Vec3::from(G))).unwrap();
    let without = rec.reconstruct(&read(Vec3::zeros())).unwrap();
    assert!(
        rel(&with.p, &without.p) <= 1e-12,
        "{:e}",
        rel(&with.p, &without.p)
    );
    let dq = with.q - without.q;
    let expect = -(st.q.transpose() * Vec3::from(G));
    assert!(
        (dq - expect).norm() <= 1e-12 * 9.81,
        "q shift {dq:?} vs {expect:?}"
    );
}

/// The research note's Eq. (Psol): P = (Δa*ⁱ·ΔXʲ) ΔYⁱ⊗ΔYʲ — wrong (THEORY §3 erratum).
fn note_psol(dx: &[Vec3; 3], da: &[Vec3; 3]) -> Mat3 {
    let v = dx[0].dot(&dx[1].cross(&dx[2]));
    let dy = [
        dx[1].cross(&dx[2]) / v,
        dx[2].cross(&dx[0]) / v,
        dx[0].cross(&dx[1]) / v,
    ];
    let mut p = Mat3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            p += dy[i] * dy[j].transpose() * da[i].dot(&dx[j]);
        }
    }
    p
}

#[test]
fn four_triad_method_matches_svd_and_the_note_formula_does_not() {
    let mut rng = SplitMix64::new(99);
    let mut worst_agree = 0.0f64;
    let mut best_note = f64::INFINITY;
    for _ in 0..200 {
        let (pos, axes) = random_array(&mut rng, 4, 0.03);
        let geo = ArrayGeometry::triads("tetra", &pos, &axes, Vec3::zeros());
        let rec = Reconstructor::new(&geo).unwrap();
        let st = ClosedFormMotion::random(&mut rng, 30.0, 200.0, 500.0, false).state(0.01);
        let g = Vec3::from(G);
        let readings = exact_readings(&geo, &st, &g);
        let svd = rec.reconstruct(&readings).unwrap();
        // a* = N m for an orthonormal triad.
        let a: [Vec3; 4] = std::array::from_fn(|i| {
            axes[i] * Vec3::new(readings[3 * i], readings[3 * i + 1], readings[3 * i + 2])
        });
        let p4: [Vec3; 4] = std::array::from_fn(|i| pos[i]);
        let tri = four_triad_field(&p4, &a, 1e-9).unwrap();
        worst_agree = worst_agree
            .max(rel(&tri.p, &svd.p))
            .max((tri.q - svd.q).norm() / svd.q.norm());
        let dx = [1, 2, 3].map(|i| pos[i] - pos[0]);
        let da = [1, 2, 3].map(|i| a[i] - a[0]);
        best_note = best_note.min(rel(&note_psol(&dx, &da), &st.p));
    }
    assert!(worst_agree <= 1e-12, "four-triad vs SVD: {worst_agree:e}");
    assert!(
        best_note > 0.05,
        "the note's formula came within {best_note:e} of P"
    );
}

#[test]
fn six_triads_agree_with_every_four_triad_subset() {
    let mut rng = SplitMix64::new(3);
    let (pos, axes) = random_array(&mut rng, 6, 0.04);
    let st = ClosedFormMotion::random(&mut rng, 25.0, 150.0, 400.0, false).state(0.03);
    let g = Vec3::from(G);
    let full = ArrayGeometry::triads("six", &pos, &axes, Vec3::zeros());
    let readings = |geo: &ArrayGeometry| exact_readings(geo, &st, &g);
    let p6 = Reconstructor::new(&full)
        .unwrap()
        .reconstruct(&readings(&full))
        .unwrap()
        .p;
    let mut subsets = 0;
    for a in 0..6 {
        for b in a + 1..6 {
            for c in b + 1..6 {
                for d in c + 1..6 {
                    let idx = [a, b, c, d];
                    let sp: Vec<Vec3> = idx.iter().map(|&i| pos[i]).collect();
                    let sa: Vec<Mat3> = idx.iter().map(|&i| axes[i]).collect();
                    let geo = ArrayGeometry::triads("sub", &sp, &sa, Vec3::zeros());
                    let Ok(rec) = Reconstructor::new(&geo) else {
                        continue;
                    };
                    let p4 = rec.reconstruct(&readings(&geo)).unwrap().p;
                    let e = rel(&p4, &p6);
                    assert!(
                        e <= 1e-11 * rec.condition().max(1.0) / 10.0 + 1e-12,
                        "subset {idx:?}: {e:e}"
                    );
                    subsets += 1;
                }
            }
        }
    }
    assert!(subsets >= 10, "only {subsets} well-posed subsets");
}

/// The projected kernel gives sym P, α and the specific force at a body point straight from the
/// readings: against the closed-form truth to 1e-12 of ‖P‖ (sym P, α) and of |f*(x)|, over random
/// geometries and points.
#[test]
fn projected_samples_match_the_closed_form() {
    use gyrofree_so3::{Sym3, sym, vee};
    let mut rng = SplitMix64::new(77);
    let (mut worst_s, mut worst_a, mut worst_f) = (0.0f64, 0.0f64, 0.0f64);
    for case in 0..200 {
        let n = 4 + case % 3;
        let (pos, axes) = random_array(&mut rng, n, 0.03);
        let geo = ArrayGeometry::triads("random", &pos, &axes, Vec3::zeros());
        let x = rng.vec3(0.08);
        let proj = Reconstructor::new(&geo).unwrap().projector(&x);
        let motion = ClosedFormMotion::random(&mut rng, 30.0, 200.0, 500.0, false);
        let g = Vec3::from(G);
        let states: Vec<_> = (0..5)
            .map(|_| motion.state(rng.uniform(0.0, 0.06)))
            .collect();
        let readings: Vec<f64> = states
            .iter()
            .flat_map(|st| exact_readings(&geo, st, &g))
            .collect();
        let mut k = 0;
        proj.project_each(&readings, |s, a, f| {
            let st = &states[k];
            k += 1;
            let want_s = Sym3::from_mat(&sym(&st.p));
            worst_s = worst_s.max((s - want_s).norm() / st.p.norm());
            worst_a = worst_a.max((a - vee(&st.p)).norm() / st.p.norm());
            let want_f = st.specific_force(&x, &g);
            worst_f = worst_f.max((f - want_f).norm() / want_f.norm());
        })
        .unwrap();
        assert_eq!(k, states.len());
    }
    eprintln!("projected: sym P {worst_s:e}, α {worst_a:e}, f*(x) {worst_f:e}");
    assert!(worst_s <= 1e-12 && worst_a <= 1e-12 && worst_f <= 1e-12);
    let geo = ArrayGeometry::triads(
        "random",
        &random_array(&mut rng, 4, 0.03).0,
        &[Mat3::identity(); 4],
        Vec3::zeros(),
    );
    let proj = Reconstructor::new(&geo).unwrap().projector(&Vec3::zeros());
    assert!(proj.project_each(&[0.0; 13], |_, _, _| {}).is_err());
}
