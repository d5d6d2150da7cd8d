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

    /// Samples at t_i = i / rate for i = 0..=round(duration · rate).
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
        Ok(StimulusSamples {
            tilt: time.iter().map(|&t| self.tilt(t)).collect(),
            tilt_speed: time.iter().map(|&t| self.tilt_speed(t)).collect(),
            time,
        })
    }
}
