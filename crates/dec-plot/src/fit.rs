//! The SVG of `dec fit --plot`: the publication figure of [`crate::frf_figure`] with one
//! column per amplitude: the measured binned FRF (markers, with the 95% intervals as
//! bars where the file gives them, and the coherence) and the fitted model (a line through
//! the same bins), gain and phase on one branch for both, so a misfit of 60° reads as 60°.
//!
//! The same fit gives the same bytes.

use num_complex::Complex64;

use crate::frf_figure::{frf_figure_svg, FrfColumn, FrfFigure, MeasuredPoint, ModelCurve};
use crate::PlotError;

/// One amplitude of the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct FitCurve {
    /// The tilt's peak-to-peak amplitude, degrees (the column's heading).
    pub peak_to_peak_deg: f64,
    /// The bins.
    pub points: Vec<FitPoint>,
}

/// One bin of the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct FitPoint {
    /// Hz.
    pub frequency_hz: f64,
    /// The measured FRF.
    pub measured: Complex64,
    /// The measured gain's 95% bounds (the lower may be ≤ 0).
    pub gain_bounds: Option<[f64; 2]>,
    /// Half the width of the measured phase's 95% bounds, degrees.
    pub phase_half_width_deg: Option<f64>,
    /// The measured coherence γ², if the file gives it.
    pub coherence: Option<f64>,
    /// Each fitted model's FRF at the bin, in the order of the figure's model labels.
    pub models: Vec<Complex64>,
}

/// A bin's measured FRF as the figure draws it: gain, phase, the 95% bars (the phase's
/// symmetric about it) and the coherence.
pub fn measured_point(p: &FitPoint) -> MeasuredPoint {
    let phase = p.measured.arg().to_degrees();
    MeasuredPoint {
        frequency_hz: p.frequency_hz,
        gain: p.measured.norm(),
        phase_deg: phase,
        gain_ci95: p.gain_bounds,
        phase_ci95_deg: p
            .phase_half_width_deg
            .filter(|h| h.is_finite() && *h > 0.0)
            .map(|h| [phase - h, phase + h]),
        coherence: p.coherence,
    }
}

/// The fit figure: one column per amplitude with the measured bins and every fitted
/// model (`models`: their legend labels, one per entry of [`FitPoint::models`]) at the
/// same bins, under `caption` (the fitted values).
pub fn fit_svg(
    curves: &[FitCurve],
    models: &[String],
    caption: Option<String>,
) -> Result<String, PlotError> {
    let columns = curves
        .iter()
        .map(|c| FrfColumn {
            heading: Some(format!(
                "{}° peak to peak",
                crate::frf_figure::sig3(c.peak_to_peak_deg)
            )),
            measured_label: "measured".into(),
            measured: c.points.iter().map(measured_point).collect(),
            models: models
                .iter()
                .enumerate()
                .map(|(k, label)| ModelCurve {
                    label: label.clone(),
                    points: c
                        .points
                        .iter()
                        .filter_map(|p| Some((p.frequency_hz, *p.models.get(k)?)))
                        .collect(),
                    style: None,
                })
                .collect(),
            ..FrfColumn::default()
        })
        .collect();
    let names = models.join(", ");
    frf_figure_svg(&FrfFigure {
        title: format!("Measured FRF and the fitted model ({names}), per tilt amplitude"),
        caption,
        columns,
        gain_label: None,
    })
}
