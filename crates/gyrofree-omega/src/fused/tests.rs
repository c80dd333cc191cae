//! Unit tests of the fused estimator's internals.

use super::fit::hth;
use super::*;
use gyrofree_so3::hat_squared;

fn vec_random(k: u32) -> Vec3 {
    let s = f64::from(k);
    Vec3::new(
        (1.3 * s).sin() * 40.0,
        (0.7 * s).cos() * 25.0,
        (2.1 * s + 0.3).sin() * 30.0,
    )
}

/// The cell moments give Σf, Σffᵀ and Σ|f|²f of `f = ω₀ + I − b(t − t₀)` as direct sums do,
/// far into a long record (t ≈ 40 s, |b t| ≈ |ω|).
#[test]
fn cell_moments_give_the_fitted_omega_sums() {
    let (w0, b, t0) = (Vec3::new(3.0, -40.0, 12.0), Vec3::new(0.4, -0.3, 0.8), 0.0);
    let fitted = Fitted {
        t0,
        w0,
        b,
        s0: Sym3::default(),
        floor: 1.0,
    };
    let samples: Vec<(f64, Vec3)> = (0..63)
        .map(|k| {
            (
                40.0 + f64::from(k) * 5e-5,
                vec_random(k) + Vec3::new(5.0, 2.0, -7.0),
            )
        })
        .collect();
    let mut mo = CellMoments {
        i_ref: samples[0].1,
        t_ref: samples[0].0,
        ..CellMoments::default()
    };
    let (mut f, mut ff, mut f3) = (Vec3::zeros(), Sym3::default(), Vec3::zeros());
    for (t, i) in &samples {
        mo.add(&Sym3::default(), i, *t);
        let w = fitted.omega(i, *t);
        f += w;
        ff += Sym3::outer(&w);
        f3 += w * w.norm_squared();
    }
    let f_ref = fitted.omega(&mo.i_ref, mo.t_ref);
    let (mf, mff, mf3) = mo.omega_sums(63.0, &f_ref, &b);
    assert!((mf - f).norm() <= 1e-13 * f.norm(), "{mf:?} vs {f:?}");
    assert!((mff - ff).norm() <= 1e-13 * ff.norm(), "{mff:?} vs {ff:?}");
    assert!((mf3 - f3).norm() <= 1e-13 * f3.norm(), "{mf3:?} vs {f3:?}");
}

/// The second pass re-integrates α bit for bit as the batch rules do, uniform and not.
#[test]
fn reintegration_equals_the_cumulative_rules() {
    let t: Vec<f64> = (0..50).map(|i| f64::from(i) * 1e-3).collect();
    let a: Vec<Vec3> = (0..50).map(vec_random).collect();
    let mut tn = t.clone();
    tn[20] += 3e-4;
    for (t, what) in [(t, "uniform"), (tn, "non-uniform")] {
        let mut r = CumulativeSteps::new(crate::integrate::uniform_step(&t)).restart();
        let want = crate::integrate::cumulative(&t, &a).unwrap();
        for (k, w) in want.iter().enumerate() {
            let got = r.step(k, t.len(), |j| a[j], |j| t[j] - t[j - 1]);
            assert_eq!(got, *w, "{what}, sample {k}");
        }
    }
}

/// The closed forms `HᵀH = 2|ω|² I + 6ωωᵀ` and `Hᵀρ = 2(ρ − tr ρ I)ω` against the explicit
/// Frobenius-weighted 6×3 Jacobian.
#[test]
fn closed_form_normal_matrices_match_the_jacobian() {
    for k in 0..20 {
        let w = vec_random(k);
        let rho = Sym3::from_mat(&(hat_squared(&vec_random(k + 100)) * 0.01));
        let d = d_hat_squared(&w);
        let rc = rho.components();
        let (mut hh, mut hr) = (Mat3::zeros(), Vec3::zeros());
        for c in 0..6 {
            hh += d[c] * d[c].transpose() * W2[c];
            hr += d[c] * (W2[c] * rc[c]);
        }
        let want_hh = hth(w.norm_squared(), &Sym3::outer(&w));
        let want_hr = (rho.mul_vec(&w) - w * rho.trace()) * 2.0;
        assert!((hh - want_hh).norm() <= 1e-12 * hh.norm());
        assert!((hr - want_hr).norm() <= 1e-12 * hr.norm());
    }
}

/// A cell's statistics at a correction δ give the same Gauss–Newton sums as the samples one
/// by one.
#[test]
fn cell_statistics_are_exact_at_any_correction() {
    let s0 = Sym3::from_mat(&Mat3::new(0.3, 0.1, -0.2, 0.1, -0.4, 0.05, -0.2, 0.05, 0.2));
    let f: Vec<Vec3> = (0..16).map(vec_random).collect();
    let s: Vec<Sym3> = (0..16)
        .map(|k| Sym3::hat_squared(&(vec_random(k) * 1.01)) + s0)
        .collect();
    let mut cell = Cell {
        n: 16,
        ..Cell::default()
    };
    for (f, s) in f.iter().zip(&s) {
        let z = *s - s0;
        let zz = z - Sym3::scalar(z.trace());
        cell.f += f;
        cell.ff += Sym3::outer(f);
        cell.f3 += f * f.norm_squared();
        cell.z += zz;
        cell.zf += zz.mul_vec(f);
    }
    for d in [
        Vec3::zeros(),
        Vec3::new(0.5, -1.0, 2.0),
        Vec3::new(-30.0, 4.0, 1.0),
    ] {
        let (mut hh, mut hr) = (Mat3::zeros(), Vec3::zeros());
        for (f, s) in f.iter().zip(&s) {
            let w = f + d;
            let rho = *s - s0 - Sym3::hat_squared(&w);
            hh += hth(w.norm_squared(), &Sym3::outer(&w));
            hr += (rho.mul_vec(&w) - w * rho.trace()) * 2.0;
        }
        let (ch, cr) = cell.normal(&d);
        assert!((ch - hh).norm() <= 1e-12 * hh.norm(), "{d:?}");
        assert!(
            (cr - hr).norm() <= 1e-10 * hr.norm().max(1.0),
            "{d:?}: {cr:?} vs {hr:?}"
        );
    }
}
