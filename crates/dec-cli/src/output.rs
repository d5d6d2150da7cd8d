//! Output files and stdout: where `--out`, `--plot` and `--write-params` may write,
//! writing them atomically, and writing stdout with the CLI's exit-code policy.
//!
//! A file is written to a temporary file beside its target and renamed into
//! place, so a failed run never leaves half a file (nor a new empty one). A
//! symbolic link is written through (the file it points to is replaced, the
//! link kept); anything that is not a regular file (a directory, a FIFO, a
//! device) is refused up front, since renaming over it would replace the
//! special file itself. An output that is one of the command's input files
//! (same path once links are resolved, or the same inode through a hard link),
//! or two outputs that are the same file, are refused before any work
//! ([`refuse_overwriting_inputs`]). Temporary files are registered while they
//! live: SIGINT, SIGTERM or SIGHUP remove them before the process exits with
//! 128 + the signal number ([`install_signal_cleanup`]).

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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

/// What makes two paths the same file: the absolute path with every link
/// resolved (for a file that does not exist yet: its resolved folder and its
/// name), and the device and inode of an existing file (hard links share it).
#[derive(Debug, PartialEq, Eq)]
struct FileIdentity {
    resolved: PathBuf,
    inode: Option<(u64, u64)>,
}

impl FileIdentity {
    fn of(path: &Path) -> Self {
        let resolved = fs::canonicalize(path).unwrap_or_else(|_| {
            let folder = fs::canonicalize(parent(path)).unwrap_or_else(|_| parent(path).into());
            match path.file_name() {
                Some(name) => folder.join(name),
                None => folder,
            }
        });
        Self {
            inode: inode(&resolved),
            resolved,
        }
    }

    fn same_file(&self, other: &Self) -> bool {
        self.resolved == other.resolved
            || matches!((self.inode, other.inode), (Some(a), Some(b)) if a == b)
    }
}

#[cfg(unix)]
fn inode(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode(_path: &Path) -> Option<(u64, u64)> {
    None
}

/// Refuses (exit 2, before any work) an output that is the same file as an input
/// or as another output. `inputs` and `outputs` are (flag, path) pairs, e.g.
/// `("--params", p)` and `("--out", o)`; every command calls this with all of its
/// files, including the ones an input file names (a scenario's samples CSV).
pub fn refuse_overwriting_inputs(
    inputs: &[(&str, &Path)],
    outputs: &[(&str, &Path)],
) -> Result<(), CliError> {
    let inputs: Vec<_> = inputs
        .iter()
        .map(|&(flag, path)| (flag, path, FileIdentity::of(path)))
        .collect();
    let outputs: Vec<_> = outputs
        .iter()
        .map(|&(flag, path)| (flag, path, FileIdentity::of(path)))
        .collect();
    for (i, (flag, path, identity)) in outputs.iter().enumerate() {
        if let Some((input_flag, input_path, _)) = inputs
            .iter()
            .find(|(_, _, other)| identity.same_file(other))
        {
            return Err(CliError::Input(format!(
                "{flag} {} is the input file {input_flag} {}: refusing to overwrite an input; \
                 choose another output file",
                path.display(),
                input_path.display()
            )));
        }
        if let Some((other_flag, other_path, _)) = outputs[..i]
            .iter()
            .find(|(_, _, other)| identity.same_file(other))
        {
            return Err(CliError::Input(format!(
                "{flag} {} and {other_flag} {} are the same file: give each output its own file",
                path.display(),
                other_path.display()
            )));
        }
    }
    Ok(())
}

/// Temporary files alive now, removed by the signal handler.
static LIVE_TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live_temporaries() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the lock leaves a list that is still usable.
    LIVE_TEMPORARIES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Starts the thread that, on SIGINT, SIGTERM or SIGHUP, removes every live
/// temporary file and exits with 128 + the signal number (130 for Ctrl-C, 143
/// for `kill`). Call once, at the start of `main`.
pub fn install_signal_cleanup() -> Result<(), CliError> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .map_err(|e| CliError::Failure(format!("cannot install the signal handlers: {e}")))?;
    std::thread::Builder::new()
        .name("signal-cleanup".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                for path in live_temporaries().iter() {
                    let _ = fs::remove_file(path);
                }
                std::process::exit(128 + signal);
            }
        })
        .map_err(|e| CliError::Failure(format!("cannot start the signal handler: {e}")))?;
    Ok(())
}

/// Keeps a temporary file's path in the signal handler's list while it lives.
struct Registered(PathBuf);

impl Registered {
    fn new(path: &Path) -> Self {
        live_temporaries().push(path.to_path_buf());
        Self(path.to_path_buf())
    }
}

impl Drop for Registered {
    fn drop(&mut self) {
        let mut live = live_temporaries();
        if let Some(i) = live.iter().position(|p| *p == self.0) {
            live.swap_remove(i);
        }
    }
}

/// A complete temporary file waiting to be renamed onto its target
/// ([`Staged::commit`]); dropped, it is removed.
pub struct Staged {
    // Field order is drop order: the file is removed before it leaves the list.
    temp: tempfile::NamedTempFile,
    target: PathBuf,
    _registered: Registered,
}

/// Writes `fill`'s bytes to a temporary file beside `target` (already resolved by
/// [`resolve_target`]), flushed to disk, with the permissions of the file it will
/// replace (or rw-r--r--): a full disk or any other write error shows here, before
/// the target is touched.
pub fn stage<E>(
    target: &Path,
    fill: impl FnOnce(&mut fs::File) -> Result<(), E>,
    io_error: impl Fn(io::Error) -> E,
) -> Result<Staged, E> {
    let permissions = fs::metadata(target).ok().map(|m| m.permissions());
    let mut temp = tempfile::Builder::new()
        .prefix(".dec-")
        .suffix(".tmp")
        .tempfile_in(parent(target))
        .map_err(&io_error)?;
    let registered = Registered::new(temp.path());
    fill(temp.as_file_mut())?;
    temp.as_file_mut().flush().map_err(&io_error)?;
    temp.as_file().sync_all().map_err(&io_error)?;
    if let Some(permissions) = permissions.or_else(default_permissions) {
        fs::set_permissions(temp.path(), permissions).map_err(&io_error)?;
    }
    Ok(Staged {
        temp,
        target: target.to_path_buf(),
        _registered: registered,
    })
}

impl Staged {
    /// Renames the temporary file onto its target.
    pub fn commit<E>(self, io_error: impl Fn(io::Error) -> E) -> Result<(), E> {
        let Staged {
            temp,
            target,
            _registered,
        } = self;
        temp.persist(&target).map_err(|e| io_error(e.error))?;
        Ok(())
    }
}

/// Writes `fill`'s bytes to `target` (already resolved by [`resolve_target`])
/// through a temporary file in the same folder, then renames it into place.
/// The file keeps the permissions of the file it replaces, or gets rw-r--r--.
pub fn write_atomically<E>(
    target: &Path,
    fill: impl FnOnce(&mut fs::File) -> Result<(), E>,
    io_error: impl Fn(io::Error) -> E,
) -> Result<(), E> {
    stage(target, fill, &io_error)?.commit(&io_error)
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

/// Whether file descriptor 1 was closed when the process started.
static STDOUT_WAS_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Notes whether descriptor 1 is closed (`dec ... >&-`), run by the C runtime before
/// Rust's: Rust's start-up puts /dev/null (read-write) on a closed standard descriptor
/// before `main`, after which a closed stdout and a caller's read-write /dev/null
/// (Python's `subprocess.DEVNULL`, Node's `stdio: 'ignore'`, systemd) cannot be told
/// apart. Functions in `.init_array` run before the C `main` that starts Rust's runtime,
/// so this sees the descriptors as the caller left them. A /dev/null on descriptor 1 is
/// an ordinary output: what is written there is discarded, as the caller asked.
#[cfg(target_os = "linux")]
extern "C" fn note_closed_stdout() {
    // SAFETY: F_GETFD only reads descriptor 1's flags; -1 (EBADF) means it is closed.
    if unsafe { libc::fcntl(libc::STDOUT_FILENO, libc::F_GETFD) } == -1 {
        STDOUT_WAS_CLOSED.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

#[cfg(target_os = "linux")]
#[used]
#[link_section = ".init_array"]
static NOTE_CLOSED_STDOUT: extern "C" fn() = note_closed_stdout;

/// Locked stdout, refused (exit 3) when file descriptor 1 was closed at start
/// (`dec ... >&-`, detected on Linux): Rust's stdout would silently discard every byte
/// then. A /dev/null opened by the caller, read-only, write-only or read-write, is
/// written like any other output. Call it only when stdout is the chosen output.
pub fn stdout() -> Result<io::StdoutLock<'static>, CliError> {
    if STDOUT_WAS_CLOSED.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(CliError::Failure(
            "cannot write output: stdout is closed (Bad file descriptor)".to_string(),
        ));
    }
    Ok(io::stdout().lock())
}

/// The outcome of writing stdout: a closed pipe (`dec ... | head`, EPIPE) is the
/// reader's choice and ends normally; any other error (a full disk, ENOSPC) is a
/// failure (exit 3).
pub fn stdout_result(written: io::Result<()>) -> Result<(), CliError> {
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::Failure(format!("cannot write output: {e}"))),
    }
}

/// Writes `text` to stdout with [`stdout`]'s and [`stdout_result`]'s policy.
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    let mut out = stdout()?;
    stdout_result(out.write_all(text.as_bytes()).and_then(|()| out.flush()))
}

/// Writes `text` to the file `--out` named (`path` as given, for messages; `target` as
/// resolved by [`resolve_target`]) atomically, or to stdout when there is no `--out`.
pub fn write_text_or_print(out: Option<(&Path, &Path)>, text: &str) -> Result<(), CliError> {
    match out {
        Some((path, target)) => {
            let fail =
                |e: io::Error| CliError::Failure(format!("cannot write {}: {e}", path.display()));
            write_atomically(
                target,
                |file| file.write_all(text.as_bytes()).map_err(fail),
                fail,
            )
        }
        None => print_stdout(text),
    }
}

/// `value` as pretty JSON with a final newline, every negative zero written as `0.0`
/// (`dec_model::json_text::pretty_json`, shared with the library front ends).
pub fn json_text(value: &impl serde::Serialize, what: &str) -> Result<String, CliError> {
    dec_model::json_text::pretty_json(value)
        .map_err(|e| CliError::Failure(format!("cannot serialise {what}: {e}")))
}

/// `v` with a negative zero made positive (-0.0 + 0.0 = +0.0 in IEEE 754 arithmetic),
/// for number writers (CSV) that print the sign of zero.
pub fn unsigned_zero(v: f64) -> f64 {
    v + 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_loses_its_sign_outside_strings() {
        let text = json_text(
            &serde_json::json!({"x": -0.0_f64, "y": [0.0_f64, -0.0_f64]}),
            "t",
        )
        .unwrap();
        assert!(!text.contains("-0"), "{text}");
        assert_eq!(unsigned_zero(-0.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(unsigned_zero(-1.5), -1.5);
    }

    #[test]
    fn the_same_file_by_every_route() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("p.json");
        fs::write(&input, "{}").unwrap();
        let refused = |output: &Path| {
            refuse_overwriting_inputs(&[("--params", &input)], &[("--out", output)]).is_err()
        };
        assert!(refused(&input));
        assert!(refused(&dir.path().join(".").join("p.json")));
        let hard = dir.path().join("hard.json");
        fs::hard_link(&input, &hard).unwrap();
        assert!(refused(&hard));
        #[cfg(unix)]
        {
            let soft = dir.path().join("soft.json");
            std::os::unix::fs::symlink(&input, &soft).unwrap();
            assert!(refused(&soft));
        }
        assert!(!refused(&dir.path().join("other.json")));
        // Two outputs that do not exist yet but are one path.
        let new = dir.path().join("new.csv");
        let twice = refuse_overwriting_inputs(&[], &[("--out", &new), ("--plot", &new)]);
        assert!(twice.unwrap_err().to_string().contains("same file"));
    }

    #[test]
    fn a_dropped_stage_leaves_nothing_and_leaves_the_list() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        let staged = stage(&target, |f| f.write_all(b"x"), |e| e).unwrap();
        let temp = staged.temp.path().to_path_buf();
        assert!(live_temporaries().contains(&temp));
        drop(staged);
        assert!(!live_temporaries().contains(&temp));
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
        let failed: Result<Staged, io::Error> =
            stage(&target, |_| Err(io::Error::other("full")), |e| e);
        assert!(failed.is_err());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
