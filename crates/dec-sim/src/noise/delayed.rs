//! The noisy model with the feedback delay τ (`docs/delay.md`: τ delays the whole active
//! torque T_a; passive torque, gravity and the estimator act at once).
//!
//! From the component equations (`dec_model::components::signals_with_noise` at t for the
//! estimator and the passive and gravity torques, at t − τ for T_a) and the delayed split of
//! `docs/derivation.md` §9, with ρ(u) replaced by ρ(u + n) wherever the dead band acts:
//!
//! ẋ(t) = A0 x(t) + b₀ᵤ u(t) + b₀ᵨ ρ(u(t) + n(t)) + b_m m(t) + e₂ w(t),
//! w(t) = a₁·x(t − τ) + κ (ρ(u(t − τ) + n(t − τ)) − u(t − τ)),
//!
//! where A1 = e₂ a₁, κ = K_d^a / J_B, b_m = e₂ / J_B. The vestibular noise thus reaches the
//! estimator at once and the servo's K_d^a term τ later. The motor noise m is added to T_a
//! where it acts (at the muscle, after the delay); since m is an exogenous stationary
//! process independent of n, adding it before the delay (m(t − τ)) gives the same law of
//! the sway.
//!
//! Method: the delay-free noise propagator's first-order hold ([`super::step`]) with one
//! more forcing component w, treated as known from the stored grid history (method of
//! steps, τ ≥ dt): q_k = a₁·x_k + κ (ρ(u_k + n_k) − u_k) is kept in a ring of the last
//! ⌈τ/dt⌉ + 1 grid points and w(t_k) is its linear interpolation at t_k − τ, of the order
//! of the hold. Before the run the history holds its values at t = 0.

use nalgebra::{Matrix4, RowVector4, Vector4};

use dec_model::Model;

use crate::delayed::MAX_HISTORY_STEPS;
use crate::error::SimError;
use crate::noise::error::NoiseError;
use crate::noise::step::hold_integrals;
use crate::propagator::MAX_SCALED_STEP;

/// One grid step of the delayed noisy model.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayedNoisyPropagator {
    dt: f64,
    dead_band: f64,
    /// e^{A0 h}.
    transition: Matrix4<f64>,
    /// Γ₀ [b₀ᵤ b₀ᵨ b_m e₂] (Γ₀ of A0).
    hold_start: Matrix4<f64>,
    /// Γ₁ [b₀ᵤ b₀ᵨ b_m e₂].
    hold_end: Matrix4<f64>,
    /// a₁, the second row of A1.
    delayed_row: RowVector4<f64>,
    /// κ = K_d^a / J_B.
    delayed_gain: f64,
    /// M = ⌊τ/h⌋ (≥ 1).
    whole: usize,
    /// φ = τ/h − M.
    fraction: f64,
}

fn one_norm(a: &Matrix4<f64>) -> f64 {
    a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max)
}

/// Refuses a grid step `dt` whose ‖A‖₁ dt (`scaled`) is above [`MAX_SCALED_STEP`] or NaN.
pub(crate) fn check_scaled_step(scaled: f64, dt: f64) -> Result<(), NoiseError> {
    if scaled.is_nan() || scaled > MAX_SCALED_STEP {
        return Err(SimError::StepTooLarge {
            dt,
            scaled,
            limit: MAX_SCALED_STEP,
        }
        .into());
    }
    Ok(())
}

/// τ / dt, a whole number when within rounding of one; refused below one step
/// ([`NoiseError::DelayBelowStep`]) or past a history of [`MAX_HISTORY_STEPS`] points.
pub(crate) fn delay_in_steps(delay: f64, dt: f64) -> Result<f64, NoiseError> {
    let ratio = delay / dt;
    // τ within rounding of a whole number of steps counts as one.
    let rounded = ratio.round();
    let ratio = if (ratio - rounded).abs() <= 1e-9 * ratio.max(1.0) {
        rounded
    } else {
        ratio
    };
    if ratio.is_nan() || ratio < 1.0 {
        return Err(NoiseError::DelayBelowStep { delay, dt });
    }
    if ratio + 2.0 > MAX_HISTORY_STEPS as f64 {
        return Err(SimError::HistoryTooLong {
            delay,
            substep: dt,
            steps: ratio + 2.0,
            limit: MAX_HISTORY_STEPS,
        }
        .into());
    }
    Ok(ratio)
}

impl DelayedNoisyPropagator {
    /// e^{A0 h}, the hold matrices and the history layout for grid step `dt` (s).
    ///
    /// Errors: dt not positive and finite, ‖A‖₁ dt above [`MAX_SCALED_STEP`], τ below dt
    /// ([`NoiseError::DelayBelowStep`]), or a history of more than [`MAX_HISTORY_STEPS`]
    /// grid points.
    pub fn new(model: &Model, dt: f64) -> Result<Self, NoiseError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::StepSize(dt).into());
        }
        check_scaled_step(one_norm(&model.a_matrix()) * dt, dt)?;
        let form = model.delayed_form();
        let ratio = delay_in_steps(form.delay, dt)?;
        let whole = ratio.floor();
        let (transition, gamma, gamma1) = hold_integrals(&form.a0, dt);
        let j = model.params().body.inertia;
        let b = Matrix4::from_columns(&[
            form.b0_tilt_speed,
            form.b0_dead_band,
            Vector4::new(0.0, 1.0 / j, 0.0, 0.0),
            Vector4::new(0.0, 1.0, 0.0, 0.0),
        ]);
        Ok(Self {
            dt,
            dead_band: model.params().sensory.dead_band,
            transition,
            hold_start: (gamma - gamma1) * b,
            hold_end: gamma1 * b,
            delayed_row: form.a1.row(1).into_owned(),
            delayed_gain: form.b1_dead_band[1],
            whole: whole as usize,
            fraction: ratio - whole,
        })
    }

    /// The grid step h, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Grid points of history a run keeps: M + 2.
    pub fn history_len(&self) -> usize {
        self.whole + 2
    }

    /// ρ(u + n) at one grid instant.
    #[inline]
    pub fn dead_band_output(&self, tilt_speed: f64, vestibular_noise: f64) -> f64 {
        dec_model::dead_band(tilt_speed + vestibular_noise, self.dead_band)
    }

    /// q = a₁·x + κ (ρ(u + n) − u): what the delayed term needs of one grid instant.
    #[inline]
    pub fn delayed_signal(&self, x: &Vector4<f64>, tilt_speed: f64, dead_band_output: f64) -> f64 {
        (self.delayed_row * x)[0] + self.delayed_gain * (dead_band_output - tilt_speed)
    }

    /// w(t_k) from q at t_{k−M} and t_{k−M−1}: linear interpolation at t_k − τ.
    #[inline]
    pub fn delayed_term(&self, q_minus_m: f64, q_minus_m_1: f64) -> f64 {
        (1.0 - self.fraction) * q_minus_m + self.fraction * q_minus_m_1
    }

    /// x_{k+1} = e^{A0 h} x_k + Γ₀ B f_k + Γ₁ B f_{k+1}, f = [u, ρ(u + n), m, w].
    #[inline]
    pub fn step(&self, x: &Vector4<f64>, start: &Vector4<f64>, end: &Vector4<f64>) -> Vector4<f64> {
        self.transition * x + self.hold_start * start + self.hold_end * end
    }

    /// M = ⌊τ/h⌋.
    pub fn delay_steps(&self) -> usize {
        self.whole
    }
}

/// The ring of q over the last M + 2 grid points.
#[derive(Debug, Clone)]
pub(crate) struct SignalRing {
    values: Vec<f64>,
    /// Grid points pushed so far.
    pushed: usize,
}

impl SignalRing {
    pub fn new(len: usize) -> Self {
        Self {
            values: vec![0.0; len.max(2)],
            pushed: 0,
        }
    }

    /// Appends q_k (k = the number pushed before).
    #[inline]
    pub fn push(&mut self, q: f64) {
        let len = self.values.len();
        self.values[self.pushed % len] = q;
        self.pushed += 1;
    }

    /// q_i, with q_i = q_0 for i < 0 (the history held at its start values).
    #[inline]
    pub fn get(&self, i: isize) -> f64 {
        let i = i.max(0) as usize;
        self.values[i % self.values.len()]
    }
}
