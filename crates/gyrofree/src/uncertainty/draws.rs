//! The measures' figures: draws of whole trajectories from the estimate's distribution (THEORY
//! §8e), each through the same measures, and a bias-corrected value with its standard deviation.

use super::{OmegaPart, Posterior};
use crate::Error;
use gyrofree_metrics::{MeasureOptions, Measures};
use gyrofree_record::Kinematics;
use gyrofree_so3::{Mat3, Vec3};
use nalgebra::{DVector, SVector};

/// Draws of the trajectory per record for the measures' figures: the standard deviation of a
/// figure from 40 draws is itself within ±11 % (one sd), and the bias correction's own noise is
/// `sd/√40`.
pub const DEFAULT_DRAWS: usize = 40;

/// One standard deviation of each measure (`None` where the measure is), the keys `<measure>_sd`
/// of `batch --uncertainty` and of Python's `gf.metrics`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct MeasureUncertainty {
    /// Of PLA, g.
    pub pla_g: Option<f64>,
    /// Of PRV, rad/s.
    pub prv: Option<f64>,
    /// Of PRA, rad/s².
    pub pra: Option<f64>,
    /// Of HIC15.
    pub hic15: Option<f64>,
    /// Of HIC36.
    pub hic36: Option<f64>,
    /// Of BrIC.
    pub bric: Option<f64>,
    /// Of DAMAGE.
    pub damage: Option<f64>,
}

/// A small deterministic generator of standard normal numbers (SplitMix64 uniforms through
/// the inverse normal distribution, Acklam's rational approximation: relative error below
/// 1.2e-9, a division and no transcendental function for 95 % of the numbers): the same record
/// gives the same figures on every run.
struct Normal {
    state: u64,
}

impl Normal {
    fn new(seed: u64) -> Self {
        Self {
            state: seed ^ 0x9E37_79B9_7F4A_7C15,
        }
    }

    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // 53 random bits in (0, 1).
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        const A: [f64; 6] = [
            -3.969_683_028_665_376e1,
            2.209_460_984_245_205e2,
            -2.759_285_104_469_687e2,
            1.383_577_518_672_69e2,
            -3.066_479_806_614_716e1,
            2.506_628_277_459_239,
        ];
        const B: [f64; 5] = [
            -5.447_609_879_822_406e1,
            1.615_858_368_580_409e2,
            -1.556_989_798_598_866e2,
            6.680_131_188_771_972e1,
            -1.328_068_155_288_572e1,
        ];
        const C: [f64; 6] = [
            -7.784_894_002_430_293e-3,
            -3.223_964_580_411_365e-1,
            -2.400_758_277_161_838,
            -2.549_732_539_343_734,
            4.374_664_141_464_968,
            2.938_163_982_698_783,
        ];
        const D: [f64; 4] = [
            7.784_695_709_041_462e-3,
            3.224_671_290_700_398e-1,
            2.445_134_137_142_996,
            3.754_408_661_907_416,
        ];
        const LOW: f64 = 0.024_25;
        let p = self.uniform();
        let tail = |q: f64| {
            let r = (-2.0 * q.ln()).sqrt();
            (((((C[0] * r + C[1]) * r + C[2]) * r + C[3]) * r + C[4]) * r + C[5])
                / ((((D[0] * r + D[1]) * r + D[2]) * r + D[3]) * r + 1.0)
        };
        if p < LOW {
            tail(p)
        } else if p > 1.0 - LOW {
            -tail(1.0 - p)
        } else {
            let q = p - 0.5;
            let r = q * q;
            (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
                / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
        }
    }

    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
}

impl Posterior {
    /// One draw of the errors of ω, α and the specific force over a record at times `t` (the
    /// estimate minus one trajectory the data allow), into the three buffers; `chol` holds the
    /// cells' conditional covariances factored (fused).
    fn draw(
        &self,
        t: &[f64],
        chol: &[Mat3],
        rng: &mut Normal,
        (ew, ea, ef): (&mut Vec<Vec3>, &mut Vec<Vec3>, &mut Vec<Vec3>),
    ) {
        let n = t.len();
        ew.clear();
        ea.clear();
        ef.clear();
        // The white part of (α, f*) per sample.
        for _ in 0..n {
            let xi = SVector::<f64, 6>::from_fn(|_, _| rng.next());
            let e = self.white * xi;
            ea.push(Vec3::new(e[0], e[1], e[2]));
            ef.push(Vec3::new(e[3], e[4], e[5]));
        }
        let offset = super::chain::chol3(&self.acc_offset) * rng.vec3();
        ef.iter_mut().for_each(|f| *f += offset);
        match &self.omega {
            OmegaPart::Fused(p) => {
                let c = &p.constants_chol * DVector::from_fn(p.nc, |_, _| rng.next());
                let cells = p.link.len();
                let mut eta = vec![Vec3::zeros(); cells];
                for j in (0..cells).rev() {
                    let next = if j + 1 < cells {
                        -(p.link[j] * eta[j + 1])
                    } else {
                        Vec3::zeros()
                    };
                    eta[j] = next + chol[j] * rng.vec3();
                }
                let xc = |j: usize| {
                    let x = &p.x[j * 3 * p.nc..(j + 1) * 3 * p.nc];
                    Vec3::from_fn(|a, _| (0..p.nc).map(|b| x[a * p.nc + b] * c[b]).sum())
                };
                let deltas: Vec<Vec3> = (0..cells).map(|j| eta[j] - xc(j)).collect();
                ew.extend((0..n).map(|k| deltas[k / p.m]));
                // α = z − b: a draw of b moves α the other way.
                let b = Vec3::new(c[0], c[1], c[2]);
                ea.iter_mut().for_each(|a| *a -= b);
            }
            OmegaPart::Walk(bias) => {
                // One bias per trajectory, in α and so in ω's integral.
                let b = super::chain::chol3(bias) * rng.vec3();
                ea.iter_mut().for_each(|a| *a += b);
                ew.push(Vec3::zeros());
                for k in 1..n {
                    let h = t[k] - t[k - 1];
                    let prev = ew[k - 1];
                    ew.push(prev + (ea[k - 1] + ea[k]) * (0.5 * h));
                }
            }
            OmegaPart::SquareRoot {
                chol,
                gain,
                offsets,
                ..
            } => {
                // One offset of α, sym P and the specific force per trajectory, in every sample.
                let v = offsets.as_ref() * SVector::<f64, 12>::from_fn(|_, _| rng.next());
                let b = Vec3::new(v[0], v[1], v[2]);
                ea.iter_mut().for_each(|a| *a += b);
                let f = Vec3::new(v[9], v[10], v[11]);
                ef.iter_mut().for_each(|x| *x += f);
                ew.extend(chol.iter().zip(gain).map(|(lk, g)| {
                    let from_offset =
                        Vec3::from_fn(|a, _| (0..6).map(|i| g[a][i] * v[3 + i]).sum());
                    lk * rng.vec3() + from_offset
                }));
            }
            OmegaPart::PerSample(l) => {
                ew.extend(l.iter().map(|lk| lk * rng.vec3()));
                if self.alpha_from_omega {
                    for (k, e) in ea.iter_mut().enumerate() {
                        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                        let h = (t[b] - t[a]).max(f64::MIN_POSITIVE);
                        *e = (ew[b] - ew[a]) / h;
                    }
                }
            }
        }
        if let Some((p, shift)) = self.sign
            && rng.uniform() < p
        {
            ew.iter_mut().for_each(|w| *w -= shift);
        }
        if let Some(dt) = self.dt {
            for series in [&mut *ew, &mut *ea, &mut *ef] {
                for axis in 0..3 {
                    let x: Vec<f64> = series.iter().map(|v| v[axis]).collect();
                    let y = crate::conditioning::filter_in_turn(x, dt, &self.filters);
                    for (v, yi) in series.iter_mut().zip(y) {
                        v[axis] = yi;
                    }
                }
            }
        }
    }
}

/// The figures a set of draws gives one measure: the estimate `value` corrected by the draws'
/// mean shift from the measure of their centre `centre` (a peak of a noisy estimate is biased
/// upward, by what the draws show: `value − (mean − centre)`, never below 0), and the draws' sd.
fn corrected(
    value: Option<f64>,
    centre: Option<f64>,
    drawn: &[Option<f64>],
) -> (Option<f64>, Option<f64>) {
    let (Some(v), Some(c)) = (value, centre) else {
        return (value, None);
    };
    let xs: Vec<f64> = drawn
        .iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    if xs.len() < 2 {
        return (Some(v), None);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (Some((v - (mean - c)).max(0.0)), Some(var.sqrt()))
}

/// Time over which [`smoothed`] fits its local quadratics (each side of a sample).
const SMOOTH_HALF_WIDTH_S: f64 = 2.5e-4;

/// `v` (uniformly sampled at interval `h`) smoothed by local quadratic least squares
/// (Savitzky–Golay) over `±k` samples, `k = round(0.25 ms / h)` in 1…8 (at 20 kHz, 11 samples:
/// the white noise's sd to 0.45 of itself, a 12 ms haversine's peak moved by < 10⁻⁵); the first
/// and last k samples as they are. The centre of the draws: a peak of it is not raised by the
/// noise, so the draws' shift of a peak from it is the estimate's bias.
fn smoothed(v: &[Vec3], h: Option<f64>) -> Vec<Vec3> {
    let Some(k) = narrowest_half_width(h) else {
        return v.to_vec();
    };
    let n = v.len();
    if n < 2 * k + 1 {
        return v.to_vec();
    }
    let c = quadratic_weights(k);
    (0..n)
        .map(|i| {
            if i < k || i + k >= n {
                v[i]
            } else {
                c.iter()
                    .zip(&v[i - k..=i + k])
                    .fold(Vec3::zeros(), |acc, (w, x)| acc + x * *w)
            }
        })
        .collect()
}

/// The half-width (samples) of [`SMOOTH_HALF_WIDTH_S`] at sampling interval `h`, in 1…8; `None`
/// without a uniform interval.
fn narrowest_half_width(h: Option<f64>) -> Option<usize> {
    h.filter(|h| *h > 0.0)
        .map(|h| (SMOOTH_HALF_WIDTH_S / h).round().clamp(1.0, 8.0) as usize)
}

/// The centred local quadratic of half-width `k` (Savitzky–Golay) as `(A S₀ − 15 S₂)/den` over
/// the window's sums `S₀ = Σ x`, `S₂ = Σ j² x`: its `(A, den)`.
fn quadratic_constants(k: usize) -> (f64, f64) {
    let kf = k as f64;
    (
        3.0 * (3.0 * kf * kf + 3.0 * kf - 1.0),
        (2.0 * kf - 1.0) * (2.0 * kf + 1.0) * (2.0 * kf + 3.0),
    )
}

/// The widest half-width (samples) [`adaptive`] lets the centre's smoothing reach.
pub(crate) const SMOOTH_MAX_HALF_WIDTH: usize = 256;

/// The local quadratic least-squares fit of `x[lo..lo + len]` evaluated at index `at` (inside
/// the window: at its centre for an interior sample, off it at the record's ends).
fn quadratic_fit_at(x: &[f64], lo: usize, len: usize, at: usize) -> f64 {
    let c = (len as f64 - 1.0) / 2.0;
    let (mut m, mut r) = (Mat3::zeros(), Vec3::zeros());
    for (j, xj) in x[lo..lo + len].iter().enumerate() {
        let u = j as f64 - c;
        let b = Vec3::new(1.0, u, u * u);
        m += b * b.transpose();
        r += b * *xj;
    }
    let u = (at - lo) as f64 - c;
    m.try_inverse()
        .map_or(x[at], |mi| Vec3::new(1.0, u, u * u).dot(&(mi * r)))
}

/// Samples between exact sums in [`centred_quadratics`]'s running window (its round-off grows
/// with the steps taken).
const RESUM_EVERY: usize = 512;

/// The centred local quadratic of half-width `k` (Savitzky–Golay, `(A S₀ − 15 S₂)/den` with
/// `S₀ = Σ x`, `S₂ = Σ j² x` over the window) at every sample `k ≤ i < n − k` of `x` (the others
/// 0), by the window's sums carried from sample to sample (`S₁ = Σ j x` with them) and summed
/// afresh every [`RESUM_EVERY`] samples.
fn centred_quadratics(x: &[f64], k: usize) -> Vec<f64> {
    let n = x.len();
    let kf = k as f64;
    let (a, den) = quadratic_constants(k);
    let mut out = vec![0.0; n];
    let exact = |i: usize| {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for (m, xm) in x[i - k..=i + k].iter().enumerate() {
            let j = m as f64 - kf;
            s0 += xm;
            s1 += j * xm;
            s2 += j * j * xm;
        }
        (s0, s1, s2)
    };
    let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
    for i in k..n - k {
        if (i - k).is_multiple_of(RESUM_EVERY) {
            (s0, s1, s2) = exact(i);
        } else {
            // From the window at i − 1: x[i − 1 − k] leaves, x[i + k] enters, every j drops by 1.
            let (gone, new) = (x[i - 1 - k], x[i + k]);
            let (p0, p1, p2) = (s0, s1, s2);
            s0 = p0 - gone + new;
            s1 = p1 - p0 + (kf + 1.0) * gone + kf * new;
            s2 = p2 - 2.0 * p1 + p0 - (kf + 1.0) * (kf + 1.0) * gone + kf * kf * new;
        }
        out[i] = (a * s0 - 15.0 * s2) / den;
    }
    out
}

/// The weights of the centred local quadratic of half-width `k` (Savitzky–Golay), `2k + 1` of
/// them.
fn quadratic_weights(k: usize) -> Vec<f64> {
    let (a, den) = quadratic_constants(k);
    (0..=2 * k)
        .map(|i| {
            let j = i as f64 - k as f64;
            (a - 15.0 * j * j) / den
        })
        .collect()
}

/// `v` smoothed as wide as its white noise (`sd` per axis and sample) allows, for the draws'
/// centre: per axis, local quadratics of half-width [`smoothed`]'s `k` doubled up to
/// [`SMOOTH_MAX_HALF_WIDTH`], each wider one taken while it departs from the one before by at
/// most `√(2 ln n) + 1` of their difference's sd at every sample (what white noise alone
/// reaches over `n` samples): wide on a slow record, whose centre's noise a peak would pick up
/// from tens of thousands of samples, as narrow as [`smoothed`] where an impact's peak bends
/// within the window. One width per axis and record (a width chosen per sample keeps the
/// noisiest at the few it stops early, which a peak picks out); within a window of the ends,
/// the quadratic over the first or last window evaluated there.
fn adaptive(v: &[Vec3], h: Option<f64>, sd: Vec3) -> Vec<Vec3> {
    let Some(k0) = narrowest_half_width(h) else {
        return v.to_vec();
    };
    let n = v.len();
    if n < 2 * k0 + 1 {
        return v.to_vec();
    }
    let kappa = (2.0 * (n as f64).ln()).sqrt() + 1.0;
    let smooth = |x: &[f64], k: usize| -> Vec<f64> {
        let len = 2 * k + 1;
        let mut y = centred_quadratics(x, k);
        for i in (0..k).chain(n - k..n) {
            y[i] = quadratic_fit_at(x, i.saturating_sub(k).min(n - len), len, i);
        }
        y
    };
    let mut out = v.to_vec();
    for axis in 0..3 {
        let x: Vec<f64> = v.iter().map(|w| w[axis]).collect();
        let (mut k, mut best) = (k0, smooth(&x, k0));
        while 2 * k <= SMOOTH_MAX_HALF_WIDTH && 2 * (2 * k) < n {
            let wide = 2 * k;
            let cand = smooth(&x, wide);
            // The sd of the two centred windows' difference.
            let (a, b) = (quadratic_weights(k), quadratic_weights(wide));
            let diff: f64 = b
                .iter()
                .enumerate()
                .map(|(j, bj)| {
                    let aj = j.checked_sub(wide - k).and_then(|m| a.get(m)).copied();
                    (bj - aj.unwrap_or(0.0)).powi(2)
                })
                .sum();
            let limit = kappa * sd[axis] * diff.sqrt();
            if (wide..n - wide).any(|i| (cand[i] - best[i]).abs() > limit) {
                break;
            }
            (k, best) = (wide, cand);
        }
        for (o, b) in out.iter_mut().zip(best) {
            o[axis] = b;
        }
    }
    out
}

/// The measures of a reconstruction with their uncertainty: `draws` trajectories drawn from the
/// distribution `posterior` describes (correlated in time as the estimate's errors are), each
/// through [`crate::kinematics_measures`]; PLA, PRV, PRA, HIC15, HIC36, BrIC and DAMAGE are
/// returned bias-corrected (see THEORY §8e) with the draws' standard deviations. The other
/// fields (times, windows, conventions) are the estimate's.
///
/// # Errors
/// As [`crate::kinematics_measures`].
pub fn measures_with_uncertainty(
    kin: &Kinematics,
    posterior: &Posterior,
    anatomical_from_body: &Mat3,
    options: &MeasureOptions,
    draws: usize,
) -> Result<(Measures, MeasureUncertainty), Error> {
    let mut m = crate::kinematics_measures(kin, anatomical_from_body, options)?;
    let n = kin.len();
    let mut rng = Normal::new(0x5EED ^ (n as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
    let (mut ew, mut ea, mut ef) = (Vec::new(), Vec::new(), Vec::new());
    let mut drawn = Kinematics {
        t: kin.t.clone(),
        orientation: kin.orientation.clone(),
        source: kin.source.clone(),
        ..Kinematics::default()
    };
    // HIC of each draw over the estimate's windows (the envelope theorem: the best window moves
    // with the noise only at second order); interpolated windows take the measures' own path.
    let seeds = [
        (m.hic15_t1.unwrap_or(0.0), m.hic15_t2.unwrap_or(0.0)),
        (m.hic36_t1.unwrap_or(0.0), m.hic36_t2.unwrap_or(0.0)),
    ];
    let fast = !options.hic_interpolate;
    let mut got: Vec<Figures> = Vec::with_capacity(draws);
    let measure = |k: &Kinematics| -> Result<Figures, Error> {
        if fast {
            figures(k, anatomical_from_body, options, &seeds)
                .map_err(|e| Error::from(e).in_file(kin.source.as_deref()))
        } else {
            let d = crate::kinematics_measures(k, anatomical_from_body, options)?;
            Ok([d.pla_g, d.prv, d.pra, d.hic15, d.hic36, d.bric, d.damage])
        }
    };
    // The draws' centre: α and the specific force smoothed (their per-sample noise is white),
    // and ω where each sample's is its own (Algorithm I, a rate-only array); the fused ω is
    // already smooth.
    let h = gyrofree_record::SampleTimes::new(&kin.t)
        .ok()
        .and_then(|s| s.uniform_step());
    // Each series' per-sample white sd (through the output filters): where the series is
    // smooth against it, the centre is smoothed wider.
    let white = posterior.white * posterior.white.transpose();
    let gain = super::white_gain(&posterior.filters, posterior.dt).sqrt();
    let sd = |r: usize| Vec3::from_fn(|a, _| white[(r + a, r + a)].max(0.0).sqrt() * gain);
    let (alpha_c, acc_c) = (adaptive(&kin.alpha, h, sd(0)), adaptive(&kin.acc, h, sd(3)));
    let omega_c = match &posterior.omega {
        OmegaPart::SquareRoot {
            centre: Some(c), ..
        } if c.len() == kin.omega.len() => c.clone(),
        OmegaPart::SquareRoot { .. } | OmegaPart::PerSample(_) => smoothed(&kin.omega, h),
        OmegaPart::Fused(_) | OmegaPart::Walk(_) => kin.omega.clone(),
    };
    drawn.omega.clone_from(&omega_c);
    drawn.alpha.clone_from(&alpha_c);
    drawn.acc.clone_from(&acc_c);
    let centre = measure(&drawn)?;
    // The cells' conditional covariances factored once for all draws.
    let chol: Vec<Mat3> = match &posterior.omega {
        OmegaPart::Fused(p) => p.conditional.iter().map(super::chain::chol3).collect(),
        _ => Vec::new(),
    };
    for _ in 0..draws {
        posterior.draw(&kin.t, &chol, &mut rng, (&mut ew, &mut ea, &mut ef));
        drawn.omega = omega_c.iter().zip(&ew).map(|(w, e)| w + e).collect();
        drawn.alpha = alpha_c.iter().zip(&ea).map(|(a, e)| a + e).collect();
        drawn.acc = acc_c.iter().zip(&ef).map(|(a, e)| a + e).collect();
        got.push(measure(&drawn)?);
    }
    let pick = |i: usize| got.iter().map(|f| f[i]).collect::<Vec<_>>();
    let mut sd = MeasureUncertainty::default();
    (m.pla_g, sd.pla_g) = corrected(m.pla_g, centre[0], &pick(0));
    (m.prv, sd.prv) = corrected(m.prv, centre[1], &pick(1));
    (m.pra, sd.pra) = corrected(m.pra, centre[2], &pick(2));
    (m.hic15, sd.hic15) = corrected(m.hic15, centre[3], &pick(3));
    (m.hic36, sd.hic36) = corrected(m.hic36, centre[4], &pick(4));
    (m.bric, sd.bric) = corrected(m.bric, centre[5], &pick(5));
    (m.damage, sd.damage) = corrected(m.damage, centre[6], &pick(6));
    Ok((m, sd))
}

/// PLA, PRV, PRA, HIC15, HIC36, BrIC and DAMAGE of a drawn record.
type Figures = [Option<f64>; 7];

/// HIC over the window from the sample at or after `t1` to the one at or after `t2`: the
/// trapezoid area `A` over its length `d` as `A (A/d)^1.5` (0 for an empty window or `A ≤ 0`),
/// as the HIC search evaluates each window.
fn hic_at(t: &[f64], a: &[f64], (t1, t2): (f64, f64)) -> f64 {
    let (i, j) = (
        t.partition_point(|&x| x < t1),
        t.partition_point(|&x| x < t2),
    );
    if i >= j || j >= t.len() {
        return 0.0;
    }
    let area: f64 = (i + 1..=j)
        .map(|k| 0.5 * (a[k] + a[k - 1]) * (t[k] - t[k - 1]))
        .sum();
    if area <= 0.0 {
        return 0.0;
    }
    let mean = area / (t[j] - t[i]);
    area * mean * mean.sqrt()
}

/// The seven measures with figures of a drawn record, as [`gyrofree_metrics::measures_of`]
/// computes them (the same functions), but HIC over the estimate's windows `seeds`
/// ([`hic_at`]), and without the measures no figure is drawn for.
fn figures(
    k: &Kinematics,
    anatomical_from_body: &Mat3,
    options: &MeasureOptions,
    seeds: &[(f64, f64); 2],
) -> Result<Figures, gyrofree_metrics::MetricsError> {
    use gyrofree_metrics::{bric, damage, peak};
    let g = gyrofree_record::STANDARD_GRAVITY;
    let a_g: Vec<f64> = k.acc.iter().map(|a| a.norm() / g).collect();
    let pla = peak(&k.t, a_g.iter().copied()).value;
    let prv = peak(&k.t, k.omega.iter().map(Vec3::norm)).value;
    let pra = peak(&k.t, k.alpha.iter().map(Vec3::norm)).value;
    let h = seeds.map(|w| hic_at(&k.t, &a_g, w));
    let b = bric(&k.omega, anatomical_from_body, options.bric);
    let anat: Vec<Vec3> = k.alpha.iter().map(|a| anatomical_from_body * a).collect();
    let d = damage::damage_with(
        &k.t,
        &anat,
        options.damage_convention,
        options.damage_window,
    )?;
    Ok([
        Some(pla),
        Some(prv),
        Some(pra),
        Some(h[0]),
        Some(h[1]),
        Some(b),
        Some(d),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running window's quadratics equal the weights' sums (across the fresh sums every
    /// [`RESUM_EVERY`] samples) to 10⁻⁹ of the series' size — the carried sums' round-off grows
    /// as the square of the steps (S₂ takes S₁'s, which takes S₀'s), ≈ 10⁻¹¹ after 512 — and a
    /// quadratic is its own fit at the ends too.
    #[test]
    fn running_quadratics_equal_the_weighted_sums() {
        let mut g = Normal::new(3);
        let x: Vec<f64> = (0..3000)
            .map(|i| 50.0 + 0.01 * i as f64 + 5.0 * g.next())
            .collect();
        for k in [1, 5, 64, 256] {
            let y = centred_quadratics(&x, k);
            let w = quadratic_weights(k);
            for i in k..x.len() - k {
                let direct: f64 = w.iter().zip(&x[i - k..=i + k]).map(|(a, b)| a * b).sum();
                assert!(
                    (y[i] - direct).abs() < 1e-9 * 80.0,
                    "k {k} i {i}: {} {direct}",
                    y[i]
                );
            }
        }
        let q: Vec<f64> = (0..100)
            .map(|i| 2.0 - 0.3 * i as f64 + 0.01 * (i * i) as f64)
            .collect();
        for i in [0usize, 3, 97, 99] {
            let lo = i.saturating_sub(8).min(100 - 17);
            assert!((quadratic_fit_at(&q, lo, 17, i) - q[i]).abs() < 1e-9);
        }
    }

    /// The draws' centre: a slow series in white noise is smoothed wide (its noise to a tenth or
    /// less), a narrow pulse keeps its peak (the narrowest width there).
    #[test]
    fn the_centre_is_as_wide_as_the_series_allows() {
        let mut g = Normal::new(5);
        let h = 1e-3;
        let slow: Vec<Vec3> = (0..20_000)
            .map(|i| {
                let s = 3.0 * (i as f64 * h * 1.3).sin();
                Vec3::new(s + g.next(), s + g.next(), s + g.next())
            })
            .collect();
        let c = adaptive(&slow, Some(h), Vec3::repeat(1.0));
        let rms = (c
            .iter()
            .enumerate()
            .map(|(i, v)| (v.x - 3.0 * (i as f64 * h * 1.3).sin()).powi(2))
            .sum::<f64>()
            / c.len() as f64)
            .sqrt();
        assert!(rms < 0.1, "{rms}");
        // A 2 ms haversine of height 100 at 20 kHz in noise 1: its peak within 1 % of 100.
        let h = 5e-5;
        let pulse: Vec<Vec3> = (0..4000)
            .map(|i| {
                let t = i as f64 * h - 0.05;
                let p = if (0.0..0.002).contains(&t) {
                    100.0 * (std::f64::consts::PI * t / 0.002).sin().powi(2)
                } else {
                    0.0
                };
                Vec3::new(p + g.next(), g.next(), g.next())
            })
            .collect();
        let c = adaptive(&pulse, Some(h), Vec3::repeat(1.0));
        let peak = c.iter().map(|v| v.x).fold(f64::MIN, f64::max);
        assert!((peak - 100.0).abs() < 1.0, "{peak}");
    }

    /// The generator's numbers are standard normal: mean, variance, and the tail shares beyond
    /// 2 and 3 (two-sided) of 400 000 of them.
    #[test]
    fn the_generator_is_standard_normal() {
        let mut g = Normal::new(7);
        let x: Vec<f64> = (0..400_000).map(|_| g.next()).collect();
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let beyond = |k: f64| x.iter().filter(|v| v.abs() > k).count() as f64 / n;
        assert!(
            mean.abs() < 0.005 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        assert!((beyond(2.0) - 0.0455).abs() < 0.002, "{}", beyond(2.0));
        assert!((beyond(3.0) - 0.0027).abs() < 0.0004, "{}", beyond(3.0));
    }

    /// The draws' measures are the measures' own (HIC over the estimate's own windows gives
    /// its HIC): on a record of pulses.
    #[test]
    fn figures_equal_the_measures() {
        let n = 2001;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 5e-5).collect();
        let pulse = |x: f64, c: f64, w: f64| (-((x - c) / w).powi(2)).exp();
        let v = |s: f64, c: f64| -> Vec<Vec3> {
            t.iter()
                .map(|&x| {
                    Vec3::new(s, -0.6 * s, 0.3 * s) * pulse(x, c, 0.004) + Vec3::z() * 0.2 * s
                })
                .collect()
        };
        let k = Kinematics {
            t: t.clone(),
            omega: v(30.0, 0.05),
            alpha: v(4000.0, 0.045),
            acc: v(900.0, 0.048),
            orientation: vec![[1.0, 0.0, 0.0, 0.0]; n],
            ..Kinematics::default()
        };
        let anat = Mat3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let opts = MeasureOptions::default();
        let m = crate::kinematics_measures(&k, &anat, &opts).unwrap();
        let want = [m.pla_g, m.prv, m.pra, m.hic15, m.hic36, m.bric, m.damage];
        let seeds = [
            (m.hic15_t1.unwrap(), m.hic15_t2.unwrap()),
            (m.hic36_t1.unwrap(), m.hic36_t2.unwrap()),
        ];
        let got = figures(&k, &anat, &opts, &seeds).unwrap();
        for (g, w) in got.iter().zip(want) {
            let (g, w) = (g.unwrap(), w.unwrap());
            assert!((g - w).abs() <= 1e-12 * w.abs(), "{got:?} vs {want:?}");
        }
    }
}
