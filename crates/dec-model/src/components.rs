//! The component equations of the paper, one physical relation at a time.
//!
//! These are the ground truth the reduced model of [`crate::Model`] is derived
//! from and tested against: nothing here uses the coefficients a1..a4, b or f, g.
//! Assumption 1 of the paper holds throughout: the measured angles equal the
//! physical ones (α̌_BS = α_BS, α̌_BF = α_BF).

use nalgebra::Vector4;
use serde::Serialize;

use crate::nonlinearity::dead_band;
use crate::params::Params;

/// The physical state, named. Angles in rad, rates in rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicalState {
    /// α_BS, body sway with respect to the vertical.
    pub body_sway: f64,
    /// α̇_BS, body sway rate.
    pub body_sway_rate: f64,
    /// α̂_FS, the leaky-integrator estimate of the support-surface tilt, paper eq. (leakyInt).
    pub tilt_estimate: f64,
    /// α_FS, the support-surface (platform) tilt.
    pub platform_tilt: f64,
}

impl PhysicalState {
    /// From the reduced state x = [α_BS, α̇_BS, α̂_BS, α_FS], using
    /// α̂_FS = α̂_BS - α̌_BF = x3 - (x1 - x4), paper eq. (gettingalfahat).
    pub fn from_reduced(x: &Vector4<f64>) -> Self {
        Self {
            body_sway: x[0],
            body_sway_rate: x[1],
            tilt_estimate: x[2] - (x[0] - x[3]),
            platform_tilt: x[3],
        }
    }

    /// The reduced state [α_BS, α̇_BS, α̂_BS, α_FS], with α̂_BS = α̂_FS + α_BF.
    pub fn to_reduced(&self) -> Vector4<f64> {
        Vector4::new(
            self.body_sway,
            self.body_sway_rate,
            self.tilt_estimate + self.ankle_angle(),
            self.platform_tilt,
        )
    }

    /// α_BF = α_BS - α_FS, the ankle angle, paper eq. (angles_eq).
    pub fn ankle_angle(&self) -> f64 {
        self.body_sway - self.platform_tilt
    }
}

/// Every intermediate signal of the component model at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Signals {
    /// α_BF = α_BS - α_FS, rad.
    pub ankle_angle: f64,
    /// α̇_BF = α̇_BS - u, rad/s.
    pub ankle_angle_rate: f64,
    /// The sensor-fused tilt speed α̇̂_FS = α̇̌_BS - α̇̌_BF (equals u under Assumption 1,
    /// u + n with vestibular noise n), rad/s.
    pub fused_tilt_speed: f64,
    /// d/dt α̂_FS = ρ(α̇̂_FS) - c_L α̂_FS, rad/s.
    pub tilt_estimate_rate: f64,
    /// α̂_BS = α̂_FS + α̌_BF, the body-sway estimate, rad.
    pub body_sway_estimate: f64,
    /// d/dt α̂_BS, rad/s.
    pub body_sway_estimate_rate: f64,
    /// T_G = m g h α_BS (small-angle gravity torque), N·m.
    pub gravity_torque: f64,
    /// T_p = K_p^p α_BF + K_d^p α̇_BF, N·m.
    pub passive_torque: f64,
    /// T_a^G = K_G α̌_BS, N·m.
    pub gravity_compensation_torque: f64,
    /// T_a^a = K_p^a ε + K_d^a ε̇ with ε = α̂_BS, N·m.
    pub servo_torque: f64,
    /// T_a = -T_a^G + T_a^a (+ the motor noise m, if any), the active ankle torque, N·m.
    pub ankle_torque: f64,
    /// α̈_BS = (T_a + T_p + T_G) / J_B, rad/s², paper eq. (eqd1).
    pub body_sway_acceleration: f64,
}

/// Evaluates the component equations at one instant for tilt speed `tilt_speed` (u, rad/s).
///
/// `gravity_compensation_gain` is K_G in N·m/rad (see [`Params::gravity_compensation_gain`]).
pub fn signals(
    params: &Params,
    gravity_compensation_gain: f64,
    state: &PhysicalState,
    tilt_speed: f64,
) -> Signals {
    signals_with_noise(
        params,
        gravity_compensation_gain,
        state,
        tilt_speed,
        SensorimotorNoise::default(),
    )
}

/// Noise added to the component model's signals at one instant (see [`signals_with_noise`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SensorimotorNoise {
    /// n, added to the vestibular sway-rate signal α̇̌_BS = α̇_BS + n, rad/s.
    pub vestibular_rate: f64,
    /// m, added to the active ankle torque T_a, N·m.
    pub motor_torque: f64,
}

/// [`signals`] with sensor and motor noise: the vestibular organ reports the sway rate
/// α̇̌_BS = α̇_BS + n, so the fused tilt speed α̇̌_BS − α̇̌_BF becomes u + n; the active
/// torque is T_a = −T_a^G + T_a^a + m. Gravity compensation uses the sway angle α̌_BS,
/// which stays exact (Assumption 1).
pub fn signals_with_noise(
    params: &Params,
    gravity_compensation_gain: f64,
    state: &PhysicalState,
    tilt_speed: f64,
    noise: SensorimotorNoise,
) -> Signals {
    let body = &params.body;
    let ankle_angle = state.ankle_angle();
    let ankle_angle_rate = state.body_sway_rate - tilt_speed;
    // Vestibular sway rate (with its noise) minus proprioceptive ankle rate.
    let vestibular_sway_rate = state.body_sway_rate + noise.vestibular_rate;
    let fused_tilt_speed = vestibular_sway_rate - ankle_angle_rate;
    let tilt_estimate_rate = dead_band(fused_tilt_speed, params.sensory.dead_band)
        - params.sensory.leak_rate * state.tilt_estimate;
    let body_sway_estimate = state.tilt_estimate + ankle_angle;
    let body_sway_estimate_rate = tilt_estimate_rate + ankle_angle_rate;
    let gravity_torque = body.mass * body.gravity * body.com_height * state.body_sway;
    let passive_torque =
        params.passive.stiffness * ankle_angle + params.passive.damping * ankle_angle_rate;
    let gravity_compensation_torque = gravity_compensation_gain * state.body_sway;
    // ε = α̂_BS - α_ref with α_ref = 0.
    let servo_torque =
        params.controller.kp * body_sway_estimate + params.controller.kd * body_sway_estimate_rate;
    let ankle_torque = -gravity_compensation_torque + servo_torque + noise.motor_torque;
    let body_sway_acceleration = (ankle_torque + passive_torque + gravity_torque) / body.inertia;
    Signals {
        ankle_angle,
        ankle_angle_rate,
        fused_tilt_speed,
        tilt_estimate_rate,
        body_sway_estimate,
        body_sway_estimate_rate,
        gravity_torque,
        passive_torque,
        gravity_compensation_torque,
        servo_torque,
        ankle_torque,
        body_sway_acceleration,
    }
}

/// The time derivative of the reduced state [α_BS, α̇_BS, α̂_BS, α_FS] computed
/// from the component equations alone.
pub fn reduced_state_derivative(
    params: &Params,
    gravity_compensation_gain: f64,
    x: &Vector4<f64>,
    tilt_speed: f64,
) -> Vector4<f64> {
    let state = PhysicalState::from_reduced(x);
    let s = signals(params, gravity_compensation_gain, &state, tilt_speed);
    Vector4::new(
        state.body_sway_rate,
        s.body_sway_acceleration,
        s.body_sway_estimate_rate,
        tilt_speed,
    )
}

/// [`reduced_state_derivative`] with vestibular-rate noise n and motor torque noise m
/// added to the component signals ([`signals_with_noise`]).
pub fn reduced_state_derivative_with_noise(
    params: &Params,
    gravity_compensation_gain: f64,
    x: &Vector4<f64>,
    tilt_speed: f64,
    noise: SensorimotorNoise,
) -> Vector4<f64> {
    let state = PhysicalState::from_reduced(x);
    let s = signals_with_noise(params, gravity_compensation_gain, &state, tilt_speed, noise);
    Vector4::new(
        state.body_sway_rate,
        s.body_sway_acceleration,
        s.body_sway_estimate_rate,
        tilt_speed,
    )
}

/// The time derivative of the reduced state with the feedback delay, from the component
/// equations alone: the active torque T_a = −T_a^G + T_a^a is the one the controller
/// computed τ ago (from the state `delayed_x` and tilt speed `delayed_tilt_speed` at t − τ),
/// while passive torque, gravity and the estimator act on the current state `x` and tilt
/// speed `tilt_speed`:
///
/// J_B α̈_BS(t) = T_a(t − τ) + T_p(t) + T_G(t).
pub fn reduced_state_derivative_delayed(
    params: &Params,
    gravity_compensation_gain: f64,
    x: &Vector4<f64>,
    tilt_speed: f64,
    delayed_x: &Vector4<f64>,
    delayed_tilt_speed: f64,
) -> Vector4<f64> {
    let state = PhysicalState::from_reduced(x);
    let now = signals(params, gravity_compensation_gain, &state, tilt_speed);
    let then = signals(
        params,
        gravity_compensation_gain,
        &PhysicalState::from_reduced(delayed_x),
        delayed_tilt_speed,
    );
    let body_sway_acceleration =
        (then.ankle_torque + now.passive_torque + now.gravity_torque) / params.body.inertia;
    Vector4::new(
        state.body_sway_rate,
        body_sway_acceleration,
        now.body_sway_estimate_rate,
        tilt_speed,
    )
}
