//! DFTs of whole stimulus cycles at chosen harmonics, and the cycle-averaged auto- and
//! cross-spectra of the frequency-response method (Bendat & Piersol, *Random Data*,
//! ch. 9; Peterka 2002).
//!
//! For a cycle of N uniform samples x_n the coefficient at harmonic k is
//! X_k = (1/N) Σ_n x_n e^{−2πikn/N}, the sampled counterpart of the continuous
//! (1/T)∫ x e^{−iω_k t} dt (it differs by aliasing, Σ_{m≠0} of the coefficients at k + mN).
//! Averaged over C cycles: G_xx = ⟨|X|²⟩, G_yy = ⟨|Y|²⟩, G_xy = ⟨X̄ Y⟩.

use num_complex::Complex64;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

/// DFT coefficients of consecutive whole cycles at the chosen harmonics.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleCoefficients {
    /// The harmonic numbers k.
    pub harmonics: Vec<usize>,
    /// `coefficients[c][i]`: cycle c at harmonic `harmonics[i]`.
    pub coefficients: Vec<Vec<Complex64>>,
}

/// X_k for each whole cycle of `samples_per_cycle` samples in `signal` (a trailing part
/// cycle is ignored), at each harmonic k < N/2, by one FFT per cycle (rustfft).
///
/// Harmonics at or above N/2 are the caller's to refuse; here they give NaN.
pub fn cycle_coefficients(
    signal: &[f64],
    samples_per_cycle: usize,
    harmonics: &[usize],
) -> CycleCoefficients {
    let mut planner = FftPlanner::<f64>::new();
    coefficients_with(&mut planner, signal, samples_per_cycle, harmonics)
}

/// [`cycle_coefficients`] of an input and an output signal (the tilt and sway of a
/// measured FRF) with one FFT plan for both: planning a length N computes its N
/// twiddle factors, as much work as a few of the FFTs themselves.
pub fn cycle_coefficients_pair(
    input: &[f64],
    output: &[f64],
    samples_per_cycle: usize,
    harmonics: &[usize],
) -> (CycleCoefficients, CycleCoefficients) {
    let mut planner = FftPlanner::<f64>::new();
    (
        coefficients_with(&mut planner, input, samples_per_cycle, harmonics),
        coefficients_with(&mut planner, output, samples_per_cycle, harmonics),
    )
}

/// [`cycle_coefficients`] with `planner`, which keeps the plan of each length it made.
fn coefficients_with(
    planner: &mut FftPlanner<f64>,
    signal: &[f64],
    samples_per_cycle: usize,
    harmonics: &[usize],
) -> CycleCoefficients {
    let n = samples_per_cycle;
    let mut coefficients = Vec::new();
    if n > 0 {
        let fft = planner.plan_fft_forward(n);
        let mut buffer = vec![Complex64::new(0.0, 0.0); n];
        let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        for cycle in signal.chunks_exact(n) {
            for (b, &x) in buffer.iter_mut().zip(cycle) {
                *b = Complex64::new(x, 0.0);
            }
            fft.process_with_scratch(&mut buffer, &mut scratch);
            let scale = 1.0 / n as f64;
            coefficients.push(
                harmonics
                    .iter()
                    .map(|&k| {
                        if 2 * k < n {
                            buffer[k] * scale
                        } else {
                            Complex64::new(f64::NAN, f64::NAN)
                        }
                    })
                    .collect(),
            );
        }
    }
    CycleCoefficients {
        harmonics: harmonics.to_vec(),
        coefficients,
    }
}

/// Cycle-averaged spectra at each harmonic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AveragedSpectra {
    /// The harmonic numbers k.
    pub harmonics: Vec<usize>,
    /// G_xx = ⟨|X_k|²⟩ (input, e.g. the tilt).
    pub input_power: Vec<f64>,
    /// G_yy = ⟨|Y_k|²⟩ (output, e.g. the sway).
    pub output_power: Vec<f64>,
    /// G_xy = ⟨X̄_k Y_k⟩.
    pub cross: Vec<Complex64>,
    /// The number of cycles averaged.
    pub cycles: usize,
}

/// Averages the auto- and cross-spectra of `input` and `output` over their cycles (the
/// common number of cycles; the harmonics must be the same lists).
pub fn average_spectra(input: &CycleCoefficients, output: &CycleCoefficients) -> AveragedSpectra {
    let cycles = input.coefficients.len().min(output.coefficients.len());
    let h = input.harmonics.len().min(output.harmonics.len());
    let mut gxx = vec![0.0; h];
    let mut gyy = vec![0.0; h];
    let mut gxy = vec![Complex64::new(0.0, 0.0); h];
    for (x, y) in input.coefficients.iter().zip(&output.coefficients) {
        for i in 0..h {
            gxx[i] += x[i].norm_sqr();
            gyy[i] += y[i].norm_sqr();
            gxy[i] += x[i].conj() * y[i];
        }
    }
    let scale = if cycles > 0 {
        1.0 / cycles as f64
    } else {
        f64::NAN
    };
    AveragedSpectra {
        harmonics: input.harmonics[..h].to_vec(),
        input_power: gxx.into_iter().map(|v| v * scale).collect(),
        output_power: gyy.into_iter().map(|v| v * scale).collect(),
        cross: gxy.into_iter().map(|v| v * scale).collect(),
        cycles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The FFT route against a direct O(N) sum with exactly reduced phases.
    #[test]
    fn fft_coefficients_match_the_direct_sum() {
        let n = 360;
        let signal: Vec<f64> = (0..3 * n + 17)
            .map(|i| ((i * i) % 97) as f64 / 97.0 - 0.5)
            .collect();
        let harmonics = [1usize, 2, 5, 33, 179];
        let fft = cycle_coefficients(&signal, n, &harmonics);
        assert_eq!(fft.coefficients.len(), 3);
        for (c, coeffs) in fft.coefficients.iter().enumerate() {
            for (&k, &value) in harmonics.iter().zip(coeffs) {
                let mut direct = Complex64::new(0.0, 0.0);
                for j in 0..n {
                    let phase = TAU * ((k * j) % n) as f64 / n as f64;
                    direct += signal[c * n + j] * Complex64::from_polar(1.0, -phase);
                }
                direct /= n as f64;
                assert!((direct - value).norm() < 1e-14, "k = {k}");
            }
        }
        // Structural: one plan for two signals gives each signal's own coefficients.
        let other: Vec<f64> = signal.iter().map(|v| v * v - 0.1).collect();
        let (a, b) = cycle_coefficients_pair(&signal, &other, n, &harmonics);
        assert_eq!(a, fft);
        assert_eq!(b, cycle_coefficients(&other, n, &harmonics));
        let beyond = cycle_coefficients(&signal, n, &[180]);
        assert!(beyond.coefficients[0][0].re.is_nan());
    }
}
