//! The two figures of `dec reproduce` that the general forms of [`crate::paper`] do not
//! cover: the Lemma 1 counterexample's free response against its predicted envelope, and
//! the last 2 s of Condition 3 with the body-sway estimate error.

use crate::common::{min_max_band, symmetric_range};
use crate::figure::style::{Dash, LineStyle, BLACK, BLUE, ORANGE, VERMILLION};
use crate::figure::{Axis, Figure, Item, LegendPosition, Panel};
use crate::paper::{BODY_SWAY_LABEL, ESTIMATE_LABEL};
use crate::PlotError;

/// A simulated run as the zoom figure reads it; all slices have the same length.
#[derive(Debug, Clone, Copy)]
pub struct SwayRun<'a> {
    /// Sample times t in s, increasing.
    pub time: &'a [f64],
    /// Body sway α_BS (state x1) in rad.
    pub body_sway: &'a [f64],
    /// Body-sway estimate α̂_BS (state x3) in rad.
    pub body_sway_estimate: &'a [f64],
}

/// Length of the counterexample's zoomed window at the end of the run, s.
const ZOOM_SECONDS: f64 = 10.0;

/// The counterexample figure. Upper panel: the simulated α_BS over the whole run as its
/// min/max band per window of five periods (hundreds of cycles drawn as a line would be moire)
/// and the envelope ±R e^{σ t} of the second-order free response with eigenvalues σ ± iω,
/// R = √(x1(0)² + ((x2(0) - σ x1(0))/ω)²). Lower panel: the last 10 s as a line, with the
/// same envelope. Both y ranges are symmetric about zero.
///
/// `time` (s) and `body_sway` (rad) are the simulated run; `initial` is (x1(0), x2(0)) =
/// (α_BS(0) in rad, dα_BS/dt(0) in rad/s).
pub fn counterexample_svg(
    time: &[f64],
    body_sway: &[f64],
    initial: (f64, f64),
    sigma: f64,
    omega: f64,
) -> Result<String, PlotError> {
    let (x0, v0) = initial;
    let radius = (x0 * x0 + ((v0 - sigma * x0) / omega).powi(2)).sqrt();
    let n = time.len().min(body_sway.len());
    if n < 2 || !radius.is_finite() {
        return Err(PlotError(
            "cannot plot the counterexample: empty or degenerate data".into(),
        ));
    }
    let (t0, t_end) = (time[0], time[n - 1]);
    let predicted = |sign: f64, from: f64| -> Vec<(f64, f64)> {
        (0..=600)
            .map(|k| {
                let t = from + (t_end - from) * f64::from(k) / 600.0;
                (t, sign * radius * (sigma * t).exp())
            })
            .collect()
    };
    let envelope_label = format!("±R e^{{σt}}, σ = Re λ = {} 1/s (eigenvalues)", sig(sigma));
    let envelope_items = |from: f64| {
        [1.0, -1.0].map(|sign| Item::Line {
            label: Some(envelope_label.clone()),
            points: predicted(sign, from),
            style: LineStyle::dashed(VERMILLION, Dash::Dashed),
        })
    };
    // Windows of five periods 2π/ω: each holds whole cycles, so the band shows the
    // envelope without beats between window and period.
    let window = 5.0 * std::f64::consts::TAU / omega.abs();
    let buckets = ((t_end - t0) / window).round().clamp(1.0, 2000.0) as usize;
    let band = min_max_band(&time[..n], &body_sway[..n], buckets);
    // Each window's extremes are held from its start to the next window's (the last to
    // the end of the run).
    let mut polygon: Vec<(f64, f64)> = Vec::with_capacity(4 * band.len());
    for (k, b) in band.iter().enumerate() {
        let end = band.get(k + 1).map_or(t_end, |next| next.0);
        polygon.extend([(b.0, b.2), (end, b.2)]);
    }
    for (k, b) in band.iter().enumerate().rev() {
        let end = band.get(k + 1).map_or(t_end, |next| next.0);
        polygon.extend([(end, b.1), (b.0, b.1)]);
    }
    let (lo, hi) = symmetric_range(
        body_sway[..n]
            .iter()
            .copied()
            .chain([radius * (sigma * t_end).exp(), radius]),
    );
    let mut whole = vec![Item::Area {
        label: Some(format!(
            "α_{{BS}} simulated: min–max per {} s (5 periods)",
            sig((t_end - t0) / buckets as f64)
        )),
        polygon,
        colour: BLUE,
        opacity: 0.45,
        outline: None,
    }];
    whole.extend(envelope_items(t0));
    let mut upper = Panel::new(
        Axis::linear("time t", "s", t0, t_end),
        Axis::linear("body sway α_{BS}", "rad", lo, hi),
        whole,
    );
    upper.heading = Some(format!("the whole run, {} s", sig(t_end - t0)));
    let from = (t_end - ZOOM_SECONDS).max(t0);
    let start = time[..n].partition_point(|t| *t < from);
    let last: Vec<(f64, f64)> = time[start..n]
        .iter()
        .copied()
        .zip(body_sway[start..n].iter().copied())
        .collect();
    let (zlo, zhi) = symmetric_range(
        last.iter()
            .map(|p| p.1)
            .chain([radius * (sigma * t_end).exp()]),
    );
    let mut zoom_items = vec![Item::Line {
        label: Some("α_{BS} simulated (dec simulate)".into()),
        points: last,
        style: LineStyle::solid(BLUE).width(1.5),
    }];
    zoom_items.extend(envelope_items(from));
    let mut lower = Panel::new(
        Axis::linear("time t", "s", from, t_end),
        Axis::linear("body sway α_{BS}", "rad", zlo, zhi),
        zoom_items,
    );
    lower.heading = Some(format!("zoom: the last {} s", sig(t_end - from)));
    let mut figure = Figure::new(
        &format!(
            "Lemma 1 counterexample, K_d^a = −39 N·m·s/rad: λ = {} ± {}i",
            sig(sigma),
            sig(omega)
        ),
        vec![upper, lower],
    );
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

/// Condition 3 zoomed on its last 2 s: α_BS and α̂_BS in the upper panel, their
/// difference below, with the difference of the same run with θ = 0 for comparison
/// (claim condition3_estimate_difference).
pub fn condition3_zoom_svg(run: &SwayRun<'_>, linear: &SwayRun<'_>) -> Result<String, PlotError> {
    let t_end = run.time.last().copied().unwrap_or(0.0);
    let window = |run: &SwayRun<'_>, f: &dyn Fn(f64, f64) -> f64| -> Vec<(f64, f64)> {
        run.time
            .iter()
            .zip(run.body_sway.iter().zip(run.body_sway_estimate))
            .filter(|(t, _)| **t >= t_end - 2.0 - 1e-9)
            .map(|(t, (sway, estimate))| (*t, f(*sway, *estimate)))
            .collect()
    };
    let sway = window(run, &|sway, _| sway);
    let estimate = window(run, &|_, estimate| estimate);
    let difference = window(run, &|sway, estimate| sway - estimate);
    let linear_difference = window(linear, &|sway, estimate| sway - estimate);
    let t0 = sway.first().map_or(0.0, |p| p.0);
    if t0.is_nan() || t_end.is_nan() || t0 >= t_end {
        return Err(PlotError(
            "cannot plot the Condition 3 zoom: empty or degenerate data".into(),
        ));
    }
    let time = || Axis::linear("time t", "s", t0, t_end);
    let (lo, hi) = symmetric_range(sway.iter().chain(&estimate).map(|p| p.1));
    let (dlo, dhi) = symmetric_range(difference.iter().chain(&linear_difference).map(|p| p.1));
    let upper = Panel::new(
        time(),
        Axis::linear("α_{BS}, α̂_{BS}", "rad", lo, hi),
        vec![
            Item::Line {
                label: Some(BODY_SWAY_LABEL.into()),
                points: sway,
                style: LineStyle::solid(BLUE),
            },
            Item::Line {
                label: Some(ESTIMATE_LABEL.into()),
                points: estimate,
                style: LineStyle::dashed(ORANGE, Dash::Dashed),
            },
        ],
    );
    let lower = Panel::new(
        time(),
        Axis::linear("α_{BS} − α̂_{BS}", "rad", dlo, dhi),
        vec![
            Item::Line {
                label: Some("estimate error α_{BS} − α̂_{BS}".into()),
                points: difference,
                style: LineStyle::solid(VERMILLION),
            },
            Item::Line {
                label: Some("α_{BS} − α̂_{BS} with θ = 0 (no dead band)".into()),
                points: linear_difference,
                style: LineStyle::dashed(BLACK, Dash::Dotted),
            },
        ],
    );
    let mut figure = Figure::new(
        "Condition 3, last 2 s: body sway, its estimate and the estimate error",
        vec![upper, lower],
    );
    figure.caption = Some("α_{FS} = 0.01 sin 10t rad (not drawn)".into());
    figure.share_x = true;
    figure.legend = LegendPosition::Below;
    Ok(figure.to_svg()?)
}

/// Six significant digits, the number format of `dec reproduce`'s report and captions:
/// fixed notation for magnitudes 1e-4 to 1e6, exponent form outside, trailing zeros dropped.
pub fn sig(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if (-4..6).contains(&magnitude) {
        let decimals = (5 - magnitude).max(0) as usize;
        let text = format!("{v:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    } else {
        format!("{v:.5e}")
    }
}
