//! `dec.simulate` and `dec.sweep`: the `dec-sim` calls of the CLI's `simulate` and
//! `sweep` commands, with the GIL released while they run.

use dec_model::Model;
use dec_sim::noise::{merge_noise, NoiseOverrides, NoiseSpec, NoisyTrajectory, OverrideField};
use dec_sim::{
    noisy_output_columns, output_columns, sweep as run_sweep, ModelPropagator, PeriodicError,
    Scenario, SimError, SinusoidalTilt, SweepMethod, NOISY_OUTPUT_COLUMNS, OUTPUT_COLUMNS,
};
use dec_stability::delay::{require_periodic_steady_state, SteadyStateError};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::input;
use crate::number::{optional, Arg};
use crate::output::to_python;

/// The CLI's default `--max-steps`: 2 million steps.
const DEFAULT_MAX_STEPS: u64 = 2_000_000;

fn input_error(e: SimError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Why a run could not be returned.
enum RunError {
    Input(SimError),
    Noise(dec_sim::noise::NoiseError),
    Periodic(String),
    NotFinite { column: &'static str, time: f64 },
}

/// Collects the rows' values into columns, refusing the first non-finite one.
fn collect<const N: usize>(
    rows: impl Iterator<Item = [f64; N]>,
    names: &[&'static str; N],
    capacity: usize,
) -> Result<Vec<Vec<f64>>, RunError> {
    let mut columns: Vec<Vec<f64>> = (0..N).map(|_| Vec::with_capacity(capacity)).collect();
    for values in rows {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(RunError::NotFinite {
                column: names[i],
                time: values[0],
            });
        }
        for (column, value) in columns.iter_mut().zip(values) {
            column.push(value);
        }
    }
    Ok(columns)
}

/// The noisy run of `scenario` (`dec_sim::noise::NoisyTrajectory`, as `dec simulate` with
/// noise), after the noise-free run's checks of the input and step.
fn run_noisy(
    model: &Model,
    scenario: &Scenario,
    steps: u64,
    noise: &NoiseSpec,
) -> Result<Vec<Vec<f64>>, RunError> {
    scenario.validate().map_err(RunError::Input)?;
    let propagator = ModelPropagator::new(model, scenario.dt).map_err(RunError::Input)?;
    propagator
        .simulation(&scenario.input, scenario.initial_state(), 0.0, steps)
        .map_err(RunError::Input)?;
    let run = NoisyTrajectory::new(
        model,
        &scenario.input,
        scenario.x0,
        scenario.dt,
        steps,
        noise,
    )
    .map_err(RunError::Noise)?;
    let capacity = usize::try_from(steps.saturating_add(1)).unwrap_or(0);
    collect(
        run.map(|row| noisy_output_columns(model, &row)),
        &NOISY_OUTPUT_COLUMNS,
        capacity,
    )
}

/// Runs `scenario` for `steps` steps on the model's propagator (delay-free or delayed,
/// `dec_sim::ModelPropagator`, as the CLI), collecting every output column.
fn run(
    model: &Model,
    scenario: &Scenario,
    steps: u64,
    delayed_periodic: bool,
) -> Result<Vec<Vec<f64>>, RunError> {
    scenario.validate().map_err(RunError::Input)?;
    let propagator = ModelPropagator::new(model, scenario.dt).map_err(RunError::Input)?;
    let simulation = if delayed_periodic {
        dec_sim::periodic_run(model, &propagator, &scenario.input, steps)
            .map_err(|e| RunError::Periodic(e.to_string()))?
    } else {
        propagator
            .simulation(&scenario.input, scenario.initial_state(), 0.0, steps)
            .map_err(RunError::Input)?
    };
    let capacity = usize::try_from(steps.saturating_add(1)).unwrap_or(0);
    collect(
        simulation.map(|row| output_columns(model, &row)),
        &OUTPUT_COLUMNS,
        capacity,
    )
}

/// A simulation of the DEC model by the variation-of-constants propagator (the paper's
/// Lemma 2), as ``dec simulate --format json`` computes it.
///
/// ``scenario`` is a dict or the path of a scenario file: ``{"x0": [α_BS, α̇_BS, α̂_BS,
/// α_FS] (rad, rad/s, rad, rad), "input": {"kind": "cosine", "amplitude": 0.1,
/// "frequency": 10.0}, "t_end": 20.0 (s), "dt": 0.001 (s)}``; input kinds are
/// ``zero``, ``constant``, ``cosine``, ``sine``, ``step`` and ``samples`` (with inline
/// ``t`` and ``u`` lists or arrays). Or ``condition`` = 1, 2 or 3: the paper's
/// Conditions 1-3. ``delay`` (s) overrides ``controller.delay`` (history x = x0, u = 0
/// before t = 0). ``t_end`` and ``dt`` override the scenario's; runs of more than
/// ``max_steps`` steps (round(t_end / dt)) are refused.
///
/// Noise, as ``dec simulate``'s flags: a scenario's ``noise`` object, or
/// ``vestibular_noise`` (σ in rad/s, on the sway-rate signal: the estimator sees
/// ρ(u + n)) and ``motor_noise`` (σ in N·m, on the active torque), Ornstein-Uhlenbeck
/// sources of correlation time ``noise_correlation_time`` (s, default the scenario's,
/// else 0.1), seeded by ``seed`` (default the scenario's, else 1): one noisy run from x0
/// with the noise stationary from t = 0. The same seed gives the same run.
///
/// ``periodic_start`` (a ``prts`` input), as ``dec simulate --periodic-start``: start on
/// the periodic steady state. Delay-free, x0 becomes the orbit's state at t = 0; with a
/// delay the run warms up over whole cycles until two cycle starts agree to 1e-12 and
/// the rows after it are returned from t = 0 (``dt`` must divide the cycle; no noise).
///
/// A chain (``params`` a dict or file with ``segments``, docs/multilink.md) is simulated
/// as ``dec simulate --params chain.json`` does, from its nonlinear model with every
/// module's dead band: the scenario's ``x0`` is named, ``{"phi": [..N], "phi_dot": [..N],
/// "support_estimate": [..N], "alpha_fs": 0}``; ``delay`` replaces every module's delay;
/// ``condition``, noise and ``periodic_start`` are refused. Its dict has the CLI's chain
/// columns: t and u, each segment's angle and rate (``phi_legs``, ``phi_dot_legs``), each
/// module's support estimate (``sigma_hat_ankle``), the platform tilt, each joint's angle
/// and torque (``joint_angle_hip``, ``joint_torque_hip``: T_a(t − τ) + T_p(t)) and the
/// whole-body COM angle ``com_angle`` (names by number when a name is not a plain
/// identifier).
///
/// Returns a dict of 1-D float arrays at t = k·dt, k = 0..=round(t_end/dt): ``t`` (s),
/// ``u`` (tilt speed, rad/s), ``alpha_bs`` (body sway, rad), ``alpha_bs_dot`` (rad/s),
/// ``alpha_bs_hat`` (sway estimate, rad), ``alpha_fs`` (platform tilt, rad),
/// ``alpha_bf`` (ankle angle, rad), ``alpha_fs_hat`` (tilt estimate, rad) and
/// ``ankle_torque`` (N·m), with noise also ``vestibular_noise`` (rad/s) and
/// ``motor_noise`` (N·m): the CLI's columns, number for number.
///
/// Raises ``ValueError`` for a bad scenario (naming the field, e.g. ``dt must be a
/// positive finite number of seconds, got 0``) and ``RuntimeError`` when the run
/// overflows.
#[pyfunction]
#[pyo3(signature = (params=None, scenario=None, *, condition=None, t_end=None, dt=None, delay=None, max_steps=Arg::new(DEFAULT_MAX_STEPS), vestibular_noise=None, motor_noise=None, noise_correlation_time=None, seed=None, periodic_start=false), text_signature = "(params=None, scenario=None, *, condition=None, t_end=None, dt=None, delay=None, max_steps=2000000, vestibular_noise=None, motor_noise=None, noise_correlation_time=None, seed=None, periodic_start=False)")]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    condition: Option<Arg<u32>>,
    t_end: Option<f64>,
    dt: Option<f64>,
    delay: Option<Arg<f64>>,
    max_steps: Arg<u64>,
    vestibular_noise: Option<Arg<f64>>,
    motor_noise: Option<Arg<f64>>,
    noise_correlation_time: Option<Arg<f64>>,
    seed: Option<Arg<u64>>,
    periodic_start: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let condition = optional(condition, "condition")?;
    let delay = optional(delay, "delay")?;
    let max_steps = max_steps.get("max_steps")?;
    let overrides = NoiseOverrides {
        vestibular_sd: optional(vestibular_noise, "vestibular_noise")?,
        motor_sd: optional(motor_noise, "motor_noise")?,
        correlation_time: optional(noise_correlation_time, "noise_correlation_time")?,
        seed: optional(seed, "seed")?,
    };
    let scenario_object = scenario.filter(|s| !s.is_none());
    let (params, source) = input::params_or_chain(params)?;
    let params = match params {
        input::ParamsOrChain::Single(p) => p,
        input::ParamsOrChain::Chain(text) => {
            let refused = [
                ("condition", condition.is_some()),
                ("vestibular_noise", overrides.vestibular_sd.is_some()),
                ("motor_noise", overrides.motor_sd.is_some()),
                (
                    "noise_correlation_time",
                    overrides.correlation_time.is_some(),
                ),
                ("seed", overrides.seed.is_some()),
                ("periodic_start", periodic_start),
            ];
            if let Some((name, _)) = refused.iter().find(|(_, given)| *given) {
                return Err(PyValueError::new_err(format!(
                    "{name}: not available for a chain (a document with segments)"
                )));
            }
            return crate::chain_simulation::simulate(
                py,
                crate::chain_simulation::ChainCall {
                    text: &text,
                    source: &source,
                    scenario: scenario_object,
                    t_end,
                    dt,
                    delay,
                    max_steps,
                },
            );
        }
    };
    let model = Model::new(params).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let model = crate::signal::with_delay(model, delay)?;
    let mut scenario = match (scenario_object, condition) {
        (Some(obj), None) => input::scenario(obj)?.0,
        (None, Some(n)) => Scenario::condition(n).map_err(input_error)?,
        _ => {
            return Err(PyValueError::new_err(
                "give exactly one of scenario and condition",
            ))
        }
    };
    let noise = merge_noise(scenario.noise.take(), &overrides).map_err(|e| {
        let name = match e.field {
            OverrideField::VestibularSd => "vestibular_noise",
            OverrideField::MotorSd => "motor_noise",
            OverrideField::CorrelationTime => "noise_correlation_time",
            OverrideField::Seed => "seed",
        };
        PyValueError::new_err(format!("{name}: {}", e.message))
    })?;
    if let Some(spec) = &noise {
        spec.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    if let Some(t_end) = t_end {
        scenario.t_end = t_end;
    }
    if let Some(dt) = dt {
        scenario.dt = dt;
    }
    let delayed_periodic = periodic_start && model.delay() > 0.0;
    if periodic_start && !delayed_periodic {
        scenario.x0 = dec_sim::prts_periodic_start(&model, &scenario.input)
            .map_err(|e| PyValueError::new_err(format!("periodic_start: {e}")))?;
    }
    if delayed_periodic && noise.is_some() {
        return Err(PyValueError::new_err(
            "periodic_start with a delay does not combine with noise (the noisy run starts \
             from the scenario's x0)",
        ));
    }
    let steps = scenario.steps(max_steps).map_err(|e| match e {
        SimError::TooManySteps { .. } => PyValueError::new_err(format!(
            "{e}; raise the limit with max_steps if this is intended"
        )),
        other => input_error(other),
    })?;
    let columns = py
        .detach(|| match &noise {
            None => run(&model, &scenario, steps, delayed_periodic),
            Some(spec) => run_noisy(&model, &scenario, steps, spec),
        })
        .map_err(|e| match e {
            RunError::Input(e) => input_error(e),
            RunError::Noise(e) => PyValueError::new_err(format!("noise: {e}")),
            RunError::Periodic(e) => PyValueError::new_err(format!("periodic_start: {e}")),
            RunError::NotFinite { column, time } => PyRuntimeError::new_err(format!(
                "{column} is no longer finite at t = {time} s: the model is unstable or the \
                 input too large for this run"
            )),
        })?;
    let out = PyDict::new(py);
    let names: &[&str] = if noise.is_some() {
        &NOISY_OUTPUT_COLUMNS
    } else {
        &OUTPUT_COLUMNS
    };
    for (name, column) in names.iter().zip(columns) {
        out.set_item(name, column.into_pyarray(py))?;
    }
    Ok(out.into_any())
}

/// The support-tilt to body-sway gain against tilt amplitude (the paper's gain figure),
/// as ``dec sweep --format json`` prints it.
///
/// The platform tilts as α_FS(t) = A sin(ωt) (tilt speed u = Aω cos(ωt)) at
/// ``frequency`` ω (rad/s, > 0) for each amplitude A in ``amplitudes`` (rad, > 0).
/// ``method="periodic"`` solves for the exact periodic orbit (about 0.3 ms a point);
/// ``method="simulate"`` runs from rest until the transient has decayed (seconds a
/// point; for checking).
///
/// Returns the CLI's JSON as a dict: ``frequency`` (rad/s), ``dead_band`` θ (rad/s),
/// ``threshold_amplitude`` θ/ω (rad), ``linear_gain`` (the θ = 0 asymptote), ``method``
/// and ``points``: per amplitude ``tilt_amplitude``, ``speed_amplitude``, ``gain``
/// (peak-to-peak sway over peak-to-peak tilt), ``gain_describing_function``,
/// ``describing_function`` and ``sway_peak_to_peak`` (rad). ``delay`` (s) overrides
/// ``controller.delay``: the periodic orbit of the delayed model (a harmonic series),
/// refused (``ValueError``) when the delayed loop is not asymptotically stable.
///
/// A chain (a parameter dict or file with segments, docs/multilink.md) is swept by
/// its period map as ``dec sweep --params chain.json``: the dict has ``frequency``,
/// ``delays``, ``dead_bands``, ``threshold_amplitude``, ``method`` (``"period_map"``) and
/// ``points``, each with ``tilt_amplitude``, ``speed_amplitude``, ``outputs`` (per segment
/// and the COM: ``gain``, ``sway_peak_to_peak``, ``fundamental_gain``,
/// ``fundamental_phase_deg``) and the ``orbit``'s convergence.
#[pyfunction]
#[pyo3(signature = (params=None, *, frequency, amplitudes, method="periodic", delay=None))]
pub fn sweep<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    frequency: f64,
    amplitudes: Vec<f64>,
    method: &str,
    delay: Option<Arg<f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let delay = optional(delay, "delay")?;
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(PyValueError::new_err(format!(
            "frequency {frequency}: must be a positive finite angular frequency in rad/s"
        )));
    }
    let method = match method {
        "periodic" => SweepMethod::Periodic,
        "simulate" => SweepMethod::Simulate,
        other => {
            return Err(PyValueError::new_err(format!(
                "method: expected \"periodic\" or \"simulate\", got {other:?}"
            )))
        }
    };
    if amplitudes.is_empty() {
        return Err(PyValueError::new_err(
            "amplitudes: give at least one tilt amplitude in rad",
        ));
    }
    // The library's limit for the method, before the model is even read.
    dec_sim::check_sweep_size(amplitudes.len(), method)
        .map_err(|e| PyValueError::new_err(format!("amplitudes: {e}")))?;
    let (model, source) = match input::params_or_chain(params)? {
        (input::ParamsOrChain::Chain(text), source) => {
            if method != SweepMethod::Periodic {
                return Err(PyValueError::new_err(
                    "method: a chain's sweep is the period map's (\"periodic\")",
                ));
            }
            return crate::chain_periodic::sweep(py, &text, &source, frequency, &amplitudes, delay);
        }
        (input::ParamsOrChain::Single(p), source) => (
            dec_model::Model::new(p).map_err(|e| PyValueError::new_err(e.to_string()))?,
            source,
        ),
    };
    let model = crate::signal::with_delay(model, delay)?;
    // Where the delay came from, as the CLI names `--delay T` or the parameter file.
    let delay_source = match delay {
        Some(delay) => format!("delay {delay}"),
        None => source.clone(),
    };
    // The CLI's check (`dec sweep`): the certified root count, before any amplitude.
    py.detach(|| require_periodic_steady_state(&model))
        .map_err(|e| match e {
            SteadyStateError::Analysis(e) if !e.is_input_error() => {
                PyRuntimeError::new_err(format!("the delay analysis failed: {e}"))
            }
            e => PyValueError::new_err(format!("{delay_source}: {e}")),
        })?;
    let describe = |e: PeriodicError| match e {
        PeriodicError::Amplitude(_)
        | PeriodicError::NotFinite { .. }
        | PeriodicError::TooManyAmplitudes { .. } => {
            PyValueError::new_err(format!("amplitudes: {e}"))
        }
        PeriodicError::Frequency(_)
        | PeriodicError::Steps(_)
        | PeriodicError::Harmonics { .. }
        | PeriodicError::Sim(_) => PyValueError::new_err(format!("frequency {frequency}: {e}")),
        PeriodicError::NotStable { .. }
        | PeriodicError::Delayed(_)
        | PeriodicError::DelayedNotStable { .. } => PyValueError::new_err(format!("{source}: {e}")),
    };
    // Every amplitude is checked before any is computed, as in the CLI.
    for &amplitude in &amplitudes {
        SinusoidalTilt {
            amplitude,
            frequency,
        }
        .validate()
        .map_err(describe)?;
    }
    let result = py
        .detach(|| run_sweep(&model, frequency, &amplitudes, method))
        .map_err(describe)?;
    if !(result.linear_gain.is_finite() && result.threshold_amplitude.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "frequency {frequency}: the linear gain or the threshold θ/ω is not finite"
        )));
    }
    to_python(py, &result)
}
