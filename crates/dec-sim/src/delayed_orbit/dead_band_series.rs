//! The Fourier series of the dead band's output for a cosine input, in closed form.
//!
//! With u = U cos φ (φ = ω t, U = A ω > θ) the dead band ρ (paper eq. (deadband)) gives an
//! even, half-wave antisymmetric signal (ρ(u(φ + π)) = −ρ(u(φ))), so
//!
//! ρ(U cos φ) = Σ_{k odd} P_k cos(k φ),  P_k = (4/π) ∫_0^{φ₀} (U cos φ − θ) cos(k φ) dφ,
//!
//! with φ₀ = acos(θ/U) the phase where |u| leaves the band, and P_k = 0 for even k. The
//! integral is elementary; with θ = U cos φ₀ its 1/k parts cancel and
//!
//! P_1 = (U/π) (2φ₀ − sin 2φ₀)  (= N(U)·U, the describing function),
//! P_k = (4U/π) [cos φ₀ sin(kφ₀) / (k(k² − 1)) − sin φ₀ cos(kφ₀) / (k² − 1)],  k ≥ 3 odd,
//!
//! so |P_k| ≤ (4U/π) (sin φ₀ + cos φ₀ / k) / (k² − 1): the 1/k² decay of a signal with kinks.
//! For U ≤ θ the band never opens and every P_k is 0.

use std::f64::consts::PI;

/// φ₀ = acos(θ/U), the phase at which u = U cos φ leaves the dead band, or `None` when
/// U ≤ θ (the band never opens).
pub fn opening_phase(speed_amplitude: f64, dead_band: f64) -> Option<f64> {
    (speed_amplitude > dead_band).then(|| (dead_band / speed_amplitude).acos())
}

/// P_k, the k-th cosine coefficient of ρ(U cos φ) (module docs), for k ≥ 1.
pub fn dead_band_harmonic(speed_amplitude: f64, dead_band: f64, k: usize) -> f64 {
    let Some(phi0) = opening_phase(speed_amplitude, dead_band) else {
        return 0.0;
    };
    if k.is_multiple_of(2) {
        return 0.0;
    }
    let u = speed_amplitude;
    if k == 1 {
        return u / PI * (2.0 * phi0 - (2.0 * phi0).sin());
    }
    let kf = k as f64;
    let (s, c) = (kf * phi0).sin_cos();
    let k2m1 = kf * kf - 1.0;
    4.0 * u / PI * (phi0.cos() * s / (kf * k2m1) - phi0.sin() * c / k2m1)
}

/// The bound (4U/π)(sin φ₀ + cos φ₀/k)/(k² − 1) on |P_k| for k ≥ 2 (module docs); 0 when
/// the band never opens.
#[cfg(test)]
pub fn dead_band_harmonic_bound(speed_amplitude: f64, dead_band: f64, k: usize) -> f64 {
    let Some(phi0) = opening_phase(speed_amplitude, dead_band) else {
        return 0.0;
    };
    let kf = k as f64;
    4.0 * speed_amplitude / PI * (phi0.sin() + phi0.cos() / kf) / (kf * kf - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harmonic::dead_band_describing_function;

    /// P_k against a composite Simpson rule of (2/π) ∫_0^π ρ(U cos φ) cos kφ dφ over the
    /// whole half period (no symmetry used), split at the kinks φ₀ and π − φ₀ so that each
    /// piece is smooth; even k must vanish.
    #[test]
    fn closed_form_matches_quadrature_of_the_dead_band() {
        let theta = 0.0028;
        for u in [0.0029, 0.004, 0.03, 1.0] {
            let phi0 = opening_phase(u, theta).unwrap();
            let f = |phi: f64, k: usize| {
                dec_model::dead_band(u * phi.cos(), theta) * (k as f64 * phi).cos()
            };
            for k in 1..=12 {
                let mut total = 0.0;
                for (a, b) in [(0.0, phi0), (phi0, PI - phi0), (PI - phi0, PI)] {
                    let n = 4000;
                    let h = (b - a) / n as f64;
                    let mut sum = f(a, k) + f(b, k);
                    for i in 1..n {
                        sum += f(a + i as f64 * h, k) * if i % 2 == 1 { 4.0 } else { 2.0 };
                    }
                    total += sum * h / 3.0;
                }
                let numeric = 2.0 / PI * total;
                let closed = dead_band_harmonic(u, theta, k);
                assert!(
                    (numeric - closed).abs() < 1e-12 * u,
                    "U = {u}, k = {k}: {numeric} vs {closed}"
                );
                if k >= 2 {
                    assert!(closed.abs() <= dead_band_harmonic_bound(u, theta, k));
                }
            }
            // P_1 is the describing function times U.
            let n = dead_band_describing_function(u, theta);
            assert!((dead_band_harmonic(u, theta, 1) - n * u).abs() < 1e-15 * u);
        }
        assert_eq!(dead_band_harmonic(0.002, theta, 1), 0.0);
        assert_eq!(dead_band_harmonic_bound(0.002, theta, 3), 0.0);
    }
}
