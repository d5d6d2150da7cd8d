//! Stability charts of the delayed model: a K_p^a × K_d^a grid at one delay, and a
//! τ × K_d^a grid at fixed K_p^a.
//!
//! Every point is classified on its own by the certified crossing count of
//! [`super::certify`] (N(0) plus twice the signed number of crossings below τ: exact signs
//! and ball arithmetic with escalating precision, never an interpolation from the boundary
//! curves). Its spectral abscissa — the largest real part among q's roots and −c_L, the
//! structural 0 excluded; a reported number, which decides nothing — is Newton's method
//! continued from the neighbouring point's rightmost root, accepted when the f64 crossing
//! count of the shifted q(μ − s) (stable exactly when every root of q has real part below s)
//! shows no root further right ([`abscissa_continued`]); otherwise it is bisected in s with
//! that count to a relative width of [`ABSCISSA_RELATIVE`].
//!
//! The D-subdivision boundaries are reported beside the points: the zero-root line
//! K_p^a = K_G − m g h − K_p^p (q(0) = 0 at every delay) and the imaginary-root curve
//! K_p^a(ω) = K_G + Re C(ω), K_d^a(ω) = Im C(ω)/ω with C(ω) = e^{iωτ} P(iω), sampled in ω.
//! The τ × K_d^a chart reports the delay-margin curve τ*(K_d^a) beside its points
//! ([`super::margin_curve`]), adaptively sampled over its K_d^a axis.
//!
//! Both charts are written in the delay-free region map's layout ([`crate::RegionMap`]):
//! the axes and their values, the boundaries, a summary with the same counts (and
//! `undecided_points`), then per-point arrays of rows (one row per K_d^a, one column per
//! K_p^a or τ): `verdict` with the names of [`Verdict`] as `dec stability --delay` gives
//! them ([`chart_verdict`]), `spectral_abscissa`, the delayed `unstable_root_count` and
//! `lemma1_claims_stable` (the paper's Lemma 1, which does not involve the delay).

use dec_model::{Model, MAX_DELAY};
use num_complex::Complex64;
use rayon::prelude::*;
use serde::ser::SerializeStruct;
use serde::{Serialize, Serializer};

use super::analysis::DelayError;
use super::certify::{CertifiedDecision, DelayPlant};
use super::crossing::{Classification, CrossingStructure};
use super::margin_curve::{delay_margin_curve, DelayMarginCurve};
use super::quasi::QuasiPolynomial;
use crate::predicates::{ExactDecision, ExactPlant, Sign};
use crate::region::{GridAxis, Rows};
use crate::report::Verdict;
use crate::root_count::RootCount;

/// The bisection of the spectral abscissa stops at this relative width (of 1 + |s|).
pub const ABSCISSA_RELATIVE: f64 = 1e-4;
/// The largest chart: 4,000,000 points (about 130 MB of per-point results before output).
pub const MAX_CHART_POINTS: usize = 4_000_000;
/// The imaginary-root curve is sampled at this many frequencies.
pub const MAX_BOUNDARY_SAMPLES: usize = 1000;

/// The zero-root boundary: K_p^a = K_G − m g h − K_p^p, at every K_d^a and every delay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZeroRootLine {
    /// K_p^a on the line, N·m/rad.
    pub kp: f64,
}

/// One sample of the imaginary-root curve: the gains at which ±iω is a root of q.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImaginaryRootPoint {
    /// ω, rad/s.
    pub frequency: f64,
    /// K_p^a, N·m/rad.
    pub kp: f64,
    /// K_d^a, N·m·s/rad.
    pub kd: f64,
}

/// The D-subdivision boundaries of a K_p^a × K_d^a chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelayBoundaries {
    /// q(0) = 0.
    pub zero_root: ZeroRootLine,
    /// q(±iω) = 0, sampled in ω.
    pub imaginary_root: Vec<ImaginaryRootPoint>,
}

/// Counts over a chart, with the names of the delay-free [`crate::RegionSummary`] and
/// `undecided_points`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ChartSummary {
    /// Points whose verdict is `lyapunov_stable` or `asymptotically_stable`.
    pub stable_points: usize,
    /// Points whose verdict is `unstable`.
    pub unstable_points: usize,
    /// Points where Lemma 1 (the paper's delay-free conditions) claims stability.
    pub lemma1_claims_stable_points: usize,
    /// Points where Lemma 1 claims stability and the delayed verdict is `unstable`.
    pub lemma1_counterexample_points: usize,
    /// Points with a root of q exactly on the imaginary axis (q(0) = 0, or q independent of
    /// τ with the delay-free imaginary pair), where the exact multiplicities decided.
    pub boundary_points: usize,
    /// Points the certified count could not decide within its precision cap (verdict
    /// `undecided`).
    pub undecided_points: usize,
}

/// The per-point results of a chart, row-major (the second axis is the row).
#[derive(Debug, Clone, PartialEq)]
pub struct ChartPoints {
    /// The delayed verdict per point, as `dec stability --delay` decides it
    /// ([`chart_verdict`]).
    pub verdict: Vec<Verdict>,
    /// max(spectral abscissa of q, −c_L) per point, 1/s; NaN (`null` in JSON) where the
    /// f64 crossing count found no bracket (e.g. 2⁵² or more crossings below τ).
    pub spectral_abscissa: Vec<f64>,
    /// Roots of q in the open right half-plane per point (`None`, `null` in JSON, on a
    /// boundary or when undecided), exact integers of any size.
    pub unstable_root_count: Vec<Option<RootCount>>,
    /// Whether all three of Lemma 1's inequalities hold (they do not involve τ).
    pub lemma1_claims_stable: Vec<bool>,
}

/// A K_p^a × K_d^a stability chart at delay τ.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayChart {
    /// τ, s.
    pub delay: f64,
    /// The K_p^a axis (columns).
    pub kp: GridAxis,
    /// The K_d^a axis (rows).
    pub kd: GridAxis,
    /// The boundaries.
    pub boundaries: DelayBoundaries,
    /// Counts.
    pub summary: ChartSummary,
    /// The points, row-major: index = kd_index · kp.count + kp_index.
    pub points: ChartPoints,
}

/// A τ × K_d^a stability chart at the model's K_p^a.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayRangeChart {
    /// K_p^a, N·m/rad.
    pub kp: f64,
    /// The τ axis (columns), s.
    pub delay: GridAxis,
    /// The K_d^a axis (rows).
    pub kd: GridAxis,
    /// The delay-margin curve τ*(K_d^a) over the K_d^a axis ([`delay_margin_curve`]): the
    /// edge of the stable region adjacent to τ = 0.
    pub delay_margin: DelayMarginCurve,
    /// Counts.
    pub summary: ChartSummary,
    /// The points, row-major: index = kd_index · delay.count + delay_index.
    pub points: ChartPoints,
}

impl ChartPoints {
    /// Serialises the four per-point arrays as rows of `width` points.
    fn serialize_rows<S: SerializeStruct>(&self, st: &mut S, width: usize) -> Result<(), S::Error> {
        st.serialize_field("verdict", &Rows(&self.verdict, width))?;
        st.serialize_field("spectral_abscissa", &Rows(&self.spectral_abscissa, width))?;
        st.serialize_field(
            "unstable_root_count",
            &Rows(&self.unstable_root_count, width),
        )?;
        st.serialize_field(
            "lemma1_claims_stable",
            &Rows(&self.lemma1_claims_stable, width),
        )
    }
}

/// The region map's layout (module docs): `delay`, the axes `kp` and `kd`, `kp_values`,
/// `kd_values`, `boundaries`, `summary`, then the per-point rows.
impl Serialize for DelayChart {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("DelayChart", 11)?;
        st.serialize_field("delay", &self.delay)?;
        st.serialize_field("kp", &self.kp)?;
        st.serialize_field("kd", &self.kd)?;
        st.serialize_field("kp_values", &self.kp.values())?;
        st.serialize_field("kd_values", &self.kd.values())?;
        st.serialize_field("boundaries", &self.boundaries)?;
        st.serialize_field("summary", &self.summary)?;
        self.points.serialize_rows(&mut st, self.kp.count)?;
        st.end()
    }
}

/// The region map's layout with τ as the column axis: `kp` (the fixed K_p^a), the axes
/// `delay` and `kd`, `delay_values`, `kd_values`, `delay_margin`, `summary`, then the
/// per-point rows.
impl Serialize for DelayRangeChart {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("DelayRangeChart", 11)?;
        st.serialize_field("kp", &self.kp)?;
        st.serialize_field("delay", &self.delay)?;
        st.serialize_field("kd", &self.kd)?;
        st.serialize_field("delay_values", &self.delay.values())?;
        st.serialize_field("kd_values", &self.kd.values())?;
        st.serialize_field("delay_margin", &self.delay_margin)?;
        st.serialize_field("summary", &self.summary)?;
        self.points.serialize_rows(&mut st, self.delay.count)?;
        st.end()
    }
}

/// The delayed verdict at one point from its certified decision and the delay-free exact
/// decision at the same gains (the multiplicities of 0, which τ does not change), by the
/// rule of `dec stability --delay` ([`super::analyse_delayed`]): q stable, Lyapunov stable
/// when the zero eigenvalue is semisimple; a root of q in the right half-plane, unstable;
/// q(0) = 0 with no root right of the axis, unstable exactly when 0 is defective (algebraic
/// multiplicity 1 + [c_L = 0] + its multiplicity in q, geometric 4 − rank A); q independent
/// of τ with the imaginary pair, the delay-free verdict; undecided stays undecided.
pub fn chart_verdict(exact: &ExactDecision, decision: &CertifiedDecision) -> Verdict {
    match &decision.classification {
        Classification::Stable if exact.zero_semisimple() => Verdict::LyapunovStable,
        Classification::Stable | Classification::Unstable(_) => Verdict::Unstable,
        Classification::Boundary if decision.stiffness_sum != Sign::Zero => exact.verdict,
        Classification::Boundary => {
            let algebraic = 1
                + usize::from(exact.leak_rate == Sign::Zero)
                + decision.zero_root_multiplicity as usize;
            if exact.zero_geometric_multiplicity < algebraic {
                Verdict::Unstable
            } else {
                Verdict::LyapunovStable
            }
        }
        Classification::Undecided => Verdict::Undecided,
    }
}

/// One point's result: the verdict, the certified classification, the spectral abscissa
/// and Lemma 1's claim.
type PointResult = (Verdict, Classification, f64, bool);

/// Whether every root of q has real part below s.
fn below(q: &QuasiPolynomial, s: f64) -> bool {
    CrossingStructure::of(&q.shifted(-s)).classify(q.delay) == Classification::Stable
}

/// The spectral abscissa of q by bisection on the shifted crossing count, starting from a
/// guess (a neighbour's value); `None` if no bracket is found in range.
pub fn abscissa_by_count(q: &QuasiPolynomial, guess: f64) -> Option<f64> {
    let mut step = 0.05 * (1.0 + guess.abs());
    let (mut lo, mut hi);
    if below(q, guess) {
        hi = guess;
        lo = guess - step;
        let mut tries = 0;
        while below(q, lo) {
            hi = lo;
            step *= 2.0;
            lo -= step;
            tries += 1;
            // e^{sτ} in the shifted q overflows beyond |s| τ ≈ 700.
            if tries > 60 || (lo * q.delay).abs() > 600.0 {
                return None;
            }
        }
    } else {
        lo = guess;
        hi = guess + step;
        let mut tries = 0;
        while !below(q, hi) {
            lo = hi;
            step *= 2.0;
            hi += step;
            tries += 1;
            if tries > 60 || (hi * q.delay).abs() > 600.0 {
                return None;
            }
        }
    }
    while hi - lo > ABSCISSA_RELATIVE * (1.0 + hi.abs()) {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(q, mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

fn check_grid(a: &GridAxis, b: &GridAxis) -> Result<(), DelayError> {
    let points = a.count.saturating_mul(b.count);
    if points > MAX_CHART_POINTS {
        return Err(DelayError::Design(format!(
            "the grid has {points} points, more than the limit of {MAX_CHART_POINTS} for a \
             delayed chart"
        )));
    }
    Ok(())
}

/// The spectral abscissa of q and its rightmost root, continued from a neighbour's
/// rightmost root `start`: Newton's method on q from `start`, accepted when the crossing count
/// of the shifted q shows no root right of Re λ + δ, δ = ½ [`ABSCISSA_RELATIVE`] (1 + |Re λ|)
/// (λ is a root, so the abscissa lies in [Re λ, Re λ + δ]). Otherwise (no start, no
/// convergence, or another root is rightmost) [`abscissa_by_count`] from `guess`, and the
/// rightmost root is then found by Newton from the shifted q's axis crossings (a root on the
/// line Re λ = α lies at α + iω with ω a crossing frequency of q(μ + α), or ω = 0).
pub fn abscissa_continued(
    q: &QuasiPolynomial,
    start: Option<Complex64>,
    guess: f64,
) -> (Option<f64>, Option<Complex64>) {
    let converged = |z: Complex64| newton_root(q, z);
    if let Some(root) = start.and_then(converged) {
        let delta = 0.5 * ABSCISSA_RELATIVE * (1.0 + root.re.abs());
        if below(q, root.re + delta) {
            return (Some(root.re), Some(root));
        }
    }
    let Some(abscissa) = abscissa_by_count(q, guess) else {
        return (None, None);
    };
    let width = ABSCISSA_RELATIVE * (1.0 + abscissa.abs());
    let on_line = CrossingStructure::of(&q.shifted(-abscissa));
    let root = std::iter::once(0.0)
        .chain(on_line.branches.iter().flatten().map(|b| b.frequency))
        .filter_map(|w| converged(Complex64::new(abscissa, w)))
        .filter(|z| (z.re - abscissa).abs() <= 2.0 * width)
        .max_by(|a, b| a.re.total_cmp(&b.re));
    (Some(abscissa), root)
}

/// Newton's method on q from `start` (at most 30 steps, stopping at a step below 4 ulp of
/// |λ|; squared norms in the loop, which is the chart's inner loop), the root with Im ≥ 0
/// when |q(λ)| is below 1e-10 of the sum of its terms' magnitudes.
fn newton_root(q: &QuasiPolynomial, start: Complex64) -> Option<Complex64> {
    let mut z = start;
    let tolerance = 16.0 * f64::EPSILON * f64::EPSILON;
    for _ in 0..30 {
        let (value, slope) = q.value_and_derivative(z);
        let step = value / slope;
        if !(step.re.is_finite() && step.im.is_finite()) {
            return None;
        }
        z -= step;
        if step.norm_sqr() <= tolerance * z.norm_sqr() {
            break;
        }
    }
    let residual = q.value(z).norm() / q.scale(z);
    (residual < 1e-10 && z.re.is_finite() && z.im.is_finite())
        .then(|| Complex64::new(z.re, z.im.abs()))
}

/// Classifies one row of points, each q from `at(i)` with its gains (K_p^a, K_d^a),
/// continuing the rightmost root along the row ([`abscissa_continued`]).
fn row(
    count: usize,
    leak: f64,
    plants: (&DelayPlant, &ExactPlant),
    at: impl Fn(usize) -> (QuasiPolynomial, f64, f64),
) -> Vec<PointResult> {
    let (plant, exact) = plants;
    let mut guess = 0.0;
    let mut root = None;
    (0..count)
        .map(|i| {
            let (q, kp, kd) = at(i);
            let decision = plant.decide(kp, kd, q.delay);
            let delay_free = exact.decide(kp, kd);
            let verdict = chart_verdict(&delay_free, &decision);
            let (abscissa, next) = abscissa_continued(&q, root, guess);
            root = next;
            let abscissa = abscissa.unwrap_or(f64::NAN);
            if abscissa.is_finite() {
                guess = abscissa;
            }
            // No bracket (NaN) stays NaN (`null` in JSON): max would turn it into −c_L.
            (
                verdict,
                decision.classification,
                if abscissa.is_nan() {
                    abscissa
                } else {
                    abscissa.max(-leak)
                },
                delay_free.lemma1_holds(),
            )
        })
        .collect()
}

fn assemble(rows: Vec<Vec<PointResult>>) -> (ChartSummary, ChartPoints) {
    let flat: Vec<PointResult> = rows.into_iter().flatten().collect();
    let mut summary = ChartSummary {
        stable_points: 0,
        unstable_points: 0,
        lemma1_claims_stable_points: 0,
        lemma1_counterexample_points: 0,
        boundary_points: 0,
        undecided_points: 0,
    };
    for (verdict, class, _, lemma1) in &flat {
        match verdict {
            Verdict::LyapunovStable | Verdict::AsymptoticallyStable => summary.stable_points += 1,
            Verdict::Unstable => summary.unstable_points += 1,
            Verdict::Undecided => summary.undecided_points += 1,
        }
        summary.boundary_points += usize::from(*class == Classification::Boundary);
        summary.lemma1_claims_stable_points += usize::from(*lemma1);
        summary.lemma1_counterexample_points +=
            usize::from(*lemma1 && *verdict == Verdict::Unstable);
    }
    let points = ChartPoints {
        verdict: flat.iter().map(|p| p.0).collect(),
        spectral_abscissa: flat.iter().map(|p| p.2).collect(),
        unstable_root_count: flat.iter().map(|p| p.1.unstable_count()).collect(),
        lemma1_claims_stable: flat.iter().map(|p| p.3).collect(),
    };
    (summary, points)
}

/// The D-subdivision boundaries of the K_p^a × K_d^a plane at the model's delay, the
/// imaginary-root curve sampled at `samples` frequencies up to where it leaves a box of
/// the given gain magnitudes.
pub fn delay_boundaries(
    model: &Model,
    kp_extent: f64,
    kd_extent: f64,
    samples: usize,
) -> DelayBoundaries {
    let q = QuasiPolynomial::of(model);
    let kg = model.gravity_compensation_gain();
    let j = q.inertia;
    let top = 2.0
        * ((kp_extent.abs() + q.undelayed_stiffness.abs()) / j)
            .sqrt()
            .max(kd_extent.abs() / j)
        + 1.0;
    let imaginary_root = (1..=samples)
        .filter_map(|i| {
            let w = top * i as f64 / samples as f64;
            let s = Complex64::new(0.0, w);
            let c = (s * q.delay).exp() * q.undelayed(s);
            let point = ImaginaryRootPoint {
                frequency: w,
                kp: kg + c.re,
                kd: c.im / w,
            };
            (point.kp.is_finite() && point.kd.is_finite()).then_some(point)
        })
        .collect();
    DelayBoundaries {
        zero_root: ZeroRootLine {
            kp: kg - q.undelayed_stiffness,
        },
        imaginary_root,
    }
}

/// The K_p^a × K_d^a chart at the model's delay (module docs). Rayon over rows.
pub fn scan_delay_region(
    model: &Model,
    kp: GridAxis,
    kd: GridAxis,
) -> Result<DelayChart, DelayError> {
    scan_delay_region_with_cancel(model, kp, kd, &dec_model::cancel::Cancel::never())
}

/// [`scan_delay_region`], stopped by `cancel`: each row of K_d^a calls
/// [`dec_model::cancel::Cancel::check`] before its cells are decided (so
/// `cancel.units_done()` counts the rows done), and once the token is cancelled the rows
/// not yet begun are skipped and the chart is [`DelayError::Cancelled`]. With a token never
/// cancelled the chart is [`scan_delay_region`]'s.
pub fn scan_delay_region_with_cancel(
    model: &Model,
    kp: GridAxis,
    kd: GridAxis,
    cancel: &dec_model::cancel::Cancel,
) -> Result<DelayChart, DelayError> {
    check_grid(&kp, &kd)?;
    let base = QuasiPolynomial::of(model);
    if !base.is_finite() {
        return Err(DelayError::NonFinite);
    }
    let kg = model.gravity_compensation_gain();
    let leak = model.params().sensory.leak_rate;
    let exact = ExactPlant::of(model);
    let plant = DelayPlant::new(exact.clone());
    let rows: Vec<Vec<PointResult>> = (0..kd.count)
        .into_par_iter()
        .map(|r| {
            cancel.check()?;
            let d = kd.value(r);
            Ok(row(kp.count, leak, (&plant, &exact), |c| {
                let p = kp.value(c);
                (base.with_gains(p, d, kg), p, d)
            }))
        })
        .collect::<Result<_, dec_model::cancel::Cancelled>>()?;
    let (summary, points) = assemble(rows);
    let extent_p = kp.min.abs().max(kp.max.abs());
    let extent_d = kd.min.abs().max(kd.max.abs());
    Ok(DelayChart {
        delay: base.delay,
        kp,
        kd,
        boundaries: delay_boundaries(model, extent_p, extent_d, MAX_BOUNDARY_SAMPLES),
        summary,
        points,
    })
}

/// The τ × K_d^a chart at the model's K_p^a. The delay axis must lie in [0, MAX_DELAY].
pub fn delay_range_chart(
    model: &Model,
    delay: GridAxis,
    kd: GridAxis,
) -> Result<DelayRangeChart, DelayError> {
    check_grid(&delay, &kd)?;
    if delay.min < 0.0 || delay.max > MAX_DELAY {
        return Err(DelayError::Design(format!(
            "--delay-range: delays must lie in [0, {MAX_DELAY}] s, got {}:{}",
            delay.min, delay.max
        )));
    }
    let base = QuasiPolynomial::of(model);
    if !base.is_finite() {
        return Err(DelayError::NonFinite);
    }
    let leak = model.params().sensory.leak_rate;
    let kg = model.gravity_compensation_gain();
    let kp = model.params().controller.kp;
    let exact = ExactPlant::of(model);
    let plant = DelayPlant::new(exact.clone());
    let rows: Vec<Vec<PointResult>> = (0..kd.count)
        .into_par_iter()
        .map(|r| {
            let d = kd.value(r);
            let q = base.with_gains(kp, d, kg);
            row(delay.count, leak, (&plant, &exact), |c| {
                (q.with_delay(delay.value(c)), kp, d)
            })
        })
        .collect();
    let (summary, points) = assemble(rows);
    Ok(DelayRangeChart {
        kp,
        delay_margin: delay_margin_curve(model, kd.min, kd.max, delay.max),
        delay,
        kd,
        summary,
        points,
    })
}
