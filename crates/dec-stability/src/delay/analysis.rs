//! `delay_analysis`: the report on q at the model's delay and over τ ∈ [0, 10] s.

use dec_model::Model;
use num_complex::Complex64;
use serde::Serialize;
use thiserror::Error;

use super::certify::{CertifiedDecision, DelayPlant};
use super::collocation::{default_nodes, rightmost_roots};
use super::count::certified_unstable_count;
use super::crossing::{Classification, CrossingStructure, Direction};
use super::quasi::QuasiPolynomial;
use crate::error::StabilityError;
use crate::predicates::Sign;
use crate::report::{analyse, StabilityReport, Verdict};
use crate::root_count::RootCount;

/// The crossings and stability intervals are listed for τ up to this delay, s.
pub const CROSSING_HORIZON: f64 = 10.0;
/// At most this many crossings are listed.
pub const MAX_CROSSINGS: usize = 50;
/// The number of rightmost roots reported.
pub const RIGHTMOST_ROOTS: usize = 6;
/// At most this many crossings are walked to find the stability intervals.
const MAX_WALK: usize = 1_000_000;

/// Why the delay analysis could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DelayError {
    /// The delay-free analysis failed.
    #[error(transparent)]
    Stability(#[from] StabilityError),
    /// q's coefficients are not finite.
    #[error("the coefficients of q are not finite: the parameters overflow f64")]
    NonFinite,
    /// faer's eigenvalue solver failed on the collocated generator.
    #[error("the eigenvalue solver failed on the collocation matrix")]
    CollocationFailed,
    /// A design request cannot be met.
    #[error("{0}")]
    Design(String),
    /// The caller's cancellation token stopped the computation
    /// ([`crate::delay::scan_delay_region_with_cancel`]).
    #[error(transparent)]
    Cancelled(#[from] dec_model::cancel::Cancelled),
}

impl DelayError {
    /// Whether the error comes from the parameters or the request (bad input).
    pub fn is_input_error(&self) -> bool {
        match self {
            DelayError::Stability(e) => e.is_input_error(),
            DelayError::NonFinite | DelayError::Design(_) => true,
            DelayError::CollocationFailed | DelayError::Cancelled(_) => false,
        }
    }
}

/// The delay margin: the smallest τ ≥ 0 at which a root of q reaches the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Margin {
    /// τ*, s.
    pub delay: f64,
    /// ω* of the root i ω* on the axis, rad/s.
    pub frequency: f64,
}

/// One crossing of a root pair ±iω through the imaginary axis at delay τ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossing {
    /// τ, s.
    pub delay: f64,
    /// ω, rad/s.
    pub frequency: f64,
    /// Which way the pair moves as τ grows.
    pub direction: Direction,
}

/// A root of q.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Root {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
}

impl From<Complex64> for Root {
    fn from(z: Complex64) -> Self {
        Self { re: z.re, im: z.im }
    }
}

/// The delayed system's analysis (the `delay_analysis` key of `dec stability`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelayAnalysis {
    /// τ, the feedback delay analysed, s.
    pub delay: f64,
    /// The delay margin, `null` when q is unstable at τ = 0 or no root ever crosses.
    pub margin: Option<Margin>,
    /// What the margin means here, in one sentence.
    pub margin_note: String,
    /// The imaginary-axis crossings with τ ≤ 10 s (the first 50), in increasing τ.
    pub crossings: Vec<Crossing>,
    /// The τ intervals in [0, 10] s on which every root of q has negative real part.
    pub stability_intervals: Vec<[f64; 2]>,
    /// The 6 rightmost roots of q at τ (conjugates listed separately), largest real part first.
    pub rightmost_roots: Vec<Root>,
    /// The largest relative residual |q(λ)| / (Σ |terms|) of the reported roots.
    pub root_residual: f64,
    /// Collocation intervals N used (0 at τ = 0, where q is a quadratic).
    pub collocation_nodes: usize,
    /// Roots of q in the open right half-plane at τ by Stépán's formula (f64 signs with
    /// error bounds: it reports and checks `crossing_count`, it decides nothing); `null`
    /// when a root lies on the imaginary axis within rounding.
    pub unstable_root_count: Option<RootCount>,
    /// The same number by the certified crossing count N(0) + 2(#destabilising −
    /// #stabilising crossings below τ): exact signs and ball arithmetic (`docs/delay.md`);
    /// the verdict at τ is decided by it. With q(0) = 0 it counts the other roots (the real
    /// root through 0 included, `docs/delay.md`). `null` when q does not depend on τ and
    /// has the delay-free imaginary pair, or when the count is undecided. An exact integer
    /// of any size (a JSON integer with every digit: 6 673 163 232 at K_d^a = −10¹³, τ = 0.15 s).
    pub crossing_count: Option<RootCount>,
    /// The methods, in one paragraph.
    pub method: String,
    /// Disagreements between the three routes, or other things to know.
    pub warnings: Vec<String>,
}

const METHOD: &str =
    "det(lambda I - A0 - A1 exp(-lambda tau)) = lambda (lambda + c_L) q(lambda) / J_B; \
the modes 0 and -c_L do not depend on tau. Crossings: |P(i w)| = |G(i w)| is a quadratic in w^2 \
(Cooke and van den Driessche 1986), directions from the sign of its derivative. Rightmost roots: \
spectral collocation of the solution operator's infinitesimal generator at Chebyshev points \
(Breda, Maset and Vermiglio 2005), eigenvalues by faer, with the continuation of the delay-free \
roots and the far chain lambda tau = Log(G/P) + 2 pi i k for small tau, each refined by Newton's \
method on q. Unstable root count (an independent check, not a decision): Stepan's formula \
(argument principle on the imaginary axis) with f64 error bounds on the signs at the zeros of \
Re q(i w). Verdict: the crossing count decided exactly (signs of q(0) \
and of the rational coefficients of the quadratic in w^2) and, for the number of crossings \
below tau, in ball arithmetic (f64, then 128 to 4096 bits until the enclosure excludes every \
integer).";

/// The delay analysis of q at the model's delay.
///
/// ```
/// use dec_model::Model;
/// use dec_stability::delay::analyse_delay;
///
/// let analysis = analyse_delay(&Model::human())?;
/// let margin = analysis.margin.expect("the human preset is stable at tau = 0");
/// assert!((margin.delay - 0.108237).abs() < 1e-6);
/// assert!((margin.frequency - 12.4454).abs() < 1e-4);
/// # Ok::<(), dec_stability::delay::DelayError>(())
/// ```
pub fn analyse_delay(model: &Model) -> Result<DelayAnalysis, DelayError> {
    analyse_delay_certified(model).map(|(a, _)| a)
}

/// [`analyse_delay`] and the certified decision its `crossing_count` comes from.
pub(crate) fn analyse_delay_certified(
    model: &Model,
) -> Result<(DelayAnalysis, CertifiedDecision), DelayError> {
    let q = QuasiPolynomial::of(model);
    if !q.is_finite() {
        return Err(DelayError::NonFinite);
    }
    let tau = q.delay;
    let structure = CrossingStructure::of(&q);
    let mut warnings = Vec::new();

    let crossings: Vec<Crossing> = structure
        .crossings(CROSSING_HORIZON, MAX_CROSSINGS)
        .into_iter()
        .map(|(delay, b)| Crossing {
            delay,
            frequency: b.frequency,
            direction: b.direction,
        })
        .collect();

    let (margin, margin_note) = margin_of(&structure);
    let (stability_intervals, walked_to) = intervals(&structure);
    if walked_to < CROSSING_HORIZON {
        warnings.push(format!(
            "the stability intervals are complete up to tau = {walked_to:e} s only (more than \
             {MAX_WALK} crossings)"
        ));
    }

    let (roots, nodes) = if tau == 0.0 {
        (delay_free_roots(&q), 0)
    } else {
        let n = default_nodes(&q);
        let found = rightmost_roots(&q, n, RIGHTMOST_ROOTS).ok_or(DelayError::CollocationFailed)?;
        (
            found
                .iter()
                .map(|r| (r.value, r.residual))
                .collect::<Vec<_>>(),
            n,
        )
    };
    let root_residual = roots.iter().map(|r| r.1).fold(0.0, f64::max);

    let certified = certified_unstable_count(&q);
    let unstable_root_count = certified.ok().map(RootCount::from);
    let (kp, kd) = (model.params().controller.kp, model.params().controller.kd);
    let decision = DelayPlant::of(model).decide(kp, kd, tau);
    let crossing_count = decision.right_half_plane_roots();
    if let Some(why) = &decision.undecided_reason {
        warnings.push(format!("the certified crossing count is undecided: {why}"));
    }
    let floating = structure.classify(tau).unstable_count();
    if let Some(f) = floating.as_ref().filter(|_| floating != crossing_count) {
        let certified = crossing_count
            .as_ref()
            .map_or("undecided".to_string(), |n| n.to_string());
        warnings.push(format!(
            "the floating-point crossing count ({f}) differs from the certified one \
             ({certified}): the delay is within rounding of a crossing"
        ));
    }
    if let Err(why) = certified {
        warnings.push(format!("the unstable root count is not certified: {why}"));
    }
    if let (Some(a), Some(b)) = (&unstable_root_count, &crossing_count) {
        if a != b {
            warnings.push(format!(
                "Stepan's count ({a}) and the crossing count ({b}) disagree"
            ));
        }
    }
    if let Some(n) = &unstable_root_count {
        let from_roots = roots.iter().filter(|r| r.0.re > 0.0).count();
        let expected = n
            .to_u64()
            .and_then(|n| usize::try_from(n).ok())
            .map_or(roots.len(), |n| n.min(roots.len()));
        if from_roots != expected {
            warnings.push(format!(
                "the rightmost roots show {from_roots} in the right half-plane, the certified \
                 count {n}"
            ));
        }
    }

    let analysis = DelayAnalysis {
        delay: tau,
        margin,
        margin_note,
        crossings,
        stability_intervals,
        rightmost_roots: roots.iter().map(|r| Root::from(r.0)).collect(),
        root_residual,
        collocation_nodes: nodes,
        unstable_root_count,
        crossing_count,
        method: METHOD.to_string(),
        warnings,
    };
    Ok((analysis, decision))
}

/// The two roots of the delay-free quadratic, largest real part first, residual 0 (closed form).
fn delay_free_roots(q: &QuasiPolynomial) -> Vec<(Complex64, f64)> {
    let [a, b, c] = q.delay_free_coefficients();
    let (p, r) = (b / a, c / a);
    let disc = p * p / 4.0 - r;
    let mut out = if disc >= 0.0 {
        let big = -p / 2.0 - (p / 2.0).signum() * disc.sqrt();
        let small = if big == 0.0 { 0.0 } else { r / big };
        vec![Complex64::new(big, 0.0), Complex64::new(small, 0.0)]
    } else {
        let im = (-disc).sqrt();
        vec![Complex64::new(-p / 2.0, im), Complex64::new(-p / 2.0, -im)]
    };
    out.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    out.into_iter()
        .map(|z| (z, q.value(z).norm() / q.scale(z)))
        .collect()
}

/// The delay margin of a crossing structure and the note saying what it means.
pub(crate) fn margin_of(s: &CrossingStructure) -> (Option<Margin>, String) {
    if s.zero_root {
        return (
            None,
            "q(0) = 0: lambda = 0 is a root of q at every delay (K_p^a = K_G - m g h - K_p^p), \
             so there is no margin"
                .to_string(),
        );
    }
    match s.delay_free_unstable {
        Some(0) => {}
        Some(n) => {
            return (
                None,
                format!(
                    "q is unstable at tau = 0 ({n} root(s) in the right half-plane): there is \
                     no delay margin"
                ),
            )
        }
        None => {
            return (
                None,
                "q has a root on the imaginary axis at tau = 0: the margin is 0".to_string(),
            )
        }
    }
    let first = s
        .branches
        .iter()
        .flatten()
        .map(|b| (b.delay(0), b))
        .min_by(|x, y| x.0.total_cmp(&y.0));
    match first {
        Some((delay, b)) => (
            Some(Margin {
                delay,
                frequency: b.frequency,
            }),
            format!(
                "the smallest delay at which a root of q reaches the imaginary axis (at \
                 +-{:.6}i rad/s)",
                b.frequency
            ),
        ),
        None => (
            None,
            "no root of q reaches the imaginary axis at any delay: stable for every delay"
                .to_string(),
        ),
    }
}

/// The stability intervals in [0, 10] s, and how far the walk got.
fn intervals(s: &CrossingStructure) -> (Vec<[f64; 2]>, f64) {
    let mut out = Vec::new();
    if s.zero_root {
        return (out, CROSSING_HORIZON);
    }
    let Some(n0) = s.delay_free_unstable else {
        return (out, CROSSING_HORIZON);
    };
    let mut n = i64::from(n0);
    let mut start = (n == 0 && !s.delay_free_imaginary_pair).then_some(0.0);
    let can_restabilise = s
        .branches
        .iter()
        .flatten()
        .any(|b| b.direction == Direction::Stabilizing);
    let walk = s.crossings(CROSSING_HORIZON, MAX_WALK);
    let complete = walk.len() < MAX_WALK;
    for (delay, b) in &walk {
        match b.direction {
            Direction::Destabilizing => {
                if n == 0 {
                    if let Some(a) = start.take() {
                        if *delay > a {
                            out.push([a, *delay]);
                        }
                    }
                }
                n += 2;
            }
            Direction::Stabilizing => {
                n -= 2;
                if n == 0 {
                    start = Some(*delay);
                }
            }
            Direction::Touching => {}
        }
        if n > 0 && !can_restabilise {
            return (out, CROSSING_HORIZON);
        }
    }
    let reached = if complete {
        CROSSING_HORIZON
    } else {
        walk.last().map_or(CROSSING_HORIZON, |w| w.0)
    };
    if n == 0 {
        if let Some(a) = start {
            out.push([a, reached]);
        }
    }
    (out, reached)
}

/// [`analyse`] with the `delay_analysis` added; when τ > 0 the verdict is the delayed
/// system's, decided by the certified crossing count: unstable when q has a root in the
/// right half-plane, otherwise the delay-free verdict on the modes 0 and −c_L (which τ does
/// not move; Δ(0) = −A, so the zero eigenvalue's geometric multiplicity is the delay-free
/// one), and `decided_by` lists the exact signs and certified enclosures it rests on.
pub fn analyse_delayed(model: &Model) -> Result<StabilityReport, DelayError> {
    let mut report = analyse(model)?;
    let (delay, decision) = analyse_delay_certified(model)?;
    if delay.delay > 0.0 {
        let tau = delay.delay;
        let p = model.params();
        let plant = DelayPlant::of(model);
        let mut decided_by = report
            .decided_by
            .iter()
            .filter(|s| s.quantity == "c_L")
            .cloned()
            .collect::<Vec<_>>();
        decided_by.extend(plant.decided_by(p.controller.kp, p.controller.kd, &decision));
        report.decided_by = decided_by;
        let (verdict, reason) = delayed_verdict(&report, &delay, &decision, tau);
        report.verdict = verdict;
        report.verdict_reason = reason;
    }
    report.delay_analysis = Some(delay);
    Ok(report)
}

fn precision_note(decision: &CertifiedDecision) -> String {
    let bits = decision
        .branches
        .iter()
        .map(|b| b.precision_bits)
        .max()
        .unwrap_or(0);
    let double_root_pair = decision.damping_sum == Sign::Zero
        && decision.stiffness_sum == Sign::Negative
        && decision.frequency_discriminant == Sign::Zero;
    match bits {
        0 if double_root_pair => "exact: the delay-free imaginary pair on a double root of \
                                  F, whose side is the sign of K_d^p (argument principle)"
            .to_string(),
        0 => "no crossing branch".to_string(),
        53 => "f64 ball arithmetic".to_string(),
        b => format!("{b}-bit ball arithmetic"),
    }
}

fn delayed_verdict(
    report: &StabilityReport,
    delay: &DelayAnalysis,
    decision: &CertifiedDecision,
    tau: f64,
) -> (Verdict, String) {
    let zero = &report.zero_eigenvalue;
    match &decision.classification {
        Classification::Stable => {
            if zero.semisimple {
                (
                    Verdict::LyapunovStable,
                    format!(
                        "at tau = {tau} s every root of q has negative real part (certified \
                         crossing count, {}); 0 is a semisimple eigenvalue (multiplicity {}) and \
                         -c_L does not depend on tau",
                        precision_note(decision),
                        zero.algebraic_multiplicity
                    ),
                )
            } else {
                (
                    Verdict::Unstable,
                    format!(
                        "at tau = {tau} s every root of q has negative real part, but the zero \
                         eigenvalue is defective"
                    ),
                )
            }
        }
        Classification::Unstable(n) => {
            let top = delay.rightmost_roots.first().map_or(String::new(), |r| {
                format!(
                    ", the rightmost at {:.6} {} {:.6}i",
                    r.re,
                    if r.im < 0.0 { "-" } else { "+" },
                    r.im.abs()
                )
            });
            (
                Verdict::Unstable,
                format!(
                    "at tau = {tau} s, {n} root(s) of q lie in the right half-plane (certified \
                     crossing count, {}){top}",
                    precision_note(decision)
                ),
            )
        }
        Classification::Boundary if decision.stiffness_sum != Sign::Zero => (
            // D = 0, S < 0 with K_p^a = K_G and K_d^a = 0: q = P does not depend on tau.
            report.verdict,
            format!(
                "at tau = {tau} s q does not depend on the delay (K_p^a = K_G, K_d^a = 0): {}",
                report.verdict_reason
            ),
        ),
        // q(0) = 0 and no root of q in the right half-plane: the zero eigenvalue has
        // algebraic multiplicity 1 + [c_L = 0] + m (lambda, lambda + c_L and q's m-fold zero)
        // and geometric multiplicity 4 - rank A (Delta(0) = -A does not depend on tau).
        Classification::Boundary => {
            let leak_zero = report
                .decided_by
                .iter()
                .any(|s| s.quantity == "c_L" && s.sign == Sign::Zero);
            let m = decision.zero_root_multiplicity as usize;
            let algebraic = 1 + usize::from(leak_zero) + m;
            let others = "q's other roots have negative real part (certified crossing count \
                          with the real root through 0)";
            if zero.geometric_multiplicity < algebraic {
                (
                    Verdict::Unstable,
                    format!(
                        "q(0) = 0 exactly (K_p^a = K_G - m g h - K_p^p): at tau = {tau} s, 0 is a \
                         {m}-fold root of q (exact derivatives) and of lambda (lambda + c_L), \
                         algebraic multiplicity {algebraic}, geometric multiplicity {} (from rank \
                         A, which tau does not change): defective; {others}",
                        zero.geometric_multiplicity
                    ),
                )
            } else {
                (
                    Verdict::LyapunovStable,
                    format!(
                        "q(0) = 0 exactly (K_p^a = K_G - m g h - K_p^p): at tau = {tau} s, 0 is a \
                         {m}-fold root of q (exact derivatives) and a semisimple eigenvalue \
                         (algebraic and geometric multiplicity {algebraic}); {others} ({})",
                        precision_note(decision)
                    ),
                )
            }
        }
        Classification::Undecided => (
            Verdict::Undecided,
            format!(
                "at tau = {tau} s the certified crossing count is undecided: {}; stability is \
                 neither established nor excluded",
                decision
                    .undecided_reason
                    .as_deref()
                    .unwrap_or("no reason recorded")
            ),
        ),
    }
}
