//! The closed-form FRF and its analytic derivatives against independent routes: the
//! state-space response of `dec-model` (Δ(s) x̂ = b0 + b1 e^{−sτ}, solved by LU) and
//! central finite differences of the closed form.

use dec_fit::{Parameter, Plant};
use dec_model::{Model, Params};
use num_complex::Complex64;
use proptest::prelude::*;

fn human_with_delay(delay: f64) -> Params {
    let mut p = Params::human();
    p.controller.delay = delay;
    p
}

fn robot_with_gain() -> Params {
    let mut p = Params::human();
    p.gravity_compensation.fraction = None;
    p.gravity_compensation.gain = Some(1100.0);
    p.controller.delay = 0.08;
    p.passive.stiffness = 300.0;
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// H(iω) of the closed form equals the state-space route within 1e-10 relative.
    #[test]
    fn closed_form_equals_state_space(
        omega in 0.05f64..20.0,
        c in 0.0f64..1.0,
        delay in 0.0f64..0.3,
        kp in -3000.0f64..-500.0,
        kd in -1500.0f64..-100.0,
        leak in 0.0f64..2.0,
    ) {
        let mut params = human_with_delay(delay);
        params.controller.kp = kp;
        params.controller.kd = kd;
        params.sensory.leak_rate = leak;
        let model = Model::new(params.clone()).expect("valid");
        let reference = model.tilt_to_sway(omega, c).expect("not a root");
        let h = Plant::from_params(&params).response(Complex64::new(0.0, omega), c);
        prop_assert!((h - reference).norm() <= 1e-10 * reference.norm(), "{h} vs {reference}");
    }
}

#[test]
fn closed_form_equals_state_space_with_a_gain() {
    let params = robot_with_gain();
    let model = Model::new(params.clone()).expect("valid");
    for omega in [0.1, 1.0, 7.0] {
        let reference = model.tilt_to_sway(omega, 0.7).expect("not a root");
        let h = Plant::from_params(&params).response(Complex64::new(0.0, omega), 0.7);
        assert!((h - reference).norm() <= 1e-10 * reference.norm());
    }
}

/// Every analytic derivative against a central difference (step 1e-6 of the value's scale),
/// in both gravity-compensation forms, with the dead band open.
#[test]
fn analytic_gradient_equals_finite_differences() {
    for params in [human_with_delay(0.12), robot_with_gain()] {
        let plant = Plant::from_params(&params);
        let free: Vec<Parameter> = Parameter::ALL
            .into_iter()
            .filter(|p| p.get(&params).is_some())
            .collect();
        assert_eq!(free.len(), 11);
        let speed = 0.01; // > θ = 0.0028
        for omega in [0.3, 2.0, 9.0] {
            let s = Complex64::new(0.0, omega);
            let mut grad = vec![Complex64::new(0.0, 0.0); free.len()];
            let h = plant.response_and_gradient(s, speed, &free, &mut grad);
            assert_eq!(h, plant.response(s, plant.compensation(speed)));
            for (i, &p) in free.iter().enumerate() {
                let x = p.get(&params).expect("present");
                let step = 1e-6 * x.abs().max(1e-2);
                let at = |v: f64| {
                    let mut q = plant;
                    q.set(p, v);
                    q.response(s, q.compensation(speed))
                };
                let fd = (at(x + step) - at(x - step)) / (2.0 * step);
                let scale = grad[i].norm().max(1e-12 * h.norm() / x.abs().max(1e-2));
                assert!(
                    (fd - grad[i]).norm() <= 1e-5 * scale,
                    "{} at ω = {omega}: analytic {} vs fd {fd}",
                    p.name(),
                    grad[i]
                );
            }
        }
    }
}

/// Where the dead band is shut (v <= θ) the FRF does not depend on θ: ∂H/∂θ = 0 exactly.
#[test]
fn dead_band_derivative_vanishes_when_shut() {
    let plant = Plant::from_params(&Params::human());
    let mut grad = [Complex64::new(1.0, 1.0)];
    plant.response_and_gradient(
        Complex64::new(0.0, 1.0),
        0.002,
        &[Parameter::DeadBand],
        &mut grad,
    );
    assert_eq!(grad[0], Complex64::new(0.0, 0.0));
}
