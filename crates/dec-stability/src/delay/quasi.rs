//! The gain- and delay-dependent factor q(λ) of the delayed characteristic function.
//!
//! det(λI − A0 − A1 e^{−λτ}) = λ (λ + c_L) q(λ) / J_B (`docs/derivation.md` §9) with
//!
//! q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ} (K_p^a − K_G + K_d^a λ)
//!      = P(λ) − e^{−λτ} G(λ),
//!
//! P(λ) = J_B λ² − K_d^p λ − k0 the undelayed part (inertia, passive torque, gravity) and
//! G(λ) = k_a + K_d^a λ the delayed active torque, k0 = m g h + K_p^p, k_a = K_p^a − K_G.

use dec_model::{Model, SwayLoop};
use num_complex::Complex64;

/// q(λ) = J λ² − d_p λ − k0 − e^{−λτ}(k_a + d_a λ), a second-order retarded quasi-polynomial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuasiPolynomial {
    /// J_B, the body's moment of inertia about the ankle, kg·m² (> 0).
    pub inertia: f64,
    /// K_d^p, the passive damping, N·m·s/rad (enters q as −K_d^p λ).
    pub passive_damping: f64,
    /// k0 = m g h + K_p^p, N·m/rad (enters q as −k0).
    pub undelayed_stiffness: f64,
    /// k_a = K_p^a − K_G, the delayed net stiffness, N·m/rad.
    pub delayed_stiffness: f64,
    /// K_d^a, the delayed active damping, N·m·s/rad.
    pub delayed_damping: f64,
    /// τ, s.
    pub delay: f64,
}

impl QuasiPolynomial {
    /// The q of a model, at the model's delay ([`SwayLoop::of`], the constants shared
    /// with the simulation's delayed orbit).
    pub fn of(model: &Model) -> Self {
        Self::from_sway_loop(&SwayLoop::of(model))
    }

    /// The q of the loop constants `sway`.
    pub fn from_sway_loop(sway: &SwayLoop) -> Self {
        Self {
            inertia: sway.inertia,
            passive_damping: sway.passive_damping,
            undelayed_stiffness: sway.undelayed_stiffness,
            delayed_stiffness: sway.delayed_stiffness,
            delayed_damping: sway.active_damping,
            delay: sway.delay,
        }
    }

    /// The same q with the active gains K_p^a, K_d^a replaced, given K_G.
    pub fn with_gains(&self, kp: f64, kd: f64, gravity_compensation_gain: f64) -> Self {
        Self {
            delayed_stiffness: kp - gravity_compensation_gain,
            delayed_damping: kd,
            ..*self
        }
    }

    /// The same q at another delay.
    pub fn with_delay(&self, delay: f64) -> Self {
        Self { delay, ..*self }
    }

    /// q(μ − σ) as a quasi-polynomial in μ: the shift by −σ keeps the form, with
    /// d_p' = d_p + 2Jσ, k0' = k0 − Jσ² − d_p σ, k_a' = e^{στ}(k_a − d_a σ), d_a' = e^{στ} d_a.
    /// Its roots are those of q moved right by σ, so q has spectral abscissa < −σ exactly when
    /// the shifted q is stable.
    pub fn shifted(&self, sigma: f64) -> Self {
        let grow = (sigma * self.delay).exp();
        Self {
            inertia: self.inertia,
            passive_damping: self.passive_damping + 2.0 * self.inertia * sigma,
            undelayed_stiffness: self.undelayed_stiffness
                - self.inertia * sigma * sigma
                - self.passive_damping * sigma,
            delayed_stiffness: grow * (self.delayed_stiffness - self.delayed_damping * sigma),
            delayed_damping: grow * self.delayed_damping,
            delay: self.delay,
        }
    }

    /// P(λ) = J λ² − d_p λ − k0.
    pub fn undelayed(&self, lambda: Complex64) -> Complex64 {
        lambda * (lambda * self.inertia - self.passive_damping) - self.undelayed_stiffness
    }

    /// G(λ) = k_a + d_a λ.
    pub fn delayed(&self, lambda: Complex64) -> Complex64 {
        lambda * self.delayed_damping + self.delayed_stiffness
    }

    /// q(λ).
    pub fn value(&self, lambda: Complex64) -> Complex64 {
        self.undelayed(lambda) - (-lambda * self.delay).exp() * self.delayed(lambda)
    }

    /// q(λ) and q'(λ) = 2Jλ − d_p + e^{−λτ}(τ G(λ) − d_a).
    pub fn value_and_derivative(&self, lambda: Complex64) -> (Complex64, Complex64) {
        let e = (-lambda * self.delay).exp();
        let g = self.delayed(lambda);
        let value = self.undelayed(lambda) - e * g;
        let slope = lambda * (2.0 * self.inertia) - self.passive_damping
            + e * (g * self.delay - self.delayed_damping);
        (value, slope)
    }

    /// A magnitude scale of the terms of q at λ, for relative residuals:
    /// J|λ|² + |d_p||λ| + |k0| + |e^{−λτ}|(|k_a| + |d_a||λ|).
    pub fn scale(&self, lambda: Complex64) -> f64 {
        let r = lambda.norm();
        let e = (-lambda.re * self.delay).exp();
        self.inertia * r * r
            + self.passive_damping.abs() * r
            + self.undelayed_stiffness.abs()
            + e * (self.delayed_stiffness.abs() + self.delayed_damping.abs() * r)
    }

    /// The delay-free quadratic q at τ = 0: J λ² − (d_p + d_a) λ − (k0 + k_a), highest first.
    pub fn delay_free_coefficients(&self) -> [f64; 3] {
        [
            self.inertia,
            -(self.passive_damping + self.delayed_damping),
            -(self.undelayed_stiffness + self.delayed_stiffness),
        ]
    }

    /// Whether every term is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.inertia,
            self.passive_damping,
            self.undelayed_stiffness,
            self.delayed_stiffness,
            self.delayed_damping,
            self.delay,
        ]
        .iter()
        .all(|v| v.is_finite())
    }

    /// Newton's method on q from `start`: at most 60 steps, stopping when the step is below
    /// 4 ulp of |λ|. Returns the root and |q(λ)| / scale(λ), or `None` if it left the finite range.
    pub fn newton(&self, start: Complex64) -> Option<(Complex64, f64)> {
        let mut lambda = start;
        for _ in 0..60 {
            let (v, d) = self.value_and_derivative(lambda);
            if d.norm() == 0.0 {
                break;
            }
            let step = v / d;
            if !(step.re.is_finite() && step.im.is_finite()) {
                return None;
            }
            lambda -= step;
            if step.norm() <= 4.0 * f64::EPSILON * lambda.norm().max(1e-300) {
                break;
            }
        }
        let residual = self.value(lambda).norm() / self.scale(lambda);
        (lambda.re.is_finite() && lambda.im.is_finite()).then_some((lambda, residual))
    }
}
