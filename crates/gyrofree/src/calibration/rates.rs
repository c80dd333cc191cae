//! The rate channels' offsets and gains from the calibration records (THEORY §8b): at rest
//! ω = 0, so a rest pose's mean raw rate reading is the channel's offset; in a record with
//! rotation the accelerometer array's ω (fused method, rest-calibrated accelerometers, the rate
//! channels not used) gives the gain, `(raw − offset) ≈ gain · n·ω`, by least squares over the
//! unsaturated readings.

use super::{ChannelReport, known};
use gyrofree_array::calibrate::RestPose;
use gyrofree_array::{ArrayGeometry, RateChannel};
use gyrofree_record::Readings;
use gyrofree_so3::Vec3;

/// One rate channel's offset (rad/s) and gain with their standard deviations (NaN where the
/// records did not determine them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RateFit {
    pub(super) offset: f64,
    pub(super) offset_std: f64,
    pub(super) gain: f64,
    pub(super) gain_std: f64,
}

/// The offsets from the rest poses of `statics` (their rate readings raw, rad/s): per channel the
/// poses' means combined by their standard deviations of the mean. NaN standard deviation (and
/// the nominal 0) without a pose.
pub(super) fn offsets(
    channels: &[RateChannel],
    statics: &[Readings],
    poses: &[RestPose],
) -> Vec<RateFit> {
    let r = channels.len();
    (0..r)
        .map(|i| {
            let (mut wsum, mut xsum) = (0.0, 0.0);
            for p in poses {
                let Some(rec) = statics.get(p.record) else {
                    continue;
                };
                if rec.rate_channels() != r {
                    continue;
                }
                let (a, b) = p.samples;
                let v: Vec<f64> = (a..b).map(|s| rec.rates()[s * r + i]).collect();
                if v.len() < 2 {
                    continue;
                }
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
                let var_mean = (var / v.len() as f64).max(f64::MIN_POSITIVE);
                wsum += 1.0 / var_mean;
                xsum += mean / var_mean;
            }
            if wsum == 0.0 {
                return RateFit {
                    offset: 0.0,
                    offset_std: f64::NAN,
                    gain: 1.0,
                    gain_std: f64::NAN,
                };
            }
            RateFit {
                offset: xsum / wsum,
                offset_std: wsum.recip().sqrt(),
                gain: 1.0,
                gain_std: f64::NAN,
            }
        })
        .collect()
}

/// The gains from records with rotation (`dynamics`, raw) and the array's ω of each, the offsets
/// already fitted: `g = Σ y x / Σ x²` over unsaturated samples with `x = n·ω`, `y = raw − offset`.
/// The array's ω errs slowly (its errors are correlated over many samples), so the standard
/// deviation comes from the spread of the gains of [`GAIN_BLOCKS`] consecutive blocks of samples
/// (weighted by their `Σ x²`), not from the residuals as if they were white; and ω's scale is
/// only as good as the accelerometers' gains: `omega_scale_std` (relative) is added in
/// quadrature. Channels no record turns about (Σ x² below 1 (rad/s)² per sample on average) keep
/// the nominal gain, undetermined.
pub(super) fn gains(
    channels: &[RateChannel],
    dynamics: &[Readings],
    omega: &[Vec<Vec3>],
    omega_scale_std: f64,
    fits: &mut [RateFit],
) {
    let r = channels.len();
    for (i, (c, fit)) in channels.iter().zip(fits.iter_mut()).enumerate() {
        // Per block: Σx², Σxy.
        let mut blocks: Vec<(f64, f64)> = Vec::new();
        let mut count = 0usize;
        for (rec, w) in dynamics.iter().zip(omega) {
            if rec.rate_channels() != r || w.len() != rec.len() {
                continue;
            }
            let size = w.len().div_ceil(GAIN_BLOCKS).max(1);
            for chunk in (0..w.len()).collect::<Vec<_>>().chunks(size) {
                let (mut sxx, mut sxy) = (0.0, 0.0);
                for &s in chunk {
                    let raw = rec.rates()[s * r + i];
                    if c.clipped(raw) {
                        continue;
                    }
                    let x = c.direction.dot(&w[s]);
                    sxx += x * x;
                    sxy += x * (raw - fit.offset);
                    count += 1;
                }
                if sxx > 0.0 {
                    blocks.push((sxx, sxy));
                }
            }
        }
        let sxx: f64 = blocks.iter().map(|b| b.0).sum();
        let sxy: f64 = blocks.iter().map(|b| b.1).sum();
        if blocks.len() < 2 || sxx < count as f64 {
            continue;
        }
        let g = sxy / sxx;
        let m = blocks.len() as f64;
        let spread: f64 = blocks.iter().map(|(bx, by)| (by - g * bx).powi(2)).sum();
        fit.gain = g;
        fit.gain_std =
            (spread * m / (m - 1.0) / (sxx * sxx) + (g * omega_scale_std).powi(2)).sqrt();
    }
}

/// Blocks of consecutive samples per record whose gains' spread gives a gain's standard
/// deviation.
const GAIN_BLOCKS: usize = 20;

/// The geometry's rate channels with the fitted offsets and gains and, where the offset was
/// measured, its standard deviation as the bias prior `bias_sd` (the accelerometers as they
/// are), and the report of each channel (offset in the array's `rate_unit`).
pub(super) fn apply(
    geometry: &ArrayGeometry,
    fits: &[RateFit],
) -> (Vec<RateChannel>, Vec<ChannelReport>) {
    let scale = geometry.rate_scale();
    let mut channels = geometry.rate_channels().to_vec();
    let mut report = Vec::with_capacity(channels.len());
    for (c, f) in channels.iter_mut().zip(fits) {
        c.offset = f.offset;
        // What is left unknown of the bias after calibration is the offset's uncertainty:
        // the array file's `bias_sd` (FORMATS.md "Rate-sensor bias").
        if f.offset_std.is_finite() && f.offset_std > 0.0 {
            c.bias_sd = f.offset_std;
        }
        if f.gain.is_finite() && f.gain > 0.0 {
            c.gain = f.gain;
        }
        report.push(ChannelReport {
            column: c.column.clone(),
            gain: c.gain,
            gain_std: known(f.gain_std),
            offset: f.offset / scale,
            offset_std: known(f.offset_std / scale),
        });
    }
    (channels, report)
}

/// What the rate fits left undetermined, one sentence each.
pub(super) fn undetermined(channels: &[RateChannel], fits: &[RateFit]) -> Vec<String> {
    let missing = |std: fn(&RateFit) -> f64, what: &str, why: &str| {
        let cols: Vec<&str> = channels
            .iter()
            .zip(fits)
            .filter(|(_, f)| std(f).is_nan())
            .map(|(c, _)| c.column.as_str())
            .collect();
        (!cols.is_empty()).then(|| format!("rate {what} of {} ({why})", cols.join(", ")))
    };
    [
        missing(
            |f| f.offset_std,
            "offsets",
            "need rest poses: ω = 0 at rest",
        ),
        missing(
            |f| f.gain_std,
            "gains",
            "need records turning about their axes, read by an array that determines α",
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}
