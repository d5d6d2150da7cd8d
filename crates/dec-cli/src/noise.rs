//! `dec noise`: Monte Carlo sway statistics under vestibular (and motor) noise for a list
//! of dead-band values, with 95% intervals over runs and the Lyapunov /
//! statistical-linearisation predictions (`dec_sim::noise::NoiseRequest::study`, then
//! `NoiseStudy::run`), as JSON or CSV.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;
use dec_sim::noise::{NoiseReport, NoiseRequest, NoiseRequestError, Spectrum};

use crate::error::CliError;
use crate::input::load_model;

/// Default `--max-steps`: 2·10⁹ steps in all (about 3 minutes on two cores).
pub use dec_sim::noise::DEFAULT_MAX_STEPS;
/// Most dead-band values one call accepts.
const MAX_DEAD_BANDS: usize = 100;

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// The whole report, PSDs included.
    Json,
    /// One row of scalar statistics per dead-band value (no PSD).
    Csv,
}

/// Arguments of `dec noise`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset. A chain file
    /// (with `segments`) runs the chain's study: noise on every module and joint, the
    /// statistics per segment and for the COM angle.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Scenario file with a "noise" object: {"x0": [...], "input": {...}, "dt": s,
    /// "noise": {"vestibular": {"sd": rad/s, "correlation_time": s}, "motor": {...}, "seed": N}}.
    #[arg(long, value_name = "FILE")]
    scenario: PathBuf,
    /// Monte Carlo runs.
    #[arg(long, default_value_t = 200)]
    runs: u64,
    /// Recorded seconds per run (default: the scenario's t_end).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Seconds simulated and discarded before recording (runs start near stationarity).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    burn_in: f64,
    /// Dead-band values θ in rad/s, comma separated (default: the parameter file's); for a
    /// chain each value replaces every module's dead band.
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    dead_band: Option<String>,
    /// Seed (an integer; overrides the scenario's noise.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Grid step in s (overrides the scenario's dt).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Longest Welch segment, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 40.0,
        allow_hyphen_values = true
    )]
    psd_segment: f64,
    /// Highest PSD frequency reported, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 5.0,
        allow_hyphen_values = true
    )]
    psd_max_frequency: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Write the output to FILE (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the PSDs (SVG) to this file.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Refuse studies of more than N steps in all (runs × values × (burn-in + duration)/dt).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_STEPS)]
    max_steps: u64,
}

fn parse_dead_bands(text: &str) -> Result<Vec<f64>, CliError> {
    let values: Vec<f64> = text
        .split(',')
        .enumerate()
        .map(|(i, s)| {
            s.trim().parse::<f64>().map_err(|_| {
                CliError::Input(format!(
                    "--dead-band: entry {i} '{}' is not a number",
                    s.trim()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    if values.len() > MAX_DEAD_BANDS {
        return Err(CliError::Input(format!(
            "--dead-band: at most {MAX_DEAD_BANDS} values, got {}",
            values.len()
        )));
    }
    Ok(values)
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let mut outputs: Vec<(&str, &std::path::Path)> = Vec::new();
    if let Some(path) = &args.out {
        outputs.push(("--out", path));
    }
    if let Some(path) = &args.plot {
        outputs.push(("--plot", path));
    }
    let mut inputs: Vec<(&str, &std::path::Path)> = vec![("--scenario", &args.scenario)];
    if let Some(path) = &args.params {
        inputs.push(("--params", path));
    }
    crate::output::refuse_overwriting_inputs(&inputs, &outputs)?;
    let request = NoiseRequest {
        runs: args.runs,
        duration: args.duration,
        burn_in: args.burn_in,
        dead_bands: args
            .dead_band
            .as_deref()
            .map(parse_dead_bands)
            .transpose()?,
        seed: args.seed,
        dt: args.dt,
        spectrum: Spectrum {
            segment_duration: args.psd_segment,
            max_frequency: args.psd_max_frequency,
        },
        max_steps: args.max_steps,
    };
    let params_text = match &args.params {
        Some(path) => Some(crate::input::read_text(path, "parameter")?),
        None => None,
    };
    if let (Some(path), Some(text)) = (&args.params, &params_text) {
        if dec_model::chain::is_chain_document(text) {
            if args.plot.is_some() {
                return Err(CliError::Input(
                    "--plot draws the single link's PSDs; a chain's are in the JSON report \
                     (outputs per segment and com)"
                        .into(),
                ));
            }
            return crate::noise_chain::run(&crate::noise_chain::ChainNoiseRequest {
                params_path: path,
                params_text: text,
                scenario: &args.scenario,
                request,
                format: args.format,
                out: args.out.as_deref(),
                outputs: &outputs,
            });
        }
    }
    let out_target = match &args.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => None,
    };
    let plot_target = match &args.plot {
        Some(path) => Some(crate::plot::check_plot_target(path)?),
        None => None,
    };
    let model = match (&args.params, &params_text) {
        (Some(path), Some(text)) => crate::input::model_from_text(path, text)?,
        _ => load_model(None)?,
    };
    let scenario = crate::simulate::load_scenario(&args.scenario, &outputs)?;
    let study = request
        .study(&scenario, model.params())
        .map_err(|e| match e {
            NoiseRequestError::TooManySteps { steps, limit } => CliError::Input(format!(
                "the study needs {steps:e} steps (runs * dead-band values * (burn_in + duration) / dt), more than --max-steps {limit}; raise it if this is intended"
            )),
            other => CliError::Input(format!("{}: {other}", args.scenario.display())),
        })?;
    let report = study
        .run(model.params())
        .map_err(|e| CliError::Failure(e.to_string()))?;
    let text = match args.format {
        Format::Json => json(&report)?,
        Format::Csv => csv(&report),
    };
    let out = args.out.as_deref().zip(out_target.as_deref());
    crate::output::write_text_or_print(out, &text)?;
    if let Some(target) = &plot_target {
        let svg = dec_plot::psd::psd_svg(&report)?;
        crate::plot::write_svg(target, &svg)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn json(report: &NoiseReport) -> Result<String, CliError> {
    let mut text = serde_json::to_string_pretty(report)
        .map_err(|e| CliError::Failure(format!("cannot format the report: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// The CSV columns of one output's sway statistics, each mean with its 95% interval
/// (the single link's and each chain output's rows share them).
macro_rules! sway_columns {
    () => {
        "rms_sway,rms_sway_low,rms_sway_high,mean_abs_sway_velocity,mean_abs_sway_velocity_low,mean_abs_sway_velocity_high,sway_path_per_second,sway_path_per_second_low,sway_path_per_second_high,mean_square_sway,mean_square_sway_se"
    };
}

/// The columns of [`sway_fields`].
pub const SWAY_COLUMNS: &str = sway_columns!();

/// The CSV header of `--format csv`.
pub const CSV_HEADER: &str = concat!(
    "dead_band,",
    sway_columns!(),
    ",predicted_rms_sway,predicted_mean_abs_sway_velocity,describing_gain"
);

/// A number as the CSV writes it (shortest round trip).
pub(crate) fn number(v: f64) -> String {
    ryu::Buffer::new().format(v).to_string()
}

/// An optional number: empty when absent.
pub(crate) fn optional(v: Option<f64>) -> String {
    v.map(number).unwrap_or_default()
}

/// The fields of [`SWAY_COLUMNS`] for one output.
pub(crate) fn sway_fields(s: &dec_sim::noise::SwayEstimates) -> [String; 11] {
    [
        number(s.rms_sway.mean),
        optional(s.rms_sway.low),
        optional(s.rms_sway.high),
        number(s.mean_abs_sway_velocity.mean),
        optional(s.mean_abs_sway_velocity.low),
        optional(s.mean_abs_sway_velocity.high),
        number(s.sway_path_per_second.mean),
        optional(s.sway_path_per_second.low),
        optional(s.sway_path_per_second.high),
        number(s.mean_square_sway.mean),
        optional(s.mean_square_sway.standard_error),
    ]
}

fn csv(report: &NoiseReport) -> String {
    let mut text = String::from(CSV_HEADER);
    text.push('\n');
    for r in &report.results {
        let p = r.prediction.as_ref();
        let mut row = vec![number(r.dead_band)];
        row.extend(sway_fields(&r.sway));
        row.extend([
            optional(p.map(|p| p.rms_sway)),
            optional(p.map(|p| p.mean_abs_sway_velocity)),
            optional(p.map(|p| p.describing_gain)),
        ]);
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}
