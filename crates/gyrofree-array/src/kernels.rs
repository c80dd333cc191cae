//! The crate's compute kernels and their one CPU-feature dispatcher. Each kernel is compiled for
//! the baseline target and, on x86-64, for AVX2+FMA (and the field kernel for AVX-512), and
//! chosen at run time. This leaf module holds the crate's only `unsafe`: the calls of kernels
//! compiled with target features, each after [`Isa::supported`] confirmed the CPU has them.
//!
//! - [`map_batch`]: the reconstruction mat-vec `Σₖ columns[k] · readings[s·K + k]` per sample;
//! - [`field_block`]: `max_t |P(t) X + q(t)|²` over a block of points (SoA).

use crate::theta::{Q, UNKNOWNS, p_index};

// θ's entries of P the field kernel reads (row, column), from the one layout in `theta`.
const P00: usize = p_index(0, 0);
const P01: usize = p_index(0, 1);
const P02: usize = p_index(0, 2);
const P10: usize = p_index(1, 0);
const P11: usize = p_index(1, 1);
const P12: usize = p_index(1, 2);
const P20: usize = p_index(2, 0);
const P21: usize = p_index(2, 1);
const P22: usize = p_index(2, 2);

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

#[inline(always)]
fn matvec_kernel<const FMA: bool, const N: usize, F: FnMut(&[f64; N])>(
    columns: &[[f64; N]],
    readings: &[f64],
    mut sink: F,
) {
    let k = columns.len();
    for sample in readings.chunks_exact(k) {
        let mut t = [0.0f64; N];
        for (c, &m) in columns.iter().zip(sample) {
            for i in 0..N {
                t[i] = if FMA {
                    c[i].mul_add(m, t[i])
                } else {
                    t[i] + c[i] * m
                };
            }
        }
        sink(&t);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn matvec_kernel_avx2_fma<const N: usize, F: FnMut(&[f64; N])>(
    columns: &[[f64; N]],
    readings: &[f64],
    sink: F,
) {
    matvec_kernel::<true, N, F>(columns, readings, sink);
}

/// `sink(Σₖ columns[k] · readings[s·K + k])` for every sample `s` in order (K = `columns.len()`,
/// a non-zero divisor of the length, already checked).
pub(crate) fn map_batch<const N: usize>(
    columns: &[[f64; N]],
    readings: &[f64],
    sink: impl FnMut(&[f64; N]),
) {
    #[cfg(target_arch = "x86_64")]
    if Isa::Avx2Fma.supported() {
        #[allow(unsafe_code)]
        // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only precondition of
        // calling a function compiled with those target features.
        unsafe {
            matvec_kernel_avx2_fma(columns, readings, sink);
        }
        return;
    }
    matvec_kernel::<false, N, _>(columns, readings, sink);
}

#[inline(always)]
fn field_kernel<const FMA: bool>(
    c: &[[f64; UNKNOWNS]],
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
            // f = P x + q, θ's layout from `theta` (indices are constants: no cost).
            let fx = fma(k[P00], xi, fma(k[P01], yi, fma(k[P02], zi, k[Q])));
            let fy = fma(k[P10], xi, fma(k[P11], yi, fma(k[P12], zi, k[Q + 1])));
            let fz = fma(k[P20], xi, fma(k[P21], yi, fma(k[P22], zi, k[Q + 2])));
            let m = fma(fx, fx, fma(fy, fy, fz * fz));
            let better = m > *pk;
            *pk = if better { m } else { *pk };
            *ix = if better { sf } else { *ix };
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn field_kernel_avx2(
    c: &[[f64; UNKNOWNS]],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    peak: &mut [f64],
    idx: &mut [f64],
) {
    field_kernel::<true>(c, x, y, z, peak, idx);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn field_kernel_avx512(
    c: &[[f64; UNKNOWNS]],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    peak: &mut [f64],
    idx: &mut [f64],
) {
    field_kernel::<true>(c, x, y, z, peak, idx);
}

pub(crate) fn field_block(
    isa: Isa,
    c: &[[f64; UNKNOWNS]],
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
                field_kernel_avx512(c, x, y, z, peak, idx);
            }
        }
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2Fma if Isa::Avx2Fma.supported() => {
            #[allow(unsafe_code)]
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            unsafe {
                field_kernel_avx2(c, x, y, z, peak, idx);
            }
        }
        _ => field_kernel::<false>(c, x, y, z, peak, idx),
    }
}
