//! Multiplicities of the eigenvalues on the imaginary axis, zero among them.
//!
//! Floating-point eigenvalues cannot decide multiplicity exactly, so the
//! decisions use the tolerances of [`Tolerances`], which the report states. They
//! are made on the closed-form spectrum {0, -c_L, (a2 ± √(a2² + 4(a1 + a3)))/2}
//! rather than on an eigenvalue solver's output: a solver splits a defective
//! eigenvalue of multiplicity k by about ε^(1/k)·‖A‖ (1e-7 here for k = 2),
//! which cannot be told apart from two distinct eigenvalues 1e-7 apart, while
//! the closed forms carry only the rounding of the coefficients. faer's
//! eigenvalues are checked against them (`closed_form_discrepancy`).
//!
//! 1. eigenvalues closer than `cluster · max(1, ‖A‖_F)` form one cluster;
//! 2. a cluster lies on the imaginary axis when the real part of its mean is at
//!    most `axis · max(1, ‖A‖_F)` in magnitude;
//! 3. its geometric multiplicity is 4 - rank(A - μI) for the cluster's point μ
//!    on the axis, the rank counting faer's singular values above
//!    `rank · max(1, σ_max)`.
//!
//! The cluster at zero is taken at μ = 0 exactly and always counts as on the
//! axis: x4 integrates u, so 0 is an eigenvalue of A by structure.

use nalgebra::Matrix4;
use num_complex::Complex64;
use serde::Serialize;

use crate::eigen::{clusters, shifted_singular_values};
use crate::error::StabilityError;

/// The relative tolerances used to decide multiplicities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Eigenvalues within this distance (times max(1, ‖A‖_F)) are one cluster.
    pub cluster: f64,
    /// A cluster whose mean has |Re| at most this (times max(1, ‖A‖_F)) lies on the imaginary axis.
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
    /// The point on the axis (real part set to 0; exactly 0 for the zero cluster).
    #[serde(serialize_with = "crate::complex_serde::one")]
    pub value: Complex64,
    /// How many of A's four eigenvalues sit here.
    pub algebraic_multiplicity: usize,
    /// dim ker(A - λI) = 4 - rank(A - λI).
    pub geometric_multiplicity: usize,
    /// algebraic = geometric: no Jordan block, no secular growth.
    pub semisimple: bool,
    /// Singular values of A - λI, largest first, from which the rank was read.
    pub singular_values: Vec<f64>,
}

/// The zero eigenvalue's multiplicities, the paper's Definition 2 applied to λ = 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroEigenvalue {
    /// Eigenvalues of A in the cluster at zero.
    pub algebraic_multiplicity: usize,
    /// 4 - rank(A), the rank from the singular values.
    pub geometric_multiplicity: usize,
    /// algebraic = geometric.
    pub semisimple: bool,
}

/// The spectrum of A as far as stability is concerned.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxisAnalysis {
    pub zero: ZeroEigenvalue,
    pub on_axis: Vec<AxisEigenvalue>,
    /// Cluster means with real part above the axis tolerance.
    pub right_half_plane: Vec<Complex64>,
}

/// max(1, ‖A‖_F): the scale every relative tolerance of [`Tolerances`] multiplies.
pub(crate) fn tolerance_scale(a: &Matrix4<f64>) -> f64 {
    a.norm().max(1.0)
}

fn rank(singular_values: &[f64], tolerance: f64) -> usize {
    let largest = singular_values.first().copied().unwrap_or(0.0).max(1.0);
    singular_values
        .iter()
        .filter(|&&s| s > tolerance * largest)
        .count()
}

/// Groups the eigenvalues, finds those on the imaginary axis and their multiplicities.
pub(crate) fn analyse_axis(
    a: &Matrix4<f64>,
    eigenvalues: &[Complex64],
    tol: &Tolerances,
) -> Result<AxisAnalysis, StabilityError> {
    let scale = tolerance_scale(a);
    // Zero first: it is an eigenvalue by structure, so its cluster is every
    // eigenvalue within the clustering distance of 0 and lies on the axis whatever
    // the members' mean.
    let (near_zero, rest): (Vec<Complex64>, Vec<Complex64>) = eigenvalues
        .iter()
        .partition(|z| z.norm() <= tol.cluster * scale);
    let singular_values = shifted_singular_values(a, Complex64::new(0.0, 0.0))?;
    let geometric = 4 - rank(&singular_values, tol.rank);
    let algebraic = near_zero.len().max(1);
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
        singular_values,
    }];
    let mut right_half_plane = Vec::new();
    for group in clusters(&rest, tol.cluster * scale) {
        if group.center.re > tol.axis * scale {
            right_half_plane.push(group.center);
        } else if group.center.re >= -tol.axis * scale {
            let point = Complex64::new(0.0, group.center.im);
            let singular_values = shifted_singular_values(a, point)?;
            let geometric = 4 - rank(&singular_values, tol.rank);
            let algebraic = group.members.len();
            on_axis.push(AxisEigenvalue {
                value: point,
                algebraic_multiplicity: algebraic,
                geometric_multiplicity: geometric,
                semisimple: algebraic == geometric,
                singular_values,
            });
        }
    }
    Ok(AxisAnalysis {
        zero,
        on_axis,
        right_half_plane,
    })
}
