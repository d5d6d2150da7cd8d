//! The paper's Condition 3 through the `dec-sim` library, without any I/O but
//! a few printed lines: step a run, sample it at chosen times, run to the end.
//!
//! `cargo run --release --example simulate_condition3`

use dec::model::Model;
use dec::sim::{Input, Propagator, Scenario, SimError, Simulation};
use nalgebra::Vector4;

fn main() -> Result<(), SimError> {
    let model = Model::human();

    // Condition 3: x(0) = 0, u(t) = 0.1 cos(10 t), 20 s at dt = 1 ms.
    let scenario = Scenario::condition3();
    let propagator = Propagator::new(&model, scenario.dt)?;
    let steps = scenario.steps(u64::MAX)?;

    // 1. As an iterator of rows (flat memory): the peak-to-peak body sway over
    //    the last 10 s, i.e. once the transient has decayed.
    let run = Simulation::new(
        &propagator,
        &scenario.input,
        scenario.initial_state(),
        0.0,
        steps,
    )?;
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for row in run.filter(|row| row.t >= 10.0) {
        low = low.min(row.state[0]);
        high = high.max(row.state[0]);
    }
    println!(
        "peak-to-peak alpha_BS over 10..20 s: {:.6e} rad",
        high - low
    );

    // 2. Sampled at chosen times (between grid points too).
    let mut run = Simulation::new(
        &propagator,
        &scenario.input,
        scenario.initial_state(),
        0.0,
        steps,
    )?;
    for row in run.sample_at(&[0.5, 1.2345, 7.0])? {
        println!(
            "t = {:>6} s: u = {:+.6}, alpha_BS = {:+.6e} rad, alpha_FS = {:+.6e} rad",
            row.t, row.u, row.state[0], row.state[3]
        );
    }

    // 3. Straight to the end.
    let end = run.run_to_end();
    println!("x(20 s) = {:?}", end.state.as_slice());

    // 4. Single steps of the propagator itself, for a hand-written loop.
    let input = Input::Step {
        value: 0.01,
        time: 0.0125,
    };
    let mut x = Vector4::zeros();
    for k in 0..100 {
        x = propagator.step(&x, k as f64 * propagator.dt(), &input);
    }
    println!(
        "after a 0.01 rad/s step at 12.5 ms, x(0.1 s) = {:?}",
        x.as_slice()
    );
    Ok(())
}
