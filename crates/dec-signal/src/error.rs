//! The typed errors of the signal-processing library. Every message names the field,
//! column or row at fault, so that a command-line front end can print it as it is.

use thiserror::Error;

/// Everything the signal-processing functions refuse.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A number outside its allowed range (or not finite).
    #[error("{field} must be {expected}, got {value:?}")]
    InvalidValue {
        /// The field or argument at fault.
        field: String,
        /// What it must be, e.g. "a positive finite number".
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// Lists that must have equal lengths do not.
    #[error("{first} has {first_len} entries but {second} has {second_len}")]
    LengthMismatch {
        /// The first list.
        first: &'static str,
        /// Its length.
        first_len: usize,
        /// The second list.
        second: &'static str,
        /// Its length.
        second_len: usize,
    },
    /// A list that must not be empty is.
    #[error("{0} is empty")]
    Empty(&'static str),
    /// A sine component's frequency is not a whole harmonic of the stated cycle.
    #[error("frequency {frequency_hz} Hz is not a whole harmonic of the {cycle} s cycle")]
    NotHarmonic {
        /// The component's frequency, Hz.
        frequency_hz: f64,
        /// The cycle, s.
        cycle: f64,
    },
    /// A bin list is malformed or reaches past the harmonics available.
    #[error("bins: {0}")]
    Bins(String),
    /// The CSV text itself is malformed.
    #[error("recording line {line}: {message}")]
    Csv {
        /// The 1-based line of the file.
        line: u64,
        /// The parser's message.
        message: String,
    },
    /// A column named by the caller is not in the header.
    #[error("recording has no column '{name}' (its columns: {available})")]
    MissingColumn {
        /// The column asked for.
        name: String,
        /// The header's columns, comma-separated.
        available: String,
    },
    /// A field does not parse as a number.
    #[error("recording line {line}, column '{column}': '{text}' is not a number")]
    BadNumber {
        /// The 1-based line of the file.
        line: u64,
        /// The column's name.
        column: String,
        /// The text found.
        text: String,
    },
    /// The recording has no data rows, or fewer than two.
    #[error("recording has {0} data rows; it needs at least 2")]
    TooFewRows(usize),
    /// Time does not strictly increase.
    #[error("recording line {line}: time {time} s does not increase (previous row {previous} s)")]
    TimeNotIncreasing {
        /// The 1-based line of the file.
        line: u64,
        /// The time found.
        time: f64,
        /// The previous row's time.
        previous: f64,
    },
    /// A time stamp is missing or not finite.
    #[error("recording line {line}: time is missing or not finite")]
    BadTime {
        /// The 1-based line of the file.
        line: u64,
    },
    /// A missing value (empty or NaN) where gaps are refused.
    #[error("recording line {line}, column '{column}': missing value (NaN or empty); interpolate gaps explicitly if that is intended")]
    Gap {
        /// The 1-based line of the file.
        line: u64,
        /// The column's name.
        column: String,
    },
    /// A gap at the start or end of the recording, which interpolation cannot fill.
    #[error("recording line {line}, column '{column}': missing value at the edge of the recording cannot be interpolated")]
    GapAtEdge {
        /// The 1-based line of the file.
        line: u64,
        /// The column's name.
        column: String,
    },
    /// The sampling interval varies more than the tolerance allows.
    #[error("recording line {line}: sampling interval {step} s differs from the mean {mean_step} s by more than {tolerance_percent}%; resample onto a uniform grid")]
    Jitter {
        /// The 1-based line of the file where the interval ends.
        line: u64,
        /// The interval found, s.
        step: f64,
        /// The mean interval, s.
        mean_step: f64,
        /// The tolerance, percent of the mean interval.
        tolerance_percent: f64,
    },
    /// The stimulus cycle is not a whole number of samples.
    #[error("the {cycle} s cycle is {samples} samples at {rate} Hz, not a whole number; resample at a rate that makes it whole")]
    CycleNotWhole {
        /// The cycle, s.
        cycle: f64,
        /// The rate, Hz.
        rate: f64,
        /// cycle × rate.
        samples: f64,
    },
    /// The stimulus cycle is longer than the recording.
    #[error("the stimulus cycle of {cycle} s is longer than the recording ({duration} s)")]
    CycleLongerThanRecording {
        /// The cycle, s.
        cycle: f64,
        /// The recording's duration, s.
        duration: f64,
    },
    /// Too few whole cycles to drop the transient one and average.
    #[error("the recording holds {cycles} whole cycle(s) of {cycle} s; at least {needed} are needed (the first is dropped as transient, the rest averaged)")]
    TooFewCycles {
        /// Whole cycles in the recording.
        cycles: usize,
        /// The cycle, s.
        cycle: f64,
        /// The minimum.
        needed: usize,
    },
    /// No stimulus harmonic carries energy below the frequency limit.
    #[error("no stimulus harmonic with energy at or below {max_frequency_hz} Hz")]
    NoHarmonics {
        /// The limit, Hz.
        max_frequency_hz: f64,
    },
    /// A harmonic at or beyond the Nyquist frequency of the sampling.
    #[error("harmonic {harmonic} of the cycle ({frequency_hz} Hz) is at or above the Nyquist frequency {nyquist_hz} Hz")]
    AboveNyquist {
        /// The harmonic number k.
        harmonic: usize,
        /// Its frequency, Hz.
        frequency_hz: f64,
        /// rate / 2, Hz.
        nyquist_hz: f64,
    },
}

/// `value` if it is finite and satisfies `ok`, else [`SignalError::InvalidValue`].
pub(crate) fn check(
    field: &str,
    value: f64,
    expected: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<f64, SignalError> {
    if value.is_finite() && ok(value) {
        Ok(value)
    } else {
        Err(SignalError::InvalidValue {
            field: field.to_string(),
            expected,
            value,
        })
    }
}

/// A positive finite number.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64, SignalError> {
    check(field, value, "a positive finite number", |v| v > 0.0)
}
