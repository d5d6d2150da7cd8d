//! The figures of a chain's frequency responses (docs/multilink.md): `dec frf --params
//! chain.json --plot` and `dec fit --params chain.json --plot` in the publication FRF
//! figure of [`crate::frf_figure`] (gain log-log, phase in degrees on one branch for every
//! curve, the coherence of measured bins, one column per amplitude), and `dec sweep
//! --params chain.json --plot` as gain and first-harmonic phase against the tilt amplitude.
//!
//! One curve per output, each in its own Okabe–Ito colour, dash and marker, the same in
//! every chain figure ([`output_style`]): the segments from the feet up vermillion dashed
//! (squares), reddish purple dash-dot (triangles), then orange dotted, bluish green and
//! sky blue; the whole-body COM angle blue and solid (diamonds), as in the chain
//! simulation figure. Measured bins are black (docs/figures.md), each output with its
//! model's marker.

use num_complex::Complex64;

use dec_sim::chain_frf::{ChainFrf, ChainFrfMethod, COM_OUTPUT};
use dec_sim::chain_periodic::sweep::ChainSweep;

use crate::figure::style::{
    Dash, LineStyle, Marker, BLUE, GREEN, ORANGE, PURPLE, SKY_BLUE, VERMILLION,
};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::fit::{measured_point, FitPoint};
use crate::frf_figure::{frf_figure_svg, sig3, FrfColumn, FrfFigure, MeasuredSeries, ModelCurve};
use crate::reproduce::sig;
use crate::PlotError;

/// The gain axis's label of the chain FRF figures: each output's angle over the tilt.
pub const CHAIN_GAIN_LABEL: &str = "gain |φ_{k} / α_{FS}|, |ψ_{1} / α_{FS}|";

/// The segments' styles from the feet up (cycled beyond five).
const SEGMENT_STYLES: [(crate::figure::style::Colour, Dash, Marker); 5] = [
    (VERMILLION, Dash::Dashed, Marker::Square),
    (PURPLE, Dash::DashDot, Marker::Triangle),
    (ORANGE, Dash::Dotted, Marker::Circle),
    (GREEN, Dash::Dashed, Marker::Plus),
    (SKY_BLUE, Dash::DashDot, Marker::OpenCircle),
];

/// The stroke and marker of output `index` of `count` (the last output is the COM when
/// its name is [`COM_OUTPUT`]).
pub fn output_style(name: &str, index: usize) -> LineStyle {
    if name == COM_OUTPUT {
        return LineStyle::solid(BLUE).marker(Marker::Diamond);
    }
    let (colour, dash, marker) = SEGMENT_STYLES[index % SEGMENT_STYLES.len()];
    LineStyle::dashed(colour, dash).marker(marker)
}

/// The legend name of an output: the segment's name with its angle, or the COM.
fn output_label(name: &str, index: usize) -> String {
    if name == COM_OUTPUT {
        "whole-body COM ψ_{1}".to_string()
    } else {
        format!("{name} φ_{{{}}}", index + 1)
    }
}

/// A column heading: the peak-to-peak amplitude in degrees.
fn heading(peak_to_peak: f64) -> String {
    format!("{}° peak to peak", sig3(peak_to_peak.to_degrees()))
}

/// The model FRF figure of a chain (`dec frf --params chain.json --plot`): one column per
/// amplitude, one curve per output through the PRTS's energy-bearing harmonics (each
/// marked: the bins would hide the phase's fast turns between them), titled with the
/// chain's `name`, the PRTS and the delays; the caption says how it was computed.
pub fn chain_frf_svg(frf: &ChainFrf, name: &str) -> Result<String, PlotError> {
    frf_figure_svg(&chain_frf_figure(frf, name))
}

/// The figure [`chain_frf_svg`] draws, as the publication figure's data.
pub fn chain_frf_figure(frf: &ChainFrf, name: &str) -> FrfFigure {
    let columns = frf
        .amplitudes
        .iter()
        .map(|a| FrfColumn {
            heading: Some(format!(
                "{} (c = {})",
                heading(a.peak_to_peak),
                sig3(a.compensation)
            )),
            models: a
                .outputs
                .0
                .iter()
                .enumerate()
                .map(|(k, (output, o))| ModelCurve {
                    label: output_label(output, k),
                    points: o
                        .harmonics
                        .iter()
                        .map(|p| (p.frequency_hz, Complex64::new(p.re, p.im)))
                        .collect(),
                    style: Some(output_style(output, k)),
                })
                .collect(),
            ..FrfColumn::default()
        })
        .collect();
    let method = match frf.method {
        ChainFrfMethod::ClosedForm => "closed form (linear chain)",
        ChainFrfMethod::PeriodMap => "period map (nonlinear chain)",
    };
    let delays: Vec<String> = frf.delays.iter().map(|d| sig(*d)).collect();
    FrfFigure {
        title: format!(
            "Model FRF of the chain {name} from support tilt to each segment and the COM, PRTS {} (Δ = {} s)",
            frf.stimulus.sequence.name(),
            sig(frf.stimulus.state_duration)
        ),
        caption: Some(format!(
            "energy-bearing harmonics; {method}; joint delays τ = {} s; c: module 1's compensation",
            delays.join(", ")
        )),
        columns,
        gain_label: Some(CHAIN_GAIN_LABEL.to_string()),
    }
}

/// One output of a chain fit at one amplitude: the measured bins and the fitted model
/// at them.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOutput {
    /// The output's name (a segment or [`COM_OUTPUT`]).
    pub name: String,
    /// Its position among the chain's outputs (segments from the feet up, the COM last),
    /// which sets its style.
    pub index: usize,
    /// The bins: the measured FRF with its bounds and coherence, and the fitted model
    /// (the first of `models`).
    pub points: Vec<FitPoint>,
}

/// One amplitude of a chain fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitAmplitude {
    /// The tilt's peak-to-peak, rad.
    pub peak_to_peak: f64,
    /// The outputs measured at it.
    pub outputs: Vec<FitOutput>,
}

/// The chain fit figure (`dec fit --params chain.json --plot`): one column per
/// amplitude; per output the measured bins (black, the output's marker, with their 95%
/// bars and coherence) and the fitted model in the output's style, under `caption` (the
/// fitted values).
pub fn chain_fit_svg(
    amplitudes: &[FitAmplitude],
    caption: Option<String>,
) -> Result<String, PlotError> {
    let columns = amplitudes
        .iter()
        .map(|a| {
            let mut column = FrfColumn {
                heading: Some(heading(a.peak_to_peak)),
                ..FrfColumn::default()
            };
            for (k, o) in a.outputs.iter().enumerate() {
                let style = output_style(&o.name, o.index);
                let label = output_label(&o.name, o.index);
                column.models.push(ModelCurve {
                    label: format!("{label}, fit"),
                    points: o
                        .points
                        .iter()
                        .filter_map(|p| Some((p.frequency_hz, *p.models.first()?)))
                        .collect(),
                    style: Some(style),
                });
                column.more_measured.push(MeasuredSeries {
                    label: format!("{label}, measured"),
                    marker: style.marker.unwrap_or(Marker::Circle),
                    points: o.points.iter().map(measured_point).collect(),
                    models: vec![k],
                });
            }
            column
        })
        .collect();
    frf_figure_svg(&FrfFigure {
        title: "Measured FRFs of the chain's outputs and the fitted chain, per tilt amplitude"
            .to_string(),
        caption,
        columns,
        gain_label: Some(CHAIN_GAIN_LABEL.to_string()),
    })
}

/// The chain sweep figure (`dec sweep --params chain.json --plot`): per output the gain
/// (peak-to-peak sway over peak-to-peak tilt on the periodic orbit) against the tilt
/// amplitude on log-log axes, and the first harmonic's phase against the tilt in degrees
/// below, one curve per output marked at each computed amplitude; module 1's threshold
/// θ_1/ω as a dashed black line. Titled with the chain's `name`.
pub fn chain_sweep_svg(sweep: &ChainSweep, name: &str) -> Result<String, PlotError> {
    let first = sweep
        .points
        .first()
        .ok_or_else(|| PlotError("cannot plot an empty sweep".into()))?;
    let outputs: Vec<&str> = first.outputs.0.iter().map(|(n, _)| n.as_str()).collect();
    let per_output =
        |k: usize, value: &dyn Fn(&dec_sim::chain_periodic::sweep::SweepOutput) -> f64| {
            sweep
                .points
                .iter()
                .filter_map(|p| Some((p.tilt_amplitude, value(&p.outputs.0.get(k)?.1))))
                .filter(|(a, v)| *a > 0.0 && v.is_finite())
                .collect::<Vec<(f64, f64)>>()
        };
    let gains: Vec<Vec<(f64, f64)>> = (0..outputs.len())
        .map(|k| {
            per_output(k, &|o| o.gain)
                .into_iter()
                .filter(|(_, g)| *g > 0.0)
                .collect()
        })
        .collect();
    let phases: Vec<Vec<(f64, f64)>> = (0..outputs.len())
        .map(|k| per_output(k, &|o| o.fundamental_phase_deg))
        .collect();
    let amplitude_range = crate::bode::log_range(gains.iter().flatten().map(|p| p.0), 1.3)
        .ok_or_else(|| {
            PlotError("cannot plot: no positive amplitude with a positive gain".into())
        })?;
    let gain_range = crate::bode::log_range(gains.iter().flatten().map(|p| p.1), 1.3)
        .ok_or_else(|| PlotError("cannot plot: no positive gain".into()))?;
    // One branch for every phase: the circle's cut where no phase is, as the FRF figures.
    let curves: Vec<Vec<f64>> = phases
        .iter()
        .map(|c| c.iter().map(|p| p.1).collect())
        .collect();
    let branch = crate::phase_branch::choose_branch(&curves, &[]);
    let wrapped: Vec<Vec<(f64, f64)>> = phases
        .iter()
        .map(|c| c.iter().map(|(a, p)| (*a, branch.wrap(*p))).collect())
        .collect();
    let (lo, hi) = crate::common::padded_range(wrapped.iter().flatten().map(|p| p.1));
    let (lo, hi) = if hi - lo < 20.0 {
        let mid = 0.5 * (lo + hi);
        (mid - 10.0, mid + 10.0)
    } else {
        (lo, hi)
    };
    let (p_lo, p_hi) = (lo.max(branch.lower_deg), hi.min(branch.upper_deg()));
    let amplitude = || {
        Axis::log(
            "tilt amplitude A",
            "rad",
            amplitude_range.0,
            amplitude_range.1,
        )
    };
    let mut gain_items = Vec::new();
    let threshold = sweep.threshold_amplitude;
    if threshold > amplitude_range.0 && threshold < amplitude_range.1 {
        gain_items.push(Item::Line {
            label: Some(format!("threshold A = θ_{{1}}/ω = {} rad", sig(threshold))),
            points: vec![(threshold, gain_range.0), (threshold, gain_range.1)],
            style: LineStyle::dashed(crate::figure::style::BLACK, Dash::Dashed).width(1.5),
        });
    }
    let mut phase_items = Vec::new();
    for (k, output) in outputs.iter().enumerate() {
        let style = output_style(output, k);
        gain_items.push(Item::Line {
            label: Some(output_label(output, k)),
            points: gains[k].clone(),
            style,
        });
        phase_items.push(Item::Line {
            label: None,
            points: wrapped[k].clone(),
            style,
        });
    }
    let gain_panel = Panel::new(
        amplitude(),
        Axis::log("gain (p-p sway / p-p tilt)", "", gain_range.0, gain_range.1).plain(),
        gain_items,
    );
    let phase_panel = Panel::new(
        amplitude(),
        Axis::linear("first-harmonic phase", "deg", p_lo, p_hi),
        phase_items,
    );
    let delays: Vec<String> = sweep.delays.iter().map(|d| sig(*d)).collect();
    let mut figure = Figure::new(
        &format!(
            "Amplitude sweep of the chain {name} under α_{{FS}} = A sin(ωt), ω = {} rad/s",
            sig(sweep.frequency)
        ),
        vec![gain_panel, phase_panel],
    );
    figure.caption = Some(format!(
        "the periodic orbit of the period map at each amplitude (markers); joint delays τ = {} s\nphase of each output's first harmonic against the tilt, in degrees on the branch {}",
        delays.join(", "),
        branch.label()
    ));
    figure.share_x = true;
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

/// One amplitude's relative phase of the trunk to the legs.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativePhaseCurve {
    /// The tilt's peak-to-peak, rad.
    pub peak_to_peak: f64,
    /// (Hz, arg(H_trunk / H_legs) in degrees on (−180°, 180°]) per bin.
    pub points: Vec<(f64, f64)>,
}

/// One chain's panel of the relative-phase figure.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativePhasePanel {
    /// The panel's heading (the preset).
    pub heading: String,
    /// One curve per amplitude, smallest first.
    pub curves: Vec<RelativePhaseCurve>,
}

/// The hip-ankle coordination figure of `dec reproduce`: the trunk's phase relative to
/// the legs against frequency (log, Hz), one panel per chain side by side sharing the
/// phase axis (−180°, 180°], one viridis curve per amplitude marked at each bin; ±90° (the
/// border between in phase and anti-phase) as black dashed lines and the criterion's
/// frequencies (`limits_hz`: in phase below the first, anti-phase above the second) as
/// black dotted lines.
pub fn relative_phase_svg(
    title: &str,
    panels: &[RelativePhasePanel],
    limits_hz: (f64, f64),
) -> Result<String, PlotError> {
    let f_range = crate::bode::log_range(
        panels
            .iter()
            .flat_map(|p| p.curves.iter().flat_map(|c| c.points.iter().map(|q| q.0))),
        1.15,
    )
    .ok_or_else(|| PlotError("cannot plot: no bin with a positive frequency".into()))?;
    if panels.is_empty() {
        return Err(PlotError("cannot plot: no chain".into()));
    }
    let markers = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::OpenCircle,
    ];
    let dashes = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted];
    let reference = LineStyle::dashed(crate::figure::style::BLACK, Dash::Dashed).width(1.0);
    let limit = LineStyle::dashed(crate::figure::style::BLACK, Dash::Dotted).width(1.5);
    let out: Vec<Panel> = panels
        .iter()
        .map(|p| {
            let mut items = vec![
                Item::Line {
                    label: Some("|Δ| = 90°: in phase inside, anti-phase outside".into()),
                    points: vec![(f_range.0, 90.0), (f_range.1, 90.0)],
                    style: reference,
                },
                Item::Line {
                    label: None,
                    points: vec![(f_range.0, -90.0), (f_range.1, -90.0)],
                    style: reference,
                },
            ];
            for (k, f) in [limits_hz.0, limits_hz.1].into_iter().enumerate() {
                items.push(Item::Line {
                    label: (k == 0).then(|| {
                        format!(
                            "criterion: in phase below {} Hz, anti-phase above {} Hz",
                            sig(limits_hz.0),
                            sig(limits_hz.1)
                        )
                    }),
                    points: vec![(f, -180.0), (f, 180.0)],
                    style: limit,
                });
            }
            let count = p.curves.len();
            for (k, c) in p.curves.iter().enumerate() {
                let style = LineStyle::dashed(
                    crate::figure::style::family(k, count),
                    dashes[k % dashes.len()],
                )
                .marker(markers[k % markers.len()]);
                items.push(Item::Line {
                    label: Some(heading(c.peak_to_peak)),
                    points: c.points.clone(),
                    style,
                });
            }
            let mut panel = Panel::new(
                Axis::log("frequency f", "Hz", f_range.0, f_range.1).plain(),
                Axis::linear("relative phase Δ, trunk to legs", "deg", -180.0, 180.0),
                items,
            );
            panel.heading = Some(p.heading.clone());
            panel
        })
        .collect();
    let count = out.len();
    let mut figure = Figure::new(title, out);
    figure.caption = Some(
        "relative phase of the in-space angles at the standard bins, on (−180°, 180°]; one curve per peak-to-peak amplitude"
            .to_string(),
    );
    figure.columns = count;
    figure.share_y = true;
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

#[cfg(test)]
#[path = "chain_frf_tests.rs"]
mod tests;
