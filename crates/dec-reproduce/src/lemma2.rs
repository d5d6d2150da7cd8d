//! Lemma 2 (variation of constants, paper eq. (sol)) against an independent integration.
//!
//! `dec-sim`'s propagator evaluates x(t+h) = e^{Ah} x(t) + ∫ e^{A(h-s)} B(u(t+s)) ds. The
//! reference here shares nothing with it: it integrates the paper's *component* equations
//! (`dec_model::components::reduced_state_derivative`: torques, sensor fusion, dead band,
//! leaky integrator; no A, no B(u), no matrix exponential) by the classical fourth-order
//! Runge–Kutta method at 0.1 ms, with the input written out from the paper's text and each
//! step split where |u| crosses the dead band θ (there the right-hand side has a corner and
//! RK4 would lose its order). The crossings are found by bisection on |u(t)| - θ.

use std::f64::consts::PI;

use dec_model::components::reduced_state_derivative;
use dec_model::Model;
use nalgebra::Vector4;

use crate::claim::{at_most, max_of, Claim, Verdict};
use crate::conditions::Run;

/// RK4 steps per millisecond of the reference.
const SUBSTEPS_PER_MS: usize = 10;

/// A condition as the paper states it: x(0) and u(t).
struct PaperCondition {
    x0: [f64; 4],
    tilt_speed: fn(f64) -> f64,
}

/// Conditions 1–3 from Example.tex, section Simulation, written out independently of
/// `dec_sim::Scenario`.
const PAPER_CONDITIONS: [PaperCondition; 3] = [
    PaperCondition {
        x0: [PI / 10.0, 0.1, PI / 10.0, 0.0],
        tilt_speed: |_| 0.0,
    },
    PaperCondition {
        x0: [PI / 10.0, 0.1, PI / 10.0, PI / 15.0],
        tilt_speed: |_| 0.0,
    },
    PaperCondition {
        x0: [0.0; 4],
        tilt_speed: |t| 0.1 * (10.0 * t).cos(),
    },
];

/// The component equations integrated by RK4 with restarts at dead-band crossings.
struct Reference<'a> {
    model: &'a Model,
    tilt_speed: fn(f64) -> f64,
}

impl Reference<'_> {
    fn derivative(&self, x: &Vector4<f64>, t: f64) -> Vector4<f64> {
        reduced_state_derivative(
            self.model.params(),
            self.model.gravity_compensation_gain(),
            x,
            (self.tilt_speed)(t),
        )
    }

    fn rk4(&self, x: &Vector4<f64>, t: f64, h: f64) -> Vector4<f64> {
        let k1 = self.derivative(x, t);
        let k2 = self.derivative(&(x + k1 * (h / 2.0)), t + h / 2.0);
        let k3 = self.derivative(&(x + k2 * (h / 2.0)), t + h / 2.0);
        let k4 = self.derivative(&(x + k3 * h), t + h);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }

    /// Signed distance of |u(t)| from the dead band edge.
    fn outside(&self, t: f64) -> f64 {
        (self.tilt_speed)(t).abs() - self.model.params().sensory.dead_band
    }

    /// One step t → t + h, split at a dead-band crossing inside it if there is one.
    fn step(&self, x: &Vector4<f64>, t: f64, h: f64) -> Vector4<f64> {
        let (start, end) = (self.outside(t), self.outside(t + h));
        if start == 0.0 || end == 0.0 || (start > 0.0) == (end > 0.0) {
            return self.rk4(x, t, h);
        }
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if (self.outside(t + mid) > 0.0) == (start > 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let split = 0.5 * (lo + hi);
        let x_mid = self.rk4(x, t, split);
        self.rk4(&x_mid, t + split, h - split)
    }

    /// States at t = k ms, k = 0..=samples, with `per_ms` RK4 steps per millisecond.
    fn run(&self, x0: Vector4<f64>, samples: usize, per_ms: usize) -> Vec<Vector4<f64>> {
        let h = 1e-3 / per_ms as f64;
        let mut out = Vec::with_capacity(samples + 1);
        let mut x = x0;
        out.push(x);
        for k in 0..samples {
            for j in 0..per_ms {
                let t = k as f64 * 1e-3 + j as f64 * h;
                x = self.step(&x, t, h);
            }
            out.push(x);
        }
        out
    }
}

/// The largest state difference (∞-norm) between two equally long sampled runs.
fn max_difference(a: &[Vector4<f64>], b: &[Vector4<f64>]) -> f64 {
    max_of(a.iter().zip(b).map(|(p, q)| (p - q).amax()))
}

/// The Lemma 2 claim: the propagator's condition runs (20 s at 1 ms) against the reference.
pub fn claim(model: &Model, runs: &[Run; 3]) -> Claim {
    let mut differences = Vec::new();
    let mut self_check = 0.0;
    let mut grid_matches = true;
    for (condition, run) in PAPER_CONDITIONS.iter().zip(runs) {
        let samples = run.states.len() - 1;
        grid_matches &= run
            .time
            .iter()
            .enumerate()
            .all(|(k, t)| (t - k as f64 * 1e-3).abs() < 1e-9);
        let reference = Reference {
            model,
            tilt_speed: condition.tilt_speed,
        };
        let x0 = Vector4::from(condition.x0);
        let fine = reference.run(x0, samples, SUBSTEPS_PER_MS);
        differences.push(max_difference(&fine, &run.states));
        if condition.x0 == [0.0; 4] {
            // Condition 3 crosses the dead band 80 times: the reference's own error,
            // estimated from a run at twice the step (RK4: error(2h) ≈ 16 error(h)).
            let coarse = reference.run(x0, samples, SUBSTEPS_PER_MS / 2);
            self_check = max_difference(&fine, &coarse) / 15.0;
        }
    }
    let worst = max_of(differences.iter().copied());
    Claim::new(
        "lemma2_variation_of_constants",
        "Lemma 2: the solution is the variation-of-constants formula",
        "system.tex, Lemma 2, eq. (sol)",
        "x(t) = e^{At} x(0) + ∫_0^t e^{A(t-τ)} B(u(τ)) dτ solves the reduced system.",
        "dec reproduce --out reproduction; cargo test -p dec-sim --test accuracy",
        format!(
            "The propagator (eq. (sol) stepped at 1 ms, Gauss–Legendre quadrature split at the \
             kinks) against classical RK4 on the component equations at 0.1 ms, restarted at every \
             dead-band crossing, 20 s each: largest state difference {} (Condition 1), {} \
             (Condition 2), {} (Condition 3). The reference's own error on Condition 3, from a run \
             at 0.2 ms: {}. Scenario grids and the paper's x(0), u(t) agree: {}.",
            at_most(differences[0], 1e-12),
            at_most(differences[1], 1e-12),
            at_most(differences[2], 1e-12),
            at_most(self_check, 1e-12),
            if grid_matches { "yes" } else { "no" }
        ),
        if worst < 1e-9 && grid_matches {
            Verdict::Holds
        } else {
            Verdict::Fails
        },
    )
}
