//! The FRF of a nonlinear chain (non-zero upper dead bands) under a PRTS from the Fourier
//! coefficients of its periodic orbit: H_i(iω_k) = Φ_i,k / A_k, Φ_i,k = (1/T) ∫_0^T φ_i(t)
//! e^{−iω_k t} dt over the orbit of the period map ([`super::chain_periodic_orbit`]) and A_k
//! the PRTS tilt's exact coefficient; the COM and bins as the closed form's
//! ([`crate::chain_frf`]). At every upper dead band 0 both routes compute the same FRF
//! (tested to 1e-9).

use dec_model::chain::Chain;
use dec_signal::binning::Bin;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};

use super::{chain_periodic_orbit, ChainPeriodicError, ChainPeriodicInput};
use crate::chain_frf::{assemble, ChainFrf, ChainFrfError, ChainFrfMethod};
use crate::frf::FrfError;

/// Why the period-map FRF is not given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainPeriodicFrfError {
    /// The request is invalid (as for the closed form).
    #[error("{0}")]
    Frf(#[from] ChainFrfError),
    /// The orbit at one amplitude was not found.
    #[error("at peak-to-peak {peak_to_peak} rad: {source}")]
    Orbit {
        /// The amplitude, rad.
        peak_to_peak: f64,
        /// Why.
        source: ChainPeriodicError,
    },
}

/// The FRF of `chain` under the PRTS `sequence` with state duration Δ (s) at each
/// peak-to-peak amplitude (rad), by the period map on a grid of step at most `grid_step`
/// (module docs). Stability (an attracting orbit) is not assumed: Newton's failure is an
/// error.
#[allow(clippy::too_many_arguments)]
pub fn chain_prts_frf_periodic(
    chain: &Chain,
    sequence: PrtsSequence,
    state_duration: f64,
    peak_to_peaks: &[f64],
    max_frequency_hz: f64,
    bins: &[Bin],
    grid_step: f64,
) -> Result<ChainFrf, ChainPeriodicFrfError> {
    let params = chain.params();
    let mut failure: Option<ChainPeriodicFrfError> = None;
    let result = assemble(
        params,
        ChainFrfMethod::PeriodMap,
        sequence,
        state_duration,
        peak_to_peaks,
        max_frequency_hz,
        bins,
        &mut |stimulus: &PrtsStimulus, _c, harmonics, frequencies| {
            let orbit =
                match chain_periodic_orbit(params, &ChainPeriodicInput::Prts(*stimulus), grid_step)
                {
                    Ok(o) => o,
                    Err(source) => {
                        failure = Some(ChainPeriodicFrfError::Orbit {
                            peak_to_peak: stimulus.peak_to_peak,
                            source,
                        });
                        return Err(ChainFrfError::Frf(FrfError::Singular { frequency_hz: 0.0 }));
                    }
                };
            let mut out = Vec::with_capacity(harmonics.len());
            for (&k, &f) in harmonics.iter().zip(frequencies) {
                let a = stimulus.tilt_coefficient(k);
                if a.norm() == 0.0 {
                    return Err(ChainFrfError::Frf(FrfError::Singular { frequency_hz: f }));
                }
                let omega = stimulus.angular_frequency(k);
                out.push(
                    (0..params.len())
                        .map(|i| orbit.angle_coefficient(i, omega) / a)
                        .collect(),
                );
            }
            Ok((out, Some(orbit.convergence)))
        },
    );
    match (result, failure) {
        (_, Some(f)) => Err(f),
        (Ok(frf), None) => Ok(frf),
        (Err(e), None) => Err(e.into()),
    }
}
