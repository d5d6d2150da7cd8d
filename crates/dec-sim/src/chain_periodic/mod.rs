//! The periodic steady state of an N-link chain under a periodic tilt (PRTS or cosine) by
//! its period map (`docs/multilink.md`, "The period map").
//!
//! The chain with non-zero upper dead bands is nonlinear (module k ≥ 2's band acts on the
//! state φ′_{k−1}), so its periodic orbit is not a resolvent formula. With the delays the
//! state at the start of a cycle is the history segment; discretised on the grid t_j = j h
//! of `flow.rs` it is the vector Y = (X(−H h), …, X(0)) without the platform tilt (which is
//! the stimulus's own, φ_0 = ∫u). The period map P runs the grid flow over K cycles
//! (K T ≥ H h, K = 1 unless a cycle is shorter than the history) and returns the history
//! segment at the end; the orbit is its fixed point, P(Y) = Y, found by Newton's method
//!
//! (DP − I) δ = −(P(Y) − Y),  Y ← Y + δ,
//!
//! with the exact derivative DP of the discrete flow (`flow.rs`: the tangent of each
//! exponential piece; the saltation matrix at each dead-band switch is the identity since
//! the band is continuous), applied matrix-free and inverted by GMRES. The start is one
//! period map from rest. Converged when ‖P(Y) − Y‖_∞ ≤ 1e-10 ‖Y‖_∞ + 1e-15; at most
//! [`MAX_NEWTON_STEPS`] steps, else [`ChainPeriodicError::NotConverged`] (never an
//! unconverged orbit).
//!
//! The Fourier coefficients of each segment's angle over one cycle are exact integrals of
//! the cubic Hermite interpolant through the grid values of φ_i and φ′_i (both states),
//! by 4-point Gauss–Legendre per grid cell (exact for the cubic times a linear phase to
//! O((ω h)⁸)).

pub(crate) mod flow;
pub mod frf;
pub(crate) mod krylov;
pub mod sweep;

use num_complex::Complex64;
use serde::Serialize;
use thiserror::Error;

use dec_model::cancel::{Cancel, Cancelled};
use dec_model::chain::{rate, ChainParams};
use dec_signal::prts::PrtsStimulus;

use crate::chain_sim::maps::ChainMaps;
use crate::quadrature::{gauss_legendre, NODES};
use flow::{Flow, Forcing};

/// Most Newton steps of the period map.
pub const MAX_NEWTON_STEPS: usize = 30;

/// Most GMRES iterations per Newton step.
pub const MAX_GMRES_ITERATIONS: usize = 80;

/// Most grid steps one period map may take (K cycles of M steps).
pub const MAX_PERIOD_STEPS: usize = 4_000_000;

/// The default grid step, s.
pub const DEFAULT_GRID_STEP: f64 = 1e-3;

/// Why a periodic orbit is not given.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainPeriodicError {
    /// The parameters are invalid.
    #[error("{0}")]
    Chain(#[from] dec_model::chain::ChainError),
    /// The stimulus is invalid.
    #[error("{0}")]
    Input(String),
    /// The grid is too fine for the cap.
    #[error("the period map would take {steps} grid steps, above the limit of {limit}")]
    TooMuchWork {
        /// Steps wanted.
        steps: f64,
        /// The cap.
        limit: usize,
    },
    /// The computation was stopped by its [`Cancel`] token.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
    /// Newton's method on the period map did not converge.
    #[error(
        "Newton's method on the period map did not converge: residual {residual:e} after \
         {steps} steps (no attracting or isolated periodic orbit found)"
    )]
    NotConverged {
        /// Steps taken.
        steps: usize,
        /// ‖P(Y) − Y‖_∞ at the last step.
        residual: f64,
    },
}

/// A periodic tilt for the period map.
#[derive(Debug, Clone, PartialEq)]
pub enum ChainPeriodicInput {
    /// A PRTS (its cycle is the period).
    Prts(PrtsStimulus),
    /// u = U cos(ω t): amplitude U in rad/s, ω in rad/s.
    Cosine {
        /// U, rad/s.
        amplitude: f64,
        /// ω, rad/s.
        omega: f64,
    },
}

/// How the period map converged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Convergence {
    /// Newton steps taken.
    pub newton_steps: usize,
    /// GMRES iterations over all steps.
    pub gmres_iterations: usize,
    /// ‖P(Y) − Y‖_∞ at the orbit (rad, rad/s).
    pub residual: f64,
    /// The grid step h, s.
    pub grid_step: f64,
    /// Dead-band switches (state events) on one cycle.
    pub events_per_cycle: usize,
}

/// The chain's periodic orbit on the grid over one cycle.
#[derive(Debug, Clone)]
pub struct ChainOrbit {
    /// The period, s.
    pub period: f64,
    /// The grid step, s.
    pub h: f64,
    /// X(t_j), j = 0..=M (augmented state, 3N + 1), X(t_M) = X(t_0) to the residual.
    pub states: Vec<Vec<f64>>,
    /// How Newton converged.
    pub convergence: Convergence,
}

impl ChainOrbit {
    /// (1/T) ∫_0^T φ_i(t) e^{−iωt} dt from the cubic Hermite interpolant of φ_i, φ′_i.
    pub fn angle_coefficient(&self, segment: usize, omega: f64) -> Complex64 {
        let n = (self.states[0].len() - 1) / 3;
        let r = rate(n, segment);
        let (nodes, weights) = gauss_legendre();
        let h = self.h;
        let mut sum = Complex64::new(0.0, 0.0);
        for j in 0..self.states.len() - 1 {
            let (x0, x1) = (self.states[j][segment], self.states[j + 1][segment]);
            let (d0, d1) = (self.states[j][r] * h, self.states[j + 1][r] * h);
            let t0 = j as f64 * h;
            for i in 0..NODES {
                let s = nodes[i];
                let (s2, s3) = (s * s, s * s * s);
                let p = (2.0 * s3 - 3.0 * s2 + 1.0) * x0
                    + (s3 - 2.0 * s2 + s) * d0
                    + (-2.0 * s3 + 3.0 * s2) * x1
                    + (s3 - s2) * d1;
                let phase = -omega * (t0 + s * h);
                sum += Complex64::new(phase.cos(), phase.sin()) * (p * weights[i] * h);
            }
        }
        sum / self.period
    }
}

/// The maximum and minimum of a periodic sampled signal (`values[0]` = `values[last]`),
/// each refined by the parabola through the extreme sample and its two neighbours (error
/// O(h³) in the extremum's value instead of the samples' O(h²)).
pub(crate) fn extrema(values: &[f64]) -> (f64, f64) {
    extrema_of(values, true)
}

/// As [`extrema`], of samples that are not periodic (the end samples are not refined).
pub(crate) fn extrema_of(values: &[f64], periodic: bool) -> (f64, f64) {
    let m = if periodic {
        values.len().saturating_sub(1).max(1)
    } else {
        values.len()
    };
    let at = |i: isize| values[i.rem_euclid(m as isize) as usize];
    let refine = |i: usize| {
        if !periodic && (i == 0 || i + 1 >= m) {
            return values[i];
        }
        let (a, b, c) = (at(i as isize - 1), at(i as isize), at(i as isize + 1));
        let den = a - 2.0 * b + c;
        if den == 0.0 {
            b
        } else {
            b - (c - a) * (c - a) / (8.0 * den)
        }
    };
    let (mut imax, mut imin) = (0, 0);
    for i in 0..m {
        if values[i] > values[imax] {
            imax = i;
        }
        if values[i] < values[imin] {
            imin = i;
        }
    }
    (refine(imax), refine(imin))
}

/// ∞-norm.
fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The shooting problem of one chain under one forcing.
pub(crate) struct Shooting {
    pub flow: Flow,
    /// Grid steps per period.
    pub steps: usize,
    /// Periods per map.
    pub periods: usize,
    tilt: usize,
}

impl Shooting {
    /// The history (hist + 1 augmented states) of the unknown `y`.
    pub fn start(&self, y: &[f64]) -> Vec<Vec<f64>> {
        let dim = self.flow.dim();
        let hist = self.flow.hist;
        (0..=hist)
            .map(|i| {
                let mut x = vec![0.0; dim];
                let base = i * (dim - 1);
                x[..dim - 1].copy_from_slice(&y[base..base + dim - 1]);
                x[self.tilt] = self
                    .flow
                    .forcing
                    .tilt((i as f64 - hist as f64) * self.flow.h);
                x
            })
            .collect()
    }

    fn tangent_start(&self, v: &[f64]) -> Vec<Vec<f64>> {
        let dim = self.flow.dim();
        (0..=self.flow.hist)
            .map(|i| {
                let mut x = vec![0.0; dim];
                let base = i * (dim - 1);
                x[..dim - 1].copy_from_slice(&v[base..base + dim - 1]);
                x
            })
            .collect()
    }

    /// The unknown's layout of the last hist + 1 grid values of `x`.
    fn window(&self, x: &[Vec<f64>]) -> Vec<f64> {
        let dim = self.flow.dim();
        let hist = self.flow.hist;
        let end = x.len() - 1;
        let mut out = Vec::with_capacity((hist + 1) * (dim - 1));
        for v in &x[end - hist..=end] {
            out.extend_from_slice(&v[..dim - 1]);
        }
        out
    }

    /// P(y) and, with `v`, DP(y) v; `prior` the events before the start.
    pub fn map(
        &mut self,
        y: &[f64],
        v: Option<&[f64]>,
        prior: &[f64],
        replay: Option<&[flow::Event]>,
    ) -> (Vec<f64>, Option<Vec<f64>>, flow::Run) {
        let start = self.start(y);
        let dstart = v.map(|v| self.tangent_start(v));
        let run = self.flow.run(
            &start,
            dstart.as_deref(),
            self.steps * self.periods,
            prior,
            replay,
        );
        let p = self.window(&run.x);
        let dp = run.dx.as_ref().map(|d| self.window(d));
        (p, dp, run)
    }

    pub fn unknowns(&self) -> usize {
        (self.flow.hist + 1) * (self.flow.dim() - 1)
    }
}

/// The grid and the shooting problem of `params` under `input` with grid step at most
/// `grid_step`.
pub(crate) fn shooting(
    params: &ChainParams,
    input: &ChainPeriodicInput,
    grid_step: f64,
) -> Result<Shooting, ChainPeriodicError> {
    params.validate()?;
    if !(grid_step.is_finite() && grid_step > 0.0) {
        return Err(ChainPeriodicError::Input(format!(
            "the grid step must be positive and finite, got {grid_step}"
        )));
    }
    let maps = ChainMaps::new(params);
    let mut reach_min = f64::INFINITY;
    for d in maps
        .delays
        .iter()
        .chain(maps.upper.iter().map(|m| &m.delay))
    {
        if *d > 0.0 {
            reach_min = reach_min.min(*d);
        }
    }
    // Delayed states are read at least four steps back (module docs of `flow`).
    let h_max = grid_step.min(reach_min / 4.0);
    let (forcing, steps, h) = match input {
        ChainPeriodicInput::Prts(p) => {
            p.validate()
                .map_err(|e| ChainPeriodicError::Input(e.to_string()))?;
            let per_state = (p.state_duration / h_max).ceil();
            let steps = per_state * p.sequence.len() as f64;
            if steps.is_nan() || steps > MAX_PERIOD_STEPS as f64 {
                return Err(ChainPeriodicError::TooMuchWork {
                    steps,
                    limit: MAX_PERIOD_STEPS,
                });
            }
            (
                Forcing::Prts(*p),
                steps as usize,
                p.state_duration / per_state,
            )
        }
        ChainPeriodicInput::Cosine { amplitude, omega } => {
            if !(amplitude.is_finite() && omega.is_finite() && *omega > 0.0) {
                return Err(ChainPeriodicError::Input(format!(
                    "a cosine needs a finite amplitude and a positive frequency, got \
                     {amplitude} rad/s at {omega} rad/s"
                )));
            }
            let period = std::f64::consts::TAU / omega;
            let steps = (period / h_max).ceil().max(16.0);
            if steps.is_nan() || steps > MAX_PERIOD_STEPS as f64 {
                return Err(ChainPeriodicError::TooMuchWork {
                    steps,
                    limit: MAX_PERIOD_STEPS,
                });
            }
            (
                Forcing::Cosine {
                    amplitude: *amplitude,
                    omega: *omega,
                    phase: 0.0,
                },
                steps as usize,
                period / steps,
            )
        }
    };
    let flow = Flow::new(maps, forcing, h);
    let periods = if flow.hist > 0 {
        flow.hist.div_ceil(steps).max(1)
    } else {
        1
    };
    if (periods * steps) as f64 > MAX_PERIOD_STEPS as f64 {
        return Err(ChainPeriodicError::TooMuchWork {
            steps: (periods * steps) as f64,
            limit: MAX_PERIOD_STEPS,
        });
    }
    let tilt = flow.dim() - 1;
    Ok(Shooting {
        flow,
        steps,
        periods,
        tilt,
    })
}

/// The periodic orbit of `params` (validated by this call) under `input`, on a grid of
/// step at most `grid_step` (module docs).
pub fn chain_periodic_orbit(
    params: &ChainParams,
    input: &ChainPeriodicInput,
    grid_step: f64,
) -> Result<ChainOrbit, ChainPeriodicError> {
    chain_periodic_orbit_with_cancel(params, input, grid_step, &Cancel::never())
}

/// [`chain_periodic_orbit`] stopped by `cancel`: the token is checked after every period
/// map (each map, plain or with its tangent, counts one unit of work, so
/// [`Cancel::limit_units`] caps the maps) and every stride of grid steps inside one, so a
/// cancelled computation returns [`ChainPeriodicError::Cancelled`] within a fraction of
/// one map. A GMRES iteration
/// asked for after the cancellation gets the zero vector, which ends the Arnoldi process
/// at once (breakdown); its step is discarded.
pub fn chain_periodic_orbit_with_cancel(
    params: &ChainParams,
    input: &ChainPeriodicInput,
    grid_step: f64,
    cancel: &Cancel,
) -> Result<ChainOrbit, ChainPeriodicError> {
    let mut sh = shooting(params, input, grid_step)?;
    sh.flow.cancel = cancel.clone();
    let p = sh.unknowns();
    // One period map from rest as the first iterate; the history's breaks are the events
    // of the cycle before (on the orbit, the same cycle's).
    let (mut y, _, first) = sh.map(&vec![0.0; p], None, &[], None);
    cancel.check()?;
    let end = (sh.steps * sh.periods) as f64 * sh.flow.h;
    let reach = sh.flow.reach();
    let mut prior = first.events_before(end, reach);
    let mut gmres_iterations = 0;
    let mut residual = f64::INFINITY;
    for step in 0..=MAX_NEWTON_STEPS {
        let (py, _, run) = sh.map(&y, None, &prior, None);
        cancel.check()?;
        let r: Vec<f64> = py.iter().zip(&y).map(|(a, b)| a - b).collect();
        residual = inf_norm(&r);
        if !residual.is_finite() {
            break;
        }
        if residual <= 1e-10 * inf_norm(&y) + 1e-15 {
            let last = run.x.len() - 1;
            let states: Vec<Vec<f64>> = run.x[last - sh.steps..=last].to_vec();
            let cycle_start = (sh.periods - 1) as f64 * sh.steps as f64 * sh.flow.h;
            let events_per_cycle = run
                .events
                .iter()
                .filter(|e| e.t >= cycle_start - 1e-12)
                .count();
            return Ok(ChainOrbit {
                period: sh.steps as f64 * sh.flow.h,
                h: sh.flow.h,
                states,
                convergence: Convergence {
                    newton_steps: step,
                    gmres_iterations,
                    residual,
                    grid_step: sh.flow.h,
                    events_per_cycle,
                },
            });
        }
        if step == MAX_NEWTON_STEPS {
            break;
        }
        let rhs: Vec<f64> = r.iter().map(|v| -v).collect();
        let mut count = 0;
        let mut stopped = false;
        let mut op = |v: &[f64]| {
            if cancel.check().is_err() {
                stopped = true;
                return vec![0.0; v.len()];
            }
            count += 1;
            let (_, dp, _) = sh.map(&y, Some(v), &prior, Some(&run.events));
            let dp = dp.unwrap_or_default();
            dp.iter().zip(v).map(|(a, b)| a - b).collect::<Vec<f64>>()
        };
        let (delta, _) = krylov::gmres(&mut op, &rhs, 1e-13, MAX_GMRES_ITERATIONS);
        if stopped || cancel.is_cancelled() {
            return Err(Cancelled.into());
        }
        gmres_iterations += count;
        for (yi, d) in y.iter_mut().zip(&delta) {
            *yi += d;
        }
        prior = run.events_before(end, reach);
    }
    Err(ChainPeriodicError::NotConverged {
        steps: MAX_NEWTON_STEPS,
        residual,
    })
}
