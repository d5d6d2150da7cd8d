//! The two figures of `dec reproduce` that the general forms of [`crate::paper`] do not
//! cover: the Lemma 1 counterexample's free response against its predicted envelope, and
//! the last 2 s of Condition 3 with the body-sway estimate error.

use plotters::prelude::*;

use crate::paper::{envelope, MAX_POINTS_PER_CURVE};
use crate::PlotError;

/// A simulated run as the zoom figure reads it; all slices have the same length.
#[derive(Debug, Clone, Copy)]
pub struct SwayRun<'a> {
    /// Sample times t in s, increasing.
    pub time: &'a [f64],
    /// Body sway α_BS (state x1) in rad.
    pub body_sway: &'a [f64],
    /// Body-sway estimate α̂_BS (state x3) in rad.
    pub body_sway_estimate: &'a [f64],
}

/// One curve of a [`line_figure`].
struct Curve {
    /// Legend entry; `None` draws the curve without one.
    label: Option<String>,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    dashed: bool,
    /// Stroke width in px (1 for dense oscillations, which would otherwise fill solid).
    width: u32,
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(110, 110, 110);

/// A plot of curves against time in the style of `crate::plot` (960 × 600, sans-serif),
/// for the two figures `crate::plot` has no form for.
fn line_figure(title: &str, y_desc: &str, curves: &[Curve]) -> Result<String, PlotError> {
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let (t0, t1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let (y0, y1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    if !(t0 < t1 && y0.is_finite() && y1.is_finite()) {
        return Err(PlotError(format!(
            "cannot plot {title}: empty or degenerate data"
        )));
    }
    // Room above the curves for the legend in the upper left.
    let span = (y1 - y0).max(f64::MIN_POSITIVE);
    let (below, above) = (0.08 * span, 0.4 * span);
    let draw_error = |e: &dyn std::fmt::Display| PlotError(format!("cannot draw {title}: {e}"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d(t0..t1, (y0 - below)..(y1 + above))
            .map_err(|e| draw_error(&e))?;
        chart
            .configure_mesh()
            .x_desc("time t (s)")
            .y_desc(y_desc)
            .y_label_formatter(&|v| {
                // Ticks near zero print as "0", not "-0.0" or 1e-20.
                if v.abs() < 1e-9 * span {
                    "0".to_string()
                } else {
                    sig(*v)
                }
            })
            .axis_desc_style(("sans-serif", 18))
            .label_style(("sans-serif", 15))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(|e| draw_error(&e))?;
        for curve in curves {
            let style = curve.color.stroke_width(curve.width);
            let series = if curve.dashed {
                chart.draw_series(DashedLineSeries::new(
                    curve.points.iter().copied(),
                    9,
                    6,
                    style,
                ))
            } else {
                chart.draw_series(LineSeries::new(curve.points.iter().copied(), style))
            }
            .map_err(|e| draw_error(&e))?;
            if let Some(label) = &curve.label {
                series
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(|e| draw_error(&e))?;
        root.present().map_err(|e| draw_error(&e))?;
    }
    Ok(svg)
}

/// The counterexample figure: the simulated α_BS (min/max envelope per pixel column) and
/// the envelope ±R e^{σ t} of the second-order free response with eigenvalues σ ± iω,
/// R = √(x1(0)² + ((x2(0) - σ x1(0))/ω)²).
///
/// `time` (s) and `body_sway` (rad) are the simulated run; `initial` is (x1(0), x2(0)) =
/// (α_BS(0) in rad, dα_BS/dt(0) in rad/s).
pub fn counterexample_svg(
    time: &[f64],
    body_sway: &[f64],
    initial: (f64, f64),
    sigma: f64,
    omega: f64,
) -> Result<String, PlotError> {
    let (x0, v0) = initial;
    let radius = (x0 * x0 + ((v0 - sigma * x0) / omega).powi(2)).sqrt();
    let t_end = time.last().copied().unwrap_or(1.0);
    let predicted = |sign: f64| -> Vec<(f64, f64)> {
        (0..=600)
            .map(|k| {
                let t = t_end * f64::from(k) / 600.0;
                (t, sign * radius * (sigma * t).exp())
            })
            .collect()
    };
    let title = format!(
        "Lemma 1 counterexample, K_d^a = -39: λ = {} ± {}i",
        sig(sigma),
        sig(omega)
    );
    line_figure(
        &title,
        "body sway α_BS (rad)",
        &[
            Curve {
                label: Some("α_BS, simulated (dec simulate)".to_string()),
                points: envelope(time, body_sway, MAX_POINTS_PER_CURVE),
                color: BLUE,
                dashed: false,
                width: 1,
            },
            Curve {
                label: Some(format!("±R e^(Re λ t), Re λ = {} 1/s", sig(sigma))),
                points: predicted(1.0),
                color: RED,
                dashed: true,
                width: 2,
            },
            Curve {
                label: None,
                points: predicted(-1.0),
                color: RED,
                dashed: true,
                width: 2,
            },
        ],
    )
}

/// Condition 3 zoomed on its last 2 s: α_BS, α̂_BS and their difference, with the
/// difference of the same run with θ = 0 for comparison (claim condition3_estimate_difference).
pub fn condition3_zoom_svg(run: &SwayRun<'_>, linear: &SwayRun<'_>) -> Result<String, PlotError> {
    let t_end = run.time.last().copied().unwrap_or(0.0);
    let window = |run: &SwayRun<'_>, f: &dyn Fn(f64, f64) -> f64| -> Vec<(f64, f64)> {
        run.time
            .iter()
            .zip(run.body_sway.iter().zip(run.body_sway_estimate))
            .filter(|(t, _)| **t >= t_end - 2.0 - 1e-9)
            .map(|(t, (sway, estimate))| (*t, f(*sway, *estimate)))
            .collect()
    };
    line_figure(
        "Condition 3, last 2 s: body sway and its estimate (α_FS = 0.01 sin 10t not drawn)",
        "angle (rad)",
        &[
            Curve {
                label: Some("α_BS (body sway)".to_string()),
                points: window(run, &|sway, _| sway),
                color: BLUE,
                dashed: false,
                width: 2,
            },
            Curve {
                label: Some("α̂_BS (body-sway estimate)".to_string()),
                points: window(run, &|_, estimate| estimate),
                color: ORANGE,
                dashed: true,
                width: 2,
            },
            Curve {
                label: Some("α_BS − α̂_BS".to_string()),
                points: window(run, &|sway, estimate| sway - estimate),
                color: GREEN,
                dashed: false,
                width: 2,
            },
            Curve {
                label: Some("α_BS − α̂_BS with θ = 0 (no dead band)".to_string()),
                points: window(linear, &|sway, estimate| sway - estimate),
                color: GREY,
                dashed: false,
                width: 2,
            },
        ],
    )
}

/// Six significant digits, the number format of `dec reproduce`'s report and captions:
/// fixed notation for magnitudes 1e-4 to 1e6, exponent form outside, trailing zeros dropped.
pub fn sig(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if (-4..6).contains(&magnitude) {
        let decimals = (5 - magnitude).max(0) as usize;
        let text = format!("{v:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    } else {
        format!("{v:.5e}")
    }
}
