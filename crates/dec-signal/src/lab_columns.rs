//! Reading the columns of a recording's text in the layouts of [`crate::lab_format`]: a
//! [`Plan`] made from the start of the text (lines skipped, delimiter, header, the
//! columns' indices, names and time unit), the rows checked and collected by [`Rows`], and
//! the [`Columns`] made of them.
//!
//! The plan depends only on the lines up to the tenth data or header line after the
//! skipped ones (the delimiter is sniffed from those), so the streaming reader of
//! `recording_stream` makes it from the first block of a file and reads the rest in
//! blocks, with the same rows and the same result as [`read_columns`] on the whole text.

use crate::csv_lines::{self, Field};
use crate::lab_format::{
    after_skipped, all_numbers, display_name, parse_number, resolve, sample_lines, significant,
    sniff_delimiter, time_unit, whitespace_fields, ColumnRef, Columns, DecimalMark, Delimiter,
    Layout, ReadOptions, TimeSource, TimeUnit,
};
use crate::SignalError;

/// The data or header lines [`sniff_delimiter`] looks at.
pub(crate) const SNIFFED_LINES: usize = 10;

/// What the start of a text says about reading it (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    /// The byte offset of the body (the text after the skipped lines).
    pub(crate) start: usize,
    /// The skipped lines (file line = body line + this).
    pub(crate) line_offset: u64,
    /// The delimiter, sniffed or given.
    pub(crate) delimiter: Delimiter,
    /// Whether the first data or header line is a header.
    pub(crate) header: bool,
    /// That line's fields.
    pub(crate) first_fields: Vec<String>,
    /// The field index of the time and of each quantity (`None`: absent).
    pub(crate) indices: Vec<Option<usize>>,
    /// The display name of each (empty when absent).
    pub(crate) names: Vec<String>,
    /// The time column's unit (when a time column is read).
    pub(crate) unit: Option<TimeUnit>,
}

impl Plan {
    /// The plan of `text` for `time` and `quantities` (`roles` naming them in
    /// messages) under `options`, with the checks and errors of [`read_columns`].
    pub(crate) fn new(
        text: &str,
        roles: &[&'static str],
        time: &ColumnRef,
        quantities: &[ColumnRef],
        options: &ReadOptions,
    ) -> Result<Self, SignalError> {
        debug_assert!(quantities.len() <= 2 && roles.len() == quantities.len() + 1);
        if let Some(rate) = options.rate {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(SignalError::InvalidValue {
                    field: "rate".to_string(),
                    expected: "a positive finite number of Hz",
                    value: rate,
                });
            }
        }
        if options.rate.is_none() && *time == ColumnRef::Absent {
            return Err(SignalError::NoTime);
        }
        let start = after_skipped(text, options.skip_lines)?;
        let body = &text[start..];
        let line_offset = options.skip_lines as u64;
        let delimiter = match options.delimiter {
            Delimiter::Auto => sniff_delimiter(body, options.decimal),
            given => given,
        };
        if delimiter == Delimiter::Comma && options.decimal == DecimalMark::Comma {
            return Err(SignalError::CommaTwice);
        }
        // The first data or header row, split: it decides the width and, when every
        // column is given by position, whether it is a header.
        let refs: Vec<&ColumnRef> = std::iter::once(time).chain(quantities).collect();
        let by_name = refs.iter().any(|r| matches!(r, ColumnRef::Name(_)));
        let first_line = sample_lines(body, 1).first().copied().unwrap_or("");
        let first_fields: Vec<String> = match delimiter {
            Delimiter::Whitespace => whitespace_fields(first_line)
                .into_iter()
                .map(str::to_string)
                .collect(),
            other => {
                let mut reader = csv_reader(body, false, other);
                let mut record = csv::StringRecord::new();
                match reader.read_record(&mut record) {
                    Ok(true) => record.iter().map(str::to_string).collect(),
                    Ok(false) => Vec::new(),
                    Err(e) => {
                        return Err(SignalError::Csv {
                            line: e.position().map_or(1, |p| p.line()) + line_offset,
                            message: e.to_string(),
                        })
                    }
                }
            }
        };
        let header = by_name
            || !first_fields.is_empty()
                && !all_numbers(first_fields.iter().map(String::as_str), options.decimal);
        if first_fields.is_empty() && by_name {
            return Err(SignalError::MissingColumn {
                name: refs
                    .iter()
                    .find_map(|r| match r {
                        ColumnRef::Name(n) => Some(n.clone()),
                        _ => None,
                    })
                    .unwrap_or_default(),
                available: String::new(),
            });
        }
        let header_fields = header.then_some(first_fields.as_slice());
        let width = first_fields.len();
        let mut indices = Vec::with_capacity(refs.len());
        for r in &refs {
            indices.push(resolve(r, header_fields, width)?);
        }
        // The same column for two quantities.
        for a in 0..indices.len() {
            for b in a + 1..indices.len() {
                if let (Some(x), Some(y)) = (indices[a], indices[b]) {
                    if x == y {
                        let display = display_name(refs[a], header_fields, x);
                        return Err(SignalError::DuplicateColumn {
                            column: display,
                            first: roles[a],
                            second: roles[b],
                        });
                    }
                }
            }
        }
        let names: Vec<String> = refs
            .iter()
            .zip(&indices)
            .map(|(r, i)| match i {
                Some(i) => display_name(r, header_fields, *i),
                None => String::new(),
            })
            .collect();
        let time_header = indices[0].and_then(|i| header_fields.map(|h| h[i].as_str()));
        let unit = match indices[0] {
            Some(_) => Some(time_unit(options.time_unit, time_header)?),
            None => None,
        };
        Ok(Self {
            start,
            line_offset,
            delimiter,
            header,
            first_fields,
            indices,
            names,
            unit,
        })
    }

    /// Whether the plain line splitter of `csv_lines` may read the body: a comma file
    /// with a decimal point and a header, at most two quantities.
    pub(crate) fn plain(&self, options: &ReadOptions) -> bool {
        self.delimiter == Delimiter::Comma
            && options.decimal == DecimalMark::Point
            && self.header
            && self.indices.len() <= 3
    }

    /// The field of the time (0) or quantity k (k + 1) for the line splitter (0 when
    /// absent; the field is then not used).
    pub(crate) fn wanted(&self) -> [usize; 3] {
        let of = |k: usize| self.indices.get(k).copied().flatten().unwrap_or(0);
        [of(0), of(1), of(2)]
    }

    /// Empty rows to be read under this plan.
    pub(crate) fn rows(&self, options: &ReadOptions, refuse_gaps: bool) -> Rows<'_> {
        let quantities = self.indices.len() - 1;
        Rows {
            time_index: self.indices[0].is_some(),
            time_from_column: options.rate.is_none(),
            per_second: self.unit.unwrap_or_default().per_second(),
            decimal: options.decimal,
            refuse_gaps,
            names: &self.names[1..],
            time_name: &self.names[0],
            present: [
                self.indices.get(1).is_some_and(Option::is_some),
                self.indices.get(2).is_some_and(Option::is_some),
            ],
            quantities,
            time: Vec::new(),
            values: [Vec::new(), Vec::new()],
            lines: Vec::new(),
        }
    }

    /// The columns of the rows read under this plan: the time from its column or the
    /// rate (with the rate's warning), the values of the quantities asked for.
    pub(crate) fn columns(&self, rows: Rows<'_>, options: &ReadOptions) -> Columns {
        let n = rows.lines.len();
        let mut layout = Layout {
            delimiter: self.delimiter,
            decimal: options.decimal,
            header: self.header,
            skipped_lines: options.skip_lines,
            time_unit: self.unit,
            time_from: TimeSource::Column,
            time_column_step: None,
            warnings: Vec::new(),
            c3d: None,
        };
        let time = match options.rate {
            None => rows.time,
            Some(rate) => {
                layout.time_from = TimeSource::Rate;
                if rows.time_index && n >= 2 {
                    let step = (rows.time[n - 1] - rows.time[0]) / (n - 1) as f64;
                    layout.time_column_step = Some(step);
                    let expected = 1.0 / rate;
                    if !(step.is_finite() && ((step - expected) / expected).abs() <= 1e-3) {
                        layout.warnings.push(format!(
                            "the time column '{}' steps {} s on average, not 1/rate = {} s; the rate is used",
                            self.names[0],
                            significant(step),
                            significant(expected)
                        ));
                    }
                }
                (0..n).map(|i| i as f64 / rate).collect()
            }
        };
        let quantities = self.indices.len() - 1;
        let values = rows
            .values
            .into_iter()
            .take(quantities)
            .zip(&self.indices[1..])
            .map(|(column, index)| index.is_some().then_some(column))
            .collect();
        Columns {
            time,
            values,
            names: self.names[1..].to_vec(),
            lines: rows.lines,
            layout,
        }
    }
}

/// A csv reader of `body` with the reader's settings (trimmed fields, `#` comments).
fn csv_reader(body: &str, has_headers: bool, delimiter: Delimiter) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(has_headers)
        .delimiter(delimiter.byte().unwrap_or(b','))
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(body.as_bytes())
}

/// The fields of the time (0) and the quantities (1, 2) of a split row, as text (`field`
/// gives field i of the row; any text for an absent column).
fn pick<'t>(indices: &[Option<usize>], field: impl Fn(usize) -> &'t str) -> [Field<'t>; 3] {
    let get = |k: usize| Field::Text(indices.get(k).copied().flatten().map_or("", &field));
    [get(0), get(1), get(2)]
}

/// The state of reading rows: the values so far and the checks of each row.
pub(crate) struct Rows<'a> {
    time_index: bool,
    time_from_column: bool,
    per_second: f64,
    decimal: DecimalMark,
    refuse_gaps: bool,
    names: &'a [String],
    time_name: &'a str,
    present: [bool; 2],
    quantities: usize,
    time: Vec<f64>,
    values: [Vec<f64>; 2],
    lines: Vec<u64>,
}

impl Rows<'_> {
    /// The value of a field: its number, or the text parsed under the decimal mark.
    #[inline]
    fn value(&self, field: Field<'_>, line: u64, column: &str) -> Result<f64, SignalError> {
        match field {
            Field::Value(v) => Ok(v),
            Field::Text(text) => parse_number(text, self.decimal, line, column),
        }
    }

    /// The rows read.
    pub(crate) fn len(&self) -> usize {
        self.lines.len()
    }

    /// Room for `rows` more rows without growing.
    pub(crate) fn reserve(&mut self, rows: usize) {
        if self.time_index {
            self.time.reserve(rows);
        }
        for (k, values) in self.values.iter_mut().enumerate().take(self.quantities) {
            if self.present[k] {
                values.reserve(rows);
            }
        }
        self.lines.reserve(rows);
    }

    /// Appends the rows `later` read from a later part of the same text, whose line
    /// numbers are `line_shift` short (they were counted from that part's start), with
    /// the check [`Rows::push`] makes between a row and the one before it: the time of
    /// `later`'s first row against this one's last.
    pub(crate) fn append(&mut self, later: Rows<'_>, line_shift: u64) -> Result<(), SignalError> {
        if let (Some(&t), Some(&line)) = (later.time.first(), later.lines.first()) {
            if self.time_index && self.time_from_column {
                crate::recording::check_row_time(self.time.last().copied(), line + line_shift, t)?;
            }
        }
        self.time.extend_from_slice(&later.time);
        for (values, more) in self.values.iter_mut().zip(&later.values) {
            values.extend_from_slice(more);
        }
        self.lines
            .extend(later.lines.iter().map(|&line| line + line_shift));
        Ok(())
    }

    /// Forgets the rows read (the text is read again by another route).
    pub(crate) fn clear(&mut self) {
        self.time.clear();
        self.values.iter_mut().for_each(Vec::clear);
        self.lines.clear();
    }

    /// One data row: `time` the time field (if a time column is read), `fields` the
    /// quantities' fields (any text for an absent one). Refuses a non-finite or
    /// non-increasing time (when the time comes from its column), a field that is not a
    /// number, an infinite value and, when gaps are refused, a missing one: in this order.
    #[inline]
    pub(crate) fn push(
        &mut self,
        line: u64,
        time: Field<'_>,
        fields: [Field<'_>; 2],
    ) -> Result<(), SignalError> {
        if self.time_index {
            let raw = self.value(time, line, self.time_name)?;
            let t = raw / self.per_second;
            if self.time_from_column {
                crate::recording::check_row_time(self.time.last().copied(), line, t)?;
            }
            self.time.push(t);
        }
        let mut parsed = [f64::NAN; 2];
        for k in 0..self.quantities {
            if self.present[k] {
                parsed[k] = self.value(fields[k], line, &self.names[k])?;
            }
        }
        for (k, &v) in parsed.iter().enumerate().take(self.quantities) {
            if !self.present[k] {
                continue;
            }
            if v.is_infinite() {
                return Err(SignalError::BadNumber {
                    line,
                    column: self.names[k].clone(),
                    text: v.to_string(),
                });
            }
            if v.is_nan() && self.refuse_gaps {
                return Err(SignalError::Gap {
                    line,
                    column: self.names[k].clone(),
                });
            }
        }
        for (k, &v) in parsed.iter().enumerate().take(self.quantities) {
            if self.present[k] {
                self.values[k].push(v);
            }
        }
        self.lines.push(line);
        Ok(())
    }
}

/// Reads `time` and up to two `quantities` (columns by name, position or absent) from
/// `text` under `options`. `refuse_gaps`: a missing value (empty or NaN) in a quantity is
/// an error (else it is kept as NaN). Without a rate the time column must be present,
/// finite and strictly increasing; with one, row i is at i / rate and a named time column
/// is only compared with it (`roles` names the time and each quantity in messages; a step that differs by more than 0.1% is a warning in the
/// layout). `plain_first`: try the line splitter first on plain comma files (the tests
/// compare both routes).
pub(crate) fn read_columns(
    text: &str,
    roles: &[&'static str],
    time: &ColumnRef,
    quantities: &[ColumnRef],
    options: &ReadOptions,
    refuse_gaps: bool,
    plain_first: bool,
) -> Result<Columns, SignalError> {
    let plan = Plan::new(text, roles, time, quantities, options)?;
    let body = &text[plan.start..];
    let line_offset = plan.line_offset;
    let width = plan.first_fields.len();
    let indices = &plan.indices;
    let mut rows = plan.rows(options, refuse_gaps);
    let mut done = false;
    if plain_first && plan.plain(options) {
        done = csv_lines::read_plain(body, &plan.first_fields, plan.wanted(), |line, f| {
            rows.push(line + line_offset, f[0], [f[1], f[2]])
        })?;
        if !done {
            rows.clear();
        }
    }
    if !done {
        match plan.delimiter {
            Delimiter::Whitespace => {
                let mut skipped_header = !plan.header;
                for (number, raw) in body.lines().enumerate() {
                    let line = raw.strip_suffix('\r').unwrap_or(raw);
                    if line.trim().is_empty() || line.starts_with('#') {
                        continue;
                    }
                    let file_line = number as u64 + 1 + line_offset;
                    if !skipped_header {
                        skipped_header = true;
                        continue;
                    }
                    let fields = whitespace_fields(line);
                    if fields.len() != width {
                        return Err(SignalError::Csv {
                            line: file_line,
                            message: format!(
                                "found a row with {} fields, but the first row has {width}",
                                fields.len()
                            ),
                        });
                    }
                    let f = pick(indices, |i| fields[i]);
                    rows.push(file_line, f[0], [f[1], f[2]])?;
                }
            }
            other => {
                let mut reader = csv_reader(body, plan.header, other);
                let csv_error = |e: csv::Error| SignalError::Csv {
                    line: e.position().map_or(1, |p| p.line()) + line_offset,
                    message: e.to_string(),
                };
                if plan.header {
                    reader.headers().map_err(csv_error)?;
                }
                let mut record = csv::StringRecord::new();
                while reader.read_record(&mut record).map_err(csv_error)? {
                    let line = record.position().map_or(0, |p| p.line()) + line_offset;
                    let f = pick(indices, |i| record.get(i).unwrap_or(""));
                    rows.push(line, f[0], [f[1], f[2]])?;
                }
            }
        }
    }
    Ok(plan.columns(rows, options))
}
