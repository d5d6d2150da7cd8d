//! The publication figure of a frequency response from support tilt to body sway: gain
//! |α_BS / α_FS| on log-log axes, phase in degrees on one branch for the whole figure
//! ([`crate::phase_branch`], stated in the axis label) and the coherence γ² of the
//! measured bins, three panels over one frequency axis in Hz, with plain tick labels on
//! the log axes (0.05, 0.1, 0.2, 0.5, 1, 2). One column of panels per stimulus
//! amplitude, the rows sharing their y axes. In a column: the subjects of a group as faint
//! lines, the group's bootstrap interval as a band, the measured (or mean) points with
//! their 95% intervals as bars (a lower gain bound the log axis cannot show, at or below
//! zero or far below the data, is an arrow down to the axis edge instead of stretching
//! the axis), and model curves over the data. Used by `dec frf --measured --plot`,
//! `dec group --plot` and `dec fit --plot`; drawn with [`crate::figure`] to the standard
//! of docs/figures.md, deterministic bytes.

use num_complex::Complex64;

use crate::figure::style::{Dash, LineStyle, Marker, BLACK, BLUE, ORANGE, VERMILLION};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel, TALL_HEIGHT};
use crate::phase_branch::{choose_branch, PhaseBranch};
use crate::PlotError;

/// One measured bin (or a group's mean at a bin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredPoint {
    /// Hz (> 0).
    pub frequency_hz: f64,
    /// |H| (> 0 to be drawn).
    pub gain: f64,
    /// arg H, degrees, on any branch.
    pub phase_deg: f64,
    /// The gain's 95% interval [low, high] (low may be ≤ 0).
    pub gain_ci95: Option<[f64; 2]>,
    /// The phase's 95% interval, degrees, on the branch of `phase_deg`.
    pub phase_ci95_deg: Option<[f64; 2]>,
    /// The coherence γ² in [0, 1].
    pub coherence: Option<f64>,
}

/// A model's FRF, drawn as a line over the data.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCurve {
    /// Legend text ("DEC fit", "IC fit").
    pub label: String,
    /// (Hz, H) in increasing frequency.
    pub points: Vec<(f64, Complex64)>,
    /// Its stroke and marker as given (one curve per segment of a chain); `None`: the
    /// column's model styles in order (the DEC blue and solid, then vermillion dashed and
    /// orange dash-dot), marked at the bins when they are few.
    pub style: Option<LineStyle>,
}

/// A further set of measured points in a column (one per measured output of a chain:
/// the legs, the trunk), drawn as the column's `measured` are (black, with their bars and
/// coherence) but with its own marker.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSeries {
    /// Legend text ("legs, measured").
    pub label: String,
    /// The marker of its points (the column's `measured` are discs).
    pub marker: Marker,
    /// The bins, in increasing frequency.
    pub points: Vec<MeasuredPoint>,
    /// The column's models (indices into `models`) that describe the same output: each
    /// bin is paired with their phase at its frequency when the phase branch is chosen.
    pub models: Vec<usize>,
}

/// One column of the figure: one stimulus amplitude.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrfColumn {
    /// The column's heading ("2° p-p"), if any.
    pub heading: Option<String>,
    /// Legend text of the measured points ("measured", "group mean").
    pub measured_label: String,
    /// The measured bins (or the group mean), in increasing frequency.
    pub measured: Vec<MeasuredPoint>,
    /// Join the measured points by a line (a group mean).
    pub join_measured: bool,
    /// A band per bin, drawn behind the points (a group's bootstrap interval): the
    /// frequency, the gain interval and the phase interval on the branch of the point's
    /// `phase_deg` (so `band[i]` belongs to `measured[i]`; empty: no band).
    pub band: Vec<(f64, [f64; 2], [f64; 2])>,
    /// Legend text of the band.
    pub band_label: String,
    /// The subjects of a group, each (Hz, H) per bin, drawn faint.
    pub subjects: Vec<Vec<(f64, Complex64)>>,
    /// Model curves over the data.
    pub models: Vec<ModelCurve>,
    /// The band of the measured points' coherence (a group's bootstrap interval of its
    /// mean coherence), (Hz, [low, high]) per bin; empty: none.
    pub coherence_band: Vec<(f64, [f64; 2])>,
    /// The subjects' coherences, each (Hz, γ²) per bin, drawn faint.
    pub subject_coherence: Vec<Vec<(f64, f64)>>,
    /// Further measured outputs (a chain's segments), each with its own marker.
    pub more_measured: Vec<MeasuredSeries>,
}

/// The whole figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfFigure {
    /// What was computed.
    pub title: String,
    /// One line under the title (the fitted values), if any.
    pub caption: Option<String>,
    /// The columns, one per amplitude.
    pub columns: Vec<FrfColumn>,
    /// The gain axis's label; `None`: "gain |α_BS / α_FS|" (body sway over support tilt).
    pub gain_label: Option<String>,
}

/// What one column plots as phase, degrees on the figure's branch (NaN where a curve
/// is broken at the branch's edge).
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnPhases {
    /// (Hz, phase) of each measured point.
    pub measured: Vec<(f64, f64)>,
    /// (Hz, low, high) of each measured point's phase interval, cut to the branch.
    pub bars: Vec<(f64, f64, f64)>,
    /// Per model, (Hz, phase) of each point.
    pub models: Vec<Vec<(f64, f64)>>,
    /// Per subject, (Hz, phase) of each bin.
    pub subjects: Vec<Vec<(f64, f64)>>,
    /// Per further measured series, its points and bars as `measured` and `bars`.
    pub more_measured: Vec<SeriesPhases>,
}

/// A measured series' plotted phases: (Hz, phase) per point and (Hz, low, high) per bar.
pub type SeriesPhases = (Vec<(f64, f64)>, Vec<(f64, f64, f64)>);

/// The (measured phase, model phase) pairs of `points` against `model` at the same bins.
fn phase_pairs(points: &[MeasuredPoint], model: &ModelCurve, pairs: &mut Vec<(f64, f64)>) {
    for p in points {
        if let Some((_, h)) = model
            .points
            .iter()
            .find(|(f, _)| (f - p.frequency_hz).abs() <= 1e-9 * p.frequency_hz)
        {
            pairs.push((p.phase_deg, phase(*h)));
        }
    }
}

/// The branch of `figure` and each column's plotted phases: every phase of the figure
/// (measured, band, subjects, models) goes into [`choose_branch`], each measured bin
/// paired with every model's phase at the same frequency (a further measured series with
/// its own models only), and is wrapped into its result.
pub fn plotted_phases(figure: &FrfFigure) -> (PhaseBranch, Vec<ColumnPhases>) {
    let mut curves: Vec<Vec<f64>> = Vec::new();
    let mut pairs = Vec::new();
    for column in &figure.columns {
        curves.push(column.measured.iter().map(|p| p.phase_deg).collect());
        for s in &column.subjects {
            curves.push(s.iter().map(|(_, h)| phase(*h)).collect());
        }
        for m in &column.models {
            curves.push(m.points.iter().map(|(_, h)| phase(*h)).collect());
            phase_pairs(&column.measured, m, &mut pairs);
        }
        for series in &column.more_measured {
            curves.push(series.points.iter().map(|p| p.phase_deg).collect());
            for m in series.models.iter().filter_map(|&k| column.models.get(k)) {
                phase_pairs(&series.points, m, &mut pairs);
            }
        }
    }
    let branch = choose_branch(&curves, &pairs);
    let line = |points: Vec<(f64, f64)>| broken(branch, points);
    let columns = figure
        .columns
        .iter()
        .map(|c| {
            let complex = |points: &[(f64, Complex64)]| {
                line(points.iter().map(|(f, h)| (*f, phase(*h))).collect())
            };
            ColumnPhases {
                measured: wrapped(branch, &c.measured),
                bars: wrapped_bars(branch, &c.measured),
                models: c.models.iter().map(|m| complex(&m.points)).collect(),
                subjects: c.subjects.iter().map(|s| complex(s)).collect(),
                more_measured: c
                    .more_measured
                    .iter()
                    .map(|s| (wrapped(branch, &s.points), wrapped_bars(branch, &s.points)))
                    .collect(),
            }
        })
        .collect();
    (branch, columns)
}

/// (Hz, phase) of each point, on `branch`.
fn wrapped(branch: PhaseBranch, points: &[MeasuredPoint]) -> Vec<(f64, f64)> {
    points
        .iter()
        .map(|p| (p.frequency_hz, branch.wrap(p.phase_deg)))
        .collect()
}

/// (Hz, low, high) of each point's phase interval, moved with its point onto `branch`
/// and cut to it.
fn wrapped_bars(branch: PhaseBranch, points: &[MeasuredPoint]) -> Vec<(f64, f64, f64)> {
    points
        .iter()
        .filter_map(|p| {
            let [lo, hi] = p.phase_ci95_deg?;
            let centre = branch.wrap(p.phase_deg);
            let shift = centre - p.phase_deg;
            let (lo, hi) = (
                (lo + shift).max(branch.lower_deg),
                (hi + shift).min(branch.upper_deg()),
            );
            (lo.is_finite() && hi.is_finite() && hi > lo).then_some((p.frequency_hz, lo, hi))
        })
        .collect()
}

fn phase(h: Complex64) -> f64 {
    h.arg().to_degrees()
}

/// The points wrapped into `branch`, with a NaN point inserted where two neighbours are
/// more than 180° apart there (the curve crosses the branch's edge: drawn broken).
fn broken(branch: PhaseBranch, points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for (f, p) in points {
        let w = branch.wrap(p);
        if let Some(&(_, last)) = out.last() {
            if (w - last).abs() > 180.0 {
                out.push((f, f64::NAN));
            }
        }
        out.push((f, w));
    }
    out
}

/// Line styles of the model curves, in order: the DEC blue and solid, the others
/// vermillion dashed and orange dash-dot.
const MODEL_STYLES: [LineStyle; 3] = [
    LineStyle::solid(BLUE),
    LineStyle::dashed(VERMILLION, Dash::Dashed),
    LineStyle::dashed(ORANGE, Dash::DashDot),
];

/// Markers of model curves drawn at their bins only.
const MODEL_MARKERS: [Marker; 3] = [Marker::Diamond, Marker::Square, Marker::Triangle];

/// A gain interval reaching below this fraction of the smallest plotted gain is drawn
/// open (an arrow to the axis edge) rather than stretching the axis.
const OPEN_BELOW: f64 = 0.2;

fn positive(v: f64) -> bool {
    v > 0.0 && v.is_finite()
}

/// The figure's SVG.
pub fn frf_figure_svg(figure: &FrfFigure) -> Result<String, PlotError> {
    let columns = &figure.columns;
    if columns.is_empty() {
        return Err(PlotError("cannot plot: no amplitude to draw".into()));
    }
    let points = || {
        columns.iter().flat_map(|c| {
            c.measured
                .iter()
                .chain(c.more_measured.iter().flat_map(|s| s.points.iter()))
        })
    };
    let model_points = || {
        columns.iter().flat_map(|c| {
            c.models
                .iter()
                .flat_map(|m| m.points.iter())
                .chain(c.subjects.iter().flatten())
        })
    };
    let unusable =
        || PlotError("cannot plot: no bin with positive finite frequency and gain".into());
    // The frequency axis: every bin and curve point.
    let f_range = crate::bode::log_range(
        points()
            .map(|p| p.frequency_hz)
            .chain(model_points().map(|(f, _)| *f)),
        1.15,
    )
    .ok_or_else(unusable)?;
    // The gain axis: the points, curves and bands; interval ends only when they stay
    // within a factor OPEN_BELOW of the smallest of those.
    let core: Vec<f64> = points()
        .map(|p| p.gain)
        .chain(model_points().map(|(_, h)| h.norm()))
        .chain(
            columns
                .iter()
                .flat_map(|c| c.band.iter().map(|b| b.1[0]).filter(|v| positive(*v))),
        )
        .filter(|v| positive(*v))
        .collect();
    let smallest = core.iter().copied().fold(f64::INFINITY, f64::min);
    if !smallest.is_finite() {
        return Err(unusable());
    }
    let open = |lo: f64| !(positive(lo) && lo >= OPEN_BELOW * smallest);
    let g_range = crate::bode::log_range(
        core.iter()
            .copied()
            .chain(points().flat_map(|p| {
                p.gain_ci95.map_or(
                    Vec::new(),
                    |[lo, hi]| if open(lo) { vec![hi] } else { vec![lo, hi] },
                )
            }))
            .chain(columns.iter().flat_map(|c| c.band.iter().map(|b| b.1[1]))),
        1.3,
    )
    .ok_or_else(unusable)?;
    let (branch, phases) = plotted_phases(figure);
    let phase_values = phases.iter().flat_map(|c| {
        c.measured
            .iter()
            .map(|p| p.1)
            .chain(c.bars.iter().flat_map(|b| [b.1, b.2]))
            .chain(c.models.iter().flatten().map(|p| p.1))
            .chain(c.subjects.iter().flatten().map(|p| p.1))
            .chain(c.more_measured.iter().flat_map(|(points, bars)| {
                points
                    .iter()
                    .map(|p| p.1)
                    .chain(bars.iter().flat_map(|b| [b.1, b.2]))
            }))
    });
    // The bands' phase ends, moved with their points onto the branch.
    let band_values = columns.iter().flat_map(|c| {
        c.band
            .iter()
            .zip(&c.measured)
            .flat_map(move |((_, _, [lo, hi]), p)| {
                let shift = branch.wrap(p.phase_deg) - p.phase_deg;
                [lo + shift, hi + shift]
            })
    });
    let (lo, hi) = crate::common::padded_range(phase_values.chain(band_values));
    let (lo, hi) = if hi - lo < 20.0 {
        let mid = 0.5 * (lo + hi);
        (mid - 10.0, mid + 10.0)
    } else {
        (lo, hi)
    };
    let (p_lo, p_hi) = (lo.max(branch.lower_deg), hi.min(branch.upper_deg()));
    let any_coherence = points().any(|p| p.coherence.is_some_and(f64::is_finite));
    let any_open = points().any(|p| p.gain_ci95.is_some_and(|[lo, _]| open(lo)));

    let frequency = || Axis::log("frequency f", "Hz", f_range.0, f_range.1).plain();
    let gain_label = figure
        .gain_label
        .as_deref()
        .unwrap_or("gain |α_{BS} / α_{FS}|");
    let gain_axis = || Axis::log(gain_label, "", g_range.0, g_range.1).plain();
    let phase_axis = || Axis::linear("phase", "deg", p_lo, p_hi);
    let coherence_axis = || Axis::linear("coherence γ^2", "", 0.0, 1.05);
    // The branch is stated on the caption's first line (the rotated phase label has no room).
    let mut caption = format!(
        "phase in degrees on the branch {} for every curve",
        branch.label()
    );
    if any_open {
        caption
            .push_str("; arrows: a gain interval open below (its lower end ≤ 0 or off the axis)");
    }
    if let Some(given) = &figure.caption {
        caption.push('\n');
        caption.push_str(given);
    }
    let mut gain_row = Vec::new();
    let mut phase_row = Vec::new();
    let mut coherence_row = Vec::new();
    let faint = LineStyle::solid(BLACK).width(1.0).opacity(0.3);
    for (column, phases) in columns.iter().zip(&phases) {
        let (mut gain, mut phase) = (Vec::new(), Vec::new());
        let n = column.subjects.len();
        for (k, (subject, subject_phase)) in
            column.subjects.iter().zip(&phases.subjects).enumerate()
        {
            let label = (k == 0).then(|| format!("subjects (n = {n})"));
            gain.push(Item::Line {
                label: label.clone(),
                points: subject.iter().map(|(f, h)| (*f, h.norm())).collect(),
                style: faint,
            });
            phase.push(Item::Line {
                label: None,
                points: subject_phase.clone(),
                style: faint,
            });
        }
        if column.band.len() == column.measured.len() && !column.band.is_empty() {
            let label = Some(column.band_label.clone());
            let gains: Vec<(f64, f64, f64)> = column
                .band
                .iter()
                .map(|(f, g, _)| (*f, g[0], g[1]))
                .collect();
            gain.push(band(label.clone(), &gains));
            // The phase band, on the branch of its point, cut where the point's curve is.
            let mut pieces: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new()];
            let mut last: Option<f64> = None;
            for ((f, _, [lo, hi]), p) in column.band.iter().zip(&column.measured) {
                let centre = branch.wrap(p.phase_deg);
                let shift = centre - p.phase_deg;
                if last.is_some_and(|l| (centre - l).abs() > 180.0) {
                    pieces.push(Vec::new());
                }
                last = Some(centre);
                if let Some(piece) = pieces.last_mut() {
                    piece.push((
                        *f,
                        (lo + shift).max(branch.lower_deg),
                        (hi + shift).min(branch.upper_deg()),
                    ));
                }
            }
            for (k, piece) in pieces.iter().enumerate() {
                phase.push(band(if k == 0 { label.clone() } else { None }, piece));
            }
        }
        // Measured bars behind the markers.
        push_bars(&mut gain, &mut phase, &column.measured, &phases.bars, &open);
        for (series, (_, bars)) in column.more_measured.iter().zip(&phases.more_measured) {
            push_bars(&mut gain, &mut phase, &series.points, bars, &open);
        }
        let measured_gain: Vec<(f64, f64)> = column
            .measured
            .iter()
            .filter(|p| positive(p.gain))
            .map(|p| (p.frequency_hz, p.gain))
            .collect();
        let with_intervals = column
            .measured
            .iter()
            .any(|p| p.gain_ci95.is_some() || p.phase_ci95_deg.is_some());
        let label = if with_intervals {
            format!("{}, 95% interval", column.measured_label)
        } else {
            column.measured_label.clone()
        };
        if column.join_measured {
            let style = LineStyle::solid(BLACK).width(1.5);
            gain.push(Item::Line {
                label: None,
                points: measured_gain.clone(),
                style,
            });
            phase.push(Item::Line {
                label: None,
                points: broken(
                    branch,
                    column
                        .measured
                        .iter()
                        .map(|p| (p.frequency_hz, p.phase_deg))
                        .collect(),
                ),
                style,
            });
        }
        for (k, model) in column.models.iter().enumerate() {
            let style = model.style.unwrap_or_else(|| {
                let mut style = MODEL_STYLES[k % MODEL_STYLES.len()];
                // A model known only at the bins is marked there: the segments only join them.
                if model.points.len() <= crate::bode::MARKED_UP_TO {
                    style.marker = Some(MODEL_MARKERS[k % MODEL_MARKERS.len()]);
                }
                style
            });
            gain.push(Item::Line {
                label: Some(model.label.clone()),
                points: model.points.iter().map(|(f, h)| (*f, h.norm())).collect(),
                style,
            });
            phase.push(Item::Line {
                label: None,
                points: phases.models.get(k).cloned().unwrap_or_default(),
                style,
            });
        }
        let markers =
            |label: Option<String>, points: Vec<(f64, f64)>, marker: Marker| Item::Markers {
                label,
                points,
                marker,
                colour: BLACK,
                size: 6.0,
            };
        if !column.measured.is_empty() {
            gain.push(markers(Some(label), measured_gain, Marker::Circle));
            phase.push(markers(None, phases.measured.clone(), Marker::Circle));
        }
        for (series, (points, _)) in column.more_measured.iter().zip(&phases.more_measured) {
            let with_intervals = series
                .points
                .iter()
                .any(|p| p.gain_ci95.is_some() || p.phase_ci95_deg.is_some());
            let label = if with_intervals {
                format!("{}, 95% interval", series.label)
            } else {
                series.label.clone()
            };
            gain.push(markers(
                Some(label),
                series
                    .points
                    .iter()
                    .filter(|p| positive(p.gain))
                    .map(|p| (p.frequency_hz, p.gain))
                    .collect(),
                series.marker,
            ));
            phase.push(markers(None, points.clone(), series.marker));
        }
        let mut gain_panel = Panel::new(frequency(), gain_axis(), gain);
        gain_panel.heading = column.heading.clone();
        gain_panel.weight = 1.3;
        gain_row.push(gain_panel);
        phase_row.push(Panel::new(frequency(), phase_axis(), phase));
        let coherence: Vec<(f64, f64)> = column
            .measured
            .iter()
            .filter_map(|p| Some((p.frequency_hz, p.coherence.filter(|c| c.is_finite())?)))
            .collect();
        let mut items = Vec::new();
        for s in &column.subject_coherence {
            items.push(Item::Line {
                label: None,
                points: s.clone(),
                style: faint,
            });
        }
        if !column.coherence_band.is_empty() {
            let points: Vec<(f64, f64, f64)> = column
                .coherence_band
                .iter()
                .map(|(f, [lo, hi])| (*f, *lo, *hi))
                .collect();
            items.push(band(None, &points));
        }
        if column.join_measured {
            items.push(Item::Line {
                label: None,
                points: coherence.clone(),
                style: LineStyle::solid(BLACK).width(1.5),
            });
        }
        items.push(markers(None, coherence, Marker::Circle));
        for series in &column.more_measured {
            items.push(markers(
                None,
                series
                    .points
                    .iter()
                    .filter_map(|p| Some((p.frequency_hz, p.coherence.filter(|c| c.is_finite())?)))
                    .collect(),
                series.marker,
            ));
        }
        let mut panel = Panel::new(frequency(), coherence_axis(), items);
        panel.weight = 0.6;
        coherence_row.push(panel);
    }
    let count = columns.len();
    let mut panels = gain_row;
    panels.extend(phase_row);
    if any_coherence {
        panels.extend(coherence_row);
    }
    let mut out = Figure::new(&figure.title, panels);
    out.height = TALL_HEIGHT;
    out.caption = Some(caption);
    out.share_x = true;
    out.columns = count;
    out.share_y = true;
    out.legend = LegendPosition::Below;
    Ok(out.to_svg()?)
}

/// The 95% bars of `points` (their phase bars `phase_bars` on the branch) behind the
/// markers: a gain interval the log axis cannot show below (`open`) as an arrow.
fn push_bars(
    gain: &mut Vec<Item>,
    phase: &mut Vec<Item>,
    points: &[MeasuredPoint],
    phase_bars: &[(f64, f64, f64)],
    open: &dyn Fn(f64) -> bool,
) {
    if points.is_empty() {
        return;
    }
    let (mut closed, mut arrows) = (Vec::new(), Vec::new());
    for p in points.iter().filter(|p| positive(p.gain)) {
        if let Some([lo, hi]) = p.gain_ci95 {
            if !(hi.is_finite() && hi > lo) {
                continue;
            }
            if open(lo) {
                arrows.push((p.frequency_hz, hi));
            } else {
                closed.push((p.frequency_hz, lo, hi));
            }
        }
    }
    gain.push(Item::ErrorBars {
        bars: closed,
        colour: BLACK,
    });
    if !arrows.is_empty() {
        gain.push(Item::OpenBars {
            bars: arrows,
            colour: BLACK,
        });
    }
    phase.push(Item::ErrorBars {
        bars: phase_bars.to_vec(),
        colour: BLACK,
    });
}

/// A band between the lows and highs of `points` (Hz, low, high), in translucent black.
fn band(label: Option<String>, points: &[(f64, f64, f64)]) -> Item {
    let mut polygon: Vec<(f64, f64)> = points.iter().map(|(f, lo, _)| (*f, *lo)).collect();
    polygon.extend(points.iter().rev().map(|(f, _, hi)| (*f, *hi)));
    Item::Area {
        label,
        polygon,
        colour: BLACK,
        opacity: 0.15,
        outline: None,
    }
}

/// Three significant digits, for captions and legends (fixed notation for magnitudes 1e-3
/// to 1e6, exponent form outside; trailing zeros dropped): 1.99111 → 1.99, −1234.6 → −1235.
pub fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor() as i32;
    if (-3..6).contains(&magnitude) {
        let decimals = (2 - magnitude).max(0) as usize;
        let text = format!("{v:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    } else {
        format!("{v:.2e}")
    }
}

#[cfg(test)]
#[path = "frf_figure_tests.rs"]
mod tests;
