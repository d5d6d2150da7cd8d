//! How sensor and motor noise enter the reduced model (derived from
//! [`crate::components::signals_with_noise`], see `docs/noise.md`).
//!
//! With vestibular-rate noise n the fused tilt speed is u + n, so the estimator sees
//! ρ(u + n); the exogenous terms of B(u) (the passive damping on α̇_BF = α̇_BS − u, the
//! −u of α̇_BF inside d/dt α̂_BS, and α̇_FS = u) keep the noise-free u. Writing
//! B(u) = b_u u + b_ρ ρ(u) (g(u) = ρ(u) − u), the noisy right-hand side is
//!
//! ẋ = A x + b_u u + b_ρ ρ(u + n) + b_m m,
//!
//! b_u = [0, −(K_d^a + K_d^p)/J_B, −1, 1]ᵀ, b_ρ = [0, K_d^a/J_B, 1, 0]ᵀ and
//! b_m = [0, 1/J_B, 0, 0]ᵀ for a motor torque noise m added to T_a.

use nalgebra::Vector4;

use crate::model::Model;
use crate::nonlinearity::dead_band;

/// The three input directions of the noisy reduced model (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseDirections {
    /// b_u, the coefficient of the exogenous tilt speed u (rad/s).
    pub tilt_speed: Vector4<f64>,
    /// b_ρ, the coefficient of the dead band's output ρ(u + n) (rad/s).
    pub dead_band: Vector4<f64>,
    /// b_m, the coefficient of the motor torque noise m (N·m).
    pub motor_torque: Vector4<f64>,
}

impl Model {
    /// b_u, b_ρ, b_m: ẋ = A x + b_u u + b_ρ ρ(u + n) + b_m m.
    pub fn noise_directions(&self) -> NoiseDirections {
        let p = self.params();
        let j = p.body.inertia;
        NoiseDirections {
            tilt_speed: Vector4::new(0.0, -(p.controller.kd + p.passive.damping) / j, -1.0, 1.0),
            dead_band: Vector4::new(0.0, p.controller.kd / j, 1.0, 0.0),
            motor_torque: Vector4::new(0.0, 1.0 / j, 0.0, 0.0),
        }
    }

    /// ẋ = A x + b_u u + b_ρ ρ(u + n) + b_m m: the reduced right-hand side with
    /// vestibular-rate noise `vestibular_noise` (n, rad/s) and motor torque noise
    /// `motor_torque` (m, N·m). With n = m = 0 it is [`Model::derivative`].
    pub fn derivative_with_noise(
        &self,
        state: &Vector4<f64>,
        tilt_speed: f64,
        vestibular_noise: f64,
        motor_torque: f64,
    ) -> Vector4<f64> {
        let d = self.noise_directions();
        let rho = dead_band(
            tilt_speed + vestibular_noise,
            self.params().sensory.dead_band,
        );
        self.a_matrix() * state
            + d.tilt_speed * tilt_speed
            + d.dead_band * rho
            + d.motor_torque * motor_torque
    }
}
