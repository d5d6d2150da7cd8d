//! The SVG drawing of `dec region --delay T --plot`: the classified grid points as cells,
//! the D-subdivision boundaries (zero-root line, imaginary-root curve), the file's gains
//! and the fastest gains at the delay marked. Deterministic bytes.

use dec_stability::delay::DelayChart;
use plotters::prelude::*;

use crate::PlotError;

const MAX_CELLS: usize = 200;
const WIDTH: u32 = 900;
const HEIGHT: u32 = 700;
const STABLE: RGBColor = RGBColor(196, 230, 196);
const UNSTABLE: RGBColor = RGBColor(244, 204, 204);
const BOUNDARY: RGBColor = RGBColor(120, 120, 120);
const CURVE: RGBColor = RGBColor(30, 80, 200);
const FASTEST: RGBColor = RGBColor(200, 40, 40);

fn sample(count: usize) -> Vec<usize> {
    if count <= MAX_CELLS {
        return (0..count).collect();
    }
    (0..MAX_CELLS)
        .map(|k| (k * (count - 1) + (MAX_CELLS - 1) / 2) / (MAX_CELLS - 1))
        .collect()
}

fn range(min: f64, max: f64) -> (f64, f64) {
    if min < max {
        (min, max)
    } else {
        let lo = (min - 1.0 - min.abs() * 0.05).max(-f64::MAX);
        let hi = (max + 1.0 + max.abs() * 0.05).min(f64::MAX);
        (lo, hi)
    }
}

/// A point marked on the chart besides the classified grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartMarks {
    /// The parameter file's active gains (K_p^a in N·m/rad, K_d^a in N·m·s/rad).
    pub file_gains: (f64, f64),
    /// The fastest gains at the chart's delay (K_p^a, K_d^a) and their decay rate in 1/s,
    /// when a design exists (`dec_stability::delay::fastest_design`).
    pub fastest: Option<((f64, f64), f64)>,
}

/// Renders the chart as an SVG document.
pub fn render(chart: &DelayChart, marks: &ChartMarks) -> Result<String, PlotError> {
    let mut svg = String::new();
    draw(marks, chart, &mut svg).map_err(|e| PlotError(format!("--plot: cannot draw: {e}")))?;
    Ok(svg)
}

fn edges(idx: &[usize], value: &dyn Fn(usize) -> f64, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    (0..idx.len())
        .map(|k| {
            let v = value(idx[k]);
            let left = if k == 0 {
                lo
            } else {
                (value(idx[k - 1]) + v) / 2.0
            };
            let right = if k + 1 == idx.len() {
                hi
            } else {
                (v + value(idx[k + 1])) / 2.0
            };
            (left, right)
        })
        .collect()
}

fn draw(
    marks: &ChartMarks,
    map: &DelayChart,
    svg: &mut String,
) -> Result<(), Box<dyn std::error::Error>> {
    let (x0, x1) = range(map.kp.min, map.kp.max);
    let (y0, y1) = range(map.kd.min, map.kd.max);
    let root = SVGBackend::with_string(svg, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("DEC stability chart at delay {} s", map.delay),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("K_p^a, active proportional gain (N·m/rad)")
        .y_desc("K_d^a, active derivative gain (N·m·s/rad)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    let cols = sample(map.kp.count);
    let rows = sample(map.kd.count);
    let x_edges = edges(&cols, &|i| map.kp.value(i), x0, x1);
    let y_edges = edges(&rows, &|i| map.kd.value(i), y0, y1);
    let classes: [(&str, RGBColor); 3] = [
        ("stable: every root of q in the left half-plane", STABLE),
        ("unstable: computed grid points", UNSTABLE),
        ("boundary within rounding", BOUNDARY),
    ];
    let class_of = |row: usize, col: usize| match map.points.classes[row * map.kp.count + col] {
        "stable" => 0,
        "unstable" => 1,
        _ => 2,
    };
    let mut runs: [Vec<Rectangle<(f64, f64)>>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (r, &row) in rows.iter().enumerate() {
        let mut start = 0;
        while start < cols.len() {
            let class = class_of(row, cols[start]);
            let mut end = start;
            while end + 1 < cols.len() && class_of(row, cols[end + 1]) == class {
                end += 1;
            }
            runs[class].push(Rectangle::new(
                [
                    (x_edges[start].0, y_edges[r].0),
                    (x_edges[end].1, y_edges[r].1),
                ],
                classes[class].1.filled(),
            ));
            start = end + 1;
        }
    }
    for ((label, colour), cells) in classes.iter().zip(runs) {
        if cells.is_empty() {
            continue;
        }
        let colour = *colour;
        chart
            .draw_series(cells)?
            .label(*label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled()));
    }
    let zero = map.boundaries.zero_root.kp;
    if (x0..=x1).contains(&zero) {
        chart
            .draw_series(LineSeries::new(
                vec![(zero, y0), (zero, y1)],
                BLACK.stroke_width(2),
            ))?
            .label("zero-root line K_p^a = K_G - m g h - K_p^p")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    }
    // The imaginary-root curve, clipped to the plot box piece by piece.
    let inside = |p: &(f64, f64)| (x0..=x1).contains(&p.0) && (y0..=y1).contains(&p.1);
    let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for p in &map.boundaries.imaginary_root {
        let point = (p.kp, p.kd);
        if inside(&point) {
            if let Some(last) = pieces.last_mut() {
                last.push(point);
            }
        } else if pieces.last().is_some_and(|l| !l.is_empty()) {
            pieces.push(Vec::new());
        }
    }
    let mut first = true;
    for piece in pieces.into_iter().filter(|p| p.len() > 1) {
        let series = chart.draw_series(LineSeries::new(piece, CURVE.stroke_width(2)))?;
        if first {
            series
                .label("imaginary-root curve q(i w) = 0")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], CURVE.stroke_width(2))
                });
            first = false;
        }
    }
    let gains = marks.file_gains;
    if inside(&gains) {
        chart
            .draw_series(std::iter::once(Circle::new(gains, 5, BLACK.filled())))?
            .label("the file's gains")
            .legend(|(x, y)| Circle::new((x + 8, y), 5, BLACK.filled()));
    }
    if let Some((point, decay_rate)) = marks.fastest {
        if inside(&point) {
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    point,
                    7,
                    FASTEST.filled(),
                )))?
                .label(format!("fastest gains (decay {decay_rate:.4} 1/s)"))
                .legend(|(x, y)| TriangleMarker::new((x + 8, y), 7, FASTEST.filled()));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    root.present()?;
    Ok(())
}
