//! The human-likeness score of the model itself: its exact FRF under a PRTS at one
//! amplitude (`frf_request::model_frf`) scored against a normative reference
//! (`dec_signal::likeness`), the computation of `dec likeness --params`.

use dec_model::Model;
use dec_signal::likeness::{LikenessError, LikenessScore, Reference};
use num_complex::Complex64;
use thiserror::Error;

use crate::frf_request::{model_frf, ModelFrfRequest, ModelFrfRequestError};

/// Why the model's score cannot be given.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelLikenessError {
    /// The score needs exactly one amplitude.
    #[error("peak_to_peak: the score is of one FRF, give exactly one amplitude (got {0})")]
    Amplitudes(usize),
    /// The FRF request is refused, or the model has no steady state.
    #[error("{0}")]
    Request(#[from] ModelFrfRequestError),
    /// The FRF does not fit the reference.
    #[error("{0}")]
    Likeness(#[from] LikenessError),
}

/// The model route's request: one amplitude (default 1° peak-to-peak, the Eurobench
/// protocol's), the standard bins up to the default frequency limit.
pub fn one_amplitude_request(
    sequence: dec_signal::prts::PrtsSequence,
    state_duration: f64,
    peak_to_peak: Option<f64>,
) -> ModelFrfRequest {
    ModelFrfRequest {
        sequence,
        state_duration,
        peak_to_peak: vec![peak_to_peak.unwrap_or_else(|| 1f64.to_radians())],
        max_frequency: crate::frf::DEFAULT_MAX_FREQUENCY_HZ,
        bins: None,
    }
}

/// The model's binned FRF `(frequency_hz, H)` for a one-amplitude request.
pub fn model_frf_bins(
    model: &Model,
    request: &ModelFrfRequest,
) -> Result<Vec<(f64, Complex64)>, ModelLikenessError> {
    if request.peak_to_peak.len() != 1 {
        return Err(ModelLikenessError::Amplitudes(request.peak_to_peak.len()));
    }
    let frf = model_frf(model, request)?;
    Ok(frf.amplitudes[0]
        .bins
        .iter()
        .map(|p| (p.frequency_hz, Complex64::new(p.re, p.im)))
        .collect())
}

/// D of the model's FRF (one amplitude of `request`) against `reference`.
pub fn model_likeness(
    model: &Model,
    request: &ModelFrfRequest,
    reference: &Reference,
) -> Result<LikenessScore, ModelLikenessError> {
    Ok(reference.score(&model_frf_bins(model, request)?)?)
}
