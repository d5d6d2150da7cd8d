//! Multiplicities of the eigenvalues on the imaginary axis, zero among them.
//!
//! They are decided by the exact predicates of [`crate::ExactPlant`]: which
//! eigenvalues lie on the axis (0 always; ±i√(-S/J_B) when D = 0 and S < 0), the
//! algebraic multiplicity of 0 from the factorisation λ(λ + c_L)(λ² - (D/J_B)λ - S/J_B)
//! and its geometric multiplicity 4 - rank A from the exact rank conditions. Nothing is
//! decided by clustering floating-point eigenvalues: a solver splits a defective
//! eigenvalue of multiplicity k by about ε^(1/k)·‖A‖, and distinct eigenvalues closer
//! than that (c_L = 1e-8 beside 0) cannot be told from a double one.
//!
//! Floating point reports and cross-checks: faer's singular values of A - μI are
//! printed beside each axis eigenvalue μ, and [`Tolerances`] set how the report's
//! cross-check reads faer's output (the eigenvalues within `cluster · max(1, ‖A‖_F)`
//! of 0, those with real part below `-axis · max(1, ‖A‖_F)`, the singular values above
//! `rank · max(1, σ_max)`); a disagreement with the exact predicates is a warning, never
//! a different verdict.

use nalgebra::Matrix4;
use num_complex::Complex64;
use serde::Serialize;

use crate::eigen::shifted_singular_values;
use crate::error::StabilityError;
use crate::predicates::ExactDecision;

/// The relative tolerances with which the report's cross-check reads faer's eigenvalues
/// and singular values (they decide nothing).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// faer eigenvalues within this distance of 0 (times max(1, ‖A‖_F)) count as 0.
    pub cluster: f64,
    /// faer eigenvalues with real part below -axis·max(1, ‖A‖_F) count as in the open left half-plane.
    pub axis: f64,
    /// Singular values at most this (times max(1, σ_max)) count as zero in a rank.
    pub rank: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            cluster: 1e-9,
            axis: 1e-12,
            rank: 1e-10,
        }
    }
}

/// An eigenvalue on the imaginary axis and its multiplicities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisEigenvalue {
    /// The point on the axis: 0, or ±iω with ω = √(-S/J_B) from the exact S rounded once.
    #[serde(serialize_with = "crate::complex_serde::one")]
    pub value: Complex64,
    /// How many of A's four eigenvalues sit here.
    pub algebraic_multiplicity: usize,
    /// dim ker(A - λI) = 4 - rank(A - λI).
    pub geometric_multiplicity: usize,
    /// algebraic = geometric: no Jordan block, no secular growth.
    pub semisimple: bool,
    /// faer's singular values of A - λI, largest first (reported, not used to decide).
    pub singular_values: Vec<f64>,
}

/// The zero eigenvalue's multiplicities, the paper's Definition 2 applied to λ = 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroEigenvalue {
    /// How many of A's four eigenvalues are 0, decided exactly.
    pub algebraic_multiplicity: usize,
    /// 4 - rank(A), the rank decided exactly; never above the algebraic multiplicity.
    pub geometric_multiplicity: usize,
    /// algebraic = geometric.
    pub semisimple: bool,
}

/// The spectrum of A on the imaginary axis, from the exact decision.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxisAnalysis {
    pub zero: ZeroEigenvalue,
    pub on_axis: Vec<AxisEigenvalue>,
}

/// max(1, ‖A‖_F): the scale every relative tolerance of [`Tolerances`] multiplies.
pub(crate) fn tolerance_scale(a: &Matrix4<f64>) -> f64 {
    a.norm().max(1.0)
}

/// The rank faer's singular values give with the relative tolerance `tolerance`.
pub(crate) fn numerical_rank(singular_values: &[f64], tolerance: f64) -> usize {
    let largest = singular_values.first().copied().unwrap_or(0.0).max(1.0);
    singular_values
        .iter()
        .filter(|&&s| s > tolerance * largest)
        .count()
}

/// The axis eigenvalues and multiplicities the exact decision found, each with faer's
/// singular values of A - μI; `pair_frequency` is ω of the pair ±iω when there is one.
pub(crate) fn axis_from_decision(
    a: &Matrix4<f64>,
    decision: &ExactDecision,
    pair_frequency: f64,
) -> Result<AxisAnalysis, StabilityError> {
    let algebraic = decision.zero_algebraic_multiplicity;
    let geometric = decision.zero_geometric_multiplicity;
    let zero = ZeroEigenvalue {
        algebraic_multiplicity: algebraic,
        geometric_multiplicity: geometric,
        semisimple: algebraic == geometric,
    };
    let mut on_axis = vec![AxisEigenvalue {
        value: Complex64::new(0.0, 0.0),
        algebraic_multiplicity: algebraic,
        geometric_multiplicity: geometric,
        semisimple: algebraic == geometric,
        singular_values: shifted_singular_values(a, Complex64::new(0.0, 0.0))?,
    }];
    if decision.imaginary_pair {
        for im in [pair_frequency, -pair_frequency] {
            let point = Complex64::new(0.0, im);
            // A simple eigenvalue: both multiplicities are 1.
            on_axis.push(AxisEigenvalue {
                value: point,
                algebraic_multiplicity: 1,
                geometric_multiplicity: 1,
                semisimple: true,
                singular_values: shifted_singular_values(a, point)?,
            });
        }
    }
    Ok(AxisAnalysis { zero, on_axis })
}
