//! The peak of the acceleration field over a record at many body points (THEORY eq. 1).

use crate::pipeline::overflows;
use crate::{Error, Options, Pipeline};
use gyrofree_array::AccelerationField;
use gyrofree_array::field::{PeakField, Points, peak_field};
use gyrofree_record::Readings;
use gyrofree_so3::Vec3;

impl Pipeline {
    /// The peak magnitude of the field at every point over the record, and its time (THEORY
    /// eq. 1): the specific force `P X + q_f`, or with `gravity_removed` the acceleration
    /// `P X + q_f + Qᵀg`, using the array factored by this pipeline.
    ///
    /// Gravity removal needs the orientation (the fused reconstruction, whatever this pipeline's
    /// method) and the gravity direction, taken from the first [`crate::REST_WINDOW`] seconds, where the
    /// body must be at rest (there `f* = −Qᵀg`). `points` are body coordinates in metres.
    /// Memory: the record's 12 field coefficients per sample and, for gravity removal, its
    /// reconstruction; never points × samples.
    ///
    /// # Errors
    /// [`Error::ChannelCount`] / [`Error::Layout`] for readings that do not fit the array;
    /// [`Error::EmptyRecord`]; with `gravity_removed`, [`Error::TooFewSamples`] for a record the
    /// fused method cannot process; [`Error::NotAtRest`] when the rest window is not at rest. Every
    /// error names the record's source file.
    pub fn field_peaks(
        &mut self,
        readings: &Readings,
        points: &Points,
        gravity_removed: bool,
    ) -> Result<PeakField, Error> {
        let source = readings.source();
        self.field_peaks_inner(readings, points, gravity_removed)
            .map_err(|e| e.in_file(source))
    }

    fn field_peaks_inner(
        &mut self,
        readings: &Readings,
        points: &Points,
        gravity_removed: bool,
    ) -> Result<PeakField, Error> {
        let n = readings.len();
        if n == 0 {
            return Err(Error::EmptyRecord { path: None });
        }
        let mut fields = vec![AccelerationField::default(); n];
        // An array whose rate sensors give ω has no field of its own: it comes from the
        // reconstruction below (P = hat(α) + hat(ω)², q from the specific force there).
        let rate_only = self.reconstructor().is_none();
        if let Some(r) = self.reconstructor() {
            let mut buffer = Vec::new();
            r.reconstruct_into(
                self.calibrated(readings.values(), &mut buffer).as_ref(),
                &mut fields,
            )
            .map_err(Error::array)?;
        }
        // Readings so large that the field overflows (1e300 m/s², say) are refused at the first
        // such sample, not written as infinite peaks.
        if let Some(k) = fields
            .iter()
            .position(|f| f.p.iter().chain(f.q.iter()).any(|x| overflows(*x)))
        {
            return Err(Error::NonFinite {
                path: None,
                where_: readings.lines().describe(k),
                t: readings.t()[k],
                quantity: "the acceleration field",
            });
        }
        // A partial array's fields lack the unobserved part of sym P: completed from the
        // estimated ω (THEORY §8a). Removing gravity needs the orientation.
        let partial = self.reconstructor().is_some_and(|r| r.is_partial());
        let kin = if gravity_removed || partial || rate_only {
            let saved = *self.options();
            let base = if gravity_removed {
                Options::default()
            } else {
                saved
            };
            self.set_options(Options {
                skip_quality: true,
                skip_isolation: true,
                ..base
            });
            let mut kin = crate::Reconstruction::default();
            let done = self.run_into(readings, &mut kin);
            self.set_options(saved);
            done?;
            Some(kin.kinematics)
        } else {
            None
        };
        if let (true, Some(kin), Some(r)) = (partial, &kin, self.reconstructor()) {
            for (f, w) in fields.iter_mut().zip(&kin.omega) {
                r.complete(f, w);
            }
        }
        if let (true, Some(kin)) = (rate_only, &kin) {
            let reference = self.reference_point();
            for (i, f) in fields.iter_mut().enumerate() {
                let p = gyrofree_so3::hat(&kin.alpha[i]) + gyrofree_so3::hat_squared(&kin.omega[i]);
                *f = AccelerationField {
                    p,
                    q: kin.acc[i] - p * reference,
                };
            }
        }
        if let (true, Some(kin)) = (gravity_removed, &kin) {
            let q = crate::export::rotations(kin);
            let g_space = crate::export::rest_gravity_with(kin, &q)?;
            for (f, qi) in fields.iter_mut().zip(&q) {
                f.q += qi.transpose() * g_space;
            }
        }
        let peaks = peak_field(points, &fields, readings.t());
        if let Some(i) = peaks.peak.iter().position(|p| !p.is_finite()) {
            // A point so far out that |P X + q| overflows: name the first sample where it does.
            let x = Vec3::new(points.x[i], points.y[i], points.z[i]);
            let k = fields
                .iter()
                .position(|f| !f.at(&x).norm().is_finite())
                .unwrap_or(0);
            return Err(Error::NonFinite {
                path: None,
                where_: readings.lines().describe(k),
                t: readings.t()[k],
                quantity: "the field at a point of the mesh",
            });
        }
        Ok(peaks)
    }
}
