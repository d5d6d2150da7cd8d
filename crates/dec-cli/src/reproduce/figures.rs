//! The paper's figures, redrawn as SVG (with `crate::plot` and `crate::plot_region`), and
//! the small CSV of the gain figure.

use std::path::Path;

use dec_model::Model;
use dec_sim::Sweep;
use dec_stability::{scan_region, GridAxis};

use super::claim::{failure, sig};
use super::conditions::Run;
use super::report::write_file;
use crate::error::CliError;
use plotters::prelude::*;

use crate::plot::{
    envelope, nonlinearity_svg, simulation_svg, sweep_svg, SimulationSeries, SweepAnnotations,
    SweepPoint, MAX_POINTS_PER_CURVE,
};

/// A written figure: file name and what it shows.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name inside the output folder.
    pub file: String,
    /// One-line caption for report.md.
    pub caption: String,
}

/// Everything the figures are drawn from.
pub struct FigureData<'a> {
    /// The designed model (human preset).
    pub model: &'a Model,
    /// Conditions 1–3, 20 s at 1 ms.
    pub conditions: &'a [Run; 3],
    /// The gain figure's sweep.
    pub sweep: &'a Sweep,
    /// The counterexample model and its free response.
    pub counterexample: (&'a Model, &'a Run),
}

/// Writes every figure into `dir` and returns them in report order.
pub fn write_all(dir: &Path, data: &FigureData<'_>) -> Result<Vec<Figure>, CliError> {
    let mut figures = Vec::new();
    let mut add = |file: &str, caption: String, contents: String| -> Result<(), CliError> {
        write_file(dir, file, &contents)?;
        figures.push(Figure {
            file: file.to_string(),
            caption,
        });
        Ok(())
    };

    let theta = data.model.params().sensory.dead_band;
    add(
        "nonlinearities.svg",
        format!(
            "f(u) and g(u) over |u| ≤ 5θ (θ = {} rad/s) (paper figure \"f(u) and g(u)\").",
            sig(theta)
        ),
        nonlinearity_svg(
            &crate::plot_nonlinearity::samples(data.model, 5.0 * theta),
            theta,
        )?,
    )?;

    let titles = [
        "Condition 1: free response, x(0) = [π/10, 0.1, π/10, 0], u = 0",
        "Condition 2: free response, x(0) = [π/10, 0.1, π/10, π/15], u = 0",
        "Condition 3: forced response, x(0) = 0, u = 0.1 cos(10 t)",
    ];
    let files = ["condition1.svg", "condition2.svg", "condition3.svg"];
    let captions = [
        "Condition 1 (paper Fig. Exp1): α_BS, α̂_BS, α_FS over 20 s.",
        "Condition 2 (paper Fig. Exp2): α_BS, α̂_BS, α_FS over 20 s.",
        "Condition 3 (paper Fig. Exp3): α_BS, α̂_BS, α_FS over 20 s.",
    ];
    for (i, run) in data.conditions.iter().enumerate() {
        add(
            files[i],
            captions[i].to_string(),
            condition_svg(titles[i], run, f64::INFINITY)?,
        )?;
        if i == 2 {
            let linear = Model::new(super::conditions::without_dead_band_params(data.model))
                .map_err(failure)?;
            let linear_run =
                super::conditions::simulate(&linear, &dec_sim::Scenario::condition3())?;
            add(
                "condition3-last-2s.svg",
                "Condition 3, the last 2 s: α_BS, α̂_BS and α_BS − α̂_BS, against α_BS − α̂_BS with θ = 0.".to_string(),
                condition3_zoom_svg(run, &linear_run)?,
            )?;
        }
        if i == 1 {
            add(
                "condition2-first-5s.svg",
                "Condition 2, the first 5 s (the paper's inset).".to_string(),
                condition_svg(
                    "Condition 2, first 5 s: x(0) = [π/10, 0.1, π/10, π/15], u = 0",
                    run,
                    5.0,
                )?,
            )?;
        }
    }

    let points: Vec<SweepPoint> = data
        .sweep
        .points
        .iter()
        .map(|p| SweepPoint {
            tilt_amplitude: p.tilt_amplitude,
            gain: p.gain,
            gain_describing_function: p.gain_describing_function,
        })
        .collect();
    let notes = SweepAnnotations {
        frequency: data.sweep.frequency,
        dead_band: data.sweep.dead_band,
        linear_gain: Some(data.sweep.linear_gain),
    };
    add(
        "gain.svg",
        "Support-tilt to body-sway gain against tilt amplitude, 17 amplitudes 1e-4..1 rad at ω = 10 rad/s: exact (periodic orbit) and describing function (paper Fig. nonlin).".to_string(),
        sweep_svg(&points, &notes)?,
    )?;
    add(
        "gain.csv",
        "The data of gain.svg (6 significant digits).".to_string(),
        gain_csv(data.sweep),
    )?;

    let (counter_model, counter_run) = data.counterexample;
    let report = dec_stability::analyse(counter_model).map_err(failure)?;
    let pair = report
        .eigenvalues
        .iter()
        .copied()
        .find(|e| e.im > 0.0)
        .ok_or_else(|| failure("the counterexample has no complex pair"))?;
    add(
        "counterexample.svg",
        format!(
            "The Lemma 1 counterexample (K_d^a = -39 N·m·s/rad): simulated free response α_BS from \
             α_BS = α̂_BS = 0.01 rad over 600 s, and the envelope ±R e^{{Re λ t}} predicted by the \
             eigenvalues {} ± {}i.",
            sig(pair.re),
            sig(pair.im)
        ),
        counterexample_svg(counter_run, pair.re, pair.im)?,
    )?;

    add(
        "counterexample-scenario.json",
        "The scenario of counterexample.svg, for `dec simulate --params tests/fixtures/lemma1-counterexample.json --scenario`.".to_string(),
        json(&super::counterexample::scenario())?,
    )?;
    add(
        "no-dead-band.json",
        "The human preset with θ = 0, for `dec simulate --params` (claim condition3_estimate_difference).".to_string(),
        json(&super::conditions::without_dead_band_params(data.model))?,
    )?;

    let map = scan_region(
        data.model,
        GridAxis::new("kp", -2500.0, 0.0, 101).map_err(failure)?,
        GridAxis::new("kd", -45.0, -33.0, 97).map_err(failure)?,
    )
    .map_err(failure)?;
    add(
        "region.svg",
        format!(
            "Stability region over (K_p^a, K_d^a) near the damping boundary, with Lemma 1's lines and the counterexample band ({} of the {} grid points are counterexamples).",
            map.summary.lemma1_counterexample_points,
            101 * 97
        ),
        crate::plot_region::render(&map)?,
    )?;
    Ok(figures)
}

/// A condition figure of the run up to `t_max` seconds.
fn condition_svg(title: &str, run: &Run, t_max: f64) -> Result<String, CliError> {
    let n = run.time.iter().take_while(|t| **t <= t_max + 1e-9).count();
    let (sway, estimate, tilt) = (run.component(0), run.component(2), run.component(3));
    simulation_svg(&SimulationSeries {
        title,
        time: &run.time[..n],
        body_sway: &sway[..n],
        body_sway_estimate: &estimate[..n],
        tilt: &tilt[..n],
    })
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
fn line_figure(title: &str, y_desc: &str, curves: &[Curve]) -> Result<String, CliError> {
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let (t0, t1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let (y0, y1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    if !(t0 < t1 && y0.is_finite() && y1.is_finite()) {
        return Err(failure(format!(
            "cannot plot {title}: empty or degenerate data"
        )));
    }
    // Room above the curves for the legend in the upper left.
    let span = (y1 - y0).max(f64::MIN_POSITIVE);
    let (below, above) = (0.08 * span, 0.4 * span);
    let draw_error = |e: &dyn std::fmt::Display| failure(format!("cannot draw {title}: {e}"));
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
fn counterexample_svg(run: &Run, sigma: f64, omega: f64) -> Result<String, CliError> {
    let sway = run.component(0);
    let (x0, v0) = (run.states[0][0], run.states[0][1]);
    let radius = (x0 * x0 + ((v0 - sigma * x0) / omega).powi(2)).sqrt();
    let t_end = run.time.last().copied().unwrap_or(1.0);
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
                points: envelope(&run.time, &sway, MAX_POINTS_PER_CURVE),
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
fn condition3_zoom_svg(run: &Run, linear: &Run) -> Result<String, CliError> {
    let t_end = run.time.last().copied().unwrap_or(0.0);
    let window = |run: &Run, f: &dyn Fn(&nalgebra::Vector4<f64>) -> f64| -> Vec<(f64, f64)> {
        run.time
            .iter()
            .zip(&run.states)
            .filter(|(t, _)| **t >= t_end - 2.0 - 1e-9)
            .map(|(t, x)| (*t, f(x)))
            .collect()
    };
    line_figure(
        "Condition 3, last 2 s: body sway and its estimate (α_FS = 0.01 sin 10t not drawn)",
        "angle (rad)",
        &[
            Curve {
                label: Some("α_BS (body sway)".to_string()),
                points: window(run, &|x| x[0]),
                color: BLUE,
                dashed: false,
                width: 2,
            },
            Curve {
                label: Some("α̂_BS (body-sway estimate)".to_string()),
                points: window(run, &|x| x[2]),
                color: ORANGE,
                dashed: true,
                width: 2,
            },
            Curve {
                label: Some("α_BS − α̂_BS".to_string()),
                points: window(run, &|x| x[0] - x[2]),
                color: GREEN,
                dashed: false,
                width: 2,
            },
            Curve {
                label: Some("α_BS − α̂_BS with θ = 0 (no dead band)".to_string()),
                points: window(linear, &|x| x[0] - x[2]),
                color: GREY,
                dashed: false,
                width: 2,
            },
        ],
    )
}

/// Pretty JSON with a final newline (serde_json prints floats in shortest round-trip form).
fn json(value: &impl serde::Serialize) -> Result<String, CliError> {
    crate::output::json_text(value, "a figure's data")
}

fn gain_csv(sweep: &Sweep) -> String {
    let mut out = String::from(
        "tilt_amplitude,speed_amplitude,gain,gain_describing_function,describing_function\n",
    );
    for p in &sweep.points {
        out.push_str(&format!(
            "{},{},{},{},{}\n",
            sig(p.tilt_amplitude),
            sig(p.speed_amplitude),
            sig(p.gain),
            sig(p.gain_describing_function),
            sig(p.describing_function)
        ));
    }
    out
}
