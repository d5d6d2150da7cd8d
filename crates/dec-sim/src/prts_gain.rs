//! The PRTS counterpart of the paper's gain figure: the model's binned FRF gain against
//! the tilt's peak-to-peak amplitude.
//!
//! Under a PRTS the tilt speed is only −v, 0 or +v, so the dead band passes the constant
//! fraction c(v) = max(0, 1 − θ/v) of it and the DEC is linear at each amplitude:
//! H(iω) = H_u(iω) + c(v) H_ρ(iω) ([`crate::frf`]). The compensation of the platform tilt
//! grows with v, so the sway's gain falls as the amplitude grows, as in human data
//! (Peterka 2002, J Neurophysiol 88:1097): the DEC's explanation of that non-linearity.
//! For amplitudes with v <= θ the dead band stays shut and the gain is the same.

use dec_model::Model;
use dec_signal::binning::Bin;
use dec_signal::prts::PrtsSequence;
use serde::{Deserialize, Serialize};

use crate::frf::{prts_frf, FrfError};

/// The gain at one amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainAtAmplitude {
    /// The tilt's peak-to-peak, rad.
    pub peak_to_peak: f64,
    /// The PRTS tilt speed v, rad/s.
    pub speed: f64,
    /// c(v) = max(0, 1 − θ/v).
    pub compensation: f64,
    /// |H| at each bin, in the order of [`GainAgainstAmplitude::bins`].
    pub gains: Vec<f64>,
    /// arg H at each bin, degrees (unwrapped along the bins).
    pub phases_deg: Vec<f64>,
}

/// The binned gain of the model against the PRTS amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainAgainstAmplitude {
    /// The sequence.
    pub sequence: PrtsSequence,
    /// Δ, s.
    pub state_duration: f64,
    /// θ, rad/s: the speed below which the dead band stays shut.
    pub dead_band: f64,
    /// The bins (energy-harmonic index ranges).
    pub bins: Vec<Bin>,
    /// The bins' frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// One entry per amplitude, in increasing peak-to-peak.
    pub amplitudes: Vec<GainAtAmplitude>,
    /// Per bin: whether the gain never rises from one amplitude to the next and the
    /// largest amplitude's gain is below the smallest's (the claim; floating point reports).
    pub gain_falls: Vec<bool>,
}

/// The model's binned PRTS FRF gain at each peak-to-peak amplitude (rad; sorted
/// increasing in the result) for the sequence with state duration Δ (s), over `bins`
/// (within the energy harmonics up to 2.5 Hz, [`crate::frf::DEFAULT_MAX_FREQUENCY_HZ`]).
pub fn gain_against_amplitude(
    model: &Model,
    sequence: PrtsSequence,
    state_duration: f64,
    peak_to_peaks: &[f64],
    bins: &[Bin],
) -> Result<GainAgainstAmplitude, FrfError> {
    let mut sorted = peak_to_peaks.to_vec();
    sorted.sort_by(f64::total_cmp);
    let frf = prts_frf(
        model,
        sequence,
        state_duration,
        &sorted,
        crate::frf::DEFAULT_MAX_FREQUENCY_HZ,
        bins,
    )?;
    let amplitudes: Vec<GainAtAmplitude> = frf
        .amplitudes
        .iter()
        .map(|a| GainAtAmplitude {
            peak_to_peak: a.peak_to_peak,
            speed: a.speed,
            compensation: a.compensation,
            gains: a.bins.iter().map(|b| b.gain).collect(),
            phases_deg: a.bins.iter().map(|b| b.phase_deg).collect(),
        })
        .collect();
    let gain_falls = (0..bins.len())
        .map(|b| {
            let gains: Vec<f64> = amplitudes.iter().map(|a| a.gains[b]).collect();
            gains.windows(2).all(|w| w[1] <= w[0])
                && gains.len() > 1
                && gains[gains.len() - 1] < gains[0]
        })
        .collect();
    Ok(GainAgainstAmplitude {
        sequence,
        state_duration,
        dead_band: model.params().sensory.dead_band,
        bins: bins.to_vec(),
        frequencies_hz: frf
            .amplitudes
            .first()
            .map(|a| a.bins.iter().map(|b| b.frequency_hz).collect())
            .unwrap_or_default(),
        amplitudes,
        gain_falls,
    })
}
