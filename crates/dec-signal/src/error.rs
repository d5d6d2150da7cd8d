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
    /// Too few whole cycles to drop the transient ones and average.
    #[error("the recording holds {cycles} whole cycle(s) of {cycle} s; at least {needed} are needed ({skipped} skipped as transient, at least 2 averaged)")]
    TooFewCycles {
        /// Cycles skipped at the start.
        skipped: usize,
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
    /// A column position that is not a whole number from 1.
    #[error("the {role} column '{text}': column positions count from 1")]
    BadColumnPosition {
        /// The quantity (time, tilt, sway).
        role: &'static str,
        /// The text given.
        text: String,
    },
    /// A column position beyond the last field of the first row.
    #[error("recording has no column at position {position} (its first row has {width} fields)")]
    PositionPastEnd {
        /// The 1-based position asked for.
        position: usize,
        /// Fields in the first row.
        width: usize,
    },
    /// A name that two header fields carry.
    #[error("recording has 2 columns named '{name}' (columns {first} and {second}); give the one meant by its position")]
    AmbiguousColumn {
        /// The name.
        name: String,
        /// The first 1-based position.
        first: usize,
        /// The second.
        second: usize,
    },
    /// One column asked for as two quantities.
    #[error("column '{column}' is given for both the {first} and the {second}")]
    DuplicateColumn {
        /// The column.
        column: String,
        /// The first quantity.
        first: &'static str,
        /// The second.
        second: &'static str,
    },
    /// Neither a time column nor a rate.
    #[error("no time column and no sampling rate: name the time column or give the rate")]
    NoTime,
    /// A quantity the computation needs was left out of the column list.
    #[error("no {role} column is read (its name in the column list is empty)")]
    AbsentColumn {
        /// The quantity.
        role: &'static str,
    },
    /// More lines to skip than the file has.
    #[error("recording: cannot skip {skip} lines, the file has {lines}")]
    SkipPastEnd {
        /// Lines to skip.
        skip: usize,
        /// Lines in the file.
        lines: usize,
    },
    /// A number written with a decimal comma while the decimal mark is a point.
    #[error("recording line {line}, column '{column}': '{text}' is not a number with a decimal point (a decimal comma? set the decimal mark to ',')")]
    DecimalComma {
        /// The 1-based line of the file.
        line: u64,
        /// The column's name.
        column: String,
        /// The text found.
        text: String,
    },
    /// An error in the separate tilt file.
    #[error("tilt file: {0}")]
    InTiltFile(Box<SignalError>),
    /// A tilt column named in the recording while the tilt comes from its own file.
    #[error("the tilt comes from the tilt file, so the recording's tilt column must be empty (given '{column}')")]
    TiltTwice {
        /// The column named.
        column: String,
    },
    /// A comma as both delimiter and decimal mark.
    #[error("a decimal comma needs another delimiter than the comma (';', tab or whitespace)")]
    CommaTwice,
    /// A header unit of the time column that is not a time unit.
    #[error("the unit '{unit}' of column '{header}' is not a time unit (s, ms, us)")]
    NotATimeUnit {
        /// The header field.
        header: String,
        /// The unit found.
        unit: String,
    },
    /// A given time unit that contradicts the time column's header.
    #[error("the time unit {given} contradicts the header '{header}', which says {}", crate::lab_format::split_unit(header).1.unwrap_or(""))]
    TimeUnitConflict {
        /// The header field.
        header: String,
        /// The unit given.
        given: crate::lab_format::TimeUnit,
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
