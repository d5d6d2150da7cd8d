//! The figure of `dec region --plot` and of `dec reproduce`'s region.svg: the computed
//! verdicts as cells over (K_p^a, K_d^a), the exact boundary lines, Lemma 1's lines, the
//! counterexample band from its closed form, and marked design points.
//!
//! Deterministic: the same map and marks give the same bytes.

use dec_stability::{RegionMap, Verdict};

use crate::figure::style::{
    Colour, Dash, LineStyle, Marker, BLACK, PURPLE, SKY_BLUE, VERMILLION, YELLOW,
};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::PlotError;

/// At most this many cells per axis are drawn (a 1000 × 1000 map is sampled
/// every 5th point), which keeps the SVG below a few MB.
const MAX_CELLS: usize = 200;

/// What a marked point is; it sets the marker and colour (docs/figures.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    /// The parameter file's or the paper's gains: black disc.
    Design,
    /// A Lemma 1 counterexample: purple diamond.
    Counterexample,
    /// Designed or fastest gains: vermillion triangle.
    Designed,
}

/// A point marked on a region chart and listed in its legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Legend text (markup).
    pub label: String,
    /// K_p^a in N·m/rad.
    pub kp: f64,
    /// K_d^a in N·m·s/rad.
    pub kd: f64,
    /// Kind.
    pub kind: MarkKind,
}

impl Mark {
    /// The marker item of this mark.
    pub(crate) fn item(&self) -> Item {
        let (marker, colour, size) = match self.kind {
            MarkKind::Design => (Marker::Circle, BLACK, 10.0),
            MarkKind::Counterexample => (Marker::Diamond, PURPLE, 13.0),
            MarkKind::Designed => (Marker::Triangle, VERMILLION, 13.0),
        };
        Item::Markers {
            label: Some(format!(
                "{} (K_p^a = {}, K_d^a = {})",
                self.label,
                crate::reproduce::sig(self.kp),
                crate::reproduce::sig(self.kd)
            )),
            points: vec![(self.kp, self.kd)],
            marker,
            colour,
            size,
        }
    }
}

/// The indices of at most MAX_CELLS evenly spread samples of 0..count.
pub(crate) fn sample(count: usize) -> Vec<usize> {
    if count <= MAX_CELLS {
        return (0..count).collect();
    }
    (0..MAX_CELLS)
        .map(|k| (k * (count - 1) + (MAX_CELLS - 1) / 2) / (MAX_CELLS - 1))
        .collect()
}

/// A plotting range for an axis: its bounds, or 1 + 5 % around a single value, kept
/// inside ±f64::MAX so that the axis span stays finite (GridAxis guarantees it for grids).
pub(crate) fn range(min: f64, max: f64) -> (f64, f64) {
    // A subnormal span is widened like a single value: it has no usable ticks.
    if min < max && (max - min).is_normal() {
        (min, max)
    } else {
        let lo = (min - 1.0 - min.abs() * 0.05).max(-f64::MAX);
        let hi = (max + 1.0 + max.abs() * 0.05).min(f64::MAX);
        (lo, hi)
    }
}

/// Cell edges: each sampled point covers the interval half-way to its sampled neighbours.
pub(crate) fn edges(
    idx: &[usize],
    value: &dyn Fn(usize) -> f64,
    lo: f64,
    hi: f64,
) -> Vec<(f64, f64)> {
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

/// Cells of each class (0..classes), runs of equal class along a row merged into one
/// rectangle (a 200 × 200 map is a few hundred rectangles, not 40 000).
pub(crate) fn class_cells(
    cols: &[usize],
    rows: &[usize],
    x_edges: &[(f64, f64)],
    y_edges: &[(f64, f64)],
    classes: usize,
    class_of: &dyn Fn(usize, usize) -> usize,
) -> Vec<Vec<[f64; 4]>> {
    let mut runs = vec![Vec::new(); classes];
    for (r, &row) in rows.iter().enumerate() {
        let mut start = 0;
        while start < cols.len() {
            let class = class_of(row, cols[start]);
            let mut end = start;
            while end + 1 < cols.len() && class_of(row, cols[end + 1]) == class {
                end += 1;
            }
            runs[class].push([x_edges[start].0, y_edges[r].0, x_edges[end].1, y_edges[r].1]);
            start = end + 1;
        }
    }
    runs
}

/// The gain axes of a region chart.
pub(crate) fn gain_axes(x: (f64, f64), y: (f64, f64)) -> (Axis, Axis) {
    (
        Axis::linear("K_p^a", "N·m/rad", x.0, x.1),
        Axis::linear("K_d^a", "N·m·s/rad", y.0, y.1),
    )
}

/// Renders the map with `marks` as an SVG document.
pub fn render(map: &RegionMap, marks: &[Mark]) -> Result<String, PlotError> {
    let (x0, x1) = range(map.kp.min, map.kp.max);
    let (y0, y1) = range(map.kd.min, map.kd.max);
    let cols = sample(map.kp.count);
    let rows = sample(map.kd.count);
    let x_edges = edges(&cols, &|i| map.kp.value(i), x0, x1);
    let y_edges = edges(&rows, &|i| map.kd.value(i), y0, y1);
    let classes: [(&str, Colour, f64); 3] = [
        ("stable (Lyapunov), computed grid points", SKY_BLUE, 0.45),
        ("unstable, computed grid points", YELLOW, 0.55),
        ("Lemma 1 claims stable, actually unstable", PURPLE, 0.75),
    ];
    let class_of = |row: usize, col: usize| {
        let p = map.point(col, row);
        match (p.verdict == Verdict::Unstable, p.lemma1_claims_stable) {
            (false, _) => 0,
            (true, false) => 1,
            (true, true) => 2,
        }
    };
    let cells = class_cells(&cols, &rows, &x_edges, &y_edges, 3, &class_of);
    let mut items: Vec<Item> = classes
        .iter()
        .zip(cells)
        .filter(|(_, cells)| !cells.is_empty())
        .map(|((label, colour, opacity), cells)| Item::Cells {
            label: Some((*label).to_string()),
            cells,
            colour: *colour,
            opacity: *opacity,
        })
        .collect();
    // The counterexample band from its closed form, outlined so that it stays visible
    // however thin it is.
    let band = map.counterexample_band.and_then(|band| {
        let (b0, b1) = (band.kd_min.max(y0), band.kd_max.min(y1));
        let right0 = band.kp_max_at_kd_min.min(x1);
        let right1 = band.kp_max_at_kd_max.min(x1);
        (b0 < b1 && right0.max(right1) > x0).then(|| {
            (
                vec![
                    (x0, b0),
                    (right0.max(x0), b0),
                    (right1.max(x0), b1),
                    (x0, b1),
                ],
                band.kd_max - band.kd_min,
            )
        })
    });
    if let Some((polygon, width)) = &band {
        items.push(Item::Area {
            label: Some(format!(
                "Lemma 1 counterexample band, closed form (K_d^a width {})",
                crate::reproduce::sig(*width)
            )),
            polygon: polygon.clone(),
            colour: PURPLE,
            opacity: 0.35,
            outline: Some(LineStyle::solid(PURPLE).width(1.5)),
        });
    }
    // Exact boundaries: K_d^a = -K_d^p and K_p^a = K_G - m g h - K_p^p.
    let lines = map.boundaries;
    let exact = LineStyle::solid(BLACK).width(2.0);
    let exact_label = "exact boundaries K_d^a = −K_d^p, K_p^a = K_G − mgh − K_p^p";
    if (y0..=y1).contains(&lines.damping_kd) {
        items.push(Item::Line {
            label: Some(exact_label.into()),
            points: vec![(x0, lines.damping_kd), (x1, lines.damping_kd)],
            style: exact,
        });
    }
    if (x0..=x1).contains(&lines.stiffness_kp) {
        items.push(Item::Line {
            label: Some(exact_label.into()),
            points: vec![(lines.stiffness_kp, y0), (lines.stiffness_kp, y1)],
            style: exact,
        });
    }
    // Lemma 1: (ineq1) K_d^a = c_L J_B - K_d^p and (ineq2) K_p^a = intercept - c_L K_d^a.
    let lemma = LineStyle::dashed(PURPLE, Dash::Dashed).width(2.0);
    let lemma_label = "Lemma 1 lines (ineq1), (ineq2)";
    if (y0..=y1).contains(&lines.lemma1_kd) {
        items.push(Item::Line {
            label: Some(lemma_label.into()),
            points: vec![(x0, lines.lemma1_kd), (x1, lines.lemma1_kd)],
            style: lemma,
        });
    }
    let ineq2 = |kd: f64| lines.lemma1_kp_intercept + lines.lemma1_kp_slope * kd;
    let (p0, p1) = (ineq2(y0), ineq2(y1));
    if p0.min(p1) <= x1 && p0.max(p1) >= x0 {
        items.push(Item::Line {
            label: Some(lemma_label.into()),
            points: vec![(p0, y0), (p1, y1)],
            style: lemma,
        });
    }
    let inside = |m: &&Mark| (x0..=x1).contains(&m.kp) && (y0..=y1).contains(&m.kd);
    items.extend(marks.iter().filter(inside).map(Mark::item));
    let (x_axis, y_axis) = gain_axes((x0, x1), (y0, y1));
    let mut panels = vec![Panel::new(x_axis, y_axis, items.clone())];
    // A band thinner than 2 % of the axis gets a second panel zoomed onto it.
    if let Some((polygon, width)) = &band {
        if *width < 0.02 * (y1 - y0) {
            let (b0, b1) = (polygon[0].1, polygon[3].1);
            let pad = (b1 - b0).max(f64::MIN_POSITIVE);
            let (z0, z1) = ((b0 - pad).max(y0), (b1 + pad).min(y1));
            if z0 < z1 {
                let (x_axis, y_axis) = gain_axes((x0, x1), (z0, z1));
                let mut zoom = Panel::new(x_axis, y_axis, items);
                zoom.heading = Some("zoom onto the counterexample band".into());
                panels[0].heading = Some("the whole grid".into());
                panels.push(zoom);
            }
        }
    }
    let mut figure = Figure::new(
        "DEC stability region over the active gains K_p^a, K_d^a",
        panels,
    );
    figure.caption = Some(format!(
        "{} × {} grid (dec-stability verdicts); {} of its points are Lemma 1 counterexamples",
        map.kp.count, map.kd.count, map.summary.lemma1_counterexample_points
    ));
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}
