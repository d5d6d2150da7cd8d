//! Predictions of the stationary sway statistics.
//!
//! With u = 0 the platform tilt x4 stays 0 (its row of A is zero, a structural zero
//! eigenvalue), so the stationary problem lives on y = (α_BS, α̇_BS, α̂_BS) and the OU
//! states. With the dead band replaced by a gain K (ρ(n) ≈ K n) the augmented state
//! z = (y, n, m) obeys the linear SDE dz = F z dt + G dW with
//!
//! F = [[A₃, K b_ρ, b_m], [0, −1/T_v, 0], [0, 0, −1/T_m]],  G Gᵀ = diag(0, 0, 0, 2σ_v²/T_v, 2σ_m²/T_m),
//!
//! and its stationary covariance P solves the Lyapunov equation F P + P Fᵀ + G Gᵀ = 0,
//! solved here through its Kronecker form (I ⊗ F + F ⊗ I) vec P = −vec(G Gᵀ).
//! For θ = 0, K = 1 and the prediction is exact. For θ > 0 the gain is the random-input
//! describing function of the dead zone for a Gaussian input of standard deviation σ
//! (Gelb & Vander Velde 1968, *Multiple-input describing functions*, ch. 2; Booton 1954):
//! K = E(ρ′(n)) = P(|n| > θ) = erfc(θ / (σ √2)) (statistical linearisation).

use nalgebra::{Complex, DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;

use dec_model::Model;

use crate::noise::error::NoiseError;
use crate::noise::NoiseSpec;
use crate::periodic::check_subsystem_stable;

/// How a prediction was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictionMethod {
    /// θ = 0: the model is linear; the Lyapunov covariance is exact.
    ExactLyapunov,
    /// θ > 0: the dead band replaced by its random-input describing function gain.
    StatisticalLinearisation,
}

/// The stationary statistics of the (linearised) model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StationaryPrediction {
    /// Exact (θ = 0) or statistical linearisation.
    pub method: PredictionMethod,
    /// K, the gain that replaces the dead band: erfc(θ / (σ_v √2)); 1 at θ = 0.
    pub describing_gain: f64,
    /// E(α_BS²), rad².
    pub mean_square_sway: f64,
    /// √E(α_BS²), rad.
    pub rms_sway: f64,
    /// E(α̇_BS²), rad²/s².
    pub mean_square_sway_velocity: f64,
    /// E|α̇_BS| = √(2/π · E(α̇_BS²)) for the Gaussian α̇_BS of the linear model, rad/s.
    pub mean_abs_sway_velocity: f64,
}

/// K = P(|n| > θ) = erfc(θ / (σ √2)) for n ~ N(0, σ²); 1 at θ = 0, 0 for σ = 0 < θ.
pub fn random_input_gain(dead_band: f64, sd: f64) -> f64 {
    if dead_band == 0.0 {
        1.0
    } else if sd == 0.0 {
        0.0
    } else {
        libm::erfc(dead_band / (sd * std::f64::consts::SQRT_2))
    }
}

/// The augmented linear system (F, G Gᵀ) with the dead band replaced by `gain`. The
/// state is (α_BS, α̇_BS, α̂_BS) followed by the vestibular and the motor OU state, each
/// present only when the noise source is.
pub fn augmented_system(
    model: &Model,
    noise: &NoiseSpec,
    gain: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let sources: Vec<_> = noise.sources().collect();
    let dim = 3 + sources.len();
    let a = model.a_matrix();
    let d = model.noise_directions();
    let mut f = DMatrix::zeros(dim, dim);
    let mut q = DMatrix::zeros(dim, dim);
    for r in 0..3 {
        for c in 0..3 {
            f[(r, c)] = a[(r, c)];
        }
    }
    for (i, (kind, ou)) in sources.iter().enumerate() {
        let col = 3 + i;
        let direction = match kind {
            NoiseSource::Vestibular => d.dead_band * gain,
            NoiseSource::Motor => d.motor_torque,
        };
        for r in 0..3 {
            f[(r, col)] = direction[r];
        }
        f[(col, col)] = -1.0 / ou.correlation_time;
        q[(col, col)] = ou.diffusion() * ou.diffusion();
    }
    (f, q)
}

/// Solves F P + P Fᵀ + Q = 0 for symmetric P by the Kronecker form, symmetrising the result.
pub fn continuous_lyapunov(f: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, NoiseError> {
    let n = f.nrows();
    let identity = DMatrix::<f64>::identity(n, n);
    let system = identity.kronecker(f) + f.kronecker(&identity);
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let solution = system.lu().solve(&rhs).ok_or(NoiseError::Lyapunov)?;
    let p = DMatrix::from_column_slice(n, n, solution.as_slice());
    let p = (&p + p.transpose()) * 0.5;
    if p.iter().all(|v| v.is_finite()) {
        Ok(p)
    } else {
        Err(NoiseError::Lyapunov)
    }
}

/// Which noise source an augmented OU state belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseSource {
    /// Vestibular sway-rate noise n (rad/s), before the dead band.
    Vestibular,
    /// Motor torque noise m (N·m), added to T_a.
    Motor,
}

/// The stationary covariance of the augmented state (see [`augmented_system`]) with the
/// dead band replaced by `gain`. Errors if the (α_BS, α̇_BS, α̂_BS) subsystem is not
/// asymptotically stable.
pub fn stationary_covariance(
    model: &Model,
    noise: &NoiseSpec,
    gain: f64,
) -> Result<DMatrix<f64>, NoiseError> {
    check_subsystem_stable(model).map_err(|_| NoiseError::NotStable)?;
    let (f, q) = augmented_system(model, noise, gain);
    continuous_lyapunov(&f, &q)
}

/// The prediction for quiet stance (u = 0) at the model's θ: exact for θ = 0,
/// statistical linearisation with K = erfc(θ/(σ_v √2)) for θ > 0.
pub fn predict_quiet_stance(
    model: &Model,
    noise: &NoiseSpec,
) -> Result<StationaryPrediction, NoiseError> {
    let theta = model.params().sensory.dead_band;
    let sd = noise.vestibular.map_or(0.0, |v| v.sd);
    let gain = random_input_gain(theta, sd);
    let p = stationary_covariance(model, noise, gain)?;
    let sway = p[(0, 0)].max(0.0);
    let rate = p[(1, 1)].max(0.0);
    Ok(StationaryPrediction {
        method: if theta == 0.0 {
            PredictionMethod::ExactLyapunov
        } else {
            PredictionMethod::StatisticalLinearisation
        },
        describing_gain: gain,
        mean_square_sway: sway,
        rms_sway: sway.sqrt(),
        mean_square_sway_velocity: rate,
        mean_abs_sway_velocity: (2.0 / std::f64::consts::PI * rate).sqrt(),
    })
}

/// The one-sided PSD of α_BS (rad²/Hz) of the model linearised with `gain` at each
/// frequency (Hz): |H_v(i2πf)|² S_v(f) + |H_m(i2πf)|² S_m(f), with
/// H(s) = e₁ᵀ (s I − A₃)⁻¹ b and S the OU spectra ([`super::OrnsteinUhlenbeck::one_sided_psd`]).
pub fn predicted_sway_psd(
    model: &Model,
    noise: &NoiseSpec,
    gain: f64,
    frequencies: &[f64],
) -> Vec<f64> {
    let a3: Matrix3<f64> = model.a_matrix().fixed_view::<3, 3>(0, 0).into_owned();
    let d = model.noise_directions();
    let to_complex = |v: Vector3<f64>| v.map(Complex::from);
    let vestibular = to_complex(d.dead_band.fixed_rows::<3>(0).into_owned() * gain);
    let motor = to_complex(d.motor_torque.fixed_rows::<3>(0).into_owned());
    frequencies
        .iter()
        .map(|&f| {
            let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
            let m = Matrix3::from_fn(|r, c| {
                let diag = if r == c { s } else { Complex::from(0.0) };
                diag - a3[(r, c)]
            });
            let lu = m.lu();
            let mut total = 0.0;
            if let (Some(ou), Some(x)) = (noise.vestibular, lu.solve(&vestibular)) {
                total += x[0].norm_sqr() * ou.one_sided_psd(f);
            }
            if let (Some(ou), Some(x)) = (noise.motor, lu.solve(&motor)) {
                total += x[0].norm_sqr() * ou.one_sided_psd(f);
            }
            total
        })
        .collect()
}
