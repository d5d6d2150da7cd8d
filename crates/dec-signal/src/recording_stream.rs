//! Reading a plain recording file in blocks ([`Recording::read_stream`]): the file is
//! never held whole, so its 63 MB are copied by the kernel into one reused block of
//! memory already mapped and in cache, instead of into fresh pages of a buffer the size
//! of the file (most of the system time of `dec frf --measured`, docs/performance.md).
//!
//! The stream answers only what [`Recording::read`] on the whole text would answer: the
//! plan of the columns is made from a first block holding the skipped lines and the ten
//! lines the delimiter is sniffed from (`lab_columns`), so it is the whole text's plan;
//! the body must be plain comma CSV for the line splitter (`csv_lines`), checked block by
//! block, as is UTF-8. Whatever else happens (a quote, a ragged row, invalid UTF-8, a
//! value refused, a read error, a file over the size limit) gives `None`, and the caller
//! reads the text whole and calls [`Recording::read`], which gives the error or the other
//! route's result; so every message stays that reader's.

use std::io::Read;

use crate::csv_lines::{is_plain_text, Plain};
use crate::lab_columns::{Plan, SNIFFED_LINES};
use crate::lab_format::{after_skipped, sample_lines, ColumnRef, Columns, ReadOptions};
use crate::recording::{ColumnNames, GapPolicy, Recording};

/// Bytes read at a time: the block is reused, and small enough to stay in cache.
const BLOCK: usize = 256 << 10;

/// The most bytes read to make the plan (a file whose skipped and sniffed lines are
/// longer is read whole by the caller).
const MAX_PLAN_BYTES: usize = 16 << 20;

/// A UTF-8 byte-order mark, dropped at the start of a file as the text reader does.
const BOM: &[u8] = b"\xEF\xBB\xBF";

impl Recording {
    /// [`Recording::read`] of the text `source` gives, read in blocks of whole lines, or
    /// `None` when the text is not a plain comma file with a header (module docs) or
    /// reading it fails in any way: then read the text whole and call
    /// [`Recording::read`], which gives the error. `limit`: the most bytes the text may
    /// have (`None` past it, as the text reader refuses such a file). A leading UTF-8
    /// byte-order mark is dropped.
    pub fn read_stream<R: Read>(
        source: &mut R,
        limit: u64,
        columns: &ColumnNames,
        options: &ReadOptions,
        gaps: GapPolicy,
    ) -> Option<Self> {
        read_stream_with(source, limit, BLOCK, columns, options, gaps)
    }
}

/// [`Recording::read_stream`] with `block` bytes read at a time.
fn read_stream_with<R: Read>(
    source: &mut R,
    limit: u64,
    block: usize,
    columns: &ColumnNames,
    options: &ReadOptions,
    gaps: GapPolicy,
) -> Option<Recording> {
    let time = ColumnRef::parse("time", &columns.time).ok()?;
    let tilt = ColumnRef::parse("tilt", &columns.tilt).ok()?;
    let sway = ColumnRef::parse("sway", &columns.sway).ok()?;
    if tilt == ColumnRef::Absent || sway == ColumnRef::Absent {
        return None;
    }
    let read = stream_columns(
        source,
        limit,
        block,
        &["time", "tilt", "sway"],
        &time,
        &[tilt, sway],
        options,
        gaps == GapPolicy::Refuse,
    )?;
    Recording::from_columns(read).ok()
}

/// A reused block of a file: `buffer[..filled]` read, `total` bytes read in all.
struct Blocks<'r, R: Read> {
    source: &'r mut R,
    buffer: Vec<u8>,
    filled: usize,
    total: u64,
    limit: u64,
    at_end: bool,
}

impl<R: Read> Blocks<'_, R> {
    /// Reads until the block is full or the file ends; `None` on an error or past the
    /// limit.
    fn fill(&mut self) -> Option<()> {
        while self.filled < self.buffer.len() && !self.at_end {
            match self.source.read(&mut self.buffer[self.filled..]) {
                Ok(0) => self.at_end = true,
                Ok(n) => {
                    self.filled += n;
                    self.total += n as u64;
                    if self.total > self.limit {
                        return None;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => return None,
            }
        }
        Some(())
    }

    /// The end of the whole lines read (all of it at the file's end).
    fn lines_end(&self) -> Option<usize> {
        if self.at_end {
            Some(self.filled)
        } else {
            memchr::memrchr(b'\n', &self.buffer[..self.filled]).map(|i| i + 1)
        }
    }

    /// Drops `buffer[..used]`, keeping the rest at the front; doubles a full block (a
    /// line longer than it).
    fn advance(&mut self, used: usize) {
        self.buffer.copy_within(used..self.filled, 0);
        self.filled -= used;
        if self.filled == self.buffer.len() {
            self.buffer.resize(2 * self.buffer.len(), 0);
        }
    }
}

/// `lab_columns::read_columns` of the text `source` (module docs), or `None`; `block`
/// bytes read at a time.
#[allow(clippy::too_many_arguments)]
fn stream_columns<R: Read>(
    source: &mut R,
    limit: u64,
    block: usize,
    roles: &[&'static str],
    time: &ColumnRef,
    quantities: &[ColumnRef],
    options: &ReadOptions,
    refuse_gaps: bool,
) -> Option<Columns> {
    let mut blocks = Blocks {
        source,
        buffer: vec![0; block.max(1)],
        filled: 0,
        total: 0,
        limit,
        at_end: false,
    };
    // The first block: long enough for the plan.
    let (skip_bom, first_end) = loop {
        blocks.fill()?;
        let skip_bom = if blocks.buffer[..blocks.filled].starts_with(BOM) {
            BOM.len()
        } else {
            0
        };
        if let Some(end) = blocks.lines_end().filter(|&end| end >= skip_bom) {
            let text = std::str::from_utf8(&blocks.buffer[skip_bom..end]).ok()?;
            if blocks.at_end || plan_is_whole(text, options.skip_lines) {
                break (skip_bom, end);
            }
        }
        if blocks.buffer.len() >= MAX_PLAN_BYTES {
            return None;
        }
        let len = blocks.buffer.len();
        blocks.buffer.resize(2 * len, 0);
    };
    let text = std::str::from_utf8(&blocks.buffer[skip_bom..first_end]).ok()?;
    let plan = Plan::new(text, roles, time, quantities, options).ok()?;
    if !plan.plain(options) {
        return None;
    }
    let line_offset = plan.line_offset;
    let mut rows = plan.rows(options, refuse_gaps);
    let mut push = |line: u64, f: [crate::csv_lines::Field<'_>; 3]| {
        rows.push(line + line_offset, f[0], [f[1], f[2]])
    };
    let body = &text[plan.start..];
    if !is_plain_text(body.as_bytes()) {
        return None;
    }
    let (mut plain, header_end) = Plain::new(body, &plan.first_fields, plan.wanted())?;
    if !plain.lines(&body[header_end..], &mut push).ok()? {
        return None;
    }
    let mut used = first_end;
    while !blocks.at_end {
        blocks.advance(used);
        blocks.fill()?;
        let Some(end) = blocks.lines_end() else {
            used = 0;
            continue;
        };
        let piece = std::str::from_utf8(&blocks.buffer[..end]).ok()?;
        if !is_plain_text(piece.as_bytes()) || !plain.lines(piece, &mut push).ok()? {
            return None;
        }
        used = end;
    }
    Some(plan.columns(rows, options))
}

/// Whether `text` (whole lines from a file's start) holds the `skip` lines and the
/// [`SNIFFED_LINES`] data or header lines after them that make the plan.
fn plan_is_whole(text: &str, skip: usize) -> bool {
    after_skipped(text, skip)
        .is_ok_and(|start| sample_lines(&text[start..], SNIFFED_LINES).len() == SNIFFED_LINES)
}

#[cfg(test)]
#[path = "recording_stream_tests.rs"]
mod tests;
