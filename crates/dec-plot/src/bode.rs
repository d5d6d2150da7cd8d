//! Posturography figures: the Bode form of a frequency response (gain |α_BS / α_FS| on
//! log-log axes above, unwrapped phase in degrees on lin-log axes below, over one shared
//! frequency axis in Hz; one curve per stimulus amplitude, measured points with their 95%
//! bounds as bars) and the trace of a tilt stimulus. Drawn with [`crate::figure`] to the
//! standard of docs/figures.md; deterministic bytes.

use crate::common::padded_range;
use crate::figure::style::{family, Colour, Dash, LineStyle, Marker, BLACK, GREEN};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel, TALL_HEIGHT};
use crate::PlotError;

/// One point of a Bode curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodePoint {
    /// Frequency, Hz (> 0).
    pub frequency_hz: f64,
    /// |H| (> 0 to be drawn).
    pub gain: f64,
    /// Unwrapped phase, degrees.
    pub phase_deg: f64,
    /// 95% bounds on the gain and phase, for measured points.
    pub bounds: Option<Bounds>,
}

/// A curve: a label and its points; measured curves are drawn as markers with bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeCurve {
    /// Legend text.
    pub label: String,
    /// The points, in increasing frequency.
    pub points: Vec<BodePoint>,
    /// Markers with error bars instead of a line.
    pub measured: bool,
}

/// The 95% bounds of a measured point: gain, phase in degrees.
pub type Bounds = ([f64; 2], [f64; 2]);

/// Dash patterns cycled through the members of a family, so the curves stay apart in
/// greyscale too.
pub(crate) const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted];
/// Markers cycled through measured series.
pub(crate) const MARKERS: [Marker; 4] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Diamond,
];

/// Model curves with at most this many points (a binned FRF, not a dense Bode curve)
/// carry a marker at each point.
pub(crate) const MARKED_UP_TO: usize = 40;

/// A log axis range holding `values` (positive, finite ones) with a factor `pad` of room
/// on each side, if its ends are normal finite numbers.
pub(crate) fn log_range(values: impl Iterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (lo, hi) = (lo / pad, hi * pad);
    (lo.is_normal() && hi.is_finite() && lo < hi).then_some((lo, hi))
}

/// The frequency axis of every frequency-response figure.
pub(crate) fn frequency_axis(range: (f64, f64)) -> Axis {
    Axis::log("frequency f", "Hz", range.0, range.1)
}

/// The gain axis (|α_BS / α_FS| is rad/rad: a pure number).
pub(crate) fn gain_axis(range: (f64, f64)) -> Axis {
    Axis::log("gain |α_{BS} / α_{FS}|", "", range.0, range.1)
}

/// The phase axis: the range of `values` with 5 % room, at least ±5°.
pub(crate) fn phase_axis(values: impl Iterator<Item = f64>) -> Axis {
    let (lo, hi) = padded_range(values);
    let (lo, hi) = if hi - lo < 10.0 {
        let mid = 0.5 * (lo + hi);
        (mid - 5.0, mid + 5.0)
    } else {
        (lo, hi)
    };
    Axis::linear("phase of α_{BS} / α_{FS}", "deg", lo, hi)
}

/// The two-panel Bode figure of `gain` and `phase` items under `title`.
pub(crate) fn bode_figure(
    title: &str,
    caption: Option<String>,
    f_range: (f64, f64),
    g_range: (f64, f64),
    phase: Axis,
    (gain_items, phase_items): (Vec<Item>, Vec<Item>),
) -> Result<String, PlotError> {
    let mut gain = Panel::new(frequency_axis(f_range), gain_axis(g_range), gain_items);
    gain.weight = 1.2;
    let phase = Panel::new(frequency_axis(f_range), phase, phase_items);
    let mut figure = Figure::new(title, vec![gain, phase]);
    figure.height = TALL_HEIGHT;
    figure.caption = caption;
    figure.share_x = true;
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

fn drawable(p: &BodePoint) -> bool {
    p.frequency_hz > 0.0
        && p.frequency_hz.is_finite()
        && p.gain > 0.0
        && p.gain.is_finite()
        && p.phase_deg.is_finite()
}

/// The Bode figure of `curves` under `title`: model curves (in `curves` order, an ordered
/// family such as one per amplitude) as lines in viridis samples with alternating dash
/// patterns (marked at each point when there are at most 40), measured curves as black markers with their 95% bounds as bars. A gain bound
/// that is not positive is drawn down to the axis.
pub fn bode_svg(title: &str, curves: &[BodeCurve]) -> Result<String, PlotError> {
    let points = || {
        curves
            .iter()
            .flat_map(|c| c.points.iter())
            .filter(|p| drawable(p))
    };
    let unusable =
        || PlotError("cannot plot: no point with positive finite frequency, gain and phase".into());
    let f_range = log_range(points().map(|p| p.frequency_hz), 1.25).ok_or_else(unusable)?;
    let g_range = log_range(
        points().flat_map(|p| {
            let (lo, hi) = p.bounds.map_or((p.gain, p.gain), |(g, _)| (g[0], g[1]));
            [p.gain, lo, hi]
        }),
        1.4,
    )
    .ok_or_else(unusable)?;
    let phase = phase_axis(points().flat_map(|p| {
        let (lo, hi) = p
            .bounds
            .map_or((p.phase_deg, p.phase_deg), |(_, ph)| (ph[0], ph[1]));
        [p.phase_deg, lo, hi]
    }));
    let models = curves.iter().filter(|c| !c.measured).count();
    let (mut gain_items, mut phase_items) = (Vec::new(), Vec::new());
    let (mut model_index, mut measured_index) = (0, 0);
    for curve in curves {
        let shown: Vec<&BodePoint> = curve.points.iter().filter(|p| drawable(p)).collect();
        let gains: Vec<(f64, f64)> = shown.iter().map(|p| (p.frequency_hz, p.gain)).collect();
        let phases: Vec<(f64, f64)> = shown
            .iter()
            .map(|p| (p.frequency_hz, p.phase_deg))
            .collect();
        if curve.measured {
            let marker = MARKERS[measured_index % MARKERS.len()];
            measured_index += 1;
            let bars = |pick: &dyn Fn(&Bounds) -> [f64; 2]| {
                shown
                    .iter()
                    .filter_map(|p| {
                        let [lo, hi] = pick(&p.bounds?);
                        (lo.is_finite() && hi.is_finite() && hi > lo).then_some((
                            p.frequency_hz,
                            lo,
                            hi,
                        ))
                    })
                    .collect::<Vec<_>>()
            };
            let gain_bars = bars(&|b| [if b.0[0] > 0.0 { b.0[0] } else { g_range.0 }, b.0[1]]);
            gain_items.push(measured_items(
                &curve.label,
                gains,
                gain_bars,
                marker,
                BLACK,
            ));
            phase_items.push(measured_items("", phases, bars(&|b| b.1), marker, BLACK));
        } else {
            let mut style = LineStyle::dashed(
                family(model_index, models),
                DASHES[model_index % DASHES.len()],
            );
            // A sparse curve (the binned FRF) is computed only at its points: they are
            // marked, so the straight segments between them read as joins, not as data.
            if shown.len() <= MARKED_UP_TO {
                style.marker = Some(MARKERS[model_index % MARKERS.len()]);
            }
            model_index += 1;
            gain_items.push(vec![Item::Line {
                label: Some(curve.label.clone()),
                points: gains,
                style,
            }]);
            phase_items.push(vec![Item::Line {
                label: None,
                points: phases,
                style,
            }]);
        }
    }
    // Draw bars behind the markers, each measured series as (bars, markers).
    let flatten = |items: Vec<Item>| -> Vec<Item> {
        let (mut back, mut front): (Vec<Item>, Vec<Item>) = (Vec::new(), Vec::new());
        for item in items {
            match item {
                Item::ErrorBars { .. } => back.push(item),
                other => front.push(other),
            }
        }
        back.extend(front);
        back
    };
    let split = |items: Vec<Vec<Item>>| flatten(items.into_iter().flatten().collect());
    let gain_items = split(gain_items);
    let phase_items = split(phase_items);
    let caption = (measured_index > 0).then(|| "bars: 95% bounds of the measured points".into());
    bode_figure(
        title,
        caption,
        f_range,
        g_range,
        phase,
        (gain_items, phase_items),
    )
}

/// A measured series: its bars and its markers (labelled unless `label` is empty).
pub(crate) fn measured_items(
    label: &str,
    points: Vec<(f64, f64)>,
    bars: Vec<(f64, f64, f64)>,
    marker: Marker,
    colour: Colour,
) -> Vec<Item> {
    vec![
        Item::ErrorBars { bars, colour },
        Item::Markers {
            label: (!label.is_empty()).then(|| label.to_string()),
            points,
            marker,
            colour,
            size: 7.0,
        },
    ]
}

/// The tilt α_FS in degrees against time under `title`, reduced to its min/max envelope
/// for long records ([`crate::common::envelope`]).
pub fn stimulus_svg(title: &str, time: &[f64], tilt: &[f64]) -> Result<String, PlotError> {
    let n = time.len().min(tilt.len());
    if n < 2 || time.len() != tilt.len() {
        return Err(PlotError(format!(
            "cannot plot the stimulus: need at least two samples and equal lengths (t: {}, tilt: {})",
            time.len(),
            tilt.len()
        )));
    }
    let degrees: Vec<f64> = tilt.iter().map(|v| v.to_degrees()).collect();
    if !(time.iter().chain(&degrees).all(|v| v.is_finite()) && time[n - 1] > time[0]) {
        return Err(PlotError(
            "cannot plot the stimulus: times and tilts must be finite and the times increasing"
                .into(),
        ));
    }
    let curve = crate::common::envelope(time, &degrees, crate::common::MAX_POINTS_PER_CURVE);
    let (lo, hi) = padded_range(degrees.iter().copied());
    let panel = Panel::new(
        Axis::linear("time t", "s", time[0], time[n - 1]),
        Axis::linear("support tilt α_{FS}", "deg", lo, hi),
        vec![Item::Line {
            label: None,
            points: curve,
            style: LineStyle::solid(GREEN).width(1.5),
        }],
    );
    let mut figure = Figure::new(title, vec![panel]);
    figure.caption = Some(format!(
        "{n} samples over {} s (tilt in degrees: 1° = π/180 rad)",
        crate::reproduce::sig(time[n - 1] - time[0]),
    ));
    Ok(figure.to_svg()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(gain_at: impl Fn(f64) -> f64) -> Vec<BodePoint> {
        (0..40)
            .map(|k| {
                let f = 0.01 * 1.2f64.powi(k);
                BodePoint {
                    frequency_hz: f,
                    gain: gain_at(f),
                    phase_deg: -90.0 * f,
                    bounds: None,
                }
            })
            .collect()
    }

    /// The Bode figure labels each tick once (the plotters version printed "1" twice on
    /// the frequency axis) and keeps the phase in degrees.
    #[test]
    fn bode_tick_labels_are_distinct() {
        let curves = [BodeCurve {
            label: "model".into(),
            points: curve(|f| 1.0 / (1.0 + f)),
            measured: false,
        }];
        let svg = bode_svg("t", &curves).expect("drawn");
        for axis in ["p1y", "p2x", "p2y"] {
            let mut labels: Vec<&str> = svg
                .split("class=\"tick-label\" data-axis=\"")
                .skip(1)
                .filter(|s| s.starts_with(&format!("{axis}\"")))
                .filter_map(|s| s.split_once('>')?.1.split("</text>").next())
                .collect();
            let n = labels.len();
            assert!(n >= 2, "{axis}: {labels:?}");
            labels.sort_unstable();
            labels.dedup();
            assert_eq!(labels.len(), n, "{axis} repeats a label");
        }
        assert!(svg.contains("(deg)") && svg.contains("(Hz)"));
    }

    #[test]
    fn bode_refuses_curves_without_drawable_points() {
        let curves = [BodeCurve {
            label: "x".into(),
            points: curve(|_| 0.0),
            measured: false,
        }];
        assert!(bode_svg("t", &curves).is_err());
        assert!(stimulus_svg("t", &[0.0], &[0.0]).is_err());
        assert!(stimulus_svg("t", &[0.0, 1.0], &[0.0, f64::NAN]).is_err());
    }
}
