//! The range of the upper dead-band gain c for which the linear loop is stable, and the
//! circle criterion for N = 2.

use dec_model::chain::{estimate, rate, Chain, DelayedSystem};
use num_complex::Complex64;
use num_rational::BigRational;
use serde::Serialize;

use super::ChainReportError;
use crate::delay_system::{certified_count, AffineSystem, DelaySystem};

/// The c ∈ [0, 1] (every upper module alike) for which the chain's linear loop is stable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompensationRange {
    /// Intervals [lo, hi] of c on which every sample is certified stable.
    pub stable: Vec<[f64; 2]>,
    /// The number of evenly spaced samples of [0, 1].
    pub samples: usize,
    /// The width to which each boundary between samples is bisected.
    pub resolution: f64,
    /// Samples whose count could not be certified (treated as not stable).
    pub undecided: Vec<f64>,
    /// How to read it.
    pub note: String,
}

const SAMPLES: usize = 11;
const HALVINGS: u32 = 8;

/// Whether the linear loop at c is certified stable (`None`: undecided). The system at c is
/// the affine enclosure of the exact systems at c = 0 and 1 (the chain's matrices are affine
/// in c, `compensation_is_affine` in `region.rs`'s tests), so no rational build is made per
/// sample.
fn stable_at(affine: &AffineSystem, c: f64) -> Option<bool> {
    let (deflated, modes) = affine.at(&[c])?.deflate();
    if modes.iter().any(|m| m.value >= 0.0) {
        return Some(false);
    }
    certified_count(&deflated).ok().map(|n| n.unstable == 0)
}

/// The compensation range: certified counts at c = 0, 0.1, …, 1, each change of verdict
/// between neighbours bisected 8 times (to 3.9·10⁻⁴). Stability between two samples of the
/// same verdict is not certified (a stable pocket narrower than 0.1 can be missed).
pub fn compensation_range(chain: &Chain) -> Result<CompensationRange, ChainReportError> {
    let (e0, e1) = (chain.exact_system(0.0)?, chain.exact_system(1.0)?);
    Ok(compensation_range_of(&e0, &e1, chain.state_names()))
}

/// [`compensation_range`] from the chain's exact systems at c = 0 (`e0`) and c = 1 (`e1`).
pub(super) fn compensation_range_of(
    e0: &DelayedSystem<BigRational>,
    e1: &DelayedSystem<BigRational>,
    names: Vec<String>,
) -> CompensationRange {
    let at = |k: usize| k as f64 / (SAMPLES - 1) as f64;
    let affine = AffineSystem::new(e0, &[e1], names);
    let mut verdicts = Vec::with_capacity(SAMPLES);
    let mut undecided = Vec::new();
    for k in 0..SAMPLES {
        let v = stable_at(&affine, at(k));
        if v.is_none() {
            undecided.push(at(k));
        }
        verdicts.push(v == Some(true));
    }
    let mut stable: Vec<[f64; 2]> = Vec::new();
    let mut start: Option<f64> = verdicts[0].then_some(0.0);
    for k in 1..SAMPLES {
        if verdicts[k] == verdicts[k - 1] {
            continue;
        }
        // Bisect the change in (at(k−1), at(k)).
        let (mut lo, mut hi) = (at(k - 1), at(k));
        for _ in 0..HALVINGS {
            let mid = 0.5 * (lo + hi);
            if (stable_at(&affine, mid) == Some(true)) == verdicts[k - 1] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if verdicts[k] {
            start = Some(hi);
        } else if let Some(s) = start.take() {
            stable.push([s, lo]);
        }
    }
    if let Some(s) = start {
        stable.push([s, 1.0]);
    }
    CompensationRange {
        stable,
        samples: SAMPLES,
        resolution: 1.0 / (SAMPLES - 1) as f64 / f64::from(1u32 << HALVINGS),
        undecided,
        note: "certified counts at the samples and at the bisection points; an interval's end \
               lies within the resolution of the last certified stable point"
            .to_string(),
    }
}

/// The circle criterion for the upper module's dead zone (N = 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CircleCriterion {
    /// Whether the sufficient condition holds: the inside loop is stable and
    /// Re(1 + G(iω)) > 0 at every sampled frequency.
    pub holds: bool,
    /// min_ω Re(1 + G(iω)) over the samples.
    pub margin: f64,
    /// The frequency of that minimum, rad/s.
    pub frequency: f64,
    /// The number of frequencies sampled.
    pub samples: usize,
    /// What it means.
    pub note: String,
}

/// G(iω) = −e_{φ′_1}ᵀ Δ_in(iω)⁻¹ e_{σ̂_2}: the inside loop from the hip module's dead-zone
/// output ρ_2 (entering σ̂′_2) back to its input φ′_1, with the feedback sign, so that the
/// loop is v = −G w, w = ρ_2(v) in the sector [0, 1].
fn loop_gain(system: &DelaySystem, n: usize, omega: f64) -> Option<Complex64> {
    let dim = system.dimension();
    let mut b = vec![Complex64::new(0.0, 0.0); dim];
    b[estimate(n, 1)] = Complex64::new(1.0, 0.0);
    let x = system.resolvent(Complex64::new(0.0, omega), &b)?;
    Some(-x[rate(n, 0)])
}

/// The circle criterion (Desoer and Vidyasagar, *Feedback Systems: Input-Output
/// Properties*, 1975, §VI.6, which covers delayed plants): with the inside loop stable and
/// the dead zone in the sector [0, 1], Re(1 + G(iω)) > 0 for every ω ≥ 0 implies that the
/// free motion (no platform tilt) returns to rest from any start. Sampled at 4000
/// frequencies, logarithmically from 10⁻⁴ to 10⁴ rad/s, and ω = 0: the margin is a
/// floating-point report, not a certificate, and the condition is sufficient only.
pub fn circle_criterion(
    chain: &Chain,
    inside_stable: bool,
) -> Result<CircleCriterion, ChainReportError> {
    let system = DelaySystem::of_chain(chain, 0.0)?;
    Ok(circle_criterion_of(
        &system,
        chain.segments(),
        inside_stable,
    ))
}

/// [`circle_criterion`] on the chain's inside `system` (c = 0) of `n` segments.
pub(super) fn circle_criterion_of(
    system: &DelaySystem,
    n: usize,
    inside_stable: bool,
) -> CircleCriterion {
    let samples = 4000;
    let mut best = (f64::INFINITY, 0.0);
    for k in 0..=samples {
        let omega = if k == 0 {
            0.0
        } else {
            1e-4 * 1e8f64.powf((k - 1) as f64 / (samples - 1) as f64)
        };
        if let Some(g) = loop_gain(system, n, omega) {
            let value = 1.0 + g.re;
            if value < best.0 {
                best = (value, omega);
            }
        }
    }
    let holds = inside_stable && best.0 > 0.0;
    let note = if !inside_stable {
        "the inside loop is not stable: the criterion does not apply".to_string()
    } else if holds {
        "sufficient condition met: every free motion returns to rest whatever the dead zone \
         does within its sector [0, 1] (sampled frequencies)"
            .to_string()
    } else {
        "not met: this sufficient condition proves nothing either way".to_string()
    };
    CircleCriterion {
        holds,
        margin: best.0,
        frequency: best.1,
        samples: samples + 1,
        note,
    }
}
