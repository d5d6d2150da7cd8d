//! The SVG drawing of `dec region --plot`: the computed verdicts as cells, the
//! exact boundary lines, Lemma 1's lines and the counterexample band.
//!
//! Deterministic: the same map gives the same bytes (plotters' SVG backend has
//! no clock or randomness; every coordinate comes from the map).

use dec_stability::{RegionMap, Verdict};
use plotters::prelude::*;

use crate::PlotError;

/// At most this many cells per axis are drawn (a 1000 × 1000 map is sampled
/// every 5th point), which keeps the SVG below a few MB.
const MAX_CELLS: usize = 200;
/// The band is often far thinner than a pixel; it is drawn at least this thick.
const MIN_BAND_PIXELS: f64 = 3.0;
const WIDTH: u32 = 900;
const HEIGHT: u32 = 700;

const STABLE: RGBColor = RGBColor(196, 230, 196);
const UNSTABLE: RGBColor = RGBColor(244, 204, 204);
const COUNTEREXAMPLE: RGBColor = RGBColor(255, 160, 40);
const LEMMA1: RGBColor = RGBColor(30, 80, 200);
const BAND_EDGE: RGBColor = RGBColor(150, 70, 0);

/// The indices of at most MAX_CELLS evenly spread samples of 0..count.
fn sample(count: usize) -> Vec<usize> {
    if count <= MAX_CELLS {
        return (0..count).collect();
    }
    (0..MAX_CELLS)
        .map(|k| (k * (count - 1) + (MAX_CELLS - 1) / 2) / (MAX_CELLS - 1))
        .collect()
}

/// A plotting range for an axis: its bounds, or 1 + 5 % around a single value, kept
/// inside ±f64::MAX so that the axis span stays finite (GridAxis guarantees it for grids).
fn range(min: f64, max: f64) -> (f64, f64) {
    if min < max {
        (min, max)
    } else {
        let lo = (min - 1.0 - min.abs() * 0.05).max(-f64::MAX);
        let hi = (max + 1.0 + max.abs() * 0.05).min(f64::MAX);
        (lo, hi)
    }
}

/// Renders the map as an SVG document.
pub fn render(map: &RegionMap) -> Result<String, PlotError> {
    let mut svg = String::new();
    draw(map, &mut svg).map_err(|e| PlotError(format!("--plot: cannot draw: {e}")))?;
    Ok(svg)
}

fn draw(map: &RegionMap, svg: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let (x0, x1) = range(map.kp.min, map.kp.max);
    let (y0, y1) = range(map.kd.min, map.kd.max);
    let root = SVGBackend::with_string(svg, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "DEC stability region over the active gains",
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

    // Cells: each sampled point covers the rectangle half-way to its sampled neighbours.
    let cols = sample(map.kp.count);
    let rows = sample(map.kd.count);
    let edges =
        |idx: &[usize], value: &dyn Fn(usize) -> f64, lo: f64, hi: f64| -> Vec<(f64, f64)> {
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
        };
    let x_edges = edges(&cols, &|i| map.kp.value(i), x0, x1);
    let y_edges = edges(&rows, &|i| map.kd.value(i), y0, y1);
    let classes: [(&str, RGBColor); 3] = [
        ("stable (Lyapunov): computed grid points", STABLE),
        ("unstable: computed grid points", UNSTABLE),
        ("Lemma 1 claims stable, actually unstable", COUNTEREXAMPLE),
    ];
    // Class of each sampled cell, then runs of equal class along a row merged
    // into one rectangle (a 200 × 200 map is a few hundred rectangles, not 40 000).
    let class_of = |row: usize, col: usize| {
        let p = map.point(col, row);
        match (p.verdict == Verdict::Unstable, p.lemma1_claims_stable) {
            (false, _) => 0,
            (true, false) => 1,
            (true, true) => 2,
        }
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
        let colour = *colour;
        chart
            .draw_series(cells)?
            .label(*label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled()));
    }

    // The counterexample band, from its closed form, at least MIN_BAND_PIXELS thick.
    if let Some(band) = map.counterexample_band {
        let pixels_per_kd = f64::from(HEIGHT) * 0.8 / (y1 - y0);
        let half = ((band.kd_max - band.kd_min) / 2.0).max(MIN_BAND_PIXELS / 2.0 / pixels_per_kd);
        let mid = (band.kd_min + band.kd_max) / 2.0;
        let (b0, b1) = ((mid - half).max(y0), (mid + half).min(y1));
        let right0 = band.kp_max_at_kd_min.min(x1);
        let right1 = band.kp_max_at_kd_max.min(x1);
        if b0 < b1 && right0.max(right1) > x0 {
            let polygon = vec![
                (x0, b0),
                (right0.max(x0), b0),
                (right1.max(x0), b1),
                (x0, b1),
            ];
            let width = band.kd_max - band.kd_min;
            let mut outline = polygon.clone();
            outline.push(polygon[0]);
            chart
                .draw_series(std::iter::once(Polygon::new(polygon, COUNTEREXAMPLE.mix(0.85).filled())))?
                .label(format!(
                    "Lemma 1 counterexample band (K_d^a width {width:.4}, drawn ≥ {MIN_BAND_PIXELS} px)"
                ))
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 3), (x + 16, y + 3)], COUNTEREXAMPLE.mix(0.85).filled())
                });
            // The closed-form edge, so the computed cells can be compared with it.
            chart.draw_series(std::iter::once(PathElement::new(
                outline,
                BAND_EDGE.stroke_width(1),
            )))?;
        }
    }

    // Exact boundaries: K_d^a = -K_d^p and K_p^a = K_G - m g h - K_p^p.
    let lines = map.boundaries;
    let mut exact = Vec::new();
    if (y0..=y1).contains(&lines.damping_kd) {
        exact.push(vec![(x0, lines.damping_kd), (x1, lines.damping_kd)]);
    }
    if (x0..=x1).contains(&lines.stiffness_kp) {
        exact.push(vec![(lines.stiffness_kp, y0), (lines.stiffness_kp, y1)]);
    }
    let mut first = true;
    for segment in exact {
        let series = chart.draw_series(LineSeries::new(segment, BLACK.stroke_width(2)))?;
        if first {
            series
                .label("exact boundaries: K_d^a = -K_d^p, K_p^a = K_G - m g h - K_p^p")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2))
                });
            first = false;
        }
    }
    // Lemma 1: (ineq1) K_d^a = c_L J_B - K_d^p and (ineq2) K_p^a = intercept - c_L K_d^a.
    let mut lemma = Vec::new();
    if (y0..=y1).contains(&lines.lemma1_kd) {
        lemma.push(vec![(x0, lines.lemma1_kd), (x1, lines.lemma1_kd)]);
    }
    let ineq2 = |kd: f64| lines.lemma1_kp_intercept + lines.lemma1_kp_slope * kd;
    let (p0, p1) = (ineq2(y0), ineq2(y1));
    if p0.min(p1) <= x1 && p0.max(p1) >= x0 {
        lemma.push(vec![(p0, y0), (p1, y1)]);
    }
    let mut first = true;
    for segment in lemma {
        let series =
            chart.draw_series(DashedLineSeries::new(segment, 8, 5, LEMMA1.stroke_width(2)))?;
        if first {
            series
                .label("Lemma 1 lines (ineq1), (ineq2)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], LEMMA1.stroke_width(2))
                });
            first = false;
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
