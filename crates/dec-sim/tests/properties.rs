//! Laws of the propagator, checked on random scenarios (proptest).

use dec_model::{Model, Params};
use dec_sim::{Input, Propagator, Simulation};
use nalgebra::{Complex, Matrix4, Vector4};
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

/// The modal form of e^{At} by Sylvester's formula: for A with distinct eigenvalues λ_i,
/// e^{At} = Σ_i e^{λ_i t} P_i with the spectral projectors P_i = Π_{j≠i} (A - λ_j I)/(λ_i - λ_j)
/// (P_i = v_i w_iᵀ, eigenvector times left eigenvector). The eigenvalues come from nalgebra's
/// Schur form (`complex_eigenvalues`), not from any exponential.
struct Modal {
    values: Vec<Complex<f64>>,
    projectors: Vec<Matrix4<Complex<f64>>>,
    /// Σ_i Π_{j≠i} ‖A - λ_j I‖_∞ / |λ_i - λ_j|: the size of the products forming the
    /// projectors, so how much the modal sum amplifies rounding (the role of cond(V)).
    condition: f64,
}

impl Modal {
    fn of(model: &Model) -> Self {
        let a = model.a_matrix();
        let values: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
        let a = a.map(|v| Complex::new(v, 0.0));
        let identity = Matrix4::<Complex<f64>>::identity();
        let projectors: Vec<_> = (0..4)
            .map(|i| {
                (0..4).filter(|&j| j != i).fold(identity, |p, j| {
                    p * (a - identity * values[j]) / (values[i] - values[j])
                })
            })
            .collect();
        let norm = |m: &Matrix4<Complex<f64>>| {
            m.row_iter()
                .map(|r| r.iter().map(|z| z.norm()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let condition = (0..4)
            .map(|i| {
                (0..4)
                    .filter(|&j| j != i)
                    .map(|j| norm(&(a - identity * values[j])) / (values[i] - values[j]).norm())
                    .product::<f64>()
            })
            .sum::<f64>()
            .max(projectors.iter().map(norm).sum());
        Self {
            values,
            projectors,
            condition,
        }
    }

    /// x(t) = Σ_i e^{λ_i t} P_i x0 (the imaginary parts cancel to rounding).
    fn at(&self, t: f64, x0: &Vector4<f64>) -> Vector4<f64> {
        let x0 = x0.map(|v| Complex::new(v, 0.0));
        let x = self
            .values
            .iter()
            .zip(&self.projectors)
            .fold(Vector4::<Complex<f64>>::zeros(), |x, (&value, p)| {
                x + p * x0 * (value * t).exp()
            });
        x.map(|z| z.re)
    }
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

    /// The free response (u = 0) is the modal solution x(t) = Σ_i e^{λ_i t} P_i x(0)
    /// ([`Modal`]): a route independent of the propagator's nalgebra `exp` (scaling and
    /// squaring). The human preset's eigenvalues (0, -c_L and a complex pair) are distinct,
    /// so A is diagonalisable. The bound is the modal route's own rounding (its factor is
    /// large because -c_L is close to 0) per step; a wrong exponential is off by O(|x0|).
    #[test]
    fn free_response_is_the_modal_solution(
        x0 in small_state(),
        dt in prop::sample::select(vec![0.001f64, 0.0023, 0.02]),
    ) {
        let model = Model::human();
        let steps = (3.0 / dt).round() as u64;
        let run = states(&model, &Input::Zero {}, x0, dt, steps);
        let modal = Modal::of(&model);
        for k in [0, 1, steps / 3, steps] {
            let exact = modal.at(k as f64 * dt, &x0);
            let e = (run[k as usize] - exact).amax();
            let bound = 8.0 * modal.condition * f64::EPSILON * (k as f64 + 1.0) * x0.amax().max(1e-3);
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
