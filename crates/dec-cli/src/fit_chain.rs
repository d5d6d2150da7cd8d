//! `dec fit --params chain.json --frf FILE...`: a chain's module gains (and optionally the
//! gravity-compensation fractions and the delay) fitted to the FRFs of several outputs
//! (`dec_fit::chain::fit_chain`), from the files `dec frf --measured --columns
//! t,tilt,A,B` or `dec frf --params chain.json` write.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dec_fit::chain::{
    chain_dataset, fit_chain, parse_chain_bounds, parse_chain_free, ChainDataset, ChainFitReport,
    ChainOutput,
};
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
    /// --plot: where it lands (resolved) and the name given (its extension sets the format).
    pub plot: Option<(&'a Path, &'a Path)>,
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
    if let Some((target, named)) = args.plot {
        let svg = plot(&data, &report)?;
        crate::fit::write_plot(target, &crate::plot::encode_for(named, &svg)?)?;
    }
    if let Some(target) = args.write_params {
        let text = crate::fit::pretty(&report.fit.fitted_params)?;
        crate::fit::write_params_file(target, text.as_bytes())?;
    }
    print_stdout(&out)?;
    crate::fit::warn_unconfirmed(
        &report.fit.global_optimum,
        &report.fit.not_confirmed_reasons,
    );
    if !report.identifiable {
        eprintln!(
            "warning: the fit is not identifiable (flat direction: {}; fitted linear regime: {}): the values are not an answer",
            report.fit.flat_direction, report.fitted_regime
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The fit's figure: the dataset's entries (one per amplitude and output) gathered into
/// one column per amplitude (in the order first met), each output's measured bins with the
/// fitted model at them.
fn plot(data: &ChainDataset, report: &ChainFitReport) -> Result<String, CliError> {
    use dec_plot::chain_frf::{chain_fit_svg, FitAmplitude, FitOutput};
    let curves = crate::fit::curves(
        &data.data,
        &[crate::fit::model_bins(&report.fit.amplitudes)],
    );
    let segments = report.fit.fitted_params.segments.len();
    let mut columns: Vec<FitAmplitude> = Vec::new();
    for ((curve, output), entry) in curves
        .into_iter()
        .zip(&data.outputs)
        .zip(&data.data.amplitudes)
    {
        let (name, index) = match output {
            ChainOutput::Segment(i) => (report.fit.fitted_params.segments[*i].name.clone(), *i),
            ChainOutput::Com => (dec_sim::chain_frf::COM_OUTPUT.to_string(), segments),
        };
        let fit_output = FitOutput {
            name,
            index,
            points: curve.points,
        };
        let same = |p: f64| (p - entry.peak_to_peak).abs() <= 1e-9 * entry.peak_to_peak.abs();
        match columns.iter_mut().find(|c| same(c.peak_to_peak)) {
            Some(column) => column.outputs.push(fit_output),
            None => columns.push(FitAmplitude {
                peak_to_peak: entry.peak_to_peak,
                outputs: vec![fit_output],
            }),
        }
    }
    Ok(chain_fit_svg(
        &columns,
        Some(crate::fit::fit_caption(
            "chain",
            &report.fit.parameters,
            report.fit.cost,
        )),
    )?)
}
