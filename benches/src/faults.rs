//! A benchmark of planted faults (issue "Say when the data are wrong, and which sensor"): correct
//! and deliberately broken records of motions and arrays of this module's own, each broken by one
//! fault, in the conditions a lab's records come in (as read, quantised, filtered before us with
//! or without saying so).
//!
//! The motions come from the simulator (it shares no code with the noise model, the estimator or
//! the checks); the faults are planted in the array file (a sensor's axes turned, its position
//! off, two axes swapped) or in the readings (a channel's gain or polarity, a sensor's channels
//! late, every channel clipped), so the truth of each record is known exactly.

use gyrofree::array::{ArrayGeometry, Channel};
use gyrofree::metrics::filter::{Cfc, Padding, filter};
use gyrofree::record::{Kinematics, Readings};
use gyrofree::sim::{
    BodySpec, Frame, InitialSpec, Load, LoadKind, Scenario, Scheme, SensorErrors, Shape,
};
use gyrofree::so3::{Mat3, Rotation, Vec3};
use gyrofree::{filter_readings, simulate_readings, truth_kinematics};
use gyrofree_truth::SplitMix64;

/// The kinds of motion of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// A 60 ms impact at 20 kHz (≈ 90 g, ≈ 8000 rad/s²), at rest before it.
    Impact,
    /// A 60 ms tumble at 20 kHz spinning at ≈ 110 rad/s from the start.
    Tumble,
    /// One second at 10 kHz, |ω| ≤ 5 rad/s, gravity turning through the sensors.
    Slow,
    /// Fifty seconds at 1 kHz, |ω| ≤ 5 rad/s (correct records only: the false-alarm rate of
    /// a long record).
    LongSlow,
}

impl Motion {
    /// Its sample rate (Hz).
    #[must_use]
    pub fn sample_rate(self) -> f64 {
        match self {
            Self::Impact | Self::Tumble => 20_000.0,
            Self::Slow => 10_000.0,
            Self::LongSlow => 1_000.0,
        }
    }
}

/// How the record reached gyrofree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// As the sensors read it (noise, bias).
    Raw,
    /// Rounded to 0.05 m/s² (a 16-bit converter).
    Rounded,
    /// Filtered at CFC 1000, nothing declared.
    Cfc1000,
    /// Filtered at CFC 600, nothing declared.
    Cfc600,
    /// Filtered at CFC 180, nothing declared.
    Cfc180,
    /// Filtered at CFC 180 and declared (`--input-cfc 180`).
    Cfc180Declared,
}

impl Condition {
    /// Every condition.
    pub const ALL: [Self; 6] = [
        Self::Raw,
        Self::Rounded,
        Self::Cfc1000,
        Self::Cfc600,
        Self::Cfc180,
        Self::Cfc180Declared,
    ];

    /// Whether a record sampled at `rate` (Hz) can carry this condition's filter: the J211 design
    /// holds for a class below 0.24 × the rate (at 1 kHz, CFC 180 but not 600 or 1000, whose
    /// bilinear pre-warp wraps past Nyquist into some other low-pass filter no lab applies).
    #[must_use]
    pub fn carried_at(self, rate: f64) -> bool {
        self.cfc().is_none_or(|c| c.number() < 0.24 * rate)
    }

    fn cfc(self) -> Option<Cfc> {
        match self {
            Self::Cfc1000 => Some(Cfc::Cfc1000),
            Self::Cfc600 => Some(Cfc::Cfc600),
            Self::Cfc180 | Self::Cfc180Declared => Some(Cfc::Cfc180),
            _ => None,
        }
    }
}

/// One planted fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// A sensor's axes in the array file turned by this many degrees (about an axis drawn from
    /// the seed).
    Turn(f64),
    /// A sensor's position in the array file off by this many millimetres.
    Position(f64),
    /// One channel reads this fraction too much (0.05: 5 %).
    Gain(f64),
    /// One channel reads reversed.
    Polarity,
    /// Two axes of a sensor swapped in the array file.
    Swap,
    /// A sensor's channels this many samples late.
    Delay(usize),
    /// Every channel clipped at this fraction of the record's largest |reading|.
    Clip(f64),
    /// The same, with the rail declared as the sensors' `range` in the array file.
    ClipDeclared(f64),
}

impl Fault {
    /// The faults of the benchmark.
    pub const ALL: [Self; 11] = [
        Self::Turn(2.0),
        Self::Turn(5.0),
        Self::Turn(10.0),
        Self::Position(3.0),
        Self::Position(10.0),
        Self::Gain(0.05),
        Self::Gain(0.10),
        Self::Polarity,
        Self::Swap,
        Self::Delay(2),
        Self::Clip(0.6),
    ];

    /// The kind as `gyrofree check` names it.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Turn(_) => "orientation",
            Self::Position(_) => "position",
            Self::Gain(_) => "gain",
            Self::Polarity => "polarity",
            Self::Swap => "swapped_axes",
            Self::Delay(_) => "delay",
            Self::Clip(_) | Self::ClipDeclared(_) => "saturation",
        }
    }
}

/// One record of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// The motion.
    pub motion: Motion,
    /// Triads in the array (4 or 6).
    pub triads: usize,
    /// How the record reached gyrofree.
    pub condition: Condition,
    /// The planted fault (`None`: a correct record).
    pub fault: Option<Fault>,
    /// Seed of the motion, the array, the sensor errors and the fault.
    pub seed: u64,
}

/// What was planted, to compare with what a check identifies.
#[derive(Debug, Clone, PartialEq)]
pub struct Planted {
    /// The faulty sensor's name (`None` for clipping, which concerns every channel).
    pub sensor: Option<String>,
    /// The faulty channel's column, for a channel's fault.
    pub channel: Option<String>,
    /// The other channel of a swapped pair.
    pub other: Option<String>,
    /// The kind, as `gyrofree check` names it.
    pub kind: &'static str,
    /// The size in the unit `gyrofree check` reports it (deg, mm, %, samples; 0 for polarity
    /// and swaps).
    pub size: f64,
    /// The columns that were clipped (clipping only).
    pub clipped: Vec<String>,
}

/// A built record: the array file as the user has it, the readings as they reach gyrofree,
/// and the truth (filtered as the readings were, for the filtered conditions).
#[derive(Debug, Clone)]
pub struct Built {
    /// The array file (with the fault, for faults of the file).
    pub array: ArrayGeometry,
    /// The array as it really is.
    pub true_array: ArrayGeometry,
    /// The readings.
    pub readings: Readings,
    /// The truth at the array's reference point.
    pub truth: Kinematics,
    /// What was planted.
    pub planted: Option<Planted>,
}

fn rotation(axis: Vec3, angle: f64) -> Mat3 {
    *Rotation::exp(&(axis.normalize() * angle)).matrix()
}

fn unit(rng: &mut SplitMix64) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let n = v.norm();
        if n > 0.2 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A random rotation (uniform enough for a benchmark: the exponential of a vector of norm ≤ π).
fn random_rotation(rng: &mut SplitMix64) -> Mat3 {
    let axis = unit(rng);
    rotation(axis, rng.uniform(0.2, 3.0))
}

/// The benchmark's arrays: four triads 3–5 cm apart (a skewed tetrahedron), or six triads on a
/// ≈ 4–6 cm shell, each triad turned at random; reference point 6 cm away (a head's centre).
#[must_use]
pub fn array(triads: usize, seed: u64) -> ArrayGeometry {
    let mut rng = SplitMix64::new(seed.wrapping_mul(0x9E37_79B9).wrapping_add(17));
    let base: Vec<Vec3> = if triads == 4 {
        vec![
            Vec3::new(0.020, 0.0, 0.0),
            Vec3::new(-0.012, 0.022, 0.004),
            Vec3::new(-0.012, -0.020, 0.002),
            Vec3::new(-0.002, 0.002, 0.030),
        ]
    } else {
        vec![
            Vec3::new(0.028, 0.0, 0.0),
            Vec3::new(-0.026, 0.004, 0.006),
            Vec3::new(0.0, 0.027, 0.0),
            Vec3::new(0.004, -0.025, 0.004),
            Vec3::new(0.0, 0.0, 0.03),
            Vec3::new(0.012, 0.012, -0.018),
        ]
    };
    let positions: Vec<Vec3> = base
        .iter()
        .map(|p| {
            p + Vec3::new(
                rng.uniform(-0.003, 0.003),
                rng.uniform(-0.003, 0.003),
                rng.uniform(-0.003, 0.003),
            )
        })
        .collect();
    let axes: Vec<Mat3> = (0..triads).map(|_| random_rotation(&mut rng)).collect();
    ArrayGeometry::triads(
        &format!("bench-{triads}"),
        &positions,
        &axes,
        Vec3::new(-0.06, 0.0, 0.04),
    )
}

fn body() -> BodySpec {
    BodySpec {
        mass: 4.5,
        inertia: [[0.016, 0.0, 0.0], [0.0, 0.024, 0.0], [0.0, 0.0, 0.022]],
        center_of_mass: [-0.06, 0.0, 0.04],
    }
}

fn vec3(rng: &mut SplitMix64, lo: f64, hi: f64) -> [f64; 3] {
    let scale = rng.uniform(lo, hi);
    let u = unit(rng);
    [u.x * scale, u.y * scale, u.z * scale]
}

/// The scenario of `motion` with seed `seed` (noise 0.5 m/s², bias ±0.2 m/s² per channel).
#[must_use]
pub fn scenario(motion: Motion, seed: u64, lsb: f64) -> Scenario {
    let mut rng = SplitMix64::new(seed.wrapping_mul(0xD1B5_4A32).wrapping_add(5));
    let errors = SensorErrors {
        noise_std: 0.5,
        bias: 0.2,
        lsb,
        seed: seed + 1000,
        ..SensorErrors::default()
    };
    let q0 = unit(&mut rng) * rng.uniform(0.0, 1.0);
    let orientation = {
        let r = Rotation::exp(&(q0 * 1.2)).quaternion_wxyz();
        [r[0], r[1], r[2], r[3]]
    };
    let (duration, rate, dt, omega, loads) = match motion {
        Motion::Impact => {
            let start = rng.uniform(0.008, 0.02);
            let torque = vec3(&mut rng, 100.0, 170.0);
            let force = vec3(&mut rng, 3000.0, 4200.0);
            let loads = vec![
                Load {
                    kind: LoadKind::Torque,
                    frame: Frame::Body,
                    shape: Shape::Haversine,
                    start,
                    duration: rng.uniform(0.008, 0.014),
                    peak: torque,
                },
                Load {
                    kind: LoadKind::Force,
                    frame: Frame::Space,
                    shape: Shape::HalfSine,
                    start,
                    duration: rng.uniform(0.008, 0.012),
                    peak: force,
                },
            ];
            let mut loads = loads;
            if seed.is_multiple_of(2) {
                // A supported head struck (a pendulum or linear impactor); odd seeds fall freely
                // onto the anvil (a drop test).
                loads.push(support(0.06));
            }
            (0.06, motion.sample_rate(), 1e-6, [0.0; 3], loads)
        }
        Motion::Tumble => {
            let loads = vec![
                Load {
                    kind: LoadKind::Torque,
                    frame: Frame::Space,
                    shape: Shape::Triangle,
                    start: rng.uniform(0.005, 0.02),
                    duration: 0.02,
                    peak: vec3(&mut rng, 40.0, 40.0),
                },
                Load {
                    kind: LoadKind::Force,
                    frame: Frame::Body,
                    shape: Shape::Rectangle,
                    start: 0.02,
                    duration: 0.01,
                    peak: vec3(&mut rng, 1000.0, 1000.0),
                },
            ];
            let w = vec3(&mut rng, 100.0, 115.0);
            (0.06, motion.sample_rate(), 1e-6, w, loads)
        }
        Motion::Slow | Motion::LongSlow => {
            let (duration, dt) = if motion == Motion::Slow {
                (1.0, 1e-5)
            } else {
                (50.0, 1e-4)
            };
            let rate = motion.sample_rate();
            let mut loads = Vec::new();
            // Gentle torques and forces over the record: a head nodding and turning.
            let pulses = if motion == Motion::Slow { 3 } else { 40 };
            for i in 0..pulses {
                let start = duration * (i as f64 + rng.uniform(0.0, 0.5)) / pulses as f64;
                let len = duration / pulses as f64 * rng.uniform(0.3, 0.5);
                loads.push(Load {
                    kind: LoadKind::Torque,
                    frame: Frame::Body,
                    shape: Shape::HalfSine,
                    start,
                    duration: len,
                    peak: vec3(&mut rng, 0.03 / len.max(0.1), 0.08 / len.max(0.1)),
                });
                loads.push(Load {
                    kind: LoadKind::Force,
                    frame: Frame::Space,
                    shape: Shape::Haversine,
                    start,
                    duration: len,
                    peak: vec3(&mut rng, 5.0, 20.0),
                });
            }
            // The head is held up against gravity (a supported body: the sensors read 1 g).
            loads.push(support(duration));
            let w = vec3(&mut rng, 0.5, 2.0);
            (duration, rate, dt, w, loads)
        }
    };
    Scenario {
        body: body(),
        initial: InitialSpec {
            omega,
            velocity: [0.0; 3],
            orientation,
        },
        gravity: [0.0, 0.0, -9.80665],
        duration,
        time_step: dt,
        sample_rate: rate,
        scheme: Scheme::ExplicitLsv,
        loads,
        sensor_errors: errors,
    }
}

/// A force holding a 4.5 kg body up against gravity for the whole record.
fn support(duration: f64) -> Load {
    Load {
        kind: LoadKind::Force,
        frame: Frame::Space,
        shape: Shape::Rectangle,
        start: 0.0,
        duration: duration + 1.0,
        peak: [0.0, 0.0, 4.5 * 9.80665],
    }
}

fn with_channels(geo: &ArrayGeometry, channels: Vec<Channel>) -> ArrayGeometry {
    ArrayGeometry::from_channels(geo.name(), channels, geo.reference_point())
        .expect("valid channels")
}

/// Filters the truth's ω, α and specific force as the readings were.
fn filtered_truth(truth: &mut Kinematics, cfc: Cfc) {
    let dt = truth.t[1] - truth.t[0];
    for v in [&mut truth.omega, &mut truth.alpha, &mut truth.acc] {
        for axis in 0..3 {
            let x: Vec<f64> = v.iter().map(|w| w[axis]).collect();
            let (y, _) = filter(&x, dt, cfc, Padding::default()).expect("uniform");
            for (o, yi) in v.iter_mut().zip(y) {
                o[axis] = yi;
            }
        }
    }
}

/// Builds `case`: simulates its motion with its array, plants its fault, brings the readings in
/// its condition.
///
/// # Panics
/// On a scenario the simulator refuses (a bug of this module).
#[must_use]
pub fn build(case: &Case) -> Built {
    let true_array = array(case.triads, case.seed);
    let lsb = if case.condition == Condition::Rounded {
        0.05
    } else {
        0.0
    };
    let sc = scenario(case.motion, case.seed, lsb);
    let (tr, mut readings) = simulate_readings(&sc, &true_array).expect("valid scenario");
    let mut truth = truth_kinematics(&tr, &true_array.reference_point());
    let mut rng = SplitMix64::new(case.seed.wrapping_mul(31).wrapping_add(7));
    let k = true_array.len();
    let n = readings.len();
    let sensors = case.triads;
    let s = (rng.next_u64() % sensors as u64) as usize;
    let axis = (rng.next_u64() % 3) as usize;
    let sensor = format!("s{s}");
    let col = |a: usize| format!("s{s}_{}", ["x", "y", "z"][a]);
    let mut array = true_array.clone();
    let mut planted = None;
    if let Some(fault) = case.fault {
        let mut channels = true_array.channels().to_vec();
        let mut p = Planted {
            sensor: Some(sensor.clone()),
            channel: None,
            other: None,
            kind: fault.kind(),
            size: 0.0,
            clipped: Vec::new(),
        };
        match fault {
            Fault::Turn(deg) => {
                let r = rotation(unit(&mut rng), deg.to_radians());
                for c in channels.iter_mut().filter(|c| c.sensor == sensor) {
                    c.direction = r * c.direction;
                }
                p.size = deg;
            }
            Fault::Position(mm) => {
                let d = unit(&mut rng) * mm * 1e-3;
                for c in channels.iter_mut().filter(|c| c.sensor == sensor) {
                    c.position += d;
                }
                p.size = mm;
            }
            Fault::Swap => {
                let other = (axis + 1 + (rng.next_u64() % 2) as usize) % 3;
                let (i, j) = (3 * s + axis, 3 * s + other);
                let (ci, cj) = (channels[i].column.clone(), channels[j].column.clone());
                channels[i].column = cj;
                channels[j].column = ci;
                p.channel = Some(col(axis.min(other)));
                p.other = Some(col(axis.max(other)));
            }
            Fault::Gain(g) => {
                let c = 3 * s + axis;
                for v in readings.values_mut().chunks_exact_mut(k) {
                    v[c] *= 1.0 + g;
                }
                p.channel = Some(col(axis));
                p.size = g * 100.0;
            }
            Fault::Polarity => {
                let c = 3 * s + axis;
                for v in readings.values_mut().chunks_exact_mut(k) {
                    v[c] = -v[c];
                }
                p.channel = Some(col(axis));
            }
            Fault::Delay(d) => {
                let values = readings.values_mut();
                for i in (0..n).rev() {
                    let from = i.saturating_sub(d);
                    for a in 0..3 {
                        values[i * k + 3 * s + a] = values[from * k + 3 * s + a];
                    }
                }
                p.size = d as f64;
            }
            Fault::Clip(frac) | Fault::ClipDeclared(frac) => {
                let peak = readings.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let rail = frac * peak;
                let mut hit = vec![false; k];
                for v in readings.values_mut().chunks_exact_mut(k) {
                    for (c, x) in v.iter_mut().enumerate() {
                        if x.abs() > rail {
                            *x = rail.copysign(*x);
                            hit[c] = true;
                        }
                    }
                }
                if matches!(fault, Fault::ClipDeclared(_)) {
                    for c in &mut channels {
                        c.range = Some(rail);
                    }
                }
                p.sensor = None;
                p.clipped = (0..k)
                    .filter(|&c| hit[c])
                    .map(|c| true_array.channels()[c].column.clone())
                    .collect();
            }
        }
        array = with_channels(&true_array, channels);
        planted = Some(p);
    }
    if let Some(cfc) = case.condition.cfc() {
        filter_readings(&mut readings, cfc, Padding::default()).expect("uniform");
        if case.condition != Condition::Cfc180Declared {
            readings.set_filters(Vec::new());
        }
        filtered_truth(&mut truth, cfc);
    }
    Built {
        array,
        true_array,
        readings,
        truth,
        planted,
    }
}

/// The largest |ω − ω_truth| over the largest |ω_truth|.
#[must_use]
pub fn peak_error(omega: &[Vec3], truth: &[Vec3]) -> f64 {
    let e = omega
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let p = truth.iter().map(|w| w.norm()).fold(0.0, f64::max);
    e / p.max(1e-12)
}
