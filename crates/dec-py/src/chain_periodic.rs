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
pub(crate) fn chain_params(text: &str, source: &str, delay: Option<f64>) -> PyResult<ChainParams> {
    let mut params = ChainParams::from_json_str(text)
        .map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    if let Some(delay) = delay {
        params = params
            .with_delay(delay)
            .map_err(|e| PyValueError::new_err(format!("delay: {e}")))?;
    }
    Ok(params)
}

/// A chain's self-sustained sway oscillations with no input, stable and unstable, as
/// ``dec limit-cycle`` reports them (docs/multilink.md, "Limit cycles").
///
/// ``params`` is a chain: a dict in the chain file's layout (with ``segments``) or a path.
/// ``delay`` (s) replaces every module's delay; ``grid_step`` (s) bounds the shooting's
/// grid step; ``perturbation`` (rad) is the legs' initial lean of the settling simulation
/// and ``settle`` (s) its length. The shooting starts from that simulation (which can only
/// reach an attracting cycle) and from every describing-function prediction (which also
/// reaches unstable ones).
///
/// Returns the CLI's JSON as a dict: ``segments``, ``delays``, ``dead_bands``, ``cycle``
/// (the cycle the small lean settles on, ``None`` when there is none; else its ``period``
/// in s, ``frequency_hz``, ``sway`` per segment and the COM, ``sensed_rate_amplitude``,
/// ``floquet_multipliers`` with the ``trivial`` one named, ``trivial_residual``,
/// ``trivial_alignment``, ``largest_nontrivial``, ``unstable_multipliers``, ``stable``,
/// ``stability``, ``convergence`` and ``start``), ``no_cycle`` (why the settling run gave
/// none), ``cycles`` (every distinct cycle found, with the same fields, the seeds it was
/// ``found_from`` and its describing-function ``prediction``), ``seeds`` (per seed the
/// index of its ``cycle`` or its ``failure``), ``describing_function`` (its
/// ``predictions``: ``omega``, ``period``, per upper joint the ``gain`` N(a) and the
/// ``sensed_rate_amplitude``, the ``sway`` and the balance's ``residual``) and ``method``.
/// Raises ``ValueError`` for a parameter set that is not a chain or a bad option, naming
/// it.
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
