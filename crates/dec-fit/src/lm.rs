//! Levenberg-Marquardt for small dense least-squares problems (a handful of parameters,
//! a few hundred residuals), on nalgebra 0.35.
//!
//! Minimises F(z) = ‖r(z)‖² with steps (JᵀJ + λ D) δ = −Jᵀr, D = diag(JᵀJ) (Marquardt's
//! scaling), accepting a step when F decreases and updating λ by the gain ratio
//! ρ = (F(z) − F(z + δ)) / (δᵀJᵀJδ + 2λ δᵀDδ) as in Nielsen (1999) / Madsen, Nielsen &
//! Tingleff, *Methods for non-linear least squares problems* (2004), §3.2:
//! λ ← λ·max(1/3, 1 − (2ρ − 1)³) on success, λ ← λν, ν ← 2ν on failure.

use nalgebra::{DMatrix, DVector};

/// A least-squares problem r: ℝᵖ → ℝⁿ with its Jacobian.
pub trait LeastSquares {
    /// (n residuals, p parameters).
    fn dims(&self) -> (usize, usize);
    /// r(z) into `r`; false if any entry is not finite.
    fn residuals(&self, z: &DVector<f64>, r: &mut DVector<f64>) -> bool;
    /// r(z) into `r` and ∂r/∂z into `j` (n × p); false if any entry is not finite.
    fn residuals_and_jacobian(
        &self,
        z: &DVector<f64>,
        r: &mut DVector<f64>,
        j: &mut DMatrix<f64>,
    ) -> bool;
}

/// Stopping rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmSettings {
    /// Iteration cap (accepted or rejected steps).
    pub max_iterations: usize,
    /// Stop when ‖δ‖ <= step_tolerance (‖z‖ + step_tolerance).
    pub step_tolerance: f64,
    /// Stop when ‖Jᵀr‖∞ <= gradient_tolerance.
    pub gradient_tolerance: f64,
    /// Stop when F <= cost_floor (a zero-residual problem solved to rounding).
    pub cost_floor: f64,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            step_tolerance: 1e-13,
            gradient_tolerance: 1e-30,
            cost_floor: 1e-30,
        }
    }
}

/// Where the optimiser stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct LmOutcome {
    /// The final point.
    pub z: DVector<f64>,
    /// F(z).
    pub cost: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Whether a tolerance (not the iteration cap) ended the run.
    pub converged: bool,
}

/// Minimises ‖r(z)‖² from `z0`; `None` if r is not finite at `z0`.
pub fn minimise<P: LeastSquares>(
    problem: &P,
    z0: DVector<f64>,
    settings: &LmSettings,
) -> Option<LmOutcome> {
    let (n, p) = problem.dims();
    let mut z = z0;
    let mut r = DVector::zeros(n);
    let mut jac = DMatrix::zeros(n, p);
    if !problem.residuals_and_jacobian(&z, &mut r, &mut jac) {
        return None;
    }
    let mut cost = r.norm_squared();
    let mut a = jac.tr_mul(&jac);
    let mut g = jac.tr_mul(&r);
    let mut lambda = 1e-3 * (0..p).map(|i| a[(i, i)]).fold(0.0, f64::max);
    if lambda.is_nan() || lambda <= 0.0 {
        lambda = 1e-3;
    }
    let mut nu = 2.0;
    let mut trial_r = DVector::zeros(n);
    let mut converged = false;
    let mut iterations = 0;
    while iterations < settings.max_iterations {
        iterations += 1;
        if cost <= settings.cost_floor || g.amax() <= settings.gradient_tolerance {
            converged = true;
            break;
        }
        let scale: Vec<f64> = (0..p).map(|i| a[(i, i)].max(1e-300)).collect();
        let mut damped = a.clone();
        for (i, s) in scale.iter().enumerate() {
            damped[(i, i)] += lambda * s;
        }
        let step = match damped.cholesky() {
            Some(ch) => -ch.solve(&g),
            None => {
                lambda *= nu;
                nu *= 2.0;
                continue;
            }
        };
        if !step.iter().all(|v| v.is_finite()) {
            lambda *= nu;
            nu *= 2.0;
            continue;
        }
        let trial = &z + &step;
        let trial_ok = problem.residuals(&trial, &mut trial_r);
        let trial_cost = if trial_ok {
            trial_r.norm_squared()
        } else {
            f64::INFINITY
        };
        let scaled_step: f64 = step.iter().zip(&scale).map(|(d, s)| d * d * s).sum::<f64>();
        let predicted = (&a * &step).dot(&step) + 2.0 * lambda * scaled_step;
        let small_step =
            step.norm() <= settings.step_tolerance * (z.norm() + settings.step_tolerance);
        if trial_cost < cost {
            let rho = (cost - trial_cost) / predicted;
            z = trial;
            if !problem.residuals_and_jacobian(&z, &mut r, &mut jac) {
                return None;
            }
            cost = r.norm_squared();
            a = jac.tr_mul(&jac);
            g = jac.tr_mul(&r);
            lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
            nu = 2.0;
            if small_step {
                converged = true;
                break;
            }
        } else {
            if small_step {
                // No decrease along a step below the tolerance: at a minimum to rounding.
                converged = true;
                break;
            }
            lambda *= nu;
            nu *= 2.0;
            if !lambda.is_finite() {
                converged = true;
                break;
            }
        }
    }
    Some(LmOutcome {
        z,
        cost,
        iterations,
        converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares, r = [10 (z2 − z1²), 1 − z1]: minimum at (1, 1), F = 0.
    struct Rosenbrock;

    impl LeastSquares for Rosenbrock {
        fn dims(&self) -> (usize, usize) {
            (2, 2)
        }
        fn residuals(&self, z: &DVector<f64>, r: &mut DVector<f64>) -> bool {
            r[0] = 10.0 * (z[1] - z[0] * z[0]);
            r[1] = 1.0 - z[0];
            true
        }
        fn residuals_and_jacobian(
            &self,
            z: &DVector<f64>,
            r: &mut DVector<f64>,
            j: &mut DMatrix<f64>,
        ) -> bool {
            self.residuals(z, r);
            j[(0, 0)] = -20.0 * z[0];
            j[(0, 1)] = 10.0;
            j[(1, 0)] = -1.0;
            j[(1, 1)] = 0.0;
            true
        }
    }

    #[test]
    fn solves_rosenbrock_from_the_classic_start() {
        let out = minimise(
            &Rosenbrock,
            DVector::from_vec(vec![-1.2, 1.0]),
            &LmSettings::default(),
        )
        .expect("finite");
        assert!(out.converged);
        assert!(
            (out.z[0] - 1.0).abs() < 1e-10 && (out.z[1] - 1.0).abs() < 1e-10,
            "{out:?}"
        );
    }
}
