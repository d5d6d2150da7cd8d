//! The FRF of a nonlinear chain (non-zero upper dead bands) under a PRTS from the Fourier
//! coefficients of its periodic orbit: H_i(iω_k) = Φ_i,k / A_k, Φ_i,k = (1/T) ∫_0^T φ_i(t)
//! e^{−iω_k t} dt over the orbit of the period map ([`super::chain_periodic_orbit`]) and A_k
//! the PRTS tilt's exact coefficient; the COM and bins as the closed form's
//! ([`crate::chain_frf`]). At every upper dead band 0 both routes compute the same FRF
//! (tested to 1e-9).
//!
//! [`chain_model_frf`] is the route every front end takes (`dec frf --params chain.json`,
//! the explorer's chain FRF): the closed form when it is exact (every upper dead band 0),
//! the period map on the [`DEFAULT_GRID_STEP`] grid otherwise.

use dec_model::chain::Chain;
use dec_signal::binning::Bin;
use dec_signal::prts::{PrtsSequence, PrtsStimulus};

use dec_model::cancel::{Cancel, Cancelled};

use super::{
    chain_periodic_orbit_with_cancel, ChainPeriodicError, ChainPeriodicInput, DEFAULT_GRID_STEP,
};
use crate::chain_frf::{assemble, chain_prts_frf, ChainFrf, ChainFrfError, ChainFrfMethod};
use crate::frf::FrfError;
use crate::frf_request::ModelFrfRequest;

/// Why the period-map FRF is not given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainPeriodicFrfError {
    /// The request is invalid (as for the closed form).
    #[error("{0}")]
    Frf(#[from] ChainFrfError),
    /// The computation was stopped by its [`Cancel`] token.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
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
    chain_prts_frf_periodic_with_cancel(
        chain,
        sequence,
        state_duration,
        peak_to_peaks,
        max_frequency_hz,
        bins,
        grid_step,
        &Cancel::never(),
    )
}

/// [`chain_prts_frf_periodic`] stopped by `cancel` (checked before each amplitude and
/// inside each orbit's Newton and GMRES loops,
/// [`super::chain_periodic_orbit_with_cancel`]): [`ChainPeriodicFrfError::Cancelled`] once
/// it is cancelled.
#[allow(clippy::too_many_arguments)]
pub fn chain_prts_frf_periodic_with_cancel(
    chain: &Chain,
    sequence: PrtsSequence,
    state_duration: f64,
    peak_to_peaks: &[f64],
    max_frequency_hz: f64,
    bins: &[Bin],
    grid_step: f64,
    cancel: &Cancel,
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
            let orbit = match chain_periodic_orbit_with_cancel(
                params,
                &ChainPeriodicInput::Prts(*stimulus),
                grid_step,
                cancel,
            ) {
                Ok(o) => o,
                Err(source) => {
                    failure = Some(match source {
                        ChainPeriodicError::Cancelled(c) => ChainPeriodicFrfError::Cancelled(c),
                        source => ChainPeriodicFrfError::Orbit {
                            peak_to_peak: stimulus.peak_to_peak,
                            source,
                        },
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

/// The chain's PRTS FRF for a checked `request` (its `bins` from
/// [`ModelFrfRequest::check`]) by the route that is exact for it: the closed form
/// ([`chain_prts_frf`], `method: closed_form`) when every upper dead band is 0, else the
/// period map on the [`DEFAULT_GRID_STEP`] grid ([`chain_prts_frf_periodic_with_cancel`],
/// `method: period_map`). `cancel` stops the period map; the closed form is checked once
/// before it starts. Stability (a periodic steady state) is the caller's to check
/// (`dec_stability::chain::require_chain_periodic_steady_state`).
pub fn chain_model_frf(
    chain: &Chain,
    request: &ModelFrfRequest,
    bins: &[Bin],
    cancel: &Cancel,
) -> Result<ChainFrf, ChainPeriodicFrfError> {
    if chain.params().has_upper_dead_band() {
        return chain_prts_frf_periodic_with_cancel(
            chain,
            request.sequence,
            request.state_duration,
            &request.peak_to_peak,
            request.max_frequency,
            bins,
            DEFAULT_GRID_STEP,
            cancel,
        );
    }
    cancel.check()?;
    Ok(chain_prts_frf(
        chain,
        request.sequence,
        request.state_duration,
        &request.peak_to_peak,
        request.max_frequency,
        bins,
    )?)
}
