//! `dec stability`: the stability report as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use dec_stability::{analyse, Verdict};

use crate::error::CliError;
use crate::input::{load_model, print_stdout};

/// Arguments of `dec stability`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Exit with status 1 when the verdict is `unstable`.
    #[arg(long)]
    fail_unstable: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let model = load_model(args.params.as_deref())?;
    let report = analyse(&model).map_err(|e| {
        let source = args
            .params
            .as_ref()
            .map_or("the human preset".to_string(), |p| p.display().to_string());
        if e.is_input_error() {
            CliError::Input(format!("{source}: {e}"))
        } else {
            CliError::Failure(format!("stability analysis of {source}: {e}"))
        }
    })?;
    let text = crate::output::json_text(&report, "the report")?;
    print_stdout(&text)?;
    Ok(
        if args.fail_unstable && report.verdict == Verdict::Unstable {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        },
    )
}
