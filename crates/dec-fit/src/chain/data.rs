//! A chain fit's data: the FRF documents of several outputs, split into one dataset entry
//! per amplitude and output so the fitter's cost, search and intervals apply unchanged
//! (each entry is checked as `dec fit` checks a file).
//!
//! Two layouts are read: `dec frf --measured FILE --columns t,tilt,A,B` (top-level
//! `outputs.<name>` with `bins`, one amplitude) and `dec frf --params chain.json`
//! (`amplitudes[i].outputs.<name>`). An output is matched to the chain by name: a
//! segment's name or `phi_<segment>` (the column `dec simulate` writes), or `com` /
//! `com_angle` for the whole-body COM angle.

use dec_model::chain::ChainParams;
use serde_json::{json, Map, Value};

use super::model::ChainOutput;
use crate::error::FitError;
use crate::frf_data::{Dataset, FrfFile};

/// The dataset and, per entry, its output and a label (`file: legs at 0.0349 rad`).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainDataset {
    /// One entry per amplitude and output.
    pub data: Dataset,
    /// The output of each entry.
    pub outputs: Vec<ChainOutput>,
    /// The output's name in the file, per entry.
    pub names: Vec<String>,
}

/// The chain output `name` stands for.
pub fn chain_output(name: &str, params: &ChainParams) -> Option<ChainOutput> {
    if name == "com" || name == "com_angle" {
        return Some(ChainOutput::Com);
    }
    let bare = name.strip_prefix("phi_").unwrap_or(name);
    params
        .segments
        .iter()
        .position(|s| s.name == name || s.name == bare)
        .or_else(|| {
            // `phi_1`: a segment by its number from 1.
            bare.parse::<usize>()
                .ok()
                .filter(|&k| name.starts_with("phi_") && (1..=params.segments.len()).contains(&k))
                .map(|k| k - 1)
        })
        .map(ChainOutput::Segment)
}

/// One amplitude of a document: its index (`None` for the measured layout), the fields
/// beside its bins, and its outputs.
type Entry<'a> = (Option<usize>, Map<String, Value>, &'a Map<String, Value>);

fn not_chain(file: &str, why: &str) -> FitError {
    FitError::NotFrf {
        path: format!("{file}: outputs"),
        message: why.to_string(),
    }
}

/// Builds the dataset from chain FRF documents (name, text).
pub fn chain_dataset(
    files: &[(String, String)],
    params: &ChainParams,
) -> Result<ChainDataset, FitError> {
    let mut pieces: Vec<(String, FrfFile)> = Vec::new();
    let mut outputs = Vec::new();
    let mut names = Vec::new();
    for (file, text) in files {
        let value: Value = serde_json::from_str(text).map_err(|e| FitError::NotFrf {
            path: format!("{file}: ."),
            message: e.to_string(),
        })?;
        let object = value
            .as_object()
            .ok_or_else(|| not_chain(file, "expected a JSON object"))?;
        let stimulus = object.get("stimulus").cloned().unwrap_or(Value::Null);
        // (amplitude index or None for the measured layout, its object, its outputs)
        let mut entries: Vec<Entry<'_>> = Vec::new();
        if let Some(amplitudes) = object.get("amplitudes") {
            let amplitudes = amplitudes
                .as_array()
                .ok_or_else(|| not_chain(file, "amplitudes: expected an array"))?;
            for (i, a) in amplitudes.iter().enumerate() {
                let a = a.as_object().ok_or_else(|| {
                    not_chain(file, &format!("amplitudes[{i}]: expected an object"))
                })?;
                let outs = a.get("outputs").and_then(Value::as_object).ok_or_else(|| {
                    not_chain(
                        file,
                        &format!("amplitudes[{i}].outputs: missing (a chain's FRF from `dec frf --params chain.json`)"),
                    )
                })?;
                let mut head = Map::new();
                for key in ["peak_to_peak", "speed", "compensation", "cycles_used"] {
                    if let Some(v) = a.get(key) {
                        head.insert(key.to_string(), v.clone());
                    }
                }
                entries.push((Some(i), head, outs));
            }
        } else {
            let outs = object.get("outputs").and_then(Value::as_object).ok_or_else(|| {
                not_chain(
                    file,
                    "missing: a chain fit reads the FRFs of several outputs (`dec frf --measured FILE --columns t,tilt,A,B` or `dec frf --params chain.json`)",
                )
            })?;
            let mut head = Map::new();
            for key in ["amplitude", "cycles_used"] {
                if let Some(v) = object.get(key) {
                    head.insert(key.to_string(), v.clone());
                }
            }
            entries.push((None, head, outs));
        }
        for (index, head, outs) in entries {
            for (name, output) in outs {
                let Some(kind) = chain_output(name, params) else {
                    let segments: Vec<&str> =
                        params.segments.iter().map(|s| s.name.as_str()).collect();
                    return Err(FitError::InvalidData {
                        field: format!("{file}: outputs.{name}"),
                        message: format!(
                            "names no output of the chain (a segment {}, phi_SEGMENT, or com)",
                            segments.join(", ")
                        ),
                    });
                };
                let bins = output.get("bins").cloned().unwrap_or(Value::Null);
                let document = match index {
                    Some(_) => {
                        let mut amplitude = head.clone();
                        amplitude.insert("bins".to_string(), bins);
                        json!({ "stimulus": stimulus, "amplitudes": [Value::Object(amplitude)] })
                    }
                    None => {
                        let mut doc = head.clone();
                        doc.insert("stimulus".to_string(), stimulus.clone());
                        doc.insert("bins".to_string(), bins);
                        Value::Object(doc)
                    }
                };
                let label = match index {
                    Some(i) => format!("{file}: amplitudes[{i}].outputs.{name}"),
                    None => format!("{file}: outputs.{name}"),
                };
                let piece = FrfFile::from_json_str(&document.to_string()).map_err(|e| match e {
                    FitError::NotFrf { path, message } => FitError::NotFrf {
                        path: format!("{label}: {path}"),
                        message,
                    },
                    other => other,
                })?;
                pieces.push((label, piece));
                outputs.push(kind);
                names.push(name.clone());
            }
        }
    }
    if pieces.is_empty() {
        return Err(FitError::Options("no chain output to fit".to_string()));
    }
    let data = Dataset::from_files(&pieces)?;
    Ok(ChainDataset {
        data,
        outputs,
        names,
    })
}
