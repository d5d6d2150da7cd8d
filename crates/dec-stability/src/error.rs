//! Typed errors of the stability analysis.

use thiserror::Error;

/// Why an analysis could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StabilityError {
    /// The matrix A has a NaN or infinite entry (parameters so extreme that
    /// the coefficients overflow).
    #[error("the coefficient {} of A is not finite: the parameters overflow f64", coefficient_name(*row, *col))]
    NonFiniteMatrix {
        /// Row index, 0-based.
        row: usize,
        /// Column index, 0-based.
        col: usize,
    },
    /// An entry of A is finite but so large (above [`MAX_COEFFICIENT`]) that the
    /// factorisations lose all accuracy or fail; no physical parameter set comes near.
    #[error("the coefficient {} of A is {value:e}, beyond the analysable range (|a| <= {:e}): check the parameters' magnitudes", coefficient_name(*row, *col), MAX_COEFFICIENT)]
    CoefficientOutOfRange {
        /// Row index, 0-based.
        row: usize,
        /// Column index, 0-based.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// faer's eigenvalue solver did not converge.
    #[error("the eigenvalue solver did not converge")]
    EigenvaluesFailed,
    /// faer's singular value decomposition did not converge.
    #[error("the singular value decomposition did not converge")]
    SingularValuesFailed,
    /// The eigenvalues came out non-finite.
    #[error("the eigenvalue solver returned a non-finite eigenvalue")]
    NonFiniteEigenvalue,
}

/// The largest |A_ij| the analysis accepts. Physical parameter sets give
/// coefficients below 1e4; beyond 1e100 products in the SVD overflow.
pub const MAX_COEFFICIENT: f64 = 1e100;

impl StabilityError {
    /// Whether the error comes from the parameters (bad input) rather than from
    /// a numerical routine.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            StabilityError::NonFiniteMatrix { .. } | StabilityError::CoefficientOutOfRange { .. }
        )
    }
}

/// The paper's name for entry (row, col) of A: a1..a4 in row 1, b in row 2.
fn coefficient_name(row: usize, col: usize) -> String {
    match (row, col) {
        (1, c) => format!("a{} (row 2, column {} of A)", c + 1, c + 1),
        (2, _) => format!("b = c_L (row 3, column {} of A)", col + 1),
        _ => format!("at row {}, column {} of A", row + 1, col + 1),
    }
}
