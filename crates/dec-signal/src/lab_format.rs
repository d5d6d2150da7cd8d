//! The text layouts labs export, read into columns: the delimiter sniffed or given
//! (`,` `;` tab or runs of whitespace), a decimal comma, metadata lines before the header
//! (a count to skip, and `#` comment lines), headerless files whose columns are named by
//! position, a column left out (an empty name), and the time unit (given, or from the
//! header: `time[ms]`, `t (us)`).
//!
//! The reading itself is in `lab_columns`: plain comma-separated files with a header go
//! through the line splitter of `csv_lines` (the 63 MB reader's fast path, also read in
//! blocks from a file by `recording_stream`); `;` and tab files, quoted fields and
//! ragged rows through the `csv` crate; whitespace-separated files are split by hand,
//! since the csv crate takes one delimiter byte and a run of blanks is not one.

use serde::{Deserialize, Serialize};

use crate::SignalError;

/// How the fields of a row are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Delimiter {
    /// Sniffed from the first rows (see [`sniff_delimiter`]).
    #[default]
    Auto,
    /// `,`.
    Comma,
    /// `;` (the usual choice with a decimal comma).
    Semicolon,
    /// A tab.
    Tab,
    /// One or more spaces or tabs (leading and trailing blanks ignored).
    Whitespace,
}

impl Delimiter {
    /// The delimiter's byte for the csv crate (none for whitespace or auto).
    pub(crate) fn byte(self) -> Option<u8> {
        match self {
            Self::Comma => Some(b','),
            Self::Semicolon => Some(b';'),
            Self::Tab => Some(b'\t'),
            Self::Auto | Self::Whitespace => None,
        }
    }
}

/// The decimal mark of the numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecimalMark {
    /// `1.5`.
    #[default]
    Point,
    /// `1,5` (the fields must then be separated by something else than a comma).
    Comma,
}

/// The unit of the time column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeUnit {
    /// Seconds.
    #[default]
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
}

impl TimeUnit {
    /// Units per second (the time in s is the value divided by this; a division, so that
    /// `10 ms` is `0.01 s` correctly rounded).
    pub fn per_second(self) -> f64 {
        match self {
            Self::S => 1.0,
            Self::Ms => 1e3,
            Self::Us => 1e6,
        }
    }

    /// Parses `s`, `ms`, `us` (also `sec`, `µs`, `μs`).
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim() {
            "s" | "sec" => Some(Self::S),
            "ms" => Some(Self::Ms),
            "us" | "µs" | "μs" => Some(Self::Us),
            _ => None,
        }
    }
}

impl std::fmt::Display for TimeUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::S => "s",
            Self::Ms => "ms",
            Self::Us => "us",
        })
    }
}

/// How to read a recording's text (every field has a default: a sniffed delimiter,
/// decimal point, no lines skipped, the time unit from the header or seconds, the time
/// from the time column).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReadOptions {
    /// The field delimiter.
    pub delimiter: Delimiter,
    /// The decimal mark.
    pub decimal: DecimalMark,
    /// Lines to drop before the header (metadata); `#` lines are dropped anywhere.
    pub skip_lines: usize,
    /// The time column's unit; `None`: the unit in its header (`time[ms]`), else s.
    pub time_unit: Option<TimeUnit>,
    /// The sampling rate, Hz: row i is at t = i / rate and a named time column is only
    /// compared with it (for a file whose time column is missing or wrong).
    pub rate: Option<f64>,
}

/// Which column of the file a quantity is in: by header name, by 1-based position, or
/// absent (an empty name).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnRef {
    /// A header name (matched exactly, or with a unit suffix `[..]`/`(..)` dropped).
    Name(String),
    /// A 0-based index (written 1-based).
    Position(usize),
    /// Not in the file.
    Absent,
}

impl ColumnRef {
    /// `""` is absent, a whole number from 1 a position, anything else a name.
    pub fn parse(role: &'static str, text: &str) -> Result<Self, SignalError> {
        let t = text.trim();
        if t.is_empty() {
            return Ok(Self::Absent);
        }
        if t.bytes().all(|b| b.is_ascii_digit()) {
            return match t.parse::<usize>() {
                Ok(p) if p >= 1 => Ok(Self::Position(p - 1)),
                _ => Err(SignalError::BadColumnPosition {
                    role,
                    text: t.to_string(),
                }),
            };
        }
        Ok(Self::Name(t.to_string()))
    }
}

/// What the reader found and did: reported with the recording.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(into = "LayoutOut", default)]
pub struct Layout {
    /// The delimiter used (sniffed or given).
    pub delimiter: Delimiter,
    /// The decimal mark used.
    pub decimal: DecimalMark,
    /// Whether the first row read was a header.
    pub header: bool,
    /// Lines dropped before the header.
    pub skipped_lines: usize,
    /// The time column's unit (if a time column was read).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_unit: Option<TimeUnit>,
    /// `column` (the time column) or `rate` (row i at i / rate).
    pub time_from: TimeSource,
    /// With a rate and a named time column: the time column's mean step, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_column_step: Option<f64>,
    /// What a user should know (a time column that disagrees with the rate, ...).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// For a C3D file: what was read from it (the text fields above then keep their
    /// defaults and are not written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c3d: Option<C3dSource>,
}

/// [`Layout`] as written: a C3D file's layout without the text fields.
#[derive(Serialize)]
struct LayoutOut {
    #[serde(skip_serializing_if = "Option::is_none")]
    delimiter: Option<Delimiter>,
    #[serde(skip_serializing_if = "Option::is_none")]
    decimal: Option<DecimalMark>,
    #[serde(skip_serializing_if = "Option::is_none")]
    header: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    skipped_lines: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_unit: Option<TimeUnit>,
    time_from: TimeSource,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_column_step: Option<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    c3d: Option<C3dSource>,
}

impl From<Layout> for LayoutOut {
    fn from(l: Layout) -> Self {
        let text = l.c3d.is_none();
        Self {
            delimiter: text.then_some(l.delimiter),
            decimal: text.then_some(l.decimal),
            header: text.then_some(l.header),
            skipped_lines: text.then_some(l.skipped_lines),
            time_unit: l.time_unit,
            time_from: l.time_from,
            time_column_step: l.time_column_step,
            warnings: l.warnings,
            c3d: l.c3d,
        }
    }
}

/// What a recording read from a C3D file is made of ([`crate::c3d`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct C3dSource {
    /// POINT:RATE, Hz (the marker frames).
    pub point_rate: f64,
    /// ANALOG:RATE, Hz.
    pub analog_rate: f64,
    /// The rate of the recording, Hz: the analog rate, or the point rate for a sway from
    /// markers.
    pub rate: f64,
    /// Where the tilt comes from.
    pub tilt: String,
    /// Where the sway comes from.
    pub sway: String,
    /// POINT:UNITS (the markers' length unit; empty for a file without markers).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub point_units: String,
    /// With markers: the mean distance from the ankle marker to the shoulder marker (or
    /// the centre of mass), m, when POINT:UNITS is m, cm or mm (a check of the labels).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub marker_distance_m: Option<f64>,
}

/// Where the sample times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeSource {
    /// The time column.
    #[default]
    Column,
    /// The given rate.
    Rate,
}

/// The columns read from a file: the time in s (from its column or the rate), the
/// quantities asked for (`None` where absent), NaN where a value is missing.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// t_i, s, strictly increasing.
    pub time: Vec<f64>,
    /// The quantities in the order asked for (`None`: absent).
    pub values: Vec<Option<Vec<f64>>>,
    /// The display name of each quantity's column (for messages).
    pub names: Vec<String>,
    /// The 1-based file line of each row.
    pub lines: Vec<u64>,
    /// What was read and how.
    pub layout: Layout,
}

/// The lines of `text` after the first `skip` (their byte offset), or an error if the
/// text has fewer.
pub(crate) fn after_skipped(text: &str, skip: usize) -> Result<usize, SignalError> {
    let mut at = 0;
    for _ in 0..skip {
        match memchr::memchr(b'\n', &text.as_bytes()[at..]) {
            Some(i) => at += i + 1,
            None => {
                return Err(SignalError::SkipPastEnd {
                    skip,
                    lines: text.lines().count(),
                })
            }
        }
    }
    Ok(at)
}

/// Up to `count` lines that hold data or a header (not blank, not `#` comments).
pub(crate) fn sample_lines(text: &str, count: usize) -> Vec<&str> {
    text.lines()
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .take(count)
        .collect()
}

/// The delimiter of `text` (its lines after any skipped ones): the first of tab, `;` and
/// `,` (`,` only with a decimal point) that occurs the same nonzero number of times on
/// each of the first 10 data or header lines; else runs of whitespace if they split
/// every such line into the same number (>= 2) of fields; else `,`.
pub fn sniff_delimiter(text: &str, decimal: DecimalMark) -> Delimiter {
    let lines = sample_lines(text, 10);
    if lines.is_empty() {
        return Delimiter::Comma;
    }
    let candidates: &[(u8, Delimiter)] = match decimal {
        DecimalMark::Point => &[
            (b'\t', Delimiter::Tab),
            (b';', Delimiter::Semicolon),
            (b',', Delimiter::Comma),
        ],
        DecimalMark::Comma => &[(b'\t', Delimiter::Tab), (b';', Delimiter::Semicolon)],
    };
    for &(byte, delimiter) in candidates {
        let count = |l: &str| l.bytes().filter(|&b| b == byte).count();
        let first = count(lines[0]);
        if first > 0 && lines.iter().all(|l| count(l) == first) {
            return delimiter;
        }
    }
    let fields = |l: &str| l.split_ascii_whitespace().count();
    let first = fields(lines[0]);
    if first >= 2 && lines.iter().all(|l| fields(l) == first) {
        return Delimiter::Whitespace;
    }
    Delimiter::Comma
}

/// A field as a number under the decimal mark: empty is NaN (a gap).
pub(crate) fn parse_number(
    text: &str,
    decimal: DecimalMark,
    line: u64,
    column: &str,
) -> Result<f64, SignalError> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(f64::NAN);
    }
    let parsed = match decimal {
        DecimalMark::Point => t.parse::<f64>().ok(),
        DecimalMark::Comma => t.replace(',', ".").parse::<f64>().ok(),
    };
    parsed.ok_or_else(|| {
        if decimal == DecimalMark::Point
            && t.contains(',')
            && t.replace(',', ".").parse::<f64>().is_ok()
        {
            SignalError::DecimalComma {
                line,
                column: column.to_string(),
                text: t.to_string(),
            }
        } else {
            SignalError::BadNumber {
                line,
                column: column.to_string(),
                text: t.to_string(),
            }
        }
    })
}

/// A header name without a trailing unit: `time[ms]` -> (`time`, `ms`),
/// `t (s)` -> (`t`, `s`).
pub(crate) fn split_unit(header: &str) -> (&str, Option<&str>) {
    let h = header.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(stripped) = h.strip_suffix(close) {
            if let Some(at) = stripped.rfind(open) {
                return (stripped[..at].trim_end(), Some(stripped[at + 1..].trim()));
            }
        }
    }
    (h, None)
}

/// The index of `reference` among the header's fields (`width` fields); a name matches
/// exactly or, if no field matches exactly, without its unit suffix; a name found twice
/// is refused.
pub(crate) fn resolve(
    reference: &ColumnRef,
    header: Option<&[String]>,
    width: usize,
) -> Result<Option<usize>, SignalError> {
    let available = || header.map(|h| h.join(",")).unwrap_or_default();
    match reference {
        ColumnRef::Absent => Ok(None),
        ColumnRef::Position(p) => {
            if *p < width {
                Ok(Some(*p))
            } else {
                Err(SignalError::PositionPastEnd {
                    position: p + 1,
                    width,
                })
            }
        }
        ColumnRef::Name(name) => {
            let Some(header) = header else {
                return Err(SignalError::MissingColumn {
                    name: name.clone(),
                    available: available(),
                });
            };
            let exact: Vec<usize> = (0..header.len()).filter(|&i| header[i] == *name).collect();
            let found = if exact.is_empty() {
                (0..header.len())
                    .filter(|&i| split_unit(&header[i]).0 == name)
                    .collect()
            } else {
                exact
            };
            match found.as_slice() {
                [] => Err(SignalError::MissingColumn {
                    name: name.clone(),
                    available: available(),
                }),
                [one] => Ok(Some(*one)),
                [a, b, ..] => Err(SignalError::AmbiguousColumn {
                    name: name.clone(),
                    first: a + 1,
                    second: b + 1,
                }),
            }
        }
    }
}

/// Fields of a whitespace-separated line.
pub(crate) fn whitespace_fields(line: &str) -> Vec<&str> {
    line.split_ascii_whitespace().collect()
}

/// Whether every field of `fields` is a number (an empty field counts as one): the
/// first row of a file whose columns are given by position is a header otherwise.
pub(crate) fn all_numbers<'a>(fields: impl Iterator<Item = &'a str>, decimal: DecimalMark) -> bool {
    fields
        .map(str::trim)
        .all(|f| f.is_empty() || parse_number(f, decimal, 0, "").is_ok())
}

/// The time unit of the time column: the given one, the header's, or s; a given unit
/// that contradicts the header's is refused.
pub(crate) fn time_unit(
    given: Option<TimeUnit>,
    header_name: Option<&str>,
) -> Result<TimeUnit, SignalError> {
    let from_header = match header_name.map(split_unit) {
        Some((_, Some(unit))) => match TimeUnit::parse(unit) {
            Some(u) => Some(u),
            None => {
                return Err(SignalError::NotATimeUnit {
                    header: header_name.unwrap_or_default().to_string(),
                    unit: unit.to_string(),
                })
            }
        },
        _ => None,
    };
    match (given, from_header) {
        (Some(g), Some(h)) if g != h => Err(SignalError::TimeUnitConflict {
            header: header_name.unwrap_or_default().to_string(),
            given: g,
        }),
        (Some(g), _) => Ok(g),
        (None, Some(h)) => Ok(h),
        (None, None) => Ok(TimeUnit::S),
    }
}

/// `value` to 6 significant digits, shortest form (a message's number: 0.02, not
/// 0.019999999999999997).
pub(crate) fn significant(value: f64) -> String {
    let rounded: f64 = format!("{value:.5e}").parse().unwrap_or(value);
    format!("{rounded}")
}

/// The name messages give a column: its header, else `column N`.
pub(crate) fn display_name(
    reference: &ColumnRef,
    header: Option<&[String]>,
    index: usize,
) -> String {
    match (reference, header) {
        (ColumnRef::Name(n), _) => n.clone(),
        (_, Some(h)) if !h[index].is_empty() => h[index].clone(),
        _ => format!("column {}", index + 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab_columns::read_columns;

    fn names(list: &[&str]) -> Result<Vec<ColumnRef>, SignalError> {
        list.iter().map(|t| ColumnRef::parse("column", t)).collect()
    }

    fn read(text: &str, cols: &[&str], options: &ReadOptions) -> Result<Columns, SignalError> {
        let refs = names(cols)?;
        let roles = ["time", "tilt", "sway"];
        read_columns(
            text,
            &roles[..refs.len()],
            &refs[0],
            &refs[1..],
            options,
            true,
            true,
        )
    }

    #[test]
    fn sniffs_the_usual_delimiters() {
        let p = DecimalMark::Point;
        assert_eq!(sniff_delimiter("t;a;b\n0;1;2\n", p), Delimiter::Semicolon);
        assert_eq!(sniff_delimiter("t\ta\tb\n0\t1\t2\n", p), Delimiter::Tab);
        assert_eq!(sniff_delimiter("t,a,b\n0,1,2\n", p), Delimiter::Comma);
        assert_eq!(
            sniff_delimiter("  t  a b\n 0  1   2\n", p),
            Delimiter::Whitespace
        );
        assert_eq!(
            sniff_delimiter("   0.010 ,   0.00223\n", p),
            Delimiter::Comma
        );
        // A decimal comma: the comma is never the delimiter.
        let c = DecimalMark::Comma;
        assert_eq!(sniff_delimiter("t;a\n0,5;1,5\n", c), Delimiter::Semicolon);
        assert_eq!(
            sniff_delimiter("0,5 1,5\n1,0 2,5\n", c),
            Delimiter::Whitespace
        );
        // Metadata lines starting with # do not vote.
        assert_eq!(
            sniff_delimiter("# a, b, c\nt;a\n0;1\n", p),
            Delimiter::Semicolon
        );
    }

    #[test]
    fn reads_one_recording_written_in_every_dialect() {
        let expected_time = vec![0.0, 0.01, 0.02];
        let tilt = vec![0.5, 1.5, -2.25];
        let sway = vec![1.0, 0.0, 0.125];
        let dialects: Vec<(String, ReadOptions, &[&str])> = vec![
            (
                "t,tilt,sway\n0,0.5,1\n0.01,1.5,0\n0.02,-2.25,0.125\n".into(),
                ReadOptions::default(),
                &["t", "tilt", "sway"],
            ),
            (
                "t;tilt;sway\n0;0,5;1\n0,01;1,5;0\n0,02;-2,25;0,125\n".into(),
                ReadOptions {
                    decimal: DecimalMark::Comma,
                    ..ReadOptions::default()
                },
                &["t", "tilt", "sway"],
            ),
            (
                "t\ttilt\tsway\n0\t0.5\t1\n0.01\t1.5\t0\n0.02\t-2.25\t0.125\n".into(),
                ReadOptions::default(),
                &["t", "tilt", "sway"],
            ),
            (
                "  0   0.5  1\n  0.01 1.5 0\n 0.02 -2.25 0.125\n".into(),
                ReadOptions::default(),
                &["1", "2", "3"],
            ),
            (
                "subject: 7\ndate: 2026-12-24\n# a comment\ntime[ms],x,tilt,sway\n0,9,0.5,1\n10,9,1.5,0\n20,9,-2.25,0.125\n".into(),
                ReadOptions {
                    skip_lines: 2,
                    ..ReadOptions::default()
                },
                &["time", "tilt", "sway"],
            ),
            (
                "t_us\ttilt\tsway\n0\t0,5\t1\n10000\t1,5\t0\n20000\t-2,25\t0,125\n".into(),
                ReadOptions {
                    decimal: DecimalMark::Comma,
                    time_unit: Some(TimeUnit::Us),
                    ..ReadOptions::default()
                },
                &["t_us", "tilt", "sway"],
            ),
            (
                "sway,tilt\n1,0.5\n0,1.5\n0.125,-2.25\n".into(),
                ReadOptions {
                    rate: Some(100.0),
                    ..ReadOptions::default()
                },
                &["", "tilt", "sway"],
            ),
        ];
        for (text, options, cols) in &dialects {
            let got = read(text, cols, options).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            for (a, b) in got.time.iter().zip(&expected_time) {
                assert!((a - b).abs() < 1e-15, "{text:?}: {:?}", got.time);
            }
            assert_eq!(got.values[0].as_deref(), Some(tilt.as_slice()), "{text:?}");
            assert_eq!(got.values[1].as_deref(), Some(sway.as_slice()), "{text:?}");
        }
        // The millisecond header gave the unit; file lines count the skipped ones.
        let ms = read(&dialects[4].0, dialects[4].2, &dialects[4].1).expect("valid");
        assert_eq!(ms.layout.time_unit, Some(TimeUnit::Ms));
        assert_eq!(ms.lines, vec![5, 6, 7]);
        assert!(
            !read(&dialects[3].0, dialects[3].2, &dialects[3].1)
                .expect("valid")
                .layout
                .header
        );
    }

    #[test]
    fn a_headerless_file_by_position_and_a_header_detected() {
        let text = "   0.010 ,   0.00223\n   0.020 ,   0.00446\n   0.030 ,   0.00669\n";
        let got = read(text, &["1", "2"], &ReadOptions::default()).expect("headerless");
        assert_eq!(got.time, vec![0.01, 0.02, 0.03]);
        assert_eq!(
            got.values[0].as_deref(),
            Some(&[0.00223, 0.00446, 0.00669][..])
        );
        assert!(!got.layout.header);
        let with_header = format!("time,tilt\n{text}");
        let got = read(&with_header, &["1", "2"], &ReadOptions::default()).expect("header");
        assert!(got.layout.header);
        assert_eq!(got.lines, vec![2, 3, 4]);
    }

    #[test]
    fn a_rate_replaces_a_wrong_time_column_and_says_so() {
        // 0.02 s steps on 100 Hz data (the layout of a protocol's test recording).
        let text = "time,COM_x\n0.02,0.1\n0.04,0.2\n0.06,0.3\n";
        let options = ReadOptions {
            rate: Some(100.0),
            ..ReadOptions::default()
        };
        let got = read(text, &["time", "", "COM_x"], &options).expect("valid");
        assert_eq!(got.time, vec![0.0, 0.01, 0.02]);
        assert!(got.values[0].is_none());
        let step = got.layout.time_column_step.expect("compared");
        assert!((step - 0.02).abs() < 1e-15, "{step}");
        assert_eq!(got.layout.warnings.len(), 1, "{:?}", got.layout);
        assert!(got.layout.warnings[0].contains("'time' steps 0.02 s"));
        // Without the rate the time column is used.
        let plain = read(text, &["time", "", "COM_x"], &ReadOptions::default()).expect("valid");
        assert_eq!(plain.time, vec![0.02, 0.04, 0.06]);
    }

    #[test]
    fn refuses_what_it_cannot_read_naming_line_and_column() {
        let d = ReadOptions::default();
        let cases: Vec<(&str, &[&str], ReadOptions, &str)> = vec![
            (
                "t,tilt,tilt,sway\n0,1,2,3\n",
                &["t", "tilt", "sway"],
                d,
                "2 columns named 'tilt' (columns 2 and 3)",
            ),
            (
                "t,tilt,sway\n0,1,2\n",
                &["t", "t", "sway"],
                d,
                "column 't' is given for both the time and the tilt",
            ),
            (
                "t,tilt,sway\n0,1,2\n",
                &["1", "t", "sway"],
                d,
                "column 't' is given for both",
            ),
            ("t,tilt,sway\n0,1,2\n", &["t", "tilt", "4"], d, "position 4"),
            (
                "t,tilt,sway\n0,1,2\n",
                &["t", "tilt", "0"],
                d,
                "positions count from 1",
            ),
            (
                "t;tilt;sway\n0;1,5;2\n",
                &["t", "tilt", "sway"],
                d,
                "line 2, column 'tilt': '1,5' is not a number with a decimal point",
            ),
            ("t,tilt\n0,1\n", &["", "tilt"], d, "no time column"),
            (
                "a\nb\n",
                &["t", "tilt"],
                ReadOptions { skip_lines: 5, ..d },
                "skip 5 lines",
            ),
            (
                "t[min],tilt\n0,1\n",
                &["t", "tilt"],
                d,
                "'min' of column 't[min]' is not a time unit",
            ),
            (
                "t[ms],tilt\n0,1\n",
                &["t", "tilt"],
                ReadOptions {
                    time_unit: Some(TimeUnit::S),
                    ..d
                },
                "says ms",
            ),
            (
                "t,a\n0,1\n",
                &["t", "a"],
                ReadOptions {
                    delimiter: Delimiter::Comma,
                    decimal: DecimalMark::Comma,
                    ..d
                },
                "decimal comma",
            ),
            (
                "0 1\n1 2 3\n",
                &["1", "2"],
                ReadOptions {
                    delimiter: Delimiter::Whitespace,
                    ..d
                },
                "line 2: found a row with 3 fields",
            ),
        ];
        for (text, cols, options, needle) in cases {
            let e = read(text, cols, &options).expect_err(text).to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
