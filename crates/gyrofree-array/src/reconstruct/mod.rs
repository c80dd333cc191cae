//! Reconstruction of `P` and `q` from channel readings (THEORY §3).

use crate::kernels::map_batch;
use crate::theta::{
    Q, UNKNOWNS, apply, functional_in_scaled, functionals, p_index, specific_force_functionals,
};
use crate::{ArrayError, ArrayGeometry};
use gyrofree_so3::{Mat3, Sym3, Vec3, sym, vee};

/// Largest condition number of the (scaled, centred) design matrix accepted: above it the
/// reconstruction amplifies the sensor noise ten thousand times or more (a fourth sensor 10 µm off
/// the plane of the others on a 3 cm array), so the array is refused with the figures.
pub const CONDITION_LIMIT: f64 = 1e4;

/// Smallest spread of the sensor positions accepted, m: below it the rotational part of the
/// readings (P times the baseline) sinks under the resolution of the readings themselves, so P
/// cannot be told from q whatever the scaled conditioning says.
pub const MIN_BASELINE: f64 = 1e-6;

/// Condition number above which an accepted array deserves a warning (a fourth sensor 1 mm off the
/// plane of a 3 cm array gives 40; the fixtures' arrays 2.1 and 2.2).
pub const CONDITION_WARNING: f64 = 100.0;

/// Relative singular-value threshold below which the (scaled, centred) design matrix is taken as
/// rank deficient.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// The acceleration field of a rigid body at one instant, body frame (THEORY eq. 1–2):
///
/// ```text
/// f*(X) = P X + q        P = Ω² + hat(α),   q = specific-force offset at the body origin
/// ```
///
/// With accelerometer readings, `q` is the specific-force offset `q_f = q − Qᵀg` (THEORY §2), so
/// [`AccelerationField::at`] is what a virtual accelerometer at `X` would read.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelerationField {
    /// `P = Qᵀ Q̈` (1/s²).
    pub p: Mat3,
    /// Specific-force offset at the body origin (m/s²).
    pub q: Vec3,
}

impl AccelerationField {
    /// `f*(X) = P X + q`, the specific force at body point `X` (m/s², body frame).
    ///
    /// # Examples
    /// ```
    /// use gyrofree_array::AccelerationField;
    /// use gyrofree_so3::{Mat3, Vec3};
    /// let f = AccelerationField { p: Mat3::identity() * 2.0, q: Vec3::new(0.0, 0.0, 9.8) };
    /// assert_eq!(f.at(&Vec3::new(1.0, 0.0, 0.0)), Vec3::new(2.0, 0.0, 9.8));
    /// ```
    #[inline]
    #[must_use]
    pub fn at(&self, x: &Vec3) -> Vec3 {
        self.p * x + self.q
    }

    /// `|f*(X)|` — equal to the spatial magnitude, since `Q` is orthogonal.
    #[inline]
    #[must_use]
    pub fn magnitude_at(&self, x: &Vec3) -> f64 {
        self.at(x).norm()
    }

    /// Angular acceleration `α = vee(skew P)` (rad/s², body frame).
    #[inline]
    #[must_use]
    pub fn alpha(&self) -> Vec3 {
        vee(&self.p)
    }

    /// `sym P = Ω² = ω⊗ω − |ω|² I` (1/s²).
    #[inline]
    #[must_use]
    pub fn sym_p(&self) -> Mat3 {
        sym(&self.p)
    }

    /// From the parameter vector `θ = (P₁₁, P₂₁, P₃₁, P₁₂, …, P₃₃, q₁, q₂, q₃)` (P by columns,
    /// nalgebra's storage order).
    #[inline]
    #[must_use]
    pub fn from_theta(t: &[f64; UNKNOWNS]) -> Self {
        Self {
            p: Mat3::from_column_slice(&t[..Q]),
            q: Vec3::new(t[Q], t[Q + 1], t[Q + 2]),
        }
    }

    /// The parameter vector θ of this field (the inverse of [`AccelerationField::from_theta`]).
    #[inline]
    #[must_use]
    pub fn to_theta(&self) -> [f64; UNKNOWNS] {
        let mut t = [0.0; UNKNOWNS];
        t[..Q].copy_from_slice(self.p.as_slice());
        t[Q..].copy_from_slice(self.q.as_slice());
        t
    }
}

/// Which parts of `(P, q)` an array determines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Observability {
    /// Components of `α = vee(skew P)`.
    pub alpha: [bool; 3],
    /// Components of `sym P`: xx, yy, zz, xy, xz, yz.
    pub sym_p: [bool; 6],
    /// Components of `q`.
    pub q: [bool; 3],
}

impl Observability {
    /// Every part observable.
    pub const COMPLETE: Self = Self {
        alpha: [true; 3],
        sym_p: [true; 6],
        q: [true; 3],
    };

    /// Everything is observable.
    #[must_use]
    pub fn is_complete(&self) -> bool {
        self.alpha
            .iter()
            .chain(&self.sym_p)
            .chain(&self.q)
            .all(|&b| b)
    }
}

impl std::fmt::Display for Observability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |names: &[&str], flags: &[bool]| -> String {
            let v: Vec<&str> = names
                .iter()
                .zip(flags)
                .filter(|(_, b)| **b)
                .map(|(n, _)| *n)
                .collect();
            if v.is_empty() {
                "none".into()
            } else {
                v.join(" ")
            }
        };
        write!(
            f,
            "alpha [{}], sym P [{}], q [{}]",
            list(&["x", "y", "z"], &self.alpha),
            list(&["xx", "yy", "zz", "xy", "xz", "yz"], &self.sym_p),
            list(&["x", "y", "z"], &self.q)
        )
    }
}

/// Standard deviations per unit channel noise σ (THEORY §3: `Cov θ = σ² (AᵀA)⁻¹`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseGain {
    /// Std of each entry of `P` per unit σ (1/m).
    pub p: Mat3,
    /// Std of each component of `α` per unit σ (1/m).
    pub alpha: Vec3,
    /// Std of each component of the specific force at the reference point per unit σ.
    pub specific_force_at_reference: Vec3,
    /// Condition number of the scaled, centred design matrix.
    pub condition: f64,
}

/// The linear reconstruction `θ = A⁺ m` for one array geometry, factored once (faer SVD).
///
/// Row `k` of the design matrix is `[nₖ ⊗ Xₖ, nₖ]` (THEORY §3), with θ ordered as in
/// [`AccelerationField::from_theta`]. It is formed in centroid-shifted,
/// baseline-scaled coordinates for conditioning; the shift and scale are folded back into the
/// stored 12×K matrix, so each sample costs one 12×K mat-vec and no allocation.
#[derive(Debug, Clone)]
pub struct Reconstructor {
    /// Column-major 12×K: the coefficients of channel k are `columns[k]`.
    columns: Vec<[f64; UNKNOWNS]>,
    channels: usize,
    singular_values: Vec<f64>,
    condition: f64,
    reference_point: Vec3,
    observable: Observability,
    /// For a partial array, `θ += Σ_c fill[c] · hat(ω)²_c` completes a field (c = xx, yy, zz,
    /// xy, xz, yz).
    fill: Option<[[f64; UNKNOWNS]; 6]>,
    residual: Vec<Vec<f64>>,
}

impl Reconstructor {
    /// Factors the design matrix of `geometry` once.
    ///
    /// # Errors
    /// [`ArrayError::TooFewChannels`] below 12 channels and [`ArrayError::Unobservable`] when the
    /// design matrix has rank < 12 (coplanar or collinear sensors, too few independent directions),
    /// each reporting the singular values, the condition number and which parts are observable.
    ///
    /// # Examples
    /// ```
    /// use gyrofree_array::{ArrayGeometry, Reconstructor};
    /// use gyrofree_so3::{Mat3, Vec3};
    /// let pos = [Vec3::zeros(), Vec3::new(0.03, 0.0, 0.0), Vec3::new(0.0, 0.03, 0.0), Vec3::new(0.0, 0.0, 0.03)];
    /// let geo = ArrayGeometry::triads("tetra", &pos, &[Mat3::identity(); 4], Vec3::zeros());
    /// let rec = Reconstructor::new(&geo).unwrap();
    /// let p = Mat3::new(-4.0, 1.0, 2.0, 3.0, -5.0, 0.5, -1.0, 0.2, -3.0);
    /// let q = Vec3::new(0.1, -9.8, 3.0);
    /// let f = rec.reconstruct(&geo.ideal_readings(&p, &q)).unwrap();
    /// approx::assert_relative_eq!(f.p, p, epsilon = 1e-12);
    /// approx::assert_relative_eq!(f.q, q, epsilon = 1e-12);
    /// ```
    pub fn new(geometry: &ArrayGeometry) -> Result<Self, ArrayError> {
        let k = geometry.channels.len();
        let (a, centroid, scale, position_spread) = scaled_design(geometry);
        let svd = a.svd().map_err(|_| ArrayError::Unobservable {
            rank: 0,
            singular_values: vec![],
            condition: f64::INFINITY,
            position_spread,
            observable: Observability::default(),
        })?;
        let s = svd.S().column_vector();
        let ns = s.nrows();
        let singular_values: Vec<f64> = (0..ns).map(|i| s[i]).collect();
        let smax = singular_values.first().copied().unwrap_or(0.0);
        let rank = singular_values
            .iter()
            .filter(|&&x| x > RANK_TOLERANCE * smax)
            .count();
        let v = svd.V();
        let unscale = |col: &[f64; UNKNOWNS]| unscale(col, &centroid, scale);
        let null: Vec<[f64; UNKNOWNS]> = (rank..UNKNOWNS)
            .map(|j| unscale(&std::array::from_fn(|i| v[(i, j)])))
            .collect();
        let mut observable = Observability::COMPLETE;
        let mut fill = None;
        if rank < UNKNOWNS {
            observable = observability(v, rank, &centroid, scale);
            // Reconstructed anyway when α is observable and sym P, once known, fixes the rest.
            fill = if observable.alpha.iter().all(|&b| b) {
                completion(&null)
            } else {
                None
            };
            if fill.is_none() {
                let condition = f64::INFINITY;
                if k < UNKNOWNS {
                    return Err(ArrayError::TooFewChannels {
                        channels: k,
                        observable,
                    });
                }
                return Err(ArrayError::Unobservable {
                    rank,
                    singular_values,
                    condition,
                    position_spread,
                    observable,
                });
            }
        }
        let condition = smax / singular_values[rank - 1];
        if position_spread[0] < MIN_BASELINE {
            return Err(ArrayError::BaselineTooSmall {
                spread: position_spread[0],
                min: MIN_BASELINE,
            });
        }
        if condition > CONDITION_LIMIT {
            return Err(ArrayError::IllConditioned {
                condition,
                limit: CONDITION_LIMIT,
                singular_values,
                position_spread,
            });
        }
        // A⁺ = V Σ⁻¹ Uᵀ over the rank (scaled coordinates θ' = (P·scale, q + P c₀)), unscaled;
        // for a partial array projected so that the unobserved parts of sym P are 0.
        let u = svd.U();
        let sym_rows = &functionals()[3..9];
        let mut columns = vec![[0.0; UNKNOWNS]; k];
        for (ch, column) in columns.iter_mut().enumerate() {
            let col: [f64; UNKNOWNS] = std::array::from_fn(|r| {
                (0..rank)
                    .map(|j| v[(r, j)] * u[(ch, j)] / singular_values[j])
                    .sum()
            });
            let mut col = unscale(&col);
            if let Some(fill) = &fill {
                let cs: [f64; 6] = std::array::from_fn(|c| apply(&sym_rows[c], &col));
                for (c, f) in fill.iter().enumerate() {
                    for (x, fx) in col.iter_mut().zip(f) {
                        *x -= fx * cs[c];
                    }
                }
            }
            *column = col;
        }
        // The readings' components outside the design's column space (K > rank only).
        let residual = (rank..u.ncols())
            .map(|j| (0..k).map(|ch| u[(ch, j)]).collect())
            .collect();
        Ok(Self {
            columns,
            channels: k,
            singular_values,
            condition,
            reference_point: geometry.reference_point,
            observable,
            fill,
            residual,
        })
    }

    /// Which parts of `(P, q)` the array determines (everything, unless it is a partial array
    /// such as the 3-2-2-2 package: see [`Reconstructor::is_partial`]).
    #[must_use]
    pub fn observability(&self) -> Observability {
        self.observable
    }

    /// `true` for an array that determines α but not all of sym P (the 3-2-2-2 package): its
    /// reconstruction leaves the unobserved components of sym P at 0, to be completed from an
    /// estimate of ω with [`Reconstructor::complete`].
    #[must_use]
    pub fn is_partial(&self) -> bool {
        self.fill.is_some()
    }

    /// Completes a field of a partial array with `hat(ω)²` for the parts of sym P it does not
    /// observe (THEORY §8a): `θ += N G vec(hat(ω)²)`, N the null space of the design matrix and
    /// G the pseudo-inverse of sym P on it, so the observed parts (α, the observed sym P, q where
    /// observed) are untouched and `P X + q` is complete. Does nothing for a complete array.
    ///
    /// # Examples
    /// ```
    /// use gyrofree_array::{ArrayGeometry, Reconstructor, ArraySpec};
    /// use gyrofree_so3::{hat, hat_squared, Mat3, Vec3};
    /// let spec: ArraySpec = serde_json::from_str(r#"{"sensors":[
    ///   {"name":"o","position":[0,0,0],"axes":[[1,0,0],[0,1,0],[0,0,1]]},
    ///   {"name":"x","position":[0.05,0,0],"axes":[[0,1,0],[0,0,1]]},
    ///   {"name":"y","position":[0,0.05,0],"axes":[[1,0,0],[0,0,1]]},
    ///   {"name":"z","position":[0,0,0.05],"axes":[[1,0,0],[0,1,0]]}]}"#).unwrap();
    /// let geo = ArrayGeometry::from_spec(&spec).unwrap();
    /// let rec = Reconstructor::new(&geo).unwrap();
    /// assert!(rec.is_partial());
    /// let (w, a) = (Vec3::new(3.0, -2.0, 5.0), Vec3::new(100.0, 20.0, -40.0));
    /// let p = hat_squared(&w) + hat(&a);
    /// let q = Vec3::new(0.1, -9.8, 3.0);
    /// let mut f = rec.reconstruct(&geo.ideal_readings(&p, &q)).unwrap();
    /// approx::assert_relative_eq!(f.alpha(), a, epsilon = 1e-10);
    /// rec.complete(&mut f, &w);
    /// approx::assert_relative_eq!(f.p, p, epsilon = 1e-10);
    /// approx::assert_relative_eq!(f.q, q, epsilon = 1e-10);
    /// ```
    pub fn complete(&self, field: &mut AccelerationField, omega: &Vec3) {
        let Some(fill) = &self.fill else {
            return;
        };
        let s = Sym3::hat_squared(omega);
        let s = [s.xx, s.yy, s.zz, s.xy, s.xz, s.yz];
        let mut t = field.to_theta();
        for (c, f) in fill.iter().enumerate() {
            for (x, fx) in t.iter_mut().zip(f) {
                *x += fx * s[c];
            }
        }
        *field = AccelerationField::from_theta(&t);
    }

    /// Per channel, the components of the readings that no rigid field explains: the rows of
    /// an orthonormal basis of the left null space of the design matrix (`K − rank` rows of K;
    /// none for an array with exactly as many independent channels as unknowns). For noise of
    /// std σ per channel, `Σ_rows (row · m)²` is σ² χ² with `K − rank` degrees of freedom.
    #[must_use]
    pub fn residual_basis(&self) -> &[Vec<f64>] {
        &self.residual
    }

    /// `Σ_rows (row · m)²` of one sample's readings `m` over [`Reconstructor::residual_basis`]
    /// (0 when the basis is empty): what no rigid field explains.
    #[must_use]
    pub fn residual_norm2(&self, m: &[f64]) -> f64 {
        self.residual
            .iter()
            .map(|row| row.iter().zip(m).map(|(a, b)| a * b).sum::<f64>().powi(2))
            .sum()
    }

    /// The expectation of [`Reconstructor::residual_norm2`] for noise of std `sigma[k]` per
    /// channel.
    #[must_use]
    pub fn residual_noise2(&self, sigma: &[f64]) -> f64 {
        self.residual
            .iter()
            .map(|row| {
                row.iter()
                    .zip(sigma)
                    .map(|(a, s)| (a * s).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }

    /// Number of channels K.
    #[must_use]
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Singular values of the scaled, centred design matrix, descending.
    #[must_use]
    pub fn singular_values(&self) -> &[f64] {
        &self.singular_values
    }

    /// Condition number σ_max/σ_min of the scaled, centred design matrix.
    #[must_use]
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// The reference point of the geometry (m, body frame).
    #[must_use]
    pub fn reference_point(&self) -> Vec3 {
        self.reference_point
    }

    /// The reconstruction matrix `A⁺` by columns (`θ = A⁺ m = Σₖ columns[k] mₖ`).
    #[must_use]
    pub fn columns(&self) -> &[[f64; UNKNOWNS]] {
        &self.columns
    }

    /// The per-sample quantities at body point `x` straight from the readings: see
    /// [`SampleProjector`].
    #[must_use]
    pub fn projector(&self, x: &Vec3) -> SampleProjector {
        // The output's functionals: sym P (xx, yy, zz, xy, xz, yz), α = vee(P), P x + q.
        let f = functionals();
        let sf = specific_force_functionals(x);
        let rows: Vec<&[f64; UNKNOWNS]> = f[3..9].iter().chain(&f[..3]).chain(&sf).collect();
        let columns = self
            .columns
            .iter()
            .map(|c| std::array::from_fn(|r| apply(rows[r], c)))
            .collect();
        let fill = self
            .fill
            .map(|fill| fill.map(|f| std::array::from_fn(|r| apply(rows[r], &f))));
        SampleProjector {
            columns,
            channels: self.channels,
            fill,
        }
    }

    /// A warning when the array amplifies the sensor noise much (its condition number is above
    /// [`CONDITION_WARNING`]), with the figures; `None` for a well-conditioned array.
    #[must_use]
    pub fn conditioning_warning(&self) -> Option<String> {
        let c = self.condition;
        if c <= CONDITION_WARNING {
            return None;
        }
        let g = self.noise_gain();
        let max = |v: &Vec3| v.iter().copied().fold(0.0, f64::max);
        Some(format!(
            "the array is ill-conditioned (condition number {c:.0}, above {CONDITION_WARNING}): per 1 m/s² of channel noise, α gets up to {:.3} rad/s² of noise and the specific force at the reference point {:.3} m/s²; check the sensor positions (nearly coplanar or collinear?)",
            max(&g.alpha),
            max(&g.specific_force_at_reference),
        ))
    }

    /// The field `(P, q)` of one sample (the same kernel as [`Reconstructor::reconstruct_into`], so
    /// streaming and batch results are identical bit for bit).
    ///
    /// # Errors
    /// [`ArrayError::BufferLength`] when `readings.len() != K`.
    pub fn reconstruct(&self, readings: &[f64]) -> Result<AccelerationField, ArrayError> {
        if readings.len() != self.channels {
            return Err(ArrayError::BufferLength {
                expected: self.channels,
                found: readings.len(),
            });
        }
        let mut out = AccelerationField::default();
        reconstruct_batch(&self.columns, readings, std::slice::from_mut(&mut out));
        Ok(out)
    }

    /// Batch reconstruction over a contiguous sample-major buffer (`readings[s·K + k]` is channel
    /// `k` of sample `s`, m/s²) into `out` (one field per sample). Allocates nothing.
    ///
    /// On x86-64 CPUs with AVX2 and FMA (detected at run time) the mat-vec runs in a kernel compiled
    /// for them; elsewhere in the baseline kernel. Both give the same results to round-off (FMA
    /// rounds once where the baseline rounds twice).
    ///
    /// # Errors
    /// [`ArrayError::BufferLength`] when `readings.len() != K · out.len()`.
    pub fn reconstruct_into(
        &self,
        readings: &[f64],
        out: &mut [AccelerationField],
    ) -> Result<(), ArrayError> {
        if readings.len() != self.channels * out.len() {
            return Err(ArrayError::BufferLength {
                expected: self.channels * out.len(),
                found: readings.len(),
            });
        }
        if self.channels == 0 {
            return Ok(());
        }
        reconstruct_batch(&self.columns, readings, out);
        Ok(())
    }

    /// Standard deviations of P, α and the specific force at the reference point per unit white
    /// channel noise σ: `Cov θ = σ² A⁺ A⁺ᵀ = σ² (AᵀA)⁻¹`.
    #[must_use]
    pub fn noise_gain(&self) -> NoiseGain {
        // var(c·θ) = Σ_k (c · M[:,k])².
        let var = |c: &[f64; UNKNOWNS]| -> f64 {
            self.columns.iter().map(|col| apply(c, col).powi(2)).sum()
        };
        let f = functionals();
        let mut p = Mat3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                let mut c = [0.0; UNKNOWNS];
                c[i + 3 * j] = 1.0;
                p[(i, j)] = var(&c).sqrt();
            }
        }
        let alpha = Vec3::new(var(&f[0]).sqrt(), var(&f[1]).sqrt(), var(&f[2]).sqrt());
        let sf = specific_force_functionals(&self.reference_point).map(|c| var(&c).sqrt());
        let sf = Vec3::from(sf);
        NoiseGain {
            p,
            alpha,
            specific_force_at_reference: sf,
            condition: self.condition,
        }
    }
}

/// `θ = (P, q)` from the scaled, shifted `θ' = (P' = L P, q' = q + P c₀)`.
fn unscale(col: &[f64; UNKNOWNS], centroid: &Vec3, scale: f64) -> [f64; UNKNOWNS] {
    let mut out = [0.0; UNKNOWNS];
    for i in 0..Q {
        out[i] = col[i] / scale;
    }
    for i in 0..3 {
        let pc: f64 = (0..3).map(|j| out[p_index(i, j)] * centroid[j]).sum();
        out[Q + i] = col[Q + i] - pc;
    }
    out
}

/// For a null space `N` (its vectors in θ coordinates) on which sym P alone is injective, the
/// completion `N G` with `G = (C N)⁺`, C the six sym-P functionals: `θ + N G (s − C θ)` is the
/// field whose sym P is `s` wherever the array does not observe it. `None` when knowing all of
/// sym P does not fix the null space (some of q, or α, unobservable).
fn completion(null: &[[f64; UNKNOWNS]]) -> Option<[[f64; UNKNOWNS]; 6]> {
    let d = null.len();
    let rows = &functionals()[3..9];
    let cn = nalgebra::DMatrix::from_fn(6, d, |c, j| apply(&rows[c], &null[j]));
    let svd = cn.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let resolved = smax > 0.0 && svd.singular_values.iter().all(|&x| x > 1e-8 * smax);
    if d == 0 || !resolved {
        return None;
    }
    let g = svd.pseudo_inverse(0.0).ok()?;
    Some(std::array::from_fn(|c| {
        std::array::from_fn(|i| (0..d).map(|j| null[j][i] * g[(j, c)]).sum())
    }))
}

/// The design matrix `[nₖ ⊗ (Xₖ − c₀)/L, nₖ]` with its centroid `c₀`, baseline scale `L` and the
/// singular values of the centred positions.
fn scaled_design(geometry: &ArrayGeometry) -> (faer::Mat<f64>, Vec3, f64, [f64; 3]) {
    let k = geometry.channels.len();
    let centroid = if k == 0 {
        Vec3::zeros()
    } else {
        geometry
            .channels
            .iter()
            .fold(Vec3::zeros(), |acc, c| acc + c.position)
            / k as f64
    };
    let rms = if k == 0 {
        1.0
    } else {
        (geometry
            .channels
            .iter()
            .map(|c| (c.position - centroid).norm_squared())
            .sum::<f64>()
            / k as f64)
            .sqrt()
    };
    let scale = if rms > 0.0 { rms } else { 1.0 };
    let mut second = Mat3::zeros();
    for c in &geometry.channels {
        let d = c.position - centroid;
        second += d * d.transpose();
    }
    let ev = nalgebra::SymmetricEigen::new(second).eigenvalues;
    let mut spread = [ev[0], ev[1], ev[2]].map(|x| x.max(0.0).sqrt());
    spread.sort_by(|a, b| b.total_cmp(a));
    let a = faer::Mat::<f64>::from_fn(k, UNKNOWNS, |r, col| {
        let ch = &geometry.channels[r];
        if col < Q {
            let (i, j) = (col % 3, col / 3);
            debug_assert_eq!(p_index(i, j), col);
            ch.direction[i] * (ch.position[j] - centroid[j]) / scale
        } else {
            ch.direction[col - Q]
        }
    });
    (a, centroid, scale, spread)
}

/// The research note's four-triad method with reciprocal vectors, using the corrected formula of
/// THEORY eq. (4):
///
/// ```text
/// ΔXⁱ = Xⁱ − X⁰,  Δa*ⁱ = a*ⁱ − a*⁰,  V = ΔX¹·(ΔX²×ΔX³)
/// ΔY¹ = ΔX²×ΔX³/V,  ΔY² = ΔX³×ΔX¹/V,  ΔY³ = ΔX¹×ΔX²/V      (ΔYⁱ·ΔXʲ = δᵢⱼ)
/// P = Σᵢ Δa*ⁱ ⊗ ΔYⁱ,   q = a*⁰ − P X⁰
/// ```
///
/// `accelerations` are the body-frame specific-force vectors at the four points (for a triad with
/// orthonormal axes N, `a* = N m`).
///
/// # Errors
/// [`ArrayError::CoplanarSensors`] when `|V| ≤ relative_tolerance · L³` with `L` the largest
/// `|ΔXⁱ|` (P is then unobservable along the normal).
///
/// # Examples
/// ```
/// use gyrofree_array::four_triad_field;
/// use gyrofree_so3::{Mat3, Vec3};
/// let x = [Vec3::zeros(), Vec3::x() * 0.03, Vec3::y() * 0.03, Vec3::z() * 0.03];
/// let p = Mat3::new(-4.0, 1.0, 2.0, 3.0, -5.0, 0.5, -1.0, 0.2, -3.0);
/// let q = Vec3::new(0.1, -9.8, 3.0);
/// let a = x.map(|xi| p * xi + q);
/// let f = four_triad_field(&x, &a, 1e-9).unwrap();
/// approx::assert_relative_eq!(f.p, p, epsilon = 1e-12);
/// ```
pub fn four_triad_field(
    positions: &[Vec3; 4],
    accelerations: &[Vec3; 4],
    relative_tolerance: f64,
) -> Result<AccelerationField, ArrayError> {
    let dx = [1, 2, 3].map(|i| positions[i] - positions[0]);
    let da = [1, 2, 3].map(|i| accelerations[i] - accelerations[0]);
    let volume = dx[0].dot(&dx[1].cross(&dx[2]));
    let l = dx.iter().map(|d| d.norm()).fold(0.0, f64::max);
    let tolerance = relative_tolerance * l * l * l;
    if volume.abs() <= tolerance || !volume.is_finite() {
        return Err(ArrayError::CoplanarSensors { volume, tolerance });
    }
    let dy = [
        dx[1].cross(&dx[2]) / volume,
        dx[2].cross(&dx[0]) / volume,
        dx[0].cross(&dx[1]) / volume,
    ];
    let p = (0..3).fold(Mat3::zeros(), |acc, i| acc + da[i] * dy[i].transpose());
    let q = accelerations[0] - p * positions[0];
    Ok(AccelerationField { p, q })
}

mod projector;
pub use projector::SampleProjector;
use projector::reconstruct_batch;

/// Which parts of `(P, q)` a design of rank `rank` determines: a functional `c·θ` is observable
/// iff, written in the scaled coordinates θ' (`centroid`, `scale`), it is orthogonal to the null
/// space of A' (the columns of V beyond the rank).
fn observability(
    v: faer::MatRef<'_, f64>,
    rank: usize,
    centroid: &Vec3,
    scale: f64,
) -> Observability {
    let flags: Vec<bool> = functionals()
        .iter()
        .map(|c| {
            let cs = functional_in_scaled(c, centroid, scale);
            let cn = cs.iter().map(|x| x * x).sum::<f64>().sqrt();
            let leak = (rank..UNKNOWNS)
                .map(|j| {
                    let d: f64 = (0..UNKNOWNS).map(|i| v[(i, j)] * cs[i]).sum();
                    d * d
                })
                .sum::<f64>()
                .sqrt();
            leak <= 1e-8 * cn
        })
        .collect();
    Observability {
        alpha: [flags[0], flags[1], flags[2]],
        sym_p: [flags[3], flags[4], flags[5], flags[6], flags[7], flags[8]],
        q: [flags[9], flags[10], flags[11]],
    }
}
