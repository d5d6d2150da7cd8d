//! `dec noise --params chain.json --scenario S.json`: the Monte Carlo noise study of an
//! N-link chain (`dec_sim::chain_noise`: vestibular noise on each module's sensed rate,
//! motor noise on each joint torque; `NoiseRequest::chain_study`, then
//! `ChainNoiseStudy::run`), per segment and for the COM angle, as JSON or CSV.

use std::path::Path;
use std::process::ExitCode;

use dec_sim::chain_noise::{parse_chain_noise_scenario_document, ChainNoiseReport};
use dec_sim::noise::{NoiseRequest, NoiseRequestError};

use crate::error::CliError;
use crate::noise::Format;

/// What `dec noise` passes on for a chain.
pub struct ChainNoiseRequest<'a> {
    pub params_path: &'a Path,
    pub params_text: &'a str,
    pub scenario: &'a Path,
    pub request: NoiseRequest,
    pub format: Format,
    pub out: Option<&'a Path>,
    pub outputs: &'a [(&'a str, &'a Path)],
}

/// Runs the chain's study.
pub fn run(request: &ChainNoiseRequest<'_>) -> Result<ExitCode, CliError> {
    let out_target = match request.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => None,
    };
    let chain =
        crate::chain_input::chain_from_text(request.params_path, request.params_text, None)?;
    let path = request.scenario;
    let text = crate::input::read_text(path, "scenario")?;
    let base = path.parent().unwrap_or(Path::new("."));
    let document = parse_chain_noise_scenario_document(&text, base)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    if let Some(csv) = document.scenario.rest.samples_file() {
        crate::output::refuse_overwriting_inputs(&[("input.file", csv)], request.outputs)?;
    }
    let noise = document.noise;
    let scenario = document
        .scenario
        .into_scenario()
        .map_err(|e| CliError::Input(e.to_string()))?;
    let study = request
        .request
        .chain_study(&scenario, noise.as_ref(), chain.params())
        .map_err(|e| match e {
            NoiseRequestError::TooManySteps { steps, limit } => CliError::Input(format!(
                "the study needs {steps:e} steps (runs * dead-band values * (burn_in + duration) / dt), more than --max-steps {limit}; raise it if this is intended"
            )),
            other => CliError::Input(format!("{}: {other}", path.display())),
        })?;
    let report = study
        .run(chain.params())
        .map_err(|e| CliError::Failure(e.to_string()))?;
    let text = match request.format {
        Format::Json => {
            let mut text = serde_json::to_string_pretty(&report)
                .map_err(|e| CliError::Failure(format!("cannot format the report: {e}")))?;
            text.push('\n');
            text
        }
        Format::Csv => csv(&report, chain.params()),
    };
    let out = request.out.zip(out_target.as_deref());
    crate::output::write_text_or_print(out, &text)?;
    Ok(ExitCode::SUCCESS)
}

/// One row per setting and output: each joint's dead band, the output's name, then the
/// single link's scalar columns.
fn csv(report: &ChainNoiseReport, params: &dec_model::chain::ChainParams) -> String {
    use crate::noise::{number, optional, sway_fields, SWAY_COLUMNS};
    let mut header: Vec<String> = params
        .joints
        .iter()
        .map(|j| format!("dead_band_{}", j.name))
        .collect();
    header.push("output".into());
    header.extend(SWAY_COLUMNS.split(',').map(String::from));
    header.extend([
        "predicted_rms_sway".into(),
        "predicted_mean_abs_sway_velocity".into(),
    ]);
    let mut text = header.join(",");
    text.push('\n');
    for setting in &report.results {
        for (name, r) in &setting.outputs.0 {
            let p = r.prediction.as_ref();
            let mut row: Vec<String> = setting.dead_bands.iter().map(|&v| number(v)).collect();
            row.push(name.clone());
            row.extend(sway_fields(&r.sway));
            row.extend([
                optional(p.map(|p| p.rms_sway)),
                optional(p.map(|p| p.mean_abs_sway_velocity)),
            ]);
            text.push_str(&row.join(","));
            text.push('\n');
        }
    }
    text
}
