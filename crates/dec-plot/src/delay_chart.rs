//! The figures of `dec region --delay T --plot` (the K_p^a × K_d^a chart at a delay τ:
//! the classified grid points as cells, the D-subdivision boundaries, the file's gains and
//! the fastest gains at τ marked) and of `dec region --delay-range --plot` (the
//! τ × K_d^a chart at the file's K_p^a, the file's (τ, K_d^a) marked). Drawn with
//! [`crate::figure`] (docs/figures.md); deterministic bytes.

use dec_stability::delay::{ChartPoints, DelayChart, DelayRangeChart};
use dec_stability::GridAxis;

use crate::figure::style::{Colour, Dash, LineStyle, BLACK, SKY_BLUE, YELLOW};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::region::{class_cells, edges, gain_axes, range, sample, Mark, MarkKind};
use crate::PlotError;

/// A point marked on the chart besides the classified grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartMarks {
    /// The parameter file's active gains (K_p^a in N·m/rad, K_d^a in N·m·s/rad).
    pub file_gains: (f64, f64),
    /// The fastest gains at the chart's delay (K_p^a, K_d^a) and their decay rate in 1/s,
    /// when a design exists (`dec_stability::delay::fastest_design`).
    pub fastest: Option<((f64, f64), f64)>,
}

/// The classes of a delay chart's points, their legend text, colour and opacity.
const CLASSES: [(&str, Colour, f64); 3] = [
    (
        "stable: every root of q(s) in the left half-plane (grid points)",
        SKY_BLUE,
        0.45,
    ),
    (
        "unstable: a root of q(s) in the right half-plane (grid points)",
        YELLOW,
        0.55,
    ),
    ("on the boundary (q(0) = 0) or undecided", BLACK, 0.35),
];

/// The cells of a chart whose columns are `columns` and rows `rows` (row-major points).
fn cells(
    columns: &GridAxis,
    rows: &GridAxis,
    points: &ChartPoints,
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Item> {
    let cols = sample(columns.count);
    let row_index = sample(rows.count);
    let x_edges = edges(&cols, &|i| columns.value(i), x.0, x.1);
    let y_edges = edges(&row_index, &|i| rows.value(i), y.0, y.1);
    let class_of = |row: usize, col: usize| match points.classes.get(row * columns.count + col) {
        Some(&"stable") => 0,
        Some(&"unstable") => 1,
        _ => 2,
    };
    class_cells(&cols, &row_index, &x_edges, &y_edges, 3, &class_of)
        .into_iter()
        .zip(CLASSES)
        .filter(|(cells, _)| !cells.is_empty())
        .map(|(cells, (label, colour, opacity))| Item::Cells {
            label: Some(label.to_string()),
            cells,
            colour,
            opacity,
        })
        .collect()
}

/// Renders the K_p^a × K_d^a chart at its delay as an SVG document: the zero-root line
/// K_p^a = K_G − m g h − K_p^p (q(0) = 0) solid, the imaginary-root curve q(±iω) = 0
/// dashed, both black (exact boundaries), the file's gains as a black disc and the
/// fastest gains as a vermillion triangle.
pub fn render(chart: &DelayChart, marks: &ChartMarks) -> Result<String, PlotError> {
    let x = range(chart.kp.min, chart.kp.max);
    let y = range(chart.kd.min, chart.kd.max);
    let mut items = cells(&chart.kp, &chart.kd, &chart.points, x, y);
    let zero = chart.boundaries.zero_root.kp;
    if (x.0..=x.1).contains(&zero) {
        items.push(Item::Line {
            label: Some("zero-root line K_p^a = K_G − mgh − K_p^p, q(0) = 0".into()),
            points: vec![(zero, y.0), (zero, y.1)],
            style: LineStyle::solid(BLACK),
        });
    }
    // The imaginary-root curve, broken where it leaves the chart (the figure layer breaks
    // a line only at non-finite points; clipping keeps the rest inside the plot area).
    let inside = |p: (f64, f64)| (x.0..=x.1).contains(&p.0) && (y.0..=y.1).contains(&p.1);
    let mut curve = Vec::new();
    let mut previous_inside = false;
    for p in &chart.boundaries.imaginary_root {
        let point = (p.kp, p.kd);
        let now = inside(point);
        if now || previous_inside {
            curve.push(point);
        } else if curve.last().is_some_and(|q: &(f64, f64)| q.0.is_finite()) {
            curve.push((f64::NAN, f64::NAN));
        }
        previous_inside = now;
    }
    if curve.iter().filter(|p| inside(**p)).count() > 1 {
        items.push(Item::Line {
            label: Some("imaginary-root curve q(±iω) = 0".into()),
            points: curve,
            style: LineStyle::dashed(BLACK, Dash::Dashed),
        });
    }
    let mut listed = vec![Mark {
        label: "the file's gains".into(),
        kp: marks.file_gains.0,
        kd: marks.file_gains.1,
        kind: MarkKind::Design,
    }];
    if let Some(((kp, kd), decay_rate)) = marks.fastest {
        listed.push(Mark {
            label: format!(
                "fastest gains at τ (decay rate {} 1/s)",
                crate::reproduce::sig(decay_rate)
            ),
            kp,
            kd,
            kind: MarkKind::Designed,
        });
    }
    items.extend(
        listed
            .iter()
            .filter(|m| inside((m.kp, m.kd)))
            .map(Mark::item),
    );
    let (x_axis, y_axis) = gain_axes(x, y);
    let mut figure = Figure::new(
        &format!(
            "Stability of the delayed DEC model over K_p^a, K_d^a at τ = {} s",
            crate::reproduce::sig(chart.delay)
        ),
        vec![Panel::new(x_axis, y_axis, items)],
    );
    figure.caption = Some(summary(chart.kp.count, chart.kd.count, &chart.summary));
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

fn summary(columns: usize, rows: usize, s: &dec_stability::delay::ChartSummary) -> String {
    format!(
        "{columns} × {rows} grid, certified root counts of q(s): {} stable, {} unstable, {} boundary, {} undecided points",
        s.stable_points, s.unstable_points, s.boundary_points, s.undecided_points
    )
}

/// Renders the τ × K_d^a chart (at the file's K_p^a) as an SVG document, with
/// `file_point` (the file's τ in s and K_d^a in N·m·s/rad) marked as a black disc when
/// it lies on the chart.
pub fn render_delay_range(
    chart: &DelayRangeChart,
    file_point: Option<(f64, f64)>,
) -> Result<String, PlotError> {
    let x = range(chart.delay.min, chart.delay.max);
    let y = range(chart.kd.min, chart.kd.max);
    let mut items = cells(&chart.delay, &chart.kd, &chart.points, x, y);
    if let Some((delay, kd)) = file_point {
        if (x.0..=x.1).contains(&delay) && (y.0..=y.1).contains(&kd) {
            items.push(Item::Markers {
                label: Some(format!(
                    "the file's τ = {} s, K_d^a = {}",
                    crate::reproduce::sig(delay),
                    crate::reproduce::sig(kd)
                )),
                points: vec![(delay, kd)],
                marker: crate::figure::style::Marker::Circle,
                colour: BLACK,
                size: 10.0,
            });
        }
    }
    let panel = Panel::new(
        Axis::linear("feedback delay τ", "s", x.0, x.1),
        Axis::linear("K_d^a", "N·m·s/rad", y.0, y.1),
        items,
    );
    let mut figure = Figure::new(
        &format!(
            "Stability of the delayed DEC model over τ and K_d^a at K_p^a = {} N·m/rad",
            crate::reproduce::sig(chart.kp)
        ),
        vec![panel],
    );
    figure.caption = Some(summary(chart.delay.count, chart.kd.count, &chart.summary));
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}
