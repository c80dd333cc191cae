//! What a run takes: the record checked against the array (channels, layout, enough samples)
//! and its raw readings calibrated — the array's gains and offsets applied once, here, as a run
//! starts (the readers return raw readings).

use super::Pipeline;
use crate::Error;
use gyrofree_record::Readings;
use std::borrow::Cow;

impl Pipeline {
    /// A borrowed record's accelerometer readings as the chain takes them: the array's gains
    /// and offsets applied, into `buffer`, when it has some ([`Factored::calibrates`]);
    /// the readings themselves otherwise.
    pub(crate) fn calibrated<'a>(
        &self,
        values: &'a [f64],
        buffer: &'a mut Vec<f64>,
    ) -> Cow<'a, [f64]> {
        if !self.array.calibrates.0 {
            return Cow::Borrowed(values);
        }
        buffer.clear();
        buffer.extend_from_slice(values);
        self.array.geometry.calibrate_readings(buffer);
        Cow::Borrowed(buffer)
    }

    /// The same pipeline for readings already calibrated (the isolation's, on a run's rows).
    pub(super) fn on_calibrated_readings(mut self) -> Self {
        self.array.calibrates = (false, false);
        self
    }

    /// A record against the array: its channels, their layout and enough samples for the
    /// method, then its rate channels.
    pub(super) fn check_input(&self, readings: &Readings) -> Result<(), Error> {
        self.check_layout(readings.channels(), readings.len(), readings.values().len())?;
        self.check_rates(
            readings.rate_channels(),
            readings.len(),
            readings.rates().len(),
        )
    }

    /// The rate channels of a record against the array's.
    pub(super) fn check_rates(
        &self,
        channels: usize,
        samples: usize,
        values: usize,
    ) -> Result<(), Error> {
        let r = self.rate_channels();
        // A record without any rate readings is taken as rates = 0 only when the array has none.
        if channels != r && !(r == 0 && values == 0) {
            return Err(Error::RateChannelCount {
                path: None,
                expected: r,
                found: channels,
            });
        }
        if values != samples * r {
            return Err(Error::Layout {
                path: None,
                values,
                samples,
                channels: r,
            });
        }
        Ok(())
    }

    /// Channels, samples × channels = values, and enough samples for the method.
    pub(super) fn check_layout(
        &self,
        channels: usize,
        samples: usize,
        values: usize,
    ) -> Result<(), Error> {
        let k = self.array.accel_channels;
        if channels != k {
            return Err(Error::ChannelCount {
                path: None,
                expected: k,
                found: channels,
            });
        }
        if values != samples * k {
            return Err(Error::Layout {
                path: None,
                values,
                samples,
                channels: k,
            });
        }
        let method = self.options.method;
        if samples < method.min_samples() {
            return Err(Error::TooFewSamples {
                path: None,
                method,
                needed: method.min_samples(),
                found: samples,
            });
        }
        Ok(())
    }
}
