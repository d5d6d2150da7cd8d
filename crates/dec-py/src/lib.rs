//! The `dec` Python module: the DEC balance model's computations from Python.
//!
//! Every function calls the same library function as the matching `dec` command
//! (`dec_stability::analyse_delayed`, `place_poles`, `scan_region`, `check_robustness`,
//! `dec_sim::ModelPropagator` with `output_columns`, `dec_sim::sweep`,
//! `dec_signal::stimulus::generate`, `dec_sim::frf_request::model_frf`,
//! `dec_signal::measured_request::measured_report`, `dec_sim::bode_report`, `dec_fit::fit`, `dec_fit::ic::fit_ic`, `dec_fit::compare`,
//! `dec_sim::noise::NoiseRequest::study`, `dec_reproduce::run`) and returns its serde
//! result converted to Python objects (the CLI's JSON keys and numbers), with NumPy
//! arrays for per-sample and per-grid-point data. The GIL is released while the
//! computation runs. Bad input raises `ValueError` with the CLI's message (naming the
//! field, with the Python argument in place of the flag); a failed computation raises
//! `RuntimeError`. Built by maturin as an abi3 wheel (CPython >= 3.9); see
//! `docs/python.md`.

mod analysis;
mod chain_analysis;
mod chain_frf;
mod chain_periodic;
mod chain_simulation;
mod compare;
mod fitting;
mod frames;
mod group;
mod human_like;
mod input;
mod likeness;
mod number;
mod output;
mod params;
mod reproduce;
mod signal;
mod simulation;

use pyo3::prelude::*;

/// The DEC (Disturbance Estimate and Compensation) balance model: stability reports,
/// simulations, gain sweeps, gain design, stability regions, robustness, tilt stimuli,
/// frequency responses (model and measured), Bode tables, model fits, noise studies and the
/// paper's reproduction, computed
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
    m.add_function(wrap_pyfunction!(chain_periodic::limit_cycle, m)?)?;
    m.add_function(wrap_pyfunction!(signal::stimulus, m)?)?;
    m.add_function(wrap_pyfunction!(signal::frf, m)?)?;
    m.add_function(wrap_pyfunction!(signal::bode, m)?)?;
    m.add_function(wrap_pyfunction!(fitting::fit, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(fitting::noise, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(likeness::likeness, m)?)?;
    m.add_function(wrap_pyfunction!(likeness::build_reference, m)?)?;
    m.add_function(wrap_pyfunction!(group::group, m)?)?;
    m.add_function(wrap_pyfunction!(human_like::most_human_like, m)?)?;
    Ok(())
}
