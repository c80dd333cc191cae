//! `gyrofree.design`: the array `gyrofree design` writes and the figures it prints
//! (FORMATS.md "Array design").

use crate::{PyArrayGeometry, input_error};
use gyrofree::design::{DesignMotion, Kind, RateSensor, Request, Surface};
use gyrofree::so3::Vec3;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// The gyroscope of `rate_sensor=True` (as the command line's): noise and bias prior, rad/s.
const RATE_NOISE: f64 = 0.017;
const RATE_BIAS_SD: f64 = 0.05;

/// Places the sensors on `surface` (a mesh or point file) or on `points` (M × 3, row-major);
/// the array and the figures as JSON text. Raises InputError with the reason.
#[pyfunction]
#[pyo3(signature = (surface, points, triads, single, rate_sensor, motion, noise, rate, unit_m, start, min_spacing_mm, reference_point, seed))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn _design(
    py: Python<'_>,
    surface: Option<PathBuf>,
    points: Vec<f64>,
    triads: Option<usize>,
    single: Option<usize>,
    rate_sensor: bool,
    motion: Vec<String>,
    noise: f64,
    rate: Option<f64>,
    unit_m: f64,
    start: Option<&PyArrayGeometry>,
    min_spacing_mm: f64,
    reference_point: Option<[f64; 3]>,
    seed: u64,
) -> PyResult<(PyArrayGeometry, String)> {
    let kind = match (triads, single) {
        (Some(n), None) => Kind::Triads(n),
        (None, Some(n)) => Kind::Single(n),
        _ => return Err(input_error("design: give one of triads= and single=")),
    };
    if !(min_spacing_mm.is_finite() && min_spacing_mm >= 0.0) {
        return Err(input_error(format!(
            "design: min_spacing {min_spacing_mm} must be a distance of 0 mm or more"
        )));
    }
    if let Some(r) = rate
        && !(r.is_finite() && r > 0.0)
    {
        return Err(input_error(format!(
            "design: rate {r} must be a positive rate in Hz"
        )));
    }
    let start = start.map(|a| a.geometry.clone());
    let result = py.detach(|| -> Result<_, String> {
        let (name, (triangles, pts)) = match &surface {
            Some(path) => {
                let mesh = gyrofree_mesh::read_mesh(path).map_err(|e| e.to_string())?;
                let parts = mesh
                    .surface(unit_m)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                (path.display().to_string(), parts)
            }
            None => (
                "points".to_string(),
                (
                    Vec::new(),
                    points
                        .chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2]) * unit_m)
                        .collect(),
                ),
            ),
        };
        let surf = Surface::new(triangles, pts).map_err(|e| format!("{name}: {e}"))?;
        let motions = motions(&motion, rate)?;
        let req = Request {
            surface: &surf,
            kind,
            rate_sensor: rate_sensor.then_some(RateSensor {
                noise: RATE_NOISE,
                bias_sd: RATE_BIAS_SD,
            }),
            motions: &motions,
            noise,
            start: start.as_ref(),
            min_spacing: min_spacing_mm * 1e-3,
            reference_point: reference_point
                .map_or_else(Vec3::zeros, |p| Vec3::new(p[0], p[1], p[2]) * unit_m),
            seed,
        };
        let d = gyrofree::design::design(&req).map_err(|e| format!("{name}: {e}"))?;
        let figures = serde_json::to_string(&d.figures()).map_err(|e| e.to_string())?;
        Ok((d.array, figures))
    });
    let (geometry, figures) = result.map_err(input_error)?;
    Ok((PyArrayGeometry { geometry }, figures))
}

/// The motions: `demo` (the built-in impact about each body axis) or scenario files.
fn motions(names: &[String], rate: Option<f64>) -> Result<Vec<DesignMotion>, String> {
    let demo = ["demo".to_string()];
    let names = if names.is_empty() { &demo[..] } else { names };
    let mut out = Vec::new();
    for name in names {
        let is_demo = name == "demo";
        let mut scenario = if is_demo {
            gyrofree_io::builtin::scenario()
        } else {
            gyrofree_io::read_scenario(Path::new(name)).map_err(|e| e.to_string())?
        };
        if let Some(r) = rate {
            scenario.sample_rate = r;
        }
        let tr = gyrofree::sim::simulate(&scenario).map_err(|e| format!("{name}: {e}"))?;
        let m = DesignMotion::from_trajectory(&tr);
        if is_demo {
            out.extend(m.about_each_axis());
        } else {
            out.push(m);
        }
    }
    Ok(out)
}
