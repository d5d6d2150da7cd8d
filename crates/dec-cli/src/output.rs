//! Output files: where `--out` and `--plot` may write, and writing them atomically.
//!
//! A file is written to a temporary file beside its target and renamed into
//! place, so a failed run never leaves half a file. A symbolic link is written
//! through (the file it points to is replaced, the link kept); anything that is
//! not a regular file (a directory, a FIFO, a device) is refused up front, since
//! renaming over it would replace the special file itself.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::CliError;

/// Where a write to `path` (given with `flag`) lands: the link's target for a
/// symbolic link, else `path`. Refuses, as bad input, a missing folder, a
/// path without a file name, and an existing target that is not a regular file.
pub fn resolve_target(path: &Path, flag: &str) -> Result<PathBuf, CliError> {
    let refuse = |why: &str| CliError::Input(format!("{flag} {}: {why}", path.display()));
    let target = match fs::canonicalize(path) {
        Ok(resolved) => {
            let meta = fs::metadata(&resolved).map_err(|e| refuse(&e.to_string()))?;
            if !meta.is_file() {
                return Err(refuse("exists and is not a regular file"));
            }
            resolved
        }
        Err(_) => {
            if fs::symlink_metadata(path).is_ok() {
                return Err(refuse("is a link to a folder that does not exist"));
            }
            path.to_path_buf()
        }
    };
    if target.file_name().is_none() {
        return Err(refuse("is not a file name"));
    }
    let dir = parent(&target);
    if !dir.is_dir() {
        return Err(refuse("the folder does not exist"));
    }
    Ok(target)
}

fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Writes `fill`'s bytes to `target` (already resolved by [`resolve_target`])
/// through a temporary file in the same folder, then renames it into place.
/// The file keeps the permissions of the file it replaces, or gets rw-r--r--.
pub fn write_atomically<E>(
    target: &Path,
    fill: impl FnOnce(&mut fs::File) -> Result<(), E>,
    io_error: impl Fn(std::io::Error) -> E,
) -> Result<(), E> {
    let permissions = fs::metadata(target).ok().map(|m| m.permissions());
    let mut temp = tempfile::Builder::new()
        .prefix(".dec-")
        .suffix(".tmp")
        .tempfile_in(parent(target))
        .map_err(&io_error)?;
    fill(temp.as_file_mut())?;
    temp.as_file_mut().flush().map_err(&io_error)?;
    temp.as_file().sync_all().map_err(&io_error)?;
    if let Some(permissions) = permissions.or_else(default_permissions) {
        fs::set_permissions(temp.path(), permissions).map_err(&io_error)?;
    }
    temp.persist(target).map_err(|e| io_error(e.error))?;
    Ok(())
}

/// rw-r--r-- (tempfile creates rw-------, too private for an output file).
#[cfg(unix)]
fn default_permissions() -> Option<fs::Permissions> {
    use std::os::unix::fs::PermissionsExt;
    Some(fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn default_permissions() -> Option<fs::Permissions> {
    None
}
