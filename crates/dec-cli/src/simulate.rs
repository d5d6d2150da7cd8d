//! `dec simulate`: a scenario file or one of the paper's Conditions 1–3, run by
//! the Lemma 2 propagator (`dec-sim`) and streamed out as CSV or JSON.
//!
//! Rows are at t = k·dt, k = 0..=round(t_end/dt). Every number is printed by
//! `ryu` (shortest form that parses back to the same f64). The run is checked
//! for non-finite values in a first pass and then formatted in a second (for
//! JSON, one pass per column, so memory stays flat): a run that overflows writes
//! nothing. `--out` writes to a temporary file in the target's directory and
//! renames it into place only when complete.
//!
//! With noise (the scenario's `noise` object, `--vestibular-noise`, `--motor-noise`) the
//! run is `dec_sim::noise::NoisyTrajectory` (the grid's first-order hold, seeded) and two
//! columns follow the usual nine: `vestibular_noise` and `motor_noise`.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{ArgGroup, ValueEnum};
use dec_model::Model;
use dec_sim::scenario_file::parse_scenario_document;
use dec_sim::{ModelPropagator, ModelSimulation, Row, Scenario, SimError};

use crate::error::CliError;
use crate::input::{load_model, read_text};

/// Default `--max-steps`: 2 million steps (33 min of simulated time at 1 ms,
/// about 350 MB of CSV), so that a mistyped t_end or dt cannot fill the disk.
pub const DEFAULT_MAX_STEPS: u64 = 2_000_000;

/// Output columns, in order: the paper's x1..x4 after t and u, then derived signals.
const COLUMNS: [&str; 9] = dec_sim::OUTPUT_COLUMNS;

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
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=3),
          allow_hyphen_values = true)]
    condition: Option<u32>,
    /// End time in s (overrides the scenario's).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    t_end: Option<f64>,
    /// Step and output interval in s (overrides the scenario's).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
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
    /// Feedback delay τ in s on the active torque (overrides the parameter file's
    /// controller.delay; 0 is the delay-free model). History: x = x0, u = 0 before t = 0.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    delay: Option<f64>,
    /// Refuse runs of more than N steps (round(t_end / dt)).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_STEPS,
          allow_hyphen_values = true, value_parser = parse_max_steps)]
    max_steps: u64,
    /// Exit with status 1 (after writing the output) when the model is unstable, 4 when
    /// undecided: the verdict of `dec stability` (the certified delayed one with a delay).
    #[arg(long)]
    fail_unstable: bool,
    /// For a `prts` input: start on the periodic steady state, so that no transient biases
    /// a recording's FRF. Delay-free: x0 becomes x(0) of the periodic orbit. With a delay:
    /// the run warms up over whole cycles until two cycle starts agree to 1e-12 (relative)
    /// and shows the rows after it from t = 0 (dt must divide the cycle; no noise).
    #[arg(long)]
    periodic_start: bool,
    /// Vestibular noise: an Ornstein–Uhlenbeck process of stationary SD in rad/s added to
    /// the sway-rate signal (the estimator sees ρ(u + n)), as in `dec noise`; replaces the
    /// scenario's noise.vestibular.sd. Adds the columns vestibular_noise and motor_noise.
    #[arg(long, value_name = "SD", allow_hyphen_values = true)]
    vestibular_noise: Option<f64>,
    /// Motor noise: an Ornstein–Uhlenbeck process of stationary SD in N·m added to the
    /// active torque; replaces the scenario's noise.motor.sd.
    #[arg(long, value_name = "SD", allow_hyphen_values = true)]
    motor_noise: Option<f64>,
    /// Correlation time in s of the sources set by --vestibular-noise and --motor-noise
    /// (default: the scenario's, else 0.1 s).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    noise_correlation_time: Option<f64>,
    /// Seed of the noise (the scenario's noise.seed, else 1): the same seed gives the
    /// same run.
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
}

/// The scenario's noise with the command line's sources and seed applied
/// (`dec_sim::noise::merge_noise`): `None` when neither gives a source.
fn noise_spec(
    scenario: Option<dec_sim::noise::NoiseSpec>,
    args: &Args,
) -> Result<Option<dec_sim::noise::NoiseSpec>, CliError> {
    use dec_sim::noise::{merge_noise, NoiseOverrides, OverrideField};
    let overrides = NoiseOverrides {
        vestibular_sd: args.vestibular_noise,
        motor_sd: args.motor_noise,
        correlation_time: args.noise_correlation_time,
        seed: args.seed,
    };
    merge_noise(scenario, &overrides).map_err(|e| {
        let flag = match e.field {
            OverrideField::VestibularSd => "--vestibular-noise",
            OverrideField::MotorSd => "--motor-noise",
            OverrideField::CorrelationTime => "--noise-correlation-time",
            OverrideField::Seed => "--seed",
        };
        CliError::Input(format!("{flag}: {}", e.message))
    })
}

/// `--max-steps`: a whole number from 0 to 2^64 - 1.
fn parse_max_steps(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| format!("must be a whole number of steps from 0 to {}", u64::MAX))
}

/// Runs the command.
pub fn run(args: &Args) -> Result<ExitCode, CliError> {
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    if let Some(path) = &args.out {
        outputs.push(("--out", path));
    }
    if let Some(path) = &args.plot {
        outputs.push(("--plot", path));
    }
    let mut inputs: Vec<(&str, &Path)> = Vec::new();
    if let Some(path) = &args.params {
        inputs.push(("--params", path));
    }
    if let Some(path) = &args.scenario {
        inputs.push(("--scenario", path));
    }
    crate::output::refuse_overwriting_inputs(&inputs, &outputs)?;
    if let Some(path) = &args.params {
        let text = read_text(path, "parameter")?;
        if dec_model::chain::is_chain_document(&text) {
            crate::simulate_chain::refused_flag(&[
                ("--condition", args.condition.is_some()),
                ("--fail-unstable", args.fail_unstable),
                ("--periodic-start", args.periodic_start),
                ("--vestibular-noise", args.vestibular_noise.is_some()),
                ("--motor-noise", args.motor_noise.is_some()),
                (
                    "--noise-correlation-time",
                    args.noise_correlation_time.is_some(),
                ),
                ("--seed", args.seed.is_some()),
            ])?;
            let Some(scenario) = &args.scenario else {
                unreachable!("clap requires --scenario or --condition");
            };
            return crate::simulate_chain::run(&crate::simulate_chain::ChainRequest {
                params_path: path,
                params_text: &text,
                scenario,
                t_end: args.t_end,
                dt: args.dt,
                delay: args.delay,
                max_steps: args.max_steps,
                format: args.format,
                out: args.out.as_deref(),
                plot: args.plot.as_deref(),
                outputs: &outputs,
            });
        }
    }
    let model = crate::delay_arg::apply(load_model(args.params.as_deref())?, args.delay)?;
    let (mut scenario, samples_file) = match (&args.scenario, args.condition) {
        (Some(path), _) => load_scenario_with_samples(path, &outputs)?,
        (None, Some(n)) => (Scenario::condition(n).map_err(input_error)?, None),
        (None, None) => unreachable!("clap requires --scenario or --condition"),
    };
    let noise = noise_spec(scenario.noise.take(), args)?;
    if let Some(spec) = &noise {
        spec.validate().map_err(|e| match &args.scenario {
            Some(path) => CliError::Input(format!("{}: {e}", path.display())),
            None => CliError::Input(e.to_string()),
        })?;
    }
    if let Some(t_end) = args.t_end {
        scenario.t_end = t_end;
    }
    if let Some(dt) = args.dt {
        scenario.dt = dt;
    }
    // τ = 0: the orbit's x(0) in closed form. τ > 0: the state is a history, so the run
    // itself warms up onto the orbit (dec_sim::DelayedPeriodicRun, in Table::run).
    let delayed_periodic = args.periodic_start && model.delay() > 0.0;
    if args.periodic_start && !delayed_periodic {
        scenario.x0 = dec_sim::prts_periodic_start(&model, &scenario.input)
            .map_err(|e| CliError::Input(format!("--periodic-start: {e}")))?;
    }
    if delayed_periodic && noise.is_some() {
        return Err(CliError::Input(
            "--periodic-start with a delay does not combine with noise (the noisy run starts \
             from the scenario's x0)"
                .into(),
        ));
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
    // Stdout is touched only when it is the output, and a closed one is refused up front.
    let mut stdout = match out_target {
        None => Some(crate::output::stdout()?),
        Some(_) => None,
    };
    scenario.validate().map_err(input_error)?;
    let propagator = ModelPropagator::new(&model, scenario.dt).map_err(|e| match e {
        SimError::StepTooLarge { .. } => {
            crate::input::implausibly_fast(&model, args.params.as_deref(), "step size dt")
                .unwrap_or_else(|| input_error(e))
        }
        other => crate::delay_arg::sim_error(other, args.delay),
    })?;
    let table = Table {
        model: &model,
        scenario: &scenario,
        propagator: &propagator,
        steps,
        delay_flag: args.delay,
        noise: noise.as_ref(),
        delayed_periodic,
    };
    // Building a run validates what is left (sample coverage, frequency vs dt).
    table.run()?;
    table.check_finite()?;
    // After every check, so that a refused run prints its one error line only.
    let unstable = stability_warning(&model, args.params.as_deref())?;
    // Every file is written to its temporary file first (a full disk fails here, before
    // any output), then stdout is streamed, then the files are renamed into place.
    let plot_failure = |e: io::Error| {
        let place = args.plot.as_deref().unwrap_or(Path::new("")).display();
        CliError::Failure(format!("cannot write plot {place}: {e}"))
    };
    let staged_plot = match &plot_target {
        Some(target) => {
            let title = match (&args.scenario, args.condition) {
                (Some(path), _) => {
                    crate::scenario_title::scenario_title(path, &scenario, samples_file.as_deref())
                }
                (None, Some(n)) => condition_title(n),
                (None, None) => "Simulation".to_string(),
            };
            let svg = table.plot_svg(&title)?;
            let bytes = crate::plot::encode_for(args.plot.as_deref().unwrap_or(target), &svg)?;
            Some(crate::output::stage(
                target,
                |file| file.write_all(&bytes).map_err(plot_failure),
                plot_failure,
            )?)
        }
        None => None,
    };
    let out_failure = |e: WriteError| match e {
        WriteError::Io(e) => {
            let place = args.out.as_deref().unwrap_or(Path::new("")).display();
            CliError::Failure(format!("cannot write {place}: {e}"))
        }
        WriteError::Cli(e) => e,
    };
    match (&out_target, stdout.as_mut()) {
        (Some(target), _) => crate::output::stage(
            target,
            |file| table.write(BufWriter::with_capacity(1 << 16, file), args.format),
            WriteError::Io,
        )
        .map_err(out_failure)?
        .commit(|e| out_failure(WriteError::Io(e)))?,
        (None, Some(stdout)) => {
            match table.write(BufWriter::with_capacity(1 << 16, stdout), args.format) {
                Ok(()) => {}
                Err(WriteError::Io(e)) => crate::output::stdout_result(Err(e))?,
                Err(WriteError::Cli(e)) => return Err(e),
            }
        }
        (None, None) => unreachable!("stdout is locked when there is no --out"),
    }
    if let Some(staged) = staged_plot {
        staged.commit(plot_failure)?;
    }
    Ok(match unstable {
        Some(status) if args.fail_unstable => ExitCode::from(status),
        _ => ExitCode::SUCCESS,
    })
}

/// Decides stability as `dec stability` does (the exact delay-free verdict of
/// `dec_stability::analyse` at τ = 0, the certified delayed verdict of
/// `dec_stability::delay::analyse_delayed` at τ > 0) and, for a
/// model that is unstable or undecided, prints one warning line on stderr. Returns the
/// exit status `--fail-unstable` asks for: 1 unstable, 4 undecided (as `dec stability`).
/// Parameters the analysis refuses are refused here too (exit 2).
fn stability_warning(model: &Model, params: Option<&Path>) -> Result<Option<u8>, CliError> {
    use dec_stability::Verdict;
    let source = params.map_or("the human preset".to_string(), |p| p.display().to_string());
    let analysed = if model.delay() > 0.0 {
        dec_stability::delay::analyse_delayed(model)
    } else {
        dec_stability::analyse(model).map_err(dec_stability::delay::DelayError::Stability)
    };
    match analysed {
        Ok(report) if report.verdict == Verdict::Unstable => {
            eprintln!(
                "warning: {source} is unstable ({}); the simulated response grows without bound",
                report.verdict_reason
            );
            Ok(Some(1))
        }
        Ok(report) if report.verdict == Verdict::Undecided => {
            eprintln!(
                "warning: the stability of {source} is undecided ({})",
                report.verdict_reason
            );
            Ok(Some(4))
        }
        Ok(_) => Ok(None),
        Err(e) if e.is_input_error() => Err(CliError::Input(format!("{source}: {e}"))),
        Err(e) => {
            eprintln!("warning: the stability of {source} could not be decided: {e}");
            Ok(None)
        }
    }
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

/// Reads a scenario file; a `samples` input given as {"file": "u.csv"} is read by
/// `dec_sim::scenario_file` (path relative to the scenario file's directory), after
/// checking that no output is that file.
pub(crate) fn load_scenario(path: &Path, outputs: &[(&str, &Path)]) -> Result<Scenario, CliError> {
    Ok(load_scenario_with_samples(path, outputs)?.0)
}

/// [`load_scenario`], also returning the samples CSV the scenario named, if any.
fn load_scenario_with_samples(
    path: &Path,
    outputs: &[(&str, &Path)],
) -> Result<(Scenario, Option<PathBuf>), CliError> {
    let text = read_text(path, "scenario")?;
    let base = path.parent().unwrap_or(Path::new("."));
    let document = parse_scenario_document(&text, base)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let samples = document.samples_file().map(Path::to_path_buf);
    if let Some(csv_path) = &samples {
        crate::output::refuse_overwriting_inputs(&[("input.file", csv_path)], outputs)?;
    }
    let scenario = document
        .into_scenario()
        .map_err(|e| CliError::Input(e.to_string()))?;
    Ok((scenario, samples))
}

/// The rows of one validated run, to be formatted.
struct Table<'a> {
    model: &'a Model,
    scenario: &'a Scenario,
    propagator: &'a ModelPropagator,
    steps: u64,
    /// `--delay`, if it set τ: delay refusals name it.
    delay_flag: Option<f64>,
    /// The noise of the run (`None`: the noise-free model and its exact propagator).
    noise: Option<&'a dec_sim::noise::NoiseSpec>,
    /// `--periodic-start` with a delay: the rows of the PRTS's periodic orbit after a
    /// warm-up (the delay-free periodic start is x0 itself).
    delayed_periodic: bool,
}

/// The values of one output row: [`COLUMNS`], then the two noise columns when the run has
/// noise ([`Table::columns`] says how many are used).
type Values = [f64; 11];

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
    fn run(&self) -> Result<ModelSimulation<'_>, CliError> {
        if let (true, ModelPropagator::Delayed(p)) = (self.delayed_periodic, self.propagator) {
            return dec_sim::DelayedPeriodicRun::new(
                self.model,
                p,
                &self.scenario.input,
                self.steps,
            )
            .map(ModelSimulation::DelayedPeriodic)
            .map_err(|e| match e {
                dec_sim::DelayedStartError::NotConverged { .. } => {
                    CliError::Failure(format!("--periodic-start: {e}"))
                }
                other => CliError::Input(format!("--periodic-start: {other}")),
            });
        }
        self.propagator
            .simulation(
                &self.scenario.input,
                self.scenario.initial_state(),
                0.0,
                self.steps,
            )
            .map_err(|e| crate::delay_arg::sim_error(e, self.delay_flag))
    }

    /// The column names: the noise-free run's, or with the noise columns.
    fn columns(&self) -> &'static [&'static str] {
        if self.noise.is_some() {
            &dec_sim::NOISY_OUTPUT_COLUMNS
        } else {
            &COLUMNS
        }
    }

    /// The rows' values: the exact propagator's run (the noise-free model), or the noisy
    /// run of `dec_sim::noise::NoisyTrajectory` (the same seed, the same rows on every pass).
    fn rows(&self) -> Result<Box<dyn Iterator<Item = Values> + '_>, CliError> {
        match self.noise {
            None => {
                let run = self.run()?;
                Ok(Box::new(run.map(|row: Row| {
                    let v = dec_sim::output_columns(self.model, &row);
                    let mut out = [0.0; 11];
                    out[..9].copy_from_slice(&v);
                    out
                })))
            }
            Some(noise) => {
                let run = dec_sim::noise::NoisyTrajectory::new(
                    self.model,
                    &self.scenario.input,
                    self.scenario.x0,
                    self.scenario.dt,
                    self.steps,
                    noise,
                )
                .map_err(|e| CliError::Input(format!("noise: {e}")))?;
                Ok(Box::new(run.map(|row| {
                    dec_sim::noisy_output_columns(self.model, &row)
                })))
            }
        }
    }

    /// Runs once more, keeping the plotted columns, and draws the SVG.
    fn plot_svg(&self, title: &str) -> Result<String, CliError> {
        let capacity = usize::try_from(self.steps.saturating_add(1)).unwrap_or(0);
        let (mut time, mut sway, mut estimate, mut tilt) = (
            Vec::with_capacity(capacity),
            Vec::with_capacity(capacity),
            Vec::with_capacity(capacity),
            Vec::with_capacity(capacity),
        );
        for values in self.rows()? {
            time.push(values[0]);
            sway.push(values[2]);
            estimate.push(values[4]);
            tilt.push(values[5]);
        }
        dec_plot::simulation_svg(&dec_plot::SimulationSeries {
            title,
            time: &time,
            body_sway: &sway,
            body_sway_estimate: &estimate,
            tilt: &tilt,
        })
        .map_err(CliError::from)
    }

    /// Fails (exit 3) at the first non-finite value, before anything is written.
    fn check_finite(&self) -> Result<(), CliError> {
        let columns = self.columns();
        for values in self.rows()? {
            if let Some(i) = values[..columns.len()].iter().position(|v| !v.is_finite()) {
                return Err(CliError::Failure(format!(
                    "{} is no longer finite at t = {} s: the model is unstable or the input \
                     too large for this run; nothing was written",
                    columns[i], values[0]
                )));
            }
        }
        Ok(())
    }

    fn write(&self, mut out: impl Write, format: Format) -> Result<(), WriteError> {
        let mut number = ryu::Buffer::new();
        match format {
            Format::Csv => {
                let columns = self.columns();
                writeln!(out, "{}", columns.join(","))?;
                for values in self.rows().map_err(WriteError::Cli)? {
                    for (i, v) in values[..columns.len()].iter().enumerate() {
                        if i > 0 {
                            out.write_all(b",")?;
                        }
                        out.write_all(number.format_finite(*v + 0.0).as_bytes())?;
                    }
                    out.write_all(b"\n")?;
                }
            }
            Format::Json => {
                // Column-major: one pass of the (deterministic) run per column.
                out.write_all(b"{")?;
                for (c, name) in self.columns().iter().enumerate() {
                    if c > 0 {
                        out.write_all(b",")?;
                    }
                    write!(out, "\n\"{name}\":[")?;
                    for (k, values) in self.rows().map_err(WriteError::Cli)?.enumerate() {
                        if k > 0 {
                            out.write_all(b",")?;
                        }
                        // + 0.0 turns a negative zero positive (IEEE 754).
                        let v = values[c] + 0.0;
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
