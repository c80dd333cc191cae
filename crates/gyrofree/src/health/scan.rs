//! The record-wide consistency test (THEORY §8f): the parity series summed over windows of
//! every dyadic length, each window's sum against its own noise, with thresholds set for the
//! whole record.
//!
//! A fault that stays (a turned or displaced sensor, a wrong gain) leaves a small parity on
//! every sample, visible only summed over many; a short one (a clipped peak, a loose sensor's
//! knock) leaves a large one on a few samples. So windows of 1, 2, 4, … samples (starting every
//! half window) are tested: the window's parity sum S over its noise, `(|S| − τ)² / v(W)`
//! (τ the model tolerance summed over the window, v the variance of a sum of W consecutive
//! samples of the noise, each sample's raised by its end factor), is χ² with `dim` degrees of freedom where the record is rigid. The
//! record's mean parity is removed first: a constant part is what channel biases leave, which
//! the estimate already absorbs and which no fault that changes the motion's estimate is.
//!
//! The false-alarm chance per record is shared by Bonferroni's rule: equally between the
//! window lengths, and within a length between its windows — so a long record, with more
//! windows, gets higher thresholds, and its chance of a false alarm stays what is stated.

use gyrofree_so3::{Sym3, Vec3};
use gyrofree_stats::chi2_quantile;

/// A window's noise variance is at least this share of its samples' own (a filter's negative
/// lobes cannot cancel them all).
pub(crate) const MIN_WINDOW_SHARE: f64 = 0.05;

/// The result of the test on one record.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Scan {
    /// The largest window's `√(statistic / threshold)`: above 1 the record is not rigid.
    pub(crate) figure: f64,
    /// The examined samples `[first, last)` of the window with the largest figure.
    pub(crate) worst: (usize, usize),
}

/// How the noise of consecutive examined samples is correlated: `r[l]` the covariance at lag
/// `l` of each parity component (for white noise of the levels the parity was whitened with,
/// `[1.0]`; for noise a low-pass filter correlated, the filter's autocorrelation, at most 1 at
/// lag 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Correlation {
    pub(crate) r: Vec<f64>,
}

impl Correlation {
    /// Makes it white noise's.
    pub(crate) fn set_white(&mut self) {
        self.r.clear();
        self.r.push(1.0);
    }

    /// The variance of a sum of `w` consecutive samples: `Σ_{|l|<w} (w − |l|) r(l)`, never
    /// below [`MIN_WINDOW_SHARE`] of `w r(0)` (each sample's own variance at least partly counts).
    pub(crate) fn window_variance(&self, w: usize) -> f64 {
        let r0 = self.r.first().copied().unwrap_or(1.0);
        let mut v = w as f64 * r0;
        for (l, &rl) in self.r.iter().enumerate().skip(1).take(w.saturating_sub(1)) {
            v += 2.0 * (w - l) as f64 * rl;
        }
        v.max(w as f64 * r0 * MIN_WINDOW_SHARE)
            .max(f64::MIN_POSITIVE)
    }
}

/// The error of the ω the parity was formed with: per examined sample ω and its posterior
/// information (the inverse of its covariance), and the parity's sensitivity to an error of ω
/// ([`super::parity::Parity::omega_sensitivity`]). A window's parity sum then holds, besides
/// the noise, `−G δ` (G the window's sensitivity to a common error δ, from its centred ω sum) —
/// δ taken as common to the window's samples (the smoother's error varies slowly: its cells are
/// many samples long, and neighbouring cells share their evidence) with the window's mean
/// information Λ — and is judged against `v I + G Λ⁻¹ Gᵀ`.
pub(crate) struct OmegaError<'a> {
    pub(crate) omega: &'a [Vec3],
    pub(crate) info: &'a [Sym3],
    pub(crate) sensitivity: &'a [f64],
}

/// The scan's buffers, reused from record to record.
#[derive(Debug, Clone, Default)]
pub(crate) struct ScanWork {
    sum: Vec<f64>,
    count: Vec<usize>,
    tsum: Vec<f64>,
    fsum: Vec<f64>,
    /// Prefix sums of the tested samples' ω and of their ω information.
    osum: Vec<Vec3>,
    isum: Vec<Sym3>,
    /// The sensitivity by parity component: its nine values `T[k]` each.
    rows: Vec<[f64; 9]>,
    mean: Vec<f64>,
    /// The plain pass's squared figures, window by window in the order of the scan (NaN for a
    /// window with no tested sample), when only the record's figure is wanted.
    plain: Vec<f64>,
    /// Per window length (1, 2, 4, …), its threshold, for `key`.
    thresholds: Vec<f64>,
    /// (degrees of freedom, examined samples, false-alarm chance's bits) of `thresholds`.
    key: (usize, usize, u64),
}

impl ScanWork {
    /// The record's mean parity over the `used` tested samples, then the prefix sums of the
    /// centred parity, of the tested samples' count, of the tolerance and of the variance
    /// factors.
    fn prefix_sums(
        &mut self,
        p: &[f64],
        width: usize,
        (include, used): (&[bool], usize),
        tol: &[f64],
        factor: &[f64],
    ) {
        let m = p.len() / width;
        let Self {
            sum,
            count,
            tsum,
            fsum,
            mean,
            ..
        } = self;
        // The record's mean parity over the tested samples.
        mean.clear();
        mean.resize(width, 0.0);
        for (j, row) in p.chunks_exact(width).enumerate() {
            if include[j] {
                for (a, v) in mean.iter_mut().zip(row) {
                    *a += v;
                }
            }
        }
        mean.iter_mut().for_each(|a| *a /= used as f64);
        // Prefix sums of the centred parity, of the tested samples' count, of the tolerance and of
        // the variance factors.
        sum.clear();
        sum.resize((m + 1) * width, 0.0);
        count.clear();
        count.resize(m + 1, 0);
        tsum.clear();
        tsum.resize(m + 1, 0.0);
        fsum.clear();
        fsum.resize(m + 1, 0.0);
        for (j, row) in p.chunks_exact(width).enumerate() {
            let (head, tail) = sum.split_at_mut((j + 1) * width);
            let prev = &head[j * width..];
            let next = &mut tail[..width];
            let on = include[j];
            if on {
                for ((x, &y), (&v, &a)) in next
                    .iter_mut()
                    .zip(prev.iter())
                    .zip(row.iter().zip(mean.iter()))
                {
                    *x = y + (v - a);
                }
            } else {
                for (x, &y) in next.iter_mut().zip(prev.iter()) {
                    *x = y + 0.0;
                }
            }
            count[j + 1] = count[j] + usize::from(on);
            tsum[j + 1] = tsum[j] + if on { tol[j] } else { 0.0 };
            fsum[j + 1] = fsum[j] + if on { factor[j] } else { 0.0 };
        }
    }

    /// Prefix sums of the tested samples' ω and of their ω information, and the sensitivity by
    /// parity component (all empty without `uncertain`).
    fn omega_sums(
        &mut self,
        uncertain: Option<&OmegaError<'_>>,
        include: &[bool],
        (m, width): (usize, usize),
    ) {
        self.osum.clear();
        self.isum.clear();
        self.rows.clear();
        if let Some(u) = uncertain {
            self.rows
                .extend((0..width).map(|c| std::array::from_fn(|k| u.sensitivity[k * width + c])));
            self.osum.push(Vec3::zeros());
            self.isum.push(Sym3::default());
            for (j, &on) in include.iter().enumerate().take(m) {
                let (o, c) = (self.osum[j], self.isum[j]);
                if on {
                    self.osum.push(o + u.omega[j]);
                    self.isum.push(c + u.info[j]);
                } else {
                    self.osum.push(o);
                    self.isum.push(c);
                }
            }
        }
    }

    /// Per window length (1, 2, 4, … up to `m` samples), its threshold: the χ² quantile of
    /// `dof` at the false-alarm chance `alpha` shared by the lengths and the windows of each.
    fn set_thresholds(&mut self, dof: usize, m: usize, alpha: f64) {
        let scales = (usize::BITS - m.leading_zeros()) as usize;
        if self.key != (dof, m, alpha.to_bits()) {
            self.thresholds.clear();
            let per_scale = alpha / scales as f64;
            for i in 0..scales {
                let mut n = 0usize;
                for_each_start(m, 1 << i, |_| n += 1);
                self.thresholds
                    .push(chi2_quantile(dof, per_scale / n.max(1) as f64));
            }
            self.key = (dof, m, alpha.to_bits());
        }
    }
}

/// `f(a)` for each window start `a` of length `w` (≤ `m`) over `m` samples, in order: every half
/// window, and one ending at the last sample when the grid does not. A counted loop: an
/// iterator's chain costs more than a short window's test.
#[inline(always)]
fn for_each_start(m: usize, w: usize, mut f: impl FnMut(usize)) {
    let step = (w / 2).max(1);
    let last = m - w;
    let mut a = 0;
    loop {
        f(a);
        if a == last {
            break;
        }
        a = (a + step).min(last);
    }
}

/// The test on a parity series `p` (`width` values per examined sample, sample-major, `dof`
/// degrees of freedom per sample), with samples flagged out in `include` (false: not tested, a
/// clipped sample), a per-sample model tolerance `tol` (parity units), a per-sample factor on
/// the noise variance `factor` (≥ 1: a filter's padding leaves more noise at the ends), the
/// noise's correlation, and the record's false-alarm chance `alpha`. With `per_sample`, each
/// sample's figure (the largest of the windows that hold it) is written there.
#[allow(clippy::too_many_arguments)]
pub(crate) fn scan(
    p: &[f64],
    width: usize,
    dof: usize,
    include: &[bool],
    tol: &[f64],
    factor: &[f64],
    corr: &Correlation,
    uncertain: Option<&OmegaError<'_>>,
    alpha: f64,
    mut per_sample: Option<&mut Vec<f64>>,
    work: &mut ScanWork,
) -> Scan {
    let m = p.len().checked_div(width).unwrap_or(0);
    let mut out = Scan::default();
    if let Some(q) = per_sample.as_deref_mut() {
        q.clear();
        q.resize(m, 0.0);
    }
    let used = include.iter().take(m).filter(|&&x| x).count();
    if m == 0 || dof == 0 || used < 2 {
        return out;
    }
    work.prefix_sums(p, width, (include, used), tol, factor);
    work.omega_sums(uncertain, include, (m, width));
    work.set_thresholds(dof, m, alpha);
    let ScanWork {
        sum,
        count,
        tsum,
        fsum,
        osum,
        isum,
        rows,
        thresholds,
        plain,
        ..
    } = work;
    let omega_mean = osum.last().map_or(Vec3::zeros(), |s| s / used as f64);
    let gram = uncertain.map_or([[0.0; 6]; 6], |u| sensitivity_gram(u.sensitivity, width));
    let rows = rows.as_slice();
    // Squared figures (a square root only for the record's largest). A window's figure with
    // the error of ω accounted for is at most its plain one: where no figure of every window is
    // wanted, the plain pass finds the largest, and only windows whose plain figure passes the
    // largest corrected one so far are corrected (the record's figure exactly, at a few
    // corrections). Otherwise every window is corrected.
    let tolerant = tsum[m] > 0.0;
    let mut v_fulls = [0.0; usize::BITS as usize];
    for (i, v) in v_fulls.iter_mut().enumerate().take(thresholds.len()) {
        *v = corr.window_variance(1 << i);
    }
    let sums = Windows {
        sum,
        count,
        tsum,
        fsum,
        width,
        tolerant,
        v_fulls: &v_fulls[..thresholds.len()],
        thresholds,
    };
    let window = |i: usize, a: usize, correct: bool| -> Option<f64> {
        let w = 1usize << i;
        let b = a + w;
        if count[b] == count[a] {
            return None;
        }
        let v_full = v_fulls[i];
        let mut s2 = sums.s2(a, b);
        if uncertain.is_some() && correct {
            let n = (count[b] - count[a]) as f64;
            let omega = osum[b] - osum[a] - omega_mean * n;
            let info = (isum[b] - isum[a]) * (1.0 / n);
            let v = v_full * (fsum[b] - fsum[a]) / w as f64;
            let (sa, sb) = (
                &sum[a * width..(a + 1) * width],
                &sum[b * width..(b + 1) * width],
            );
            s2 = (s2 - explained(rows, &gram, &omega, &info, v, sa, sb)).max(0.0);
        }
        Some(sums.figure2(s2, (a, b), w, v_full * thresholds[i]))
    };
    let every = per_sample.is_some() || uncertain.is_none();
    plain.clear();
    let mut best2;
    (best2, out.worst) = if every {
        every_window(m, thresholds.len(), &window, per_sample)
    } else {
        sums.plain_pass(m, plain)
    };
    if !every && best2 >= 0.0 {
        let (a0, b0) = out.worst;
        let i0 = (b0 - a0).trailing_zeros() as usize;
        best2 = window(i0, a0, true).unwrap_or(0.0);
        let mut plain = plain.iter();
        for i in 0..thresholds.len() {
            for_each_start(m, 1 << i, |a| {
                // NaN (no tested sample) is never above.
                if plain.next().is_none_or(|&f2| f2.is_nan() || f2 <= best2) {
                    return;
                }
                if let Some(f2) = window(i, a, true).filter(|&f2| f2 > best2) {
                    best2 = f2;
                    out.worst = (a, a + (1 << i));
                }
            });
        }
    }
    let best = if best2 >= 0.0 { best2.sqrt() } else { -1.0 };
    out.figure = best.max(0.0);
    out
}

/// Every window's corrected squared figure (`window(scale, start, true)`) over `m` samples and
/// `scales` lengths, each sample's figure (the largest of the windows that hold it) into
/// `per_sample`: the largest and its window.
fn every_window(
    m: usize,
    scales: usize,
    window: &impl Fn(usize, usize, bool) -> Option<f64>,
    mut per_sample: Option<&mut Vec<f64>>,
) -> (f64, (usize, usize)) {
    let (mut best2, mut worst) = (-1.0, (0, 0));
    for i in 0..scales {
        for_each_start(m, 1 << i, |a| {
            let Some(f2) = window(i, a, true) else {
                return;
            };
            if f2 > best2 {
                best2 = f2;
                worst = (a, a + (1 << i));
            }
            if let Some(q) = per_sample.as_deref_mut() {
                let f = f2.sqrt();
                for x in &mut q[a..a + (1 << i)] {
                    *x = x.max(f);
                }
            }
        });
    }
    (best2, worst)
}

/// The prefix sums a window's plain figure comes from, and each window length's variance
/// (`v_fulls`) and threshold.
struct Windows<'a> {
    sum: &'a [f64],
    count: &'a [usize],
    tsum: &'a [f64],
    fsum: &'a [f64],
    width: usize,
    /// The parity carries a model tolerance (`tsum` not all zero).
    tolerant: bool,
    v_fulls: &'a [f64],
    thresholds: &'a [f64],
}

impl Windows<'_> {
    /// Every window's plain squared figure into `plain`, in the order of the scan (NaN for a
    /// window with no tested sample), and the largest with its window. Inlined: a window costs a
    /// few dozen instructions, and windows are most of the test's work.
    fn plain_pass(&self, m: usize, plain: &mut Vec<f64>) -> (f64, (usize, usize)) {
        let (mut best2, mut worst) = (-1.0, (0, 0));
        for (i, (&v_full, &threshold)) in self.v_fulls.iter().zip(self.thresholds).enumerate() {
            let w = 1usize << i;
            for_each_start(m, w, |a| {
                let b = a + w;
                let f2 = if self.count[b] == self.count[a] {
                    f64::NAN
                } else {
                    self.figure2(self.s2(a, b), (a, b), w, v_full * threshold)
                };
                plain.push(f2);
                if f2 > best2 {
                    best2 = f2;
                    worst = (a, b);
                }
            });
        }
        (best2, worst)
    }

    /// `|S|²` of the window `[a, b)`: its centred parity sum's squared length.
    #[inline(always)]
    fn s2(&self, a: usize, b: usize) -> f64 {
        let w = self.width;
        let (sa, sb) = (&self.sum[a * w..(a + 1) * w], &self.sum[b * w..(b + 1) * w]);
        sa.iter().zip(sb).map(|(x, y)| (y - x) * (y - x)).sum()
    }

    /// The window's squared figure from its `s2`: the excess over its tolerance, squared, over
    /// `v c` with `v = v_full · (the window's summed factors) / w` — the window's own variance,
    /// its tested share of a full window's, each sample's raised by its end factor (a filter's
    /// padding leaves more noise at the ends) — and `c` its length's threshold
    /// (`den = v_full c`).
    #[inline(always)]
    fn figure2(&self, s2: f64, (a, b): (usize, usize), w: usize, den: f64) -> f64 {
        let excess2 = if self.tolerant {
            let e = (s2.sqrt() - (self.tsum[b] - self.tsum[a])).max(0.0);
            e * e
        } else {
            s2
        };
        excess2 * w as f64 / den / (self.fsum[b] - self.fsum[a])
    }
}

/// The part of a window's squared parity sum `|S|²` that an error of ω accounts for:
/// `|S|² − v Sᵀ(v I + G Λ⁻¹ Gᵀ)⁻¹ S = uᵀ (v Λ + GᵀG)⁻¹ u` with `u = Gᵀ S` (Woodbury), S the
/// difference of the prefix sums `sb − sa`, G the window's sensitivity to a common error of ω
/// (`dim` × 3, `G[:, i] = Σ_a Ω_a T[3a + i]`, Ω the window's centred ω sum; `rows` holds T by
/// parity component), Λ its information, v the window's noise variance. `gram` gives `GᵀG`
/// ([`sensitivity_gram`]); 0 where `v Λ + GᵀG` is singular.
fn explained(
    rows: &[[f64; 9]],
    gram: &[[f64; 6]; 6],
    omega: &Vec3,
    info: &Sym3,
    v: f64,
    sa: &[f64],
    sb: &[f64],
) -> f64 {
    if omega.norm_squared() == 0.0 {
        return 0.0;
    }
    // ⟨T[k], S⟩ for the nine k, then u_i = Σ_a Ω_a ⟨T[3a + i], S⟩.
    let mut ts = [0.0; 9];
    for ((t, a), b) in rows.iter().zip(sa).zip(sb) {
        let d = b - a;
        for (x, y) in ts.iter_mut().zip(t) {
            *x += y * d;
        }
    }
    let u = Vec3::new(
        omega.x * ts[0] + omega.y * ts[3] + omega.z * ts[6],
        omega.x * ts[1] + omega.y * ts[4] + omega.z * ts[7],
        omega.x * ts[2] + omega.y * ts[5] + omega.z * ts[8],
    );
    let (x, y, z) = (omega.x, omega.y, omega.z);
    let products = [x * x, y * y, z * z, 2.0 * x * y, 2.0 * x * z, 2.0 * y * z];
    let a = |e: usize| -> f64 { gram[e].iter().zip(&products).map(|(g, p)| g * p).sum() };
    let m = *info * v
        + Sym3 {
            xx: a(0),
            yy: a(1),
            zz: a(2),
            xy: a(3),
            xz: a(4),
            yz: a(5),
        };
    m.solve(&u).map_or(0.0, |z| u.dot(&z).max(0.0))
}

/// `GᵀG`'s entries (xx, yy, zz, xy, xz, yz), each as a row of six coefficients of the window's
/// ω-sum products `(Ωx², Ωy², Ωz², 2ΩxΩy, 2ΩxΩz, 2ΩyΩz)`: `(GᵀG)_ij = Σ_ab Ω_a Ω_b ⟨T[3a + i],
/// T[3b + j]⟩`, symmetrised in (a, b). `sensitivity` holds the nine T of `dim` values each.
pub(crate) fn sensitivity_gram(sensitivity: &[f64], dim: usize) -> [[f64; 6]; 6] {
    let col = |k: usize| &sensitivity[k * dim..(k + 1) * dim];
    let dot = |k: usize, l: usize| -> f64 { col(k).iter().zip(col(l)).map(|(x, y)| x * y).sum() };
    let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
    pairs.map(|(i, j)| {
        let e = |a: usize, b: usize| 0.5 * (dot(3 * a + i, 3 * b + j) + dot(3 * b + i, 3 * a + j));
        pairs.map(|(a, b)| e(a, b))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loop visits the multiples of the half window that leave a whole window, then the
    /// start of the window ending at the last sample when that is not one of them, in order.
    #[test]
    fn the_window_starts_are_the_half_window_grid_and_the_last() {
        for m in 1usize..300 {
            for i in 0..usize::BITS - m.leading_zeros() {
                let w = 1usize << i;
                let step = (w / 2).max(1);
                let mut seen = Vec::new();
                for_each_start(m, w, |a| seen.push(a));
                let want: Vec<usize> = (0..=m - w)
                    .filter(|a| a % step == 0 || *a == m - w)
                    .collect();
                assert_eq!(seen, want, "m {m}, w {w}");
            }
        }
    }

    fn gaussian(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| (-2.0 * u().ln()).sqrt() * (2.0 * std::f64::consts::PI * u()).cos())
            .collect()
    }

    /// A parity formed with an ω that is off by a common δ (drawn from its covariance P): the
    /// error sums coherently over long windows and alone flags the record; judged with P it
    /// passes at the stated rate, and a steady offset of 0.4 σ on one component over half the
    /// record (partly outside what an ω error does) is still found.
    #[test]
    fn an_error_of_omega_within_its_covariance_is_not_a_fault() {
        let (dim, m) = (6, 20_000);
        let include = vec![true; m];
        let tol = vec![0.0; m];
        let f = vec![1.0; m];
        let mut white = Correlation::default();
        white.set_white();
        let mut work = ScanWork::default();
        let sensitivity: Vec<f64> = gaussian(9 * dim, 99).iter().map(|x| 0.05 * x).collect();
        let omega: Vec<Vec3> = (0..m)
            .map(|j| {
                let x = j as f64 / m as f64 * std::f64::consts::TAU;
                Vec3::new(4.0 * x.sin(), 2.0 + 3.0 * (2.0 * x).cos(), -1.0 + x)
            })
            .collect();
        let sd = 0.5;
        let info = vec![Sym3::scalar(1.0 / (sd * sd)); m];
        let uncertain = OmegaError {
            omega: &omega,
            info: &info,
            sensitivity: &sensitivity,
        };
        // p_t = noise − G(ω_t) δ.
        let parity = |seed: u64, delta: Vec3| {
            let mut p = gaussian(dim * m, seed);
            for (j, w) in omega.iter().enumerate() {
                for (k, t) in sensitivity.chunks_exact(dim).enumerate() {
                    let c = w[k / 3] * delta[k % 3];
                    for (x, y) in p[j * dim..(j + 1) * dim].iter_mut().zip(t) {
                        *x -= c * y;
                    }
                }
            }
            p
        };
        let run = |p: &[f64], u: Option<&OmegaError<'_>>, work: &mut ScanWork| {
            scan(p, dim, dim, &include, &tol, &f, &white, u, 1e-2, None, work).figure
        };
        let one_sd = parity(1, Vec3::new(sd, -sd, sd));
        assert!(run(&one_sd, None, &mut work) > 1.5);
        assert!(run(&one_sd, Some(&uncertain), &mut work) < 1.0);
        let mut alarms = 0;
        for seed in 0..100 {
            let d = gaussian(3, 1000 + seed);
            let p = parity(seed, Vec3::new(d[0], d[1], d[2]) * sd);
            alarms += usize::from(run(&p, Some(&uncertain), &mut work) > 1.0);
        }
        assert!(alarms <= 3, "{alarms}");
        let mut p = one_sd;
        for j in m / 2..m {
            p[j * dim + 2] += 0.4;
        }
        let figure = run(&p, Some(&uncertain), &mut work);
        assert!(figure > 1.5, "{figure}");
    }

    #[test]
    fn white_noise_passes_and_a_small_steady_offset_over_half_the_record_does_not() {
        let (dim, m) = (6, 20_000);
        let include = vec![true; m];
        let tol = vec![0.0; m];
        let f = vec![1.0; m];
        let mut white = Correlation::default();
        white.set_white();
        let mut work = ScanWork::default();
        let mut alarms = 0;
        for seed in 0..200 {
            let p = gaussian(dim * m, seed);
            let s = scan(
                &p, dim, dim, &include, &tol, &f, &white, None, 1e-2, None, &mut work,
            );
            alarms += usize::from(s.figure > 1.0);
        }
        // At most a few in 200 at a 1 % chance per record (Bonferroni is conservative).
        assert!(alarms <= 6, "{alarms}");
        // 0.2 σ on one component over the second half: invisible per sample, clear summed.
        let mut p = gaussian(dim * m, 7);
        for j in m / 2..m {
            p[j * dim] += 0.2;
        }
        let s = scan(
            &p, dim, dim, &include, &tol, &f, &white, None, 1e-4, None, &mut work,
        );
        assert!(s.figure > 1.5, "{} {:?}", s.figure, s.worst);
        assert!(s.worst.0 >= m / 4 && s.worst.1 <= m, "{:?}", s.worst);
    }
}
