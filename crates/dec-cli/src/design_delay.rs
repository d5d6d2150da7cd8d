//! `dec design --delay T`: the fastest gains for a delay (`--fastest`) and root-pair
//! placement with a dominance check.

use std::path::Path;
use std::process::ExitCode;

use dec_model::{Model, Params};
use dec_stability::delay::{fastest_design, place_delayed, DelayError};
use dec_stability::{Gains, PoleRequest};
use serde::Serialize;

use crate::error::CliError;
use crate::input::print_stdout;

/// What `dec design` asks of the delayed model.
pub enum Request {
    /// `--fastest`.
    Fastest,
    /// `--natural-frequency/--damping` or `--poles`.
    Place(PoleRequest),
}

/// Options of the delayed design.
pub struct Options<'a> {
    /// `--allow-unstable`.
    pub allow_unstable: bool,
    /// `--allow-not-dominant`.
    pub allow_not_dominant: bool,
    /// `--write-params`.
    pub write_params: Option<&'a Path>,
}

fn error(e: DelayError) -> CliError {
    if e.is_input_error() {
        CliError::Input(e.to_string())
    } else {
        CliError::Failure(format!("delayed design: {e}"))
    }
}

fn write_params(model: &Model, gains: Gains, path: &Path) -> Result<(), CliError> {
    let mut params: Params = model.params().clone();
    params.controller.kp = gains.kp;
    params.controller.kd = gains.kd;
    Model::new(params.clone())
        .map_err(|e| CliError::Input(format!("the designed gains are invalid: {e}")))?;
    let mut text = serde_json::to_string_pretty(&params)
        .map_err(|e| CliError::Failure(format!("cannot serialise the parameters: {e}")))?;
    text.push('\n');
    let target = crate::output::resolve_target(path, "--write-params")?;
    crate::output::write_atomically(
        &target,
        |f| {
            use std::io::Write;
            f.write_all(text.as_bytes()).map_err(|e| {
                CliError::Failure(format!(
                    "--write-params: cannot write {}: {e}",
                    path.display()
                ))
            })
        },
        |e| {
            CliError::Failure(format!(
                "--write-params: cannot write {}: {e}",
                path.display()
            ))
        },
    )
}

fn print<T: Serialize>(value: &T) -> Result<(), CliError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::Failure(format!("cannot serialise the design: {e}")))?;
    text.push('\n');
    print_stdout(&text)
}

/// Runs the delayed design on `model` (its `controller.delay` is the delay).
pub fn run(model: &Model, request: Request, options: &Options<'_>) -> Result<ExitCode, CliError> {
    let delay = model.delay();
    if let Some(path) = options.write_params {
        crate::output::resolve_target(path, "--write-params")?;
    }
    match request {
        Request::Fastest => {
            let design = fastest_design(model, delay).map_err(error)?;
            if let Some(path) = options.write_params {
                write_params(model, design.gains, path)?;
            }
            print(&design)?;
        }
        Request::Place(pole_request) => {
            let design = place_delayed(
                model,
                delay,
                &pole_request,
                options.allow_unstable,
                options.allow_not_dominant,
            )
            .map_err(error)?;
            if let Some(path) = options.write_params {
                write_params(model, design.gains, path)?;
            }
            print(&design)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
