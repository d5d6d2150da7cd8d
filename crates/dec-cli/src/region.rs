//! `dec region`: the stability map over a K_p^a × K_d^a grid, as JSON or CSV,
//! optionally drawn as SVG.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use dec_stability::chain::{ChainRegionOptions, MAX_CHAIN_REGION_PIECES};
use dec_stability::{scan_region, GridAxis, RegionError, RegionScan};
use rayon::prelude::*;

use crate::error::CliError;
use crate::input::load_model;

/// Output formats of `dec region`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One JSON document: axes, boundary lines, band, summary, then per-point arrays.
    Json,
    /// One row per point: kp,kd,verdict,spectral_abscissa,lemma1_claims_stable.
    Csv,
}

/// Arguments of `dec region`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// K_p^a axis, N·m/rad: MIN:MAX:N (N evenly spaced values, both ends included).
    #[arg(
        long,
        value_name = "MIN:MAX:N",
        allow_hyphen_values = true,
        required_unless_present = "delay_range"
    )]
    kp: Option<String>,
    /// K_d^a axis, N·m·s/rad: MIN:MAX:N.
    #[arg(long, value_name = "MIN:MAX:N", allow_hyphen_values = true)]
    kd: String,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value = "json")]
    format: Format,
    /// Feedback delay τ in s, overriding the file's `controller.delay`; with τ > 0 the chart
    /// of the delayed model (`docs/delay.md`).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// A τ × K_d^a chart at the file's K_p^a instead: delay axis MIN:MAX:N in s.
    #[arg(
        long,
        value_name = "MIN:MAX:N",
        allow_hyphen_values = true,
        conflicts_with_all = ["kp", "delay"]
    )]
    delay_range: Option<String>,
    /// Also draw the map into this file: .svg, .png or .pdf (docs/figures.md).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// With a chain file (`segments`, docs/multilink.md): the joint whose K_p, K_d the axes
    /// vary (the other modules at the file's gains).
    #[arg(long, value_name = "NAME")]
    joint: Option<String>,
    /// With a chain file: stop each cell's count once it proves a root in the right
    /// half-plane (the verdict `unstable` needs no more); such a count is a lower bound,
    /// marked in `*_count_is_lower_bound` (docs/multilink.md §6).
    #[arg(long)]
    verdict_only: bool,
    /// With a chain file: the most certified pieces the chart's counts may take in all
    /// (default and largest 100000000); a count past its even share leaves its cells
    /// `undecided`, the reason naming the cap.
    #[arg(long, value_name = "N")]
    max_pieces: Option<u64>,
}

/// Parses `MIN:MAX:N` for the axis named `axis` (`kp` or `kd`).
pub fn parse_axis(axis: &'static str, text: &str) -> Result<GridAxis, CliError> {
    let flag = format!("--{axis}");
    let parts: Vec<&str> = text.split(':').collect();
    let [min, max, count] = parts[..] else {
        return Err(CliError::Input(format!(
            "{flag}: expected MIN:MAX:N, got `{text}`"
        )));
    };
    let number = |s: &str, what: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| CliError::Input(format!("{flag}: {what} `{s}` is not a number")))
    };
    let (min, max) = (number(min, "MIN")?, number(max, "MAX")?);
    let count: usize = count.trim().parse().map_err(|_| {
        CliError::Input(format!(
            "{flag}: N `{count}` is not a whole number of points"
        ))
    })?;
    GridAxis::new(axis, min, max, count).map_err(|e| region_error(&e))
}

fn region_error(e: &RegionError) -> CliError {
    match e {
        RegionError::NonFinite { axis, .. } | RegionError::BadRange { axis, .. } => {
            let text = e.to_string();
            let rest = text
                .strip_prefix(&format!("{axis}: "))
                .unwrap_or(&text)
                .to_string();
            CliError::Input(format!("--{axis}: {rest}"))
        }
        RegionError::TooLarge { .. } | RegionError::Overflow { .. } => {
            CliError::Input(format!("--kp, --kd: {e}"))
        }
    }
}

/// Points per streamed CSV block: about 2 MB of points and 4 MB of text in flight,
/// whatever the grid's shape.
const CSV_BLOCK_POINTS: usize = 1 << 16;

/// Streams the CSV from a [`RegionScan`] in blocks of [`CSV_BLOCK_POINTS`] points, each
/// evaluated and formatted in parallel: memory does not grow with the grid or depend on
/// which axis is long.
fn write_csv<W: Write>(scan: &RegionScan, out: &mut W) -> std::io::Result<()> {
    out.write_all(b"kp,kd,verdict,spectral_abscissa,lemma1_claims_stable\n")?;
    let total = scan.len();
    let mut points = Vec::with_capacity(CSV_BLOCK_POINTS.min(total));
    let mut start = 0;
    while start < total {
        let len = CSV_BLOCK_POINTS.min(total - start);
        points.resize(len, scan.point(start));
        scan.fill(start, &mut points);
        let text: Vec<String> = points
            .par_chunks(4096)
            .map(|chunk| {
                // ryu: shortest round-trip digits, several times faster than `{}` on f64.
                let mut buffer = ryu::Buffer::new();
                let mut line = String::with_capacity(chunk.len() * 64);
                for p in chunk {
                    line.push_str(buffer.format(p.kp + 0.0));
                    line.push(',');
                    line.push_str(buffer.format(p.kd + 0.0));
                    line.push(',');
                    line.push_str(p.verdict.as_str());
                    line.push(',');
                    line.push_str(buffer.format(p.spectral_abscissa + 0.0));
                    line.push_str(if p.lemma1_claims_stable {
                        ",true\n"
                    } else {
                        ",false\n"
                    });
                }
                line
            })
            .collect();
        for chunk in text {
            out.write_all(chunk.as_bytes())?;
        }
        start += len;
    }
    Ok(())
}

/// The chain's chart: `--joint` required, `--delay-range` refused.
fn run_chain(
    args: &Args,
    path: &std::path::Path,
    text: &str,
    kd: GridAxis,
) -> Result<ExitCode, CliError> {
    if args.delay_range.is_some() {
        return Err(CliError::Input(
            "--delay-range: not available for a chain file; chart one module's gains with \
             --joint NAME --kp MIN:MAX:N --kd MIN:MAX:N"
                .to_string(),
        ));
    }
    let chain = crate::chain_input::chain_from_text(path, text, args.delay)?;
    let Some(joint) = &args.joint else {
        let names: Vec<&str> = chain
            .params()
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        return Err(CliError::Input(format!(
            "--joint: a chain file needs the joint whose gains to chart; the joints are {}",
            names.join(", ")
        )));
    };
    let kp = parse_axis("kp", args.kp.as_deref().unwrap_or_default())?;
    let max_pieces = match args.max_pieces {
        None => MAX_CHAIN_REGION_PIECES,
        Some(n) if (1..=MAX_CHAIN_REGION_PIECES).contains(&n) => n,
        Some(n) => {
            return Err(CliError::Input(format!(
                "--max-pieces: {n} is outside 1..={MAX_CHAIN_REGION_PIECES}"
            )))
        }
    };
    let options = ChainRegionOptions {
        verdict_only: args.verdict_only,
        max_pieces: Some(max_pieces),
        ..ChainRegionOptions::default()
    };
    crate::region_chain::run(
        &chain,
        path,
        joint,
        (kp, kd),
        &options,
        args.format,
        args.plot.as_deref(),
    )
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    crate::output::refuse_overwriting_inputs(
        &args
            .params
            .iter()
            .map(|p| ("--params", p.as_path()))
            .collect::<Vec<_>>(),
        &args
            .plot
            .iter()
            .map(|p| ("--plot", p.as_path()))
            .collect::<Vec<_>>(),
    )?;
    if let Some(path) = &args.plot {
        crate::plot::check_plot_target(path)?;
    }
    let kd = parse_axis("kd", &args.kd)?;
    // The file is read once (a FIFO cannot be read twice), then taken as a chain or a
    // single link.
    let model = match &args.params {
        Some(path) => {
            let text = crate::input::read_text(path, "parameter")?;
            if dec_model::chain::is_chain_document(&text) {
                return run_chain(args, path, &text, kd);
            }
            crate::input::model_from_text(path, &text)?
        }
        None => load_model(None)?,
    };
    for (given, flag) in [
        (args.joint.is_some(), "--joint"),
        (args.verdict_only, "--verdict-only"),
        (args.max_pieces.is_some(), "--max-pieces"),
    ] {
        if given {
            return Err(CliError::Input(format!(
                "{flag}: applies to a chain file only (a parameter file with `segments`, \
                 docs/multilink.md)"
            )));
        }
    }
    if let Some(range) = &args.delay_range {
        let delay = parse_axis("delay-range", range)?;
        let plot = args.plot.as_deref();
        return crate::region_delay::run_delay_range(&model, delay, kd, args.format, plot);
    }
    let kp = parse_axis("kp", args.kp.as_deref().unwrap_or_default())?;
    let model = crate::delay_arg::apply(model, args.delay)?;
    if model.delay() > 0.0 {
        let plot = args.plot.as_deref();
        return crate::region_delay::run_gains(&model, kp, kd, args.format, plot);
    }
    // Every check (grid size, overflow at the corners) happens before any output.
    let scan = RegionScan::new(&model, kp, kd).map_err(|e| region_error(&e))?;
    // The JSON document and the plot need the whole map; the CSV streams from the scan.
    let map = if args.format == Format::Json || args.plot.is_some() {
        Some(scan_region(&model, kp, kd).map_err(|e| region_error(&e))?)
    } else {
        None
    };
    if let (Some(path), Some(map)) = (&args.plot, &map) {
        let marks = [dec_plot::region::Mark {
            label: "the file's gains".to_string(),
            kp: model.params().controller.kp,
            kd: model.params().controller.kd,
            kind: dec_plot::region::MarkKind::Design,
        }];
        crate::plot::write_svg(path, &dec_plot::region::render(map, &marks)?)?;
    }
    let mut out = std::io::BufWriter::with_capacity(1 << 20, crate::output::stdout()?);
    let written = match (args.format, &map) {
        (Format::Json, Some(map)) => map.write_json(&mut out).and_then(|()| out.write_all(b"\n")),
        _ => write_csv(&scan, &mut out),
    }
    .and_then(|()| out.flush());
    match written {
        Ok(()) => Ok(ExitCode::SUCCESS),
        // A closed pipe (`dec region ... | head`) is the reader's choice, not a failure.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(ExitCode::SUCCESS),
        Err(e) => Err(CliError::Failure(format!("cannot write output: {e}"))),
    }
}
