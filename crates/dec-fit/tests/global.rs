//! The global search: a fit either finds the global optimum or says it did not.
//!
//! The workflow: a subject made with `dec design --delay 0.15 --fastest` (the human
//! preset with the triple-root gains at τ = 0.15 s), PRTS trials at 1, 2 and 4 deg
//! peak-to-peak with sway noise (coherence about 0.8, 5 cycles), and a fit of six
//! parameters from the human preset (τ = 0) with the defaults. With a fixed 32 starts the
//! lowest cost among the starts was a local optimum away from the truth for every noise
//! seed here, reported with intervals as if it were the global one.

use dec_fit::{
    fit, synthetic, Dataset, FitOptions, GlobalOptimum, Parameter, PrtsSequence, PrtsShape,
    CONFIRMATION_RELATIVE, NOT_CONFIRMED_FLAG,
};
use dec_model::Params;

/// `dec design --delay 0.15 --fastest` of the human preset (its `--write-params` file).
fn subject() -> Params {
    let mut p = Params::human();
    p.controller.kp = DESIGN_KP;
    p.controller.kd = DESIGN_KD;
    p.controller.delay = 0.15;
    p
}

const DESIGN_KP: f64 = -520.3;
const DESIGN_KD: f64 = -378.5;

const SHAPE: PrtsShape = PrtsShape {
    sequence: PrtsSequence::Prts80,
    state_duration: 0.25,
};

const FREE: [Parameter; 6] = [
    Parameter::Kp,
    Parameter::Kd,
    Parameter::Delay,
    Parameter::DeadBand,
    Parameter::LeakRate,
    Parameter::Fraction,
];

fn data(seed: u64) -> Dataset {
    let amplitudes: Vec<f64> = [1.0f64, 2.0, 4.0].iter().map(|d| d.to_radians()).collect();
    let file = synthetic::noisy_frf(&subject(), &SHAPE, &amplitudes, 5, 0.8, seed).expect("FRF");
    Dataset::from_files(&[("subject".to_string(), file)]).expect("valid")
}

/// Over 8 noise seeds, the default search never gives a confident wrong answer: when it
/// says "confirmed", its optimum is at least as low as a fit polished from the truth (the
/// optimum of the truth's basin); when its best cost lies above that, it says
/// "not_confirmed", flags every interval and warns. A search cut at the old fixed 32
/// starts obeys the same rule, and for some seeds it does stop above the truth's basin
/// (the workflow's failure, now reported).
#[test]
fn the_default_search_finds_the_optimum_or_says_it_did_not() {
    let start = Params::human();
    let seeds = 8;
    let (mut found, mut confirmed, mut covered, mut short_wrong) = (0, 0, 0, 0);
    for seed in 0..seeds {
        let data = data(100 + seed);
        // A polish from the truth: the optimum of the truth's basin.
        let mut from_truth = FitOptions::new(FREE.to_vec());
        from_truth.starts = 1;
        from_truth.max_starts = 1;
        let polished = fit(&data, &subject(), &from_truth).expect("fit from the truth");
        let truth_basin = polished.local_optima[0].cost;
        let wrong = |cost: f64| cost > truth_basin * (1.0 + CONFIRMATION_RELATIVE) + 1e-12;
        let check = |report: &dec_fit::FitReport| {
            let best = report.local_optima[0].cost;
            if report.global_optimum == GlobalOptimum::Confirmed {
                assert!(report.starts.converged_starts >= 5, "seed {seed}");
                assert!(
                    !wrong(best),
                    "seed {seed}: confirmed at {best}, above the truth's basin {truth_basin}"
                );
                assert!(report.parameters.iter().all(|p| p.ci95_flag.is_none()));
            } else {
                assert!(report
                    .parameters
                    .iter()
                    .all(|p| p.ci95_flag.as_deref() == Some(NOT_CONFIRMED_FLAG)));
                assert!(report.warnings.iter().any(|w| w.contains("not confirmed")));
            }
        };
        let report = fit(&data, &start, &FitOptions::new(FREE.to_vec())).expect("fit");
        check(&report);
        eprintln!(
            "seed {seed}: {:?}, {} of {} starts at the best cost {} (truth's basin {truth_basin}), delay {}",
            report.global_optimum,
            report.starts.converged_starts,
            report.starts.count,
            report.local_optima[0].cost,
            report.parameters[2].value
        );
        if !wrong(report.local_optima[0].cost) {
            found += 1;
            let delay = &report.parameters[2];
            let [lo, hi] = delay.ci95.expect("an interval");
            if lo <= 0.15 && 0.15 <= hi && delay.open_at.is_none() {
                covered += 1;
            }
        }
        if report.global_optimum == GlobalOptimum::Confirmed {
            confirmed += 1;
        }
        let mut short = FitOptions::new(FREE.to_vec());
        short.max_starts = 32;
        let cut = fit(&data, &start, &short).expect("fit");
        check(&cut);
        if wrong(cut.local_optima[0].cost) {
            short_wrong += 1;
        }
    }
    eprintln!(
        "default search: truth's basin found {found}/{seeds}, confirmed {confirmed}/{seeds}, delay covered {covered}; 32 starts wrong in {short_wrong}/{seeds}"
    );
    // The workflow's failure is reproduced: 32 starts are not enough for some seeds.
    assert!(
        short_wrong >= 1,
        "32 starts found the optimum for every seed"
    );
    // Where the truth's basin is found, the delay's interval covers the truth.
    assert!(
        covered + 1 >= found,
        "delay covered in {covered} of {found}"
    );
}

/// Cutting the budget below the confirmations can never confirm.
#[test]
fn a_budget_below_the_confirmations_is_not_confirmed() {
    let data = data(3);
    let mut options = FitOptions::new(vec![Parameter::Kd]);
    options.starts = 3;
    options.max_starts = 3;
    let report = fit(&data, &subject(), &options).expect("fit");
    assert_eq!(report.starts.count, 3);
    assert_eq!(report.global_optimum, GlobalOptimum::NotConfirmed);
    assert!(report.parameters[0].ci95_flag.is_some());
    assert!((1..=3).contains(&report.starts.converged_starts));
    assert!(report.warnings.iter().any(|w| w.contains("not confirmed")));
}

/// The result of a search over several batches does not depend on the number of threads
/// (batches are whole; the stop rule is checked between them).
#[test]
fn the_search_is_deterministic_across_thread_counts() {
    let data = data(5);
    let mut options = FitOptions::new(FREE.to_vec());
    options.max_starts = 256;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| fit(&data, &Params::human(), &options).expect("fit"));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool")
        .install(|| fit(&data, &Params::human(), &options).expect("fit"));
    assert!(one.starts.batches > 1);
    assert_eq!(one, two);
}
