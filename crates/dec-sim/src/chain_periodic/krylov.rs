//! Matrix-free Krylov methods for the period map: GMRES for the Newton step (Saad &
//! Schultz 1986) and the Arnoldi process for the leading eigenvalues of the monodromy
//! operator (its Ritz values, each with the residual bound |h_{m+1,m}| |e_mᵀ y| of the
//! Arnoldi relation; Saad, *Numerical Methods for Large Eigenvalue Problems*, §6.2).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// The Arnoldi basis and Hessenberg matrix of `op` from `start`, up to `m` vectors
/// (fewer on breakdown).
fn arnoldi(
    op: &mut dyn FnMut(&[f64]) -> Vec<f64>,
    start: &[f64],
    m: usize,
    stop: &mut dyn FnMut(&DMatrix<f64>, usize) -> bool,
) -> (Vec<Vec<f64>>, DMatrix<f64>, usize) {
    let beta = norm(start);
    let mut basis = vec![start.iter().map(|v| v / beta).collect::<Vec<f64>>()];
    let mut hess = DMatrix::<f64>::zeros(m + 1, m);
    let mut done = 0;
    for j in 0..m {
        let mut w = op(&basis[j]);
        for _ in 0..2 {
            for (i, b) in basis.iter().enumerate() {
                let c = dot(&w, b);
                hess[(i, j)] += c;
                for (wk, bk) in w.iter_mut().zip(b) {
                    *wk -= c * bk;
                }
            }
        }
        let n = norm(&w);
        hess[(j + 1, j)] = n;
        done = j + 1;
        if n <= 1e-14 * beta.max(1e-300) || stop(&hess, done) {
            break;
        }
        basis.push(w.iter().map(|v| v / n).collect());
    }
    (basis, hess, done)
}

/// The least-squares solution y of min ‖β e_1 − H̄ y‖ over the first `k` columns and its
/// residual.
fn least_squares(hess: &DMatrix<f64>, k: usize, beta: f64) -> (DVector<f64>, f64) {
    let hk = hess.view((0, 0), (k + 1, k)).into_owned();
    let mut rhs = DVector::<f64>::zeros(k + 1);
    rhs[0] = beta;
    let qr = hk.clone().qr();
    let q = qr.q();
    let r = qr.r();
    let qtb = q.transpose() * &rhs;
    let y = r
        .solve_upper_triangular(&qtb)
        .unwrap_or_else(|| DVector::zeros(k));
    let res = (&rhs - &hk * &y).norm();
    (y, res)
}

/// GMRES without restart: x with ‖op(x) − b‖ ≤ `tol` ‖b‖ (or the best after `max`
/// iterations), and its relative residual.
pub(crate) fn gmres(
    op: &mut dyn FnMut(&[f64]) -> Vec<f64>,
    b: &[f64],
    tol: f64,
    max: usize,
) -> (Vec<f64>, f64) {
    let beta = norm(b);
    if beta == 0.0 {
        return (vec![0.0; b.len()], 0.0);
    }
    let mut stop = |hess: &DMatrix<f64>, k: usize| least_squares(hess, k, beta).1 <= tol * beta;
    let (basis, hess, k) = arnoldi(op, b, max.min(b.len()), &mut stop);
    let (y, res) = least_squares(&hess, k, beta);
    let mut x = vec![0.0; b.len()];
    for (i, yi) in y.iter().enumerate() {
        for (xk, vk) in x.iter_mut().zip(&basis[i]) {
            *xk += yi * vk;
        }
    }
    (x, res / beta)
}

/// A Ritz value of the operator with its residual bound and its Ritz vector V y (unit).
#[derive(Debug, Clone)]
pub(crate) struct Ritz {
    pub value: Complex64,
    pub residual: f64,
    pub vector: Vec<Complex64>,
}

/// The Ritz values of `op` from an `m`-step Arnoldi process from `start`, by decreasing
/// modulus.
pub(crate) fn ritz_values(
    op: &mut dyn FnMut(&[f64]) -> Vec<f64>,
    start: &[f64],
    m: usize,
) -> Vec<Ritz> {
    let mut never = |_: &DMatrix<f64>, _: usize| false;
    let (basis, hess, k) = arnoldi(op, start, m.min(start.len()), &mut never);
    let hk = hess.view((0, 0), (k, k)).into_owned();
    let tail = hess[(k, k - 1)];
    let values = hk.complex_eigenvalues();
    let hc: DMatrix<Complex64> = hk.map(|v| Complex64::new(v, 0.0));
    let mut out: Vec<Ritz> = values
        .iter()
        .map(|&mu| {
            // The eigenvector y of H_k for μ by one inverse iteration from ones.
            let shifted =
                &hc - DMatrix::<Complex64>::identity(k, k) * (mu + Complex64::new(1e-13, 0.0));
            let y = shifted
                .lu()
                .solve(&DVector::<Complex64>::from_element(
                    k,
                    Complex64::new(1.0, 0.0),
                ))
                .unwrap_or_else(|| DVector::from_element(k, Complex64::new(0.0, 0.0)));
            let ny = y.norm();
            let residual = if ny > 0.0 && ny.is_finite() {
                tail.abs() * y[k - 1].norm() / ny
            } else {
                f64::NAN
            };
            let mut vector = vec![Complex64::new(0.0, 0.0); start.len()];
            if ny > 0.0 && ny.is_finite() {
                for (i, yi) in y.iter().enumerate() {
                    let c = yi / ny;
                    for (v, b) in vector.iter_mut().zip(&basis[i]) {
                        *v += c * b;
                    }
                }
            }
            Ritz {
                value: mu,
                residual,
                vector,
            }
        })
        .collect();
    out.sort_by(|a, b| b.value.norm().total_cmp(&a.value.norm()));
    out
}
