//! Synthetic recovery: FRFs of known parameters (from the state-space route of dec-model)
//! at five amplitudes, 0.5-8 deg peak-to-peak; the fit must return every free parameter to
//! 1e-6 relative from random starts within the bounds.

use dec_fit::{fit, synthetic, Dataset, FitOptions, Parameter, PrtsSequence, PrtsShape, Weighting};
use dec_model::Params;
use rand_chacha::rand_core::{RngCore, SeedableRng};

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

fn amplitudes() -> Vec<f64> {
    [0.5f64, 1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

const FREE: [Parameter; 6] = [
    Parameter::Kp,
    Parameter::Kd,
    Parameter::Delay,
    Parameter::DeadBand,
    Parameter::LeakRate,
    Parameter::Fraction,
];

/// A start file with the free parameters drawn uniformly within their default bounds.
fn random_start(seed: u64) -> Params {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut p = truth();
    for q in FREE {
        let [lo, hi] = q.default_bounds();
        let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        q.set(&mut p, lo + (hi - lo) * (0.05 + 0.9 * u));
    }
    p
}

#[test]
fn noise_free_recovery_of_six_parameters_at_five_amplitudes() {
    let file = synthetic::model_frf(&truth(), &shape(), &amplitudes()).expect("model FRF");
    let data = Dataset::from_files(&[("synthetic".to_string(), file)]).expect("valid");
    assert_eq!(data.bin_count(), 55);
    let truth = truth();
    for seed in [1, 2, 3] {
        let start = random_start(seed);
        let mut options = FitOptions::new(FREE.to_vec());
        options.weighting = Weighting::None;
        // About one Latin-hypercube start in six over the default bounds reaches the
        // global optimum of this six-parameter problem (the rest stop in local minima
        // against a bound): the default 32 starts.
        options.seed = seed;
        let report = fit(&data, &start, &options).expect("fit");
        for p in &report.parameters {
            let want = p.name.get(&truth).expect("present");
            assert!(
                (p.value - want).abs() <= 1e-6 * want.abs(),
                "seed {seed}: {} = {} (truth {want}), report cost {}",
                p.name.name(),
                p.value,
                report.cost
            );
        }
        assert!(report.cost < 1e-20, "cost {}", report.cost);
        assert!(!report.flat_direction);
    }
}

/// Robot-style free set: passive stiffness, damping and the inertia as well as the gains.
#[test]
fn noise_free_recovery_of_body_and_passive_parameters() {
    let mut truth = truth();
    truth.passive.stiffness = 400.0;
    let file = synthetic::model_frf(&truth, &shape(), &amplitudes()).expect("model FRF");
    let data = Dataset::from_files(&[("synthetic".to_string(), file)]).expect("valid");
    let free = vec![
        Parameter::Kp,
        Parameter::Kd,
        Parameter::Delay,
        Parameter::Stiffness,
        Parameter::Damping,
        Parameter::Inertia,
    ];
    let mut start = truth.clone();
    start.controller.kp = -2000.0;
    start.controller.kd = -500.0;
    start.controller.delay = 0.05;
    start.passive.stiffness = 100.0;
    start.passive.damping = 100.0;
    start.body.inertia = 40.0;
    let mut options = FitOptions::new(free);
    options.weighting = Weighting::None;
    options.starts = 8;
    let report = fit(&data, &start, &options).expect("fit");
    for p in &report.parameters {
        let want = p.name.get(&truth).expect("present");
        assert!(
            (p.value - want).abs() <= 1e-6 * want.abs(),
            "{} = {} (truth {want})",
            p.name.name(),
            p.value
        );
    }
}
