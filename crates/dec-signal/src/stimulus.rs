//! A tilt stimulus of either kind, and its samples on a uniform grid.

use serde::{Deserialize, Serialize};

use crate::error::{positive, SignalError};
use crate::prts::PrtsStimulus;
use crate::sines::SumOfSines;

/// The most samples [`Stimulus::sample`] produces (10⁸).
pub const MAX_SAMPLES: usize = 100_000_000;

/// A support-tilt stimulus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Stimulus {
    /// A pseudorandom ternary sequence in the tilt speed.
    Prts(PrtsStimulus),
    /// A sum of sines in the tilt.
    SumOfSines(SumOfSines),
}

/// Samples of a stimulus: time, tilt and tilt speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StimulusSamples {
    /// t_i = i / rate, s.
    pub time: Vec<f64>,
    /// α_FS(t_i), rad.
    pub tilt: Vec<f64>,
    /// u(t_i) = dα_FS/dt, rad/s (for a PRTS, the value of the state that starts at t_i).
    pub tilt_speed: Vec<f64>,
}

impl Stimulus {
    /// Checks the stimulus's fields.
    pub fn validate(&self) -> Result<(), SignalError> {
        match self {
            Stimulus::Prts(p) => p.validate(),
            Stimulus::SumOfSines(s) => s.validate(),
        }
    }

    /// α_FS(t), rad.
    pub fn tilt(&self, t: f64) -> f64 {
        match self {
            Stimulus::Prts(p) => p.tilt(t),
            Stimulus::SumOfSines(s) => s.tilt(t),
        }
    }

    /// u(t), rad/s.
    pub fn tilt_speed(&self, t: f64) -> f64 {
        match self {
            Stimulus::Prts(p) => p.tilt_speed(t),
            Stimulus::SumOfSines(s) => s.tilt_speed(t),
        }
    }

    /// Samples at t_i = i / rate for i = 0..=round(duration · rate); a PRTS sample's state
    /// is decided exactly ([`crate::prts::SampleStates`]). Every sample is finite.
    pub fn sample(&self, rate: f64, duration: f64) -> Result<StimulusSamples, SignalError> {
        self.validate()?;
        positive("rate", rate)?;
        positive("duration", duration)?;
        let count = (duration * rate).round() + 1.0;
        if count.is_nan() || count > MAX_SAMPLES as f64 {
            return Err(SignalError::InvalidValue {
                field: "duration × rate".to_string(),
                expected: "at most 10^8 samples",
                value: count,
            });
        }
        let count = count as usize;
        let time: Vec<f64> = (0..count).map(|i| i as f64 / rate).collect();
        let (tilt, tilt_speed) = match self {
            // Each sample's state by integer arithmetic, not by t_i / Δ in floating point.
            Stimulus::Prts(p) => p.samples(rate, count),
            Stimulus::SumOfSines(s) => (
                time.iter().map(|&t| s.tilt(t)).collect(),
                time.iter().map(|&t| s.tilt_speed(t)).collect(),
            ),
        };
        // The checks above bound every sample; this guard keeps any non-finite number
        // out of a stimulus file whatever the parameters.
        if let Some(&bad) = tilt.iter().chain(&tilt_speed).find(|v| !v.is_finite()) {
            return Err(SignalError::InvalidValue {
                field: "the stimulus samples".to_string(),
                expected: "finite (choose a smaller amplitude or speed)",
                value: bad,
            });
        }
        Ok(StimulusSamples {
            tilt,
            tilt_speed,
            time,
        })
    }
}

/// The most samples [`generate`] produces (10⁷: 28 h at 100 Hz), the `dec stimulus` limit.
pub const MAX_GENERATED_SAMPLES: f64 = 1e7;

/// What `dec stimulus` (and `dec.stimulus` in Python) is asked for: a stimulus kind with
/// its parameters and its length (whole cycles, or a duration for a sum of sines).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StimulusRequest {
    /// A PRTS in the tilt speed (Peterka 2002), `cycles` whole cycles of N Δ.
    Prts {
        /// The sequence.
        sequence: crate::prts::PrtsSequence,
        /// Δ, s.
        state_duration: f64,
        /// The tilt's peak-to-peak, rad.
        peak_to_peak: f64,
        /// Whole cycles.
        cycles: u32,
    },
    /// One sine in the tilt, α = (A/2) sin(2π f t), `cycles` whole periods.
    Sine {
        /// f, Hz.
        frequency_hz: f64,
        /// A, the tilt's peak-to-peak, rad.
        peak_to_peak: f64,
        /// Whole periods.
        cycles: u32,
    },
    /// A sum of sines in the tilt, α = Σ a_j sin(2π f_j t + φ_j), over `duration`.
    SumOfSines {
        /// f_j, Hz.
        frequencies_hz: Vec<f64>,
        /// a_j, rad.
        amplitudes: Vec<f64>,
        /// φ_j, rad (default: all 0, or drawn from `seed`).
        phases: Option<Vec<f64>>,
        /// Draw the phases uniformly from [0, 2π) with this ChaCha8 seed.
        seed: Option<u64>,
        /// Duration, s.
        duration: f64,
    },
}

/// A generated stimulus: its description and its samples, the JSON of
/// `dec stimulus --format json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StimulusSignal {
    /// The stimulus.
    pub stimulus: Stimulus,
    /// Samples per second, Hz.
    pub rate: f64,
    /// t_i = i / rate, s.
    pub t: Vec<f64>,
    /// α_FS(t_i), rad.
    pub tilt: Vec<f64>,
    /// u(t_i), rad/s.
    pub tilt_speed: Vec<f64>,
}

/// Why a [`StimulusRequest`] is refused; every message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StimulusRequestError {
    /// A parameter of the stimulus is out of range (`kind` is prts, sine or sum-of-sines).
    #[error("{kind}: {source}")]
    Invalid {
        /// The stimulus kind as the CLI names it.
        kind: &'static str,
        /// The field at fault.
        source: SignalError,
    },
    /// Both phases and a seed for random phases.
    #[error("sum-of-sines: give phases or seed, not both")]
    PhasesAndSeed,
    /// The sampling rate is not positive and finite.
    #[error("rate {0}: must be a positive finite number of samples per second")]
    Rate(f64),
    /// The duration (from cycles or duration) is not positive and finite.
    #[error("the stimulus duration {0} s must be positive and finite (cycles or duration)")]
    Duration(f64),
    /// More than [`MAX_GENERATED_SAMPLES`] samples.
    #[error("rate {rate} over {duration} s gives more than {MAX_GENERATED_SAMPLES:e} samples")]
    TooManySamples {
        /// Hz.
        rate: f64,
        /// s.
        duration: f64,
    },
    /// Sampling failed.
    #[error("{0}")]
    Sample(SignalError),
}

impl StimulusRequest {
    /// The stimulus and its duration in s, checked.
    pub fn stimulus(&self) -> Result<(Stimulus, f64), StimulusRequestError> {
        let invalid =
            |kind: &'static str| move |source| StimulusRequestError::Invalid { kind, source };
        match self {
            StimulusRequest::Prts {
                sequence,
                state_duration,
                peak_to_peak,
                cycles,
            } => {
                let prts = PrtsStimulus {
                    sequence: *sequence,
                    state_duration: *state_duration,
                    peak_to_peak: *peak_to_peak,
                };
                prts.validate().map_err(invalid("prts"))?;
                Ok((Stimulus::Prts(prts), prts.cycle() * f64::from(*cycles)))
            }
            StimulusRequest::Sine {
                frequency_hz,
                peak_to_peak,
                cycles,
            } => {
                let sine =
                    SumOfSines::sine(*frequency_hz, *peak_to_peak).map_err(invalid("sine"))?;
                Ok((
                    Stimulus::SumOfSines(sine),
                    f64::from(*cycles) / frequency_hz,
                ))
            }
            StimulusRequest::SumOfSines {
                frequencies_hz,
                amplitudes,
                phases,
                seed,
                duration,
            } => {
                let sines = match (phases, seed) {
                    (Some(_), Some(_)) => return Err(StimulusRequestError::PhasesAndSeed),
                    (None, Some(seed)) => SumOfSines::with_random_phases(
                        frequencies_hz.clone(),
                        amplitudes.clone(),
                        *seed,
                    ),
                    (phases, None) => {
                        let s = SumOfSines {
                            phases: phases
                                .clone()
                                .unwrap_or_else(|| vec![0.0; frequencies_hz.len()]),
                            frequencies_hz: frequencies_hz.clone(),
                            amplitudes: amplitudes.clone(),
                        };
                        s.validate().map(|()| s)
                    }
                }
                .map_err(invalid("sum-of-sines"))?;
                Ok((Stimulus::SumOfSines(sines), *duration))
            }
        }
    }
}

/// The stimulus of `request` sampled at `rate` Hz over its duration: the computation
/// of `dec stimulus`.
pub fn generate(
    request: &StimulusRequest,
    rate: f64,
) -> Result<StimulusSignal, StimulusRequestError> {
    let (stimulus, duration) = request.stimulus()?;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(StimulusRequestError::Rate(rate));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(StimulusRequestError::Duration(duration));
    }
    if duration * rate + 1.0 > MAX_GENERATED_SAMPLES {
        return Err(StimulusRequestError::TooManySamples { rate, duration });
    }
    let samples = stimulus
        .sample(rate, duration)
        .map_err(StimulusRequestError::Sample)?;
    Ok(StimulusSignal {
        stimulus,
        rate,
        t: samples.time,
        tilt: samples.tilt,
        tilt_speed: samples.tilt_speed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prts::PrtsSequence;

    #[test]
    fn a_sine_request_samples_whole_periods() {
        let request = StimulusRequest::Sine {
            frequency_hz: 0.5,
            peak_to_peak: 0.02,
            cycles: 3,
        };
        let signal = generate(&request, 10.0).expect("valid");
        // 3 periods of 2 s at 10 Hz: 61 samples, ending at t = 6 s.
        assert_eq!(signal.t.len(), 61);
        assert_eq!(signal.t[60], 6.0);
        // α = 0.01 sin(π t): at t = 0.5 s the peak.
        assert!((signal.tilt[5] - 0.01).abs() < 1e-15);
    }

    #[test]
    fn bad_requests_name_the_field() {
        let prts = StimulusRequest::Prts {
            sequence: PrtsSequence::Prts80,
            state_duration: 0.25,
            peak_to_peak: -1.0,
            cycles: 1,
        };
        let message = generate(&prts, 100.0).expect_err("negative").to_string();
        assert!(message.starts_with("prts: peak_to_peak"), "{message}");
        let sine = StimulusRequest::Sine {
            frequency_hz: 1.0,
            peak_to_peak: 0.01,
            cycles: 1,
        };
        assert_eq!(generate(&sine, 0.0), Err(StimulusRequestError::Rate(0.0)));
        let both = StimulusRequest::SumOfSines {
            frequencies_hz: vec![1.0],
            amplitudes: vec![0.01],
            phases: Some(vec![0.0]),
            seed: Some(1),
            duration: 1.0,
        };
        assert_eq!(
            generate(&both, 10.0),
            Err(StimulusRequestError::PhasesAndSeed)
        );
    }
}
