//! `dec plot-nonlinearity`: the paper's figure of f(u) and g(u), as SVG.

use std::path::PathBuf;
use std::process::ExitCode;

use dec_model::Model;

use crate::error::CliError;
use crate::input::load_model;
use crate::plot::{nonlinearity_svg, write_svg};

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
    #[arg(long, value_name = "U", allow_negative_numbers = true)]
    max_speed: Option<f64>,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let model = load_model(args.params.as_deref())?;
    let theta = model.params().sensory.dead_band;
    let max_speed = match args.max_speed {
        Some(u) if u.is_finite() && u > 0.0 => u,
        Some(u) => {
            return Err(CliError::Input(format!(
                "--max-speed {u}: must be a positive finite speed in rad/s"
            )))
        }
        None if theta > 0.0 => 5.0 * theta,
        None => 0.01,
    };
    let svg = nonlinearity_svg(&samples(&model, max_speed), theta)?;
    write_svg(&args.plot, &svg)?;
    Ok(ExitCode::SUCCESS)
}

/// (u, f(u), g(u)) at the ends of [-max_speed, max_speed] and at the kinks u = ±θ. f and g
/// are linear between these points (paper eqs. (deadband), (g)), so straight segments
/// through them draw the curves exactly, with sharp corners and no sampling staircase.
pub fn samples(model: &Model, max_speed: f64) -> Vec<(f64, f64, f64)> {
    let theta = model.params().sensory.dead_band;
    let mut speeds = vec![-max_speed, 0.0, max_speed];
    if theta > 0.0 && theta < max_speed {
        speeds.extend([-theta, theta]);
    }
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    speeds
        .into_iter()
        .map(|u| (u, model.f(u), model.g(u)))
        .collect()
}
