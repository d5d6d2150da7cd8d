//! A small version of the noise study of docs/fitting.md (the full one is
//! `cargo run --release -p dec-fit --example noise_study`): synthetic measured FRFs with
//! sway noise for a coherence of about 0.8 at five amplitudes, the three parameters the
//! data separate well (K_d^a, τ, θ) free, over 12 seeds, each fit started from a random
//! point within the bounds (not from the truth).

use dec_fit::{
    fit, synthetic, Dataset, FitOptions, GlobalOptimum, Parameter, PrtsSequence, PrtsShape,
};
use dec_model::Params;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn noisy_fits_are_unbiased_and_their_intervals_cover_the_truth() {
    let mut truth = Params::human();
    truth.controller.delay = 0.15;
    truth.sensory.leak_rate = 0.3;
    let shape = PrtsShape {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
    };
    let amplitudes: Vec<f64> = [0.5f64, 1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let free = vec![Parameter::Kd, Parameter::Delay, Parameter::DeadBand];
    let mut options = FitOptions::new(free.clone());
    options.starts = 8;
    let seeds = 12;
    let mut bias = [0.0; 3];
    let mut covered = [0; 3];
    let mut coherence = 0.0;
    let mut confirmed = 0;
    for seed in 0..seeds {
        let file =
            synthetic::noisy_frf(&truth, &shape, &amplitudes, 5, 0.8, 1000 + seed).expect("FRF");
        let bins: Vec<f64> = file
            .amplitudes
            .iter()
            .flat_map(|a| a.bins.iter().filter_map(|b| b.coherence))
            .collect();
        coherence += bins.iter().sum::<f64>() / bins.len() as f64 / seeds as f64;
        let data = Dataset::from_files(&[("noisy".to_string(), file)]).expect("valid");
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut start = truth.clone();
        for &p in &free {
            let [lo, hi] = p.default_bounds();
            let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            p.set(&mut start, lo + (hi - lo) * u);
        }
        let report = fit(&data, &start, &options).expect("fit");
        if report.global_optimum == GlobalOptimum::Confirmed {
            confirmed += 1;
        }
        for (i, p) in report.parameters.iter().enumerate() {
            let want = p.name.get(&truth).expect("present");
            bias[i] += (p.value - want) / want / seeds as f64;
            let [lo, hi] = p.ci95.expect("an interval");
            // An interval open at a bound does not count as covering.
            if p.open_at.is_none() && lo <= want && want <= hi {
                covered[i] += 1;
            }
        }
    }
    assert!(
        (0.75..0.9).contains(&coherence),
        "mean coherence {coherence}"
    );
    assert!(
        confirmed >= 11,
        "global optimum confirmed in {confirmed}/12"
    );
    for i in 0..3 {
        assert!(bias[i].abs() < 0.05, "{}: bias {}", free[i].name(), bias[i]);
        // 95% intervals: at least 9 of 12 (P(fewer) < 2% for a true 95% coverage).
        assert!(
            covered[i] >= 9,
            "{}: {}/12 covered",
            free[i].name(),
            covered[i]
        );
    }
}
