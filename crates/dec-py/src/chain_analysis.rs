//! `dec.region` and `dec.design` for a chain (a dict or file with `segments`,
//! docs/multilink.md): `dec_stability::chain::{scan_chain_region_with, design_fastest}`, the
//! calls of `dec region --params chain.json --joint NAME` and `dec design --params
//! chain.json --fastest`, returning the CLI's JSON as Python objects.

use dec_model::cancel::Cancel;
use dec_model::chain::{Chain, ChainParams};
use dec_stability::chain::{
    bounds_from_texts, design_fastest, scan_chain_region_with, ChainRegionError,
    ChainRegionOptions, DesignOptions, MAX_CHAIN_REGION_PIECES,
};
use dec_stability::GridAxis;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBool;

use crate::number::Arg;
use crate::output::to_python;

/// An optional whole-number argument `name` (`None` when not given): a bool is refused
/// (`True` is not a count), a value out of `u64` or of the wrong type raises naming it.
pub fn whole_number(value: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<u64>> {
    let Some(value) = value else {
        return Ok(None);
    };
    if value.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a whole number, got a value of type bool"
        )));
    }
    value.extract::<Arg<u64>>()?.get(name).map(Some)
}

/// The options of `dec region --params chain.json [--verdict-only] [--max-pieces N]`:
/// `max_pieces` within 1..=[`MAX_CHAIN_REGION_PIECES`], that cap when not given.
pub fn region_options(verdict_only: bool, max_pieces: Option<u64>) -> PyResult<ChainRegionOptions> {
    let max_pieces = match max_pieces {
        None => MAX_CHAIN_REGION_PIECES,
        Some(n) if (1..=MAX_CHAIN_REGION_PIECES).contains(&n) => n,
        Some(n) => {
            return Err(PyValueError::new_err(format!(
                "max_pieces: {n} is outside 1..={MAX_CHAIN_REGION_PIECES}"
            )))
        }
    };
    Ok(ChainRegionOptions {
        verdict_only,
        max_pieces: Some(max_pieces),
        ..ChainRegionOptions::default()
    })
}

/// The chain of the document `text` (from `source`), every module's delay replaced by
/// `delay` when given.
pub fn chain_of(text: &str, source: &str, delay: Option<f64>) -> PyResult<Chain> {
    let mut params = ChainParams::from_json_str(text)
        .map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    if let Some(delay) = delay {
        params = params
            .with_delay(delay)
            .map_err(|e| PyValueError::new_err(format!("delay: {e}")))?;
    }
    Chain::new(params).map_err(|e| PyValueError::new_err(format!("{source}: {e}")))
}

/// The chart over `joint`'s gains under `options`, as `dec region --params chain.json
/// --joint` prints it.
pub fn region<'py>(
    py: Python<'py>,
    chain: &Chain,
    source: &str,
    joint: Option<&str>,
    (kp, kd): (GridAxis, GridAxis),
    options: &ChainRegionOptions,
) -> PyResult<Bound<'py, PyAny>> {
    let names: Vec<&str> = chain
        .params()
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    let Some(joint) = joint else {
        return Err(PyValueError::new_err(format!(
            "joint: a chain needs the joint whose gains to chart; the joints are {}",
            names.join(", ")
        )));
    };
    let chart = py
        .detach(|| scan_chain_region_with(chain, joint, kp, kd, options, &Cancel::never()))
        .map_err(|e| match &e {
            ChainRegionError::UnknownJoint { .. } => PyValueError::new_err(format!("joint: {e}")),
            ChainRegionError::TooLarge { .. } | ChainRegionError::Corner { .. } => {
                PyValueError::new_err(format!("kp, kd: {e}"))
            }
            _ if e.is_input_error() => PyValueError::new_err(format!("{source}: {e}")),
            _ => PyRuntimeError::new_err(format!("stability chart of {source}: {e}")),
        })?;
    to_python(py, &chart)
}

/// The fastest certified design, as `dec design --params chain.json --fastest` prints it.
pub fn design<'py>(
    py: Python<'py>,
    chain: &Chain,
    source: &str,
    (seed, restarts, evaluations): (Option<u64>, Option<usize>, Option<usize>),
    boxes: &[String],
) -> PyResult<Bound<'py, PyAny>> {
    let defaults = DesignOptions::default();
    let texts: Vec<&str> = boxes.iter().map(String::as_str).collect();
    let bounds = if texts.is_empty() {
        None
    } else {
        Some(bounds_from_texts(chain, &texts).map_err(|e| PyValueError::new_err(e.to_string()))?)
    };
    let options = DesignOptions {
        bounds,
        seed: seed.unwrap_or(defaults.seed),
        restarts: restarts.unwrap_or(defaults.restarts),
        evaluations: evaluations.unwrap_or(defaults.evaluations),
    };
    let designed = py.detach(|| design_fastest(chain, &options)).map_err(|e| {
        if e.is_input_error() {
            PyValueError::new_err(format!("{source}: {e}"))
        } else {
            PyRuntimeError::new_err(format!("design for {source}: {e}"))
        }
    })?;
    to_python(py, &designed)
}
