//! `dec region --delay T` and `dec region --delay-range`: stability charts of the delayed
//! model, as JSON or CSV, and their figures (`--plot`, `dec_plot::delay_chart`).

use std::io::Write;
use std::process::ExitCode;

use dec_model::Model;
use dec_stability::delay::{delay_range_chart, scan_delay_region, ChartPoints, DelayError};
use dec_stability::GridAxis;
use serde::Serialize;

use crate::error::CliError;
use crate::region::Format;

fn error(e: DelayError) -> CliError {
    if e.is_input_error() {
        CliError::Input(e.to_string())
    } else {
        CliError::Failure(format!("stability chart: {e}"))
    }
}

fn write_out(
    text: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<ExitCode, CliError> {
    let mut out = std::io::BufWriter::with_capacity(1 << 20, crate::output::stdout()?);
    crate::output::stdout_result(text(&mut out).and_then(|()| out.flush()))?;
    Ok(ExitCode::SUCCESS)
}

fn json<T: Serialize>(value: &T, out: &mut dyn Write) -> std::io::Result<()> {
    serde_json::to_writer(&mut *out, value).map_err(std::io::Error::other)?;
    out.write_all(b"\n")
}

/// The delay-free CSV's columns (`verdict` with the same names), then the delayed count:
/// `…,verdict,spectral_abscissa,lemma1_claims_stable,unstable_root_count`; a missing
/// abscissa or count (JSON `null`) is an empty field.
fn csv(
    header: &str,
    columns: &GridAxis,
    rows: &GridAxis,
    points: &ChartPoints,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{header},verdict,spectral_abscissa,lemma1_claims_stable,unstable_root_count"
    )?;
    let mut buffer = ryu::Buffer::new();
    let mut line = String::new();
    for r in 0..rows.count {
        let row_value = buffer.format(rows.value(r)).to_string();
        line.clear();
        for c in 0..columns.count {
            let i = r * columns.count + c;
            line.push_str(buffer.format(columns.value(c)));
            line.push(',');
            line.push_str(&row_value);
            line.push(',');
            line.push_str(points.verdict[i].as_str());
            line.push(',');
            let abscissa = points.spectral_abscissa[i];
            if abscissa.is_finite() {
                line.push_str(buffer.format(abscissa + 0.0));
            }
            line.push_str(if points.lemma1_claims_stable[i] {
                ",true,"
            } else {
                ",false,"
            });
            if let Some(n) = &points.unstable_root_count[i] {
                line.push_str(&n.to_string());
            }
            line.push('\n');
        }
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// The K_p^a × K_d^a chart at the model's delay.
pub fn run_gains(
    model: &Model,
    kp: GridAxis,
    kd: GridAxis,
    format: Format,
    plot: Option<&std::path::Path>,
) -> Result<ExitCode, CliError> {
    let chart = scan_delay_region(model, kp, kd).map_err(error)?;
    if let Some(path) = plot {
        let marks = dec_plot::delay_chart::ChartMarks {
            file_gains: (model.params().controller.kp, model.params().controller.kd),
            gains_label: "the file's gains",
            fastest: dec_stability::delay::fastest_design(model, chart.delay)
                .ok()
                .map(|fast| ((fast.gains.kp, fast.gains.kd), fast.decay_rate)),
        };
        crate::plot::write_svg(path, &dec_plot::delay_chart::render(&chart, &marks)?)?;
    }
    write_out(|out| match format {
        Format::Json => json(&chart, out),
        Format::Csv => csv("kp,kd", &chart.kp, &chart.kd, &chart.points, out),
    })
}

/// The τ × K_d^a chart at the model's K_p^a, and its figure when `plot` names a file
/// (the file's τ and K_d^a marked).
pub fn run_delay_range(
    model: &Model,
    delay: GridAxis,
    kd: GridAxis,
    format: Format,
    plot: Option<&std::path::Path>,
) -> Result<ExitCode, CliError> {
    let chart = delay_range_chart(model, delay, kd).map_err(error)?;
    if let Some(path) = plot {
        let file_point = (model.delay(), model.params().controller.kd);
        let svg = dec_plot::delay_chart::render_delay_range(&chart, Some(file_point))?;
        crate::plot::write_svg(path, &svg)?;
    }
    write_out(|out| match format {
        Format::Json => json(&chart, out),
        Format::Csv => csv("delay,kd", &chart.delay, &chart.kd, &chart.points, out),
    })
}
