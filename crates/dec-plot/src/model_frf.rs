//! The Bode figure of the model's PRTS FRF per tilt amplitude (`dec frf --plot`, the
//! explorer of `dec serve`): one curve per peak-to-peak amplitude of a
//! [`dec_sim::frf::ModelFrf`], labelled with the amplitude and the describing-function
//! compensation c(v), drawn by [`crate::bode::bode_svg`].

use dec_sim::frf::ModelFrf;

use crate::bode::{bode_svg, BodeCurve, BodePoint};
use crate::reproduce::sig;
use crate::PlotError;

/// The binned points of each amplitude of `frf` as Bode curves, in the report's order.
pub fn model_frf_curves(frf: &ModelFrf) -> Vec<BodeCurve> {
    frf.amplitudes
        .iter()
        .map(|a| BodeCurve {
            label: format!(
                "model, {}° p-p (c = {})",
                sig(a.peak_to_peak.to_degrees()),
                sig(a.compensation)
            ),
            points: a
                .bins
                .iter()
                .map(|p| BodePoint {
                    frequency_hz: p.frequency_hz,
                    gain: p.gain,
                    phase_deg: p.phase_deg,
                    bounds: None,
                })
                .collect(),
            measured: false,
        })
        .collect()
}

/// The figure of the model's FRF from support tilt to body sway, titled with the PRTS
/// and the delay.
pub fn model_frf_svg(frf: &ModelFrf) -> Result<String, PlotError> {
    let title = format!(
        "Model FRF from support tilt to body sway per tilt amplitude, PRTS {} (Δ = {} s), τ = {} s",
        frf.stimulus.sequence.name(),
        sig(frf.stimulus.state_duration),
        sig(frf.stimulus.delay)
    );
    bode_svg(&title, &model_frf_curves(frf))
}
