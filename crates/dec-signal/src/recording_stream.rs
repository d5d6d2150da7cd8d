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

use crate::csv_lines::{is_plain_text, Field, Plain};
use crate::lab_columns::{Plan, Rows, SNIFFED_LINES};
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

/// The time, tilt and sway columns a stream reads, or `None` when a name is not one or
/// the tilt or the sway is absent (the whole-text reader then says so).
fn recording_columns(columns: &ColumnNames) -> Option<(ColumnRef, [ColumnRef; 2])> {
    let time = ColumnRef::parse("time", &columns.time).ok()?;
    let tilt = ColumnRef::parse("tilt", &columns.tilt).ok()?;
    let sway = ColumnRef::parse("sway", &columns.sway).ok()?;
    (tilt != ColumnRef::Absent && sway != ColumnRef::Absent).then_some((time, [tilt, sway]))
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
    let (time, [tilt, sway]) = recording_columns(columns)?;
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

impl<'r, R: Read> Blocks<'r, R> {
    /// An empty block of `block` bytes (at least 1) over `source`.
    fn new(source: &'r mut R, block: usize, limit: u64) -> Self {
        Self {
            source,
            buffer: vec![0; block.max(1)],
            filled: 0,
            total: 0,
            limit,
            at_end: false,
        }
    }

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

/// A source read by offset, from any thread: a file (`pread`), or bytes in memory.
pub(crate) trait ReadAt: Sync {
    /// Reads into `buf` from byte `offset`; `Ok(0)` at the end.
    fn read_at(&self, buf: &mut [u8], offset: u64) -> std::io::Result<usize>;
}

#[cfg(unix)]
impl ReadAt for std::fs::File {
    fn read_at(&self, buf: &mut [u8], offset: u64) -> std::io::Result<usize> {
        std::os::unix::fs::FileExt::read_at(self, buf, offset)
    }
}

impl ReadAt for [u8] {
    fn read_at(&self, buf: &mut [u8], offset: u64) -> std::io::Result<usize> {
        let rest = usize::try_from(offset)
            .ok()
            .and_then(|at| self.get(at..))
            .unwrap_or(&[]);
        let n = buf.len().min(rest.len());
        buf[..n].copy_from_slice(&rest[..n]);
        Ok(n)
    }
}

/// The bytes `[at, end)` of a [`ReadAt`] source as a [`Read`] stream.
struct Span<'s, S: ReadAt + ?Sized> {
    source: &'s S,
    at: u64,
    end: u64,
}

impl<S: ReadAt + ?Sized> Span<'_, S> {
    /// Whether every byte of the span was read (a file cut short while it was read is
    /// not).
    fn complete(&self) -> bool {
        self.at == self.end
    }
}

impl<S: ReadAt + ?Sized> Read for Span<'_, S> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = usize::try_from(self.end - self.at).unwrap_or(usize::MAX);
        let n = buf.len().min(left);
        if n == 0 {
            return Ok(0);
        }
        let got = self.source.read_at(&mut buf[..n], self.at)?;
        self.at += got as u64;
        Ok(got)
    }
}

/// Bodies shorter than this are read by one thread: below it a second thread saves less
/// than it costs.
const SPLIT_MIN_BYTES: u64 = 8 << 20;

/// The bytes looked at, from the middle of the body, for the line end where the second
/// thread starts (longer lines: one thread).
const SPLIT_PROBE_BYTES: usize = 64 << 10;

impl Recording {
    /// [`Recording::read_stream`] of the regular file `file` of `size` bytes, the body
    /// read by two threads when it is long (each its half, cut at a line end, by
    /// `pread`; one thread where there is no `pread`): the same recording, in about half
    /// the time on two cores. `None` in the cases of [`Recording::read_stream`], and when
    /// the file is not `size` bytes long while it is read.
    pub fn read_file_stream(
        file: &std::fs::File,
        size: u64,
        limit: u64,
        columns: &ColumnNames,
        options: &ReadOptions,
        gaps: GapPolicy,
    ) -> Option<Self> {
        #[cfg(unix)]
        return read_at_with(
            file,
            size,
            limit,
            BLOCK,
            SPLIT_MIN_BYTES,
            columns,
            options,
            gaps,
        );
        #[cfg(not(unix))]
        {
            let _ = size;
            Self::read_stream(&mut &*file, limit, columns, options, gaps)
        }
    }

    /// [`Recording::read_file_stream`] of the file at `path` when it is a regular file
    /// (looked at before opening, and opened without blocking, so a pipe is never
    /// opened and its first bytes never consumed here); `None` otherwise and in the cases
    /// of [`Recording::read_file_stream`]: then read the text whole and call
    /// [`Recording::read`], which gives the same recording or the error with its message.
    /// What `dec frf --measured FILE` and the Python module's `dec.frf(measured=path)`
    /// try first.
    pub fn read_regular_file(
        path: &std::path::Path,
        limit: u64,
        columns: &ColumnNames,
        options: &ReadOptions,
        gaps: GapPolicy,
    ) -> Option<Self> {
        if !std::fs::metadata(path).ok()?.is_file() {
            return None;
        }
        let mut open = std::fs::OpenOptions::new();
        open.read(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::custom_flags(&mut open, libc::O_NONBLOCK);
        let file = open.open(path).ok()?;
        let metadata = file.metadata().ok()?;
        if !metadata.is_file() {
            return None;
        }
        Self::read_file_stream(&file, metadata.len(), limit, columns, options, gaps)
    }
}

/// [`Recording::read_file_stream`] of `source` with `block` bytes read at a time and a
/// body split from `split_min` bytes.
#[allow(clippy::too_many_arguments)]
fn read_at_with<S: ReadAt + ?Sized>(
    source: &S,
    size: u64,
    limit: u64,
    block: usize,
    split_min: u64,
    columns: &ColumnNames,
    options: &ReadOptions,
    gaps: GapPolicy,
) -> Option<Recording> {
    let (time, [tilt, sway]) = recording_columns(columns)?;
    if size > limit {
        return None;
    }
    let mut head = Span {
        source,
        at: 0,
        end: size,
    };
    let mut blocks = Blocks::new(&mut head, block, limit);
    let first = first_block(
        &mut blocks,
        &["time", "tilt", "sway"],
        &time,
        &[tilt, sway],
        options,
    )?;
    let mut sink = first.sink(options, gaps == GapPolicy::Refuse);
    let mut plain = first.lines(&blocks, &mut sink)?;
    let split = if blocks.at_end {
        None
    } else {
        split_point(source, first.end as u64, size, split_min).filter(|&at| at >= blocks.total)
    };
    if let Some(at) = split {
        // Rows as long as the first block's, for the whole body: the columns grow once.
        let first_rows = sink.rows.len();
        if first_rows > 0 {
            let estimate = size as f64 / first.end as f64 * first_rows as f64;
            sink.rows.reserve((estimate * 1.05) as usize + 16);
        }
        blocks.source.end = at;
        let second = plain.restarted();
        let (first_half, second_half) = std::thread::scope(|scope| {
            let second_half = scope.spawn(|| {
                let mut span = Span {
                    source,
                    at,
                    end: size,
                };
                let mut blocks = Blocks::new(&mut span, block, limit);
                let mut plain = second;
                let mut sink = first.sink(options, gaps == GapPolicy::Refuse);
                read_body(&mut blocks, 0, &mut plain, &mut sink)?;
                span.complete().then_some(sink.rows)
            });
            let first_half = read_body(&mut blocks, first.end, &mut plain, &mut sink);
            (first_half, second_half.join().ok().flatten())
        });
        first_half?;
        sink.rows.append(second_half?, plain.line_number()).ok()?;
    } else {
        read_body(&mut blocks, first.end, &mut plain, &mut sink)?;
    }
    if !blocks.source.complete() {
        return None;
    }
    Recording::from_columns(first.plan.columns(sink.rows, options)).ok()
}

/// Where the second thread starts: the first line start at or after the middle of the
/// body `[body, size)`; `None` for a short body, a read error, or no line end near the
/// middle.
fn split_point<S: ReadAt + ?Sized>(
    source: &S,
    body: u64,
    size: u64,
    split_min: u64,
) -> Option<u64> {
    if size.saturating_sub(body) < split_min.max(2) {
        return None;
    }
    let middle = body + (size - body) / 2;
    let mut probe = vec![0; SPLIT_PROBE_BYTES];
    let mut span = Span {
        source,
        at: middle - 1,
        end: size,
    };
    let mut filled = 0;
    while filled < probe.len() {
        match span.read(&mut probe[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return None,
        }
    }
    let line_end = memchr::memchr(b'\n', &probe[..filled])?;
    let at = middle - 1 + line_end as u64 + 1;
    (at < size).then_some(at)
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
    let mut blocks = Blocks::new(source, block, limit);
    let first = first_block(&mut blocks, roles, time, quantities, options)?;
    let mut sink = first.sink(options, refuse_gaps);
    let mut plain = first.lines(&blocks, &mut sink)?;
    read_body(&mut blocks, first.end, &mut plain, &mut sink)?;
    Some(first.plan.columns(sink.rows, options))
}

/// The first block of a text: the plan made from it, and where its whole lines end.
struct FirstBlock {
    plan: Plan,
    /// A leading byte-order mark's length (0 without one).
    skip_bom: usize,
    /// The end of the block's whole lines.
    end: usize,
}

/// Reads the first block of `blocks`, long enough for the plan (doubling it up to
/// [`MAX_PLAN_BYTES`]), and makes the plan; `None` when it is not plain.
fn first_block<R: Read>(
    blocks: &mut Blocks<'_, R>,
    roles: &[&'static str],
    time: &ColumnRef,
    quantities: &[ColumnRef],
    options: &ReadOptions,
) -> Option<FirstBlock> {
    let (skip_bom, end) = loop {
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
    let text = std::str::from_utf8(&blocks.buffer[skip_bom..end]).ok()?;
    let plan = Plan::new(text, roles, time, quantities, options).ok()?;
    plan.plain(options).then_some(FirstBlock {
        plan,
        skip_bom,
        end,
    })
}

impl FirstBlock {
    /// No rows yet, under this block's plan.
    fn sink(&self, options: &ReadOptions, refuse_gaps: bool) -> Sink<'_> {
        Sink {
            rows: self.plan.rows(options, refuse_gaps),
            line_offset: self.plan.line_offset,
        }
    }

    /// Reads the header and the data lines of the first block into `sink`; the line
    /// splitter for the lines after them.
    fn lines<R: Read>(&self, blocks: &Blocks<'_, R>, sink: &mut Sink<'_>) -> Option<Plain> {
        let text = std::str::from_utf8(&blocks.buffer[self.skip_bom..self.end]).ok()?;
        let body = &text[self.plan.start..];
        if !is_plain_text(body.as_bytes()) {
            return None;
        }
        let (mut plain, header_end) =
            Plain::new(body, &self.plan.first_fields, self.plan.wanted())?;
        plain
            .lines(&body[header_end..], &mut |line, f| sink.push(line, f))
            .ok()?
            .then_some(plain)
    }
}

/// The rows read so far, and the lines skipped before the body (added to each body line).
struct Sink<'p> {
    rows: Rows<'p>,
    line_offset: u64,
}

impl Sink<'_> {
    /// One data row at body line `line`.
    #[inline]
    fn push(&mut self, line: u64, f: [Field<'_>; 3]) -> Result<(), crate::SignalError> {
        self.rows.push(line + self.line_offset, f[0], [f[1], f[2]])
    }
}

/// Reads the lines after `blocks.buffer[..used]` to the end of the source into `sink`;
/// `None` when a line is not plain, a value is refused, or reading fails.
fn read_body<R: Read>(
    blocks: &mut Blocks<'_, R>,
    mut used: usize,
    plain: &mut Plain,
    sink: &mut Sink<'_>,
) -> Option<()> {
    let mut push = |line: u64, f: [Field<'_>; 3]| sink.push(line, f);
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
    Some(())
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
