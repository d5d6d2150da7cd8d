//! Where B(u(t)) stops being smooth: the instants the propagator must split a step at.
//!
//! B(u) is continuous and piecewise linear in u, with corners at |u| = θ (the
//! dead band, paper eq. (deadband)); u(t) itself has corners at the samples of
//! a sampled input and a jump at a step. Between two consecutive such instants
//! t ↦ B(u(t)) is smooth (analytic), so Gauss–Legendre quadrature keeps its full
//! order there. The crossings are found from the input's own form: in closed
//! form (acos/asin) for sinusoids and per linear segment for samples.

use std::f64::consts::{PI, TAU};

use crate::input::{between, fraction, Harmonic, Input};

/// The breakpoints of one input for one dead band θ.
#[derive(Debug, Clone)]
pub(crate) enum Kinks<'a> {
    /// Smooth everywhere (zero, constant, θ = 0 with a sinusoid, a sinusoid never reaching ±θ).
    Smooth,
    /// A sinusoid: crossings at phases `bases` + 2πn (sorted, in [0, 2π)).
    Harmonic {
        harmonic: Harmonic,
        bases: [f64; 4],
        count: usize,
    },
    /// A jump of u at `time`; u is constant on either side, so it never
    /// crosses ±θ in between.
    Jump { time: f64 },
    /// Sample corners and the dead-band crossings inside the linear segments.
    Samples {
        t: &'a [f64],
        u: &'a [f64],
        dead_band: f64,
    },
}

impl<'a> Kinks<'a> {
    /// The breakpoint structure of `input` under dead band `dead_band` (θ >= 0).
    pub fn new(input: &'a Input, dead_band: f64) -> Self {
        match input {
            Input::Zero {} | Input::Constant { .. } => Kinks::Smooth,
            Input::Step { time, .. } => Kinks::Jump { time: *time },
            Input::Samples { t, u } => Kinks::Samples { t, u, dead_band },
            Input::Cosine { .. } | Input::Sine { .. } => {
                let Some(harmonic) = input.harmonic() else {
                    return Kinks::Smooth;
                };
                if harmonic.is_constant() || dead_band == 0.0 {
                    return Kinks::Smooth;
                }
                let mut bases = [0.0; 4];
                let mut count = 0;
                for level in [dead_band, -dead_band] {
                    let q = (level - harmonic.offset) / harmonic.amplitude;
                    if !(-1.0..=1.0).contains(&q) {
                        continue;
                    }
                    let (first, second) = if harmonic.sine {
                        let a = q.asin();
                        (a.rem_euclid(TAU), PI - a)
                    } else {
                        let a = q.acos();
                        (a, TAU - a)
                    };
                    for b in [first, second] {
                        let b = if b >= TAU { b - TAU } else { b };
                        if !bases[..count].contains(&b) {
                            bases[count] = b;
                            count += 1;
                        }
                    }
                }
                if count == 0 {
                    return Kinks::Smooth;
                }
                bases[..count].sort_by(f64::total_cmp);
                Kinks::Harmonic {
                    harmonic,
                    bases,
                    count,
                }
            }
        }
    }

    /// The first breakpoint strictly after `t`, if any.
    pub fn next_after(&self, t: f64) -> Option<f64> {
        match self {
            Kinks::Smooth => None,
            Kinks::Jump { time } => (*time > t).then_some(*time),
            Kinks::Harmonic {
                harmonic,
                bases,
                count,
            } => {
                let Harmonic { omega, phase, .. } = *harmonic;
                let turns = ((omega * t + phase) / TAU).floor();
                // Start one period early and go three late: rounding in ψ = ωt + φ
                // can misplace `turns` by one either way.
                for n in -1..=3 {
                    let base_phase = (turns + f64::from(n)) * TAU - phase;
                    for &b in &bases[..*count] {
                        let crossing = (b + base_phase) / omega;
                        if crossing > t {
                            return Some(crossing);
                        }
                    }
                }
                None
            }
            Kinks::Samples {
                t: ts,
                u,
                dead_band,
            } => next_sample_kink(ts, u, *dead_band, t),
        }
    }
}

/// The first corner of a sampled input after `t`: a sample time or a crossing
/// of ±θ inside the segment containing `t`.
///
/// Like [`crate::input::interpolate`] it never panics on invalid samples.
fn next_sample_kink(ts: &[f64], us: &[f64], dead_band: f64, t: f64) -> Option<f64> {
    let n = ts.len().min(us.len());
    let (ts, us) = (&ts[..n], &us[..n]);
    let first = *ts.first()?;
    if t < first {
        return Some(first);
    }
    // ts[i] <= t
    let i = ts.partition_point(|&s| s <= t).saturating_sub(1);
    if i + 1 >= n {
        return None;
    }
    let (t0, t1, u0, u1) = (ts[i], ts[i + 1], us[i], us[i + 1]);
    let mut best = t1;
    if dead_band > 0.0 && u1 != u0 {
        for level in [dead_band, -dead_band] {
            let strictly_between = (u0 < level && level < u1) || (u1 < level && level < u0);
            if strictly_between {
                let crossing = between(t0, t1, fraction(u0, u1, level));
                if crossing > t && crossing < best {
                    // (a crossing before `t` lies in the part of the segment already passed)
                    best = crossing;
                }
            }
        }
    }
    Some(best)
}
