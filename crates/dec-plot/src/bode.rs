//! Posturography plots: the Bode form of a frequency response (gain on log-log axes above,
//! unwrapped phase on lin-log axes below, one curve per stimulus amplitude, measured points
//! with their 95% bounds) and the trace of a tilt stimulus. Same conventions as `plot.rs`:
//! plotters' SVG backend only, deterministic bytes.

use plotters::prelude::*;

use crate::PlotError;

/// Canvas size, SVG pixels.
const SIZE: (u32, u32) = (960, 760);
const FONT: &str = "sans-serif";
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const MEASURED: RGBColor = RGBColor(20, 20, 20);

/// One point of a Bode curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodePoint {
    /// Frequency, Hz (> 0).
    pub frequency_hz: f64,
    /// |H| (> 0 to be drawn).
    pub gain: f64,
    /// Unwrapped phase, degrees.
    pub phase_deg: f64,
    /// 95% bounds on the gain and phase, for measured points.
    pub bounds: Option<([f64; 2], [f64; 2])>,
}

/// A curve: a label and its points; measured curves are drawn as markers with bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeCurve {
    /// Legend text.
    pub label: String,
    /// The points, in increasing frequency.
    pub points: Vec<BodePoint>,
    /// Markers with error bars instead of a line.
    pub measured: bool,
}

fn plot_error<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(format!("cannot draw plot: {e}"))
}

/// A compact tick label.
fn label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// The Bode figure of `curves` under `title`.
pub fn bode_svg(title: &str, curves: &[BodeCurve]) -> Result<String, PlotError> {
    let points = || {
        curves.iter().flat_map(|c| c.points.iter()).filter(|p| {
            p.frequency_hz > 0.0 && p.gain > 0.0 && p.gain.is_finite() && p.phase_deg.is_finite()
        })
    };
    let (f_lo, f_hi) = points().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p.frequency_hz), hi.max(p.frequency_hz))
    });
    let (g_lo, g_hi) = points().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        let (blo, bhi) = p.bounds.map_or((p.gain, p.gain), |(g, _)| (g[0], g[1]));
        let blo = if blo > 0.0 { blo } else { p.gain };
        (lo.min(blo), hi.max(bhi.max(p.gain)))
    });
    let (p_lo, p_hi) = points().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        let (blo, bhi) = p
            .bounds
            .map_or((p.phase_deg, p.phase_deg), |(_, ph)| (ph[0], ph[1]));
        (lo.min(blo), hi.max(bhi))
    });
    let normal = |v: f64| v.is_normal() && v > 0.0;
    if !(normal(f_lo)
        && normal(f_hi)
        && normal(g_lo)
        && normal(g_hi)
        && p_lo.is_finite()
        && p_hi.is_finite())
    {
        return Err(PlotError(
            "cannot plot: no point with positive finite frequency and gain".into(),
        ));
    }
    let x_range = (f_lo / 1.3)..(f_hi * 1.3);
    let y_range = (g_lo / 1.5)..(g_hi * 1.5);
    let pad = ((p_hi - p_lo) * 0.08).max(5.0);
    let phase_range = (p_lo - pad)..(p_hi + pad);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, (FONT, 24)).map_err(plot_error)?;
        let (upper, lower) = root.split_vertically(400);
        let mut gain_chart = ChartBuilder::on(&upper)
            .margin(14)
            .x_label_area_size(36)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range.clone().log_scale(), y_range.clone().log_scale())
            .map_err(plot_error)?;
        gain_chart
            .configure_mesh()
            .y_desc("gain |α_BS / α_FS|")
            .axis_desc_style((FONT, 17))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| label(*v))
            .y_label_formatter(&|v| label(*v))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        let mut phase_chart = ChartBuilder::on(&lower)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range.clone().log_scale(), phase_range)
            .map_err(plot_error)?;
        phase_chart
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("phase (deg)")
            .axis_desc_style((FONT, 17))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| label(*v))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        let mut model_index = 0;
        for curve in curves {
            let color = if curve.measured {
                MEASURED
            } else {
                let c = PALETTE[model_index % PALETTE.len()];
                model_index += 1;
                c
            };
            let drawable: Vec<BodePoint> = curve
                .points
                .iter()
                .copied()
                .filter(|p| {
                    p.frequency_hz > 0.0
                        && p.gain > 0.0
                        && p.gain.is_finite()
                        && p.phase_deg.is_finite()
                })
                .collect();
            let gains: Vec<(f64, f64)> =
                drawable.iter().map(|p| (p.frequency_hz, p.gain)).collect();
            let phases: Vec<(f64, f64)> = drawable
                .iter()
                .map(|p| (p.frequency_hz, p.phase_deg))
                .collect();
            if curve.measured {
                gain_chart
                    .draw_series(gains.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(plot_error)?
                    .label(curve.label.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                phase_chart
                    .draw_series(phases.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(plot_error)?;
                for p in &drawable {
                    if let Some((g, ph)) = p.bounds {
                        let lo = if g[0] > 0.0 { g[0] } else { y_range.start };
                        gain_chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![
                                    (p.frequency_hz, lo),
                                    (p.frequency_hz, g[1].min(y_range.end)),
                                ],
                                color.stroke_width(1),
                            )))
                            .map_err(plot_error)?;
                        phase_chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![(p.frequency_hz, ph[0]), (p.frequency_hz, ph[1])],
                                color.stroke_width(1),
                            )))
                            .map_err(plot_error)?;
                    }
                }
            } else {
                gain_chart
                    .draw_series(LineSeries::new(
                        gains.iter().copied(),
                        color.stroke_width(2),
                    ))
                    .map_err(plot_error)?
                    .label(curve.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                phase_chart
                    .draw_series(LineSeries::new(
                        phases.iter().copied(),
                        color.stroke_width(2),
                    ))
                    .map_err(plot_error)?;
            }
        }
        gain_chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font((FONT, 14))
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// The tilt α_FS (degrees) against time, reduced to its envelope for long records.
pub fn stimulus_svg(title: &str, time: &[f64], tilt: &[f64]) -> Result<String, PlotError> {
    let degrees: Vec<f64> = tilt.iter().map(|v| v.to_degrees()).collect();
    let curve = crate::common::envelope(time, &degrees, crate::common::MAX_POINTS_PER_CURVE);
    let (t_lo, t_hi) = (
        curve.first().map_or(0.0, |p| p.0),
        curve.last().map_or(1.0, |p| p.0),
    );
    let (lo, hi) = curve
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    if !(lo.is_finite() && hi.is_finite() && t_hi > t_lo) {
        return Err(PlotError(
            "cannot plot an empty or non-finite stimulus".into(),
        ));
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 400)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(t_lo..t_hi, (lo - pad)..(hi + pad))
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("tilt α_FS (deg)")
            .axis_desc_style((FONT, 17))
            .label_style((FONT, 14))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        chart
            .draw_series(LineSeries::new(curve, PALETTE[2].stroke_width(2)))
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}
