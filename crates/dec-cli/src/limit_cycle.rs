//! `dec limit-cycle --params chain.json [--delay T]`: the chain's self-sustained sway
//! oscillations with no input (`dec_sim::chain_limit_cycle`): shooting on the autonomous
//! flow from a settling simulation and from every describing-function prediction, each
//! cycle's period, sway per segment, Floquet multipliers and stability (stable or
//! unstable), with its prediction beside it; no cycle found is a typed reason in the
//! report (exit 0), never a made-up cycle.

use std::path::PathBuf;
use std::process::ExitCode;

use dec_model::chain::is_chain_document;
use dec_sim::chain_limit_cycle::{chain_limit_cycle, LimitCycleOptions};

use crate::error::CliError;
use crate::input::read_text;

/// Arguments of `dec limit-cycle`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Chain parameter file (JSON with `segments`, docs/multilink.md).
    #[arg(long, value_name = "FILE")]
    params: PathBuf,
    /// Feedback delay τ in s, replacing every module's delay.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// Grid step of the shooting at most, s (also at most a quarter of the shortest delay).
    #[arg(long, value_name = "H", default_value_t = dec_sim::chain_periodic::DEFAULT_GRID_STEP, allow_hyphen_values = true)]
    grid_step: f64,
    /// The legs' initial lean of the settling simulation, rad.
    #[arg(long, value_name = "RAD", default_value_t = dec_sim::chain_limit_cycle::DEFAULT_PERTURBATION, allow_hyphen_values = true)]
    perturbation: f64,
    /// Length of the settling simulation, s.
    #[arg(long, value_name = "S", default_value_t = dec_sim::chain_limit_cycle::DEFAULT_SETTLE, allow_hyphen_values = true)]
    settle: f64,
    /// Write the JSON report to FILE (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let outputs: Vec<(&str, &std::path::Path)> =
        args.out.iter().map(|p| ("--out", p.as_path())).collect();
    crate::output::refuse_overwriting_inputs(&[("--params", args.params.as_path())], &outputs)?;
    let out_target = match &args.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => {
            drop(crate::output::stdout()?);
            None
        }
    };
    let text = read_text(&args.params, "parameter")?;
    if !is_chain_document(&text) {
        return Err(CliError::Input(format!(
            "{}: not a chain (no `segments`): limit cycles are computed for a chain, whose \
             upper dead bands act on its states",
            args.params.display()
        )));
    }
    let chain = crate::chain_input::chain_from_text(&args.params, &text, args.delay)?;
    let options = LimitCycleOptions {
        grid_step: args.grid_step,
        perturbation: args.perturbation,
        settle: args.settle,
    };
    let report = chain_limit_cycle(chain.params(), &options).map_err(|e| match e {
        dec_sim::chain_limit_cycle::LimitCycleError::Option { field, message } => {
            CliError::Input(format!("--{}: {message}", field.replace('_', "-")))
        }
        other => CliError::Input(format!("{}: {other}", args.params.display())),
    })?;
    let json = crate::output::json_text(&report, "the report")?;
    let out = args.out.as_deref().zip(out_target.as_deref());
    crate::output::write_text_or_print(out, &json)?;
    Ok(ExitCode::SUCCESS)
}
