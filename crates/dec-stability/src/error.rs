//! Typed errors of the stability analysis.

use thiserror::Error;

/// Why an analysis could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StabilityError {
    /// The matrix A has a NaN or infinite entry (parameters so extreme that
    /// the coefficients overflow).
    #[error("the state matrix A has a non-finite entry at row {row}, column {col}: the parameters overflow f64")]
    NonFiniteMatrix {
        /// Row index, 0-based.
        row: usize,
        /// Column index, 0-based.
        col: usize,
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
