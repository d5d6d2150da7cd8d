//! `dec frf`: frequency response functions of posturography.
//!
//! Model route (default): the model's FRF from support tilt to body sway under a PRTS, on
//! the exact periodic steady state, per peak-to-peak amplitude
//! (`dec_sim::frf_request::model_frf`). Measured route (`--measured FILE`): the FRF,
//! coherence and 95% bounds from a recording (`dec_signal::measured_request::measured_report`). This module parses arguments, reads the recording, formats
//! JSON or CSV and draws the Bode plot.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;
use dec_model::Model;
use dec_signal::binning::{parse_bins, Bin};
use dec_signal::measured::MeasuredPoint;
use dec_signal::measured_request::{
    measured_report_at, CycleSpec, MeasuredAmplitude, MeasuredRequest, MeasuredRequestError,
    MeasuredStimulus,
};
use dec_signal::prts::PrtsSequence;
use dec_signal::recording::{GapPolicy, DEFAULT_JITTER_TOLERANCE};
use dec_sim::frf::{FrfError, ModelFrf, DEFAULT_MAX_FREQUENCY_HZ};
use dec_sim::frf_request::{model_frf, ModelFrfRequest, ModelFrfRequestError};
use serde::Serialize;

use crate::error::CliError;
use crate::plot;
use crate::stimulus::{parse_angles, parse_sequence};

/// The default amplitudes of the model route.
const DEFAULT_PEAK_TO_PEAK: &str = "0.5deg,1deg,2deg,4deg,8deg";

/// Arguments of `dec frf`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset. With
    /// --measured, the model's FRF is overlaid in the plot.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// The stimulus, `prts:SEQUENCE:STATE_DURATION` (SEQUENCE peterka242 or prts80, the
    /// state duration in s). Default for the model route: prts:peterka242:0.25. With
    /// --measured the recorded tilt is checked against it (refused when it does not
    /// follow it), or `auto`: the PRTS identified from the recorded tilt.
    #[arg(long, value_name = "SPEC")]
    stimulus: Option<String>,
    /// Tilt peak-to-peak amplitudes, comma-separated angles with `deg` or `rad` suffix.
    /// Model route default: 0.5deg,1deg,2deg,4deg,8deg. With --measured and --stimulus:
    /// the one amplitude of the recorded PRTS, written to the output's `amplitude` (for
    /// `dec fit`) and used by the overlaid model (default: estimated as the recorded
    /// tilt's max − min, reported as `estimated`).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    peak_to_peak: Option<String>,
    /// Feedback delay τ in s, overriding the parameter file's controller.delay.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// With a delay above the loop's delay margin (no periodic steady state), give the
    /// formal transfer function anyway, with a warning (on stderr and in the JSON's
    /// `warning`), instead of refusing it (exit 2).
    #[arg(long)]
    allow_unstable: bool,
    /// Highest harmonic frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_MAX_FREQUENCY_HZ, allow_hyphen_values = true)]
    max_frequency: f64,
    /// Bins as ranges of energy-harmonic indices j (from 1), e.g. `1,2,3-4,4-5`; default:
    /// the stimulus's standard bins (docs/posturography.md) within --max-frequency.
    #[arg(long, value_name = "LIST")]
    bins: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    pub(crate) format: Format,
    /// Write to FILE (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the Bode plot (gain and phase of the bins) into FILE.svg.
    #[arg(long, value_name = "FILE.svg")]
    pub(crate) plot: Option<PathBuf>,
    /// A recording to estimate the FRF from, instead of the model: delimited text (time,
    /// tilt and sway columns) or a C3D motion-capture file (`*.c3d`: analog channels and
    /// markers by label, `--columns ,TILT,SWAY`, --sway). Several trials of one subject
    /// and condition (`--measured a.csv b.csv c.csv`) are pooled: spectra averaged over
    /// all their cycles.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    measured: Vec<PathBuf>,
    /// How to read the recording and where its cycles lie.
    #[command(flatten)]
    pub(crate) recording: crate::recording_args::RecordingArgs,
    /// Units of the recording's tilt and sway columns.
    #[arg(long, value_enum, default_value_t = Units::Rad)]
    units: Units,
    /// Interpolate the recording linearly onto a uniform grid at RATE Hz.
    #[arg(long, value_name = "RATE", allow_hyphen_values = true)]
    resample: Option<f64>,
    /// Without --resample: the largest accepted deviation of a sampling interval from
    /// the mean interval, relative.
    #[arg(long, value_name = "FRACTION", default_value_t = DEFAULT_JITTER_TOLERANCE, allow_hyphen_values = true)]
    jitter_tolerance: f64,
    /// Fill missing values (empty or NaN) by linear interpolation instead of refusing them.
    #[arg(long)]
    pub(crate) fill_gaps: bool,
    /// The stimulus cycle in s, when the stimulus is not given by --stimulus.
    #[arg(
        long,
        value_name = "S",
        allow_hyphen_values = true,
        conflicts_with = "stimulus"
    )]
    cycle: Option<f64>,
    /// With --cycle: which harmonics carry the stimulus (odd for a PRTS).
    #[arg(long, value_enum, default_value_t = Harmonics::Odd)]
    harmonics: Harmonics,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Format {
    /// One JSON document.
    Json,
    /// One row per harmonic and bin, with a header.
    Csv,
}

/// Units of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
enum Units {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

/// Energy-bearing harmonics with --cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Harmonics {
    /// k = 1, 3, 5, ...
    Odd,
    /// k = 1, 2, 3, ...
    All,
}

/// Parses `prts:SEQUENCE:STATE_DURATION`.
pub(crate) fn parse_stimulus(spec: &str) -> Result<(PrtsSequence, f64), CliError> {
    let bad = |why: &str| CliError::Input(format!("--stimulus '{spec}': {why}"));
    let parts: Vec<&str> = spec.split(':').collect();
    match parts.as_slice() {
        ["prts", sequence, duration] => {
            let sequence = parse_sequence(sequence, "--stimulus")?;
            let duration: f64 = duration
                .parse()
                .ok()
                .filter(|d: &f64| d.is_finite() && *d > 0.0)
                .ok_or_else(|| bad("the state duration must be a positive number of seconds"))?;
            Ok((sequence, duration))
        }
        _ => Err(bad(
            "expected prts:SEQUENCE:STATE_DURATION, e.g. prts:peterka242:0.25",
        )),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let mut inputs: Vec<(&str, &Path)> = [
        ("--params", &args.params),
        ("--tilt-file", &args.recording.tilt_file),
    ]
    .into_iter()
    .filter_map(|(flag, path)| Some((flag, path.as_deref()?)))
    .collect();
    inputs.extend(args.measured.iter().map(|p| ("--measured", p.as_path())));
    let outputs: Vec<(&str, &Path)> = [("--out", &args.out), ("--plot", &args.plot)]
        .into_iter()
        .filter_map(|(flag, path)| Some((flag, path.as_deref()?)))
        .collect();
    crate::output::refuse_overwriting_inputs(&inputs, &outputs)?;
    let plot_target = match &args.plot {
        Some(path) => Some(plot::check_plot_target(path)?),
        None => None,
    };
    let out_target = match &args.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => None,
    };
    if !(args.max_frequency.is_finite() && args.max_frequency > 0.0) {
        return Err(CliError::Input(format!(
            "--max-frequency {}: must be a positive number of Hz",
            args.max_frequency
        )));
    }
    let (text, svg) = match args.measured.as_slice() {
        [] => model_route(args)?,
        [path] => match args.recording.sway_columns()? {
            Some(sways) => crate::frf_outputs::measured_outputs(args, path, &sways)?,
            None => measured(args, path)?,
        },
        paths => crate::frf_trials::pooled(args, paths)?,
    };
    if let (Some(path), Some(_), Some(svg)) = (&args.plot, plot_target, svg) {
        plot::write_svg(path, &svg)?;
    }
    let out = args.out.as_deref().zip(out_target.as_deref());
    crate::output::write_text_or_print(out, &text)?;
    Ok(ExitCode::SUCCESS)
}

/// The model from --params with --delay applied.
fn model(args: &Args) -> Result<Model, CliError> {
    crate::delay_arg::apply(
        crate::input::load_model(args.params.as_deref())?,
        args.delay,
    )
}

/// The model FRF of `request`, refused (or, with --allow-unstable, warned about) when the
/// delayed loop has no periodic steady state.
fn steady_model_frf(
    args: &Args,
    model: Model,
    request: &ModelFrfRequest,
) -> Result<ModelFrf, CliError> {
    let source = crate::delay_arg::source(args.params.as_deref(), args.delay);
    let warning = crate::delay_arg::steady_state_or_warning(&model, &source, args.allow_unstable)?;
    let mut frf = model_frf(&model, request).map_err(request_error)?;
    frf.warning = warning;
    Ok(frf)
}

/// A request field as the CLI's flag: `max_frequency` -> `--max-frequency`.
fn flagged(message: String, field: Option<&str>) -> String {
    match field {
        Some(field) if message.starts_with(field) => {
            format!("--{}{}", field.replace('_', "-"), &message[field.len()..])
        }
        _ => message,
    }
}

fn frf_error(e: FrfError) -> CliError {
    match e {
        FrfError::Signal(s) => CliError::Input(s.to_string()),
        FrfError::NotStable(p) => {
            CliError::Input(format!("the model has no periodic steady state: {p}"))
        }
        FrfError::Singular { .. } => CliError::Failure(e.to_string()),
        FrfError::TooManyPoints { .. } => {
            CliError::Input(flagged(e.to_string(), Some("max_frequency")))
        }
    }
}

fn request_error(e: ModelFrfRequestError) -> CliError {
    match e {
        ModelFrfRequestError::Frf(e) => frf_error(e),
        // The state duration comes from --stimulus, already checked by parse_stimulus.
        other => {
            let field = other.field();
            CliError::Input(flagged(other.to_string(), field))
        }
    }
}

/// --bins parsed (checked against the harmonics by the library).
fn requested_bins(args: &Args) -> Result<Option<Vec<Bin>>, CliError> {
    args.bins
        .as_deref()
        .map(|text| parse_bins(text).map_err(|e| CliError::Input(format!("--bins: {e}"))))
        .transpose()
}

pub(crate) fn json_text<T: Serialize>(value: &T) -> Result<String, CliError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::Failure(format!("cannot serialise the FRF: {e}")))?;
    text.push('\n');
    Ok(text)
}

fn model_route(args: &Args) -> Result<(String, Option<String>), CliError> {
    let spec = args.stimulus.as_deref().unwrap_or("prts:peterka242:0.25");
    let (sequence, state_duration) = parse_stimulus(spec)?;
    let request = ModelFrfRequest {
        sequence,
        state_duration,
        peak_to_peak: parse_angles(
            args.peak_to_peak.as_deref().unwrap_or(DEFAULT_PEAK_TO_PEAK),
            "--peak-to-peak",
        )?,
        max_frequency: args.max_frequency,
        bins: requested_bins(args)?,
    };
    let bins = request.check().map_err(request_error)?;
    // The parameter file is read once (a FIFO cannot be read twice): a chain goes its own way.
    let model = match &args.params {
        Some(path) => {
            let text = crate::input::read_text(path, "parameter")?;
            if dec_model::chain::is_chain_document(&text) {
                let csv = matches!(args.format, Format::Csv);
                let (text, frf) =
                    crate::frf_chain::model_route(path, &text, args.delay, csv, &request, &bins)?;
                let svg = match args.plot {
                    Some(_) => Some(dec_plot::chain_frf::chain_frf_svg(&frf, &file_name(path))?),
                    None => None,
                };
                return Ok((text, svg));
            }
            crate::input::model_from_text(path, &text)?
        }
        None => crate::input::load_model(None)?,
    };
    let frf = steady_model_frf(args, crate::delay_arg::apply(model, args.delay)?, &request)?;
    let text = match args.format {
        Format::Json => json_text(&frf)?,
        Format::Csv => model_csv(&frf),
    };
    let svg = match args.plot {
        Some(_) => Some(dec_plot::model_frf::model_frf_svg(&frf)?),
        None => None,
    };
    Ok((text, svg))
}

fn model_csv(frf: &ModelFrf) -> String {
    let mut out = String::from("peak_to_peak,kind,frequency_hz,re,im,gain,phase_deg\n");
    for a in &frf.amplitudes {
        for (kind, points) in [("harmonic", &a.harmonics), ("bin", &a.bins)] {
            for p in points.iter() {
                out.push_str(&format!(
                    "{:?},{kind},{:?},{:?},{:?},{:?},{:?}\n",
                    a.peak_to_peak, p.frequency_hz, p.re, p.im, p.gain, p.phase_deg
                ));
            }
        }
    }
    out
}

fn measured(args: &Args, path: &Path) -> Result<(String, Option<String>), CliError> {
    let file = path.display().to_string();
    let (request, peak_to_peak) = measured_request(args)?;
    let refused = |e: MeasuredRequestError| refusal(&file, e);
    let gaps = if args.fill_gaps {
        GapPolicy::Interpolate
    } else {
        GapPolicy::Refuse
    };
    let recording = args.recording.read(path, gaps, request.units)?;
    // Printed once the analysis succeeded: a refusal is one line on stderr.
    let warnings = recording.layout.warnings.clone();
    let (report, _) =
        measured_report_at(recording, &file, &request, peak_to_peak).map_err(refused)?;
    for warning in &warnings {
        eprintln!("warning: {file}: {warning}");
    }
    for warning in &report.warnings {
        eprintln!("warning: {file}: {warning}");
    }
    let text = match args.format {
        Format::Json => json_text(&report)?,
        Format::Csv => measured_csv(&report.harmonics, &report.bins),
    };
    let svg = match args.plot {
        None => None,
        Some(_) => Some(measured_plot(
            args,
            &report.stimulus,
            report.amplitude,
            &report.bins,
            format!("measured ({} cycles)", report.cycles_used),
            &file_name(path),
        )?),
    };
    Ok((text, svg))
}

/// The measured route's request and the given PRTS amplitude, checked before any file is
/// read.
pub(crate) fn measured_request(args: &Args) -> Result<(MeasuredRequest, Option<f64>), CliError> {
    args.recording.check()?;
    let known = match args.stimulus.as_deref() {
        Some("auto") => Some(CycleSpec::Auto),
        Some(spec) => {
            let (sequence, state_duration) = parse_stimulus(spec)?;
            Some(CycleSpec::Prts {
                sequence,
                state_duration,
            })
        }
        None => None,
    };
    let stimulus = match (known, args.cycle) {
        (Some(spec), _) => spec,
        (None, Some(cycle)) => CycleSpec::Cycle {
            cycle,
            harmonics: match args.harmonics {
                Harmonics::Odd => dec_signal::measured_request::Harmonics::Odd,
                Harmonics::All => dec_signal::measured_request::Harmonics::All,
            },
        },
        (None, None) => {
            return Err(CliError::Input(
                "--measured needs the stimulus cycle: --cycle S or --stimulus prts:SEQUENCE:STATE_DURATION"
                    .into(),
            ))
        }
    };
    let request = MeasuredRequest {
        stimulus,
        units: match args.units {
            Units::Rad => dec_signal::measured_request::Units::Rad,
            Units::Deg => dec_signal::measured_request::Units::Deg,
        },
        resample: args.resample,
        jitter_tolerance: args.jitter_tolerance,
        max_frequency: args.max_frequency,
        bins: requested_bins(args)?,
        skip: args.recording.skip()?,
        start: args.recording.start,
        platform_lag: args.recording.platform_lag,
    };
    request.check().map_err(|e| refusal("", e))?;
    let peak_to_peak = match (&args.peak_to_peak, known) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(CliError::Input(
                "--peak-to-peak: an amplitude needs --stimulus prts:SEQUENCE:STATE_DURATION".into(),
            ))
        }
        (Some(text), Some(_)) => match parse_angles(text, "--peak-to-peak")?.as_slice() {
            [one] => Some(*one),
            _ => {
                return Err(CliError::Input(format!(
                    "--peak-to-peak '{text}': a recording has one amplitude; give one angle"
                )))
            }
        },
    };
    Ok((request, peak_to_peak))
}

/// A refusal of the measured route: about the recording `file` (named first), or about
/// a request field (named as its flag).
pub(crate) fn refusal(file: &str, e: MeasuredRequestError) -> CliError {
    match e {
        MeasuredRequestError::NotUniform(e) => {
            CliError::Input(format!("{file}: {e} (--resample RATE)"))
        }
        MeasuredRequestError::Recording(_)
        | MeasuredRequestError::NoTiltAmplitude
        | MeasuredRequestError::StimulusMismatch(_)
        | MeasuredRequestError::NoStimulus(_) => CliError::Input(format!("{file}: {e}")),
        other => {
            let field = other.field();
            CliError::Input(flagged(other.to_string(), field))
        }
    }
}

/// The measured route's plot, the publication figure (`dec_plot::frf_figure`): the bins
/// with their 95% intervals and coherence, and with `--params` the model's FRF at the
/// recorded PRTS (given or identified) and amplitude at the same bins over them, the phases
/// of both on one branch.
pub(crate) fn measured_plot(
    args: &Args,
    stimulus: &MeasuredStimulus,
    amplitude: Option<MeasuredAmplitude>,
    bins: &[MeasuredPoint],
    label: String,
    name: &str,
) -> Result<String, CliError> {
    let measured = bins
        .iter()
        .map(|p| dec_plot::frf_figure::MeasuredPoint {
            frequency_hz: p.frequency_hz,
            gain: p.gain,
            phase_deg: p.phase_deg,
            gain_ci95: match p.gain_ci95 {
                [Some(lo), Some(hi)] => Some([lo, hi]),
                [None, Some(hi)] => Some([0.0, hi]),
                _ => None,
            },
            phase_ci95_deg: match p.phase_ci95_deg {
                [Some(lo), Some(hi)] => Some([lo, hi]),
                _ => None,
            },
            coherence: Some(p.coherence),
        })
        .collect();
    let mut column = dec_plot::frf_figure::FrfColumn {
        measured_label: label,
        measured,
        ..Default::default()
    };
    let mut title = format!("Measured FRF from support tilt to body sway, {name}");
    let mut caption = None;
    if let (Some(_), Some(sequence), Some(state_duration), Some(amplitude)) = (
        &args.params,
        stimulus.sequence,
        stimulus.state_duration,
        amplitude,
    ) {
        let overlay = ModelFrfRequest {
            sequence,
            state_duration,
            peak_to_peak: vec![amplitude.peak_to_peak],
            max_frequency: args.max_frequency,
            bins: Some(stimulus.bins.clone()),
        };
        let model_frf = steady_model_frf(args, model(args)?, &overlay)?;
        for a in &model_frf.amplitudes {
            column.models.push(dec_plot::frf_figure::ModelCurve {
                label: format!(
                    "DEC model (c = {})",
                    dec_plot::frf_figure::sig3(a.compensation)
                ),
                points: a
                    .bins
                    .iter()
                    .map(|p| (p.frequency_hz, num_complex::Complex64::new(p.re, p.im)))
                    .collect(),
                style: None,
            });
        }
        title = format!("Measured FRF from support tilt to body sway and the DEC model, {name}");
        caption = Some(format!(
            "PRTS {} (Δ = {} s), {}° peak to peak, model τ = {} s",
            model_frf.stimulus.sequence.name(),
            dec_plot::reproduce::sig(model_frf.stimulus.state_duration),
            dec_plot::frf_figure::sig3(amplitude.peak_to_peak.to_degrees()),
            dec_plot::reproduce::sig(model_frf.stimulus.delay)
        ));
    }
    Ok(dec_plot::frf_figure::frf_figure_svg(
        &dec_plot::frf_figure::FrfFigure {
            title,
            caption,
            columns: vec![column],
            gain_label: None,
        },
    )?)
}

/// The last component of `path`, as a title names the recording.
pub(crate) fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    )
}

/// The measured route's CSV: one row per harmonic and bin, the table
/// `dec_signal::tidy::measured_table` (the Python module's frame of the same result).
pub(crate) fn measured_csv(harmonics: &[MeasuredPoint], bins: &[MeasuredPoint]) -> String {
    dec_signal::tidy::measured_table(harmonics, bins).to_csv()
}
