//! The SVG of `dec fit --plot`: per amplitude, the measured binned FRF (markers, with the
//! 95% bounds as bars where the file gives them) and the fitted model (line), as a Bode
//! plot: gain on log-log axes above, phase (degrees, unwrapped along the bins) below.
//!
//! Drawn with [`crate::figure`] (docs/figures.md); the same fit gives the same bytes.

use num_complex::Complex64;

use crate::bode::{bode_figure, log_range, measured_items, phase_axis, DASHES, MARKERS};
use crate::figure::style::{family, LineStyle};
use crate::figure::Item;
use crate::PlotError;

/// One amplitude of the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct FitCurve {
    /// The tilt's peak-to-peak amplitude, degrees (the legend).
    pub peak_to_peak_deg: f64,
    /// The bins.
    pub points: Vec<FitPoint>,
}

/// One bin of the plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitPoint {
    /// Hz.
    pub frequency_hz: f64,
    /// The measured FRF.
    pub measured: Complex64,
    /// The measured gain's 95% bounds.
    pub gain_bounds: Option<[f64; 2]>,
    /// Half the width of the measured phase's 95% bounds, degrees.
    pub phase_half_width_deg: Option<f64>,
    /// The fitted model's FRF.
    pub model: Complex64,
}

/// Phases in degrees, unwrapped along the list (each within 180° of its predecessor).
fn unwrapped(values: impl Iterator<Item = Complex64>) -> Vec<f64> {
    let mut previous: Option<f64> = None;
    values
        .map(|h| {
            let mut phase = h.arg().to_degrees();
            if let Some(p) = previous {
                phase += 360.0 * ((p - phase) / 360.0).round();
            }
            previous = Some(phase);
            phase
        })
        .collect()
}

/// The fit figure: per amplitude (an ordered family in viridis samples), the measured
/// bins as markers with their 95% bounds as bars and the fitted model as a line through
/// the same bins, in the Bode form of [`crate::bode`] (gain log-log above, unwrapped phase
/// in degrees below, shared frequency axis in Hz).
pub fn fit_svg(curves: &[FitCurve]) -> Result<String, PlotError> {
    let points = || curves.iter().flat_map(|c| c.points.iter());
    let unusable =
        || PlotError("cannot plot: frequencies and gains must be positive and finite".into());
    let f_range = log_range(points().map(|p| p.frequency_hz), 1.25).ok_or_else(unusable)?;
    let g_range = log_range(
        points().flat_map(|p| {
            let bounds = p.gain_bounds.unwrap_or([p.measured.norm(); 2]);
            [p.measured.norm(), p.model.norm(), bounds[0], bounds[1]]
        }),
        1.3,
    )
    .ok_or_else(unusable)?;
    let phases: Vec<(Vec<f64>, Vec<f64>)> = curves
        .iter()
        .map(|c| {
            let measured = unwrapped(c.points.iter().map(|p| p.measured));
            let mut model = unwrapped(c.points.iter().map(|p| p.model));
            // The same branch for both: the model's first phase within 180° of the data's.
            if let (Some(m), Some(f)) = (measured.first(), model.first()) {
                let turns = 360.0 * ((m - f) / 360.0).round();
                model.iter_mut().for_each(|v| *v += turns);
            }
            (measured, model)
        })
        .collect();
    let mut all_phases = Vec::new();
    for (curve, (measured, model)) in curves.iter().zip(&phases) {
        for (i, p) in curve.points.iter().enumerate() {
            let half = p
                .phase_half_width_deg
                .filter(|h| h.is_finite())
                .unwrap_or(0.0);
            all_phases.extend([measured[i] - half, measured[i] + half, model[i]]);
        }
    }
    if !all_phases.iter().any(|v| v.is_finite()) {
        return Err(PlotError("cannot plot: phases are not finite".into()));
    }
    let phase = phase_axis(all_phases.into_iter());
    let n = curves.len();
    let (mut bars_gain, mut bars_phase) = (Vec::new(), Vec::new());
    let (mut front_gain, mut front_phase) = (Vec::new(), Vec::new());
    for (index, (curve, (measured_phase, model_phase))) in curves.iter().zip(&phases).enumerate() {
        let colour = family(index, n);
        let amplitude = crate::reproduce::sig(curve.peak_to_peak_deg);
        let model_style = LineStyle::dashed(colour, DASHES[index % DASHES.len()]);
        let marker = MARKERS[index % MARKERS.len()];
        let positive = |g: f64| g > 0.0 && g.is_finite();
        let gain_bars = curve
            .points
            .iter()
            .filter_map(|p| {
                let [lo, hi] = p.gain_bounds?;
                (hi.is_finite() && hi > lo).then_some((p.frequency_hz, lo.max(g_range.0), hi))
            })
            .collect();
        let phase_bars = curve
            .points
            .iter()
            .zip(measured_phase)
            .filter_map(|(p, &ph)| {
                let half = p
                    .phase_half_width_deg
                    .filter(|h| h.is_finite() && *h > 0.0)?;
                Some((p.frequency_hz, ph - half, ph + half))
            })
            .collect();
        let measured_gain: Vec<(f64, f64)> = curve
            .points
            .iter()
            .map(|p| (p.frequency_hz, p.measured.norm()))
            .filter(|p| positive(p.1))
            .collect();
        let measured_phase: Vec<(f64, f64)> = curve
            .points
            .iter()
            .zip(measured_phase)
            .map(|(p, &ph)| (p.frequency_hz, ph))
            .collect();
        for (bars, points, label, back, front) in [
            (
                gain_bars,
                measured_gain,
                format!("{amplitude}° p-p: measured, 95% bounds"),
                &mut bars_gain,
                &mut front_gain,
            ),
            (
                phase_bars,
                measured_phase,
                String::new(),
                &mut bars_phase,
                &mut front_phase,
            ),
        ] {
            let mut items = measured_items(&label, points, bars, marker, colour).into_iter();
            back.extend(items.next());
            front.extend(items);
        }
        front_gain.push(Item::Line {
            label: Some(format!("{amplitude}° p-p: fitted model")),
            points: curve
                .points
                .iter()
                .map(|p| (p.frequency_hz, p.model.norm()))
                .filter(|p| positive(p.1))
                .collect(),
            style: model_style,
        });
        front_phase.push(Item::Line {
            label: None,
            points: curve
                .points
                .iter()
                .zip(model_phase)
                .map(|(p, &ph)| (p.frequency_hz, ph))
                .collect(),
            style: model_style,
        });
    }
    bars_gain.extend(front_gain);
    bars_phase.extend(front_phase);
    bode_figure(
        "Measured FRF and fitted DEC model, per tilt amplitude",
        Some("markers: binned measured FRF with 95% bounds (bars); lines: the fitted model at the same bins".into()),
        f_range,
        g_range,
        phase,
        (bars_gain, bars_phase),
    )
}
