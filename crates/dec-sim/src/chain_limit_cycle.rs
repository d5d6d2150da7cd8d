//! Self-sustained oscillations of an N-link chain with no input (`docs/multilink.md`,
//! "Limit cycles"): shooting on the autonomous flow, Floquet multipliers, and the
//! describing-function prediction.
//!
//! Where the chain's verdict is `locally_unstable` the upright is unstable with every upper
//! dead band closed (small sway) and stable with every band open (large motions), so sway
//! grows from rest until the bands open enough of the time to damp it: a limit cycle.
//!
//! **Shooting.** The unknowns are the history segment Y at the start of the cycle (the
//! grid of [`crate::chain_periodic`], tilt φ_0 = 0) and the period T; the equations are
//! P(Y, T) = Y (the flow over T, the history segment read at T − H h, …, T by the grid's
//! interpolant) and the phase condition φ′_1(0) = 0 (the cycle starts where the rate
//! the first upper band senses is zero). Newton's method with the exact derivative of the
//! discrete flow ([`crate::chain_periodic`]) and ∂P/∂T the interpolant's slope, applied
//! matrix-free by GMRES, from the state of a plain grid simulation from a small lean of the
//! legs at its last upward zero crossing of φ′_1, T from that simulation's crossings.
//!
//! **Floquet multipliers**: the Ritz values of the monodromy operator DP (at fixed T) from
//! an Arnoldi process of [`FLOQUET_KRYLOV`] vectors, each with its residual bound; the one
//! nearest 1 is the trivial multiplier of the time shift (DP X′ = X′; its own residual
//! ‖DP w − w‖/‖w‖ with w the flow direction is reported). The cycle is stable when every
//! other multiplier has modulus below 1.
//!
//! **Describing function.** With one upper band (N = 2) the chain is a Lur'e loop: the
//! band's output z = ρ(y), y = φ′_1, enters σ̂′_2 and (delayed by τ_2) the hip torque, so
//! y = G(s) z with G(s) = e_yᵀ R(s) (e_σ̂ + g e^{−sτ_2}), R the resolvent of the c = 0
//! system (every band closed). For y = a sin ωt the dead zone's fundamental is N(a) y,
//! N(a) = 1 − (2/π)(asin(θ/a) + (θ/a)√(1 − θ²/a²)) for a ≥ θ (Gelb & Vander Velde 1968,
//! ch. 2), so a cycle is predicted where N(a) G(iω) = 1: G(iω) real and above 1, N = 1/G.

use serde::Serialize;
use thiserror::Error;

use dec_model::chain::{angle, mechanics, rate, ChainParams};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::chain_periodic::flow::{Flow, Forcing, Run};
use crate::chain_periodic::krylov::{gmres, ritz_values};
use crate::chain_periodic::MAX_GMRES_ITERATIONS;
use crate::chain_sim::maps::ChainMaps;

/// Arnoldi vectors for the Floquet multipliers.
pub const FLOQUET_KRYLOV: usize = 60;

/// Multipliers below this modulus are not reported (the monodromy operator of a damped
/// delay system has a cluster of them near 0, which the Arnoldi process resolves poorly).
pub const MIN_REPORTED_MULTIPLIER: f64 = 1e-3;

/// Most Newton steps of the shooting.
pub const MAX_SHOOTING_STEPS: usize = 30;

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
    /// The largest modulus of a non-trivial multiplier.
    pub largest_nontrivial: f64,
    /// Every non-trivial multiplier inside the unit circle.
    pub stable: bool,
    /// How the shooting converged.
    pub convergence: ShootingConvergence,
    /// The state at the cycle's start (augmented, 3N + 1; φ′_1 = 0).
    pub start: Vec<f64>,
}

/// One describing-function prediction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DescribedCycle {
    /// ω, rad/s.
    pub omega: f64,
    /// 2π/ω, s.
    pub period: f64,
    /// N(a) = 1/G(iω).
    pub gain: f64,
    /// a, the amplitude of the sensed rate φ′_1, rad/s.
    pub sensed_rate_amplitude: f64,
    /// Per segment and `com`, from the loop's response to the fundamental.
    pub sway: Vec<SegmentSway>,
}

/// The describing-function analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DescribingFunction {
    /// Each ω in the scanned band where G(iω) is real and above 1.
    pub predictions: Vec<DescribedCycle>,
    /// Why there is none, if none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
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
    /// The cycle, if found.
    pub cycle: Option<LimitCycle>,
    /// Why not, if not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_cycle: Option<NoCycle>,
    /// The describing-function prediction beside it.
    pub describing_function: DescribingFunction,
    /// How it was computed.
    pub method: String,
}

const METHOD: &str = "Shooting on the autonomous flow (u = 0): unknowns the history \
segment at the cycle's start on the grid and the period, equations P(Y, T) = Y and \
phi'_1(0) = 0, Newton with the exact tangent of the piecewise-linear grid flow (the \
saltation matrix at each dead-band switch is the identity: the band is continuous), \
GMRES matrix-free; start from a grid simulation of a small lean of the legs. Floquet \
multipliers: Ritz values of the monodromy operator (Arnoldi, 60 vectors). Describing \
function (N = 2): N(a) G(i w) = 1 with G the loop from the hip band's output to the \
legs' rate, every band closed.";

fn dead_zone_gain(a: f64, theta: f64) -> f64 {
    if a <= theta {
        return 0.0;
    }
    let r = theta / a;
    1.0 - std::f64::consts::FRAC_2_PI * (r.asin() + r * (1.0 - r * r).sqrt())
}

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

/// G(iω) of the first upper band's loop and the state response per unit z.
fn loop_response(maps: &ChainMaps, omega: f64) -> Option<(Complex64, DVector<Complex64>)> {
    let up = maps.upper.first()?;
    let dim = maps.dim;
    let s = Complex64::new(0.0, omega);
    let mut m = DMatrix::<Complex64>::zeros(dim, dim);
    for r in 0..dim {
        for c in 0..dim {
            let mut v = Complex64::new(-maps.base[r * dim + c], 0.0);
            for (d, a) in &maps.delayed {
                v -= a[r * dim + c] * (-s * *d).exp();
            }
            if r == c {
                v += s;
            }
            m[(r, c)] = v;
        }
    }
    let late = (-s * up.delay).exp();
    let mut rhs = DVector::<Complex64>::from_fn(dim, |r, _| up.torque[r] * late);
    rhs[up.estimate] += Complex64::new(1.0, 0.0);
    let x = m.lu().solve(&rhs)?;
    Some((x[up.support_rate], x))
}

/// The describing-function predictions of a two-link chain (module docs).
pub fn describing_function(params: &ChainParams) -> DescribingFunction {
    let none = |note: &str| DescribingFunction {
        predictions: Vec::new(),
        note: Some(note.into()),
    };
    if params.len() != 2 {
        return none(
            "the describing-function prediction is computed for two links (one upper dead band)",
        );
    }
    let maps = ChainMaps::new(params);
    let theta = maps.upper[0].dead_band;
    if theta == 0.0 {
        return none("the upper dead band is 0: the chain is linear");
    }
    let moments: Vec<f64> = mechanics::gravity_moments(params);
    let total: f64 = moments.iter().sum();
    // Scan ω on a log grid for sign changes of Im G, refine by bisection.
    let (lo, hi, count) = (0.05f64, 100.0f64, 4000);
    let grid: Vec<f64> = (0..=count)
        .map(|i| lo * (hi / lo).powf(i as f64 / count as f64))
        .collect();
    let mut predictions = Vec::new();
    let values: Vec<Option<Complex64>> = grid
        .iter()
        .map(|&w| loop_response(&maps, w).map(|g| g.0))
        .collect();
    for i in 0..count {
        let (Some(g0), Some(g1)) = (values[i], values[i + 1]) else {
            continue;
        };
        if g0.im.signum() == g1.im.signum() || g0.im == 0.0 {
            continue;
        }
        let (mut a, mut b, mut ga) = (grid[i], grid[i + 1], g0);
        for _ in 0..80 {
            let mid = 0.5 * (a + b);
            let Some((gm, _)) = loop_response(&maps, mid) else {
                break;
            };
            if gm.im.signum() == ga.im.signum() {
                a = mid;
                ga = gm;
            } else {
                b = mid;
            }
        }
        let omega = 0.5 * (a + b);
        let Some((g, x)) = loop_response(&maps, omega) else {
            continue;
        };
        if g.re.is_nan() || g.re <= 1.0 {
            continue;
        }
        let gain = 1.0 / g.re;
        // N(a) increases from 0 at θ to 1: bisection on log a.
        let (mut la, mut lb) = (theta.ln(), (theta * 1e12).ln());
        for _ in 0..200 {
            let mid = 0.5 * (la + lb);
            if dead_zone_gain(mid.exp(), theta) < gain {
                la = mid;
            } else {
                lb = mid;
            }
        }
        let amp = (0.5 * (la + lb)).exp();
        // z's fundamental N a (with y = G z: |y| = a).
        let z = gain * amp;
        let n = params.len();
        let mut sway: Vec<f64> = (0..n).map(|i| x[angle(i)].norm() * z).collect();
        let com: Complex64 = (0..n).map(|i| x[angle(i)] * moments[i]).sum::<Complex64>() / total;
        sway.push(com.norm() * z);
        predictions.push(DescribedCycle {
            omega,
            period: std::f64::consts::TAU / omega,
            gain,
            sensed_rate_amplitude: amp,
            sway: sway_of(params, &sway),
        });
    }
    let note = predictions.is_empty().then(|| {
        "G(iω) is nowhere real and above 1 on 0.05 to 100 rad/s: no cycle predicted".to_string()
    });
    DescribingFunction { predictions, note }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

struct Autonomous {
    flow: Flow,
}

impl Autonomous {
    fn dim(&self) -> usize {
        self.flow.dim()
    }

    fn unknowns(&self) -> usize {
        (self.flow.hist + 1) * (self.dim() - 1)
    }

    fn history(&self, y: &[f64]) -> Vec<Vec<f64>> {
        let dim = self.dim();
        (0..=self.flow.hist)
            .map(|i| {
                let mut x = vec![0.0; dim];
                x[..dim - 1].copy_from_slice(&y[i * (dim - 1)..(i + 1) * (dim - 1)]);
                x
            })
            .collect()
    }

    /// P(Y, T), and with (v, δT) the directional derivative, and the run.
    fn map(
        &mut self,
        y: &[f64],
        period: f64,
        v: Option<(&[f64], f64)>,
        prior: &[f64],
        replay: Option<&[crate::chain_periodic::flow::Event]>,
    ) -> (Vec<f64>, Option<Vec<f64>>, Run) {
        let h = self.flow.h;
        let hist = self.flow.hist;
        let dim = self.dim();
        let steps = (period / h).ceil() as usize + crate::chain_periodic::flow::STENCIL;
        let start = self.history(y);
        let dstart = v.map(|(v, _)| self.history(v));
        let run = self
            .flow
            .run(&start, dstart.as_deref(), steps, prior, replay);
        let mut p = Vec::with_capacity(self.unknowns());
        let mut dp = v.map(|_| Vec::with_capacity(self.unknowns()));
        for i in 0..=hist {
            let s = period - (hist - i) as f64 * h;
            let (x, dx, slope) = run.read_with_slope(s, steps as isize);
            p.extend_from_slice(&x[..dim - 1]);
            if let (Some(d), Some(dx), Some((_, dt))) = (dp.as_mut(), dx, v) {
                for k in 0..dim - 1 {
                    d.push(dx[k] + slope[k] * dt);
                }
            }
        }
        (p, dp, run)
    }

    /// The flow direction at the window (∂P/∂T).
    fn slope(
        &mut self,
        y: &[f64],
        period: f64,
        prior: &[f64],
        replay: &[crate::chain_periodic::flow::Event],
    ) -> Vec<f64> {
        let zero = vec![0.0; y.len()];
        let (_, dp, _) = self.map(y, period, Some((&zero, 1.0)), prior, Some(replay));
        dp.unwrap_or_default()
    }
}

/// The limit cycle of `params` (validated here) with no input, and the describing-function
/// prediction beside it (module docs). No cycle found is a typed reason in the report.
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
    let settle_steps = settle_steps as usize;
    let phase = rate(n, 0);
    let mut sh = Autonomous {
        flow: Flow::new(maps, Forcing::Zero, h),
    };
    let dim = sh.dim();
    let hist = sh.flow.hist;
    // The settling simulation.
    let mut x0 = vec![0.0; dim];
    x0[angle(0)] = options.perturbation;
    let start = vec![x0; hist + 1];
    let run = sh.flow.run(&start, None, settle_steps, &[], None);
    let series: Vec<f64> = run.x[hist..].iter().map(|x| x[phase]).collect();
    if let Some(j) = run.x[hist..]
        .iter()
        .position(|x| x[..n].iter().any(|v| v.is_nan() || v.abs() >= 1.0))
    {
        report.no_cycle = Some(NoCycle::Grows {
            time: j as f64 * h,
            message: "the sway from the small lean grew past 1 rad: motions are not damped".into(),
        });
        return Ok(report);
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
        report.no_cycle = Some(NoCycle::Decays {
            final_rate,
            message: "the sway from the small lean returns to the upright: no self-sustained \
                      oscillation from there"
                .into(),
        });
        return Ok(report);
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
        report.no_cycle = Some(NoCycle::NoOscillation {
            message: format!(
                "the settling simulation crossed φ′_1 = 0 upwards {} times in {} s",
                crossings.len(),
                options.settle
            ),
        });
        return Ok(report);
    }
    let k = crossings.len();
    let period_guess = (crossings[k - 1] - crossings[k - 3]) / 2.0;
    let history = hist as f64 * h;
    if period_guess <= history + 4.0 * h {
        report.no_cycle = Some(NoCycle::PeriodTooShort {
            period: period_guess,
            history,
        });
        return Ok(report);
    }
    // The guess: the history segment before the last crossing that has a whole one.
    let t_c = crossings[k - 1];
    let mut y: Vec<f64> = Vec::with_capacity(sh.unknowns());
    for i in 0..=hist {
        let s = t_c - (hist - i) as f64 * h;
        let (x, _, _) = run.read_with_slope(s, settle_steps as isize);
        y.extend_from_slice(&x[..dim - 1]);
    }
    let reach = sh.flow.reach();
    let mut prior = run.events_before(t_c, reach);
    let mut period = period_guess;
    let p = sh.unknowns();
    let phase_at = hist * (dim - 1) + phase;
    let mut gmres_iterations = 0;
    let mut residual = f64::INFINITY;
    let mut converged = None;
    for step in 0..=MAX_SHOOTING_STEPS {
        let (py, _, run) = sh.map(&y, period, None, &prior, None);
        let mut r: Vec<f64> = py.iter().zip(&y).map(|(a, b)| a - b).collect();
        r.push(y[phase_at]);
        residual = inf_norm(&r);
        if !residual.is_finite() || !period.is_finite() || period <= history {
            break;
        }
        if residual <= 1e-10 * inf_norm(&y) + 1e-15 {
            converged = Some((step, run));
            break;
        }
        if step == MAX_SHOOTING_STEPS {
            break;
        }
        let rhs: Vec<f64> = r.iter().map(|v| -v).collect();
        let mut count = 0;
        let yc = y.clone();
        let mut op = |v: &[f64]| {
            count += 1;
            let (_, dp, _) = sh.map(
                &yc,
                period,
                Some((&v[..p], v[p])),
                &prior,
                Some(&run.events),
            );
            let dp = dp.unwrap_or_default();
            let mut out: Vec<f64> = dp.iter().zip(&v[..p]).map(|(a, b)| a - b).collect();
            out.push(v[phase_at]);
            out
        };
        let (delta, _) = gmres(&mut op, &rhs, 1e-13, MAX_GMRES_ITERATIONS);
        gmres_iterations += count;
        for (yi, d) in y.iter_mut().zip(&delta[..p]) {
            *yi += d;
        }
        period += delta[p];
        prior = run.events_before(period - delta[p], reach);
    }
    let Some((steps, run)) = converged else {
        report.no_cycle = Some(NoCycle::NotConverged {
            steps: MAX_SHOOTING_STEPS,
            residual,
        });
        return Ok(report);
    };
    // Sway over one cycle, from the grid values.
    let cycle_steps = (period / h).floor() as usize;
    // Samples over [h, (M + 2) h], a whole cycle with its start (an extremum of φ_1, since
    // φ′_1(0) = 0) inside.
    let states = &run.x[hist + 1..=hist + cycle_steps + 2];
    let moments: Vec<f64> = mechanics::gravity_moments(params);
    let total: f64 = moments.iter().sum();
    let half_range = |f: &dyn Fn(&[f64]) -> f64| {
        let series: Vec<f64> = states.iter().map(|x| f(x)).collect();
        let (hi, lo) = crate::chain_periodic::extrema_of(&series, false);
        0.5 * (hi - lo)
    };
    let mut amplitudes: Vec<f64> = (0..n)
        .map(|i| half_range(&|x: &[f64]| x[angle(i)]))
        .collect();
    amplitudes.push(half_range(&|x: &[f64]| {
        (0..n).map(|i| moments[i] * x[angle(i)]).sum::<f64>() / total
    }));
    if amplitudes[..n].iter().all(|a| *a < 1e-9) {
        report.no_cycle = Some(NoCycle::Upright {
            amplitude: amplitudes[..n].iter().fold(0.0, |m, a| m.max(*a)),
        });
        return Ok(report);
    }
    let upper_rates: Vec<usize> = sh.flow.maps.upper.iter().map(|m| m.support_rate).collect();
    let sensed_rate_amplitude = upper_rates
        .iter()
        .map(|&r| half_range(&|x: &[f64]| x[r]))
        .collect();
    let cycle_start = 0.0;
    let events_per_cycle = run
        .events
        .iter()
        .filter(|e| e.t >= cycle_start && e.t < period)
        .count();
    // Floquet multipliers.
    let events = run.events.clone();
    let w = sh.slope(&y, period, &prior, &events);
    let trivial_check = |sh: &mut Autonomous| {
        let (_, dp, _) = sh.map(&y, period, Some((&w, 0.0)), &prior, Some(&events));
        let dp = dp.unwrap_or_default();
        let diff: Vec<f64> = dp.iter().zip(&w).map(|(a, b)| a - b).collect();
        let nw = w.iter().map(|v| v * v).sum::<f64>().sqrt();
        diff.iter().map(|v| v * v).sum::<f64>().sqrt() / nw
    };
    let trivial_residual = trivial_check(&mut sh);
    let seed: Vec<f64> = (0..p)
        .map(|i| ((i as f64 + 1.0) * 12.9898).sin() * 43758.5453 % 1.0)
        .collect();
    let mut op = |v: &[f64]| {
        let (_, dp, _) = sh.map(&y, period, Some((v, 0.0)), &prior, Some(&events));
        dp.unwrap_or_default()
    };
    let ritz = ritz_values(&mut op, &seed, FLOQUET_KRYLOV);
    let trivial_index = ritz
        .iter()
        .enumerate()
        .min_by(|a, b| {
            (a.1.value - 1.0)
                .norm()
                .total_cmp(&(b.1.value - 1.0).norm())
        })
        .map(|(i, _)| i);
    let floquet_multipliers: Vec<Multiplier> = ritz
        .iter()
        .enumerate()
        .filter(|(i, r)| Some(*i) == trivial_index || r.value.norm() >= MIN_REPORTED_MULTIPLIER)
        .take(8)
        .map(|(i, r)| Multiplier {
            re: r.value.re,
            im: r.value.im,
            modulus: r.value.norm(),
            residual: r.residual,
            trivial: Some(i) == trivial_index,
        })
        .collect();
    let largest_nontrivial = ritz
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != trivial_index)
        .map(|(_, r)| r.value.norm())
        .fold(0.0, f64::max);
    let mut start_state = vec![0.0; dim];
    start_state[..dim - 1].copy_from_slice(&y[hist * (dim - 1)..]);
    report.cycle = Some(LimitCycle {
        period,
        frequency_hz: 1.0 / period,
        sway: sway_of(params, &amplitudes),
        sensed_rate_amplitude,
        floquet_multipliers,
        trivial_residual,
        largest_nontrivial,
        stable: largest_nontrivial < 1.0,
        convergence: ShootingConvergence {
            newton_steps: steps,
            gmres_iterations,
            residual,
            grid_step: h,
            events_per_cycle,
            period_guess,
        },
        start: start_state,
    });
    Ok(report)
}
