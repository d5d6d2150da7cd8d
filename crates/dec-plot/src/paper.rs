//! The paper's three figure forms: a simulation (α_BS, α̂_BS and α_FS against time, as in the
//! paper's condition figures), an amplitude sweep (gain against tilt amplitude on log axes,
//! the paper's last figure) and the nonlinearities f(u) and g(u).
//!
//! Rendering uses `plotters` with only its SVG backend and its built-in text layout, so no
//! system font library is needed. The output is a pure function of the input (no clock, no
//! randomness, no hash-map order), so the same input gives the same bytes and the plots are
//! snapshot-tested.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::PlotError;

/// Canvas size of every plot, in SVG pixels.
pub(crate) const SIZE: (u32, u32) = (960, 600);
/// Font family written into the SVG; viewers pick their own sans-serif face.
pub(crate) const FONT: &str = "sans-serif";
/// At most this many points per curve are written (see [`envelope`]).
pub const MAX_POINTS_PER_CURVE: usize = 4000;

const BODY_SWAY: RGBColor = RGBColor(31, 119, 180);
const ESTIMATE: RGBColor = RGBColor(255, 127, 14);
const TILT: RGBColor = RGBColor(44, 160, 44);
const MARKER: RGBColor = RGBColor(110, 110, 110);
const DESCRIBING: RGBColor = RGBColor(214, 39, 40);

/// The sampled run a simulation plot shows. All slices have the same length.
#[derive(Debug, Clone, Copy)]
pub struct SimulationSeries<'a> {
    /// Title naming the scenario, e.g. `"Condition 3: u = 0.1 cos(10 t)"`.
    pub title: &'a str,
    /// Sample times t in s, increasing.
    pub time: &'a [f64],
    /// Body sway α_BS (state x1) in rad.
    pub body_sway: &'a [f64],
    /// Body-sway estimate α̂_BS (state x3) in rad.
    pub body_sway_estimate: &'a [f64],
    /// Support-surface tilt α_FS (state x4) in rad.
    pub tilt: &'a [f64],
}

/// One point of an amplitude sweep, as the sweep plot draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Tilt amplitude A in rad (> 0; the x axis is logarithmic).
    pub tilt_amplitude: f64,
    /// Exact gain on the periodic orbit (peak-to-peak α_BS / peak-to-peak α_FS).
    pub gain: f64,
    /// Gain predicted by the describing function of the dead band.
    pub gain_describing_function: f64,
}

/// What a sweep plot shows besides its points.
#[derive(Debug, Clone, Copy)]
pub struct SweepAnnotations {
    /// Tilt frequency ω in rad/s (shown in the title).
    pub frequency: f64,
    /// Dead band θ in rad/s; the plot marks the threshold amplitude A = θ/ω.
    pub dead_band: f64,
    /// The linear (θ = 0) gain |H(jω)|, drawn as the large-amplitude asymptote, if known.
    pub linear_gain: Option<f64>,
}

/// The simulation figure: α_BS, α̂_BS and α_FS against time, axis labels with units, a
/// legend and `series.title` as the title. Curves longer than [`MAX_POINTS_PER_CURVE`] are
/// reduced to their min/max envelope per pixel column, which looks the same.
pub fn simulation_svg(series: &SimulationSeries<'_>) -> Result<String, PlotError> {
    let n = series.time.len();
    if n < 2
        || series.body_sway.len() != n
        || series.body_sway_estimate.len() != n
        || series.tilt.len() != n
    {
        return Err(PlotError(format!(
            "cannot plot: need at least two samples and equal lengths (t: {n}, alpha_bs: {}, alpha_bs_hat: {}, alpha_fs: {})",
            series.body_sway.len(),
            series.body_sway_estimate.len(),
            series.tilt.len()
        )));
    }
    let curves = [
        ("α_BS (body sway)", series.body_sway, BODY_SWAY, false),
        (
            "α̂_BS (body-sway estimate)",
            series.body_sway_estimate,
            ESTIMATE,
            true,
        ),
        ("α_FS (support tilt)", series.tilt, TILT, false),
    ];
    let (t0, t1) = (series.time[0], series.time[n - 1]);
    let (lo, hi) = padded_range(curves.iter().flat_map(|c| c.1.iter().copied()));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(series.title, (FONT, 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("time t (s)")
            .y_desc("angle (rad)")
            .axis_desc_style((FONT, 18))
            .label_style((FONT, 15))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        for (label, values, color, dashed) in curves {
            let points = envelope(series.time, values, MAX_POINTS_PER_CURVE);
            let style = color.stroke_width(2);
            if dashed {
                chart
                    .draw_series(DashedLineSeries::new(points, 9, 6, style))
                    .map_err(plot_error)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 10, y)], color.stroke_width(2))
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(plot_error)?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// The sweep figure (the paper's gain figure): gain against tilt amplitude, both axes
/// logarithmic; the exact gain as a line with markers, the describing-function gain dashed,
/// the threshold A = θ/ω as a vertical line and the linear gain |H(jω)| as a dotted
/// horizontal asymptote.
pub fn sweep_svg(points: &[SweepPoint], notes: &SweepAnnotations) -> Result<String, PlotError> {
    if points.is_empty() {
        return Err(PlotError("cannot plot an empty sweep".into()));
    }
    let amplitudes = points.iter().map(|p| p.tilt_amplitude);
    let (a_min, a_max) = (
        amplitudes.clone().fold(f64::INFINITY, f64::min),
        amplitudes.fold(f64::NEG_INFINITY, f64::max),
    );
    let threshold = notes.dead_band / notes.frequency;
    let gains = points
        .iter()
        .flat_map(|p| [p.gain, p.gain_describing_function])
        .chain(notes.linear_gain)
        .filter(|g| g.is_finite() && *g > 0.0);
    let (g_min, g_max) = gains.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), g| {
        (lo.min(g), hi.max(g))
    });
    // The log axes are padded by a factor 1.6 on each side; their ends must stay normal,
    // finite numbers or the axis (and its tick search) is meaningless.
    let drawable = |lo: f64, hi: f64| (lo / 1.6).is_normal() && (hi * 1.6).is_finite();
    if !(a_min > 0.0 && g_min.is_finite() && drawable(a_min, a_max) && drawable(g_min, g_max)) {
        return Err(PlotError(
            "cannot plot: amplitudes and gains must be positive, normal and finite on log axes"
                .into(),
        ));
    }
    // Half a decade of room on each side so the end markers are not clipped.
    let x_range = (a_min / 1.6)..(a_max * 1.6);
    let y_range = (g_min / 1.6)..(g_max * 1.6);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let title = format!(
            "Support-tilt to body-sway gain, ω = {} rad/s",
            short(notes.frequency)
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(
                x_range.clone().log_scale(),
                y_range
                    .clone()
                    .log_scale()
                    .with_key_points(log_ticks(y_range.start, y_range.end)),
            )
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("tilt amplitude A (rad)")
            .y_desc("gain: peak-to-peak α_BS / peak-to-peak α_FS")
            .axis_desc_style((FONT, 18))
            .label_style((FONT, 15))
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(plot_error)?;
        if let Some(linear) = notes.linear_gain.filter(|g| *g > 0.0 && g.is_finite()) {
            chart
                .draw_series(DottedLineSeries::new(
                    [(x_range.start, linear), (x_range.end, linear)],
                    0,
                    6,
                    |c| Circle::new(c, 1, MARKER.filled()),
                ))
                .map_err(plot_error)?
                .label(format!("linear gain |H(jω)| (θ = 0): {}", short(linear)))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MARKER));
        }
        if threshold > x_range.start && threshold < x_range.end {
            chart
                .draw_series(DashedLineSeries::new(
                    [(threshold, y_range.start), (threshold, y_range.end)],
                    8,
                    6,
                    MARKER.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(format!("threshold A = θ/ω = {} rad", short(threshold)))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], MARKER.stroke_width(2))
                });
        }
        let describing: Vec<(f64, f64)> = points
            .iter()
            .map(|p| (p.tilt_amplitude, p.gain_describing_function))
            .filter(|p| p.1 > 0.0 && p.1.is_finite())
            .collect();
        chart
            .draw_series(DashedLineSeries::new(
                describing,
                9,
                6,
                DESCRIBING.stroke_width(2),
            ))
            .map_err(plot_error)?
            .label("describing function (first harmonic)")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 10, y)], DESCRIBING.stroke_width(2))
            });
        let exact: Vec<(f64, f64)> = points
            .iter()
            .map(|p| (p.tilt_amplitude, p.gain))
            .filter(|p| p.1 > 0.0 && p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(
                exact.iter().copied(),
                BODY_SWAY.stroke_width(2),
            ))
            .map_err(plot_error)?
            .label("exact (periodic orbit)")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BODY_SWAY.stroke_width(2))
            });
        chart
            .draw_series(exact.iter().map(|&p| Circle::new(p, 4, BODY_SWAY.filled())))
            .map_err(plot_error)?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// The nonlinearities of the reduced model against the tilt speed u: g(u) = ρ(u) - u in
/// rad/s (top panel) and f(u) = (K_d^a g(u) - K_d^p u) / J_B in rad/s² (bottom panel),
/// with the dead band ±θ marked. `samples` holds (u, f(u), g(u)) in increasing u.
pub fn nonlinearity_svg(samples: &[(f64, f64, f64)], dead_band: f64) -> Result<String, PlotError> {
    if samples.len() < 2 {
        return Err(PlotError("cannot plot fewer than two samples".into()));
    }
    let (u0, u1) = (samples[0].0, samples[samples.len() - 1].0);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root
            .titled(
                &format!(
                    "Input nonlinearities of the DEC model, θ = {} rad/s",
                    short(dead_band)
                ),
                (FONT, 26),
            )
            .map_err(plot_error)?;
        let panels = root.split_evenly((2, 1));
        let g_values: Vec<(f64, f64)> = samples.iter().map(|s| (s.0, s.2)).collect();
        let f_values: Vec<(f64, f64)> = samples.iter().map(|s| (s.0, s.1)).collect();
        function_panel(
            &panels[0],
            (u0, u1),
            &g_values,
            dead_band,
            Panel {
                label: "g(u) = ρ(u) − u",
                y_desc: "g (rad/s)",
                color: BODY_SWAY,
                legend_at: SeriesLabelPosition::LowerLeft,
            },
        )?;
        function_panel(
            &panels[1],
            (u0, u1),
            &f_values,
            dead_band,
            Panel {
                label: "f(u) = (K_d^a g(u) − K_d^p u) / J_B",
                y_desc: "f (rad/s²)",
                color: DESCRIBING,
                legend_at: SeriesLabelPosition::LowerRight,
            },
        )?;
        root.present().map_err(plot_error)?;
    }
    Ok(svg)
}

/// What one panel of the nonlinearity figure shows besides its curve.
struct Panel<'a> {
    /// Legend entry of the curve.
    label: &'a str,
    /// y-axis description with unit.
    y_desc: &'a str,
    color: RGBColor,
    legend_at: SeriesLabelPosition,
}

/// One panel of the nonlinearity figure: a function of u with ±θ marked.
fn function_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    (u0, u1): (f64, f64),
    values: &[(f64, f64)],
    dead_band: f64,
    panel: Panel<'_>,
) -> Result<(), PlotError> {
    let Panel {
        label,
        y_desc,
        color,
        legend_at,
    } = panel;
    let (lo, hi) = padded_range(values.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(80)
        .build_cartesian_2d(u0..u1, lo..hi)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("tilt speed u = dα_FS/dt (rad/s)")
        .y_desc(y_desc)
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(plot_error)?;
    // The ±θ markers only where they fall on the axis: a point far outside it maps to a
    // pixel beyond i32 (plotters' coordinate arithmetic overflows on --max-speed ≪ θ).
    if dead_band > 0.0 && -dead_band >= u0 && dead_band <= u1 {
        for (i, edge) in [-dead_band, dead_band].into_iter().enumerate() {
            let series = chart
                .draw_series(DashedLineSeries::new(
                    [(edge, lo), (edge, hi)],
                    8,
                    6,
                    MARKER.stroke_width(2),
                ))
                .map_err(plot_error)?;
            if i == 0 {
                series.label("dead band u = ±θ").legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], MARKER.stroke_width(2))
                });
            }
        }
    }
    chart
        .draw_series(LineSeries::new(
            values.iter().copied(),
            color.stroke_width(3),
        ))
        .map_err(plot_error)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
    draw_legend(&mut chart, legend_at)
}

/// Reduces a long curve to at most about `max_points` points by keeping, in each of
/// `max_points / 2` consecutive buckets, its minimum and maximum in time order. At plot
/// resolution this is indistinguishable from the full curve (every extreme survives), and it
/// keeps an SVG of a million-step run small.
pub fn envelope(time: &[f64], values: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = time.len().min(values.len());
    let buckets = (max_points / 2).max(1);
    if n <= max_points {
        return (0..n).map(|i| (time[i], values[i])).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 1);
    for b in 0..buckets {
        let start = b * n / buckets;
        let end = ((b + 1) * n / buckets).max(start + 1);
        let (mut i_min, mut i_max) = (start, start);
        for i in start..end {
            if values[i] < values[i_min] {
                i_min = i;
            }
            if values[i] > values[i_max] {
                i_max = i;
            }
        }
        let (first, second) = if i_min <= i_max {
            (i_min, i_max)
        } else {
            (i_max, i_min)
        };
        out.push((time[first], values[first]));
        if second != first {
            out.push((time[second], values[second]));
        }
    }
    out
}

pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(plot_error)
}

/// Tick values 1, 2 and 5 times each power of ten inside [lo, hi] (lo > 0): a log axis
/// spanning two decades or less needs more labels than one per decade to be read.
///
/// The decades are counted by integer exponent, not by repeated multiplication, so the loop
/// is bounded (at most about 650 decades between the smallest subnormal and f64::MAX) even
/// where 10^k underflows to zero; bounds that are not positive and finite give no ticks.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut ticks = Vec::new();
    if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
        return ticks;
    }
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    for exponent in first..=last {
        let decade = 10f64.powi(exponent);
        for m in [1.0, 2.0, 5.0] {
            let v = m * decade;
            if v >= lo && v <= hi && v.is_normal() {
                ticks.push(v);
            }
        }
    }
    ticks
}

/// The range of finite values with 5 % room on each side (a unit range if they are all equal).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(lo.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// A compact label: at most 4 significant digits, exponent form outside [1e-3, 1e4).
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        let s = format!("{v:.3e}");
        // "1.000e-4" -> "1e-4"
        match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        }
    } else {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

pub(crate) fn plot_error<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(format!("cannot draw plot: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_labels_are_compact() {
        assert_eq!(short(1e-4), "1e-4");
        assert_eq!(short(0.00028), "2.8e-4");
        assert_eq!(short(0.01), "0.01");
        assert_eq!(short(0.036429), "0.03643");
        assert_eq!(short(10.0), "10");
        assert_eq!(short(1.0), "1");
        assert_eq!(short(-0.5), "-0.5");
    }

    /// 10^-320 underflows to zero, so the old `decade *= 10` loop never ended; every
    /// bound now gives a bounded tick list, empty where the bounds are unusable.
    #[test]
    fn log_ticks_end_for_every_bound() {
        assert_eq!(log_ticks(0.15, 6.0), vec![0.2, 0.5, 1.0, 2.0, 5.0]);
        assert!(log_ticks(1e-320, 1.0).iter().all(|v| v.is_normal()));
        assert_eq!(log_ticks(1e-320, 1.0).last(), Some(&1.0));
        assert_eq!(log_ticks(1e-320, 1e-319), Vec::<f64>::new());
        let wide = log_ticks(f64::MIN_POSITIVE, f64::MAX);
        assert!(wide.len() > 600 && wide.len() < 2000, "{}", wide.len());
        for (lo, hi) in [
            (0.0, 1.0),
            (-1.0, 1.0),
            (1.0, f64::INFINITY),
            (f64::NAN, 1.0),
            (2.0, 1.0),
        ] {
            assert!(log_ticks(lo, hi).is_empty(), "{lo} {hi}");
        }
    }

    /// Points whose padded log axes would underflow or overflow are refused, not drawn.
    #[test]
    fn sweep_plot_refuses_unusable_axes() {
        let notes = SweepAnnotations {
            frequency: 10.0,
            dead_band: 0.0028,
            linear_gain: Some(0.0364),
        };
        for (a, g) in [(1e-320, 0.8), (1.5e308, 0.03), (0.1, 1e-310)] {
            let points = [SweepPoint {
                tilt_amplitude: a,
                gain: g,
                gain_describing_function: g,
            }];
            assert!(sweep_svg(&points, &notes).is_err(), "{a:e} {g:e}");
        }
    }

    #[test]
    fn envelope_keeps_every_extreme() {
        let time: Vec<f64> = (0..100_000).map(|i| i as f64 * 1e-3).collect();
        let values: Vec<f64> = time
            .iter()
            .map(|t| (7.0 * t).sin() + (t * 0.3).cos())
            .collect();
        let reduced = envelope(&time, &values, 1000);
        assert!(reduced.len() <= 1001, "{}", reduced.len());
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(reduced.iter().any(|p| p.1 == max));
        assert!(reduced.iter().any(|p| p.1 == min));
        assert!(
            reduced.windows(2).all(|w| w[0].0 < w[1].0),
            "time order kept"
        );
        // Short curves pass through untouched.
        assert_eq!(envelope(&time[..10], &values[..10], 1000).len(), 10);
    }

    /// The paper's Condition 3 (20 s, dt = 1 ms: 20,001 samples, drawn as an envelope),
    /// snapshotted byte for byte: the SVG is a pure function of its input.
    #[test]
    fn condition3_simulation_plot_snapshot() {
        let model = dec_model::Model::human();
        let scenario = dec_sim::Scenario::condition3();
        let propagator = scenario.propagator(&model).expect("valid scenario");
        let run = scenario
            .simulation(&propagator, 1_000_000)
            .expect("valid scenario");
        let (mut t, mut sway, mut estimate, mut tilt) = (vec![], vec![], vec![], vec![]);
        for row in run {
            t.push(row.t);
            sway.push(row.state[0]);
            estimate.push(row.state[2]);
            tilt.push(row.state[3]);
        }
        let series = SimulationSeries {
            title: "Condition 3: x0 = 0, u = 0.1 cos(10 t)",
            time: &t,
            body_sway: &sway,
            body_sway_estimate: &estimate,
            tilt: &tilt,
        };
        let svg = simulation_svg(&series).expect("drawn");
        assert_eq!(
            svg,
            simulation_svg(&series).expect("drawn"),
            "deterministic"
        );
        insta::assert_snapshot!("condition3_simulation", svg);
    }

    #[test]
    fn simulation_plot_rejects_mismatched_lengths() {
        let t = [0.0, 1.0];
        let series = SimulationSeries {
            title: "x",
            time: &t,
            body_sway: &t,
            body_sway_estimate: &t[..1],
            tilt: &t,
        };
        assert!(simulation_svg(&series).is_err());
    }
}
