//! Shooting on the autonomous flow from a seed, and the cycle's report (its sway, Floquet
//! multipliers and stability): the module docs of [`super`].

use dec_model::chain::{angle, mechanics, ChainParams};

use super::{inf_norm, sway_of, LimitCycle, Multiplier, NoCycle, ShootingConvergence};
use super::{FLOQUET_KRYLOV, MAX_BACKTRACKS, MAX_SHOOTING_STEPS, MIN_REPORTED_MULTIPLIER};
use crate::chain_periodic::flow::{Event, Flow, Run, STENCIL};
use crate::chain_periodic::krylov::{gmres, ritz_values};
use crate::chain_periodic::MAX_GMRES_ITERATIONS;

/// The shooting problem of one chain with no input.
pub(super) struct Autonomous {
    pub flow: Flow,
    /// The index of φ′_1 (the phase condition's rate).
    pub phase: usize,
}

/// A start for Newton: the history segment (hist + 1 states without the tilt), the period
/// and the events of the cycle before (as instants before 0).
pub(super) struct Seed {
    pub y: Vec<f64>,
    pub period: f64,
    pub prior: Vec<f64>,
}

/// A converged shooting solution.
pub(super) struct Shot {
    pub y: Vec<f64>,
    pub period: f64,
    pub run: Run,
    pub prior: Vec<f64>,
    pub newton_steps: usize,
    pub gmres_iterations: usize,
    pub residual: f64,
}

impl Autonomous {
    pub fn dim(&self) -> usize {
        self.flow.dim()
    }

    pub fn unknowns(&self) -> usize {
        (self.flow.hist + 1) * (self.dim() - 1)
    }

    /// The history segment's length, s.
    pub fn history_length(&self) -> f64 {
        self.flow.hist as f64 * self.flow.h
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
        replay: Option<&[Event]>,
    ) -> (Vec<f64>, Option<Vec<f64>>, Run) {
        let h = self.flow.h;
        let hist = self.flow.hist;
        let dim = self.dim();
        let steps = (period / h).ceil() as usize + STENCIL;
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

    /// (P(Y, T) − Y, φ′_1(0)) and the run.
    fn residual(&mut self, y: &[f64], period: f64, prior: &[f64]) -> (Vec<f64>, Run) {
        let (py, _, run) = self.map(y, period, None, prior, None);
        let mut r: Vec<f64> = py.iter().zip(y).map(|(a, b)| a - b).collect();
        r.push(y[self.flow.hist * (self.dim() - 1) + self.phase]);
        (r, run)
    }

    /// Newton's method on the shooting equations from `seed`, each step damped by halving
    /// until the residual decreases (at most [`MAX_BACKTRACKS`] halvings).
    pub fn shoot(&mut self, seed: Seed) -> Result<Shot, NoCycle> {
        let history = self.history_length();
        let shortest = history + 4.0 * self.flow.h;
        if seed.period <= shortest {
            return Err(NoCycle::PeriodTooShort {
                period: seed.period,
                history,
            });
        }
        let reach = self.flow.reach();
        let p = self.unknowns();
        let phase_at = self.flow.hist * (self.dim() - 1) + self.phase;
        let Seed {
            mut y,
            mut period,
            mut prior,
        } = seed;
        let (mut r, mut run) = self.residual(&y, period, &prior);
        let mut residual = inf_norm(&r);
        let mut gmres_iterations = 0;
        for step in 0..=MAX_SHOOTING_STEPS {
            if !residual.is_finite() {
                break;
            }
            if residual <= 1e-10 * inf_norm(&y) + 1e-15 {
                return Ok(Shot {
                    y,
                    period,
                    run,
                    prior,
                    newton_steps: step,
                    gmres_iterations,
                    residual,
                });
            }
            if step == MAX_SHOOTING_STEPS {
                break;
            }
            let rhs: Vec<f64> = r.iter().map(|v| -v).collect();
            let mut count = 0;
            let events = run.events.clone();
            let (delta, _) = {
                let yc = y.clone();
                let prior_c = prior.clone();
                let mut op = |v: &[f64]| {
                    count += 1;
                    let (_, dp, _) =
                        self.map(&yc, period, Some((&v[..p], v[p])), &prior_c, Some(&events));
                    let dp = dp.unwrap_or_default();
                    let mut out: Vec<f64> = dp.iter().zip(&v[..p]).map(|(a, b)| a - b).collect();
                    out.push(v[phase_at]);
                    out
                };
                gmres(&mut op, &rhs, 1e-13, MAX_GMRES_ITERATIONS)
            };
            gmres_iterations += count;
            let next_prior = run.events_before(period, reach);
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..=MAX_BACKTRACKS {
                let yt: Vec<f64> = y
                    .iter()
                    .zip(&delta[..p])
                    .map(|(a, d)| a + alpha * d)
                    .collect();
                let pt = period + alpha * delta[p];
                if pt.is_finite() && pt > shortest {
                    let (rt, runt) = self.residual(&yt, pt, &next_prior);
                    let nt = inf_norm(&rt);
                    if nt < residual {
                        accepted = Some((yt, pt, rt, runt, nt));
                        break;
                    }
                }
                alpha *= 0.5;
            }
            let Some((yt, pt, rt, runt, nt)) = accepted else {
                break;
            };
            y = yt;
            period = pt;
            r = rt;
            run = runt;
            residual = nt;
            prior = next_prior;
        }
        Err(NoCycle::NotConverged {
            steps: MAX_SHOOTING_STEPS,
            residual,
        })
    }

    /// The cycle of a converged shot: sway, sensed rates, Floquet multipliers, stability.
    pub fn cycle(
        &mut self,
        params: &ChainParams,
        shot: &Shot,
        period_guess: f64,
    ) -> Result<LimitCycle, NoCycle> {
        let Shot {
            y,
            period,
            run,
            prior,
            ..
        } = shot;
        let (period, h, hist, dim, n) = (
            *period,
            self.flow.h,
            self.flow.hist,
            self.dim(),
            params.len(),
        );
        let p = self.unknowns();
        // Sway over one cycle, from the grid values: samples over [h, (M + 2) h], a whole
        // cycle with its start (an extremum of φ_1, since φ′_1(0) = 0) inside.
        let cycle_steps = (period / h).floor() as usize;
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
            return Err(NoCycle::Upright {
                amplitude: amplitudes[..n].iter().fold(0.0, |m, a| m.max(*a)),
            });
        }
        let upper_rates: Vec<usize> = self
            .flow
            .maps
            .upper
            .iter()
            .map(|m| m.support_rate)
            .collect();
        let sensed_rate_amplitude = upper_rates
            .iter()
            .map(|&r| half_range(&|x: &[f64]| x[r]))
            .collect();
        let events_per_cycle = run
            .events
            .iter()
            .filter(|e| e.t >= 0.0 && e.t < period)
            .count();
        // Floquet multipliers: the Ritz values of DP at fixed T.
        let events = run.events.clone();
        let zero = vec![0.0; p];
        let (_, w, _) = self.map(y, period, Some((&zero, 1.0)), prior, Some(&events));
        let w = w.unwrap_or_default();
        let (_, dw, _) = self.map(y, period, Some((&w, 0.0)), prior, Some(&events));
        let dw = dw.unwrap_or_default();
        let nw = w.iter().map(|v| v * v).sum::<f64>().sqrt();
        let trivial_residual = dw
            .iter()
            .zip(&w)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
            / nw;
        let seed: Vec<f64> = (0..p)
            .map(|i| ((i as f64 + 1.0) * 12.9898).sin() * 43758.5453 % 1.0)
            .collect();
        let mut op = |v: &[f64]| {
            let (_, dp, _) = self.map(y, period, Some((v, 0.0)), prior, Some(&events));
            dp.unwrap_or_default()
        };
        let ritz = ritz_values(&mut op, &seed, FLOQUET_KRYLOV);
        // The trivial multiplier: the Ritz vector most nearly along the flow direction w.
        let alignment = |x: &[num_complex::Complex64]| {
            let nx = x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
            let dot: num_complex::Complex64 = x.iter().zip(&w).map(|(a, b)| a.conj() * b).sum();
            dot.norm() / (nx * nw)
        };
        let aligned: Vec<f64> = ritz.iter().map(|r| alignment(&r.vector)).collect();
        let trivial_index = (0..ritz.len()).max_by(|&a, &b| aligned[a].total_cmp(&aligned[b]));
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
        let nontrivial = || {
            ritz.iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != trivial_index)
                .map(|(_, r)| r.value.norm())
        };
        let largest_nontrivial = nontrivial().fold(0.0, f64::max);
        let unstable_multipliers = nontrivial().filter(|m| *m > 1.0).count();
        let mut start_state = vec![0.0; dim];
        start_state[..dim - 1].copy_from_slice(&y[hist * (dim - 1)..]);
        Ok(LimitCycle {
            period,
            frequency_hz: 1.0 / period,
            sway: sway_of(params, &amplitudes),
            sensed_rate_amplitude,
            floquet_multipliers,
            trivial_residual,
            trivial_alignment: trivial_index.map_or(0.0, |i| aligned[i]),
            largest_nontrivial,
            unstable_multipliers,
            stable: unstable_multipliers == 0,
            stability: if unstable_multipliers == 0 {
                "stable"
            } else {
                "unstable"
            }
            .into(),
            convergence: ShootingConvergence {
                newton_steps: shot.newton_steps,
                gmres_iterations: shot.gmres_iterations,
                residual: shot.residual,
                grid_step: h,
                events_per_cycle,
                period_guess,
            },
            start: start_state,
        })
    }
}
