//! `dec.group`: the library call of `dec group`
//! (`dec_signal::group_conditions::pool_conditions`).

use dec_signal::group::{GroupError, GroupOptions, DEFAULT_DRAWS};
use dec_signal::group_conditions::{
    frf_conditions_from_json, group_long_table, pool_conditions, ConditionOptions, SubjectFrf,
    DEFAULT_CONDITION_TOLERANCE,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::frames;
use crate::input;
use crate::number::Arg;
use crate::output::to_python;

/// Subjects' FRF documents (``frfs``: a list of dicts or paths) pooled per bin and per
/// condition, as ``dec group`` prints it (``docs/posturography.md``, "Groups"): a
/// condition is a peak-to-peak amplitude (a measured FRF's ``amplitude``, each of a model
/// FRF's ``amplitudes``), amplitudes within ``condition_tolerance`` (relative) of a
/// condition's smallest being that condition; each condition's complex mean H̄, its
/// ``gain`` and ``phase_deg`` with percentile bootstrap intervals (``draws`` resamples of
/// the subjects, ``seed``, ``confidence``), the across-subject SDs, ``n``, and the mean
/// coherence with its interval when the documents carry coherence. ``peak_to_peak`` (rad)
/// pools only that condition. ``as_frame=True`` returns the tidy table of ``dec group
/// --format long`` instead, a pandas DataFrame with columns subject, peak_to_peak_deg,
/// frequency_hz, quantity, value (a subject is its path as given, or ``frfs[i]`` for a
/// dict; the group's rows have subject group); ``ImportError`` without pandas.
///
/// Returns a dict: ``options``, ``condition_tolerance`` and ``conditions``, a list with
/// one dict per condition: ``peak_to_peak`` (rad, None without an amplitude),
/// ``peak_to_peak_deg``, ``n``, ``subjects`` (their names), ``missing`` (documents lacking
/// the condition, when some document has several) and ``bins``, a dict of NumPy arrays
/// with one entry per bin: ``frequency_hz``, ``n``, ``re``, ``im``, ``gain``,
/// ``gain_interval`` (n × 2), ``phase_deg``, ``phase_interval_deg`` (n × 2), ``sd_re``,
/// ``sd_im``, ``sd_gain`` and, with coherence, ``coherence``, ``coherence_interval`` and
/// ``sd_coherence``. Raises ``ValueError`` naming the argument or document at fault.
#[pyfunction]
#[pyo3(signature = (frfs, *, draws=Arg::new(DEFAULT_DRAWS), seed=Arg::new(1), confidence=0.95, peak_to_peak=None, condition_tolerance=DEFAULT_CONDITION_TOLERANCE, as_frame=false), text_signature = "(frfs, *, draws=2000, seed=1, confidence=0.95, peak_to_peak=None, condition_tolerance=0.05, as_frame=False)")]
#[allow(clippy::too_many_arguments)]
pub fn group<'py>(
    py: Python<'py>,
    frfs: Vec<Bound<'py, PyAny>>,
    draws: Arg<usize>,
    seed: Arg<u64>,
    confidence: f64,
    peak_to_peak: Option<f64>,
    condition_tolerance: f64,
    as_frame: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let options = GroupOptions {
        draws: draws.get("draws")?,
        seed: seed.get("seed")?,
        confidence,
    };
    let conditions = ConditionOptions {
        tolerance: condition_tolerance,
        only: peak_to_peak,
    };
    let subjects = frfs
        .iter()
        .enumerate()
        .map(|(i, frf)| {
            let (text, source) = input::document(frf, "frfs", "FRF")?;
            // A subject's name: its path as given, as `dec group` names its files, or its
            // position for a dict.
            let name = match &source {
                input::Source::File(path) => path.display().to_string(),
                input::Source::Object(_) => format!("frfs[{i}]"),
            };
            let conditions = frf_conditions_from_json(&text)
                .map_err(|e| PyValueError::new_err(format!("{}: {e}", source.name())))?;
            Ok(SubjectFrf { name, conditions })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let pooled = py
        .detach(|| pool_conditions(&subjects, &options, &conditions))
        .map_err(|e| match &e {
            GroupError::Invalid { field, message } => {
                let field = if *field == "subjects" { "frfs" } else { field };
                PyValueError::new_err(format!("{field}: {message}"))
            }
            GroupError::NoSuchCondition { .. } => {
                PyValueError::new_err(format!("peak_to_peak: {e}"))
            }
            GroupError::Subject { .. } | GroupError::BinsDiffer { .. } => {
                PyValueError::new_err(format!("frfs: {e}"))
            }
        })?;
    if as_frame {
        return frames::frame(py, "dec.group", frames::tidy(group_long_table(&pooled)));
    }
    frames::with_columns(&to_python(py, &pooled)?)
}
