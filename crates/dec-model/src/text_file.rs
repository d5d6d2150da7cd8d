//! Reading a user's text file (parameters, scenarios, uncertainty boxes, FRF files,
//! recordings) with a size limit, shared by the `dec` CLI and the Python module so that
//! both accept the same files and word the same errors.

use std::io::Read;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// The largest input file read, in bytes (a samples CSV of a few million rows fits;
/// `/dev/zero` or a wrong file does not exhaust memory).
pub const MAX_INPUT_BYTES: u64 = 256 * 1024 * 1024;

/// Why a text file could not be read. Every message names the kind of file (`what`,
/// e.g. "parameter") and its path.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The file cannot be opened or read.
    #[error("cannot read {what} file {}: {source}", path.display())]
    Io {
        /// The kind of file.
        what: String,
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_INPUT_BYTES`].
    #[error("{what} file {} is larger than {} MiB", path.display(), MAX_INPUT_BYTES / (1024 * 1024))]
    TooLarge {
        /// The kind of file.
        what: String,
        /// The file.
        path: PathBuf,
    },
    /// The file is not UTF-8 text.
    #[error("{what} file {} is not UTF-8 text: {source}", path.display())]
    NotText {
        /// The kind of file.
        what: String,
        /// The file.
        path: PathBuf,
        /// Where the first invalid byte is.
        source: std::string::FromUtf8Error,
    },
}

/// Reads a whole text file of at most [`MAX_INPUT_BYTES`]; a leading UTF-8 byte-order
/// mark (which editors on some systems add) is dropped. `what` names the kind of file in
/// errors ("cannot read parameter file params.json: ...").
pub fn read_text(path: &Path, what: &str) -> Result<String, ReadError> {
    let cannot = |source: std::io::Error| ReadError::Io {
        what: what.to_string(),
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = buffer_for(&file);
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(ReadError::TooLarge {
            what: what.to_string(),
            path: path.to_path_buf(),
        });
    }
    let text = String::from_utf8(bytes).map_err(|source| ReadError::NotText {
        what: what.to_string(),
        path: path.to_path_buf(),
        source,
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Files from this size on get a buffer backed by transparent huge pages.
const HUGE_PAGES_FROM_BYTES: u64 = 1 << 20;

/// An empty buffer for reading `file`: sized to a regular file's length (plus the one
/// byte that reaching its end needs), so reading it never regrows and copies the buffer;
/// for a file of [`HUGE_PAGES_FROM_BYTES`] or more, advised for transparent huge pages.
/// A 63 MB recording read into fresh 4 KiB pages took 15 000 page faults, about 40 ms of
/// system time, more than half the parse (docs/performance.md); 2 MiB pages take about
/// 30. The file is still read with `read`, not memory-mapped, so a file truncated by
/// another program meanwhile yields a shorter text, never a SIGBUS. Pipes, special files
/// and files over the limit get an ordinary growing buffer.
fn buffer_for(file: &std::fs::File) -> Vec<u8> {
    let mut bytes = Vec::new();
    let Ok(metadata) = file.metadata() else {
        return bytes;
    };
    let len = metadata.len();
    if !metadata.is_file() || len > MAX_INPUT_BYTES {
        return bytes;
    }
    let Some(capacity) = usize::try_from(len).ok().and_then(|n| n.checked_add(1)) else {
        return bytes;
    };
    if bytes.try_reserve_exact(capacity).is_ok() && len >= HUGE_PAGES_FROM_BYTES {
        advise_huge_pages(&mut bytes);
    }
    bytes
}

/// Asks the kernel to back the whole 2 MiB pages of `buffer`'s (unused) capacity with
/// transparent huge pages. Advice only: where the kernel declines (THP set to `never`),
/// the buffer is ordinary memory.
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
        // and an error (a kernel without huge pages) is harmless and ignored.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_kind_and_the_file() {
        let missing = read_text(Path::new("/nonexistent/p.json"), "parameter")
            .expect_err("a missing file is an error");
        let message = missing.to_string();
        assert!(
            message.starts_with("cannot read parameter file /nonexistent/p.json: "),
            "{message}"
        );
    }

    #[test]
    fn a_byte_order_mark_is_dropped_and_non_utf8_refused() {
        let dir = std::env::temp_dir().join(format!("dec-text-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let bom = dir.join("bom.json");
        std::fs::write(&bom, "\u{feff}{}").expect("write");
        assert_eq!(read_text(&bom, "scenario").expect("readable"), "{}");
        let binary = dir.join("bin.json");
        std::fs::write(&binary, [0xff, 0xfe, 0x00]).expect("write");
        let message = read_text(&binary, "scenario")
            .expect_err("not UTF-8")
            .to_string();
        assert!(message.contains("is not UTF-8 text"), "{message}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
