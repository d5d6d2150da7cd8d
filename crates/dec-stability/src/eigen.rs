//! Eigenvalues and singular values with `faer` (they report and cross-check; the
//! verdicts are decided by [`crate::ExactPlant`]).

use faer::{Mat, MatRef};
use nalgebra::Matrix4;
use num_complex::Complex64;

use crate::error::{StabilityError, MAX_COEFFICIENT};

/// Checks that every entry of `a` is finite and at most [`MAX_COEFFICIENT`] in magnitude.
pub(crate) fn check_finite(a: &Matrix4<f64>) -> Result<(), StabilityError> {
    for col in 0..4 {
        for row in 0..4 {
            let value = a[(row, col)];
            if !value.is_finite() {
                return Err(StabilityError::NonFiniteMatrix { row, col });
            }
            if value.abs() > MAX_COEFFICIENT {
                return Err(StabilityError::CoefficientOutOfRange { row, col, value });
            }
        }
    }
    Ok(())
}

/// The four eigenvalues of `a`, computed by faer, sorted by real part (largest
/// first), then by imaginary part (largest first).
pub fn eigenvalues(a: &Matrix4<f64>) -> Result<Vec<Complex64>, StabilityError> {
    check_finite(a)?;
    let view = MatRef::from_column_major_slice(a.as_slice(), 4, 4);
    let mut values = view
        .eigenvalues()
        .map_err(|_| StabilityError::EigenvaluesFailed)?;
    if values
        .iter()
        .any(|z| !z.re.is_finite() || !z.im.is_finite())
    {
        return Err(StabilityError::NonFiniteEigenvalue);
    }
    sort_eigenvalues(&mut values);
    Ok(values)
}

/// Sorts by real part descending, then imaginary part descending.
pub fn sort_eigenvalues(values: &mut [Complex64]) {
    values.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
}

/// Singular values of `a - shift·I` (complex shift), largest first.
pub(crate) fn shifted_singular_values(
    a: &Matrix4<f64>,
    shift: Complex64,
) -> Result<Vec<f64>, StabilityError> {
    if shift == Complex64::new(0.0, 0.0) {
        let view = MatRef::from_column_major_slice(a.as_slice(), 4, 4);
        return view
            .singular_values()
            .map_err(|_| StabilityError::SingularValuesFailed);
    }
    let m = Mat::<Complex64>::from_fn(4, 4, |i, j| {
        let entry = Complex64::new(a[(i, j)], 0.0);
        if i == j {
            entry - shift
        } else {
            entry
        }
    });
    m.singular_values()
        .map_err(|_| StabilityError::SingularValuesFailed)
}
