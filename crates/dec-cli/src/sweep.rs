//! `dec sweep`: the support-tilt to body-sway gain against tilt amplitude (the paper's gain
//! figure), exact and by describing function, as JSON or CSV, optionally plotted.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;
use dec_model::Model;
use dec_sim::{
    sweep_point, sweep_summary, PeriodicError, SinusoidalTilt, Sweep, SweepMethod, SweepPoint,
};
use rayon::prelude::*;

use crate::error::CliError;
use crate::input::{load_model, print_stdout};
use crate::plot;
use dec_plot::SweepAnnotations;

/// Most amplitudes a list or a logspace may give (the periodic method's limit; the
/// simulate method's is lower, `dec_sim::check_sweep_size`).
const MAX_AMPLITUDES: usize = dec_sim::MAX_SWEEP_AMPLITUDES;

/// Arguments of `dec sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Tilt frequency ω in rad/s: α_FS(t) = A sin(ω t), u = A ω cos(ω t).
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    frequency: f64,
    /// Tilt amplitudes A in rad: a list `A1,A2,...` or `logspace:LO:HI:N` (N values from LO
    /// to HI, evenly spaced in log A; the paper's figure is `logspace:1e-4:1:17`).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    amplitudes: String,
    /// How the exact gain is found: `periodic` solves for the periodic orbit directly;
    /// `simulate` runs from rest until the transient has decayed (slow; for checking).
    #[arg(long, value_enum, default_value_t = Method::Periodic)]
    method: Method,
    /// Feedback delay τ in s on the active torque (overrides the parameter file's
    /// controller.delay; 0 is the delay-free model). Above the delay margin there is no
    /// periodic steady state and the sweep is refused.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Also write the gain plot (SVG) to this file.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

/// `--method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    /// Fixed point of the period map (milliseconds).
    Periodic,
    /// Plain simulation from rest with a settling rule (seconds per amplitude).
    Simulate,
}

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// `{"frequency": W, ..., "points": [...]}`.
    Json,
    /// One row per amplitude with a header.
    Csv,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let inputs: Vec<(&str, &std::path::Path)> = args
        .params
        .iter()
        .map(|p| ("--params", p.as_path()))
        .collect();
    let outputs: Vec<(&str, &std::path::Path)> =
        args.plot.iter().map(|p| ("--plot", p.as_path())).collect();
    crate::output::refuse_overwriting_inputs(&inputs, &outputs)?;
    if let Some(path) = &args.plot {
        plot::check_plot_target(path)?;
    }
    // A closed stdout is refused before the work.
    drop(crate::output::stdout()?);
    let frequency = args.frequency;
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(CliError::Input(format!(
            "--frequency {frequency}: must be a positive finite angular frequency in rad/s"
        )));
    }
    let amplitudes = parse_amplitudes(&args.amplitudes)?;
    let method = match args.method {
        Method::Periodic => SweepMethod::Periodic,
        Method::Simulate => SweepMethod::Simulate,
    };
    dec_sim::check_sweep_size(amplitudes.len(), method)
        .map_err(|e| describe_error(e, args, frequency))?;
    // Every amplitude and the frequency are checked before any is computed, so a bad
    // value late in a long list costs nothing.
    for &amplitude in &amplitudes {
        SinusoidalTilt {
            amplitude,
            frequency,
        }
        .validate()
        .map_err(|e| describe_error(e, args, frequency))?;
    }
    // The file is read once (a FIFO cannot be read twice): a chain goes its own way.
    let model = match &args.params {
        Some(path) => {
            let text = crate::input::read_text(path, "parameter")?;
            if dec_model::chain::is_chain_document(&text) {
                return run_chain(args, path, &text, frequency, &amplitudes);
            }
            crate::input::model_from_text(path, &text)?
        }
        None => load_model(None)?,
    };
    let model = crate::delay_arg::apply(model, args.delay)?;
    check_delayed_loop(&model, args)?;
    let points = compute(&model, frequency, &amplitudes, method).map_err(|e| match e {
        PeriodicError::Steps(_) | PeriodicError::Sim(_) => {
            crate::input::implausibly_fast(&model, args.params.as_deref(), "--frequency")
                .unwrap_or_else(|| describe_error(e, args, frequency))
        }
        other => describe_error(other, args, frequency),
    })?;
    let result = sweep_summary(&model, frequency, method, points);
    if !(result.linear_gain.is_finite() && result.threshold_amplitude.is_finite()) {
        return Err(CliError::Input(format!(
            "--frequency {}: the linear gain or the threshold θ/ω is not finite",
            readable(frequency)
        )));
    }
    let text = match args.format {
        Format::Json => crate::output::json_text(&result, "the sweep")?,
        Format::Csv => csv(&result),
    };
    // The plot is written (to its temporary file) before stdout and renamed after it.
    let staged = match &args.plot {
        Some(path) => Some((path, plot::stage_svg(path, &sweep_plot(&model, &result)?)?)),
        None => None,
    };
    print_stdout(&text)?;
    if let Some((path, staged)) = staged {
        staged.commit(|e| plot::plot_write_error(path, e))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `dec sweep --params chain.json`: the chain's sweep by the period map
/// (`dec_sim::chain_periodic::sweep::chain_sweep`), JSON or CSV (one row per amplitude and
/// output), and its figure with `--plot` (`dec_plot::chain_frf::chain_sweep_svg`);
/// `--method simulate` is refused for a chain.
fn run_chain(
    args: &Args,
    path: &std::path::Path,
    text: &str,
    frequency: f64,
    amplitudes: &[f64],
) -> Result<ExitCode, CliError> {
    use dec_sim::chain_periodic::sweep::{
        chain_sweep, ChainSweepError, MAX_CHAIN_SWEEP_AMPLITUDES,
    };
    if args.method == Method::Simulate {
        return Err(CliError::Input(
            "--method simulate: not for a chain (its sweep is the period map's; `dec simulate` \
             runs a chain)"
                .into(),
        ));
    }
    if amplitudes.len() > MAX_CHAIN_SWEEP_AMPLITUDES {
        return Err(CliError::Input(format!(
            "--amplitudes: at most {MAX_CHAIN_SWEEP_AMPLITUDES} for a chain, got {}",
            amplitudes.len()
        )));
    }
    let source = path.display().to_string();
    let chain = crate::chain_input::chain_from_text(path, text, args.delay)?;
    crate::frf_chain::require_periodic_steady_state(&chain, &source)?;
    let sweep = chain_sweep(
        chain.params(),
        frequency,
        amplitudes,
        dec_sim::chain_periodic::DEFAULT_GRID_STEP,
    )
    .map_err(|e| match e {
        ChainSweepError::Orbit {
            source: dec_sim::chain_periodic::ChainPeriodicError::NotConverged { .. },
            ..
        } => CliError::Failure(e.to_string()),
        other => CliError::Input(format!("{source}: {other}")),
    })?;
    let text = match args.format {
        Format::Json => crate::output::json_text(&sweep, "the sweep")?,
        Format::Csv => {
            use crate::output::unsigned_zero;
            let mut out = String::from(
                "tilt_amplitude,speed_amplitude,output,gain,sway_peak_to_peak,fundamental_gain,fundamental_phase_deg\n",
            );
            for p in &sweep.points {
                for (name, o) in &p.outputs.0 {
                    out.push_str(&format!(
                        "{:?},{:?},{name},{:?},{:?},{:?},{:?}\n",
                        unsigned_zero(p.tilt_amplitude),
                        unsigned_zero(p.speed_amplitude),
                        unsigned_zero(o.gain),
                        unsigned_zero(o.sway_peak_to_peak),
                        unsigned_zero(o.fundamental_gain),
                        unsigned_zero(o.fundamental_phase_deg)
                    ));
                }
            }
            out
        }
    };
    // The plot is written (to its temporary file) before stdout and renamed after it.
    let staged = match &args.plot {
        Some(plot_path) => {
            let svg = dec_plot::chain_frf::chain_sweep_svg(&sweep, &crate::frf::file_name(path))?;
            Some((plot_path, plot::stage_svg(plot_path, &svg)?))
        }
        None => None,
    };
    print_stdout(&text)?;
    if let Some((plot_path, staged)) = staged {
        staged.commit(|e| plot::plot_write_error(plot_path, e))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A value as a message shows it: plain for ordinary magnitudes, exponent form otherwise.
fn readable(v: f64) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The sweep figure of a computed sweep, [`plot::sweep_svg`] with its threshold and
/// asymptote.
pub fn sweep_plot(model: &Model, result: &Sweep) -> Result<String, CliError> {
    let points: Vec<dec_plot::SweepPoint> = result
        .points
        .iter()
        .map(|p| dec_plot::SweepPoint {
            tilt_amplitude: p.tilt_amplitude,
            gain: p.gain,
            gain_describing_function: p.gain_describing_function,
        })
        .collect();
    let dense = dec_reproduce::figure_data::dense_gain_curve(model, result);
    dec_plot::sweep_svg(
        &points,
        &dense,
        &SweepAnnotations {
            frequency: result.frequency,
            dead_band: result.dead_band,
            linear_gain: Some(result.linear_gain),
        },
    )
    .map_err(CliError::from)
}

/// The points in the order asked. The periodic method is serial (about 0.3 ms a point, less
/// than waking a thread pool); the simulate method runs the amplitudes in parallel, with a
/// progress bar when stderr is a terminal (never in pipes, logs or tests).
fn compute(
    model: &Model,
    frequency: f64,
    amplitudes: &[f64],
    method: SweepMethod,
) -> Result<Vec<SweepPoint>, PeriodicError> {
    match method {
        SweepMethod::Periodic => amplitudes
            .iter()
            .map(|&a| sweep_point(model, frequency, a, method))
            .collect(),
        SweepMethod::Simulate => {
            let bar = if std::io::stderr().is_terminal() {
                let bar = indicatif::ProgressBar::new(amplitudes.len() as u64);
                if let Ok(style) = indicatif::ProgressStyle::with_template(
                    "simulating {bar:40} {pos}/{len} amplitudes, {elapsed} elapsed, ETA {eta}",
                ) {
                    bar.set_style(style);
                }
                bar
            } else {
                indicatif::ProgressBar::hidden()
            };
            let points = amplitudes
                .par_iter()
                .map(|&a| {
                    let point = sweep_point(model, frequency, a, method);
                    bar.inc(1);
                    point
                })
                .collect();
            bar.finish_and_clear();
            points
        }
    }
}

/// Where the model came from, for messages: `--delay T` when the flag set the delay,
/// otherwise the parameter file or the preset.
fn model_source(args: &Args, about_delay: bool) -> String {
    match (&args.params, args.delay) {
        (_, Some(delay)) if about_delay => format!("--delay {delay}"),
        (Some(path), _) => format!("--params {}", path.display()),
        (None, _) => "the human preset".to_string(),
    }
}

/// With τ > 0, the sweep needs the linear delayed loop asymptotically stable
/// (`dec_stability::delay::require_periodic_steady_state`, the certified root count).
/// Above the delay margin that is bad input (exit 2) naming where the delay came from.
fn check_delayed_loop(model: &Model, args: &Args) -> Result<(), CliError> {
    use dec_stability::delay::{require_periodic_steady_state, SteadyStateError};
    require_periodic_steady_state(model).map_err(|e| match e {
        SteadyStateError::Analysis(e) if !e.is_input_error() => {
            CliError::Failure(format!("the delay analysis failed: {e}"))
        }
        e => CliError::Input(format!("{}: {e}", model_source(args, true))),
    })
}

/// A library error as a message naming the flag at fault.
fn describe_error(e: PeriodicError, args: &Args, frequency: f64) -> CliError {
    match e {
        PeriodicError::Amplitude(_) | PeriodicError::TooManyAmplitudes { .. } => {
            CliError::Input(format!("--amplitudes: {e}"))
        }
        PeriodicError::NotFinite { tilt_amplitude, .. } => CliError::Input(format!(
            "--amplitudes: {} at --frequency {}: {e}",
            readable(tilt_amplitude),
            readable(frequency)
        )),
        PeriodicError::Frequency(_) => CliError::Input(format!("--frequency: {e}")),
        PeriodicError::Steps(_) | PeriodicError::Harmonics { .. } | PeriodicError::Sim(_) => {
            CliError::Input(format!("--frequency {}: {e}", readable(frequency)))
        }
        PeriodicError::NotStable { .. } => {
            CliError::Input(format!("{}: {e}", model_source(args, false)))
        }
        PeriodicError::Delayed(_) | PeriodicError::DelayedNotStable { .. } => {
            CliError::Input(format!("{}: {e}", model_source(args, true)))
        }
    }
}

/// `A1,A2,...` or `logspace:LO:HI:N`, each amplitude a positive finite angle in rad.
fn parse_amplitudes(text: &str) -> Result<Vec<f64>, CliError> {
    let bad = |why: String| CliError::Input(format!("--amplitudes {text}: {why}"));
    let positive = |s: &str, what: &str| -> Result<f64, CliError> {
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
            _ => Err(bad(format!(
                "{what} '{}' is not a positive finite tilt amplitude in rad",
                s.trim()
            ))),
        }
    };
    let amplitudes = if let Some(spec) = text.trim().strip_prefix("logspace:") {
        let parts: Vec<&str> = spec.split(':').collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad(
                "expected logspace:LO:HI:N, e.g. logspace:1e-4:1:17".into()
            ));
        };
        let (lo, hi) = (positive(lo, "LO")?, positive(hi, "HI")?);
        let n: usize = n
            .trim()
            .parse()
            .ok()
            .filter(|&n| (1..=MAX_AMPLITUDES).contains(&n))
            .ok_or_else(|| {
                bad(format!(
                    "N '{}' must be a whole number from 1 to {MAX_AMPLITUDES}",
                    n.trim()
                ))
            })?;
        dec_sim::log_spaced(lo, hi, n)
    } else {
        let values = text
            .split(',')
            .map(|s| positive(s, "amplitude"))
            .collect::<Result<Vec<_>, _>>()?;
        if values.len() > MAX_AMPLITUDES {
            return Err(bad(format!("more than {MAX_AMPLITUDES} amplitudes")));
        }
        values
    };
    Ok(amplitudes)
}

/// CSV with a header; floats in Rust's shortest round-trip form, so they read back exactly.
fn csv(result: &Sweep) -> String {
    use crate::output::unsigned_zero;
    let mut out = String::from(
        "tilt_amplitude,speed_amplitude,gain,gain_describing_function,describing_function,sway_peak_to_peak\n",
    );
    for p in &result.points {
        out.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?}\n",
            unsigned_zero(p.tilt_amplitude),
            unsigned_zero(p.speed_amplitude),
            unsigned_zero(p.gain),
            unsigned_zero(p.gain_describing_function),
            unsigned_zero(p.describing_function),
            unsigned_zero(p.sway_peak_to_peak)
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amplitude_lists_parse() {
        assert_eq!(
            parse_amplitudes("1e-4, 0.01,1").ok(),
            Some(vec![1e-4, 0.01, 1.0])
        );
        let paper = parse_amplitudes("logspace:1e-4:1:17").expect("valid");
        assert_eq!(paper.len(), 17);
        assert_eq!(paper[0], 1e-4);
        assert_eq!(paper[16], 1.0);
        assert!((paper[4] - 1e-3).abs() < 1e-18);
        assert!((paper[1] / paper[0] - 10f64.powf(0.25)).abs() < 1e-12);
        assert_eq!(parse_amplitudes("logspace:0.5:0.5:1").ok(), Some(vec![0.5]));
    }

    #[test]
    fn bad_amplitude_lists_name_the_flag() {
        for text in [
            "",
            "0",
            "-1e-3",
            "1e-3,,1",
            "nan",
            "inf",
            "abc",
            "logspace:1e-4:1",
            "logspace:0:1:5",
            "logspace:1e-4:1:0",
            "logspace:1e-4:1:2.5",
            "logspace:1e-4:1:1000001",
        ] {
            match parse_amplitudes(text) {
                Err(CliError::Input(msg)) => assert!(msg.starts_with("--amplitudes"), "{msg}"),
                other => panic!("{text:?} gave {other:?}"),
            }
        }
    }
}
