//! Whether a record starts at rest, from its readings (THEORY §4c): there ω = 0, so a rate
//! sensor's readings measure its bias.

use gyrofree_array::Channel;
use gyrofree_so3::{Mat3, Vec3};

/// The blocks the rest is judged on, s (as `export`'s rest test, [`crate::export::REST_BLOCK`]).
pub(super) const REST_BLOCK: f64 = crate::export::REST_BLOCK;

/// A block mean departs from the rest's mean so far by at most this many standard deviations
/// of their difference's noise, on every channel: five leaves a correct record's 10⁴ channel
/// blocks a chance of 6·10⁻³ to end its rest early (which costs only the blocks after it).
pub(super) const REST_SIGMAS: f64 = 5.0;

/// The fewest steady blocks that make a rest: five (5 ms at [`REST_BLOCK`]); the last of them is
/// left out, as the motion may begin inside it below the test's reach.
pub(super) const REST_MIN_BLOCKS: usize = 5;

/// The specific force at rest is gravity to within this share (channel gains and biases move
/// it; free fall and a spin do not come near).
pub(super) const REST_GRAVITY_SHARE: f64 = 0.2;

/// At rest a rate channel reads its bias: its mean there lies within this many of the bias's
/// a-priori standard deviations (`bias_sd`), or the body was turning steadily, not at rest.
pub(super) const REST_BIAS_SIGMAS: f64 = 4.0;

/// The fewest samples a block holds.
const MIN_BLOCK_SAMPLES: usize = 4;

/// `|x| ≤ limit`, false for NaN.
fn within(x: f64, limit: f64) -> bool {
    x.abs() <= limit
}

/// The readings of one record as the rest test needs them.
pub(super) struct RestInput<'a> {
    /// Accelerometer readings, sample-major, m/s².
    pub(super) values: &'a [f64],
    /// The accelerometer channels.
    pub(super) channels: &'a [Channel],
    /// Each accelerometer channel's white noise level, m/s².
    pub(super) levels: &'a [f64],
    /// Rate readings, sample-major, rad/s (empty without rate sensors).
    pub(super) rates: &'a [f64],
    /// Whether each rate reading is unsaturated.
    pub(super) valid: &'a [bool],
    /// Each rate channel's noise variance, (rad/s)².
    pub(super) rate_var: &'a [f64],
    /// Each rate channel's a-priori bias variance, (rad/s)².
    pub(super) bias_var: &'a [f64],
    /// The sampling step, s.
    pub(super) dt: f64,
}

/// Samples at the start of the record where the body is at rest: every channel's (accelerometer
/// and rate) block means stay within [`REST_SIGMAS`] of the mean of the blocks before, no rate
/// reading is saturated, the accelerometers' mean reads one specific force within
/// [`REST_GRAVITY_SHARE`] of standard gravity, and each rate channel's mean is within
/// [`REST_BIAS_SIGMAS`] of its bias prior (a steady turn is no rest). 0 when fewer than
/// [`REST_MIN_BLOCKS`] blocks pass; else the steady blocks less the last.
pub(super) fn rest_samples(input: &RestInput<'_>) -> usize {
    let k = input.channels.len();
    let r = input.rate_var.len();
    if k == 0 || !input.dt.is_finite() || input.dt <= 0.0 {
        return 0;
    }
    let n = input.values.len() / k;
    let len = ((REST_BLOCK / input.dt).round() as usize).max(MIN_BLOCK_SAMPLES);
    let blocks = n / len;
    if blocks < REST_MIN_BLOCKS {
        return 0;
    }
    let sd: Vec<f64> = input
        .levels
        .iter()
        .copied()
        .chain(input.rate_var.iter().map(|v| v.sqrt()))
        .collect();
    let reading = |s: usize, ch: usize| {
        if ch < k {
            Some(input.values[s * k + ch])
        } else {
            let i = s * r + ch - k;
            input.valid[i].then(|| input.rates[i])
        }
    };
    let mut sums = vec![0.0; k + r];
    let mut block = vec![0.0; k + r];
    let mut steady = 0;
    'blocks: for b in 0..blocks {
        block.iter_mut().for_each(|x| *x = 0.0);
        for s in b * len..(b + 1) * len {
            for (ch, x) in block.iter_mut().enumerate() {
                match reading(s, ch) {
                    Some(v) => *x += v,
                    None => break 'blocks,
                }
            }
        }
        if b > 0 {
            let before = (b * len) as f64;
            let noise = (1.0 / len as f64 + 1.0 / before).sqrt();
            let moved = block.iter().zip(&sums).zip(&sd).any(|((x, sum), sd)| {
                !within(x / len as f64 - sum / before, REST_SIGMAS * sd * noise)
            });
            if moved {
                break;
            }
        }
        for (sum, x) in sums.iter_mut().zip(&block) {
            *sum += x;
        }
        steady = b + 1;
    }
    if steady < REST_MIN_BLOCKS {
        return 0;
    }
    // The one specific force the means read (P = 0 at rest): least squares over the directions.
    let count = (steady * len) as f64;
    let (mut gram, mut rhs) = (Mat3::zeros(), Vec3::zeros());
    for (c, sum) in input.channels.iter().zip(&sums) {
        gram += c.direction * c.direction.transpose();
        rhs += c.direction * (sum / count);
    }
    let Some(f) = gram.try_inverse().map(|g| g * rhs) else {
        return 0;
    };
    let g = gyrofree_record::STANDARD_GRAVITY;
    if !within(f.norm() - g, REST_GRAVITY_SHARE * g) {
        return 0;
    }
    let turning = sums[k..]
        .iter()
        .zip(input.bias_var)
        .any(|(sum, var)| !within(sum / count, REST_BIAS_SIGMAS * var.sqrt()));
    if turning {
        return 0;
    }
    (steady - 1) * len
}

impl super::Pipeline {
    /// [`rest_samples`] of a record's accelerometer `values` and `rates` at step `dt` (0
    /// without rate sensors, whose biases are what the rest measures, or without a uniform
    /// step), with the accelerometer channels' noise `levels` (the noise pass's yardstick).
    pub(super) fn rest_samples(
        &self,
        (values, levels): (&[f64], &[f64]),
        rates: &[f64],
        dt: Option<f64>,
    ) -> usize {
        match (&self.array.rates, dt) {
            (Some(setup), Some(dt)) => rest_samples(&RestInput {
                values,
                channels: &self.array.accel,
                levels,
                rates,
                valid: &self.run.rate_valid,
                rate_var: &self.run.rate_noise,
                bias_var: &setup.bias_var,
                dt,
            }),
            _ => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyrofree_truth::SplitMix64;

    /// Three accelerometer channels on the body axes and one rate channel, 10 kHz: the
    /// accelerometers read `f(k)` plus noise 0.5 m/s², the gyroscope `w(k)` plus noise 0.017.
    fn rest_of(f: impl Fn(usize) -> Vec3, w: impl Fn(usize) -> f64) -> usize {
        let channels: Vec<Channel> = [Vec3::x(), Vec3::y(), Vec3::z()]
            .iter()
            .map(|d| Channel {
                sensor: "a".into(),
                column: "a".into(),
                position: Vec3::zeros(),
                direction: *d,
                gain: 1.0,
                offset: 0.0,
                range: None,
            })
            .collect();
        let mut rng = SplitMix64::new(7);
        let n = 1000;
        let mut values = Vec::new();
        let mut rates = Vec::new();
        for k in 0..n {
            let fk = f(k);
            values.extend((0..3).map(|i| fk[i] + rng.gaussian(0.5)));
            rates.push(w(k) + rng.gaussian(0.017));
        }
        rest_samples(&RestInput {
            values: &values,
            channels: &channels,
            levels: &[0.5; 3],
            rates: &rates,
            valid: &vec![true; n],
            rate_var: &[0.017 * 0.017],
            bias_var: &[0.05 * 0.05],
            dt: 1e-4,
        })
    }

    /// Held up against gravity for 20 ms, then struck: the rest is found and ends before the
    /// blow; a steady turn at 1 rad/s, free fall and a blow at the start are no rest.
    #[test]
    fn a_rest_is_still_held_up_and_not_turning() {
        let g = Vec3::new(0.0, 0.0, 9.80665);
        let blow = |k: usize| {
            if k < 200 {
                0.0
            } else {
                (k - 200) as f64 * 0.05
            }
        };
        let found = rest_of(|k| g + Vec3::x() * blow(k), |k| 0.03 + blow(k) * 0.1);
        assert!((150..=200).contains(&found), "{found}");
        assert_eq!(rest_of(|_| g, |_| 1.0), 0, "a steady turn");
        assert_eq!(rest_of(|_| Vec3::zeros(), |_| 0.0), 0, "free fall");
        assert_eq!(rest_of(|k| g + Vec3::x() * (k as f64 * 0.05), |_| 0.0), 0);
    }
}
