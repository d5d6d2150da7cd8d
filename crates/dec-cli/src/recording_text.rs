//! The text of a `dec frf --measured` recording, memory-mapped when it is a large regular
//! file.
//!
//! Reading a 63 MB recording into a `String` cost about 45 ms of system time (the copy
//! out of the page cache and a page fault for each of its 15 000 fresh pages) besides the
//! 70 ms of parsing (docs/performance.md); a read-only map of the file lets the parser
//! read the page cache in place. Anything unusual (a small or non-regular file, a file
//! above the size limit, a map that fails, text that is not UTF-8) goes to the CLI's
//! reader (`dec_model::text_file::read_text`), so the accepted files and every error
//! message are the reader's.

use std::fs::File;
use std::path::Path;

use memmap2::Mmap;

use crate::error::CliError;
use crate::input::read_text;

/// Files below this size are read (a map saves nothing there).
const MAP_FROM_BYTES: u64 = 1 << 20;

/// Calls `parse` with the text of the recording at `path` (a leading byte-order mark
/// dropped, as `read_text` drops it) and returns its result.
pub fn with_recording_text<R>(path: &Path, parse: impl FnOnce(&str) -> R) -> Result<R, CliError> {
    if let Some(map) = map(path) {
        if let Ok(text) = std::str::from_utf8(&map) {
            return Ok(parse(text.strip_prefix('\u{feff}').unwrap_or(text)));
        }
    }
    let text = read_text(path, "recording")?;
    Ok(parse(&text))
}

/// A read-only map of `path` if it is a regular file of at least [`MAP_FROM_BYTES`] and
/// at most the reader's limit; `None` otherwise or if mapping fails.
fn map(path: &Path) -> Option<Mmap> {
    let file = File::open(path).ok()?;
    let metadata = file.metadata().ok()?;
    let len = metadata.len();
    if !metadata.is_file()
        || !(MAP_FROM_BYTES..=dec_model::text_file::MAX_INPUT_BYTES).contains(&len)
    {
        return None;
    }
    // SAFETY: a map of a file is sound while no one changes the file, which is what
    // `dec frf --measured` asks of its input (a finished recording; docs/posturography.md).
    // The map is read-only and dropped when the parse ends. If another process does
    // rewrite the file meanwhile, the parser may see bytes changed after the UTF-8
    // check, and a file truncated meanwhile ends the process with SIGBUS (the reader
    // would have read a consistent prefix instead).
    let map = unsafe { Mmap::map(&file) }.ok()?;
    (map.len() as u64 == len).then_some(map)
}
