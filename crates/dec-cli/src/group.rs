//! `dec group`: subjects' FRFs pooled per bin and per condition (the PRTS amplitude),
//! with bootstrap intervals of the group's gain, phase and coherence
//! (`dec_signal::group_conditions`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;
use dec_signal::group::{GroupError, GroupOptions, DEFAULT_DRAWS};
use dec_signal::group_conditions::{
    frf_conditions_from_json, group_bins_table, group_long_table, pool_conditions,
    ConditionOptions, GroupConditions, SubjectFrf, DEFAULT_CONDITION_TOLERANCE,
};
use serde::Serialize;

use crate::error::CliError;
use crate::output::{json_text, refuse_overwriting_inputs, resolve_target, write_text_or_print};
use crate::stimulus::parse_angles;

/// Largest number of FRF files pooled.
const MAX_FILES: usize = 10_000;

/// Arguments of `dec group`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The subjects' FRF files (`dec frf --measured`, or `dec frf` with --peak-to-peak).
    #[arg(long, value_name = "FRF.json", num_args = 1.., required = true)]
    frf: Vec<PathBuf>,
    /// Pool only the condition of this amplitude (`1deg`, or rad); without it every
    /// condition (amplitude) the files carry is pooled, each on its own.
    #[arg(long, value_name = "ANGLE")]
    peak_to_peak: Option<String>,
    /// Amplitudes within this relative distance of a condition's smallest are that
    /// condition (estimated amplitudes scatter around the commanded one).
    #[arg(long, value_name = "T", default_value_t = DEFAULT_CONDITION_TOLERANCE)]
    condition_tolerance: f64,
    /// Bootstrap draws (subjects resampled with replacement).
    #[arg(long, value_name = "B", default_value_t = DEFAULT_DRAWS)]
    draws: usize,
    /// The resampling seed.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// The intervals' confidence, in (0, 1).
    #[arg(
        long,
        value_name = "C",
        default_value_t = 0.95,
        allow_hyphen_values = true
    )]
    confidence: f64,
    /// json: the group report, one block per condition; csv: one row per condition and
    /// bin; long: one row per subject (and the group) × condition × bin × quantity,
    /// `subject,peak_to_peak_deg,frequency_hz,quantity,value`, for pandas.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    format: Format,
    /// Write to FILE (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the group's figure into FILE (.svg, .png or .pdf): one column per
    /// condition, the subjects as faint lines, the group mean with its bootstrap band, gain
    /// and phase on one branch, and the coherence when the files carry it.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    Json,
    Csv,
    Long,
}

/// The JSON report: the group and the files it pooled.
#[derive(Debug, Serialize)]
struct Report<'a> {
    files: Vec<String>,
    #[serde(flatten)]
    group: &'a GroupConditions,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    if args.frf.len() > MAX_FILES {
        return Err(CliError::Input(format!(
            "--frf: {} files, more than the {MAX_FILES} a group pools",
            args.frf.len()
        )));
    }
    let inputs: Vec<(&str, &Path)> = args.frf.iter().map(|p| ("--frf", p.as_path())).collect();
    let outputs: Vec<(&str, &Path)> = args
        .out
        .iter()
        .map(|p| ("--out", p.as_path()))
        .chain(args.plot.iter().map(|p| ("--plot", p.as_path())))
        .collect();
    refuse_overwriting_inputs(&inputs, &outputs)?;
    let target = args
        .out
        .as_deref()
        .map(|p| resolve_target(p, "--out"))
        .transpose()?;
    if let Some(plot) = &args.plot {
        crate::plot::check_plot_target(plot)?;
    }
    let peak_to_peak = match args.peak_to_peak.as_deref() {
        None => None,
        Some(text) => match parse_angles(text, "--peak-to-peak")?.as_slice() {
            [one] => Some(*one),
            _ => {
                return Err(CliError::Input(format!(
                    "--peak-to-peak '{text}': give one amplitude"
                )))
            }
        },
    };
    let names: Vec<String> = args.frf.iter().map(|p| p.display().to_string()).collect();
    let subjects = args
        .frf
        .iter()
        .zip(&names)
        .map(|(path, name)| {
            let text = crate::input::read_text(path, "FRF")?;
            let conditions = frf_conditions_from_json(&text)
                .map_err(|e| CliError::Input(format!("{name}: {e}")))?;
            Ok(SubjectFrf {
                name: name.clone(),
                conditions,
            })
        })
        .collect::<Result<Vec<_>, CliError>>()?;
    let options = GroupOptions {
        draws: args.draws,
        seed: args.seed,
        confidence: args.confidence,
    };
    let conditions = ConditionOptions {
        tolerance: args.condition_tolerance,
        only: peak_to_peak,
    };
    let pooled = pool_conditions(&subjects, &options, &conditions).map_err(|e| match &e {
        GroupError::Invalid { field, message } => match *field {
            "draws" | "confidence" => CliError::Input(format!("--{field}: {message}")),
            "condition_tolerance" => CliError::Input(format!("--condition-tolerance: {message}")),
            _ => CliError::Input(format!("--frf: {message}")),
        },
        GroupError::NoSuchCondition { .. } => CliError::Input(format!("--peak-to-peak: {e}")),
        GroupError::Subject { .. } | GroupError::BinsDiffer { .. } => {
            CliError::Input(e.to_string())
        }
    })?;
    let text = match args.format {
        Format::Json => json_text(
            &Report {
                files: names,
                group: &pooled,
            },
            "the group",
        )?,
        Format::Csv => group_bins_table(&pooled).to_csv(),
        Format::Long => group_long_table(&pooled).to_csv(),
    };
    // The figure is staged before the text is written and renamed into place after it.
    let staged = match &args.plot {
        Some(path) => Some((path, crate::plot::stage_svg(path, &plot(&pooled)?)?)),
        None => None,
    };
    write_text_or_print(args.out.as_deref().zip(target.as_deref()), &text)?;
    if let Some((path, staged)) = staged {
        staged.commit(|e| crate::plot::plot_write_error(path, e))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// One subject's values over the condition's bin frequencies, as a figure's curve.
fn curve<T: Copy>(frequencies: &[f64], values: &[T]) -> Vec<(f64, T)> {
    frequencies
        .iter()
        .copied()
        .zip(values.iter().copied())
        .collect()
}

/// The group's figure (`dec_plot::frf_figure`): one column per condition, each subject
/// faint, the complex mean with its percentile-bootstrap band, on one phase branch; the
/// mean coherence with its band over the subjects' when they carry coherence.
fn plot(group: &GroupConditions) -> Result<String, CliError> {
    use dec_plot::frf_figure::{frf_figure_svg, sig3, FrfColumn, FrfFigure, MeasuredPoint};
    let several = group.conditions.len() > 1;
    let columns = group
        .conditions
        .iter()
        .map(|c| FrfColumn {
            heading: match c.peak_to_peak_deg {
                Some(a) => Some(format!("{}° peak to peak (n = {})", sig3(a), c.n)),
                None => several.then(|| format!("no amplitude (n = {})", c.n)),
            },
            measured_label: "group mean".into(),
            measured: c
                .bins
                .iter()
                .map(|b| MeasuredPoint {
                    frequency_hz: b.frequency_hz,
                    gain: b.gain,
                    phase_deg: b.phase_deg,
                    gain_ci95: None,
                    phase_ci95_deg: None,
                    coherence: b.coherence,
                })
                .collect(),
            join_measured: true,
            band: c
                .bins
                .iter()
                .map(|b| (b.frequency_hz, b.gain_interval, b.phase_interval_deg))
                .collect(),
            band_label: format!(
                "{}% bootstrap interval of the mean",
                dec_plot::reproduce::sig(100.0 * group.options.confidence)
            ),
            subjects: c
                .values
                .iter()
                .map(|s| curve(&c.frequencies_hz, s))
                .collect(),
            coherence_band: c
                .bins
                .iter()
                .filter_map(|b| Some((b.frequency_hz, b.coherence_interval?)))
                .collect(),
            subject_coherence: c
                .coherence
                .iter()
                .flatten()
                .map(|s| curve(&c.frequencies_hz, s))
                .collect(),
            ..Default::default()
        })
        .collect();
    let n = group.conditions.iter().map(|c| c.n).max().unwrap_or(0);
    let up_to = if group.conditions.iter().all(|c| c.n == n) {
        ""
    } else {
        "up to "
    };
    let title = if several {
        format!(
            "Group FRF from support tilt to body sway: the mean of {up_to}{n} subjects at {} amplitudes",
            group.conditions.len()
        )
    } else {
        format!("Group FRF from support tilt to body sway: the mean of {n} subjects")
    };
    let figure = FrfFigure {
        title,
        caption: Some(format!(
            "the complex mean per bin; band: its percentile bootstrap interval, {} resamples of the subjects (seed {})",
            group.options.draws, group.options.seed
        )),
        columns,
        gain_label: None,
    };
    Ok(frf_figure_svg(&figure)?)
}
