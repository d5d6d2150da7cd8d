//! The platform tilt speed u(t) = dα_FS/dt (rad/s) that drives the model.

use dec_signal::prts::{PrtsSequence, PrtsStimulus};
use dec_signal::sines::SumOfSines;
use serde::{Deserialize, Serialize};

use crate::error::{finite, SimError};

/// The input u(t), the support-surface tilt speed in rad/s.
///
/// Deserialises from the scenario JSON's `"input"` object, tagged by `"kind"`:
///
/// ```json
/// { "kind": "cosine", "amplitude": 0.1, "frequency": 10.0 }
/// ```
///
/// A `samples` input in a scenario file may instead name a CSV file
/// (`{"kind": "samples", "file": "u.csv"}`); reading files is the caller's job
/// (the `dec` CLI does it), this type only holds the vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Input {
    /// u = 0: the free response. (A struct variant with no fields, so that
    /// `deny_unknown_fields` rejects stray fields; serde ignores them on unit variants.)
    Zero {},
    /// u = `value` for all t.
    Constant {
        /// The tilt speed, rad/s.
        value: f64,
    },
    /// u = offset + amplitude · cos(frequency · t + phase).
    Cosine {
        /// Amplitude, rad/s.
        amplitude: f64,
        /// Angular frequency ω, rad/s.
        frequency: f64,
        /// Phase, rad (default 0).
        #[serde(default)]
        phase: f64,
        /// Offset, rad/s (default 0).
        #[serde(default)]
        offset: f64,
    },
    /// u = offset + amplitude · sin(frequency · t + phase).
    Sine {
        /// Amplitude, rad/s.
        amplitude: f64,
        /// Angular frequency ω, rad/s.
        frequency: f64,
        /// Phase, rad (default 0).
        #[serde(default)]
        phase: f64,
        /// Offset, rad/s (default 0).
        #[serde(default)]
        offset: f64,
    },
    /// u = 0 for t < `time`, `value` from `time` on.
    Step {
        /// The tilt speed after the step, rad/s.
        value: f64,
        /// The instant of the step, s.
        time: f64,
    },
    /// Samples (t_i, u_i) joined by straight lines; before the first and after
    /// the last sample u holds the end value. `t` strictly increases.
    Samples {
        /// Sample times, s, strictly increasing, at least two.
        t: Vec<f64>,
        /// Tilt speeds at those times, rad/s.
        u: Vec<f64>,
    },
    /// A pseudorandom ternary sequence (PRTS) in the tilt speed: u = v s_m on the m-th
    /// state of duration `state_duration`, v chosen so that the tilt (its integral from
    /// α_FS(0)) has the given peak-to-peak (see [`dec_signal::prts`]). u is piecewise
    /// constant, so the propagator splits steps exactly at the state boundaries.
    Prts {
        /// `peterka242` (242 states) or `prts80` (80 states).
        sequence: PrtsSequence,
        /// Δ, s.
        state_duration: f64,
        /// The tilt's peak-to-peak amplitude, rad.
        peak_to_peak: f64,
    },
    /// A sum of sines in the tilt, α_FS = Σ a_j sin(2π f_j t + φ_j) (from α_FS(0) as set
    /// by x0), so u = Σ 2π f_j a_j cos(2π f_j t + φ_j) (see [`dec_signal::sines`]).
    SumOfSines {
        /// f_j, Hz.
        frequencies_hz: Vec<f64>,
        /// a_j, tilt amplitudes, rad.
        amplitudes: Vec<f64>,
        /// φ_j, rad (default all 0).
        #[serde(default)]
        phases: Vec<f64>,
    },
}

impl Input {
    /// A sampled input, validated (see [`Input::validate`]).
    pub fn samples(t: Vec<f64>, u: Vec<f64>) -> Result<Self, SimError> {
        let input = Input::Samples { t, u };
        input.validate()?;
        Ok(input)
    }

    /// u(t) in rad/s.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Input::Zero {} => 0.0,
            Input::Constant { value } => *value,
            Input::Cosine {
                amplitude,
                frequency,
                phase,
                offset,
            } => offset + amplitude * (frequency * t + phase).cos(),
            Input::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => offset + amplitude * (frequency * t + phase).sin(),
            Input::Step { value, time } => {
                if t < *time {
                    0.0
                } else {
                    *value
                }
            }
            Input::Samples { t: ts, u } => interpolate(ts, u, t),
            Input::Prts { .. } => self.prts().map_or(f64::NAN, |p| p.tilt_speed(t)),
            Input::SumOfSines {
                frequencies_hz,
                amplitudes,
                phases,
            } => sum_of_sines_speed(frequencies_hz, amplitudes, phases, t),
        }
    }

    /// The PRTS stimulus of a `prts` input.
    pub fn prts(&self) -> Option<PrtsStimulus> {
        match *self {
            Input::Prts {
                sequence,
                state_duration,
                peak_to_peak,
            } => Some(PrtsStimulus {
                sequence,
                state_duration,
                peak_to_peak,
            }),
            _ => None,
        }
    }

    /// The stimulus of a `sum_of_sines` input (phases defaulted to 0).
    pub fn sum_of_sines(&self) -> Option<SumOfSines> {
        match self {
            Input::SumOfSines {
                frequencies_hz,
                amplitudes,
                phases,
            } => Some(SumOfSines {
                frequencies_hz: frequencies_hz.clone(),
                amplitudes: amplitudes.clone(),
                phases: if phases.is_empty() {
                    vec![0.0; frequencies_hz.len()]
                } else {
                    phases.clone()
                },
            }),
            _ => None,
        }
    }

    /// Checks every number is finite and samples are well formed, naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        match self {
            Input::Zero {} => {}
            Input::Constant { value } => {
                finite("input.value", *value)?;
            }
            Input::Cosine {
                amplitude,
                frequency,
                phase,
                offset,
            }
            | Input::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => {
                finite("input.amplitude", *amplitude)?;
                finite("input.frequency", *frequency)?;
                finite("input.phase", *phase)?;
                finite("input.offset", *offset)?;
            }
            Input::Step { value, time } => {
                finite("input.value", *value)?;
                finite("input.time", *time)?;
            }
            Input::Samples { t, u } => {
                if t.len() != u.len() {
                    return Err(SimError::SampleLengths {
                        t: t.len(),
                        u: u.len(),
                    });
                }
                if t.len() < 2 {
                    return Err(SimError::TooFewSamples(t.len()));
                }
                for (i, (&ti, &ui)) in t.iter().zip(u).enumerate() {
                    finite(&format!("input.t[{i}]"), ti)?;
                    finite(&format!("input.u[{i}]"), ui)?;
                    if i > 0 && ti <= t[i - 1] {
                        return Err(SimError::SamplesNotIncreasing {
                            index: i,
                            value: ti,
                            previous: t[i - 1],
                        });
                    }
                }
            }
            Input::Prts { .. } => {
                if let Some(p) = self.prts() {
                    p.validate().map_err(SimError::Stimulus)?;
                }
            }
            Input::SumOfSines { .. } => {
                if let Some(s) = self.sum_of_sines() {
                    s.validate().map_err(SimError::Stimulus)?;
                }
            }
        }
        Ok(())
    }

    /// The sinusoid in normal form (ω >= 0), for `cosine` and `sine` inputs.
    pub(crate) fn harmonic(&self) -> Option<Harmonic> {
        match *self {
            Input::Cosine {
                amplitude,
                frequency,
                phase,
                offset,
            } => Some(Harmonic::new(amplitude, frequency, phase, offset, false)),
            Input::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => Some(Harmonic::new(amplitude, frequency, phase, offset, true)),
            _ => None,
        }
    }
}

/// Σ 2π f_j a_j cos(2π f_j t + φ_j) over the common length (missing phases are 0).
fn sum_of_sines_speed(frequencies_hz: &[f64], amplitudes: &[f64], phases: &[f64], t: f64) -> f64 {
    frequencies_hz
        .iter()
        .zip(amplitudes)
        .enumerate()
        .map(|(j, (&f, &a))| {
            let w = std::f64::consts::TAU * f;
            a * w * (w * t + phases.get(j).copied().unwrap_or(0.0)).cos()
        })
        .sum()
}

/// Linear interpolation in strictly increasing `ts`, holding the end values outside.
///
/// Never panics, even on samples that fail [`Input::validate`] (the fields are
/// public): unequal lengths use the common prefix, an empty table gives NaN.
pub(crate) fn interpolate(ts: &[f64], us: &[f64], t: f64) -> f64 {
    let n = ts.len().min(us.len());
    let (ts, us) = (&ts[..n], &us[..n]);
    let (Some(&first), Some(&last)) = (ts.first(), ts.last()) else {
        return f64::NAN;
    };
    if n == 1 || t <= first {
        return us[0];
    }
    if t >= last {
        return us[n - 1];
    }
    // ts[i] <= t < ts[i + 1] for valid samples; clamped so that invalid ones cannot index out.
    let i = ts.partition_point(|&s| s <= t).saturating_sub(1).min(n - 2);
    let (t0, t1, u0, u1) = (ts[i], ts[i + 1], us[i], us[i + 1]);
    between(u0, u1, fraction(t0, t1, t))
}

/// (x - a) / (b - a) for a != b, without overflow: when b - a is not finite (samples at
/// -1e308 and 1e308) the halves of the numbers, exact in binary, are used instead.
pub(crate) fn fraction(a: f64, b: f64, x: f64) -> f64 {
    let span = b - a;
    if span.is_finite() {
        (x - a) / span
    } else {
        (x * 0.5 - a * 0.5) / (b * 0.5 - a * 0.5)
    }
}

/// a + s (b - a), the point a fraction s of the way from a to b, without overflow:
/// a (1 - s) + b s when b - a is not finite.
pub(crate) fn between(a: f64, b: f64, s: f64) -> f64 {
    let difference = b - a;
    if difference.is_finite() {
        a + difference * s
    } else {
        a * (1.0 - s) + b * s
    }
}

/// A sinusoid normalised to ω >= 0 and written as
/// u = offset + amplitude · trig(ω t + phase) with trig = cos or sin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Harmonic {
    pub offset: f64,
    pub amplitude: f64,
    pub omega: f64,
    pub phase: f64,
    pub sine: bool,
}

impl Harmonic {
    fn new(amplitude: f64, frequency: f64, phase: f64, offset: f64, sine: bool) -> Self {
        if frequency >= 0.0 {
            Self {
                offset,
                amplitude,
                omega: frequency,
                phase,
                sine,
            }
        } else {
            // cos(-ωt + φ) = cos(ωt - φ); sin(-ωt + φ) = -sin(ωt - φ).
            Self {
                offset,
                amplitude: if sine { -amplitude } else { amplitude },
                omega: -frequency,
                phase: -phase,
                sine,
            }
        }
    }

    /// True when u does not vary in time.
    pub fn is_constant(&self) -> bool {
        self.omega == 0.0 || self.amplitude == 0.0
    }

    /// u(t).
    pub fn value(&self, t: f64) -> f64 {
        let psi = self.omega * t + self.phase;
        self.offset + self.amplitude * if self.sine { psi.sin() } else { psi.cos() }
    }
}
