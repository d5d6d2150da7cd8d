//! The figures of `dec region --delay T --plot` (the K_p^a × K_d^a chart at a delay τ:
//! the classified grid points as cells, the D-subdivision boundaries, the file's gains and
//! the fastest gains at τ marked) and of `dec region --delay-range --plot` (the
//! τ × K_d^a chart at the file's K_p^a with the delay-margin curve τ*(K_d^a), the file's
//! (τ, K_d^a) marked). Drawn with
//! [`crate::figure`] (docs/figures.md); deterministic bytes.

use dec_stability::delay::{ChartPoints, DelayChart, DelayRangeChart};
use dec_stability::{GridAxis, Verdict};

use crate::figure::style::{Colour, Dash, LineStyle, BLACK, SKY_BLUE, YELLOW};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::region::{class_cells, edges, gain_axes, range, sample, Mark, MarkKind};
use crate::PlotError;

/// A point marked on the chart besides the classified grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartMarks {
    /// The parameter file's active gains (K_p^a in N·m/rad, K_d^a in N·m·s/rad).
    pub file_gains: (f64, f64),
    /// The legend's name of `file_gains`: `dec region` says "the file's gains", the
    /// explorer of `dec serve` "the current gains".
    pub gains_label: &'static str,
    /// The fastest gains at the chart's delay (K_p^a, K_d^a) and their decay rate in 1/s,
    /// when a design exists (`dec_stability::delay::fastest_design`).
    pub fastest: Option<((f64, f64), f64)>,
}

/// The verdicts of a delay chart's points as drawn, their legend text, colour and opacity
/// (the delay-free region map's colours).
const CLASSES: [(&str, Colour, f64); 3] = [
    (
        "stable (Lyapunov), certified root count of q(s), grid points",
        SKY_BLUE,
        0.45,
    ),
    (
        "unstable, certified root count of q(s), grid points",
        YELLOW,
        0.55,
    ),
    (
        "undecided (precision cap of the certified count)",
        BLACK,
        0.35,
    ),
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
    let class_of = |row: usize, col: usize| match points.verdict.get(row * columns.count + col) {
        Some(Verdict::LyapunovStable | Verdict::AsymptoticallyStable) => 0,
        Some(Verdict::Unstable) => 1,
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

/// The polyline through `points` cut to the box x × y: a segment leaving the box ends on
/// its edge (Liang–Barsky), the pieces outside are dropped and the pieces inside are
/// separated by a non-finite point (where the figure layer breaks a line). A non-finite
/// input point breaks the line too.
pub fn clip_polyline(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open = false;
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let finite = a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite();
        let Some((p, q)) = finite.then(|| clip_segment(a, b, x, y)).flatten() else {
            if open {
                out.push((f64::NAN, f64::NAN));
                open = false;
            }
            continue;
        };
        if !open || out.last() != Some(&p) {
            if open {
                out.push((f64::NAN, f64::NAN));
            }
            out.push(p);
        }
        out.push(q);
        // The piece continues only if the segment ended inside (q = b).
        open = q == b;
        if !open {
            out.push((f64::NAN, f64::NAN));
        }
    }
    while out.last().is_some_and(|p| !p.0.is_finite()) {
        out.pop();
    }
    out
}

/// The part of the segment a → b inside the box x × y, if any (Liang–Barsky).
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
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
    // The imaginary-root curve, cut where it leaves the chart.
    let inside = |p: (f64, f64)| (x.0..=x.1).contains(&p.0) && (y.0..=y.1).contains(&p.1);
    let samples: Vec<(f64, f64)> = chart
        .boundaries
        .imaginary_root
        .iter()
        .map(|p| (p.kp, p.kd))
        .collect();
    let curve = clip_polyline(&samples, x, y);
    if curve.iter().filter(|p| p.0.is_finite()).count() > 1 {
        items.push(Item::Line {
            label: Some("imaginary-root curve q(±iω) = 0".into()),
            points: curve,
            style: LineStyle::dashed(BLACK, Dash::Dashed),
        });
    }
    let mut listed = vec![Mark {
        label: marks.gains_label.into(),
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
        "{columns} × {rows} grid, certified root counts of q(s): {} stable, {} unstable, {} undecided points ({} exactly on a boundary)",
        s.stable_points, s.unstable_points, s.undecided_points, s.boundary_points
    )
}

/// Renders the τ × K_d^a chart (at the file's K_p^a) as an SVG document: the classified
/// points as cells, the delay-margin curve τ*(K_d^a) (`chart.delay_margin`, an exact
/// boundary) as a solid black line, with
/// `file_point` (the file's τ in s and K_d^a in N·m·s/rad) marked as a black disc when
/// it lies on the chart.
pub fn render_delay_range(
    chart: &DelayRangeChart,
    file_point: Option<(f64, f64)>,
) -> Result<String, PlotError> {
    let x = range(chart.delay.min, chart.delay.max);
    let y = range(chart.kd.min, chart.kd.max);
    let mut items = cells(&chart.delay, &chart.kd, &chart.points, x, y);
    let mut margin = Vec::new();
    for segment in &chart.delay_margin.segments {
        let points: Vec<(f64, f64)> = segment.iter().map(|p| (p.delay, p.kd)).collect();
        let piece = clip_polyline(&points, x, y);
        if !piece.is_empty() {
            if !margin.is_empty() {
                margin.push((f64::NAN, f64::NAN));
            }
            margin.extend(piece);
        }
    }
    if margin.iter().filter(|p| p.0.is_finite()).count() > 1 {
        items.push(Item::Line {
            label: Some(
                "delay margin τ^*(K_d^a): a root pair of q(s) reaches the imaginary axis".into(),
            ),
            points: margin,
            style: LineStyle::solid(BLACK),
        });
    }
    if let Some((delay, kd)) = file_point {
        if (x.0..=x.1).contains(&delay) && (y.0..=y.1).contains(&kd) {
            items.push(Item::Markers {
                label: Some(format!(
                    "the file's τ = {} s, K_d^a = {} N·m·s/rad",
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

#[cfg(test)]
mod tests {
    use super::clip_polyline;

    const BOX: ((f64, f64), (f64, f64)) = ((0.0, 1.0), (0.0, 1.0));

    #[test]
    fn a_curve_leaving_the_box_ends_on_its_edge() {
        let cut = clip_polyline(&[(0.5, 0.5), (0.75, 0.5), (1.25, 0.75)], BOX.0, BOX.1);
        assert_eq!(cut, vec![(0.5, 0.5), (0.75, 0.5), (1.0, 0.625)]);
    }

    #[test]
    fn a_curve_leaving_and_reentering_is_broken_once() {
        let cut = clip_polyline(
            &[(0.5, 0.5), (1.5, 0.5), (1.5, 0.25), (0.5, 0.25)],
            BOX.0,
            BOX.1,
        );
        assert_eq!(cut.len(), 5);
        assert_eq!(cut[..2], [(0.5, 0.5), (1.0, 0.5)]);
        assert!(cut[2].0.is_nan());
        assert_eq!(cut[3..], [(1.0, 0.25), (0.5, 0.25)]);
    }

    #[test]
    fn a_segment_through_the_box_keeps_its_chord_and_outside_points_vanish() {
        let cut = clip_polyline(&[(-1.0, 0.5), (2.0, 0.5)], BOX.0, BOX.1);
        assert_eq!(cut, vec![(0.0, 0.5), (1.0, 0.5)]);
        assert!(clip_polyline(&[(2.0, 2.0), (3.0, 2.0)], BOX.0, BOX.1).is_empty());
        let broken = clip_polyline(&[(0.25, 0.25), (f64::NAN, 0.5), (0.75, 0.75)], BOX.0, BOX.1);
        assert!(broken.is_empty());
    }
}
