//! `gyrofree.check` and the `exclude=` of the other functions: the record's health as
//! `gyrofree check --json` gives it, and the array without some of its sensors or channels.

use crate::{PyArrayGeometry, check_record, input_error, parse_cfc, readings_from};
use gyrofree::Options;
use gyrofree::array::ArrayGeometry;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// The array without the sensors or channels `exclude`, and `m` (N rows of the full array's
/// channels) reduced to its columns (`None`: nothing excluded, `m` as it is).
pub(crate) fn without(
    geometry: &ArrayGeometry,
    exclude: &[String],
    m: &[f64],
    n: usize,
) -> PyResult<(ArrayGeometry, Option<Vec<f64>>)> {
    if exclude.is_empty() {
        return Ok((geometry.clone(), None));
    }
    let sub = gyrofree::exclude(geometry, exclude).map_err(input_error)?;
    let full: Vec<String> = geometry
        .columns()
        .into_iter()
        .chain(geometry.rate_columns())
        .map(str::to_owned)
        .collect();
    let keep: Vec<usize> = sub
        .columns()
        .into_iter()
        .chain(sub.rate_columns())
        .filter_map(|c| full.iter().position(|f| f == c))
        .collect();
    let k = full.len();
    let mut out = Vec::with_capacity(n * keep.len());
    for row in m.chunks_exact(k.max(1)) {
        out.extend(keep.iter().map(|&c| row[c]));
    }
    Ok((sub, Some(out)))
}

/// The health of a record, as `gyrofree check --json` prints it (JSON text; see `gyrofree.check`).
#[pyfunction]
#[pyo3(signature = (array, t, m, input_cfc = None, exclude = Vec::new()))]
pub(crate) fn _check(
    py: Python<'_>,
    array: &PyArrayGeometry,
    t: PyReadonlyArray1<'_, f64>,
    m: PyReadonlyArray2<'_, f64>,
    input_cfc: Option<u32>,
    exclude: Vec<String>,
) -> PyResult<String> {
    let input_cfc = parse_cfc(input_cfc)?;
    let ts = t.as_slice().map_err(input_error)?;
    let ms = m.as_slice().map_err(input_error)?;
    check_record(&array.geometry, ts, m.shape(), ms)?;
    let (sub, selected) = without(&array.geometry, &exclude, ms, ts.len())?;
    let ms: &[f64] = selected.as_deref().unwrap_or(ms);
    py.detach(|| -> Result<String, String> {
        let mut readings = readings_from(&sub, ts, ms)?;
        if let Some(c) = input_cfc {
            readings.set_filters(vec![c.number()]);
        }
        let checked = gyrofree::check_record(&sub, Options::default(), readings, "file")
            .map_err(|e| e.to_string())?;
        serde_json::to_string(&checked.report).map_err(|e| e.to_string())
    })
    .map_err(input_error)
}
