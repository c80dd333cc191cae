//! The accelerometer model: noise, bias, scale factor, misalignment, quantisation, saturation.

use crate::integrator::TrueState;
use crate::scenario::SensorErrors;
use gyrofree_array::ArrayGeometry;
use gyrofree_so3::{Rotation, Vec3};

/// xoshiro256** seeded through SplitMix64 (rand_xoshiro's): small, fast, and reproducible bit for
/// bit.
#[derive(Debug, Clone)]
pub struct Rng {
    inner: rand_xoshiro::Xoshiro256StarStar,
}

impl Rng {
    /// A generator from a 64-bit seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        use rand_xoshiro::rand_core::SeedableRng;
        Self {
            inner: rand_xoshiro::Xoshiro256StarStar::seed_from_u64(seed),
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        use rand_xoshiro::rand_core::Rng as _;
        self.inner.next_u64()
    }

    /// Uniform in `(0, 1]`.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller, one value per call).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// `+1` or `−1`.
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() >> 63 == 0 {
            1.0
        } else {
            -1.0
        }
    }
}

/// One channel's fixed errors, drawn once from the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelErrors {
    /// True (misaligned) sensing direction, body frame.
    pub direction: Vec3,
    /// Constant bias, m/s².
    pub bias: f64,
    /// Scale-factor error (fraction).
    pub scale: f64,
}

/// An accelerometer model for one array:
///
/// ```text
/// m = clip_range( quantise_lsb( (1 + sₖ) n′ₖ · f*(Xₖ) + bₖ + σ ε ) )
/// ```
///
/// with `n′ₖ` the nominal direction tilted by `misalignment_rad` about a random perpendicular axis,
/// `sₖ = ±scale`, `bₖ = ±bias` (signs drawn per channel), `ε` standard normal per sample. Quantisation
/// rounds to the nearest multiple of `lsb`; saturation clips to `[−range, range]` and flags the
/// sample. Per-channel draws come first, in channel order, then the noise sample by sample, channel
/// by channel: the same seed reproduces the same bytes.
#[derive(Debug, Clone)]
pub struct SensorModel {
    errors: SensorErrors,
    channels: Vec<ChannelErrors>,
    positions: Vec<Vec3>,
    rng: Rng,
}

impl SensorModel {
    /// Draws the per-channel errors for `geometry`.
    #[must_use]
    pub fn new(geometry: &ArrayGeometry, errors: &SensorErrors) -> Self {
        let mut rng = Rng::new(errors.seed);
        let channels = geometry
            .channels()
            .iter()
            .map(|c| {
                let n = c.direction;
                // A random unit axis perpendicular to n.
                let helper = if n.x.abs() < 0.9 {
                    Vec3::x()
                } else {
                    Vec3::y()
                };
                let e1 = n.cross(&helper).normalize();
                let e2 = n.cross(&e1);
                let phi = std::f64::consts::TAU * rng.uniform();
                let axis = e1 * phi.cos() + e2 * phi.sin();
                let direction = Rotation::exp(&(axis * errors.misalignment_rad)) * n;
                let bias = errors.bias * rng.sign();
                let scale = errors.scale * rng.sign();
                ChannelErrors {
                    direction,
                    bias,
                    scale,
                }
            })
            .collect();
        Self {
            errors: errors.clone(),
            channels,
            positions: geometry.channels().iter().map(|c| c.position).collect(),
            rng,
        }
    }

    /// The per-channel errors drawn.
    #[must_use]
    pub fn channel_errors(&self) -> &[ChannelErrors] {
        &self.channels
    }

    /// Readings of every channel at one sample into `out` (m/s²), with the clipped flags into
    /// `clipped`. Draws the sample's noise.
    pub fn read_into(
        &mut self,
        k: &TrueState,
        com: &Vec3,
        g: &Vec3,
        out: &mut [f64],
        clipped: &mut [bool],
    ) {
        let p = k.p();
        let q = k.orientation.transpose() * (k.acceleration - g);
        let e = &self.errors;
        for ((ch, x), (o, c)) in self
            .channels
            .iter()
            .zip(&self.positions)
            .zip(out.iter_mut().zip(clipped.iter_mut()))
        {
            let f = p * (x - com) + q;
            let mut m = (1.0 + ch.scale) * ch.direction.dot(&f) + ch.bias;
            if e.noise_std > 0.0 {
                m += e.noise_std * self.rng.normal();
            }
            if e.lsb > 0.0 {
                m = (m / e.lsb).round() * e.lsb;
            }
            *c = false;
            if e.range > 0.0 && m.abs() > e.range {
                m = e.range.copysign(m);
                *c = true;
            }
            *o = m;
        }
    }
}
