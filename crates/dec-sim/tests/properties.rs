//! Laws of the propagator, checked on random scenarios (proptest).

use dec_model::{Model, Params};
use dec_sim::{Input, Propagator, Simulation};
use nalgebra::Vector4;
use proptest::prelude::*;

fn states(
    model: &Model,
    input: &Input,
    x0: Vector4<f64>,
    dt: f64,
    steps: u64,
) -> Vec<Vector4<f64>> {
    let propagator = Propagator::new(model, dt).unwrap();
    Simulation::new(&propagator, input, x0, 0.0, steps)
        .unwrap()
        .map(|r| r.state)
        .collect()
}

fn linear_model() -> Model {
    let mut params = Params::human();
    params.sensory.dead_band = 0.0;
    Model::new(params).unwrap()
}

fn small_state() -> impl Strategy<Value = Vector4<f64>> {
    prop::array::uniform4(-0.3f64..0.3).prop_map(Vector4::from)
}

fn max_difference(a: &[Vector4<f64>], b: &[Vector4<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).amax())
        .fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// θ = 0 makes B(u) linear in u, so the response is linear in (x0, u):
    /// x(x0a + x0b, u1 + u2) = x(x0a, u1) + x(x0b, u2), here with u1 a cosine,
    /// u2 a constant (their sum is one cosine with an offset), and again with samples.
    #[test]
    fn superposition_without_dead_band(
        xa in small_state(),
        xb in small_state(),
        amplitude in -0.2f64..0.2,
        frequency in 0.5f64..20.0,
        phase in -3.0f64..3.0,
        offset in -0.05f64..0.05,
        samples in prop::collection::vec(-0.1f64..0.1, 2 * 12),
        dt in prop::sample::select(vec![0.001f64, 0.0037, 0.01]),
    ) {
        let model = linear_model();
        let steps = (1.0 / dt).round() as u64;
        let sum = states(&model, &Input::Cosine { amplitude, frequency, phase, offset }, xa + xb, dt, steps);
        let first = states(&model, &Input::Cosine { amplitude, frequency, phase, offset: 0.0 }, xa, dt, steps);
        let second = states(&model, &Input::Constant { value: offset }, xb, dt, steps);
        let parts: Vec<_> = first.iter().zip(&second).map(|(p, q)| p + q).collect();
        prop_assert!(max_difference(&sum, &parts) < 1e-12, "{}", max_difference(&sum, &parts));

        let t: Vec<f64> = (0..12).map(|i| i as f64 * 0.1).collect();
        let (u1, u2) = samples.split_at(12);
        let u12: Vec<f64> = u1.iter().zip(u2).map(|(a, b)| a + b).collect();
        let s1 = Input::samples(t.clone(), u1.to_vec()).unwrap();
        let s2 = Input::samples(t.clone(), u2.to_vec()).unwrap();
        let s12 = Input::samples(t, u12).unwrap();
        let sum = states(&model, &s12, xa + xb, dt, steps);
        let first = states(&model, &s1, xa, dt, steps);
        let second = states(&model, &s2, xb, dt, steps);
        let parts: Vec<_> = first.iter().zip(&second).map(|(p, q)| p + q).collect();
        prop_assert!(max_difference(&sum, &parts) < 1e-12);
    }

    /// With u = 0 the solution is e^{At} x0 (the matrix exponential at each t
    /// taken directly, not as powers of e^{A dt}). The k-th power of the rounded
    /// e^{A dt} carries k times its rounding, so the bound is a few ε per step.
    #[test]
    fn free_response_is_the_matrix_exponential(
        x0 in small_state(),
        dt in prop::sample::select(vec![0.001f64, 0.0023, 0.02]),
    ) {
        let model = Model::human();
        let steps = (3.0 / dt).round() as u64;
        let run = states(&model, &Input::Zero {}, x0, dt, steps);
        let a = model.a_matrix();
        for k in [0, 1, steps / 3, steps] {
            let exact = (a * (k as f64 * dt)).exp() * x0;
            let e = (run[k as usize] - exact).amax();
            let bound = 4.0 * f64::EPSILON * (k as f64 + 1.0) * x0.amax().max(1e-3);
            prop_assert!(e <= bound, "k={k}: {e:e} > {bound:e}");
        }
    }

    /// Running to T in one go equals running to T1 and restarting from there.
    #[test]
    fn splitting_a_run_changes_nothing(
        x0 in small_state(),
        first_steps in 1u64..700,
        second_steps in 1u64..700,
        amplitude in 0.0f64..0.1,
        frequency in 1.0f64..15.0,
        step_time in 0.0f64..1.4,
        kind in 0usize..3,
    ) {
        let model = Model::human();
        let dt = 0.001;
        let input = match kind {
            0 => Input::Cosine { amplitude, frequency, phase: 0.2, offset: 0.0 },
            1 => Input::Step { value: amplitude, time: step_time },
            _ => Input::samples(vec![0.0, 0.3, 0.9, 1.5], vec![0.0, amplitude, -amplitude, 0.001]).unwrap(),
        };
        let propagator = Propagator::new(&model, dt).unwrap();
        let whole: Vec<_> = Simulation::new(&propagator, &input, x0, 0.0, first_steps + second_steps)
            .unwrap()
            .collect();
        let mut first = Simulation::new(&propagator, &input, x0, 0.0, first_steps).unwrap();
        let middle = first.run_to_end();
        let second: Vec<_> = Simulation::new(&propagator, &input, middle.state, middle.t, second_steps)
            .unwrap()
            .collect();
        for (j, row) in second.iter().enumerate() {
            let reference = &whole[first_steps as usize + j];
            prop_assert!((row.t - reference.t).abs() < 1e-12);
            let e = (row.state - reference.state).amax();
            prop_assert!(e < 1e-13, "row {j}: {e:e}");
        }
    }
}

/// The superposition test can fail: with the dead band on it does.
#[test]
fn the_dead_band_breaks_superposition() {
    let model = Model::human();
    let x0 = Vector4::zeros();
    let cosine = Input::Cosine {
        amplitude: 0.01,
        frequency: 5.0,
        phase: 0.0,
        offset: 0.0,
    };
    let doubled = Input::Cosine {
        amplitude: 0.02,
        frequency: 5.0,
        phase: 0.0,
        offset: 0.0,
    };
    let single = states(&model, &cosine, x0, 0.001, 2000);
    let double = states(&model, &doubled, x0, 0.001, 2000);
    let twice: Vec<_> = single.iter().map(|x| x * 2.0).collect();
    assert!(max_difference(&double, &twice) > 1e-5);
}
