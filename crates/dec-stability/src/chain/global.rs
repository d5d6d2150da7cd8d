//! The range of the upper dead-band gain c for which the linear loop is stable, and the
//! circle criterion for N = 2.

use dec_model::chain::{Chain, DelayedSystem};
use num_complex::Complex64;
use num_rational::BigRational;
use serde::Serialize;

use super::ChainReportError;
use crate::delay_system::crossing::{Base, RankOne};
use crate::delay_system::{certified_verdict_count, AffineSystem, CountLimits, DelaySystem};

/// The c ∈ [0, 1] (every upper module alike) for which the chain's linear loop is stable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompensationRange {
    /// Intervals [lo, hi] of c certified stable: for N = 2 every c of them, otherwise every
    /// sample of them (`note` says which).
    pub stable: Vec<[f64; 2]>,
    /// The number of certified counts: one per gap between possible crossings (N = 2), or
    /// the evenly spaced samples of [0, 1].
    pub samples: usize,
    /// The width of the widest interval left round a possible crossing (N = 2), or to
    /// which each boundary between samples is bisected.
    pub resolution: f64,
    /// The c whose count could not be certified (treated as not stable).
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
    // Only the verdict is needed: a verdict-only count stops at the first certified root.
    certified_verdict_count(&deflated, CountLimits::default())
        .ok()
        .map(|n| n.unstable == 0)
}

/// The compensation range: certified counts at c = 0, 0.1, …, 1, each change of verdict
/// between neighbours bisected 8 times (to 3.9·10⁻⁴). Stability between two samples of the
/// same verdict is not certified (a stable pocket narrower than 0.1 can be missed).
pub fn compensation_range(chain: &Chain) -> Result<CompensationRange, ChainReportError> {
    let (e0, e1) = (chain.exact_system(0.0)?, chain.exact_system(1.0)?);
    Ok(compensation_range_of(&e0, &e1, chain.state_names()))
}

/// [`compensation_range`] from the chain's exact systems at c = 0 (`e0`) and c = 1 (`e1`):
/// certified over whole intervals where c reaches the matrices through one row (N = 2,
/// [`certified_range`]), else at samples.
pub(super) fn compensation_range_of(
    e0: &DelayedSystem<BigRational>,
    e1: &DelayedSystem<BigRational>,
    names: Vec<String>,
) -> CompensationRange {
    let system = DelaySystem::of_exact(e0, names.clone());
    if let Some(range) = DeadZoneLoop::new(e0, e1, &system)
        .and_then(|dz| certified_range(&dz, &AffineSystem::new(e0, &[e1], names.clone())))
    {
        return range;
    }
    sampled_range(e0, e1, names)
}

/// The widest interval of c left unresolved round a crossing.
const RANGE_RESOLUTION: f64 = 1e-4;

/// The compensation range certified over intervals: det Δ(λ; c) = det Δ_in(λ)(1 − c g(λ))
/// ([`DeadZoneLoop`]), so a root crosses the imaginary axis at c ∈ (0, 1] only where
/// g(iω) = 1/c is real and ≥ 1. The walk over 0 ≤ ω ≤ tail + gain + 1 (beyond it |g| < 1)
/// encloses those c in intervals of width ≤ 10⁻⁴; between them the count cannot change,
/// and one certified count per gap decides the whole gap. `None` when the walk fails (the
/// caller samples instead).
fn certified_range(dz: &DeadZoneLoop, affine: &AffineSystem) -> Option<CompensationRange> {
    let end = dz.tail + dz.gain + 1.0;
    let (mut at, mut step) = (0.0f64, end / 1024.0);
    let mut blocked: Vec<[f64; 2]> = Vec::new();
    let mut pieces = 0usize;
    while at < end {
        pieces += 1;
        if pieces > MAX_LOOP_PIECES {
            return None;
        }
        let stop = (at + step).min(end);
        let mid = 0.5 * (at + stop);
        let h = (stop - mid).max(mid - at) * (1.0 + 4.0 * f64::EPSILON);
        let tiny = 1e-12 * (1.0 + mid);
        match dz.disc(mid, h) {
            Ok((g, rho, room)) => {
                let rho = rho * (1.0 + 1e-9) + 1e-15 * (1.0 + g.re.abs());
                let crossing = g.im.abs() <= rho && g.re + rho >= 1.0;
                if crossing {
                    let lo = 1.0 / (g.re + rho) * (1.0 - 1e-12);
                    let hi = if g.re - rho > 1.0 {
                        (1.0 / (g.re - rho) * (1.0 + 1e-12)).min(1.0)
                    } else {
                        1.0
                    };
                    if hi - lo > RANGE_RESOLUTION && step > tiny {
                        step *= 0.5;
                        continue;
                    }
                    blocked.push([lo.max(0.0), hi]);
                }
                at = stop;
                step = (2.0 * step).min(2.0 * room).max(0.5 * step);
            }
            Err(room) => {
                let shorter = room.map_or(0.5 * step, |r| (2.0 * r).min(0.5 * step));
                if shorter <= tiny {
                    return None;
                }
                step = shorter;
            }
        }
    }
    blocked.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut merged: Vec<[f64; 2]> = Vec::new();
    for b in blocked {
        match merged.last_mut() {
            Some(last) if b[0] <= last[1] => last[1] = last[1].max(b[1]),
            _ => merged.push(b),
        }
    }
    // The gaps of [0, 1] between the blocked intervals, each decided by one count.
    let mut gaps: Vec<[f64; 2]> = Vec::new();
    let mut from = 0.0f64;
    for b in &merged {
        if b[0] > from {
            gaps.push([from, b[0]]);
        }
        from = from.max(b[1]);
    }
    if from < 1.0 {
        gaps.push([from, 1.0]);
    }
    let mut stable = Vec::new();
    let mut undecided = Vec::new();
    for gap in &gaps {
        let c = 0.5 * (gap[0] + gap[1]);
        match stable_at(affine, c) {
            Some(true) => stable.push(*gap),
            Some(false) => {}
            None => undecided.push(c),
        }
    }
    let widest = merged.iter().map(|b| b[1] - b[0]).fold(0.0, f64::max);
    Some(CompensationRange {
        stable,
        samples: gaps.len(),
        resolution: widest,
        undecided,
        note: format!(
            "certified over whole intervals: a root crosses the imaginary axis only where the \
             dead zone's loop g(iw) = 1/c ({pieces} certified pieces of the frequency axis); \
             the count is certified once in each of the {} gaps between such c, and an \
             interval's ends lie within `resolution` of a possible crossing",
            gaps.len()
        ),
    })
}

/// The compensation range from certified counts at samples of c.
fn sampled_range(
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
    /// Whether the sufficient condition is certified: the inside loop is certified stable
    /// and Re(1 + G(iω)) > 0 is proved for every ω ≥ 0.
    pub holds: bool,
    /// min Re(1 + G(iω)) over the walk's piece midpoints and 4001 frequencies (0, and
    /// 10⁻⁴ to 10⁴ rad/s logarithmically): floating point, a report. When the inside loop
    /// is not certified stable the walk is not made (the criterion cannot apply) and the
    /// minimum is over the 4001 frequencies only.
    pub margin: f64,
    /// The frequency of that minimum, rad/s.
    pub frequency: f64,
    /// A certified lower bound of Re(1 + G(iω)) over every ω ≥ 0, when `holds`.
    pub certified_lower_bound: Option<f64>,
    /// The pieces of the frequency axis walked (0 when the inside loop is not certified
    /// stable: no walk).
    pub pieces: usize,
    /// What it means.
    pub note: String,
}

/// The dead zone's loop round the inside regime: with c the gain that replaces the upper
/// module's dead zone, det Δ(λ; c) = det Δ_in(λ)(1 − c g(λ)), g(λ) = rᵀΔ_in(λ)⁻¹ Σ_t
/// e^{−λτ_t} b_t, where b_t rᵀ are the exact changes E(1) − E(0) of the matrices c reaches
/// (the estimate's row of A0 and the module's delayed torque row, both on φ′_1; r = e_{φ′_1}).
/// So G = −g is the loop from the dead zone's output w = ρ_2(v) back to its input v = φ′_1
/// with the feedback sign (v = −G w), and each piece of the axis encloses g in a disc
/// (`delay_system/crossing/`: the sum of one disc per changed matrix).
struct DeadZoneLoop {
    parts: Vec<Base>,
    /// Beyond ω > tail, |g(iω)| ≤ gain / (ω − tail) (‖Δ_in(iω)⁻¹‖∞ ≤ 1/(ω − ‖A0‖ − Σ‖A_d‖)).
    tail: f64,
    gain: f64,
}

impl DeadZoneLoop {
    fn new(
        e0: &DelayedSystem<BigRational>,
        e1: &DelayedSystem<BigRational>,
        system: &DelaySystem,
    ) -> Option<Self> {
        let keep: Vec<usize> = (0..system.dimension()).collect();
        let ranks = RankOne::loop_parts(e0, e1, &keep)?;
        let mut gain = 0.0f64;
        for rank in &ranks {
            let (b, r) = rank.norms();
            gain += b * r * (1.0 + 4.0 * f64::EPSILON);
        }
        let parts = ranks
            .iter()
            .map(|rank| Base::new(system, [0.0, 0.0], rank))
            .collect::<Option<Vec<_>>>()?;
        let (a0, terms) = system.norm_bounds();
        let tail = (a0 + terms.iter().sum::<f64>()) * (1.0 + 1e-12);
        (tail.is_finite() && gain.is_finite()).then_some(Self { parts, tail, gain })
    }

    /// g over [ω_m − h, ω_m + h]: the sum of the parts' discs, and the smallest room.
    fn disc(&self, omega_m: f64, h: f64) -> Result<(Complex64, f64, f64), Option<f64>> {
        let mut g = Complex64::new(0.0, 0.0);
        let (mut rho, mut room) = (0.0f64, f64::INFINITY);
        for part in &self.parts {
            let (gi, ri, roomi) = part.disc(omega_m, h)?;
            g += gi;
            rho = (rho + ri) * (1.0 + 4.0 * f64::EPSILON)
                + 4.0 * f64::EPSILON * (g.re.abs() + g.im.abs());
            room = room.min(roomi);
        }
        Ok((g, rho, room))
    }
}

/// At most this many pieces of the frequency axis.
const MAX_LOOP_PIECES: usize = 200_000;

/// The circle criterion (Desoer and Vidyasagar, *Feedback Systems: Input-Output
/// Properties*, 1975, §VI.6, which covers delayed plants): with the inside loop stable and
/// the dead zone in the sector [0, 1], Re(1 + G(iω)) > 0 for every ω ≥ 0 implies that the
/// free motion (no platform tilt) returns to rest from any start. Certified: the walk
/// 0 ≤ ω ≤ tail + 2·gain proves 1 − Re g − ρ > 0 on every piece, and beyond it
/// |G| ≤ ½. The condition is sufficient only.
pub fn circle_criterion(
    chain: &Chain,
    inside_stable: bool,
) -> Result<CircleCriterion, ChainReportError> {
    let (e0, e1) = (chain.exact_system(0.0)?, chain.exact_system(1.0)?);
    let system = DelaySystem::of_exact(&e0, chain.state_names());
    Ok(circle_criterion_of(&e0, &e1, &system, inside_stable))
}

/// [`circle_criterion`] from the exact systems at c = 0 and 1 and the inside `system`.
pub(super) fn circle_criterion_of(
    e0: &DelayedSystem<BigRational>,
    e1: &DelayedSystem<BigRational>,
    system: &DelaySystem,
    inside_stable: bool,
) -> CircleCriterion {
    let mut out = CircleCriterion {
        holds: false,
        margin: f64::INFINITY,
        frequency: 0.0,
        certified_lower_bound: None,
        pieces: 0,
        note: String::new(),
    };
    let Some(dz) = DeadZoneLoop::new(e0, e1, system) else {
        out.note = "the dead zone does not enter the loop through one row: not evaluated".into();
        return out;
    };
    // Without a stable inside loop the criterion does not apply whatever the walk finds:
    // the certified walk is not made (`pieces` 0), only the floating-point margin below.
    let end = if inside_stable {
        dz.tail + 2.0 * dz.gain + 1.0
    } else {
        0.0
    };
    let (mut at, mut step) = (0.0f64, end / 1024.0);
    let mut lower = f64::INFINITY;
    let mut failure: Option<String> = None;
    let mut not_met: Option<f64> = None;
    while at < end {
        if out.pieces >= MAX_LOOP_PIECES {
            failure = Some(format!(
                "the walk spent its {MAX_LOOP_PIECES} pieces near {at:.6} rad/s"
            ));
            break;
        }
        let stop = (at + step).min(end);
        let mid = 0.5 * (at + stop);
        let h = (stop - mid).max(mid - at) * (1.0 + 4.0 * f64::EPSILON);
        let tiny = 1e-12 * (1.0 + mid);
        match dz.disc(mid, h) {
            Ok((g, rho, room)) => {
                out.pieces += 1;
                let value = 1.0 - g.re;
                if value < out.margin {
                    out.margin = value;
                    out.frequency = mid;
                }
                let bound = value - rho - 4.0 * f64::EPSILON * (1.0 + g.re.abs());
                if bound > 0.0 {
                    lower = lower.min(bound);
                    at = stop;
                    step = (2.0 * step).min(2.0 * room).max(0.5 * step);
                } else if value <= 0.0 {
                    not_met = Some(mid);
                    break;
                } else if step <= tiny {
                    failure = Some(format!("not certified near {mid:.6} rad/s"));
                    break;
                } else {
                    step *= 0.5;
                }
            }
            Err(room) => {
                let shorter = room.map_or(0.5 * step, |r| (2.0 * r).min(0.5 * step));
                if shorter <= tiny {
                    failure = Some(format!(
                        "the inside loop's characteristic matrix is singular within rounding \
                         near {mid:.6} rad/s"
                    ));
                    break;
                }
                step = shorter;
            }
        }
    }
    // The reported minimum also looks at 4001 frequencies, 0 and 10⁻⁴ to 10⁴ rad/s
    // logarithmically (floating point), so a walk stopped early still reports the dip.
    for k in 0..=4000 {
        let omega = if k == 0 {
            0.0
        } else {
            1e-4 * 1e8f64.powf((k - 1) as f64 / 3999.0)
        };
        if let Ok((g, _, _)) = dz.disc(omega, 0.0) {
            if 1.0 - g.re < out.margin {
                out.margin = 1.0 - g.re;
                out.frequency = omega;
            }
        }
    }
    if let Some(first) = not_met {
        failure = Some(format!(
            "not met: Re(1 + G) < 0 from about {first:.4} rad/s, down to {:.4} at {:.4} rad/s \
             (floating point)",
            out.margin, out.frequency
        ));
    }
    // Beyond the walk |G| ≤ gain/(ω − tail) ≤ ½.
    let proved = inside_stable && failure.is_none();
    out.holds = proved;
    if proved {
        out.certified_lower_bound = Some(lower.min(0.5));
    }
    out.note = if !inside_stable {
        "the inside loop is not certified stable: the criterion does not apply".to_string()
    } else if let Some(why) = failure {
        format!("{why}: this sufficient condition proves nothing either way")
    } else {
        "sufficient condition certified: every free motion returns to rest whatever the dead \
         zone does within its sector [0, 1]"
            .to_string()
    };
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use dec_model::chain::ChainParams;

    /// det by nalgebra's LU (another library than the walk's).
    fn determinant(a: &[Complex64], n: usize) -> Complex64 {
        nalgebra::DMatrix::from_row_slice(n, n, a).determinant()
    }

    /// The certified intervals of c against certified counts at 101 points of [0, 1] (the
    /// per-point route): a point inside an interval is stable, and a stable point lies in an
    /// interval or within `resolution` of one's end; at delays where the range is all of
    /// [0, 1], part of it, and none of it.
    #[test]
    fn certified_range_agrees_with_counts_at_points() {
        let mut partial = 0;
        for (params, delay) in [
            (ChainParams::two_link(), 0.15),
            (ChainParams::two_link(), 0.17),
            (ChainParams::two_link(), 0.2),
            (ChainParams::humanoid_robot(), 0.02),
            (ChainParams::humanoid_robot(), 0.05),
        ] {
            let mut p = params.clone();
            p.delay = delay;
            let chain = Chain::new(p).unwrap();
            let (e0, e1) = (
                chain.exact_system(0.0).unwrap(),
                chain.exact_system(1.0).unwrap(),
            );
            let system = DelaySystem::of_exact(&e0, chain.state_names());
            let affine = AffineSystem::new(&e0, &[&e1], chain.state_names());
            let dz = DeadZoneLoop::new(&e0, &e1, &system).expect("the loop");
            let range = certified_range(&dz, &affine).expect("certified");
            let inside = |c: f64| range.stable.iter().any(|[a, b]| *a <= c && c <= *b);
            let near = |c: f64| {
                range
                    .stable
                    .iter()
                    .any(|[a, b]| *a - range.resolution <= c && c <= *b + range.resolution)
            };
            let total: f64 = range.stable.iter().map(|[a, b]| b - a).sum();
            if total > 0.01 && total < 0.99 {
                partial += 1;
            }
            for k in 0..=100 {
                let c = k as f64 / 100.0;
                let point = stable_at(&affine, c);
                if inside(c) {
                    assert_eq!(point, Some(true), "delay {delay} c {c}: {range:?}");
                }
                if point == Some(true) {
                    assert!(near(c), "delay {delay} c {c} stable, not in {range:?}");
                }
            }
        }
        assert!(partial >= 1, "no case with part of [0, 1] stable");
    }

    /// The loop g is the one the dead-band gain closes: det Δ(iω; c) / det Δ(iω; 0) =
    /// 1 − c g(iω) for the exact systems built at c (each determinant by its own LU, an
    /// independent route from the determinant lemma), and the disc of a piece holds g at
    /// points inside it.
    #[test]
    fn dead_zone_loop_is_the_determinant_ratio() {
        for params in [ChainParams::two_link(), ChainParams::humanoid_robot()] {
            let chain = Chain::new(params).unwrap();
            let (e0, e1) = (
                chain.exact_system(0.0).unwrap(),
                chain.exact_system(1.0).unwrap(),
            );
            let system = DelaySystem::of_exact(&e0, chain.state_names());
            let dz = DeadZoneLoop::new(&e0, &e1, &system).expect("the loop");
            for omega in [0.0, 0.3, 1.7, 6.4, 25.0] {
                let (g, rho, _) = dz.disc(omega, 1e-6).expect("disc");
                assert!(rho < 1e-4 * (1.0 + g.norm()), "omega {omega}: rho {rho}");
                for c in [0.25, 0.6, 1.0] {
                    let at_c = DelaySystem::of_chain(&chain, c).unwrap();
                    let z = Complex64::new(0.0, omega);
                    let n = system.dimension();
                    let ratio = determinant(&at_c.characteristic_matrix(z), n)
                        / determinant(&system.characteristic_matrix(z), n);
                    let lemma = Complex64::new(1.0, 0.0) - g * c;
                    assert!(
                        (ratio - lemma).norm() < 1e-9 * (1.0 + lemma.norm()),
                        "omega {omega} c {c}: {ratio} vs {lemma}"
                    );
                }
                // Points of the piece lie in its disc.
                let (wide, wide_rho, _) = dz.disc(omega + 1e-3, 1e-3).expect("disc");
                for w in [omega, omega + 5e-4, omega + 2e-3] {
                    let (gw, _, _) = dz.disc(w, 0.0).expect("point");
                    assert!((gw - wide).norm() <= wide_rho, "omega {w}");
                }
            }
        }
    }
}
