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

/// Which instants a sinusoid's phase is asked at ([`ChainSimulation::sin_cos`]): the
/// present (the run's t) or τ_1 back (module 1's delayed input). Each advances by whole
/// substeps between its asks, so each remembers its last instant.
#[derive(Clone, Copy)]
enum Line {
    Now = 0,
    Delayed = 1,
}

/// Relative tolerance (in units of the times involved) for a past piece to be the current
/// piece shifted by a delay: the breakpoints the delays carry make them coincide up to the
/// rounding of t + τ − τ.
const ALIGNED: f64 = 16.0 * f64::EPSILON;

/// e^{A s} row-major (nalgebra's scaling and squaring).
fn expm(a: &[f64], dim: usize, s: f64) -> Vec<f64> {
    let m = DMatrix::from_row_slice(dim, dim, a) * s;
    let e = m.exp();
    let mut out = vec![0.0; dim * dim];
    for r in 0..dim {
        for c in 0..dim {
            out[r * dim + c] = e[(r, c)];
        }
    }
    out
}

/// The maps of one piece length: e^{A L} and L w_i e^{A L (1 − c_i)}.
fn piece_maps(
    a: &[f64],
    dim: usize,
    len: f64,
    nodes: &[f64; NODES],
    weights: &[f64; NODES],
) -> WholeStep {
    let transition = expm(a, dim, len);
    let nodes = std::array::from_fn(|i| {
        let mut e = expm(a, dim, len * (1.0 - nodes[i]));
        for v in &mut e {
            *v *= len * weights[i];
        }
        e
    });
    WholeStep { transition, nodes }
}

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
    /// The substep h, and [`scaled_node_weights`] for it.
    whole_len: f64,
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
            whole_len: h,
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
            let weights = if (len - self.whole_len).abs() <= 1e-9 * self.whole_len {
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

    /// The input's jets [u, u̇, ü] and ρ_1's at `t` on the branch holding at `reference`
    /// (zero before the run); `line`: whether `t` is the present or τ_1 back ([`Line`]).
    fn input_jets(&self, t: f64, reference: f64, line: Line) -> ([f64; 3], [f64; 3]) {
        if reference < self.t_start {
            return ([0.0; 3], [0.0; 3]);
        }
        let (u, u_reference) = match self.harmonic {
            Some(hm) => {
                let (s, c) = self.sin_cos(t, line);
                let (trig, slope) = if hm.sine { (s, c) } else { (c, -s) };
                let (a, w) = (hm.amplitude, hm.omega);
                let u = hm.offset + a * trig;
                // The branch of ρ_1 that holds at `reference` (no kink lies between it and
                // t) is the one of u(t) unless u(t) is at ±θ_1 (then t is the kink).
                let theta = self.maps.first_dead_band;
                let u_reference = if (u.abs() - theta).abs() > 1e-9 * (theta + u.abs()) {
                    u
                } else {
                    let (s, c) = (hm.omega * reference + hm.phase).sin_cos();
                    hm.offset + a * if hm.sine { s } else { c }
                };
                ([u, a * w * slope, -a * w * w * trig], u_reference)
            }
            None => (
                input_jet(self.input, t, reference),
                self.input.value(reference),
            ),
        };
        let band = dead_band_jet(u, self.maps.first_dead_band, u_reference);
        (u, band)
    }

    /// sin and cos of the sinusoid's phase ω t + φ on `line`, which remembers the last
    /// instant asked (a substep's end is the next one's start). An instant a whole substep
    /// after the remembered one (to 1e-9 h) is reached by rotating that one's phase by ω h
    /// and then by the small remainder ε = ω (t − t₀ − h) (sin ε = ε and cos ε = 1 to
    /// ε²/2 ≤ 1e-16 ε); after [`RESYNC`] rotations the phase is evaluated directly again, so
    /// the rotations' rounding (an ulp each) stays below the rounding of ω t + φ itself
    /// (ω t ulp(1) at the run's times).
    fn sin_cos(&self, t: f64, line: Line) -> (f64, f64) {
        let slot = &self.trig_cache[line as usize];
        let (t0, s0, c0, age) = slot.get();
        if t0 == t {
            return (s0, c0);
        }
        let hm = self.harmonic.expect("sin_cos is only asked for a sinusoid");
        let h = self.h;
        let (s, c, age) = if age < RESYNC && ((t - t0) - h).abs() <= 1e-9 * h {
            let (cr, sr) = self.step_rotation;
            let (s1, c1) = (s0 * cr + c0 * sr, c0 * cr - s0 * sr);
            let eps = hm.omega * ((t - t0) - h);
            (s1 + eps * c1, c1 - eps * s1, age + 1)
        } else {
            let (s, c) = (hm.omega * t + hm.phase).sin_cos();
            (s, c, 0)
        };
        slot.set((t, s, c, age));
        (s, c)
    }

    /// F and, when `order` is 3, F′ and F″ at `t` (branches and history pieces by
    /// `reference`), for `regime`, into `out` (3 slices of dim).
    ///
    /// `given`: u(t) and u(t − τ_1) when the caller has them (order 1 only).
    #[allow(clippy::too_many_arguments)]
    fn forcing(
        &self,
        t: f64,
        reference: f64,
        regime: usize,
        order: usize,
        out: &mut [f64],
        given: Option<(f64, f64)>,
        source: DelayedSource,
    ) {
        let dim = self.maps.dim;
        out.iter_mut().for_each(|v| *v = 0.0);
        let (f0, rest) = out.split_at_mut(dim);
        f0.copy_from_slice(&self.regimes[regime].c);
        let (u, band) = if order == 1 {
            if reference < self.t_start {
                ([0.0; 3], [0.0; 3])
            } else {
                let u = given.map_or_else(|| self.input.value(t), |g| g.0);
                (
                    [u, 0.0, 0.0],
                    [dead_band(u, self.maps.first_dead_band), 0.0, 0.0],
                )
            }
        } else {
            self.input_jets(t, reference, Line::Now)
        };
        let maps = &self.maps;
        let mut parts: [&mut [f64]; 3] = if order == 1 {
            [f0, &mut [], &mut []]
        } else {
            let (f1, f2) = rest.split_at_mut(dim);
            [f0, f1, &mut f2[..dim]]
        };
        for j in 0..order {
            axpy(u[j], &maps.b_u, parts[j]);
            axpy(band[j], &maps.b_rho, parts[j]);
        }
        if maps.input_delay > 0.0 {
            let d = maps.input_delay;
            let (u, band) = if order == 1 {
                if reference - d < self.t_start {
                    ([0.0; 3], [0.0; 3])
                } else {
                    let u = given.map_or_else(|| self.input.value(t - d), |g| g.1);
                    (
                        [u, 0.0, 0.0],
                        [dead_band(u, maps.first_dead_band), 0.0, 0.0],
                    )
                }
            } else {
                self.input_jets(t - d, reference - d, Line::Delayed)
            };
            for j in 0..order {
                axpy(u[j], &maps.b1_u, parts[j]);
                axpy(band[j], &maps.b1_rho, parts[j]);
            }
        }
        if maps.delays.is_empty() {
            return;
        }
        if !matches!(source, DelayedSource::History) {
            let aligned = self.aligned.borrow();
            let mut offset = 0;
            for rows in &self.delayed_rows {
                let r = rows.len();
                let block = &aligned[offset..offset + BLOCK * r];
                offset += BLOCK * r;
                for (j, part) in parts.iter_mut().enumerate().take(order) {
                    let slot = match source {
                        DelayedSource::Node(i) => i,
                        DelayedSource::Start => 7 + j,
                        _ => 4 + j,
                    };
                    for (a, &row) in rows.iter().enumerate() {
                        part[row] += block[a * BLOCK + slot];
                    }
                }
            }
            return;
        }
        let mut past_buffer = self.scratch_past.borrow_mut();
        let past = &mut past_buffer[..3 * dim];
        for ((delay, _), a) in maps.delayed.iter().zip(&self.delayed_sparse) {
            let (tp, rp) = (t - delay, reference - delay);
            let regime_then = self.past_into(tp, rp, order, past);
            for j in 0..order {
                a.mul_add(&past[j * dim..(j + 1) * dim], parts[j]);
            }
            let sides = &self.regimes[regime_then].sides;
            for (m, &s) in maps.upper.iter().zip(sides) {
                if m.delay != *delay {
                    continue;
                }
                let open = f64::from(s.abs());
                for j in 0..order {
                    let mut z = open * past[j * dim + m.support_rate];
                    if j == 0 {
                        z -= f64::from(s) * m.dead_band;
                    }
                    axpy(z, &m.torque, parts[j]);
                }
            }
        }
    }

    /// [`Self::forcing`] of order 3 at the end of the piece [`Self::fill_aligned`] prepared,
    /// in one pass over the rows.
    fn end_forcing(&self, t: f64, reference: f64, regime: usize, out: &mut [f64]) {
        let dim = self.maps.dim;
        let maps = &self.maps;
        let (u, band) = self.input_jets(t, reference, Line::Now);
        let (ud, band_d) = if maps.input_delay > 0.0 {
            self.input_jets(
                t - maps.input_delay,
                reference - maps.input_delay,
                Line::Delayed,
            )
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let c = &self.regimes[regime].c;
        for (j, part) in out.chunks_exact_mut(dim).enumerate() {
            let constant = if j == 0 { 1.0 } else { 0.0 };
            for r in 0..dim {
                part[r] = constant * c[r]
                    + u[j] * maps.b_u[r]
                    + band[j] * maps.b_rho[r]
                    + ud[j] * maps.b1_u[r]
                    + band_d[j] * maps.b1_rho[r];
            }
        }
        let aligned = self.aligned.borrow();
        let mut offset = 0;
        for rows in &self.delayed_rows {
            let r = rows.len();
            let block = &aligned[offset..offset + BLOCK * r];
            offset += BLOCK * r;
            for (j, part) in out.chunks_exact_mut(dim).enumerate() {
                for (a, &row) in rows.iter().enumerate() {
                    part[row] += block[a * BLOCK + 4 + j];
                }
            }
        }
    }

    /// X (and X′, X″ if `order` is 3) at the past instant `t` (piece by `reference`) into
    /// `out`; returns the regime that held there.
    fn past_into(&self, t: f64, reference: f64, order: usize, out: &mut [f64]) -> usize {
        let dim = self.maps.dim;
        match self.history.at(reference) {
            Past::Before => {
                out[..dim].copy_from_slice(&self.x0);
                out[dim..].iter_mut().for_each(|v| *v = 0.0);
                self.initial_regime
            }
            Past::In(piece) => {
                if order == 1 {
                    piece.value_into(&self.unit, t, &mut out[..dim]);
                } else {
                    let (v, rest) = out.split_at_mut(dim);
                    let (d1, d2) = rest.split_at_mut(dim);
                    piece.jets_into(&self.unit, t, v, d1, &mut d2[..dim]);
                }
                piece.regime
            }
        }
    }

    /// [X, X′, X″, X‴] at `t` for state `x` in `regime` (one-sided by `reference`).
    fn jets_at(&self, t: f64, x: &[f64], regime: usize, reference: f64) -> Jets {
        let mut jets = vec![0.0; 4 * self.maps.dim];
        self.jets_into(t, x, regime, reference, &mut jets, DelayedSource::History);
        jets
    }

    /// [`Self::jets_at`] into `jets` (4 dim), the delayed forcing from `source`.
    fn jets_into(
        &self,
        t: f64,
        x: &[f64],
        regime: usize,
        reference: f64,
        jets: &mut [f64],
        source: DelayedSource,
    ) {
        let dim = self.maps.dim;
        if matches!(source, DelayedSource::End) {
            match dim {
                4 => return self.end_jets_fixed::<4, 4>(t, x, regime, reference, jets),
                7 => return self.end_jets_fixed::<7, 8>(t, x, regime, reference, jets),
                10 => return self.end_jets_fixed::<10, 12>(t, x, regime, reference, jets),
                _ => {}
            }
        }
        let mut f_buffer = self.scratch_jets.borrow_mut();
        let f = &mut f_buffer[..3 * dim];
        if matches!(source, DelayedSource::End) {
            self.end_forcing(t, reference, regime, f);
        } else {
            self.forcing(t, reference, regime, 3, f, None, source);
        }
        let a = &self.regimes[regime].a_columns;
        // By derivative first (each X⁽ʲ⁺¹⁾ = A_s X⁽ʲ⁾ + F⁽ʲ⁾ a column sum), then by component.
        let mut by_derivative = [0.0; 4 * MAX_DIM];
        let by_derivative = &mut by_derivative[..4 * dim];
        by_derivative[..dim].copy_from_slice(x);
        for j in 0..3 {
            let (lower, upper) = by_derivative.split_at_mut((j + 1) * dim);
            let prev = &lower[j * dim..];
            let next = &mut upper[..dim];
            next.copy_from_slice(&f[j * dim..(j + 1) * dim]);
            add_columns(a, prev, next);
        }
        for (i, component) in jets.chunks_exact_mut(4).enumerate() {
            for (k, v) in component.iter_mut().enumerate() {
                *v = by_derivative[k * dim + i];
            }
        }
    }

    /// [`Self::jets_into`] at the end of the piece [`Self::fill_aligned`] prepared
    /// ([`Self::end_forcing`], then X⁽ʲ⁺¹⁾ = A_s X⁽ʲ⁾ + F⁽ʲ⁾) for a state of `D` entries, the
    /// same sums in the same order on arrays of compile-time length `P` = [`padded`]`(D)`
    /// whose padding lanes stay exactly zero.
    fn end_jets_fixed<const D: usize, const P: usize>(
        &self,
        t: f64,
        x: &[f64],
        regime: usize,
        reference: f64,
        jets: &mut [f64],
    ) {
        let mut prev = [0.0; P];
        prev[..D].copy_from_slice(&x[..D]);
        let derivatives = with_avx!(self.end_jets_body::<D, P>(t, &prev, regime, reference));
        let (jets, _) = jets.as_chunks_mut::<4>();
        let jets: &mut [[f64; 4]; D] = jets.try_into().expect("D components");
        for (i, component) in jets.iter_mut().enumerate() {
            *component = [
                x[i],
                derivatives[0][i],
                derivatives[1][i],
                derivatives[2][i],
            ];
        }
    }

    /// X′, X″, X‴ on all `P` lanes (returned whole, so that LLVM keeps each column whole
    /// vectors), from X padded.
    #[inline(always)]
    fn end_jets_body<const D: usize, const P: usize>(
        &self,
        t: f64,
        x: &[f64; P],
        regime: usize,
        reference: f64,
    ) -> [[f64; P]; 3] {
        let maps = &self.maps;
        let (u, band) = self.input_jets(t, reference, Line::Now);
        let (ud, band_d) = if maps.input_delay > 0.0 {
            self.input_jets(
                t - maps.input_delay,
                reference - maps.input_delay,
                Line::Delayed,
            )
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let r = &self.regimes[regime];
        let c: &[f64; P] = r.c_padded[..].try_into().expect("P entries");
        let (inputs, _) = self.inputs_padded.as_chunks::<P>();
        let [b_u, b_rho, b1_u, b1_rho]: &[[f64; P]; 4] =
            inputs.try_into().expect("four input columns");
        let (a, _) = r.a_padded.as_chunks::<P>();
        let a: &[[f64; P]; D] = a.try_into().expect("D columns");
        let aligned = self.aligned.borrow();
        let mut prev = *x;
        let mut out = [[0.0; P]; 3];
        for (j, out) in out.iter_mut().enumerate() {
            let constant = if j == 0 { 1.0 } else { 0.0 };
            let mut next: [f64; P] = std::array::from_fn(|i| {
                constant * c[i]
                    + u[j] * b_u[i]
                    + band[j] * b_rho[i]
                    + ud[j] * b1_u[i]
                    + band_d[j] * b1_rho[i]
            });
            for (&row, block) in self
                .delayed_rows_flat
                .iter()
                .zip(aligned.chunks_exact(BLOCK))
            {
                next[row] += block[4 + j];
            }
            for c in 0..D {
                for i in 0..P {
                    next[i] += prev[c] * a[c][i];
                }
            }
            *out = next;
            prev = next;
        }
        out
    }

    /// X(p + len) from X(p) = `x` in `regime` (the piece's branches by its midpoint).
    fn propagate(&self, x: &[f64], p: f64, len: f64, regime: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.maps.dim];
        self.propagate_into(x, p, len, regime, &mut out, false);
        out
    }

    /// [`Self::propagate`] into `out` (dim); `aligned`: the delayed forcing at the nodes is
    /// the one [`Self::fill_aligned`] prepared for this piece.
    fn propagate_into(
        &self,
        x: &[f64],
        p: f64,
        len: f64,
        regime: usize,
        out: &mut [f64],
        aligned: bool,
    ) {
        let dim = self.maps.dim;
        let maps_owned;
        let r = &self.regimes[regime];
        let whole = (len - self.h).abs() <= 1e-9 * self.h;
        if let (true, true, Some(folded)) = (aligned, whole, &r.folded) {
            self.folded_step(folded, x, p, len, out);
            return;
        }
        let step: &WholeStep = match (&r.whole, &r.power_sizes) {
            (Some(w), _) if whole => w,
            (_, Some(sizes)) => {
                self.propagate_series(x, p, len, regime, sizes, out, aligned);
                return;
            }
            _ => {
                maps_owned = piece_maps(&r.a, dim, len, &self.nodes, &self.weights);
                &maps_owned
            }
        };
        out.iter_mut().for_each(|v| *v = 0.0);
        mat_vec_add(&step.transition, x, out);
        let mid = p + 0.5 * len;
        let mut f_buffer = [0.0; MAX_DIM];
        let f = &mut f_buffer[..dim];
        let given = self.node_inputs(p, len, whole);
        for i in 0..NODES {
            let at_node = given.map(|(now, then)| (now[i], then[i]));
            let source = if aligned {
                DelayedSource::Node(i)
            } else {
                DelayedSource::History
            };
            self.forcing(p + self.nodes[i] * len, mid, regime, 1, f, at_node, source);
            mat_vec_add(&step.nodes[i], f, out);
        }
    }

    /// [`Self::propagate_into`] on a piece of a cached regime shorter than a substep, with
    /// the transition and the node maps summed as one Taylor series:
    /// e^{A L} x + Σ_i L w_i e^{A L (1 − c_i)} F_i = Σ_k (L^k / k!) A^k v_k with
    /// v_k = x + Σ_i L w_i (1 − c_i)^k F_i, by Horner's rule
    /// (w_K = v_K, w_{k−1} = v_{k−1} + (L / k) A w_k), K + 1 the terms [`taylor_terms`]
    /// keeps: K products A w instead of the five maps' matrices.
    #[allow(clippy::too_many_arguments)]
    fn propagate_series(
        &self,
        x: &[f64],
        p: f64,
        len: f64,
        regime: usize,
        sizes: &[f64],
        out: &mut [f64],
        aligned: bool,
    ) {
        let dim = self.maps.dim;
        let mid = p + 0.5 * len;
        let mut f_buffer = [[0.0; MAX_DIM]; NODES];
        let given = self.node_inputs(p, len, false);
        for (i, f) in f_buffer.iter_mut().enumerate() {
            let at_node = given.map(|(now, then)| (now[i], then[i]));
            let source = if aligned {
                DelayedSource::Node(i)
            } else {
                DelayedSource::History
            };
            self.forcing(
                p + self.nodes[i] * len,
                mid,
                regime,
                1,
                &mut f[..dim],
                at_node,
                source,
            );
        }
        let terms = taylor_terms(sizes, dim, len);
        // scales[k][i] = L w_i (1 − c_i)^k.
        let mut scales = [[0.0; NODES]; TAYLOR_DEGREE + 1];
        scales[0] = std::array::from_fn(|i| len * self.weights[i]);
        for k in 1..terms {
            scales[k] = std::array::from_fn(|i| scales[k - 1][i] * (1.0 - self.nodes[i]));
        }
        let a = &self.regimes[regime].a_columns;
        let mut buffers = [[0.0; MAX_DIM]; 3];
        let [w, v, scaled] = &mut buffers;
        let (mut w, mut v, scaled) = (&mut w[..dim], &mut v[..dim], &mut scaled[..dim]);
        for k in (0..terms).rev() {
            v.copy_from_slice(x);
            for (f, &s) in f_buffer.iter().zip(&scales[k]) {
                axpy(s, &f[..dim], v);
            }
            if k + 1 < terms {
                let step = len / (k + 1) as f64;
                for (o, wi) in scaled.iter_mut().zip(w.iter()) {
                    *o = step * wi;
                }
                add_columns(a, scaled, v);
            }
            std::mem::swap(&mut w, &mut v);
        }
        out.copy_from_slice(w);
    }

    /// X(p + h) = G k for a whole aligned substep ([`FoldedStep`]).
    fn folded_step(&self, folded: &FoldedStep, x: &[f64], p: f64, len: f64, out: &mut [f64]) {
        let mut k_buffer = self.scratch_fold.borrow_mut();
        let k = &mut *k_buffer;
        let dim = x.len();
        k.resize(folded.columns.len() / padded(dim), 0.0);
        k[..dim].copy_from_slice(x);
        k[dim] = 1.0;
        let mid = p + 0.5 * len;
        let maps = &self.maps;
        let delay = maps.input_delay;
        let theta = maps.first_dead_band;
        // The input now and τ_1 back at the nodes (zero before the run).
        let (now, then) = self.node_inputs(p, len, true).unwrap_or_else(|| {
            let at = |t: f64| std::array::from_fn(|i| self.input.value(t + self.nodes[i] * len));
            (
                at(p),
                if delay > 0.0 {
                    at(p - delay)
                } else {
                    [0.0; NODES]
                },
            )
        });
        let now_on = mid >= self.t_start;
        let then_on = delay > 0.0 && mid - delay >= self.t_start;
        let (inputs, rest) = k[dim + 1..].split_at_mut(4 * NODES);
        for ((slot, &now), &then) in inputs.chunks_exact_mut(4).zip(&now).zip(&then) {
            let now = if now_on { now } else { 0.0 };
            let then = if then_on { then } else { 0.0 };
            slot.copy_from_slice(&[now, dead_band(now, theta), then, dead_band(then, theta)]);
        }
        let aligned = self.aligned.borrow();
        for (slot, block) in rest
            .chunks_exact_mut(NODES)
            .zip(aligned.chunks_exact(BLOCK))
        {
            slot.copy_from_slice(&block[..NODES]);
        }
        padded_columns_product(&folded.columns, k, out);
    }

    /// A sinusoid's values at the piece's nodes, now and τ_1 earlier, by rotating the phase
    /// at the piece's start (two sin_cos a piece instead of eight cos); `None` for the
    /// other inputs.
    fn node_inputs(&self, p: f64, len: f64, whole: bool) -> Option<([f64; NODES], [f64; NODES])> {
        let hm = self.harmonic?;
        let computed;
        let rotation = if whole {
            &self.node_rotation
        } else {
            computed = std::array::from_fn(|i| {
                let (s, c) = (hm.omega * self.nodes[i] * len).sin_cos();
                (c, s)
            });
            &computed
        };
        let at = |t0: f64, line: Line| -> [f64; NODES] {
            let (s, c) = self.sin_cos(t0, line);
            std::array::from_fn(|i| {
                let (cr, sr) = rotation[i];
                let trig = if hm.sine {
                    s * cr + c * sr
                } else {
                    c * cr - s * sr
                };
                hm.offset + hm.amplitude * trig
            })
        };
        let then = if self.maps.input_delay > 0.0 {
            at(p - self.maps.input_delay, Line::Delayed)
        } else {
            [0.0; NODES]
        };
        Some((at(p, Line::Now), then))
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

    /// The first sample σ of the piece's Hermite interpolant of a support rate that leaves
    /// its band side: (σ bracket end, level crossed, new side, module).
    fn find_event(&self, p: f64, q: f64, left: &[f64]) -> Option<((f64, f64), f64, i8, usize)> {
        let sides = &self.regimes[self.regime].sides;
        let mut best: Option<((f64, f64), f64, i8, usize)> = None;
        for (k, m) in self.maps.upper.iter().enumerate() {
            if m.dead_band == 0.0 {
                continue;
            }
            let i = m.support_rate;
            let jets = [
                self.jets[4 * i],
                self.jets[4 * i + 1],
                self.jets[4 * i + 2],
                self.jets[4 * i + 3],
                left[4 * i],
                left[4 * i + 1],
                left[4 * i + 2],
                left[4 * i + 3],
            ];
            let poly = crate::delayed::history::hermite_coefficients(q - p, jets);
            let s = sides[k];
            let theta = m.dead_band;
            let outside = |v: f64| match s {
                0 => v > theta || v < -theta,
                1 => v < theta,
                _ => v > -theta,
            };
            // The samples lie in c₀ ± Σ_{k≥1} |c_k| (σ ∈ [0, 1]), widened by far more than
            // the rounding of their evaluation: when that range and the end value stay on
            // the band's side, no sample leaves it and none is evaluated.
            let spread: f64 = poly[1..].iter().map(|c| c.abs()).sum();
            let margin = 1e-12 * (poly[0].abs() + spread);
            let (low, high) = (poly[0] - spread - margin, poly[0] + spread + margin);
            let stays = match s {
                0 => high <= theta && low >= -theta,
                1 => low >= theta,
                _ => high <= -theta,
            };
            if stays && !outside(left[4 * i]) {
                continue;
            }
            let mut prev = 0.0;
            for j in 1..=8 {
                let sigma = f64::from(j) / 8.0;
                let v = if j == 8 {
                    left[4 * i]
                } else {
                    eval(&poly, sigma)
                };
                if outside(v) {
                    let (level, new_side) = match s {
                        0 if v > theta => (theta, 1),
                        0 => (-theta, -1),
                        _ => (f64::from(s) * theta, 0),
                    };
                    if best.is_none_or(|b| sigma < b.0 .1) {
                        best = Some(((prev, sigma), level, new_side, k));
                    }
                    break;
                }
                prev = sigma;
            }
        }
        best.map(|((a, b), level, new_side, k)| {
            // Bisect the interpolant for the first crossing in [a, b].
            let i = self.maps.upper[k].support_rate;
            let jets = [
                self.jets[4 * i],
                self.jets[4 * i + 1],
                self.jets[4 * i + 2],
                self.jets[4 * i + 3],
                left[4 * i],
                left[4 * i + 1],
                left[4 * i + 2],
                left[4 * i + 3],
            ];
            let poly = crate::delayed::history::hermite_coefficients(q - p, jets);
            let g = |s: f64| eval(&poly, s) - level;
            let (mut lo, mut hi) = (a, b);
            let g_hi = g(hi);
            for _ in 0..80 {
                let m = 0.5 * (lo + hi);
                if m <= lo || m >= hi {
                    break;
                }
                if (g(m) > 0.0) == (g_hi > 0.0) {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            ((lo, hi), level, new_side, k)
        })
    }

    /// Newton's method on the propagated solution for the crossing of `level` by module
    /// `k`'s support rate, from the interpolant's bracket.
    fn locate(&self, p: f64, q: f64, bracket: (f64, f64), level: f64, k: usize) -> f64 {
        let len = q - p;
        let i = self.maps.upper[k].support_rate;
        let dim = self.maps.dim;
        let mut te = p + 0.5 * (bracket.0 + bracket.1) * len;
        let a = &self.regimes[self.regime].a;
        let mut f = vec![0.0; dim];
        for _ in 0..8 {
            let xe = self.propagate(&self.x, p, te - p, self.regime);
            self.forcing(
                te,
                0.5 * (p + te),
                self.regime,
                1,
                &mut f,
                None,
                DelayedSource::History,
            );
            let row = &a[i * dim..(i + 1) * dim];
            let slope: f64 = row.iter().zip(&xe).map(|(a, b)| a * b).sum::<f64>() + f[i];
            let g = xe[i] - level;
            if slope == 0.0 || !slope.is_finite() {
                break;
            }
            let step = g / slope;
            let next = (te - step).clamp(p, q);
            let moved = (next - te).abs();
            te = next;
            if moved < 1e-13 {
                break;
            }
        }
        te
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

fn eval(c: &[f64; 8], s: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, v| acc * s + v)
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
