//! The end-to-end pipeline: readings → (P, q) → α, ω, Q, specific force at the reference point.

mod chain;
mod clipping;
mod input;
mod isolate;
mod judge;
mod offsets;
mod options;
mod posterior;
mod rates;
mod rest;
mod shared;
mod workspace;

pub use isolate::{RailSpan, SensorFinding, suspect};
pub use offsets::Offsets;
pub use options::Options;

use crate::Error;
use crate::conditioning::{self, filter_kinematics, filter_readings};
use crate::diagnostics::Diagnostics;
use crate::health::identify::FaultKind;
use gyrofree_array::{ArrayGeometry, Reconstructor, SampleProjector};
use gyrofree_metrics::choice::UnknownChoice;
use gyrofree_metrics::filter::{Cfc, LowRateWarning, Padding};
use gyrofree_record::{Kinematics, Readings};
use gyrofree_so3::Vec3;
use rates::{PointForce, RateSetup};
use std::borrow::Cow;
use workspace::Workspace;

/// The factored accelerometer array of a pipeline.
#[derive(Debug, Clone)]
struct ArrayParts {
    reconstructor: Reconstructor,
    projector: SampleProjector,
}
use std::path::Path;

/// How ω is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The fused estimator: needs no ω(0), resolves the sign, removes constant biases.
    #[default]
    Fused,
    /// Algorithm II: integrate α from `omega0` (default 0, a body at rest).
    Integrate,
    /// Algorithm I: the square root of sym P with the sign carried continuously.
    Sqrt,
}

impl Method {
    /// Every method, in the order the command line lists them.
    pub const ALL: [Self; 3] = [Self::Fused, Self::Integrate, Self::Sqrt];

    /// The method's name as the command line and the files spell it.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Fused => "fused",
            Self::Integrate => "integrate",
            Self::Sqrt => "sqrt",
        }
    }

    /// Fewest samples the method can process.
    #[must_use]
    pub const fn min_samples(self) -> usize {
        match self {
            Self::Fused => gyrofree_omega::fused::MIN_FUSED_SAMPLES,
            Self::Integrate | Self::Sqrt => 2,
        }
    }
}

impl gyrofree_metrics::choice::Choice for Method {
    const KIND: &'static str = "method";
    const ALL: &'static [Self] = &Self::ALL;

    fn name(self) -> &'static str {
        Self::name(self)
    }

    fn help(self) -> &'static str {
        match self {
            Self::Fused => {
                "the fused estimator: needs no ω(0), resolves the sign, removes constant biases"
            }
            Self::Integrate => {
                "Algorithm II: integrate α from the given ω(0) (default 0, a body at rest)"
            }
            Self::Sqrt => "Algorithm I: the square root of sym P, the sign carried continuously",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = UnknownChoice;
    fn from_str(s: &str) -> Result<Self, UnknownChoice> {
        <Self as gyrofree_metrics::choice::Choice>::from_name(s)
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a run of the pipeline gives: the motion as a kinematics file holds it, how well the
/// record fits a rigid motion, and (fused method) how clearly the sign of ω was decided.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Reconstruction {
    /// The reconstructed motion, one entry per sample.
    pub kinematics: Kinematics,
    /// How well the record fits a rigid motion and what fixed the sign of ω, with the warnings.
    pub diagnostics: Diagnostics,
    /// The fused method's sign margin: the cost of the fit with ω mirrored over the best cost
    /// (≫ 1: the sign of ω is clear); `None` for the other methods.
    pub sign_margin: Option<f64>,
    /// The distribution of the estimate's errors, when [`Options::uncertainty`] asked for it:
    /// what [`crate::measures_with_uncertainty`] draws trajectories from.
    pub posterior: Option<crate::uncertainty::Posterior>,
    /// The fused fit's constants: the α bias and the sym-P offset (`None` for the other
    /// methods).
    pub offsets: Option<Offsets>,
}

impl Reconstruction {
    /// Records that ω, α and the specific force were filtered with the J211 class `class` (Hz)
    /// at interval `dt` after the reconstruction, and updates [`Kinematics::sd`] to match.
    pub(crate) fn filtered(&mut self, class: f64, dt: f64) {
        if let Some(p) = &mut self.posterior {
            p.push_filter(class, dt);
            let k = &mut self.kinematics;
            k.sd = Some(p.standard_deviations(&k.t));
        }
    }
}

/// The reconstruction chain bound to one array: the geometry is factored once (SVD, the 12×K
/// pseudo-inverse and its projection onto sym P, α and the specific force at the reference
/// point), and every record run through the pipeline reuses that factorisation and the
/// estimators' buffers.
///
/// Every record gets [`Diagnostics`] (how far it is from a rigid motion, what fixed the sign of
/// ω, warnings); the quality figure ([`Kinematics::quality`]) is, per sample, the larger of the
/// diagnostics' figures over [`crate::FIGURE_LIMIT`]: above 1 where the record does not fit a
/// rigid motion beyond its noise (see the `diagnostics` module of the source for the formulas).
///
/// # Examples
/// ```
/// use gyrofree::{Options, Pipeline};
/// use gyrofree::array::ArrayGeometry;
/// use gyrofree::record::Readings;
/// use gyrofree::so3::{Mat3, Vec3};
/// // Four triads at the corners of a tetrahedron, a body spinning steadily at 10 rad/s about z.
/// let pos = [Vec3::zeros(), Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.0, 0.05, 0.0), Vec3::new(0.0, 0.0, 0.05)];
/// let array = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
/// let w = Vec3::new(0.0, 0.0, 10.0);
/// let p = w * w.transpose() - Mat3::identity() * w.norm_squared(); // hat(ω)², α = 0
/// let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
/// let values = t.iter().flat_map(|_| array.ideal_readings(&p, &Vec3::zeros())).collect();
/// let mut pipeline = Pipeline::new(&array, Options::default()).unwrap();
/// let kin = pipeline.run(Readings::new(t, values, array.len()).unwrap()).unwrap().kinematics;
/// assert!((kin.omega[50].z.abs() - 10.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Pipeline {
    /// What the pipeline knows of its array, factored once.
    array: Factored,
    options: Options,
    /// One record's buffers, reused by the next.
    run: Workspace,
}

/// What a pipeline knows of its array: the factorisation and the channels, fixed at
/// [`Pipeline::new`].
#[derive(Debug, Clone)]
struct Factored {
    /// The factored accelerometer array (`None` for an array whose accelerometers determine
    /// only the specific force at one point: its rate sensors give ω); taken out of the
    /// pipeline while a record runs through it.
    parts: Option<ArrayParts>,
    /// The rate channels, when the array has them.
    rates: Option<RateSetup>,
    /// The accelerometers of a rate-only array.
    point: Option<PointForce>,
    /// Accelerometer channels per sample.
    accel_channels: usize,
    /// The accelerometer channels (for the solve of samples with saturated channels).
    accel: Vec<gyrofree_array::Channel>,
    /// The array's reference point (m, body frame).
    reference_point: Vec3,
    /// The array as given (the isolation's sub-arrays are made from it).
    geometry: ArrayGeometry,
    /// Whether a run's readings are raw and the array's gains and offsets are applied to them
    /// as it starts (`reading = (raw − offset) / gain`, FORMATS.md: the one place they are),
    /// for the accelerometers and the rate channels: an array with some. The isolation's
    /// pipelines, fed readings a run has calibrated, apply none.
    calibrates: (bool, bool),
}

impl Pipeline {
    /// Factors `geometry` for reconstruction with `options`.
    ///
    /// An array with angular-rate sensors that observe all three components of ω needs
    /// accelerometers that determine the specific force at one point only (one triad); any
    /// other array must determine α from its accelerometers.
    ///
    /// # Errors
    /// [`Error::Array`] when the geometry cannot determine P and q and has no rate sensors;
    /// [`Error::Unobservable`] when it has rate sensors but they and the accelerometers together
    /// leave part of the motion undetermined (saying what is missing).
    pub fn new(geometry: &ArrayGeometry, options: Options) -> Result<Self, Error> {
        let rates = RateSetup::new(geometry);
        let (array, point) = match (Reconstructor::new(geometry), &rates) {
            (Ok(reconstructor), _) => {
                let projector = reconstructor.projector(&geometry.reference_point());
                (
                    Some(ArrayParts {
                        reconstructor,
                        projector,
                    }),
                    None,
                )
            }
            (Err(e), None) => return Err(Error::array(e)),
            (Err(e), Some(r)) if !r.solver.spans_all() => {
                return Err(Error::Unobservable {
                    path: None,
                    message: format!(
                        "the accelerometers do not determine α ({e}), and the rate sensors observe only {} of the three components of ω: give rate sensors on three independent axes, or accelerometers that determine α",
                        r.solver.rank()
                    ),
                });
            }
            (Err(_), Some(_)) => match PointForce::new(geometry) {
                Some(p) => (None, Some(p)),
                None => {
                    return Err(Error::Unobservable {
                        path: None,
                        message: format!(
                            "the rate sensors observe ω, but the accelerometer axes span only {} dimension(s): the specific force needs accelerometers on three independent axes (one triad is enough)",
                            PointForce::rank(geometry)
                        ),
                    });
                }
            },
        };
        Ok(Self {
            array: Factored {
                parts: array,
                rates,
                point,
                accel_channels: geometry.len(),
                accel: geometry.channels().to_vec(),
                reference_point: geometry.reference_point(),
                geometry: geometry.clone(),
                calibrates: (geometry.is_calibrated(), geometry.rates_calibrated()),
            },
            options,
            run: Workspace::default(),
        })
    }

    /// The options records are reconstructed with.
    #[must_use]
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Changes the options (the factorisation is kept).
    pub fn set_options(&mut self, options: Options) {
        self.options = options;
    }

    /// The factored accelerometer array; `None` when the accelerometers determine only the
    /// specific force at one point and the rate sensors give ω.
    #[must_use]
    pub fn reconstructor(&self) -> Option<&Reconstructor> {
        self.array.parts.as_ref().map(|a| &a.reconstructor)
    }

    /// The array's reference point (m, body frame), where the specific force is reported.
    #[must_use]
    pub fn reference_point(&self) -> Vec3 {
        self.array.reference_point
    }

    /// The last record's accelerometer channels: each one's white noise level (m/s², the
    /// consistency test's yardstick) and the quantisation step its readings sit on (0: none).
    #[must_use]
    pub fn channel_noise(&self) -> (&[f64], &[f64]) {
        (&self.run.noise.yardstick, &self.run.noise.step)
    }

    /// The last record's rails: per accelerometer channel, where it sat on one (`None`: it
    /// did not).
    #[must_use]
    pub fn rails(&self) -> &[Option<RailSpan>] {
        &self.run.rails
    }

    /// The last record's rate channels' white-noise variances, (rad/s)².
    #[must_use]
    pub fn rate_noise_levels(&self) -> &[f64] {
        &self.run.rate_noise
    }

    /// Rate channels per sample (0 without rate sensors).
    #[must_use]
    pub fn rate_channels(&self) -> usize {
        self.array.rates.as_ref().map_or(0, RateSetup::len)
    }

    /// Reconstructs a record taken by value: its readings are released as soon as the kernel has
    /// passed over them and its times become the output's, so a large record costs its readings
    /// or its outputs in memory, never both at once.
    ///
    /// # Errors
    /// [`Error::ChannelCount`] or [`Error::Layout`] for readings that do not fit the array;
    /// [`Error::TooFewSamples`]; [`Error::Omega`] for times that are not finite and increasing or
    /// non-finite values. Every error names the record's source file.
    pub fn run(&mut self, readings: Readings) -> Result<Reconstruction, Error> {
        self.check_input(&readings)
            .map_err(|e| e.in_file(readings.source()))?;
        let mut readings = readings;
        let declared = declared_filters(&readings);
        let notes = readings.notes().to_vec();
        let rates = readings.take_rates();
        let (t, mut values, source, lines) = readings.into_parts();
        if self.array.calibrates.0 {
            self.array.geometry.calibrate_readings(&mut values);
        }
        if let (filters, Some(dt)) = &declared {
            self.run.noise.measure_declared(
                &values,
                self.array.accel_channels,
                *dt,
                filters,
                &mut self.run.scratch,
            );
            conditioning::unfilter(&mut values, self.array.accel_channels, *dt, filters);
        }
        let mut out = Reconstruction {
            kinematics: Kinematics {
                t,
                source,
                lines,
                ..Kinematics::default()
            },
            ..Reconstruction::default()
        };
        self.chain(Cow::Owned(values), &rates, &mut out)
            .map_err(|e| at_line(e, &out.kinematics).in_file(out.kinematics.source.as_deref()))?;
        self.name_the_odd_sensor(&mut out);
        refilter(&mut out, &declared);
        out.diagnostics.warnings.extend(notes);
        Ok(out)
    }

    /// Reconstructs a record into a reused output: every buffer of `out` is overwritten (its
    /// capacity reused), so repeated calls on records of similar length allocate nothing. One
    /// thread. On an error `out` holds unspecified values.
    ///
    /// # Errors
    /// As [`Pipeline::run`].
    ///
    /// # Examples
    /// ```
    /// # use gyrofree::{Options, Pipeline, Reconstruction};
    /// # use gyrofree::array::ArrayGeometry;
    /// # use gyrofree::record::Readings;
    /// # use gyrofree::so3::{Mat3, Vec3};
    /// # let pos = [Vec3::zeros(), Vec3::x() * 0.05, Vec3::y() * 0.05, Vec3::z() * 0.05];
    /// # let array = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
    /// # let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
    /// # let values = t.iter().flat_map(|_| array.ideal_readings(&Mat3::zeros(), &Vec3::z())).collect();
    /// let readings = Readings::new(t, values, array.len()).unwrap();
    /// let mut pipeline = Pipeline::new(&array, Options::default()).unwrap();
    /// let mut out = Reconstruction::default();
    /// for _ in 0..2 {
    ///     pipeline.run_into(&readings, &mut out).unwrap();
    /// }
    /// assert_eq!(out, pipeline.run(readings.clone()).unwrap());
    /// ```
    pub fn run_into(&mut self, readings: &Readings, out: &mut Reconstruction) -> Result<(), Error> {
        let source = readings.source();
        self.check_input(readings).map_err(|e| e.in_file(source))?;
        let k = &mut out.kinematics;
        k.t.clear();
        k.t.extend_from_slice(readings.t());
        match (&mut k.source, readings.source()) {
            (Some(s), Some(r)) if s == r => {}
            (slot, r) => *slot = r.map(Path::to_path_buf),
        }
        k.lines.clone_from(readings.lines());
        let declared = declared_filters(readings);
        let mut buffer = std::mem::take(&mut self.run.calibrated);
        let values = self.calibrated(readings.values(), &mut buffer);
        let values = match &declared {
            (filters, Some(dt)) => {
                self.run.noise.measure_declared(
                    &values,
                    self.array.accel_channels,
                    *dt,
                    filters,
                    &mut self.run.scratch,
                );
                let mut v = values.into_owned();
                conditioning::unfilter(&mut v, self.array.accel_channels, *dt, filters);
                Cow::Owned(v)
            }
            _ => values,
        };
        let result = self.chain(values, readings.rates(), out);
        self.run.calibrated = buffer;
        result.map_err(|e| at_line(e, &out.kinematics).in_file(source))?;
        self.name_the_odd_sensor(out);
        refilter(out, &declared);
        out.diagnostics
            .warnings
            .extend(readings.notes().iter().cloned());
        Ok(())
    }

    /// Reconstructs a record held by someone else (a numpy array, say) without copying its
    /// readings: `t` (s), `values` (sample-major, `values[s·K + k]`, m/s²) and `rates`
    /// (sample-major, `R` per sample, rad/s; empty without rate sensors) are borrowed, the output
    /// is fresh. Gives what [`Pipeline::run`] gives on the same numbers, bit for bit.
    ///
    /// # Errors
    /// As [`Pipeline::run`] (errors name no file: the record was made in memory).
    pub fn run_borrowed(
        &mut self,
        t: &[f64],
        values: &[f64],
        rates: &[f64],
    ) -> Result<Reconstruction, Error> {
        self.check_layout(self.array.accel_channels, t.len(), values.len())?;
        self.check_rates(self.rate_channels(), t.len(), rates.len())?;
        let mut out = Reconstruction {
            kinematics: Kinematics {
                t: t.to_vec(),
                ..Kinematics::default()
            },
            ..Reconstruction::default()
        };
        let mut buffer = std::mem::take(&mut self.run.calibrated);
        let values = self.calibrated(values, &mut buffer);
        let result = self.chain(values, rates, &mut out);
        self.run.calibrated = buffer;
        result.map_err(|e| at_line(e, &out.kinematics))?;
        self.name_the_odd_sensor(&mut out);
        Ok(out)
    }

    /// The health of a record (`gyrofree check`): the reconstruction with every sample examined,
    /// and each sensor's part — the record's figure without it and, for the sensor that does not
    /// fit the others, its fault.
    ///
    /// # Errors
    /// As [`Pipeline::run`].
    pub fn check(
        &mut self,
        readings: Readings,
    ) -> Result<(Reconstruction, Vec<SensorFinding>), Error> {
        let saved = self.options;
        self.options.skip_quality = false;
        self.options.skip_isolation = true;
        // A rates-only array (one triad): its accelerometers' noise model from their readings,
        // which that chain does not need; the triad is listed, with nothing to leave out.
        if self.array.parts.is_none() {
            let dt = shared::uniform_step(readings.t());
            let k = self.array.accel.len();
            let mut buffer = std::mem::take(&mut self.run.calibrated);
            let values = self.calibrated(readings.values(), &mut buffer);
            self.run
                .noise
                .estimate(&values, k, dt, &mut self.run.scratch);
            drop(values);
            self.run.calibrated = buffer;
        }
        let result = self.run(readings);
        self.options = saved;
        let rec = result?;
        let findings = if self.array.parts.is_some() {
            self.isolate(&rec, true).0
        } else {
            self.sensors()
                .into_iter()
                .map(|(name, channels)| SensorFinding {
                    name,
                    channels,
                    figure_without: None,
                    fault: None,
                })
                .collect()
        };
        Ok((rec, findings))
    }

    /// A record that does not fit a rigid motion: the sensor that does not fit the others, when
    /// one stands out, named in the warning with its fault ([`Diagnostics::sensors`],
    /// [`Diagnostics::suspect`]). Nothing is done for a rigid record, or with
    /// [`Options::skip_isolation`].
    fn name_the_odd_sensor(&mut self, out: &mut Reconstruction) {
        out.diagnostics.sensors.clear();
        out.diagnostics.suspect = None;
        // A rate channel that disagrees with the array is named by its own warning: the
        // accelerometers are not to blame for it.
        let rates_blamed = out
            .diagnostics
            .warnings
            .iter()
            .any(|w| w.contains("disagrees with the accelerometer array"));
        if self.options.skip_isolation
            || out.diagnostics.is_rigid()
            || self.array.parts.is_none()
            || rates_blamed
        {
            return;
        }
        let (findings, suspect) = self.isolate(out, false);
        let figure = out.diagnostics.figure();
        if let Some(i) = suspect {
            let f = &findings[i];
            let what = f.fault.as_ref().map_or_else(
                || "its readings depart from the others' motion".to_owned(),
                crate::health::identify::Fault::words,
            );
            let without = f.figure_without.unwrap_or(f64::NAN);
            let line = format!(
                "sensor {} does not fit the others: {what} (figure {figure:.1} with it, {without:.1} without); gyrofree check gives the details",
                f.name
            );
            out.diagnostics.suspect = Some(
                f.fault
                    .as_ref()
                    .filter(|x| {
                        matches!(
                            x.kind,
                            FaultKind::Gain
                                | FaultKind::Polarity
                                | FaultKind::Dead
                                | FaultKind::Saturation
                        )
                    })
                    .and_then(|x| x.channel.clone())
                    .unwrap_or_else(|| f.name.clone()),
            );
            match out
                .diagnostics
                .warnings
                .iter_mut()
                .find(|w| w.starts_with(crate::diagnostics::RIGID_WARNING))
            {
                Some(w) => *w = line,
                None => out.diagnostics.warnings.push(line),
            }
        }
        out.diagnostics.sensors = findings;
    }
}

/// The J211 filters `readings` declare (classes in order) and, when the times are uniform, the
/// interval to undo them at (`None`: they cannot be undone).
fn declared_filters(readings: &Readings) -> (Vec<f64>, Option<f64>) {
    let filters = readings.filters().to_vec();
    let dt = if filters.is_empty() {
        None
    } else {
        shared::uniform_step(readings.t())
    };
    (filters, dt)
}

/// A record whose declared filters were undone before the chain (THEORY §8d): ω, α and the
/// specific force filtered the same way again, the declared class reported. Declared filters on
/// times that are not uniform could not be undone: the warning says so.
fn refilter(out: &mut Reconstruction, (filters, dt): &(Vec<f64>, Option<f64>)) {
    match dt {
        Some(dt) => {
            conditioning::refilter(&mut out.kinematics, *dt, filters);
            out.diagnostics.input_filter = filters.iter().copied().reduce(f64::min);
            for &c in filters {
                out.filtered(c, *dt);
            }
        }
        None if !filters.is_empty() => out.diagnostics.warnings.push(format!(
            "the channels are declared filtered (CFC {}) but the times are not uniform: the filter is not undone, and the record is reconstructed as it is",
            filters
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(", then ")
        )),
        None => {}
    }
}

/// The conditioning around a run.
impl Pipeline {
    /// A record as `gyrofree reconstruct` processes it: the readings filtered with `cfc`,
    /// reconstructed, then ω, α and the specific force filtered with `output_cfc` (both zero
    /// phase, ends padded as `padding` says), with the filters' low-rate warnings: what
    /// `reconstruct` and `batch` call, and Python's `reconstruct` when it filters, converts or
    /// has rate channels (else it takes [`Pipeline::run_borrowed`], the same numbers without a
    /// copy); the demo calls [`Pipeline::run_into`].
    ///
    /// # Errors
    /// As [`filter_readings`], [`Pipeline::run`] and [`filter_kinematics`].
    pub fn run_filtered(
        &mut self,
        mut readings: Readings,
        cfc: Option<Cfc>,
        output_cfc: Option<Cfc>,
        padding: Padding,
    ) -> Result<(Reconstruction, Vec<LowRateWarning>), Error> {
        let mut warnings = Vec::new();
        if let Some(c) = cfc {
            warnings.extend(filter_readings(&mut readings, c, padding)?);
        }
        let mut out = self.run(readings)?;
        if let Some(c) = output_cfc {
            warnings.extend(filter_kinematics(&mut out.kinematics, c, padding)?);
            if let Some(dt) = shared::uniform_step(&out.kinematics.t) {
                out.filtered(c.number(), dt);
            }
        }
        Ok((out, warnings))
    }
}

/// A non-finite value met by an estimator, as [`Error::NonFinite`] naming the sample's line.
fn at_line(e: Error, k: &Kinematics) -> Error {
    match e {
        Error::Omega {
            source: gyrofree_omega::OmegaError::NonFinite { index, what },
            ..
        } if index < k.t.len() => Error::NonFinite {
            path: None,
            where_: k.lines.describe(index),
            t: k.t[index],
            quantity: what,
        },
        other => other,
    }
}

/// Largest magnitude accepted for a reconstructed quantity (P in 1/s², α in rad/s², the specific
/// force in m/s²): far above any motion, low enough that the estimators' squares and products
/// of it cannot overflow.
pub const VALUE_LIMIT: f64 = 1e100;

/// `true` for NaN, an infinity or a magnitude beyond [`VALUE_LIMIT`].
#[inline]
pub(crate) fn overflows(x: f64) -> bool {
    // One comparison that NaN fails, without a branch, so scans over records vectorise.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let over = !(x.abs() <= VALUE_LIMIT);
    over
}

/// `true` when a component of `v` [`overflows`] (without a branch).
#[inline]
fn overflows3(v: &Vec3) -> bool {
    overflows(v.x) | overflows(v.y) | overflows(v.z)
}

/// `true` when a component of any of `vs` is `bad`. Every value is visited (no early exit), so
/// the loop vectorises; the first offender is looked for only when there is one.
#[inline]
pub(crate) fn any3(vs: &[Vec3], bad: impl Fn(f64) -> bool) -> bool {
    vs.iter()
        .fold(false, |a, v| a | bad(v.x) | bad(v.y) | bad(v.z))
}

/// The first sample of `k` with a non-finite value, as an error naming its line.
fn check_finite(k: &Kinematics) -> Result<(), Error> {
    let finite3 = |v: &Vec3| v.iter().all(|x| x.is_finite());
    let bad = |x: f64| !x.is_finite();
    let any_bad = any3(&k.omega, bad)
        || any3(&k.alpha, bad)
        || any3(&k.acc, bad)
        || k.orientation.iter().fold(false, |a, q| {
            a | bad(q[0]) | bad(q[1]) | bad(q[2]) | bad(q[3])
        })
        || k.quality.iter().flatten().fold(false, |a, &x| a | bad(x));
    if !any_bad {
        return Ok(());
    }
    for i in 0..k.t.len() {
        let quantity = if !finite3(&k.acc[i]) {
            "the specific force"
        } else if !finite3(&k.alpha[i]) {
            "alpha"
        } else if !finite3(&k.omega[i]) {
            "omega"
        } else if k.orientation[i].iter().any(|x| !x.is_finite()) {
            "the orientation"
        } else if k.quality.as_ref().is_some_and(|q| !q[i].is_finite()) {
            "the quality"
        } else {
            continue;
        };
        return Err(Error::NonFinite {
            path: None,
            where_: k.lines.describe(i),
            t: k.t[i],
            quantity,
        });
    }
    Ok(())
}
