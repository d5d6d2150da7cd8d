//! Self-sustained oscillations of an N-link chain with no input (`docs/multilink.md`,
//! "Limit cycles"): shooting on the autonomous flow, Floquet multipliers, and the
//! describing-function prediction.
//!
//! Where the chain's verdict is `locally_unstable` the upright is unstable with every upper
//! dead band closed (small sway) and stable with every band open (large motions), so sway
//! grows from rest until the bands open enough of the time to damp it: a stable limit
//! cycle. Where the upright is stable and large motions are not (`locally_stable`), or
//! between two cycles, an unstable cycle separates the motions that return from those that
//! leave; no simulation settles on it, so the shooting is also started from every
//! describing-function prediction.
//!
//! **Shooting.** The unknowns are the history segment Y at the start of the cycle (the
//! grid of [`crate::chain_periodic`], tilt φ_0 = 0) and the period T; the equations are
//! P(Y, T) = Y (the flow over T, the history segment read at T − H h, …, T by the grid's
//! interpolant) and the phase condition φ′_1(0) = 0 (the cycle starts where the legs'
//! rate, which the first upper band senses, is zero). Newton's method with the exact
//! derivative of the discrete flow ([`crate::chain_periodic`]) and ∂P/∂T the interpolant's
//! slope, applied matrix-free by GMRES, each step halved until the residual decreases.
//! Seeds: (1) the state of a plain grid simulation from a small lean of the legs at its
//! last upward zero crossing of φ′_1, T from that simulation's crossings (it can only reach
//! an attracting cycle); (2) each describing-function prediction, the history
//! X(t) = Re(X̂ e^{iωt}) on the grid from the harmonic balance's state phasor X̂ (phased so
//! that φ′_1 rises through 0 at t = 0), T = 2π/ω. Newton does not care whether the cycle
//! attracts, so seed (2) also converges to unstable cycles. Cycles found from several seeds
//! are reported once (periods within 1e-6, sway within 1e-4, relative).
//!
//! **Floquet multipliers**: the Ritz values of the monodromy operator DP (at fixed T) from
//! an Arnoldi process of [`FLOQUET_KRYLOV`] vectors, each with its residual bound. The
//! trivial multiplier of the time shift (DP w = w for the flow direction w = ∂P/∂T) is the
//! one whose Ritz vector is most nearly parallel to w (`trivial_alignment`, |cos| of the
//! angle; an unstable multiplier near 1 is not mistaken for it); its own residual
//! ‖DP w − w‖/‖w‖ is `trivial_residual`. The cycle is stable when every other multiplier
//! has modulus below 1, else unstable with `unstable_multipliers` of them outside the unit
//! circle (Floquet's theorem for delay equations: Hale & Verduyn Lunel, *Introduction to
//! Functional Differential Equations*, 1993, §8.2).
//!
//! **Describing function**: `describing.rs` (the harmonic balance over every upper band).

mod describing;
mod shooting;

pub use describing::{describing_function, DescribedCycle, DescribingFunction};

use serde::Serialize;
use thiserror::Error;

use dec_model::chain::{angle, rate, ChainParams};

use crate::chain_periodic::flow::{Flow, Forcing};
use crate::chain_sim::maps::ChainMaps;
use shooting::{Autonomous, Seed};

/// Arnoldi vectors for the Floquet multipliers.
pub const FLOQUET_KRYLOV: usize = 60;

/// Multipliers below this modulus are not reported (the monodromy operator of a damped
/// delay system has a cluster of them near 0, which the Arnoldi process resolves poorly).
pub const MIN_REPORTED_MULTIPLIER: f64 = 1e-3;

/// Most Newton steps of the shooting.
pub const MAX_SHOOTING_STEPS: usize = 30;

/// Most halvings of one Newton step of the shooting.
pub const MAX_BACKTRACKS: usize = 8;

/// The initial lean of the legs for the settling simulation, rad.
pub const DEFAULT_PERTURBATION: f64 = 1e-3;

/// The settling simulation's length, s.
pub const DEFAULT_SETTLE: f64 = 60.0;

/// Most grid steps of the settling simulation.
pub const MAX_SETTLE_STEPS: usize = 2_000_000;

/// The request.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycleOptions {
    /// Grid step at most, s.
    pub grid_step: f64,
    /// The legs' initial lean for the settling simulation, rad.
    pub perturbation: f64,
    /// The settling simulation's length, s.
    pub settle: f64,
}

impl Default for LimitCycleOptions {
    fn default() -> Self {
        Self {
            grid_step: crate::chain_periodic::DEFAULT_GRID_STEP,
            perturbation: DEFAULT_PERTURBATION,
            settle: DEFAULT_SETTLE,
        }
    }
}

/// Invalid input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LimitCycleError {
    /// The parameters are invalid.
    #[error("{0}")]
    Chain(#[from] dec_model::chain::ChainError),
    /// An option is invalid.
    #[error("{field}: {message}")]
    Option {
        /// The option.
        field: String,
        /// Why.
        message: String,
    },
}

/// Why no cycle is reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum NoCycle {
    /// Every upper dead band is 0 (or N = 1): the chain is linear and has no isolated
    /// cycle.
    Linear {
        /// Why.
        message: String,
    },
    /// The settling simulation returned to the upright.
    Decays {
        /// The largest |φ′_1| over its last second, rad/s.
        final_rate: f64,
        /// Why.
        message: String,
    },
    /// The settling simulation's sway grew past 1 rad.
    Grows {
        /// When, s.
        time: f64,
        /// Why.
        message: String,
    },
    /// The settling simulation did not oscillate regularly (fewer than three crossings).
    NoOscillation {
        /// Why.
        message: String,
    },
    /// The period is shorter than the history segment (the delay plus the stencil).
    PeriodTooShort {
        /// The period, s.
        period: f64,
        /// The history, s.
        history: f64,
    },
    /// Newton's method on the shooting equations did not converge.
    NotConverged {
        /// Steps taken.
        steps: usize,
        /// The last residual.
        residual: f64,
    },
    /// Newton converged to the upright (the trivial solution), not a cycle.
    Upright {
        /// The largest |φ_i| on the solution, rad.
        amplitude: f64,
    },
}

/// One segment's sway on the cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentSway {
    /// The segment (or `com`).
    pub name: String,
    /// Half the peak-to-peak of its in-space angle, rad.
    pub amplitude: f64,
    /// The same in degrees.
    pub amplitude_deg: f64,
}

/// A Floquet multiplier.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// |μ|.
    pub modulus: f64,
    /// The Arnoldi residual bound ‖DP x − μ x‖ for its unit Ritz vector.
    pub residual: f64,
    /// The trivial multiplier of the time shift (the one nearest 1).
    pub trivial: bool,
}

/// The shooting's convergence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShootingConvergence {
    /// Newton steps.
    pub newton_steps: usize,
    /// GMRES iterations over all steps.
    pub gmres_iterations: usize,
    /// ‖(P(Y, T) − Y, φ′_1(0))‖_∞.
    pub residual: f64,
    /// The grid step, s.
    pub grid_step: f64,
    /// Dead-band switches on one cycle.
    pub events_per_cycle: usize,
    /// The period estimated from the settling simulation, s.
    pub period_guess: f64,
}

/// The limit cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitCycle {
    /// The period, s.
    pub period: f64,
    /// 1 / period, Hz.
    pub frequency_hz: f64,
    /// Per segment, then the whole-body COM angle (`com`).
    pub sway: Vec<SegmentSway>,
    /// Half the peak-to-peak of the rate each upper module senses (φ′_{k−1}), rad/s, by
    /// joint (from the second).
    pub sensed_rate_amplitude: Vec<f64>,
    /// The leading Floquet multipliers by decreasing modulus (at most 8, each of modulus at
    /// least [`MIN_REPORTED_MULTIPLIER`], and the trivial one).
    pub floquet_multipliers: Vec<Multiplier>,
    /// ‖DP w − w‖/‖w‖ for the flow direction w (0 for an exact trivial multiplier).
    pub trivial_residual: f64,
    /// |cos| of the angle between the trivial multiplier's Ritz vector and the flow
    /// direction (1 for the exact eigenvector).
    pub trivial_alignment: f64,
    /// The largest modulus of a non-trivial multiplier.
    pub largest_nontrivial: f64,
    /// How many non-trivial multipliers lie outside the unit circle.
    pub unstable_multipliers: usize,
    /// Every non-trivial multiplier inside the unit circle.
    pub stable: bool,
    /// `stable` or `unstable`.
    pub stability: String,
    /// How the shooting converged.
    pub convergence: ShootingConvergence,
    /// The state at the cycle's start (augmented, 3N + 1; φ′_1 = 0).
    pub start: Vec<f64>,
}

/// Where a shooting started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "seed", rename_all = "snake_case")]
pub enum CycleSeed {
    /// The settling simulation from a small lean of the legs.
    Settling,
    /// A describing-function prediction (its index in `describing_function.predictions`).
    DescribingFunction {
        /// The prediction's index.
        prediction: usize,
    },
}

/// One cycle found, with its describing-function prediction beside it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoundCycle {
    /// The seeds the shooting converged to it from.
    pub found_from: Vec<CycleSeed>,
    /// The describing-function prediction that seeded it (the first, if several), if any.
    pub prediction: Option<DescribedCycle>,
    /// The cycle.
    #[serde(flatten)]
    pub cycle: LimitCycle,
}

/// What became of one seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedOutcome {
    /// The seed.
    #[serde(flatten)]
    pub seed: CycleSeed,
    /// The index in `cycles` of the cycle it converged to.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle: Option<usize>,
    /// Why it gave no cycle.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<NoCycle>,
}

/// The report of `dec limit-cycle`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitCycleReport {
    /// The segments' names.
    pub segments: Vec<String>,
    /// The joints' delays, s.
    pub delays: Vec<f64>,
    /// The upper dead bands θ_k, rad/s, by joint from the second.
    pub dead_bands: Vec<f64>,
    /// The cycle a small lean of the legs settles on, if any (an attracting cycle).
    pub cycle: Option<LimitCycle>,
    /// Why the settling simulation gave none, if not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_cycle: Option<NoCycle>,
    /// Every distinct cycle found, from the settling simulation and from each
    /// describing-function prediction, by increasing period: stable and unstable.
    pub cycles: Vec<FoundCycle>,
    /// What became of each seed of the shooting.
    pub seeds: Vec<SeedOutcome>,
    /// The describing-function predictions.
    pub describing_function: DescribingFunction,
    /// How it was computed.
    pub method: String,
}

const METHOD: &str = "Shooting on the autonomous flow (u = 0): unknowns the history \
segment at the cycle's start on the grid and the period, equations P(Y, T) = Y and \
phi'_1(0) = 0, Newton with the exact tangent of the piecewise-linear grid flow (the \
saltation matrix at each dead-band switch is the identity: the band is continuous), \
GMRES matrix-free, steps halved until the residual decreases; started from a grid \
simulation of a small lean of the legs and from every describing-function prediction (so \
unstable cycles are found too). Floquet multipliers: Ritz values of the monodromy \
operator (Arnoldi, 60 vectors), the trivial one the Ritz vector along the flow. \
Describing function: the harmonic balance Y = G(i w) diag N(|Y_k|) Y over every upper \
dead band (each on its own sensed rate), G the loop from the bands' outputs to their \
inputs with every band closed, Newton over the frequency and the amplitudes.";

fn sway_of(params: &ChainParams, amplitudes: &[f64]) -> Vec<SegmentSway> {
    let mut out: Vec<SegmentSway> = params
        .segments
        .iter()
        .zip(amplitudes)
        .map(|(s, &a)| SegmentSway {
            name: s.name.clone(),
            amplitude: a,
            amplitude_deg: a.to_degrees(),
        })
        .collect();
    if let Some(&com) = amplitudes.get(params.len()) {
        out.push(SegmentSway {
            name: crate::chain_frf::COM_OUTPUT.into(),
            amplitude: com,
            amplitude_deg: com.to_degrees(),
        });
    }
    out
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The settling simulation from a small lean of the legs: a seed at its last upward zero
/// crossing of φ′_1 with the period from its crossings, or why none.
fn settling_seed(
    sh: &mut Autonomous,
    options: &LimitCycleOptions,
    settle_steps: usize,
) -> Result<Seed, NoCycle> {
    let (h, hist, dim) = (sh.flow.h, sh.flow.hist, sh.dim());
    let n = (dim - 1) / 3;
    let mut x0 = vec![0.0; dim];
    x0[angle(0)] = options.perturbation;
    let start = vec![x0; hist + 1];
    let run = sh.flow.run(&start, None, settle_steps, &[], None);
    let series: Vec<f64> = run.x[hist..].iter().map(|x| x[sh.phase]).collect();
    if let Some(j) = run.x[hist..]
        .iter()
        .position(|x| x[..n].iter().any(|v| v.is_nan() || v.abs() >= 1.0))
    {
        return Err(NoCycle::Grows {
            time: j as f64 * h,
            message: "the sway from the small lean grew past 1 rad: motions are not damped".into(),
        });
    }
    let last_second = (1.0 / h).ceil() as usize;
    let final_rate = inf_norm(&series[series.len().saturating_sub(last_second)..]);
    let theta_min = sh
        .flow
        .maps
        .upper
        .iter()
        .map(|m| m.dead_band)
        .filter(|t| *t > 0.0)
        .fold(f64::INFINITY, f64::min);
    if final_rate < 1e-3 * theta_min {
        return Err(NoCycle::Decays {
            final_rate,
            message: "the sway from the small lean returns to the upright: no self-sustained \
                      oscillation from there"
                .into(),
        });
    }
    // Upward zero crossings of φ′_1 (linear interpolation between grid values).
    let crossings: Vec<f64> = (1..series.len())
        .filter(|&j| series[j - 1] < 0.0 && series[j] >= 0.0)
        .map(|j| {
            let (a, b) = (series[j - 1], series[j]);
            ((j - 1) as f64 + a / (a - b)) * h
        })
        .collect();
    if crossings.len() < 4 {
        return Err(NoCycle::NoOscillation {
            message: format!(
                "the settling simulation crossed φ′_1 = 0 upwards {} times in {} s",
                crossings.len(),
                options.settle
            ),
        });
    }
    let k = crossings.len();
    let period = (crossings[k - 1] - crossings[k - 3]) / 2.0;
    let history = sh.history_length();
    if period <= history + 4.0 * h {
        return Err(NoCycle::PeriodTooShort { period, history });
    }
    // The guess: the history segment before the last crossing that has a whole one.
    let t_c = crossings[k - 1];
    let mut y: Vec<f64> = Vec::with_capacity(sh.unknowns());
    for i in 0..=hist {
        let s = t_c - (hist - i) as f64 * h;
        let (x, _, _) = run.read_with_slope(s, settle_steps as isize);
        y.extend_from_slice(&x[..dim - 1]);
    }
    let prior = run.events_before(t_c, sh.flow.reach());
    Ok(Seed { y, period, prior })
}

/// The seed of one describing-function prediction: the history X(t_j) = Re(X̂ e^{iωt_j}).
fn described_seed(sh: &Autonomous, prediction: &DescribedCycle) -> Seed {
    let (h, hist, dim) = (sh.flow.h, sh.flow.hist, sh.dim());
    let mut y = Vec::with_capacity(sh.unknowns());
    for i in 0..=hist {
        let t = (i as f64 - hist as f64) * h;
        let turn = num_complex::Complex64::from_polar(1.0, prediction.omega * t);
        y.extend(prediction.state[..dim - 1].iter().map(|v| (v * turn).re));
    }
    Seed {
        y,
        period: prediction.period,
        prior: Vec::new(),
    }
}

/// Whether two cycles are the same (periods within 1e-6, sway within 1e-4, relative).
fn same_cycle(a: &LimitCycle, b: &LimitCycle) -> bool {
    (a.period - b.period).abs() <= 1e-6 * a.period
        && a.sway
            .iter()
            .zip(&b.sway)
            .all(|(x, y)| (x.amplitude - y.amplitude).abs() <= 1e-4 * x.amplitude.max(y.amplitude))
}

/// Every limit cycle of `params` (validated here) with no input that the shooting finds
/// from the settling simulation and from each describing-function prediction, with the
/// predictions beside them (module docs). No cycle found is a typed reason in the report.
pub fn chain_limit_cycle(
    params: &ChainParams,
    options: &LimitCycleOptions,
) -> Result<LimitCycleReport, LimitCycleError> {
    params.validate()?;
    let positive = |field: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(LimitCycleError::Option {
                field: field.into(),
                message: format!("must be positive and finite, got {v}"),
            })
        }
    };
    positive("grid_step", options.grid_step)?;
    positive("perturbation", options.perturbation)?;
    positive("settle", options.settle)?;
    let maps = ChainMaps::new(params);
    let n = params.len();
    let mut report = LimitCycleReport {
        segments: params.segments.iter().map(|s| s.name.clone()).collect(),
        delays: (0..n).map(|k| params.joint_delay(k)).collect(),
        dead_bands: maps.upper.iter().map(|m| m.dead_band).collect(),
        cycle: None,
        no_cycle: None,
        cycles: Vec::new(),
        seeds: Vec::new(),
        describing_function: describing_function(params),
        method: METHOD.into(),
    };
    if maps.upper.iter().all(|m| m.dead_band == 0.0) {
        report.no_cycle = Some(NoCycle::Linear {
            message: "no upper dead band: the chain is linear, with no isolated cycle".into(),
        });
        return Ok(report);
    }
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
    let h = options.grid_step.min(reach_min / 4.0);
    let settle_steps = (options.settle / h).ceil();
    if settle_steps.is_nan() || settle_steps > MAX_SETTLE_STEPS as f64 {
        return Err(LimitCycleError::Option {
            field: "settle".into(),
            message: format!(
                "{} s at a grid step of {h} s is {settle_steps} steps, above the limit of {MAX_SETTLE_STEPS}",
                options.settle
            ),
        });
    }
    let mut sh = Autonomous {
        flow: Flow::new(maps, Forcing::Zero, h),
        phase: rate(n, 0),
    };
    let mut found: Vec<FoundCycle> = Vec::new();
    let mut outcomes: Vec<(CycleSeed, Result<usize, NoCycle>)> = Vec::new();
    let record = |found: &mut Vec<FoundCycle>,
                  seed: CycleSeed,
                  prediction: Option<&DescribedCycle>,
                  cycle: LimitCycle| {
        if let Some(i) = found.iter().position(|f| same_cycle(&f.cycle, &cycle)) {
            found[i].found_from.push(seed);
            if found[i].prediction.is_none() {
                found[i].prediction = prediction.cloned();
            }
            return i;
        }
        found.push(FoundCycle {
            found_from: vec![seed],
            prediction: prediction.cloned(),
            cycle,
        });
        found.len() - 1
    };
    // (1) The settling simulation.
    let settled = settling_seed(&mut sh, options, settle_steps as usize).and_then(|seed| {
        let guess = seed.period;
        let shot = sh.shoot(seed)?;
        sh.cycle(params, &shot, guess)
    });
    match settled {
        Ok(cycle) => {
            report.cycle = Some(cycle.clone());
            let i = record(&mut found, CycleSeed::Settling, None, cycle);
            outcomes.push((CycleSeed::Settling, Ok(i)));
        }
        Err(why) => {
            report.no_cycle = Some(why.clone());
            outcomes.push((CycleSeed::Settling, Err(why)));
        }
    }
    // (2) Every describing-function prediction.
    let predictions = report.describing_function.predictions.clone();
    for (i, prediction) in predictions.iter().enumerate() {
        let seed = CycleSeed::DescribingFunction { prediction: i };
        let start = described_seed(&sh, prediction);
        let result = sh
            .shoot(start)
            .and_then(|shot| sh.cycle(params, &shot, prediction.period));
        match result {
            Ok(cycle) => {
                let k = record(&mut found, seed, Some(prediction), cycle);
                outcomes.push((seed, Ok(k)));
            }
            Err(why) => outcomes.push((seed, Err(why))),
        }
    }
    // Cycles by increasing period; the outcomes' indices follow.
    let mut order: Vec<usize> = (0..found.len()).collect();
    order.sort_by(|&a, &b| found[a].cycle.period.total_cmp(&found[b].cycle.period));
    let mut position = vec![0; found.len()];
    for (new, &old) in order.iter().enumerate() {
        position[old] = new;
    }
    let mut slots: Vec<Option<FoundCycle>> = found.into_iter().map(Some).collect();
    report.cycles = order.iter().filter_map(|&i| slots[i].take()).collect();
    report.seeds = outcomes
        .into_iter()
        .map(|(seed, r)| match r {
            Ok(i) => SeedOutcome {
                seed,
                cycle: Some(position[i]),
                failure: None,
            },
            Err(why) => SeedOutcome {
                seed,
                cycle: None,
                failure: Some(why),
            },
        })
        .collect();
    Ok(report)
}
