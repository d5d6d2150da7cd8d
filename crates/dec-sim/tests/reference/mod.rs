//! The independent reference the propagator is tested against.
//!
//! It integrates the paper's *component* equations
//! (`dec_model::components::reduced_state_derivative`: torques, sensor fusion,
//! dead band and leaky integrator one relation at a time, no A, no B(u), no
//! e^{Ah}) with the 3-stage Gauss–Legendre implicit Runge–Kutta method (order 6),
//! at `substeps` equal steps per output interval, and restarts exactly at every
//! instant where the right-hand side has a corner or jump:
//! - dead-band crossings |u(t)| = θ, located here by bisection on u(t) ∓ θ over
//!   each sub-step whose ends straddle the level (not by the closed forms the
//!   propagator uses);
//! - the input's own corners and jumps, given by the test (sample times, step time).
//!
//! Stage equations are solved by fixed-point iteration to rounding; with
//! h·||J|| <= 0.01 each sweep gains two digits.

#![allow(dead_code)]

use dec_model::components::reduced_state_derivative;
use dec_model::{Model, Params};
use dec_sim::Input;
use nalgebra::Vector4;

/// Gauss–Legendre order-6 reference for one model and input.
pub struct Reference<'a> {
    params: &'a Params,
    gravity_compensation_gain: f64,
    input: &'a Input,
    dead_band: f64,
    /// Corners/jumps of u(t) itself, sorted.
    input_corners: Vec<f64>,
}

const SQRT15: f64 = 3.872_983_346_207_417;

impl<'a> Reference<'a> {
    /// The input's own corners are read from its definition.
    pub fn new(model: &'a Model, input: &'a Input) -> Self {
        let input_corners = match input {
            Input::Step { time, .. } => vec![*time],
            Input::Samples { t, .. } => t.clone(),
            _ => Vec::new(),
        };
        Self {
            params: model.params(),
            gravity_compensation_gain: model.gravity_compensation_gain(),
            input,
            dead_band: model.params().sensory.dead_band,
            input_corners,
        }
    }

    fn rhs(&self, t: f64, x: &Vector4<f64>) -> Vector4<f64> {
        reduced_state_derivative(
            self.params,
            self.gravity_compensation_gain,
            x,
            self.input.value(t),
        )
    }

    /// One GL3 step of length h from (t, x).
    fn gl3(&self, t: f64, x: &Vector4<f64>, h: f64) -> Vector4<f64> {
        let c = [0.5 - SQRT15 / 10.0, 0.5, 0.5 + SQRT15 / 10.0];
        let a = [
            [
                5.0 / 36.0,
                2.0 / 9.0 - SQRT15 / 15.0,
                5.0 / 36.0 - SQRT15 / 30.0,
            ],
            [
                5.0 / 36.0 + SQRT15 / 24.0,
                2.0 / 9.0,
                5.0 / 36.0 - SQRT15 / 24.0,
            ],
            [
                5.0 / 36.0 + SQRT15 / 30.0,
                2.0 / 9.0 + SQRT15 / 15.0,
                5.0 / 36.0,
            ],
        ];
        let b = [5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0];
        let f0 = self.rhs(t + 0.5 * h, x);
        let mut k = [f0; 3];
        for _ in 0..40 {
            let mut next = k;
            for i in 0..3 {
                let stage = x + (k[0] * a[i][0] + k[1] * a[i][1] + k[2] * a[i][2]) * h;
                next[i] = self.rhs(t + c[i] * h, &stage);
            }
            let change = (0..3).map(|i| (next[i] - k[i]).amax()).fold(0.0, f64::max);
            let scale = next.iter().map(|v| v.amax()).fold(1e-300, f64::max);
            k = next;
            if change <= 1e-17 * scale {
                break;
            }
        }
        x + (k[0] * b[0] + k[1] * b[1] + k[2] * b[2]) * h
    }

    /// Kinks strictly inside (t0, t1): input corners and dead-band crossings.
    fn kinks_in(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut kinks: Vec<f64> = self
            .input_corners
            .iter()
            .copied()
            .filter(|&k| k > t0 && k < t1)
            .collect();
        if self.dead_band > 0.0 {
            // Bisection on each smooth part between input corners.
            let mut bounds = vec![t0];
            bounds.extend(kinks.iter().copied());
            bounds.push(t1);
            for w in bounds.windows(2) {
                let (lo, hi) = (w[0], w[1]);
                for level in [self.dead_band, -self.dead_band] {
                    // Values just inside the part, so a jump at its ends is not seen.
                    let eps = (hi - lo) * 1e-12;
                    let fl = self.input.value(lo + eps) - level;
                    let fh = self.input.value(hi - eps) - level;
                    if fl * fh < 0.0 {
                        kinks.push(self.bisect(lo + eps, hi - eps, level, fl));
                    }
                }
            }
        }
        kinks.sort_by(f64::total_cmp);
        kinks
    }

    fn bisect(&self, mut lo: f64, mut hi: f64, level: f64, f_lo: f64) -> f64 {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let fm = self.input.value(mid) - level;
            if (fm < 0.0) == (f_lo < 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Integrates from (t0, x0) to t1 with `substeps` GL3 steps, restarting at kinks.
    pub fn advance(&self, t0: f64, x0: &Vector4<f64>, t1: f64, substeps: usize) -> Vector4<f64> {
        let mut x = *x0;
        let h = (t1 - t0) / substeps as f64;
        for j in 0..substeps {
            let a = t0 + j as f64 * h;
            let b = if j + 1 == substeps { t1 } else { a + h };
            let mut start = a;
            for k in self.kinks_in(a, b) {
                x = self.gl3(start, &x, k - start);
                start = k;
            }
            x = self.gl3(start, &x, b - start);
        }
        x
    }

    /// States at t_k = k·dt, k = 0..=steps.
    pub fn run(
        &self,
        x0: &Vector4<f64>,
        dt: f64,
        steps: usize,
        substeps: usize,
    ) -> Vec<Vector4<f64>> {
        let mut out = Vec::with_capacity(steps + 1);
        let mut x = *x0;
        out.push(x);
        for k in 0..steps {
            x = self.advance(k as f64 * dt, &x, (k + 1) as f64 * dt, substeps);
            out.push(x);
        }
        out
    }
}

/// max_k max_i |a_k[i] - b_k[i]|.
pub fn max_abs_difference(a: &[Vector4<f64>], b: &[Vector4<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).amax())
        .fold(0.0, f64::max)
}
