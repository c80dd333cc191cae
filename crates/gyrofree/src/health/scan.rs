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

/// The scan's buffers, reused from record to record.
#[derive(Debug, Clone, Default)]
pub(crate) struct ScanWork {
    sum: Vec<f64>,
    count: Vec<usize>,
    tsum: Vec<f64>,
    fsum: Vec<f64>,
    mean: Vec<f64>,
    /// Per window length (1, 2, 4, …), its threshold, for `key`.
    thresholds: Vec<f64>,
    /// (degrees of freedom, examined samples, false-alarm chance's bits) of `thresholds`.
    key: (usize, usize, u64),
}

/// The window starts of length `w` over `m` samples: every half window, and one ending at the
/// last sample when the grid does not.
fn starts(m: usize, w: usize) -> impl Iterator<Item = usize> {
    let step = (w / 2).max(1);
    (0..)
        .map(move |i| i * step)
        .take_while(move |&a| a + w <= m)
        .chain((!(m - w).is_multiple_of(step)).then_some(m - w))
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
    let ScanWork {
        sum,
        count,
        tsum,
        fsum,
        mean,
        thresholds,
        key,
    } = work;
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
        for c in 0..width {
            next[c] = prev[c] + if on { row[c] - mean[c] } else { 0.0 };
        }
        count[j + 1] = count[j] + usize::from(on);
        tsum[j + 1] = tsum[j] + if on { tol[j] } else { 0.0 };
        fsum[j + 1] = fsum[j] + if on { factor[j] } else { 0.0 };
    }
    let scales = (usize::BITS - m.leading_zeros()) as usize;
    if *key != (dof, m, alpha.to_bits()) {
        thresholds.clear();
        let per_scale = alpha / scales as f64;
        for i in 0..scales {
            let n = starts(m, 1 << i).count().max(1);
            thresholds.push(chi2_quantile(dof, per_scale / n as f64));
        }
        *key = (dof, m, alpha.to_bits());
    }
    // Squared figures (a square root only for the record's largest).
    let mut best2 = -1.0;
    let tolerant = tsum[m] > 0.0;
    for (i, &c) in thresholds.iter().enumerate() {
        let w = 1usize << i;
        let v_full = corr.window_variance(w);
        // Figure² = excess² / (v c), v = v_full · (the window's summed factors) / w.
        let scale = w as f64 / (v_full * c);
        for a in starts(m, w) {
            let b = a + w;
            if count[b] == count[a] {
                continue;
            }
            let (sa, sb) = (
                &sum[a * width..(a + 1) * width],
                &sum[b * width..(b + 1) * width],
            );
            let s2: f64 = sa.iter().zip(sb).map(|(x, y)| (y - x) * (y - x)).sum();
            let excess2 = if tolerant {
                let e = (s2.sqrt() - (tsum[b] - tsum[a])).max(0.0);
                e * e
            } else {
                s2
            };
            // The window's own variance: its tested share of a full window's, each sample's
            // raised by its end factor (a filter's padding leaves more noise at the ends).
            let f2 = excess2 * scale / (fsum[b] - fsum[a]);
            if f2 > best2 {
                best2 = f2;
                out.worst = (a, b);
            }
            if let Some(q) = per_sample.as_deref_mut() {
                let f = f2.sqrt();
                for x in &mut q[a..b] {
                    *x = x.max(f);
                }
            }
        }
    }
    let best = if best2 >= 0.0 { best2.sqrt() } else { -1.0 };
    out.figure = best.max(0.0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
                &p, dim, dim, &include, &tol, &f, &white, 1e-2, None, &mut work,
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
            &p, dim, dim, &include, &tol, &f, &white, 1e-4, None, &mut work,
        );
        assert!(s.figure > 1.5, "{} {:?}", s.figure, s.worst);
        assert!(s.worst.0 >= m / 4 && s.worst.1 <= m, "{:?}", s.worst);
    }
}
