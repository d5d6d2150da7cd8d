//! Figures of the DEC toolkit: every function takes computed data and returns an SVG
//! document as a `String`; nothing here reads or writes files (the `dec` CLI stages and
//! writes them atomically).
//!
//! The output is a pure function of the input (no clock, no randomness, no hash-map
//! order), so the same data give the same bytes and the figures are snapshot-tested.
//!
//! Modules: [`paper`] (simulation, amplitude sweep and nonlinearity figures of the
//! paper), [`region`] (the delay-free stability region over the active gains),
//! [`delay_chart`] (the stability charts of the delayed model), [`bode`] (frequency responses and
//! stimulus traces), [`frf_figure`] (the publication figure of a measured FRF: gain,
//! phase on one [`phase_branch`] and coherence, one column per amplitude, with a group's
//! subjects and band and model curves), [`fit`] (measured FRF against a fitted model, in
//! that figure), [`psd`] (power
//! spectra of noise runs) and [`reproduce`] (the two figures of `dec reproduce` that have
//! no general form).

pub mod bode;
pub mod chain_chart;
pub mod chain_frf;
pub mod chain_sim;
pub mod common;
pub mod delay_chart;
#[cfg(feature = "export")]
pub mod export;
pub mod fit;
pub mod frf_figure;
pub mod lint;
pub mod model_frf;
pub mod paper;
pub mod phase_branch;
pub mod prts_gain;
pub mod psd;
pub mod region;
pub mod reproduce;

/// A figure that cannot be drawn from its data (empty, non-finite, or axes that
/// underflow or overflow); the message says which.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

pub use paper::{
    envelope, nonlinearity_svg, simulation_svg, sweep_svg, SimulationSeries, SweepAnnotations,
    SweepPoint, MAX_POINTS_PER_CURVE,
};

pub mod figure;

impl From<figure::LayoutError> for PlotError {
    fn from(e: figure::LayoutError) -> Self {
        PlotError(format!("cannot draw plot: {}", e.0))
    }
}
