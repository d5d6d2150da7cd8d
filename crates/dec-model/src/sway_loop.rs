//! The scalar sway loop: the torque constants that the delayed characteristic function
//! and the sway's frequency response are written in.
//!
//! Eliminating the estimator and the platform from the component equations (active torque
//! T_a = −K_G α_BS + K_p^a α̂_BS + K_d^a d/dt α̂_BS acting τ late, passive torque on
//! α_BF = α_BS − α_FS, gravity m g h α_BS) gives, with A0, A1 the delayed split of
//! [`Model::delayed_form`],
//!
//! det(λI − A0 − A1 e^{−λτ}) = λ (λ + c_L) q(λ) / J_B,
//!
//! q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ} (K_p^a − K_G + K_d^a λ)
//!
//! (`docs/derivation.md` §9; the test below checks the identity against the matrices).
//! The stability analysis and the delayed periodic orbit both start from these constants;
//! they are computed here once, from the parameters, not from A.

use nalgebra::Complex;

use crate::model::Model;

/// The constants of q(λ) and of the loop's numerator K_p^a + K_d^a λ, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwayLoop {
    /// J_B, the body's moment of inertia about the ankle, kg·m² (> 0).
    pub inertia: f64,
    /// K_d^p, the passive damping, N·m·s/rad (enters q as −K_d^p λ).
    pub passive_damping: f64,
    /// k0 = m g h + K_p^p, N·m/rad (enters q as −k0).
    pub undelayed_stiffness: f64,
    /// k_a = K_p^a − K_G, the delayed net stiffness, N·m/rad.
    pub delayed_stiffness: f64,
    /// K_p^a, the active proportional gain, N·m/rad.
    pub active_stiffness: f64,
    /// K_d^a, the active (delayed) damping, N·m·s/rad.
    pub active_damping: f64,
    /// c_L, the leak rate of the tilt estimate, 1/s.
    pub leak_rate: f64,
    /// τ, the feedback delay, s.
    pub delay: f64,
}

impl SwayLoop {
    /// The constants of `model`, at the model's delay.
    pub fn of(model: &Model) -> Self {
        let p = model.params();
        Self {
            inertia: p.body.inertia,
            passive_damping: p.passive.damping,
            undelayed_stiffness: p.gravity_torque_gain() + p.passive.stiffness,
            delayed_stiffness: p.controller.kp - model.gravity_compensation_gain(),
            active_stiffness: p.controller.kp,
            active_damping: p.controller.kd,
            leak_rate: p.sensory.leak_rate,
            delay: p.controller.delay,
        }
    }

    /// q(λ) = J_B λ² − K_d^p λ − k0 − e^{−λτ} (k_a + K_d^a λ) (module docs).
    pub fn q(&self, lambda: Complex<f64>) -> Complex<f64> {
        let decay = (-lambda * self.delay).exp();
        lambda * lambda * self.inertia
            - lambda * self.passive_damping
            - self.undelayed_stiffness
            - decay * (lambda * self.active_damping + self.delayed_stiffness)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;
    use nalgebra::Matrix4;

    /// The identity of the module docs, against the 4 × 4 determinant of the delayed
    /// split (which dec-model's tests derive from the component equations), at several
    /// delays, gains and points λ off and on the imaginary axis.
    #[test]
    fn q_is_the_characteristic_function_over_lambda_and_the_leak() {
        for (kp, kd) in [(1200.0, 300.0), (-300.0, 50.0), (0.0, 0.0)] {
            for delay in [0.0, 0.05, 0.15, 0.7] {
                let mut params = Params::human().with_delay(delay).expect("valid delay");
                params.controller.kp = kp;
                params.controller.kd = kd;
                let model = Model::new(params).expect("valid test model");
                let form = model.delayed_form();
                let sway = SwayLoop::of(&model);
                for lambda in [
                    Complex::new(0.3, 0.0),
                    Complex::new(-0.7, 2.5),
                    Complex::new(0.0, 9.0),
                    Complex::new(1.5, -40.0),
                ] {
                    let decay = (-lambda * delay).exp();
                    let m: Matrix4<Complex<f64>> = Matrix4::from_diagonal_element(lambda)
                        - form.a0.map(|v| Complex::new(v, 0.0))
                        - form.a1.map(|v| Complex::new(v, 0.0) * decay);
                    let det = m.determinant();
                    let reduced =
                        lambda * (lambda + sway.leak_rate) * sway.q(lambda) / sway.inertia;
                    assert!(
                        (det - reduced).norm() <= 1e-11 * det.norm().max(1.0),
                        "kp {kp}, kd {kd}, tau {delay}, lambda {lambda}: {det} vs {reduced}"
                    );
                }
            }
        }
    }
}
