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
    let mut bytes = Vec::new();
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
