//! `dec reproduce`: re-derive the paper's numbers and figures into a folder,
//! with a claim-by-claim report (`report.md`, `report.json`).
//!
//! Every verdict is decided by comparing computed numbers; every number in the output is
//! printed at 6 significant digits (or as "below ε" when it is rounding noise), so the
//! same build gives the same bytes and the committed copy in `docs/reproduction/` can be
//! checked byte for byte.

mod claim;
mod conditions;
mod counterexample;
mod delay;
mod figures;
mod gain;
mod lemma2;
mod noise;
mod posturography;
mod report;
mod stability_claims;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dec_model::Model;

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
    // A closed stdout is refused before the work; the file list is printed at the end.
    drop(crate::output::stdout()?);
    std::fs::create_dir_all(&args.out).map_err(|e| {
        CliError::Input(format!(
            "--out {}: cannot create the output folder: {e}",
            args.out.display()
        ))
    })?;
    let model = Model::human();
    let runs = conditions::condition_runs(&model)?;
    let sweep = gain::figure_sweep(&model)?;
    let (counter_model, counter_run) = counterexample::free_response()?;

    let mut claims = stability_claims::claims(1)?;
    claims.push(counterexample::claim(&counter_model, &counter_run)?);
    claims.push(lemma2::claim(&model, &runs));
    claims.extend(conditions::claims(&model, &runs)?);
    claims.extend(gain::claims(&model, &sweep)?);
    claims.extend(delay::claims()?);
    claims.push(posturography::claim(&model)?);
    claims.push(noise::claim()?);
    claim::number(&mut claims);

    let figures = figures::write_all(
        &args.out,
        &figures::FigureData {
            model: &model,
            conditions: &runs,
            sweep: &sweep,
            counterexample: (&counter_model, &counter_run),
        },
    )?;
    let mut files = report::write_all(&args.out, &claims, &figures)?;
    files.extend(figures.into_iter().map(|f| f.file));
    let listing: String = files
        .into_iter()
        .map(|file| display(&args.out.join(file)) + "\n")
        .collect();
    crate::output::print_stdout(&listing)?;
    Ok(ExitCode::SUCCESS)
}

fn display(path: &Path) -> String {
    path.display().to_string()
}
