//! The acceleration field over many body points for a whole record (THEORY eq. 1):
//!
//! ```text
//! f*(X, t) = P(t) X + q(t)          (specific force; with q → q + Qᵀg, the acceleration)
//! peak(X)  = maxₜ |f*(X, t)|,  t_peak(X) = its first time
//! ```
//!
//! Points are stored as separate x, y, z arrays and processed in cache-sized blocks, blocks in
//! parallel (rayon); for each block every sample is applied to every point of the block, in a loop
//! the compiler vectorises. The kernel is compiled for the baseline target, for AVX2+FMA and for
//! AVX-512 and chosen at run time. Memory is O(points + samples), never points × samples.

use crate::AccelerationField;
use gyrofree_so3::Vec3;
use rayon::prelude::*;

/// Points per block (x, y, z, peak², index: 40 bytes a point → 80 KB a block, L2-resident).
pub const BLOCK: usize = 2048;

/// Instruction set used by the field kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Baseline target (SSE2 on x86-64).
    Baseline,
    /// AVX2 with FMA.
    Avx2Fma,
    /// AVX-512 (F).
    Avx512,
}

impl Isa {
    /// The best instruction set this CPU supports.
    #[must_use]
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Self::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Self::Avx2Fma;
            }
        }
        Self::Baseline
    }

    /// Whether this CPU can run the instruction set.
    #[must_use]
    pub fn supported(self) -> bool {
        match self {
            Self::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2Fma => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// Body points in structure-of-arrays layout.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Points {
    /// x coordinates, m.
    pub x: Vec<f64>,
    /// y coordinates, m.
    pub y: Vec<f64>,
    /// z coordinates, m.
    pub z: Vec<f64>,
}

impl Points {
    /// From a list of positions.
    #[must_use]
    pub fn from_vecs(p: &[Vec3]) -> Self {
        Self {
            x: p.iter().map(|v| v.x).collect(),
            y: p.iter().map(|v| v.y).collect(),
            z: p.iter().map(|v| v.z).collect(),
        }
    }

    /// Number of points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// `true` when there is no point.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Peak magnitude of the field at every point and the sample time of the peak.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakField {
    /// `maxₜ |f*(X, t)|` per point (m/s²).
    pub peak: Vec<f64>,
    /// The time of that peak (the first sample attaining it), s.
    pub t_peak: Vec<f64>,
}

/// Per-sample coefficients, flattened: P by columns then q (12 values).
fn coefficients(samples: &[AccelerationField]) -> Vec<[f64; 12]> {
    samples
        .iter()
        .map(|f| {
            let p = f.p;
            [
                p[(0, 0)],
                p[(1, 0)],
                p[(2, 0)],
                p[(0, 1)],
                p[(1, 1)],
                p[(2, 1)],
                p[(0, 2)],
                p[(1, 2)],
                p[(2, 2)],
                f.q.x,
                f.q.y,
                f.q.z,
            ]
        })
        .collect()
}

#[inline(always)]
fn kernel<const FMA: bool>(
    c: &[[f64; 12]],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    peak: &mut [f64],
    idx: &mut [f64],
) {
    let fma = |a: f64, b: f64, acc: f64| if FMA { a.mul_add(b, acc) } else { a * b + acc };
    let n = x.len();
    let (y, z, peak, idx) = (&y[..n], &z[..n], &mut peak[..n], &mut idx[..n]);
    for (s, k) in c.iter().enumerate() {
        let sf = s as f64;
        // Equal-length slices zipped: no bounds checks, so the loop vectorises.
        for ((((&xi, &yi), &zi), pk), ix) in x
            .iter()
            .zip(y)
            .zip(z)
            .zip(peak.iter_mut())
            .zip(idx.iter_mut())
        {
            let fx = fma(k[0], xi, fma(k[3], yi, fma(k[6], zi, k[9])));
            let fy = fma(k[1], xi, fma(k[4], yi, fma(k[7], zi, k[10])));
            let fz = fma(k[2], xi, fma(k[5], yi, fma(k[8], zi, k[11])));
            let m = fma(fx, fx, fma(fy, fy, fz * fz));
            let better = m > *pk;
            *pk = if better { m } else { *pk };
            *ix = if better { sf } else { *ix };
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn kernel_avx2(
    c: &[[f64; 12]],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    peak: &mut [f64],
    idx: &mut [f64],
) {
    kernel::<true>(c, x, y, z, peak, idx);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn kernel_avx512(
    c: &[[f64; 12]],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    peak: &mut [f64],
    idx: &mut [f64],
) {
    kernel::<true>(c, x, y, z, peak, idx);
}

fn run_block(
    isa: Isa,
    c: &[[f64; 12]],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    peak: &mut [f64],
    idx: &mut [f64],
) {
    match isa {
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 if Isa::Avx512.supported() => {
            #[allow(unsafe_code)]
            // SAFETY: the CPU supports AVX-512F, AVX2 and FMA (checked just above).
            unsafe {
                kernel_avx512(c, x, y, z, peak, idx);
            }
        }
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2Fma if Isa::Avx2Fma.supported() => {
            #[allow(unsafe_code)]
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            unsafe {
                kernel_avx2(c, x, y, z, peak, idx);
            }
        }
        _ => kernel::<false>(c, x, y, z, peak, idx),
    }
}

/// The peak of `|P(t) X + q(t)|` over the record at every point, with its time, using the best
/// instruction set of this CPU and every core.
///
/// `samples[k]` is the field at time `t[k]`. With no sample, peaks are 0 at `t = 0`.
///
/// # Examples
/// ```
/// use gyrofree_array::{field::{peak_field, Points}, AccelerationField};
/// use gyrofree_so3::{hat_squared, Vec3};
/// // Spinning at 10 rad/s about z: |f| = ω² r.
/// let f = AccelerationField { p: hat_squared(&Vec3::new(0.0, 0.0, 10.0)), q: Vec3::zeros() };
/// let pts = Points::from_vecs(&[Vec3::new(0.05, 0.0, 0.3)]);
/// let out = peak_field(&pts, &[f, f], &[0.0, 0.001]);
/// assert!((out.peak[0] - 100.0 * 0.05).abs() < 1e-12);
/// ```
#[must_use]
pub fn peak_field(points: &Points, samples: &[AccelerationField], t: &[f64]) -> PeakField {
    peak_field_with(points, samples, t, Isa::detect(), true)
}

/// One block of points: (((x, y), z), peak², sample index).
type Block<'a> = (
    (((&'a [f64], &'a [f64]), &'a [f64]), &'a mut [f64]),
    &'a mut [f64],
);

/// [`peak_field`] with a chosen instruction set (falls back to the baseline when the CPU lacks it)
/// and optionally on one thread (for measurements).
#[must_use]
pub fn peak_field_with(
    points: &Points,
    samples: &[AccelerationField],
    t: &[f64],
    isa: Isa,
    parallel: bool,
) -> PeakField {
    let n = points.len();
    let c = coefficients(samples);
    let mut peak = vec![-1.0; n];
    let mut idx = vec![0.0; n];
    let work = |((((x, y), z), pk), ix): Block<'_>| {
        run_block(isa, &c, x, y, z, pk, ix);
    };
    let blocks = points
        .x
        .chunks(BLOCK)
        .zip(points.y.chunks(BLOCK))
        .zip(points.z.chunks(BLOCK))
        .zip(peak.chunks_mut(BLOCK))
        .zip(idx.chunks_mut(BLOCK));
    if parallel {
        blocks.par_bridge().for_each(work);
    } else {
        blocks.for_each(work);
    }
    PeakField {
        peak: peak.iter().map(|m| m.max(0.0).sqrt()).collect(),
        t_peak: idx
            .iter()
            .map(|&k| t.get(k as usize).copied().unwrap_or(0.0))
            .collect(),
    }
}

/// The field's time history at a few points: `out[p][k] = P(t_k) X_p + q(t_k)`.
#[must_use]
pub fn history(points: &[Vec3], samples: &[AccelerationField]) -> Vec<Vec<Vec3>> {
    points
        .iter()
        .map(|x| samples.iter().map(|f| f.at(x)).collect())
        .collect()
}
