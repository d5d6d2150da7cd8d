//! `dec.stability`, `dec.design`, `dec.region`, `dec.robust` and
//! `dec.frequency_response`: the `dec-stability` / `dec-model` calls of the CLI's
//! `stability`, `design`, `region` and `robust` commands, with the GIL released while
//! they run.

use dec_model::Model;
use dec_stability::delay::{
    analyse_delayed, fastest_design, place_delayed, scan_delay_region, DelayChart, DelayError,
};
use dec_stability::{
    check_robustness, place_poles, scan_region, DesignError, DesignOptions, Gains, GridAxis,
    PoleRequest, RegionError, RegionMap, RobustError, RootCount, Uncertainty, Verdict,
};
use num_complex::Complex64;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::input;
use crate::number::{optional, Arg};
use crate::output::to_python;
use crate::params::PyParams;

/// The stability report of the DEC model, as ``dec stability`` prints it.
///
/// ``params`` is ``None`` (the human preset), a ``dec.Params``, a dict in the parameter
/// file's layout or the path of a parameter file (JSON, SI units). ``delay`` (s) sets
/// the feedback delay τ; ``None`` keeps the parameters' own ``controller.delay``.
///
/// Returns a dict with the same keys and numbers as the CLI's JSON: ``eigenvalues``
/// (``re`` in 1/s, ``im`` in rad/s, largest real part first), ``zero_eigenvalue``,
/// ``lemma1`` (the paper's three inequalities), ``exact_conditions``, ``verdict``
/// (``"asymptotically_stable"``, ``"lyapunov_stable"`` or ``"unstable"``),
/// ``verdict_reason``, ``warnings``, ``delay_analysis`` (delay margin in s, crossings,
/// stability intervals, rightmost roots of the delayed characteristic function), ...
/// Without delay the verdict is decided exactly from the coefficients; with τ > 0 it is
/// the verdict at τ. Eigenvalues and roots are reported in floating point.
///
/// A chain (a dict or file with ``segments``, docs/multilink.md) gives the chain's report
/// instead, as ``dec stability --params chain.json`` prints it: ``regimes`` (``inside``
/// and ``outside``), ``delay_margin``, ``compensation_range``, ``global_stability`` and
/// its own ``verdict``; ``delay`` then replaces every module's delay.
///
/// Raises ``ValueError`` for bad parameters (the message names the field, e.g.
/// ``body.mass: must be greater than 0, got -1``) and ``RuntimeError`` when the
/// numerical analysis fails.
#[pyfunction]
#[pyo3(signature = (params=None, delay=None))]
pub fn stability<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    delay: Option<Arg<f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let delay = optional(delay, "delay")?;
    let (document, source) = input::params_or_chain(params)?;
    let mut p = match document {
        input::ParamsOrChain::Single(p) => p,
        input::ParamsOrChain::Chain(text) => return chain_stability(py, &text, &source, delay),
    };
    if let Some(delay) = delay {
        p = p
            .with_delay(delay)
            .map_err(|e| PyValueError::new_err(format!("delay: {e}")))?;
    }
    let model = Model::new(p).map_err(|e| PyValueError::new_err(e.to_string()))?;
    // The CLI's computation: the exact delay-free report plus `delay_analysis`, with the
    // verdict at τ when the delay is positive.
    let report = py.detach(|| analyse_delayed(&model)).map_err(|e| {
        if e.is_input_error() {
            PyValueError::new_err(format!("{source}: {e}"))
        } else {
            PyRuntimeError::new_err(format!("stability analysis of {source}: {e}"))
        }
    })?;
    to_python(py, &report)
}

/// The chain's report (`dec_stability::chain::analyse_chain`), as `dec stability` prints
/// it for a chain file; `delay` replaces every module's delay.
fn chain_stability<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    delay: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    use dec_model::chain::{Chain, ChainParams};
    let mut params = ChainParams::from_json_str(text)
        .map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    if let Some(delay) = delay {
        params = params
            .with_delay(delay)
            .map_err(|e| PyValueError::new_err(format!("delay: {e}")))?;
    }
    let chain = Chain::new(params).map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
    let report = py
        .detach(|| dec_stability::chain::analyse_chain(&chain))
        .map_err(|e| {
            if e.is_input_error() {
                PyValueError::new_err(format!("{source}: {e}"))
            } else {
                PyRuntimeError::new_err(format!("stability analysis of {source}: {e}"))
            }
        })?;
    to_python(py, &report)
}

/// The CLI's message for a design error, naming the Python argument at fault.
fn design_error(e: &DesignError) -> PyErr {
    match e {
        DesignError::UnstablePole { pole, .. } => PyValueError::new_err(format!(
            "{}: pole {pole} has positive real part (the design would be unstable); pass \
             allow_unstable=True to accept it",
            e.field()
        )),
        DesignError::Params(_) | DesignError::Stability(_) => {
            PyValueError::new_err(format!("the requested poles give invalid gains: {e}"))
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Active gains K_p^a, K_d^a that place the dominant pair of eigenvalues, as
/// ``dec design`` prints it.
///
/// Give ``natural_frequency`` ω (rad/s, > 0) and ``damping_ratio`` ζ (dimensionless) for
/// λ² + 2ζωλ + ω², or ``poles``: two poles in 1/s, both real or a complex-conjugate pair
/// (Python numbers, e.g. ``(-2+3j, -2-3j)``). Poles with positive real part are refused
/// unless ``allow_unstable=True``.
///
/// A chain (a dict or file with `segments`, docs/multilink.md) takes ``fastest=True`` only:
/// the gains of every module maximising the slower regime's decay rate, certified, as
/// `dec design --params chain.json --fastest` prints it (no ``"params"`` key); ``seed``,
/// ``restarts`` and ``evaluations`` set its search (the CLI's `--search-seed`, `--restarts`,
/// `--evaluations`) and ``box``, a list of ``"JOINT:KP_MIN:KP_MAX:KD_MIN:KD_MAX"`` texts, a
/// module's search box (the CLI's `--box`); all are refused for a single link; ``delay``
/// replaces every module's delay.
///
/// Returns the CLI's JSON as a dict (``request``, ``previous_gains``, ``gains`` in
/// N·m/rad and N·m·s/rad, ``requested_poles``, ``leak_pole``, ``dominant_mode``,
/// ``eigenvalues``, ``placement_error``, ``lemma1``, ``exact_conditions``, ``verdict``,
/// ...), plus ``"params"``: a ``dec.Params`` with the designed gains (what
/// ``--write-params`` writes).
///
/// ``delay`` (s) overrides ``controller.delay``; with τ > 0 the roots of the delayed
/// characteristic function are placed (refused when another root dominates unless
/// ``allow_not_dominant=True``), and ``fastest=True`` gives the gains with the fastest
/// decay at τ (a dominant triple real root), as ``dec design --delay T [--fastest]``.
///
#[pyfunction]
#[pyo3(signature = (params=None, *, natural_frequency=None, damping_ratio=None, poles=None, allow_unstable=false, delay=None, fastest=false, allow_not_dominant=false, seed=None, restarts=None, evaluations=None, r#box=None))]
#[allow(clippy::too_many_arguments)]
pub fn design<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    natural_frequency: Option<f64>,
    damping_ratio: Option<f64>,
    poles: Option<(Complex64, Complex64)>,
    allow_unstable: bool,
    delay: Option<Arg<f64>>,
    fastest: bool,
    allow_not_dominant: bool,
    seed: Option<Arg<u64>>,
    restarts: Option<Arg<usize>>,
    evaluations: Option<Arg<usize>>,
    r#box: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyAny>> {
    let boxes = r#box.unwrap_or_default();
    let delay = optional(delay, "delay")?;
    let seed = optional(seed, "seed")?;
    let restarts = optional(restarts, "restarts")?;
    let evaluations = optional(evaluations, "evaluations")?;
    let (document, source) = input::params_or_chain(params)?;
    let p = match document {
        input::ParamsOrChain::Single(p) => p,
        input::ParamsOrChain::Chain(text) => {
            let refused: Vec<&str> = [
                (natural_frequency.is_some(), "natural_frequency"),
                (damping_ratio.is_some(), "damping_ratio"),
                (poles.is_some(), "poles"),
                (allow_unstable, "allow_unstable"),
                (allow_not_dominant, "allow_not_dominant"),
                (!fastest, "fastest"),
            ]
            .iter()
            .filter(|r| r.0)
            .map(|r| r.1)
            .collect();
            if !refused.is_empty() {
                return Err(PyValueError::new_err(format!(
                    "{}: a chain is designed with fastest=True only (docs/multilink.md)",
                    refused.join(", ")
                )));
            }
            let chain = crate::chain_analysis::chain_of(&text, &source, delay)?;
            return crate::chain_analysis::design(
                py,
                &chain,
                &source,
                (seed, restarts, evaluations),
                &boxes,
            );
        }
    };
    for (given, name) in [
        (seed.is_some(), "seed"),
        (restarts.is_some(), "restarts"),
        (evaluations.is_some(), "evaluations"),
        (!boxes.is_empty(), "box"),
    ] {
        if given {
            return Err(PyValueError::new_err(format!(
                "{name}: applies to the search of a chain (fastest=True) only; the single \
                 link's fastest design is in closed form"
            )));
        }
    }
    let model = Model::new(p).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let model = crate::signal::with_delay(model, delay)?;
    let delay_error = |e: DelayError| {
        if e.is_input_error() {
            PyValueError::new_err(e.to_string())
        } else {
            PyRuntimeError::new_err(format!("delayed design: {e}"))
        }
    };
    // The designed gains in the model's parameters (what --write-params writes).
    let with_gains = |result: Bound<'py, PyAny>, gains: Gains| -> PyResult<Bound<'py, PyAny>> {
        let mut designed = model.params().clone();
        designed.controller.kp = gains.kp;
        designed.controller.kd = gains.kd;
        Model::new(designed.clone())
            .map_err(|e| PyValueError::new_err(format!("the designed gains are invalid: {e}")))?;
        let params = Bound::new(py, PyParams { inner: designed })?;
        result.cast::<PyDict>()?.set_item("params", params)?;
        Ok(result)
    };
    if fastest {
        let tau = model.delay();
        let designed = py
            .detach(|| fastest_design(&model, tau))
            .map_err(delay_error)?;
        return with_gains(to_python(py, &designed)?, designed.gains);
    }
    let request = match (poles, natural_frequency, damping_ratio) {
        (Some((first, second)), None, None) => PoleRequest::Poles { first, second },
        (None, Some(natural_frequency), Some(damping_ratio)) => PoleRequest::NaturalFrequency {
            natural_frequency,
            damping_ratio,
        },
        _ => {
            return Err(PyValueError::new_err(
                "give natural_frequency and damping_ratio, or poles",
            ))
        }
    };
    if model.delay() > 0.0 {
        let tau = model.delay();
        let designed = py
            .detach(|| place_delayed(&model, tau, &request, allow_unstable, allow_not_dominant))
            .map_err(delay_error)?;
        return with_gains(to_python(py, &designed)?, designed.gains);
    }
    let options = DesignOptions { allow_unstable };
    let designed = py
        .detach(|| place_poles(&model, &request, options))
        .map_err(|e| design_error(&e))?;
    let result = to_python(py, &designed)?;
    let params = Bound::new(
        py,
        PyParams {
            inner: designed.model.params().clone(),
        },
    )?;
    result.cast::<PyDict>()?.set_item("params", params)?;
    Ok(result)
}

/// The CLI's message for a region error, naming the Python argument at fault.
fn region_error(e: &RegionError) -> PyErr {
    match e {
        RegionError::NonFinite { .. } | RegionError::BadRange { .. } => {
            PyValueError::new_err(e.to_string())
        }
        RegionError::TooLarge { .. } | RegionError::Overflow { .. } => {
            PyValueError::new_err(format!("kp, kd: {e}"))
        }
    }
}

/// A `(min, max, count)` grid axis.
fn axis(name: &'static str, spec: (f64, f64, usize)) -> PyResult<GridAxis> {
    GridAxis::new(name, spec.0, spec.1, spec.2).map_err(|e| region_error(&e))
}

/// The stability map over a K_p^a × K_d^a grid, as ``dec region`` computes it.
///
/// ``kp`` = ``(min, max, n)`` in N·m/rad and ``kd`` = ``(min, max, n)`` in N·m·s/rad:
/// n evenly spaced values, both ends included (the CLI's ``--kp MIN:MAX:N``).
///
/// A chain (a dict or file with `segments`, docs/multilink.md) needs ``joint``, the name of
/// the module whose K_p, K_d the axes vary (the others at the file's gains), and gives the
/// chart of `dec region --params chain.json --joint NAME` as the CLI's JSON (nested lists:
/// the combined `verdict` per cell, each regime's verdict and certified count, the
/// undecided cells with reasons); ``delay`` replaces every module's delay. Two options of
/// the chain's chart, as the CLI's ``--verdict-only`` and ``--max-pieces N``:
/// ``verdict_only=True`` stops each count once it proves a root in the right half-plane
/// (the verdict unstable needs no more; such a count is a lower bound, marked in
/// ``inside_count_is_lower_bound`` and ``outside_count_is_lower_bound``), and
/// ``max_pieces`` (an int from 1 to 100000000, the default) caps the certified pieces the
/// whole chart's counts may take: a count past its even share leaves its cells
/// undecided, the reason naming the cap; ``counting`` reports the options and the pieces
/// taken. ``joint``, ``verdict_only=True`` and ``max_pieces`` are refused for a single
/// link, as the CLI refuses their flags.
///
/// Returns a dict with the CLI's keys: ``kp``, ``kd`` (the axes), ``kp_values`` and
/// ``kd_values`` (1-D float arrays), ``boundaries``, ``counterexample_band``,
/// ``summary``, and the per-point 2-D arrays of shape ``(len(kd_values),
/// len(kp_values))`` (row = K_d^a, column = K_p^a, as in the CLI's JSON):
/// ``verdict`` (str), ``spectral_abscissa`` (float, 1/s) and ``lemma1_claims_stable``
/// (bool). With ``delay`` τ > 0 (s) the chart of the delayed model, as ``dec region
/// --delay T`` prints it, in the same layout: ``delay``, the axes and values,
/// ``boundaries`` (the zero-root line and the imaginary-root curve), ``summary`` (with
/// ``undecided_points``) and the same 2-D arrays, ``verdict`` with the delayed verdict
/// (``"undecided"`` possible) and also ``unstable_root_count`` (an object array of exact
/// Python integers, ``None`` on a boundary or when undecided); ``spectral_abscissa`` is NaN
/// where no bracket was found (null in the CLI's JSON).
#[pyfunction]
#[pyo3(signature = (params=None, *, kp, kd, delay=None, joint=None, verdict_only=false, max_pieces=None))]
#[allow(clippy::too_many_arguments)]
pub fn region<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    kp: (f64, f64, Arg<usize>),
    kd: (f64, f64, Arg<usize>),
    delay: Option<Arg<f64>>,
    joint: Option<String>,
    verdict_only: bool,
    max_pieces: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let delay = optional(delay, "delay")?;
    let max_pieces = crate::chain_analysis::whole_number(max_pieces, "max_pieces")?;
    let kp = axis("kp", (kp.0, kp.1, kp.2.get("kp")?))?;
    let kd = axis("kd", (kd.0, kd.1, kd.2.get("kd")?))?;
    let (document, source) = input::params_or_chain(params)?;
    let p = match document {
        input::ParamsOrChain::Single(p) => p,
        input::ParamsOrChain::Chain(text) => {
            let chain = crate::chain_analysis::chain_of(&text, &source, delay)?;
            let options = crate::chain_analysis::region_options(verdict_only, max_pieces)?;
            return crate::chain_analysis::region(
                py,
                &chain,
                &source,
                joint.as_deref(),
                (kp, kd),
                &options,
            );
        }
    };
    // As `dec region` refuses `--joint`, `--verdict-only` and `--max-pieces` for a single
    // link (the first one given).
    for (given, name) in [
        (joint.is_some(), "joint"),
        (verdict_only, "verdict_only"),
        (max_pieces.is_some(), "max_pieces"),
    ] {
        if given {
            return Err(PyValueError::new_err(format!(
                "{name}: applies to a chain only (a dict or file with `segments`, \
                 docs/multilink.md)"
            )));
        }
    }
    let model = Model::new(p).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let model = crate::signal::with_delay(model, delay)?;
    if model.delay() > 0.0 {
        // The delayed chart (`dec region --delay`), as the CLI's JSON.
        let chart = py
            .detach(|| scan_delay_region(&model, kp, kd))
            .map_err(|e| {
                if e.is_input_error() {
                    PyValueError::new_err(e.to_string())
                } else {
                    PyRuntimeError::new_err(format!("stability chart: {e}"))
                }
            })?;
        return delay_chart_dict(py, &chart);
    }
    let map = py
        .detach(|| scan_region(&model, kp, kd))
        .map_err(|e| region_error(&e))?;
    region_dict(py, map)
}

/// The region map as a dict of its head (through serde) and 2-D NumPy arrays.
fn region_dict(py: Python<'_>, map: RegionMap) -> PyResult<Bound<'_, PyAny>> {
    let shape = [map.kd.count, map.kp.count];
    let out = PyDict::new(py);
    out.set_item("kp", to_python(py, &map.kp)?)?;
    out.set_item("kd", to_python(py, &map.kd)?)?;
    out.set_item("kp_values", map.kp.values().into_pyarray(py))?;
    out.set_item("kd_values", map.kd.values().into_pyarray(py))?;
    out.set_item("boundaries", to_python(py, &map.boundaries)?)?;
    out.set_item(
        "counterexample_band",
        to_python(py, &map.counterexample_band)?,
    )?;
    out.set_item("summary", to_python(py, &map.summary)?)?;
    out.set_item("verdict", verdict_array(py, map.verdicts(), shape)?)?;
    let abscissa = PyArray1::from_slice(py, map.spectral_abscissa()).reshape(shape)?;
    out.set_item("spectral_abscissa", abscissa)?;
    let lemma1 = PyArray1::from_slice(py, map.lemma1_claims_stable()).reshape(shape)?;
    out.set_item("lemma1_claims_stable", lemma1)?;
    Ok(out.into_any())
}

/// Verdicts as a 2-D array of str: a small array of the names indexed by a code per point.
fn verdict_array<'py>(
    py: Python<'py>,
    verdicts: &[Verdict],
    shape: [usize; 2],
) -> PyResult<Bound<'py, PyAny>> {
    let names = [
        Verdict::AsymptoticallyStable,
        Verdict::LyapunovStable,
        Verdict::Unstable,
        Verdict::Undecided,
    ];
    let codes: Vec<u8> = verdicts
        .iter()
        .map(|v| names.iter().position(|n| n == v).unwrap_or(2) as u8)
        .collect();
    let numpy = py.import("numpy")?;
    let name_array = numpy.call_method1("array", (names.map(|n| n.as_str()).to_vec(),))?;
    name_array
        .call_method1("take", (codes.into_pyarray(py),))?
        .call_method1("reshape", (shape,))
}

/// The delayed chart in the region map's layout: the head through serde, the per-point
/// data as 2-D NumPy arrays (root counts as an object array of exact `int`s and `None`).
fn delay_chart_dict<'py>(py: Python<'py>, chart: &DelayChart) -> PyResult<Bound<'py, PyAny>> {
    let shape = [chart.kd.count, chart.kp.count];
    let out = PyDict::new(py);
    out.set_item("delay", chart.delay)?;
    out.set_item("kp", to_python(py, &chart.kp)?)?;
    out.set_item("kd", to_python(py, &chart.kd)?)?;
    out.set_item("kp_values", chart.kp.values().into_pyarray(py))?;
    out.set_item("kd_values", chart.kd.values().into_pyarray(py))?;
    out.set_item("boundaries", to_python(py, &chart.boundaries)?)?;
    out.set_item("summary", to_python(py, &chart.summary)?)?;
    let points = &chart.points;
    out.set_item("verdict", verdict_array(py, &points.verdict, shape)?)?;
    let abscissa = PyArray1::from_slice(py, &points.spectral_abscissa).reshape(shape)?;
    out.set_item("spectral_abscissa", abscissa)?;
    let int = py.import("builtins")?.getattr("int")?;
    let counts = points
        .unstable_root_count
        .iter()
        .map(|n| match n.as_ref().map(RootCount::to_u64) {
            None => Ok(py.None().into_bound(py)),
            Some(Some(small)) => Ok(small.into_pyobject(py)?.into_any()),
            Some(None) => int.call1((n.as_ref().map(ToString::to_string),)),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let numpy = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", numpy.getattr("object_")?)?;
    let counts = numpy
        .call_method("array", (counts,), Some(&kwargs))?
        .call_method1("reshape", (shape,))?;
    out.set_item("unstable_root_count", counts)?;
    let lemma1 = PyArray1::from_slice(py, &points.lemma1_claims_stable).reshape(shape)?;
    out.set_item("lemma1_claims_stable", lemma1)?;
    Ok(out.into_any())
}

/// Worst-case margins of the stability conditions over a box of uncertain parameters,
/// as ``dec robust`` prints it.
///
/// ``uncertainty`` is a dict or the path of a JSON file in the parameter file's layout
/// with ``[min, max]`` intervals, e.g. ``{"body": {"mass": [70, 90]}}`` (SI units:
/// kg, m, kg·m², N·m/rad, N·m·s/rad, 1/s); every vertex of the box is analysed exactly.
///
/// Returns the CLI's JSON as a dict: the box, the worst and nominal margin of each
/// exact condition and Lemma 1 inequality in the condition's units (the stiffness
/// condition in N·m/rad, the damping condition in N·m·s/rad), the vertex attaining it,
/// and a ``verdict`` (``"robustly_stable"``, ...). With a delay (``delay`` in s, or the
/// parameters' ``controller.delay``) the delayed loop is checked over the whole box
/// (``delayed``: method, worst point; verdict ``"undecided"`` possible), as
/// ``dec robust --delay T``.
#[pyfunction]
#[pyo3(signature = (params=None, *, uncertainty, delay=None))]
pub fn robust<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    uncertainty: &Bound<'py, PyAny>,
    delay: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let (model, _) = input::model(params)?;
    let model = crate::signal::with_delay(model, delay)?;
    let (text, source) = input::document(uncertainty, "uncertainty", "uncertainty")?;
    let name = source.name();
    let uncertainty = Uncertainty::from_json_str(&text)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    let report = py
        .detach(|| check_robustness(&model, &uncertainty))
        .map_err(|e| match e {
            RobustError::Parse { .. }
            | RobustError::Interval { .. }
            | RobustError::Overflow { .. } => PyValueError::new_err(format!("{name}: {e}")),
        })?;
    to_python(py, &report)
}

/// The linear frequency response H(iω) from platform tilt α_FS to body sway α_BS
/// (rad/rad), with the dead band replaced by the constant gain ``dead_band_gain``
/// (ρ(u) = c·u: c = 1 is the model with θ = 0, c = 0 a dead band that never opens),
/// including the feedback delay τ.
///
/// ``omega`` is an array of angular frequencies in rad/s (≠ 0). Returns a complex array
/// of the same length; NaN where H is undefined (iω a characteristic root).
#[pyfunction]
#[pyo3(signature = (params, omega, dead_band_gain=1.0))]
pub fn frequency_response<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    omega: Vec<f64>,
    dead_band_gain: f64,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(bad) = omega.iter().find(|w| !w.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "omega: must be finite angular frequencies in rad/s, got {bad}"
        )));
    }
    if !dead_band_gain.is_finite() {
        return Err(PyValueError::new_err(format!(
            "dead_band_gain: must be a finite number, got {dead_band_gain}"
        )));
    }
    let (model, _) = input::model(params)?;
    let response: Vec<Complex64> = py.detach(|| {
        omega
            .iter()
            .map(|&w| {
                model
                    .tilt_to_sway(w, dead_band_gain)
                    .unwrap_or(Complex64::new(f64::NAN, f64::NAN))
            })
            .collect()
    });
    Ok(response.into_pyarray(py).into_any())
}
