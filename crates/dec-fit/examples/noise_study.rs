//! The noise study of docs/fitting.md: synthetic measured FRFs (prts80, 5 amplitudes
//! 0.5-8 deg, 5 cycles averaged, sway noise for an expected coherence of 0.8) from known
//! parameters over many seeds; for each free parameter the mean relative bias and how
//! often its 95% interval covers the truth.
//!
//! `cargo run --release -p dec-fit --example noise_study -- [SEEDS] [AMPLITUDES_DEG]`
//! (defaults: 50 seeds; 0.5,1,2,4,8).

use dec_fit::{fit, synthetic, Dataset, FitOptions, Parameter, PrtsSequence, PrtsShape};
use dec_model::Params;

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(50);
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
    let free = vec![
        Parameter::Kp,
        Parameter::Kd,
        Parameter::Delay,
        Parameter::DeadBand,
        Parameter::LeakRate,
        Parameter::Fraction,
    ];
    let mut bias = vec![0.0; free.len()];
    let mut covered = vec![0usize; free.len()];
    let mut with_interval = vec![0usize; free.len()];
    let mut flagged = 0usize;
    let mut z_squares = vec![0.0; free.len()];
    for seed in 0..seeds {
        let file =
            synthetic::noisy_frf(&truth, &shape, &amplitudes, 5, 0.8, seed).expect("synthetic FRF");
        let data = Dataset::from_files(&[("study".to_string(), file)]).expect("valid");
        let mut options = FitOptions::new(free.clone());
        if std::env::var("NOW").is_ok() {
            options.weighting = dec_fit::Weighting::None;
        }
        let report = fit(&data, &truth, &options).expect("fit");
        if !report.warnings.is_empty() {
            flagged += 1;
            if std::env::var("VERBOSE").is_ok() {
                eprintln!("seed {seed}: {:?}", report.warnings);
            }
        }
        for (i, p) in report.parameters.iter().enumerate() {
            let want = p.name.get(&truth).expect("present");
            if let Some(se) = p.standard_error {
                z_squares[i] += ((p.value - want) / se).powi(2) / seeds as f64;
            }
        }
        for (i, p) in report.parameters.iter().enumerate() {
            let want = p.name.get(&truth).expect("present");
            bias[i] += (p.value - want) / want / seeds as f64;
            if let Some([lo, hi]) = p.ci95 {
                with_interval[i] += 1;
                if lo <= want && want <= hi {
                    covered[i] += 1;
                }
            }
        }
    }
    println!(
        "{seeds} seeds, {} amplitudes, coherence 0.8, 5 cycles; fits with a warning: {flagged}",
        amplitudes.len()
    );
    println!("| parameter | truth | mean relative bias | 95% interval covers the truth | mean ((estimate − truth)/standard error)² |");
    println!("|---|---|---|---|---|");
    for (i, p) in free.iter().enumerate() {
        println!(
            "| {} | {} | {:+.2}% | {}/{} ({:.0}%) | {:.2} |",
            p.name(),
            p.get(&truth).expect("present"),
            100.0 * bias[i],
            covered[i],
            with_interval[i],
            100.0 * covered[i] as f64 / with_interval[i].max(1) as f64,
            z_squares[i]
        );
    }
}
