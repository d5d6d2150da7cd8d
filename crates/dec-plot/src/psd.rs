//! The SVG drawing of `dec noise --plot`: the Welch PSD of α_BS per dead-band value (mean
//! over runs, log–log), with the Lyapunov / statistical-linearisation prediction dashed.
//! Deterministic: same report, same bytes.

use dec_sim::noise::NoiseReport;
use plotters::prelude::*;

use crate::PlotError;

const WIDTH: u32 = 960;
const HEIGHT: u32 = 600;
const FONT: &str = "sans-serif";
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn plot_error<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(format!("cannot draw the plot: {e}"))
}

/// The PSD figure of a noise report.
pub fn psd_svg(report: &NoiseReport) -> Result<String, PlotError> {
    let f = &report.frequencies;
    let positive = |v: &f64| v.is_normal() && *v > 0.0;
    let values = report.results.iter().flat_map(|r| {
        r.psd
            .mean
            .iter()
            .chain(r.predicted_psd.iter().flatten())
            .copied()
    });
    let (lo, hi) = values
        .filter(positive)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (f_lo, f_hi) = (
        f.first().copied().unwrap_or(0.0),
        f.last().copied().unwrap_or(0.0),
    );
    let drawable = |a: f64, b: f64| positive(&a) && (b * 2.0).is_finite() && a < b;
    if !(drawable(lo, hi) && drawable(f_lo, f_hi)) {
        return Err(PlotError(
            "cannot plot: the PSD needs at least two frequencies and positive finite values".into(),
        ));
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Welch PSD of body sway, {} runs × {} s (mean; prediction dashed)",
                    report.runs, report.duration
                ),
                (FONT, 22),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d(
                (f_lo..f_hi).log_scale(),
                ((lo / 2.0)..(hi * 2.0)).log_scale(),
            )
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("PSD of α_BS (rad²/Hz)")
            .axis_desc_style((FONT, 18))
            .label_style((FONT, 14))
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        for (i, r) in report.results.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points: Vec<(f64, f64)> = f
                .iter()
                .copied()
                .zip(r.psd.mean.iter().copied())
                .filter(|(_, v)| positive(v))
                .collect();
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(plot_error)?
                .label(format!("θ = {} rad/s", r.dead_band))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            if let Some(predicted) = &r.predicted_psd {
                let points: Vec<(f64, f64)> = f
                    .iter()
                    .copied()
                    .zip(predicted.iter().copied())
                    .filter(|(_, v)| positive(v))
                    .collect();
                chart
                    .draw_series(DashedLineSeries::new(points, 6, 4, colour.stroke_width(1)))
                    .map_err(plot_error)?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.3))
            .label_font((FONT, 14))
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}
