//! Writes a synthetic measured FRF file (the JSON `dec fit` reads) to stdout: prts80,
//! human preset with τ = 0.15 s and c_L = 0.3/s, sway noise for an expected coherence of
//! 0.8, 5 cycles averaged (`dec_fit::synthetic::noisy_frf`). Used for the whole-process
//! timing of `dec fit` in docs/performance.md.
//!
//! `cargo run --release -p dec-fit --example noisy_frf -- [SEED] [AMPLITUDES_DEG] > frf.json`
//! (defaults: seed 7; 0.5,1,2,4,8).

use dec_fit::{synthetic, PrtsSequence, PrtsShape};
use dec_model::Params;

fn main() {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(7);
    let amplitudes: Vec<f64> = args
        .next()
        .map(|s| s.split(',').filter_map(|d| d.parse::<f64>().ok()).collect())
        .unwrap_or_else(|| vec![0.5, 1.0, 2.0, 4.0, 8.0])
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let mut truth = Params::human();
    truth.controller.delay = 0.15;
    truth.sensory.leak_rate = 0.3;
    let shape = PrtsShape {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
    };
    let file = synthetic::noisy_frf(&truth, &shape, &amplitudes, 5, 0.8, seed).expect("synthetic");
    println!(
        "{}",
        serde_json::to_string_pretty(&file).expect("serialisable")
    );
}
