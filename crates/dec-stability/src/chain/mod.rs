//! The stability report of an N-link chain (`dec stability --params chain.json`), per
//! dead-band regime of the upper modules (`docs/multilink.md`).
//!
//! Each regime is a linear delayed system ([`crate::delay_system`]): inside (every upper
//! dead band closed, c = 0) and outside (open, c = 1). Per regime the report lists the six
//! rightmost roots (collocation and Newton, with residuals), the structural modes −c_L,k by
//! name, the certified unstable-root count (argument principle with rigorous bounds) and the
//! regime's verdict, decided by that count and the exact structural modes. It adds the delay
//! margin per regime, the range of the upper modules' dead-band gain c ∈ [0, 1] for which
//! the linear loop is stable, and for N = 2 the circle criterion for the hip's dead zone
//! (a sufficient condition for global stability). The combined verdict:
//! `stable` (both regimes), `locally_stable` (inside only: small sway stable, large motions
//! not), `locally_unstable` (outside only: the upright is unstable but large motions are
//! damped, a limit cycle is to be expected), `unstable` (neither), and `undecided` when a
//! regime's count cannot be certified or a regime is on the boundary.

#[cfg(test)]
mod budget_tests;
mod design;
mod global;
mod region;
mod steady_state;
#[cfg(test)]
mod tests;

use dec_model::chain::{Chain, ChainError, Regime};
use serde::Serialize;

use crate::delay_system::{
    certified_count, certified_count_indented_within, certified_count_within,
    certified_verdict_count, default_system_nodes, delay_margin, rightmost_roots, CertifiedCount,
    CountFailure, CountLimits, DelaySystem, StructuralMode, SystemError, SystemMargin,
};
pub use design::{
    bounds_from_texts, design_fastest, float_decay, ChainDesign, ChainDesignError, DesignBounds,
    DesignOptions, DesignRegimes, ModuleBounds, ModuleGains, RegimeDecay, SearchReport,
};
pub use global::{circle_criterion, compensation_range, CircleCriterion, CompensationRange};
use global::{circle_criterion_of, compensation_range_of};
pub use region::{
    scan_chain_region, scan_chain_region_with, scan_chain_region_with_cancel, ChainRegion,
    ChainRegionCounting, ChainRegionError, ChainRegionOptions, ChainRegionSummary, UndecidedCell,
    MAX_CHAIN_CELLS, MAX_CHAIN_REGION_PIECES,
};
pub use steady_state::{require_chain_periodic_steady_state, ChainSteadyStateError};

/// The number of rightmost roots listed per regime.
pub const CHAIN_ROOTS: usize = 6;

/// A regime's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RegimeVerdict {
    /// Every root has negative real part (certified).
    Stable,
    /// A root has positive real part (certified).
    Unstable,
    /// No root in the right half-plane, and a structural mode at 0 (a leak c_L,k = 0) or an
    /// exact simple root at 0.
    Boundary,
    /// The count could not be certified (the reason says why).
    Undecided,
}

/// The combined verdict of the two regimes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChainVerdict {
    /// Both regimes stable.
    Stable,
    /// Inside stable, outside unstable: small sway is stable, large motions are not.
    LocallyStable,
    /// Inside unstable, outside stable: the upright is unstable but large motions are
    /// damped; a limit cycle is to be expected.
    LocallyUnstable,
    /// Both regimes unstable.
    Unstable,
    /// A regime undecided or on the boundary.
    Undecided,
}

impl ChainVerdict {
    /// The name as serialised (`locally_stable`).
    pub fn as_str(self) -> &'static str {
        match self {
            ChainVerdict::Stable => "stable",
            ChainVerdict::LocallyStable => "locally_stable",
            ChainVerdict::LocallyUnstable => "locally_unstable",
            ChainVerdict::Unstable => "unstable",
            ChainVerdict::Undecided => "undecided",
        }
    }
}

impl RegimeVerdict {
    /// The name as serialised (`boundary`).
    pub fn as_str(self) -> &'static str {
        match self {
            RegimeVerdict::Stable => "stable",
            RegimeVerdict::Unstable => "unstable",
            RegimeVerdict::Boundary => "boundary",
            RegimeVerdict::Undecided => "undecided",
        }
    }
}

/// A root as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainRoot {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
    /// 1/(‖Δ‖∞‖Δ⁻¹‖∞) at the root (0 for a structural mode, exact).
    pub residual: f64,
    /// For a structural mode, what it is (`leak of module hip`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structural: Option<String>,
}

/// One regime's analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegimeReport {
    /// The upper modules' dead-band gain c (0 inside, 1 outside).
    pub compensation: f64,
    /// The rightmost roots (conjugates listed separately), largest real part first.
    pub rightmost_roots: Vec<ChainRoot>,
    /// The structural modes −c_L,k: exact roots of decoupled support estimates.
    pub structural_modes: Vec<StructuralMode>,
    /// Roots in the open right half-plane, certified (`null` when undecided).
    pub unstable_root_count: Option<u64>,
    /// The verdict, from the certified count and the structural modes.
    pub verdict: RegimeVerdict,
    /// Why, in one sentence.
    pub verdict_reason: String,
    /// Collocation intervals N (0 without delay).
    pub collocation_nodes: usize,
    /// Contour pieces the count certified.
    pub contour_pieces: usize,
}

/// The regimes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Regimes {
    /// Every upper dead band closed (c = 0).
    pub inside: RegimeReport,
    /// Every upper dead band open (c = 1).
    pub outside: RegimeReport,
}

/// The delay margins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelayMargins {
    /// Inside: the first crossing as the common delay grows from 0 (`null` if none below 10 s
    /// or unstable without delay).
    pub inside: Option<SystemMargin>,
    /// Outside, likewise.
    pub outside: Option<SystemMargin>,
    /// What the margins mean here.
    pub note: String,
}

/// The chain's stability report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainReport {
    /// The segments, from the feet up.
    pub segments: Vec<String>,
    /// The joints (one module each).
    pub joints: Vec<String>,
    /// τ_k of each module, s.
    pub delays: Vec<f64>,
    /// Per regime.
    pub regimes: Regimes,
    /// The delay margin per regime.
    pub delay_margin: DelayMargins,
    /// The c ∈ [0, 1] for which the linear loop is stable.
    pub compensation_range: CompensationRange,
    /// For N = 2, the circle criterion for the upper dead zone (`null` otherwise).
    pub global_stability: Option<CircleCriterion>,
    /// The combined verdict.
    pub verdict: ChainVerdict,
    /// Why.
    pub verdict_reason: String,
    /// The methods.
    pub method: String,
    /// Things to know.
    pub warnings: Vec<String>,
}

/// Why a chain report could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainReportError {
    /// The parameters were refused.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The system was refused.
    #[error(transparent)]
    System(#[from] SystemError),
    /// The eigenvalue solver failed on the collocation matrix.
    #[error("the eigenvalue solver failed on the collocation matrix of the {0} regime")]
    Collocation(&'static str),
}

impl ChainReportError {
    /// Whether the error comes from the parameters (bad input).
    pub fn is_input_error(&self) -> bool {
        !matches!(self, ChainReportError::Collocation(_))
    }
}

const METHOD: &str = "Each regime is x'(t) = A0 x(t) + sum_d A_d x(t - tau_d), x = (phi, phi', \
sigma_hat), built in exact rationals and enclosed in f64 (docs/multilink.md). Structural modes: \
support estimates decoupled exactly (rows zero off the diagonal), roots -c_L,k. Rightmost roots: \
Breda-Maset-Vermiglio collocation of the infinitesimal generator at Chebyshev points, eigenvalues \
by faer, Newton on det(lambda I - A0 - sum A_d exp(-lambda tau_d)). Unstable root count: the \
argument principle on the rectangle [0, R] x [-R, R], R > ||A0|| + sum ||A_d|| (every root with \
Re >= 0 lies inside), each contour piece certified by a rigorous bound on the inverse of the \
characteristic matrix (det cannot wind unseen); it decides the regime's verdict. Delay margin: \
|mu| = 1 for the eigenvalues of K (i w I - A0)^-1 P, A1 = P K (floating point, reports). \
Compensation range: for N = 2 certified over whole intervals (a root crosses the axis only \
where the dead zone's loop g(iw) = 1/c, enclosed on every piece of the frequency axis; one \
certified count per gap between such c), otherwise certified counts at c = 0, 0.1, ..., 1, \
boundaries bisected. Global \
stability (N = 2): the circle criterion for the dead zone (sector [0, 1]) round the inside loop \
G = -r^T Delta_in^-1 (b_0 + e^(-lambda tau) b_1) (the dead zone's output enters the estimate and \
the module's delayed torque), Re(1 + G) > 0 certified on every piece of the frequency axis and \
bounded beyond it (a sufficient condition).";

fn regime_name(regime: Regime) -> &'static str {
    match regime {
        Regime::Inside => "inside",
        Regime::Outside => "outside",
    }
}

/// One regime's report of the system at dead-band gain `c`.
pub fn analyse_regime(
    chain: &Chain,
    compensation: f64,
    label: &'static str,
) -> Result<RegimeReport, ChainReportError> {
    let system = DelaySystem::of_chain(chain, compensation)?;
    regime_of(&system, compensation, label)
}

/// One regime's report of an already built `system` (the chain's at dead-band gain
/// `compensation`), so that [`analyse_chain`] builds each exact system once.
fn regime_of(
    system: &DelaySystem,
    compensation: f64,
    label: &'static str,
) -> Result<RegimeReport, ChainReportError> {
    let (deflated, modes) = system.deflate();
    let nodes = if deflated.terms().is_empty() {
        0
    } else {
        default_system_nodes(&deflated)
    };
    let roots = rightmost_roots(&deflated, nodes, CHAIN_ROOTS)
        .ok_or(ChainReportError::Collocation(label))?;
    let mut listed: Vec<ChainRoot> = roots
        .iter()
        .map(|r| ChainRoot {
            re: r.re,
            im: r.im,
            residual: r.residual,
            structural: None,
        })
        .collect();
    for m in &modes {
        let module = m
            .state
            .strip_prefix("support_estimate[")
            .and_then(|s| s.strip_suffix(']'))
            .unwrap_or(&m.state);
        listed.push(ChainRoot {
            re: m.value,
            im: 0.0,
            residual: 0.0,
            structural: Some(format!("leak of module {module} (-c_L, decoupled)")),
        });
    }
    listed.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    listed.truncate(CHAIN_ROOTS);

    let decision = decide(&deflated, &modes);
    let (count, verdict, reason, pieces) = (
        decision.unstable_root_count,
        decision.verdict,
        decision.reason,
        decision.pieces,
    );
    Ok(RegimeReport {
        compensation,
        rightmost_roots: listed,
        structural_modes: modes,
        unstable_root_count: count,
        verdict,
        verdict_reason: reason,
        collocation_nodes: nodes,
        contour_pieces: pieces,
    })
}

/// A regime's certified decision without its roots: the count and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct RegimeDecision {
    /// Roots in the open right half-plane, certified (`None` when undecided); a lower bound
    /// when `count_is_lower_bound`.
    pub unstable_root_count: Option<u64>,
    /// Whether `unstable_root_count` is a certified lower bound only (a verdict-only count,
    /// [`DecideOptions::verdict_only`], stopped once it proved a root).
    pub count_is_lower_bound: bool,
    /// Whether the count stopped at its cap (per-count or shared allowance): the verdict is
    /// then `undecided`, the reason naming the cap.
    pub capped: bool,
    /// The verdict.
    pub verdict: RegimeVerdict,
    /// Why, in one sentence.
    pub reason: String,
    /// Contour pieces the count certified.
    pub pieces: usize,
}

/// How [`decide_with`] counts.
#[derive(Debug, Clone, Copy, Default)]
pub struct DecideOptions<'a> {
    /// Stop at a certified lower bound once a root of the right half-plane is proved
    /// ([`certified_verdict_count`]; a positive structural mode alone proves one): the
    /// verdict `unstable` needs no more, and the count is then marked a lower bound.
    pub verdict_only: bool,
    /// The count's caps (past them the regime is undecided, the reason naming the cap).
    pub limits: CountLimits<'a>,
}

/// The verdict of a deflated regime with its structural modes: the certified count of the
/// deflated system plus the structural modes with positive value decide; a structural mode
/// at 0 with no root in the right half-plane is the boundary; an exact root at 0 or an
/// uncertified count is undecided.
pub fn decide(deflated: &DelaySystem, modes: &[StructuralMode]) -> RegimeDecision {
    decide_with(deflated, modes, DecideOptions::default())
}

/// [`decide`] with `options`: a verdict-only count, and caps on the count's pieces.
pub fn decide_with(
    deflated: &DelaySystem,
    modes: &[StructuralMode],
    options: DecideOptions<'_>,
) -> RegimeDecision {
    let positive_modes = modes.iter().filter(|m| m.value > 0.0).count() as u64;
    if options.verdict_only && positive_modes > 0 {
        return RegimeDecision {
            unstable_root_count: Some(positive_modes),
            count_is_lower_bound: true,
            capped: false,
            verdict: RegimeVerdict::Unstable,
            reason: format!(
                "at least {positive_modes} root(s) in the right half-plane: structural mode(s) \
                 -c_L,k > 0 (exact; the other roots not counted, the verdict needs no more)"
            ),
            pieces: 0,
        };
    }
    let counted = if options.verdict_only {
        certified_verdict_count(deflated, options.limits)
    } else {
        certified_count_within(deflated, options.limits)
    };
    let capped =
        |e: &CountFailure| matches!(e, CountFailure::Budget { .. } | CountFailure::Shared { .. });
    // A certified count walks the imaginary axis down to 0 and proves det Δ ≠ 0 on it, so the
    // exact test of a zero root (rational elimination) is needed only to explain a failure.
    let mut was_capped = false;
    let (count, verdict, reason, pieces) = match counted {
        Err(e) if !capped(&e) && deflated.zero_is_root() => {
            match certified_count_indented_within(deflated, options.limits) {
                Ok(c) if c.unstable + positive_modes > 0 => {
                    let total = c.unstable + positive_modes;
                    (
                        Some(total),
                        RegimeVerdict::Unstable,
                        format!(
                        "{total} root(s) in the right half-plane (certified argument principle \
                         on {} contour pieces, indented round the exact root at lambda = 0)",
                        c.pieces
                    ),
                        c.pieces,
                    )
                }
                Ok(c) => (
                    Some(0),
                    RegimeVerdict::Boundary,
                    format!(
                        "lambda = 0 is an exact, simple root (det(A0 + sum A_d) = 0) and no root \
                     lies in the right half-plane (certified argument principle on {} contour \
                     pieces, indented round 0)",
                        c.pieces
                    ),
                    c.pieces,
                ),
                Err(why) => (
                    {
                        was_capped = capped(&why);
                        None
                    },
                    RegimeVerdict::Undecided,
                    format!(
                    "lambda = 0 is an exact root (det(A0 + sum A_d) = 0) and the count round it \
                     is not certified: {why}"
                ),
                    0,
                ),
            }
        }
        Ok(c) => return decision_of_count(&c, modes),
        Err(why) => (
            {
                was_capped = capped(&why);
                None
            },
            RegimeVerdict::Undecided,
            format!("the unstable root count is not certified: {why}"),
            0,
        ),
    };
    RegimeDecision {
        unstable_root_count: count,
        count_is_lower_bound: false,
        capped: was_capped,
        verdict,
        reason,
        pieces,
    }
}

/// The verdict from a certified count `c` of the deflated system (no exact root at 0) and
/// the structural modes: unstable if either has a root in the right half-plane, on the
/// boundary if only a structural mode sits at 0, stable otherwise.
pub(crate) fn decision_of_count(c: &CertifiedCount, modes: &[StructuralMode]) -> RegimeDecision {
    let zero_modes = modes.iter().filter(|m| m.value == 0.0).count();
    let positive_modes = modes.iter().filter(|m| m.value > 0.0).count() as u64;
    let total = c.unstable + positive_modes;
    let (verdict, reason) = if total > 0 && c.lower_bound {
        (
            RegimeVerdict::Unstable,
            format!(
                "at least {total} root(s) in the right half-plane (certified argument \
                 principle on {} contour pieces of a rectangle [0, R] x [-Y, Y] with Y < R, \
                 R = {:.6e}; the count stopped there, the verdict needs no more)",
                c.pieces, c.half_width
            ),
        )
    } else if total > 0 {
        (
            RegimeVerdict::Unstable,
            format!(
                "{total} root(s) in the right half-plane (certified argument principle \
                 on {} contour pieces)",
                c.pieces
            ),
        )
    } else if zero_modes > 0 {
        (
            RegimeVerdict::Boundary,
            format!(
                "no root in the right half-plane (certified), and {zero_modes} \
                 structural mode(s) at 0 (a leak rate c_L = 0)"
            ),
        )
    } else {
        (
            RegimeVerdict::Stable,
            format!(
                "every root has negative real part: none in the right half-plane \
                 (certified argument principle on {} contour pieces) and the structural \
                 modes -c_L,k < 0",
                c.pieces
            ),
        )
    };
    RegimeDecision {
        unstable_root_count: Some(total),
        count_is_lower_bound: c.lower_bound,
        capped: false,
        verdict,
        reason,
        pieces: c.pieces,
    }
}

/// The certified decision of the chain's system at dead-band gain `compensation` (the
/// verdict of [`analyse_regime`] without the rightmost roots).
pub fn decide_regime(chain: &Chain, compensation: f64) -> Result<RegimeDecision, ChainReportError> {
    let system = DelaySystem::of_chain(chain, compensation)?;
    let (deflated, modes) = system.deflate();
    Ok(decide(&deflated, &modes))
}

fn combined(inside: &RegimeReport, outside: &RegimeReport) -> (ChainVerdict, String) {
    combine(
        (inside.verdict, &inside.verdict_reason),
        (outside.verdict, &outside.verdict_reason),
    )
}

/// The combined verdict of the two regimes' verdicts (with their reasons, quoted when
/// undecided): the table of `docs/multilink.md`.
pub fn combine(
    inside: (RegimeVerdict, &str),
    outside: (RegimeVerdict, &str),
) -> (ChainVerdict, String) {
    use RegimeVerdict::{Stable, Unstable};
    match (inside.0, outside.0) {
        (Stable, Stable) => (
            ChainVerdict::Stable,
            "both regimes are stable: with every upper dead band closed (small sway) and open \
             (large motions)"
                .into(),
        ),
        (Stable, Unstable) => (
            ChainVerdict::LocallyStable,
            "the inside regime is stable and the outside one unstable: small sway is stable, \
             large motions are not"
                .into(),
        ),
        (Unstable, Stable) => (
            ChainVerdict::LocallyUnstable,
            "the inside regime is unstable and the outside one stable: the upright is unstable but \
             large motions are damped; a limit cycle is to be expected"
                .into(),
        ),
        (Unstable, Unstable) => (ChainVerdict::Unstable, "both regimes are unstable".into()),
        (a, b) => (
            ChainVerdict::Undecided,
            format!(
                "inside {}, outside {}: {}; {}",
                verdict_word(a),
                verdict_word(b),
                inside.1,
                outside.1
            ),
        ),
    }
}

fn verdict_word(v: RegimeVerdict) -> &'static str {
    match v {
        RegimeVerdict::Stable => "stable",
        RegimeVerdict::Unstable => "unstable",
        RegimeVerdict::Boundary => "on the boundary",
        RegimeVerdict::Undecided => "undecided",
    }
}

/// The delay margin of one regime (`None` with a reason).
fn margin_of(
    system: &DelaySystem,
    regime: Regime,
) -> Result<(Option<SystemMargin>, Option<String>), ChainReportError> {
    let name = regime_name(regime);
    let (deflated, _) = system.deflate();
    if deflated.terms().len() > 1 {
        return Ok((
            None,
            Some("the modules' delays differ: no common delay margin".into()),
        ));
    }
    // Stability without delay decides whether a margin exists: the count of the enclosure
    // of the exact A0 + Σ A_d (a sum of the f64 matrices would drop their radii).
    let free = deflated.without_delay()?;
    match certified_count(&free) {
        Ok(c) if c.unstable == 0 => {}
        Ok(c) => {
            return Ok((
                None,
                Some(format!(
                "{name}: unstable without delay ({} root(s) in the right half-plane): no margin",
                c.unstable
            )),
            ))
        }
        Err(why) => {
            return Ok((
                None,
                Some(format!(
                    "{name}: the delay-free count is not certified: {why}"
                )),
            ))
        }
    }
    if deflated.terms().is_empty() {
        return Ok((
            None,
            Some(format!("{name}: no delayed term (every delay is 0)")),
        ));
    }
    Ok((delay_margin(&deflated), None))
}

/// The chain's stability report (module docs).
///
/// ```
/// use dec_model::chain::Chain;
/// use dec_stability::chain::{analyse_chain, ChainVerdict};
///
/// let report = analyse_chain(&Chain::two_link())?;
/// assert_eq!(report.regimes.inside.rightmost_roots.len(), 6);
/// assert_ne!(report.verdict, ChainVerdict::Undecided);
/// # Ok::<(), dec_stability::chain::ChainReportError>(())
/// ```
pub fn analyse_chain(chain: &Chain) -> Result<ChainReport, ChainReportError> {
    let p = chain.params();
    // Each regime's exact system is built once (the rational build is most of a report's
    // cost) and serves its roots, count and margin, the compensation range and the circle
    // criterion.
    let exact_inside = chain.exact_system(Regime::Inside.compensation())?;
    let exact_outside = chain.exact_system(Regime::Outside.compensation())?;
    let names = chain.state_names();
    let system_inside = DelaySystem::of_exact(&exact_inside, names.clone());
    let system_outside = DelaySystem::of_exact(&exact_outside, names.clone());
    let inside = regime_of(&system_inside, Regime::Inside.compensation(), "inside")?;
    let outside = regime_of(&system_outside, Regime::Outside.compensation(), "outside")?;
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    let (m_in, why_in) = margin_of(&system_inside, Regime::Inside)?;
    let (m_out, why_out) = margin_of(&system_outside, Regime::Outside)?;
    notes.extend(why_in);
    notes.extend(why_out);
    let note = if notes.is_empty() {
        "the smallest common delay at which a root reaches the imaginary axis (null: none below \
         10 s)"
            .to_string()
    } else {
        notes.join("; ")
    };
    let range = compensation_range_of(&exact_inside, &exact_outside, names);
    let global = if p.len() == 2 {
        Some(circle_criterion_of(
            &exact_inside,
            &exact_outside,
            &system_inside,
            inside.verdict == RegimeVerdict::Stable,
        ))
    } else {
        warnings.push("global_stability: the circle criterion is given for N = 2 only".to_string());
        None
    };
    for (name, r) in [("inside", &inside), ("outside", &outside)] {
        if let Some(n) = r.unstable_root_count {
            let listed = r.rightmost_roots.iter().filter(|z| z.re > 0.0).count() as u64;
            if listed < n.min(CHAIN_ROOTS as u64) {
                warnings.push(format!(
                    "{name}: the rightmost roots show {listed} in the right half-plane, the \
                     certified count {n}"
                ));
            }
        }
    }
    let (verdict, verdict_reason) = combined(&inside, &outside);
    Ok(ChainReport {
        segments: p.segments.iter().map(|s| s.name.clone()).collect(),
        joints: p.joints.iter().map(|j| j.name.clone()).collect(),
        delays: (0..p.len()).map(|k| p.joint_delay(k)).collect(),
        regimes: Regimes { inside, outside },
        delay_margin: DelayMargins {
            inside: m_in,
            outside: m_out,
            note,
        },
        compensation_range: range,
        global_stability: global,
        verdict,
        verdict_reason,
        method: METHOD.to_string(),
        warnings,
    })
}
