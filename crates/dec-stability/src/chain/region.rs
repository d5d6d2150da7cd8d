//! The stability chart of a chain over one module's gains (`dec region --params chain.json
//! --joint NAME`): a K_p,k × K_d,k grid, every other module at the file's gains.
//!
//! Per regime (inside c = 0, outside c = 1) the structural modes are deflated exactly and
//! the rest counted by the certified argument principle
//! ([`crate::delay_system::certified_count`]), as `dec stability` decides the chain
//! ([`super::analyse_chain`]); the two regime verdicts give the combined verdict of
//! `docs/multilink.md` ([`super::combine`]). Floating point decides nothing: a cell whose
//! count cannot be certified is `undecided`, with the reason listed. The chart reports no
//! spectral abscissa (the collocation per cell would cost more than the count).
//!
//! **Counted once per component.** A module's gains enter the chain through one column, so
//! a root crosses the imaginary axis only on the certified D-subdivision curves of
//! `delay_system/crossing/`: the grid edges those curves may meet are blocked, the cells
//! joined by the other edges form components with one count each, and one cell per
//! component (the most interior; up to three tried) is counted. A component whose seeds are
//! not certified, and a regime where the structure or a bound does not serve, is decided
//! cell by cell (`regime_per_cell`, the reference the tests hold the fast route to).
//!
//! **Per cell without a rational build.** The chain's matrices are affine in one module's
//! gains: A(K_p, K_d) = A(0, 0) + K_p (A(1, 0) − A(0, 0)) + K_d (A(0, 1) − A(0, 0)) exactly
//! (the torque rows are linear in the gains and M⁻¹ D does not depend on them;
//! `affine_enclosure_contains_the_exact_build` checks it in rationals). The three exact
//! builds are made once per regime ([`AffineSystem`]); a cell's enclosure is evaluated from
//! them in f64, so the certified count is about the exact system of the cell's f64 gains,
//! as in `dec stability`.
//!
//! The layout is the single-link region's: the axes and their values, a summary, then
//! per-cell arrays as rows (one row per K_d,k, one column per K_p,k).

use dec_model::cancel::{Cancel, Cancelled};
use dec_model::chain::{Chain, ChainError, ChainParams, Regime};
use rayon::prelude::*;
use serde::ser::SerializeStruct;
use serde::{Serialize, Serializer};

use super::{
    combine, decide_with, ChainReportError, ChainVerdict, DecideOptions, RegimeDecision,
    RegimeVerdict,
};
use crate::delay_system::crossing::{blocked_edges, components, Base, RankOne};
use crate::delay_system::{AffineSystem, CountLimits, DelaySystem, PieceBudget, MAX_PIECES};
use crate::region::{GridAxis, Rows};
use dec_model::chain::DelayedSystem;
use num_rational::BigRational;

/// The largest chart: 250,000 cells (each costs two certified counts, about 1 ms).
pub const MAX_CHAIN_CELLS: usize = 250_000;

/// Why a chart could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainRegionError {
    /// No joint of that name.
    #[error("no joint named `{name}`; the joints are {}", joints.join(", "))]
    UnknownJoint {
        /// The name asked for.
        name: String,
        /// The chain's joints.
        joints: Vec<String>,
    },
    /// The grid is too large.
    #[error("the grid has {cells} cells, more than the limit of {MAX_CHAIN_CELLS}")]
    TooLarge {
        /// kp.count · kd.count (saturating).
        cells: usize,
    },
    /// The chain at a corner of the grid was refused (e.g. a gain so large that a matrix
    /// entry overflows).
    #[error("at K_p = {kp}, K_d = {kd}: {source}")]
    Corner {
        /// K_p,k of the corner.
        kp: f64,
        /// K_d,k of the corner.
        kd: f64,
        /// Why.
        source: ChainError,
    },
    /// The report machinery failed.
    #[error(transparent)]
    Report(#[from] ChainReportError),
    /// The caller's [`Cancel`] token stopped the chart ([`scan_chain_region_with_cancel`]).
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
}

impl ChainRegionError {
    /// Whether the error comes from the request (bad input).
    pub fn is_input_error(&self) -> bool {
        match self {
            ChainRegionError::Report(e) => e.is_input_error(),
            ChainRegionError::Cancelled(_) => false,
            _ => true,
        }
    }
}

/// Counts over the chart, one per combined verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct ChainRegionSummary {
    /// Cells with both regimes stable.
    pub stable_points: usize,
    /// Inside stable, outside unstable.
    pub locally_stable_points: usize,
    /// Inside unstable, outside stable.
    pub locally_unstable_points: usize,
    /// Both unstable.
    pub unstable_points: usize,
    /// A regime undecided or on the boundary.
    pub undecided_points: usize,
}

/// The most certified pieces `dec region --params chain.json` lets a chart take (its
/// default `--max-pieces`): minutes of a release build at worst (docs/performance.md).
pub const MAX_CHAIN_REGION_PIECES: u64 = 100_000_000;

/// How the chart counts, and its cost caps.
///
/// Each regime gets half of `max_pieces`. Within a regime the D-subdivision's walk may take
/// half of it (each walk piece counted as six); what is left is shared evenly, before any count starts, among the counts the
/// regime needs (one per component, or one per cell when the chart is decided cell by
/// cell), each count also capped at `max_pieces_per_count`. So every count's allowance, and
/// with it the whole chart, is fixed by the request alone (not by the threads' timing),
/// and a count past its allowance leaves its cells `undecided`, the reason naming the cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ChainRegionOptions {
    /// Stop each count once it proves a root of the right half-plane (the verdict
    /// `unstable` needs no more): the count is then a certified lower bound, marked in
    /// `*_count_is_lower_bound`.
    pub verdict_only: bool,
    /// Certified pieces one count may take ([`MAX_PIECES`] by default).
    pub max_pieces_per_count: usize,
    /// Certified pieces (contour pieces, and pieces of the D-subdivision's frequency walk
    /// counted six each, their cost) the whole chart may take (`None`: no cap beyond the
    /// per-count one; by default [`MAX_CHAIN_REGION_PIECES`], `dec region`'s and
    /// `dec.region`'s).
    pub max_pieces: Option<u64>,
}

impl Default for ChainRegionOptions {
    fn default() -> Self {
        Self {
            verdict_only: false,
            max_pieces_per_count: MAX_PIECES,
            max_pieces: Some(MAX_CHAIN_REGION_PIECES),
        }
    }
}

/// What the chart's counts cost, and under which caps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ChainRegionCounting {
    /// The options the chart was made with.
    #[serde(flatten)]
    pub options: ChainRegionOptions,
    /// Certified pieces taken in all (both regimes: contour pieces of every count, decided
    /// or not, and six per piece of the D-subdivision's walks).
    pub pieces: u64,
    /// Cells whose verdict is undecided because a count spent its allowance (per-count cap
    /// or share of `max_pieces`), per regime summed.
    pub capped_counts: usize,
}

/// A cell the certified counts did not decide, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UndecidedCell {
    /// K_p,k, N·m/rad.
    pub kp: f64,
    /// K_d,k, N·m·s/rad.
    pub kd: f64,
    /// The reason (the regimes' verdicts and reasons).
    pub reason: String,
}

/// The chart (module docs). Per-cell vectors are row-major: index = kd_index · kp.count +
/// kp_index.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainRegion {
    /// The joint whose gains vary.
    pub joint: String,
    /// The joints of the chain.
    pub joints: Vec<String>,
    /// τ_k of each module, s.
    pub delays: Vec<f64>,
    /// The joint's gains in the file (K_p,k, K_d,k).
    pub file_gains: (f64, f64),
    /// The K_p,k axis (columns), N·m/rad.
    pub kp: GridAxis,
    /// The K_d,k axis (rows), N·m·s/rad.
    pub kd: GridAxis,
    /// Counts.
    pub summary: ChainRegionSummary,
    /// The combined verdict per cell.
    pub verdict: Vec<ChainVerdict>,
    /// The inside regime's verdict per cell.
    pub inside_verdict: Vec<RegimeVerdict>,
    /// The outside regime's verdict per cell.
    pub outside_verdict: Vec<RegimeVerdict>,
    /// The inside regime's certified unstable count (`None` when undecided).
    pub inside_unstable_root_count: Vec<Option<u64>>,
    /// The outside regime's certified unstable count.
    pub outside_unstable_root_count: Vec<Option<u64>>,
    /// Whether the inside count is a certified lower bound only (a verdict-only chart,
    /// [`ChainRegionOptions::verdict_only`]).
    pub inside_count_is_lower_bound: Vec<bool>,
    /// Whether the outside count is a lower bound only.
    pub outside_count_is_lower_bound: Vec<bool>,
    /// The counts' cost and caps.
    pub counting: ChainRegionCounting,
    /// The undecided cells with their reasons, in cell order.
    pub undecided: Vec<UndecidedCell>,
}

impl Serialize for ChainRegion {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Gains {
            kp: f64,
            kd: f64,
        }
        let width = self.kp.count;
        let mut st = s.serialize_struct("ChainRegion", 18)?;
        st.serialize_field("joint", &self.joint)?;
        st.serialize_field("joints", &self.joints)?;
        st.serialize_field("delays", &self.delays)?;
        st.serialize_field(
            "file_gains",
            &Gains {
                kp: self.file_gains.0,
                kd: self.file_gains.1,
            },
        )?;
        st.serialize_field("kp", &self.kp)?;
        st.serialize_field("kd", &self.kd)?;
        st.serialize_field("kp_values", &self.kp.values())?;
        st.serialize_field("kd_values", &self.kd.values())?;
        st.serialize_field("summary", &self.summary)?;
        st.serialize_field("verdict", &Rows(&self.verdict, width))?;
        st.serialize_field("inside_verdict", &Rows(&self.inside_verdict, width))?;
        st.serialize_field("outside_verdict", &Rows(&self.outside_verdict, width))?;
        st.serialize_field(
            "inside_unstable_root_count",
            &Rows(&self.inside_unstable_root_count, width),
        )?;
        st.serialize_field(
            "outside_unstable_root_count",
            &Rows(&self.outside_unstable_root_count, width),
        )?;
        st.serialize_field(
            "inside_count_is_lower_bound",
            &Rows(&self.inside_count_is_lower_bound, width),
        )?;
        st.serialize_field(
            "outside_count_is_lower_bound",
            &Rows(&self.outside_count_is_lower_bound, width),
        )?;
        st.serialize_field("counting", &self.counting)?;
        st.serialize_field("undecided", &self.undecided)?;
        st.end()
    }
}

/// The parameters with joint `k`'s controller gains set.
fn with_gains(params: &ChainParams, k: usize, kp: f64, kd: f64) -> ChainParams {
    let mut p = params.clone();
    p.joints[k].controller.kp = kp;
    p.joints[k].controller.kd = kd;
    p
}

struct Cell {
    verdict: ChainVerdict,
    inside: RegimeVerdict,
    outside: RegimeVerdict,
    inside_count: Option<u64>,
    outside_count: Option<u64>,
    inside_lower: bool,
    outside_lower: bool,
    reason: Option<String>,
}

/// One regime's matrices as exact affine functions of the module's gains, enclosed, with
/// the three exact builds they come from.
struct AffineRegime {
    affine: AffineSystem,
    exact: [DelayedSystem<BigRational>; 3],
}

impl AffineRegime {
    fn new(params: &ChainParams, k: usize, compensation: f64) -> Result<Self, ChainRegionError> {
        let build = |kp: f64, kd: f64| -> Result<_, ChainRegionError> {
            let chain = Chain::new(with_gains(params, k, kp, kd))
                .map_err(|source| ChainRegionError::Corner { kp, kd, source })?;
            let exact = chain
                .exact_system(compensation)
                .map_err(|source| ChainRegionError::Corner { kp, kd, source })?;
            Ok((chain.state_names(), exact))
        };
        let (names, e00) = build(0.0, 0.0)?;
        let (_, e10) = build(1.0, 0.0)?;
        let (_, e01) = build(0.0, 1.0)?;
        Ok(Self {
            affine: AffineSystem::new(&e00, &[&e10, &e01], names),
            exact: [e00, e10, e01],
        })
    }

    /// The enclosed system at (kp, kd) ([`AffineSystem::at`]).
    fn at(&self, kp: f64, kd: f64) -> Option<DelaySystem> {
        self.affine.at(&[kp, kd])
    }

    /// The cell's decision, as `dec stability` decides a regime; undecided when the
    /// matrices are not finite.
    fn decide(&self, kp: f64, kd: f64, options: DecideOptions<'_>) -> RegimeDecision {
        match self.at(kp, kd) {
            Some(system) => {
                let (deflated, modes) = system.deflate();
                decide_with(&deflated, &modes, options)
            }
            None => RegimeDecision {
                unstable_root_count: None,
                count_is_lower_bound: false,
                capped: false,
                verdict: RegimeVerdict::Undecided,
                reason: "the matrices at these gains are not finite".into(),
                pieces: 0,
            },
        }
    }

    /// A seed's decision when it may be shared across its component: certified directly
    /// (no exact root at 0 of the deflated system, whose states are `keep`). `Err` with
    /// the capped decision when the count spent its allowance (no other seed is tried).
    fn seed(
        &self,
        kp: f64,
        kd: f64,
        keep: &[usize],
        options: DecideOptions<'_>,
    ) -> Option<Result<RegimeDecision, RegimeDecision>> {
        let (deflated, modes, kept) = self.at(kp, kd)?.deflate_keeping();
        if kept != keep || deflated.zero_is_root() {
            return None;
        }
        let decision = decide_with(&deflated, &modes, options);
        if decision.unstable_root_count.is_some() {
            Some(Ok(decision))
        } else if decision.capped {
            Some(Err(decision))
        } else {
            None
        }
    }
}

/// One regime's decisions over the chart: `cell[i]` indexes `decisions`.
struct RegimeCells {
    decisions: Vec<RegimeDecision>,
    cell: Vec<usize>,
    /// Certified pieces taken (counts and the crossing walk).
    pieces: u64,
}

impl RegimeCells {
    fn of(&self, i: usize) -> &RegimeDecision {
        &self.decisions[self.cell[i]]
    }
}

/// One regime's share of the chart's caps ([`ChainRegionOptions`]).
#[derive(Debug, Clone, Copy)]
struct Plan {
    verdict_only: bool,
    per_count: usize,
    /// The regime's pieces in all.
    allowance: u64,
}

impl Plan {
    /// The options of one count allowed `share` pieces, drawn from `budget`.
    fn options<'a>(&self, budget: &'a PieceBudget) -> DecideOptions<'a> {
        DecideOptions {
            verdict_only: self.verdict_only,
            limits: CountLimits {
                max_pieces: self.per_count,
                shared: Some(budget),
            },
        }
    }
}

/// The fewest pieces a count is given: a share below it (a cap spread over too many
/// counts) is not attempted, and its cells are `undecided` at once, the reason saying so
/// (a certified count of the presets' regimes takes 100-600 pieces).
const MIN_SHARE: u64 = 64;

/// The decision of a count whose share of `max_pieces` (the chart's cap, `None` for the
/// regime's allowance) is below [`MIN_SHARE`].
fn unattempted(share: u64, counts: usize) -> RegimeDecision {
    RegimeDecision {
        unstable_root_count: None,
        count_is_lower_bound: false,
        capped: true,
        verdict: RegimeVerdict::Undecided,
        reason: format!(
            "not counted: the chart's cap of certified pieces, shared among {counts} counts, \
             leaves {share} per count, fewer than the {MIN_SHARE} a count is given at the \
             least (a smaller grid or gain range, or a larger --max-pieces, decides it)"
        ),
        pieces: 0,
    }
}

/// Every cell decided on its own (each one unit of `cancel`; none once it is cancelled),
/// each count allowed an even share of `allowance`.
fn regime_per_cell(
    regime: &AffineRegime,
    kp: &GridAxis,
    kd: &GridAxis,
    cancel: &Cancel,
    plan: &Plan,
    allowance: u64,
) -> RegimeCells {
    let cells = kp.count * kd.count;
    let share = allowance / cells.max(1) as u64;
    let results: Vec<(RegimeDecision, u64)> = (0..cells)
        .into_par_iter()
        .map(|i| match cancel.check() {
            Ok(()) if share < MIN_SHARE => (unattempted(share, cells), 0),
            Ok(()) => {
                let budget = PieceBudget::new(share);
                let d = regime.decide(
                    kp.value(i % kp.count),
                    kd.value(i / kp.count),
                    plan.options(&budget),
                );
                (d, budget.spent())
            }
            Err(Cancelled) => (cancelled_decision(), 0),
        })
        .collect();
    let pieces = results.iter().map(|r| r.1).sum();
    RegimeCells {
        decisions: results.into_iter().map(|r| r.0).collect(),
        cell: (0..cells).collect(),
        pieces,
    }
}

/// The placeholder of a cell skipped after a cancellation (the chart is then refused).
fn cancelled_decision() -> RegimeDecision {
    RegimeDecision {
        unstable_root_count: None,
        count_is_lower_bound: false,
        capped: false,
        verdict: RegimeVerdict::Undecided,
        reason: "cancelled".into(),
        pieces: 0,
    }
}

/// A piece of the D-subdivision's frequency walk (three bases' enclosures of g_p, g_d and
/// the grid edges they may meet) costs about six contour pieces (15 µs against 2.5 µs of a
/// release build, docs/performance.md): the caps count it as six.
const WALK_PIECE_WEIGHT: u64 = 6;

/// Fractions of the chart where the crossing walk's base points sit (not on one line).
const BASE_POINTS: [(f64, f64); 3] = [(0.5, 0.5), (0.21, 0.79), (0.83, 0.27)];

/// The chart by the certified D-subdivision (`delay_system/crossing/`): the grid edges a
/// root may cross the imaginary axis on are blocked, the cells joined by the others share
/// their count, and one cell per component is counted. `Err` with the pieces walked when
/// the structure or a bound does not serve (the caller then decides every cell).
fn regime_by_crossings(
    regime: &AffineRegime,
    kp: &GridAxis,
    kd: &GridAxis,
    cancel: &Cancel,
    plan: &Plan,
) -> Result<RegimeCells, u64> {
    let p: Vec<f64> = (0..kp.count).map(|i| kp.value(i)).collect();
    let d: Vec<f64> = (0..kd.count).map(|j| kd.value(j)).collect();
    let point = |(fx, fy): (f64, f64)| {
        [
            kp.min + fx * (kp.max - kp.min),
            kd.min + fy * (kd.max - kd.min),
        ]
    };
    let (_, _, keep) = regime
        .at(point(BASE_POINTS[0])[0], point(BASE_POINTS[0])[1])
        .ok_or(0u64)?
        .deflate_keeping();
    let [e00, e10, e01] = &regime.exact;
    let rank = RankOne::of_exact(e00, e10, e01, &keep).ok_or(0u64)?;
    let bases = BASE_POINTS
        .iter()
        .map(|&f| {
            let g = point(f);
            let (deflated, _, kept) = regime.at(g[0], g[1])?.deflate_keeping();
            if kept != keep {
                return None;
            }
            Base::new(&deflated, g, &rank)
        })
        .collect::<Option<Vec<_>>>()
        .ok_or(0u64)?;
    // Ω: every root on the axis of every cell has |ω| ≤ ‖A0‖ + Σ‖A_d‖ of its exact matrices,
    // which the box's enclosure bounds.
    let (boxed, _, kept) = regime
        .affine
        .over(&[[kp.min, kp.max], [kd.min, kd.max]])
        .ok_or(0u64)?
        .deflate_keeping();
    if kept != keep {
        return Err(0);
    }
    let (a0_norm, term_norms) = boxed.norm_bounds();
    let omega_max = (a0_norm + term_norms.iter().sum::<f64>()) * (1.0 + 1e-9) + 1e-6;
    if !omega_max.is_finite() {
        return Err(0);
    }
    // The walk may take half the regime's allowance, each of its pieces counted as
    // [`WALK_PIECE_WEIGHT`] contour pieces.
    let walk_cap = usize::try_from(plan.allowance / 2 / WALK_PIECE_WEIGHT).unwrap_or(usize::MAX);
    let blocked = blocked_edges(&bases, omega_max, &p, &d, walk_cap)
        .map_err(|e| (e.pieces() as u64).saturating_mul(WALK_PIECE_WEIGHT))?;
    let walked = (blocked.pieces as u64).saturating_mul(WALK_PIECE_WEIGHT);
    let label = components(&blocked);
    let count = label.iter().max().map_or(0, |m| m + 1);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (cell, &l) in label.iter().enumerate() {
        members[l].push(cell);
    }
    let (cols, rows) = (kp.count, kd.count);
    let open_edges = |cell: usize| {
        let (i, j) = (cell % cols, cell / cols);
        let mut n = 0;
        if i > 0 && !blocked.horizontal[j * (cols - 1) + i - 1] {
            n += 1;
        }
        if i + 1 < cols && !blocked.horizontal[j * (cols - 1) + i] {
            n += 1;
        }
        if j > 0 && !blocked.vertical[(j - 1) * cols + i] {
            n += 1;
        }
        if j + 1 < rows && !blocked.vertical[j * cols + i] {
            n += 1;
        }
        n
    };
    // Each component's allowance, fixed before any count: an even share of what the walk
    // left. Its seeds, and failing them its cells, draw on it one after another.
    let share = plan.allowance.saturating_sub(walked) / count.max(1) as u64;
    // Per component: up to three seeds, the most interior first; failing those, every cell
    // on its own.
    let decided: Vec<(Vec<(usize, RegimeDecision)>, u64)> = members
        .par_iter()
        .map(|cells| {
            // The component's cells are its units of `cancel`, counted before its count.
            if cancel.check_units(cells.len() as u64).is_err() {
                return (
                    cells.iter().map(|&c| (c, cancelled_decision())).collect(),
                    0,
                );
            }
            if share < MIN_SHARE {
                return (vec![(usize::MAX, unattempted(share, count))], 0);
            }
            let budget = PieceBudget::new(share);
            let mut order = cells.clone();
            order.sort_by_key(|&c| std::cmp::Reverse(open_edges(c)));
            for &seed in order.iter().take(3) {
                let (x, y) = (kp.value(seed % cols), kd.value(seed / cols));
                match regime.seed(x, y, &keep, plan.options(&budget)) {
                    Some(Ok(mut decision)) => {
                        if cells.len() > 1 {
                            decision.reason = format!(
                                "{} (counted at K_p = {x}, K_d = {y}, joined to this cell by \
                                 grid edges on which no root crosses the imaginary axis, \
                                 certified)",
                                decision.reason
                            );
                        }
                        return (vec![(usize::MAX, decision)], budget.spent());
                    }
                    // The allowance is spent: the whole component is undecided for it.
                    Some(Err(decision)) => {
                        return (vec![(usize::MAX, decision)], budget.spent());
                    }
                    None => {}
                }
            }
            let out = cells
                .iter()
                .map(|&c| {
                    (
                        c,
                        regime.decide(
                            kp.value(c % cols),
                            kd.value(c / cols),
                            plan.options(&budget),
                        ),
                    )
                })
                .collect();
            (out, budget.spent())
        })
        .collect();
    let mut decisions = Vec::new();
    let mut cell = vec![usize::MAX; cols * rows];
    let mut pieces = walked;
    for (cells, (results, spent)) in members.iter().zip(decided) {
        pieces += spent;
        for (c, decision) in results {
            let index = decisions.len();
            decisions.push(decision);
            if c == usize::MAX {
                for &m in cells {
                    cell[m] = index;
                }
            } else {
                cell[c] = index;
            }
        }
    }
    Ok(RegimeCells {
        decisions,
        cell,
        pieces,
    })
}

/// One regime over the chart: by crossings where it serves, else cell by cell (with what
/// the crossing walk left of the allowance). Each cell is one unit of `cancel` (a
/// component's cells counted as its count starts).
fn regime_cells(
    regime: &AffineRegime,
    kp: &GridAxis,
    kd: &GridAxis,
    cancel: &Cancel,
    plan: &Plan,
) -> RegimeCells {
    match regime_by_crossings(regime, kp, kd, cancel, plan) {
        Ok(cells) => cells,
        Err(walked) => {
            let mut cells = regime_per_cell(
                regime,
                kp,
                kd,
                cancel,
                plan,
                plan.allowance.saturating_sub(walked),
            );
            cells.pieces += walked;
            cells
        }
    }
}

fn cell(inside: &RegimeDecision, outside: &RegimeDecision) -> Cell {
    let (verdict, reason) = combine(
        (inside.verdict, &inside.reason),
        (outside.verdict, &outside.reason),
    );
    Cell {
        verdict,
        inside: inside.verdict,
        outside: outside.verdict,
        inside_count: inside.unstable_root_count,
        outside_count: outside.unstable_root_count,
        inside_lower: inside.count_is_lower_bound,
        outside_lower: outside.count_is_lower_bound,
        reason: (verdict == ChainVerdict::Undecided).then_some(reason),
    }
}

/// The chart of `chain` over joint `joint`'s gains (module docs). Rayon over cells.
///
/// ```
/// use dec_model::chain::Chain;
/// use dec_stability::chain::{scan_chain_region, ChainVerdict};
/// use dec_stability::GridAxis;
///
/// // Round the preset's hip gains (−42, −23.7), where both regimes are stable.
/// let kp = GridAxis::new("kp", -43.0, -41.0, 2)?;
/// let kd = GridAxis::new("kd", -24.5, -23.0, 2)?;
/// let chart = scan_chain_region(&Chain::two_link(), "hip", kp, kd)?;
/// assert_eq!(chart.verdict.len(), 4);
/// assert!(chart.verdict.iter().all(|v| *v == ChainVerdict::Stable));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn scan_chain_region(
    chain: &Chain,
    joint: &str,
    kp: GridAxis,
    kd: GridAxis,
) -> Result<ChainRegion, ChainRegionError> {
    scan_chain_region_with_cancel(chain, joint, kp, kd, &Cancel::never())
}

/// [`scan_chain_region`], stopped by `cancel`: a cell is one unit of work per regime,
/// checked ([`Cancel::check_units`]) before its count starts (a component's cells together,
/// before its shared count), so `cancel.units_done()` reaches 2 · cells for a whole chart;
/// once the token is cancelled the counts not yet begun are skipped and the chart is
/// [`ChainRegionError::Cancelled`]. With a token never cancelled the chart is
/// [`scan_chain_region`]'s.
pub fn scan_chain_region_with_cancel(
    chain: &Chain,
    joint: &str,
    kp: GridAxis,
    kd: GridAxis,
    cancel: &Cancel,
) -> Result<ChainRegion, ChainRegionError> {
    scan_chain_region_with(chain, joint, kp, kd, &ChainRegionOptions::default(), cancel)
}

/// [`scan_chain_region_with_cancel`] under `options`: verdict-only counts and cost caps
/// ([`ChainRegionOptions`]); `counting` reports the pieces taken.
pub fn scan_chain_region_with(
    chain: &Chain,
    joint: &str,
    kp: GridAxis,
    kd: GridAxis,
    options: &ChainRegionOptions,
    cancel: &Cancel,
) -> Result<ChainRegion, ChainRegionError> {
    let params = chain.params();
    let joints: Vec<String> = params.joints.iter().map(|j| j.name.clone()).collect();
    let k = params
        .joint_index(joint)
        .ok_or_else(|| ChainRegionError::UnknownJoint {
            name: joint.to_string(),
            joints: joints.clone(),
        })?;
    let cells = kp.count.saturating_mul(kd.count);
    if cells > MAX_CHAIN_CELLS {
        return Err(ChainRegionError::TooLarge { cells });
    }
    // The corners first: a gain the chain refuses (overflow) is an input error, not a chart
    // of undecided cells.
    for (p, d) in [
        (kp.min, kd.min),
        (kp.min, kd.max),
        (kp.max, kd.min),
        (kp.max, kd.max),
    ] {
        Chain::new(with_gains(params, k, p, d)).map_err(|source| ChainRegionError::Corner {
            kp: p,
            kd: d,
            source,
        })?;
    }
    let regimes = [
        AffineRegime::new(params, k, Regime::Inside.compensation())?,
        AffineRegime::new(params, k, Regime::Outside.compensation())?,
    ];
    let plan = Plan {
        verdict_only: options.verdict_only,
        per_count: options.max_pieces_per_count,
        allowance: options.max_pieces.map_or(u64::MAX, |m| m / 2),
    };
    let (inside, outside) = rayon::join(
        || regime_cells(&regimes[0], &kp, &kd, cancel, &plan),
        || regime_cells(&regimes[1], &kp, &kd, cancel, &plan),
    );
    if cancel.is_cancelled() {
        return Err(Cancelled.into());
    }
    let capped_counts = inside.decisions.iter().filter(|d| d.capped).count()
        + outside.decisions.iter().filter(|d| d.capped).count();
    let counting = ChainRegionCounting {
        options: *options,
        pieces: inside.pieces.saturating_add(outside.pieces),
        capped_counts,
    };
    let results: Vec<Cell> = (0..cells)
        .map(|i| cell(inside.of(i), outside.of(i)))
        .collect();
    let mut summary = ChainRegionSummary::default();
    let mut out = ChainRegion {
        joint: joint.to_string(),
        joints,
        delays: (0..params.len()).map(|j| params.joint_delay(j)).collect(),
        file_gains: (
            params.joints[k].controller.kp,
            params.joints[k].controller.kd,
        ),
        kp,
        kd,
        summary,
        verdict: Vec::with_capacity(cells),
        inside_verdict: Vec::with_capacity(cells),
        outside_verdict: Vec::with_capacity(cells),
        inside_unstable_root_count: Vec::with_capacity(cells),
        outside_unstable_root_count: Vec::with_capacity(cells),
        inside_count_is_lower_bound: Vec::with_capacity(cells),
        outside_count_is_lower_bound: Vec::with_capacity(cells),
        counting,
        undecided: Vec::new(),
    };
    for (i, c) in results.into_iter().enumerate() {
        match c.verdict {
            ChainVerdict::Stable => summary.stable_points += 1,
            ChainVerdict::LocallyStable => summary.locally_stable_points += 1,
            ChainVerdict::LocallyUnstable => summary.locally_unstable_points += 1,
            ChainVerdict::Unstable => summary.unstable_points += 1,
            ChainVerdict::Undecided => summary.undecided_points += 1,
        }
        out.verdict.push(c.verdict);
        out.inside_verdict.push(c.inside);
        out.outside_verdict.push(c.outside);
        out.inside_unstable_root_count.push(c.inside_count);
        out.outside_unstable_root_count.push(c.outside_count);
        out.inside_count_is_lower_bound.push(c.inside_lower);
        out.outside_count_is_lower_bound.push(c.outside_lower);
        if let Some(reason) = c.reason {
            out.undecided.push(UndecidedCell {
                kp: out.kp.value(i % out.kp.count),
                kd: out.kd.value(i / out.kp.count),
                reason,
            });
        }
    }
    out.summary = summary;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_rational::BigRational;
    use num_traits::Signed;

    /// The D-subdivision route against the cell-by-cell route, the independent reference:
    /// every cell both decide has the same certified count in both regimes, the route
    /// served (no fallback), and it counted far fewer cells than the chart has.
    #[test]
    fn crossings_agree_with_cell_by_cell_counts() {
        let cases = [
            (
                ChainParams::two_link(),
                "hip",
                (-80.0, -20.0),
                (-50.0, -5.0),
            ),
            (ChainParams::two_link(), "hip", (-200.0, 0.0), (-100.0, 0.0)),
            (
                ChainParams::two_link(),
                "ankle",
                (-400.0, 0.0),
                (-400.0, 0.0),
            ),
            (
                ChainParams::humanoid_robot(),
                "ankle",
                (-40.0, 0.0),
                (-3.0, 0.0),
            ),
            (
                ChainParams::humanoid_robot(),
                "hip",
                (-3.0, 0.0),
                (-3.0, 0.0),
            ),
        ];
        for (params, joint, (p0, p1), (d0, d1)) in cases {
            let k = params.joint_index(joint).unwrap();
            let kp = GridAxis::new("kp", p0, p1, 23).unwrap();
            let kd = GridAxis::new("kd", d0, d1, 19).unwrap();
            for c in [0.0, 1.0] {
                let regime = AffineRegime::new(&params, k, c).unwrap();
                let plan = Plan {
                    verdict_only: false,
                    per_count: MAX_PIECES,
                    allowance: u64::MAX,
                };
                let fast = regime_by_crossings(&regime, &kp, &kd, &Cancel::never(), &plan)
                    .unwrap_or_else(|_| panic!("{joint} c {c}: the crossing route did not serve"));
                let slow = regime_per_cell(&regime, &kp, &kd, &Cancel::never(), &plan, u64::MAX);
                let mut compared = 0;
                for i in 0..kp.count * kd.count {
                    let (a, b) = (fast.of(i), slow.of(i));
                    if let (Some(x), Some(y)) = (a.unstable_root_count, b.unstable_root_count) {
                        assert_eq!(x, y, "{joint} c {c} cell {i}: {} vs {}", a.reason, b.reason);
                        assert_eq!(a.verdict, b.verdict);
                        compared += 1;
                    }
                }
                assert!(
                    compared >= kp.count * kd.count * 9 / 10,
                    "{joint} c {c}: {compared}"
                );
                let counted = fast.decisions.len();
                eprintln!(
                    "{joint} c {c}: {counted} counts for {} cells",
                    kp.count * kd.count
                );
                assert!(
                    counted < kp.count * kd.count / 2,
                    "{joint} c {c}: {counted}"
                );
            }
        }
    }

    /// The affine split reproduces the exact build at other gains, entry for entry in
    /// rationals, and the enclosure holds the exact entries.
    #[test]
    fn affine_enclosure_contains_the_exact_build() {
        for params in [ChainParams::two_link(), ChainParams::humanoid_robot()] {
            for k in 0..params.len() {
                for c in [0.0, 0.5, 1.0] {
                    let affine = AffineRegime::new(&params, k, c).unwrap();
                    for (kp, kd) in [(-123.25, -40.5), (310.0, 7.0), (-1e4, -3e3)] {
                        let exact = Chain::new(with_gains(&params, k, kp, kd))
                            .unwrap()
                            .exact_system(c)
                            .unwrap();
                        let system = affine.at(kp, kd).unwrap();
                        let check = |values: &[f64], radii: &[f64], truth: &[BigRational]| {
                            for ((v, r), t) in values.iter().zip(radii).zip(truth) {
                                let gap = (BigRational::from_float(*v).unwrap() - t).abs();
                                assert!(
                                    gap <= BigRational::from_float(*r).unwrap(),
                                    "k {k} c {c}: {v} ± {r}"
                                );
                            }
                        };
                        let (a0, r0) = (system.a0(), &system.a0_radius_for_tests());
                        // The leaks' diagonal entries stay exact: the modes deflate.
                        assert_eq!(
                            system.deflate().1.len(),
                            if c == 0.0 { params.len() } else { 1 }
                        );
                        check(a0, r0, exact.a0.entries());
                        for (t, e) in system.terms().iter().zip(&exact.delayed) {
                            check(&t.a, &t.radius, e.a.entries());
                        }
                        assert_eq!(
                            system.exact_delay_free_for_tests(),
                            exact.delay_free().entries()
                        );
                    }
                }
            }
        }
    }

    /// A token never cancelled gives the plain chart and counts every cell; a token
    /// cancelled before the start decides no cell.
    #[test]
    fn cancel_token_counts_cells_and_stops_the_chart() {
        let chain = Chain::two_link();
        let axes = || {
            (
                GridAxis::new("kp", -80.0, -10.0, 5).unwrap(),
                GridAxis::new("kd", -40.0, -5.0, 4).unwrap(),
            )
        };
        let (kp, kd) = axes();
        let plain = scan_chain_region(&chain, "hip", kp, kd).unwrap();
        let token = Cancel::new();
        let (kp, kd) = axes();
        let with = scan_chain_region_with_cancel(&chain, "hip", kp, kd, &token).unwrap();
        assert_eq!(with, plain);
        assert_eq!(token.units_done(), 2 * 20);
        let stopped = Cancel::new();
        stopped.cancel();
        let (kp, kd) = axes();
        let e = scan_chain_region_with_cancel(&chain, "hip", kp, kd, &stopped).unwrap_err();
        assert_eq!(e, ChainRegionError::Cancelled(Cancelled));
        assert!(!e.is_input_error());
        assert_eq!(stopped.units_done(), 0);
    }

    /// The matrices are affine in the dead-band gain c as well: the enclosure from c = 0
    /// and c = 1 holds the exact build at other c (the compensation range's samples).
    #[test]
    fn compensation_is_affine() {
        for params in [ChainParams::two_link(), ChainParams::humanoid_robot()] {
            let chain = Chain::new(params).unwrap();
            let (e0, e1) = (
                chain.exact_system(0.0).unwrap(),
                chain.exact_system(1.0).unwrap(),
            );
            let affine = AffineSystem::new(&e0, &[&e1], chain.state_names());
            for c in [0.1, 0.3, 0.55, 0.9] {
                let exact = chain.exact_system(c).unwrap();
                let system = affine.at(&[c]).unwrap();
                for ((v, r), t) in system
                    .a0()
                    .iter()
                    .zip(system.a0_radius_for_tests())
                    .zip(exact.a0.entries())
                {
                    let gap = (BigRational::from_float(*v).unwrap() - t).abs();
                    assert!(
                        gap <= BigRational::from_float(r).unwrap(),
                        "c {c}: {v} ± {r}"
                    );
                }
                assert_eq!(
                    system.exact_delay_free_for_tests(),
                    exact.delay_free().entries()
                );
            }
        }
    }

    /// An enclosure over an interval of c ([`AffineSystem::over`]) holds the exact build at
    /// every c of it tried, the ends included, and its certified count (when it succeeds)
    /// is the count of each of those exact systems.
    #[test]
    fn interval_enclosure_holds_every_member() {
        let chain = Chain::new(ChainParams::humanoid_robot()).unwrap();
        let (e0, e1) = (
            chain.exact_system(0.0).unwrap(),
            chain.exact_system(1.0).unwrap(),
        );
        let affine = AffineSystem::new(&e0, &[&e1], chain.state_names());
        let (lo, hi) = (0.85, 0.8504);
        let system = affine.over(&[[lo, hi]]).unwrap();
        for c in [lo, 0.8501, 0.85025, hi] {
            let exact = chain.exact_system(c).unwrap();
            let check = |values: &[f64], radii: &[f64], truth: &[BigRational]| {
                for ((v, r), t) in values.iter().zip(radii).zip(truth) {
                    let gap = (BigRational::from_float(*v).unwrap() - t).abs();
                    assert!(
                        gap <= BigRational::from_float(*r).unwrap(),
                        "c {c}: {v} ± {r}"
                    );
                }
            };
            check(system.a0(), system.a0_radius(), exact.a0.entries());
            for (t, e) in system.terms().iter().zip(&exact.delayed) {
                check(&t.a, &t.radius, e.a.entries());
            }
        }
        let count = crate::delay_system::certified_count(&system.deflate().0).unwrap();
        for c in [lo, hi] {
            let point = DelaySystem::of_chain(&chain, c).unwrap().deflate().0;
            let at = crate::delay_system::certified_count(&point).unwrap();
            assert_eq!(count.unstable, at.unstable);
        }
    }
}
