//! e^{Aσ} for any σ in [0, h], cheaply: Taylor series about a few centres.
//!
//! A step that a dead-band crossing splits needs e^{A(h-s)} at quadrature nodes
//! s that depend on where the crossing falls, so they cannot be precomputed. A
//! full `expm` per node would cost microseconds; instead we store, for centres
//! σ_j = j·δ (j = 0..=J, ||A||₁·δ <= 1/2), the Taylor coefficients
//! A^k e^{Aσ_j} / k!, k = 0..=K, and evaluate
//! e^{A(σ_j + r)} = Σ_k r^k A^k e^{Aσ_j} / k! by Horner's rule, |r| <= δ/2.
//! With ||A r||₁ <= 1/4 the truncation error after K = 16 terms is below
//! (1/4)^17 / 17! ≈ 2e-23 relative, far under rounding.

use nalgebra::{Matrix4, Matrix4x2};

/// Taylor terms kept per centre, minus one.
const TAYLOR_DEGREE: usize = 16;
/// Largest ||A||₁ · δ between centres.
const CENTRE_SPACING: f64 = 0.5;

/// The table; built once per step size.
#[derive(Debug, Clone)]
pub(crate) struct ExpTable {
    spacing: f64,
    /// Per centre, TAYLOR_DEGREE + 1 matrices A^k e^{Aσ_j} / k!.
    full: Vec<[Matrix4<f64>; TAYLOR_DEGREE + 1]>,
    /// The same times the input directions [e_u e_c].
    drive: Vec<[Matrix4x2<f64>; TAYLOR_DEGREE + 1]>,
}

impl ExpTable {
    /// `a` must be finite and ||A||₁·h bounded by the caller (the table has
    /// ||A||₁·h / CENTRE_SPACING + 1 centres).
    pub fn new(a: &Matrix4<f64>, h: f64, directions: &Matrix4x2<f64>) -> Self {
        let norm = a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
        let intervals = ((norm * h / CENTRE_SPACING).ceil() as usize).max(1);
        let spacing = h / intervals as f64;
        let mut full = Vec::with_capacity(intervals + 1);
        let mut drive = Vec::with_capacity(intervals + 1);
        for j in 0..=intervals {
            let mut term = (a * (j as f64 * spacing)).exp();
            let mut terms = [Matrix4::zeros(); TAYLOR_DEGREE + 1];
            let mut drive_terms = [Matrix4x2::zeros(); TAYLOR_DEGREE + 1];
            for k in 0..=TAYLOR_DEGREE {
                terms[k] = term;
                drive_terms[k] = term * directions;
                term = a * term / (k + 1) as f64;
            }
            full.push(terms);
            drive.push(drive_terms);
        }
        Self {
            spacing,
            full,
            drive,
        }
    }

    fn centre(&self, sigma: f64) -> (usize, f64) {
        let last = self.full.len() - 1;
        let j = ((sigma / self.spacing).round().max(0.0) as usize).min(last);
        (j, sigma - j as f64 * self.spacing)
    }

    /// e^{Aσ}.
    pub fn exp(&self, sigma: f64) -> Matrix4<f64> {
        let (j, r) = self.centre(sigma);
        let terms = &self.full[j];
        let mut sum = terms[TAYLOR_DEGREE];
        for term in terms[..TAYLOR_DEGREE].iter().rev() {
            sum = sum * r + term;
        }
        sum
    }

    /// e^{Aσ} [e_u e_c].
    pub fn drive(&self, sigma: f64) -> Matrix4x2<f64> {
        let (j, r) = self.centre(sigma);
        let terms = &self.drive[j];
        let mut sum = terms[TAYLOR_DEGREE];
        for term in terms[..TAYLOR_DEGREE].iter().rev() {
            sum = sum * r + term;
        }
        sum
    }
}
