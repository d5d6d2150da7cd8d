//! The propagator against the independent component-equation reference
//! (tests/reference/mod.rs): all three paper conditions, every input kind,
//! dead-band crossings inside steps, a step input off the grid, and the order
//! of convergence.

mod reference;

use dec_model::Model;
use dec_sim::{Input, Propagator, Scenario, Simulation};
use nalgebra::Vector4;
use reference::{max_abs_difference, Reference};

/// The project's accuracy target: max abs state error over the run.
const TARGET: f64 = 1e-10;

/// A run with the substeps `Propagator::new` chooses.
fn propagated(
    model: &Model,
    input: &Input,
    x0: Vector4<f64>,
    dt: f64,
    steps: u64,
) -> Vec<Vector4<f64>> {
    let propagator = Propagator::new(model, dt).expect("valid dt");
    Simulation::new(&propagator, input, x0, 0.0, steps)
        .expect("valid run")
        .map(|row| row.state)
        .collect()
}

/// Error of the propagator against the reference (GL3, `substeps` per dt).
fn error(
    model: &Model,
    input: &Input,
    x0: Vector4<f64>,
    dt: f64,
    steps: u64,
    substeps: usize,
) -> f64 {
    let ours = propagated(model, input, x0, dt, steps);
    let reference = Reference::new(model, input).run(&x0, dt, steps as usize, substeps);
    max_abs_difference(&ours, &reference)
}

fn check_scenario(name: &str, scenario: &Scenario, substeps: usize) -> f64 {
    let model = Model::human();
    let steps = scenario.steps(u64::MAX).expect("valid scenario");
    let e = error(
        &model,
        &scenario.input,
        scenario.initial_state(),
        scenario.dt,
        steps,
        substeps,
    );
    eprintln!("{name}: max abs state error {e:.3e}");
    assert!(e <= TARGET, "{name}: error {e:e} above {TARGET:e}");
    e
}

#[test]
fn condition3_over_20_s_at_1_ms_meets_the_target() {
    let scenario = Scenario::condition3();
    let e = check_scenario("condition 3", &scenario, 4);
    // Rounding-level in practice; the bound above is the project's target.
    assert!(e < 1e-12, "condition 3 error {e:e}");
    // The reference itself has converged: halving its steps changes it by far less.
    let model = Model::human();
    let reference = Reference::new(&model, &scenario.input);
    let x0 = scenario.initial_state();
    let coarse = reference.run(&x0, scenario.dt, 20_000, 4);
    let fine = reference.run(&x0, scenario.dt, 20_000, 8);
    let self_difference = max_abs_difference(&coarse, &fine);
    eprintln!("condition 3 reference, 4 vs 8 substeps: {self_difference:.3e}");
    assert!(self_difference < 1e-12);
}

#[test]
fn conditions_1_and_2_over_20_s() {
    check_scenario("condition 1", &Scenario::condition1(), 4);
    check_scenario("condition 2", &Scenario::condition2(), 4);
}

fn run_kind(name: &str, input: Input, dt: f64, t_end: f64) {
    let scenario = Scenario {
        x0: [0.05, -0.1, 0.02, 0.01],
        input,
        t_end,
        dt,
        noise: None,
    };
    // At the coarser dt the reference takes more substeps to stay far below the target.
    let substeps = ((dt / 2.5e-4).ceil() as usize).max(4);
    check_scenario(name, &scenario, substeps);
}

#[test]
fn every_input_kind_against_the_reference() {
    run_kind("zero", Input::Zero {}, 0.001, 5.0);
    run_kind(
        "constant above the dead band",
        Input::Constant { value: 0.01 },
        0.001,
        5.0,
    );
    run_kind(
        "constant inside the dead band",
        Input::Constant { value: -0.001 },
        0.001,
        5.0,
    );
    run_kind(
        "cosine with phase and offset",
        Input::Cosine {
            amplitude: 0.03,
            frequency: 3.7,
            phase: 0.4,
            offset: 0.002,
        },
        0.001,
        5.0,
    );
    run_kind(
        "sine",
        Input::Sine {
            amplitude: 0.02,
            frequency: 5.3,
            phase: -1.1,
            offset: 0.0,
        },
        0.001,
        5.0,
    );
    run_kind(
        "negative frequency",
        Input::Cosine {
            amplitude: 0.02,
            frequency: -4.1,
            phase: 0.3,
            offset: 0.001,
        },
        0.001,
        3.0,
    );
    // A step at a time that is not a multiple of dt.
    run_kind(
        "step off the grid",
        Input::Step {
            value: 0.05,
            time: 0.123_456_7,
        },
        0.001,
        3.0,
    );
    run_kind(
        "step inside the dead band",
        Input::Step {
            value: -0.002,
            time: 1.000_5,
        },
        0.001,
        3.0,
    );
    // Samples whose segments cross ±θ at arbitrary points and whose corners fall inside steps.
    let t: Vec<f64> = (0..=40).map(|i| i as f64 * 0.0773).collect();
    let u: Vec<f64> = (0..=40)
        .map(|i| 0.008 * ((i * 7 % 11) as f64 - 5.0) / 5.0)
        .collect();
    run_kind("samples", Input::samples(t, u).unwrap(), 0.001, 3.0);
}

/// Coarse steps, so that almost every dead-band crossing lies strictly inside a
/// step, at a non-round place: the split is what keeps this accurate.
#[test]
fn dead_band_crossings_inside_coarse_steps() {
    for (dt, freq) in [(0.01, 10.0), (0.02, 7.3), (0.005, 13.1)] {
        run_kind(
            &format!("cosine ω={freq} at dt={dt}"),
            Input::Cosine {
                amplitude: 0.01,
                frequency: freq,
                phase: 0.1,
                offset: 0.0,
            },
            dt,
            4.0,
        );
    }
}

/// Output steps far coarser than the model's time scales: `Propagator::new`
/// takes internal substeps (||A||₁·h <= 1/2), so accuracy does not depend on dt.
#[test]
fn coarse_output_steps_stay_accurate() {
    let model = Model::human();
    for dt in [0.1, 0.25, 0.5] {
        let propagator = Propagator::new(&model, dt).unwrap();
        assert!(propagator.substeps() > 1, "dt {dt}");
        run_kind(
            &format!("cosine at dt={dt} ({} substeps)", propagator.substeps()),
            Input::Cosine {
                amplitude: 0.02,
                frequency: 2.0,
                phase: 0.3,
                offset: 0.001,
            },
            dt,
            5.0,
        );
        run_kind(
            &format!("step off the grid at dt={dt}"),
            Input::Step {
                value: 0.01,
                time: 1.2345,
            },
            dt,
            5.0,
        );
    }
}

/// Error against dt: above the rounding floor the propagator converges at the
/// quadrature's order 8 even with the dead band crossed inside steps (a method
/// that ignored the kinks would fall to first order); the reference converges
/// at its own order 6, and its substeps here make it ~1e-15 accurate.
#[test]
fn order_of_convergence() {
    let model = Model::human();
    let input = Input::Cosine {
        amplitude: 0.01,
        frequency: 4.0,
        phase: 0.3,
        offset: 0.0,
    };
    let x0 = Vector4::new(0.05, 0.0, 0.05, 0.0);
    let horizon = 1.6;
    let coarse = 0.2;
    // Reference at the coarse grid points, very fine.
    let reference = Reference::new(&model, &input).run(&x0, coarse, 8, 800);
    let mut errors = Vec::new();
    for refine in [1u64, 2, 4, 8, 16] {
        let dt = coarse / refine as f64;
        // One internal step per dt, so that dt is the quadrature's step.
        let propagator = Propagator::with_substeps(&model, dt, 1).unwrap();
        let steps = (horizon / dt).round() as u64;
        let states: Vec<_> = Simulation::new(&propagator, &input, x0, 0.0, steps)
            .unwrap()
            .map(|row| row.state)
            .collect();
        let at_coarse: Vec<_> = states.iter().step_by(refine as usize).copied().collect();
        errors.push((dt, max_abs_difference(&at_coarse, &reference)));
    }
    for w in errors.windows(2) {
        let ((dt0, e0), (dt1, e1)) = (w[0], w[1]);
        let order = (e0 / e1).log2();
        eprintln!("propagator dt {dt0} -> {dt1}: error {e0:.3e} -> {e1:.3e}, order {order:.2}");
        if e1 > 2e-13 {
            assert!(order > 6.5, "order {order} from dt {dt0} to {dt1}");
        }
    }
    // The finest must be at rounding level.
    assert!(errors[4].1 < 1e-12, "{errors:?}");

    // The same quadrature without splitting steps at the dead-band crossings
    // (written out here with its own e^{Aσ}): it loses its order at the kinks.
    let naive: Vec<(f64, f64)> = [1u64, 2, 4, 8]
        .iter()
        .map(|&refine| {
            let dt = coarse / refine as f64;
            let states =
                unsplit_quadrature(&model, &input, x0, dt, (horizon / dt).round() as usize);
            let at_coarse: Vec<_> = states.iter().step_by(refine as usize).copied().collect();
            (dt, max_abs_difference(&at_coarse, &reference))
        })
        .collect();
    for w in naive.windows(2) {
        let ((dt0, e0), (dt1, e1)) = (w[0], w[1]);
        let order = (e0 / e1).log2();
        eprintln!(
            "unsplit quadrature dt {dt0} -> {dt1}: error {e0:.3e} -> {e1:.3e}, order {order:.2}"
        );
    }
    let naive_order = (naive[2].1 / naive[3].1).log2();
    assert!(naive_order < 3.5, "unsplit order {naive_order}");
    assert!(naive[3].1 > 1e3 * errors[3].1);

    // The reference's own convergence, order 6.
    let r = Reference::new(&model, &input);
    let r1 = r.advance(0.0, &x0, horizon, 32);
    let r2 = r.advance(0.0, &x0, horizon, 64);
    let r4 = r.advance(0.0, &x0, horizon, 128);
    let order = ((r1 - r2).amax() / (r2 - r4).amax()).log2();
    eprintln!(
        "reference: differences {:.3e}, {:.3e}, order {order:.2}",
        (r1 - r2).amax(),
        (r2 - r4).amax()
    );
    assert!((5.5..6.6).contains(&order), "reference order {order}");
}

/// Four-point Gauss–Legendre on whole steps, ignoring the kinks of B(u(t)):
/// the comparison the kink splitting has to beat.
fn unsplit_quadrature(
    model: &Model,
    input: &Input,
    x0: Vector4<f64>,
    dt: f64,
    steps: usize,
) -> Vec<Vector4<f64>> {
    let a = model.a_matrix();
    let r = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let q = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let wr = (18.0 + 30.0f64.sqrt()) / 72.0;
    let wq = (18.0 - 30.0f64.sqrt()) / 72.0;
    let nodes = [
        (0.5 - 0.5 * q, wq),
        (0.5 - 0.5 * r, wr),
        (0.5 + 0.5 * r, wr),
        (0.5 + 0.5 * q, wq),
    ];
    let transition = (a * dt).exp();
    let weights: Vec<_> = nodes
        .iter()
        .map(|&(c, w)| ((a * (dt * (1.0 - c))).exp() * (w * dt), c))
        .collect();
    let mut x = x0;
    let mut out = vec![x];
    for k in 0..steps {
        let t = k as f64 * dt;
        let mut next = transition * x;
        for (m, c) in &weights {
            next += m * model.input(input.value(t + c * dt));
        }
        x = next;
        out.push(x);
    }
    out
}
