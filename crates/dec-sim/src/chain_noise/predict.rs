//! The noisy chain linearised: the stationary covariance of its state and OU states (for
//! each run's start and the predictions) and the predicted PSDs.
//!
//! With u = 0 the tilt φ_0 stays put, so the stationary problem lives on
//! y = (φ, φ′, σ̂) (3N states) and the OU states (n_1..n_N, then m_1..m_N, each group
//! present when its source is). Every dead band is replaced by a gain (statistical
//! linearisation, as for the single link, [`crate::noise::predict`]): ρ_1(n_1) ≈ K_1 n_1,
//! K_1 = erfc(θ_1 / (σ_v √2)); ρ_k(φ′_{k−1} + n_k) ≈ K_k (φ′_{k−1} + n_k) with
//! K_k = erfc(θ_k / (s_k √2)), s_k² the stationary variance of φ′_{k−1} + n_k, found by
//! fixed-point iteration from K_k = 1. The delays are dropped (A0 + Σ_d A_d; exact only for
//! a delay-free chain). Then dz = F z dt + G dW and F P + P Fᵀ + G Gᵀ = 0
//! ([`crate::noise::continuous_lyapunov`]); at θ = 0 with no delay the prediction is
//! exact. The PSD of an output c·y is Σ_sources |c (iω − F_y)⁻¹ b_source|² S_source(f),
//! S the OU spectrum.

use nalgebra::{Complex, DMatrix, DVector};

use dec_model::chain::ChainParams;

use crate::noise::error::NoiseError;
use crate::noise::predict::{continuous_lyapunov, random_input_gain};
use crate::noise::{NoiseSpec, OrnsteinUhlenbeck};

use super::step::ChainNoisyStep;

/// Fixed-point iterations of the upper modules' gains at most.
const GAIN_ITERATIONS: usize = 200;

/// The linearised noisy chain at given gains: F, G Gᵀ, and the noise columns with their
/// sources (for the PSD).
pub(crate) struct Linearised {
    pub f: DMatrix<f64>,
    pub q: DMatrix<f64>,
    /// (column of F, its source) per OU state.
    pub sources: Vec<(usize, OrnsteinUhlenbeck)>,
    /// The index of n_k in the augmented state, when the vestibular noise is present.
    pub vestibular: Option<usize>,
}

/// F and G Gᵀ of the chain with dead bands replaced by `gains` (one per module).
pub(crate) fn linearised(step: &ChainNoisyStep, noise: &NoiseSpec, gains: &[f64]) -> Linearised {
    let n = step.segments;
    let states = 3 * n;
    let dim = step.dim;
    let vestibular_count = if noise.vestibular.is_some() { n } else { 0 };
    let motor_count = if noise.motor.is_some() { n } else { 0 };
    let size = states + vestibular_count + motor_count;
    let mut f = DMatrix::zeros(size, size);
    let mut q = DMatrix::zeros(size, size);
    let mut base = step.base.clone();
    for group in &step.delays {
        for (b, a) in base.iter_mut().zip(&group.a) {
            *b += a;
        }
    }
    for r in 0..states {
        for c in 0..states {
            f[(r, c)] = base[r * dim + c];
        }
    }
    // ρ_1(n_1) ≈ K_1 n_1 through b_ρ and the delayed b1_ρ; z_k ≈ K_k (φ′_{k−1} + n_k).
    let first: Vec<f64> = step
        .b_rho
        .iter()
        .zip(&step.b1_rho)
        .map(|(a, b)| gains[0] * (a + b))
        .collect();
    let uppers: Vec<(usize, Vec<f64>)> = step
        .upper
        .iter()
        .zip(&gains[1..])
        .map(|(m, &k)| {
            let mut v = m.now.clone();
            if let Some((_, g)) = &m.delayed {
                for (a, b) in v.iter_mut().zip(g) {
                    *a += b;
                }
            }
            (m.support_rate, v.into_iter().map(|x| k * x).collect())
        })
        .collect();
    for (support, v) in &uppers {
        for r in 0..states {
            f[(r, *support)] += v[r];
        }
    }
    let mut sources = Vec::new();
    let mut col = states;
    let vestibular = noise.vestibular.map(|_| states);
    if let Some(ou) = noise.vestibular {
        for k in 0..n {
            let direction = if k == 0 { &first } else { &uppers[k - 1].1 };
            for r in 0..states {
                f[(r, col)] = direction[r];
            }
            f[(col, col)] = -1.0 / ou.correlation_time;
            q[(col, col)] = ou.diffusion() * ou.diffusion();
            sources.push((col, ou));
            col += 1;
        }
    }
    if let Some(ou) = noise.motor {
        for k in 0..n {
            for r in 0..states {
                f[(r, col)] = step.motor[k][r];
            }
            f[(col, col)] = -1.0 / ou.correlation_time;
            q[(col, col)] = ou.diffusion() * ou.diffusion();
            sources.push((col, ou));
            col += 1;
        }
    }
    Linearised {
        f,
        q,
        sources,
        vestibular,
    }
}

/// The stationary covariance of the linearised chain and the module gains it used.
/// Errors if the linearised (φ, φ′, σ̂) system is not asymptotically stable.
pub(crate) fn stationary(
    params: &ChainParams,
    step: &ChainNoisyStep,
    noise: &NoiseSpec,
) -> Result<(DMatrix<f64>, Vec<f64>, Linearised), NoiseError> {
    let n = step.segments;
    let sd = noise.vestibular.map_or(0.0, |v| v.sd);
    let mut gains = vec![1.0; n];
    gains[0] = random_input_gain(params.joints[0].sensory.dead_band, sd);
    let needs_iteration = (1..n).any(|k| params.joints[k].sensory.dead_band > 0.0);
    let mut iterations = 0;
    loop {
        let system = linearised(step, noise, &gains);
        check_stable(&system.f, 3 * n)?;
        let p = continuous_lyapunov(&system.f, &system.q)?;
        if !needs_iteration || iterations >= GAIN_ITERATIONS {
            return Ok((p, gains, system));
        }
        let mut change: f64 = 0.0;
        for (k, m) in step.upper.iter().enumerate().map(|(i, m)| (i + 1, m)) {
            let a = m.support_rate;
            let mut variance = p[(a, a)];
            if let Some(v) = system.vestibular {
                let i = v + k;
                variance += p[(i, i)] + 2.0 * p[(a, i)];
            }
            let gain =
                random_input_gain(params.joints[k].sensory.dead_band, variance.max(0.0).sqrt());
            change = change.max((gain - gains[k]).abs());
            gains[k] = gain;
        }
        iterations += 1;
        if change < 1e-12 {
            let system = linearised(step, noise, &gains);
            check_stable(&system.f, 3 * n)?;
            let p = continuous_lyapunov(&system.f, &system.q)?;
            return Ok((p, gains, system));
        }
    }
}

fn check_stable(f: &DMatrix<f64>, states: usize) -> Result<(), NoiseError> {
    let block = f.view((0, 0), (states, states)).into_owned();
    let abscissa = block
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if abscissa < 0.0 {
        Ok(())
    } else {
        Err(NoiseError::NotStable)
    }
}

/// The one-sided PSD (per Hz) of the output c·y of the linearised chain at each frequency.
pub(crate) fn output_psd(
    system: &Linearised,
    states: usize,
    c: &[f64],
    frequencies: &[f64],
) -> Vec<f64> {
    let a = system.f.view((0, 0), (states, states)).into_owned();
    frequencies
        .iter()
        .map(|&frequency| {
            let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * frequency);
            let m = DMatrix::from_fn(states, states, |r, col| {
                let diag = if r == col { s } else { Complex::from(0.0) };
                diag - a[(r, col)]
            });
            let lu = m.lu();
            let mut total = 0.0;
            for &(col, ou) in &system.sources {
                let b = DVector::from_fn(states, |r, _| Complex::from(system.f[(r, col)]));
                if let Some(x) = lu.solve(&b) {
                    let h: Complex<f64> = c.iter().zip(x.iter()).map(|(ci, xi)| xi * *ci).sum();
                    total += h.norm_sqr() * ou.one_sided_psd(frequency);
                }
            }
            total
        })
        .collect()
}
