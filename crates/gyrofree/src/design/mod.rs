//! `gyrofree design`: where on a device's surface to put the sensors for the least error
//! (THEORY §8c turned around).
//!
//! The criterion is the information limit of ω of the fused model over the given motions — the
//! RMS over every sample of the per-sample bound (`bound.rs`), α's as the tie-breaker. The search
//! is by exchange: from a seeded start, each sensor in turn is moved to the candidate site (drawn
//! uniformly by area on the surface, seeded) that lowers the bound most, the candidates first
//! ranked by the static surrogate (`tr F⁻¹` of the design matrix of P and q) and only the best
//! [`FULL_PER_MOVE`] of them bounded in full; sweeps repeat until none improves. Several starts
//! ([`STARTS`]) and the best kept.
//!
//! - `Triads(n)`: n triaxial accelerometers; a triad sees the whole specific force wherever its
//!   axes point, so only positions are searched (the axes are the surface's frame, or
//!   `start`'s).
//! - `Single(n ≥ 9)`: single-axis accelerometers. Nine determine α only in the 3-2-2-2
//!   structure: a triad site and three arm sites of two sensors each. The reconstruction
//!   completes the unseen diagonal of sym P from ω, so the arms lie along the body axes: each
//!   where the line through the triad site along an axis meets the surface again (the farthest
//!   such point), its two sensors along the other two axes. The search moves the triad site;
//!   sensors beyond nine are placed by exchange among the sites' normal, tangent and body-axis
//!   directions.

pub(crate) mod bound;
pub mod surface;

pub use bound::{Axis, RateSensor};
pub use surface::{Site, Surface};

use crate::Error;
use bound::{Static, Sums, Work};
use gyrofree_array::{ArrayGeometry, Channel, RateChannel};
use gyrofree_so3::Vec3;
use surface::Rng;

/// Candidate sites drawn on the surface.
pub const CANDIDATES: usize = 400;
/// Candidates ranked best by the surrogate that are bounded in full at each move.
pub const FULL_PER_MOVE: usize = 6;
/// Seeded starts of the exchange.
pub const STARTS: usize = 4;
/// At most this many sweeps over the sensors per start.
pub const MAX_SWEEPS: usize = 12;
/// A move is taken when it lowers the bound by more than this share.
pub const IMPROVEMENT: f64 = 1e-6;

/// What to place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Triaxial accelerometers.
    Triads(usize),
    /// Single-axis accelerometers.
    Single(usize),
}

/// A motion the design is judged on: the true ω at every sample, `dt` apart.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignMotion {
    /// ω (rad/s, body frame) per sample.
    pub omega: Vec<Vec3>,
    /// Sampling interval, s.
    pub dt: f64,
}

impl DesignMotion {
    /// The true ω of a simulated trajectory, at its sample rate.
    #[cfg(feature = "sim")]
    #[must_use]
    pub fn from_trajectory(trajectory: &gyrofree_sim::Trajectory) -> Self {
        Self {
            omega: trajectory.samples.iter().map(|s| s.omega).collect(),
            dt: 1.0 / trajectory.sample_rate,
        }
    }

    /// The motion as it is and turned twice by the cycle of the body axes x → y → z → x: the
    /// same motion about each axis in turn (the default motions of `gyrofree design`: the
    /// built-in impact in three directions).
    #[must_use]
    pub fn about_each_axis(&self) -> [Self; 3] {
        let cycle = gyrofree_so3::Mat3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let turned = |r: gyrofree_so3::Mat3| Self {
            omega: self.omega.iter().map(|w| r * w).collect(),
            dt: self.dt,
        };
        [self.clone(), turned(cycle), turned(cycle * cycle)]
    }
}

/// A design problem.
#[derive(Debug, Clone)]
pub struct Request<'a> {
    /// Where sensors can sit (body frame, m).
    pub surface: &'a Surface,
    /// What to place.
    pub kind: Kind,
    /// A gyroscope triad beside the accelerometers.
    pub rate_sensor: Option<RateSensor>,
    /// The motions.
    pub motions: &'a [DesignMotion],
    /// Accelerometer noise per channel, m/s².
    pub noise: f64,
    /// A design to start from and compare with.
    pub start: Option<&'a ArrayGeometry>,
    /// Least distance between sensors, m (single-axis sensors at one site excepted).
    pub min_spacing: f64,
    /// The array file's reference point (m).
    pub reference_point: Vec3,
    /// Seed of the candidates and the starts.
    pub seed: u64,
}

/// A design and its figures.
#[derive(Debug, Clone)]
pub struct Design {
    /// The array (m, m/s²; a gyroscope triad `g` at the reference point with `rate_sensor`).
    pub array: ArrayGeometry,
    /// RMS over the motions' samples of the per-sample bound of ω (rad/s).
    pub bound_omega: f64,
    /// The same of α (rad/s²).
    pub bound_alpha: f64,
    /// The bounds of `start`, when given (`None` also when it does not determine the motion).
    pub start_bound: Option<(f64, f64)>,
    /// Condition number of the design matrix of (P, q) over its non-zero singular values.
    pub condition: f64,
    /// The smallest distance between sensors at different sites, mm.
    pub min_spacing_mm: f64,
}

/// The information limit of any array's accelerometer channels on the motions — the criterion
/// [`design`] minimises: `(bound ω, bound α)`, the RMS over the motions' samples of the
/// per-sample bounds (rad/s, rad/s²); `None` when the channels do not determine α (without a
/// rate sensor) or the motion.
#[must_use]
pub fn information_limit(
    axes: &[Axis],
    motions: &[DesignMotion],
    noise: f64,
    rate_sensor: Option<RateSensor>,
) -> Option<(f64, f64)> {
    Judge::new(motions, noise, rate_sensor).bound(axes)
}

/// The figures `gyrofree design --json` prints (FORMATS.md "Array design").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Figures {
    /// [`Design::bound_omega`].
    pub bound_omega: f64,
    /// [`Design::bound_alpha`].
    pub bound_alpha: f64,
    /// `start`'s bound of ω (`None`: no start, or one that does not determine the motion).
    pub start_bound_omega: Option<f64>,
    /// `start`'s bound of α.
    pub start_bound_alpha: Option<f64>,
    /// [`Design::condition`] (`None` when infinite).
    pub condition: Option<f64>,
    /// [`Design::min_spacing_mm`].
    pub min_spacing_mm: f64,
}

impl Design {
    /// Its figures, as printed.
    #[must_use]
    pub fn figures(&self) -> Figures {
        Figures {
            bound_omega: self.bound_omega,
            bound_alpha: self.bound_alpha,
            start_bound_omega: self.start_bound.map(|b| b.0),
            start_bound_alpha: self.start_bound.map(|b| b.1),
            condition: self.condition.is_finite().then_some(self.condition),
            min_spacing_mm: self.min_spacing_mm,
        }
    }
}

/// One sensor of a candidate design: a site and its sensing directions.
#[derive(Debug, Clone, PartialEq)]
struct Placed {
    site: Site,
    directions: Vec<Vec3>,
}

fn axes_of(design: &[Placed]) -> Vec<Axis> {
    design
        .iter()
        .flat_map(|p| {
            p.directions.iter().map(|d| Axis {
                position: p.site.position,
                direction: *d,
            })
        })
        .collect()
}

/// The judge of designs: the bound over the motions.
struct Judge<'a> {
    motions: &'a [DesignMotion],
    noise: f64,
    rate_sensor: Option<RateSensor>,
    work: Work,
}

impl<'a> Judge<'a> {
    fn new(motions: &'a [DesignMotion], noise: f64, rate_sensor: Option<RateSensor>) -> Self {
        Self {
            motions,
            noise,
            rate_sensor,
            work: Work::default(),
        }
    }

    /// `(bound ω, bound α)` of the channels, `None` when they do not determine the motion.
    fn bound(&mut self, axes: &[Axis]) -> Option<(f64, f64)> {
        let st = Static::new(axes, self.noise);
        if self.rate_sensor.is_none() && !st.determines_alpha() {
            return None;
        }
        let mut sums = Sums::default();
        for m in self.motions {
            bound::add_motion(
                &st,
                self.rate_sensor.as_ref(),
                &m.omega,
                m.dt,
                &mut self.work,
                &mut sums,
            )?;
        }
        let n = sums.samples.max(1) as f64;
        Some(((sums.omega / n).sqrt(), (sums.alpha / n).sqrt()))
    }

    fn surrogate(&self, axes: &[Axis]) -> f64 {
        let st = Static::new(axes, self.noise);
        if self.rate_sensor.is_none() && !st.determines_alpha() {
            return f64::INFINITY;
        }
        st.surrogate()
    }
}

fn spaced(design: &[Placed], i: usize, site: &Site, min: f64) -> bool {
    design.iter().enumerate().all(|(j, p)| {
        j == i || {
            let d = (p.site.position - site.position).norm();
            d == 0.0 && design[i].directions.len() == 1 && p.directions.len() == 1 || d >= min
        }
    })
}

/// The 3-2-2-2 sensors for a triad site `c` and arm sites `arms` (offsets `d_i`): the triad
/// along the body axes, each arm's two sensors perpendicular to `m_i = d_j × d_k` — with arms
/// along the body axes (as [`core`] gives them), the other two axes; `None` for coplanar arms.
fn structured(c: &Site, arms: [&Site; 3]) -> Option<Vec<Placed>> {
    let d: Vec<Vec3> = arms.iter().map(|a| a.position - c.position).collect();
    let vol = d[0].dot(&d[1].cross(&d[2]));
    let scale = d.iter().map(|x| x.norm()).product::<f64>();
    if scale == 0.0 || vol.abs() < 1e-3 * scale {
        return None;
    }
    let mut out = vec![];
    for dir in [Vec3::x(), Vec3::y(), Vec3::z()] {
        out.push(Placed {
            site: *c,
            directions: vec![dir],
        });
    }
    for i in 0..3 {
        let m = d[(i + 1) % 3].cross(&d[(i + 2) % 3]).normalize();
        let helper = if m.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let n1 = (helper - m * m.dot(&helper)).normalize();
        let n2 = m.cross(&n1);
        for n in [n1, n2] {
            out.push(Placed {
                site: *arms[i],
                directions: vec![n],
            });
        }
    }
    Some(out)
}

/// The 3-2-2-2 core of single-axis sensors with its triad at `c`: each arm where the line
/// through `c` along a body axis meets the surface again (farthest, at least the spacing away),
/// so the array's unseen part of sym P is its diagonal — the components the reconstruction
/// completes from ω; `None` where a body axis's line does not meet the surface again.
fn core(req: &Request<'_>, c: &Site) -> Option<Vec<Placed>> {
    let arms = [0, 1, 2].map(|i| req.surface.along(&c.position, i, req.min_spacing));
    let [Some(a0), Some(a1), Some(a2)] = arms else {
        return None;
    };
    structured(c, [&a0, &a1, &a2])
}

/// Places the sensors; see the module's docs.
///
/// # Errors
/// [`Error::Design`] when the count cannot determine α (fewer than four triads, fewer than nine
/// single-axis sensors without a rate sensor), when no placement meets the spacing, or when the
/// motions are empty.
pub fn design(req: &Request<'_>) -> Result<Design, Error> {
    if req.motions.iter().all(|m| m.omega.len() < 2) {
        return Err(Error::Design(
            "no motion of two samples or more to judge designs on".into(),
        ));
    }
    if !(req.noise.is_finite() && req.noise > 0.0) {
        return Err(Error::Design(format!(
            "the noise {} is not a positive number",
            req.noise
        )));
    }
    let need = match (req.kind, req.rate_sensor.is_some()) {
        (Kind::Triads(n), false) if n < 4 => Some(format!(
            "{n} triads cannot determine α: a rigid body's field needs four non-coplanar triads \
             (or add --rate-sensor)"
        )),
        (Kind::Single(n), false) if n < 9 => Some(format!(
            "{n} single-axis accelerometers cannot determine α: it takes nine (the 3-2-2-2 \
             layout) or more (or add --rate-sensor)"
        )),
        (Kind::Triads(0) | Kind::Single(0), true) => {
            Some("at least one accelerometer is needed".into())
        }
        _ => None,
    };
    if let Some(why) = need {
        return Err(Error::Design(why));
    }
    let mut rng = Rng::new(req.seed);
    let cands = req.surface.candidates(CANDIDATES, &mut rng);
    let mut judge = Judge::new(req.motions, req.noise, req.rate_sensor);
    let start_axes = req.start.map(|a| {
        a.channels()
            .iter()
            .map(|c| Axis {
                position: c.position,
                direction: c.direction,
            })
            .collect::<Vec<_>>()
    });
    let start_bound = start_axes.as_ref().and_then(|a| judge.bound(a));
    let mut best: Option<(Vec<Placed>, (f64, f64))> = None;
    for s in 0..STARTS {
        let Some(init) = initial(req, &cands, &mut rng, &mut judge, s) else {
            continue;
        };
        let found = exchange(req, &cands, init, &mut judge);
        if best.as_ref().is_none_or(|b| better(found.1, b.1)) {
            best = Some(found);
        }
    }
    let Some((placed, (bw, ba))) = best else {
        if let Kind::Single(_) = req.kind {
            return Err(Error::Design(format!(
                "no site of the surface from which the lines along the three body axes meet it \
                 again at least {:.3} mm away: the 3-2-2-2 layout's arms lie along the body axes \
                 (its triad at one site, each arm where an axis's line leaves the surface)",
                req.min_spacing * 1e3
            )));
        }
        return Err(Error::Design(format!(
            "no placement of the sensors on the surface meets the spacing of {:.3} mm and \
             determines the motion",
            req.min_spacing * 1e3
        )));
    };
    let array = to_array(req, &placed)?;
    let condition = condition(&axes_of(&placed));
    let mut min_d = f64::INFINITY;
    for (i, a) in placed.iter().enumerate() {
        for b in &placed[i + 1..] {
            let d = (a.site.position - b.site.position).norm();
            if d > 0.0 {
                min_d = min_d.min(d);
            }
        }
    }
    Ok(Design {
        array,
        bound_omega: bw,
        bound_alpha: ba,
        start_bound,
        condition,
        min_spacing_mm: if min_d.is_finite() { min_d * 1e3 } else { 0.0 },
    })
}

fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 < b.0 * (1.0 - IMPROVEMENT) || (a.0 <= b.0 && a.1 < b.1)
}

/// A seeded feasible start: `start`'s sensors moved onto the surface for the first start when
/// it matches, else random sites (the 3-2-2-2 structure for single-axis sensors).
fn initial(
    req: &Request<'_>,
    cands: &[Site],
    rng: &mut Rng,
    judge: &mut Judge<'_>,
    s: usize,
) -> Option<Vec<Placed>> {
    if s == 0
        && let (Some(a), Kind::Triads(n)) = (req.start, req.kind)
    {
        let mut sensors: Vec<(Vec3, Vec<Vec3>)> = Vec::new();
        for c in a.channels() {
            match sensors.iter_mut().find(|(p, _)| *p == c.position) {
                Some((_, d)) => d.push(c.direction),
                None => sensors.push((c.position, vec![c.direction])),
            }
        }
        if sensors.len() == n && sensors.iter().all(|(_, d)| d.len() == 3) {
            let placed: Vec<Placed> = sensors
                .iter()
                .map(|(p, d)| Placed {
                    site: req.surface.nearest(p),
                    directions: d.clone(),
                })
                .collect();
            if judge.bound(&axes_of(&placed)).is_some() {
                return Some(placed);
            }
        }
    }
    for _ in 0..500 {
        let mut placed: Vec<Placed> = Vec::new();
        let ok = match req.kind {
            Kind::Triads(n) => (0..n).all(|_| {
                for _ in 0..200 {
                    let site = cands[rng.below(cands.len())];
                    if placed
                        .iter()
                        .all(|p| (p.site.position - site.position).norm() >= req.min_spacing)
                    {
                        placed.push(Placed {
                            site,
                            directions: vec![site.tangents[0], site.tangents[1], site.normal],
                        });
                        return true;
                    }
                }
                false
            }),
            Kind::Single(n) => {
                let c = cands[rng.below(cands.len())];
                match core(req, &c) {
                    Some(core) => {
                        placed = core;
                        for _ in 9..n {
                            let site = cands[rng.below(cands.len())];
                            placed.push(Placed {
                                site,
                                directions: vec![site.normal],
                            });
                        }
                        true
                    }
                    None => false,
                }
            }
        };
        if ok
            && (0..placed.len()).all(|i| spaced(&placed, i, &placed[i].site, req.min_spacing))
            && judge.bound(&axes_of(&placed)).is_some()
        {
            return Some(placed);
        }
    }
    None
}

/// The exchange from `design`: see the module's docs.
fn exchange(
    req: &Request<'_>,
    cands: &[Site],
    mut design: Vec<Placed>,
    judge: &mut Judge<'_>,
) -> (Vec<Placed>, (f64, f64)) {
    let mut value = judge
        .bound(&axes_of(&design))
        .unwrap_or((f64::INFINITY, f64::INFINITY));
    // The units that move: a triad, a 3-2-2-2 site (its sensors' directions re-derived), or a
    // single sensor beyond nine.
    let units = match req.kind {
        Kind::Triads(n) => n,
        Kind::Single(n) => 1 + (n - 9),
    };
    for _ in 0..MAX_SWEEPS {
        let mut moved = false;
        for u in 0..units {
            // Every candidate move of unit u, ranked by the surrogate.
            let mut options: Vec<(f64, Vec<Placed>)> = Vec::new();
            for site in cands {
                for trial in moves(req, &design, u, site) {
                    let s = judge.surrogate(&axes_of(&trial));
                    if s.is_finite() {
                        options.push((s, trial));
                    }
                }
            }
            options.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (_, trial) in options.into_iter().take(FULL_PER_MOVE) {
                if let Some(v) = judge.bound(&axes_of(&trial))
                    && better(v, value)
                {
                    value = v;
                    design = trial;
                    moved = true;
                }
            }
        }
        if !moved {
            break;
        }
    }
    (design, value)
}

/// The designs that move unit `u` of `design` to `site` and meet the spacing.
fn moves(req: &Request<'_>, design: &[Placed], u: usize, site: &Site) -> Vec<Vec<Placed>> {
    let mut out = Vec::new();
    match req.kind {
        Kind::Triads(_) => {
            let mut d = design.to_vec();
            d[u].site = *site;
            if spaced(&d, u, site, req.min_spacing) {
                out.push(d);
            }
        }
        Kind::Single(_) if u == 0 => {
            // The core moves with its triad site (the arms re-derived from it).
            if let Some(c) = core(req, site) {
                let mut d = c;
                d.extend_from_slice(&design[9..]);
                if (0..d.len()).all(|i| spaced(&d, i, &d[i].site, req.min_spacing)) {
                    out.push(d);
                }
            }
        }
        Kind::Single(_) => {
            let i = 9 + (u - 1);
            for dir in [
                site.normal,
                site.tangents[0],
                site.tangents[1],
                Vec3::x(),
                Vec3::y(),
                Vec3::z(),
            ] {
                let mut d = design.to_vec();
                d[i] = Placed {
                    site: *site,
                    directions: vec![dir],
                };
                if spaced(&d, i, site, req.min_spacing) {
                    out.push(d);
                }
            }
        }
    }
    out
}

/// The condition number of the design matrix of (P row-major, q) over its non-zero singular
/// values.
fn condition(axes: &[Axis]) -> f64 {
    let a = nalgebra::DMatrix::from_fn(axes.len(), 12, |r, c| {
        let (n, x) = (&axes[r].direction, &axes[r].position);
        if c < 9 { n[c / 3] * x[c % 3] } else { n[c - 9] }
    });
    let sv = a.singular_values();
    let top = sv.iter().copied().fold(0.0, f64::max);
    let low = sv
        .iter()
        .copied()
        .filter(|&s| s > 1e-12 * top)
        .fold(f64::INFINITY, f64::min);
    if low.is_finite() && low > 0.0 {
        top / low
    } else {
        f64::INFINITY
    }
}

fn to_array(req: &Request<'_>, placed: &[Placed]) -> Result<ArrayGeometry, Error> {
    let mut channels = Vec::new();
    let axis_names = ["x", "y", "z"];
    for (i, p) in placed.iter().enumerate() {
        let sensor = match req.kind {
            Kind::Triads(_) => format!("s{i}"),
            Kind::Single(_) => format!("a{i}"),
        };
        for (a, d) in p.directions.iter().enumerate() {
            let column = match req.kind {
                Kind::Triads(_) => format!("{sensor}_{}", axis_names[a]),
                Kind::Single(_) => sensor.clone(),
            };
            channels.push(Channel {
                sensor: sensor.clone(),
                column,
                position: p.site.position,
                direction: *d,
                gain: 1.0,
                offset: 0.0,
                range: None,
            });
        }
    }
    let name = match req.kind {
        Kind::Triads(n) => format!("designed-{n}-triads"),
        Kind::Single(n) => format!("designed-{n}-single"),
    };
    let geo = ArrayGeometry::from_channels(&name, channels, req.reference_point)
        .map_err(|e| Error::Design(format!("the designed array is not valid: {e}")))?;
    match req.rate_sensor {
        None => Ok(geo),
        Some(g) => {
            let rates = [Vec3::x(), Vec3::y(), Vec3::z()]
                .iter()
                .zip(axis_names)
                .map(|(d, a)| RateChannel {
                    sensor: "g".into(),
                    column: format!("g_{a}"),
                    direction: *d,
                    gain: 1.0,
                    offset: 0.0,
                    range: None,
                    bias_sd: g.bias_sd,
                })
                .collect();
            geo.with_rate_channels(rates, 1.0)
                .map_err(|e| Error::Design(format!("the designed array is not valid: {e}")))
        }
    }
}
