//! The figure of `dec noise --plot`: the Welch PSD of α_BS per dead-band value θ (the
//! mean over runs as a line, its 95% interval as a band where there are several runs),
//! with the Lyapunov / statistical-linearisation prediction dashed in the same colour where
//! the report has one (quiet stance without delay), on log-log axes; the title states the
//! delay τ and the burn-in, the subtitle what is dashed, or that nothing is. Drawn with
//! [`crate::figure`] (docs/figures.md); same report, same bytes.

use dec_sim::noise::NoiseReport;

use crate::bode::log_range;
use crate::figure::style::{family, Dash, LineStyle};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::PlotError;

/// The PSD figure of a noise report. Frequencies that are not positive (the 0 Hz bin)
/// and PSD values that are not positive have no place on log axes and are left out.
pub fn psd_svg(report: &NoiseReport) -> Result<String, PlotError> {
    let f = &report.frequencies;
    let positive = |v: f64| v > 0.0 && v.is_finite();
    let unusable = || {
        PlotError(
            "cannot plot: the PSD needs at least two positive frequencies and positive finite values"
                .into(),
        )
    };
    if f.iter().filter(|v| positive(**v)).count() < 2 {
        return Err(unusable());
    }
    let f_range = log_range(f.iter().copied(), 1.0).ok_or_else(unusable)?;
    let values = report.results.iter().flat_map(|r| {
        r.sway
            .psd
            .mean
            .iter()
            .chain(r.predicted_psd.iter().flatten())
            .chain(r.sway.psd.low.iter().flatten())
            .chain(r.sway.psd.high.iter().flatten())
            .copied()
    });
    let y_range = log_range(values, 1.5).ok_or_else(unusable)?;
    let pairs = |values: &[f64]| -> Vec<(f64, f64)> {
        f.iter()
            .copied()
            .zip(values.iter().copied())
            .filter(|(x, v)| positive(*x) && positive(*v))
            .collect()
    };
    let n = report.results.len();
    let mut bands = Vec::new();
    let mut lines = Vec::new();
    for (i, r) in report.results.iter().enumerate() {
        let colour = family(i, n);
        let theta = crate::reproduce::sig(r.dead_band);
        if let (Some(low), Some(high)) = (&r.sway.psd.low, &r.sway.psd.high) {
            let mut polygon = pairs(high);
            // A lower end at or below zero (few runs, wide interval) is drawn at the axis.
            let floored: Vec<f64> = low.iter().map(|v| v.max(y_range.0)).collect();
            let mut lower = pairs(&floored);
            lower.reverse();
            polygon.extend(lower);
            if polygon.len() > 2 {
                bands.push(Item::Area {
                    label: None,
                    polygon,
                    colour,
                    opacity: 0.15,
                    outline: None,
                });
            }
        }
        lines.push(Item::Line {
            label: Some(format!(
                "θ = {theta} rad/s: Monte Carlo mean of {} runs",
                report.runs
            )),
            points: pairs(&r.sway.psd.mean),
            style: LineStyle::solid(colour),
        });
        if let Some(predicted) = &r.predicted_psd {
            lines.push(Item::Line {
                label: Some(format!("θ = {theta} rad/s: predicted ({})", prediction(r))),
                points: pairs(predicted),
                style: LineStyle::dashed(colour, Dash::Dashed).width(1.5),
            });
        }
    }
    let predicted = report.results.iter().any(|r| r.predicted_psd.is_some());
    bands.extend(lines);
    let panel = Panel::new(
        Axis::log("frequency f", "Hz", f_range.0, f_range.1),
        Axis::log("PSD of body sway α_{BS}", "rad²/Hz", y_range.0, y_range.1),
        bands,
    );
    let sig = crate::reproduce::sig;
    let burn_in = if report.burn_in > 0.0 {
        format!("after a burn-in of {} s", sig(report.burn_in))
    } else {
        "no burn-in".to_string()
    };
    let title = format!(
        "Power spectrum of body sway under noise, τ = {} s, {burn_in}",
        sig(report.delay)
    );
    let mut figure = Figure::new(&title, vec![panel]);
    let dashed = if predicted {
        "dashed: stationary prediction"
    } else if report.delay > 0.0 {
        "no stationary prediction with the delay"
    } else {
        "no stationary prediction (quiet stance only)"
    };
    figure.caption = Some(format!(
        "Welch PSD, {} runs × {} s (segments of {} s), dt = {} s; shaded: 95% interval of the mean; {dashed}",
        report.runs,
        sig(report.duration),
        sig(report.psd_segment),
        sig(report.dt)
    ));
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

/// How a dead band's prediction was made, for the legend.
fn prediction(r: &dec_sim::noise::DeadBandStatistics) -> &'static str {
    match r.prediction.as_ref().map(|p| p.method) {
        Some(dec_sim::noise::PredictionMethod::ExactLyapunov) => "exact Lyapunov",
        Some(_) => "statistical linearisation",
        None => "stationary",
    }
}
