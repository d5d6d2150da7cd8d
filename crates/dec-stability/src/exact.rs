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

use crate::eigen::sort_eigenvalues;
use crate::lemma1::{Inequality, Lemma1};
use crate::polynomial::quadratic_roots;
use crate::predicates::ExactPlant;

/// The exact conditions for the three non-zero eigenvalues, with their margins.
///
/// Every `holds` is the exact sign of its margin (see [`crate::ExactPlant`]); `lhs`,
/// `rhs` and `margin` are f64 for reading.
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
    /// The closed-form roots of p, -c_L and (a2 ± √(a2² + 4(a1 + a3)))/2, with a2 and
    /// a1 + a3 the exact values rounded to f64; sorted like the eigenvalues (real part,
    /// then imaginary part, largest first).
    #[serde(serialize_with = "crate::complex_serde::many")]
    pub closed_form_eigenvalues: Vec<Complex64>,
    /// Whether Lemma 1 is sufficient here: `null` when its inequalities do not all hold
    /// (the lemma then claims nothing), else whether Ã is stable as it claims (false
    /// exactly for a counterexample to Lemma 1).
    pub lemma1_sufficient_here: Option<bool>,
    /// Whether Lemma 1 is necessary here: `null` when Ã is not stable (nothing to be
    /// necessary for), else whether its inequalities hold (always true: they are the
    /// Descartes sign conditions, necessary for stability).
    pub lemma1_necessary_here: Option<bool>,
}

impl ExactConditions {
    /// Evaluates the exact conditions for a model, given its Lemma 1 evaluation.
    pub fn of(model: &Model, lemma1: &Lemma1) -> Self {
        Self::with_plant(model, &ExactPlant::of(model), lemma1)
    }

    /// The conditions for a model whose exact plant is already prepared.
    pub(crate) fn with_plant(model: &Model, plant: &ExactPlant, lemma1: &Lemma1) -> Self {
        let p = model.params();
        let k_g = model.gravity_compensation_gain();
        let mgh = p.gravity_torque_gain();
        let (kp, kd) = (p.controller.kp, p.controller.kd);
        let margins = plant
            .margins(kp, kd)
            .expect("a validated Model has finite gains");
        let leak_rate_positive = Inequality::exact(0.0, p.sensory.leak_rate, &margins[0]);
        let damping = Inequality::exact(kd, -p.passive.damping, &margins[1]);
        let stiffness = Inequality::exact(kp, k_g - mgh - p.passive.stiffness, &margins[2]);
        let reduced_matrix_stable = leak_rate_positive.holds && damping.holds && stiffness.holds;
        let closed_form_eigenvalues = closed_form_roots(plant, kp, kd);
        Self {
            leak_rate_positive,
            damping,
            stiffness,
            reduced_matrix_stable,
            closed_form_eigenvalues,
            lemma1_sufficient_here: lemma1.all_hold.then_some(reduced_matrix_stable),
            lemma1_necessary_here: reduced_matrix_stable.then_some(lemma1.all_hold),
        }
    }
}

/// -c_L and the roots of λ² - a2 λ - (a1 + a3) from the exactly rounded coefficients,
/// sorted by real part, then imaginary part, largest first.
pub(crate) fn closed_form_roots(plant: &ExactPlant, kp: f64, kd: f64) -> Vec<Complex64> {
    let (a2, a1_plus_a3) = plant
        .quadratic_coefficients(kp, kd)
        .unwrap_or((f64::NAN, f64::NAN));
    let (r1, r2) = quadratic_roots(-a2, -a1_plus_a3);
    let leak = -crate::predicates::nearest_f64(&plant.values().leak_rate);
    let mut roots = vec![
        Complex64::new(if leak == 0.0 { 0.0 } else { leak }, 0.0),
        r1,
        r2,
    ];
    sort_eigenvalues(&mut roots);
    roots
}
