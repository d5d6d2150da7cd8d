//! Identifiability: what the report says when the data cannot pin a parameter down, and
//! that the multi-start does not depend on the number of threads.

use dec_fit::{fit, synthetic, Dataset, FitOptions, Parameter, PrtsSequence, PrtsShape, Weighting};
use dec_model::Params;

fn truth() -> Params {
    let mut p = Params::human();
    p.controller.delay = 0.15;
    p.sensory.leak_rate = 0.3;
    p
}

fn shape() -> PrtsShape {
    PrtsShape {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
    }
}

fn dataset(file: dec_fit::FrfFile) -> Dataset {
    Dataset::from_files(&[("synthetic".to_string(), file)]).expect("valid")
}

/// At one amplitude whose PRTS speed stays inside the dead band (0.3 deg: v = 0.0023 rad/s
/// < θ = 0.0028 rad/s) the FRF does not depend on θ at all: the report must name the flat
/// direction and give no standard errors. θ's profile interval is what the data say: θ is
/// at least the speed v (below it the dead band would open and change the FRF), and
/// anything above up to the bound fits as well, so the interval is [v, upper bound], open
/// at the upper end.
#[test]
fn a_shut_dead_band_is_a_flat_direction() {
    let file = synthetic::model_frf(&truth(), &shape(), &[0.3f64.to_radians()]).expect("FRF");
    let mut options = FitOptions::new(vec![Parameter::Kd, Parameter::DeadBand]);
    options.weighting = Weighting::None;
    options.starts = 4;
    let mut start = truth();
    start.sensory.dead_band = 0.004;
    let report = fit(&dataset(file), &start, &options).expect("fit");
    assert!(report.flat_direction);
    assert_eq!(
        report.weakest_direction.components[0].0,
        Parameter::DeadBand
    );
    assert!(report.parameters.iter().all(|p| p.standard_error.is_none()));
    let theta = &report.parameters[1];
    assert_eq!(theta.open_at, Some(dec_fit::OpenAt::Upper), "{theta:?}");
    let [lo, hi] = theta.ci95.expect("a profile interval");
    let v = synthetic::speed(&shape(), 0.3f64.to_radians());
    assert!(
        (lo - v).abs() < 0.05 * v && hi > 0.05 - 1e-6,
        "{lo} {hi} v {v}"
    );
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("flat direction") && w.contains("dead_band")),
        "{:?}",
        report.warnings
    );
}

/// With one (open) amplitude θ enters only through c(v) = 1 − θ/v, which trades off with
/// the other loop parameters: over noisy seeds the report's θ interval is several times
/// wider than with five amplitudes, and covers the truth (no confident wrong value).
#[test]
fn one_amplitude_gives_wide_honest_intervals_for_the_dead_band() {
    let free = vec![
        Parameter::Kp,
        Parameter::Kd,
        Parameter::Delay,
        Parameter::DeadBand,
    ];
    let five: Vec<f64> = [0.5f64, 1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let one = [2f64.to_radians()];
    let truth = truth();
    let theta = truth.sensory.dead_band;
    let mut options = FitOptions::new(free);
    options.starts = 16;
    let mut ratios = Vec::new();
    for seed in 0..4 {
        let relative_se = |amplitudes: &[f64]| {
            let file =
                synthetic::noisy_frf(&truth, &shape(), amplitudes, 5, 0.8, seed).expect("FRF");
            let report = fit(&dataset(file), &truth, &options).expect("fit");
            let p = &report.parameters[3];
            assert_eq!(p.name, Parameter::DeadBand);
            let [lo, hi] = p.ci95.expect("an interval");
            (
                p.standard_error.expect("defined") / theta,
                lo <= theta && theta <= hi,
            )
        };
        let (se_one, covered_one) = relative_se(&one);
        let (se_five, _) = relative_se(&five);
        assert!(covered_one, "seed {seed}: one-amplitude interval misses θ");
        ratios.push(se_one / se_five);
    }
    assert!(
        ratios.iter().all(|&r| r > 2.0),
        "one-amplitude / five-amplitude standard error of θ: {ratios:?}"
    );
}

/// The same seed gives the same report on one thread and on two (starts are drawn
/// serially and the best is chosen by cost, then index).
#[test]
fn the_fit_does_not_depend_on_the_thread_count() {
    let file = synthetic::noisy_frf(
        &truth(),
        &shape(),
        &[1f64.to_radians(), 4f64.to_radians()],
        5,
        0.8,
        3,
    )
    .expect("FRF");
    let data = dataset(file);
    let mut options = FitOptions::new(vec![Parameter::Kp, Parameter::Kd, Parameter::Delay]);
    options.starts = 12;
    options.seed = 99;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| fit(&data, &truth(), &options).expect("fit"))
    };
    assert_eq!(run(1), run(2));
}
