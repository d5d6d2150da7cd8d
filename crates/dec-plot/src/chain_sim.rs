//! The chain simulation figure (`dec simulate --params chain.json --plot`): every segment's
//! in-space angle φ_k and the whole-body COM angle ψ_1 in one panel, each joint's angle
//! θ_k in a second, the platform tilt α_FS in a third, over a shared time axis
//! (docs/figures.md: the segments from the feet up as an ordered viridis family with their
//! own dashes, the COM angle blue, the tilt green; one scale per panel).

use crate::common::{envelope, padded_range, MAX_POINTS_PER_CURVE};
use crate::figure::style::{family, Dash, LineStyle, BLUE, GREEN};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::PlotError;

/// A named series of the figure.
#[derive(Debug, Clone, Copy)]
pub struct NamedSeries<'a> {
    /// The segment's or joint's name.
    pub name: &'a str,
    /// Its values, rad, one per time.
    pub values: &'a [f64],
}

/// The sampled chain run the figure shows. All slices have the time's length.
#[derive(Debug, Clone, Copy)]
pub struct ChainSimulationSeries<'a> {
    /// Title naming the chain and the scenario.
    pub title: &'a str,
    /// Sample times t in s, increasing.
    pub time: &'a [f64],
    /// Each segment's in-space angle φ_k, from the feet up.
    pub segments: &'a [NamedSeries<'a>],
    /// Each joint's angle θ_k = φ_k − φ_{k−1}, from the ankle up.
    pub joints: &'a [NamedSeries<'a>],
    /// The whole-body COM angle ψ_1, rad.
    pub com: &'a [f64],
    /// The platform tilt α_FS, rad.
    pub tilt: &'a [f64],
}

const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::DashDot];

/// The figure (module docs).
pub fn chain_simulation_svg(series: &ChainSimulationSeries<'_>) -> Result<String, PlotError> {
    let n = series.time.len();
    let lengths_ok = series.com.len() == n
        && series.tilt.len() == n
        && series.segments.iter().all(|s| s.values.len() == n)
        && series.joints.iter().all(|s| s.values.len() == n);
    if n < 2 || !lengths_ok || series.segments.is_empty() {
        return Err(PlotError(format!(
            "cannot plot: need at least two samples, one segment and equal lengths (t: {n})"
        )));
    }
    let (t0, t1) = (series.time[0], series.time[n - 1]);
    let time = || Axis::linear("time t", "s", t0, t1);
    let curve = |values: &[f64]| envelope(series.time, values, MAX_POINTS_PER_CURVE);
    let count = series.segments.len();
    let family_lines = |list: &[NamedSeries<'_>], prefix: &str| -> Vec<Item> {
        list.iter()
            .enumerate()
            .map(|(k, s)| Item::Line {
                label: Some(format!("{prefix}{}", s.name)),
                points: curve(s.values),
                style: LineStyle::dashed(family(k, count), DASHES[k % DASHES.len()]),
            })
            .collect()
    };
    let (lo, hi) = padded_range(
        series
            .segments
            .iter()
            .flat_map(|s| s.values.iter())
            .chain(series.com)
            .copied(),
    );
    let mut angles = family_lines(series.segments, "φ of ");
    angles.push(Item::Line {
        label: Some("ψ_{1}, whole-body COM".into()),
        points: curve(series.com),
        style: LineStyle::solid(BLUE).width(2.0),
    });
    let segments = Panel::new(time(), Axis::linear("φ_{k}, ψ_{1}", "rad", lo, hi), angles);
    let (jlo, jhi) = padded_range(series.joints.iter().flat_map(|s| s.values.iter()).copied());
    let joints = Panel::new(
        time(),
        Axis::linear("θ_{k}", "rad", jlo, jhi),
        family_lines(series.joints, "θ at "),
    );
    let (tlo, thi) = padded_range(series.tilt.iter().copied());
    let tilt = Panel::new(
        time(),
        Axis::linear("α_{FS}", "rad", tlo, thi),
        vec![Item::Line {
            label: Some("α_{FS}, platform tilt".into()),
            points: curve(series.tilt),
            style: LineStyle::solid(GREEN),
        }],
    );
    let mut figure = Figure::new(series.title, vec![segments, joints, tilt]);
    figure.share_x = true;
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-segment figure passes the figure lint and names every series; unequal
    /// lengths are refused.
    #[test]
    fn the_chain_figure_passes_the_lint() {
        let time: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
        let wave =
            |a: f64, w: f64| -> Vec<f64> { time.iter().map(|t| a * (w * t).sin()).collect() };
        let (legs, trunk, ankle, hip) = (
            wave(0.02, 2.0),
            wave(0.1, 3.0),
            wave(0.02, 1.0),
            wave(0.08, 3.0),
        );
        let (com, tilt) = (wave(0.03, 2.0), wave(0.01, 3.0));
        let segments = [
            NamedSeries {
                name: "legs",
                values: &legs,
            },
            NamedSeries {
                name: "trunk",
                values: &trunk,
            },
        ];
        let joints = [
            NamedSeries {
                name: "ankle",
                values: &ankle,
            },
            NamedSeries {
                name: "hip",
                values: &hip,
            },
        ];
        let series = ChainSimulationSeries {
            title: "Response to the tilt speed u = 0.03 cos(3 t) rad/s, chain two-link.json",
            time: &time,
            segments: &segments,
            joints: &joints,
            com: &com,
            tilt: &tilt,
        };
        let svg = chain_simulation_svg(&series).expect("drawn");
        assert_eq!(crate::lint::lint(&svg), Vec::<String>::new());
        for name in [
            "legs",
            "trunk",
            "ankle",
            "hip",
            "whole-body COM",
            "platform tilt",
        ] {
            assert!(svg.contains(name), "{name}");
        }
        let short = [NamedSeries {
            name: "legs",
            values: &legs[..10],
        }];
        let bad = ChainSimulationSeries {
            segments: &short,
            ..series
        };
        assert!(chain_simulation_svg(&bad).is_err());
    }
}
