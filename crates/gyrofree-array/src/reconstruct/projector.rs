//! The reconstruction composed with the maps to sym P, α and the specific force: one mat-vec per sample.

use super::{AccelerationField, ArrayError, Sym3, UNKNOWNS, Vec3, map_batch};

/// `(sym P, α, f*(x))` of every sample in one mat-vec per sample: the reconstruction composed
/// once with the linear maps `P ↦ sym P`, `P ↦ vee(P)` and `(P, q) ↦ P x + q`, so nothing else is
/// computed or stored per sample (what the angular-velocity estimators and the kinematics need).
/// Equal to [`Reconstructor::reconstruct_into`](crate::Reconstructor::reconstruct_into) followed by those maps to round-off.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleProjector {
    pub(super) columns: Vec<[f64; UNKNOWNS]>,
    pub(super) channels: usize,
    /// Partial arrays: the outputs' increments per component of `hat(ω)²`.
    pub(super) fill: Option<[[f64; UNKNOWNS]; 6]>,
}

impl SampleProjector {
    /// `true` for a partial array (see [`Reconstructor::is_partial`](crate::Reconstructor::is_partial)): the unobserved components
    /// of sym P come out as 0 and the specific force lacks their part until
    /// [`SampleProjector::completion`] is added.
    #[must_use]
    pub fn is_partial(&self) -> bool {
        self.fill.is_some()
    }

    /// The standard deviation of each output `(sym P xx, yy, zz, xy, xz, yz, α, f*(x))` for
    /// independent white noise of std `sigma[k]` on channel k (`Σ_k c_rk² σ_k²`).
    /// Channels beyond `sigma`'s length count as noiseless.
    #[must_use]
    pub fn output_noise(&self, sigma: &[f64]) -> [f64; UNKNOWNS] {
        std::array::from_fn(|r| {
            self.columns
                .iter()
                .zip(sigma)
                .map(|(c, s)| (c[r] * s).powi(2))
                .sum::<f64>()
                .sqrt()
        })
    }

    /// Per channel, the coefficients of the outputs `(sym P xx, yy, zz, xy, xz, yz, α, f*(x))` in
    /// its reading (the outputs of a sample are `Σ_k columns[k] · m_k`).
    #[must_use]
    pub fn columns(&self) -> &[[f64; UNKNOWNS]] {
        &self.columns
    }

    /// The covariance of the outputs `(sym P xx, yy, zz, xy, xz, yz, α, f*(x))` of one sample
    /// for independent white noise of std `sigma[k]` on channel k (`Σ_k σ_k² c_k c_kᵀ`, the
    /// diagonal [`SampleProjector::output_noise`] squared). Channels beyond `sigma`'s length
    /// count as noiseless.
    #[must_use]
    pub fn output_covariance(&self, sigma: &[f64]) -> [[f64; UNKNOWNS]; UNKNOWNS] {
        let mut c = [[0.0; UNKNOWNS]; UNKNOWNS];
        for (col, s) in self.columns.iter().zip(sigma) {
            let v = s * s;
            for (r, row) in c.iter_mut().enumerate() {
                for (q, x) in row.iter_mut().enumerate() {
                    *x += v * col[r] * col[q];
                }
            }
        }
        c
    }

    /// For a partial array, what completing the field with `hat(ω)²` adds to the outputs
    /// `(sym P, α, f*(x))` of one sample (α's part is zero); `None` for a complete array.
    #[must_use]
    pub fn completion(&self, omega: &Vec3) -> Option<(Sym3, Vec3, Vec3)> {
        let fill = self.fill.as_ref()?;
        let s = Sym3::hat_squared(omega);
        let s = [s.xx, s.yy, s.zz, s.xy, s.xz, s.yz];
        let o: [f64; UNKNOWNS] = std::array::from_fn(|r| (0..6).map(|c| fill[c][r] * s[c]).sum());
        Some((
            Sym3 {
                xx: o[0],
                yy: o[1],
                zz: o[2],
                xy: o[3],
                xz: o[4],
                yz: o[5],
            },
            Vec3::new(o[6], o[7], o[8]),
            Vec3::new(o[9], o[10], o[11]),
        ))
    }

    /// Calls `sink(sym P, α, f*(x))` for every sample of a sample-major buffer, in order
    /// (`readings[s·K + k]` is channel `k` of sample `s`, m/s²). Allocates nothing; the same
    /// run-time kernel choice as [`Reconstructor::reconstruct_into`](crate::Reconstructor::reconstruct_into).
    ///
    /// # Errors
    /// [`ArrayError::BufferLength`] when the length is not a multiple of the channel count.
    ///
    /// # Examples
    /// ```
    /// use gyrofree_array::{ArrayGeometry, Reconstructor};
    /// use gyrofree_so3::{sym, vee, Mat3, Sym3, Vec3};
    /// let pos = [Vec3::zeros(), Vec3::new(0.03, 0.0, 0.0), Vec3::new(0.0, 0.03, 0.0), Vec3::new(0.0, 0.0, 0.03)];
    /// let geo = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
    /// let p = Mat3::new(-4.0, 1.0, 2.0, 3.0, -5.0, 0.5, -1.0, 0.2, -3.0);
    /// let q = Vec3::new(0.1, -9.8, 3.0);
    /// let x = Vec3::new(0.01, 0.02, -0.05);
    /// let mut got = Vec::new();
    /// Reconstructor::new(&geo).unwrap().projector(&x)
    ///     .project_each(&geo.ideal_readings(&p, &q), |s, a, f| got.push((s, a, f))).unwrap();
    /// approx::assert_relative_eq!(got[0].0.to_mat(), sym(&p), epsilon = 1e-12);
    /// approx::assert_relative_eq!(got[0].1, vee(&p), epsilon = 1e-12);
    /// approx::assert_relative_eq!(got[0].2, p * x + q, epsilon = 1e-12);
    /// ```
    pub fn project_each(
        &self,
        readings: &[f64],
        mut sink: impl FnMut(Sym3, Vec3, Vec3),
    ) -> Result<(), ArrayError> {
        if self.channels == 0 || !readings.len().is_multiple_of(self.channels) {
            return Err(ArrayError::BufferLength {
                expected: readings.len().div_ceil(self.channels.max(1)) * self.channels,
                found: readings.len(),
            });
        }
        map_batch(&self.columns, readings, |o| {
            sink(
                Sym3 {
                    xx: o[0],
                    yy: o[1],
                    zz: o[2],
                    xy: o[3],
                    xz: o[4],
                    yz: o[5],
                },
                Vec3::new(o[6], o[7], o[8]),
                Vec3::new(o[9], o[10], o[11]),
            );
        });
        Ok(())
    }
}

/// `out[s] = from_theta(Σₖ columns[k] · readings[s·K + k])`, lengths already checked.
pub(super) fn reconstruct_batch(
    columns: &[[f64; UNKNOWNS]],
    readings: &[f64],
    out: &mut [AccelerationField],
) {
    let mut o = out.iter_mut();
    map_batch(columns, readings, |t| {
        if let Some(o) = o.next() {
            *o = AccelerationField::from_theta(t);
        }
    });
}
