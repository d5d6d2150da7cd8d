//! The delayed split A0, A1, B0, B1 against the component equations evaluated with
//! delayed arguments, the characteristic function's factorisation, and the frequency
//! response against a closed form derived by hand in the Laplace domain.

use dec_model::components::reduced_state_derivative_delayed;
use dec_model::{Model, Params, ParamsError};
use nalgebra::Complex;
use proptest::prelude::*;

mod support;
use support::{params_strategy, state_strategy};

/// q(λ) = J_B λ² − K_d^p λ − (m g h + K_p^p) − e^{−λτ} (K_p^a − K_G + K_d^a λ), typed from the
/// pendulum equation J_B λ² X = T_a e^{−λτ} + T_p + T_G, not from the model's matrices.
fn q(p: &Params, k_g: f64, lambda: Complex<f64>) -> Complex<f64> {
    let mgh = p.body.mass * p.body.gravity * p.body.com_height;
    let e = (-lambda * p.controller.delay).exp();
    lambda * lambda * p.body.inertia
        - lambda * p.passive.damping
        - (mgh + p.passive.stiffness)
        - e * (lambda * p.controller.kd + (p.controller.kp - k_g))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn delayed_form_equals_components(
        params in params_strategy(0.0..0.5f64),
        x in state_strategy(),
        xd in state_strategy(),
        u in -0.5..0.5f64,
        ud in -0.5..0.5f64,
    ) {
        let model = Model::new(params.clone()).unwrap();
        let reduced = model.delayed_derivative(&x, u, &xd, ud);
        let truth = reduced_state_derivative_delayed(
            &params, model.gravity_compensation_gain(), &x, u, &xd, ud,
        );
        let scale = (model.a_matrix().amax() + model.f(u).abs() + model.f(ud).abs() + 1.0) * 8.0;
        prop_assert!((reduced - truth).amax() <= 1e-12 * scale, "{reduced:?} vs {truth:?}");
    }

    /// Structural: the split adds up to the delay-free A and B(u).
    #[test]
    fn split_adds_up_to_a_and_b(params in params_strategy(0.0..0.5f64), u in -0.5..0.5f64) {
        let model = Model::new(params).unwrap();
        let form = model.delayed_form();
        let a = model.a_matrix();
        prop_assert!((form.a0 + form.a1 - a).amax() <= 1e-12 * a.amax().max(1.0));
        let b = model.input(u);
        let split = model.input_undelayed(u) + model.input_delayed(u);
        prop_assert!((split - b).amax() <= 1e-12 * b.amax().max(1.0));
        let rho = model.dead_band(u);
        let linear0 = form.b0_tilt_speed * u + form.b0_dead_band * rho;
        let linear1 = form.b1_tilt_speed * u + form.b1_dead_band * rho;
        prop_assert!((linear0 - model.input_undelayed(u)).amax() <= 1e-12 * b.amax().max(1.0));
        prop_assert!((linear1 - model.input_delayed(u)).amax() <= 1e-12 * b.amax().max(1.0));
    }

    /// det(λI − A0 − A1 e^{−λτ}) = λ (λ + c_L) q(λ) / J_B at random complex λ.
    #[test]
    fn characteristic_function_factors(
        params in params_strategy(0.0..0.5f64),
        re in -5.0..5.0f64,
        im in -20.0..20.0f64,
    ) {
        let model = Model::new(params.clone()).unwrap();
        let lambda = Complex::new(re, im);
        let det = model.characteristic_matrix(lambda).determinant();
        let product = lambda * (lambda + params.sensory.leak_rate)
            * q(&params, model.gravity_compensation_gain(), lambda) / params.body.inertia;
        // Scale: the size of the largest product of entries in the Leibniz expansion.
        let entry = model.characteristic_matrix(lambda).iter().map(|v| v.norm()).fold(1.0, f64::max);
        prop_assert!((det - product).norm() <= 1e-11 * entry.powi(4), "{det} vs {product}");
    }

    /// H(iω) against the closed form from the component equations in the Laplace domain:
    /// α̂_FS = c s α_FS / (s + c_L), α̂_BS = α_BS + α̂_FS − α_FS, and
    /// J_B s² α_BS = e^{−sτ} (−K_G α_BS + (K_p^a + K_d^a s) α̂_BS) + (K_p^p + K_d^p s)(α_BS − α_FS) + m g h α_BS,
    /// so H = (e^{−sτ} (K_p^a + K_d^a s) (c s / (s + c_L) − 1) − (K_p^p + K_d^p s)) / q(s).
    #[test]
    fn tilt_to_sway_matches_laplace_closed_form(
        params in params_strategy(0.0..0.5f64),
        omega in 0.01..30.0f64,
        c in 0.0..1.0f64,
    ) {
        let model = Model::new(params.clone()).unwrap();
        let k_g = model.gravity_compensation_gain();
        let s = Complex::new(0.0, omega);
        let e = (-s * params.controller.delay).exp();
        let servo = s * params.controller.kd + params.controller.kp;
        let passive = s * params.passive.damping + params.passive.stiffness;
        let qs = q(&params, k_g, s);
        prop_assume!(qs.norm() > 1e-6 * (servo.norm() + passive.norm() + 1.0));
        let closed = (e * servo * (s * c / (s + params.sensory.leak_rate) - 1.0) - passive) / qs;
        let h = model.tilt_to_sway(omega, c).unwrap();
        prop_assert!((h - closed).norm() <= 1e-9 * closed.norm().max(1e-3), "{h} vs {closed}");
    }
}

#[test]
fn delay_defaults_to_zero_and_is_not_written() {
    let params = Params::human();
    assert_eq!(params.controller.delay, 0.0);
    let text = serde_json::to_string(&params).unwrap();
    assert!(!text.contains("delay"), "{text}");
    let mut delayed = params.clone();
    delayed.controller.delay = 0.15;
    let text = serde_json::to_string(&delayed).unwrap();
    assert!(text.contains("\"delay\":0.15"), "{text}");
    assert_eq!(Params::from_json_str(&text).unwrap(), delayed);
}

#[test]
fn bad_delays_name_the_field() {
    let human = Params::human();
    for (value, want) in [(-0.1, "greater than or equal to 0"), (1e6, "at most 1000")] {
        let err = human.with_delay(value).unwrap_err();
        assert!(err.to_string().starts_with("controller.delay: "), "{err}");
        assert!(err.to_string().contains(want), "{err}");
    }
    assert!(matches!(
        human.with_delay(f64::NAN),
        Err(ParamsError::NonFinite {
            field: "controller.delay",
            ..
        })
    ));
    let text =
        dec_model::HUMAN_PRESET_JSON.replace("\"kd\": -1000.0", "\"kd\": -1000.0, \"delay\": -1");
    let err = Params::from_json_str(&text).unwrap_err();
    assert!(err.to_string().starts_with("controller.delay: "), "{err}");
}

/// The modes 0 and −c_L are roots of the characteristic function whatever the gains and τ.
#[test]
fn gain_independent_modes() {
    for tau in [0.0, 0.1, 0.15, 2.0] {
        let model = Model::new(Params::human().with_delay(tau).unwrap()).unwrap();
        for lambda in [0.0, -model.params().sensory.leak_rate] {
            let det = model
                .characteristic_matrix(Complex::new(lambda, 0.0))
                .determinant();
            assert!(det.norm() < 1e-12, "tau {tau}, lambda {lambda}: {det}");
        }
    }
}
