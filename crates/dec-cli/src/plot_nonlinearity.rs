//! `dec plot-nonlinearity`: the paper's figure of f(u) and g(u), as SVG.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::CliError;
use crate::input::load_model;
use crate::plot::{check_plot_target, write_svg};
use dec_plot::nonlinearity_svg;

/// Smallest `--max-speed`, rad/s: below it the axis span 2U is subnormal.
const MIN_SPEED: f64 = 1e-150;
/// Largest `--max-speed`, rad/s: the plot's axis arithmetic (spans, 5 % padding, f(u)
/// with gains of order 1e3) stays far from f64::MAX, where it overflowed before and the
/// axis tick search never ended.
const MAX_SPEED: f64 = 1e150;

/// Arguments of `dec plot-nonlinearity`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Where to write the SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: PathBuf,
    /// Largest tilt speed |u| shown, in rad/s; default 5 θ (0.01 rad/s when θ = 0).
    #[arg(long, value_name = "U", allow_hyphen_values = true)]
    max_speed: Option<f64>,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let inputs: Vec<(&str, &std::path::Path)> = args
        .params
        .iter()
        .map(|p| ("--params", p.as_path()))
        .collect();
    crate::output::refuse_overwriting_inputs(&inputs, &[("--plot", &args.plot)])?;
    check_plot_target(&args.plot)?;
    let model = load_model(args.params.as_deref())?;
    let theta = model.params().sensory.dead_band;
    let max_speed = match args.max_speed {
        Some(u) if (MIN_SPEED..=MAX_SPEED).contains(&u) => u,
        Some(u) => {
            return Err(CliError::Input(format!(
                "--max-speed {u:e}: must be a speed from {MIN_SPEED:e} to {MAX_SPEED:e} rad/s"
            )))
        }
        None if theta > 0.0 => 5.0 * theta,
        None => 0.01,
    };
    let points = dec_reproduce::figure_data::nonlinearity_samples(&model, max_speed);
    // f(u) = (K_d^a g(u) - K_d^p u)/J_B may still overflow for a parameter file with huge
    // gains; a plot of infinities is refused rather than drawn on a meaningless axis.
    if points.iter().any(|p| !(p.1.is_finite() && p.2.is_finite())) {
        let source = args
            .params
            .as_ref()
            .map_or("the human preset".to_string(), |p| p.display().to_string());
        let (field, value) = model.most_extreme_parameter();
        return Err(CliError::Input(match args.max_speed {
            Some(_) => format!(
                "--max-speed {max_speed:e}: f(u) = (K_d^a g(u) - K_d^p u) / J_B is not finite at \
                 this speed for {source} (its most extreme parameter: {field} = {value:e})"
            ),
            None => format!(
                "{source}: f(u) = (K_d^a g(u) - K_d^p u) / J_B is not finite at the default \
                 |u| = {max_speed:e} rad/s; check the magnitude of {field} = {value:e}"
            ),
        }));
    }
    let svg = nonlinearity_svg(&points, theta)?;
    write_svg(&args.plot, &svg)?;
    Ok(ExitCode::SUCCESS)
}
