//! The delay-margin curve τ*(K_d^a) of a τ × K_d^a chart at fixed K_p^a (and fixed
//! passive gains and K_G): at each K_d^a, the smallest delay at which a root pair of q
//! reaches the imaginary axis (the [`super::Margin`] of `dec stability`).
//!
//! With q stable at τ = 0, the first crossing is the k = 0 crossing of the destabilising
//! branch, τ* = θ/ω, with ω² the larger positive root of F(w) = J² w² + (2 J k0 + d_p² −
//! d_a²) w + (k0 − k_a)(k0 + k_a) and θ = −arg(P(iω) conj G(iω)) ∈ [0, 2π)
//! ([`super::crossing`], Cooke and van den Driessche 1986): a closed form in K_d^a, so the
//! curve is evaluated, not searched for. It is the edge of the chart's stable region
//! adjacent to τ = 0; above it the chart is unstable until a stabilising crossing, which a
//! second-order q can have only where F has two positive roots (stability switches;
//! `docs/delay.md`).
//!
//! **Sampling.** [`MARGIN_CURVE_START`] evenly spaced K_d^a, then every interval is halved
//! while the curve's midpoint lies more than [`MARGIN_CURVE_TOLERANCE`] of the chart's τ
//! span off the chord (so the drawn polyline is within about half a pixel of the curve),
//! and where the margin appears or disappears (q unstable at τ = 0, or no root ever
//! crossing) or jumps, down to [`MARGIN_CURVE_MIN_WIDTH`] of the K_d^a span; a jump or a
//! gap splits the curve into segments. At most [`MAX_MARGIN_SAMPLES`] samples.

use dec_model::Model;
use serde::Serialize;

use super::analysis::margin_of;
use super::crossing::CrossingStructure;
use super::quasi::QuasiPolynomial;

/// Evenly spaced K_d^a the sampling starts from.
pub const MARGIN_CURVE_START: usize = 129;
/// The largest deviation of the curve from a chord, as a fraction of the chart's τ span.
pub const MARGIN_CURVE_TOLERANCE: f64 = 5e-4;
/// The narrowest K_d^a interval refined, as a fraction of the K_d^a span.
pub const MARGIN_CURVE_MIN_WIDTH: f64 = 1e-7;
/// The most samples of one curve.
pub const MAX_MARGIN_SAMPLES: usize = 20_000;

/// One point of the delay-margin curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarginPoint {
    /// K_d^a, N·m·s/rad.
    pub kd: f64,
    /// τ*(K_d^a), s.
    pub delay: f64,
    /// ω* of the root pair ±iω* on the axis at τ*, rad/s.
    pub frequency: f64,
}

/// The delay-margin curve over a K_d^a range, as segments of increasing K_d^a.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelayMarginCurve {
    /// K_p^a, N·m/rad.
    pub kp: f64,
    /// The connected pieces of the curve; between two of them q has no margin (unstable at
    /// τ = 0, or stable at every delay) or τ* jumps.
    pub segments: Vec<Vec<MarginPoint>>,
}

/// τ* and ω* of q (its delay ignored), `None` without a margin.
pub fn delay_margin(q: &QuasiPolynomial) -> Option<(f64, f64)> {
    margin_of(&CrossingStructure::of(q))
        .0
        .map(|m| (m.delay, m.frequency))
}

#[derive(Clone, Copy)]
struct Sample {
    kd: f64,
    margin: Option<(f64, f64)>,
}

/// The delay-margin curve of the model at its K_p^a over K_d^a ∈ [kd_min, kd_max], refined
/// to the τ span [0, delay_max] of the chart it is drawn on (module docs).
pub fn delay_margin_curve(
    model: &Model,
    kd_min: f64,
    kd_max: f64,
    delay_max: f64,
) -> DelayMarginCurve {
    let base = QuasiPolynomial::of(model);
    let kg = model.gravity_compensation_gain();
    let kp = model.params().controller.kp;
    let at = |kd: f64| Sample {
        kd,
        margin: delay_margin(&base.with_gains(kp, kd, kg)),
    };
    let mut segments = Vec::new();
    if !(kd_min.is_finite() && kd_max.is_finite() && kd_min <= kd_max && base.is_finite()) {
        return DelayMarginCurve { kp, segments };
    }
    let span = kd_max - kd_min;
    let tolerance = MARGIN_CURVE_TOLERANCE * delay_max.abs().max(f64::MIN_POSITIVE);
    let min_width = MARGIN_CURVE_MIN_WIDTH * span;
    let start: Vec<Sample> = if span == 0.0 {
        vec![at(kd_min)]
    } else {
        let n = MARGIN_CURVE_START - 1;
        (0..=n)
            .map(|i| at(kd_min + span * i as f64 / n as f64))
            .collect()
    };
    // Depth-first refinement keeps the samples in increasing K_d^a; `split` marks a jump
    // or gap after a sample.
    let mut samples = vec![start[0]];
    let mut split = vec![false];
    let mut budget = MAX_MARGIN_SAMPLES.saturating_sub(start.len());
    for pair in start.windows(2) {
        let mut stack = vec![(pair[0], pair[1])];
        while let Some((a, b)) = stack.pop() {
            let refine = b.kd - a.kd > min_width && budget > 0;
            let mid = 0.5 * (a.kd + b.kd);
            let wanted = match (a.margin, b.margin) {
                (Some(x), Some(y)) => {
                    // Deviation from the chord, judged only where the chord reaches the chart.
                    let visible = x.0.min(y.0) <= delay_max;
                    visible || (x.0 - y.0).abs() > tolerance
                }
                (None, None) => false,
                _ => true,
            };
            if refine && wanted {
                let m = at(mid);
                let bends = match (a.margin, m.margin, b.margin) {
                    (Some(x), Some(z), Some(y)) => {
                        let off = (z.0 - 0.5 * (x.0 + y.0)).abs();
                        let visible = x.0.min(y.0).min(z.0) <= delay_max;
                        off > tolerance && visible
                    }
                    (None, None, None) => false,
                    _ => true,
                };
                if bends {
                    budget -= 1;
                    // The right half is processed after the left one.
                    stack.push((m, b));
                    stack.push((a, m));
                    continue;
                }
            }
            let jump = match (a.margin, b.margin) {
                (Some(x), Some(y)) => b.kd - a.kd <= min_width && (x.0 - y.0).abs() > tolerance,
                (None, None) => false,
                _ => true,
            };
            if let Some(last) = split.last_mut() {
                *last = jump;
            }
            samples.push(b);
            split.push(false);
        }
    }
    let mut current = Vec::new();
    for (s, gap_after) in samples.iter().zip(&split) {
        if let Some((delay, frequency)) = s.margin {
            current.push(MarginPoint {
                kd: s.kd,
                delay,
                frequency,
            });
        }
        if (*gap_after || s.margin.is_none()) && !current.is_empty() {
            segments.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        segments.push(current);
    }
    DelayMarginCurve { kp, segments }
}
