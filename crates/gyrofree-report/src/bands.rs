//! The ±2 sd bands of a record with standard deviations.

use super::{AXES, ms, series};
use gyrofree::Kinematics;
use gyrofree::so3::Vec3;
use plotters::style::RGBColor;

/// A band drawn under a plot's lines: its colour and its upper and lower edges (ms, value).
pub(crate) struct Band {
    pub(crate) color: RGBColor,
    pub(crate) up: Vec<(f64, f64)>,
    pub(crate) down: Vec<(f64, f64)>,
}

impl Band {
    /// The band's outline: the upper edge forward, the lower edge back (finite points only).
    pub(crate) fn outline(&self) -> Vec<(f64, f64)> {
        self.up
            .iter()
            .copied()
            .chain(self.down.iter().rev().copied())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect()
    }
}

/// The ±2 sd band of `value` (per sample, with its sd) as upper and lower edges.
pub(crate) fn band(x: &[f64], value: &[f64], sd: &[f64]) -> (Edge, Edge) {
    let up = value.iter().zip(sd).map(|(v, s)| v + 2.0 * s);
    let down = value.iter().zip(sd).map(|(v, s)| v - 2.0 * s);
    (series(x, up), series(x, down))
}

/// The sd of `|v|` from the per-component sd (linearised: `√Σ (vᵢ/|v|)² sdᵢ²`; the largest
/// component sd where `|v| = 0`).
pub(crate) fn norm_sd(v: &Vec3, sd: &Vec3) -> f64 {
    let n = v.norm();
    if n == 0.0 {
        return sd.max();
    }
    (0..3)
        .map(|i| (v[i] / n * sd[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// One edge of a band.
pub(crate) type Edge = Vec<(f64, f64)>;

/// The ±2 sd bands of a vector series of `kin` (per axis and the resultant, in the axes'
/// colours) when `get_sd` gives its standard deviations; none otherwise.
pub(crate) fn vector_bands(
    kin: &Kinematics,
    t0: f64,
    get: &impl Fn(&Kinematics) -> &[Vec3],
    get_sd: &impl Fn(&Kinematics) -> Option<&[Vec3]>,
) -> Vec<Band> {
    let Some(sd) = get_sd(kin) else {
        return Vec::new();
    };
    let x = ms(&kin.t, t0);
    let v = get(kin);
    AXES.iter()
        .enumerate()
        .map(|(i, color)| {
            let (value, s): (Vec<f64>, Vec<f64>) = v
                .iter()
                .zip(sd)
                .map(|(w, e)| {
                    if i < 3 {
                        (w[i], e[i])
                    } else {
                        (w.norm(), norm_sd(w, e))
                    }
                })
                .unzip();
            let (up, down) = band(&x, &value, &s);
            Band {
                color: *color,
                up,
                down,
            }
        })
        .collect()
}

/// The ±2 sd band of the resultant specific force of `kin` in units of `unit` (m/s²), when it
/// has standard deviations.
pub(crate) fn acc_band(kin: &Kinematics, t0: f64, unit: f64, color: RGBColor) -> Option<Band> {
    let sd = kin.sd.as_ref()?;
    let x = ms(&kin.t, t0);
    let (value, s): (Vec<f64>, Vec<f64>) = kin
        .acc
        .iter()
        .zip(&sd.acc)
        .map(|(a, e)| (a.norm() / unit, norm_sd(a, e) / unit))
        .unzip();
    let (up, down) = band(&x, &value, &s);
    Some(Band { color, up, down })
}
