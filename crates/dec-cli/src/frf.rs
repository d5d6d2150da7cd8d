//! `dec frf`: frequency response functions of posturography.
//!
//! Model route (default): the model's FRF from support tilt to body sway under a PRTS, on
//! the exact periodic steady state, per peak-to-peak amplitude (`dec_sim::frf`).
//! Measured route (`--measured FILE`): the FRF, coherence and 95% bounds from a recording
//! (`dec_signal::measured`). This module parses arguments, reads the recording, formats
//! JSON or CSV and draws the Bode plot.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;
use dec_model::{Model, Params};
use dec_signal::binning::{bins_within, check_bins, parse_bins, standard_bins, Bin};
use dec_signal::measured::{measured_frf, MeasuredFrf, MeasuredPoint};
use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_signal::recording::{
    ColumnNames, GapPolicy, Recording, Sampling, DEFAULT_JITTER_TOLERANCE,
};
use dec_sim::frf::{prts_frf, FrfError, ModelFrf, DEFAULT_MAX_FREQUENCY_HZ};
use serde::Serialize;

use crate::error::CliError;
use crate::input::{print_stdout, read_text};
use crate::plot;
use crate::stimulus::{parse_angles, parse_sequence};
use dec_plot::bode::{bode_svg, BodeCurve, BodePoint};

/// The default amplitudes of the model route.
const DEFAULT_PEAK_TO_PEAK: &str = "0.5deg,1deg,2deg,4deg,8deg";

/// The most amplitudes one call accepts.
const MAX_AMPLITUDES: usize = 1000;

/// Arguments of `dec frf`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset. With
    /// --measured, the model's FRF is overlaid in the plot.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// The stimulus, `prts:SEQUENCE:STATE_DURATION` (SEQUENCE peterka242 or prts80, the
    /// state duration in s). Default for the model route: prts:peterka242:0.25.
    #[arg(long, value_name = "SPEC")]
    stimulus: Option<String>,
    /// Tilt peak-to-peak amplitudes, comma-separated angles with `deg` or `rad` suffix.
    /// Model route default: 0.5deg,1deg,2deg,4deg,8deg. With --measured and --params, the
    /// amplitude of the overlaid model (default: the recording's tilt peak-to-peak).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    peak_to_peak: Option<String>,
    /// Feedback delay τ in s, overriding the parameter file's controller.delay.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    delay: Option<f64>,
    /// Highest harmonic frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_MAX_FREQUENCY_HZ, allow_negative_numbers = true)]
    max_frequency: f64,
    /// Bins as ranges of energy-harmonic indices j (from 1), e.g. `1,2,3-4,4-5`; default:
    /// the stimulus's standard bins (docs/posturography.md) within --max-frequency.
    #[arg(long, value_name = "LIST")]
    bins: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Write to FILE (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the Bode plot (gain and phase of the bins) into FILE.svg.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// A recording (CSV with a header) to estimate the FRF from, instead of the model.
    #[arg(long, value_name = "FILE.csv")]
    measured: Option<PathBuf>,
    /// The recording's time, tilt and sway column names.
    #[arg(long, value_name = "T,TILT,SWAY", default_value = "t,tilt,sway")]
    columns: String,
    /// Units of the recording's tilt and sway columns.
    #[arg(long, value_enum, default_value_t = Units::Rad)]
    units: Units,
    /// Interpolate the recording linearly onto a uniform grid at RATE Hz.
    #[arg(long, value_name = "RATE", allow_negative_numbers = true)]
    resample: Option<f64>,
    /// Without --resample: the largest accepted deviation of a sampling interval from
    /// the mean interval, relative.
    #[arg(long, value_name = "FRACTION", default_value_t = DEFAULT_JITTER_TOLERANCE, allow_negative_numbers = true)]
    jitter_tolerance: f64,
    /// Fill missing values (empty or NaN) by linear interpolation instead of refusing them.
    #[arg(long)]
    fill_gaps: bool,
    /// The stimulus cycle in s, when the stimulus is not given by --stimulus.
    #[arg(
        long,
        value_name = "S",
        allow_negative_numbers = true,
        conflicts_with = "stimulus"
    )]
    cycle: Option<f64>,
    /// With --cycle: which harmonics carry the stimulus (odd for a PRTS).
    #[arg(long, value_enum, default_value_t = Harmonics::Odd)]
    harmonics: Harmonics,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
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
fn parse_stimulus(spec: &str) -> Result<(PrtsSequence, f64), CliError> {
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
    let (text, svg) = match &args.measured {
        Some(path) => measured(args, path)?,
        None => model_route(args)?,
    };
    if let (Some(path), Some(_), Some(svg)) = (&args.plot, plot_target, svg) {
        plot::write_svg(path, &svg)?;
    }
    match (&args.out, out_target) {
        (Some(path), Some(target)) => {
            let fail = |e: std::io::Error| {
                CliError::Failure(format!("cannot write {}: {e}", path.display()))
            };
            crate::output::write_atomically(
                &target,
                |file| file.write_all(text.as_bytes()).map_err(fail),
                fail,
            )?;
        }
        _ => print_stdout(&text)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// The model from --params with --delay applied.
fn model(args: &Args) -> Result<Model, CliError> {
    let base = crate::input::load_model(args.params.as_deref())?;
    match args.delay {
        None => Ok(base),
        Some(delay) => {
            let params: Params = base
                .params()
                .with_delay(delay)
                .map_err(|e| CliError::Input(format!("--delay {delay}: {e}")))?;
            Model::new(params).map_err(|e| CliError::Input(e.to_string()))
        }
    }
}

/// The bins: --bins (checked) or the standard ones within the harmonics available.
fn choose_bins(
    args: &Args,
    standard: Option<&[Bin]>,
    available: usize,
) -> Result<Vec<Bin>, CliError> {
    let bins = match (&args.bins, standard) {
        (Some(text), _) => {
            let bins = parse_bins(text).map_err(|e| CliError::Input(format!("--bins: {e}")))?;
            check_bins(&bins, available).map_err(|e| CliError::Input(format!("--bins: {e}")))?;
            bins
        }
        (None, Some(standard)) => bins_within(standard, available),
        (None, None) => (1..=available).map(|j| Bin::new(j, j)).collect(),
    };
    if bins.is_empty() {
        return Err(CliError::Input(format!(
            "--max-frequency {}: no standard bin lies within the {available} harmonics below it; give --bins",
            args.max_frequency
        )));
    }
    Ok(bins)
}

fn frf_error(e: FrfError) -> CliError {
    match e {
        FrfError::Signal(s) => CliError::Input(s.to_string()),
        FrfError::NotStable(p) => {
            CliError::Input(format!("the model has no periodic steady state: {p}"))
        }
        FrfError::Singular { .. } => CliError::Failure(e.to_string()),
    }
}

fn json_text<T: Serialize>(value: &T) -> Result<String, CliError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::Failure(format!("cannot serialise the FRF: {e}")))?;
    text.push('\n');
    Ok(text)
}

fn model_route(args: &Args) -> Result<(String, Option<String>), CliError> {
    let spec = args.stimulus.as_deref().unwrap_or("prts:peterka242:0.25");
    let (sequence, state_duration) = parse_stimulus(spec)?;
    let amplitudes = parse_angles(
        args.peak_to_peak.as_deref().unwrap_or(DEFAULT_PEAK_TO_PEAK),
        "--peak-to-peak",
    )?;
    if amplitudes.len() > MAX_AMPLITUDES {
        return Err(CliError::Input(format!(
            "--peak-to-peak: {} amplitudes, more than {MAX_AMPLITUDES}",
            amplitudes.len()
        )));
    }
    for &a in &amplitudes {
        if a <= 0.0 {
            return Err(CliError::Input(format!(
                "--peak-to-peak: {a} rad; amplitudes must be positive"
            )));
        }
    }
    let probe = PrtsStimulus {
        sequence,
        state_duration,
        peak_to_peak: 1.0,
    };
    let available = probe.energy_harmonics(args.max_frequency).len();
    if available == 0 {
        return Err(CliError::Input(format!(
            "--max-frequency {}: below the first stimulus harmonic ({} Hz)",
            args.max_frequency,
            1.0 / probe.cycle()
        )));
    }
    let bins = choose_bins(args, Some(standard_bins(sequence)), available)?;
    let model = model(args)?;
    let frf = prts_frf(
        &model,
        sequence,
        state_duration,
        &amplitudes,
        args.max_frequency,
        &bins,
    )
    .map_err(frf_error)?;
    let text = match args.format {
        Format::Json => json_text(&frf)?,
        Format::Csv => model_csv(&frf),
    };
    let svg = match args.plot {
        Some(_) => Some(model_plot(&frf, None)?),
        None => None,
    };
    Ok((text, svg))
}

fn model_curves(frf: &ModelFrf) -> Vec<BodeCurve> {
    frf.amplitudes
        .iter()
        .map(|a| BodeCurve {
            label: format!(
                "model, {:.3}° p-p (c = {:.3})",
                a.peak_to_peak.to_degrees(),
                a.compensation
            ),
            points: a
                .bins
                .iter()
                .map(|p| BodePoint {
                    frequency_hz: p.frequency_hz,
                    gain: p.gain,
                    phase_deg: p.phase_deg,
                    bounds: None,
                })
                .collect(),
            measured: false,
        })
        .collect()
}

fn model_plot(frf: &ModelFrf, measured: Option<BodeCurve>) -> Result<String, CliError> {
    let mut curves = model_curves(frf);
    let mut title = format!(
        "Support tilt to body sway, PRTS {} (Δ = {} s), τ = {} s",
        frf.stimulus.sequence.name(),
        frf.stimulus.state_duration,
        frf.stimulus.delay
    );
    if let Some(m) = measured {
        curves.push(m);
        title = format!("Measured FRF with 95% bounds; {title}");
    }
    Ok(bode_svg(&title, &curves)?)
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

/// The recording's description in the JSON output.
#[derive(Debug, Serialize)]
struct RecordingInfo {
    file: String,
    rows: usize,
    units: Units,
    rate: f64,
    resampled: bool,
    max_jitter: f64,
    gaps_filled: usize,
}

/// The stimulus's description in the measured JSON output.
#[derive(Debug, Serialize)]
struct MeasuredStimulus {
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    sequence: Option<PrtsSequence>,
    #[serde(skip_serializing_if = "Option::is_none")]
    state_duration: Option<f64>,
    cycle: f64,
    max_frequency_hz: f64,
    bins: Vec<Bin>,
}

#[derive(Debug, Serialize)]
struct MeasuredOutput {
    recording: RecordingInfo,
    stimulus: MeasuredStimulus,
    cycles_recorded: usize,
    cycles_used: usize,
    samples_per_cycle: usize,
    harmonics: Vec<MeasuredPoint>,
    bins: Vec<MeasuredPoint>,
}

fn measured(args: &Args, path: &Path) -> Result<(String, Option<String>), CliError> {
    let names: Vec<&str> = args.columns.split(',').map(str::trim).collect();
    let [time, tilt, sway] = names.as_slice() else {
        return Err(CliError::Input(format!(
            "--columns '{}': expected three names T,TILT,SWAY",
            args.columns
        )));
    };
    let columns = ColumnNames {
        time: time.to_string(),
        tilt: tilt.to_string(),
        sway: sway.to_string(),
    };
    let file = path.display().to_string();
    let in_file = |e: dec_signal::SignalError| CliError::Input(format!("{file}: {e}"));
    // Cheap argument checks first.
    let known = match (&args.stimulus, args.cycle) {
        (Some(spec), _) => Some(parse_stimulus(spec)?),
        (None, Some(cycle)) => {
            if !(cycle.is_finite() && cycle > 0.0) {
                return Err(CliError::Input(format!("--cycle {cycle}: must be a positive number of seconds")));
            }
            None
        }
        (None, None) => {
            return Err(CliError::Input(
                "--measured needs the stimulus cycle: --cycle S or --stimulus prts:SEQUENCE:STATE_DURATION"
                    .into(),
            ))
        }
    };
    if !(args.jitter_tolerance.is_finite() && args.jitter_tolerance >= 0.0) {
        return Err(CliError::Input(format!(
            "--jitter-tolerance {}: must be a finite fraction >= 0",
            args.jitter_tolerance
        )));
    }
    let gaps = if args.fill_gaps {
        GapPolicy::Interpolate
    } else {
        GapPolicy::Refuse
    };
    let text = read_text(path, "recording")?;
    let mut recording = Recording::from_csv_str(&text, &columns, gaps).map_err(in_file)?;
    if args.units == Units::Deg {
        for v in recording.tilt.iter_mut().chain(recording.sway.iter_mut()) {
            *v = v.to_radians();
        }
    }
    let rows = recording.time.len();
    let (uniform, sampling): (Recording, Sampling) = match args.resample {
        Some(rate) => {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(CliError::Input(format!(
                    "--resample {rate}: must be a positive rate in Hz"
                )));
            }
            recording.resample(rate).map_err(in_file)?
        }
        None => {
            let sampling = recording
                .check_uniform(args.jitter_tolerance)
                .map_err(|e| CliError::Input(format!("{file}: {e} (--resample RATE)")))?;
            (recording, sampling)
        }
    };
    let (cycle, harmonics, standard) = match known {
        Some((sequence, state_duration)) => {
            let p = PrtsStimulus {
                sequence,
                state_duration,
                peak_to_peak: 1.0,
            };
            (
                p.cycle(),
                p.energy_harmonics(args.max_frequency),
                Some(standard_bins(sequence)),
            )
        }
        None => {
            let cycle = args.cycle.unwrap_or(f64::NAN);
            let top = (args.max_frequency * cycle + 1e-9).floor().min(1e7) as usize;
            let ks: Vec<usize> = (1..=top)
                .filter(|k| args.harmonics == Harmonics::All || k % 2 == 1)
                .collect();
            (cycle, ks, None)
        }
    };
    if harmonics.is_empty() {
        return Err(CliError::Input(format!(
            "--max-frequency {}: below the first harmonic of the {cycle} s cycle",
            args.max_frequency
        )));
    }
    let bins = choose_bins(args, standard, harmonics.len())?;
    let frf: MeasuredFrf = measured_frf(
        &uniform.tilt,
        &uniform.sway,
        sampling.rate,
        cycle,
        &harmonics,
        &bins,
    )
    .map_err(in_file)?;
    let output = MeasuredOutput {
        recording: RecordingInfo {
            file: file.clone(),
            rows,
            units: args.units,
            rate: sampling.rate,
            resampled: sampling.resampled,
            max_jitter: sampling.max_jitter,
            gaps_filled: uniform.gaps_filled,
        },
        stimulus: MeasuredStimulus {
            kind: if known.is_some() { "prts" } else { "cycle" },
            sequence: known.map(|k| k.0),
            state_duration: known.map(|k| k.1),
            cycle,
            max_frequency_hz: args.max_frequency,
            bins: bins.clone(),
        },
        cycles_recorded: frf.cycles_recorded,
        cycles_used: frf.cycles_used,
        samples_per_cycle: frf.samples_per_cycle,
        harmonics: frf.harmonics.clone(),
        bins: frf.bins.clone(),
    };
    let text = match args.format {
        Format::Json => json_text(&output)?,
        Format::Csv => measured_csv(&frf),
    };
    let svg = match args.plot {
        None => None,
        Some(_) => {
            let curve = BodeCurve {
                label: format!("measured ({} cycles)", frf.cycles_used),
                points: frf
                    .bins
                    .iter()
                    .map(|p| BodePoint {
                        frequency_hz: p.frequency_hz,
                        gain: p.gain,
                        phase_deg: p.phase_deg,
                        bounds: match (p.gain_ci95, p.phase_ci95_deg) {
                            ([Some(a), Some(b)], [Some(c), Some(d)]) => Some(([a, b], [c, d])),
                            _ => None,
                        },
                    })
                    .collect(),
                measured: true,
            };
            match (&args.params, known) {
                (Some(_), Some((sequence, state_duration))) => {
                    let amplitude = match &args.peak_to_peak {
                        Some(text) => parse_angles(text, "--peak-to-peak")?,
                        None => vec![peak_to_peak_of_cycles(&uniform.tilt, frf.samples_per_cycle)],
                    };
                    let model = model(args)?;
                    let model_frf = prts_frf(
                        &model,
                        sequence,
                        state_duration,
                        &amplitude,
                        args.max_frequency,
                        &bins,
                    )
                    .map_err(frf_error)?;
                    Some(model_plot(&model_frf, Some(curve))?)
                }
                _ => Some(bode_svg("Measured FRF with 95% bounds", &[curve])?),
            }
        }
    };
    Ok((text, svg))
}

/// The tilt's peak-to-peak over the cycles after the first.
fn peak_to_peak_of_cycles(tilt: &[f64], samples_per_cycle: usize) -> f64 {
    let used = &tilt[samples_per_cycle.min(tilt.len())..];
    let (lo, hi) = used
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

fn option(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:?}"))
}

fn measured_csv(frf: &MeasuredFrf) -> String {
    let mut out = String::from(
        "kind,frequency_hz,re,im,gain,phase_deg,coherence,gain_ci95_lo,gain_ci95_hi,phase_ci95_lo_deg,phase_ci95_hi_deg,dof\n",
    );
    for (kind, points) in [("harmonic", &frf.harmonics), ("bin", &frf.bins)] {
        for p in points.iter() {
            out.push_str(&format!(
                "{kind},{:?},{:?},{:?},{:?},{:?},{:?},{},{},{},{},{}\n",
                p.frequency_hz,
                p.re,
                p.im,
                p.gain,
                p.phase_deg,
                p.coherence,
                option(p.gain_ci95[0]),
                option(p.gain_ci95[1]),
                option(p.phase_ci95_deg[0]),
                option(p.phase_ci95_deg[1]),
                p.dof
            ));
        }
    }
    out
}
