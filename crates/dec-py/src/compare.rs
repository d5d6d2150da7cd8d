//! `dec.compare`: the library call of `dec fit --compare` (`dec_fit::compare` on
//! `Dataset::from_files`), with the GIL released while it runs.

use dec_fit::{compare as run_compare, parse_models, CompareOptions, CompareText, CompareTexts};
use dec_model::Params;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::fitting::{bounds_text, dataset, fit_error, ic_params_named, names, search_settings};
use crate::input;
use crate::number::Arg;
use crate::output::to_python;
use crate::params::PyParams;

/// Fits several models to the same FRFs under the same noise model and ranks them, as
/// ``dec fit --compare`` prints it.
///
/// ``frf`` is one FRF document or a list of them (as for ``dec.fit``). ``models`` lists
/// the models (``"dec,ic,ic-reweighting"`` or a list): the DEC (free: kp, kd, delay,
/// dead_band, leak_rate and the gravity compensation), Peterka's independent-channel model
/// with one proprioceptive weight (free: wp, kp, kd, ki, delay, stiffness, damping) and
/// the same with a weight per amplitude (sensory reweighting). ``params_dec`` (a
/// ``dec.Params``, dict or path; default the human preset) and ``params_ic`` (a dict or
/// path in the independent-channel layout; default ``params/ic-peterka.json``) give the
/// start values and the fixed body. ``weight``, ``starts``, ``max_starts``,
/// ``confirmations`` and ``seed`` are ``dec.fit``'s, the same for every model. Each model's
/// optimum is re-minimised under the covariance of the data alone (one noise model for
/// all), and AIC, AICc and BIC count the free parameters plus the noise scale. Each
/// model's optimum is judged as ``dec.fit`` judges a fit's (enough starts at the best
/// cost, those starts agreeing within the intervals, no flat direction, a cost at the
/// data's noise); a model that fails is ``"not_confirmed"`` with its reasons, and the
/// report's ``warnings`` say the ranking includes it.
/// ``free_dec`` and ``free_ic`` replace the models' free parameters, ``reweight`` what
/// ``ic-reweighting`` fits per amplitude (default ``["wp"]``; each must be free), and
/// ``bounds_dec`` and ``bounds_ic`` their bounds (as ``dec.fit``'s ``free`` and
/// ``bounds``; ``dec fit --free-dec``, ``--free-ic``, ``--reweight``, ``--bounds-dec``,
/// ``--bounds-ic``).
///
/// Returns the CLI's JSON as a dict: ``residual_count``, ``noise_model``, ``criterion``
/// (``"aicc"`` when the residuals are few per parameter, else ``"aic"``), ``models`` (per
/// model ``model``, ``cost``, ``parameters``, ``log_likelihood``, ``aic``, ``aicc``,
/// ``bic``, ``rank``, ``delta``, ``akaike_weight``, ``global_optimum``,
/// ``not_confirmed_reasons`` (empty when confirmed), ``converged_starts``, ``starts``,
/// ``values``, ``warnings``), ``likelihood_ratio_tests`` (``restricted``,
/// ``general``, ``statistic``, ``degrees_of_freedom``, ``p_value``), ``best`` and
/// ``warnings``. Raises ``ValueError`` naming the argument at fault.
#[pyfunction]
#[pyo3(signature = (frf, *, models=None, params_dec=None, params_ic=None, weight="coherence", starts=Arg::new(32), max_starts=Arg::new(dec_fit::DEFAULT_MAX_STARTS), confirmations=Arg::new(dec_fit::DEFAULT_CONFIRMATIONS), seed=Arg::new(1), free_dec=None, free_ic=None, reweight=None, bounds_dec=None, bounds_ic=None), text_signature = "(frf, *, models=None, params_dec=None, params_ic=None, weight='coherence', starts=32, max_starts=2048, confirmations=5, seed=1, free_dec=None, free_ic=None, reweight=None, bounds_dec=None, bounds_ic=None)")]
#[allow(clippy::too_many_arguments)]
pub fn compare<'py>(
    py: Python<'py>,
    frf: &Bound<'py, PyAny>,
    models: Option<&Bound<'py, PyAny>>,
    params_dec: Option<&Bound<'py, PyAny>>,
    params_ic: Option<&Bound<'py, PyAny>>,
    weight: &str,
    starts: Arg<usize>,
    max_starts: Arg<usize>,
    confirmations: Arg<usize>,
    seed: Arg<u64>,
    free_dec: Option<&Bound<'py, PyAny>>,
    free_ic: Option<&Bound<'py, PyAny>>,
    reweight: Option<&Bound<'py, PyAny>>,
    bounds_dec: Option<&Bound<'py, PyAny>>,
    bounds_ic: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let search = search_settings(weight, starts, max_starts, confirmations, seed)?;
    let list = |o: Option<&Bound<'py, PyAny>>, name: &str| {
        o.filter(|o| !o.is_none())
            .map(|o| names(o, name))
            .transpose()
    };
    let bounds = |o: Option<&Bound<'py, PyAny>>| {
        o.filter(|o| !o.is_none())
            .map(|o| bounds_text(o))
            .transpose()
    };
    let (free_dec, free_ic, reweight) = (
        list(free_dec, "free_dec")?,
        list(free_ic, "free_ic")?,
        list(reweight, "reweight")?,
    );
    let (bounds_dec, bounds_ic) = (bounds(bounds_dec)?, bounds(bounds_ic)?);
    let texts = CompareTexts {
        free_dec: free_dec.as_deref(),
        free_ic: free_ic.as_deref(),
        reweight: reweight.as_deref(),
        bounds_dec: bounds_dec.as_deref(),
        bounds_ic: bounds_ic.as_deref(),
    };
    let models = match models.filter(|m| !m.is_none()) {
        Some(m) => parse_models(&names(m, "models")?)
            .map_err(|e| PyValueError::new_err(format!("models: {e}")))?,
        None => dec_fit::CompareModel::ALL.to_vec(),
    };
    let (dec_start, dec_source) = dec_params(params_dec)?;
    let (ic_start, _) = ic_params_named(params_ic, "params_ic")?;
    let data = dataset(frf)?;
    let mut options = CompareOptions::from_texts(models, &texts).map_err(|(text, e)| {
        let name = match text {
            CompareText::FreeDec => "free_dec",
            CompareText::FreeIc => "free_ic",
            CompareText::Reweight => "reweight",
            CompareText::BoundsDec => "bounds_dec",
            CompareText::BoundsIc => "bounds_ic",
        };
        PyValueError::new_err(format!("{name}: {e}"))
    })?;
    options.search = search;
    let report = py
        .detach(|| run_compare(&data, &dec_start, &ic_start, &options))
        .map_err(|e| fit_error(&e, &dec_source))?;
    to_python(py, &report)
}

/// The DEC's start parameters from `params_dec` (named so in errors).
fn dec_params(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(Params, String)> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok((Params::human(), "the human preset".to_string()));
    };
    if let Ok(p) = obj.cast::<PyParams>() {
        return Ok((p.get().inner.clone(), "params_dec".to_string()));
    }
    let (text, source) = input::document(obj, "params_dec", "parameter")?;
    let name = source.name();
    let params =
        Params::from_json_str(&text).map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    Ok((params, name))
}
