//! The scalar sway response of the delayed loop and the bound that truncates the series.
//!
//! Eliminating the estimator and the platform from the component equations (the active
//! torque T_a = −K_G α_BS + K_p^a α̂_BS + K_d^a d/dt α̂_BS acting τ late, α̂_BS = α̂_FS + α_BF,
//! d/dt α̂_FS = ρ(u) − c_L α̂_FS) gives, for the input e^{st} in the dead band's output ρ(u)
//! with u held at 0 (the channel that carries the harmonics k ≥ 3),
//!
//! α̂_BS,ρ(s) = e^{−sτ} (K_p^a + K_d^a s) / ((s + c_L) q(s)),
//! q(s) = J_B s² − K_d^p s − (m g h + K_p^p) − e^{−sτ} (K_p^a − K_G + K_d^a s)
//!
//! (`docs/derivation.md` §9; the test below checks it against [`dec_model::Model::state_response`]).
//! On the imaginary axis s = iΩ, for Ω ≥ Ω_m > 0: |iΩ + c_L| ≥ Ω (c_L ≥ 0),
//! |K_p^a + i K_d^a Ω| ≤ Ω (|K_p^a|/Ω_m + |K_d^a|) and
//! |q(iΩ)| ≥ J_B Ω² − d Ω − c ≥ Ω² (J_B − d/Ω_m − c/Ω_m²) with d = |K_d^p| + |K_d^a|,
//! c = |m g h + K_p^p| + |K_p^a − K_G|, so
//!
//! |α̂_BS,ρ(iΩ)| ≤ C(Ω_m) / Ω²,  C(Ω_m) = (|K_p^a|/Ω_m + |K_d^a|) / (J_B − d/Ω_m − c/Ω_m²),
//!
//! whenever the denominator is positive.

use dec_model::SwayLoop;

/// The constants of q and of the numerator, from the parameters (not from A):
/// [`SwayLoop`], shared with the stability analysis.
pub type LoopConstants = SwayLoop;

/// α̂_BS,ρ(s), the sway per unit of the dead band's output (module docs).
#[cfg(test)]
pub fn sway_per_dead_band(
    constants: &LoopConstants,
    s: nalgebra::Complex<f64>,
) -> nalgebra::Complex<f64> {
    let decay = (-s * constants.delay).exp();
    decay * (s * constants.active_damping + constants.active_stiffness)
        / ((s + constants.leak_rate) * constants.q(s))
}

/// C(Ω_m) of the module docs, or `None` where J_B − d/Ω_m − c/Ω_m² ≤ 0.
pub fn tail_constant(constants: &LoopConstants, lowest_frequency: f64) -> Option<f64> {
    let w = lowest_frequency;
    let d = constants.passive_damping.abs() + constants.active_damping.abs();
    let c = constants.undelayed_stiffness.abs() + constants.delayed_stiffness.abs();
    let denominator = constants.inertia - d / w - c / (w * w);
    (denominator > 0.0 && denominator.is_finite()).then(|| {
        (constants.active_stiffness.abs() / w + constants.active_damping.abs()) / denominator
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dec_model::{Model, Params};
    use nalgebra::Complex;

    /// The scalar response is the first entry of the 4×4 state response built from the
    /// delayed split A0, A1 (which is tested against the component equations in dec-model),
    /// and it obeys its bound at large Ω.
    #[test]
    fn scalar_response_matches_the_state_response_and_its_bound() {
        for delay in [0.0, 0.05, 0.1, 0.3] {
            let model = Model::new(Params::human().with_delay(delay).unwrap()).unwrap();
            let constants = LoopConstants::of(&model);
            for w in [0.3, 1.0, 7.0, 12.0, 40.0, 300.0, 5e3] {
                let s = Complex::new(0.0, w);
                let full = model.state_response(s).unwrap().dead_band[0];
                let scalar = sway_per_dead_band(&constants, s);
                assert!(
                    (full - scalar).norm() <= 1e-12 * full.norm(),
                    "tau = {delay}, w = {w}: {full} vs {scalar}"
                );
                if let Some(c) = tail_constant(&constants, w) {
                    assert!(scalar.norm() <= c / (w * w));
                    // The other states' bounds of `HarmonicOrbit::state_tail_bounds`, on the
                    // full state response: α̇_BS ≤ C/Ω, α̂_BS ≤ 1/Ω + C/Ω², no ρ in α_FS.
                    let response = model.state_response(s).unwrap().dead_band;
                    assert!(response[1].norm() <= c / w * (1.0 + 1e-12), "w = {w}");
                    assert!(
                        response[2].norm() <= (1.0 / w + c / (w * w)) * (1.0 + 1e-12),
                        "w = {w}"
                    );
                    assert_eq!(response[3].norm(), 0.0);
                }
            }
        }
    }
}
