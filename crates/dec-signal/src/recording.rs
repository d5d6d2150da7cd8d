//! A lab's recording: time, support tilt and body sway, read from CSV text, its gaps
//! refused or interpolated, its sampling checked for uniformity or resampled.

use serde::{Deserialize, Serialize};

use crate::error::{positive, SignalError};
use crate::lab_columns::read_columns;
use crate::lab_format::{ColumnRef, Columns, Layout, ReadOptions};

/// Default tolerance on the sampling interval: 0.1% of the mean interval.
pub const DEFAULT_JITTER_TOLERANCE: f64 = 1e-3;

/// The most samples a resampled recording may have (10⁸: 28 h at 1 kHz).
pub const MAX_RESAMPLED: usize = 100_000_000;

/// The three columns of a recording, by header name.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ColumnNames {
    /// The time column, s.
    pub time: String,
    /// The support-tilt column.
    pub tilt: String,
    /// The body-sway column.
    pub sway: String,
}

impl Default for ColumnNames {
    fn default() -> Self {
        Self {
            time: "t".to_string(),
            tilt: "tilt".to_string(),
            sway: "sway".to_string(),
        }
    }
}

/// What to do with missing values (empty fields or NaN) in the tilt and sway columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GapPolicy {
    /// Refuse the recording, naming the first missing value.
    Refuse,
    /// Fill each gap by linear interpolation in time between its neighbours (a gap at either
    /// end is refused).
    Interpolate,
}

/// Time, tilt and sway samples (units as recorded; the caller converts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// t_i, s, strictly increasing.
    pub time: Vec<f64>,
    /// Support tilt α_FS(t_i).
    pub tilt: Vec<f64>,
    /// Body sway α_BS(t_i).
    pub sway: Vec<f64>,
    /// The 1-based file line of each row (for messages), if read from a file.
    #[serde(skip)]
    pub lines: Vec<u64>,
    /// How many missing values were filled by interpolation.
    pub gaps_filled: usize,
    /// How the text was read (delimiter, header, time unit and source, warnings).
    #[serde(default)]
    pub layout: Layout,
}

/// Uniform sampling found or made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sampling {
    /// The rate, Hz.
    pub rate: f64,
    /// The largest deviation of an interval from the mean interval, relative to the mean.
    pub max_jitter: f64,
    /// Whether the samples were interpolated onto a uniform grid.
    pub resampled: bool,
}

impl Recording {
    /// Parses CSV text with a header row naming the columns; other columns are ignored.
    /// Time must be finite and strictly increasing; missing tilt or sway values (empty or
    /// NaN) are refused or interpolated according to `gaps`. The delimiter is sniffed
    /// ([`Recording::read`] with the default [`ReadOptions`]).
    pub fn from_csv_str(
        text: &str,
        columns: &ColumnNames,
        gaps: GapPolicy,
    ) -> Result<Self, SignalError> {
        Self::read(text, columns, &ReadOptions::default(), gaps)
    }

    /// Reads a recording in any of the layouts of [`crate::lab_format`]: `columns` names
    /// the time, tilt and sway columns by header name or 1-based position (an empty time
    /// name with `options.rate`: row i at i / rate); `options` the delimiter, decimal
    /// mark, lines to skip, time unit and rate. What was found is in the result's
    /// `layout`. The tilt and sway must both be read (see `lab_columns::read_columns` for files
    /// without one of them).
    pub fn read(
        text: &str,
        columns: &ColumnNames,
        options: &ReadOptions,
        gaps: GapPolicy,
    ) -> Result<Self, SignalError> {
        Self::parse_csv(text, columns, options, gaps, true)
    }

    /// [`Recording::read`], with the line splitter of `csv_lines` tried first if
    /// `plain_first` (the tests compare both routes).
    fn parse_csv(
        text: &str,
        columns: &ColumnNames,
        options: &ReadOptions,
        gaps: GapPolicy,
        plain_first: bool,
    ) -> Result<Self, SignalError> {
        let time = ColumnRef::parse("time", &columns.time)?;
        let tilt = ColumnRef::parse("tilt", &columns.tilt)?;
        let sway = ColumnRef::parse("sway", &columns.sway)?;
        for (role, r) in [("tilt", &tilt), ("sway", &sway)] {
            if *r == ColumnRef::Absent {
                return Err(SignalError::AbsentColumn { role });
            }
        }
        let read = read_columns(
            text,
            &["time", "tilt", "sway"],
            &time,
            &[tilt, sway],
            options,
            gaps == GapPolicy::Refuse,
            plain_first,
        )?;
        Self::from_columns(read)
    }

    /// The recording of columns read by [`read_columns`] (time, tilt, sway), its gaps
    /// filled.
    pub(crate) fn from_columns(read: Columns) -> Result<Self, SignalError> {
        let mut values = read.values.into_iter();
        let (Some(Some(tilt)), Some(Some(sway))) = (values.next(), values.next()) else {
            return Err(SignalError::AbsentColumn { role: "tilt" });
        };
        let names = ColumnNames {
            time: String::new(),
            tilt: read.names[0].clone(),
            sway: read.names[1].clone(),
        };
        let rec = Recording {
            time: read.time,
            tilt,
            sway,
            lines: read.lines,
            gaps_filled: 0,
            layout: read.layout,
        };
        rec.finish(&names)
    }

    /// Appends one row of values (NaN a missing value) with the checks of the text
    /// reader, in its order (time, then infinite values, then gaps).
    fn push_values(
        &mut self,
        line: u64,
        [t, tilt, sway]: [f64; 3],
        columns: &ColumnNames,
        gaps: GapPolicy,
    ) -> Result<(), SignalError> {
        self.check_time(line, t)?;
        self.push_checked(line, [t, tilt, sway], columns, gaps)
    }

    /// Refuses a non-finite time or one not above the previous row's.
    fn check_time(&self, line: u64, t: f64) -> Result<(), SignalError> {
        check_row_time(self.time.last().copied(), line, t)
    }

    /// Appends a row whose time is checked, refusing an infinite value and, under
    /// [`GapPolicy::Refuse`], a missing one.
    fn push_checked(
        &mut self,
        line: u64,
        [t, tilt, sway]: [f64; 3],
        columns: &ColumnNames,
        gaps: GapPolicy,
    ) -> Result<(), SignalError> {
        for (v, name) in [(tilt, &columns.tilt), (sway, &columns.sway)] {
            if v.is_infinite() {
                return Err(SignalError::BadNumber {
                    line,
                    column: name.clone(),
                    text: v.to_string(),
                });
            }
            if v.is_nan() && gaps == GapPolicy::Refuse {
                return Err(SignalError::Gap {
                    line,
                    column: name.clone(),
                });
            }
        }
        self.time.push(t);
        self.tilt.push(tilt);
        self.sway.push(sway);
        self.lines.push(line);
        Ok(())
    }

    /// A recording from sample arrays in which NaN marks a missing tilt or sway value (a
    /// gap), refused or filled by linear interpolation in time according to `gaps`: the
    /// recording [`Recording::from_csv_str`] reads from the CSV text `t,tilt,sway` of the
    /// same numbers with an empty field for each NaN, without the text. Row `i` is named
    /// as line `i + 2` of that file (the header is line 1), the columns `t`, `tilt` and
    /// `sway`. Refused: unequal lengths, a non-finite or non-increasing time, an
    /// infinite value, fewer than two rows, a gap under [`GapPolicy::Refuse`] and, under
    /// [`GapPolicy::Interpolate`], a gap at either end.
    ///
    /// ```
    /// use dec_signal::recording::{GapPolicy, Recording};
    ///
    /// let time = vec![0.0, 0.5, 1.0, 2.0];
    /// let tilt = vec![0.0, f64::NAN, 2.0, 4.0];
    /// let sway = vec![1.0, 1.0, 1.0, 1.0];
    /// let filled =
    ///     Recording::from_samples(time, tilt, sway, GapPolicy::Interpolate).expect("inner gap");
    /// assert_eq!(filled.tilt, vec![0.0, 1.0, 2.0, 4.0]);
    /// assert_eq!(filled.gaps_filled, 1);
    /// ```
    pub fn from_samples(
        time: Vec<f64>,
        tilt: Vec<f64>,
        sway: Vec<f64>,
        gaps: GapPolicy,
    ) -> Result<Self, SignalError> {
        for (name, len) in [("tilt", tilt.len()), ("sway", sway.len())] {
            if len != time.len() {
                return Err(SignalError::LengthMismatch {
                    first: "time",
                    first_len: time.len(),
                    second: name,
                    second_len: len,
                });
            }
        }
        let columns = ColumnNames::default();
        let mut rec = Recording {
            time: Vec::with_capacity(time.len()),
            tilt: Vec::with_capacity(time.len()),
            sway: Vec::with_capacity(time.len()),
            lines: Vec::with_capacity(time.len()),
            gaps_filled: 0,
            layout: Layout::default(),
        };
        for (line, ((&t, &a), &b)) in (2u64..).zip(time.iter().zip(&tilt).zip(&sway)) {
            rec.push_values(line, [t, a, b], &columns, gaps)?;
        }
        rec.finish(&columns)
    }

    /// The checks and gap filling after the last row: at least two rows, each column's
    /// gaps interpolated (none are left under [`GapPolicy::Refuse`]).
    fn finish(mut self, columns: &ColumnNames) -> Result<Self, SignalError> {
        if self.time.len() < 2 {
            return Err(SignalError::TooFewRows(self.time.len()));
        }
        let filled_tilt = fill_gaps(&self.time, &mut self.tilt, &self.lines, &columns.tilt)?;
        let filled_sway = fill_gaps(&self.time, &mut self.sway, &self.lines, &columns.sway)?;
        self.gaps_filled = filled_tilt + filled_sway;
        Ok(self)
    }

    /// A recording from vectors (validated: equal lengths >= 2, finite values, increasing time).
    pub fn new(time: Vec<f64>, tilt: Vec<f64>, sway: Vec<f64>) -> Result<Self, SignalError> {
        for (name, len) in [("tilt", tilt.len()), ("sway", sway.len())] {
            if len != time.len() {
                return Err(SignalError::LengthMismatch {
                    first: "time",
                    first_len: time.len(),
                    second: name,
                    second_len: len,
                });
            }
        }
        if time.len() < 2 {
            return Err(SignalError::TooFewRows(time.len()));
        }
        let lines: Vec<u64> = (2..2 + time.len() as u64).collect();
        for i in 0..time.len() {
            if !time[i].is_finite() {
                return Err(SignalError::BadTime { line: lines[i] });
            }
            if i > 0 && time[i] <= time[i - 1] {
                return Err(SignalError::TimeNotIncreasing {
                    line: lines[i],
                    time: time[i],
                    previous: time[i - 1],
                });
            }
            for (v, column) in [(tilt[i], "tilt"), (sway[i], "sway")] {
                if !v.is_finite() {
                    return Err(SignalError::Gap {
                        line: lines[i],
                        column: column.to_string(),
                    });
                }
            }
        }
        Ok(Self {
            time,
            tilt,
            sway,
            lines,
            gaps_filled: 0,
            layout: Layout::default(),
        })
    }

    /// A recording whose tilt is in a second file (a platform command or encoder file):
    /// `columns.tilt` must be empty; `tilt_columns` names the tilt file's time and tilt
    /// columns (`1`, `2` for a headerless two-column file). Both files are read with
    /// `options` except `skip_lines`, which applies to the recording only. With
    /// `options.rate` the files are aligned by sample (row i of each at i / rate; the
    /// shorter sets the length, and a difference in length is a warning); without it by
    /// time: the tilt is interpolated linearly at the recording's times, and recording
    /// rows outside the tilt file's time range are dropped (a warning says how many).
    /// Errors about the tilt file start with [`SignalError::InTiltFile`].
    pub fn read_with_tilt_file(
        text: &str,
        columns: &ColumnNames,
        tilt_text: &str,
        tilt_columns: [&str; 2],
        options: &ReadOptions,
        gaps: GapPolicy,
    ) -> Result<Self, SignalError> {
        let refuse = gaps == GapPolicy::Refuse;
        let main = read_time_and_sway(text, columns, options, gaps)?;
        let in_tilt_file = |e: SignalError| SignalError::InTiltFile(Box::new(e));
        let tilt_options = ReadOptions {
            skip_lines: 0,
            ..*options
        };
        let tilt_time = ColumnRef::parse("time", tilt_columns[0]).map_err(in_tilt_file)?;
        let tilt_ref = ColumnRef::parse("tilt", tilt_columns[1]).map_err(in_tilt_file)?;
        if tilt_ref == ColumnRef::Absent {
            return Err(in_tilt_file(SignalError::AbsentColumn { role: "tilt" }));
        }
        let platform = read_columns(
            tilt_text,
            &["time", "tilt"],
            &tilt_time,
            &[tilt_ref],
            &tilt_options,
            refuse,
            true,
        )
        .map_err(in_tilt_file)?;
        let mut layout = main.layout;
        let sway_name = main.names[0].clone();
        let tilt_name = format!("tilt file: {}", platform.names[0]);
        let sway_values = main.values.into_iter().next().flatten().unwrap_or_default();
        let tilt_values = platform
            .values
            .into_iter()
            .next()
            .flatten()
            .unwrap_or_default();
        let (time, tilt, sway, lines) = if options.rate.is_some() {
            let n = main.time.len().min(platform.time.len());
            if main.time.len() != platform.time.len() {
                layout.warnings.push(format!(
                    "the recording has {} rows and the tilt file {}: the first {n} of each are used",
                    main.time.len(),
                    platform.time.len()
                ));
            }
            (
                main.time[..n].to_vec(),
                tilt_values[..n].to_vec(),
                sway_values[..n].to_vec(),
                main.lines[..n].to_vec(),
            )
        } else {
            let (first, last) = match (platform.time.first(), platform.time.last()) {
                (Some(&a), Some(&b)) if platform.time.len() >= 2 => (a, b),
                _ => return Err(in_tilt_file(SignalError::TooFewRows(platform.time.len()))),
            };
            let mut time = Vec::with_capacity(main.time.len());
            let mut tilt = Vec::with_capacity(main.time.len());
            let mut sway = Vec::with_capacity(main.time.len());
            let mut lines = Vec::with_capacity(main.time.len());
            let mut j = 0;
            for (i, &t) in main.time.iter().enumerate() {
                if t < first || t > last {
                    continue;
                }
                while j + 2 < platform.time.len() && platform.time[j + 1] <= t {
                    j += 1;
                }
                let (t0, t1) = (platform.time[j], platform.time[j + 1]);
                let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                let (a, b) = (tilt_values[j], tilt_values[j + 1]);
                // A sample on the tilt file's own grid takes its value exactly.
                let value = if w == 0.0 {
                    a
                } else if w == 1.0 {
                    b
                } else {
                    a + w * (b - a)
                };
                time.push(t);
                tilt.push(value);
                sway.push(sway_values[i]);
                lines.push(main.lines[i]);
            }
            let dropped = main.time.len() - time.len();
            if dropped > 0 {
                layout.warnings.push(format!(
                    "{dropped} recording rows lie outside the tilt file's time range ({first} s to {last} s) and are not used"
                ));
            }
            (time, tilt, sway, lines)
        };
        let names = ColumnNames {
            time: String::new(),
            tilt: tilt_name,
            sway: sway_name,
        };
        Recording {
            time,
            tilt,
            sway,
            lines,
            gaps_filled: 0,
            layout,
        }
        .finish(&names)
    }

    /// A sway-only recording (time and sway columns; `columns.tilt` must be empty) whose
    /// tilt is known by construction: `tilt` maps the rows' times (s, after the rate and
    /// time-unit rules of [`Recording::read`]) to the tilt at each, in the recording's
    /// units (the ideal stimulus of a protocol whose trials store no tilt record).
    pub fn read_with_computed_tilt(
        text: &str,
        columns: &ColumnNames,
        options: &ReadOptions,
        gaps: GapPolicy,
        tilt: impl FnOnce(&[f64]) -> Vec<f64>,
    ) -> Result<Self, SignalError> {
        let main = read_time_and_sway(text, columns, options, gaps)?;
        let sway_name = main.names[0].clone();
        let sway_values = main.values.into_iter().next().flatten().unwrap_or_default();
        let tilt_values = tilt(&main.time);
        if tilt_values.len() != main.time.len() {
            return Err(SignalError::LengthMismatch {
                first: "the computed tilt",
                first_len: tilt_values.len(),
                second: "the recording's rows",
                second_len: main.time.len(),
            });
        }
        let names = ColumnNames {
            time: String::new(),
            tilt: "computed tilt".to_string(),
            sway: sway_name,
        };
        Recording {
            time: main.time,
            tilt: tilt_values,
            sway: sway_values,
            lines: main.lines,
            gaps_filled: 0,
            layout: main.layout,
        }
        .finish(&names)
    }

    /// The duration t_last − t_first, s.
    pub fn duration(&self) -> f64 {
        match (self.time.first(), self.time.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Checks the sampling is uniform: every interval within `tolerance` (relative) of the
    /// mean interval. Returns the rate 1/mean interval.
    pub fn check_uniform(&self, tolerance: f64) -> Result<Sampling, SignalError> {
        let n = self.time.len();
        if n < 2 {
            return Err(SignalError::TooFewRows(n));
        }
        let mean = self.duration() / (n - 1) as f64;
        let mut max_jitter: f64 = 0.0;
        for i in 1..n {
            let step = self.time[i] - self.time[i - 1];
            let jitter = (step - mean).abs() / mean;
            if jitter > tolerance {
                return Err(SignalError::Jitter {
                    line: self.lines.get(i).copied().unwrap_or(i as u64 + 2),
                    step,
                    mean_step: mean,
                    tolerance_percent: tolerance * 100.0,
                });
            }
            max_jitter = max_jitter.max(jitter);
        }
        Ok(Sampling {
            rate: 1.0 / mean,
            max_jitter,
            resampled: false,
        })
    }

    /// Linear interpolation onto t_first + i/rate, i = 0.. while within the recording.
    pub fn resample(&self, rate: f64) -> Result<(Recording, Sampling), SignalError> {
        positive("resample rate", rate)?;
        let n = self.time.len();
        if n < 2 {
            return Err(SignalError::TooFewRows(n));
        }
        let mean = self.duration() / (n - 1) as f64;
        let max_jitter = (1..n)
            .map(|i| ((self.time[i] - self.time[i - 1]) - mean).abs() / mean)
            .fold(0.0, f64::max);
        let count = (self.duration() * rate * (1.0 + 1e-12)).floor() + 1.0;
        if count.is_nan() || count > MAX_RESAMPLED as f64 {
            return Err(SignalError::InvalidValue {
                field: "resample rate".to_string(),
                expected: "a rate giving at most 10^8 samples",
                value: rate,
            });
        }
        let count = count as usize;
        let start = self.time[0];
        let mut time = Vec::with_capacity(count);
        let mut tilt = Vec::with_capacity(count);
        let mut sway = Vec::with_capacity(count);
        let mut j = 0;
        for i in 0..count {
            let t = (start + i as f64 / rate).min(self.time[n - 1]);
            while j + 2 < n && self.time[j + 1] <= t {
                j += 1;
            }
            let (t0, t1) = (self.time[j], self.time[j + 1]);
            let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
            time.push(start + i as f64 / rate);
            tilt.push(self.tilt[j] + w * (self.tilt[j + 1] - self.tilt[j]));
            sway.push(self.sway[j] + w * (self.sway[j + 1] - self.sway[j]));
        }
        let lines = (2..2 + count as u64).collect();
        Ok((
            Recording {
                time,
                tilt,
                sway,
                lines,
                gaps_filled: self.gaps_filled,
                layout: self.layout.clone(),
            },
            Sampling {
                rate,
                max_jitter,
                resampled: true,
            },
        ))
    }
}

/// Fills NaN runs by linear interpolation in time; returns how many were filled.
fn fill_gaps(
    time: &[f64],
    values: &mut [f64],
    lines: &[u64],
    column: &str,
) -> Result<usize, SignalError> {
    interpolate_gaps(time, values).map_err(|edge| SignalError::GapAtEdge {
        line: lines[edge.at],
        column: column.to_string(),
    })
}

/// A run of NaN that touches an end of a recording, where it cannot be interpolated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct EdgeGap {
    /// The run's first sample (0 at the start).
    pub at: usize,
    /// Whether the run is at the start (else at the end).
    pub start: bool,
}

/// Fills each run of NaN in `values` by linear interpolation in `time` between its
/// neighbours and returns how many were filled; the first run that touches an end is
/// refused (every reader of recordings: text and C3D).
pub(crate) fn interpolate_gaps(time: &[f64], values: &mut [f64]) -> Result<usize, EdgeGap> {
    let n = values.len();
    let mut filled = 0;
    let mut i = 0;
    while i < n {
        if !values[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && values[i].is_nan() {
            i += 1;
        }
        if start == 0 || i == n {
            return Err(EdgeGap {
                at: start,
                start: start == 0,
            });
        }
        let (t0, v0, t1, v1) = (time[start - 1], values[start - 1], time[i], values[i]);
        for k in start..i {
            values[k] = v0 + (v1 - v0) * (time[k] - t0) / (t1 - t0);
            filled += 1;
        }
    }
    Ok(filled)
}

/// Refuses a non-finite time `t` on `line`, or one not above the previous row's time
/// (for every reader of recordings: the CSV routes and `lab_format`).
pub(crate) fn check_row_time(previous: Option<f64>, line: u64, t: f64) -> Result<(), SignalError> {
    if !t.is_finite() {
        return Err(SignalError::BadTime { line });
    }
    if let Some(previous) = previous {
        if t <= previous {
            return Err(SignalError::TimeNotIncreasing {
                line,
                time: t,
                previous,
            });
        }
    }
    Ok(())
}

/// The time and sway columns of a recording whose tilt comes from elsewhere (a tilt file
/// or a computed tilt): `columns.tilt` must be empty and the sway named.
fn read_time_and_sway(
    text: &str,
    columns: &ColumnNames,
    options: &ReadOptions,
    gaps: GapPolicy,
) -> Result<Columns, SignalError> {
    let time = ColumnRef::parse("time", &columns.time)?;
    let sway = ColumnRef::parse("sway", &columns.sway)?;
    if ColumnRef::parse("tilt", &columns.tilt)? != ColumnRef::Absent {
        return Err(SignalError::TiltTwice {
            column: columns.tilt.clone(),
        });
    }
    if sway == ColumnRef::Absent {
        return Err(SignalError::AbsentColumn { role: "sway" });
    }
    read_columns(
        text,
        &["time", "sway"],
        &time,
        &[sway],
        options,
        gaps == GapPolicy::Refuse,
        true,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_columns_by_name_and_fills_gaps_on_request() {
        let text = "x,t,sway,tilt\n9,0,0.0,1\n9,1,NaN,2\n9,2,,3\n9,3,3.0,4\n";
        let cols = ColumnNames::default();
        let err = Recording::from_csv_str(text, &cols, GapPolicy::Refuse).unwrap_err();
        assert_eq!(
            err,
            SignalError::Gap {
                line: 3,
                column: "sway".to_string()
            }
        );
        let rec = Recording::from_csv_str(text, &cols, GapPolicy::Interpolate).expect("fills");
        assert_eq!(rec.sway, vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(rec.tilt, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(rec.gaps_filled, 2);
        let edge = "t,tilt,sway\n0,1,NaN\n1,2,3\n";
        assert!(matches!(
            Recording::from_csv_str(edge, &cols, GapPolicy::Interpolate),
            Err(SignalError::GapAtEdge { line: 2, .. })
        ));
    }

    /// The line splitter and the csv crate give the same recording or the same error, on
    /// plain files (where the splitter answers) and on the files it hands back.
    #[test]
    fn the_line_splitter_agrees_with_the_csv_crate() {
        let cols = ColumnNames::default();
        let texts = [
            "t,tilt,sway\n0,1,2\n1,3,4\n",
            "t,tilt,sway\r\n0,1,2\r\n1,3,4\r\n",
            "t,tilt,sway\n0,1,2\n1,3,4",
            " t , tilt ,sway\n 0 , 1 ,\t2 \n1,3,4\n",
            "x,sway,y,tilt,t,z\n9,2,9,1,0,9\n9,4,9,3,1,9\n",
            "t,tilt,sway\n0,1,2\n1,NaN,4\n2,5,6\n",
            "t,tilt,sway\n0,1,2\n1,,4\n2,5,6\n",
            "t,tilt,sway\n0,1,2\n1,inf,4\n",
            "t,tilt,sway\n0,1,2\n1,1e400,4\n",
            "t,tilt,sway\n0,1,2\nnan,1,4\n",
            "t,tilt,sway\n0,1,2\n0,1,2\n",
            "t,tilt,sway\n0,1,2\n1,x,2\n",
            "t,tilt,sway\n0,1,2\n1,1\n",
            "t,tilt,sway\n0,1,2\n1,1,2,3\n",
            "t,tilt,sway\n0,1,2\n\n1,3,4\n",
            "# comment\nt,tilt,sway\n0,1,2\n1,3,4\n",
            "t,tilt,sway\n0,1,2\n# comment\n1,3,4\n",
            "t,tilt,sway\n\"0\",1,2\n1,3,4\n",
            "t,tilt,sway\r0,1,2\r1,3,4\r",
            "t,tilt,sway\n0,1,2\n1,3,4\r5\n",
            "\u{feff}t,tilt,sway\n0,1,2\n1,3,4\n",
            "t,tilt,sway\n0,1,2\n1,3,\u{e9}\n",
            "t,tilt,sway\n0,+1.5e-3,.5\n1e-3,-0,1.\n",
            "t,tilt\n0,1\n1,2\n",
        ];
        for text in texts {
            // The csv crate numbers the rows of a `\r\n` file one line short (line 1 for
            // the first data row); the splitter gives the file's lines, those of the same
            // file with `\n` ends.
            let reference = text.replace("\r\n", "\n");
            for gaps in [GapPolicy::Refuse, GapPolicy::Interpolate] {
                let fast = Recording::parse_csv(text, &cols, &ReadOptions::default(), gaps, true);
                let csv =
                    Recording::parse_csv(&reference, &cols, &ReadOptions::default(), gaps, false);
                assert_eq!(fast, csv, "{text:?}");
            }
        }
    }

    use proptest::prelude::*;

    proptest::proptest! {
        /// Random plain rows (numbers, blanks, NaN, junk, ragged widths): both routes agree.
        #[test]
        fn the_routes_agree_on_random_rows(
            rows in proptest::collection::vec(
                proptest::collection::vec(
                    proptest::prop_oneof![
                        (-1e3f64..1e3).prop_map(|v| format!("{v}")),
                        proptest::strategy::Just(String::new()),
                        proptest::strategy::Just("NaN".to_string()),
                        proptest::strategy::Just(" 1 ".to_string()),
                        proptest::strategy::Just("z".to_string()),
                    ],
                    2..5,
                ),
                0..8,
            ),
            increasing in proptest::bool::ANY,
        ) {
            let mut text = String::from("t,tilt,sway\n");
            for (i, row) in rows.iter().enumerate() {
                let t = if increasing { i.to_string() } else { row[0].clone() };
                text.push_str(&t);
                for field in &row[1..] {
                    text.push(',');
                    text.push_str(field);
                }
                text.push('\n');
            }
            let cols = ColumnNames::default();
            for gaps in [GapPolicy::Refuse, GapPolicy::Interpolate] {
                let fast = Recording::parse_csv(&text, &cols, &ReadOptions::default(), gaps, true);
                let csv = Recording::parse_csv(&text, &cols, &ReadOptions::default(), gaps, false);
                prop_assert_eq!(fast, csv, "{:?}", text);
            }
        }
    }

    /// `values` as the CSV text `t,tilt,sway`: each number in its shortest round-trip
    /// form (parsing gives the same bits), NaN an empty field, ±inf `inf`/`-inf`.
    fn csv_of(time: &[f64], tilt: &[f64], sway: &[f64]) -> String {
        let field = |v: f64| {
            if v.is_nan() {
                String::new()
            } else {
                format!("{v:e}")
            }
        };
        let mut text = String::from("t,tilt,sway\n");
        for ((t, a), b) in time.iter().zip(tilt).zip(sway) {
            text.push_str(&format!("{},{},{}\n", field(*t), field(*a), field(*b)));
        }
        text
    }

    /// A linear signal with inner gaps at uneven times is filled with the line's values
    /// (closed form), and the gaps are counted per value.
    #[test]
    fn from_samples_fills_inner_gaps_on_the_line() {
        let time = vec![0.0, 0.1, 0.25, 0.7, 1.0, 1.5];
        let line = |t: f64| 0.5 - 2.0 * t;
        let mut tilt: Vec<f64> = time.iter().map(|&t| line(t)).collect();
        let mut sway = tilt.clone();
        tilt[1] = f64::NAN;
        sway[2] = f64::NAN;
        sway[3] = f64::NAN;
        let rec = Recording::from_samples(
            time.clone(),
            tilt.clone(),
            sway.clone(),
            GapPolicy::Interpolate,
        )
        .expect("inner gaps");
        assert_eq!(rec.gaps_filled, 3);
        for (i, &t) in time.iter().enumerate() {
            assert!((rec.tilt[i] - line(t)).abs() < 1e-15, "{i}");
            assert!((rec.sway[i] - line(t)).abs() < 1e-15, "{i}");
        }
        assert_eq!(rec.lines, vec![2, 3, 4, 5, 6, 7]);
        let refused = Recording::from_samples(time.clone(), tilt, sway.clone(), GapPolicy::Refuse);
        assert_eq!(
            refused,
            Err(SignalError::Gap {
                line: 3,
                column: "tilt".to_string()
            })
        );
        // The last row (index 5, line 7) missing: the inner gap is filled, the end refused.
        let mut edge = sway;
        edge[5] = f64::NAN;
        assert_eq!(
            Recording::from_samples(time.clone(), time, edge, GapPolicy::Interpolate),
            Err(SignalError::GapAtEdge {
                line: 7,
                column: "sway".to_string()
            })
        );
    }

    proptest::proptest! {
        /// Structural: [`Recording::from_samples`] gives the recording, or the error, that
        /// the CSV reader gives for the same numbers written as text (NaN an empty field),
        /// on random rows with gaps, infinities, repeated or falling times and unequal
        /// lengths.
        #[test]
        fn from_samples_is_the_csv_reader_without_text(
            rows in proptest::collection::vec(
                proptest::collection::vec(
                    proptest::prop_oneof![
                        6 => -1e3f64..1e3,
                        1 => proptest::strategy::Just(f64::NAN),
                        1 => proptest::strategy::Just(f64::INFINITY),
                    ],
                    3,
                ),
                0..9,
            ),
            increasing in proptest::bool::ANY,
            short_sway in proptest::bool::ANY,
        ) {
            let time: Vec<f64> = rows
                .iter()
                .enumerate()
                .map(|(i, r)| if increasing { i as f64 * 0.01 } else { r[0] })
                .collect();
            let tilt: Vec<f64> = rows.iter().map(|r| r[1]).collect();
            let mut sway: Vec<f64> = rows.iter().map(|r| r[2]).collect();
            if short_sway && !sway.is_empty() {
                sway.pop();
                let e = Recording::from_samples(time, tilt, sway, GapPolicy::Interpolate);
                prop_assert!(matches!(e, Err(SignalError::LengthMismatch { second: "sway", .. })), "{:?}", e);
                return Ok(());
            }
            let text = csv_of(&time, &tilt, &sway);
            let cols = ColumnNames::default();
            for gaps in [GapPolicy::Refuse, GapPolicy::Interpolate] {
                let direct = Recording::from_samples(time.clone(), tilt.clone(), sway.clone(), gaps);
                let read = Recording::from_csv_str(&text, &cols, gaps);
                // NaN != NaN: compare the bits of the values.
                let bits = |r: &Result<Recording, SignalError>| r.clone().map(|r| {
                    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    (b(&r.time), b(&r.tilt), b(&r.sway), r.lines, r.gaps_filled)
                });
                prop_assert_eq!(bits(&direct), bits(&read), "{:?}", text);
            }
        }
    }

    #[test]
    fn refuses_bad_files() {
        let cols = ColumnNames::default();
        let cases = [
            ("", "no column"),
            ("t,tilt,sway\n", "2"),
            ("t,tilt,sway\n0,1,2\n", "2"),
            ("time,tilt,sway\n0,1,2\n1,1,2\n", "no column 't'"),
            ("t,tilt,sway\n0,1,2\n0,1,2\n", "does not increase"),
            ("t,tilt,sway\n0,1,2\n1,x,2\n", "'x' is not a number"),
            ("t,tilt,sway\n0,1,2\n1,1\n", "line 3"),
        ];
        for (text, needle) in cases {
            let err = Recording::from_csv_str(text, &cols, GapPolicy::Refuse)
                .expect_err(text)
                .to_string();
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }

    #[test]
    fn jitter_is_refused_and_resampling_interpolates() {
        let time = vec![0.0, 0.01, 0.02, 0.0315, 0.04];
        let tilt: Vec<f64> = time.iter().map(|t| 2.0 * t).collect();
        let rec = Recording::new(time, tilt.clone(), tilt).expect("valid");
        let err = rec.check_uniform(DEFAULT_JITTER_TOLERANCE).unwrap_err();
        assert!(matches!(err, SignalError::Jitter { line: 5, .. }), "{err}");
        let (uniform, sampling) = rec.resample(100.0).expect("resamples");
        assert_eq!(uniform.time.len(), 5);
        assert!(sampling.resampled && sampling.max_jitter > 0.1);
        for (t, v) in uniform.time.iter().zip(&uniform.tilt) {
            assert!((v - 2.0 * t).abs() < 1e-15);
        }
        assert!(uniform.check_uniform(1e-9).is_ok());
    }
}
