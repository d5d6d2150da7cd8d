//! The Lemma 1 counterexample in the time domain: K_d^a = -39 N·m·s/rad with the paper's
//! other parameters satisfies (ineq1)-(ineq3), yet its free response grows.

use dec_model::Model;
use dec_sim::{Input, Scenario};
use dec_stability::analyse;

use crate::claim::{failure, sig, Claim, Verdict};
use crate::conditions::{simulate, Run};
use crate::error::ReproduceError;
use crate::stability_claims::{counterexample_params, eig_list};

/// Length of the free-response run, s: long enough for e^{0.00224 t} to show (×3.8).
pub const DURATION: f64 = 600.0;
/// Output step of the run, s.
pub const STEP: f64 = 0.01;
/// Initial lean, rad (with α̂_BS = α_BS, so the tilt estimate starts and stays at zero).
pub const INITIAL_LEAN: f64 = 0.01;

/// The free-response scenario of the counterexample figure (written out as
/// `counterexample-scenario.json` for `dec simulate --scenario`).
pub fn scenario() -> Scenario {
    Scenario {
        x0: [INITIAL_LEAN, 0.0, INITIAL_LEAN, 0.0],
        input: Input::Zero {},
        t_end: DURATION,
        dt: STEP,
        noise: None,
    }
}

/// The counterexample model and its free response from a small lean.
pub fn free_response() -> Result<(Model, Run), ReproduceError> {
    let model = Model::new(counterexample_params()).map_err(failure)?;
    let run = simulate(&model, &scenario())?;
    Ok((model, run))
}

/// Local maxima of α_BS, each refined by the vertex of the parabola through the sample
/// and its two neighbours: (time, value).
fn maxima(run: &Run) -> Vec<(f64, f64)> {
    let sway = run.component(0);
    let mut out = Vec::new();
    for i in 1..sway.len().saturating_sub(1) {
        let (l, c, r) = (sway[i - 1], sway[i], sway[i + 1]);
        if c > l && c >= r && c > 0.0 {
            let curvature = l - 2.0 * c + r;
            let offset = 0.5 * (l - r) / curvature;
            let dt = run.time[i + 1] - run.time[i];
            out.push((run.time[i] + offset * dt, c - 0.25 * (l - r) * offset));
        }
    }
    out
}

/// The claim that gains chosen by Lemma 1 give a bounded free response, checked by
/// simulating the counterexample.
pub fn claim(model: &Model, run: &Run) -> Result<Claim, ReproduceError> {
    let report = analyse(model).map_err(failure)?;
    let growing = report
        .eigenvalues
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let frequency = report
        .eigenvalues
        .iter()
        .map(|e| e.im.abs())
        .fold(0.0, f64::max);
    let peaks = maxima(run);
    let (first, last) = match (peaks.first(), peaks.last()) {
        (Some(f), Some(l)) if peaks.len() >= 2 => (*f, *l),
        _ => return Err(failure("the counterexample run has fewer than two maxima")),
    };
    let rate = (last.1 / first.1).ln() / (last.0 - first.0);
    let period = (last.0 - first.0) / (peaks.len() - 1) as f64;
    let lemma1 = report.lemma1.all_hold;
    Ok(Claim::new(
        "lemma1_counterexample_simulated",
        "Gains satisfying Lemma 1 keep the free response bounded",
        "system.tex, Lemma 1 and Theorem 1",
        "Gains satisfying (ineq1)-(ineq3) give a Lyapunov-stable system, so the free response stays bounded.",
        "dec stability --params tests/fixtures/lemma1-counterexample.json; dec simulate --params tests/fixtures/lemma1-counterexample.json --scenario docs/reproduction/counterexample-scenario.json",
        format!(
            "K_d^a = -39: (ineq1)-(ineq3) {}; eigenvalues {}. Simulated from α_BS = α̂_BS = {} rad \
             for {} s: {} maxima of α_BS, {} s apart (2π/Im λ = {} s), growing from {} rad at t = {} s \
             to {} rad at t = {} s, a rate of {} 1/s against Re λ = {} 1/s.",
            if lemma1 { "all hold" } else { "do not all hold" },
            eig_list(&report),
            sig(INITIAL_LEAN),
            sig(DURATION),
            peaks.len(),
            sig(period),
            sig(std::f64::consts::TAU / frequency),
            sig(first.1),
            sig(first.0),
            sig(last.1),
            sig(last.0),
            sig(rate),
            sig(growing)
        ),
        if lemma1 && growing > 0.0 && rate > 0.0 && (rate / growing - 1.0).abs() < 0.01 {
            Verdict::Fails
        } else {
            Verdict::Holds
        },
    ))
}
