//! The chain's noise study (`dec_sim::chain_noise`) against independent routes:
//! - one segment: the single link's own study (`NoiseStudy`, a different model, step and
//!   code), the same seed, with and without the delay, at θ = 0 and θ > 0: every statistic
//!   to 1e-9 relative;
//! - two segments without dead bands or delay (a linear chain): the Lyapunov prediction
//!   against the integral of the predicted PSD (the resolvent, a frequency-domain route),
//!   and the Monte Carlo statistics against the prediction within four standard errors.

mod support;

use dec_sim::chain_noise::{ChainNoiseReport, ChainNoiseStudy, OutputStatistics};
use dec_sim::chain_sim::ChainInitialState;
use dec_sim::noise::{
    DeadBandStatistics, NoiseError, NoiseSpec, NoiseStudy, OrnsteinUhlenbeck, Spectrum,
};
use dec_sim::Input;

fn noise(seed: u64) -> NoiseSpec {
    NoiseSpec {
        vestibular: Some(OrnsteinUhlenbeck {
            sd: 0.0124,
            correlation_time: 0.1,
        }),
        motor: Some(OrnsteinUhlenbeck {
            sd: 1.5,
            correlation_time: 0.2,
        }),
        seed,
    }
}

fn chain_study(
    noise: NoiseSpec,
    runs: u64,
    duration: f64,
    dt: f64,
    dead_bands: Option<Vec<f64>>,
) -> ChainNoiseStudy {
    ChainNoiseStudy {
        x0: ChainInitialState::default(),
        input: Input::Zero {},
        noise,
        runs,
        duration,
        burn_in: 1.0,
        dt,
        dead_bands,
        spectrum: Spectrum {
            segment_duration: 10.0,
            max_frequency: 5.0,
        },
    }
}

fn close(a: f64, b: f64, what: &str) {
    let scale = a.abs().max(b.abs()).max(1e-300);
    assert!(
        (a - b).abs() <= 1e-9 * scale,
        "{what}: chain {a} against single link {b}"
    );
}

fn same_statistics(chain: &OutputStatistics, single: &DeadBandStatistics, what: &str) {
    let pairs = [
        (&chain.sway.mean_sway, &single.sway.mean_sway, "mean"),
        (
            &chain.sway.mean_square_sway,
            &single.sway.mean_square_sway,
            "mean square",
        ),
        (
            &chain.sway.mean_abs_sway_velocity,
            &single.sway.mean_abs_sway_velocity,
            "mean |rate|",
        ),
        (
            &chain.sway.sway_path_per_second,
            &single.sway.sway_path_per_second,
            "path",
        ),
    ];
    for (c, s, name) in pairs {
        close(c.mean, s.mean, &format!("{what} {name}"));
        close(
            c.standard_error.unwrap(),
            s.standard_error.unwrap(),
            &format!("{what} {name} se"),
        );
    }
    assert_eq!(chain.sway.psd.mean.len(), single.sway.psd.mean.len());
    for (j, (c, s)) in chain
        .sway
        .psd
        .mean
        .iter()
        .zip(&single.sway.psd.mean)
        .enumerate()
    {
        close(*c, *s, &format!("{what} psd[{j}]"));
    }
    match (&chain.prediction, &single.prediction) {
        (Some(c), Some(s)) => {
            close(
                c.mean_square_sway,
                s.mean_square_sway,
                "predicted mean square",
            );
            close(
                c.mean_abs_sway_velocity,
                s.mean_abs_sway_velocity,
                "predicted mean |rate|",
            );
            let (cp, sp) = (chain.predicted_psd.as_ref(), single.predicted_psd.as_ref());
            for (c, s) in cp.unwrap().iter().zip(sp.unwrap()) {
                close(*c, *s, "predicted psd");
            }
        }
        (None, None) => {}
        _ => panic!("{what}: one route predicts and the other does not"),
    }
}

/// N = 1: the chain's study is the single link's, run by run, for every setting.
#[test]
fn one_segment_is_the_single_link() {
    for delay in [0.0, 0.1] {
        let (model, chain) = support::one_segment_pair(delay);
        let dead_bands = vec![0.0, 0.0028];
        let study = chain_study(noise(11), 3, 8.0, 0.002, Some(dead_bands.clone()));
        let report = study.run(&chain).expect("chain study");
        let single = NoiseStudy {
            x0: [0.0; 4],
            input: Input::Zero {},
            noise: study.noise.clone(),
            runs: study.runs,
            duration: study.duration,
            burn_in: study.burn_in,
            dt: study.dt,
            dead_bands,
            spectrum: study.spectrum,
        }
        .run(model.params())
        .expect("single-link study");
        assert_eq!(report.frequencies, single.frequencies);
        assert_eq!(report.results.len(), 2);
        for (c, s) in report.results.iter().zip(&single.results) {
            assert_eq!(c.dead_bands, vec![s.dead_band]);
            let names: Vec<&str> = c.outputs.0.iter().map(|(n, _)| n.as_str()).collect();
            assert_eq!(names, ["body", "com"]);
            for (name, stats) in &c.outputs.0 {
                same_statistics(
                    stats,
                    s,
                    &format!("τ = {delay}, θ = {}, {name}", s.dead_band),
                );
            }
            if let Some(p) = &s.prediction {
                close(c.describing_gains[0], p.describing_gain, "describing gain");
            }
        }
    }
}

fn integral_of_psd(frequencies: &[f64], psd: &[f64]) -> f64 {
    // [0, f_1] at the first value (the PSD is flat there), then trapezoids.
    let mut total = frequencies[0] * psd[0];
    for j in 1..frequencies.len() {
        total += 0.5 * (psd[j] + psd[j - 1]) * (frequencies[j] - frequencies[j - 1]);
    }
    total
}

fn linear_two_link_report(runs: u64, duration: f64, max_frequency: f64) -> ChainNoiseReport {
    let params = support::linear(support::two_link().with_delay(0.0).unwrap());
    let mut study = chain_study(noise(5), runs, duration, 0.002, None);
    study.burn_in = 0.0;
    study.spectrum = Spectrum {
        segment_duration: duration,
        max_frequency,
    };
    study.run(&params).expect("linear two-link study")
}

/// The Lyapunov variance of each output against ∫ S(f) df of its predicted PSD (the
/// resolvent at each frequency): two routes to the same second moment. The chain has a
/// slow mode (its PSD still rises below 0.005 Hz), so the spectrum is taken on a 1048 s
/// segment (f_1 ≈ 0.001 Hz) up to 40 Hz; what [0, f_1] and the trapezoids miss is below
/// 1e-3 of the variance.
#[test]
fn linear_chain_prediction_integrates_its_spectrum() {
    let report = linear_two_link_report(1, 1600.0, 40.0);
    let setting = &report.results[0];
    assert_eq!(setting.describing_gains, vec![1.0, 1.0]);
    for (name, stats) in &setting.outputs.0 {
        let prediction = stats
            .prediction
            .as_ref()
            .expect("quiet stance: a prediction");
        let psd = stats.predicted_psd.as_ref().expect("its PSD");
        let integral = integral_of_psd(&report.frequencies, psd);
        let relative = (integral - prediction.mean_square_sway).abs() / prediction.mean_square_sway;
        assert!(
            relative < 1e-3,
            "{name}: ∫PSD {integral} against Lyapunov {}",
            prediction.mean_square_sway
        );
    }
}

/// Runs drawn from the stationary start keep the predicted statistics (within four
/// standard errors of the Monte Carlo mean over runs).
#[test]
fn linear_chain_monte_carlo_matches_the_prediction() {
    let report = linear_two_link_report(24, 40.0, 5.0);
    for (name, stats) in &report.results[0].outputs.0 {
        let prediction = stats.prediction.as_ref().expect("a prediction");
        for (estimate, predicted, what) in [
            (
                &stats.sway.mean_square_sway,
                prediction.mean_square_sway,
                "mean square",
            ),
            (
                &stats.sway.mean_abs_sway_velocity,
                prediction.mean_abs_sway_velocity,
                "mean |rate|",
            ),
        ] {
            let se = estimate.standard_error.unwrap();
            assert!(
                (estimate.mean - predicted).abs() <= 4.0 * se,
                "{name} {what}: Monte Carlo {} ± {se} against predicted {predicted}",
                estimate.mean
            );
        }
    }
}

#[test]
fn refusals_name_what_is_wrong() {
    let params = support::two_link().with_delay(0.001).unwrap();
    // A delay below the grid step cannot be read from the grid history.
    let study = chain_study(noise(1), 1, 2.0, 0.002, None);
    assert!(matches!(
        study.run(&params),
        Err(NoiseError::DelayBelowStep { .. })
    ));
    let mut study = chain_study(noise(1), 1, 2.0, 0.002, None);
    study.x0.phi = vec![0.0];
    let message = study.run(&params).unwrap_err().to_string();
    assert!(message.contains("x0.phi"), "{message}");
    let study = chain_study(noise(1), 0, 2.0, 0.002, None);
    assert!(matches!(study.run(&params), Err(NoiseError::NoRuns)));
}
