//! The paper's Lemma 1: three inequalities on K_p^a and K_d^a, paper eqs. (ineq1)–(ineq3).

use dec_model::Model;
use num_rational::BigRational;
use serde::Serialize;

use crate::predicates::{holds, margin_value, ExactPlant};

/// One strict inequality `lhs < rhs`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Inequality {
    /// Left side (the gains).
    pub lhs: f64,
    /// Right side (the plant).
    pub rhs: f64,
    /// rhs - lhs: how far the gains are inside (positive) or outside (negative), in the
    /// units of the gains; the exact margin rounded to the nearest f64.
    pub margin: f64,
    /// Whether lhs < rhs, decided exactly (the sign of the exact margin).
    pub holds: bool,
}

impl Inequality {
    /// `lhs < rhs`.
    pub fn less_than(lhs: f64, rhs: f64) -> Self {
        Self {
            lhs,
            rhs,
            margin: rhs - lhs,
            holds: lhs < rhs,
        }
    }

    /// An inequality whose sides are reported as computed in f64 and whose margin and
    /// truth come from the exact margin (see [`crate::ExactPlant`]).
    pub(crate) fn exact(lhs: f64, rhs: f64, margin: &BigRational) -> Self {
        Self {
            lhs,
            rhs,
            margin: margin_value(margin),
            holds: holds(margin),
        }
    }
}

/// Lemma 1's three inequalities, as printed in the paper (they are correct
/// transcriptions of the Descartes sign conditions c2 > 0, c1 > 0, c0 > 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lemma1 {
    /// (ineq1) K_d^a < c_L J_B - K_d^p, in N·m·s/rad (⇔ c2 = b - a2 > 0).
    pub ineq1: Inequality,
    /// (ineq2) K_p^a + K_d^a c_L < K_G - m g h - K_p^p - c_L K_d^p, in N·m/rad (⇔ c1 > 0).
    pub ineq2: Inequality,
    /// (ineq3) K_p^a < K_G - m g h - K_p^p, in N·m/rad (⇔ c0 = -b(a1 + a3) > 0 when c_L > 0).
    pub ineq3: Inequality,
    /// All three hold: Lemma 1 then claims three eigenvalues with negative real part.
    pub all_hold: bool,
}

impl Lemma1 {
    /// Evaluates the three inequalities for a model, each decided exactly.
    pub fn of(model: &Model) -> Self {
        Self::with_plant(model, &ExactPlant::of(model))
    }

    /// The inequalities for a model whose exact plant is already prepared.
    pub(crate) fn with_plant(model: &Model, plant: &ExactPlant) -> Self {
        let p = model.params();
        let k_g = model.gravity_compensation_gain();
        let mgh = p.gravity_torque_gain();
        let (kpa, kda) = (p.controller.kp, p.controller.kd);
        let (kpp, kdp) = (p.passive.stiffness, p.passive.damping);
        let c_l = p.sensory.leak_rate;
        let j = p.body.inertia;
        let margins = plant
            .margins(kpa, kda)
            .expect("a validated Model has finite gains");
        let ineq1 = Inequality::exact(kda, c_l * j - kdp, &margins[3]);
        let ineq2 = Inequality::exact(kpa + kda * c_l, k_g - mgh - kpp - c_l * kdp, &margins[4]);
        let ineq3 = Inequality::exact(kpa, k_g - mgh - kpp, &margins[5]);
        Self {
            ineq1,
            ineq2,
            ineq3,
            all_hold: ineq1.holds && ineq2.holds && ineq3.holds,
        }
    }
}
