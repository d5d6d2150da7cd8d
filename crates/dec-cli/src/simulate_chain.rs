//! `dec simulate --params chain.json --scenario S.json [--delay T]`: an N-link chain run
//! by `dec_sim::chain_sim` (the nonlinear model with every module's dead band, the state
//! events of the upper ones located on the propagated solution), streamed out as CSV or
//! JSON with the columns of `dec_sim::chain_sim::chain_columns`. As for the single link:
//! a first pass checks every value is finite (nothing is written otherwise), `--out` is
//! written to a temporary file renamed into place, JSON is column-major with one pass of
//! the (deterministic) run per column.

use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::process::ExitCode;

use dec_model::chain::ChainParams;
use dec_sim::chain_sim::{
    chain_column_values, chain_columns, parse_chain_scenario_document, ChainScenario,
    ChainSimError, ChainSimulation,
};
use dec_sim::SimError;

use crate::error::CliError;
use crate::simulate::Format;

/// What `dec simulate` passes on for a chain.
pub struct ChainRequest<'a> {
    pub params_path: &'a Path,
    pub params_text: &'a str,
    pub scenario: &'a Path,
    pub t_end: Option<f64>,
    pub dt: Option<f64>,
    pub delay: Option<f64>,
    pub max_steps: u64,
    pub format: Format,
    pub out: Option<&'a Path>,
    pub plot: Option<&'a Path>,
    pub outputs: &'a [(&'a str, &'a Path)],
}

fn load(
    path: &Path,
    outputs: &[(&str, &Path)],
) -> Result<(ChainScenario, Option<std::path::PathBuf>), CliError> {
    let text = crate::input::read_text(path, "scenario")?;
    let base = path.parent().unwrap_or(Path::new("."));
    let document = parse_chain_scenario_document(&text, base)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let samples = document.rest.samples_file().map(Path::to_path_buf);
    if let Some(csv) = &samples {
        crate::output::refuse_overwriting_inputs(&[("input.file", csv)], outputs)?;
    }
    let scenario = document
        .into_scenario()
        .map_err(|e| CliError::Input(e.to_string()))?;
    Ok((scenario, samples))
}

/// The figure's title: what the platform did (as the single link's titles say it), the
/// scenario file and the chain file.
fn title(request: &ChainRequest<'_>, scenario: &ChainScenario, samples: Option<&Path>) -> String {
    let name = |p: &Path| {
        p.file_name().map_or_else(
            || p.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        )
    };
    let what = match scenario.input {
        dec_sim::Input::Zero {} => format!("Free response (scenario {})", name(request.scenario)),
        _ => {
            let single = dec_sim::Scenario {
                x0: [0.0; 4],
                input: scenario.input.clone(),
                t_end: scenario.t_end,
                dt: scenario.dt,
                noise: None,
            };
            crate::scenario_title::scenario_title(request.scenario, &single, samples)
        }
    };
    format!("{what}, chain {}", name(request.params_path))
}

fn sim_error(e: ChainSimError, scenario: &Path, delay: Option<f64>) -> CliError {
    match e {
        ChainSimError::Scenario(SimError::TooManySteps { .. }) => CliError::Input(format!(
            "{e}; raise the limit with --max-steps if this is intended"
        )),
        ChainSimError::TooManySubsteps { .. } | ChainSimError::HistoryTooLong { .. }
            if delay.is_some() =>
        {
            CliError::Input(format!("--delay {}: {e}", delay.unwrap_or(0.0)))
        }
        ChainSimError::Chain(_) => CliError::Input(e.to_string()),
        other => CliError::Input(format!("{}: {other}", scenario.display())),
    }
}

pub fn run(request: &ChainRequest<'_>) -> Result<ExitCode, CliError> {
    let source = request.params_path.display().to_string();
    let mut params = ChainParams::from_json_str(request.params_text)
        .map_err(|e| CliError::Input(format!("{source}: {e}")))?;
    if let Some(delay) = request.delay {
        let delay = crate::delay_arg::check(delay)?;
        params = params
            .with_delay(delay)
            .map_err(|e| CliError::Input(format!("--delay {delay:?}: {e}")))?;
    }
    let (mut scenario, samples) = load(request.scenario, request.outputs)?;
    if let Some(t_end) = request.t_end {
        scenario.t_end = t_end;
    }
    if let Some(dt) = request.dt {
        scenario.dt = dt;
    }
    let plot_target = match request.plot {
        Some(path) => {
            let steps = scenario
                .steps(request.max_steps)
                .map_err(|e| sim_error(e, request.scenario, request.delay))?;
            if steps < 1 {
                return Err(CliError::Input(
                    "--plot: a plot needs at least two rows; t_end must be at least dt".into(),
                ));
            }
            Some(crate::plot::check_plot_target(path)?)
        }
        None => None,
    };
    let out_target = match request.out {
        Some(path) => Some(crate::output::resolve_target(path, "--out")?),
        None => None,
    };
    let mut stdout = match out_target {
        None => Some(crate::output::stdout()?),
        Some(_) => None,
    };
    let table = Table {
        params: &params,
        scenario: &scenario,
        max_steps: request.max_steps,
        columns: chain_columns(&params).0,
    };
    table
        .run()
        .map_err(|e| sim_error(e, request.scenario, request.delay))?;
    table.check_finite()?;
    let plot_failure = |e: io::Error| {
        let place = request.plot.unwrap_or(Path::new("")).display();
        CliError::Failure(format!("cannot write plot {place}: {e}"))
    };
    let staged_plot = match &plot_target {
        Some(target) => {
            let svg = table.plot_svg(&title(request, &scenario, samples.as_deref()))?;
            let bytes = crate::plot::encode_for(request.plot.unwrap_or(target), &svg)?;
            Some(crate::output::stage(
                target,
                |file| file.write_all(&bytes).map_err(plot_failure),
                plot_failure,
            )?)
        }
        None => None,
    };
    let out_failure = |e: io::Error| {
        let place = request.out.unwrap_or(Path::new("")).display();
        CliError::Failure(format!("cannot write {place}: {e}"))
    };
    match (&out_target, stdout.as_mut()) {
        (Some(target), _) => crate::output::stage(
            target,
            |file| table.write(BufWriter::with_capacity(1 << 16, file), request.format),
            |e| e,
        )
        .map_err(out_failure)?
        .commit(out_failure)?,
        (None, Some(stdout)) => {
            crate::output::stdout_result(
                table.write(BufWriter::with_capacity(1 << 16, stdout), request.format),
            )?;
        }
        (None, None) => unreachable!("stdout is locked when there is no --out"),
    }
    if let Some(staged) = staged_plot {
        staged.commit(plot_failure)?;
    }
    Ok(ExitCode::SUCCESS)
}

struct Table<'a> {
    params: &'a ChainParams,
    scenario: &'a ChainScenario,
    max_steps: u64,
    columns: Vec<String>,
}

impl Table<'_> {
    fn run(&self) -> Result<ChainSimulation<'_>, ChainSimError> {
        self.scenario.simulation(self.params, self.max_steps)
    }

    /// Every row's values (one run).
    fn for_each_row(&self, mut f: impl FnMut(&[f64]) -> io::Result<()>) -> io::Result<()> {
        let mut run = self.run().map_err(io::Error::other)?;
        while let Some(row) = run.next() {
            f(&chain_column_values(&run, &row))?;
        }
        Ok(())
    }

    /// Runs once more, keeping the plotted columns, and draws the figure.
    fn plot_svg(&self, title: &str) -> Result<String, CliError> {
        let n = self.params.len();
        let (mut time, mut com, mut tilt) = (Vec::new(), Vec::new(), Vec::new());
        let mut segments = vec![Vec::new(); n];
        let mut joints = vec![Vec::new(); n];
        self.for_each_row(|v| {
            time.push(v[0]);
            for k in 0..n {
                segments[k].push(v[2 + k]);
                joints[k].push(v[3 + 3 * n + 2 * k]);
            }
            tilt.push(v[2 + 3 * n]);
            com.push(v[v.len() - 1]);
            Ok(())
        })
        .map_err(|e| CliError::Failure(e.to_string()))?;
        let named = |values: &[Vec<f64>], names: Vec<&str>| -> Vec<(String, Vec<f64>)> {
            names
                .into_iter()
                .map(String::from)
                .zip(values.iter().cloned())
                .collect()
        };
        let segment_series = named(
            &segments,
            self.params
                .segments
                .iter()
                .map(|s| s.name.as_str())
                .collect(),
        );
        let joint_series = named(
            &joints,
            self.params.joints.iter().map(|j| j.name.as_str()).collect(),
        );
        let (segment_refs, joint_refs) = (as_named(&segment_series), as_named(&joint_series));
        dec_plot::chain_sim::chain_simulation_svg(&dec_plot::chain_sim::ChainSimulationSeries {
            title,
            time: &time,
            segments: &segment_refs,
            joints: &joint_refs,
            com: &com,
            tilt: &tilt,
        })
        .map_err(CliError::from)
    }

    fn check_finite(&self) -> Result<(), CliError> {
        let mut bad: Option<(usize, f64)> = None;
        self.for_each_row(|values| {
            if bad.is_none() {
                if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                    bad = Some((i, values[0]));
                }
            }
            Ok(())
        })
        .map_err(|e| CliError::Failure(e.to_string()))?;
        match bad {
            Some((i, t)) => Err(CliError::Failure(format!(
                "{} is no longer finite at t = {t} s: the chain is unstable or the input too \
                 large for this run; nothing was written",
                self.columns[i]
            ))),
            None => Ok(()),
        }
    }

    fn write(&self, mut out: impl Write, format: Format) -> io::Result<()> {
        let mut number = ryu::Buffer::new();
        match format {
            Format::Csv => {
                writeln!(out, "{}", self.columns.join(","))?;
                self.for_each_row(|values| {
                    for (i, v) in values.iter().enumerate() {
                        if i > 0 {
                            out.write_all(b",")?;
                        }
                        out.write_all(number.format_finite(*v + 0.0).as_bytes())?;
                    }
                    out.write_all(b"\n")
                })?;
            }
            Format::Json => {
                out.write_all(b"{")?;
                for (c, name) in self.columns.iter().enumerate() {
                    if c > 0 {
                        out.write_all(b",")?;
                    }
                    write!(out, "\n{}:[", serde_json::Value::String(name.clone()))?;
                    let mut first = true;
                    self.for_each_row(|values| {
                        if !first {
                            out.write_all(b",")?;
                        }
                        first = false;
                        out.write_all(number.format_finite(values[c] + 0.0).as_bytes())
                    })?;
                    out.write_all(b"]")?;
                }
                out.write_all(b"\n}\n")?;
            }
        }
        out.flush()
    }
}

fn as_named(list: &[(String, Vec<f64>)]) -> Vec<dec_plot::chain_sim::NamedSeries<'_>> {
    list.iter()
        .map(|(name, values)| dec_plot::chain_sim::NamedSeries { name, values })
        .collect()
}

/// The flags a chain run does not take, by name, if any is given.
pub fn refused_flag(flags: &[(&'static str, bool)]) -> Result<(), CliError> {
    match flags.iter().find(|(_, given)| *given) {
        Some((flag, _)) => Err(CliError::Input(format!(
            "{flag}: not available for a chain (a file with segments); a chain run takes \
             --scenario, --t-end, --dt, --delay, --format, --out, --plot and --max-steps"
        ))),
        None => Ok(()),
    }
}
