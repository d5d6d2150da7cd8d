//! Block-diagonal matrices: the residuals' covariance Σ₀ of a fit has one block per
//! amplitude (amplitudes are independent recordings), so it is stored, factorised and
//! applied block by block. Memory and time are then linear in the number of amplitudes
//! (each block is 2 × bins of its amplitude square), where a dense Σ₀ would cost the
//! square and the cube of the total number of bins.

use nalgebra::{DMatrix, DVector};

/// A square block-diagonal matrix, the blocks in order along the diagonal.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockDiagonal {
    /// The square blocks.
    pub blocks: Vec<DMatrix<f64>>,
}

impl BlockDiagonal {
    /// The order of the whole matrix.
    pub fn order(&self) -> usize {
        self.blocks.iter().map(DMatrix::nrows).sum()
    }

    /// L⁻¹ of the Cholesky factor L (M = LLᵀ) block by block; `None` if a block is not
    /// positive definite.
    pub fn inverse_cholesky_factor(&self) -> Option<Self> {
        let blocks = self
            .blocks
            .iter()
            .map(|b| {
                let l = b.clone().cholesky()?.l();
                l.solve_lower_triangular(&DMatrix::identity(l.nrows(), l.nrows()))
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self { blocks })
    }

    /// vᵀ M⁻¹ v; `None` if a block is not positive definite.
    pub fn inverse_quadratic_form(&self, v: &DVector<f64>) -> Option<f64> {
        let mut offset = 0;
        let mut total = 0.0;
        for b in &self.blocks {
            let m = b.nrows();
            let part = v.rows(offset, m).clone_owned();
            total += part.dot(&b.clone().cholesky()?.solve(&part));
            offset += m;
        }
        Some(total)
    }

    /// M v.
    pub fn mul_vector(&self, v: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(v.len());
        let mut offset = 0;
        for b in &self.blocks {
            let m = b.nrows();
            out.rows_mut(offset, m).copy_from(&(b * v.rows(offset, m)));
            offset += m;
        }
        out
    }

    /// M A for a matrix A with as many rows as M.
    pub fn mul_matrix(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(a.nrows(), a.ncols());
        let mut offset = 0;
        for b in &self.blocks {
            let m = b.nrows();
            out.rows_mut(offset, m).copy_from(&(b * a.rows(offset, m)));
            offset += m;
        }
        out
    }

    /// The dense matrix (for tests).
    pub fn to_dense(&self) -> DMatrix<f64> {
        let n = self.order();
        let mut out = DMatrix::zeros(n, n);
        let mut offset = 0;
        for b in &self.blocks {
            let m = b.nrows();
            out.view_mut((offset, offset), (m, m)).copy_from(b);
            offset += m;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the dense route: M v, M A, vᵀM⁻¹v and L⁻¹ (L⁻¹ M L⁻ᵀ = I).
    #[test]
    fn block_operations_equal_the_dense_ones() {
        let a = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
        let b = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 2.0, 0.3, 0.0, 0.3, 1.0]);
        let m = BlockDiagonal { blocks: vec![a, b] };
        let dense = m.to_dense();
        let v = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0, -1.0]);
        let x = DMatrix::from_fn(5, 2, |r, c| (r as f64 + 1.0) * (c as f64 - 0.5));
        assert!((m.mul_vector(&v) - &dense * &v).amax() < 1e-12);
        assert!((m.mul_matrix(&x) - &dense * &x).amax() < 1e-12);
        let quad = v.dot(&dense.clone().cholesky().expect("pd").solve(&v));
        assert!((m.inverse_quadratic_form(&v).expect("pd") - quad).abs() < 1e-12);
        let w = m.inverse_cholesky_factor().expect("pd").to_dense();
        assert!((&w * &dense * w.transpose() - DMatrix::identity(5, 5)).amax() < 1e-12);
    }
}
