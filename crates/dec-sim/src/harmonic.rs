//! First-harmonic analysis of a sinusoidal support tilt α_FS(t) = A sin(ω t): the linear
//! frequency response of the tilt-to-sway path and the describing function of the dead band.
//!
//! With the tilt speed u = A ω cos(ω t) the dead band ρ is replaced by its describing
//! function, ρ(u) ≈ N(U)·u with U = A ω. Then g(u) = ρ(u) - u ≈ (N - 1) u (paper eq. (g))
//! and f(u) ≈ (K_d^a (N - 1) - K_d^p) u / J_B, and (x1, x2, x3) is a linear system driven by
//! x4 = α_FS. Its transfer function from α_FS to α_BS, with s = jω and u = s α_FS, is
//!
//! H_N(s) = e1ᵀ (s I - A₃₃)⁻¹ (a₄ + s b_N),  a₄ = A[0..3, 3],  b_N = [0, (K_d^a (N-1) - K_d^p)/J_B, N - 1]ᵀ.
//!
//! N = 1 is the exact linear system without dead band (θ = 0); N = 0 is the dead band that
//! never opens (the estimate α̂_FS stays zero). With the feedback delay τ the same
//! response carries e^{−iωτ} on the active-torque terms ([`Model::tilt_to_sway`]).

use nalgebra::{Complex, Matrix3, Vector3};

use dec_model::Model;

/// The describing function of the dead band ρ with threshold θ for a sinusoid of amplitude
/// U >= 0 (both in rad/s):
///
/// N(U) = 1 - (2/π) (asin(θ/U) + (θ/U) √(1 - (θ/U)²)) for U > θ, and 0 for U <= θ.
///
/// It is the first-harmonic gain of ρ: ρ(U cos φ) has fundamental N(U)·U cos φ. N rises
/// from 0 at U = θ towards 1 as U/θ grows (1 - N ≈ 4θ/(πU) for U ≫ θ). With θ = 0 it is 1
/// for every U > 0. Non-finite or negative arguments give NaN.
pub fn dead_band_describing_function(speed_amplitude: f64, dead_band: f64) -> f64 {
    if !(speed_amplitude >= 0.0 && dead_band >= 0.0 && speed_amplitude.is_finite()) {
        return f64::NAN;
    }
    if speed_amplitude <= dead_band {
        return 0.0;
    }
    let r = dead_band / speed_amplitude;
    1.0 - std::f64::consts::FRAC_2_PI * (r.asin() + r * (1.0 - r * r).sqrt())
}

/// H_N(jω): the complex frequency response from α_FS to α_BS of the reduced model with the
/// dead band replaced by the constant gain `dead_band_gain` = N (see the module docs),
/// computed from the model's A and the input coefficients by one complex 3×3 solve.
///
/// `dead_band_gain = 1` is the exact response of the model with θ = 0, whatever θ the
/// model holds.
///
/// With a feedback delay τ > 0 it is [`Model::tilt_to_sway`], the same response with
/// e^{−iωτ} on the active-torque terms (infinite at a characteristic root); at τ = 0 the
/// 3×3 solve below.
pub fn tilt_to_sway_response(model: &Model, frequency: f64, dead_band_gain: f64) -> Complex<f64> {
    if model.delay() != 0.0 {
        return model
            .tilt_to_sway(frequency, dead_band_gain)
            .unwrap_or(Complex::new(f64::INFINITY, f64::INFINITY));
    }
    let a = model.a_matrix();
    let p = model.params();
    let j_b = p.body.inertia;
    let s = Complex::new(0.0, frequency);
    let n_minus_1 = dead_band_gain - 1.0;
    // (s I - A₃₃) z = a₄ x4 + b_N u with u = s x4; solve for x4 = 1.
    let system: Matrix3<Complex<f64>> =
        Matrix3::from_fn(|r, c| Complex::from(-a[(r, c)])) + Matrix3::from_diagonal_element(s);
    let input_direction = Vector3::new(
        0.0,
        (p.controller.kd * n_minus_1 - p.passive.damping) / j_b,
        n_minus_1,
    );
    let rhs: Vector3<Complex<f64>> =
        Vector3::from_fn(|r, _| Complex::from(a[(r, 3)]) + s * Complex::from(input_direction[r]));
    match system.lu().solve(&rhs) {
        Some(z) => z[0],
        // Singular only if jω is an eigenvalue of A₃₃ (resonance of an undamped mode).
        None => Complex::new(f64::INFINITY, f64::INFINITY),
    }
}

/// The first-harmonic (describing-function) prediction of the tilt-to-sway gain for the tilt
/// α_FS = A sin(ω t): |H_N(jω)| with N = N(A ω) (see [`dead_band_describing_function`]).
pub fn describing_function_gain(model: &Model, tilt_amplitude: f64, frequency: f64) -> f64 {
    let n = dead_band_describing_function(
        (tilt_amplitude * frequency).abs(),
        model.params().sensory.dead_band,
    );
    tilt_to_sway_response(model, frequency, n).norm()
}

/// The gain of the linear model without dead band (θ = 0), |H_1(jω)|: the large-amplitude
/// asymptote of the tilt-to-sway gain.
pub fn linear_gain(model: &Model, frequency: f64) -> f64 {
    tilt_to_sway_response(model, frequency, 1.0).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describing_function_limits() {
        let theta = 0.0028;
        assert_eq!(dead_band_describing_function(0.0, theta), 0.0);
        assert_eq!(dead_band_describing_function(theta, theta), 0.0);
        assert_eq!(dead_band_describing_function(1.0, 0.0), 1.0);
        // 1 - N ≈ 4θ/(πU) for U ≫ θ.
        let u = 1e4 * theta;
        let defect = 1.0 - dead_band_describing_function(u, theta);
        assert!((defect / (4.0 * theta / (std::f64::consts::PI * u)) - 1.0).abs() < 1e-7);
        assert!(dead_band_describing_function(f64::NAN, theta).is_nan());
        assert!(dead_band_describing_function(-1.0, theta).is_nan());
    }

    /// The describing function is the first Fourier coefficient of ρ(U cos φ) / U, computed
    /// here by a composite Simpson rule on the smooth pieces between the kinks.
    #[test]
    fn describing_function_is_the_first_harmonic() {
        let theta: f64 = 0.0028;
        for u in [0.003_f64, 0.0042, 0.01, 0.1, 3.0] {
            let kink = (theta / u).acos();
            // ρ(U cos φ) cos φ is even and zero where |U cos φ| < θ; by symmetry the
            // coefficient is (4/π) ∫_0^{kink} (U cos φ - θ) cos φ dφ / U.
            let n = 20_000;
            let h = kink / n as f64;
            let f = |phi: f64| (u * phi.cos() - theta) * phi.cos() / u;
            let mut sum = f(0.0) + f(kink);
            for i in 1..n {
                sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let numeric = 4.0 / std::f64::consts::PI * sum * h / 3.0;
            let closed = dead_band_describing_function(u, theta);
            assert!(
                (numeric - closed).abs() < 1e-12,
                "U = {u}: {numeric} vs {closed}"
            );
        }
    }

    /// H at ω → 0: the tilt is quasi-static. With N = 0 the estimate misses it, and the
    /// steady lean satisfies the static equations of A (rows 2 and 3 with x2 = 0).
    #[test]
    fn response_at_low_frequency_matches_static_solution() {
        let model = Model::human();
        let a = model.a_matrix();
        for n in [0.0, 0.5, 1.0] {
            let h = tilt_to_sway_response(&model, 1e-9, n);
            // Static: 0 = a1 x1 + a3 x3 + a4, 0 = b x1 - b x3 - b  =>  x3 = x1 - 1.
            let x1 = -(a[(1, 3)] - a[(1, 2)]) / (a[(1, 0)] + a[(1, 2)]);
            assert!((h.re - x1).abs() < 1e-6, "N = {n}: {h} vs {x1}");
            assert!(h.im.abs() < 1e-6);
        }
    }
}
