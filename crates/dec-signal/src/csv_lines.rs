//! The fast path of [`crate::recording::Recording::from_csv_str`]: plain numeric CSV (no
//! quotes, no comment or blank lines, `\n` or `\r\n` line ends, every row as wide as the
//! header) split with memchr, taking only the three named columns.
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
    if memchr::memchr(b'"', bytes).is_some() {
        return Ok(false);
    }
    // Every carriage return must end a line (`\r\n`); a lone one is a line end to csv.
    if memchr::memchr_iter(b'\r', bytes).any(|i| bytes.get(i + 1) != Some(&b'\n')) {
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
    let mut line_number: u64 = 1;
    let mut fields: [&str; 3] = [""; 3];
    for line in lines {
        line_number += 1;
        if line.is_empty() || line.starts_with('#') {
            return Ok(false);
        }
        let line_bytes = line.as_bytes();
        let mut start = 0;
        let mut index = 0;
        let mut commas = memchr::memchr_iter(b',', line_bytes);
        loop {
            let end = if index < width - 1 {
                match commas.next() {
                    Some(end) => end,
                    None => return Ok(false), // fewer fields than the header
                }
            } else {
                line.len()
            };
            for (slot, &w) in fields.iter_mut().zip(&wanted) {
                if w == index {
                    *slot = trim(&line[start..end]);
                }
            }
            if index == last_wanted {
                break;
            }
            start = end + 1;
            index += 1;
        }
        // The commas not yet consumed must complete the header's width − 1.
        let consumed = if index < width - 1 {
            index + 1
        } else {
            width - 1
        };
        if commas.count() != width - 1 - consumed {
            return Ok(false);
        }
        row(line_number, fields)?;
    }
    Ok(true)
}

/// ASCII-whitespace trim (the csv crate's `Trim::All`).
fn trim(field: &str) -> &str {
    field.trim_matches(|c: char| c.is_ascii_whitespace())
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
