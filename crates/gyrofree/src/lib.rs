//! gyrofree: rigid-body motion from accelerometer arrays alone.
//!
//! Four or more triaxial accelerometers fixed to a body give its acceleration field
//! `f*(X) = P X + q` everywhere (THEORY §1–§3); from `P` come the angular acceleration, the angular
//! velocity and the orientation (THEORY §4–§5). This crate is the pipeline — a [`Pipeline`]
//! bound to one array, records run through it — with the conditioning (SAE J211 filters) and the
//! measures of records. It does no file I/O (that is `gyrofree-io` and `gyrofree-mesh`) and does
//! not need the simulator (the cargo feature `sim` adds the demo's built-in inputs and simulated
//! records). The algebra lives in the member crates, re-exported here:
//!
//! | module | crate |
//! |---|---|
//! | [`so3`] | rotations, unit quaternions, hat/vee, square roots of symmetric tensors |
//! | [`array`](mod@array) | array geometry, readings, reconstruction of P and q, noise gain |
//! | [`omega`] | Algorithms I and II, the fused estimator, orientation |
//! | [`metrics`] | head-impact measures and SAE J211 filters |
//! | `sim` (feature `sim`) | rigid-body simulator and sensor model (ground truth) |
//!
//! # Examples
//! Reconstruct a record made in memory: four triads, a body spinning up about a tilted axis.
//! ```
//! use gyrofree::{Method, Options, Pipeline};
//! use gyrofree::array::ArrayGeometry;
//! use gyrofree::record::Readings;
//! use gyrofree::so3::{hat, Mat3, Vec3};
//! let pos = [Vec3::zeros(), Vec3::x() * 0.04, Vec3::y() * 0.04, Vec3::z() * 0.04];
//! let array = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
//! let axis = Vec3::new(1.0, 2.0, 2.0) / 3.0;
//! let (n, dt, a) = (2000, 1e-4, 300.0); // α = 300 rad/s² for 0.2 s
//! let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
//! let mut values = Vec::new();
//! for &ti in &t {
//!     let (w, al) = (axis * a * ti, axis * a);
//!     let p = hat(&al) + hat(&w) * hat(&w);
//!     values.extend(array.ideal_readings(&p, &Vec3::new(0.0, 0.0, 9.81)));
//! }
//! let mut pipeline = Pipeline::new(&array, Options { method: Method::Integrate, ..Options::default() }).unwrap();
//! let kin = pipeline.run(Readings::new(t, values, array.len()).unwrap()).unwrap().kinematics;
//! let want = axis * a * (n - 1) as f64 * dt;
//! assert!((kin.omega[n - 1] - want).norm() < 1e-9 * want.norm());
//! ```

mod calibration;
mod check;
mod compare;
mod conditioning;
pub mod design;
mod diagnostics;
mod error;
mod export;
mod field;
mod health;
mod measures;
mod noise;
mod pipeline;
#[cfg(feature = "sim")]
mod simulation;
mod uncertainty;

pub use calibration::{
    ArrayCalibration, CalibrationReport, ChannelReport, RecordReport, SensorReport,
    calibrate_array, raw_geometry,
};
pub use check::{
    CheckReport, Checked, FaultReport, RecordHealth, Saturated, SensorHealth, check_record,
    exclude, fixed_geometry, three_significant,
};
pub use compare::{Comparison, compare};
pub use conditioning::{filter_kinematics, filter_readings};
pub use diagnostics::{DIAGNOSTIC_SAMPLES, Diagnostics, FIGURE_LIMIT, SIGN_WARNING};
pub use error::Error;
pub use export::{MotionOptions, REST_BLOCK, REST_WINDOW, prescribed_motion, rest_gravity};
pub use gyrofree_omega::fused::SignEvidence;
pub use gyrofree_record::{Kinematics, Readings, Series};
pub use health::identify::{Correction, Fault, FaultKind};
pub use health::{FALSE_ALARM, MODEL_TOLERANCE};
pub use measures::{kinematics_measures, series_measures};
pub use pipeline::{
    Method, Offsets, Options, Pipeline, RailSpan, Reconstruction, SensorFinding, VALUE_LIMIT,
    suspect,
};
#[cfg(feature = "sim")]
pub use simulation::{simulate_readings, simulate_record, truth_kinematics};
pub use uncertainty::{DEFAULT_DRAWS, MeasureUncertainty, Posterior, measures_with_uncertainty};

pub use gyrofree_array as array;
pub use gyrofree_metrics as metrics;
pub use gyrofree_omega as omega;
pub use gyrofree_record as record;
#[cfg(feature = "sim")]
pub use gyrofree_sim as sim;
pub use gyrofree_so3 as so3;
