//! The streaming first pass ([`FusedRecorder`]) and the solve that runs the fit, the smoother and
//! the final pass.

use super::{
    Cell, CellMoments, CumulativeSteps, Fitted, FusedFit, FusedOptions, FusedWorkspace,
    NoiseLevels, OmegaError, Problem, RateInput, Sym3, V12, Vec3, build_cells, check_len,
    for_each_correction, rates, sign, skew_square_approx, unpack, with_omega0,
};

/// The fused estimator in two passes over a record, for callers that produce `sym P` and α
/// sample by sample (the pipeline, straight from the readings) and need not store `sym P`.
///
/// **First pass** ([`FusedRecorder::push`], samples in order): integrates α (fourth order on
/// uniform sampling, one sample behind), keeps the fitted subsample (with `I = ∫α` there) and,
/// per smoother cell, the sums `Σ s`, `Σ s′u`, `Σ s′τ′` of `sym P` and the moments of `(u, τ′)`
/// to third order (`s′ = s − tr(s) I`, `u`, `τ′` the integral and time relative to the cell's
/// first sample) — memory O(cells + fitted samples), independent of the record length.
/// **Second pass** ([`FusedRecorder::solve`], given α again): the fit, the smoother's cell sums
/// of the fitted ω from the first pass's moments of (`I`, t), the filters, then one pass writing ω
/// and the bias-corrected α (`I` re-integrated with the first pass's arithmetic, so it is never
/// stored).
///
/// The estimate equals [`fused`](super::fused)'s (which runs this) bit for bit.
#[derive(Debug)]
pub struct FusedRecorder<'a> {
    t: &'a [f64],
    ws: &'a mut FusedWorkspace,
    opts: FusedOptions,
    /// The integration rule (fourth order on uniform sampling), one sample behind the pushes.
    steps: CumulativeSteps,
    cell: usize,
    stride: usize,
    k: usize,
    /// Next sample to enter the fit (and the next whose integral does), next cell start: counters
    /// instead of divisions in the per-sample path.
    next_fit: usize,
    next_fit_i: usize,
    next_cell: usize,
    alpha: [Vec3; 4],
    sym: [Sym3; 4],
    amax2: f64,
    bad_sym: Option<usize>,
    bad_alpha: Option<usize>,
    /// Angular-rate rows for the smoother, when the array has rate channels.
    rates: Option<RateInput<'a>>,
}

impl<'a> FusedRecorder<'a> {
    /// Starts the first pass over a record with sample times `t`.
    ///
    /// # Errors
    /// [`OmegaError::TooFewSamples`] below [`super::MIN_FUSED_SAMPLES`]; [`OmegaError::Times`] and
    /// [`OmegaError::NonFinite`] for bad times.
    pub fn new(
        t: &'a [f64],
        opts: &FusedOptions,
        ws: &'a mut FusedWorkspace,
    ) -> Result<Self, OmegaError> {
        let n = t.len();
        let steps = CumulativeSteps::new(super::begin(t, ws)?);
        Ok(Self {
            t,
            ws,
            opts: *opts,
            steps,
            cell: n.div_ceil(opts.max_smooth_cells.max(1)).max(1),
            stride: n.div_ceil(opts.max_fit_samples.max(8)),
            k: 0,
            next_fit: 0,
            next_fit_i: 0,
            next_cell: 0,
            alpha: [Vec3::zeros(); 4],
            sym: [Sym3::default(); 4],
            amax2: 0.0,
            bad_sym: None,
            bad_alpha: None,
            rates: None,
        })
    }

    /// Adds angular-rate rows (gyroscope channels) to the estimate: the smoother then also
    /// fits one constant bias per rate channel and uses every valid rate reading
    /// ([`RateInput`]; see the `rates` module of the source). Without the smoother
    /// ([`FusedOptions::smooth`] off) they are not used.
    ///
    /// # Errors
    /// [`OmegaError::LengthMismatch`] when `rates` does not hold a row per sample.
    pub fn with_rates(mut self, rates: RateInput<'a>) -> Result<Self, OmegaError> {
        rates.check(self.t.len())?;
        self.rates = Some(rates).filter(|r| r.channels() > 0);
        Ok(self)
    }

    /// Takes the next sample's `sym P` and α (samples beyond the record's length are ignored).
    #[inline]
    pub fn push(&mut self, sym_p: &Sym3, alpha: &Vec3) {
        let k = self.k;
        let n = self.t.len();
        if k >= n {
            return;
        }
        self.k += 1;
        if !sym_p.is_finite() {
            self.bad_sym.get_or_insert(k);
        }
        if !(alpha.x + alpha.y + alpha.z).is_finite() && !alpha.iter().all(|c| c.is_finite()) {
            self.bad_alpha.get_or_insert(k);
        }
        self.alpha[k % 4] = *alpha;
        self.sym[k % 4] = *sym_p;
        // k − 1 was fitted (and is not the first sample): the second difference centred on it.
        if k >= 2 && k - 1 + self.stride == self.next_fit {
            let d = self.alpha[k % 4] - self.alpha[(k - 1) % 4] * 2.0 + self.alpha[(k - 2) % 4];
            self.ws.d2.push(d.norm_squared());
        }
        if k == self.next_fit {
            self.next_fit += self.stride;
            self.ws.fit_idx.push(k);
            self.ws.fit_t.push(self.t[k] - self.t[0]);
            self.ws.fit_s.push(*sym_p);
            self.amax2 = self.amax2.max(alpha.norm_squared());
        }
        // The fourth-order rule completes I_{k−1} with α_k (I₁ and I₂ together at k = 3).
        match (self.steps.is_fourth_order(), k) {
            (false, _) | (true, 0) => self.finalize(k),
            (true, 1 | 2) => {}
            (true, 3) => {
                self.finalize(1);
                self.finalize(2);
            }
            (true, _) => self.finalize(k - 1),
        }
    }

    /// `I_j` is complete: integrate it, store it where the fit needs it and add sample j to its
    /// cell's sums.
    #[inline]
    pub(super) fn finalize(&mut self, j: usize) {
        let (ring, t) = (self.alpha, self.t);
        let i = self
            .steps
            .step(j, t.len(), |m| ring[m % 4], |m| t[m] - t[m - 1]);
        if j == self.next_fit_i {
            self.next_fit_i += self.stride;
            self.ws.fit_i.push(i);
        }
        if j == self.next_cell {
            self.next_cell += self.cell;
            self.ws.moments.push(CellMoments {
                i_ref: i,
                t_ref: self.t[j],
                ..CellMoments::default()
            });
        }
        let s = self.sym[j % 4];
        let cells = self.ws.moments.len();
        if let Some(m) = self.ws.moments.last_mut() {
            if let Some(rates) = &self.rates {
                let r = rates.channels();
                let c = cells - 1;
                if self.ws.rate_moments.len() < (c + 1) * r {
                    self.ws
                        .rate_moments
                        .resize((c + 1) * r, rates::RateMoments::default());
                }
                rates::add_rate_sample(
                    &mut self.ws.rate_moments[c * r..(c + 1) * r],
                    rates,
                    j,
                    m,
                    &i,
                    self.t[j],
                );
            }
            m.add(&s, &i, self.t[j]);
        }
    }

    /// Ends the first pass and runs the second on `alpha` (the same α, in order, that was pushed):
    /// fit, smoother, then one pass that writes ω into `omega` (cleared first) and the
    /// bias-corrected α into `alpha`, calling `sink(k, ω, α)` for every sample. The quality is
    /// computed into `quality` when [`FusedOptions::quality`] is on and `sym_p` is given
    /// (otherwise `quality` is left empty). `specific_force` (at any body point, one per sample)
    /// lets gravity fix the sign of ω when α does not ([`FusedSeries::specific_force`](super::FusedSeries::specific_force)).
    ///
    /// # Errors
    /// [`OmegaError::LengthMismatch`] when fewer samples were pushed than the record has or the
    /// slices' lengths differ from it; [`OmegaError::NonFinite`] naming the first non-finite
    /// `sym P` or α.
    pub fn solve(
        mut self,
        alpha: &mut [Vec3],
        omega: &mut Vec<Vec3>,
        sym_p: Option<&[Sym3]>,
        quality: &mut Vec<f64>,
        specific_force: Option<&[Vec3]>,
        mut sink: impl FnMut(usize, &Vec3, &Vec3),
    ) -> Result<FusedFit, OmegaError> {
        let t = self.t;
        let n = t.len();
        check_len("pushed samples", n, self.k)?;
        check_len("alpha", n, alpha.len())?;
        if let Some(s) = sym_p {
            check_len("sym P", n, s.len())?;
        }
        if let Some(index) = self.bad_sym {
            return Err(OmegaError::NonFinite {
                index,
                what: "sym P",
            });
        }
        if let Some(index) = self.bad_alpha {
            return Err(OmegaError::NonFinite {
                index,
                what: "alpha",
            });
        }
        if self.steps.is_fourth_order() {
            self.finalize(n - 1);
        }
        let opts = self.opts;
        let mut steps = self.steps.restart();
        let ws = self.ws;
        if self.steps.current().iter().any(|c| !c.is_finite()) {
            return Err(OmegaError::NonFinite {
                index: n - 1,
                what: "∫α (overflow)",
            });
        }
        let t0 = t[0];
        let (fine, coarse, coarse_step) =
            Problem::fine_and_coarse(&ws.fit_t, &ws.fit_s, &ws.fit_i, &opts, [true; 6]);
        // Seeds: Algorithm I at the sample of largest |ω| (tr hat(ω)² = −2|ω|²), both signs.
        let best = (0..ws.fit_s.len())
            .max_by(|&a, &b| (-ws.fit_s[a].trace()).total_cmp(&-ws.fit_s[b].trace()))
            .unwrap_or(0);
        let best_i = ws.fit_idx[best];
        let i_star = ws.fit_i[best];
        let root = skew_square_approx(&ws.fit_s[best].to_mat());
        let seed = |sign: f64| with_omega0(&V12::zeros(), &(root.omega * sign - i_star));
        let plus = coarse.solve(seed(1.0));
        let minus = coarse.solve(seed(-1.0));
        let (steps0, segments) = (&self.steps, &mut ws.segments);
        let solved = sign::Solved::new(
            &fine,
            if minus.1 < plus.1 { minus } else { plus },
            coarse_step,
            (i_star, t[best_i] - t0),
            t0,
            opts.omega0_hint.as_ref(),
            |x, mirror| {
                let f = specific_force.filter(|f| f.len() == n)?;
                let (w0, b, _) = unpack(x);
                let mut st = steps0.restart();
                let alpha_ro: &[Vec3] = alpha;
                sign::segments(
                    t,
                    f,
                    |k| st.step(k, n, |j| alpha_ro[j], |j| t[j] - t[j - 1]) - b * (t[k] - t0),
                    segments,
                );
                Some(sign::gravity_margin(segments, &w0, &unpack(mirror).0))
            },
        );
        let (fitted, rms_residual) = (&solved.fitted, solved.rms_residual);
        let mut noise = None;
        if opts.smooth {
            let amax = self.amax2.sqrt();
            let mut nz = NoiseLevels::estimate(&ws.fit_s, &mut ws.d2, amax, &mut ws.scratch);
            // The fit's own residual bounds how well the model explains sym P (quadrature,
            // rounding): never trust a single component more than that.
            nz.sym_var = nz.sym_var.max(rms_residual * rms_residual / 6.0);
            build_cells(n, fitted, self.cell, ws);
            if let Some(rates) = &self.rates {
                let group = rates::merge_group(&ws.cells);
                rates::merge_cells(&mut ws.cells);
                rates::rate_cells(
                    rates,
                    &ws.moments,
                    &ws.rate_moments,
                    fitted,
                    group,
                    &mut ws.rate_sums,
                );
            }
            super::run_filters(t, &nz, ws, self.rates.as_ref());
            noise = Some(nz);
        } else {
            super::without_smoother(ws);
        }
        // One pass writes ω = ω_fit + δ, the bias-corrected α and the quality.
        quality.clear();
        final_pass(
            (t, &mut steps, fitted),
            (&ws.cells, &ws.corr),
            (alpha, omega),
            sym_p.filter(|_| opts.quality).map(|s| (s, quality)),
            &mut sink,
        );
        Ok(solved.report(
            fitted.s0.to_mat(),
            noise.map_or(0.0, |n| n.sym_var.sqrt()),
            noise.map_or(0.0, |n| n.alpha_var.sqrt()),
        ))
    }
}

/// The final pass: ω = ω_fit + δ (the smoother's corrections per cell) into `omega`, the
/// bias-corrected α over `alpha` (its integral re-integrated from the raw α with the first
/// pass's arithmetic, read ahead into a ring before α is overwritten), the quality into the
/// second of `quality` (from the stored sym P, the first) when asked, `sink` per sample.
fn final_pass(
    (t, steps, fitted): (&[f64], &mut CumulativeSteps, &Fitted),
    (cells, corr): (&[Cell], &[Vec3]),
    (alpha, omega): (&mut [Vec3], &mut Vec<Vec3>),
    mut quality: Option<(&[Sym3], &mut Vec<f64>)>,
    sink: &mut impl FnMut(usize, &Vec3, &Vec3),
) {
    let n = t.len();
    let b = fitted.b;
    if let Some((_, q)) = quality.as_mut() {
        q.reserve(n);
    }
    omega.clear();
    omega.reserve(n);
    let mut ring = [Vec3::zeros(); 8];
    let mut loaded = 0;
    for_each_correction(cells, corr, n, |k, c| {
        while loaded <= (k + 2).min(n - 1) {
            ring[loaded % 8] = alpha[loaded];
            loaded += 1;
        }
        let i = steps.step(k, n, |j| ring[j % 8], |j| t[j] - t[j - 1]);
        let w = fitted.omega(&i, t[k]) + c;
        omega.push(w);
        let a = ring[k % 8] - b;
        alpha[k] = a;
        if let Some((s, q)) = quality.as_mut() {
            q.push(fitted.quality(&w, &s[k]));
        }
        sink(k, &w, &a);
    });
}
