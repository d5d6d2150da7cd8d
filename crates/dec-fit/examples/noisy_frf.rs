//! Writes a synthetic measured FRF file (the JSON `dec fit` reads) to stdout: prts80,
//! human preset with τ = 0.15 s and c_L = 0.3/s, sway noise for an expected coherence of
//! 0.8, 5 cycles averaged (`dec_fit::synthetic::noisy_frf`). Used for the whole-process
//! timing of `dec fit` in docs/performance.md.
//!
//! `cargo run --release -p dec-fit --example noisy_frf -- [SEED] [AMPLITUDES_DEG] > frf.json`
//! (defaults: seed 7; 0.5,1,2,4,8).

mod common;

use dec_fit::synthetic;

fn main() {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(7);
    let amplitudes = common::amplitudes(args.next());
    let file = synthetic::noisy_frf(&common::truth(), &common::SHAPE, &amplitudes, 5, 0.8, seed)
        .expect("synthetic");
    println!(
        "{}",
        serde_json::to_string_pretty(&file).expect("serialisable")
    );
}
