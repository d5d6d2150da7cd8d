//! `dec.simulate` for a chain (a dict or file with `segments`, docs/multilink.md): the
//! call of `dec simulate --params chain.json --scenario S.json`
//! (`dec_sim::chain_sim`), returning the CLI's columns as NumPy arrays.

use std::path::PathBuf;

use dec_model::chain::ChainParams;
use dec_sim::chain_sim::{
    chain_column_values, chain_columns, parse_chain_scenario_document, ChainSimError,
};
use dec_sim::SimError;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::input::{document, Source};

/// What `dec.simulate` passes on for a chain.
pub struct ChainCall<'a, 'py> {
    pub text: &'a str,
    pub source: &'a str,
    pub scenario: Option<&'a Bound<'py, PyAny>>,
    pub t_end: Option<f64>,
    pub dt: Option<f64>,
    pub delay: Option<f64>,
    pub max_steps: u64,
}

enum RunError {
    Sim(ChainSimError),
    NotFinite { column: String, time: f64 },
}

pub fn simulate<'py>(py: Python<'py>, call: ChainCall<'_, 'py>) -> PyResult<Bound<'py, PyAny>> {
    let mut params = ChainParams::from_json_str(call.text)
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", call.source)))?;
    if let Some(delay) = call.delay {
        params = params
            .with_delay(delay)
            .map_err(|e| PyValueError::new_err(format!("delay: {e}")))?;
    }
    let Some(obj) = call.scenario else {
        return Err(PyValueError::new_err(
            "scenario: a chain needs a scenario (the paper's conditions are for the single link)",
        ));
    };
    let (text, source) = document(obj, "scenario", "scenario")?;
    let name = source.name();
    let base = match &source {
        Source::File(path) => path
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default(),
        Source::Object(_) => PathBuf::from("."),
    };
    let document = parse_chain_scenario_document(&text, &base)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    let mut scenario = document
        .into_scenario()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    if let Some(t_end) = call.t_end {
        scenario.t_end = t_end;
    }
    if let Some(dt) = call.dt {
        scenario.dt = dt;
    }
    let names = chain_columns(&params).0;
    let result = py.detach(|| -> Result<Vec<Vec<f64>>, RunError> {
        let mut run = scenario
            .simulation(&params, call.max_steps)
            .map_err(RunError::Sim)?;
        let capacity = run.size_hint().0;
        let mut columns: Vec<Vec<f64>> =
            names.iter().map(|_| Vec::with_capacity(capacity)).collect();
        while let Some(row) = run.next() {
            let values = chain_column_values(&run, &row);
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(RunError::NotFinite {
                    column: names[i].clone(),
                    time: values[0],
                });
            }
            for (c, v) in columns.iter_mut().zip(values) {
                c.push(v);
            }
        }
        Ok(columns)
    });
    let columns = result.map_err(|e| match e {
        RunError::Sim(ChainSimError::Scenario(e @ SimError::TooManySteps { .. })) => {
            PyValueError::new_err(format!(
                "{e}; raise the limit with max_steps if this is intended"
            ))
        }
        RunError::Sim(e @ ChainSimError::Chain(_)) => {
            PyValueError::new_err(format!("{}: {e}", call.source))
        }
        RunError::Sim(e) => PyValueError::new_err(format!("{name}: {e}")),
        RunError::NotFinite { column, time } => PyRuntimeError::new_err(format!(
            "{column} is no longer finite at t = {time} s: the chain is unstable or the input \
             too large for this run"
        )),
    })?;
    let out = PyDict::new(py);
    for (name, column) in names.iter().zip(columns) {
        out.set_item(name, column.into_pyarray(py))?;
    }
    Ok(out.into_any())
}
