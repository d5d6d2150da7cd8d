//! `dec.region` and `dec.design` for a chain (a dict or file with `segments`,
//! docs/multilink.md): `dec_stability::chain::{scan_chain_region, design_fastest}`, the
//! calls of `dec region --params chain.json --joint NAME` and `dec design --params
//! chain.json --fastest`, returning the CLI's JSON as Python objects.

use dec_model::chain::{Chain, ChainParams};
use dec_stability::chain::{
    bounds_from_texts, design_fastest, scan_chain_region, ChainRegionError, DesignOptions,
};
use dec_stability::GridAxis;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::output::to_python;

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

/// The chart over `joint`'s gains, as `dec region --params chain.json --joint` prints it.
pub fn region<'py>(
    py: Python<'py>,
    chain: &Chain,
    source: &str,
    joint: Option<&str>,
    (kp, kd): (GridAxis, GridAxis),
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
        .detach(|| scan_chain_region(chain, joint, kp, kd))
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
