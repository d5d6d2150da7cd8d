//! The exponential propagator of the noisy model with a first-order hold of the forcing.
//!
//! ẋ = A x + b_u u + b_ρ ρ(u + n) + b_m m ([`dec_model::Model::derivative_with_noise`]).
//! The forcing vector f(t) = [u(t), ρ(u(t) + n(t)), m(t)] is sampled on the grid t_k = k h
//! (the OU values n_k, m_k are exact samples, [`super::ou`]) and interpolated linearly
//! inside each step; the linear part is integrated exactly by variation of constants:
//!
//! x_{k+1} = e^{Ah} x_k + Γ₀ B f_k + Γ₁ B f_{k+1},
//! Γ₀ = ∫₀ʰ e^{A(h−s)} (1 − s/h) ds,  Γ₁ = ∫₀ʰ e^{A(h−s)} (s/h) ds,  B = [b_u b_ρ b_m].
//!
//! Γ₀ and Γ₁ come from one exponential of a 12 × 12 block matrix (Van Loan 1978, IEEE
//! TAC 23, 395): exp [[Ah, I, 0], [0, 0, I], [0, 0, 0]] has top blocks
//! e^{Ah}, ∫₀¹ e^{Ah(1−τ)} dτ = Γ/h and ∫₀¹ e^{Ah(1−τ)} τ dτ = Γ₁/h.
//! The hold is the only approximation: for a smooth u it is second order in h; the OU
//! paths are only Hölder-½, and the strong (pathwise) error is first order in h
//! (measured in `tests/noise.rs` and `docs/noise.md`).

use nalgebra::{Matrix4, Matrix4x3, SMatrix, Vector3, Vector4};

use dec_model::Model;

use crate::error::SimError;
use crate::propagator::MAX_SCALED_STEP;

/// One step of the noisy model on a fixed grid step h.
#[derive(Debug, Clone, PartialEq)]
pub struct NoisyPropagator {
    dt: f64,
    dead_band: f64,
    transition: Matrix4<f64>,
    /// Γ₀ B.
    hold_start: Matrix4x3<f64>,
    /// Γ₁ B.
    hold_end: Matrix4x3<f64>,
}

fn one_norm(a: &Matrix4<f64>) -> f64 {
    a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max)
}

impl NoisyPropagator {
    /// e^{Ah}, Γ₀ B and Γ₁ B for the grid step `dt` (s).
    ///
    /// Errors: dt not positive and finite, or ‖A‖₁ dt above [`MAX_SCALED_STEP`].
    pub fn new(model: &Model, dt: f64) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::StepSize(dt));
        }
        let a = model.a_matrix();
        let scaled = one_norm(&a) * dt;
        if scaled.is_nan() || scaled > MAX_SCALED_STEP {
            return Err(SimError::StepTooLarge {
                dt,
                scaled,
                limit: MAX_SCALED_STEP,
            });
        }
        let (transition, gamma, gamma1) = hold_integrals(&a, dt);
        let d = model.noise_directions();
        let b = Matrix4x3::from_columns(&[d.tilt_speed, d.dead_band, d.motor_torque]);
        Ok(Self {
            dt,
            dead_band: model.params().sensory.dead_band,
            transition,
            hold_start: (gamma - gamma1) * b,
            hold_end: gamma1 * b,
        })
    }

    /// The grid step h, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The forcing f = [u, ρ(u + n), m] at one grid instant.
    #[inline]
    pub fn forcing(
        &self,
        tilt_speed: f64,
        vestibular_noise: f64,
        motor_torque: f64,
    ) -> Vector3<f64> {
        Vector3::new(
            tilt_speed,
            dec_model::dead_band(tilt_speed + vestibular_noise, self.dead_band),
            motor_torque,
        )
    }

    /// x_{k+1} = e^{Ah} x_k + Γ₀ B f_k + Γ₁ B f_{k+1}.
    #[inline]
    pub fn step(&self, x: &Vector4<f64>, start: &Vector3<f64>, end: &Vector3<f64>) -> Vector4<f64> {
        self.transition * x + self.hold_start * start + self.hold_end * end
    }

    /// e^{Ah}.
    pub fn transition_matrix(&self) -> &Matrix4<f64> {
        &self.transition
    }
}

/// (e^{Ah}, Γ = ∫₀ʰ e^{A(h−s)} ds, Γ₁ = ∫₀ʰ e^{A(h−s)} s/h ds) by Van Loan's block exponential.
pub fn hold_integrals(a: &Matrix4<f64>, h: f64) -> (Matrix4<f64>, Matrix4<f64>, Matrix4<f64>) {
    let mut block = SMatrix::<f64, 12, 12>::zeros();
    block.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * h));
    for i in 0..4 {
        block[(i, 4 + i)] = 1.0;
        block[(4 + i, 8 + i)] = 1.0;
    }
    let e = block.exp();
    let transition = e.fixed_view::<4, 4>(0, 0).into_owned();
    let gamma = e.fixed_view::<4, 4>(0, 4).into_owned() * h;
    let gamma1 = e.fixed_view::<4, 4>(0, 8).into_owned() * h;
    (transition, gamma, gamma1)
}
