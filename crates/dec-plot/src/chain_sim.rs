//! The chain simulation figure (`dec simulate --params chain.json --plot`): every segment's
//! in-space angle φ_k and the whole-body COM angle ψ_1 in one panel, each joint's angle
//! θ_k in a second, the platform tilt α_FS in a third, over a shared time axis (one scale
//! per panel).
//!
//! One legend below the panels names every curve, so no two curves of the figure share a
//! colour (docs/figures.md): the segments and the COM in the styles of every chain figure
//! (`chain_frf::output_style`: from the feet up vermillion dashed, reddish purple
//! dash-dot, orange dotted, ..., the COM blue and solid; without the markers, which belong
//! to curves known only at a few points), the joints from the ankle up as an ordered
//! viridis family, solid, and the tilt bluish green. A segment k and the joint k below it
//! thus never look alike, though they are the same index k.

use crate::chain_frf::output_style;
use crate::common::{envelope, padded_range, MAX_POINTS_PER_CURVE};
use crate::figure::style::{family, LineStyle, GREEN};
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
    // A segment's stroke: its chain-figure style, never the COM's (whatever its name).
    let segment_style = |k: usize| LineStyle {
        marker: None,
        ..output_style("", k)
    };
    let mut angles: Vec<Item> = series
        .segments
        .iter()
        .enumerate()
        .map(|(k, s)| Item::Line {
            label: Some(format!("{} φ_{{{}}}", s.name, k + 1)),
            points: curve(s.values),
            style: segment_style(k),
        })
        .collect();
    angles.push(Item::Line {
        label: Some("whole-body COM ψ_{1}".into()),
        points: curve(series.com),
        style: LineStyle {
            marker: None,
            ..output_style(dec_sim::chain_frf::COM_OUTPUT, 0)
        },
    });
    let (lo, hi) = padded_range(
        series
            .segments
            .iter()
            .flat_map(|s| s.values.iter())
            .chain(series.com)
            .copied(),
    );
    let segments = Panel::new(time(), Axis::linear("φ_{k}, ψ_{1}", "rad", lo, hi), angles);
    let (jlo, jhi) = padded_range(series.joints.iter().flat_map(|s| s.values.iter()).copied());
    let count = series.joints.len();
    let joint_lines = series
        .joints
        .iter()
        .enumerate()
        .map(|(k, s)| Item::Line {
            label: Some(format!("{} θ_{{{}}}", s.name, k + 1)),
            points: curve(s.values),
            style: LineStyle::solid(family(k, count)),
        })
        .collect();
    let joints = Panel::new(time(), Axis::linear("θ_{k}", "rad", jlo, jhi), joint_lines);
    let (tlo, thi) = padded_range(series.tilt.iter().copied());
    let tilt = Panel::new(
        time(),
        Axis::linear("α_{FS}", "rad", tlo, thi),
        vec![Item::Line {
            label: Some("platform tilt α_{FS}".into()),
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

    /// The stroke attributes of an SVG path line (everything after its `d="..."`).
    fn stroke(line: &str) -> String {
        let after_d = line.split_once(" d=\"").map_or("", |(_, rest)| rest);
        after_d
            .split_once('"')
            .map_or("", |(_, rest)| rest)
            .trim_end_matches("/>")
            .trim()
            .to_string()
    }

    /// The `stroke="#..."` colour of a path's attributes.
    fn colour(attributes: &str) -> &str {
        attributes
            .split_once("stroke=\"")
            .and_then(|(_, rest)| rest.split_once('"'))
            .map_or("", |(c, _)| c)
    }

    /// One legend below the panels names every curve, so no two curves may look alike:
    /// for chains of two to five segments every legend swatch (colour and dash) is its own,
    /// each is the stroke of exactly one drawn curve, and segment k never shares a colour
    /// with joint k (they did: the legs and the ankle were both dark purple).
    #[test]
    fn every_curve_has_its_own_look_and_segment_k_is_not_joint_k() {
        let time: Vec<f64> = (0..300).map(|k| k as f64 * 0.01).collect();
        let names = ["legs", "thigh", "trunk", "neck", "head"];
        let joint_names = ["ankle", "knee", "hip", "spine", "atlas"];
        for count in 2..=5 {
            let values: Vec<Vec<f64>> = (0..2 * count + 2)
                .map(|j| {
                    let w = 1.0 + j as f64 * 0.37;
                    time.iter().map(|t| 0.01 * (w * t).sin()).collect()
                })
                .collect();
            let segments: Vec<NamedSeries<'_>> = (0..count)
                .map(|k| NamedSeries {
                    name: names[k],
                    values: &values[k],
                })
                .collect();
            let joints: Vec<NamedSeries<'_>> = (0..count)
                .map(|k| NamedSeries {
                    name: joint_names[k],
                    values: &values[count + k],
                })
                .collect();
            let svg = chain_simulation_svg(&ChainSimulationSeries {
                title: "A chain's response",
                time: &time,
                segments: &segments,
                joints: &joints,
                com: &values[2 * count],
                tilt: &values[2 * count + 1],
            })
            .expect("drawn");
            assert_eq!(crate::lint::lint(&svg), Vec::<String>::new(), "{count}");
            let swatches: Vec<String> = svg
                .lines()
                .filter(|l| l.contains("class=\"legend-swatch\""))
                .map(stroke)
                .collect();
            let drawn: Vec<String> = svg
                .lines()
                .filter(|l| l.contains("class=\"data\""))
                .map(stroke)
                .collect();
            // The segments, the COM, the joints and the tilt, in that order.
            assert_eq!(swatches.len(), 2 * count + 2, "{count}");
            assert_eq!(drawn.len(), 2 * count + 2, "{count}");
            for (i, swatch) in swatches.iter().enumerate() {
                let looks_alike = swatches.iter().filter(|s| *s == swatch).count();
                assert_eq!(looks_alike, 1, "{count} segments: swatch {i} {swatch}");
                let curves = drawn.iter().filter(|d| *d == swatch).count();
                assert_eq!(curves, 1, "{count} segments: swatch {i} {swatch}");
            }
            for k in 0..count {
                let (segment, joint) = (&swatches[k], &swatches[count + 1 + k]);
                assert_ne!(colour(segment), colour(joint), "{count} segments: k = {k}");
                assert!(!colour(segment).is_empty(), "{segment}");
            }
        }
    }
}
