//! Sine and sum-of-sines tilt stimuli: α_FS(t) = Σ_j a_j sin(2π f_j t + φ_j) (rad), with
//! tilt speed u(t) = Σ_j 2π f_j a_j cos(2π f_j t + φ_j) (rad/s).
//!
//! Phases are given or drawn uniformly from [0, 2π) by a seeded ChaCha8 generator, so a
//! seed always gives the same stimulus (random phases keep the peak of a sum low).

use std::f64::consts::TAU;

use num_complex::Complex64;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{check, positive, SignalError};

/// A sum of sines in the tilt.
///
/// ```json
/// { "frequencies_hz": [0.1, 0.3], "amplitudes": [0.01, 0.005], "phases": [0.0, 1.0] }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SumOfSines {
    /// f_j, Hz (positive).
    pub frequencies_hz: Vec<f64>,
    /// a_j, the tilt amplitude of each component, rad (>= 0).
    pub amplitudes: Vec<f64>,
    /// φ_j, rad.
    pub phases: Vec<f64>,
}

impl SumOfSines {
    /// One sine of the given peak-to-peak tilt (rad) at `frequency_hz`, phase 0.
    pub fn sine(frequency_hz: f64, peak_to_peak: f64) -> Result<Self, SignalError> {
        let s = Self {
            frequencies_hz: vec![frequency_hz],
            amplitudes: vec![peak_to_peak / 2.0],
            phases: vec![0.0],
        };
        s.validate()?;
        Ok(s)
    }

    /// Components with phases drawn uniformly from [0, 2π) by ChaCha8 seeded with `seed`.
    pub fn with_random_phases(
        frequencies_hz: Vec<f64>,
        amplitudes: Vec<f64>,
        seed: u64,
    ) -> Result<Self, SignalError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let phases = frequencies_hz
            .iter()
            .map(|_| TAU * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
            .collect();
        let s = Self {
            frequencies_hz,
            amplitudes,
            phases,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks the lists have equal, non-zero length and every number is in range.
    pub fn validate(&self) -> Result<(), SignalError> {
        if self.frequencies_hz.is_empty() {
            return Err(SignalError::Empty("frequencies_hz"));
        }
        for (second, len) in [
            ("amplitudes", self.amplitudes.len()),
            ("phases", self.phases.len()),
        ] {
            if len != self.frequencies_hz.len() {
                return Err(SignalError::LengthMismatch {
                    first: "frequencies_hz",
                    first_len: self.frequencies_hz.len(),
                    second,
                    second_len: len,
                });
            }
        }
        for (j, ((&f, &a), &p)) in self
            .frequencies_hz
            .iter()
            .zip(&self.amplitudes)
            .zip(&self.phases)
            .enumerate()
        {
            positive(&format!("frequencies_hz[{j}]"), f)?;
            check(
                &format!("amplitudes[{j}]"),
                a,
                "a finite number >= 0",
                |v| v >= 0.0,
            )?;
            check(&format!("phases[{j}]"), p, "a finite number", |_| true)?;
        }
        // |α| ≤ Σ a_j and |u| ≤ Σ 2π f_j a_j: both finite, so every sample is.
        let peak_tilt: f64 = self.amplitudes.iter().sum();
        if !peak_tilt.is_finite() {
            return Err(SignalError::InvalidValue {
                field: "amplitudes".to_string(),
                expected: "of a finite sum",
                value: peak_tilt,
            });
        }
        let peak_speed: f64 = self.components().map(|(w, a, _)| w * a).sum();
        if !peak_speed.is_finite() {
            return Err(SignalError::InvalidValue {
                field: "frequencies_hz".to_string(),
                expected: "low enough for the amplitudes that the tilt speed \
                           Σ 2π f_j a_j is finite",
                value: peak_speed,
            });
        }
        Ok(())
    }

    fn components(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.frequencies_hz
            .iter()
            .zip(&self.amplitudes)
            .zip(&self.phases)
            .map(|((&f, &a), &p)| (TAU * f, a, p))
    }

    /// α_FS(t), rad.
    pub fn tilt(&self, t: f64) -> f64 {
        self.components()
            .map(|(w, a, p)| a * (w * t + p).sin())
            .sum()
    }

    /// u(t) = dα_FS/dt, rad/s.
    pub fn tilt_speed(&self, t: f64) -> f64 {
        self.components()
            .map(|(w, a, p)| a * w * (w * t + p).cos())
            .sum()
    }

    /// The largest angular frequency, rad/s.
    pub fn max_angular_frequency(&self) -> f64 {
        self.components().map(|(w, _, _)| w).fold(0.0, f64::max)
    }

    /// The smallest angular frequency, rad/s.
    pub fn min_angular_frequency(&self) -> f64 {
        self.components()
            .map(|(w, _, _)| w)
            .fold(f64::INFINITY, f64::min)
    }

    /// The harmonic number f_j T of each component for the cycle T, s; refuses a component
    /// that is not within 1e-9 of a whole harmonic.
    pub fn harmonic_numbers(&self, cycle: f64) -> Result<Vec<usize>, SignalError> {
        positive("cycle", cycle)?;
        self.frequencies_hz
            .iter()
            .map(|&f| {
                let k = f * cycle;
                let r = k.round();
                if r >= 1.0 && (k - r).abs() <= 1e-9 * k.max(1.0) {
                    Ok(r as usize)
                } else {
                    Err(SignalError::NotHarmonic {
                        frequency_hz: f,
                        cycle,
                    })
                }
            })
            .collect()
    }

    /// The exact Fourier coefficient of the tilt at harmonic k of the cycle T:
    /// A_k = (1/T) ∫_0^T α e^{−iω_k t} dt = Σ_{j: f_j T = k} a_j e^{iφ_j} / (2i).
    pub fn tilt_coefficient(&self, cycle: f64, harmonic: usize) -> Result<Complex64, SignalError> {
        let numbers = self.harmonic_numbers(cycle)?;
        Ok(numbers
            .iter()
            .zip(self.components())
            .filter(|(&k, _)| k == harmonic)
            .map(|(_, (_, a, p))| Complex64::from_polar(a, p) / Complex64::new(0.0, 2.0))
            .sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_is_the_derivative_of_the_tilt() {
        let s = SumOfSines::with_random_phases(vec![0.1, 0.35, 1.2], vec![0.01, 0.004, 0.001], 7)
            .expect("valid");
        let h = 1e-5;
        for i in 0..50 {
            let t = 0.37 * i as f64;
            let numeric = (s.tilt(t + h) - s.tilt(t - h)) / (2.0 * h);
            assert!((numeric - s.tilt_speed(t)).abs() < 1e-9);
        }
        let again =
            SumOfSines::with_random_phases(vec![0.1, 0.35, 1.2], vec![0.01, 0.004, 0.001], 7)
                .expect("valid");
        assert_eq!(s, again);
        assert!(s.phases.iter().all(|p| (0.0..TAU).contains(p)));
    }

    #[test]
    fn coefficient_matches_a_riemann_sum_over_the_cycle() {
        // A trigonometric polynomial: the N-point rectangle rule is exact below N/2.
        let s = SumOfSines {
            frequencies_hz: vec![0.1, 0.3],
            amplitudes: vec![0.02, 0.01],
            phases: vec![0.4, -1.0],
        };
        let cycle = 10.0;
        let n = 64;
        for k in 0..6 {
            let mut sum = Complex64::new(0.0, 0.0);
            for i in 0..n {
                let t = cycle * i as f64 / n as f64;
                sum += s.tilt(t) * Complex64::from_polar(1.0, -TAU * (k * i) as f64 / n as f64);
            }
            let exact = s.tilt_coefficient(cycle, k).expect("harmonic");
            assert!((sum / n as f64 - exact).norm() < 1e-15, "k = {k}");
        }
        assert!(matches!(
            s.tilt_coefficient(7.0, 1),
            Err(SignalError::NotHarmonic { .. })
        ));
    }

    #[test]
    fn bad_lists_are_refused() {
        let bad = SumOfSines {
            frequencies_hz: vec![0.1],
            amplitudes: vec![0.1, 0.2],
            phases: vec![0.0],
        };
        assert!(matches!(
            bad.validate(),
            Err(SignalError::LengthMismatch { .. })
        ));
        assert!(SumOfSines::sine(-1.0, 0.1).is_err());
        assert!(SumOfSines::sine(1.0, f64::NAN).is_err());
    }
}
