//! The fast path of [`crate::recording::Recording::from_csv_str`]: plain numeric CSV (no
//! quotes, no comment or blank lines, `\n` or `\r\n` line ends, every row as wide as the
//! header) split with memchr, taking only the three named columns: one `memchr2` pass
//! over the body finds every comma and line end (a row's fields are the text between
//! them), instead of a line search, a comma search and a comma count per row.
//!
//! Hand-written rather than the csv crate's `ByteRecord` loop because the csv state
//! machine (quoting, escapes, per-field trimming of every column) cost about 150 ms of
//! the 260 ms of `dec frf --measured` on a 363 000-row, 9-column recording
//! (docs/performance.md); a line splitter only has to find the line ends and the commas
//! up to the wanted columns. Anything it does not handle sends the file back to the csv
//! crate ([`read_plain`] returns `false` before or at that row, having passed on only the
//! rows before it), so the accepted files, the values and every error message are the
//! csv path's, except that rows of a `\r\n` file are numbered by their file line (the
//! csv crate numbers them one short).

use crate::SignalError;

/// Calls `row(line, [time, tilt, sway])` for each data row of `text` (1-based file line;
/// the fields at `wanted`, ASCII-whitespace trimmed as the csv crate's `Trim::All`).
/// Returns `Ok(false)` when the text needs the csv crate: then the caller must re-read
/// the whole file (rows already passed to `row` are to be discarded). Errors of `row`
/// are returned as they come, in file order, as the csv path would meet them.
pub(crate) fn read_plain<F>(
    text: &str,
    header: &csv::StringRecord,
    wanted: [usize; 3],
    mut row: F,
) -> Result<bool, SignalError>
where
    F: FnMut(u64, [&str; 3]) -> Result<(), SignalError>,
{
    let bytes = text.as_bytes();
    // No quotes, and every carriage return ends a line (`\r\n`; a lone one is a line end
    // to csv): one pass for both.
    if memchr::memchr2_iter(b'"', b'\r', bytes)
        .any(|i| bytes[i] == b'"' || bytes.get(i + 1) != Some(&b'\n'))
    {
        return Ok(false);
    }
    let width = header.len();
    let last_wanted = wanted.iter().copied().max().unwrap_or(0);
    let mut lines = Lines { text, at: 0 };
    // The header: the first line, exactly the csv crate's header fields.
    let Some(first) = lines.next() else {
        return Ok(false);
    };
    if first.is_empty() || first.starts_with('#') || first.split(',').count() != width {
        return Ok(false);
    }
    if first
        .split(',')
        .zip(header.iter())
        .any(|(a, b)| trim(a) != b)
    {
        return Ok(false);
    }
    // The body after the header, scanned once for its commas and line ends (memchr2: one
    // SIMD pass instead of a line search, a comma search and a comma count per row).
    let body_start = lines.at;
    let body = &text[body_start..];
    let body_bytes = body.as_bytes();
    let mut line_number: u64 = 1;
    let mut fields: [&str; 3] = [""; 3];
    let mut line_start = 0;
    let mut field_start = 0;
    let mut index = 0;
    let last = width - 1;
    let shape = Shape { last, wanted };
    for at in memchr::memchr2_iter(b',', b'\n', body_bytes) {
        if body_bytes[at] == b',' {
            if index == last {
                return Ok(false); // more fields than the header
            }
            if index <= last_wanted {
                for (slot, &w) in fields.iter_mut().zip(&wanted) {
                    if w == index {
                        *slot = trim(&body[field_start..at]);
                    }
                }
            }
            index += 1;
            field_start = at + 1;
        } else {
            line_number += 1;
            let line = Line {
                start: line_start,
                last_field: field_start,
                end: at,
                fields: index,
            };
            if !shape.end_line(body, line, &mut fields, line_number, &mut row)? {
                return Ok(false);
            }
            index = 0;
            line_start = at + 1;
            field_start = at + 1;
        }
    }
    // A last line without a line end.
    if line_start < body.len() {
        line_number += 1;
        let line = Line {
            start: line_start,
            last_field: field_start,
            end: body.len(),
            fields: index,
        };
        if !shape.end_line(body, line, &mut fields, line_number, &mut row)? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The header's shape: the index of its last field and the wanted fields.
struct Shape {
    last: usize,
    wanted: [usize; 3],
}

/// A data line found by the scan: byte offsets in the body, and how many commas it had.
struct Line {
    start: usize,
    last_field: usize,
    end: usize,
    fields: usize,
}

impl Shape {
    /// Ends a data line: takes its last field if wanted and passes the row on. `Ok(false)`
    /// for a line the csv crate must read (blank, a comment, fewer fields than the header).
    fn end_line<'t, F>(
        &self,
        body: &'t str,
        line: Line,
        fields: &mut [&'t str; 3],
        line_number: u64,
        row: &mut F,
    ) -> Result<bool, SignalError>
    where
        F: FnMut(u64, [&str; 3]) -> Result<(), SignalError>,
    {
        let bytes = body.as_bytes();
        // Strip the `\r` of a `\r\n` end (the only place one can be, see above).
        let end = if line.end > line.start && bytes[line.end - 1] == b'\r' {
            line.end - 1
        } else {
            line.end
        };
        if end == line.start || bytes[line.start] == b'#' || line.fields != self.last {
            return Ok(false);
        }
        for (slot, &w) in fields.iter_mut().zip(&self.wanted) {
            if w == self.last {
                *slot = trim(&body[line.last_field..end]);
            }
        }
        row(line_number, *fields)?;
        Ok(true)
    }
}

/// ASCII-whitespace trim (the csv crate's `Trim::All`).
fn trim(field: &str) -> &str {
    match (field.as_bytes().first(), field.as_bytes().last()) {
        (Some(first), Some(last))
            if !first.is_ascii_whitespace() && !last.is_ascii_whitespace() =>
        {
            field
        }
        _ => field.trim_matches(|c: char| c.is_ascii_whitespace()),
    }
}

/// Lines of `text` without their `\n` or `\r\n`; a final line end gives no empty line.
struct Lines<'a> {
    text: &'a str,
    at: usize,
}

impl<'a> Iterator for Lines<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        if self.at >= self.text.len() {
            return None;
        }
        let rest = &self.text[self.at..];
        let (line, advance) = match memchr::memchr(b'\n', rest.as_bytes()) {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        self.at += advance;
        Some(line.strip_suffix('\r').unwrap_or(line))
    }
}
