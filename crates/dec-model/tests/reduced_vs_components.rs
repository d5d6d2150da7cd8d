//! The reduced form A x + B(u) must equal the component equations at every
//! state and input; the paper's printed a4 and f(u) must not.

use dec_model::components::{reduced_state_derivative, PhysicalState};
use dec_model::Model;
use nalgebra::Vector4;
use proptest::prelude::*;

mod support;
use support::{params_strategy, state_strategy};

fn close(a: &Vector4<f64>, b: &Vector4<f64>, scale: f64) -> bool {
    (a - b).amax() <= 1e-12 * scale.max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn reduced_form_equals_components(params in params_strategy(Just(0.0)), x in state_strategy(), u in -0.5..0.5f64) {
        let model = Model::new(params.clone()).unwrap();
        let reduced = model.derivative(&x, u);
        let truth = reduced_state_derivative(&params, model.gravity_compensation_gain(), &x, u);
        // Scale: the largest torque term divided by J_B.
        let scale = (model.a_matrix().amax() + model.f(u).abs() + 1.0) * 4.0;
        prop_assert!(close(&reduced, &truth, scale), "reduced {reduced:?} vs components {truth:?}");
    }

    #[test]
    fn physical_state_round_trips(x in state_strategy()) {
        let back = PhysicalState::from_reduced(&x).to_reduced();
        prop_assert!((back - x).amax() <= 1e-15);
    }
}

/// The paper prints a4 = (K_p^p - c_L K_d^a)/J_B and f(u) = K_d^a g(u) - K_d^p u;
/// both disagree with its own component equations whenever the platform is tilted
/// (a4) or moving (f).
#[test]
fn paper_printed_a4_and_f_contradict_the_components() {
    let model = Model::human();
    let p = model.params();
    let j = p.body.inertia;
    let c = model.coefficients();
    let paper_a4 = (p.passive.stiffness - p.sensory.leak_rate * p.controller.kd) / j;

    let tilted = Vector4::new(0.0, 0.0, 0.0, 0.1);
    let truth = reduced_state_derivative(p, model.gravity_compensation_gain(), &tilted, 0.0);
    assert!((truth[1] - c.a4 * 0.1).abs() < 1e-14);
    assert!(
        (truth[1] - paper_a4 * 0.1).abs() > 0.4,
        "paper a4 would agree"
    );

    let u = 0.1;
    let truth =
        reduced_state_derivative(p, model.gravity_compensation_gain(), &Vector4::zeros(), u);
    let paper_f = p.controller.kd * model.g(u) - p.passive.damping * u;
    assert!((truth[1] - model.f(u)).abs() < 1e-13);
    assert!((truth[1] - paper_f).abs() > 1.0, "paper f would agree");
}

/// The human preset's K_G and coefficients, computed outside this code: exact rational
/// arithmetic (Python's `fractions.Fraction`) on the decimal values of
/// `params/human.json`, with the paper's eqs. (a_1)-(b) as printed (a4 with the corrected
/// sign of K_p^p), then printed to 25 significant digits with `decimal`:
///
/// ```text
/// from fractions import Fraction as F
/// m, g, h, J = F('80'), F('9.81'), F('1.80'), F('71.55')
/// kpp, kdp, kpa, kda, cl = F('157.31'), F('39.32'), F('-1200'), F('-1000'), F('0.0125')
/// mgh = m*g*h; kg = F('0.8')*mgh
/// a1 = (kpp + kda*cl + mgh - kg)/J; a2 = (kda + kdp)/J
/// a3 = (kpa - cl*kda)/J;            a4 = (-kpp - cl*kda)/J
/// ```
///
/// mgh = 35316/25, K_G = 141264/125, a1 = 23741/3975, a2 = -96068/7155,
/// a3 = -23750/1431, a4 = -1609/795 (a1 = 5.972578616352201257861635..., a2 =
/// -13.42669461914744933612858..., a3 = -16.59678546470999301187980..., a4 =
/// -2.023899371069182389937107...). Numerator and denominator are exact in f64, so their
/// quotient is the exact value correctly rounded. The f64 inputs differ from the decimals
/// by half an ulp each, so the comparison is relative, at a few ulps.
#[test]
fn human_preset_coefficients_by_hand() {
    let model = Model::human();
    let close = |got: f64, exact: f64| {
        assert!(
            (got - exact).abs() <= 8.0 * f64::EPSILON * exact.abs(),
            "{got} vs {exact}"
        );
    };
    close(model.params().gravity_torque_gain(), 1412.64);
    close(model.gravity_compensation_gain(), 1130.112);
    let c = model.coefficients();
    close(c.a1, 23741.0 / 3975.0);
    close(c.a2, -96068.0 / 7155.0);
    close(c.a3, -23750.0 / 1431.0);
    close(c.a4, -1609.0 / 795.0);
    assert_eq!(c.b, 0.0125);
}

#[test]
fn dead_band_is_continuous_and_odd() {
    let th = 0.0028;
    for &u in &[-1.0, -th, -th / 2.0, 0.0, th / 2.0, th, 1.0] {
        assert_eq!(dec_model::dead_band(u, th), -dec_model::dead_band(-u, th));
    }
    assert_eq!(dec_model::dead_band(th, th), 0.0);
    assert_eq!(dec_model::dead_band(0.5, 0.0), 0.5);
    assert_eq!(dec_model::dead_band(0.01, th), 0.01 - th);
}
