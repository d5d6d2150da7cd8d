//! Eigenvalues and singular values with `faer`, and the clustering of
//! eigenvalues into groups of (numerically) equal values.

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

/// A group of eigenvalues that agree to within the clustering tolerance.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cluster {
    /// Mean of the members (a defective eigenvalue splits symmetrically under
    /// rounding, so the mean is far more accurate than any member).
    pub center: Complex64,
    /// Indices into the sorted eigenvalue list.
    pub members: Vec<usize>,
}

/// Single-linkage clustering: two eigenvalues closer than `tolerance` share a cluster.
pub(crate) fn clusters(values: &[Complex64], tolerance: f64) -> Vec<Cluster> {
    let n = values.len();
    let mut label: Vec<usize> = (0..n).collect();
    // n = 4: repeated relaxation is simplest and exact.
    loop {
        let mut changed = false;
        for i in 0..n {
            for j in 0..n {
                if (values[i] - values[j]).norm() <= tolerance && label[j] > label[i] {
                    label[j] = label[i];
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut out: Vec<Cluster> = Vec::new();
    for i in 0..n {
        if let Some(c) = out.iter_mut().find(|c| label[c.members[0]] == label[i]) {
            c.members.push(i);
        } else {
            out.push(Cluster {
                center: Complex64::new(0.0, 0.0),
                members: vec![i],
            });
        }
    }
    for c in &mut out {
        let sum: Complex64 = c.members.iter().map(|&i| values[i]).sum();
        c.center = sum / c.members.len() as f64;
    }
    out
}
