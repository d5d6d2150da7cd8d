//! The text of a `dec frf --measured` recording, read into a buffer backed by huge pages
//! when it is a large regular file.
//!
//! Reading a 63 MB recording into a `String` cost about 45 ms of system time, most of it
//! one page fault for each of the buffer's 15 000 fresh 4 KiB pages, besides the 70 ms of
//! parsing (docs/performance.md). A buffer allocated at the file's size and advised for
//! transparent huge pages (`madvise(MADV_HUGEPAGE)`, Linux) takes about 30 faults of
//! 2 MiB instead. The file is still read with `read`, so a file changed by another
//! program meanwhile gives at worst an inconsistent text that the parser refuses, never a
//! signal (a memory map would end the process with SIGBUS on a truncation). Anything
//! unusual (a small or non-regular file, a file above the size limit, a failed read, text
//! that is not UTF-8) goes to the CLI's reader (`dec_model::text_file::read_text`), so the
//! accepted files and every error message are the reader's.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::error::CliError;
use crate::input::read_text;

/// Files below this size go to the reader (huge pages save nothing there).
const LARGE_FROM_BYTES: u64 = 1 << 20;

/// Calls `parse` with the text of the recording at `path` (a leading byte-order mark
/// dropped, as `read_text` drops it) and returns its result.
pub fn with_recording_text<R>(path: &Path, parse: impl FnOnce(&str) -> R) -> Result<R, CliError> {
    if let Some(text) = read_large(path) {
        return Ok(parse(text.strip_prefix('\u{feff}').unwrap_or(&text)));
    }
    let text = read_text(path, "recording")?;
    Ok(parse(&text))
}

/// The text of `path` if it is a regular UTF-8 file of at least [`LARGE_FROM_BYTES`] and
/// at most the reader's limit, read into a huge-page buffer; `None` otherwise or on any
/// read error (the reader then reads it again and names the error).
fn read_large(path: &Path) -> Option<String> {
    let file = File::open(path).ok()?;
    let metadata = file.metadata().ok()?;
    let len = metadata.len();
    let limit = dec_model::text_file::MAX_INPUT_BYTES;
    if !metadata.is_file() || !(LARGE_FROM_BYTES..=limit).contains(&len) {
        return None;
    }
    let mut bytes = Vec::new();
    // One byte more than the file, so that reading to its end needs no regrowth.
    bytes
        .try_reserve_exact(usize::try_from(len).ok()?.checked_add(1)?)
        .ok()?;
    advise_huge_pages(&mut bytes);
    file.take(limit + 1).read_to_end(&mut bytes).ok()?;
    if bytes.len() as u64 > limit {
        return None;
    }
    String::from_utf8(bytes).ok()
}

/// Asks the kernel to back the whole 2 MiB pages of `buffer`'s (unused) capacity with
/// transparent huge pages. Advice only: without it, or where the kernel declines, the
/// buffer is ordinary memory.
#[cfg(target_os = "linux")]
fn advise_huge_pages(buffer: &mut Vec<u8>) {
    const HUGE_PAGE: usize = 2 << 20;
    let start = buffer.as_mut_ptr() as usize;
    let end = start + buffer.capacity();
    let first = start.div_ceil(HUGE_PAGE) * HUGE_PAGE;
    let last = end / HUGE_PAGE * HUGE_PAGE;
    if last > first {
        // SAFETY: madvise(MADV_HUGEPAGE) on whole pages inside memory this Vec owns only
        // changes how the kernel backs them; their contents and validity are unchanged,
        // and an error (e.g. a kernel without huge pages) is harmless and ignored.
        unsafe {
            libc::madvise(
                first as *mut libc::c_void,
                last - first,
                libc::MADV_HUGEPAGE,
            );
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_buffer: &mut Vec<u8>) {}
