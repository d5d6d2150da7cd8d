//! The PRTS stimulus as far as a fit needs it, on top of `dec-signal` (which owns the
//! sequences, their exact Fourier coefficients and the standard bins): the energy-bearing
//! harmonics, their frequencies, the tilt's power |A_k|² at each (the weights of the bin
//! averages, Peterka 2002) and the standard bins as harmonic ranges.

pub use dec_signal::prts::PrtsSequence;
use dec_signal::prts::PrtsStimulus;
use serde::{Deserialize, Serialize};

/// A PRTS stimulus without its amplitude: which sequence and the state duration Δ (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrtsShape {
    /// The sequence.
    pub sequence: PrtsSequence,
    /// Δ, the duration of one state, s.
    pub state_duration: f64,
}

impl PrtsShape {
    /// The stimulus at unit peak-to-peak tilt (1 rad).
    fn unit(&self) -> PrtsStimulus {
        PrtsStimulus {
            sequence: self.sequence,
            state_duration: self.state_duration,
            peak_to_peak: 1.0,
        }
    }

    /// The number of states N.
    pub fn states(&self) -> usize {
        self.sequence.len()
    }

    /// The cycle T = NΔ, s.
    pub fn cycle(&self) -> f64 {
        self.states() as f64 * self.state_duration
    }

    /// The harmonic k of the energy-bearing harmonic j (j = 1, 2, …): the odd k that are
    /// not multiples of N, in increasing order (`PrtsStimulus::energy_harmonics`).
    pub fn harmonic(&self, j: usize) -> usize {
        let n = self.states();
        (1..)
            .step_by(2)
            .filter(|k| k % n != 0)
            .nth(j.saturating_sub(1))
            .unwrap_or(1)
    }

    /// f_k = k / T in Hz.
    pub fn frequency_hz(&self, harmonic: usize) -> f64 {
        harmonic as f64 / self.cycle()
    }

    /// |A_k|² of the tilt at unit peak-to-peak (`PrtsStimulus::tilt_coefficient`): the
    /// bins' weights need it only up to a common factor.
    pub fn tilt_power(&self, harmonic: usize) -> f64 {
        self.unit().tilt_coefficient(harmonic).norm_sqr()
    }

    /// The speed v of the tilt with peak-to-peak `peak_to_peak` (rad): peak_to_peak / (Δ ·
    /// range of the running sums).
    pub fn speed(&self, peak_to_peak: f64) -> f64 {
        peak_to_peak / (self.state_duration * f64::from(self.sequence.tilt_range()))
    }

    /// The standard bins of the sequence as inclusive ranges (first, last) of the
    /// energy-harmonic index j (`dec_signal::binning::standard_bins`).
    pub fn standard_bins(&self) -> Vec<(usize, usize)> {
        dec_signal::binning::standard_bins(self.sequence)
            .iter()
            .map(|b| (b.first, b.last))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic numbering agrees with dec-signal's list of energy harmonics.
    #[test]
    fn harmonics_match_the_signal_crate() {
        for sequence in PrtsSequence::ALL {
            let shape = PrtsShape {
                sequence,
                state_duration: 0.25,
            };
            let listed = shape.unit().energy_harmonics(2.5);
            for (j, &k) in listed.iter().enumerate() {
                assert_eq!(shape.harmonic(j + 1), k);
            }
            assert!(shape.tilt_power(2) < 1e-20 * shape.tilt_power(1));
        }
    }

    #[test]
    fn prts80_bins_have_the_standard_frequencies() {
        let shape = PrtsShape {
            sequence: PrtsSequence::Prts80,
            state_duration: 0.25,
        };
        let want = [
            0.05, 0.15, 0.30, 0.40, 0.55, 0.70, 0.90, 1.10, 1.35, 1.75, 2.20,
        ];
        for ((a, b), w) in shape.standard_bins().into_iter().zip(want) {
            let mean = (a..=b)
                .map(|j| shape.frequency_hz(shape.harmonic(j)))
                .sum::<f64>()
                / (b + 1 - a) as f64;
            assert!((mean - w).abs() < 1e-12);
        }
    }
}
