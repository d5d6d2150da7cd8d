//! `dec frf --measured FILE --columns T,TILT,SWAY1,SWAY2,...`: the measured FRF of several
//! sway columns of one recording (`dec_signal::measured_outputs::measured_outputs_report`),
//! each under `outputs.<name>`, the layout of a chain's model FRF per amplitude.

use std::path::Path;

use dec_signal::measured_outputs::{
    measured_outputs_report, measured_outputs_table, MeasuredOutputsError,
};
use dec_signal::recording::GapPolicy;

use crate::error::CliError;
use crate::frf::{json_text, measured_request, refusal, Args, Format};

/// The report as JSON or CSV (no figure: `--plot` is refused for several columns).
pub(crate) fn measured_outputs(
    args: &Args,
    path: &Path,
    sways: &[String],
) -> Result<(String, Option<String>), CliError> {
    if args.plot.is_some() {
        return Err(CliError::Input(
            "--plot: not drawn for several sway columns yet (the JSON and CSV give every output)"
                .to_string(),
        ));
    }
    let file = path.display().to_string();
    let (request, peak_to_peak) = measured_request(args)?;
    let gaps = if args.fill_gaps {
        GapPolicy::Interpolate
    } else {
        GapPolicy::Refuse
    };
    let columns = args.recording.read_sway_columns(path, gaps, sways)?;
    let warnings: Vec<String> = columns
        .first()
        .map(|(_, r)| r.layout.warnings.clone())
        .unwrap_or_default();
    let report =
        measured_outputs_report(columns, &file, &request, peak_to_peak).map_err(|e| match e {
            MeasuredOutputsError::Request { output, source } => {
                let inner = refusal(&file, source);
                match inner {
                    CliError::Input(m) => CliError::Input(format!("{m} (sway column '{output}')")),
                    other => other,
                }
            }
            MeasuredOutputsError::Inconsistent(..) => CliError::Failure(format!("{file}: {e}")),
            other => CliError::Input(format!("--{other}")),
        })?;
    for warning in warnings.iter().chain(&report.warnings) {
        eprintln!("warning: {file}: {warning}");
    }
    let text = match args.format {
        Format::Json => json_text(&report)?,
        Format::Csv => measured_outputs_table(&report.outputs).to_csv(),
    };
    Ok((text, None))
}
