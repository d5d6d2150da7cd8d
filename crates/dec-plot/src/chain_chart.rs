//! The figure of `dec region --params chain.json --joint NAME --plot`: the chain's stability
//! chart over one module's gains, each cell coloured by its combined verdict
//! (`docs/multilink.md`: both regimes stable, only inside, only outside, neither, undecided),
//! the file's gains marked. Drawn with [`crate::figure`] (docs/figures.md); deterministic
//! bytes.

use dec_stability::chain::{ChainRegion, ChainVerdict};

use crate::figure::style::{Colour, Marker, BLACK, BLUE, ORANGE, SKY_BLUE, YELLOW};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::region::{class_cells, edges, range, sample};
use crate::PlotError;

/// The combined verdicts as drawn: legend text, colour (Okabe–Ito) and opacity.
const CLASSES: [(&str, Colour, f64); 5] = [
    ("stable: both regimes (certified counts)", SKY_BLUE, 0.55),
    (
        "locally stable: inside stable, outside unstable",
        BLUE,
        0.55,
    ),
    (
        "locally unstable: inside unstable, outside stable (limit cycle expected)",
        ORANGE,
        0.6,
    ),
    ("unstable: both regimes", YELLOW, 0.6),
    (
        "undecided (a count not certified, or a boundary)",
        BLACK,
        0.35,
    ),
];

fn class(v: ChainVerdict) -> usize {
    match v {
        ChainVerdict::Stable => 0,
        ChainVerdict::LocallyStable => 1,
        ChainVerdict::LocallyUnstable => 2,
        ChainVerdict::Unstable => 3,
        ChainVerdict::Undecided => 4,
    }
}

/// Renders the chart as an SVG document, the file's gains as a black disc.
pub fn render(chart: &ChainRegion) -> Result<String, PlotError> {
    let x = range(chart.kp.min, chart.kp.max);
    let y = range(chart.kd.min, chart.kd.max);
    let cols = sample(chart.kp.count);
    let rows = sample(chart.kd.count);
    let x_edges = edges(&cols, &|i| chart.kp.value(i), x.0, x.1);
    let y_edges = edges(&rows, &|i| chart.kd.value(i), y.0, y.1);
    let width = chart.kp.count;
    let class_of = |row: usize, col: usize| {
        chart
            .verdict
            .get(row * width + col)
            .map_or(4, |v| class(*v))
    };
    let mut items: Vec<Item> = class_cells(&cols, &rows, &x_edges, &y_edges, 5, &class_of)
        .into_iter()
        .zip(CLASSES)
        .filter(|(cells, _)| !cells.is_empty())
        .map(|(cells, (label, colour, opacity))| Item::Cells {
            label: Some(label.to_string()),
            cells,
            colour,
            opacity,
        })
        .collect();
    let (kp, kd) = chart.file_gains;
    if (x.0..=x.1).contains(&kp) && (y.0..=y.1).contains(&kd) {
        items.push(Item::Markers {
            label: Some(format!(
                "the file's gains (K_p = {} N·m/rad, K_d = {} N·m·s/rad; other modules likewise)",
                crate::reproduce::sig(kp),
                crate::reproduce::sig(kd)
            )),
            points: vec![(kp, kd)],
            marker: Marker::Circle,
            colour: BLACK,
            size: 10.0,
        });
    }
    let joint = &chart.joint;
    let panel = Panel::new(
        Axis::linear(&format!("K_p of the {joint}"), "N·m/rad", x.0, x.1),
        Axis::linear(&format!("K_d of the {joint}"), "N·m·s/rad", y.0, y.1),
        items,
    );
    // One delay for every module reads as one value; different ones are named per joint.
    let delays = match chart.delays.split_first() {
        Some((first, rest)) if rest.iter().all(|d| d == first) => {
            format!("{} s", crate::reproduce::sig(*first))
        }
        _ => chart
            .delays
            .iter()
            .zip(&chart.joints)
            .map(|(d, j)| format!("{} s ({j})", crate::reproduce::sig(*d)))
            .collect::<Vec<_>>()
            .join(", "),
    };
    let mut figure = Figure::new(
        &format!(
            "Stability of the {}-link chain over the {joint}'s gains, τ = {delays}",
            chart.joints.len(),
        ),
        vec![panel],
    );
    let s = &chart.summary;
    figure.caption = Some(format!(
        "{} × {} grid, certified counts: {} stable, {} locally stable, {} locally unstable, {} \
         unstable, {} undecided",
        chart.kp.count,
        chart.kd.count,
        s.stable_points,
        s.locally_stable_points,
        s.locally_unstable_points,
        s.unstable_points,
        s.undecided_points
    ));
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}
