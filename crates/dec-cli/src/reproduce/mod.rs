//! `dec reproduce`: re-derive the paper's numbers and figures into a folder,
//! with a claim-by-claim report (`report.md`, `report.json`).

mod claim;
mod report;
mod stability_claims;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::error::CliError;

/// Arguments of `dec reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder to write into (created if missing; files in it are replaced).
    #[arg(long, value_name = "DIR", default_value = "reproduction")]
    out: PathBuf,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    std::fs::create_dir_all(&args.out).map_err(|e| {
        CliError::Input(format!(
            "cannot create output folder {}: {e}",
            args.out.display()
        ))
    })?;
    let mut claims = Vec::new();
    claims.extend(stability_claims::claims(claims.len() + 1)?);
    let files = report::write_all(&args.out, &claims)?;
    for file in files {
        println!("{}", display(&args.out.join(file)));
    }
    Ok(ExitCode::SUCCESS)
}

fn display(path: &Path) -> String {
    path.display().to_string()
}
