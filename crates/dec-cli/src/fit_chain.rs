//! `dec fit --params chain.json --frf FILE...`: a chain's module gains (and optionally the
//! gravity-compensation fractions and the delay) fitted to the FRFs of several outputs
//! (`dec_fit::chain::fit_chain`), from the files `dec frf --measured --columns
//! t,tilt,A,B` or `dec frf --params chain.json` write.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dec_fit::chain::{chain_dataset, fit_chain, parse_chain_bounds, parse_chain_free};
use dec_fit::{FitError, SearchSettings};

use crate::error::CliError;
use crate::input::{print_stdout, read_text};

/// What the chain path takes from `dec fit`'s arguments.
pub(crate) struct ChainFitArgs<'a> {
    /// The chain file and its text.
    pub params: (&'a Path, &'a str),
    /// --frf.
    pub frf: &'a [PathBuf],
    /// --free (default: kp and kd of every joint).
    pub free: Option<&'a str>,
    /// --bounds.
    pub bounds: Option<&'a str>,
    /// The search settings.
    pub search: SearchSettings,
    /// --write-params, resolved.
    pub write_params: Option<&'a Path>,
}

/// Runs the chain fit.
pub(crate) fn run(args: ChainFitArgs<'_>) -> Result<ExitCode, CliError> {
    let (path, text) = args.params;
    let chain = crate::chain_input::chain_from_text(path, text, None)?;
    let params = chain.params().clone();
    let free = parse_chain_free(args.free.unwrap_or("kp,kd"), &params)
        .map_err(|e| CliError::Input(format!("--free: {e}")))?;
    let bounds = match args.bounds {
        Some(text) => parse_chain_bounds(text, &params)
            .map_err(|e| CliError::Input(format!("--bounds: {e}")))?,
        None => Vec::new(),
    };
    let mut files = Vec::with_capacity(args.frf.len());
    for frf in args.frf {
        files.push((frf.display().to_string(), read_text(frf, "FRF")?));
    }
    let data = chain_dataset(&files, &params).map_err(|e| CliError::Input(e.to_string()))?;
    let mut options = args.search.options(free);
    options.bounds = bounds;
    let report = fit_chain(&data, &params, &options).map_err(|e| match &e {
        FitError::Bounds { .. } => CliError::Input(format!("--bounds: {e}")),
        FitError::UnknownParameter { .. } | FitError::ParameterUnavailable { .. } => {
            CliError::Input(format!("--free: {e}"))
        }
        _ if e.is_bad_input() => CliError::Input(e.to_string()),
        _ => CliError::Failure(e.to_string()),
    })?;
    let out = crate::fit::pretty(&report)?;
    if let Some(target) = args.write_params {
        let text = crate::fit::pretty(&report.fit.fitted_params)?;
        crate::fit::write_params_file(target, text.as_bytes())?;
    }
    print_stdout(&out)?;
    if !report.identifiable {
        eprintln!(
            "warning: the fit is not identifiable (flat direction: {}; fitted linear regime: {}): the values are not an answer",
            report.fit.flat_direction, report.fitted_regime
        );
    }
    Ok(ExitCode::SUCCESS)
}
