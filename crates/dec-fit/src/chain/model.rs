//! The chain's FRF as an [`FrfModel`]: from the resolvent of its linear regime, with exact
//! derivatives.
//!
//! During the fit every upper module's dead band is 0, so the chain is the linear
//! `outside` system (docs/multilink.md §3 and §8)
//!
//!   x′ = A0 x + Σ_d A_d x(t − τ_d) + B0 w(t) + B1 w(t − τ_1),  w = (φ_0, u, ρ_1(u)),
//!
//! and module 1's dead band under a PRTS is the gain c(v) = max(0, 1 − θ_1/v). At
//! s = iω the state's response per unit tilt is X(s) = R(s) b(s) with
//! R(s) = Δ(s)⁻¹, Δ(s) = sI − A0 − Σ_d A_d e^{−sτ_d}, b(s) = (B0 + B1 e^{−sτ_1})(1, s, c s)ᵀ;
//! output o is H_o = e_oᵀ X (φ_i, or the COM angle ψ_1 = Σ b_i φ_i / Σ b_i).
//!
//! Derivatives. A0, A_d, B0 and B1 are affine in every gain and gravity-compensation
//! fraction jointly (each torque row is linear in them; M⁻¹ does not involve them), so
//! ∂A/∂p is a constant matrix, computed once as the build at p = 1 minus the build at
//! p = 0. From Δ R = I, ∂R = −R (∂Δ) R = R (∂A(s)) R with ∂A(s) = ∂A0 + Σ_d ∂A_d e^{−sτ_d}, so
//! ∂X = R (∂A(s) X + ∂b). For the delay (one τ for every module):
//! ∂Δ/∂τ = Σ_d s A_d e^{−sτ} and ∂b/∂τ = −s B1 e^{−sτ} w.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use dec_model::chain::{angle, build, mechanics, ChainParams, DelayedSystem, Dense};

use super::parameter::ChainParameter;
use crate::frf_model::FrfModel;

/// Which output an entry of the dataset is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainOutput {
    /// Segment i's in-space angle φ_i.
    Segment(usize),
    /// The whole-body COM angle ψ_1.
    Com,
}

/// One parameter's derivative of the system (constant: the system is affine in it).
#[derive(Debug, Clone, PartialEq)]
struct SystemDerivative {
    a0: DMatrix<f64>,
    delayed: Vec<DMatrix<f64>>,
    b0: DMatrix<f64>,
    b1: DMatrix<f64>,
}

/// The system's matrices in nalgebra form.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSystem {
    a0: DMatrix<f64>,
    delayed: Vec<(f64, DMatrix<f64>)>,
    b0: DMatrix<f64>,
    b1: DMatrix<f64>,
    input_delay: f64,
    dead_band: f64,
}

fn matrix(d: &Dense<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(d.rows(), d.cols(), |r, c| *d.get(r, c))
}

impl ChainSystem {
    fn of(params: &ChainParams, structure_delay: Option<f64>) -> Self {
        // With the delay free every term is built at τ = 1 (the split into A0 and A_d does
        // not depend on τ's value, only on τ > 0) and evaluated at the point's τ.
        let built_params;
        let p = match structure_delay {
            Some(_) => {
                let mut q = params.clone();
                q.delay = 1.0;
                for j in &mut q.joints {
                    j.delay = None;
                }
                built_params = q;
                &built_params
            }
            None => params,
        };
        let s: DelayedSystem<f64> = build(p, 1.0, 1.0);
        let tau = structure_delay;
        Self {
            a0: matrix(&s.a0),
            delayed: s
                .delayed
                .iter()
                .map(|t| (tau.unwrap_or(t.delay), matrix(&t.a)))
                .collect(),
            b0: matrix(&s.input_undelayed),
            b1: matrix(&s.input_delayed),
            input_delay: tau.unwrap_or(s.input_delay),
            dead_band: params.joints[0].sensory.dead_band,
        }
    }

    /// c(v) = max(0, 1 − θ_1/v).
    pub fn compensation(&self, speed: f64) -> f64 {
        if speed > 0.0 {
            (1.0 - self.dead_band / speed).max(0.0)
        } else {
            0.0
        }
    }

    fn characteristic(&self, s: Complex64) -> DMatrix<Complex64> {
        let n = self.a0.nrows();
        let mut m =
            DMatrix::<Complex64>::from_fn(n, n, |r, c| Complex64::new(-self.a0[(r, c)], 0.0));
        for (tau, a) in &self.delayed {
            let e = (-s * *tau).exp();
            m.zip_apply(a, |v, x| *v -= e * x);
        }
        for i in 0..n {
            m[(i, i)] += s;
        }
        m
    }

    fn input(&self, s: Complex64, c: f64) -> (DVector<Complex64>, [Complex64; 3]) {
        let w = [Complex64::new(1.0, 0.0), s, s * c];
        let late = (-s * self.input_delay).exp();
        let n = self.a0.nrows();
        let b = DVector::from_fn(n, |r, _| {
            (0..3)
                .map(|j| (Complex64::new(self.b0[(r, j)], 0.0) + self.b1[(r, j)] * late) * w[j])
                .sum()
        });
        (b, w)
    }
}

/// The chain as an [`FrfModel`]: the free parameters of `base` and the output of each
/// dataset entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainFrf {
    /// The fixed parameters (upper dead bands 0) and the start values of the free ones.
    pub base: ChainParams,
    /// The free parameters, in the order of x.
    pub free: Vec<ChainParameter>,
    /// The output of each dataset entry (amplitude × output), in the dataset's order.
    pub outputs: Vec<ChainOutput>,
    /// The bounds of each free parameter (defaults unless given).
    pub bounds: Vec<[f64; 2]>,
    /// Whether τ was free when the model was made (then every module has the chain's
    /// delay and the system is built with one delayed term, even at τ = 0).
    delay_free: bool,
    derivatives: Vec<Option<SystemDerivative>>,
    com_weights: Vec<f64>,
}

/// The model at one parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPoint {
    system: ChainSystem,
}

impl ChainFrf {
    /// The model of `base` (its upper dead bands must already be 0) with `free` and
    /// `bounds`, for dataset entries of `outputs`.
    pub fn new(
        base: ChainParams,
        free: Vec<ChainParameter>,
        bounds: Vec<[f64; 2]>,
        outputs: Vec<ChainOutput>,
    ) -> Self {
        let delay_free = free.contains(&ChainParameter::Delay);
        let structure = delay_free.then_some(base.delay);
        let derivatives = free
            .iter()
            .map(|p| match p {
                ChainParameter::Delay => None,
                p => {
                    let at = |v: f64| {
                        let mut q = base.clone();
                        p.set(&mut q, v);
                        ChainSystem::of(&q, structure)
                    };
                    let (one, zero) = (at(1.0), at(0.0));
                    Some(SystemDerivative {
                        a0: &one.a0 - &zero.a0,
                        delayed: one
                            .delayed
                            .iter()
                            .zip(&zero.delayed)
                            .map(|((_, a), (_, b))| a - b)
                            .collect(),
                        b0: &one.b0 - &zero.b0,
                        b1: &one.b1 - &zero.b1,
                    })
                }
            })
            .collect();
        let moments: Vec<f64> = mechanics::gravity_moments(&base);
        let total: f64 = moments.iter().sum();
        Self {
            com_weights: moments.iter().map(|b| b / total).collect(),
            base,
            free,
            outputs,
            bounds,
            delay_free,
            derivatives,
        }
    }

    /// The parameters at `x`.
    pub fn params_at(&self, x: &[f64]) -> ChainParams {
        let mut p = self.base.clone();
        for (q, &v) in self.free.iter().zip(x) {
            q.set(&mut p, v);
        }
        p
    }

    fn output_of(&self, amplitude: usize, x: &DVector<Complex64>) -> Complex64 {
        match self
            .outputs
            .get(amplitude)
            .copied()
            .unwrap_or(ChainOutput::Com)
        {
            ChainOutput::Segment(i) => x[angle(i)],
            ChainOutput::Com => self
                .com_weights
                .iter()
                .enumerate()
                .map(|(i, w)| x[angle(i)] * *w)
                .sum(),
        }
    }

    /// X(s) and the LU of Δ(s), or `None` where Δ is singular.
    fn solve(&self, point: &ChainPoint, speed: f64, s: Complex64) -> Option<Solved> {
        let system = &point.system;
        let lu = system.characteristic(s).lu();
        let (b, w) = system.input(s, system.compensation(speed));
        let x = lu.solve(&b)?;
        Some((lu, x, w))
    }
}

/// The LU of Δ(s), X(s) and the input vector w(s) = (1, s, c s).
type Solved = (
    nalgebra::LU<Complex64, nalgebra::Dyn, nalgebra::Dyn>,
    DVector<Complex64>,
    [Complex64; 3],
);

const NAN: Complex64 = Complex64::new(f64::NAN, f64::NAN);

impl FrfModel for ChainFrf {
    type Name = ChainParameter;
    type Point = ChainPoint;

    fn names(&self) -> Vec<ChainParameter> {
        self.free.clone()
    }

    fn start(&self) -> Vec<f64> {
        self.free
            .iter()
            .map(|p| p.get(&self.base).unwrap_or(f64::NAN))
            .collect()
    }

    fn default_bounds(&self) -> Vec<[f64; 2]> {
        self.bounds.clone()
    }

    fn point(&self, x: &[f64]) -> ChainPoint {
        let params = self.params_at(x);
        let structure = self.delay_free.then_some(params.delay);
        ChainPoint {
            system: ChainSystem::of(&params, structure),
        }
    }

    fn response(
        &self,
        point: &ChainPoint,
        amplitude: usize,
        speed: f64,
        s: Complex64,
    ) -> Complex64 {
        match self.solve(point, speed, s) {
            Some((_, x, _)) => self.output_of(amplitude, &x),
            None => NAN,
        }
    }

    fn response_and_gradient(
        &self,
        point: &ChainPoint,
        amplitude: usize,
        speed: f64,
        s: Complex64,
        gradient: &mut [Complex64],
    ) -> Complex64 {
        let Some((lu, x, w)) = self.solve(point, speed, s) else {
            gradient.iter_mut().for_each(|g| *g = NAN);
            return NAN;
        };
        let system = &point.system;
        let late = (-s * system.input_delay).exp();
        let n = x.len();
        for (i, derivative) in self.derivatives.iter().enumerate() {
            // rhs = ∂A(s) X + ∂b(s), then ∂X = R rhs.
            let rhs = match derivative {
                Some(d) => {
                    let mut rhs = DVector::<Complex64>::zeros(n);
                    for r in 0..n {
                        let mut v = Complex64::new(0.0, 0.0);
                        for c in 0..n {
                            let mut a = Complex64::new(d.a0[(r, c)], 0.0);
                            for ((tau, _), da) in system.delayed.iter().zip(&d.delayed) {
                                a += da[(r, c)] * (-s * *tau).exp();
                            }
                            v += a * x[c];
                        }
                        for (j, wj) in w.iter().enumerate() {
                            v += (Complex64::new(d.b0[(r, j)], 0.0) + d.b1[(r, j)] * late) * wj;
                        }
                        rhs[r] = v;
                    }
                    rhs
                }
                None => {
                    // ∂/∂τ: −∂Δ X + ∂b = −Σ_d s A_d e^{−sτ} X − s B1 e^{−sτ} w.
                    let mut rhs = DVector::<Complex64>::zeros(n);
                    for (tau, a) in &system.delayed {
                        let e = -s * (-s * *tau).exp();
                        for r in 0..n {
                            for c in 0..n {
                                rhs[r] += e * a[(r, c)] * x[c];
                            }
                        }
                    }
                    for r in 0..n {
                        for (j, wj) in w.iter().enumerate() {
                            rhs[r] -= s * late * system.b1[(r, j)] * wj;
                        }
                    }
                    rhs
                }
            };
            gradient[i] = match lu.solve(&rhs) {
                Some(dx) => self.output_of(amplitude, &dx),
                None => NAN,
            };
        }
        self.output_of(amplitude, &x)
    }

    fn fixing(&self, i: usize, value: f64) -> Self {
        let mut model = self.clone();
        model.free[i].clone().set(&mut model.base, value);
        model.free.remove(i);
        model.bounds.remove(i);
        model.derivatives.remove(i);
        // The system keeps the structure it was built with (a delay fixed at 0 would
        // otherwise fold A_d into A0 and lose the derivatives' delayed terms).
        model
    }

    fn compensation(&self, point: &ChainPoint, speed: f64) -> Option<f64> {
        Some(point.system.compensation(speed))
    }
}
