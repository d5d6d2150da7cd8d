//! `dec simulate`: a scenario file or one of the paper's Conditions 1–3, run by
//! the Lemma 2 propagator (`dec-sim`) and streamed out as CSV or JSON.
//!
//! Rows are at t = k·dt, k = 0..=round(t_end/dt). Every number is printed by
//! `ryu` (shortest form that parses back to the same f64). The run is checked
//! for non-finite values in a first pass and then formatted in a second (for
//! JSON, one pass per column, so memory stays flat): a run that overflows writes
//! nothing. `--out` writes to a temporary file in the target's directory and
//! renames it into place only when complete.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{ArgGroup, ValueEnum};
use dec_model::components::{signals, PhysicalState};
use dec_model::Model;
use dec_sim::{Propagator, Row, Scenario, SimError, Simulation};

use crate::error::CliError;
use crate::input::{load_model, read_text};

/// Default `--max-steps`: 2 million steps (33 min of simulated time at 1 ms,
/// about 350 MB of CSV), so that a mistyped t_end or dt cannot fill the disk.
pub const DEFAULT_MAX_STEPS: u64 = 2_000_000;

/// Output columns, in order: the paper's x1..x4 after t and u, then derived signals.
const COLUMNS: [&str; 9] = [
    "t",
    "u",
    "alpha_bs",
    "alpha_bs_dot",
    "alpha_bs_hat",
    "alpha_fs",
    "alpha_bf",
    "alpha_fs_hat",
    "ankle_torque",
];

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A header line and one comma-separated row per time step.
    Csv,
    /// One object holding an array per column.
    Json,
}

/// Arguments of `dec simulate`.
#[derive(Debug, clap::Args)]
#[command(group(ArgGroup::new("source").required(true).args(["scenario", "condition"])))]
pub struct Args {
    /// Parameter file (JSON, SI units); default: the embedded human preset.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Scenario file (JSON): {"x0": [4 numbers], "input": {"kind": ...}, "t_end": s, "dt": s}.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// One of the paper's conditions: 1 and 2 free responses, 3 the forced response
    /// to u = 0.1 cos(10 t). Default t_end 20 s, dt 1 ms.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=3))]
    condition: Option<u32>,
    /// End time in s (overrides the scenario's).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    t_end: Option<f64>,
    /// Step and output interval in s (overrides the scenario's).
    #[arg(long, value_name = "H", allow_negative_numbers = true)]
    dt: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Write to FILE (atomically: a temporary file renamed into place) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw α_BS, α̂_BS and α_FS against time into FILE.svg (the series is
    /// held in memory: four numbers per row).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Refuse runs of more than N steps (round(t_end / dt)).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_STEPS)]
    max_steps: u64,
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let model = load_model(args.params.as_deref())?;
    let mut scenario = match (&args.scenario, args.condition) {
        (Some(path), _) => load_scenario(path)?,
        (None, Some(n)) => Scenario::condition(n).map_err(input_error)?,
        (None, None) => unreachable!("clap requires --scenario or --condition"),
    };
    if scenario.noise.is_some() {
        return Err(CliError::Input(
            "scenario field noise: dec simulate runs the noise-free model; use dec noise".into(),
        ));
    }
    if let Some(t_end) = args.t_end {
        scenario.t_end = t_end;
    }
    if let Some(dt) = args.dt {
        scenario.dt = dt;
    }
    let steps = scenario.steps(args.max_steps).map_err(|e| match e {
        SimError::TooManySteps { .. } => CliError::Input(format!(
            "{e}; raise the limit with --max-steps if this is intended"
        )),
        other => input_error(other),
    })?;
    // Output targets are checked before any work, so that bad ones leave stdout empty.
    let plot_target = match &args.plot {
        Some(path) => Some(check_plot_target(path, steps)?),
        None => None,
    };
    let out_target = match &args.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => None,
    };
    let propagator = scenario.propagator(&model).map_err(input_error)?;
    let table = Table {
        model: &model,
        scenario: &scenario,
        propagator: &propagator,
        steps,
    };
    // Building a run validates what is left (sample coverage, frequency vs dt).
    table.run()?;
    table.check_finite()?;
    let written = match &out_target {
        None => {
            let stdout = io::stdout().lock();
            table.write(BufWriter::with_capacity(1 << 16, stdout), args.format)
        }
        Some(target) => crate::output::write_atomically(
            target,
            |file| table.write(BufWriter::with_capacity(1 << 16, file), args.format),
            WriteError::Io,
        ),
    };
    match written {
        Ok(()) => {}
        // A closed pipe (`dec simulate | head`) is the reader's choice, not a failure.
        Err(WriteError::Io(e)) if e.kind() == io::ErrorKind::BrokenPipe => {}
        Err(WriteError::Io(e)) => {
            let place = args
                .out
                .as_ref()
                .map_or("stdout".to_string(), |p| p.display().to_string());
            return Err(CliError::Failure(format!("cannot write {place}: {e}")));
        }
        Err(WriteError::Cli(e)) => return Err(e),
    }
    if let Some(target) = &plot_target {
        let title = match (&args.scenario, args.condition) {
            (Some(path), _) => format!("Scenario {}", path.display()),
            (None, Some(n)) => condition_title(n),
            (None, None) => "Simulation".to_string(),
        };
        table.plot(target, &title)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Refuses a plot that cannot be drawn or written before any output is produced;
/// returns where it will be written.
fn check_plot_target(path: &Path, steps: u64) -> Result<PathBuf, CliError> {
    if steps < 1 {
        return Err(CliError::Input(
            "--plot: a plot needs at least two rows; t_end must be at least dt".to_string(),
        ));
    }
    crate::plot::check_plot_target(path)
}

/// The plot title of one of the paper's conditions.
fn condition_title(n: u32) -> String {
    match n {
        1 => "Condition 1: free response, x(0) = [π/10, 0.1, π/10, 0]".to_string(),
        2 => "Condition 2: free response, x(0) = [π/10, 0.1, π/10, π/15]".to_string(),
        _ => "Condition 3: forced response, x(0) = 0, u = 0.1 cos(10 t)".to_string(),
    }
}

fn input_error(e: SimError) -> CliError {
    CliError::Input(e.to_string())
}

/// Reads a scenario file; a `samples` input given as {"file": "u.csv"} is read
/// here (path relative to the scenario file's directory) and inlined.
pub(crate) fn load_scenario(path: &Path) -> Result<Scenario, CliError> {
    let text = read_text(path, "scenario")?;
    let named = |e: SimError| CliError::Input(format!("{}: {e}", path.display()));
    // Parsed directly first, so that errors carry the JSON path of the field.
    let direct = Scenario::from_json_str(&text);
    let Err(direct_error) = direct else {
        return direct.map_err(named);
    };
    let Ok(mut value) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Err(named(direct_error));
    };
    let Some(input) = value.get_mut("input").and_then(|v| v.as_object_mut()) else {
        return Err(named(direct_error));
    };
    let is_samples = input.get("kind").and_then(|k| k.as_str()) == Some("samples");
    let Some(file) = input.remove("file").filter(|_| is_samples) else {
        return Err(named(direct_error));
    };
    let Some(file) = file.as_str() else {
        return Err(CliError::Input(format!(
            "{}: input.file must be a string (a CSV file with columns t,u)",
            path.display()
        )));
    };
    if input.contains_key("t") || input.contains_key("u") {
        return Err(CliError::Input(format!(
            "{}: input has both file and t/u; give one of them",
            path.display()
        )));
    }
    let csv_path = path.parent().unwrap_or(Path::new(".")).join(file);
    let (t, u) = read_samples_csv(&csv_path)?;
    input.insert("t".into(), t.into());
    input.insert("u".into(), u.into());
    Scenario::from_json_str(&value.to_string()).map_err(named)
}

/// A CSV of samples: header `t,u`, then one `t,u` pair per line (blank lines ignored).
fn read_samples_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>), CliError> {
    let text = read_text(path, "samples")?;
    let at =
        |line: usize, msg: String| CliError::Input(format!("{}:{line}: {msg}", path.display()));
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let header: Vec<String> = match lines.next() {
        Some((_, h)) => h.split(',').map(|c| c.trim().to_string()).collect(),
        None => return Err(at(1, "empty file; expected a header t,u".into())),
    };
    if header != ["t", "u"] {
        return Err(at(
            1,
            format!("expected the header t,u, got {}", header.join(",")),
        ));
    }
    let (mut t, mut u) = (Vec::new(), Vec::new());
    for (number, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let [time, speed] = fields[..] else {
            return Err(at(
                number,
                format!("expected two fields t,u, got {}", fields.len()),
            ));
        };
        let parse = |name: &str, field: &str| match field.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(at(
                number,
                format!("{name} is not a finite number: {field:?}"),
            )),
            Err(_) => Err(at(number, format!("{name} is not a number: {field:?}"))),
        };
        t.push(parse("t", time)?);
        u.push(parse("u", speed)?);
    }
    Ok((t, u))
}

/// The rows of one validated run, to be formatted.
struct Table<'a> {
    model: &'a Model,
    scenario: &'a Scenario,
    propagator: &'a Propagator,
    steps: u64,
}

/// Why writing stopped.
enum WriteError {
    Io(io::Error),
    Cli(CliError),
}

impl From<io::Error> for WriteError {
    fn from(e: io::Error) -> Self {
        WriteError::Io(e)
    }
}

impl Table<'_> {
    fn run(&self) -> Result<Simulation<'_>, CliError> {
        Simulation::new(
            self.propagator,
            &self.scenario.input,
            self.scenario.initial_state(),
            0.0,
            self.steps,
        )
        .map_err(input_error)
    }

    /// All COLUMNS of one row.
    fn values(&self, row: &Row) -> [f64; 9] {
        let x = &row.state;
        let physical = PhysicalState::from_reduced(x);
        let s = signals(
            self.model.params(),
            self.model.gravity_compensation_gain(),
            &physical,
            row.u,
        );
        [
            row.t,
            row.u,
            x[0],
            x[1],
            x[2],
            x[3],
            physical.ankle_angle(),
            physical.tilt_estimate,
            s.ankle_torque,
        ]
    }

    /// Runs once more, keeping the plotted columns, and writes the SVG atomically.
    fn plot(&self, path: &Path, title: &str) -> Result<(), CliError> {
        let capacity = usize::try_from(self.steps.saturating_add(1)).unwrap_or(0);
        let (mut time, mut sway, mut estimate, mut tilt) = (
            Vec::with_capacity(capacity),
            Vec::with_capacity(capacity),
            Vec::with_capacity(capacity),
            Vec::with_capacity(capacity),
        );
        for row in self.run()? {
            time.push(row.t);
            sway.push(row.state[0]);
            estimate.push(row.state[2]);
            tilt.push(row.state[3]);
        }
        let svg = crate::plot::simulation_svg(&crate::plot::SimulationSeries {
            title,
            time: &time,
            body_sway: &sway,
            body_sway_estimate: &estimate,
            tilt: &tilt,
        })?;
        crate::plot::write_svg(path, &svg)
    }

    /// Fails (exit 3) at the first non-finite value, before anything is written.
    fn check_finite(&self) -> Result<(), CliError> {
        for row in self.run()? {
            let values = self.values(&row);
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(CliError::Failure(format!(
                    "{} is no longer finite at t = {} s: the model is unstable or the input \
                     too large for this run; nothing was written",
                    COLUMNS[i], row.t
                )));
            }
        }
        Ok(())
    }

    fn write(&self, mut out: impl Write, format: Format) -> Result<(), WriteError> {
        let mut number = ryu::Buffer::new();
        match format {
            Format::Csv => {
                writeln!(out, "{}", COLUMNS.join(","))?;
                for row in self.run().map_err(WriteError::Cli)? {
                    let values = self.values(&row);
                    for (i, v) in values.iter().enumerate() {
                        if i > 0 {
                            out.write_all(b",")?;
                        }
                        out.write_all(number.format_finite(*v).as_bytes())?;
                    }
                    out.write_all(b"\n")?;
                }
            }
            Format::Json => {
                // Column-major: one pass of the (deterministic) run per column.
                out.write_all(b"{")?;
                for (c, name) in COLUMNS.iter().enumerate() {
                    if c > 0 {
                        out.write_all(b",")?;
                    }
                    write!(out, "\n\"{name}\":[")?;
                    for (k, row) in self.run().map_err(WriteError::Cli)?.enumerate() {
                        if k > 0 {
                            out.write_all(b",")?;
                        }
                        let v = self.values(&row)[c];
                        out.write_all(number.format_finite(v).as_bytes())?;
                    }
                    out.write_all(b"]")?;
                }
                out.write_all(b"\n}\n")?;
            }
        }
        out.flush()?;
        Ok(())
    }
}
