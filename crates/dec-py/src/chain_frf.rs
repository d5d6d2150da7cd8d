//! The chain branches of `dec.frf` and `dec.fit` (docs/multilink.md §8, §10 and §13): the
//! library calls of `dec frf --params chain.json`
//! (`dec_stability::chain::require_chain_periodic_steady_state`, then
//! `dec_sim::chain_periodic::frf::chain_model_frf`: the closed form when every upper dead
//! band is 0, else the period map) and of `dec fit --params chain.json --frf ...`
//! (`dec_fit::chain::chain_dataset`, then `fit_chain`).

use dec_fit::chain::{chain_dataset, fit_chain, parse_chain_bounds, parse_chain_free};
use dec_fit::{FitError, SearchSettings};
use dec_model::cancel::Cancel;
use dec_model::chain::Chain;
use dec_signal::binning::Bin;
use dec_sim::chain_frf::ChainFrfError;
use dec_sim::chain_periodic::frf::{chain_model_frf, ChainPeriodicFrfError};
use dec_sim::chain_periodic::ChainPeriodicError;
use dec_sim::frf_request::ModelFrfRequest;
use dec_stability::chain::{require_chain_periodic_steady_state, ChainSteadyStateError};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::output::to_python;

/// `dec.frf` of a chain document's text (the request already checked, `bins` its bins).
pub fn frf<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    delay: Option<f64>,
    request: &ModelFrfRequest,
    bins: &[Bin],
) -> PyResult<Bound<'py, PyAny>> {
    let params = crate::chain_periodic::chain_params(text, source, delay)?;
    let chain = Chain::new(params).map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    py.detach(|| require_chain_periodic_steady_state(&chain))
        .map_err(|e| match e {
            ChainSteadyStateError::Analysis(e) if !e.is_input_error() => {
                PyRuntimeError::new_err(format!("stability analysis of {source}: {e}"))
            }
            other => PyValueError::new_err(format!("{source}: {other}")),
        })?;
    let nonlinear = chain.params().has_upper_dead_band();
    let frf = py
        .detach(|| chain_model_frf(&chain, request, bins, &Cancel::never()))
        .map_err(|e| match e {
            ChainPeriodicFrfError::Orbit {
                source: ChainPeriodicError::NotConverged { .. },
                ..
            }
            | ChainPeriodicFrfError::Frf(ChainFrfError::Frf(dec_sim::frf::FrfError::Singular {
                ..
            })) => PyRuntimeError::new_err(e.to_string()),
            other if !nonlinear => PyValueError::new_err(other.to_string()),
            other => PyValueError::new_err(format!("{source}: {other}")),
        })?;
    crate::frames::with_columns(&to_python(py, &frf)?)
}

/// `dec.fit` of a chain: `text` the chain document (the start values), `frf` one FRF
/// document or a list, `free` and `bounds` the CLI's texts.
pub fn fit<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    frf: &Bound<'py, PyAny>,
    free: Option<String>,
    bounds: Option<String>,
    search: SearchSettings,
) -> PyResult<Bound<'py, PyAny>> {
    let params = crate::chain_periodic::chain_params(text, source, None)?;
    Chain::new(params.clone()).map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    let free = parse_chain_free(free.as_deref().unwrap_or("kp,kd"), &params)
        .map_err(|e| PyValueError::new_err(format!("free: {e}")))?;
    let bounds = match bounds {
        Some(text) => parse_chain_bounds(&text, &params)
            .map_err(|e| PyValueError::new_err(format!("bounds: {e}")))?,
        None => Vec::new(),
    };
    let documents: Vec<Bound<'py, PyAny>> = match frf.cast::<PyList>() {
        Ok(list) => list.iter().collect(),
        Err(_) => vec![frf.clone()],
    };
    let mut files = Vec::with_capacity(documents.len());
    for (i, document) in documents.iter().enumerate() {
        let (text, from) = crate::input::document(document, "frf", "FRF")?;
        let name = match from {
            crate::input::Source::File(path) => path.display().to_string(),
            crate::input::Source::Object(_) => format!("frf[{i}]"),
        };
        files.push((name, text));
    }
    let data = chain_dataset(&files, &params).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let mut options = search.options(free);
    options.bounds = bounds;
    let report = py
        .detach(|| fit_chain(&data, &params, &options))
        .map_err(|e| match &e {
            FitError::Bounds { .. } => PyValueError::new_err(format!("bounds: {e}")),
            FitError::UnknownParameter { .. } | FitError::ParameterUnavailable { .. } => {
                PyValueError::new_err(format!("free: {e}"))
            }
            _ if e.is_bad_input() => PyValueError::new_err(e.to_string()),
            _ => PyRuntimeError::new_err(e.to_string()),
        })?;
    let result = to_python(py, &report)?;
    let fitted = to_python(py, &report.fit.fitted_params)?;
    result.cast::<PyDict>()?.set_item("params", fitted)?;
    Ok(result)
}
