//! The precomputed part of the delayed one-step map (paper Lemma 2, eq. (sol), with the
//! delayed split of `docs/derivation.md` §9):
//!
//! x(t+h) = e^{A0 h} x(t) + ∫_0^h e^{A0(h−s)} [B0(u(t+s)) + e₂ w(t+s)] ds,
//! w(t) = a₁·x(t − τ) + κ g(u(t − τ)),
//!
//! where A1 = e₂ a₁ (only the sway-acceleration row is delayed), B1(u) = e₂ κ g(u) with
//! κ = K_d^a / J_B, and B0(u) = b₀ᵤ u + b₀ᵨ ρ(u). The delayed term w is known forcing from
//! the stored history (method of steps), so the integral is the delay-free propagator's
//! 4-point Gauss–Legendre quadrature with one more input direction, e₂.

use nalgebra::{Matrix4, RowVector4, Vector4};

use dec_model::Model;

use crate::error::SimError;
use crate::propagator::{MAX_SCALED_STEP, MAX_SCALED_SUBSTEP};
use crate::quadrature::{gauss_legendre, NODES};

/// Most internal substeps per output step dt: the delayed propagator needs substeps no
/// longer than τ (so that every delayed time lies in the stored past), so a delay shorter
/// than dt / `MAX_DELAY_SUBSTEPS` is refused rather than run for hours.
pub const MAX_DELAY_SUBSTEPS: u32 = 10_000;

/// Most history pieces (internal steps) one delayed run may hold: τ / h (or the part of the
/// run that a delayed term can still reach, if shorter) at most this, about 160 MiB.
pub const MAX_HISTORY_STEPS: u64 = 1 << 21;

/// The delayed propagator's constant matrices for one model and one step size.
#[derive(Debug, Clone)]
pub struct DelayedPropagator {
    pub(crate) dt: f64,
    pub(crate) substeps: u32,
    pub(crate) h: f64,
    pub(crate) delay: f64,
    pub(crate) dead_band: f64,
    pub(crate) a0: Matrix4<f64>,
    /// a₁, the second row of A1.
    pub(crate) delayed_row: RowVector4<f64>,
    /// a₁ A0.
    pub(crate) delayed_row_a0: RowVector4<f64>,
    /// κ = K_d^a / J_B: B1(u) = e₂ κ g(u).
    pub(crate) delayed_gain: f64,
    /// b₀ᵤ, the coefficient of u(t) in B0.
    pub(crate) speed_direction: Vector4<f64>,
    /// b₀ᵨ, the coefficient of ρ(u(t)) in B0.
    pub(crate) band_direction: Vector4<f64>,
    /// e^{A0 h}.
    pub(crate) transition: Matrix4<f64>,
    pub(crate) nodes: [f64; NODES],
    pub(crate) weights: [f64; NODES],
    /// h w_i e^{A0 h (1 − c_i)} b₀ᵤ.
    pub(crate) node_speed: [Vector4<f64>; NODES],
    /// h w_i e^{A0 h (1 − c_i)} b₀ᵨ.
    pub(crate) node_band: [Vector4<f64>; NODES],
    /// h w_i e^{A0 h (1 − c_i)} e₂.
    pub(crate) node_delayed: [Vector4<f64>; NODES],
    /// e^{A0 σ_j} at the centres σ_j = j δ, δ ≤ 1/(2‖A0‖₁), covering [0, h].
    centres: Vec<Matrix4<f64>>,
    centre_spacing: f64,
    /// ‖A0‖₁.
    a0_norm: f64,
}

/// Taylor terms of e^{A0 r} v, |r| ≤ δ/2: ‖A0 r‖₁ ≤ 1/4, truncation below (1/4)¹⁷/17! ≈ 2e-25.
const TAYLOR_DEGREE: usize = 16;

fn one_norm(a: &Matrix4<f64>) -> f64 {
    a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max)
}

impl DelayedPropagator {
    /// Precomputes e^{A0 h} and the quadrature weights for output step `dt`, with the
    /// fewest substeps h = dt/m such that ‖A0‖₁ h ≤ 1/2 and h ≤ τ.
    ///
    /// Errors: dt not positive and finite, ‖A‖₁ dt above [`MAX_SCALED_STEP`], τ = 0 (use
    /// [`crate::Propagator`]) or τ < dt / [`MAX_DELAY_SUBSTEPS`].
    pub fn new(model: &Model, dt: f64) -> Result<Self, SimError> {
        let by_norm = (one_norm(&model.delayed_form().a0) * dt / MAX_SCALED_SUBSTEP).ceil();
        let substeps = if by_norm.is_finite() && by_norm >= 1.0 {
            by_norm.min(f64::from(MAX_DELAY_SUBSTEPS)) as u32
        } else {
            1
        };
        Self::with_substeps(model, dt, substeps)
    }

    /// As [`DelayedPropagator::new`] with at least `substeps` internal steps per dt (more
    /// if τ < dt / `substeps`): for convergence studies of the quadrature itself.
    pub fn with_substeps(model: &Model, dt: f64, substeps: u32) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::StepSize(dt));
        }
        let form = model.delayed_form();
        let scaled = one_norm(&model.a_matrix()) * dt;
        if scaled.is_nan() || scaled > MAX_SCALED_STEP {
            return Err(SimError::StepTooLarge {
                dt,
                scaled,
                limit: MAX_SCALED_STEP,
            });
        }
        let delay = form.delay;
        let by_delay = (dt / delay).ceil();
        if delay.is_nan()
            || delay <= 0.0
            || by_delay.is_nan()
            || by_delay > f64::from(MAX_DELAY_SUBSTEPS)
        {
            return Err(SimError::DelayTooShort {
                delay,
                dt,
                limit: MAX_DELAY_SUBSTEPS,
            });
        }
        let substeps = (by_delay as u32).max(substeps).max(1);
        let h = dt / f64::from(substeps);
        let a0 = form.a0;
        let delayed_row: RowVector4<f64> = form.a1.row(1).into_owned();
        let delayed_direction = Vector4::new(0.0, 1.0, 0.0, 0.0);
        let (nodes, weights) = gauss_legendre();
        let mut node_speed = [Vector4::zeros(); NODES];
        let mut node_band = [Vector4::zeros(); NODES];
        let mut node_delayed = [Vector4::zeros(); NODES];
        for i in 0..NODES {
            let to_end = (a0 * (h * (1.0 - nodes[i]))).exp() * (h * weights[i]);
            node_speed[i] = to_end * form.b0_tilt_speed;
            node_band[i] = to_end * form.b0_dead_band;
            node_delayed[i] = to_end * delayed_direction;
        }
        let intervals = ((one_norm(&a0) * h / MAX_SCALED_SUBSTEP).ceil() as usize).max(1);
        let centre_spacing = h / intervals as f64;
        let centres = (0..=intervals)
            .map(|j| (a0 * (j as f64 * centre_spacing)).exp())
            .collect();
        Ok(Self {
            dt,
            substeps,
            h,
            delay,
            dead_band: model.params().sensory.dead_band,
            a0,
            delayed_row,
            delayed_row_a0: delayed_row * a0,
            delayed_gain: form.b1_dead_band[1],
            speed_direction: form.b0_tilt_speed,
            band_direction: form.b0_dead_band,
            transition: (a0 * h).exp(),
            nodes,
            weights,
            node_speed,
            node_band,
            node_delayed,
            centres,
            centre_spacing,
            a0_norm: one_norm(&a0),
        })
    }

    /// e^{A0 σ} v for 0 ≤ σ ≤ h: e^{A0 σ_j} times the Taylor series of e^{A0 (σ − σ_j)} v
    /// about the nearest centre, by Horner's rule on the vector (17 matrix-vector products,
    /// not a matrix exponential per quadrature node).
    pub(crate) fn exp_times(&self, sigma: f64, v: &Vector4<f64>) -> Vector4<f64> {
        let last = self.centres.len() - 1;
        let j = ((sigma / self.centre_spacing).round().max(0.0) as usize).min(last);
        let r = sigma - j as f64 * self.centre_spacing;
        // The fewest terms whose remainder (‖A0‖₁|r|)^{K+1}/(K+1)! is below 2⁻⁵⁶.
        let scaled = self.a0_norm * r.abs();
        let mut degree = 1;
        let mut remainder = scaled * scaled / 2.0;
        while remainder > f64::EPSILON / 4.0 && degree < TAYLOR_DEGREE {
            degree += 1;
            remainder *= scaled / (degree + 1) as f64;
        }
        let mut sum = *v;
        for k in (1..=degree).rev() {
            sum = v + self.a0 * sum * (r / k as f64);
        }
        self.centres[j] * sum
    }

    /// The output step dt, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Internal substeps h = dt / m per output step.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The internal step h, s (at most τ and at most 1/(2‖A0‖₁)).
    pub fn substep(&self) -> f64 {
        self.h
    }

    /// τ, s.
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// The dead band θ, rad/s.
    pub fn dead_band(&self) -> f64 {
        self.dead_band
    }

    /// e^{A0 h}.
    pub fn transition_matrix(&self) -> &Matrix4<f64> {
        &self.transition
    }
}
