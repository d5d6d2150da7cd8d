//! The noise study of docs/fitting.md: synthetic measured FRFs (prts80, 5 amplitudes
//! 0.5-8 deg, 5 cycles averaged, sway noise for an expected coherence of 0.8) from known
//! parameters over many seeds, each fit started from a random point within the bounds
//! (not from the truth); for each free parameter the mean relative bias and how often its
//! 95% interval covers the truth (an interval open at a bound does not count as covering),
//! and the share of fits whose optimum was confirmed as global.
//!
//! `cargo run --release -p dec-fit --example noise_study -- [SEEDS] [AMPLITUDES_DEG]
//! [coherence|none] [verbose]` (defaults: 50 seeds; 0.5,1,2,4,8; coherence weighting).

mod common;

use dec_fit::{fit, synthetic, Dataset, FitOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(50);
    let amplitudes = common::amplitudes(args.next());
    // Third argument `none`: unweighted cost; fourth `verbose`: print each fit's warnings.
    let weighting = match args.next().as_deref() {
        Some("none") => dec_fit::Weighting::None,
        _ => dec_fit::Weighting::Coherence,
    };
    let verbose = args.next().as_deref() == Some("verbose");
    let truth = common::truth();
    let shape = common::SHAPE;
    let free = common::FREE.to_vec();
    let mut bias = vec![0.0; free.len()];
    let mut covered = vec![0usize; free.len()];
    let mut with_interval = vec![0usize; free.len()];
    let mut flagged = 0usize;
    let mut confirmed = 0usize;
    let mut open = vec![0usize; free.len()];
    let mut starts_run = 0usize;
    let mut z_squares = vec![0.0; free.len()];
    for seed in 0..seeds {
        let file =
            synthetic::noisy_frf(&truth, &shape, &amplitudes, 5, 0.8, seed).expect("synthetic FRF");
        let data = Dataset::from_files(&[("study".to_string(), file)]).expect("valid");
        let mut options = FitOptions::new(free.clone());
        options.weighting = weighting;
        let start = common::random_start(&truth, &free, 1_000_000 + seed);
        let report = fit(&data, &start, &options).expect("fit");
        starts_run += report.starts.count;
        if report.global_optimum == dec_fit::GlobalOptimum::Confirmed {
            confirmed += 1;
        }
        if !report.warnings.is_empty() {
            flagged += 1;
            if verbose {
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
                if p.open_at.is_some() {
                    open[i] += 1;
                } else if lo <= want && want <= hi {
                    covered[i] += 1;
                }
            }
        }
    }
    println!(
        "{seeds} seeds, {} amplitudes, coherence 0.8, 5 cycles; fits with a warning: {flagged}; global optimum confirmed: {confirmed}/{seeds}; mean starts {:.0}",
        amplitudes.len(),
        starts_run as f64 / seeds as f64
    );
    println!("| parameter | truth | mean relative bias | 95% interval covers the truth | open intervals | mean ((estimate − truth)/standard error)² |");
    println!("|---|---|---|---|---|---|");
    for (i, p) in free.iter().enumerate() {
        println!(
            "| {} | {} | {:+.2}% | {}/{} ({:.0}%) | {} | {:.2} |",
            p.name(),
            p.get(&truth).expect("present"),
            100.0 * bias[i],
            covered[i],
            seeds,
            100.0 * covered[i] as f64 / seeds as f64,
            open[i],
            z_squares[i]
        );
    }
}
