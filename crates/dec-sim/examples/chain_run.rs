//! A fixed amount of chain simulation for instruction counts (`perf stat -e instructions`,
//! load-independent): the benchmark's delayed run (`benches/chain.rs`: the two-link preset,
//! τ = 0.15 s, u = 0.03 cos 3t from a perturbation, 20 s at dt = 1 ms), ten times.
//!
//! Run: `cargo build --release -p dec-sim --example chain_run` and
//! `perf stat -e instructions target/release/examples/chain_run`; divide by 200 000 steps.

use dec_model::chain::ChainParams;
use dec_sim::chain_sim::ChainSimulation;
use dec_sim::Input;

fn main() {
    let input = Input::Cosine {
        amplitude: 0.03,
        frequency: 3.0,
        phase: 0.0,
        offset: 0.0,
    };
    let x0 = vec![0.005, -0.004, 0.01, -0.02, 0.001, 0.0, 0.0];
    let delay: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.15);
    let repeats: usize = std::env::args()
        .nth(2)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10);
    let params = ChainParams::two_link()
        .with_delay(delay)
        .expect("the preset takes any non-negative delay");
    let mut last = Vec::new();
    for _ in 0..repeats {
        let mut run = ChainSimulation::new(&params, &input, x0.clone(), 0.0, 0.001, 20_000)
            .expect("the benchmark's run is valid");
        last = run.run_to_end().state;
    }
    println!("{last:?}");
}
