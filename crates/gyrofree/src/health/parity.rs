//! The parity of a record: what its readings leave unexplained by a rigid motion with the
//! estimated ω (THEORY §8f).
//!
//! A channel of direction n at X reads `n·(P X + q)` with `P = hat(α) + hat(ω)² + S₀` on a
//! rigid body (S₀ the constant sym-P offset channel biases leave). Given ω̂ and S₀, each sample
//! has six unknowns (α, q) that enter linearly: `m − A_S s = B [α; q]` with `s = hat(ω̂)² + S₀`,
//! A_S the readings' coefficients of sym P and B those of α and q. Whitened by each channel's
//! noise level σ_c (W = diag(1/σ_c²)), the part of `W^½ (m − A_S s)` outside the columns of
//! `W^½ B` is the parity vector `r = Π W^½ (m − A_S s)`, Π the orthogonal projector onto that
//! complement, of rank `K − rank B` for K channels. For white noise of the levels given, `|Σ r|²`
//! over any samples is χ² with that many degrees of freedom: nothing of the motion is left in it
//! but what ω̂ and S₀ got wrong, and a sensor that does not read what the array file says shows
//! there.
//!
//! Everything is sized by the channels and reused from record to record (the 6×6 algebra on
//! the stack), so a reused pipeline allocates nothing here.

use gyrofree_array::Channel;
use gyrofree_so3::{Mat3, Sym3, Vec3};
use nalgebra::{Matrix6, SymmetricEigen, Vector6};

/// Basis vectors evaluated together by [`Parity::sample`].
const GROUP: usize = 4;

/// The parity operator of an array for given channel noise levels.
#[derive(Debug, Clone, Default)]
pub(crate) struct Parity {
    /// Degrees of freedom of the parity per sample (`K − rank B`; 0: nothing to test).
    pub(crate) dim: usize,
    /// Per channel, its weight `1/σ` (0 for a channel left out).
    w: Vec<f64>,
    /// Per channel, the coefficients of α and q, weighted.
    bw: Vec<[f64; 6]>,
    /// Per channel, the coefficients of the six sym-P components (xx, yy, zz, xy, xz, yz).
    a_s: Vec<[f64; 6]>,
    /// `(W^½B)ᵀ(W^½B)` inverted over its rank.
    ninv: Matrix6<f64>,
    /// The largest factor by which a sym-P error (Frobenius norm) moves the parity.
    pub(crate) sym_gain: f64,
    /// Scratch: `Π W^½ A_S`, channel-major.
    cols: Vec<[f64; 6]>,
    /// Scratch: Π (K × K, row-major), then its range's orthonormal basis.
    proj: Vec<f64>,
    /// `Qᵀ W^½` (dim × K, row-major) and `Qᵀ W^½ A_S` (dim rows of six): the parity in an
    /// orthonormal basis Q of Π's range, `dim` values per sample.
    on_readings: Vec<f64>,
    on_sym: Vec<[f64; 6]>,
    /// The same by groups of four basis vectors (the last padded with zeros), channel by
    /// channel and sym-P component by component: four parity values advance together, each
    /// summed in the order of its own row.
    grouped_readings: Vec<[f64; GROUP]>,
    grouped_sym: Vec<[[f64; GROUP]; 6]>,
    /// Scratch of the Gram–Schmidt: the basis (dim × K), a column, the columns taken.
    basis: Vec<f64>,
    scratch: Vec<f64>,
    used: Vec<bool>,
}

/// The coefficients of the six sym-P components (xx, yy, zz, xy, xz, yz) in `n·(S X)`.
pub(crate) fn sym_coefficients(n: &Vec3, x: &Vec3) -> [f64; 6] {
    [
        n.x * x.x,
        n.y * x.y,
        n.z * x.z,
        n.x * x.y + n.y * x.x,
        n.x * x.z + n.z * x.x,
        n.y * x.z + n.z * x.y,
    ]
}

/// The coefficients of α (three) and q (three) in a channel's reading: `(X × n)·α + n·q`.
pub(crate) fn motion_coefficients(n: &Vec3, x: &Vec3) -> [f64; 6] {
    let c = x.cross(n);
    [c.x, c.y, c.z, n.x, n.y, n.z]
}

/// `Σ_c v_c v_cᵀ` over rows of six.
fn gram(rows: impl Iterator<Item = [f64; 6]>) -> Matrix6<f64> {
    let mut g = Matrix6::zeros();
    for r in rows {
        let v = Vector6::from(r);
        g += v * v.transpose();
    }
    g
}

impl Parity {
    /// Sets the parity of `channels` whose noise levels are `sigma` (same order); channels
    /// flagged in `left_out` take no part. Returns `false` when the channels left leave no
    /// parity (no more independent channels than α and q take).
    pub(crate) fn set(&mut self, channels: &[Channel], sigma: &[f64], left_out: &[bool]) -> bool {
        let k = channels.len();
        let out = |c: usize| left_out.get(c).copied().unwrap_or(false);
        self.w.clear();
        self.w.extend((0..k).map(|c| {
            if out(c) {
                0.0
            } else {
                1.0 / sigma[c].max(f64::MIN_POSITIVE)
            }
        }));
        let used = (0..k).filter(|&c| !out(c)).count();
        self.a_s.clear();
        self.bw.clear();
        for (c, ch) in channels.iter().enumerate() {
            self.a_s.push(sym_coefficients(&ch.direction, &ch.position));
            let b = motion_coefficients(&ch.direction, &ch.position);
            self.bw.push(b.map(|x| x * self.w[c]));
        }
        // The rank of B from the geometry alone (each column scaled to unit norm: noise levels
        // that differ by orders of magnitude must not decide it).
        let plain = gram(
            channels
                .iter()
                .enumerate()
                .filter(|&(c, _)| !out(c))
                .map(|(_, ch)| motion_coefficients(&ch.direction, &ch.position)),
        );
        let scale = Vector6::from_fn(|i, _| 1.0 / plain[(i, i)].sqrt().max(f64::MIN_POSITIVE));
        let plain = Matrix6::from_fn(|i, j| plain[(i, j)] * scale[i] * scale[j]);
        let ev = SymmetricEigen::new(plain).eigenvalues;
        let emax = ev.iter().copied().fold(0.0, f64::max);
        let rank = ev.iter().filter(|&&e| e > 1e-18 * emax).count();
        self.dim = used.saturating_sub(rank);
        if self.dim == 0 {
            return false;
        }
        // The weighted normal matrix, inverted over its `rank` largest eigenvalues.
        let n = gram(self.bw.iter().copied());
        let eig = SymmetricEigen::new(n);
        let mut order = [0usize, 1, 2, 3, 4, 5];
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        self.ninv = Matrix6::zeros();
        for &i in order.iter().take(rank) {
            let v = eig.eigenvectors.column(i);
            self.ninv += v * v.transpose() / eig.eigenvalues[i];
        }
        // Π W^½ A_S, and the largest singular value of it with the sym components weighted
        // as the Frobenius norm weighs them.
        self.cols.clear();
        for c in 0..k {
            self.cols.push(self.a_s[c].map(|x| x * self.w[c]));
        }
        for j in 0..6 {
            let mut bt = Vector6::zeros();
            for c in 0..k {
                bt += Vector6::from(self.bw[c]) * self.cols[c][j];
            }
            let coef = self.ninv * bt;
            for c in 0..k {
                self.cols[c][j] -= Vector6::from(self.bw[c]).dot(&coef);
            }
        }
        let g = gram(self.cols.iter().map(|r| {
            let mut r = *r;
            for (m, x) in r.iter_mut().enumerate() {
                *x /= Sym3::FROBENIUS_WEIGHTS[m].sqrt();
            }
            r
        }));
        let top = SymmetricEigen::new(g)
            .eigenvalues
            .iter()
            .copied()
            .fold(0.0, f64::max);
        self.sym_gain = top.max(0.0).sqrt();
        // Π itself, then an orthonormal basis of its range by Gram–Schmidt on its columns
        // (largest remaining first), `dim` of them.
        self.proj.clear();
        self.proj.resize(k * k, 0.0);
        for a in 0..k {
            for b in 0..k {
                let ba = Vector6::from(self.bw[a]);
                let bb = Vector6::from(self.bw[b]);
                let v = -(ba.transpose() * self.ninv * bb)[(0, 0)];
                self.proj[a * k + b] = v + if a == b && !out(a) { 1.0 } else { 0.0 };
            }
        }
        self.range_basis(k);
        self.dim > 0
    }

    /// An orthonormal basis of Π's range (`self.proj`, k × k) by Gram–Schmidt on its columns
    /// (largest remaining first), at most `dim` of them (`dim` set to how many there are), and
    /// each basis vector's coefficients on the readings and on sym P.
    fn range_basis(&mut self, k: usize) {
        let dim = self.dim;
        let mut basis = std::mem::take(&mut self.basis);
        let mut v = std::mem::take(&mut self.scratch);
        let mut used_col = std::mem::take(&mut self.used);
        basis.clear();
        used_col.clear();
        used_col.resize(k, false);
        let mut found = 0;
        // The column of Π `c` less its parts along the basis so far, into `v`.
        let residual = |c: usize, basis: &[f64], found: usize, v: &mut Vec<f64>, proj: &[f64]| {
            v.clear();
            v.extend((0..k).map(|r| proj[r * k + c]));
            for q in basis.chunks_exact(k).take(found) {
                let d: f64 = q.iter().zip(v.iter()).map(|(x, y)| x * y).sum();
                v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
            }
        };
        while found < dim {
            let mut best: Option<(usize, f64)> = None;
            for c in (0..k).filter(|&c| !used_col[c]) {
                residual(c, &basis, found, &mut v, &self.proj);
                let n = v.iter().map(|x| x * x).sum::<f64>();
                if best.is_none_or(|(_, b)| n > b) {
                    best = Some((c, n));
                }
            }
            let Some((c, _)) = best.filter(|&(_, n)| n > 1e-20) else {
                break;
            };
            used_col[c] = true;
            residual(c, &basis, found, &mut v, &self.proj);
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            basis.extend(v.iter().map(|x| x / n));
            found += 1;
        }
        self.dim = found;
        self.on_readings.clear();
        self.on_sym.clear();
        for q in basis.chunks_exact(k).take(found) {
            let mut sym = [0.0; 6];
            for ((qc, wc), ac) in q.iter().zip(&self.w).zip(&self.a_s) {
                let coef = qc * wc;
                self.on_readings.push(coef);
                for (x, a) in sym.iter_mut().zip(ac) {
                    *x += coef * a;
                }
            }
            self.on_sym.push(sym);
        }
        self.basis = basis;
        self.scratch = v;
        self.used = used_col;
        self.group(k);
    }

    /// [`Parity::grouped_readings`] and [`Parity::grouped_sym`] from the rows.
    fn group(&mut self, k: usize) {
        let dim = self.dim;
        self.grouped_readings.clear();
        self.grouped_sym.clear();
        for g in 0..dim.div_ceil(GROUP) {
            let rows = g * GROUP..((g + 1) * GROUP).min(dim);
            for c in 0..k {
                let mut col = [0.0; GROUP];
                for (x, j) in col.iter_mut().zip(rows.clone()) {
                    *x = self.on_readings[j * k + c];
                }
                self.grouped_readings.push(col);
            }
            let mut sym = [[0.0; GROUP]; 6];
            for (i, comp) in sym.iter_mut().enumerate() {
                for (x, j) in comp.iter_mut().zip(rows.clone()) {
                    *x = self.on_sym[j][i];
                }
            }
            self.grouped_sym.push(sym);
        }
    }

    /// How an error of ω moves the parity: `out[3a + i]` (`dim` values each) is the parity's
    /// change per unit of `Ω_a δ_i` (Ω a sum of ω over samples, δ a common error of ω), so a
    /// window whose ω sum is Ω gains `−Σ_{a,i} Ω_a δ_i out[3a + i]` from an error δ
    /// (`hat(ω)²` is quadratic: its change `ωδᵀ + δωᵀ − 2(ω·δ)I` is bilinear in ω and δ).
    pub(crate) fn omega_sensitivity(&self, out: &mut Vec<f64>) {
        out.clear();
        for a in 0..3 {
            for i in 0..3 {
                let (mut w, mut d) = (Vec3::zeros(), Vec3::zeros());
                w[a] = 1.0;
                d[i] = 1.0;
                let j =
                    (w * d.transpose() + d * w.transpose()) - Mat3::identity() * (2.0 * w.dot(&d));
                let c = Sym3::from_mat(&j).components();
                out.extend(
                    self.on_sym
                        .iter()
                        .map(|row| row.iter().zip(&c).map(|(x, y)| x * y).sum::<f64>()),
                );
            }
        }
    }

    /// Values of one sample's parity vector (its degrees of freedom).
    pub(crate) fn width(&self) -> usize {
        self.dim
    }

    /// Channels (the length of one sample's parity vector).
    pub(crate) fn channels(&self) -> usize {
        self.w.len()
    }

    /// One sample's parity vector into `out` ([`Parity::width`] values, in an orthonormal basis
    /// of the complement): readings `m` (every channel), the sym P the motion gives there `s`.
    ///
    /// Each value is `Σ_c q_c m_c − Σ_i a_i s_i`, its sums in the order of the channels and of
    /// the components from −0 (as `Iterator::sum` adds), four values at a time.
    #[inline]
    pub(crate) fn sample(&self, m: &[f64], s: &Sym3, out: &mut [f64]) {
        let s = s.components();
        let k = self.w.len();
        let m = &m[..k];
        for ((o, cols), sym) in out
            .chunks_mut(GROUP)
            .zip(self.grouped_readings.chunks_exact(k))
            .zip(&self.grouped_sym)
        {
            let mut v = [-0.0; GROUP];
            for (col, &x) in cols.iter().zip(m) {
                for (a, q) in v.iter_mut().zip(col) {
                    *a += q * x;
                }
            }
            let mut t = [0.0; GROUP];
            for (l, t) in t.iter_mut().enumerate() {
                *t = sym[0][l] * s[0];
            }
            for (comp, &x) in sym.iter().zip(&s).skip(1) {
                for (a, q) in t.iter_mut().zip(comp) {
                    *a += q * x;
                }
            }
            for ((o, v), t) in o.iter_mut().zip(v).zip(t) {
                *o = v - t;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyrofree_array::ArrayGeometry;
    use gyrofree_so3::{Mat3, hat, hat_squared};

    fn tetra() -> ArrayGeometry {
        let pos = [
            Vec3::new(0.02, 0.0, 0.0),
            Vec3::new(-0.01, 0.02, 0.0),
            Vec3::new(-0.01, -0.02, 0.004),
            Vec3::new(0.0, 0.0, 0.03),
        ];
        let r = |a: f64| {
            *gyrofree_so3::Rotation::exp(&(Vec3::new(1.0, 2.0, -1.0).normalize() * a)).matrix()
        };
        let axes = [r(0.3), r(1.1), r(-0.7), Mat3::identity()];
        ArrayGeometry::triads("t", &pos, &axes, Vec3::zeros())
    }

    fn norm(v: &[f64]) -> f64 {
        v.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    #[test]
    fn a_rigid_sample_has_no_parity_and_a_channel_error_has() {
        let geo = tetra();
        let sigma = vec![0.5; 12];
        let mut p = Parity::default();
        assert!(p.set(geo.channels(), &sigma, &[false; 12]));
        assert_eq!(p.dim, 6);
        let w = Vec3::new(3.0, -20.0, 7.0);
        let a = Vec3::new(500.0, 100.0, -900.0);
        let pm = hat(&a) + hat_squared(&w);
        let m = geo.ideal_readings(&pm, &Vec3::new(1.0, 2.0, 9.0));
        let mut out = vec![0.0; p.width()];
        p.sample(&m, &Sym3::hat_squared(&w), &mut out);
        assert!(norm(&out) < 1e-9, "{out:?}");
        // One channel off by 1 m/s² = 2σ: the parity's norm is at most 2.
        let mut m2 = m.clone();
        m2[4] += 1.0;
        p.sample(&m2, &Sym3::hat_squared(&w), &mut out);
        let n = norm(&out);
        assert!(n > 0.1 && n <= 2.0 + 1e-9, "{n}");
        // Leaving one triad out leaves three parity components.
        let mut out3 = vec![false; 12];
        out3[3..6].iter_mut().for_each(|x| *x = true);
        assert!(p.set(geo.channels(), &sigma, &out3));
        assert_eq!(p.dim, 3);
    }

    /// Six triads (twelve parity values: three groups of four) and the four-triad array (six:
    /// one group padded): the grouped evaluation gives the bits of each row's own sums.
    #[test]
    fn the_grouped_parity_is_each_rows_own_sum() {
        let pos: Vec<Vec3> = (0..6)
            .map(|i| {
                let a = i as f64;
                Vec3::new(0.03 * a.cos(), 0.04 * (1.3 * a).sin(), 0.01 * a - 0.02)
            })
            .collect();
        for geo in [
            tetra(),
            ArrayGeometry::triads("six", &pos, &[Mat3::identity(); 6], Vec3::zeros()),
        ] {
            let k = geo.channels().len();
            let sigma: Vec<f64> = (0..k).map(|c| 0.3 + 0.05 * c as f64).collect();
            let mut p = Parity::default();
            assert!(p.set(geo.channels(), &sigma, &vec![false; k]));
            let m: Vec<f64> = (0..k).map(|c| (1.7 * c as f64).sin() * 40.0).collect();
            let s = Sym3::hat_squared(&Vec3::new(3.0, -20.0, 7.0));
            let mut out = vec![0.0; p.width()];
            p.sample(&m, &s, &mut out);
            let sc = s.components();
            for (j, o) in out.iter().enumerate() {
                let row = &p.on_readings[j * k..(j + 1) * k];
                let v: f64 = row.iter().zip(&m).map(|(a, b)| a * b).sum();
                let sym = p.on_sym[j];
                let t = sym[0] * sc[0]
                    + sym[1] * sc[1]
                    + sym[2] * sc[2]
                    + sym[3] * sc[3]
                    + sym[4] * sc[4]
                    + sym[5] * sc[5];
                assert_eq!(o.to_bits(), (v - t).to_bits(), "{k} channels, row {j}");
            }
        }
    }

    #[test]
    fn the_nine_accelerometer_package_has_three_parity_components_and_no_parity_when_rigid() {
        let d = 0.05;
        let mut channels = Vec::new();
        let mut push = |x: Vec3, n: Vec3| {
            channels.push(Channel {
                sensor: "s".into(),
                column: format!("c{}", channels.len()),
                position: x,
                direction: n,
                gain: 1.0,
                offset: 0.0,
                range: None,
            });
        };
        for n in [Vec3::x(), Vec3::y(), Vec3::z()] {
            push(Vec3::zeros(), n);
        }
        push(Vec3::x() * d, Vec3::y());
        push(Vec3::x() * d, Vec3::z());
        push(Vec3::y() * d, Vec3::x());
        push(Vec3::y() * d, Vec3::z());
        push(Vec3::z() * d, Vec3::x());
        push(Vec3::z() * d, Vec3::y());
        let geo = ArrayGeometry::from_channels("3222", channels, Vec3::zeros()).unwrap();
        // Levels that differ a thousandfold (the noise model's floor) leave the rank alone.
        let mut sigma = vec![1e-3; 9];
        sigma[4] = 3.0;
        let mut p = Parity::default();
        assert!(p.set(geo.channels(), &sigma, &[false; 9]));
        assert_eq!(p.dim, 3);
        let w = Vec3::new(0.5, -25.9, -23.7);
        let a = Vec3::new(50.0, 100.0, -90.0);
        let pm = hat(&a) + hat_squared(&w);
        let m = geo.ideal_readings(&pm, &Vec3::new(1.0, 2.0, 9.0));
        let mut out = vec![0.0; p.width()];
        p.sample(&m, &Sym3::hat_squared(&w), &mut out);
        assert!(norm(&out) < 1e-8, "{out:?}");
    }
}
