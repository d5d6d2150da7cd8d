//! `dec eurobench prts`: the Eurobench posture testbed's PRTS performance indicators of a
//! recorded trial, `pi_prts_frf.yaml` (the body-sway FRF) and `pi_prts_sway.yaml` (its
//! human-likeness score), with the protocol's analysis defaults
//! (`dec_signal::eurobench`). The FRF is `dec frf --measured`'s, the score
//! `dec likeness --frf`'s: the same library functions.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use dec_signal::eurobench::{prts_indicators, PrtsIndicators, PrtsProtocol};
use dec_signal::likeness::Reference;
use dec_signal::measured_request::{
    measured_report_at, CycleSpec, MeasuredReport, MeasuredRequest, MeasuredRequestError, Skip,
    Units,
};
use dec_signal::recording::{GapPolicy, DEFAULT_JITTER_TOLERANCE};
use serde::Serialize;

use crate::error::CliError;
use crate::input::read_text;
use crate::output::{json_text, print_stdout, refuse_overwriting_inputs, resolve_target};
use crate::recording_args::{DelimiterArg, RecordingArgs};

/// The file names of the two indicators, as the benchmark's pipeline expects them.
const FRF_FILE: &str = "pi_prts_frf.yaml";
const SWAY_FILE: &str = "pi_prts_sway.yaml";

/// Arguments of `dec eurobench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    protocol: Protocol,
}

#[derive(Debug, clap::Subcommand)]
enum Protocol {
    /// The PRTS protocol: the FRF of a trial's body sway and its human-likeness score.
    Prts(PrtsArgs),
}

/// Arguments of `dec eurobench prts`. Defaults are the protocol's: prts80 at 0.25 s
/// states, 100 Hz, the first cycle skipped, a platform lag of 0.04 s, sway in degrees in
/// the column `COM_x` of a file whose time column is not used.
#[derive(Debug, clap::Args)]
struct PrtsArgs {
    /// The trial's body-sway recording.
    #[arg(long, value_name = "SWAY.csv")]
    sway: PathBuf,
    /// The support tilt (the platform's command file: time and tilt, with or without a
    /// header). Without it, and without a tilt column in --columns, the protocol's ideal
    /// tilt is used (--ideal-peak-to-peak, --tilt-phase, starting at --start).
    #[arg(long, value_name = "STIM.csv")]
    tilt_file: Option<PathBuf>,
    /// The ideal tilt's peak-to-peak (`1.0044642857deg`, or rad): the protocol's is 0.5 ·
    /// 225/112 degrees (its sequence divided by its maximum and halved).
    #[arg(long, value_name = "ANGLE")]
    ideal_peak_to_peak: Option<String>,
    /// Where the ideal tilt starts in the sequence, s into dec's cycle of it (the
    /// protocol's: 15.12 s, 12 samples into state 60 of prts80).
    #[arg(long, value_name = "SECONDS", default_value_t = PrtsProtocol::default().tilt_phase, allow_hyphen_values = true)]
    tilt_phase: f64,
    /// The normative reference (docs/likeness.md).
    #[arg(long, value_name = "REF.json")]
    reference: PathBuf,
    /// The folder the two YAML files are written to (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The recording's time, tilt and sway columns (names or 1-based positions; an empty
    /// entry leaves a column out).
    #[arg(long, value_name = "T,TILT,SWAY", default_value = "time,,COM_x")]
    columns: String,
    /// The tilt file's time and tilt columns.
    #[arg(long, value_name = "T,TILT", default_value = "1,2")]
    tilt_columns: String,
    /// Units of the tilt and sway.
    #[arg(long, value_enum, default_value_t = UnitsArg::Deg)]
    units: UnitsArg,
    /// The sampling rate of a text trial, Hz (row i at i / RATE; the time column is only
    /// compared), default the protocol's 100. Refused for a C3D trial (`*.c3d`, its
    /// channels named by --columns ,TILT,SWAY), whose rate is the file's.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    rate: Option<f64>,
    /// The time of the stimulus's first sample in the recording's clock (row i at
    /// i / RATE), s: the protocol's 1.97.
    #[arg(long, value_name = "T", default_value_t = PrtsProtocol::default().start, allow_hyphen_values = true)]
    start: f64,
    /// The lag of the platform's motion behind its command, s.
    #[arg(long, value_name = "SECONDS", default_value_t = PrtsProtocol::default().platform_lag, allow_hyphen_values = true)]
    platform_lag: f64,
    /// Whole cycles dropped as transient.
    #[arg(long, value_name = "N", default_value_t = PrtsProtocol::default().skip_cycles)]
    skip_cycles: usize,
    /// The stimulus `prts:SEQUENCE:STATE_DURATION`.
    #[arg(long, value_name = "SPEC", default_value = "prts:prts80:0.25")]
    stimulus: String,
}

/// --units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum UnitsArg {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

/// What the command prints: the files written and the indicators.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    files: Vec<String>,
    protocol: &'static str,
    window: &'a dec_signal::measured_request::WindowInfo,
    /// How the recorded (or ideal) tilt matched the PRTS: the detected start, the match
    /// quality and the even-harmonic energy, as in `dec frf --measured`.
    #[serde(skip_serializing_if = "Option::is_none")]
    sync: Option<&'a dec_signal::measured_sync::SyncInfo>,
    cycles_used: usize,
    indicators: &'a PrtsIndicators,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    match &args.protocol {
        Protocol::Prts(prts) => run_prts(prts),
    }
}

fn run_prts(args: &PrtsArgs) -> Result<ExitCode, CliError> {
    // A closed stdout is refused before the work.
    drop(crate::output::stdout()?);
    let recording_args = recording_args_for(args, args.columns.clone());
    recording_args.check()?;
    let (sequence, state_duration) = crate::frf::parse_stimulus(&args.stimulus)?;
    let request = MeasuredRequest {
        stimulus: CycleSpec::Prts {
            sequence,
            state_duration,
        },
        units: match args.units {
            UnitsArg::Rad => Units::Rad,
            UnitsArg::Deg => Units::Deg,
        },
        resample: None,
        jitter_tolerance: DEFAULT_JITTER_TOLERANCE,
        max_frequency: dec_sim::frf::DEFAULT_MAX_FREQUENCY_HZ,
        bins: None,
        skip: Skip::Cycles(args.skip_cycles),
        start: Some(args.start),
        platform_lag: args.platform_lag,
    };
    let file = args.sway.display().to_string();
    let refused = |e: MeasuredRequestError| match e.field() {
        Some(field) => CliError::Input(format!("--{}: {e}", field.replace('_', "-"))),
        None => CliError::Input(format!("{file}: {e}")),
    };
    request.check().map_err(refused)?;

    // Outputs: two files in --out, never one of the inputs.
    let (frf_path, sway_path) = (args.out.join(FRF_FILE), args.out.join(SWAY_FILE));
    let mut inputs: Vec<(&str, &Path)> =
        vec![("--sway", &args.sway), ("--reference", &args.reference)];
    if let Some(tilt) = &args.tilt_file {
        inputs.push(("--tilt-file", tilt));
    }
    refuse_overwriting_inputs(&inputs, &[("--out", &frf_path), ("--out", &sway_path)])?;

    let reference_text = read_text(&args.reference, "reference")?;
    let reference = Reference::from_json_str(&reference_text)
        .map_err(|e| CliError::Input(format!("{}: {e}", args.reference.display())))?;
    let ideal = args.tilt_file.is_none() && recording_args.column_names()?.tilt.trim().is_empty();
    if !ideal && args.ideal_peak_to_peak.is_some() {
        return Err(CliError::Input(
            "--ideal-peak-to-peak: the trial has a tilt record (--tilt-file or a tilt column); \
             the ideal tilt is used only without one"
                .to_string(),
        ));
    }
    if ideal && dec_signal::c3d::is_c3d_path(&args.sway) {
        return Err(CliError::Input(format!(
            "--columns: {file} is a C3D trial: name its tilt channel (--columns ,TILT,SWAY); \
             the protocol's ideal tilt stands in only for a text trial without a tilt record"
        )));
    }
    let recording = if ideal {
        ideal_tilt_recording(args, &recording_args, sequence, state_duration)?
    } else {
        recording_args.read(&args.sway, GapPolicy::Refuse, request.units)?
    };
    let warnings = recording.layout.warnings.clone();
    let (report, _): (MeasuredReport, _) =
        measured_report_at(recording, &file, &request, None).map_err(refused)?;
    let indicators = prts_indicators(&report, &reference).map_err(|e| {
        CliError::Input(format!("{file} against {}: {e}", args.reference.display()))
    })?;
    for warning in warnings.iter().chain(&report.warnings) {
        eprintln!("warning: {file}: {warning}");
    }

    std::fs::create_dir_all(&args.out).map_err(|e| {
        CliError::Input(format!(
            "--out {}: cannot create the output folder: {e}",
            args.out.display()
        ))
    })?;
    for (path, text) in [
        (&frf_path, indicators.frf_yaml()),
        (&sway_path, indicators.sway_yaml()),
    ] {
        let target = resolve_target(path, "--out")?;
        crate::output::write_text_or_print(Some((path, &target)), &text)?;
    }
    let summary = Summary {
        files: vec![
            frf_path.display().to_string(),
            sway_path.display().to_string(),
        ],
        protocol: "Eurobench PRTS (COMTEST)",
        window: &report.window,
        sync: report.sync.as_ref(),
        cycles_used: report.cycles_used,
        indicators: &indicators,
    };
    print_stdout(&json_text(&summary, "the indicators")?)?;
    Ok(ExitCode::SUCCESS)
}

/// The recording with the protocol's ideal tilt in place of a tilt record: the sway file
/// is read with its sway column standing in for the tilt, which is then replaced by
/// [`PrtsProtocol::ideal_tilt`] at the rows' times.
fn ideal_tilt_recording(
    args: &PrtsArgs,
    recording_args: &RecordingArgs,
    sequence: dec_signal::prts::PrtsSequence,
    state_duration: f64,
) -> Result<dec_signal::recording::Recording, CliError> {
    let peak_to_peak = match &args.ideal_peak_to_peak {
        None => PrtsProtocol::default().ideal_peak_to_peak,
        Some(text) => match crate::stimulus::parse_angles(text, "--ideal-peak-to-peak")?.as_slice()
        {
            [one] if one.is_finite() && *one > 0.0 => *one,
            _ => {
                return Err(CliError::Input(format!(
                    "--ideal-peak-to-peak {text}: give one positive angle"
                )))
            }
        },
    };
    let peak_to_peak = match args.units {
        UnitsArg::Rad => peak_to_peak,
        // The recording is read in degrees and converted by the measured route.
        UnitsArg::Deg => peak_to_peak.to_degrees(),
    };
    if !args.tilt_phase.is_finite() {
        return Err(CliError::Input(format!(
            "--tilt-phase {}: must be finite",
            args.tilt_phase
        )));
    }
    let protocol = PrtsProtocol {
        sequence,
        state_duration,
        start: args.start,
        tilt_phase: args.tilt_phase,
        ..PrtsProtocol::default()
    };
    let file = args.sway.display().to_string();
    let text = crate::input::read_text(&args.sway, "recording")?;
    dec_signal::recording::Recording::read_with_computed_tilt(
        &text,
        &recording_args.column_names()?,
        &recording_args.read_options()?,
        GapPolicy::Refuse,
        |time| protocol.ideal_tilt(peak_to_peak, time),
    )
    .map_err(|e| CliError::Input(format!("{file}: {e}")))
}

/// The recording options of the protocol's trial, with `columns`.
fn recording_args_for(args: &PrtsArgs, columns: String) -> RecordingArgs {
    RecordingArgs {
        columns,
        delimiter: DelimiterArg::Auto,
        decimal: ".".to_string(),
        skip_lines: 0,
        time_unit: None,
        // A C3D trial's rate is the file's: --rate is passed on only when given (and then
        // refused as for `dec frf --measured`); a text trial's defaults to the protocol's.
        rate: if dec_signal::c3d::is_c3d_path(&args.sway) {
            args.rate
        } else {
            Some(args.rate.unwrap_or(PrtsProtocol::default().rate_hz))
        },
        tilt_file: args.tilt_file.clone(),
        tilt_columns: args.tilt_columns.clone(),
        start: Some(args.start),
        platform_lag: args.platform_lag,
        skip_cycles: Some(args.skip_cycles),
        skip: None,
        sway: None,
        sagittal_axes: "x,z".to_string(),
        com_height: None,
    }
}
