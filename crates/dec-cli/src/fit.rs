//! `dec fit`: fit the DEC's (or, with `--model ic`, the independent-channel model's) free
//! parameters to measured FRFs (the JSON of `dec frf`), jointly over amplitudes, with
//! standard errors, 95% intervals and correlations; with `--compare`, fit several models
//! and rank them (`fit_compare.rs`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;
use dec_fit::ic::{fit_ic, parse_ic_bounds, parse_ic_free, IcParameter, IcParams};
use dec_fit::{
    default_dec_free, fit, parse_bounds, parse_free, Dataset, FitError, FitOptions, FrfFile,
    Weighting,
};

use crate::error::CliError;
use crate::input::{load_model, print_stdout, read_text};
use crate::output::{resolve_target, write_atomically};
use crate::plot::check_plot_target;
use dec_plot::fit::{fit_svg, FitCurve, FitPoint};

/// Arguments of `dec fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// FRF file (the JSON of `dec frf` or `dec frf --measured`); repeat for more files.
    #[arg(long, value_name = "FILE", required = true)]
    frf: Vec<PathBuf>,
    /// The model: `dec`, or `ic` (Peterka's independent-channel model, docs/fitting.md).
    #[arg(long, value_enum, default_value_t = ModelArg::Dec)]
    model: ModelArg,
    /// Start parameters (JSON, SI units); the parameters not free keep these values.
    /// Default: the embedded human preset (`--model ic`: params/ic-peterka.json).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// The free parameters. DEC: `kp,kd,delay,dead_band,leak_rate,fraction` by default (also
    /// `gain`, `stiffness`, `damping`, `inertia`, `mass`, `com_height`); `--model ic`:
    /// `wp,kp,kd,ki,delay,stiffness,damping` by default.
    #[arg(long, value_name = "LIST")]
    free: Option<String>,
    /// With `--model ic`: free parameters with one value per amplitude (e.g. `wp`, sensory
    /// reweighting), the others shared.
    #[arg(long, value_name = "LIST")]
    per_amplitude: Option<String>,
    /// Fit each of these models to the same files and rank them: `dec`, `ic`,
    /// `ic-reweighting` (W_p per amplitude), comma-separated.
    #[arg(long, value_name = "LIST", conflicts_with_all = ["free", "bounds", "params", "per_amplitude", "write_params"])]
    compare: Option<String>,
    /// With `--compare`: the DEC's start parameters (default the human preset).
    #[arg(long, value_name = "FILE", requires = "compare")]
    params_dec: Option<PathBuf>,
    /// With `--compare`: the independent-channel model's start parameters (default
    /// params/ic-peterka.json).
    #[arg(long, value_name = "FILE", requires = "compare")]
    params_ic: Option<PathBuf>,
    /// With `--compare`: the DEC's free parameters (as `--free`; default
    /// `kp,kd,delay,dead_band,leak_rate,fraction`).
    #[arg(long, value_name = "LIST", requires = "compare")]
    free_dec: Option<String>,
    /// With `--compare`: the independent-channel models' free parameters (as `--free` of
    /// `--model ic`; default all).
    #[arg(long, value_name = "LIST", requires = "compare")]
    free_ic: Option<String>,
    /// With `--compare`: what `ic-reweighting` fits per amplitude (default `wp`).
    #[arg(long, value_name = "LIST", requires = "compare")]
    reweight: Option<String>,
    /// With `--compare`: the DEC's bounds (as `--bounds`).
    #[arg(
        long,
        value_name = "LIST",
        requires = "compare",
        allow_hyphen_values = true
    )]
    bounds_dec: Option<String>,
    /// With `--compare`: the independent-channel models' bounds (as `--bounds` of
    /// `--model ic`).
    #[arg(
        long,
        value_name = "LIST",
        requires = "compare",
        allow_hyphen_values = true
    )]
    bounds_ic: Option<String>,
    /// Bounds replacing the defaults of docs/params.md, e.g. `kp=-3000:0,delay=0.05:0.3`.
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    bounds: Option<String>,
    /// Bin weighting: coherence/(1 − coherence), or none.
    #[arg(long, value_enum, default_value_t = Weight::Coherence)]
    weight: Weight,
    /// The first batch of starts (the start file's values, then a Latin hypercube in the
    /// bounds); more batches follow until the best cost is confirmed.
    #[arg(long, default_value_t = 32)]
    starts: usize,
    /// The start budget: batches are drawn until `--confirmations` starts reached the
    /// best cost or this many starts ran.
    #[arg(long, default_value_t = dec_fit::DEFAULT_MAX_STARTS)]
    max_starts: usize,
    /// Starts that must reach the best cost (within 1e-9 relative) for a confirmed
    /// global optimum.
    #[arg(long, default_value_t = dec_fit::DEFAULT_CONFIRMATIONS)]
    confirmations: usize,
    /// Seed of the Latin hypercubes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the start file with the fitted values here (for `dec stability`, `dec frf`).
    #[arg(long, value_name = "FILE.json")]
    write_params: Option<PathBuf>,
    /// Plot measured FRFs with their 95% bounds and the fitted model, or with `--compare`
    /// every compared model, its fitted values in the caption (.svg, .png or .pdf).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

/// `--model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ModelArg {
    /// The DEC.
    Dec,
    /// Peterka's independent-channel model.
    Ic,
}

/// `--weight`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Weight {
    /// W = γ²/(1 − γ²) (needs a coherence in every bin).
    Coherence,
    /// W = 1.
    None,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    // Where the plot lands first (to refuse an input as the target), then its format.
    let plot_target = args
        .plot
        .as_deref()
        .map(|p| resolve_target(p, "--plot"))
        .transpose()?;
    let params_target = args
        .write_params
        .as_deref()
        .map(|p| resolve_target(p, "--write-params"))
        .transpose()?;
    // One check for every command: the same path once links are resolved, or the same
    // inode (a hard link), as an input or as the other output.
    let inputs: Vec<(&str, &Path)> = args
        .frf
        .iter()
        .map(|p| ("--frf", p.as_path()))
        .chain(args.params.iter().map(|p| ("--params", p.as_path())))
        .chain(
            args.params_dec
                .iter()
                .map(|p| ("--params-dec", p.as_path())),
        )
        .chain(args.params_ic.iter().map(|p| ("--params-ic", p.as_path())))
        .collect();
    let outputs: Vec<(&str, &Path)> = args
        .plot
        .iter()
        .map(|p| ("--plot", p.as_path()))
        .chain(
            args.write_params
                .iter()
                .map(|p| ("--write-params", p.as_path())),
        )
        .collect();
    crate::output::refuse_overwriting_inputs(&inputs, &outputs)?;
    if let Some(plot) = &args.plot {
        check_plot_target(plot)?;
    }
    if args.per_amplitude.is_some() && args.model != ModelArg::Ic {
        return Err(CliError::Input(
            "--per-amplitude: only with --model ic (the DEC's parameters are shared by every amplitude)".to_string(),
        ));
    }
    let compare = match &args.compare {
        Some(text) => Some(crate::fit_compare::options(
            dec_fit::parse_models(text).map_err(|e| CliError::Input(format!("--compare: {e}")))?,
            &dec_fit::CompareTexts {
                free_dec: args.free_dec.as_deref(),
                free_ic: args.free_ic.as_deref(),
                reweight: args.reweight.as_deref(),
                bounds_dec: args.bounds_dec.as_deref(),
                bounds_ic: args.bounds_ic.as_deref(),
            },
        )?),
        None => None,
    };
    if let (Some(_), ModelArg::Ic) = (&compare, args.model) {
        return Err(CliError::Input(
            "--model: not with --compare (it names the models)".to_string(),
        ));
    }
    let weighting = match args.weight {
        Weight::Coherence => Weighting::Coherence,
        Weight::None => Weighting::None,
    };
    let search = Search {
        weighting,
        starts: args.starts,
        max_starts: args.max_starts,
        confirmations: args.confirmations,
        seed: args.seed,
    };
    // The DEC's start file is read once (a FIFO cannot be read twice); a chain file goes
    // its own way.
    let mut params_text = None;
    if let (Some(path), ModelArg::Dec, None) = (&args.params, args.model, &compare) {
        let text = read_text(path, "parameter")?;
        if dec_model::chain::is_chain_document(&text) {
            if args.per_amplitude.is_some() {
                return Err(CliError::Input(
                    "--per-amplitude: not for a chain (its fit is of the DEC modules' gains)"
                        .to_string(),
                ));
            }
            return crate::fit_chain::run(crate::fit_chain::ChainFitArgs {
                params: (path, &text),
                frf: &args.frf,
                free: args.free.as_deref(),
                bounds: args.bounds.as_deref(),
                search,
                write_params: params_target.as_deref(),
                plot: plot_target.as_deref().zip(args.plot.as_deref()),
            });
        }
        params_text = Some(text);
    }
    // The options are checked before the files are read: a typo costs no I/O.
    let dec_options = match (&compare, args.model) {
        (None, ModelArg::Dec) => {
            let free = match &args.free {
                Some(text) => {
                    Some(parse_free(text).map_err(|e| CliError::Input(format!("--free: {e}")))?)
                }
                None => None,
            };
            let bounds = match &args.bounds {
                Some(text) => {
                    parse_bounds(text).map_err(|e| CliError::Input(format!("--bounds: {e}")))?
                }
                None => Vec::new(),
            };
            Some((free, bounds))
        }
        _ => None,
    };
    let ic_options = match (&compare, args.model) {
        (None, ModelArg::Ic) => Some(ic_options(args, &search)?),
        _ => None,
    };
    let data = read_dataset(&args.frf)?;
    if let Some(mut options) = compare {
        options.search = search;
        return crate::fit_compare::run(
            &data,
            options,
            (args.params_dec.as_deref(), args.params_ic.as_deref()),
            plot_target.as_deref().zip(args.plot.as_deref()),
        );
    }
    if let Some((options, per_amplitude)) = ic_options {
        return run_ic(
            args,
            &data,
            &options,
            &per_amplitude,
            (plot_target.as_deref(), params_target.as_deref()),
        );
    }
    let Some((free, bounds)) = dec_options else {
        return Err(CliError::Failure("no model to fit".to_string()));
    };
    let model = match (&args.params, &params_text) {
        (Some(path), Some(text)) => crate::input::model_from_text(path, text)?,
        _ => load_model(args.params.as_deref())?,
    };
    let free = free.unwrap_or_else(|| default_dec_free(model.params()));
    let mut options = search.options(free);
    options.bounds = bounds;
    let report = fit(&data, model.params(), &options).map_err(|e| map_fit_error(&e, args))?;
    let out = pretty(&report)?;
    if let Some(target) = &plot_target {
        let curves = curves(&data, &[model_bins(&report.amplitudes)]);
        let svg = fit_svg(
            &curves,
            &["DEC fit".to_string()],
            Some(fit_caption("DEC", &report.parameters, report.cost)),
        )?;
        let named = args.plot.as_deref().unwrap_or(target);
        write_file(target, "plot", &crate::plot::encode_for(named, &svg)?)?;
    }
    if let Some(target) = &params_target {
        let text = pretty(&report.fitted_params)?;
        write_file(target, "parameter file", text.as_bytes())?;
    }
    print_stdout(&out)?;
    warn_unconfirmed(&report.global_optimum, &report.not_confirmed_reasons);
    Ok(ExitCode::SUCCESS)
}

/// The search options every model shares.
pub(crate) use dec_fit::SearchSettings as Search;

/// Reads and assembles the FRF files.
fn read_dataset(paths: &[PathBuf]) -> Result<Dataset, CliError> {
    let mut files = Vec::with_capacity(paths.len());
    for path in paths {
        let text = read_text(path, "FRF")?;
        let file = FrfFile::from_json_str(&text)
            .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
        files.push((path.display().to_string(), file));
    }
    Dataset::from_files(&files).map_err(|e| CliError::Input(e.to_string()))
}

/// `--free`, `--bounds` and `--per-amplitude` of `--model ic`.
fn ic_options(
    args: &Args,
    search: &Search,
) -> Result<(FitOptions<IcParameter>, Vec<IcParameter>), CliError> {
    let free = match &args.free {
        Some(text) => parse_ic_free(text).map_err(|e| CliError::Input(format!("--free: {e}")))?,
        None => IcParameter::ALL.to_vec(),
    };
    let mut options = search.options(free);
    if let Some(text) = &args.bounds {
        options.bounds =
            parse_ic_bounds(text).map_err(|e| CliError::Input(format!("--bounds: {e}")))?;
    }
    let per_amplitude = match &args.per_amplitude {
        Some(text) => {
            parse_ic_free(text).map_err(|e| CliError::Input(format!("--per-amplitude: {e}")))?
        }
        None => Vec::new(),
    };
    Ok((options, per_amplitude))
}

/// Reads an independent-channel parameter file (`None`: the embedded preset).
pub(crate) fn load_ic(path: Option<&Path>) -> Result<IcParams, CliError> {
    match path {
        None => Ok(IcParams::peterka()),
        Some(path) => {
            let text = read_text(path, "parameter")?;
            IcParams::from_json_str(&text)
                .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
        }
    }
}

/// `dec fit --model ic`.
fn run_ic(
    args: &Args,
    data: &Dataset,
    options: &FitOptions<IcParameter>,
    per_amplitude: &[IcParameter],
    (plot_target, params_target): (Option<&Path>, Option<&Path>),
) -> Result<ExitCode, CliError> {
    if params_target.is_some() && !per_amplitude.is_empty() {
        return Err(CliError::Input(
            "--write-params: with --per-amplitude the fit has one parameter set per amplitude, which no parameter file holds".to_string(),
        ));
    }
    let start = load_ic(args.params.as_deref())?;
    let report = fit_ic(data, &start, options, per_amplitude).map_err(|e| match &e {
        FitError::PerAmplitude { .. } => CliError::Input(format!("--per-amplitude: {e}")),
        _ => map_fit_error(&e, args),
    })?;
    let out = pretty(&report)?;
    if let Some(target) = plot_target {
        let svg = fit_svg(
            &curves(data, &[model_bins(&report.amplitudes)]),
            &["IC fit".to_string()],
            Some(fit_caption("IC", &report.parameters, report.cost)),
        )?;
        let named = args.plot.as_deref().unwrap_or(target);
        write_file(target, "plot", &crate::plot::encode_for(named, &svg)?)?;
    }
    if let (Some(target), Some(fitted)) = (params_target, report.fitted_params.first()) {
        write_file(target, "parameter file", pretty(fitted)?.as_bytes())?;
    }
    print_stdout(&out)?;
    warn_unconfirmed(&report.global_optimum, &report.not_confirmed_reasons);
    Ok(ExitCode::SUCCESS)
}

/// Pretty JSON with a final newline.
pub(crate) fn pretty<T: serde::Serialize>(value: &T) -> Result<String, CliError> {
    let mut out = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::Failure(format!("cannot serialise the report: {e}")))?;
    out.push('\n');
    Ok(out)
}

/// A result, not a failure: exit 0, and one line so that a script sees it.
pub(crate) fn warn_unconfirmed(verdict: &dec_fit::GlobalOptimum, reasons: &[String]) {
    if *verdict == dec_fit::GlobalOptimum::NotConfirmed {
        eprintln!(
            "warning: global optimum not confirmed ({}); the intervals are flagged",
            reasons.join("; ")
        );
    }
}

fn map_fit_error(e: &FitError, args: &Args) -> CliError {
    match e {
        FitError::Params(_) => CliError::Input(match &args.params {
            Some(p) => format!("{}: {e}", p.display()),
            None => e.to_string(),
        }),
        FitError::Bounds { .. } => CliError::Input(format!("--bounds: {e}")),
        FitError::UnknownParameter { .. } | FitError::ParameterUnavailable { .. } => {
            CliError::Input(format!("--free: {e}"))
        }
        _ if e.is_bad_input() => CliError::Input(e.to_string()),
        _ => CliError::Failure(e.to_string()),
    }
}

/// Writes a parameter file's bytes to `target` atomically.
pub(crate) fn write_params_file(target: &Path, bytes: &[u8]) -> Result<(), CliError> {
    write_file(target, "parameter file", bytes)
}

/// Writes a figure's bytes to `target` atomically.
pub(crate) fn write_plot(target: &Path, bytes: &[u8]) -> Result<(), CliError> {
    write_file(target, "plot", bytes)
}

fn write_file(target: &Path, what: &str, bytes: &[u8]) -> Result<(), CliError> {
    let fail = |e: std::io::Error| {
        CliError::Failure(format!("cannot write {what} {}: {e}", target.display()))
    };
    write_atomically(target, |file| file.write_all(bytes).map_err(fail), fail)
}

/// The figure's caption line: the fitted values (SI units, three significant digits) and
/// the cost.
pub(crate) fn fit_caption<N: dec_fit::ParameterName>(
    model: &str,
    parameters: &[dec_fit::FittedParameter<N>],
    cost: f64,
) -> String {
    let values: Vec<String> = parameters
        .iter()
        // `_` is the figure text's subscript mark: dead_band is written "dead band".
        .map(|p| {
            format!(
                "{} = {}",
                p.name.label().replace('_', " "),
                dec_plot::frf_figure::sig3(p.value)
            )
        })
        .collect();
    format!(
        "{model} fit (SI units): {}; cost C = {}",
        values.join(", "),
        dec_plot::frf_figure::sig3(cost)
    )
}

/// A fit's model values per amplitude and bin.
pub(crate) fn model_bins(
    fitted: &[dec_fit::AmplitudeResidual],
) -> Vec<Vec<num_complex::Complex64>> {
    fitted
        .iter()
        .map(|a| {
            a.bins
                .iter()
                .map(|b| num_complex::Complex64::new(b.model.re, b.model.im))
                .collect()
        })
        .collect()
}

/// The plot's curves: per amplitude, the measured bins with their bounds and each model's
/// values (`models[m][amplitude][bin]`).
pub(crate) fn curves(data: &Dataset, models: &[Vec<Vec<num_complex::Complex64>>]) -> Vec<FitCurve> {
    data.amplitudes
        .iter()
        .enumerate()
        .map(|(a, amp)| FitCurve {
            peak_to_peak_deg: amp.peak_to_peak.to_degrees(),
            points: amp
                .bins
                .iter()
                .enumerate()
                .map(|(b, bin)| FitPoint {
                    frequency_hz: bin.frequency_hz,
                    measured: bin.measured,
                    gain_bounds: bin
                        .gain_ci95
                        .and_then(|[lo, hi]| Some([lo.unwrap_or(0.0), hi?])),
                    phase_half_width_deg: bin
                        .phase_ci95_deg
                        .and_then(|[lo, hi]| Some(0.5 * (hi? - lo?))),
                    coherence: bin.coherence,
                    models: models
                        .iter()
                        .filter_map(|m| m.get(a)?.get(b).copied())
                        .collect(),
                })
                .collect(),
        })
        .collect()
}
