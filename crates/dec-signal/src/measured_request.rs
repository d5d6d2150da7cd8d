//! What `dec frf --measured` (and `dec.frf` on a recording in Python) is asked for: the
//! stimulus cycle (a known PRTS, or a cycle length with odd or all harmonics), the units
//! and sampling of the recording, the frequency limit and optionally the bins;
//! [`measured_report`] turns a [`Recording`] into the report the CLI prints as JSON.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::binning::{choose_bins, standard_bins, Bin, BinChoiceError};
use crate::measured::{measured_frf, MeasuredFrf, MeasuredPoint};
use crate::prts::{PrtsSequence, PrtsStimulus};
use crate::recording::{Recording, DEFAULT_JITTER_TOLERANCE};
use crate::SignalError;

/// Units of a recording's tilt and sway.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Units {
    /// Radians.
    Rad,
    /// Degrees (converted to radians before the analysis).
    Deg,
}

/// Which harmonics of a bare cycle carry the stimulus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Harmonics {
    /// k = 1, 3, 5, ... (a PRTS).
    Odd,
    /// k = 1, 2, 3, ...
    All,
}

/// The stimulus behind a recording.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CycleSpec {
    /// A known PRTS: its energy harmonics and standard bins.
    Prts {
        /// The sequence.
        sequence: PrtsSequence,
        /// Δ, s.
        state_duration: f64,
    },
    /// Only the cycle length, s.
    Cycle {
        /// The cycle, s.
        cycle: f64,
        /// The harmonics carrying the stimulus.
        harmonics: Harmonics,
    },
}

/// A measured-FRF request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredRequest {
    /// The stimulus.
    pub stimulus: CycleSpec,
    /// Units of the tilt and sway.
    pub units: Units,
    /// Interpolate linearly onto a uniform grid at this rate, Hz.
    pub resample: Option<f64>,
    /// Without `resample`: the largest relative deviation of a sampling interval from the
    /// mean.
    pub jitter_tolerance: f64,
    /// The highest harmonic frequency, Hz.
    pub max_frequency: f64,
    /// Bins of energy-harmonic indices (from 1).
    pub bins: Option<Vec<Bin>>,
}

impl MeasuredRequest {
    /// A request for `stimulus` with the CLI's defaults (rad, no resampling, the default
    /// jitter tolerance, 2.5 Hz, standard bins).
    pub fn new(stimulus: CycleSpec) -> Self {
        Self {
            stimulus,
            units: Units::Rad,
            resample: None,
            jitter_tolerance: DEFAULT_JITTER_TOLERANCE,
            max_frequency: 2.5,
            bins: None,
        }
    }
}

/// The recording's description in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingInfo {
    /// The file (or the caller's name for the data).
    pub file: String,
    /// Data rows as given.
    pub rows: usize,
    /// Units of the tilt and sway as given.
    pub units: Units,
    /// The uniform sampling rate analysed, Hz.
    pub rate: f64,
    /// Whether the recording was resampled.
    pub resampled: bool,
    /// The largest relative deviation of a sampling interval from the mean.
    pub max_jitter: f64,
    /// Missing values filled by interpolation.
    pub gaps_filled: usize,
}

/// The stimulus's description in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredStimulus {
    /// `prts` or `cycle`.
    pub kind: &'static str,
    /// The sequence (prts only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sequence: Option<PrtsSequence>,
    /// Δ, s (prts only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state_duration: Option<f64>,
    /// The cycle, s.
    pub cycle: f64,
    /// The frequency limit, Hz.
    pub max_frequency_hz: f64,
    /// The bins used.
    pub bins: Vec<Bin>,
}

/// The measured FRF report: the JSON of `dec frf --measured`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredReport {
    /// The recording.
    pub recording: RecordingInfo,
    /// The stimulus.
    pub stimulus: MeasuredStimulus,
    /// Whole cycles in the recording.
    pub cycles_recorded: usize,
    /// Cycles averaged (all but the first).
    pub cycles_used: usize,
    /// Samples per cycle.
    pub samples_per_cycle: usize,
    /// At each stimulus harmonic.
    pub harmonics: Vec<MeasuredPoint>,
    /// At each bin.
    pub bins: Vec<MeasuredPoint>,
    /// The PRTS amplitude (prts stimuli only): what `dec fit` needs besides the bins to
    /// compute the model FRF at the same stimulus.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<MeasuredAmplitude>,
}

/// Where a measured FRF's peak-to-peak amplitude comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AmplitudeSource {
    /// Given by the caller (`--peak-to-peak`).
    Given,
    /// The recorded tilt's max − min over the cycles averaged.
    Estimated,
}

/// The PRTS amplitude of a measured FRF: peak-to-peak A_pp and state speed
/// v = A_pp / (Δ · R) (R the range of the running sums of the sequence).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeasuredAmplitude {
    /// A_pp, rad.
    pub peak_to_peak: f64,
    /// v, rad/s.
    pub speed: f64,
    /// Given or estimated.
    pub source: AmplitudeSource,
    /// The recorded tilt's max − min over the cycles averaged, rad (after unit
    /// conversion). For a PRTS sampled with its state boundaries on the sample grid this
    /// is A_pp exactly (the tilt is piecewise linear with its extremes at boundaries).
    pub recorded_peak_to_peak: f64,
}

/// The tilt's max − min over the samples after the first cycle (the cycles a measured
/// FRF averages); 0 for fewer samples.
pub fn recorded_peak_to_peak(tilt: &[f64], samples_per_cycle: usize) -> f64 {
    let used = &tilt[samples_per_cycle.min(tilt.len())..];
    if used.is_empty() {
        return 0.0;
    }
    let (lo, hi) = used
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

/// Why a measured-FRF request is refused. Field errors start with the field's name;
/// [`MeasuredRequestError::Recording`] and [`MeasuredRequestError::NotUniform`] are about
/// the recording (the caller names it).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeasuredRequestError {
    /// Δ is not positive and finite.
    #[error("state_duration {0}: the state duration must be a positive number of seconds")]
    StateDuration(f64),
    /// The cycle is not positive and finite.
    #[error("cycle {0}: must be a positive number of seconds")]
    Cycle(f64),
    /// The jitter tolerance is negative or not finite.
    #[error("jitter_tolerance {0}: must be a finite fraction >= 0")]
    JitterTolerance(f64),
    /// The resampling rate is not positive and finite.
    #[error("resample {0}: must be a positive rate in Hz")]
    Resample(f64),
    /// The frequency limit is not positive and finite.
    #[error("max_frequency {0}: must be a positive number of Hz")]
    MaxFrequency(f64),
    /// The limit lies below the first harmonic.
    #[error("max_frequency {max_frequency}: below the first harmonic of the {cycle} s cycle")]
    BelowFirstHarmonic {
        /// The limit, Hz.
        max_frequency: f64,
        /// The cycle, s.
        cycle: f64,
    },
    /// The bins asked for are malformed or reach too far.
    #[error("bins: {0}")]
    Bins(BinChoiceError),
    /// No standard bin lies below the limit.
    #[error("max_frequency {max_frequency}: {source}")]
    NoStandardBin {
        /// The limit, Hz.
        max_frequency: f64,
        /// The harmonics available.
        source: BinChoiceError,
    },
    /// The recording is not uniformly sampled (resample it).
    #[error("{0}")]
    NotUniform(SignalError),
    /// The recording cannot be analysed (too short, cycle not whole, ...).
    #[error("{0}")]
    Recording(SignalError),
    /// The given peak-to-peak amplitude is not positive and finite.
    #[error("peak_to_peak {0}: must be a positive angle in rad")]
    PeakToPeak(f64),
    /// A peak-to-peak amplitude was given for a stimulus that is not a PRTS.
    #[error(
        "peak_to_peak: an amplitude needs a PRTS stimulus (give the sequence and state duration)"
    )]
    PeakToPeakWithoutPrts,
    /// The recorded tilt does not move (no amplitude to estimate).
    #[error("the recorded tilt is constant over the cycles averaged: no PRTS amplitude to estimate (give peak_to_peak)")]
    NoTiltAmplitude,
}

impl MeasuredRequestError {
    /// The request field at fault, if one is (its name starts the message).
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::StateDuration(_) => Some("state_duration"),
            Self::Cycle(_) => Some("cycle"),
            Self::JitterTolerance(_) => Some("jitter_tolerance"),
            Self::Resample(_) => Some("resample"),
            Self::MaxFrequency(_)
            | Self::BelowFirstHarmonic { .. }
            | Self::NoStandardBin { .. } => Some("max_frequency"),
            Self::Bins(_) => Some("bins"),
            Self::PeakToPeak(_) | Self::PeakToPeakWithoutPrts => Some("peak_to_peak"),
            Self::NotUniform(_) | Self::Recording(_) | Self::NoTiltAmplitude => None,
        }
    }
}

impl MeasuredRequest {
    /// Checks the fields that need no recording (cheap, before a file is read).
    pub fn check(&self) -> Result<(), MeasuredRequestError> {
        match self.stimulus {
            CycleSpec::Prts { state_duration, .. } => {
                if !(state_duration.is_finite() && state_duration > 0.0) {
                    return Err(MeasuredRequestError::StateDuration(state_duration));
                }
            }
            CycleSpec::Cycle { cycle, .. } => {
                if !(cycle.is_finite() && cycle > 0.0) {
                    return Err(MeasuredRequestError::Cycle(cycle));
                }
            }
        }
        if !(self.jitter_tolerance.is_finite() && self.jitter_tolerance >= 0.0) {
            return Err(MeasuredRequestError::JitterTolerance(self.jitter_tolerance));
        }
        if !(self.max_frequency.is_finite() && self.max_frequency > 0.0) {
            return Err(MeasuredRequestError::MaxFrequency(self.max_frequency));
        }
        if let Some(rate) = self.resample {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(MeasuredRequestError::Resample(rate));
            }
        }
        Ok(())
    }

    /// Checks a known PRTS peak-to-peak amplitude (rad) for [`measured_report_at`]
    /// before a recording is read: it needs a PRTS stimulus and must be positive and
    /// finite. `None` (estimate it) always passes here.
    pub fn check_peak_to_peak(
        &self,
        peak_to_peak: Option<f64>,
    ) -> Result<(), MeasuredRequestError> {
        let Some(a) = peak_to_peak else {
            return Ok(());
        };
        if !matches!(self.stimulus, CycleSpec::Prts { .. }) {
            return Err(MeasuredRequestError::PeakToPeakWithoutPrts);
        }
        if !(a.is_finite() && a > 0.0) {
            return Err(MeasuredRequestError::PeakToPeak(a));
        }
        Ok(())
    }
}

/// The FRF, coherence and 95% bounds of `recording` for `request` (Peterka 2002; see
/// [`measured_frf`]): the computation of `dec frf --measured`. `file` names the data in
/// the report. Returns the report and the uniform recording analysed (after unit
/// conversion and any resampling). For a PRTS the amplitude is estimated from the
/// recorded tilt ([`measured_report_at`] takes a known one).
pub fn measured_report(
    recording: Recording,
    file: &str,
    request: &MeasuredRequest,
) -> Result<(MeasuredReport, Recording), MeasuredRequestError> {
    measured_report_at(recording, file, request, None)
}

/// [`measured_report`] with the PRTS peak-to-peak amplitude (rad) if known: the report's
/// `amplitude` is then `given`, else `estimated` as the recorded tilt's max − min over
/// the cycles averaged ([`recorded_peak_to_peak`]). An amplitude needs a PRTS stimulus.
pub fn measured_report_at(
    mut recording: Recording,
    file: &str,
    request: &MeasuredRequest,
    peak_to_peak: Option<f64>,
) -> Result<(MeasuredReport, Recording), MeasuredRequestError> {
    request.check()?;
    request.check_peak_to_peak(peak_to_peak)?;
    if request.units == Units::Deg {
        for v in recording.tilt.iter_mut().chain(recording.sway.iter_mut()) {
            *v = v.to_radians();
        }
    }
    let rows = recording.time.len();
    let (uniform, sampling) = match request.resample {
        Some(rate) => recording
            .resample(rate)
            .map_err(MeasuredRequestError::Recording)?,
        None => {
            let sampling = recording
                .check_uniform(request.jitter_tolerance)
                .map_err(MeasuredRequestError::NotUniform)?;
            (recording, sampling)
        }
    };
    let max_frequency = request.max_frequency;
    let (cycle, harmonics, standard) = match request.stimulus {
        CycleSpec::Prts {
            sequence,
            state_duration,
        } => {
            let p = PrtsStimulus {
                sequence,
                state_duration,
                peak_to_peak: 1.0,
            };
            (
                p.cycle(),
                p.energy_harmonics(max_frequency),
                Some(standard_bins(sequence)),
            )
        }
        CycleSpec::Cycle { cycle, harmonics } => {
            let top = (max_frequency * cycle + 1e-9).floor().min(1e7) as usize;
            let ks: Vec<usize> = (1..=top)
                .filter(|k| harmonics == Harmonics::All || k % 2 == 1)
                .collect();
            (cycle, ks, None)
        }
    };
    if harmonics.is_empty() {
        return Err(MeasuredRequestError::BelowFirstHarmonic {
            max_frequency,
            cycle,
        });
    }
    let bins =
        choose_bins(request.bins.as_deref(), standard, harmonics.len()).map_err(|e| match e {
            BinChoiceError::Bins(_) => MeasuredRequestError::Bins(e),
            BinChoiceError::NoStandardBin { .. } => MeasuredRequestError::NoStandardBin {
                max_frequency,
                source: e,
            },
        })?;
    let frf: MeasuredFrf = measured_frf(
        &uniform.tilt,
        &uniform.sway,
        sampling.rate,
        cycle,
        &harmonics,
        &bins,
    )
    .map_err(MeasuredRequestError::Recording)?;
    let (kind, sequence, state_duration) = match request.stimulus {
        CycleSpec::Prts {
            sequence,
            state_duration,
        } => ("prts", Some(sequence), Some(state_duration)),
        CycleSpec::Cycle { .. } => ("cycle", None, None),
    };
    let amplitude = match request.stimulus {
        CycleSpec::Prts {
            sequence,
            state_duration,
        } => {
            let recorded = recorded_peak_to_peak(&uniform.tilt, frf.samples_per_cycle);
            let (value, source) = match peak_to_peak {
                Some(a) => (a, AmplitudeSource::Given),
                None if recorded > 0.0 && recorded.is_finite() => {
                    (recorded, AmplitudeSource::Estimated)
                }
                None => return Err(MeasuredRequestError::NoTiltAmplitude),
            };
            let stimulus = PrtsStimulus {
                sequence,
                state_duration,
                peak_to_peak: value,
            };
            Some(MeasuredAmplitude {
                peak_to_peak: value,
                speed: stimulus.speed(),
                source,
                recorded_peak_to_peak: recorded,
            })
        }
        CycleSpec::Cycle { .. } => None,
    };
    let report = MeasuredReport {
        recording: RecordingInfo {
            file: file.to_string(),
            rows,
            units: request.units,
            rate: sampling.rate,
            resampled: sampling.resampled,
            max_jitter: sampling.max_jitter,
            gaps_filled: uniform.gaps_filled,
        },
        stimulus: MeasuredStimulus {
            kind,
            sequence,
            state_duration,
            cycle,
            max_frequency_hz: max_frequency,
            bins,
        },
        cycles_recorded: frf.cycles_recorded,
        cycles_used: frf.cycles_used,
        samples_per_cycle: frf.samples_per_cycle,
        harmonics: frf.harmonics,
        bins: frf.bins,
        amplitude,
    };
    Ok((report, uniform))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sway that is the tilt delayed by one sample and halved: H = 0.5 e^{-iω/rate}.
    #[test]
    fn a_scaled_delayed_copy_has_the_expected_gain() {
        let rate = 20.0;
        let cycle = 4.0;
        let n = (rate * cycle) as usize * 4;
        let time: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let signal = |t: f64| {
            (std::f64::consts::TAU * t / cycle).sin()
                + 0.3 * (3.0 * std::f64::consts::TAU * t / cycle).sin()
        };
        let tilt: Vec<f64> = time.iter().map(|&t| signal(t)).collect();
        let sway: Vec<f64> = time.iter().map(|&t| 0.5 * signal(t - 1.0 / rate)).collect();
        let recording = Recording::new(time, tilt, sway).expect("valid");
        let mut request = MeasuredRequest::new(CycleSpec::Cycle {
            cycle,
            harmonics: Harmonics::Odd,
        });
        request.max_frequency = 1.0;
        let (report, _) = measured_report(recording, "synthetic", &request).expect("analysable");
        assert_eq!(report.cycles_used, 3);
        for point in &report.harmonics[..2] {
            assert!((point.gain - 0.5).abs() < 1e-12, "{point:?}");
            // Identical cycles: γ² = 1 up to rounding, never above (a fit refuses γ² > 1).
            assert!(point.coherence <= 1.0 && point.coherence > 1.0 - 1e-12);
        }
        assert!(
            report.amplitude.is_none(),
            "a bare cycle has no PRTS amplitude"
        );
        let mut bad = request.clone();
        bad.jitter_tolerance = -1.0;
        let e = bad.check().expect_err("negative");
        assert_eq!(e.field(), Some("jitter_tolerance"));
    }
}
