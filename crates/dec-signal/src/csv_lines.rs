//! The fast path of the recording reader ([`crate::recording::Recording::read`]): plain
//! numeric CSV (no quotes, no comment or blank lines, `\n` or `\r\n` line ends, every row
//! as wide as the header) split by hand, taking only the named columns. Each line is found
//! with one `memchr`; in it the fields up to the last wanted one are found in turn (an
//! unwanted one by its comma, 8 bytes at a time; a wanted one that is a plain number by
//! reading the number, [`crate::decimal::parse_prefix`], equal to std's parse) and the
//! commas after it only counted, so an unwanted field is never parsed. A wanted field that
//! is not a plain number is trimmed and left to std's parse with the reader's checks.
//!
//! Hand-written rather than the csv crate's `ByteRecord` loop because the csv state
//! machine (quoting, escapes, per-field trimming of every column) cost about 150 ms of
//! the 260 ms of `dec frf --measured` on a 363 000-row, 9-column recording
//! (docs/performance.md). Anything it does not handle sends the file back to the csv
//! crate ([`read_plain`] returns `false` before or at that row, having passed on only the
//! rows before it), so the accepted files, the values and every error message are the
//! csv path's, except that rows of a `\r\n` file are numbered by their file line (the
//! csv crate numbers them one short). [`Plain`] reads a body given in pieces of whole
//! lines, for the streaming reader of `recording_stream`.

use crate::SignalError;

/// A wanted field of a row: its number when the fast conversion answered, else its text
/// (ASCII-whitespace trimmed, as the csv crate's `Trim::All`), parsed later with the
/// reader's checks and messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Field<'a> {
    /// The field's value (`str::parse::<f64>` of its text).
    Value(f64),
    /// The field's text.
    Text(&'a str),
}

/// Calls `row(line, [time, tilt, sway])` for each data row of `text` (1-based file line
/// counted from the body's first line, the header; the fields at `wanted`). Returns
/// `Ok(false)` when the text needs the csv crate: then the caller must re-read the whole
/// file (rows already passed to `row` are to be discarded). Errors of `row` are returned
/// as they come, in file order, as the csv path would meet them.
pub(crate) fn read_plain<F>(
    text: &str,
    header: &[String],
    wanted: [usize; 3],
    mut row: F,
) -> Result<bool, SignalError>
where
    F: FnMut(u64, [Field<'_>; 3]) -> Result<(), SignalError>,
{
    if !is_plain_text(text.as_bytes()) {
        return Ok(false);
    }
    let Some((mut plain, body_start)) = Plain::new(text, header, wanted) else {
        return Ok(false);
    };
    plain.lines(&text[body_start..], &mut row)
}

/// No quotes, and every carriage return ends a line (`\r\n`; a lone one is a line end to
/// csv): one pass for both.
pub(crate) fn is_plain_text(bytes: &[u8]) -> bool {
    !memchr::memchr2_iter(b'"', b'\r', bytes)
        .any(|i| bytes[i] == b'"' || bytes.get(i + 1) != Some(&b'\n'))
}

/// The reading of a plain body's data lines: the header's shape and the line count.
#[derive(Debug, Clone)]
pub(crate) struct Plain {
    /// Fields of a row.
    width: usize,
    /// The fields of the time and the quantities.
    wanted: [usize; 3],
    /// The last of them.
    last_wanted: usize,
    /// The body line of the last line read (the header is line 1).
    line_number: u64,
}

impl Plain {
    /// The reading of `text`, a body whose first line (the header) must be exactly the
    /// csv crate's `header` fields, and the offset of the line after it; `None` when the
    /// header line is not plain (empty, a comment, another width or other fields).
    pub(crate) fn new(text: &str, header: &[String], wanted: [usize; 3]) -> Option<(Self, usize)> {
        let (first, body_start) = match memchr::memchr(b'\n', text.as_bytes()) {
            Some(i) => (&text[..i], i + 1),
            None => (text, text.len()),
        };
        let first = first.strip_suffix('\r').unwrap_or(first);
        let width = header.len();
        if first.is_empty() || first.starts_with('#') || first.split(',').count() != width {
            return None;
        }
        if first.split(',').zip(header).any(|(a, b)| trim(a) != b) {
            return None;
        }
        let last_wanted = wanted.iter().copied().max().unwrap_or(0);
        debug_assert!(last_wanted < width);
        Some((
            Self {
                width,
                wanted,
                last_wanted,
                line_number: 1,
            },
            body_start,
        ))
    }

    /// The same splitter with its line count at 0: for a later part of the body read
    /// apart, whose lines are numbered from 1 and shifted afterwards.
    pub(crate) fn restarted(&self) -> Self {
        Self {
            line_number: 0,
            ..self.clone()
        }
    }

    /// The body line of the last line read (the header is line 1).
    pub(crate) fn line_number(&self) -> u64 {
        self.line_number
    }

    /// Reads the data lines of `text`: whole lines, each ending in `\n` (the body's last
    /// may lack it). `Ok(false)` for a line the csv crate must read (blank, a comment,
    /// another number of fields than the header); errors of `row` as they come.
    pub(crate) fn lines<F>(&mut self, text: &str, row: &mut F) -> Result<bool, SignalError>
    where
        F: FnMut(u64, [Field<'_>; 3]) -> Result<(), SignalError>,
    {
        let mut delimiters = Delimiters::new(text.as_bytes());
        let mut start = 0;
        while start < text.len() {
            self.line_number += 1;
            let Some((fields, next)) = self.row(text, start, &mut delimiters) else {
                return Ok(false);
            };
            row(self.line_number, fields)?;
            start = next;
        }
        Ok(true)
    }

    /// The wanted fields of the line starting at `text[start]` and the start of the next
    /// line, or `None` when the line is blank, a comment, or has another number of fields
    /// than the header. The line ends at `\n`, `\r\n` or the text's end; `delimiters`
    /// gives its commas and line end in turn.
    #[inline]
    fn row<'t>(
        &self,
        text: &'t str,
        start: usize,
        delimiters: &mut Delimiters<'_>,
    ) -> Option<([Field<'t>; 3], usize)> {
        let bytes = text.as_bytes();
        // A `\r` is always that of a `\r\n` (see `is_plain_text`).
        if matches!(bytes[start], b'\n' | b'\r' | b'#') {
            return None;
        }
        let mut fields = [Field::Text(""); 3];
        let last = self.width - 1;
        let mut field_start = start;
        for index in 0..=last {
            let end = delimiters.next().unwrap_or(bytes.len());
            let comma = bytes.get(end) == Some(&b',');
            // A comma after the last field: more fields than the header; a line end
            // before it: fewer.
            if comma != (index < last) {
                return None;
            }
            if index <= self.last_wanted && self.wanted.contains(&index) {
                let field_end = if !comma && end > field_start && bytes[end - 1] == b'\r' {
                    end - 1
                } else {
                    end
                };
                let field = field(&text[field_start..field_end]);
                for (slot, &w) in fields.iter_mut().zip(&self.wanted) {
                    if w == index {
                        *slot = field;
                    }
                }
            }
            field_start = end + 1;
        }
        Some((fields, field_start.min(bytes.len())))
    }
}

/// The commas and line ends (`\n`) of a text in turn, found 64 bytes at a time as a bit
/// mask (SSE2 compares on x86-64, 8-byte words elsewhere): a row's nine delimiters cost a
/// few instructions each, instead of a search call each.
pub(crate) struct Delimiters<'a> {
    bytes: &'a [u8],
    /// The start of the current 64-byte window.
    base: usize,
    /// Bit k: `bytes[base + k]` is a delimiter not yet given.
    bits: u64,
}

impl<'a> Delimiters<'a> {
    /// The delimiters of `bytes` from its start.
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            base: 0,
            bits: window(bytes, 0),
        }
    }
}

impl Iterator for Delimiters<'_> {
    type Item = usize;

    /// The offset of the next comma or line end.
    #[inline]
    fn next(&mut self) -> Option<usize> {
        while self.bits == 0 {
            self.base += 64;
            if self.base >= self.bytes.len() {
                self.base = self.bytes.len();
                return None;
            }
            self.bits = window(self.bytes, self.base);
        }
        let at = self.base + self.bits.trailing_zeros() as usize;
        self.bits &= self.bits - 1;
        Some(at)
    }
}

/// Bit k set where `bytes[at + k]` is `,` or `\n`, for the (up to) 64 bytes from `at`.
#[inline]
fn window(bytes: &[u8], at: usize) -> u64 {
    match bytes.get(at..at + 64) {
        Some(block) => window_of(block),
        None => bytes[at.min(bytes.len())..]
            .iter()
            .enumerate()
            .fold(0, |bits, (k, &b)| {
                bits | (u64::from(b == b',' || b == b'\n') << k)
            }),
    }
}

/// [`window`] of a whole 64-byte block, SSE2 (part of every x86-64).
#[cfg(target_arch = "x86_64")]
#[inline]
fn window_of(block: &[u8]) -> u64 {
    use std::arch::x86_64::{
        __m128i, _mm_cmpeq_epi8, _mm_loadu_si128, _mm_movemask_epi8, _mm_or_si128, _mm_set1_epi8,
    };
    debug_assert!(block.len() >= 64);
    let mut bits = 0u64;
    for k in 0..4 {
        let chunk = &block[16 * k..16 * k + 16];
        // SAFETY: `chunk` is 16 bytes long, which `_mm_loadu_si128` reads (unaligned);
        // the other intrinsics are SSE2 arithmetic, which every x86-64 processor has.
        #[allow(unused_unsafe)]
        let mask = unsafe {
            let v = _mm_loadu_si128(chunk.as_ptr().cast::<__m128i>());
            let hits = _mm_or_si128(
                _mm_cmpeq_epi8(v, _mm_set1_epi8(b',' as i8)),
                _mm_cmpeq_epi8(v, _mm_set1_epi8(b'\n' as i8)),
            );
            _mm_movemask_epi8(hits) as u16
        };
        bits |= u64::from(mask) << (16 * k);
    }
    bits
}

/// [`window`] of a whole 64-byte block, 8 bytes at a time.
#[cfg(not(target_arch = "x86_64"))]
#[inline]
fn window_of(block: &[u8]) -> u64 {
    window_of_words(block)
}

/// [`window`] of a whole 64-byte block from 8-byte words: exact byte compares, the flags
/// gathered into 8 bits by one multiplication (bit 8k of the shifted flags lands at bit
/// 56 + k, no two products overlap).
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline]
fn window_of_words(block: &[u8]) -> u64 {
    let mut bits = 0u64;
    for (k, eight) in block.chunks_exact(8).take(8).enumerate() {
        let mut word = [0u8; 8];
        word.copy_from_slice(eight);
        let v = u64::from_le_bytes(word);
        let flags = bytes_equal(v, b',') | bytes_equal(v, b'\n');
        let gathered = ((flags >> 7).wrapping_mul(0x0102_0408_1020_4080)) >> 56;
        bits |= gathered << (8 * k);
    }
    bits
}

/// 0x80 in each byte of `v` equal to `byte`, 0 in the others (exact: no borrow between
/// bytes).
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline]
fn bytes_equal(v: u64, byte: u8) -> u64 {
    const LOW7: u64 = 0x7F7F_7F7F_7F7F_7F7F;
    let x = v ^ (u64::from(byte) * 0x0101_0101_0101_0101);
    !(((x & LOW7) + LOW7) | x | LOW7)
}

/// A wanted field: trimmed, and converted when the fast conversion answers.
#[inline]
fn field(text: &str) -> Field<'_> {
    let text = trim(text);
    match crate::decimal::parse(text.as_bytes()) {
        Some(v) => Field::Value(v),
        None => Field::Text(text),
    }
}

/// ASCII-whitespace trim (the csv crate's `Trim::All`).
#[inline]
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The delimiters of `bytes` one byte at a time.
    fn slow(bytes: &[u8]) -> Vec<usize> {
        (0..bytes.len())
            .filter(|&i| bytes[i] == b',' || bytes[i] == b'\n')
            .collect()
    }

    proptest! {
        /// The 64-byte masks (SSE2 and words) give every comma and line end, in order.
        #[test]
        fn delimiters_are_every_comma_and_line_end(
            bytes in proptest::collection::vec(
                prop_oneof![Just(b','), Just(b'\n'), Just(b'\r'), any::<u8>()],
                0..300,
            ),
        ) {
            prop_assert_eq!(Delimiters::new(&bytes).collect::<Vec<_>>(), slow(&bytes));
            for block in bytes.chunks_exact(64) {
                prop_assert_eq!(window_of(block), window_of_words(block));
            }
        }
    }
}
