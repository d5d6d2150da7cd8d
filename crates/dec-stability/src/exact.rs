//! The exact stability conditions that replace Lemma 1.
//!
//! Because p(λ) = (λ + c_L)(λ² - a2 λ - (a1 + a3)), the three eigenvalues of Ã
//! have negative real part exactly when c_L > 0, a2 < 0 and a1 + a3 < 0, that is
//!
//! - K_d^a < -K_d^p (damping: a2 = (K_d^a + K_d^p)/J_B < 0),
//! - K_p^a < K_G - m g h - K_p^p (stiffness: a1 + a3 = (K_p^p + m g h - K_G + K_p^a)/J_B < 0).
//!
//! Lemma 1's (ineq1) allows -K_d^p <= K_d^a < c_L J_B - K_d^p, where a2 >= 0 and
//! the quadratic factor has roots with non-negative real part: Descartes' rule
//! of signs gives a necessary, not a sufficient, condition.

use dec_model::Model;
use num_complex::Complex64;
use serde::Serialize;

use crate::lemma1::{Inequality, Lemma1};
use crate::polynomial::Factorisation;

/// The exact conditions for the three non-zero eigenvalues, with their margins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExactConditions {
    /// 0 < c_L (the leak root -c_L is negative), in 1/s.
    pub leak_rate_positive: Inequality,
    /// K_d^a < -K_d^p, in N·m·s/rad (equivalently a2 < 0).
    pub damping: Inequality,
    /// K_p^a < K_G - m g h - K_p^p, in N·m/rad (equivalently a1 + a3 < 0).
    pub stiffness: Inequality,
    /// All three hold: Ã is Hurwitz, the three eigenvalues besides the integrator's 0
    /// have negative real part.
    pub reduced_matrix_stable: bool,
    /// The closed-form roots of p: -c_L and (a2 ± √(a2² + 4(a1 + a3)))/2.
    #[serde(serialize_with = "crate::complex_serde::many")]
    pub closed_form_eigenvalues: Vec<Complex64>,
    /// False exactly when Lemma 1's inequalities all hold but Ã is not stable,
    /// i.e. when these parameters are a counterexample to Lemma 1.
    pub lemma1_sufficient_here: bool,
    /// Whether Lemma 1's inequalities are implied by the exact conditions here
    /// (they always are when Ã is stable: Lemma 1 is necessary).
    pub lemma1_necessary_here: bool,
}

impl ExactConditions {
    /// Evaluates the exact conditions for a model, given its Lemma 1 evaluation.
    pub fn of(model: &Model, lemma1: &Lemma1) -> Self {
        let p = model.params();
        let k_g = model.gravity_compensation_gain();
        let mgh = p.gravity_torque_gain();
        let leak_rate_positive = Inequality::less_than(0.0, p.sensory.leak_rate);
        let damping = Inequality::less_than(p.controller.kd, -p.passive.damping);
        let stiffness = Inequality::less_than(p.controller.kp, k_g - mgh - p.passive.stiffness);
        let reduced_matrix_stable = leak_rate_positive.holds && damping.holds && stiffness.holds;
        let closed_form_eigenvalues = Factorisation::of(&model.coefficients()).roots().to_vec();
        Self {
            leak_rate_positive,
            damping,
            stiffness,
            reduced_matrix_stable,
            closed_form_eigenvalues,
            lemma1_sufficient_here: !lemma1.all_hold || reduced_matrix_stable,
            lemma1_necessary_here: !reduced_matrix_stable || lemma1.all_hold,
        }
    }
}
