//! Curves as arrays and tables: the points of a frequency response (an FRF's `harmonics`
//! and `bins`, a group's `bins`, the Bode points) come back as dicts of NumPy arrays, one
//! array per field (`bins["gain"]`), not as lists of dicts; with `as_frame=True` as a
//! pandas DataFrame with the columns of the CLI's CSV (`dec frf --format csv`, `dec bode
//! --format csv`, `dec group --format long`; the measured and group tables are
//! `dec_signal::tidy`'s, the CLI's CSV of the same rows). Documents given back to the module
//! (`dec.fit(dec.frf(...))`) are read by turning those columns back into the points
//! ([`records`]).

use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// The keys whose lists of points are returned as columns (and read back from them).
pub const POINT_KEYS: [&str; 4] = ["harmonics", "bins", "compensation_on", "compensation_off"];

/// `points` (a list of dicts with the same keys) as a dict of NumPy arrays, one per key,
/// in the keys' order: numbers as float64 (a missing value, `None`, as NaN), integers as
/// int64 (as objects where some are missing), pairs such as `gain_ci95` as an (n, 2)
/// float64 array, nested dicts (a fit's `model` {re, im}) as nested columns, strings as a
/// NumPy string array. Anything else is returned unchanged.
pub fn columns<'py>(points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = points.py();
    let Ok(list) = points.cast::<PyList>() else {
        return Ok(points.clone());
    };
    let records: Vec<Bound<'py, PyDict>> = match list
        .iter()
        .map(|r| r.cast_into::<PyDict>().ok())
        .collect::<Option<Vec<_>>>()
    {
        Some(records) => records,
        None => return Ok(points.clone()),
    };
    let out = PyDict::new(py);
    let Some(first) = records.first() else {
        return Ok(out.into_any());
    };
    let np = py.import("numpy")?;
    for key in first.keys() {
        let values = records
            .iter()
            .map(|r| {
                Ok(r.get_item(&key)?
                    .unwrap_or_else(|| py.None().into_bound(py)))
            })
            .collect::<PyResult<Vec<_>>>()?;
        out.set_item(key, column(&np, values)?)?;
    }
    Ok(out.into_any())
}

fn is_number(v: &Bound<'_, PyAny>) -> bool {
    (v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>()) && !v.is_instance_of::<PyBool>()
}

fn column<'py>(
    np: &Bound<'py, PyModule>,
    values: Vec<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = np.py();
    let nan = || PyFloat::new(py, f64::NAN).into_any();
    let float = |values: Vec<Bound<'py, PyAny>>| -> PyResult<Bound<'py, PyAny>> {
        let filled: Vec<Bound<'py, PyAny>> = values
            .into_iter()
            .map(|v| if v.is_none() { nan() } else { v })
            .collect();
        np.call_method1("asarray", (PyList::new(py, filled)?, "float64"))
    };
    if values.iter().all(|v| v.is_instance_of::<PyDict>()) && !values.is_empty() {
        return columns(&PyList::new(py, values)?.into_any());
    }
    if values.iter().all(|v| v.is_instance_of::<PyBool>()) {
        return np.call_method1("asarray", (PyList::new(py, values)?, "bool"));
    }
    if values
        .iter()
        .all(|v| v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>())
    {
        return np.call_method1("asarray", (PyList::new(py, values)?, "int64"));
    }
    if values.iter().all(|v| v.is_none() || is_number(v)) {
        let ints = values
            .iter()
            .all(|v| v.is_none() || v.is_instance_of::<PyInt>());
        if ints && values.iter().any(|v| !v.is_none()) {
            return np.call_method1("asarray", (PyList::new(py, values)?, "object"));
        }
        return float(values);
    }
    if values.iter().all(|v| v.is_instance_of::<PyList>()) {
        let rows = values
            .iter()
            .map(|row| {
                let items: Vec<Bound<'py, PyAny>> = row
                    .try_iter()?
                    .map(|v| v.map(|v| if v.is_none() { nan() } else { v }))
                    .collect::<PyResult<_>>()?;
                PyList::new(py, items)
            })
            .collect::<PyResult<Vec<_>>>()?;
        if let Ok(array) = np.call_method1("asarray", (PyList::new(py, rows)?, "float64")) {
            return Ok(array);
        }
    }
    if values.iter().all(|v| v.is_instance_of::<PyString>()) {
        return np.call_method1("asarray", (PyList::new(py, values)?,));
    }
    np.call_method1("asarray", (PyList::new(py, values)?, "object"))
}

/// Replaces the lists of points at [`POINT_KEYS`] in `value` (a result dict, and the
/// dicts of its `amplitudes` and `trials` lists) by their [`columns`].
pub fn with_columns<'py>(value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if let Ok(dict) = value.cast::<PyDict>() {
        for key in POINT_KEYS {
            if let Some(points) = dict.get_item(key)? {
                dict.set_item(key, columns(&points)?)?;
            }
        }
        // A chain's FRF: each output's points under `outputs.NAME`.
        if let Some(outputs) = dict.get_item("outputs")? {
            if let Ok(outputs) = outputs.cast::<PyDict>() {
                for (_, output) in outputs.iter() {
                    with_columns(&output)?;
                }
            }
        }
        for nested in ["amplitudes", "trials", "conditions"] {
            if let Some(items) = dict.get_item(nested)? {
                if let Ok(list) = items.cast::<PyList>() {
                    for item in list.iter() {
                        with_columns(&item)?;
                    }
                }
            }
        }
    }
    Ok(value.clone())
}

/// Every list of numbers (or `None`) in `value`, at any depth, as a float64 NumPy array
/// (NaN for `None`): the spectra and frequencies of a noise report.
pub fn numeric_arrays<'py>(value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    if let Ok(dict) = value.cast::<PyDict>() {
        for (key, item) in dict.iter() {
            let replaced = numeric_arrays(&item)?;
            if !replaced.is(&item) {
                dict.set_item(key, replaced)?;
            }
        }
    } else if let Ok(list) = value.cast::<PyList>() {
        let items: Vec<Bound<'py, PyAny>> = list.iter().collect();
        if !items.is_empty() && items.iter().all(|v| v.is_none() || is_number(v)) {
            let np = py.import("numpy")?;
            let filled: Vec<Bound<'py, PyAny>> = items
                .into_iter()
                .map(|v| {
                    if v.is_none() {
                        PyFloat::new(py, f64::NAN).into_any()
                    } else {
                        v
                    }
                })
                .collect();
            return np.call_method1("asarray", (PyList::new(py, filled)?, "float64"));
        }
        for (i, item) in list.iter().enumerate() {
            let replaced = numeric_arrays(&item)?;
            if !replaced.is(&item) {
                list.set_item(i, replaced)?;
            }
        }
    }
    Ok(value.clone())
}

/// `value` with the columns at [`POINT_KEYS`] (at any depth) turned back into lists of
/// point dicts, NaN as `None`: the document as the CLI wrote it, for reading it again.
/// Everything else is returned unchanged (a new dict or list where something inside
/// changed).
pub fn records<'py>(value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    if let Ok(dict) = value.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (key, item) in dict.iter() {
            let is_points = key
                .extract::<String>()
                .is_ok_and(|k| POINT_KEYS.contains(&k.as_str()));
            let item = match item.cast::<PyDict>() {
                Ok(columns) if is_points => rows(columns)?,
                _ => records(&item)?,
            };
            out.set_item(key, item)?;
        }
        return Ok(out.into_any());
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items = value
            .try_iter()?
            .map(|v| records(&v?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(PyList::new(py, items)?.into_any());
    }
    Ok(value.clone())
}

/// The point dicts of a dict of columns (NumPy arrays, lists, or nested column dicts).
fn rows<'py>(columns: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyAny>> {
    let py = columns.py();
    let fields: Vec<(Bound<'py, PyAny>, Bound<'py, PyAny>)> = columns
        .iter()
        .map(|(k, v)| {
            let v = match v.cast::<PyDict>() {
                Ok(nested) => rows(nested)?,
                Err(_) if v.hasattr("tolist")? => v.call_method0("tolist")?,
                Err(_) => v,
            };
            Ok((k, v))
        })
        .collect::<PyResult<_>>()?;
    let n = match fields.first() {
        Some((_, v)) => v.len()?,
        None => 0,
    };
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let record = PyDict::new(py);
        for (key, values) in &fields {
            record.set_item(key, without_nan(&values.get_item(i)?)?)?;
        }
        out.push(record);
    }
    Ok(PyList::new(py, out)?.into_any())
}

/// NaN as `None`, in lists too (the JSON `null` the columns stored as NaN).
fn without_nan<'py>(value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    if let Ok(f) = value.cast::<PyFloat>() {
        if f.value().is_nan() {
            return Ok(py.None().into_bound(py));
        }
    }
    if let Ok(list) = value.cast::<PyList>() {
        let items = list
            .iter()
            .map(|v| without_nan(&v))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(PyList::new(py, items)?.into_any());
    }
    Ok(value.clone())
}

/// One column of a table.
pub enum Column {
    /// Numbers (NaN where the CSV field is empty).
    Float(Vec<f64>),
    /// Integers.
    Int(Vec<i64>),
    /// Text.
    Text(Vec<String>),
}

/// A pandas DataFrame of `table` (name, column) in order, for `function`; an `ImportError`
/// saying so when pandas is not installed.
pub fn frame<'py>(
    py: Python<'py>,
    function: &str,
    table: Vec<(&str, Column)>,
) -> PyResult<Bound<'py, PyAny>> {
    let pandas = py.import("pandas").map_err(|e| {
        PyImportError::new_err(format!(
            "as_frame=True: {function} returns a pandas DataFrame, but pandas cannot be imported ({e}); install it (pip install pandas) or leave as_frame=False for NumPy arrays"
        ))
    })?;
    let np = py.import("numpy")?;
    let data = PyDict::new(py);
    for (name, column) in table {
        let values = match column {
            Column::Float(v) => np.call_method1("asarray", (v, "float64"))?,
            Column::Int(v) => np.call_method1("asarray", (v, "int64"))?,
            Column::Text(v) => PyList::new(py, v)?.into_any(),
        };
        data.set_item(name, values)?;
    }
    pandas.call_method1("DataFrame", (data,))
}

type Table = Vec<(&'static str, Column)>;

/// The table of `dec frf --format csv` on the model route: per amplitude its harmonics
/// then its bins.
pub fn model_frf_table(frf: &dec_sim::frf::ModelFrf) -> Table {
    let (mut amplitude, mut kind) = (Vec::new(), Vec::new());
    let [mut f, mut re, mut im, mut gain, mut phase] = [(); 5].map(|_| Vec::new());
    for a in &frf.amplitudes {
        for (name, points) in [("harmonic", &a.harmonics), ("bin", &a.bins)] {
            for p in points {
                amplitude.push(a.peak_to_peak);
                kind.push(name.to_string());
                f.push(p.frequency_hz);
                re.push(p.re);
                im.push(p.im);
                gain.push(p.gain);
                phase.push(p.phase_deg);
            }
        }
    }
    vec![
        ("peak_to_peak", Column::Float(amplitude)),
        ("kind", Column::Text(kind)),
        ("frequency_hz", Column::Float(f)),
        ("re", Column::Float(re)),
        ("im", Column::Float(im)),
        ("gain", Column::Float(gain)),
        ("phase_deg", Column::Float(phase)),
    ]
}

/// The columns of a library table (`dec_signal::tidy`: the table the CLI writes as CSV).
pub fn tidy(table: dec_signal::tidy::TidyTable) -> Table {
    use dec_signal::tidy::TidyColumn;
    table
        .columns
        .into_iter()
        .map(|(name, column)| {
            let column = match column {
                TidyColumn::Float(v) => Column::Float(v),
                TidyColumn::Int(v) => Column::Int(v),
                TidyColumn::Text(v) => Column::Text(v),
            };
            (name, column)
        })
        .collect()
}

/// The table of `dec bode --format csv`: the frequencies as given (`hertz`: Hz, else
/// rad/s) and gain, phase, real and imaginary part at both dead-band limits.
pub fn bode_table(report: &dec_sim::BodeReport, listed: &[f64], hertz: bool) -> Table {
    let on = &report.compensation_on;
    let off = &report.compensation_off;
    let pick = |points: &[dec_sim::BodePoint], f: fn(&dec_sim::BodePoint) -> f64| {
        Column::Float(points.iter().map(f).collect())
    };
    vec![
        (
            if hertz {
                "frequency_hz"
            } else {
                "frequency_rad_s"
            },
            Column::Float(listed.to_vec()),
        ),
        ("gain_on", pick(on, |p| p.gain)),
        ("phase_on_deg", pick(on, |p| p.phase_degrees)),
        ("re_on", pick(on, |p| p.real)),
        ("im_on", pick(on, |p| p.imaginary)),
        ("gain_off", pick(off, |p| p.gain)),
        ("phase_off_deg", pick(off, |p| p.phase_degrees)),
        ("re_off", pick(off, |p| p.real)),
        ("im_off", pick(off, |p| p.imaginary)),
    ]
}
