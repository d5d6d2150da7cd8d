//! The noisy reduced right-hand side A x + b_u u + b_ρ ρ(u + n) + b_m m must equal the
//! component equations with n added to the vestibular sway rate and m to the active
//! torque, at every state, input and noise value (and for every valid parameter set).

use dec_model::components::{
    reduced_state_derivative, reduced_state_derivative_with_noise, SensorimotorNoise,
};
use dec_model::{Model, Params};
use nalgebra::Vector4;
use proptest::prelude::*;

fn params_strategy() -> impl Strategy<Value = Params> {
    (
        (1.0..200.0f64, 0.3..2.5f64, 1.0..300.0f64),
        (-500.0..500.0f64, -200.0..200.0f64),
        (0.0..1.0f64, 0.0..0.1f64),
        (-5000.0..5000.0f64, -3000.0..3000.0f64),
    )
        .prop_map(|((m, h, j), (kpp, kdp), (cl, th), (kpa, kda))| {
            let mut p = Params::human();
            p.body.mass = m;
            p.body.com_height = h;
            p.body.inertia = j;
            p.passive.stiffness = kpp;
            p.passive.damping = kdp;
            p.sensory.leak_rate = cl;
            p.sensory.dead_band = th;
            p.controller.kp = kpa;
            p.controller.kd = kda;
            p
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn noisy_reduced_form_equals_components(
        params in params_strategy(),
        x in prop::array::uniform4(-1.0..1.0f64),
        u in -0.5..0.5f64,
        n in -0.2..0.2f64,
        m in -50.0..50.0f64,
    ) {
        let x = Vector4::from(x);
        let model = Model::new(params.clone()).unwrap();
        let k_g = model.gravity_compensation_gain();
        let noise = SensorimotorNoise { vestibular_rate: n, motor_torque: m };
        let truth = reduced_state_derivative_with_noise(&params, k_g, &x, u, noise);
        let reduced = model.derivative_with_noise(&x, u, n, m);
        let scale = (model.a_matrix().amax() + (params.controller.kd.abs() + params.passive.damping.abs() + m.abs()) / params.body.inertia + 1.0) * 4.0;
        prop_assert!((reduced - truth).amax() <= 1e-12 * scale, "reduced {reduced:?} vs components {truth:?}");
    }
}

/// Noise enters only through ρ(u + n): the noisy and the noise-free derivative differ by
/// b_ρ (ρ(u + n) − ρ(u)), with b_ρ = [0, K_d^a/J_B, 1, 0]; a vestibular noise inside the dead
/// band (|u + n| < θ with |u| < θ) changes nothing.
#[test]
fn vestibular_noise_enters_only_at_the_dead_band() {
    let model = Model::human();
    let p = model.params();
    let k_g = model.gravity_compensation_gain();
    let x = Vector4::new(0.01, -0.02, 0.005, 0.0);
    let theta = p.sensory.dead_band;
    let quiet = reduced_state_derivative(p, k_g, &x, 0.0);
    let inside = SensorimotorNoise {
        vestibular_rate: 0.5 * theta,
        motor_torque: 0.0,
    };
    assert_eq!(
        reduced_state_derivative_with_noise(p, k_g, &x, 0.0, inside),
        quiet
    );
    let outside = SensorimotorNoise {
        vestibular_rate: theta + 0.01,
        motor_torque: 0.0,
    };
    let noisy = reduced_state_derivative_with_noise(p, k_g, &x, 0.0, outside);
    let diff = noisy - quiet;
    assert_eq!(diff[0], 0.0);
    assert_eq!(diff[3], 0.0);
    assert!((diff[2] - 0.01).abs() < 1e-15);
    assert!((diff[1] - p.controller.kd / p.body.inertia * 0.01).abs() < 1e-13);
}
