//! The chain fit's verdicts against data whose generating parameters are known: noise-free
//! data are recovered and confirmed; seeded noisy data (measured-route noise with coherence
//! and cycles) give estimates near the truth; a combination the data cannot determine, or a
//! model that cannot describe the data, is never reported as confirmed.

use dec_model::chain::ChainParams;
use num_complex::Complex64;

use super::model::{ChainFrf, ChainOutput};
use super::parameter::parse_chain_free;
use super::{fit_chain, ChainDataset, ChainFitReport};
use crate::frf_data::{Dataset, FrfFile};
use crate::frf_model::FrfModel;
use crate::search::GlobalOptimum;
use crate::stimulus::{PrtsSequence, PrtsShape};
use crate::{synthetic, FitOptions, Weighting};

/// The two-link preset with a linear hip (its upper dead band 0): the chain fit's model is
/// then exact for it.
fn truth() -> ChainParams {
    let mut p: ChainParams =
        serde_json::from_str(include_str!("../../../../params/two-link.json")).expect("preset");
    p.joints[1].sensory.dead_band = 0.0;
    p
}

fn shape() -> PrtsShape {
    PrtsShape {
        sequence: PrtsSequence::Prts80,
        state_duration: 0.25,
    }
}

const OUTPUTS: [ChainOutput; 2] = [ChainOutput::Segment(0), ChainOutput::Segment(1)];

/// The response of `output` of `params` at PRTS speed v and frequency ω (the fit's own
/// resolvent route; the CLI tests check it against dec-sim's).
fn response(params: &ChainParams, output: ChainOutput) -> impl Fn(f64, f64) -> Option<Complex64> {
    let model = ChainFrf::new(params.clone(), Vec::new(), Vec::new(), vec![output]);
    let point = model.point(&[]);
    move |v, w| {
        let h = model.response(&point, 0, v, Complex64::new(0.0, w));
        h.is_finite().then_some(h)
    }
}

/// A response of (v, ω).
type Response<'a> = &'a dyn Fn(f64, f64) -> Option<Complex64>;

/// One dataset entry per amplitude and output, from `make(response, output index)`.
fn dataset(params: &ChainParams, make: &dyn Fn(Response<'_>, u64) -> FrfFile) -> ChainDataset {
    let mut pieces = Vec::new();
    let mut outputs = Vec::new();
    let mut names = Vec::new();
    for (k, output) in OUTPUTS.iter().enumerate() {
        let file = make(&response(params, *output), k as u64);
        for (i, amplitude) in file.amplitudes.iter().enumerate() {
            let mut one = file.clone();
            one.amplitudes = vec![amplitude.clone()];
            pieces.push((format!("output {k} amplitude {i}"), one));
            outputs.push(*output);
            names.push(["legs", "trunk"][k].to_string());
        }
    }
    ChainDataset {
        data: Dataset::from_files(&pieces).expect("dataset"),
        outputs,
        names,
    }
}

fn exact(params: &ChainParams) -> ChainDataset {
    let pps = [1f64.to_radians(), 4f64.to_radians()];
    let theta = params.joints[0].sensory.dead_band;
    dataset(params, &|r, _| {
        synthetic::binned_frf(&shape(), &pps, r, &|v| {
            Some(if v > theta { 1.0 - theta / v } else { 0.0 })
        })
        .expect("FRF")
    })
}

fn noisy(params: &ChainParams, seed: u64) -> ChainDataset {
    let pps = [1f64.to_radians(), 4f64.to_radians()];
    dataset(params, &|r, k| {
        synthetic::noisy(&shape(), &pps, r, 20, 0.9, seed * 16 + k).expect("FRF")
    })
}

fn start(scale_kp: f64, scale_kd: f64) -> ChainParams {
    let mut p = truth();
    for j in &mut p.joints {
        j.controller.kp *= scale_kp;
        j.controller.kd *= scale_kd;
    }
    p
}

fn run(
    data: &ChainDataset,
    start: &ChainParams,
    free: &str,
    weighting: Weighting,
) -> ChainFitReport {
    let mut options = FitOptions::new(parse_chain_free(free, start).expect("free"));
    options.weighting = weighting;
    options.starts = 8;
    options.confirmations = 4;
    fit_chain(data, start, &options).expect("fit")
}

fn gains(p: &ChainParams) -> [f64; 4] {
    [
        p.joints[0].controller.kp,
        p.joints[1].controller.kp,
        p.joints[0].controller.kd,
        p.joints[1].controller.kd,
    ]
}

#[test]
fn noise_free_data_are_recovered_and_confirmed() {
    let truth = truth();
    let report = run(&exact(&truth), &start(0.75, 0.8), "kp,kd", Weighting::None);
    let want = gains(&truth);
    for (p, t) in report.fit.parameters.iter().zip(want) {
        assert!(
            (p.value - t).abs() <= 1e-8 * t.abs(),
            "{}: {} vs {t}",
            p.name.label(),
            p.value
        );
    }
    assert_eq!(
        report.fit.global_optimum,
        GlobalOptimum::Confirmed,
        "{:?}",
        report.fit.not_confirmed_reasons
    );
    assert!(report.fit.not_confirmed_reasons.is_empty());
    assert!(report.identifiable);
}

/// The report's case: the hip's K_p alone free while the other gains stay 25 % and 20 %
/// off. No K_p of the hip describes the data; the starts agree on a minimum whose cost is
/// far above the data's (zero) noise, and it must not be called confirmed.
#[test]
fn a_minimum_that_does_not_fit_is_not_confirmed() {
    let report = run(
        &exact(&truth()),
        &start(0.75, 0.8),
        "kp[hip]",
        Weighting::None,
    );
    assert_eq!(report.fit.global_optimum, GlobalOptimum::NotConfirmed);
    assert!(
        report
            .fit
            .not_confirmed_reasons
            .iter()
            .any(|r| r.contains("does not describe the data")),
        "{:?}",
        report.fit.not_confirmed_reasons
    );
    assert!(report.fit.parameters.iter().all(|p| p.ci95_flag.is_some()));
}

/// Only the legs' output at one amplitude with τ, K_p and K_d of the ankle and both
/// fractions free, from 3 bins: the data cannot determine every combination (6 residuals for
/// 5 parameters trade off), and the report refuses to be confident: not identifiable, not
/// confirmed, no interval or standard error, the flat combination named.
#[test]
fn a_combination_the_data_cannot_determine_gets_no_confident_values() {
    let truth = truth();
    let mut data = exact(&truth);
    // Keep the first entry (legs, 1°) and its first 2 bins: 4 residuals, 5 parameters.
    data.data.amplitudes.truncate(1);
    data.data.amplitudes[0].bins.truncate(2);
    data.outputs.truncate(1);
    data.names.truncate(1);
    let report = run(
        &data,
        &start(0.9, 0.9),
        "kp,kd,fraction[ankle]",
        Weighting::None,
    );
    assert!(!report.identifiable);
    assert!(report.fit.flat_direction);
    assert_eq!(report.fit.global_optimum, GlobalOptimum::NotConfirmed);
    for p in &report.fit.parameters {
        assert!(p.ci95.is_none() && p.standard_error.is_none(), "{p:?}");
    }
    assert!(
        report
            .fit
            .warnings
            .iter()
            .any(|w| w.contains("flat direction: the data do not determine")),
        "{:?}",
        report.fit.warnings
    );
    assert!(report
        .fit
        .not_confirmed_reasons
        .iter()
        .any(|r| r.contains("flat direction")));
}

/// Seeded measured-route noise (20 cycles, coherence about 0.9). The law: a confirmed fit
/// lies within 5 standard errors of the generating gains and its 95% intervals cover them
/// in most cases; a fit that is not confirmed says why. With 8 starts and 4 confirmations
/// some seeds' starts agree on a local minimum far above the noise (the old rule called it
/// confirmed): it must be reported as not confirmed.
#[test]
fn noisy_data_with_known_truth() {
    let truth = truth();
    let want = gains(&truth);
    let (mut covered, mut total, mut confirmed) = (0, 0, 0);
    let seeds = 4;
    for seed in 0..seeds {
        let report = run(
            &noisy(&truth, seed),
            &start(0.75, 0.8),
            "kp,kd",
            Weighting::Coherence,
        );
        if report.fit.global_optimum != GlobalOptimum::Confirmed {
            assert!(!report.fit.not_confirmed_reasons.is_empty(), "seed {seed}");
            assert!(report.fit.parameters.iter().all(|p| p.ci95_flag.is_some()));
            continue;
        }
        confirmed += 1;
        assert!(report.identifiable, "seed {seed}");
        for (p, t) in report.fit.parameters.iter().zip(want) {
            let se = p.standard_error.expect("a standard error");
            assert!(
                (p.value - t).abs() <= 5.0 * se,
                "seed {seed}, {}: {} vs {t} (se {se})",
                p.name.label(),
                p.value
            );
            let [lo, hi] = p.ci95.expect("an interval");
            total += 1;
            if lo <= t && t <= hi {
                covered += 1;
            }
        }
    }
    assert!(confirmed >= seeds / 2, "confirmed {confirmed} of {seeds}");
    assert!(4 * covered >= 3 * total, "covered {covered} of {total}");
}

/// Seed 2 of [`noisy_data_with_known_truth`]: its first two batches (64 starts) agree on a
/// local minimum of cost about 126 whose chain is unstable, against an expected cost of
/// about 2.4 (the search once stopped there and the fit was not confirmed). The search
/// goes on past an agreement above the noise, finds the minimum at the noise in the next
/// batch and confirms it, within 5 standard errors of the generating gains.
#[test]
fn an_agreement_far_above_the_noise_is_searched_past() {
    let truth = truth();
    let report = run(
        &noisy(&truth, 2),
        &start(0.75, 0.8),
        "kp,kd",
        Weighting::Coherence,
    );
    assert_eq!(
        report.fit.global_optimum,
        GlobalOptimum::Confirmed,
        "{:?}",
        report.fit.not_confirmed_reasons
    );
    assert!(report.fit.starts.count > 64, "{}", report.fit.starts.count);
    assert!(report.fit.cost < 2.4, "{}", report.fit.cost);
    for (p, t) in report.fit.parameters.iter().zip(gains(&truth)) {
        let se = p.standard_error.expect("a standard error");
        assert!(
            (p.value - t).abs() <= 5.0 * se,
            "{}: {} vs {t}",
            p.name.label(),
            p.value
        );
    }
}
