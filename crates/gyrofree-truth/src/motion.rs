//! Closed-form rigid motions with exact derivatives.

use gyrofree_so3::{Mat3, Vec3, vee};

/// A scalar function `f(t) = c₀ + c₁ t + c₂ t² + A sin(w t + φ)` with exact derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Scalar {
    /// Constant term.
    pub c0: f64,
    /// Linear coefficient.
    pub c1: f64,
    /// Quadratic coefficient.
    pub c2: f64,
    /// Sine amplitude.
    pub amp: f64,
    /// Sine angular frequency (rad/s).
    pub freq: f64,
    /// Sine phase (rad).
    pub phase: f64,
}

impl Scalar {
    /// `(f, f′, f″)` at `t`.
    #[must_use]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let (s, c) = (self.freq * t + self.phase).sin_cos();
        (
            self.c0 + self.c1 * t + self.c2 * t * t + self.amp * s,
            self.c1 + 2.0 * self.c2 * t + self.amp * self.freq * c,
            2.0 * self.c2 - self.amp * self.freq * self.freq * s,
        )
    }
}

/// Deterministic SplitMix64 generator (rand_xoshiro's) for building random motions in tests.
#[derive(Debug, Clone)]
pub struct SplitMix64(rand_xoshiro::SplitMix64);

impl SplitMix64 {
    /// The generator of a 64-bit seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        use rand_xoshiro::rand_core::SeedableRng;
        Self(rand_xoshiro::SplitMix64::seed_from_u64(seed))
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        use rand_xoshiro::rand_core::Rng;
        self.0.next_u64()
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// Gaussian with standard deviation `sigma` (Box–Muller, one value per two draws).
    pub fn gaussian(&mut self, sigma: f64) -> f64 {
        let u1 = self.uniform(f64::MIN_POSITIVE, 1.0);
        let u2 = self.uniform(0.0, 1.0);
        sigma * ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos())
    }

    /// A vector with components uniform in `[−s, s)`.
    pub fn vec3(&mut self, s: f64) -> Vec3 {
        Vec3::new(
            self.uniform(-s, s),
            self.uniform(-s, s),
            self.uniform(-s, s),
        )
    }
    /// A random rotation matrix (unit axis, angle in `[0, π)`), by Rodrigues.
    pub fn rotation(&mut self) -> Mat3 {
        let axis = loop {
            let v = self.vec3(1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                break v / n;
            }
        };
        elementary(&axis, self.uniform(0.0, std::f64::consts::PI)).0
    }
}

/// Rotation `R = exp(φ hat(e))` about the unit axis `e` with its first two derivatives:
/// `Ṙ = R E φ̇`, `R̈ = R (E² φ̇² + E φ̈)`, `E = hat(e)`.
fn elementary(e: &Vec3, phi: f64) -> (Mat3, Mat3) {
    let k = Mat3::new(0.0, -e.z, e.y, e.z, 0.0, -e.x, -e.y, e.x, 0.0);
    let (s, c) = phi.sin_cos();
    (Mat3::identity() + k * s + k * k * (1.0 - c), k)
}

/// The exact kinematics of a [`ClosedFormMotion`] at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionState {
    /// Orientation Q (body → space).
    pub q: Mat3,
    /// Q̇.
    pub q_dot: Mat3,
    /// Q̈.
    pub q_ddot: Mat3,
    /// Body angular velocity `ω = vee(QᵀQ̇)`.
    pub omega: Vec3,
    /// Body angular acceleration `α = vee(QᵀQ̈ − Ω²)`.
    pub alpha: Vec3,
    /// Position c of the body origin (space).
    pub position: Vec3,
    /// ċ.
    pub velocity: Vec3,
    /// c̈.
    pub acceleration: Vec3,
    /// `P = QᵀQ̈`.
    pub p: Mat3,
    /// `q = Qᵀ c̈` (acceleration, no gravity).
    pub q_acc: Vec3,
}

impl MotionState {
    /// Body-frame specific force at body point X with spatial gravity g: `P X + Qᵀ(c̈ − g)`.
    #[must_use]
    pub fn specific_force(&self, x: &Vec3, gravity: &Vec3) -> Vec3 {
        self.p * x + self.q.transpose() * (self.acceleration - gravity)
    }
}

/// A smooth rigid motion `x = Q(t) X + c(t)`, `Q = R_{a₁}(φ₁) R_{a₂}(φ₂) R_{a₃}(φ₃)` (rotations
/// about fixed unit axes by scalar functions) times a constant `Q₀` on the left, `c(t)` componentwise
/// scalar functions. All derivatives are exact (product rule), nothing is integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedFormMotion {
    /// Constant left factor (orientation at the start when every φᵢ(0) = 0).
    pub q0: Mat3,
    /// Unit axes of the three elementary rotations.
    pub axes: [Vec3; 3],
    /// Their angles.
    pub angles: [Scalar; 3],
    /// Components of c(t).
    pub translation: [Scalar; 3],
}

impl ClosedFormMotion {
    /// The exact state at time `t`.
    #[must_use]
    pub fn state(&self, t: f64) -> MotionState {
        let mut r = [Mat3::identity(); 3];
        let mut rd = [Mat3::zeros(); 3];
        let mut rdd = [Mat3::zeros(); 3];
        for i in 0..3 {
            let (phi, dphi, ddphi) = self.angles[i].eval(t);
            let (ri, k) = elementary(&self.axes[i], phi);
            r[i] = ri;
            rd[i] = ri * k * dphi;
            rdd[i] = ri * (k * k * (dphi * dphi) + k * ddphi);
        }
        let q0 = self.q0;
        let q = q0 * r[0] * r[1] * r[2];
        let q_dot = q0 * (rd[0] * r[1] * r[2] + r[0] * rd[1] * r[2] + r[0] * r[1] * rd[2]);
        let q_ddot = q0
            * (rdd[0] * r[1] * r[2]
                + r[0] * rdd[1] * r[2]
                + r[0] * r[1] * rdd[2]
                + (rd[0] * rd[1] * r[2] + rd[0] * r[1] * rd[2] + r[0] * rd[1] * rd[2]) * 2.0);
        let qt = q.transpose();
        let omega_m = qt * q_dot;
        let omega = vee(&omega_m);
        let p = qt * q_ddot;
        let alpha = vee(&(p - omega_m * omega_m));
        let tr = self.translation.map(|s| s.eval(t));
        let position = Vec3::new(tr[0].0, tr[1].0, tr[2].0);
        let velocity = Vec3::new(tr[0].1, tr[1].1, tr[2].1);
        let acceleration = Vec3::new(tr[0].2, tr[1].2, tr[2].2);
        MotionState {
            q,
            q_dot,
            q_ddot,
            omega,
            alpha,
            position,
            velocity,
            acceleration,
            p,
            q_acc: qt * acceleration,
        }
    }

    /// A random motion with angular rates of order `rate` (rad/s) oscillating at about `freq`
    /// (rad/s), translation accelerations of order `acc` (m/s²); starting at `Q = I` when
    /// `start_at_identity`.
    pub fn random(
        rng: &mut SplitMix64,
        rate: f64,
        freq: f64,
        acc: f64,
        start_at_identity: bool,
    ) -> Self {
        let mut axis = || loop {
            let v = rng.vec3(1.0);
            let n = v.norm();
            if n > 0.2 && n <= 1.0 {
                break v / n;
            }
        };
        let axes = [axis(), axis(), axis()];
        let mut scalar = |rate: f64, freq: f64, zero_start: bool| {
            let w = freq * rng.uniform(0.5, 1.5);
            let amp = rate / w * rng.uniform(0.3, 1.0);
            let phase = rng.uniform(0.0, std::f64::consts::TAU);
            let c1 = rate * rng.uniform(-0.5, 0.5);
            let c2 = rate * freq * rng.uniform(-0.1, 0.1);
            let c0 = if zero_start {
                -amp * phase.sin()
            } else {
                rng.uniform(-1.0, 1.0)
            };
            Scalar {
                c0,
                c1,
                c2,
                amp,
                freq: w,
                phase,
            }
        };
        let angles = [
            scalar(rate, freq, start_at_identity),
            scalar(rate, freq, start_at_identity),
            scalar(rate, freq, start_at_identity),
        ];
        // Translation: second derivative of order `acc` (sine part acc/w², quadratic part acc).
        let mut lin = || {
            let w = freq * rng.uniform(0.5, 1.5);
            Scalar {
                c0: rng.uniform(-1.0, 1.0),
                c1: rng.uniform(-1.0, 1.0),
                c2: 0.5 * acc * rng.uniform(-0.5, 0.5),
                amp: acc / (w * w) * rng.uniform(0.3, 1.0),
                freq: w,
                phase: rng.uniform(0.0, std::f64::consts::TAU),
            }
        };
        let translation = [lin(), lin(), lin()];
        let q0 = if start_at_identity {
            Mat3::identity()
        } else {
            rng.rotation()
        };
        Self {
            q0,
            axes,
            angles,
            translation,
        }
    }
}
