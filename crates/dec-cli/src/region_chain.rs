//! `dec region --params chain.json --joint NAME --kp A:B:N --kd A:B:N`: a chain's stability
//! chart over one module's gains (`dec_stability::chain::scan_chain_region`), as JSON or
//! CSV, and its figure (`--plot`, `dec_plot::chain_chart`).

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use dec_model::cancel::Cancel;
use dec_model::chain::Chain;
use dec_stability::chain::{
    scan_chain_region_with, ChainRegion, ChainRegionError, ChainRegionOptions,
};
use dec_stability::GridAxis;

use crate::error::CliError;
use crate::region::Format;

fn error(e: ChainRegionError, source: &str) -> CliError {
    match &e {
        ChainRegionError::UnknownJoint { .. } => CliError::Input(format!("--joint: {e}")),
        ChainRegionError::TooLarge { .. } => CliError::Input(format!("--kp, --kd: {e}")),
        ChainRegionError::Corner { .. } => CliError::Input(format!("--kp, --kd: {e}")),
        _ if e.is_input_error() => CliError::Input(format!("{source}: {e}")),
        _ => CliError::Failure(format!("stability chart of {source}: {e}")),
    }
}

/// The CSV: one row per cell, `kp,kd,verdict,inside_verdict,outside_verdict,
/// inside_unstable_root_count,outside_unstable_root_count` (a count that is not certified
/// is an empty field; a lower bound of `--verdict-only` is written `>=N`), rows of K_d
/// outer, K_p inner as in the JSON.
fn csv(chart: &ChainRegion, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(
        out,
        "kp,kd,verdict,inside_verdict,outside_verdict,inside_unstable_root_count,\
         outside_unstable_root_count"
    )?;
    let mut buffer = ryu::Buffer::new();
    let width = chart.kp.count;
    let count = |c: Option<u64>, lower: bool| {
        c.map_or(String::new(), |n| {
            if lower {
                format!(">={n}")
            } else {
                n.to_string()
            }
        })
    };
    for (i, verdict) in chart.verdict.iter().enumerate() {
        let kp = buffer.format(chart.kp.value(i % width) + 0.0).to_string();
        let kd = buffer.format(chart.kd.value(i / width) + 0.0).to_string();
        writeln!(
            out,
            "{kp},{kd},{},{},{},{},{}",
            verdict.as_str(),
            chart.inside_verdict[i].as_str(),
            chart.outside_verdict[i].as_str(),
            count(
                chart.inside_unstable_root_count[i],
                chart.inside_count_is_lower_bound[i]
            ),
            count(
                chart.outside_unstable_root_count[i],
                chart.outside_count_is_lower_bound[i]
            ),
        )?;
    }
    Ok(())
}

/// The chart of `chain` over `joint`'s gains.
pub fn run(
    chain: &Chain,
    source: &Path,
    joint: &str,
    (kp, kd): (GridAxis, GridAxis),
    options: &ChainRegionOptions,
    format: Format,
    plot: Option<&Path>,
) -> Result<ExitCode, CliError> {
    let source = source.display().to_string();
    let chart = scan_chain_region_with(chain, joint, kp, kd, options, &Cancel::never())
        .map_err(|e| error(e, &source))?;
    if let Some(path) = plot {
        crate::plot::write_svg(path, &dec_plot::chain_chart::render(&chart)?)?;
    }
    let mut out = std::io::BufWriter::with_capacity(1 << 20, crate::output::stdout()?);
    let written = match format {
        Format::Json => serde_json::to_writer(&mut out, &chart)
            .map_err(std::io::Error::other)
            .and_then(|()| out.write_all(b"\n")),
        Format::Csv => csv(&chart, &mut out),
    }
    .and_then(|()| out.flush());
    crate::output::stdout_result(written)?;
    Ok(ExitCode::SUCCESS)
}
