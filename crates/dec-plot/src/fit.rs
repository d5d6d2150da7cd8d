//! The SVG of `dec fit --plot`: per amplitude, the measured binned FRF (markers, with the
//! 95% bounds as bars where the file gives them) and the fitted model (line), as a Bode
//! plot: gain on log-log axes above, phase (degrees, unwrapped along the bins) below.
//!
//! Deterministic: the same fit gives the same bytes.

use num_complex::Complex64;
use plotters::prelude::*;

use crate::legacy::{draw_legend, log_ticks, plot_error, short, FONT, SIZE};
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

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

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

/// The fit figure.
pub fn fit_svg(curves: &[FitCurve]) -> Result<String, PlotError> {
    let points = curves.iter().flat_map(|c| c.points.iter());
    let (mut f_lo, mut f_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut g_lo, mut g_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        f_lo = f_lo.min(p.frequency_hz);
        f_hi = f_hi.max(p.frequency_hz);
        let bounds = p.gain_bounds.unwrap_or([p.measured.norm(); 2]);
        for g in [p.measured.norm(), p.model.norm(), bounds[0], bounds[1]] {
            if g > 0.0 && g.is_finite() {
                g_lo = g_lo.min(g);
                g_hi = g_hi.max(g);
            }
        }
    }
    let drawable = |lo: f64, hi: f64| lo > 0.0 && (lo / 1.3).is_normal() && (hi * 1.3).is_finite();
    if !(drawable(f_lo, f_hi) && drawable(g_lo, g_hi)) {
        return Err(PlotError(
            "cannot plot: frequencies and gains must be positive and finite".into(),
        ));
    }
    let phases: Vec<(Vec<f64>, Vec<f64>)> = curves
        .iter()
        .map(|c| {
            (
                unwrapped(c.points.iter().map(|p| p.measured)),
                unwrapped(c.points.iter().map(|p| p.model)),
            )
        })
        .collect();
    let (mut p_lo, mut p_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (curve, (measured, model)) in curves.iter().zip(&phases) {
        for (i, p) in curve.points.iter().enumerate() {
            let half = p
                .phase_half_width_deg
                .filter(|h| h.is_finite())
                .unwrap_or(0.0);
            for v in [measured[i] - half, measured[i] + half, model[i]] {
                p_lo = p_lo.min(v);
                p_hi = p_hi.max(v);
            }
        }
    }
    if !(p_lo.is_finite() && p_hi.is_finite()) {
        return Err(PlotError("cannot plot: phases are not finite".into()));
    }
    let pad = ((p_hi - p_lo) * 0.05).max(5.0);
    let f_range = (f_lo / 1.3)..(f_hi * 1.3);
    let g_range = (g_lo / 1.3)..(g_hi * 1.3);
    let p_range = (p_lo - pad)..(p_hi + pad);
    let mut svg = String::new();
    {
        let (width, height) = SIZE;
        let root = SVGBackend::with_string(&mut svg, (width, height + 300)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root
            .titled("Measured FRF (95% bounds) and fitted model", (FONT, 24))
            .map_err(plot_error)?;
        let (top, bottom) = root.split_vertically((height + 300) * 55 / 100);
        let mut gain = ChartBuilder::on(&top)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(72)
            .build_cartesian_2d(
                f_range.clone().log_scale(),
                g_range
                    .clone()
                    .log_scale()
                    .with_key_points(log_ticks(g_range.start, g_range.end)),
            )
            .map_err(plot_error)?;
        gain.configure_mesh()
            .y_desc("gain |α_BS / α_FS|")
            .axis_desc_style((FONT, 17))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        let mut phase = ChartBuilder::on(&bottom)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(f_range.clone().log_scale(), p_range)
            .map_err(plot_error)?;
        phase
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("phase (deg)")
            .axis_desc_style((FONT, 17))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        for (index, (curve, (measured_phase, model_phase))) in
            curves.iter().zip(&phases).enumerate()
        {
            let color = PALETTE[index % PALETTE.len()];
            let model: Vec<(f64, f64)> = curve
                .points
                .iter()
                .map(|p| (p.frequency_hz, p.model.norm()))
                .filter(|p| p.1 > 0.0 && p.1.is_finite())
                .collect();
            gain.draw_series(LineSeries::new(model, color.stroke_width(2)))
                .map_err(plot_error)?
                .label(format!("{} deg p-p: fit", short(curve.peak_to_peak_deg)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            gain.draw_series(curve.points.iter().filter_map(|p| {
                let g = p.measured.norm();
                (g > 0.0 && g.is_finite())
                    .then(|| Circle::new((p.frequency_hz, g), 4, color.filled()))
            }))
            .map_err(plot_error)?;
            gain.draw_series(curve.points.iter().filter_map(|p| {
                let [lo, hi] = p.gain_bounds?;
                let lo = lo.max(g_range.start);
                (hi.is_finite() && hi > lo).then(|| {
                    PathElement::new(
                        vec![(p.frequency_hz, lo), (p.frequency_hz, hi.min(g_range.end))],
                        color.stroke_width(1),
                    )
                })
            }))
            .map_err(plot_error)?;
            let model_points: Vec<(f64, f64)> = curve
                .points
                .iter()
                .zip(model_phase)
                .map(|(p, &ph)| (p.frequency_hz, ph))
                .collect();
            phase
                .draw_series(LineSeries::new(model_points, color.stroke_width(2)))
                .map_err(plot_error)?;
            phase
                .draw_series(
                    curve
                        .points
                        .iter()
                        .zip(measured_phase)
                        .map(|(p, &ph)| Circle::new((p.frequency_hz, ph), 4, color.filled())),
                )
                .map_err(plot_error)?;
            phase
                .draw_series(
                    curve
                        .points
                        .iter()
                        .zip(measured_phase)
                        .filter_map(|(p, &ph)| {
                            let half = p
                                .phase_half_width_deg
                                .filter(|h| h.is_finite() && *h > 0.0)?;
                            Some(PathElement::new(
                                vec![(p.frequency_hz, ph - half), (p.frequency_hz, ph + half)],
                                color.stroke_width(1),
                            ))
                        }),
                )
                .map_err(plot_error)?;
        }
        draw_legend(&mut gain, SeriesLabelPosition::LowerLeft)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}
