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
