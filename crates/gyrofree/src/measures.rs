//! The head-impact measures (docs/METRICS.md) of a kinematics record or of any series.

use crate::Error;
use crate::conditioning::{filter_vectors, step};
use gyrofree_metrics::filter::{Cfc, Padding};
use gyrofree_metrics::{MeasureInputs, MeasureOptions, Measures, differentiate_j1727, measures_of};
use gyrofree_record::{Kinematics, Series};
use gyrofree_so3::Mat3;

/// The head-impact measures (docs/METRICS.md) of a kinematics record, with the rotation from the
/// body frame to the anatomical frame.
///
/// # Errors
/// [`Error::Metrics`] for records the measures cannot process (fewer than 2 samples, bad times),
/// naming the source file.
pub fn kinematics_measures(
    kin: &Kinematics,
    anatomical_from_body: &Mat3,
    options: &MeasureOptions,
) -> Result<Measures, Error> {
    measures_of(
        &MeasureInputs {
            t: &kin.t,
            acc: Some(&kin.acc),
            acc_mag: None,
            omega: Some(&kin.omega),
            alpha: Some(&kin.alpha),
        },
        anatomical_from_body,
        options,
        "input",
    )
    .map_err(|e| Error::from(e).in_file(kin.source.as_deref()))
}

/// The measures of any series: what its inputs allow (absent ones `None`). When α is absent but
/// ω is present, α is derived from ω by the SAE J1727 five-point differentiation after a CFC
/// `omega_cfc` filter of ω (zero phase, `padding`), and [`Measures::alpha_source`] says so.
///
/// # Errors
/// [`Error::Metrics`] naming the source file.
pub fn series_measures(
    series: &Series,
    anatomical_from_body: &Mat3,
    options: &MeasureOptions,
    omega_cfc: Cfc,
    padding: Padding,
) -> Result<Measures, Error> {
    let named = |e: Error| e.in_file(series.source.as_deref());
    let derived;
    let (alpha, source) = match (&series.alpha, &series.omega) {
        (Some(a), _) => (Some(a.as_slice()), "input".to_owned()),
        (None, Some(w)) => {
            let dt = step(&series.t).map_err(named)?;
            let mut w = w.clone();
            filter_vectors(&mut w, dt, omega_cfc, padding).map_err(named)?;
            derived = differentiate_j1727(&series.t, &w).map_err(|e| named(e.into()))?;
            (
                Some(derived.as_slice()),
                format!(
                    "omega, filtered with CFC {} then differentiated (SAE J1727 five-point)",
                    omega_cfc.number()
                ),
            )
        }
        (None, None) => (None, "none".to_owned()),
    };
    measures_of(
        &MeasureInputs {
            t: &series.t,
            acc: series.acc.as_deref(),
            acc_mag: series.acc_mag.as_deref(),
            omega: series.omega.as_deref(),
            alpha,
        },
        anatomical_from_body,
        options,
        &source,
    )
    .map_err(|e| named(e.into()))
}
