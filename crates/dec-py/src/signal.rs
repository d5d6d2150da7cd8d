//! `dec.stimulus`, `dec.frf` and `dec.bode`: the library calls of the CLI's `stimulus`,
//! `frf` and `bode` commands (`dec_signal::stimulus::generate`,
//! `dec_sim::frf_request::model_frf`, `dec_signal::measured_request::measured_report`,
//! `dec_sim::bode_report`), with the GIL released while they run.

use std::path::PathBuf;

use dec_model::Model;
use dec_signal::binning::{parse_bins, Bin};
use dec_signal::c3d::{
    is_c3d_path, read_c3d, request_from_columns, C3dError, SagittalAxes, SwaySource,
};
use dec_signal::lab_format::{DecimalMark, Delimiter, ReadOptions, TimeUnit};
use dec_signal::measured_request::{
    measured_report_at, CycleSpec, Harmonics, MeasuredRequest, MeasuredRequestError, Skip, Units,
};
use dec_signal::measured_trials::pooled_report;
use dec_signal::prts::PrtsSequence;
use dec_signal::recording::{ColumnNames, GapPolicy, Recording, DEFAULT_JITTER_TOLERANCE};
use dec_signal::stimulus::{generate, StimulusRequest};
use dec_signal::SignalError;
use dec_sim::frf::{FrfError, DEFAULT_MAX_FREQUENCY_HZ};
use dec_sim::frf_request::{model_frf, ModelFrfRequest, ModelFrfRequestError};
use dec_sim::{bode_report, log_spaced, FrequencyUnit};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::frames;
use crate::input;
use crate::number::{optional, Arg};
use crate::output::to_python;

/// A PRTS sequence by name (`peterka242` or `prts80`).
fn sequence(name: &str) -> PyResult<PrtsSequence> {
    PrtsSequence::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "sequence {name:?}: unknown sequence (peterka242 or prts80)"
        ))
    })
}

/// `required` for a stimulus kind.
fn required<T>(value: Option<T>, field: &str, kind: &str) -> PyResult<T> {
    value.ok_or_else(|| PyValueError::new_err(format!("{field}: required for kind={kind:?}")))
}

/// A posturography tilt stimulus sampled on a uniform grid, as ``dec stimulus ...
/// --format json`` computes it.
///
/// ``kind`` is ``"prts"`` (a pseudorandom ternary sequence in the tilt speed, Peterka
/// 2002: ``sequence`` ``"peterka242"`` or ``"prts80"``, ``state_duration`` Δ in s,
/// ``peak_to_peak`` tilt in rad, ``cycles`` whole cycles), ``"sine"`` (α = (A/2)
/// sin(2π f t): ``frequency`` f in Hz, ``peak_to_peak`` A in rad, ``cycles`` whole
/// periods) or ``"sum_of_sines"`` (α = Σ a_j sin(2π f_j t + φ_j): ``frequencies`` in
/// Hz, ``amplitudes`` in rad, ``phases`` in rad (default 0) or ``seed`` for phases drawn
/// uniformly from [0, 2π), ``duration`` in s). ``rate`` is the sampling rate in Hz.
///
/// Returns a dict: ``stimulus`` (its description, as in the CLI's JSON), ``rate`` (Hz)
/// and the 1-D float arrays ``t`` (s), ``tilt`` (α_FS, rad) and ``tilt_speed`` (u,
/// rad/s). Raises ``ValueError`` naming the field at fault.
#[pyfunction]
#[pyo3(signature = (kind, *, rate=100.0, sequence="peterka242", state_duration=0.25, peak_to_peak=None, cycles=Arg::new(6), frequency=None, frequencies=None, amplitudes=None, phases=None, seed=None, duration=None), text_signature = "(kind, *, rate=100.0, sequence='peterka242', state_duration=0.25, peak_to_peak=None, cycles=6, frequency=None, frequencies=None, amplitudes=None, phases=None, seed=None, duration=None)")]
#[allow(clippy::too_many_arguments)]
pub fn stimulus<'py>(
    py: Python<'py>,
    kind: &str,
    rate: f64,
    sequence: &str,
    state_duration: f64,
    peak_to_peak: Option<f64>,
    cycles: Arg<u32>,
    frequency: Option<f64>,
    frequencies: Option<Vec<f64>>,
    amplitudes: Option<Vec<f64>>,
    phases: Option<Vec<f64>>,
    seed: Option<Arg<u64>>,
    duration: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let cycles = cycles.get("cycles")?;
    let seed = optional(seed, "seed")?;
    let request = match kind {
        "prts" => StimulusRequest::Prts {
            sequence: self::sequence(sequence)?,
            state_duration,
            peak_to_peak: required(peak_to_peak, "peak_to_peak", kind)?,
            cycles,
        },
        "sine" => StimulusRequest::Sine {
            frequency_hz: required(frequency, "frequency", kind)?,
            peak_to_peak: required(peak_to_peak, "peak_to_peak", kind)?,
            cycles,
        },
        "sum_of_sines" => StimulusRequest::SumOfSines {
            frequencies_hz: required(frequencies, "frequencies", kind)?,
            amplitudes: required(amplitudes, "amplitudes", kind)?,
            phases,
            seed,
            duration: required(duration, "duration", kind)?,
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "kind {other:?}: expected \"prts\", \"sine\" or \"sum_of_sines\""
            )))
        }
    };
    let signal = py
        .detach(|| generate(&request, rate))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("stimulus", to_python(py, &signal.stimulus)?)?;
    out.set_item("rate", signal.rate)?;
    out.set_item("t", signal.t.into_pyarray(py))?;
    out.set_item("tilt", signal.tilt.into_pyarray(py))?;
    out.set_item("tilt_speed", signal.tilt_speed.into_pyarray(py))?;
    Ok(out.into_any())
}

/// The model with its delay replaced by `delay` (s), if given.
pub fn with_delay(model: Model, delay: Option<f64>) -> PyResult<Model> {
    let Some(delay) = delay else {
        return Ok(model);
    };
    model
        .params()
        .with_delay(delay)
        .and_then(Model::new)
        .map_err(|e| PyValueError::new_err(format!("delay {delay}: {e}")))
}

/// The check before a frequency response of the delayed model (`dec.frf`, `dec.bode`, as
/// `dec frf` and `dec bode`): without a periodic steady state (the certified root count
/// of `dec_stability::delay::require_periodic_steady_state`) a `ValueError` naming
/// `delay_source`, unless `allow_unstable`: then a `RuntimeWarning` and its text, for the
/// report's `warning`.
pub fn steady_state_or_warning(
    py: Python<'_>,
    model: &Model,
    delay_source: &str,
    allow_unstable: bool,
) -> PyResult<Option<String>> {
    use dec_stability::delay::{require_periodic_steady_state, SteadyStateError};
    match py.detach(|| require_periodic_steady_state(model)) {
        Ok(()) => Ok(None),
        Err(SteadyStateError::Analysis(e)) if !e.is_input_error() => Err(PyRuntimeError::new_err(
            format!("the delay analysis failed: {e}"),
        )),
        Err(e @ SteadyStateError::NotSettling { .. }) if allow_unstable => {
            let warning = format!(
                "{delay_source}: {e}; with allow_unstable=True this is the formal transfer \
                 function H(iω), which no forced response settles onto"
            );
            let text = std::ffi::CString::new(warning.clone())
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
            PyErr::warn(py, category.as_any(), &text, 2)?;
            Ok(Some(warning))
        }
        Err(e) => Err(PyValueError::new_err(format!(
            "{delay_source}: {e} (allow_unstable=True gives the formal transfer function)"
        ))),
    }
}

/// Where τ came from, as messages name it: the `delay` argument or the parameters.
fn delay_source(delay: Option<f64>, source: &str) -> String {
    match delay {
        Some(delay) => format!("delay {delay}"),
        None => source.to_string(),
    }
}

/// `bins`: a string such as ``"1,2,3-4"`` or a list of ``(first, last)`` pairs.
fn bins(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<Bin>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if obj.is_instance_of::<PyString>() {
        let text: String = obj.extract()?;
        return parse_bins(&text)
            .map(Some)
            .map_err(|e| PyValueError::new_err(format!("bins: {e}")));
    }
    let pairs: Vec<(usize, usize)> = obj.extract().map_err(|_| {
        PyValueError::new_err(
            "bins: give a string such as \"1,2,3-4\" or a list of (first, last) pairs",
        )
    })?;
    Ok(Some(
        pairs.into_iter().map(|(a, b)| Bin::new(a, b)).collect(),
    ))
}

/// `peak_to_peak`: one angle (rad) or a list of them.
#[derive(FromPyObject)]
pub enum Amplitudes {
    /// One angle, rad.
    One(f64),
    /// Several angles, rad (a list, tuple or 1-D array).
    Many(Vec<f64>),
}

fn frf_error(e: FrfError) -> PyErr {
    match e {
        FrfError::Signal(s) => PyValueError::new_err(s.to_string()),
        FrfError::NotStable(p) => {
            PyValueError::new_err(format!("the model has no periodic steady state: {p}"))
        }
        FrfError::Singular { .. } => PyRuntimeError::new_err(e.to_string()),
        FrfError::TooManyPoints { .. } => PyValueError::new_err(e.to_string()),
    }
}

fn model_frf_error(e: ModelFrfRequestError) -> PyErr {
    match e {
        ModelFrfRequestError::Frf(e) => frf_error(e),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// Frequency response functions of posturography, as ``dec frf`` computes them.
///
/// Model route (``measured=None``): the model's FRF from support tilt α_FS to body sway
/// α_BS under a PRTS (``sequence`` ``"peterka242"`` or ``"prts80"``, ``state_duration``
/// Δ in s) on the exact periodic steady state, for each tilt peak-to-peak in
/// ``peak_to_peak`` (rad, a float or a list; default 0.5°, 1°, 2°, 4°, 8°), at the energy-bearing harmonics
/// up to ``max_frequency`` (Hz) and binned (Peterka 2002; ``bins`` a string ``"1,2,3-4"``
/// or a list of ``(first, last)`` harmonic-index pairs; default the standard bins).
/// ``delay`` (s) overrides ``controller.delay``.
///
/// Measured route: ``measured`` is the path of a CSV recording (header; ``columns`` names
/// the time, tilt and sway columns) or a dict of equal-length arrays ``{"t": ...,
/// "tilt": ..., "sway": ...}`` (s, and rad or deg per ``units``), or a list of them:
/// several trials of one subject and condition, each checked and synced on its own, their
/// auto- and cross-spectra averaged over all their cycles (``dec frf --measured a.csv
/// b.csv``). The stimulus is a PRTS (``sequence``, ``state_duration``; ``sequence="auto"``
/// identifies it from the recorded tilt) or, with ``cycle`` (s), any periodic stimulus
/// whose ``harmonics`` are ``"odd"`` or ``"all"``. A PRTS is checked against the recorded
/// tilt (refused when the tilt does not follow it) and the window starts where the
/// stimulus is detected to start, as ``dec frf --measured`` does. ``resample`` (Hz) interpolates onto a uniform
/// grid; otherwise sampling intervals may deviate from their mean by
/// ``jitter_tolerance`` (relative). ``fill_gaps`` interpolates missing values (empty CSV
/// fields, NaN in the arrays) linearly in time, as ``dec frf --fill-gaps``. With a PRTS,
/// ``peak_to_peak`` is the recorded stimulus's one tilt peak-to-peak amplitude (rad, a
/// float or a list of one), reported as the ``amplitude`` (``source`` ``"given"``; for
/// ``dec.fit``), as ``dec frf --measured ... --peak-to-peak``; without it the amplitude
/// is estimated as the recorded tilt's max − min over the cycles averaged
/// (``"estimated"``).
///
/// A recording file is read as ``dec frf --measured`` reads it: ``columns`` entries are
/// header names or 1-based positions (``("1", "2", "3")`` for a headerless file), an
/// empty entry leaves the column out; ``delimiter`` ``"auto"`` (sniffed), ``","``,
/// ``";"``, ``"tab"`` or ``"whitespace"``; ``decimal`` ``"."`` or ``","``; ``skip_lines``
/// metadata lines before the header; ``time_unit`` ``"s"``, ``"ms"`` or ``"us"`` (default:
/// the header's unit, ``time[ms]``, else s); ``rate`` (Hz): row i at i / rate, a named time
/// column only compared. ``tilt_file`` reads the tilt from its own file (``tilt_columns``,
/// default ``("1", "2")``; the recording's tilt entry empty). The window: ``start`` (s)
/// of the first stimulus cycle, ``platform_lag`` (s) by which the sway's cycles start
/// later, ``skip_cycles`` (default 1) or ``skip`` (s, rounded up to whole cycles)
/// dropped as transient. ``as_frame=True`` returns the table of ``dec frf --format csv``
/// instead, as a pandas DataFrame (pandas must be installed; ``ImportError`` otherwise).
///
/// A path ending in ``.c3d`` (any case) is read as a C3D motion-capture file, as ``dec frf
/// --measured FILE.c3d`` reads it: ``columns`` is ``("", TILT, SWAY)`` with analog channel
/// labels (the time comes from the file's rates); ``sway`` gives the body sway instead of
/// a channel, the sway entry then empty: ``"markers:ANKLE,SHOULDER"`` (the angle of the
/// ankle → shoulder line from the vertical), ``"markers:ANKLE,HIP,SHOULDER"`` (of the
/// ankle → centre-of-mass line, Winter's segment fractions) or ``"cop:CHANNEL"`` (θ ≈
/// COP / ``com_height``, m; valid at low frequencies only; ``"cop:-CHANNEL"`` reverses
/// the channel's axis) or ``"cop:plateN"`` (the centre of pressure of force plate N from
/// its FORCE_PLATFORM parameters and Fx..Mz channels, over ``com_height``); ``sagittal_axes``
/// (default ``"x,z"``) names the lab's anterior-posterior and vertical axes, ``"-y,z"``
/// reversing one. A marker sample with a negative residual is invalid: refused, or
/// interpolated with ``fill_gaps``. See docs/posturography.md, "C3D files".
///
/// Returns the CLI's JSON as a dict, its points as columns: per amplitude (model) or for
/// the recording (measured) the ``harmonics`` and ``bins``, each a dict of NumPy arrays
/// (one entry per point) ``frequency_hz``, ``re``, ``im``, ``gain`` (rad/rad) and
/// ``phase_deg``; measured points add ``coherence``, the 95% bounds ``gain_ci95`` and
/// ``phase_ci95_deg`` (n × 2, NaN where the JSON has null) and ``dof``, a PRTS recording
/// its ``amplitude`` (``peak_to_peak`` rad, ``speed`` rad/s, ``source``,
/// ``recorded_peak_to_peak`` rad) and its ``sync`` (``detected_start_s``, ``phase_s``,
/// ``correlation``, ``even_harmonic_share``). A list of trials returns the pooled
/// ``harmonics`` and ``bins`` with ``trial_count``, and each trial's own report in
/// ``trials``. Such a dict is a valid FRF document for ``dec.fit`` and ``dec.group``.
/// Raises ``ValueError`` naming the
/// field at fault (a ``peak_to_peak`` that is not positive, given with ``cycle``, or
/// more than one for a recording; a constant recorded tilt when it is to be estimated).
#[pyfunction]
#[pyo3(signature = (params=None, *, delay=None, sequence=None, state_duration=0.25, peak_to_peak=None, max_frequency=DEFAULT_MAX_FREQUENCY_HZ, bins=None, measured=None, columns=("t".to_string(), "tilt".to_string(), "sway".to_string()), units="rad", resample=None, jitter_tolerance=DEFAULT_JITTER_TOLERANCE, fill_gaps=false, cycle=None, harmonics="odd", delimiter="auto", decimal=".", skip_lines=Arg::new(0), time_unit=None, rate=None, tilt_file=None, tilt_columns=("1".to_string(), "2".to_string()), start=None, platform_lag=0.0, skip_cycles=None, skip=None, sway=None, sagittal_axes="x,z", com_height=None, allow_unstable=false, as_frame=false), text_signature = "(params=None, *, delay=None, sequence=None, state_duration=0.25, peak_to_peak=None, max_frequency=2.5, bins=None, measured=None, columns=('t', 'tilt', 'sway'), units='rad', resample=None, jitter_tolerance=0.001, fill_gaps=False, cycle=None, harmonics='odd', delimiter='auto', decimal='.', skip_lines=0, time_unit=None, rate=None, tilt_file=None, tilt_columns=('1', '2'), start=None, platform_lag=0.0, skip_cycles=None, skip=None, sway=None, sagittal_axes='x,z', com_height=None, allow_unstable=False, as_frame=False)")]
#[allow(clippy::too_many_arguments)]
pub fn frf<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    delay: Option<Arg<f64>>,
    sequence: Option<&str>,
    state_duration: f64,
    peak_to_peak: Option<Amplitudes>,
    max_frequency: f64,
    bins: Option<&Bound<'py, PyAny>>,
    measured: Option<&Bound<'py, PyAny>>,
    columns: (String, String, String),
    units: &str,
    resample: Option<f64>,
    jitter_tolerance: f64,
    fill_gaps: bool,
    cycle: Option<f64>,
    harmonics: &str,
    delimiter: &str,
    decimal: &str,
    skip_lines: Arg<usize>,
    time_unit: Option<&str>,
    rate: Option<f64>,
    tilt_file: Option<PathBuf>,
    tilt_columns: (String, String),
    start: Option<f64>,
    platform_lag: f64,
    skip_cycles: Option<Arg<usize>>,
    skip: Option<f64>,
    sway: Option<&str>,
    sagittal_axes: &str,
    com_height: Option<f64>,
    allow_unstable: bool,
    as_frame: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let delay = optional(delay, "delay")?;
    let skip_lines = skip_lines.get("skip_lines")?;
    let skip_cycles = optional(skip_cycles, "skip_cycles")?;
    let c3d_error = |e: C3dError| PyValueError::new_err(e.to_string());
    let sway = match sway {
        Some(spec) => Some(SwaySource::parse(spec, com_height).map_err(c3d_error)?),
        None if com_height.is_some() => return Err(c3d_error(C3dError::ComHeightWithoutCop)),
        None => None,
    };
    let layout = Layout {
        options: read_options(delimiter, decimal, skip_lines, time_unit, rate)?,
        tilt_file,
        tilt_columns,
        c3d: C3dOptions {
            sway,
            axes: SagittalAxes::parse(sagittal_axes).map_err(c3d_error)?,
            defaults: sagittal_axes.trim() == "x,z" && com_height.is_none(),
        },
        text_defaults: delimiter == "auto"
            && decimal == "."
            && skip_lines == 0
            && time_unit.is_none()
            && rate.is_none(),
    };
    let bins = self::bins(bins)?;
    let Some(measured) = measured.filter(|m| !m.is_none()) else {
        let mut request = ModelFrfRequest {
            sequence: self::sequence(sequence.unwrap_or("peterka242"))?,
            state_duration,
            max_frequency,
            bins,
            ..ModelFrfRequest::default()
        };
        match peak_to_peak {
            Some(Amplitudes::One(a)) => request.peak_to_peak = vec![a],
            Some(Amplitudes::Many(list)) => request.peak_to_peak = list,
            None => {}
        }
        request.check().map_err(model_frf_error)?;
        let (model, source) = input::model(params)?;
        let model = with_delay(model, delay)?;
        let warning =
            steady_state_or_warning(py, &model, &delay_source(delay, &source), allow_unstable)?;
        let mut frf = py
            .detach(|| model_frf(&model, &request))
            .map_err(model_frf_error)?;
        if as_frame {
            let table = frames::frame(py, "dec.frf", frames::model_frf_table(&frf))?;
            if let Some(warning) = warning {
                table.getattr("attrs")?.set_item("warning", warning)?;
            }
            return Ok(table);
        }
        frf.warning = warning;
        return frames::with_columns(&to_python(py, &frf)?);
    };
    let stimulus = match (sequence, cycle) {
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err(
                "cycle: give the stimulus as sequence (a PRTS) or as cycle, not both",
            ))
        }
        (Some("auto"), None) => CycleSpec::Auto,
        (Some(name), None) => CycleSpec::Prts {
            sequence: self::sequence(name)?,
            state_duration,
        },
        (None, Some(cycle)) => CycleSpec::Cycle {
            cycle,
            harmonics: match harmonics {
                "odd" => Harmonics::Odd,
                "all" => Harmonics::All,
                other => {
                    return Err(PyValueError::new_err(format!(
                        "harmonics {other:?}: expected \"odd\" or \"all\""
                    )))
                }
            },
        },
        (None, None) => {
            return Err(PyValueError::new_err(
                "measured needs the stimulus cycle: cycle=S or sequence=\"peterka242\"/\"prts80\" with state_duration",
            ))
        }
    };
    let request = MeasuredRequest {
        stimulus,
        units: match units {
            "rad" => Units::Rad,
            "deg" => Units::Deg,
            other => {
                return Err(PyValueError::new_err(format!(
                    "units {other:?}: expected \"rad\" or \"deg\""
                )))
            }
        },
        resample,
        jitter_tolerance,
        max_frequency,
        bins,
        skip: match (skip_cycles, skip) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "skip: give skip (seconds) or skip_cycles, not both",
                ))
            }
            (_, Some(seconds)) => Skip::Seconds(seconds),
            (Some(cycles), None) => Skip::Cycles(cycles),
            (None, None) => Skip::default(),
        },
        start,
        platform_lag,
    };
    let peak_to_peak = match peak_to_peak {
        None => None,
        Some(Amplitudes::One(a)) => Some(a),
        Some(Amplitudes::Many(list)) => match list.as_slice() {
            [one] => Some(*one),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "peak_to_peak {list:?}: a recording has one amplitude; give one angle"
                )))
            }
        },
    };
    request
        .check()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    request
        .check_peak_to_peak(peak_to_peak)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    if measured.is_instance_of::<PyList>() || measured.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'py, PyAny>> = measured.try_iter()?.collect::<PyResult<_>>()?;
        let mut trials = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let (recording, file) =
                recording(item, columns.clone(), fill_gaps, &layout, request.units)
                    .map_err(|e| trial_error(py, e, i))?;
            // Arrays are named by their place in the list.
            let file = if file == "measured" {
                format!("measured[{i}]")
            } else {
                file
            };
            trials.push((recording, file));
        }
        let files: Vec<String> = trials.iter().map(|(_, f)| f.clone()).collect();
        let report = py
            .detach(|| pooled_report(trials, &request, peak_to_peak))
            .map_err(|e| {
                let file = files.get(e.trial).map_or("measured", String::as_str);
                measured_error(file, e.error)
            })?;
        if as_frame {
            let table = frames::tidy(dec_signal::tidy::measured_table(
                &report.harmonics,
                &report.bins,
            ));
            return frames::frame(py, "dec.frf", table);
        }
        return frames::with_columns(&to_python(py, &report)?);
    }
    let (recording, file) = recording(measured, columns, fill_gaps, &layout, request.units)?;
    let (report, _) = py
        .detach(|| measured_report_at(recording, &file, &request, peak_to_peak))
        .map_err(|e| measured_error(&file, e))?;
    if as_frame {
        let table = frames::tidy(dec_signal::tidy::measured_table(
            &report.harmonics,
            &report.bins,
        ));
        return frames::frame(py, "dec.frf", table);
    }
    frames::with_columns(&to_python(py, &report)?)
}

/// A refusal of the measured route: about the recording `file` (named first), or about a
/// request field (named by the message).
fn measured_error(file: &str, e: MeasuredRequestError) -> PyErr {
    match e {
        MeasuredRequestError::NotUniform(e) => {
            PyValueError::new_err(format!("{file}: {e} (resample=RATE)"))
        }
        MeasuredRequestError::Recording(_)
        | MeasuredRequestError::NoTiltAmplitude
        | MeasuredRequestError::StimulusMismatch(_)
        | MeasuredRequestError::NoStimulus(_) => PyValueError::new_err(format!("{file}: {e}")),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// An error reading trial `i` of a list: a message that names `measured` names
/// `measured[i]`.
fn trial_error(py: Python<'_>, e: PyErr, i: usize) -> PyErr {
    let message = e.value(py).to_string();
    match message.strip_prefix("measured") {
        Some(rest) if e.is_instance_of::<PyValueError>(py) => {
            PyValueError::new_err(format!("measured[{i}]{rest}"))
        }
        _ => e,
    }
}

/// `fill_gaps` as the reader's policy (`dec frf --fill-gaps`).
fn gap_policy(fill_gaps: bool) -> GapPolicy {
    if fill_gaps {
        GapPolicy::Interpolate
    } else {
        GapPolicy::Refuse
    }
}

/// How to read a recording file: the text layout and a separate tilt file, or a C3D
/// file's sway.
struct Layout {
    options: ReadOptions,
    tilt_file: Option<PathBuf>,
    tilt_columns: (String, String),
    c3d: C3dOptions,
    /// Whether every text-layout argument has its default (a C3D file takes none).
    text_defaults: bool,
}

/// The C3D arguments: the sway source and the sagittal axes.
struct C3dOptions {
    sway: Option<SwaySource>,
    axes: SagittalAxes,
    /// Whether sway, sagittal_axes and com_height have their defaults (a text file takes
    /// no other).
    defaults: bool,
}

/// The keyword arguments of the text layout (`dec frf --delimiter ... --rate`).
fn read_options(
    delimiter: &str,
    decimal: &str,
    skip_lines: usize,
    time_unit: Option<&str>,
    rate: Option<f64>,
) -> PyResult<ReadOptions> {
    let delimiter = match delimiter {
        "auto" => Delimiter::Auto,
        "," | "comma" => Delimiter::Comma,
        ";" | "semicolon" => Delimiter::Semicolon,
        "\t" | "tab" => Delimiter::Tab,
        "whitespace" | " " => Delimiter::Whitespace,
        other => {
            return Err(PyValueError::new_err(format!(
                "delimiter {other:?}: expected \"auto\", \",\", \";\", \"tab\" or \"whitespace\""
            )))
        }
    };
    let decimal = match decimal {
        "." => DecimalMark::Point,
        "," => DecimalMark::Comma,
        other => {
            return Err(PyValueError::new_err(format!(
                "decimal {other:?}: expected \".\" or \",\""
            )))
        }
    };
    let time_unit = match time_unit {
        None => None,
        Some(text) => Some(TimeUnit::parse(text).ok_or_else(|| {
            PyValueError::new_err(format!(
                "time_unit {text:?}: expected \"s\", \"ms\" or \"us\""
            ))
        })?),
    };
    if let Some(r) = rate {
        if !(r.is_finite() && r > 0.0) {
            return Err(PyValueError::new_err(format!(
                "rate {r}: must be a positive number of Hz"
            )));
        }
    }
    Ok(ReadOptions {
        delimiter,
        decimal,
        skip_lines,
        time_unit,
        rate,
    })
}

/// A C3D recording (`dec_signal::c3d::read_c3d`), as `dec frf --measured FILE.c3d`.
fn c3d_recording(
    path: &std::path::Path,
    columns: &(String, String, String),
    fill_gaps: bool,
    layout: &Layout,
    units: Units,
) -> PyResult<Recording> {
    let file = path.display().to_string();
    if layout.tilt_file.is_some() || !layout.text_defaults {
        return Err(PyValueError::new_err(format!(
            "{file} is a C3D file, which carries its own rates and channels: tilt_file, \
             delimiter, decimal, skip_lines, time_unit and rate are for delimited text"
        )));
    }
    let request = request_from_columns(
        [&columns.0, &columns.1, &columns.2],
        layout.c3d.sway.clone(),
        layout.c3d.axes,
        units,
        gap_policy(fill_gaps),
    )
    .map_err(|e| PyValueError::new_err(format!("{file}: {e}")))?;
    let bytes = dec_model::text_file::read_bytes(path, "recording")
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    read_c3d(&bytes, &request).map_err(|e| PyValueError::new_err(format!("{file}: {e}")))
}

/// The recording of `measured` (a CSV or C3D path, or a dict of arrays) and its name.
fn recording(
    measured: &Bound<'_, PyAny>,
    columns: (String, String, String),
    fill_gaps: bool,
    layout: &Layout,
    units: Units,
) -> PyResult<(Recording, String)> {
    let is_path = measured.is_instance_of::<PyString>() || measured.hasattr("__fspath__")?;
    if layout.c3d.sway.is_some() || !layout.c3d.defaults {
        let c3d_path = is_path && is_c3d_path(&measured.extract::<PathBuf>()?);
        if !c3d_path {
            return Err(PyValueError::new_err(
                "sway: sway, sagittal_axes and com_height are only for a C3D recording (a file named *.c3d)",
            ));
        }
    }
    if is_path {
        let path: PathBuf = measured.extract()?;
        let file = path.display().to_string();
        if is_c3d_path(&path) {
            let recording = c3d_recording(&path, &columns, fill_gaps, layout, units)?;
            return Ok((recording, file));
        }
        let names = ColumnNames {
            time: columns.0,
            tilt: columns.1,
            sway: columns.2,
        };
        let gaps = gap_policy(fill_gaps);
        if layout.tilt_file.is_none() {
            if let Some(recording) = Recording::read_regular_file(
                &path,
                dec_model::text_file::MAX_INPUT_BYTES,
                &names,
                &layout.options,
                gaps,
            ) {
                return Ok((recording, file));
            }
        }
        let text = input::read_text(&path, "recording")?;
        let recording = match &layout.tilt_file {
            None => Recording::read(&text, &names, &layout.options, gaps)
                .map_err(|e| PyValueError::new_err(format!("{file}: {e}")))?,
            Some(tilt_path) => {
                let tilt_text = input::read_text(tilt_path, "tilt")?;
                let tilt_columns = [
                    layout.tilt_columns.0.as_str(),
                    layout.tilt_columns.1.as_str(),
                ];
                Recording::read_with_tilt_file(
                    &text,
                    &names,
                    &tilt_text,
                    tilt_columns,
                    &layout.options,
                    gaps,
                )
                .map_err(|e| match e {
                    SignalError::InTiltFile(inner) => {
                        PyValueError::new_err(format!("{}: {inner}", tilt_path.display()))
                    }
                    other => PyValueError::new_err(format!("{file}: {other}")),
                })?
            }
        };
        return Ok((recording, file));
    }
    if layout.tilt_file.is_some() {
        return Err(PyValueError::new_err(
            "tilt_file: a separate tilt file goes with a recording file, not with arrays",
        ));
    }
    let Ok(dict) = measured.cast::<PyDict>() else {
        return Err(PyValueError::new_err(
            "measured: give the path of a CSV recording or a dict of arrays t, tilt, sway",
        ));
    };
    let column = |name: &str| -> PyResult<Vec<f64>> {
        dict.get_item(name)?
            .ok_or_else(|| PyValueError::new_err(format!("measured: no array {name:?}")))?
            .extract()
            .map_err(|_| {
                PyValueError::new_err(format!(
                    "measured[{name:?}]: expected a 1-D array of floats"
                ))
            })
    };
    let (time, tilt, sway) = (column("t")?, column("tilt")?, column("sway")?);
    let recording = Recording::from_samples(time, tilt, sway, gap_policy(fill_gaps))
        .map_err(|e| PyValueError::new_err(format!("measured: {e}")))?;
    Ok((recording, "measured".to_string()))
}

/// The linear tilt-to-sway frequency response H(iω) = α_BS/α_FS with the feedback delay,
/// at the dead band's two linear limits, as ``dec bode --format json`` prints it.
///
/// Give ``frequencies_rad_s`` (rad/s) or ``frequencies_hz`` (Hz), positive and
/// increasing (the phase is unwrapped along them); default 200 frequencies from 0.01 to
/// 10 rad/s, evenly spaced in log. ``delay`` (s) overrides ``controller.delay``.
/// ``as_frame=True`` returns the table of ``dec bode --format csv`` as a pandas DataFrame
/// (``ImportError`` without pandas).
///
/// Returns a dict: ``frequency_unit``, ``delay`` (τ, s), ``compensation_on`` (ρ(u) = u,
/// θ = 0) and ``compensation_off`` (ρ(u) = 0), each a dict of NumPy arrays (one entry per
/// frequency) ``frequency`` (rad/s), ``gain`` (rad/rad), ``phase_degrees``, ``real`` and
/// ``imaginary``.
#[pyfunction]
#[pyo3(signature = (params=None, *, delay=None, frequencies_rad_s=None, frequencies_hz=None, allow_unstable=false, as_frame=false))]
pub fn bode<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    delay: Option<Arg<f64>>,
    frequencies_rad_s: Option<Vec<f64>>,
    frequencies_hz: Option<Vec<f64>>,
    allow_unstable: bool,
    as_frame: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let delay = optional(delay, "delay")?;
    let (field, frequencies, unit) = match (frequencies_rad_s, frequencies_hz) {
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err(
                "frequencies_hz: give frequencies_rad_s or frequencies_hz, not both",
            ))
        }
        (None, Some(f)) => ("frequencies_hz", f, FrequencyUnit::Hertz),
        (Some(f), None) => ("frequencies_rad_s", f, FrequencyUnit::RadPerSecond),
        (None, None) => (
            "frequencies_rad_s",
            log_spaced(0.01, 10.0, 200),
            FrequencyUnit::RadPerSecond,
        ),
    };
    let (model, source) = input::model(params)?;
    let model = with_delay(model, delay)?;
    let warning =
        steady_state_or_warning(py, &model, &delay_source(delay, &source), allow_unstable)?;
    let mut report = py
        .detach(|| bode_report(&model, &frequencies, unit))
        .map_err(|e| PyValueError::new_err(format!("{field}: {e}")))?;
    if as_frame {
        let hertz = unit == FrequencyUnit::Hertz;
        let table = frames::frame(
            py,
            "dec.bode",
            frames::bode_table(&report, &frequencies, hertz),
        )?;
        if let Some(warning) = warning {
            table.getattr("attrs")?.set_item("warning", warning)?;
        }
        return Ok(table);
    }
    report.warning = warning;
    frames::with_columns(&to_python(py, &report)?)
}
