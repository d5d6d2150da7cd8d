//! The two-link preset's limit cycle in the band of delays where the upright is unstable
//! but large motions are damped (τ = 0.16 s, between the regimes' delay margins 0.1557 s
//! and 0.1651 s of `dec stability`), against a plain simulation by `chain_sim` (its own
//! integrator, history and event location) from a small lean of the legs.

use dec_model::chain::ChainParams;
use dec_sim::chain_limit_cycle::{chain_limit_cycle, LimitCycleOptions, NoCycle};
use dec_sim::chain_sim::ChainSimulation;
use dec_sim::Input;

fn two_link(delay: f64) -> ChainParams {
    let mut p =
        ChainParams::from_json_str(include_str!("../../../params/two-link.json")).expect("preset");
    p.delay = delay;
    p
}

#[test]
fn simulation_from_a_small_lean_settles_on_the_reported_cycle() {
    let p = two_link(0.16);
    let clock = std::time::Instant::now();
    let report = chain_limit_cycle(&p, &LimitCycleOptions::default()).expect("report");
    eprintln!("limit cycle in {:?}", clock.elapsed());
    let cycle = report
        .cycle
        .clone()
        .unwrap_or_else(|| panic!("no cycle: {:?}", report.no_cycle));
    eprintln!("{}", serde_json::to_string_pretty(&report).unwrap());
    assert!(cycle.stable);
    let trivial: Vec<_> = cycle
        .floquet_multipliers
        .iter()
        .filter(|m| m.trivial)
        .collect();
    assert_eq!(trivial.len(), 1);
    // The discrete map's own trivial multiplier: 1 + 1.3e-6 (the tangent leaves out the
    // motion of the interpolation nodes placed at the events, docs/multilink.md).
    assert!(
        (trivial[0].re - 1.0).abs() < 1e-5 && trivial[0].im.abs() < 1e-9,
        "{trivial:?}"
    );
    assert!(cycle.trivial_residual < 1e-5, "{}", cycle.trivial_residual);
    // The independent run: chain_sim from the same lean, 120 s at 1 ms.
    let dt = 1e-3;
    let mut x0 = vec![0.0; 7];
    x0[0] = 1e-3;
    let input = Input::Zero {};
    let steps = 120_000u64;
    let rows: Vec<_> = ChainSimulation::new(&p, &input, x0, 0.0, dt, steps)
        .expect("run")
        .collect();
    let rate: Vec<f64> = rows.iter().map(|r| r.state[2]).collect();
    let ups: Vec<usize> = (1..rate.len())
        .filter(|&j| rate[j - 1] < 0.0 && rate[j] >= 0.0)
        .collect();
    let at = |j: usize| {
        let (a, b) = (rate[j - 1], rate[j]);
        ((j - 1) as f64 + a / (a - b)) * dt
    };
    let k = ups.len();
    let sim_period = (at(ups[k - 1]) - at(ups[k - 11])) / 10.0;
    let last = &rows[ups[k - 11]..];
    let half = |i: usize| {
        let (lo, hi) = last
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), r| {
                (l.min(r.state[i]), u.max(r.state[i]))
            });
        0.5 * (hi - lo)
    };
    eprintln!(
        "simulation: period {sim_period}, sway {} {}",
        half(0),
        half(1)
    );
    assert!(
        (sim_period - cycle.period).abs() < 1e-5 * cycle.period,
        "{sim_period} against {}",
        cycle.period
    );
    for i in 0..2 {
        let (a, b) = (half(i), cycle.sway[i].amplitude);
        assert!((a - b).abs() < 1e-4 * b, "segment {i}: {a} against {b}");
    }
}

#[test]
fn a_stable_chain_reports_no_cycle() {
    let report = chain_limit_cycle(&two_link(0.15), &LimitCycleOptions::default()).expect("report");
    assert!(report.cycle.is_none());
    assert!(
        matches!(report.no_cycle, Some(NoCycle::Decays { .. })),
        "{:?}",
        report.no_cycle
    );
}

/// Every two-link prediction of the describing function is a root of the chain's linear
/// system at the dead band's gain c = N(a): det(iωI − A0(c) − Σ_d A_d(c) e^{−iωτ_d}) = 0,
/// the system built by `dec_model::chain::build` at c (not the loop the prediction solves).
/// τ = 0.17 s has two predictions, the ends of the compensation range where the system is
/// stable (`dec stability`: 0.4465 and 0.8091), τ = 0.15 s none (stable for every c).
#[test]
fn two_link_predictions_are_roots_of_the_system_at_their_gain() {
    use nalgebra::DMatrix;
    use num_complex::Complex64;
    for (delay, count) in [(0.15, 0), (0.16, 1), (0.17, 2)] {
        let p = two_link(delay);
        let df = dec_sim::chain_limit_cycle::describing_function(&p);
        assert_eq!(df.predictions.len(), count, "τ = {delay}: {df:?}");
        for pred in &df.predictions {
            let c = pred.gain[0];
            let system = dec_model::chain::build::<f64>(&p, c, c);
            let dim = system.dimension();
            let s = Complex64::new(0.0, pred.omega);
            let delta = DMatrix::<Complex64>::from_fn(dim, dim, |r, k| {
                let mut v = Complex64::new(-*system.a0.get(r, k), 0.0);
                for term in &system.delayed {
                    v -= *term.a.get(r, k) * (-s * term.delay).exp();
                }
                if r == k {
                    v += s;
                }
                v
            });
            // |det Δ| at the root against its value 5 % of ω off it (nalgebra's LU).
            let off = delta.clone()
                + DMatrix::<Complex64>::identity(dim, dim) * Complex64::new(0.0, 0.05 * pred.omega);
            let ratio = delta.determinant().norm() / off.determinant().norm();
            eprintln!("τ = {delay}: ω {} c {c}: |det| ratio {ratio:e}", pred.omega);
            assert!(ratio < 1e-12, "τ = {delay}, ω = {}: {ratio:e}", pred.omega);
            let theta = p.joints[1].sensory.dead_band;
            let a = pred.sensed_rate_amplitude[0];
            let r = theta / a;
            let n = 1.0 - std::f64::consts::FRAC_2_PI * (r.asin() + r * (1.0 - r * r).sqrt());
            assert!((n - c).abs() < 1e-12, "{n} {c}");
        }
    }
    let ends: Vec<f64> = dec_sim::chain_limit_cycle::describing_function(&two_link(0.17))
        .predictions
        .iter()
        .map(|p| p.gain[0])
        .collect();
    assert!(
        (ends[0] - 0.8091).abs() < 3e-4 && (ends[1] - 0.4465).abs() < 3e-4,
        "{ends:?}"
    );
}

/// Three links (legs, trunk, head: `tests/fixtures/three-link-head.json`, `locally_unstable`
/// at τ = 0.1 s) with both upper bands opening on the cycle: the describing function over
/// the two bands against the shooting's cycle, which the settling simulation and the
/// prediction's seed both converge to. A describing function keeps only the fundamental, so
/// the agreement is approximate: measured 9e-4 in the period and 0.8 to 1.5 % in the sway and
/// the sensed rates.
#[test]
fn three_link_describing_function_against_the_shooting() {
    let p =
        ChainParams::from_json_str(include_str!("../../../tests/fixtures/three-link-head.json"))
            .expect("fixture");
    let report = chain_limit_cycle(&p, &LimitCycleOptions::default()).expect("report");
    assert_eq!(
        report.describing_function.predictions.len(),
        1,
        "{report:?}"
    );
    let pred = &report.describing_function.predictions[0];
    assert!(pred.gain.iter().all(|g| *g > 0.1), "{:?}", pred.gain);
    assert_eq!(report.cycles.len(), 1, "{:?}", report.seeds);
    let found = &report.cycles[0];
    assert_eq!(found.found_from.len(), 2, "{:?}", found.found_from);
    let cycle = &found.cycle;
    assert!(cycle.stable);
    assert_eq!(cycle.convergence.events_per_cycle, 8);
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    eprintln!(
        "period {} against {}; sway {:?} against {:?}; rates {:?} against {:?}",
        pred.period,
        cycle.period,
        pred.sway,
        cycle.sway,
        pred.sensed_rate_amplitude,
        cycle.sensed_rate_amplitude
    );
    assert!(rel(pred.period, cycle.period) < 2e-3);
    for (a, b) in pred.sway.iter().zip(&cycle.sway) {
        assert!(rel(a.amplitude, b.amplitude) < 0.03, "{a:?} {b:?}");
    }
    for (a, b) in pred
        .sensed_rate_amplitude
        .iter()
        .zip(&cycle.sensed_rate_amplitude)
    {
        assert!(rel(*a, *b) < 0.03, "{a} {b}");
    }
}
