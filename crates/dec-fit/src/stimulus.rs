//! The PRTS stimulus as far as a fit needs it: the energy-bearing harmonics, their
//! frequencies and the tilt's power |A_k|² at each (the weights of the bin averages),
//! and the standard bins.
//!
//! The sequences are ternary maximum-length sequences (register of length n, all ones at
//! the start; the new value is the weighted sum of the register mod 3, output and shifted
//! in at the front; 2 stands for −1; rotated left by a shift). The tilt speed is v s_m on
//! the m-th state of duration Δ, so its Fourier coefficient at harmonic k of the cycle
//! T = NΔ is U_k = (v/T)(1 − e^{−iω_kΔ})/(iω_k) Σ_m s_m e^{−iω_k mΔ}, and the tilt's is
//! A_k = U_k/(iω_k) (Peterka 2002, J Neurophysiol 88:1097; Davies 1970). These are the
//! same definitions as the signal-processing crate's; the fit only needs |A_k|² up to a
//! common factor, which cancels in every bin ratio.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

/// The two standard sequences.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PrtsSequence {
    /// n = 5, weights [0, 0, 1, 2, 2], shift 37: 242 states.
    Peterka242,
    /// n = 4, weights [0, 0, 2, 1], shift 59: 80 states.
    Prts80,
}

impl PrtsSequence {
    /// (register length n, weights, rotation shift).
    pub fn register(self) -> (usize, &'static [u8], usize) {
        match self {
            PrtsSequence::Peterka242 => (5, &[0, 0, 1, 2, 2], 37),
            PrtsSequence::Prts80 => (4, &[0, 0, 2, 1], 59),
        }
    }

    /// The values s_m ∈ {−1, 0, 1} of one period, N = 3ⁿ − 1 of them.
    pub fn values(self) -> Vec<i8> {
        let (n, weights, shift) = self.register();
        let period = 3usize.pow(n as u32) - 1;
        let mut register = vec![1u8; n];
        let mut out = Vec::with_capacity(period);
        for _ in 0..period {
            let new = (register
                .iter()
                .zip(weights)
                .map(|(&r, &w)| u32::from(r) * u32::from(w))
                .sum::<u32>()
                % 3) as u8;
            out.push(if new == 2 { -1 } else { new as i8 });
            register.rotate_right(1);
            register[0] = new;
        }
        out.rotate_left(shift % period);
        out
    }

    /// The standard bins (inclusive ranges of the energy-harmonic index j, from 1): for
    /// `prts80` the 11 bins of the field (0.05 … 2.20 Hz at Δ = 0.25 s), for `peterka242`
    /// the 13 bins up to 2.2 Hz used by `dec frf`.
    pub fn standard_bins(self) -> &'static [(usize, usize)] {
        match self {
            PrtsSequence::Prts80 => &[
                (1, 1),
                (2, 2),
                (3, 4),
                (4, 5),
                (5, 7),
                (6, 9),
                (8, 11),
                (10, 13),
                (12, 16),
                (16, 20),
                (20, 25),
            ],
            PrtsSequence::Peterka242 => &[
                (1, 1),
                (2, 2),
                (3, 3),
                (4, 5),
                (6, 7),
                (8, 10),
                (11, 14),
                (15, 19),
                (20, 26),
                (27, 35),
                (36, 46),
                (47, 61),
                (62, 72),
            ],
        }
    }
}

/// A PRTS stimulus without its amplitude: which sequence and the state duration Δ (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrtsShape {
    /// The sequence.
    pub sequence: PrtsSequence,
    /// Δ, the duration of one state, s.
    pub state_duration: f64,
}

impl PrtsShape {
    /// The number of states N.
    pub fn states(&self) -> usize {
        3usize.pow(self.sequence.register().0 as u32) - 1
    }

    /// The cycle T = NΔ, s.
    pub fn cycle(&self) -> f64 {
        self.states() as f64 * self.state_duration
    }

    /// The harmonic k of the energy-bearing harmonic j (j = 1, 2, …): the odd k that are
    /// not multiples of N, in increasing order.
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

    /// |A_k|² up to a factor common to all k: |1 − e^{−iω_kΔ}|² |Σ_m s_m e^{−iω_k mΔ}|² / ω_k⁴.
    /// The phases 2π(k m mod N)/N are reduced exactly before the cosine.
    pub fn tilt_power(&self, harmonic: usize, values: &[i8]) -> f64 {
        let n = values.len();
        let (mut re, mut im) = (0.0, 0.0);
        for (m, &s) in values.iter().enumerate() {
            if s != 0 {
                let phase = TAU * ((harmonic % n) * m % n) as f64 / n as f64;
                re += f64::from(s) * phase.cos();
                im -= f64::from(s) * phase.sin();
            }
        }
        let step = TAU * (harmonic % n) as f64 / n as f64;
        let piece = 2.0 - 2.0 * step.cos();
        let omega = TAU * harmonic as f64 / self.cycle();
        (re * re + im * im) * piece / omega.powi(4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Structural: full period, zero sum, the antisymmetry s_{m+N/2} = −s_m that puts all
    /// energy at odd harmonics, and the first values of the 242-state sequence.
    #[test]
    fn sequences_are_antisymmetric_m_sequences() {
        for seq in [PrtsSequence::Peterka242, PrtsSequence::Prts80] {
            let s = seq.values();
            let n = s.len();
            assert_eq!(s.iter().map(|&v| i32::from(v)).sum::<i32>(), 0);
            for i in 0..n / 2 {
                assert_eq!(s[i + n / 2], -s[i]);
            }
            let shape = PrtsShape {
                sequence: seq,
                state_duration: 0.25,
            };
            assert!(shape.tilt_power(2, &s) < 1e-20 * shape.tilt_power(1, &s));
            assert!(shape.tilt_power(3, &s) > 0.0);
        }
        assert_eq!(
            &PrtsSequence::Peterka242.values()[..6],
            &[1, 0, 1, -1, -1, 0]
        );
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
        for (&(a, b), w) in PrtsSequence::Prts80.standard_bins().iter().zip(want) {
            let mean = (a..=b)
                .map(|j| shape.frequency_hz(shape.harmonic(j)))
                .sum::<f64>()
                / (b + 1 - a) as f64;
            assert!((mean - w).abs() < 1e-12);
        }
    }
}
