//! The frequency response from a recording (Peterka 2002; Bendat & Piersol, ch. 9):
//! drop the first cycle(s) (transient), split the rest into whole cycles, DFT each at the
//! stimulus harmonics, average the auto- and cross-spectra over cycles, bin, then
//! H = G_xy / G_xx, coherence γ² = |G_xy|² / (G_xx G_yy) and 95% confidence bounds from
//! the F distribution with ν = 2 × cycles × harmonics-in-bin degrees of freedom.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::binning::{bin_frequency, check_bins, Bin};
use crate::error::{positive, SignalError};
use crate::frf::{confidence_bounds, confidence_radius_95, frf_points};
use crate::spectrum::{average_spectra, cycle_coefficients_pair, AveragedSpectra};

/// Cycles a recording needs with the default window: one dropped as transient and at
/// least two averaged.
pub const MIN_CYCLES: usize = 3;

/// Cycles that must remain to be averaged after the skipped ones.
pub const MIN_AVERAGED_CYCLES: usize = 2;

/// Where the cycles of a recording lie (sample indices of the uniform recording). Cycle
/// c of the tilt is samples [tilt_start + c n, tilt_start + (c + 1) n), the sway's the
/// same from `sway_start` (later by the platform lag); cycles c < `skip_cycles` are
/// dropped as transient, the rest up to the last whole cycle of both averaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Window {
    /// Cycles dropped at the start.
    pub skip_cycles: usize,
    /// The tilt's first sample of cycle 0.
    pub tilt_start: usize,
    /// The sway's first sample of cycle 0.
    pub sway_start: usize,
}

impl Default for Window {
    /// One cycle dropped, both signals from the first sample.
    fn default() -> Self {
        Self {
            skip_cycles: 1,
            tilt_start: 0,
            sway_start: 0,
        }
    }
}

/// How close cycle × rate must be to a whole number of samples (relative).
pub const WHOLE_CYCLE_TOLERANCE: f64 = 1e-6;

/// One estimated FRF point with its statistics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeasuredPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Re H.
    pub re: f64,
    /// Im H.
    pub im: f64,
    /// |H|.
    pub gain: f64,
    /// arg H, degrees, unwrapped along the list.
    pub phase_deg: f64,
    /// γ² = |G_xy|² / (G_xx G_yy).
    pub coherence: f64,
    /// [lower, upper] 95% bounds on the gain (null when ν <= 2).
    pub gain_ci95: [Option<f64>; 2],
    /// [lower, upper] 95% bounds on the phase, degrees (null when ν <= 2).
    pub phase_ci95_deg: [Option<f64>; 2],
    /// Degrees of freedom ν = 2 × cycles × harmonics.
    pub dof: usize,
    /// The relative radius r of the 95% confidence circle |H − Ĥ| <= r|Ĥ| (null when ν <= 2).
    pub ci95_radius: Option<f64>,
    /// For a bin: its first energy-harmonic index j (from 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first: Option<usize>,
    /// For a bin: its last energy-harmonic index j.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last: Option<usize>,
}

/// The FRF estimated from a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredFrf {
    /// The stimulus cycle, s.
    pub cycle: f64,
    /// Samples per cycle.
    pub samples_per_cycle: usize,
    /// Whole cycles in the recording (a trailing part cycle is ignored).
    pub cycles_recorded: usize,
    /// Cycles averaged (all but the first).
    pub cycles_used: usize,
    /// At each stimulus harmonic.
    pub harmonics: Vec<MeasuredPoint>,
    /// At each bin.
    pub bins: Vec<MeasuredPoint>,
}

/// The number of samples in one cycle, refusing a cycle that is not whole or too long.
pub fn samples_per_cycle(
    cycle: f64,
    rate: f64,
    available: usize,
    duration: f64,
) -> Result<usize, SignalError> {
    positive("cycle", cycle)?;
    positive("rate", rate)?;
    let exact = cycle * rate;
    let n = exact.round();
    if (exact - n).abs() > WHOLE_CYCLE_TOLERANCE * exact.max(1.0) || n < 4.0 {
        return Err(SignalError::CycleNotWhole {
            cycle,
            rate,
            samples: exact,
        });
    }
    if n > available as f64 {
        return Err(SignalError::CycleLongerThanRecording { cycle, duration });
    }
    Ok(n as usize)
}

/// The FRF from uniformly sampled tilt (input) and sway (output) at `rate` Hz, for a
/// stimulus with the given `cycle` (s) and energy `harmonics` k (ascending; numbered
/// j = 1, 2, … for the bins). The recording must start at a cycle boundary of the
/// stimulus only for the phase of the cycles, not for H (a common delay cancels).
pub fn measured_frf(
    tilt: &[f64],
    sway: &[f64],
    rate: f64,
    cycle: f64,
    harmonics: &[usize],
    bins: &[Bin],
) -> Result<MeasuredFrf, SignalError> {
    measured_frf_in(tilt, sway, rate, cycle, harmonics, bins, &Window::default())
}

/// [`measured_frf`] over the cycles of `window`: the tilt's cycles from
/// `window.tilt_start`, the sway's from `window.sway_start`, the first
/// `window.skip_cycles` dropped. `cycles_recorded` counts the whole cycles both signals
/// have from their starts.
pub fn measured_frf_in(
    tilt: &[f64],
    sway: &[f64],
    rate: f64,
    cycle: f64,
    harmonics: &[usize],
    bins: &[Bin],
    window: &Window,
) -> Result<MeasuredFrf, SignalError> {
    if tilt.len() != sway.len() {
        return Err(SignalError::LengthMismatch {
            first: "tilt",
            first_len: tilt.len(),
            second: "sway",
            second_len: sway.len(),
        });
    }
    if harmonics.is_empty() {
        return Err(SignalError::Empty("harmonics"));
    }
    let duration = tilt.len() as f64 / rate;
    let n = samples_per_cycle(cycle, rate, tilt.len(), duration)?;
    let available = |start: usize| tilt.len().saturating_sub(start) / n;
    let cycles = available(window.tilt_start).min(available(window.sway_start));
    let needed = window.skip_cycles.saturating_add(MIN_AVERAGED_CYCLES);
    if cycles < needed {
        return Err(SignalError::TooFewCycles {
            cycles,
            cycle,
            needed,
            skipped: window.skip_cycles,
        });
    }
    for &k in harmonics {
        if 2 * k >= n {
            return Err(SignalError::AboveNyquist {
                harmonic: k,
                frequency_hz: k as f64 / cycle,
                nyquist_hz: rate / 2.0,
            });
        }
    }
    check_bins(bins, harmonics.len())?;
    let from = window.skip_cycles * n;
    let to = cycles * n;
    let (x, y) = cycle_coefficients_pair(
        &tilt[window.tilt_start + from..window.tilt_start + to],
        &sway[window.sway_start + from..window.sway_start + to],
        n,
        harmonics,
    );
    let spectra = average_spectra(&x, &y);
    let frequencies: Vec<f64> = harmonics.iter().map(|&k| k as f64 / cycle).collect();
    let harmonic_bins: Vec<Bin> = (1..=harmonics.len()).map(|j| Bin::new(j, j)).collect();
    Ok(MeasuredFrf {
        cycle,
        samples_per_cycle: n,
        cycles_recorded: cycles,
        cycles_used: spectra.cycles,
        harmonics: estimate(&spectra, &frequencies, &harmonic_bins),
        bins: estimate(&spectra, &frequencies, bins)
            .into_iter()
            .zip(bins)
            .map(|(p, b)| MeasuredPoint {
                first: Some(b.first),
                last: Some(b.last),
                ..p
            })
            .collect(),
    })
}

/// H, γ² and the bounds for each bin of the averaged spectra.
pub fn estimate(
    spectra: &AveragedSpectra,
    frequencies_hz: &[f64],
    bins: &[Bin],
) -> Vec<MeasuredPoint> {
    let mut values = Vec::with_capacity(bins.len());
    let mut stats = Vec::with_capacity(bins.len());
    for bin in bins {
        let range = bin.positions();
        let gxy: Complex64 = spectra.cross[range.clone()].iter().sum();
        let gxx: f64 = spectra.input_power[range.clone()].iter().sum();
        let gyy: f64 = spectra.output_power[range].iter().sum();
        values.push(gxy / gxx);
        // |G_xy|² <= G_xx G_yy (Cauchy–Schwarz), so γ² <= 1; rounding can push the
        // quotient a few ulps above 1 when the cycles are identical (noise-free data).
        let coherence = (gxy.norm_sqr() / (gxx * gyy)).min(1.0);
        let dof = 2 * spectra.cycles * bin.len();
        stats.push((coherence, dof));
    }
    let freqs: Vec<f64> = bins
        .iter()
        .map(|b| bin_frequency(b, frequencies_hz))
        .collect();
    frf_points(&freqs, &values)
        .into_iter()
        .zip(stats)
        .map(|(p, (coherence, dof))| {
            let radius = confidence_radius_95(coherence, dof as f64);
            let finite = radius.is_finite().then_some(radius);
            let (gain, phase) = match finite {
                Some(r) => {
                    let (g, ph) = confidence_bounds(p.gain, p.phase_deg, r);
                    ([Some(g[0]), Some(g[1])], [Some(ph[0]), Some(ph[1])])
                }
                None => ([None, None], [None, None]),
            };
            MeasuredPoint {
                frequency_hz: p.frequency_hz,
                re: p.re,
                im: p.im,
                gain: p.gain,
                phase_deg: p.phase_deg,
                coherence,
                gain_ci95: gain,
                phase_ci95_deg: phase,
                dof,
                ci95_radius: finite,
                first: None,
                last: None,
            }
        })
        .collect()
}
