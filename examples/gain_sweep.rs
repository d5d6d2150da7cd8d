//! The paper's gain figure through the library API: the exact periodic steady state and the
//! describing-function prediction for 17 tilt amplitudes at ω = 10 rad/s (human preset).
//!
//! `cargo run --example gain_sweep`

use dec::model::Model;
use dec::sim::{sweep, PeriodicOrbit, SinusoidalTilt, SweepMethod};

fn main() -> Result<(), dec::sim::PeriodicError> {
    let model = Model::human();
    let frequency = 10.0;
    let amplitudes: Vec<f64> = (0..17)
        .map(|i| 10f64.powf(-4.0 + 0.25 * i as f64))
        .collect();
    let result = sweep(&model, frequency, &amplitudes, SweepMethod::Periodic)?;
    println!(
        "threshold A = theta/w = {} rad, asymptote |H(jw)| = {:.6}",
        result.threshold_amplitude, result.linear_gain
    );
    println!("{:>12} {:>10} {:>10}", "A (rad)", "exact", "desc. fn");
    for p in &result.points {
        println!(
            "{:>12.4e} {:>10.6} {:>10.6}",
            p.tilt_amplitude, p.gain, p.gain_describing_function
        );
    }
    // One orbit in detail: its start state and the extrema of the body sway.
    let orbit = PeriodicOrbit::new(
        &model,
        SinusoidalTilt {
            amplitude: 0.01,
            frequency,
        },
    )?;
    println!(
        "A = 0.01: x(0) = {:?}, max alpha_BS {:.3e} rad at t = {:.4} s, {} extrema per period",
        orbit.initial_state().as_slice(),
        orbit.sway_max().value,
        orbit.sway_max().time,
        orbit.extrema_count()
    );
    Ok(())
}
