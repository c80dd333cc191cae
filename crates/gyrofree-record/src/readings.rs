//! A record of channel readings: the one type the simulator produces, the readers fill and the
//! pipeline consumes.

use std::path::{Path, PathBuf};

/// Channel readings of an array over a record, in SI units (m/s²): `K` values per sample,
/// sample-major. The layout (values = samples × channels) is checked by the constructor and
/// cannot be broken afterwards: the fields are private, the values can be changed in place only.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Readings {
    /// Sample times, s.
    t: Vec<f64>,
    /// Readings, sample-major: `values[s·K + k]` is channel `k` of sample `s`, m/s².
    values: Vec<f64>,
    /// Channels per sample, K.
    channels: usize,
    /// The file the record was read from (`None` for a record made in memory), so that errors
    /// about the record name it.
    source: Option<PathBuf>,
    /// The line of the source file each sample was read from (empty for a record made in
    /// memory), so that errors about a sample name its line.
    lines: LineMap,
    /// Angular-rate readings, sample-major (`rates[s·R + r]`), rad/s: empty for an
    /// accelerometer-only record.
    rates: Vec<f64>,
    /// Rate channels per sample, R.
    rate_channels: usize,
    /// The SAE J211 classes (Hz) the accelerometer channels were filtered with before these
    /// readings, in order (empty: as recorded).
    filters: Vec<f64>,
    /// What the reader noticed about the record (a warning each).
    notes: Vec<String>,
}

/// Readings whose count is not samples × channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "{values} readings for {samples} samples of {channels} channels (expected samples × channels)"
)]
pub struct LayoutError {
    /// Samples (times).
    pub samples: usize,
    /// Channels per sample.
    pub channels: usize,
    /// Values given.
    pub values: usize,
}

/// The line of a file each sample of a record came from, stored as the points where the
/// numbering jumps (comment or blank lines between rows), so a file without such lines costs
/// one entry whatever its length.
///
/// # Examples
/// ```
/// use gyrofree_record::LineMap;
/// let mut m = LineMap::default();
/// for (sample, line) in [(0, 2), (1, 3), (2, 5), (3, 6)] {
///     m.push(sample, line);
/// }
/// assert_eq!(m.line(1), Some(3));
/// assert_eq!(m.line(3), Some(6));
/// assert_eq!(LineMap::default().line(0), None);
/// ```
#[derive(Debug, PartialEq, Eq, Default)]
pub struct LineMap {
    /// `(sample, line)` where the numbering starts or jumps, samples increasing.
    jumps: Vec<(usize, usize)>,
}

impl Clone for LineMap {
    fn clone(&self) -> Self {
        Self {
            jumps: self.jumps.clone(),
        }
    }

    /// Reuses this map's memory (a reused pipeline output allocates nothing).
    fn clone_from(&mut self, other: &Self) {
        self.jumps.clone_from(&other.jumps);
    }
}

impl LineMap {
    /// Records that `sample` (pushed in increasing order) came from `line`.
    pub fn push(&mut self, sample: usize, line: usize) {
        match self.jumps.last() {
            Some(&(s, l)) if line == l + (sample - s) => {}
            _ => self.jumps.push((sample, line)),
        }
    }

    /// Appends `other`'s samples as samples `sample_offset + s` on lines `line_offset + l`.
    pub fn extend_shifted(&mut self, other: &Self, sample_offset: usize, line_offset: usize) {
        for &(s, l) in &other.jumps {
            self.push(sample_offset + s, line_offset + l);
        }
    }

    /// The line of `sample`, when the record came from a file.
    #[must_use]
    pub fn line(&self, sample: usize) -> Option<usize> {
        let i = self.jumps.partition_point(|&(s, _)| s <= sample);
        let (s, l) = *self.jumps.get(i.checked_sub(1)?)?;
        Some(l + (sample - s))
    }

    /// `true` when no line is known (a record made in memory).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.jumps.is_empty()
    }

    /// `"line N"` for a sample read from a file, else `"sample N"` (1-based), for messages.
    #[must_use]
    pub fn describe(&self, sample: usize) -> String {
        self.line(sample)
            .map_or_else(|| format!("sample {}", sample + 1), |l| format!("line {l}"))
    }
}

impl Readings {
    /// A record made in memory (no source file): times `t` (s), `values` sample-major
    /// (`values[s·K + k]`, m/s²), `channels` = K.
    ///
    /// # Errors
    /// [`LayoutError`] when `values` does not hold `t.len() × channels` readings.
    ///
    /// # Examples
    /// ```
    /// use gyrofree_record::Readings;
    /// let r = Readings::new(vec![0.0, 0.1], vec![1.0, 2.0, 3.0, 4.0], 2).unwrap();
    /// assert_eq!(r.sample(1), &[3.0, 4.0]);
    /// assert!(Readings::new(vec![0.0, 0.1], vec![1.0, 2.0, 3.0], 2).is_err());
    /// ```
    pub fn new(t: Vec<f64>, values: Vec<f64>, channels: usize) -> Result<Self, LayoutError> {
        if t.len().checked_mul(channels) != Some(values.len()) {
            return Err(LayoutError {
                samples: t.len(),
                channels,
                values: values.len(),
            });
        }
        Ok(Self {
            t,
            values,
            channels,
            source: None,
            lines: LineMap::default(),
            rates: Vec::new(),
            rate_channels: 0,
            filters: Vec::new(),
            notes: Vec::new(),
        })
    }

    /// What the reader noticed about the record, one warning each (the reconstruction passes
    /// them on with its own).
    #[must_use]
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Adds a warning about the record.
    pub fn push_note(&mut self, note: String) {
        self.notes.push(note);
    }

    /// The SAE J211 channel frequency classes (Hz) the accelerometer channels were filtered
    /// with before these readings, in the order applied (empty: the channels are as recorded).
    /// The reconstruction models their noise and the filtered motion with them.
    #[must_use]
    pub fn filters(&self) -> &[f64] {
        &self.filters
    }

    /// Declares that the accelerometer channels were (further) filtered with class `cfc` (Hz):
    /// appended to [`Readings::filters`].
    pub fn push_filter(&mut self, cfc: f64) {
        self.filters.push(cfc);
    }

    /// Replaces what [`Readings::filters`] says (a user's declaration over the file's).
    pub fn set_filters(&mut self, classes: Vec<f64>) {
        self.filters = classes;
    }

    /// The same record with angular-rate readings: `rate_channels` values per sample,
    /// sample-major, rad/s (the gyroscope channels of an array, after its accelerometers).
    ///
    /// # Errors
    /// [`LayoutError`] when `rates` does not hold samples × `rate_channels` readings.
    pub fn with_rates(
        mut self,
        rates: Vec<f64>,
        rate_channels: usize,
    ) -> Result<Self, LayoutError> {
        if self.t.len().checked_mul(rate_channels) != Some(rates.len()) {
            return Err(LayoutError {
                samples: self.t.len(),
                channels: rate_channels,
                values: rates.len(),
            });
        }
        self.rates = rates;
        self.rate_channels = rate_channels;
        Ok(self)
    }

    /// The angular-rate readings, sample-major (`rates[s·R + r]`), rad/s (empty without rate
    /// channels).
    #[must_use]
    pub fn rates(&self) -> &[f64] {
        &self.rates
    }

    /// The angular-rate readings, to change in place: the layout stays.
    pub fn rates_mut(&mut self) -> &mut [f64] {
        &mut self.rates
    }

    /// Rate channels per sample, R (0 for an accelerometer-only record).
    #[must_use]
    pub fn rate_channels(&self) -> usize {
        self.rate_channels
    }

    /// The angular-rate readings moved out (the record keeps none).
    #[must_use]
    pub fn take_rates(&mut self) -> Vec<f64> {
        self.rate_channels = 0;
        std::mem::take(&mut self.rates)
    }

    /// The same record as read from the file `source`, sample `s` from line `lines.line(s)`.
    #[must_use]
    pub fn from_file(mut self, source: PathBuf, lines: LineMap) -> Self {
        self.source = Some(source);
        self.lines = lines;
        self
    }

    /// Sample times, s.
    #[must_use]
    pub fn t(&self) -> &[f64] {
        &self.t
    }

    /// The readings, sample-major (`values[s·K + k]`), m/s².
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The readings, to change in place (calibration, filtering): the layout stays.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Channels per sample, K.
    #[must_use]
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The file the record was read from (`None` for a record made in memory).
    #[must_use]
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// The line of the source file of each sample (empty for a record made in memory).
    #[must_use]
    pub fn lines(&self) -> &LineMap {
        &self.lines
    }

    /// The parts, moved out: times, values, source, lines (the pipeline takes a record by value
    /// and frees its readings early).
    #[must_use]
    pub fn into_parts(self) -> (Vec<f64>, Vec<f64>, Option<PathBuf>, LineMap) {
        (self.t, self.values, self.source, self.lines)
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when there is no sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The readings of sample `s` (K values).
    ///
    /// # Panics
    /// When `s` is out of range.
    #[must_use]
    pub fn sample(&self, s: usize) -> &[f64] {
        &self.values[s * self.channels..(s + 1) * self.channels]
    }
}
