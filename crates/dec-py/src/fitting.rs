//! `dec.fit` and `dec.noise`: the library calls of the CLI's `fit` and `noise` commands
//! (`dec_fit::fit` or `dec_fit::ic::fit_ic` on `Dataset::from_files`, `dec_sim::noise::NoiseRequest::study` then
//! `NoiseStudy::run`), with the GIL released while they run.

use dec_fit::ic::{fit_ic, parse_ic_bounds, parse_ic_free, IcParameter, IcParams};
use dec_fit::{
    default_dec_free, fit as run_fit, parse_bounds, parse_free, Dataset, FitError, FrfFile,
    Weighting,
};
use dec_sim::noise::{NoiseRequest, NoiseRequestError, Spectrum, DEFAULT_MAX_STEPS};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::input;
use crate::number::{optional, Arg};
use crate::output::to_python;
use crate::params::PyParams;

/// A comma-separated list from a string or a list of strings.
pub(crate) fn names(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<String> {
    if obj.is_instance_of::<PyString>() {
        return obj.extract();
    }
    let items: Vec<String> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{field}: give a string \"kp,kd\" or a list of names"
        ))
    })?;
    Ok(items.join(","))
}

/// `bounds` as the CLI's text: a string `kp=-3000:0,...` or a dict `{"kp": (lo, hi)}`.
pub(crate) fn bounds_text(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if obj.is_instance_of::<PyString>() {
        return obj.extract();
    }
    let Ok(dict) = obj.cast::<PyDict>() else {
        return Err(PyValueError::new_err(
            "bounds: give a string \"kp=-3000:0\" or a dict {\"kp\": (low, high)}",
        ));
    };
    let mut items = Vec::new();
    for (name, pair) in dict.iter() {
        let name: String = name.extract()?;
        let (low, high): (f64, f64) = pair.extract().map_err(|_| {
            PyValueError::new_err(format!("bounds[{name:?}]: expected (low, high)"))
        })?;
        // `{:?}` prints the shortest text that reads back as the same float.
        items.push(format!("{name}={low:?}:{high:?}"));
    }
    Ok(items.join(","))
}

/// Fits the DEC's (or the independent-channel model's) free parameters to measured FRFs,
/// jointly over amplitudes, as ``dec fit`` prints it.
///
/// ``frf`` is one FRF document or a list of them: each a path to, or a dict of, the JSON
/// of ``dec frf`` / ``dec frf --measured`` (what ``dec.frf`` returns). ``model`` is
/// ``"dec"`` or ``"ic"`` (Peterka's independent-channel model, ``dec fit --model ic``).
/// ``params`` gives the start values (the parameters not free keep them): for the DEC a
/// ``dec.Params``, dict or path (default the human preset); for ``"ic"`` a dict or path in
/// the layout ``{"model": "independent_channel", "body", "weights", "controller",
/// "passive"}`` (default ``params/ic-peterka.json``). ``free`` names the fitted parameters
/// (``"kp,kd,delay"`` or a list). DEC: ``kp`` N·m/rad, ``kd`` N·m·s/rad, ``delay`` s,
/// ``dead_band`` rad/s, ``leak_rate`` 1/s, ``fraction``, ``gain``, ``stiffness``,
/// ``damping``, ``inertia``, ``mass``, ``com_height`` (default
/// ``kp,kd,delay,dead_band,leak_rate,fraction``). ``"ic"``: ``wp``, ``kp``, ``kd``,
/// ``ki`` N·m/(rad·s), ``delay``, ``stiffness``, ``damping`` (default all);
/// ``per_amplitude`` (``"ic"`` only) names free parameters with one value per amplitude
/// (``"wp"``: sensory reweighting; reported as ``wp[0]``, ``wp[1]``, ...). ``bounds``
/// replaces default bounds (``"kp=-3000:0"`` or ``{"kp": (-3000, 0)}``). ``weight`` is
/// ``"coherence"`` (γ²/(1 − γ²)) or ``"none"``. The search draws Latin-hypercube batches
/// seeded by ``seed`` (the first of ``starts`` points) until ``confirmations`` starts
/// reached the best cost or ``max_starts`` ran; ``"global_optimum"`` is ``"confirmed"``
/// (enough starts reached the best cost, they agree within the intervals, no direction is
/// flat, and the cost is at the data's noise: docs/fitting.md) or ``"not_confirmed"``
/// (then every interval carries ``"ci95_flag"`` and ``"not_confirmed_reasons"`` says why).
///
/// A chain (``params`` a dict or file with ``segments``, docs/multilink.md §13) is fitted
/// as ``dec fit --params chain.json --frf ...``: ``frf`` holds the FRFs of several
/// outputs (what ``dec.frf`` of a chain or ``dec frf --measured --columns t,tilt,A,B``
/// gives), ``free`` names ``kp[JOINT]``, ``kd[JOINT]``, ``fraction[JOINT]`` (``kp``,
/// ``kd``, ``fraction`` alone: every joint) and ``delay`` (default ``"kp,kd"``), ``bounds``
/// as for the DEC (``{"kp[hip]": (-80, 0)}``). The model is the chain's linear regime
/// (every upper dead band set to 0). The dict is the CLI's report (the DEC fit's keys and
/// ``outputs``, ``dead_bands_set_to_zero``, ``fitted_regime``, ``identifiable``) plus
/// ``"params"``, the fitted chain file as a dict.
///
/// Returns the CLI's JSON as a dict: ``model``, ``parameters`` (per free parameter its
/// estimate, standard error and 95% intervals), ``correlation``, ``cost``,
/// ``global_optimum``, ``not_confirmed_reasons``, ``starts``, ``local_optima``,
/// ``amplitudes`` (per-bin residuals) and
/// ``warnings``, plus ``"params"``: the fitted parameters (what ``--write-params``
/// writes): a ``dec.Params`` for the DEC; for ``"ic"`` the parameter file as a dict, or a
/// list of them, one per amplitude, with ``per_amplitude``.
#[pyfunction]
#[pyo3(signature = (frf, params=None, *, free=None, model="dec", per_amplitude=None, bounds=None, weight="coherence", starts=Arg::new(32), max_starts=Arg::new(dec_fit::DEFAULT_MAX_STARTS), confirmations=Arg::new(dec_fit::DEFAULT_CONFIRMATIONS), seed=Arg::new(1)), text_signature = "(frf, params=None, *, free=None, model='dec', per_amplitude=None, bounds=None, weight='coherence', starts=32, max_starts=2048, confirmations=5, seed=1)")]
#[allow(clippy::too_many_arguments)]
pub fn fit<'py>(
    py: Python<'py>,
    frf: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyAny>>,
    free: Option<&Bound<'py, PyAny>>,
    model: &str,
    per_amplitude: Option<&Bound<'py, PyAny>>,
    bounds: Option<&Bound<'py, PyAny>>,
    weight: &str,
    starts: Arg<usize>,
    max_starts: Arg<usize>,
    confirmations: Arg<usize>,
    seed: Arg<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let search = search_settings(weight, starts, max_starts, confirmations, seed)?;
    let free = free.filter(|f| !f.is_none());
    let bounds = match bounds.filter(|b| !b.is_none()) {
        Some(obj) => Some(bounds_text(obj)?),
        None => None,
    };
    let per_amplitude = per_amplitude.filter(|p| !p.is_none());
    // A chain's start values: the chain fit (`dec fit --params chain.json --frf ...`).
    if let Some(obj) = params.filter(|p| !p.is_none() && !p.is_instance_of::<PyParams>()) {
        let (text, from) = input::document(obj, "params", "parameter")?;
        if dec_model::chain::is_chain_document(&text) {
            if model != "dec" {
                return Err(PyValueError::new_err(format!(
                    "model {model:?}: a chain is fitted as the DEC's modules (model=\"dec\")"
                )));
            }
            if per_amplitude.is_some() {
                return Err(PyValueError::new_err(
                    "per_amplitude: only with model=\"ic\" (a chain's parameters are shared by every amplitude)",
                ));
            }
            let free = free.map(|f| names(f, "free")).transpose()?;
            return crate::chain_frf::fit(py, &text, &from.name(), frf, free, bounds, search);
        }
    }
    match model {
        "dec" => {
            if per_amplitude.is_some() {
                return Err(PyValueError::new_err(
                    "per_amplitude: only with model=\"ic\" (the DEC's parameters are shared by every amplitude)",
                ));
            }
            let free = free
                .map(|f| {
                    parse_free(&names(f, "free")?)
                        .map_err(|e| PyValueError::new_err(format!("free: {e}")))
                })
                .transpose()?;
            let bounds = match &bounds {
                Some(text) => {
                    parse_bounds(text).map_err(|e| PyValueError::new_err(format!("bounds: {e}")))?
                }
                None => Vec::new(),
            };
            let (start, source) = input::params(params)?;
            let data = dataset(frf)?;
            let mut options = search.options(free.unwrap_or_else(|| default_dec_free(&start)));
            options.bounds = bounds;
            let report = py
                .detach(|| run_fit(&data, &start, &options))
                .map_err(|e| fit_error(&e, &source))?;
            let result = to_python(py, &report)?;
            let fitted = Bound::new(
                py,
                PyParams {
                    inner: report.fitted_params.clone(),
                },
            )?;
            result.cast::<PyDict>()?.set_item("params", fitted)?;
            Ok(result)
        }
        "ic" => {
            let free = match free {
                Some(f) => parse_ic_free(&names(f, "free")?)
                    .map_err(|e| PyValueError::new_err(format!("free: {e}")))?,
                None => IcParameter::ALL.to_vec(),
            };
            let per_amplitude = match per_amplitude {
                Some(p) => parse_ic_free(&names(p, "per_amplitude")?)
                    .map_err(|e| PyValueError::new_err(format!("per_amplitude: {e}")))?,
                None => Vec::new(),
            };
            let mut options = search.options(free);
            if let Some(text) = &bounds {
                options.bounds = parse_ic_bounds(text)
                    .map_err(|e| PyValueError::new_err(format!("bounds: {e}")))?;
            }
            let (start, source) = ic_params(params)?;
            let data = dataset(frf)?;
            let report = py
                .detach(|| fit_ic(&data, &start, &options, &per_amplitude))
                .map_err(|e| match &e {
                    FitError::PerAmplitude { .. } => {
                        PyValueError::new_err(format!("per_amplitude: {e}"))
                    }
                    _ => fit_error(&e, &source),
                })?;
            let result = to_python(py, &report)?;
            let fitted = if per_amplitude.is_empty() {
                match report.fitted_params.first() {
                    Some(p) => to_python(py, p)?,
                    None => py.None().into_bound(py),
                }
            } else {
                to_python(py, &report.fitted_params)?
            };
            result.cast::<PyDict>()?.set_item("params", fitted)?;
            Ok(result)
        }
        other => Err(PyValueError::new_err(format!(
            "model {other:?}: expected \"dec\" or \"ic\""
        ))),
    }
}

/// The search arguments every model shares, checked: [`dec_fit::SearchSettings`] from
/// ``weight``, ``starts``, ``max_starts``, ``confirmations`` and ``seed``.
pub(crate) fn search_settings(
    weight: &str,
    starts: Arg<usize>,
    max_starts: Arg<usize>,
    confirmations: Arg<usize>,
    seed: Arg<u64>,
) -> PyResult<dec_fit::SearchSettings> {
    let weighting = match weight {
        "coherence" => Weighting::Coherence,
        "none" => Weighting::None,
        other => {
            return Err(PyValueError::new_err(format!(
                "weight {other:?}: expected \"coherence\" or \"none\""
            )))
        }
    };
    Ok(dec_fit::SearchSettings {
        weighting,
        starts: starts.get("starts")?,
        max_starts: max_starts.get("max_starts")?,
        confirmations: confirmations.get("confirmations")?,
        seed: seed.get("seed")?,
    })
}

/// The dataset of `frf` (one document or a list of them).
pub(crate) fn dataset(frf: &Bound<'_, PyAny>) -> PyResult<Dataset> {
    let documents: Vec<Bound<'_, PyAny>> = match frf.cast::<PyList>() {
        Ok(list) => list.iter().collect(),
        Err(_) => vec![frf.clone()],
    };
    let mut files = Vec::with_capacity(documents.len());
    for (i, document) in documents.iter().enumerate() {
        let (text, from) = input::document(document, "frf", "FRF")?;
        let name = match from {
            input::Source::File(path) => path.display().to_string(),
            input::Source::Object(_) => format!("frf[{i}]"),
        };
        let file = FrfFile::from_json_str(&text)
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
        files.push((name, file));
    }
    Dataset::from_files(&files).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// An independent-channel parameter file from `None` (the preset), a dict or a path,
/// named `argument` in errors.
pub(crate) fn ic_params_named(
    obj: Option<&Bound<'_, PyAny>>,
    argument: &'static str,
) -> PyResult<(IcParams, String)> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok((
            IcParams::peterka(),
            "the independent-channel preset".to_string(),
        ));
    };
    let (text, source) = input::document(obj, argument, "parameter")?;
    let name = source.name();
    let params = IcParams::from_json_str(&text)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    Ok((params, name))
}

fn ic_params(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(IcParams, String)> {
    ic_params_named(obj, "params")
}

/// A fit's error as a Python exception (`source` names the start parameters).
pub(crate) fn fit_error(e: &FitError, source: &str) -> PyErr {
    match e {
        FitError::Params(_) => PyValueError::new_err(format!("{source}: {e}")),
        FitError::Bounds { .. } => PyValueError::new_err(format!("bounds: {e}")),
        FitError::UnknownParameter { .. } | FitError::ParameterUnavailable { .. } => {
            PyValueError::new_err(format!("free: {e}"))
        }
        _ if e.is_bad_input() => PyValueError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Sway statistics under vestibular (and motor) noise for a list of dead bands, as
/// ``dec noise --format json`` prints it: Monte Carlo means with 95% intervals over
/// ``runs`` runs beside the Lyapunov / statistical-linearisation prediction.
///
/// ``scenario`` (a dict or the path of a scenario file) needs a ``noise`` object:
/// ``{"vestibular": {"sd": rad/s, "correlation_time": s}, "motor": {"sd": N·m,
/// "correlation_time": s}, "seed": N}``. ``duration`` (s, default the scenario's
/// ``t_end``) is recorded per run after ``burn_in`` (s); ``dead_band`` is a list of θ
/// values in rad/s (default the parameters'); ``seed`` and ``dt`` (s) override the
/// scenario's; PSDs by Welch's method with segments of at most ``psd_segment`` s up to
/// ``psd_max_frequency`` Hz. Studies of more than ``max_steps`` steps are refused.
///
/// ``params`` may be a chain (a dict or file with ``segments``, as for ``dec noise
/// --params chain.json``): every module's sensed rate carries its own vestibular noise and
/// every joint torque its own motor noise, each ``dead_band`` value replaces every
/// module's dead band, and each result holds the chain's ``dead_bands`` and
/// ``describing_gains`` per module and its statistics under ``outputs``, one entry per
/// segment name and ``com`` (the whole-body COM angle), each with the fields below.
///
/// Returns the CLI's JSON as a dict: per dead band ``rms_sway`` (rad),
/// ``mean_abs_sway_velocity`` (rad/s), ``sway_path_per_second`` (rad/s),
/// ``mean_square_sway`` (rad²), each with ``mean`` and 95% bounds, the PSD (rad²/Hz) and
/// the ``prediction``; every list of numbers (the ``frequencies``, the spectra) is a
/// float64 NumPy array (NaN where the JSON has null). Raises ``ValueError`` naming the field at fault.
#[pyfunction]
#[pyo3(signature = (params=None, scenario=None, *, runs=Arg::new(200), duration=None, burn_in=0.0, dead_band=None, seed=None, dt=None, psd_segment=40.0, psd_max_frequency=5.0, max_steps=Arg::new(DEFAULT_MAX_STEPS)), text_signature = "(params=None, scenario=None, *, runs=200, duration=None, burn_in=0.0, dead_band=None, seed=None, dt=None, psd_segment=40.0, psd_max_frequency=5.0, max_steps=2000000000)")]
#[allow(clippy::too_many_arguments)]
pub fn noise<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    runs: Arg<u64>,
    duration: Option<f64>,
    burn_in: f64,
    dead_band: Option<Vec<f64>>,
    seed: Option<Arg<u64>>,
    dt: Option<f64>,
    psd_segment: f64,
    psd_max_frequency: f64,
    max_steps: Arg<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let (runs, max_steps) = (runs.get("runs")?, max_steps.get("max_steps")?);
    let seed = optional(seed, "seed")?;
    let (params, params_name) = input::params_or_chain(params)?;
    let Some(scenario) = scenario.filter(|s| !s.is_none()) else {
        return Err(PyValueError::new_err(
            "scenario: required (a dict or a path with a \"noise\" object)",
        ));
    };
    let request = NoiseRequest {
        runs,
        duration,
        burn_in,
        dead_bands: dead_band,
        seed,
        dt,
        spectrum: Spectrum {
            segment_duration: psd_segment,
            max_frequency: psd_max_frequency,
        },
        max_steps,
    };
    let params = match params {
        input::ParamsOrChain::Single(p) => p,
        input::ParamsOrChain::Chain(text) => {
            return chain_noise(py, &text, &params_name, scenario, &request);
        }
    };
    let model = dec_model::Model::new(params).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let (scenario, name) = input::scenario(scenario)?;
    let study = request
        .study(&scenario, model.params())
        .map_err(|e| match e {
            NoiseRequestError::TooManySteps { .. } => PyValueError::new_err(e.to_string()),
            other => PyValueError::new_err(format!("{name}: {other}")),
        })?;
    let report = py
        .detach(|| study.run(model.params()))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    crate::frames::numeric_arrays(&to_python(py, &report)?)
}

/// [`noise`] for a chain (a document with `segments`): `dec noise --params chain.json`.
fn chain_noise<'py>(
    py: Python<'py>,
    text: &str,
    params_name: &str,
    scenario: &Bound<'py, PyAny>,
    request: &NoiseRequest,
) -> PyResult<Bound<'py, PyAny>> {
    let params = dec_model::chain::ChainParams::from_json_str(text)
        .map_err(|e| PyValueError::new_err(format!("{params_name}: {e}")))?;
    let (text, source) = input::document(scenario, "scenario", "scenario")?;
    let name = source.name();
    let base = match &source {
        input::Source::File(path) => path
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default(),
        input::Source::Object(_) => std::path::PathBuf::from("."),
    };
    let document = dec_sim::chain_noise::parse_chain_noise_scenario_document(&text, &base)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    let noise = document.noise;
    let scenario = document
        .scenario
        .into_scenario()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let study = request
        .chain_study(&scenario, noise.as_ref(), &params)
        .map_err(|e| match e {
            NoiseRequestError::TooManySteps { .. } => PyValueError::new_err(e.to_string()),
            other => PyValueError::new_err(format!("{name}: {other}")),
        })?;
    let report = py
        .detach(|| study.run(&params))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    crate::frames::numeric_arrays(&to_python(py, &report)?)
}
