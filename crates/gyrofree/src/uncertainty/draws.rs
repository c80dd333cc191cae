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

/// A small deterministic generator of standard normal numbers (SplitMix64, Box–Muller): the
/// same record gives the same figures on every run.
struct Normal {
    state: u64,
    spare: Option<f64>,
}

impl Normal {
    fn new(seed: u64) -> Self {
        Self {
            state: seed ^ 0x9E37_79B9_7F4A_7C15,
            spare: None,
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
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u, v) = (self.uniform(), self.uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let a = std::f64::consts::TAU * v;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }

    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
}

impl Posterior {
    /// One draw of the errors of ω, α and the specific force over a record at times `t` (the
    /// estimate minus one trajectory the data allow), into the three buffers; `omega` is the
    /// estimate (for the sign branch).
    fn draw(
        &self,
        t: &[f64],
        omega: &[Vec3],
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
                    eta[j] = next + p.chol[j] * rng.vec3();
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
            OmegaPart::Walk => {
                ew.push(Vec3::zeros());
                for k in 1..n {
                    let h = t[k] - t[k - 1];
                    let prev = ew[k - 1];
                    ew.push(prev + (ea[k - 1] + ea[k]) * (0.5 * h));
                }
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
        let _ = omega;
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
/// mean shift (a peak of a noisy estimate is biased upward, and so is a peak of each draw by as
/// much: `value − (mean − value)`, never below 0), and the draws' standard deviation.
fn corrected(value: Option<f64>, drawn: &[Option<f64>]) -> (Option<f64>, Option<f64>) {
    let Some(v) = value else {
        return (None, None);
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
    ((Some((2.0 * v - mean).max(0.0))), Some(var.sqrt()))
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
    let mut got: Vec<Measures> = Vec::with_capacity(draws);
    for _ in 0..draws {
        posterior.draw(&kin.t, &kin.omega, &mut rng, (&mut ew, &mut ea, &mut ef));
        drawn.omega = kin.omega.iter().zip(&ew).map(|(w, e)| w + e).collect();
        drawn.alpha = kin.alpha.iter().zip(&ea).map(|(a, e)| a + e).collect();
        drawn.acc = kin.acc.iter().zip(&ef).map(|(a, e)| a + e).collect();
        got.push(crate::kinematics_measures(
            &drawn,
            anatomical_from_body,
            options,
        )?);
    }
    let pick = |f: fn(&Measures) -> Option<f64>| got.iter().map(f).collect::<Vec<_>>();
    let mut sd = MeasureUncertainty::default();
    (m.pla_g, sd.pla_g) = corrected(m.pla_g, &pick(|x| x.pla_g));
    (m.prv, sd.prv) = corrected(m.prv, &pick(|x| x.prv));
    (m.pra, sd.pra) = corrected(m.pra, &pick(|x| x.pra));
    (m.hic15, sd.hic15) = corrected(m.hic15, &pick(|x| x.hic15));
    (m.hic36, sd.hic36) = corrected(m.hic36, &pick(|x| x.hic36));
    (m.bric, sd.bric) = corrected(m.bric, &pick(|x| x.bric));
    (m.damage, sd.damage) = corrected(m.damage, &pick(|x| x.damage));
    Ok((m, sd))
}
