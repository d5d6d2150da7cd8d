//! Where B(u(t)) stops being smooth: the instants the propagator must split a step at.
//!
//! B(u) is continuous and piecewise linear in u, with corners at |u| = θ (the
//! dead band, paper eq. (deadband)); u(t) itself has corners at the samples of
//! a sampled input and a jump at a step. Between two consecutive such instants
//! t ↦ B(u(t)) is smooth (analytic), so Gauss–Legendre quadrature keeps its full
//! order there. The crossings are found from the input's own form: in closed
//! form (acos/asin) for sinusoids and per linear segment for samples.

use std::f64::consts::{PI, TAU};

use dec_signal::prts::PrtsStimulus;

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
    /// A PRTS: u jumps at every state boundary and is constant in between.
    Boundaries { stimulus: PrtsStimulus },
    /// A sum of sines: crossings of ±θ found by scanning and bisection (no closed form).
    Scan {
        input: &'a Input,
        dead_band: f64,
        /// The scan's spacing, s: 1/64 of the shortest period.
        spacing: f64,
    },
}

/// Intervals of [`Kinks::Scan`] looked at per call; past them a harmless breakpoint is
/// returned (splitting a smooth step is exact, only slightly slower).
const SCAN_INTERVALS: u32 = 16;

impl<'a> Kinks<'a> {
    /// The breakpoint structure of `input` under dead band `dead_band` (θ >= 0).
    pub fn new(input: &'a Input, dead_band: f64) -> Self {
        match input {
            Input::Zero {} | Input::Constant { .. } => Kinks::Smooth,
            Input::Step { time, .. } => Kinks::Jump { time: *time },
            Input::Samples { t, u } => Kinks::Samples { t, u, dead_band },
            Input::Prts { .. } => match input.prts() {
                Some(stimulus) if stimulus.validate().is_ok() => Kinks::Boundaries { stimulus },
                _ => Kinks::Smooth,
            },
            Input::SumOfSines { .. } => {
                let w = input
                    .sum_of_sines()
                    .map_or(0.0, |s| s.max_angular_frequency());
                if dead_band == 0.0 || !(w > 0.0 && w.is_finite()) {
                    Kinks::Smooth
                } else {
                    Kinks::Scan {
                        input,
                        dead_band,
                        spacing: TAU / w / 64.0,
                    }
                }
            }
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

    /// The level ℓ of these breakpoints in u(t): the lowest derivative of u or ρ(u) that
    /// jumps there (0 where u itself jumps: a step, a PRTS state boundary; 1 at a corner of
    /// a sampled input and at a dead-band crossing, where u and ρ(u) are continuous and
    /// their slopes jump). The delayed input u(t − τ) repeats the kink at p + τ with the
    /// same level.
    pub fn level(&self) -> i8 {
        match self {
            Kinks::Jump { .. } | Kinks::Boundaries { .. } => 0,
            Kinks::Smooth | Kinks::Harmonic { .. } | Kinks::Samples { .. } | Kinks::Scan { .. } => {
                1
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
            Kinks::Boundaries { stimulus } => Some(stimulus.next_boundary(t)),
            Kinks::Scan {
                input,
                dead_band,
                spacing,
            } => Some(next_scanned_crossing(input, *dead_band, *spacing, t)),
        }
    }
}

/// The first crossing of u = ±θ after `t` within [`SCAN_INTERVALS`] intervals of `spacing`
/// (a sign change of u ∓ θ, located by bisection to rounding), else the end of the scan.
/// A double crossing inside one interval (u grazing ±θ for less than 1/64 of the shortest
/// period) is not seen; its effect on the quadrature is of the order of the graze.
fn next_scanned_crossing(input: &Input, dead_band: f64, spacing: f64, t: f64) -> f64 {
    let offset = |v: f64, level: f64| v - level;
    let mut a = t;
    let mut ua = input.value(a);
    for i in 1..=SCAN_INTERVALS {
        let b = t + f64::from(i) * spacing;
        let ub = input.value(b);
        let mut first: Option<f64> = None;
        for level in [dead_band, -dead_band] {
            let (fa, fb) = (offset(ua, level), offset(ub, level));
            if fa * fb < 0.0 {
                let (mut lo, mut hi, mut flo) = (a, b, fa);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    let fm = offset(input.value(mid), level);
                    if (fm < 0.0) == (flo < 0.0) {
                        lo = mid;
                        flo = fm;
                    } else {
                        hi = mid;
                    }
                }
                if hi > t {
                    first = Some(first.map_or(hi, |f: f64| f.min(hi)));
                }
            } else if fb == 0.0 && b > t {
                first = Some(first.map_or(b, |f: f64| f.min(b)));
            }
        }
        if let Some(crossing) = first {
            return crossing;
        }
        a = b;
        ua = ub;
    }
    a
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
