//! The batch mat-vec kernel, compiled twice: for the baseline target and, on x86-64, for AVX2+FMA,
//! chosen at run time. This module holds the crate's only `unsafe`: the call of the AVX2 kernel
//! after the CPU was checked to have those features.

use crate::AccelerationField;
use crate::reconstruct::UNKNOWNS;

#[inline(always)]
fn kernel<const FMA: bool, F: FnMut(&[f64; UNKNOWNS])>(
    columns: &[[f64; UNKNOWNS]],
    readings: &[f64],
    mut sink: F,
) {
    let k = columns.len();
    for sample in readings.chunks_exact(k) {
        let mut t = [0.0f64; UNKNOWNS];
        for (c, &m) in columns.iter().zip(sample) {
            for i in 0..UNKNOWNS {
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
fn kernel_avx2_fma<F: FnMut(&[f64; UNKNOWNS])>(
    columns: &[[f64; UNKNOWNS]],
    readings: &[f64],
    sink: F,
) {
    kernel::<true, F>(columns, readings, sink);
}

/// `sink(Σₖ columns[k] · readings[s·K + k])` for every sample `s` in order (K = `columns.len()`,
/// a non-zero divisor of the length, already checked).
pub(crate) fn map_batch(
    columns: &[[f64; UNKNOWNS]],
    readings: &[f64],
    sink: impl FnMut(&[f64; UNKNOWNS]),
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        #[allow(unsafe_code)]
        // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only precondition of
        // calling a function compiled with those target features.
        unsafe {
            kernel_avx2_fma(columns, readings, sink);
        }
        return;
    }
    kernel::<false, _>(columns, readings, sink);
}

/// `out[s] = from_theta(Σₖ columns[k] · readings[s·K + k])`, lengths already checked.
pub(crate) fn reconstruct_batch(
    columns: &[[f64; UNKNOWNS]],
    readings: &[f64],
    out: &mut [AccelerationField],
) {
    let mut o = out.iter_mut();
    map_batch(columns, readings, |t| {
        if let Some(o) = o.next() {
            *o = AccelerationField::from_theta(t);
        }
    });
}
