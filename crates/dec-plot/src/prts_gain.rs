//! The PRTS counterpart of the paper's gain figure (claim `prts_gain_falls_with_amplitude`
//! of `dec reproduce`): the model's binned tilt-to-sway FRF gain |H| against the PRTS
//! tilt's peak-to-peak amplitude, one curve per frequency bin (Peterka 2002 bins).

use crate::figure::style::{family, Dash, LineStyle, Marker, BLACK};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::reproduce::sig;
use crate::PlotError;

/// One frequency bin's gain curve.
#[derive(Debug, Clone, Copy)]
pub struct BinGainCurve<'a> {
    /// The bin's frequency, Hz.
    pub frequency_hz: f64,
    /// (peak-to-peak tilt in rad, gain |H| in rad/rad), densely sampled, increasing in
    /// amplitude: drawn as a line.
    pub dense: &'a [(f64, f64)],
    /// The same at the computed amplitudes of the claim: drawn as markers.
    pub marked: &'a [(f64, f64)],
}

/// What the figure states beside the curves.
#[derive(Debug, Clone)]
pub struct PrtsGainNotes {
    /// The sequence's name (e.g. `prts80`).
    pub sequence: String,
    /// State duration Δ, s.
    pub state_duration: f64,
    /// Dead band θ, rad/s.
    pub dead_band: f64,
    /// The peak-to-peak tilt (rad) at which the PRTS speed v equals θ: below it the dead
    /// band stays shut (c(v) = 0) and the gain does not depend on the amplitude.
    pub opening_peak_to_peak: f64,
}

const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Diamond,
    Marker::OpenCircle,
    Marker::Plus,
];
const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted];

/// The figure: log-log axes (peak-to-peak tilt in rad, gain in rad/rad), one viridis
/// curve per bin (dark: lowest frequency) with its computed amplitudes as markers, and the
/// amplitude where the dead band opens as a black dashed line. The legend is below the
/// plot area.
pub fn prts_gain_svg(
    curves: &[BinGainCurve<'_>],
    notes: &PrtsGainNotes,
) -> Result<String, PlotError> {
    let positive = |p: &&(f64, f64)| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite();
    let all = || {
        curves
            .iter()
            .flat_map(|c| c.dense.iter().chain(c.marked))
            .filter(positive)
    };
    let (x_min, x_max, y_min, y_max) = all().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(x0, x1, y0, y1), p| (x0.min(p.0), x1.max(p.0), y0.min(p.1), y1.max(p.1)),
    );
    // The log axes are padded by a factor 1.25 on each side; their ends must stay normal,
    // finite numbers.
    let drawable = |lo: f64, hi: f64| lo < hi && (lo / 1.25).is_normal() && (hi * 1.25).is_finite();
    if !(drawable(x_min, x_max) && drawable(y_min, y_max)) {
        return Err(PlotError(
            "cannot plot the PRTS gain: amplitudes and gains must span a positive, finite range"
                .into(),
        ));
    }
    let (x0, x1) = (x_min / 1.25, x_max * 1.25);
    let (y0, y1) = (y_min / 1.25, y_max * 1.25);
    let mut items = Vec::new();
    let opening = notes.opening_peak_to_peak;
    if opening > x0 && opening < x1 {
        items.push(Item::Line {
            label: Some(format!(
                "dead band opens: PRTS speed v = θ at p-p {} rad",
                sig(opening)
            )),
            points: vec![(opening, y0), (opening, y1)],
            style: LineStyle::dashed(BLACK, Dash::Dashed).width(1.5),
        });
    }
    for (i, curve) in curves.iter().enumerate() {
        let colour = family(i, curves.len());
        items.push(Item::Line {
            label: None,
            points: curve.dense.iter().filter(positive).copied().collect(),
            style: LineStyle::dashed(colour, DASHES[i % DASHES.len()]),
        });
        items.push(Item::Markers {
            label: None,
            points: curve.marked.iter().filter(positive).copied().collect(),
            marker: MARKERS[i % MARKERS.len()],
            colour,
            size: 8.0,
        });
        // The legend entry alone: a line item without points draws nothing in the panel,
        // and its swatch shows both the curve's dash pattern and the bin's marker.
        let mut swatch = LineStyle::dashed(colour, DASHES[i % DASHES.len()]);
        swatch.marker = Some(MARKERS[i % MARKERS.len()]);
        items.push(Item::Line {
            label: Some(format!("bin at {} Hz", sig(curve.frequency_hz))),
            points: Vec::new(),
            style: swatch,
        });
    }
    let panel = Panel::new(
        Axis::log("peak-to-peak tilt α_{FS}", "rad", x0, x1),
        Axis::log("FRF gain |H|, α_{BS} / α_{FS}", "rad/rad", y0, y1),
        items,
    );
    let mut figure = Figure::new(
        &format!(
            "Tilt-to-sway gain against PRTS amplitude ({}, Δ = {} s), per frequency bin",
            notes.sequence,
            sig(notes.state_duration)
        ),
        vec![panel],
    );
    figure.caption = Some(format!(
        "θ = {} rad/s; lines: the exact binned gain at adaptively placed amplitudes; markers: the claim's amplitudes",
        sig(notes.dead_band)
    ));
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}
