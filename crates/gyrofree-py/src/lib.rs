//! The native part of the `gyrofree` Python package (`gyrofree._gyrofree`). The Python layer
//! (`python/gyrofree/__init__.py`) turns any array numpy can give into contiguous float64 (a
//! copy only when needed) and wraps the results; everything here runs the command line's code
//! path, so the numbers are the same bit for bit. Errors are `gyrofree.InputError` (a
//! `ValueError`) with the library's one-line messages; the GIL is released while records are
//! processed.

use gyrofree::array::ArrayGeometry;
use gyrofree::metrics::choice::Choice;
use gyrofree::metrics::filter::{Cfc, Padding, filter};
use gyrofree::metrics::{BricConstants, DamageConvention, MeasureOptions};
use gyrofree::record::Readings;
use gyrofree::record::SampleTimes;
use gyrofree::so3::{Mat3, Vec3};
use gyrofree::{Kinematics, Method, Options, Pipeline, Reconstruction};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

mod check;
mod design;
mod export;

create_exception!(
    _gyrofree,
    InputError,
    PyValueError,
    "Bad input: a file, an array, a record or an option gyrofree cannot use (the message names it)."
);

fn input_error(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

/// An accelerometer array (the array file of FORMATS.md), validated, in SI units.
#[pyclass(name = "Array", module = "gyrofree", frozen)]
struct PyArrayGeometry {
    geometry: ArrayGeometry,
}

#[pymethods]
impl PyArrayGeometry {
    /// Reads an array file (JSON). Raises InputError naming the file, line and field.
    #[staticmethod]
    fn from_json(path: PathBuf) -> PyResult<Self> {
        let geometry = gyrofree_io::read_array(&path).map_err(input_error)?;
        Ok(Self { geometry })
    }

    /// An array from a dict with the fields of an array file (as `json.load` gives them).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !d.is_instance_of::<PyDict>() {
            return Err(input_error(format!(
                "Array.from_dict needs a dict, got {}",
                d.get_type().name()?
            )));
        }
        let text: String = d
            .py()
            .import("json")?
            .call_method1("dumps", (d,))
            .map_err(|e| input_error(format!("array dict: {e}")))?
            .extract()?;
        Self::from_json_text(&text, "array dict")
    }

    /// The array of an array file's JSON text (`name` is used in messages).
    #[staticmethod]
    #[pyo3(signature = (text, name = "array"))]
    fn from_json_text(text: &str, name: &str) -> PyResult<Self> {
        let geometry =
            gyrofree_io::array_from_str(text, std::path::Path::new(name)).map_err(input_error)?;
        Ok(Self { geometry })
    }

    /// The data-file column of each channel, in channel order (the columns of `m`): the
    /// accelerometer channels, then the angular-rate channels.
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.geometry
            .columns()
            .into_iter()
            .chain(self.geometry.rate_columns())
            .map(str::to_owned)
            .collect()
    }

    /// The data-file columns of the angular-rate channels (the last columns of `m`).
    #[getter]
    fn rate_channels(&self) -> Vec<String> {
        self.geometry
            .rate_columns()
            .into_iter()
            .map(str::to_owned)
            .collect()
    }

    /// The array's rate unit in rad/s (1 for rad/s, π/180 for deg/s): `m`'s rate columns are in
    /// that unit.
    #[getter]
    fn rate_scale(&self) -> f64 {
        self.geometry.rate_scale()
    }

    /// Where the specific force is reported, body frame, m.
    #[getter]
    fn reference_point(&self) -> [f64; 3] {
        self.geometry.reference_point().into()
    }

    /// The array's name.
    #[getter]
    fn name(&self) -> String {
        self.geometry.name().to_owned()
    }

    /// The array's acceleration unit in m/s² (1 for m/s², 9.80665 for g): `m` is in that unit.
    #[getter]
    fn acceleration_scale(&self) -> f64 {
        self.geometry.acceleration_scale()
    }

    /// The rotation (rows) from the body frame to the SAE J211 head frame.
    #[getter]
    fn anatomical_from_body(&self) -> [[f64; 3]; 3] {
        let m = self.geometry.anatomical_from_body();
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }

    /// Writes the array as an array file (JSON) at `path`, atomically (as `calibrate --out`
    /// does). Raises InputError naming the file.
    fn to_json(&self, path: PathBuf) -> PyResult<()> {
        gyrofree_io::write_array(&path, &self.geometry).map_err(input_error)
    }

    /// The array file's JSON text.
    fn to_json_text(&self) -> String {
        gyrofree_io::array_to_string(&self.geometry)
    }

    fn __len__(&self) -> usize {
        self.geometry.len() + self.geometry.rate_channels().len()
    }

    fn __repr__(&self) -> String {
        format!(
            "gyrofree.Array({:?}, {} channels)",
            self.geometry.name(),
            self.geometry.len()
        )
    }
}

fn vec3_array<'py>(py: Python<'py>, v: &[Vec3]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = v.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([v.len(), 3])?
        .into_any())
}

fn parse_cfc(n: Option<u32>) -> PyResult<Option<Cfc>> {
    n.map(|n| Cfc::from_number(n).map_err(input_error))
        .transpose()
}

/// A named choice as the command line parses it, the message naming the keyword argument.
fn parse_choice<T: Choice>(keyword: &str, name: &str) -> PyResult<T> {
    T::from_name(name).map_err(|e| input_error(format!("{keyword}: {e}")))
}

fn parse_padding(p: &str) -> PyResult<Padding> {
    parse_choice("padding", p)
}

/// Checks a record from numpy: shapes (the accelerometer channels, then the rate channels),
/// times, finite readings.
fn check_record(geometry: &ArrayGeometry, t: &[f64], shape: &[usize], m: &[f64]) -> PyResult<()> {
    let (ka, kr) = (geometry.len(), geometry.rate_channels().len());
    let k = ka + kr;
    if shape.len() != 2 || shape[1] != k {
        let rates = if kr > 0 {
            format!(" ({ka} accelerometer channels, then {kr} rate channels)")
        } else {
            String::new()
        };
        return Err(input_error(format!(
            "m has shape {shape:?}: the array has {k} channels{rates}, so m must be (N, {k}) in the order of Array.channels"
        )));
    }
    if shape[0] != t.len() {
        return Err(input_error(format!(
            "t has {} samples, m {}",
            t.len(),
            shape[0]
        )));
    }
    SampleTimes::new(t).map_err(|e| input_error(format!("t: {e}")))?;
    if let Some(i) = m.iter().position(|x| !x.is_finite()) {
        let (s, c) = (i / k, i % k);
        let column = if c < ka {
            &geometry.channels()[c].column
        } else {
            &geometry.rate_channels()[c - ka].column
        };
        return Err(input_error(format!(
            "m: sample {} (t = {} s), channel {} ({:?}): the reading {} is not finite",
            s + 1,
            gyrofree::record::describe_time(t[s]),
            c,
            column,
            m[i]
        )));
    }
    Ok(())
}

/// A record from numpy in SI: `m`'s accelerometer columns times the acceleration unit, its rate
/// columns (after them) times the rate unit.
fn readings_from(geometry: &ArrayGeometry, t: &[f64], m: &[f64]) -> Result<Readings, String> {
    let (ka, kr) = (geometry.len(), geometry.rate_channels().len());
    let (sa, sr) = (geometry.acceleration_scale(), geometry.rate_scale());
    let mut values = Vec::with_capacity(t.len() * ka);
    let mut rates = Vec::with_capacity(t.len() * kr);
    for row in m.chunks_exact((ka + kr).max(1)) {
        values.extend(row[..ka].iter().map(|v| v * sa));
        rates.extend(row[ka..].iter().map(|v| v * sr));
    }
    Readings::new(t.to_vec(), values, ka)
        .and_then(|r| r.with_rates(rates, kr))
        .map_err(|e| format!("m: {e}"))
}

/// Sample-major SI readings back in the array file's units, the rate channels after the
/// accelerometers: what `read_data` and `simulate` give Python.
fn file_units(geometry: &ArrayGeometry, r: &Readings) -> Vec<f64> {
    let (ka, kr) = (r.channels(), r.rate_channels());
    let (sa, sr) = (geometry.acceleration_scale(), geometry.rate_scale());
    let mut out = Vec::with_capacity(r.len() * (ka + kr));
    for s in 0..r.len() {
        out.extend(r.values()[s * ka..(s + 1) * ka].iter().map(|v| v / sa));
        out.extend(r.rates()[s * kr..(s + 1) * kr].iter().map(|v| v / sr));
    }
    out
}

/// What `reconstruct` computes, before it becomes Python objects.
struct Reconstructed {
    kin: Reconstruction,
    warnings: Vec<String>,
    /// `None` for an array whose rate sensors give ω (no accelerometer field to condition).
    condition: Option<f64>,
    alpha_noise_gain: Option<[f64; 3]>,
    specific_force_noise_gain: Option<[f64; 3]>,
}

#[allow(clippy::too_many_arguments)]
fn reconstruct_native(
    geometry: &ArrayGeometry,
    t: &[f64],
    m: &[f64],
    method: Method,
    omega0: Option<[f64; 3]>,
    (input_cfc, cfc, output_cfc): (Option<Cfc>, Option<Cfc>, Option<Cfc>),
    padding: Padding,
    (quality, uncertainty): (bool, bool),
) -> Result<Reconstructed, String> {
    let options = Options::asked(method, omega0.map(Vec3::from), quality, uncertainty);
    let mut pipeline = Pipeline::new(geometry, options).map_err(|e| e.to_string())?;
    let r = pipeline.reconstructor();
    let (condition, gain) = (r.map(|r| r.condition()), r.map(|r| r.noise_gain()));
    let mut warnings: Vec<String> = r
        .and_then(|r| r.conditioning_warning())
        .into_iter()
        .collect();
    // The readings in SI (the array's unit applies to m), as the data reader gives them.
    let scale = geometry.acceleration_scale();
    let no_rates = geometry.rate_channels().is_empty();
    let plain = input_cfc.is_none() && cfc.is_none() && output_cfc.is_none();
    let kin = if plain && scale == 1.0 && no_rates {
        // Nothing to filter, convert or split: the readings borrowed from numpy, no copy.
        pipeline
            .run_borrowed(t, m, &[])
            .map_err(|e| e.to_string())?
    } else {
        let mut readings = readings_from(geometry, t, m)?;
        if let Some(c) = input_cfc {
            readings.set_filters(vec![c.number()]);
        }
        let (kin, filters) = pipeline
            .run_filtered(readings, cfc, output_cfc, padding)
            .map_err(|e| e.to_string())?;
        warnings.extend(filters.iter().map(ToString::to_string));
        kin
    };
    warnings.extend(kin.diagnostics.warnings.iter().cloned());
    Ok(Reconstructed {
        kin,
        warnings,
        condition,
        alpha_noise_gain: gain.as_ref().map(|g| g.alpha.into()),
        specific_force_noise_gain: gain.map(|g| g.specific_force_at_reference.into()),
    })
}

/// The library's [`gyrofree::Diagnostics`] as dict items (the rigid-consistency figures and
/// what fixed the sign of ω).
fn diagnostics_items(d: &Bound<'_, PyDict>, diag: &gyrofree::Diagnostics) -> PyResult<()> {
    d.set_item("rigid", diag.is_rigid())?;
    d.set_item("figure", diag.figure())?;
    d.set_item("figure_limit", gyrofree::FIGURE_LIMIT)?;
    d.set_item("parity_dim", diag.parity_dim)?;
    d.set_item("suspect", diag.suspect.clone())?;
    d.set_item("worst_time", diag.worst_time)?;
    d.set_item("worst_index", diag.worst_index)?;
    d.set_item("worst_span", diag.worst_span)?;
    d.set_item("channel_noise", diag.channel_noise)?;
    d.set_item("input_filter", diag.input_filter)?;
    d.set_item("sym_noise", diag.sym_noise)?;
    d.set_item("samples_examined", diag.examined)?;
    d.set_item(
        "sign_evidence",
        diag.sign_evidence.map(|e| match e {
            gyrofree::SignEvidence::Alpha => "alpha",
            gyrofree::SignEvidence::Gravity => "gravity",
            gyrofree::SignEvidence::Hint => "omega0",
            gyrofree::SignEvidence::Undetermined => "undetermined",
        }),
    )?;
    d.set_item("gravity_margin", diag.gravity_margin)?;
    Ok(())
}

fn kinematics_dict<'py>(py: Python<'py>, kin: Kinematics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = kin.t.len();
    let q: Vec<f64> = kin.orientation.iter().flatten().copied().collect();
    d.set_item("omega", vec3_array(py, &kin.omega)?)?;
    d.set_item("alpha", vec3_array(py, &kin.alpha)?)?;
    d.set_item("acc", vec3_array(py, &kin.acc)?)?;
    d.set_item("orientation", PyArray1::from_vec(py, q).reshape([n, 4])?)?;
    d.set_item("t", PyArray1::from_vec(py, kin.t))?;
    match kin.quality {
        Some(q) => d.set_item("quality", PyArray1::from_vec(py, q))?,
        None => d.set_item("quality", py.None())?,
    }
    if let Some(sd) = kin.sd {
        d.set_item("omega_sd", vec3_array(py, &sd.omega)?)?;
        d.set_item("alpha_sd", vec3_array(py, &sd.alpha)?)?;
        d.set_item("acc_sd", vec3_array(py, &sd.acc)?)?;
    }
    Ok(d)
}

/// Reconstructs ω, α, orientation and the specific force at the reference point from readings
/// `m` (N, K) at times `t` (N,): see `gyrofree.reconstruct`.
#[pyfunction]
#[pyo3(signature = (array, t, m, method = "fused", omega0 = None, cfc = None, output_cfc = None, padding = "odd", quality = true, input_cfc = None, uncertainty = false, exclude = Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn reconstruct<'py>(
    py: Python<'py>,
    array: &PyArrayGeometry,
    t: PyReadonlyArray1<'py, f64>,
    m: PyReadonlyArray2<'py, f64>,
    method: &str,
    omega0: Option<[f64; 3]>,
    cfc: Option<u32>,
    output_cfc: Option<u32>,
    padding: &str,
    quality: bool,
    input_cfc: Option<u32>,
    uncertainty: bool,
    exclude: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let method: Method = parse_choice("method", method)?;
    let input_cfc = parse_cfc(input_cfc)?;
    if let Some(w) = omega0
        && w.iter().any(|x| !x.is_finite())
    {
        return Err(input_error(format!("omega0: {w:?} is not finite")));
    }
    let (cfc, output_cfc, padding) = (
        parse_cfc(cfc)?,
        parse_cfc(output_cfc)?,
        parse_padding(padding)?,
    );
    let ts = t.as_slice().map_err(input_error)?;
    let ms = m.as_slice().map_err(input_error)?;
    check_record(&array.geometry, ts, m.shape(), ms)?;
    let (sub, selected) = check::without(&array.geometry, &exclude, ms, ts.len())?;
    let geometry = &sub;
    let ms: &[f64] = selected.as_deref().unwrap_or(ms);
    let r = py
        .detach(|| {
            reconstruct_native(
                geometry,
                ts,
                ms,
                method,
                omega0,
                (input_cfc, cfc, output_cfc),
                padding,
                (quality, uncertainty),
            )
        })
        .map_err(input_error)?;
    let Reconstruction {
        kinematics,
        diagnostics,
        sign_margin,
        posterior,
        ..
    } = r.kin;
    let d = kinematics_dict(py, kinematics)?;
    if let Some(p) = posterior {
        d.set_item("_posterior", PyPosterior { posterior: p })?;
    }
    d.set_item("sign_margin", sign_margin)?;
    let diag = PyDict::new(py);
    diagnostics_items(&diag, &diagnostics)?;
    diag.set_item("sign_margin", sign_margin)?;
    diag.set_item("method", method.name())?;
    diag.set_item("condition_number", r.condition)?;
    diag.set_item("alpha_noise_gain", r.alpha_noise_gain)?;
    diag.set_item("specific_force_noise_gain", r.specific_force_noise_gain)?;
    diag.set_item("warnings", r.warnings)?;
    d.set_item("diagnostics", diag)?;
    Ok(d)
}

/// Reads a data file for an array: `(t (N,), m (N, K))`, m in the array's acceleration unit.
#[pyfunction]
fn read_data<'py>(
    py: Python<'py>,
    array: &PyArrayGeometry,
    path: PathBuf,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let geometry = &array.geometry;
    let r = py
        .detach(|| gyrofree_io::read_data(&path, geometry))
        .map_err(input_error)?;
    let (n, k) = (r.len(), r.channels() + r.rate_channels());
    let values = file_units(geometry, &r);
    let (t, _, _, _) = r.into_parts();
    Ok((
        PyArray1::from_vec(py, t).into_any(),
        PyArray1::from_vec(py, values).reshape([n, k])?.into_any(),
    ))
}

/// The measures of a record as `metrics --json` gives them, as JSON text (see `gyrofree.metrics`).
#[pyfunction]
#[pyo3(signature = (t, omega, alpha, acc, bric = "mps", bric_critical = None, hic_interpolate = false, hic_windows = Vec::new(), damage_convention = "reference", damage_window = None, anatomical_from_body = None, posterior = None))]
#[allow(clippy::too_many_arguments)]
fn metrics_json(
    t: PyReadonlyArray1<'_, f64>,
    omega: PyReadonlyArray2<'_, f64>,
    alpha: PyReadonlyArray2<'_, f64>,
    acc: PyReadonlyArray2<'_, f64>,
    bric: &str,
    bric_critical: Option<[f64; 3]>,
    hic_interpolate: bool,
    hic_windows: Vec<u32>,
    damage_convention: &str,
    damage_window: Option<(f64, f64)>,
    anatomical_from_body: Option<[[f64; 3]; 3]>,
    posterior: Option<PyRef<'_, PyPosterior>>,
) -> PyResult<String> {
    let ts = t.as_slice().map_err(input_error)?;
    let vecs = |a: &PyReadonlyArray2<'_, f64>, name: &str| -> PyResult<Vec<Vec3>> {
        if a.shape() != [ts.len(), 3] {
            return Err(input_error(format!(
                "{name} has shape {:?}, expected ({}, 3)",
                a.shape(),
                ts.len()
            )));
        }
        Ok(a.as_slice()
            .map_err(input_error)?
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    };
    let kin = Kinematics {
        t: ts.to_vec(),
        omega: vecs(&omega, "omega")?,
        alpha: vecs(&alpha, "alpha")?,
        acc: vecs(&acc, "acc")?,
        ..Kinematics::default()
    };
    let bric = match (bric, bric_critical) {
        (_, Some(c)) if c.iter().all(|&x| x > 0.0 && x.is_finite()) => BricConstants::Custom(c),
        (_, Some(c)) => {
            return Err(input_error(format!(
                "bric_critical: {c:?} must be three positive numbers"
            )));
        }
        (name, None) => parse_choice::<BricConstants>("bric", name)?,
    };
    let damage_convention: DamageConvention = parse_choice("damage_convention", damage_convention)?;
    let frame = anatomical_from_body.map_or_else(Mat3::identity, |r| Mat3::from_fn(|i, j| r[i][j]));
    let options = MeasureOptions {
        bric,
        damage_convention,
        damage_window,
        hic_interpolate,
        hic_windows_ms: hic_windows,
    };
    let Some(p) = posterior else {
        let m = gyrofree::kinematics_measures(&kin, &frame, &options).map_err(input_error)?;
        return serde_json::to_string(&m).map_err(input_error);
    };
    let (m, sd) = gyrofree::measures_with_uncertainty(
        &kin,
        &p.posterior,
        &frame,
        &options,
        gyrofree::DEFAULT_DRAWS,
    )
    .map_err(input_error)?;
    let mut value = serde_json::to_value(&m).map_err(input_error)?;
    if let (Some(o), serde_json::Value::Object(sds)) = (
        value.as_object_mut(),
        serde_json::to_value(sd).map_err(input_error)?,
    ) {
        for (k, v) in sds {
            o.insert(format!("{k}_sd"), v);
        }
    }
    serde_json::to_string(&value).map_err(input_error)
}

/// The distribution of a reconstruction's errors (`reconstruct(..., uncertainty=True)`), kept
/// with its kinematics so that `gf.metrics` can draw the measures' figures from it.
#[pyclass(name = "Posterior", module = "gyrofree", frozen)]
struct PyPosterior {
    posterior: gyrofree::Posterior,
}

/// SAE J211 zero-phase filter of each column of `x` (N, C) sampled at `fs` Hz.
#[pyfunction]
#[pyo3(signature = (x, fs, cfc, padding = "odd"))]
fn cfc_filter<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    fs: f64,
    cfc: u32,
    padding: &str,
) -> PyResult<Bound<'py, PyAny>> {
    if !(fs.is_finite() && fs > 0.0) {
        return Err(input_error(format!(
            "fs: {fs} Hz is not a positive sampling rate"
        )));
    }
    let cfc = Cfc::from_number(cfc).map_err(input_error)?;
    let padding = parse_padding(padding)?;
    let shape = x.shape().to_vec();
    let xs = x.as_slice().map_err(input_error)?;
    let (n, c) = (shape[0], shape[1]);
    let out = py
        .detach(|| -> Result<Vec<f64>, String> {
            let mut out = vec![0.0; n * c];
            let mut col = vec![0.0; n];
            for j in 0..c {
                for i in 0..n {
                    col[i] = xs[i * c + j];
                }
                let (y, _) = filter(&col, 1.0 / fs, cfc, padding).map_err(|e| e.to_string())?;
                for i in 0..n {
                    out[i * c + j] = y[i];
                }
            }
            Ok(out)
        })
        .map_err(input_error)?;
    Ok(PyArray1::from_vec(py, out).reshape([n, c])?.into_any())
}

/// The peak |P X + q| (and its time) at every point (M, 3) of body coordinates in metres.
#[pyfunction]
#[pyo3(signature = (array, t, m, points, gravity_removed = false))]
fn field<'py>(
    py: Python<'py>,
    array: &PyArrayGeometry,
    t: PyReadonlyArray1<'py, f64>,
    m: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
    gravity_removed: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let geometry = &array.geometry;
    let ts = t.as_slice().map_err(input_error)?;
    let ms = m.as_slice().map_err(input_error)?;
    check_record(geometry, ts, m.shape(), ms)?;
    if points.shape().len() != 2 || points.shape()[1] != 3 {
        return Err(input_error(format!(
            "points has shape {:?}, expected (M, 3)",
            points.shape()
        )));
    }
    let ps = points.as_slice().map_err(input_error)?;
    if ps.iter().any(|x| !x.is_finite()) {
        return Err(input_error("points: a coordinate is not finite"));
    }
    let result = py
        .detach(|| -> Result<_, String> {
            let mut pipeline =
                Pipeline::new(geometry, Options::default()).map_err(|e| e.to_string())?;
            let readings = readings_from(geometry, ts, ms)?;
            let body: Vec<Vec3> = ps
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]))
                .collect();
            let pts = gyrofree::array::field::Points::from_vecs(&body);
            pipeline
                .field_peaks(&readings, &pts, gravity_removed)
                .map_err(|e| e.to_string())
        })
        .map_err(input_error)?;
    Ok((
        PyArray1::from_vec(py, result.peak).into_any(),
        PyArray1::from_vec(py, result.t_peak).into_any(),
    ))
}

/// Simulates a scenario (JSON text) read by an array: `(t, m, truth kinematics dict)`.
#[pyfunction]
#[pyo3(signature = (scenario_json, array, name = "scenario"))]
fn simulate<'py>(
    py: Python<'py>,
    scenario_json: &str,
    array: &PyArrayGeometry,
    name: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    let scenario = gyrofree_io::scenario_from_str(scenario_json, std::path::Path::new(name))
        .map_err(input_error)?;
    let geometry = &array.geometry;
    scenario
        .check_record_size(geometry.len())
        .map_err(|e| input_error(format!("{name}: {e}")))?;
    let (rec, truth) = py
        .detach(|| -> Result<_, String> {
            let (tr, rec) =
                gyrofree::simulate_record(&scenario, geometry).map_err(|e| e.to_string())?;
            if let Some(s) = rec.first_non_finite() {
                return Err(format!(
                    "{name}: the readings overflow at sample {} (t = {} s)",
                    s + 1,
                    gyrofree::record::describe_time(rec.readings.t()[s])
                ));
            }
            let truth = gyrofree::truth_kinematics(&tr, &geometry.reference_point());
            Ok((rec, truth))
        })
        .map_err(input_error)?;
    let mut readings = rec.readings;
    let (n, k) = (
        readings.len(),
        readings.channels() + readings.rate_channels(),
    );
    // What a calibrated array's sensors read raw, as the data file `simulate` writes holds.
    geometry.uncalibrate_readings(readings.values_mut());
    let values = file_units(geometry, &readings);
    Ok((
        PyArray1::from_vec(py, readings.t().to_vec()).into_any(),
        PyArray1::from_vec(py, values).reshape([n, k])?.into_any(),
        kinematics_dict(py, truth)?,
    ))
}

/// Writes a kinematics CSV as `reconstruct` does (atomic, full precision).
#[pyfunction]
#[pyo3(signature = (path, t, omega, alpha, acc, orientation, sd = None))]
fn _write_kinematics(
    path: PathBuf,
    t: PyReadonlyArray1<'_, f64>,
    omega: PyReadonlyArray2<'_, f64>,
    alpha: PyReadonlyArray2<'_, f64>,
    acc: PyReadonlyArray2<'_, f64>,
    orientation: PyReadonlyArray2<'_, f64>,
    sd: Option<(
        PyReadonlyArray2<'_, f64>,
        PyReadonlyArray2<'_, f64>,
        PyReadonlyArray2<'_, f64>,
    )>,
) -> PyResult<()> {
    let v3 = |a: &PyReadonlyArray2<'_, f64>| -> PyResult<Vec<Vec3>> {
        Ok(a.as_slice()
            .map_err(input_error)?
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    };
    let kin = Kinematics {
        t: t.as_slice().map_err(input_error)?.to_vec(),
        omega: v3(&omega)?,
        alpha: v3(&alpha)?,
        acc: v3(&acc)?,
        orientation: orientation
            .as_slice()
            .map_err(input_error)?
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect(),
        sd: match sd {
            Some((w, a, f)) => Some(gyrofree::record::StandardDeviations {
                omega: v3(&w)?,
                alpha: v3(&a)?,
                acc: v3(&f)?,
            }),
            None => None,
        },
        ..Kinematics::default()
    };
    gyrofree_io::write_kinematics(&path, &kin).map_err(input_error)
}

/// Calibrates `array` from raw rest records `static` and records with rotation `dynamic`
/// (paths of data CSVs or ISO-MME tests): the calibrated array and the report of
/// `calibrate --json` as JSON text. The GIL is released while the records are fitted.
#[pyfunction]
#[pyo3(signature = (array, r#static = Vec::new(), dynamic = Vec::new(), exclude = Vec::new()))]
fn _calibrate(
    py: Python<'_>,
    array: &PyArrayGeometry,
    r#static: Vec<PathBuf>,
    dynamic: Vec<PathBuf>,
    exclude: Vec<String>,
) -> PyResult<(PyArrayGeometry, String)> {
    let nominal = &gyrofree::exclude(&array.geometry, &exclude).map_err(input_error)?;
    let result = py.detach(|| -> Result<_, String> {
        let raw = gyrofree::raw_geometry(nominal);
        let read = |paths: &[PathBuf]| -> Result<Vec<Readings>, String> {
            paths
                .iter()
                .map(|p| {
                    gyrofree_io::open_record(p, &raw)
                        .map(|r| r.readings)
                        .map_err(|e| e.to_string())
                })
                .collect()
        };
        let (statics, dynamics) = (read(&r#static)?, read(&dynamic)?);
        let cal =
            gyrofree::calibrate_array(nominal, &statics, &dynamics).map_err(|e| e.to_string())?;
        let report = serde_json::to_string(&cal.report).map_err(|e| e.to_string())?;
        Ok((cal.geometry, report))
    });
    let (geometry, report) = result.map_err(input_error)?;
    Ok((PyArrayGeometry { geometry }, report))
}

#[pymodule]
fn _gyrofree(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add_class::<PyArrayGeometry>()?;
    m.add_class::<PyPosterior>()?;
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(read_data, m)?)?;
    m.add_function(wrap_pyfunction!(metrics_json, m)?)?;
    m.add_function(wrap_pyfunction!(cfc_filter, m)?)?;
    m.add_function(wrap_pyfunction!(field, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_write_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(check::_check, m)?)?;
    m.add_function(wrap_pyfunction!(design::_design, m)?)?;
    m.add_function(wrap_pyfunction!(export::_export, m)?)?;
    Ok(())
}
