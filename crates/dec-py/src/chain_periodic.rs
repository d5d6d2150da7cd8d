//! The chain's period map from Python (docs/multilink.md §10–11): `dec.limit_cycle` and the
//! chain branch of `dec.sweep`, the calls of `dec limit-cycle` and `dec sweep --params
//! chain.json` (`dec_sim::chain_limit_cycle`, `dec_sim::chain_periodic::sweep`).

use dec_model::chain::ChainParams;
use dec_sim::chain_limit_cycle::{chain_limit_cycle, LimitCycleError, LimitCycleOptions};
use dec_sim::chain_periodic::sweep::{chain_sweep, ChainSweepError};
use dec_sim::chain_periodic::{ChainPeriodicError, DEFAULT_GRID_STEP};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::number::{optional, Arg};

/// The chain of a chain document's text, every delay replaced by `delay` when given.
fn chain_params(text: &str, source: &str, delay: Option<f64>) -> PyResult<ChainParams> {
    let mut params = ChainParams::from_json_str(text)
        .map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    if let Some(delay) = delay {
        params = params
            .with_delay(delay)
            .map_err(|e| PyValueError::new_err(format!("delay: {e}")))?;
    }
    Ok(params)
}

/// A chain's self-sustained sway oscillation with no input, as ``dec limit-cycle``
/// reports it (docs/multilink.md, "Limit cycles").
///
/// ``params`` is a chain: a dict in the chain file's layout (with ``segments``) or a path.
/// ``delay`` (s) replaces every module's delay; ``grid_step`` (s) bounds the shooting's
/// grid step; ``perturbation`` (rad) is the legs' initial lean of the settling simulation
/// and ``settle`` (s) its length.
///
/// Returns the CLI's JSON as a dict: ``segments``, ``delays``, ``dead_bands``, ``cycle``
/// (``None`` when none is found; else its ``period`` in s, ``frequency_hz``, ``sway`` per
/// segment and the COM, ``sensed_rate_amplitude``, ``floquet_multipliers`` with the
/// ``trivial`` one named, ``trivial_residual``, ``largest_nontrivial``, ``stable``,
/// ``convergence`` and ``start``), ``no_cycle`` (the typed reason when there is no cycle),
/// ``describing_function`` (its ``predictions``) and ``method``. Raises ``ValueError``
/// for a parameter set that is not a chain or a bad option, naming it.
#[pyfunction]
#[pyo3(signature = (params, *, delay=None, grid_step=DEFAULT_GRID_STEP, perturbation=dec_sim::chain_limit_cycle::DEFAULT_PERTURBATION, settle=dec_sim::chain_limit_cycle::DEFAULT_SETTLE), text_signature = "(params, *, delay=None, grid_step=0.001, perturbation=0.001, settle=60.0)")]
pub fn limit_cycle<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    delay: Option<Arg<f64>>,
    grid_step: f64,
    perturbation: f64,
    settle: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let delay = optional(delay, "delay")?;
    let (text, source) = crate::input::document(params, "params", "parameter")?;
    let name = source.name();
    if !dec_model::chain::is_chain_document(&text) {
        return Err(PyValueError::new_err(format!(
            "params: {name} is not a chain (no `segments`): limit cycles are computed for a chain"
        )));
    }
    let params = chain_params(&text, &name, delay)?;
    let options = LimitCycleOptions {
        grid_step,
        perturbation,
        settle,
    };
    let report = py
        .detach(|| chain_limit_cycle(&params, &options))
        .map_err(|e| match e {
            LimitCycleError::Option { field, message } => {
                PyValueError::new_err(format!("{field}: {message}"))
            }
            other => PyValueError::new_err(format!("{name}: {other}")),
        })?;
    crate::output::to_python(py, &report)
}

/// `dec.sweep` of a chain: the period map's sweep at `frequency` over `amplitudes`.
pub fn sweep<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    frequency: f64,
    amplitudes: &[f64],
    delay: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let params = chain_params(text, source, delay)?;
    let sweep = py
        .detach(|| chain_sweep(&params, frequency, amplitudes, DEFAULT_GRID_STEP))
        .map_err(|e| match e {
            ChainSweepError::Orbit {
                source: ChainPeriodicError::NotConverged { .. },
                ..
            } => PyRuntimeError::new_err(e.to_string()),
            ChainSweepError::Input(m) => PyValueError::new_err(m),
            other => PyValueError::new_err(format!("{source}: {other}")),
        })?;
    crate::output::to_python(py, &sweep)
}
