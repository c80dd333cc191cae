//! The weighted least squares of the fault models ([`super::identify`]): one bias per channel
//! absorbed, the parameters' covariance from the residual's variance and its correlation over
//! time, and the cubic shift of a series by a fraction of a sample (the delay's model).

use nalgebra::{DMatrix, DVector};

/// The readings of the sensor's channels less the prediction, per channel and sample, with a
/// design of `p` columns; the fit with one bias per channel (each channel's mean removed), its
/// χ² (weights 1/σ²) and the parameters' covariance from the residual's variance and its
/// correlation over time.
pub(super) fn least_squares(
    y: &[Vec<f64>],
    design: &[Vec<Vec<f64>>],
    w: &[f64],
    include: &[bool],
    p: usize,
) -> (Vec<f64>, f64, Vec<f64>) {
    let centred = |v: &[f64]| -> Vec<f64> {
        let n = include.iter().filter(|&&x| x).count().max(1) as f64;
        let mean = v
            .iter()
            .zip(include)
            .filter(|x| *x.1)
            .map(|x| x.0)
            .sum::<f64>()
            / n;
        v.iter()
            .zip(include)
            .map(|(x, &on)| if on { x - mean } else { 0.0 })
            .collect()
    };
    let yc: Vec<Vec<f64>> = y.iter().map(|v| centred(v)).collect();
    let jc: Vec<Vec<Vec<f64>>> = design
        .iter()
        .map(|cols| cols.iter().map(|v| centred(v)).collect())
        .collect();
    let mut ata = DMatrix::<f64>::zeros(p, p);
    let mut atb = DVector::<f64>::zeros(p);
    for (c, yv) in yc.iter().enumerate() {
        for j in 0..yv.len() {
            for a in 0..p {
                let ja = jc[c][a][j];
                atb[a] += w[c] * ja * yv[j];
                for b in 0..p {
                    ata[(a, b)] += w[c] * ja * jc[c][b][j];
                }
            }
        }
    }
    let sol = if p == 0 {
        DVector::zeros(0)
    } else {
        super::gram_pseudo_inverse(ata.clone(), 1e-12)
            .map_or_else(|| DVector::zeros(p), |inv| inv * &atb)
    };
    let mut chi2 = 0.0;
    let mut resid: Vec<Vec<f64>> = Vec::with_capacity(yc.len());
    for (c, yv) in yc.iter().enumerate() {
        let r: Vec<f64> = (0..yv.len())
            .map(|j| {
                let fit: f64 = (0..p).map(|a| jc[c][a][j] * sol[a]).sum();
                (yv[j] - fit) * w[c].sqrt()
            })
            .collect();
        chi2 += r.iter().map(|x| x * x).sum::<f64>();
        resid.push(r);
    }
    let n: usize = include.iter().filter(|&&x| x).count() * y.len();
    let dof = n.saturating_sub(p + y.len()).max(1) as f64;
    let scale = (chi2 / dof) * correlation_inflation(&resid, include);
    let cov = if p == 0 {
        Vec::new()
    } else {
        super::gram_pseudo_inverse(ata, 1e-12).map_or_else(
            || vec![f64::INFINITY; p * p],
            |inv| inv.iter().map(|x| x * scale).collect(),
        )
    };
    (sol.iter().copied().collect(), chi2, cov)
}

/// `1 + 2 Σ ρ_l` of residuals pooled over channels (Bartlett-weighted, up to lag 200 or where
/// ρ falls below 0.05): how much more a sum of them varies than independent samples would.
fn correlation_inflation(resid: &[Vec<f64>], include: &[bool]) -> f64 {
    let lag_sum = |l: usize| -> f64 {
        resid
            .iter()
            .map(|r| {
                (l..r.len())
                    .filter(|&j| include[j] && include[j - l])
                    .map(|j| r[j] * r[j - l])
                    .sum::<f64>()
            })
            .sum()
    };
    let r0 = lag_sum(0);
    if r0 <= 0.0 {
        return 1.0;
    }
    let max_lag = 200.min(include.len() / 4);
    let mut total = 1.0;
    for l in 1..max_lag {
        let rho = lag_sum(l) / r0;
        if rho < 0.05 {
            break;
        }
        total += 2.0 * rho * (1.0 - l as f64 / max_lag as f64);
    }
    total.max(1.0)
}

/// `v` (uniformly sampled) delayed by `shift` samples: `v(j − shift)` by the cubic through the
/// four nearest samples (exact for a cubic), the ends held — [`inside_shift`] says which
/// samples need no held end.
pub(super) fn shifted(v: &[f64], shift: f64) -> Vec<f64> {
    let n = v.len();
    if n == 0 {
        return Vec::new();
    }
    let at = |i: isize| v[i.clamp(0, n as isize - 1) as usize];
    (0..n)
        .map(|j| {
            let x = j as f64 - shift;
            let i = x.floor();
            let f = x - i;
            let i = i as isize;
            let w0 = -f * (f - 1.0) * (f - 2.0) / 6.0;
            let w1 = (f + 1.0) * (f - 1.0) * (f - 2.0) / 2.0;
            let w2 = -(f + 1.0) * f * (f - 2.0) / 2.0;
            let w3 = (f + 1.0) * f * (f - 1.0) / 6.0;
            w0 * at(i - 1) + w1 * at(i) + w2 * at(i + 1) + w3 * at(i + 2)
        })
        .collect()
}

/// Whether sample `j` of `n` delayed by `shift` samples is interpolated from samples that exist.
pub(super) fn inside_shift(j: usize, n: usize, shift: f64) -> bool {
    let x = j as f64 - shift;
    x.floor() >= 1.0 && x.floor() + 2.0 <= (n as f64) - 1.0
}
