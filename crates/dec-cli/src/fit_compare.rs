//! `dec fit --compare dec,ic,ic-reweighting`: each model fitted to the same files under the
//! same noise model and ranked (`dec_fit::compare`).

use std::path::Path;
use std::process::ExitCode;

use dec_fit::{
    compare, CompareModel, CompareOptions, CompareText, CompareTexts, ComparisonReport, FitError,
};

use crate::error::CliError;
use crate::fit::{load_ic, pretty};
use crate::input::{load_model, print_stdout};

/// The comparison's options from the per-model flags, checked before any file is read
/// (the search settings are set by the caller).
pub(crate) fn options(
    models: Vec<CompareModel>,
    texts: &CompareTexts,
) -> Result<CompareOptions, CliError> {
    CompareOptions::from_texts(models, texts).map_err(|(text, e)| {
        let flag = match text {
            CompareText::FreeDec => "--free-dec",
            CompareText::FreeIc => "--free-ic",
            CompareText::Reweight => "--reweight",
            CompareText::BoundsDec => "--bounds-dec",
            CompareText::BoundsIc => "--bounds-ic",
        };
        CliError::Input(format!("{flag}: {e}"))
    })
}

/// Runs the comparison and prints its report; with `plot` (the resolved target and the
/// path as given, whose extension names the format) also draws every model over the data.
pub(crate) fn run(
    data: &dec_fit::Dataset,
    options: CompareOptions,
    (params_dec, params_ic): (Option<&Path>, Option<&Path>),
    plot: Option<(&Path, &Path)>,
) -> Result<ExitCode, CliError> {
    let dec = load_model(params_dec)?;
    let ic = load_ic(params_ic)?;
    let report = compare(data, dec.params(), &ic, &options).map_err(|e| match &e {
        FitError::Params(_) => CliError::Input(e.to_string()),
        _ if e.is_bad_input() => CliError::Input(e.to_string()),
        _ => CliError::Failure(e.to_string()),
    })?;
    let out = pretty(&report)?;
    if let Some((target, named)) = plot {
        let svg = figure(data, &report)?;
        crate::fit::write_plot(target, &crate::plot::encode_for(named, &svg)?)?;
    }
    print_stdout(&out)?;
    if let Some(line) = unconfirmed_warning(&report) {
        eprintln!("{line}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The one `warning:` line naming every model whose optimum is not confirmed, each with
/// its reasons (`None` when every optimum is confirmed).
fn unconfirmed_warning(report: &ComparisonReport) -> Option<String> {
    let unconfirmed: Vec<String> = report
        .models
        .iter()
        .filter(|m| m.global_optimum == dec_fit::GlobalOptimum::NotConfirmed)
        .map(|m| {
            format!(
                "{} ({})",
                m.model.name(),
                m.not_confirmed_reasons.join("; ")
            )
        })
        .collect();
    (!unconfirmed.is_empty()).then(|| {
        format!(
            "warning: global optimum not confirmed for {}; the ranking uses their costs as found",
            unconfirmed.join(", ")
        )
    })
}

/// A compared model's name in the caption.
fn short(model: CompareModel) -> &'static str {
    match model {
        CompareModel::Dec => "DEC",
        CompareModel::Ic => "IC",
        CompareModel::IcReweighting => "IC, W_p per amplitude",
    }
}

/// A compared model's legend label.
fn label(model: CompareModel) -> &'static str {
    match model {
        CompareModel::Dec => "DEC fit",
        CompareModel::Ic => "IC fit",
        CompareModel::IcReweighting => "IC fit, W_p per amplitude",
    }
}

/// The comparison's figure: the measured bins and every model's FRF at them, one column
/// per amplitude, a caption line per model with its fitted values (SI units), cost and
/// rank.
fn figure(data: &dec_fit::Dataset, report: &ComparisonReport) -> Result<String, CliError> {
    let models: Vec<Vec<Vec<num_complex::Complex64>>> =
        report.models.iter().map(|m| m.model_bins.clone()).collect();
    let labels: Vec<String> = report
        .models
        .iter()
        .map(|m| label(m.model).to_string())
        .collect();
    let criterion = match report.criterion {
        dec_fit::Criterion::Aic => "AIC",
        dec_fit::Criterion::Aicc => "AICc",
    };
    let sig = dec_plot::frf_figure::sig3;
    let mut lines = vec![format!(
        "fitted values in SI units; C the cost under the data's shared noise model, models ranked by {criterion}"
    )];
    lines.extend(report.models.iter().map(|m| {
        let values: Vec<String> = m
            .values
            .iter()
            .map(|v| format!("{} = {}", v.name.replace('_', " "), sig(v.value)))
            .collect();
        format!(
            "{}: {}; C = {}, rank {}",
            short(m.model),
            values.join(", "),
            sig(m.cost),
            m.rank
        )
    }));
    let caption = lines.join("\n");
    Ok(dec_plot::fit::fit_svg(
        &crate::fit::curves(data, &models),
        &labels,
        Some(caption),
    )?)
}
