//! `dec reproduce`: re-derive the paper's numbers and figures into a folder, with a
//! claim-by-claim report (`report.md`, `report.json`). The computation is
//! `dec_reproduce::run`; this module gives it a folder sink that writes each file
//! atomically (`output::write_atomically`) and prints the files written.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dec_reproduce::{FileSink, ReproduceError, SinkError};

use crate::error::CliError;

/// Arguments of `dec reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder to write into (created if missing; files in it are replaced).
    #[arg(long, value_name = "DIR", default_value = "reproduction")]
    out: PathBuf,
}

/// Writes each file atomically into the folder.
struct Folder<'a>(&'a Path);

impl FileSink for Folder<'_> {
    fn write_file(&mut self, name: &str, contents: &[u8]) -> Result<(), SinkError> {
        use std::io::Write;
        let path = self.0.join(name);
        let fail = |source: std::io::Error| SinkError {
            file: path.display().to_string(),
            source,
        };
        crate::output::write_atomically(&path, |file| file.write_all(contents).map_err(fail), fail)
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    // A closed stdout is refused before the work; the file list is printed at the end.
    drop(crate::output::stdout()?);
    std::fs::create_dir_all(&args.out).map_err(|e| {
        CliError::Input(format!(
            "--out {}: cannot create the output folder: {e}",
            args.out.display()
        ))
    })?;
    let summary = dec_reproduce::run(&mut Folder(&args.out)).map_err(failure)?;
    let listing: String = summary
        .files
        .iter()
        .map(|file| args.out.join(file).display().to_string() + "\n")
        .collect();
    crate::output::print_stdout(&listing)?;
    Ok(ExitCode::SUCCESS)
}

/// Every reproduction error is a failure (exit 3): its inputs are the paper's, and a
/// file that cannot be written is an output failure.
fn failure(e: ReproduceError) -> CliError {
    CliError::Failure(e.to_string())
}
