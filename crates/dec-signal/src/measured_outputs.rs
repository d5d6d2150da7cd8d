//! Several sway columns of one recording (`dec frf --measured --columns t,tilt,legs,trunk`):
//! the FRF from the support tilt to each column, every one estimated as
//! [`measured_report_at`] estimates the single sway (the same stimulus check, window,
//! cycles, harmonics and bins), gathered under `outputs.<name>` in the layout of a chain's
//! model FRF (`dec frf --params chain.json`: per amplitude `outputs.<segment>` with
//! `harmonics` and `bins`), so a measured chain and its model compare output by output.
//!
//! The tilt and time columns are shared, so every column's analysis resolves the same
//! stimulus and window; [`measured_outputs_report`] checks that they do and reports them
//! once.

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use thiserror::Error;

use crate::measured::MeasuredPoint;
use crate::measured_request::{
    measured_report_at, MeasuredAmplitude, MeasuredRequest, MeasuredRequestError, MeasuredStimulus,
    RecordingInfo, WindowInfo,
};
use crate::measured_sync::SyncInfo;
use crate::recording::Recording;
use crate::tidy::{measured_table, TidyColumn, TidyTable};

/// The most sway columns one report takes.
pub const MAX_OUTPUTS: usize = 64;

/// One sway column's FRF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredOutput {
    /// At each stimulus harmonic.
    pub harmonics: Vec<MeasuredPoint>,
    /// At each bin.
    pub bins: Vec<MeasuredPoint>,
}

/// The outputs by name, in the order given (serialised as a JSON object).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredOutputs(pub Vec<(String, MeasuredOutput)>);

impl Serialize for MeasuredOutputs {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, output) in &self.0 {
            map.serialize_entry(name, output)?;
        }
        map.end()
    }
}

/// The measured FRF of several sway columns: the single-sway report's description of the
/// recording, stimulus, window and amplitude, and `outputs` in place of its `harmonics`
/// and `bins`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredOutputsReport {
    /// The recording (`gaps_filled` summed over the columns read).
    pub recording: RecordingInfo,
    /// The stimulus.
    pub stimulus: MeasuredStimulus,
    /// Whole cycles in the recording.
    pub cycles_recorded: usize,
    /// Cycles averaged.
    pub cycles_used: usize,
    /// Where the cycles lie.
    pub window: WindowInfo,
    /// Samples per cycle.
    pub samples_per_cycle: usize,
    /// The PRTS amplitude (prts stimuli only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<MeasuredAmplitude>,
    /// How the recorded tilt matched the PRTS.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sync: Option<SyncInfo>,
    /// Warnings (once, not per column).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Per sway column, by its name.
    pub outputs: MeasuredOutputs,
}

/// Why several sway columns cannot be analysed together.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeasuredOutputsError {
    /// Not between 1 and [`MAX_OUTPUTS`] columns.
    #[error("columns: {0} sway columns; give 1 to 64")]
    Count(usize),
    /// A name is empty or given twice.
    #[error("columns: sway column '{0}' {1}")]
    Name(String, &'static str),
    /// One column's analysis was refused.
    #[error("{source}")]
    Request {
        /// The column's name.
        output: String,
        /// Why.
        source: MeasuredRequestError,
    },
    /// Two columns resolved different stimuli or windows (cannot happen for columns of
    /// one recording: a guard).
    #[error("sway column '{0}' resolved another stimulus or window than '{1}'")]
    Inconsistent(String, String),
}

/// The FRF of each sway column of one recording: `columns` holds each column's name and
/// the recording read with that column as its sway (the same time and tilt). `file` names
/// the data; `peak_to_peak` as for [`measured_report_at`].
pub fn measured_outputs_report(
    columns: Vec<(String, Recording)>,
    file: &str,
    request: &MeasuredRequest,
    peak_to_peak: Option<f64>,
) -> Result<MeasuredOutputsReport, MeasuredOutputsError> {
    if columns.is_empty() || columns.len() > MAX_OUTPUTS {
        return Err(MeasuredOutputsError::Count(columns.len()));
    }
    for (i, (name, _)) in columns.iter().enumerate() {
        if name.trim().is_empty() {
            return Err(MeasuredOutputsError::Name(name.clone(), "is empty"));
        }
        if columns[..i].iter().any(|(other, _)| other == name) {
            return Err(MeasuredOutputsError::Name(name.clone(), "is named twice"));
        }
    }
    let mut first: Option<(String, MeasuredOutputsReport)> = None;
    let mut gaps = 0;
    for (name, recording) in columns {
        let (report, _) =
            measured_report_at(recording, file, request, peak_to_peak).map_err(|source| {
                MeasuredOutputsError::Request {
                    output: name.clone(),
                    source,
                }
            })?;
        gaps += report.recording.gaps_filled;
        let output = MeasuredOutput {
            harmonics: report.harmonics,
            bins: report.bins,
        };
        match &mut first {
            None => {
                first = Some((
                    name.clone(),
                    MeasuredOutputsReport {
                        recording: report.recording,
                        stimulus: report.stimulus,
                        cycles_recorded: report.cycles_recorded,
                        cycles_used: report.cycles_used,
                        window: report.window,
                        samples_per_cycle: report.samples_per_cycle,
                        amplitude: report.amplitude,
                        sync: report.sync,
                        warnings: report.warnings,
                        outputs: MeasuredOutputs(vec![(name, output)]),
                    },
                ))
            }
            Some((first_name, combined)) => {
                let same = combined.stimulus == report.stimulus
                    && combined.window == report.window
                    && combined.cycles_used == report.cycles_used
                    && combined.samples_per_cycle == report.samples_per_cycle
                    && combined.amplitude == report.amplitude;
                if !same {
                    return Err(MeasuredOutputsError::Inconsistent(name, first_name.clone()));
                }
                combined.outputs.0.push((name, output));
            }
        }
    }
    let (_, mut report) = first.ok_or(MeasuredOutputsError::Count(0))?;
    report.recording.gaps_filled = gaps;
    Ok(report)
}

/// The table of `dec frf --measured --columns t,tilt,a,b --format csv`: the single-sway
/// table ([`crate::tidy::measured_table`]) of each output, one after another, with the
/// output's name as a first column `output`.
pub fn measured_outputs_table(outputs: &MeasuredOutputs) -> TidyTable {
    let mut names = Vec::new();
    let mut combined: Option<TidyTable> = None;
    for (name, output) in &outputs.0 {
        let table = measured_table(&output.harmonics, &output.bins);
        names.extend(std::iter::repeat_n(name.clone(), table.rows()));
        match &mut combined {
            None => combined = Some(table),
            Some(all) => {
                for ((_, into), (_, from)) in all.columns.iter_mut().zip(table.columns) {
                    match (into, from) {
                        (TidyColumn::Float(a), TidyColumn::Float(b)) => a.extend(b),
                        (TidyColumn::Int(a), TidyColumn::Int(b)) => a.extend(b),
                        (TidyColumn::Text(a), TidyColumn::Text(b)) => a.extend(b),
                        // One function made both tables: the kinds agree column by column.
                        _ => {}
                    }
                }
            }
        }
    }
    let mut table = combined.unwrap_or_default();
    table.columns.insert(0, ("output", TidyColumn::Text(names)));
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measured_request::{measured_report, CycleSpec, Harmonics};

    /// A recording whose sway is `gain` times the tilt delayed by `lag` samples.
    fn recording(gain: f64, lag: usize) -> Recording {
        let rate = 50.0;
        let n = 500 * 4;
        let time: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let tilt: Vec<f64> = time
            .iter()
            .map(|t| {
                let w = 2.0 * std::f64::consts::PI * t / 10.0;
                w.sin() + 0.3 * (3.0 * w).cos()
            })
            .collect();
        let sway = (0..n).map(|i| gain * tilt[(i + n - lag) % n]).collect();
        Recording {
            lines: (1..=n as u64).collect(),
            time,
            tilt,
            sway,
            gaps_filled: 0,
            layout: Default::default(),
        }
    }

    fn request() -> MeasuredRequest {
        MeasuredRequest::new(CycleSpec::Cycle {
            cycle: 10.0,
            harmonics: Harmonics::All,
        })
    }

    #[test]
    fn each_output_is_its_single_sway_report() {
        let columns = vec![
            ("legs".to_string(), recording(0.5, 0)),
            ("trunk".to_string(), recording(2.0, 3)),
        ];
        let report = measured_outputs_report(columns, "rec", &request(), None).expect("report");
        assert_eq!(report.outputs.0.len(), 2);
        for ((name, output), (gain, lag)) in report.outputs.0.iter().zip([(0.5, 0), (2.0, 3)]) {
            let (single, _) =
                measured_report(recording(gain, lag), "rec", &request()).expect("single");
            assert_eq!(output.harmonics, single.harmonics, "{name}");
            assert_eq!(output.bins, single.bins, "{name}");
            assert_eq!(report.window, single.window);
            // The sway's gain and delay are recovered at the first harmonic.
            let h = &output.harmonics[0];
            assert!((h.gain - gain).abs() < 1e-9 * gain, "{name}: {}", h.gain);
        }
        let json = serde_json::to_value(&report).expect("json");
        assert!(json["outputs"]["legs"]["bins"].is_array());
        assert!(json.get("harmonics").is_none());
        let table = measured_outputs_table(&report.outputs);
        let single = measured_table(
            &report.outputs.0[0].1.harmonics,
            &report.outputs.0[0].1.bins,
        );
        assert_eq!(table.rows(), 2 * single.rows());
        assert_eq!(table.columns.len(), single.columns.len() + 1);
        let csv = table.to_csv();
        assert!(csv.starts_with("output,"));
        assert_eq!(
            csv.lines().filter(|l| l.starts_with("trunk,")).count(),
            single.rows()
        );
    }

    #[test]
    fn names_are_checked() {
        let twice = vec![
            ("a".to_string(), recording(1.0, 0)),
            ("a".to_string(), recording(1.0, 0)),
        ];
        let e = measured_outputs_report(twice, "rec", &request(), None).unwrap_err();
        assert_eq!(e.to_string(), "columns: sway column 'a' is named twice");
        let e = measured_outputs_report(Vec::new(), "rec", &request(), None).unwrap_err();
        assert!(matches!(e, MeasuredOutputsError::Count(0)));
    }
}
