//! `dec stability`: the stability report as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use dec_stability::delay::analyse_delayed;
use dec_stability::Verdict;

use crate::error::CliError;
use crate::input::{load_model, print_stdout};

/// Arguments of `dec stability`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Feedback delay τ in s, overriding the file's `controller.delay`.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// Exit with status 1 when the verdict is `unstable`, 4 when it is `undecided`.
    #[arg(long)]
    fail_unstable: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let model = crate::delay_arg::apply(load_model(args.params.as_deref())?, args.delay)?;
    let report = analyse_delayed(&model).map_err(|e| {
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
    Ok(match (args.fail_unstable, report.verdict) {
        (true, Verdict::Unstable) => ExitCode::from(1),
        (true, Verdict::Undecided) => ExitCode::from(4),
        _ => ExitCode::SUCCESS,
    })
}
