//! The `dec` Python module: the DEC balance model's computations from Python.
//!
//! Every function calls the same library function as the matching `dec` command
//! (`dec_stability::analyse`, `place_poles`, `scan_region`, `check_robustness`,
//! `dec_sim::Simulation` with `output_columns`, `dec_sim::sweep`) and returns its serde
//! result converted to Python objects (the CLI's JSON keys and numbers), with NumPy
//! arrays for per-sample and per-grid-point data. The GIL is released while the
//! computation runs. Bad input raises `ValueError` with the CLI's message (naming the
//! field, with the Python argument in place of the flag); a failed computation raises
//! `RuntimeError`. Built by maturin as an abi3 wheel (CPython >= 3.9); see
//! `docs/python.md`.

mod analysis;
mod input;
mod output;
mod params;
mod simulation;

use pyo3::prelude::*;

/// The DEC (Disturbance Estimate and Compensation) balance model: stability reports,
/// simulations, gain sweeps, gain design, stability regions and robustness, computed
/// by the Rust library behind the ``dec`` command-line tool (same keys, same numbers).
///
/// Units are SI throughout: kg, m, s, rad, N·m. ``params`` is ``None`` (the human
/// preset), a ``dec.Params``, a dict in the parameter file's layout or a path.
#[pymodule]
#[pyo3(name = "dec")]
fn dec_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<params::PyParams>()?;
    m.add_function(wrap_pyfunction!(analysis::stability, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::design, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::region, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::robust, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::frequency_response, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::sweep, m)?)?;
    Ok(())
}
