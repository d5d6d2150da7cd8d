//! A run of the chain's nonlinear model over t_k = t_start + k·dt (`docs/multilink.md`,
//! "Simulation"): pieces between the input's kinks, the breakpoints the delays carry and
//! the state events where an upper dead band opens or closes; on each piece the
//! variation-of-constants step of its regime,
//!
//! X(p + L) = e^{A_s L} X(p) + L Σ_i w_i e^{A_s L (1 − c_i)} F(p + c_i L)
//!
//! (4-point Gauss–Legendre, order 8; F the forcing of [`super::maps`], the delayed part
//! read from the Hermite history), e^{A_s h} and the node matrices cached per regime for
//! whole substeps; a shorter piece sums the transition and the node maps as one Taylor
//! series by Horner's rule (`propagate_series`). A state event (σ′_k = φ′_{k−1} reaching ±θ_k) is bracketed on the
//! piece's degree-7 Hermite interpolant of φ′_{k−1}, sampled at eight points, then located
//! by Newton's method on the propagated solution itself until the correction is below
//! 1e-13 s; the piece is cut there and the regime switched.
//!
//! **Breakpoints** (as the single link's delayed run, `crate::delayed`): a kink of the
//! forcing at p of level ℓ puts one of level ℓ + 1 at p + τ_d for every distinct delay τ_d;
//! the start is level −1, an input kink ℓ_u − 1 (a jump −1, a corner or a crossing of θ_1
//! 0), a state event 0 (z_k has a corner there). Breakpoints are carried up to level 7.

use std::collections::HashMap;

use nalgebra::DMatrix;

use dec_model::chain::ChainParams;
use dec_model::dead_band;

use super::history::{History, Jets, Past, UnitBasis};
use super::kernels::{
    add_columns, aligned_block, aligned_block_any, axpy, mat_vec_add, pad_columns, padded,
    padded_columns_product, power_sizes, powers_of, scaled_node_weights, taylor_terms, with_avx,
    Sparse, BLOCK, TAYLOR_DEGREE,
};
use super::maps::{side, ChainMaps};
use super::ChainSimError;
use crate::delayed::jet::{dead_band_jet, input_jet};
use crate::input::Input;
use crate::kinks::Kinks;
use crate::quadrature::{gauss_legendre, NODES};

mod events;
mod forcing;
mod inputs;
mod propagate;

use inputs::Line;
use propagate::piece_maps;

/// Highest level of a carried breakpoint.
pub const MAX_CHAIN_BREAKPOINT_LEVEL: i8 = 7;

/// Most internal substeps per output step.
pub const MAX_CHAIN_SUBSTEPS: u32 = 10_000;

/// Most internal substeps per run (output steps × substeps).
pub const MAX_CHAIN_RUN_SUBSTEPS: u64 = 1_000_000_000;

/// Most history pieces a run may need to hold (τ_max / h) for two links (7 states): each
/// piece holds 8 coefficients per state, so the limit scales as 7 / (3N + 1) for N links
/// (2²¹ pieces of 56 numbers, about 940 MB, at most).
pub const MAX_CHAIN_HISTORY: f64 = 2_097_152.0;

/// Regimes whose whole-substep maps and Taylor table are cached (beyond, the maps are
/// formed per piece by a Padé exponential): at most 26 (3N + 1)² numbers each, 73 MB for
/// twelve links.
const CACHED_REGIMES: usize = 256;

/// The largest augmented state, 3 N + 1.
const MAX_DIM: usize = 3 * dec_model::chain::MAX_SEGMENTS + 1;

/// Band switches at one instant before a piece is taken without event detection.
const MAX_STALLS: u32 = 4;

/// Rotations of the sinusoid's phase between direct evaluations ([`ChainSimulation::sin_cos`]).
const RESYNC: u32 = 16;

/// ‖A‖₁ h at most this (Gauss–Legendre's order holds, the exponentials are accurate).
const SCALED_SUBSTEP: f64 = 0.5;

/// One output row.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainRow {
    /// t, s.
    pub t: f64,
    /// u(t), the platform's tilt speed, rad/s.
    pub u: f64,
    /// X = (φ_1..φ_N, φ′_1..φ′_N, σ̂_1..σ̂_N, φ_0 = α_FS), rad, rad/s, rad, rad.
    pub state: Vec<f64>,
}

#[derive(Debug, Clone)]
struct WholeStep {
    transition: Vec<f64>,
    nodes: [Vec<f64>; NODES],
}

/// A whole substep of one regime with its delayed forcing prepared
/// ([`ChainSimulation::fill_aligned`]) as one matrix on the step's data: X(p + h) = G k
/// with k = (X(p), 1, then per node (u, ρ_1(u), u(· − τ_1), ρ_1(u(· − τ_1))), then per delay,
/// delayed row and node the delayed forcing's row), G's columns e^{A h}, Σ_i N_i c_s,
/// N_i b_u, N_i b_ρ, N_i b1_u, N_i b1_ρ and the delayed rows' columns of N_i
/// (N_i = h w_i e^{A h (1 − c_i)}).
#[derive(Debug, Clone)]
struct FoldedStep {
    /// dim × K, column-major, each column padded to [`padded`]`(dim)` entries.
    columns: Vec<f64>,
}

#[derive(Debug, Clone)]
struct RegimeMaps {
    sides: Vec<i8>,
    a: Vec<f64>,
    /// `a` by columns, for the jets.
    a_columns: Vec<f64>,
    /// `a_columns` with each column padded to [`padded`]`(dim)` entries, and `c` padded.
    a_padded: Vec<f64>,
    c_padded: Vec<f64>,
    c: Vec<f64>,
    whole: Option<WholeStep>,
    /// `whole` folded with the regime's constant and the inputs' and delays' columns.
    folded: Option<FoldedStep>,
    /// The largest entry of each power A^k, k = 0..=TAYLOR_DEGREE ([`power_sizes`]), for
    /// the Taylor series of pieces shorter than h (for the cached regimes).
    power_sizes: Option<Vec<f64>>,
    /// Per delay τ_d, the delayed forcing this regime gives when it held τ_d ago,
    /// F_d = D X(t − τ_d) + e on the rows `ChainSimulation::delayed_rows[d]`.
    delayed_forcing: Vec<DelayedForcing>,
}

/// F_d(t) = D X(t − τ_d) + e for one delay and the regime that held at t − τ_d:
/// D = A_d + Σ_{k: τ_k = τ_d} |s_k| g_k e_{φ′_{k−1}}ᵀ and e = −Σ_{k: τ_k = τ_d} s_k θ_k g_k,
/// restricted to the rows where any regime's D or e can be non-zero.
#[derive(Debug, Clone)]
struct DelayedForcing {
    /// rows × dim, row-major.
    d: Vec<f64>,
    /// rows.
    e: Vec<f64>,
}

/// Where the delayed forcing of [`ChainSimulation::forcing`] comes from.
#[derive(Clone, Copy)]
enum DelayedSource {
    /// Read from the history at each call.
    History,
    /// Node i of the piece [`ChainSimulation::fill_aligned`] prepared.
    Node(usize),
    /// The end of that piece (value and two derivatives).
    End,
    /// The start of that piece (value and two derivatives, right limits).
    Start,
}

/// Relative tolerance (in units of the times involved) for a past piece to be the current
/// piece shifted by a delay: the breakpoints the delays carry make them coincide up to the
/// rounding of t + τ − τ.
const ALIGNED: f64 = 16.0 * f64::EPSILON;

/// A chain run; as an [`Iterator`] it yields the `steps + 1` rows, the initial one first.
#[derive(Debug, Clone)]
pub struct ChainSimulation<'a> {
    params: ChainParams,
    maps: ChainMaps,
    input: &'a Input,
    kinks: Kinks<'a>,
    dt: f64,
    substeps: u32,
    h: f64,
    nodes: [f64; NODES],
    weights: [f64; NODES],
    /// The unit Hermite basis for reads of the history at arbitrary instants.
    unit: UnitBasis,
    /// The unit basis's value weights at the quadrature nodes.
    node_weights: [[f64; 8]; NODES],
    /// Per delay, the rows of X′ its forcing can reach.
    delayed_rows: Vec<Vec<usize>>,
    /// `delayed_rows` concatenated (the rows of [`Self::aligned`]'s blocks).
    delayed_rows_flat: Vec<usize>,
    /// [`scaled_node_weights`] for the substep h.
    whole_weights: [[f64; NODES]; 8],
    /// The delayed forcing of the piece [`Self::fill_aligned`] prepared: per delay and
    /// delayed row, [`BLOCK`] numbers: the row at the four nodes, then the end's value and
    /// two derivatives, then the start's.
    aligned: std::cell::RefCell<Vec<f64>>,
    t_start: f64,
    steps: u64,
    done: u64,
    started: bool,
    t: f64,
    x: Vec<f64>,
    x0: Vec<f64>,
    regime: usize,
    initial_regime: usize,
    regimes: Vec<RegimeMaps>,
    regime_index: HashMap<Vec<i8>, usize>,
    jets: Jets,
    jets_valid: bool,
    history: History,
    breakpoints: Vec<(f64, i8)>,
    next_kink: f64,
    events: u64,
    event_log: Vec<ChainEvent>,
    /// Scratch for the delayed states read in [`Self::forcing`] and the forcing's jets in
    /// [`Self::jets_at`] (3 dim each), so that neither is zeroed or allocated per call.
    scratch_past: std::cell::RefCell<Vec<f64>>,
    scratch_jets: std::cell::RefCell<Vec<f64>>,
    /// The delayed terms' A_d by their non-zero entries.
    delayed_sparse: Vec<Sparse>,
    /// The previous state and jets, reused as the next piece's buffers.
    spare_x: Vec<f64>,
    spare_jets: Vec<f64>,
    /// The input as a sinusoid, if it is one (node values by rotation).
    harmonic: Option<crate::input::Harmonic>,
    /// (cos, sin) of ω c_i h for the sinusoid's whole substeps.
    node_rotation: [(f64, f64); NODES],
    /// (cos, sin) of ω h, for advancing the phase a whole substep by rotation.
    step_rotation: (f64, f64),
    /// (t, sin, cos, rotations since the last direct evaluation) of the sinusoid's phase at
    /// the last instant asked on each [`Line`] ([`Self::sin_cos`]).
    trig_cache: [std::cell::Cell<(f64, f64, f64, u32)>; 2],
    /// b_u, b_ρ, b1_u, b1_ρ, each padded to [`padded`]`(dim)` entries, for the end's jets.
    inputs_padded: Vec<f64>,
    /// The data vector k of [`FoldedStep`].
    scratch_fold: std::cell::RefCell<Vec<f64>>,
    stalls: u32,
}

/// Most state events a run keeps in its log ([`ChainSimulation::event_log`]); later ones
/// are only counted.
pub const MAX_EVENT_LOG: usize = 100_000;

/// A located state event: an upper module's dead band opening or closing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainEvent {
    /// The instant, s (where φ′_{k−1} = ±θ_k, to 1e-13 s on the propagated solution).
    pub t: f64,
    /// The joint (0-based, ≥ 1).
    pub joint: usize,
    /// The band's side from then on: −1 below −θ_k, 0 inside, +1 above θ_k.
    pub side: i8,
}

impl<'a> ChainSimulation<'a> {
    /// A run of `params` (validated) under `input` from the augmented state `x0`
    /// (length 3N + 1) at `t_start`, `steps` output steps of `dt`; before `t_start` the
    /// history is X = x0, u = 0.
    ///
    /// Errors: dt not positive and finite, a delay shorter than dt / [`MAX_CHAIN_SUBSTEPS`],
    /// a run past [`MAX_CHAIN_RUN_SUBSTEPS`] or a history past [`MAX_CHAIN_HISTORY`]
    /// pieces, a non-finite x0 or start.
    pub fn new(
        params: &ChainParams,
        input: &'a Input,
        x0: Vec<f64>,
        t_start: f64,
        dt: f64,
        steps: u64,
    ) -> Result<Self, ChainSimError> {
        params.validate()?;
        input.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ChainSimError::StepSize(dt));
        }
        if !t_start.is_finite() {
            return Err(ChainSimError::Field {
                field: "t_start".into(),
                message: "must be finite".into(),
            });
        }
        let maps = ChainMaps::new(params);
        if x0.len() != maps.dim {
            return Err(ChainSimError::Field {
                field: "x0".into(),
                message: format!("needs {} entries, got {}", maps.dim, x0.len()),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(ChainSimError::Field {
                field: format!("x0[{i}]"),
                message: "must be finite".into(),
            });
        }
        let by_norm = (maps.norm_bound() * dt / SCALED_SUBSTEP).ceil();
        let min_delay = maps.delays.first().copied();
        let by_delay = min_delay.map_or(1.0, |d| (dt / d).ceil());
        let want = by_norm.max(by_delay).max(1.0);
        if !want.is_finite() || want > f64::from(MAX_CHAIN_SUBSTEPS) {
            return Err(ChainSimError::TooManySubsteps {
                substeps: want,
                limit: MAX_CHAIN_SUBSTEPS,
            });
        }
        let substeps = want as u32;
        if (substeps as f64) * (steps as f64) > MAX_CHAIN_RUN_SUBSTEPS as f64 {
            return Err(ChainSimError::TooMuchWork {
                substeps: (substeps as f64) * (steps as f64),
                limit: MAX_CHAIN_RUN_SUBSTEPS,
            });
        }
        let h = dt / f64::from(substeps);
        let reach = maps.delays.last().copied().unwrap_or(0.0);
        let history_limit = MAX_CHAIN_HISTORY * 7.0 / maps.dim as f64;
        if reach / h > history_limit {
            return Err(ChainSimError::HistoryTooLong {
                pieces: reach / h,
                limit: history_limit,
            });
        }
        let (nodes, weights) = gauss_legendre();
        let kinks = Kinks::new(input, maps.first_dead_band);
        let next_kink = kinks.next_after(t_start).unwrap_or(f64::INFINITY);
        let sides: Vec<i8> = maps
            .upper
            .iter()
            .map(|m| side(x0[m.support_rate], m.dead_band))
            .collect();
        let dim = maps.dim;
        let delayed_sparse = maps
            .delayed
            .iter()
            .map(|(_, a)| Sparse::of(a, dim))
            .collect();
        let mut run = Self {
            params: params.clone(),
            maps,
            input,
            kinks,
            dt,
            substeps,
            h,
            nodes,
            weights,
            unit: UnitBasis::new(),
            node_weights: [[0.0; 8]; NODES],
            delayed_rows: Vec::new(),
            delayed_rows_flat: Vec::new(),
            whole_weights: [[0.0; NODES]; 8],
            aligned: std::cell::RefCell::new(Vec::new()),
            t_start,
            steps,
            done: 0,
            started: false,
            t: t_start,
            x: x0.clone(),
            x0,
            regime: 0,
            initial_regime: 0,
            regimes: Vec::new(),
            regime_index: HashMap::new(),
            jets: vec![0.0; 4 * dim],
            jets_valid: false,
            history: History::new(dim, reach, t_start),
            breakpoints: Vec::new(),
            next_kink,
            events: 0,
            event_log: Vec::new(),
            scratch_past: std::cell::RefCell::new(vec![0.0; 3 * dim]),
            scratch_jets: std::cell::RefCell::new(vec![0.0; 8 * dim]),
            delayed_sparse,
            spare_x: Vec::new(),
            spare_jets: Vec::new(),
            harmonic: input.harmonic().filter(|hm| !hm.is_constant()),
            node_rotation: [(1.0, 0.0); NODES],
            step_rotation: (1.0, 0.0),
            trig_cache: std::array::from_fn(|_| std::cell::Cell::new((f64::NAN, 0.0, 1.0, 0))),
            scratch_fold: std::cell::RefCell::new(Vec::new()),
            inputs_padded: Vec::new(),
            stalls: 0,
        };
        run.inputs_padded = [
            &run.maps.b_u,
            &run.maps.b_rho,
            &run.maps.b1_u,
            &run.maps.b1_rho,
        ]
        .into_iter()
        .flat_map(|b| pad_columns(b, dim))
        .collect();
        if let Some(hm) = run.harmonic {
            let (s, c) = (hm.omega * run.h).sin_cos();
            run.step_rotation = (c, s);
            run.node_rotation = std::array::from_fn(|i| {
                let (s, c) = (hm.omega * run.nodes[i] * run.h).sin_cos();
                (c, s)
            });
        }
        run.node_weights = std::array::from_fn(|i| run.unit.weights(run.nodes[i], 1.0, 0));
        run.delayed_rows = run.delayed_rows_of();
        run.delayed_rows_flat = run.delayed_rows.concat();
        run.whole_weights = scaled_node_weights(&run.node_weights, h);
        let aligned_len: usize = run.delayed_rows.iter().map(|r| BLOCK * r.len()).sum();
        run.aligned = std::cell::RefCell::new(vec![0.0; aligned_len]);
        run.regime = run.regime_of(sides);
        run.initial_regime = run.regime;
        run.carry(t_start, -1);
        Ok(run)
    }

    /// The output step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Internal substeps per output step.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Output steps taken so far.
    pub fn steps_done(&self) -> u64 {
        self.done
    }

    /// The state events (dead-band openings and closings) located so far.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// The first [`MAX_EVENT_LOG`] state events, in time order.
    pub fn event_log(&self) -> &[ChainEvent] {
        &self.event_log
    }

    /// The current time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The current augmented state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The parameters the run simulates.
    pub fn params(&self) -> &ChainParams {
        &self.params
    }

    fn regime_of(&mut self, sides: Vec<i8>) -> usize {
        if let Some(&i) = self.regime_index.get(&sides) {
            return i;
        }
        let (a, c) = self.maps.regime(&sides);
        let whole = (self.regimes.len() < CACHED_REGIMES)
            .then(|| piece_maps(&a, self.maps.dim, self.h, &self.nodes, &self.weights));
        let power_sizes = (self.regimes.len() < CACHED_REGIMES)
            .then(|| power_sizes(&powers_of(&a, self.maps.dim), self.maps.dim));
        let dim = self.maps.dim;
        let a_columns: Vec<f64> = (0..dim * dim)
            .map(|i| a[(i % dim) * dim + i / dim])
            .collect();
        let delayed_forcing = self.delayed_forcing_of(&sides);
        let folded = whole.as_ref().map(|w| self.folded_of(w, &c));
        self.regimes.push(RegimeMaps {
            sides: sides.clone(),
            a_padded: pad_columns(&a_columns, dim),
            c_padded: pad_columns(&c, dim),
            a_columns,
            a,
            c,
            whole,
            folded,
            power_sizes,
            delayed_forcing,
        });
        let i = self.regimes.len() - 1;
        self.regime_index.insert(sides, i);
        i
    }

    /// The [`FoldedStep`] of a whole step's maps and the regime's constant forcing c_s.
    fn folded_of(&self, whole: &WholeStep, c: &[f64]) -> FoldedStep {
        let dim = self.maps.dim;
        let mut columns = Vec::new();
        let image = |m: &[f64], v: &[f64]| -> Vec<f64> {
            (0..dim)
                .map(|r| (0..dim).map(|j| m[r * dim + j] * v[j]).sum())
                .collect()
        };
        for j in 0..dim {
            columns.extend((0..dim).map(|r| whole.transition[r * dim + j]));
        }
        let mut constant = vec![0.0; dim];
        for n in &whole.nodes {
            for (o, v) in constant.iter_mut().zip(image(n, c)) {
                *o += v;
            }
        }
        columns.extend_from_slice(&constant);
        let maps = &self.maps;
        for n in &whole.nodes {
            for b in [&maps.b_u, &maps.b_rho, &maps.b1_u, &maps.b1_rho] {
                columns.extend(image(n, b));
            }
        }
        for &row in &self.delayed_rows_flat {
            for n in &whole.nodes {
                columns.extend((0..dim).map(|r| n[r * dim + row]));
            }
        }
        FoldedStep {
            columns: pad_columns(&columns, dim),
        }
    }

    /// Per delay, the rows of the delayed forcing any regime can reach (those of A_d and of
    /// the torques g_k of the upper modules with that delay).
    fn delayed_rows_of(&self) -> Vec<Vec<usize>> {
        let dim = self.maps.dim;
        self.maps
            .delayed
            .iter()
            .map(|(delay, a)| {
                (0..dim)
                    .filter(|&r| {
                        a[r * dim..(r + 1) * dim].iter().any(|v| *v != 0.0)
                            || self
                                .maps
                                .upper
                                .iter()
                                .any(|m| m.delay == *delay && m.torque[r] != 0.0)
                    })
                    .collect()
            })
            .collect()
    }

    /// D and e of every delay for a regime that held τ_d ago (see [`DelayedForcing`]).
    fn delayed_forcing_of(&self, sides: &[i8]) -> Vec<DelayedForcing> {
        let dim = self.maps.dim;
        self.maps
            .delayed
            .iter()
            .zip(&self.delayed_rows)
            .map(|((delay, a), rows)| {
                let mut d = Vec::with_capacity(rows.len() * dim);
                let mut e = Vec::with_capacity(rows.len());
                for &r in rows {
                    let mut row = a[r * dim..(r + 1) * dim].to_vec();
                    let mut offset = 0.0;
                    for (m, &s) in self.maps.upper.iter().zip(sides) {
                        if m.delay != *delay {
                            continue;
                        }
                        row[m.support_rate] += f64::from(s.abs()) * m.torque[r];
                        offset -= f64::from(s) * m.dead_band * m.torque[r];
                    }
                    d.extend_from_slice(&row);
                    e.push(offset);
                }
                DelayedForcing { d, e }
            })
            .collect()
    }

    /// Prepares the delayed forcing of the piece [p, q] at its quadrature nodes and its end
    /// when, for every delay, [p − τ_d, q − τ_d] is one stored piece (or lies before the
    /// run): then the delayed states at the nodes are fixed weights on that piece's jets,
    /// and the end's and the start's are its end and start jets. Returns whether it could.
    fn fill_aligned(&self, p: f64, q: f64) -> bool {
        let dim = self.maps.dim;
        let mut out = self.aligned.borrow_mut();
        let mut offset = 0;
        let mut z_buffer = self.scratch_jets.borrow_mut();
        let z = &mut z_buffer[..];
        for (di, ((delay, _), rows)) in self.maps.delayed.iter().zip(&self.delayed_rows).enumerate()
        {
            let r = rows.len();
            let block = &mut out[offset..offset + BLOCK * r];
            offset += BLOCK * r;
            let (ps, pe) = (p - delay, q - delay);
            let tol = ALIGNED * (q.abs() + delay);
            if pe <= self.t_start + tol {
                // Before the run: X = x0, constant, in the initial regime.
                let f = &self.regimes[self.initial_regime].delayed_forcing[di];
                for a in 0..r {
                    let row = &f.d[a * dim..(a + 1) * dim];
                    let v: f64 = row.iter().zip(&self.x0).map(|(d, x)| d * x).sum::<f64>() + f.e[a];
                    block[a * BLOCK..(a + 1) * BLOCK]
                        .copy_from_slice(&[v, v, v, v, v, 0.0, 0.0, v, 0.0, 0.0]);
                }
                continue;
            }
            let piece = match self.history.at(0.5 * (ps + pe)) {
                Past::In(piece)
                    if (piece.start - ps).abs() <= tol && (piece.end - pe).abs() <= tol =>
                {
                    piece
                }
                _ => return false,
            };
            let f = &self.regimes[piece.regime].delayed_forcing[di];
            let jets = piece.jets();
            let len = piece.end - piece.start;
            let computed;
            // A past whole substep (to 1e-9 h, as the folded step takes a piece) reads
            // with the substep's weights.
            let weights = if self.is_whole(len) {
                &self.whole_weights
            } else {
                computed = scaled_node_weights(&self.node_weights, len);
                &computed
            };
            match dim {
                4 => aligned_block::<4>(&f.d, &f.e, jets, weights, block),
                7 => aligned_block::<7>(&f.d, &f.e, jets, weights, block),
                10 => aligned_block::<10>(&f.d, &f.e, jets, weights, block),
                _ => aligned_block_any(&f.d, &f.e, jets, weights, block, z),
            }
        }
        true
    }

    /// Whether a piece of length `len` is a whole substep (to 1e-9 h): the folded step and
    /// the substep's cached maps and weights serve it.
    #[inline(always)]
    fn is_whole(&self, len: f64) -> bool {
        (len - self.h).abs() <= 1e-9 * self.h
    }

    /// Queues the breakpoints a kink of level `level` at `p` carries.
    fn carry(&mut self, p: f64, level: i8) {
        if level + 1 > MAX_CHAIN_BREAKPOINT_LEVEL {
            return;
        }
        let delays = self.maps.delays.clone();
        for d in delays {
            self.insert_breakpoint(p + d, level + 1);
        }
    }

    fn tolerance(t: f64) -> f64 {
        1e-12 + 4.0 * f64::EPSILON * t.abs()
    }

    fn insert_breakpoint(&mut self, t: f64, level: i8) {
        let tol = Self::tolerance(t);
        if let Some(b) = self.breakpoints.iter_mut().find(|b| (b.0 - t).abs() <= tol) {
            b.1 = b.1.min(level);
            return;
        }
        let at = self.breakpoints.partition_point(|b| b.0 < t);
        self.breakpoints.insert(at, (t, level));
    }

    /// Integrates one piece [t, q] (q > t), cutting it at the first state event.
    fn piece(&mut self, q: f64) {
        let p = self.t;
        let mid = 0.5 * (p + q);
        let aligned = self.fill_aligned(p, q);
        if !self.jets_valid {
            let mut jets = std::mem::take(&mut self.jets);
            jets.resize(4 * self.maps.dim, 0.0);
            let source = if aligned {
                DelayedSource::Start
            } else {
                DelayedSource::History
            };
            self.jets_into(p, &self.x, self.regime, mid, &mut jets, source);
            self.jets = jets;
        }
        let len = q - p;
        let dim = self.maps.dim;
        let mut xq = std::mem::take(&mut self.spare_x);
        xq.resize(dim, 0.0);
        self.propagate_into(&self.x, p, len, self.regime, &mut xq, aligned);
        let mut left = std::mem::take(&mut self.spare_jets);
        left.resize(4 * dim, 0.0);
        let source = if aligned {
            DelayedSource::End
        } else {
            DelayedSource::History
        };
        self.jets_into(q, &xq, self.regime, mid, &mut left, source);
        if let Some((tau, level, new_side, module)) = self.find_event(p, q, &left) {
            let te = self.locate(p, q, tau, level, module);
            if te - p <= Self::tolerance(p) && self.stalls < MAX_STALLS {
                // The band changes side at the piece's start: switch without advancing.
                self.stalls += 1;
            } else if te - p <= Self::tolerance(p) {
                // Repeated switching at one instant (a tangency): take the piece as it is.
                self.stalls = 0;
                self.push_piece(p, q, &left);
                self.x = xq;
                self.t = q;
                self.jets = left;
                self.jets_valid = true;
                return;
            } else if q - te > Self::tolerance(q) {
                let xe = self.propagate(&self.x, p, te - p, self.regime);
                let left_e = self.jets_at(te, &xe, self.regime, 0.5 * (p + te));
                self.push_piece(p, te, &left_e);
                self.x = xe;
                self.t = te;
            } else {
                self.push_piece(p, q, &left);
                self.x = xq;
                self.t = q;
            }
            let mut sides = self.regimes[self.regime].sides.clone();
            sides[module] = new_side;
            self.regime = self.regime_of(sides);
            self.jets_valid = false;
            self.events += 1;
            if self.event_log.len() < MAX_EVENT_LOG {
                self.event_log.push(ChainEvent {
                    t: self.t,
                    joint: module + 1,
                    side: new_side,
                });
            }
            if self.t > p {
                self.stalls = 0;
            }
            let at = self.t;
            self.carry(at, 0);
            return;
        }
        self.stalls = 0;
        self.push_piece(p, q, &left);
        self.spare_x = std::mem::replace(&mut self.x, xq);
        self.t = q;
        self.spare_jets = std::mem::replace(&mut self.jets, left);
        self.jets_valid = true;
    }

    fn push_piece(&mut self, p: f64, q: f64, left: &[f64]) {
        if self.maps.delays.is_empty() {
            return;
        }
        self.history.push(p, q, self.regime, &self.jets, left);
    }

    /// Integrates from the current time to `end`, splitting at kinks, breakpoints and events.
    fn integrate_to(&mut self, end: f64) {
        let tol_end = Self::tolerance(end);
        while self.t < end {
            // Everything due now (within the tolerance) is a kink at the current time.
            let tol = Self::tolerance(self.t);
            while self.next_kink <= self.t + tol {
                let k = self.next_kink;
                self.carry(k, self.kinks.level() - 1);
                self.next_kink = self
                    .kinks
                    .next_after(k.max(self.t))
                    .unwrap_or(f64::INFINITY);
                self.jets_valid = false;
            }
            while self
                .breakpoints
                .first()
                .is_some_and(|b| b.0 <= self.t + tol)
            {
                let (b, level) = self.breakpoints.remove(0);
                self.carry(b, level);
                self.jets_valid = false;
            }
            let mut stop = end;
            if self.next_kink < stop {
                stop = self.next_kink;
            }
            if let Some(b) = self.breakpoints.first() {
                if b.0 < stop {
                    stop = b.0;
                }
            }
            if end - stop <= tol_end {
                stop = end;
            }
            self.piece(stop);
        }
        self.t = end;
    }

    /// One output step.
    fn step(&mut self) {
        let k = self.done;
        let base = self.t_start + k as f64 * self.dt;
        for j in 1..=self.substeps {
            let end = if j == self.substeps {
                self.t_start + (k + 1) as f64 * self.dt
            } else {
                base + f64::from(j) * self.h
            };
            self.integrate_to(end);
        }
        self.done += 1;
    }

    /// The current row.
    pub fn row(&self) -> ChainRow {
        ChainRow {
            t: self.t,
            u: self.input.value(self.t),
            state: self.x.clone(),
        }
    }

    /// Runs to the end and returns the final row.
    pub fn run_to_end(&mut self) -> ChainRow {
        self.started = true;
        while self.done < self.steps {
            self.step();
        }
        self.row()
    }

    /// X at `t` ≤ now from the history (the left limit at a kink), x0 before the run;
    /// with the tilt speed u(t) (0 before the run). For delayed outputs (the torques).
    pub fn past_state(&self, t: f64) -> (Vec<f64>, f64) {
        let dim = self.maps.dim;
        if t >= self.t {
            return (self.x.clone(), self.input.value(self.t));
        }
        if t < self.t_start {
            return (self.x0.clone(), 0.0);
        }
        let mut out = vec![0.0; dim];
        self.past_into(t, t, 1, &mut out);
        (out, self.input.value(t))
    }
}

impl Iterator for ChainSimulation<'_> {
    type Item = ChainRow;

    fn next(&mut self) -> Option<ChainRow> {
        if !self.started {
            self.started = true;
            return Some(self.row());
        }
        if self.done >= self.steps {
            return None;
        }
        self.step();
        Some(self.row())
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = (self.steps - self.done) as usize + usize::from(!self.started);
        (left, Some(left))
    }
}
