//! `dec stimulus`: support-tilt stimuli for posturography (PRTS, sine, sum of sines) as CSV
//! `t,tilt,tilt_speed` (rad, rad/s) or JSON, optionally plotted. The signals come from
//! `dec_signal::stimulus::generate`; this module parses arguments and writes files.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Subcommand, ValueEnum};
use dec_signal::prts::PrtsSequence;
use dec_signal::stimulus::{
    generate, Stimulus, StimulusRequest, StimulusRequestError, StimulusSignal,
};

use crate::error::CliError;

use crate::plot;

/// Arguments of `dec stimulus`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    kind: Kind,
}

/// Options every stimulus kind shares.
#[derive(Debug, clap::Args)]
struct Common {
    /// Sampling rate, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 100.0,
        allow_hyphen_values = true
    )]
    rate: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Write to FILE (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the tilt against time into FILE.svg.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum Kind {
    /// A pseudorandom ternary sequence in the tilt speed (Peterka 2002).
    Prts {
        /// The sequence: peterka242 (242 states) or prts80 (80 states).
        #[arg(long, value_name = "NAME", default_value = "peterka242")]
        sequence: String,
        /// Duration of one state Δ, s.
        #[arg(
            long,
            value_name = "S",
            default_value_t = 0.25,
            allow_hyphen_values = true
        )]
        state_duration: f64,
        /// Tilt peak-to-peak, with `deg` or `rad` suffix (rad without one).
        #[arg(long, value_name = "ANGLE", allow_hyphen_values = true)]
        peak_to_peak: String,
        /// Number of whole cycles.
        #[arg(long, value_name = "N", default_value_t = 6)]
        cycles: u32,
        #[command(flatten)]
        common: Common,
    },
    /// One sine in the tilt, α = (A/2) sin(2π f t).
    Sine {
        /// Frequency f, Hz.
        #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
        frequency: f64,
        /// Tilt peak-to-peak A (`deg` or `rad` suffix; rad without one).
        #[arg(long, value_name = "ANGLE", allow_hyphen_values = true)]
        peak_to_peak: String,
        /// Number of whole periods.
        #[arg(long, value_name = "N", default_value_t = 6)]
        cycles: u32,
        #[command(flatten)]
        common: Common,
    },
    /// A sum of sines in the tilt, α = Σ a_j sin(2π f_j t + φ_j).
    SumOfSines {
        /// Frequencies f_j, Hz, comma-separated.
        #[arg(long, value_name = "LIST")]
        frequencies: String,
        /// Tilt amplitudes a_j, comma-separated angles (`deg` or `rad` suffix).
        #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
        amplitudes: String,
        /// Phases φ_j, rad, comma-separated (default: all 0, or random with --seed).
        #[arg(
            long,
            value_name = "LIST",
            allow_hyphen_values = true,
            conflicts_with = "seed"
        )]
        phases: Option<String>,
        /// Draw the phases uniformly from [0, 2π) with this seed (ChaCha8).
        #[arg(long, value_name = "N")]
        seed: Option<u64>,
        /// Duration, s.
        #[arg(long, value_name = "S", allow_hyphen_values = true)]
        duration: f64,
        #[command(flatten)]
        common: Common,
    },
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// `t,tilt,tilt_speed` with a header.
    Csv,
    /// `{"stimulus": {...}, "t": [...], "tilt": [...], "tilt_speed": [...]}`.
    Json,
}

/// Parses an angle with an optional `deg` or `rad` suffix into radians.
pub fn parse_angle(text: &str, flag: &str) -> Result<f64, CliError> {
    let t = text.trim();
    let (number, scale) = if let Some(n) = t.strip_suffix("deg") {
        (n, std::f64::consts::PI / 180.0)
    } else if let Some(n) = t.strip_suffix("rad") {
        (n, 1.0)
    } else {
        (t, 1.0)
    };
    let value: f64 = number.trim().parse().map_err(|_| {
        CliError::Input(format!(
            "{flag} '{t}': not an angle (a number with optional deg or rad suffix)"
        ))
    })?;
    if !value.is_finite() {
        return Err(CliError::Input(format!("{flag} '{t}': must be finite")));
    }
    Ok(value * scale)
}

/// A comma-separated list of angles.
pub fn parse_angles(text: &str, flag: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|item| parse_angle(item, flag))
        .collect()
}

/// A comma-separated list of numbers.
fn parse_numbers(text: &str, flag: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|item| {
            item.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CliError::Input(format!("{flag} '{}': not a finite number", item.trim()))
                })
        })
        .collect()
}

/// The sequence named on the command line.
pub fn parse_sequence(name: &str, flag: &str) -> Result<PrtsSequence, CliError> {
    PrtsSequence::from_name(name).ok_or_else(|| {
        CliError::Input(format!(
            "{flag} '{name}': unknown sequence (peterka242 or prts80)"
        ))
    })
}

/// The CLI's message for a refused request: the flags keep their `--`.
fn request_error(e: StimulusRequestError) -> CliError {
    CliError::Input(match e {
        StimulusRequestError::Rate(_) | StimulusRequestError::TooManySamples { .. } => {
            format!("--{e}")
        }
        StimulusRequestError::Duration(duration) => format!(
            "the stimulus duration {duration} s must be positive and finite (--cycles or --duration)"
        ),
        _ => format!("dec stimulus {e}"),
    })
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let (request, common) = match &args.kind {
        Kind::Prts {
            sequence,
            state_duration,
            peak_to_peak,
            cycles,
            common,
        } => (
            StimulusRequest::Prts {
                sequence: parse_sequence(sequence, "--sequence")?,
                state_duration: *state_duration,
                peak_to_peak: parse_angle(peak_to_peak, "--peak-to-peak")?,
                cycles: *cycles,
            },
            common,
        ),
        Kind::Sine {
            frequency,
            peak_to_peak,
            cycles,
            common,
        } => (
            StimulusRequest::Sine {
                frequency_hz: *frequency,
                peak_to_peak: parse_angle(peak_to_peak, "--peak-to-peak")?,
                cycles: *cycles,
            },
            common,
        ),
        Kind::SumOfSines {
            frequencies,
            amplitudes,
            phases,
            seed,
            duration,
            common,
        } => (
            StimulusRequest::SumOfSines {
                frequencies_hz: parse_numbers(frequencies, "--frequencies")?,
                amplitudes: parse_angles(amplitudes, "--amplitudes")?,
                phases: phases
                    .as_deref()
                    .map(|p| parse_numbers(p, "--phases"))
                    .transpose()?,
                seed: *seed,
                duration: *duration,
            },
            common,
        ),
    };
    // The request is checked before any output path is looked at.
    request.stimulus().map_err(request_error)?;
    let plot_target = match &common.plot {
        Some(path) => Some(plot::check_plot_target(path)?),
        None => None,
    };
    let out_target = match &common.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => None,
    };
    let signal = generate(&request, common.rate).map_err(request_error)?;
    let text = match common.format {
        Format::Csv => csv(&signal),
        Format::Json => {
            let mut text = serde_json::to_string(&signal)
                .map_err(|e| CliError::Failure(format!("cannot serialise the stimulus: {e}")))?;
            text.push('\n');
            text
        }
    };
    if let (Some(path), Some(_)) = (&common.plot, &plot_target) {
        let title = match &signal.stimulus {
            Stimulus::Prts(p) => format!(
                "Support tilt of a PRTS {}, Δ = {} s, {}° peak-to-peak",
                p.sequence.name(),
                dec_plot::reproduce::sig(p.state_duration),
                dec_plot::reproduce::sig(p.peak_to_peak.to_degrees())
            ),
            Stimulus::SumOfSines(s) => match s.frequencies_hz.as_slice() {
                [f] => format!(
                    "Support tilt of a sine at {} Hz",
                    dec_plot::reproduce::sig(*f)
                ),
                all => format!("Support tilt of a sum of {} sines", all.len()),
            },
        };
        let svg = dec_plot::bode::stimulus_svg(&title, &signal.t, &signal.tilt)?;
        plot::write_svg(path, &svg)?;
    }
    let out = common.out.as_deref().zip(out_target.as_deref());
    crate::output::write_text_or_print(out, &text)?;
    Ok(ExitCode::SUCCESS)
}

fn csv(samples: &StimulusSignal) -> String {
    let mut out = String::with_capacity(samples.t.len() * 48 + 20);
    out.push_str("t,tilt,tilt_speed\n");
    let mut buffer = ryu::Buffer::new();
    for ((t, a), u) in samples.t.iter().zip(&samples.tilt).zip(&samples.tilt_speed) {
        out.push_str(buffer.format(*t));
        out.push(',');
        out.push_str(buffer.format(*a));
        out.push(',');
        out.push_str(buffer.format(*u));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_parse_with_units() {
        assert_eq!(parse_angle("2rad", "--x").expect("rad"), 2.0);
        assert_eq!(parse_angle("0.5", "--x").expect("bare"), 0.5);
        assert!((parse_angle("180deg", "--x").expect("deg") - std::f64::consts::PI).abs() < 1e-15);
        for bad in ["", "deg", "1 furlong", "NaNdeg", "inf"] {
            assert!(parse_angle(bad, "--x").is_err(), "{bad}");
        }
    }
}
