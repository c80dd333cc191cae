//! How well an estimate's error bars cover a truth: per axis, the share of samples whose true
//! value lies within 2 sd of the estimate, and the median sd over the median |error| (a
//! Gaussian error's is 1.48: larger, the figure is conservative; smaller, it is too narrow).

use gyrofree_so3::Vec3;

/// The tally of estimates, their sds and the truth, sample by sample.
#[derive(Debug, Clone, Default)]
pub struct Coverage {
    inside: [usize; 3],
    total: usize,
    /// Per axis, the sum of (error / sd)² and the samples with sd > 0 it ran over.
    z2: [f64; 3],
    z_samples: [usize; 3],
    sd: Vec<f64>,
    err: Vec<f64>,
}

impl Coverage {
    /// Adds the samples of one series: its estimates, their sds and the truth (zipped: the
    /// shortest sets the count).
    pub fn add(&mut self, est: &[Vec3], sd: &[Vec3], truth: &[Vec3]) {
        for ((e, s), t) in est.iter().zip(sd).zip(truth) {
            for a in 0..3 {
                let d = (e[a] - t[a]).abs();
                self.inside[a] += usize::from(d <= 2.0 * s[a]);
                if s[a] > 0.0 {
                    self.z2[a] += (d / s[a]).powi(2);
                    self.z_samples[a] += 1;
                }
                self.sd.push(s[a]);
                self.err.push(d);
            }
            self.total += 1;
        }
    }

    /// Per axis, the share of samples within 2 sd (0 with none).
    #[must_use]
    pub fn shares(&self) -> [f64; 3] {
        self.inside.map(|i| i as f64 / self.total.max(1) as f64)
    }

    /// Per axis, the root mean square of error over sd (samples with sd > 0; NaN with none): 1
    /// for a figure that is the error's true standard deviation, whatever its distribution.
    #[must_use]
    pub fn rms_z(&self) -> [f64; 3] {
        std::array::from_fn(|a| (self.z2[a] / self.z_samples[a] as f64).sqrt())
    }

    /// The median sd over the median |error| of every sample and axis (NaN with none).
    #[must_use]
    pub fn ratio(&self) -> f64 {
        median(self.sd.clone()) / median(self.err.clone())
    }

    /// The samples added.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.total
    }
}

/// The upper median of `v` (NaN when empty).
#[must_use]
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Errors of 1 with sds of 1 and 0.4: within 2 sd on every sample and on none.
    #[test]
    fn shares_and_ratio_count_what_they_say() {
        let mut c = Coverage::default();
        let est = [Vec3::new(1.0, 1.0, 1.0); 4];
        let truth = [Vec3::zeros(); 4];
        c.add(&est, &[Vec3::new(1.0, 0.4, 1.0); 4], &truth);
        assert_eq!(c.shares(), [1.0, 0.0, 1.0]);
        assert_eq!(c.samples(), 4);
        assert!((c.ratio() - 1.0).abs() < 1e-15);
        assert_eq!(c.rms_z(), [1.0, 2.5, 1.0]);
        assert!(Coverage::default().ratio().is_nan());
        assert!(Coverage::default().rms_z().iter().all(|z| z.is_nan()));
    }
}
