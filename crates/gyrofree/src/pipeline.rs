//! The end-to-end pipeline: readings → (P, q) → α, ω, Q, specific force at the reference point.

use crate::Error;
use crate::diagnostics::{
    self, DIAGNOSTIC_SAMPLES, Diagnostics, NOISE_SAMPLES, channel_noise, diagnose,
};
use gyrofree_array::{ArrayGeometry, LineMap, Readings, Reconstructor, SampleProjector};
use gyrofree_omega::fused::{
    FusedOptions, FusedRecorder, FusedSeries, FusedWorkspace, fused_partial,
};
use gyrofree_omega::integrate::cumulative_into;
use gyrofree_omega::orientation::{Order, OrientationIntegrator};
use gyrofree_omega::sqrt::sqrt_record_into;
use gyrofree_so3::{Sym3, Vec3};
use std::borrow::Cow;
use std::path::PathBuf;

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
            Self::Fused => 8,
            Self::Integrate | Self::Sqrt => 2,
        }
    }
}

/// A method name that is not `fused`, `integrate` or `sqrt`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown method {name:?} (expected fused, integrate or sqrt)")]
pub struct UnknownMethod {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, UnknownMethod> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod { name: s.to_owned() })
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Pipeline options.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Options {
    /// How ω is obtained.
    pub method: Method,
    /// ω at the first sample for [`Method::Integrate`] (default 0), the initial sign guess of
    /// [`Method::Sqrt`], and for [`Method::Fused`] the sign of ω when the record fixes none
    /// (neither α nor gravity: a steady spin about the vertical).
    pub omega0: Option<Vec3>,
    /// Order of the orientation integration (default fourth).
    pub order: Order,
    /// Skip the per-sample quality figure ([`Kinematics::quality`] is then `None`).
    pub skip_quality: bool,
}

/// The reconstructed motion, one entry per sample (the kinematics file of FORMATS.md).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Kinematics {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Body-frame angular velocity, rad/s.
    pub omega: Vec<Vec3>,
    /// Body-frame angular acceleration, rad/s².
    pub alpha: Vec<Vec3>,
    /// Orientation (body → space) as `[w, x, y, z]` with `w ≥ 0`; identity at the first sample.
    pub orientation: Vec<[f64; 4]>,
    /// Specific force at the reference point, body frame, m/s².
    pub acc: Vec<Vec3>,
    /// Per-sample rigid-consistency figure over [`crate::FIGURE_LIMIT`] (≤ 1 where the record
    /// fits a rigid motion within its noise; see [`Pipeline`]), when it was asked for.
    pub quality: Option<Vec<f64>>,
    /// The file the record was read from, or whose readings it was reconstructed from (`None`
    /// for a record made in memory), so that errors about it name the file.
    pub source: Option<PathBuf>,
    /// The line of the source file of each sample (empty for a record made in memory).
    pub lines: LineMap,
    /// The fused method's sign margin: the cost of the fit with ω mirrored over the best cost
    /// (≫ 1: the sign of ω is clear); `None` for the other methods and records read from files.
    pub sign_margin: Option<f64>,
    /// How well the record fits a rigid motion and what fixed the sign of ω, with the warnings
    /// (`None` for records read from files).
    pub diagnostics: Option<Diagnostics>,
}

impl Kinematics {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when there is no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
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
/// use gyrofree::array::{ArrayGeometry, Readings};
/// use gyrofree::so3::{Mat3, Vec3};
/// // Four triads at the corners of a tetrahedron, a body spinning steadily at 10 rad/s about z.
/// let pos = [Vec3::zeros(), Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.0, 0.05, 0.0), Vec3::new(0.0, 0.0, 0.05)];
/// let array = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
/// let w = Vec3::new(0.0, 0.0, 10.0);
/// let p = w * w.transpose() - Mat3::identity() * w.norm_squared(); // hat(ω)², α = 0
/// let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
/// let values = t.iter().flat_map(|_| array.ideal_readings(&p, &Vec3::zeros())).collect();
/// let mut pipeline = Pipeline::new(&array, Options::default()).unwrap();
/// let kin = pipeline.run(Readings::new(t, values, array.len())).unwrap();
/// assert!((kin.omega[50].z.abs() - 10.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Pipeline {
    reconstructor: Reconstructor,
    projector: SampleProjector,
    options: Options,
    sym_p: Vec<Sym3>,
    fused: FusedWorkspace,
    scratch: Vec<f64>,
    /// Per-channel noise, sym P and the redundant-channel residual at the examined samples.
    sigma: Vec<f64>,
    diag_sym: Vec<Sym3>,
    diag_residual: Vec<(f64, f64)>,
}

impl Pipeline {
    /// Factors `geometry` for reconstruction with `options`.
    ///
    /// # Errors
    /// [`Error::Array`] when the geometry cannot determine P and q.
    pub fn new(geometry: &ArrayGeometry, options: Options) -> Result<Self, Error> {
        let reconstructor = Reconstructor::new(geometry).map_err(Error::array)?;
        let projector = reconstructor.projector(&geometry.reference_point);
        Ok(Self {
            reconstructor,
            projector,
            options,
            sym_p: Vec::new(),
            fused: FusedWorkspace::default(),
            scratch: Vec::new(),
            sigma: Vec::new(),
            diag_sym: Vec::new(),
            diag_residual: Vec::new(),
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

    /// The factored array.
    #[must_use]
    pub fn reconstructor(&self) -> &Reconstructor {
        &self.reconstructor
    }

    /// Reconstructs a record taken by value: its readings are released as soon as the kernel has
    /// passed over them and its times become the output's, so a large record costs its readings
    /// or its outputs in memory, never both at once.
    ///
    /// # Errors
    /// [`Error::ChannelCount`] or [`Error::Layout`] for readings that do not fit the array;
    /// [`Error::TooFewSamples`]; [`Error::Omega`] for times that are not finite and increasing or
    /// non-finite values. Every error names the record's source file.
    pub fn run(&mut self, readings: Readings) -> Result<Kinematics, Error> {
        let source = readings.source.clone();
        self.check(&readings)
            .map_err(|e| e.in_file(source.as_deref()))?;
        let Readings {
            t, values, lines, ..
        } = readings;
        let mut out = Kinematics {
            t,
            source,
            lines,
            ..Kinematics::default()
        };
        self.chain(Cow::Owned(values), &mut out)
            .map_err(|e| at_line(e, &out).in_file(out.source.as_deref()))?;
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
    /// # use gyrofree::{Kinematics, Options, Pipeline};
    /// # use gyrofree::array::{ArrayGeometry, Readings};
    /// # use gyrofree::so3::{Mat3, Vec3};
    /// # let pos = [Vec3::zeros(), Vec3::x() * 0.05, Vec3::y() * 0.05, Vec3::z() * 0.05];
    /// # let array = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
    /// # let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
    /// # let values = t.iter().flat_map(|_| array.ideal_readings(&Mat3::zeros(), &Vec3::z())).collect();
    /// let readings = Readings::new(t, values, array.len());
    /// let mut pipeline = Pipeline::new(&array, Options::default()).unwrap();
    /// let mut out = Kinematics::default();
    /// for _ in 0..2 {
    ///     pipeline.run_into(&readings, &mut out).unwrap();
    /// }
    /// assert_eq!(out, pipeline.run(readings.clone()).unwrap());
    /// ```
    pub fn run_into(&mut self, readings: &Readings, out: &mut Kinematics) -> Result<(), Error> {
        let source = readings.source.as_deref();
        self.check(readings).map_err(|e| e.in_file(source))?;
        out.t.clear();
        out.t.extend_from_slice(&readings.t);
        out.source.clone_from(&readings.source);
        out.lines.clone_from(&readings.lines);
        self.chain(Cow::Borrowed(&readings.values), out)
            .map_err(|e| at_line(e, out).in_file(source))
    }

    /// Reconstructs a record held by someone else (a numpy array, say) without copying its
    /// readings: `t` (s) and `values` (sample-major, `values[s·K + k]`, m/s²) are borrowed, the
    /// output is fresh. Gives what [`Pipeline::run`] gives on the same numbers, bit for bit.
    ///
    /// # Errors
    /// As [`Pipeline::run`] (errors name no file: the record was made in memory).
    pub fn run_borrowed(&mut self, t: &[f64], values: &[f64]) -> Result<Kinematics, Error> {
        self.check_layout(self.reconstructor.channels(), t.len(), values.len())?;
        let mut out = Kinematics {
            t: t.to_vec(),
            ..Kinematics::default()
        };
        self.chain(Cow::Borrowed(values), &mut out)
            .map_err(|e| at_line(e, &out))?;
        Ok(out)
    }

    fn check(&self, readings: &Readings) -> Result<(), Error> {
        self.check_layout(readings.channels, readings.len(), readings.values.len())
    }

    /// Channels, samples × channels = values, and enough samples for the method.
    fn check_layout(&self, channels: usize, samples: usize, values: usize) -> Result<(), Error> {
        let k = self.reconstructor.channels();
        if channels != k {
            return Err(Error::ChannelCount {
                path: None,
                expected: k,
                found: channels,
            });
        }
        if values != samples * k {
            return Err(Error::Layout {
                path: None,
                values,
                samples,
                channels: k,
            });
        }
        let method = self.options.method;
        if samples < method.min_samples() {
            return Err(Error::TooFewSamples {
                path: None,
                method,
                needed: method.min_samples(),
                found: samples,
            });
        }
        Ok(())
    }

    /// The chain on a record whose times are already in `out.t`: the readings go through the
    /// projected kernel once (`sym P`, α and the specific force at the reference point per
    /// sample; for the fused method straight into its first pass, `sym P` kept only for the
    /// quality), are released, and the estimator's passes write ω, α, Q and the quality.
    fn chain(&mut self, values: Cow<'_, [f64]>, out: &mut Kinematics) -> Result<(), Error> {
        let options = self.options;
        let n = out.t.len();
        let Kinematics {
            t,
            omega,
            alpha,
            orientation,
            acc,
            quality,
            lines: out_lines,
            sign_margin,
            diagnostics,
            ..
        } = out;
        *sign_margin = None;
        *diagnostics = None;
        let mut q = quality.take().unwrap_or_default();
        q.clear();
        orientation.clear();
        alpha.clear();
        alpha.reserve(n);
        acc.clear();
        acc.reserve(n);
        let sym_p = &mut self.sym_p;
        sym_p.clear();
        let partial = self.projector.is_partial();
        if partial && options.method == Method::Sqrt {
            return Err(Error::PartialArray {
                path: None,
                method: options.method,
                observable: self.reconstructor.observability(),
            });
        }
        let observed = self.reconstructor.observability().sym_p;
        // The fused method on a complete array takes the samples straight into its first pass;
        // on a partial array it needs sym P stored.
        let streaming = options.method == Method::Fused && !partial;
        let keep_sym = !options.skip_quality || !streaming;
        if keep_sym {
            sym_p.reserve(n);
        }
        // The diagnostics' inputs from the raw readings: noise per channel, and for arrays with
        // redundant channels the part no rigid field explains, at the examined samples.
        let k_ch = self.reconstructor.channels();
        let stride = if keep_sym {
            1
        } else {
            n.div_ceil(DIAGNOSTIC_SAMPLES).max(1)
        };
        channel_noise(
            &values,
            k_ch,
            n.div_ceil(NOISE_SAMPLES).max(1),
            &mut self.sigma,
            &mut self.scratch,
        );
        self.diag_residual.clear();
        if !self.reconstructor.residual_basis().is_empty() {
            let r = &self.reconstructor;
            self.diag_residual.extend(
                values
                    .chunks_exact(k_ch)
                    .step_by(stride)
                    .map(|m| (r.residual_norm2(m), m.iter().map(|x| x * x).sum())),
            );
        }
        // sym P at the examined samples when it is not kept for all (one row each, so the
        // record's pass below stays as it was).
        let diag_sym = &mut self.diag_sym;
        diag_sym.clear();
        if !keep_sym {
            for row in values.chunks_exact(k_ch).step_by(stride) {
                self.projector
                    .project_each(row, |s, _, _| diag_sym.push(s))
                    .map_err(Error::array)?;
            }
        }
        let mut integ = OrientationIntegrator::new(options.order);
        let fopts = FusedOptions {
            // The pipeline's quality comes from the diagnostics.
            quality: false,
            omega0_hint: options.omega0,
            ..FusedOptions::default()
        };
        let mut any_big = false;
        // The fused method takes the samples straight into its first pass.
        let mut recorder = if streaming {
            Some(FusedRecorder::new(t, &fopts, &mut self.fused)?)
        } else {
            None
        };
        self.projector
            .project_each(&values, |s, a, f| {
                if let Some(r) = recorder.as_mut() {
                    r.push(&s, &a);
                }
                // The overflow check below only runs when this pass met an overflow.
                any_big |= overflows3(&a) | overflows3(&f);
                alpha.push(a);
                acc.push(f);
                if keep_sym {
                    any_big |= overflows(s.xx)
                        | overflows(s.yy)
                        | overflows(s.zz)
                        | overflows(s.xy)
                        | overflows(s.xz)
                        | overflows(s.yz);
                    sym_p.push(s);
                }
            })
            .map_err(Error::array)?;
        drop(values);
        // Readings so large that the field overflows (1e300 m/s², say) are refused at the
        // first such sample, before the estimators spread the overflow over the record.
        let big = |v: &Vec3| v.iter().any(|x| overflows(*x));
        let first = (0..n).filter(|_| any_big).find(|&i| {
            big(&alpha[i])
                || big(&acc[i])
                || sym_p.get(i).is_some_and(|s| {
                    [s.xx, s.yy, s.zz, s.xy, s.xz, s.yz]
                        .iter()
                        .any(|x| overflows(*x))
                })
        });
        if let Some(i) = first {
            return Err(Error::NonFinite {
                path: None,
                where_: out_lines.describe(i),
                t: t[i],
                quantity: "the acceleration field",
            });
        }
        let mut fitted = None;
        // Whether the estimator's last pass saw every output value (ω, α, Q, the specific
        // force), and whether one was not finite.
        let (mut checked_in_pass, mut any_non_finite) = (false, false);
        if let Some(recorder) = recorder {
            orientation.reserve(n);
            let acc_ro: &[Vec3] = acc;
            let fit = recorder.solve(alpha, omega, None, &mut q, Some(acc_ro), |k, w, a| {
                let o = integ.push_quaternion(t[k], w, a);
                // The final check below only runs when this pass met a non-finite value.
                any_non_finite |= non_finite3(w)
                    | non_finite3(a)
                    | non_finite3(&acc_ro[k])
                    | !(o[0].is_finite() & o[1].is_finite() & o[2].is_finite() & o[3].is_finite());
                orientation.push(o);
            })?;
            checked_in_pass = true;
            *sign_margin = Some(fit.sign_margin);
            fitted = Some(fit);
        } else if options.method == Method::Fused {
            orientation.reserve(n);
            let fit = fused_partial(
                FusedSeries {
                    t,
                    sym_p,
                    alpha,
                    omega,
                    quality: &mut q,
                    specific_force: Some(acc),
                },
                observed,
                &fopts,
                &mut self.fused,
                |k, w, a| orientation.push(integ.push_quaternion(t[k], w, a)),
            )?;
            *sign_margin = Some(fit.sign_margin);
            fitted = Some(fit);
        } else {
            let guess = options.omega0.unwrap_or_else(Vec3::zeros);
            if options.method == Method::Integrate {
                cumulative_into(t, alpha, omega)?;
                omega.iter_mut().for_each(|w| *w += guess);
            } else {
                omega.clear();
                omega.reserve(n);
                sqrt_record_into(t, sym_p, alpha, &guess, &mut self.scratch, |s| {
                    omega.push(s.omega);
                })?;
            }
            orientation.reserve(n);
            orientation.extend(
                t.iter()
                    .zip(omega.iter())
                    .zip(alpha.iter())
                    .map(|((&tk, w), a)| integ.push_quaternion(tk, w, a)),
            );
        }
        if partial {
            // The specific force lacks the unobserved part of sym P times the reference point:
            // completed from hat(ω)² of the estimate.
            for (f, w) in acc.iter_mut().zip(omega.iter()) {
                if let Some((_, _, df)) = self.projector.completion(w) {
                    *f += df;
                }
            }
        }
        let s0 = fitted
            .as_ref()
            .map_or(Sym3::default(), |f| Sym3::from_mat(&f.sym_offset));
        let d = diagnose(
            &diagnostics::Inputs {
                t,
                lines: out_lines,
                omega,
                stride,
                sym: if keep_sym { sym_p } else { diag_sym },
                residual: &self.diag_residual,
                s0,
                observed,
                sigma: &self.sigma,
                reconstructor: &self.reconstructor,
                projector: &self.projector,
                fit: fitted.as_ref(),
                integrate: options.method == Method::Integrate,
            },
            (!options.skip_quality).then_some(&mut q),
        );
        *diagnostics = Some(d);
        *quality = (!options.skip_quality).then_some(q);
        if checked_in_pass && !any_non_finite && !partial && out.quality.is_none() {
            return Ok(());
        }
        check_finite(out)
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

/// `true` when a component of `v` is not finite (without a branch).
#[inline]
fn non_finite3(v: &Vec3) -> bool {
    !(v.x.is_finite() & v.y.is_finite() & v.z.is_finite())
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
