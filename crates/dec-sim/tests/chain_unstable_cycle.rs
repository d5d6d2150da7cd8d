//! An unstable limit cycle, checked by an independent route. The two-link preset with a
//! softer hip (K_d = −10 N·m·s/rad) at τ = 0.1 s is `locally_stable` (`dec stability`:
//! the inside regime's delay margin 0.1286 s, the outside's 0.0785 s): small sway returns
//! to the upright, large motions grow. Between them lies an unstable cycle, which no
//! simulation settles on; `chain_limit_cycle` finds it from the describing-function seed.
//!
//! The check uses `chain_sim` (its own integrator, history and event location), started
//! from a lean ε of the legs: small ε returns to the upright, large ε grows. Bisection on ε
//! finds the lean on the cycle's stable manifold; the runs from the last bracket shadow the
//! cycle for several periods (their sway and period are the reported cycle's) and then
//! part, the two runs' difference growing by the reported unstable multiplier per period.

use dec_model::chain::ChainParams;
use dec_sim::chain_limit_cycle::{chain_limit_cycle, CycleSeed, LimitCycleOptions, NoCycle};
use dec_sim::chain_sim::ChainSimulation;
use dec_sim::Input;

/// `tests/fixtures/two-link-soft-hip.json`: the preset with K_d = −10 at the hip, τ = 0.1 s.
fn soft_hip() -> ChainParams {
    let p = ChainParams::from_json_str(include_str!(
        "../../../tests/fixtures/two-link-soft-hip.json"
    ))
    .expect("fixture");
    assert_eq!(p.joints[1].controller.kd, -10.0);
    p
}

#[derive(Debug, PartialEq)]
enum Fate {
    Returns,
    Grows,
}

/// A `chain_sim` run from a lean `eps` of the legs: its fate, and at each upward zero
/// crossing of the legs' rate the time and the legs' angle (a minimum, refined by the
/// parabola through the nearest samples).
fn run(p: &ChainParams, eps: f64) -> (Fate, Vec<(f64, f64)>) {
    let dt = 1e-3;
    let mut x0 = vec![0.0; 7];
    x0[0] = eps;
    let input = Input::Zero {};
    let theta = p.joints[1].sensory.dead_band;
    let sim = ChainSimulation::new(p, &input, x0, 0.0, dt, 300_000).expect("run");
    let (mut angle, mut rate) = (Vec::new(), Vec::new());
    let mut fate = None;
    for (j, row) in sim.enumerate() {
        angle.push(row.state[0]);
        rate.push(row.state[2]);
        if row.state[0].abs() > 0.1 {
            fate = Some(Fate::Grows);
            break;
        }
        let window = 10_000;
        if j > 20_000 && j % 1000 == 0 {
            let recent = rate[j - window..]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            if recent < 0.1 * theta {
                fate = Some(Fate::Returns);
                break;
            }
        }
    }
    let fate = fate.expect("the run returned or grew within 300 s");
    let mut minima = Vec::new();
    for j in 2..rate.len() - 1 {
        if rate[j - 1] < 0.0 && rate[j] >= 0.0 {
            let t = ((j - 1) as f64 + rate[j - 1] / (rate[j - 1] - rate[j])) * dt;
            let i = if angle[j - 1] < angle[j] { j - 1 } else { j };
            let (a, b, c) = (angle[i - 1], angle[i], angle[i + 1]);
            let den = a - 2.0 * b + c;
            let min = if den == 0.0 {
                b
            } else {
                b - (c - a) * (c - a) / (8.0 * den)
            };
            minima.push((t, min));
        }
    }
    (fate, minima)
}

#[test]
fn an_unstable_cycle_separates_the_uprights_basin_from_growth() {
    let p = soft_hip();
    let report = chain_limit_cycle(&p, &LimitCycleOptions::default()).expect("report");
    assert!(
        matches!(report.no_cycle, Some(NoCycle::Decays { .. })),
        "{:?}",
        report.no_cycle
    );
    assert_eq!(report.cycles.len(), 1, "{:?}", report.seeds);
    let found = &report.cycles[0];
    assert_eq!(
        found.found_from,
        [CycleSeed::DescribingFunction { prediction: 0 }]
    );
    let cycle = &found.cycle;
    eprintln!(
        "cycle: period {}, sway {:?}, multipliers {:?}",
        cycle.period, cycle.sway, cycle.floquet_multipliers
    );
    assert!(!cycle.stable);
    assert_eq!(cycle.stability, "unstable");
    assert_eq!(cycle.unstable_multipliers, 1);
    assert!(
        cycle.trivial_alignment > 1.0 - 1e-9,
        "{}",
        cycle.trivial_alignment
    );
    let unstable: Vec<_> = cycle
        .floquet_multipliers
        .iter()
        .filter(|m| !m.trivial && m.modulus > 1.0)
        .collect();
    assert_eq!(unstable.len(), 1);
    let mu = unstable[0];
    assert!(mu.im == 0.0, "{mu:?}");
    let trivial = cycle
        .floquet_multipliers
        .iter()
        .find(|m| m.trivial)
        .expect("trivial");
    assert!((trivial.re - 1.0).abs() < 1e-5, "{trivial:?}");
    // Bisection on the lean between a run that returns and one that grows.
    let (mut lo, mut hi) = (2e-3, 1e-2);
    assert_eq!(run(&p, lo).0, Fate::Returns);
    assert_eq!(run(&p, hi).0, Fate::Grows);
    while hi - lo > 1e-12 * hi {
        let mid = 0.5 * (lo + hi);
        match run(&p, mid).0 {
            Fate::Returns => lo = mid,
            Fate::Grows => hi = mid,
        }
    }
    let (_, below) = run(&p, lo);
    let (_, above) = run(&p, hi);
    let amplitude = cycle.sway[0].amplitude;
    let gap: Vec<f64> = below
        .iter()
        .zip(&above)
        .map(|(a, b)| (a.1 - b.1).abs())
        .collect();
    for k in 1..gap.len() {
        eprintln!(
            "cycle {k}: period {:.9} sway {:.9e} gap {:.3e}",
            below[k].0 - below[k - 1].0,
            -below[k].1,
            gap[k]
        );
    }
    // The cycles on which the two runs still agree to 1e-6 of the sway approach the cycle
    // along its stable manifold, the distance shrinking by the largest stable multiplier
    // per period: their last three give the limit by Aitken's Δ² extrapolation.
    let close: Vec<usize> = (1..gap.len())
        .filter(|&k| gap[k] < 1e-6 * amplitude)
        .collect();
    assert!(close.len() >= 5, "{gap:?}");
    let last = *close.last().unwrap();
    let periods: Vec<f64> = (last - 2..=last)
        .map(|k| below[k].0 - below[k - 1].0)
        .collect();
    let sways: Vec<f64> = (last - 2..=last).map(|k| -below[k].1).collect();
    let aitken = |s: &[f64]| {
        let (d1, d2) = (s[1] - s[0], s[2] - s[1]);
        (s[2] - d2 * d2 / (d2 - d1), d2 / d1)
    };
    let (period, period_ratio) = aitken(&periods);
    let (sway, sway_ratio) = aitken(&sways);
    let stable = cycle
        .floquet_multipliers
        .iter()
        .filter(|m| !m.trivial && m.modulus < 1.0)
        .map(|m| m.modulus)
        .fold(0.0, f64::max);
    eprintln!(
        "simulation: period {period} sway {sway}, approach per period {period_ratio} and \
         {sway_ratio} against {stable}"
    );
    assert!(
        (period - cycle.period).abs() < 1e-6 * cycle.period,
        "{period} against {}",
        cycle.period
    );
    assert!(
        (sway - amplitude).abs() < 1e-5 * amplitude,
        "{sway} against {amplitude}"
    );
    for r in [period_ratio, sway_ratio] {
        assert!((r - stable).abs() < 0.02 * stable, "{r} against {stable}");
    }
    // The runs part at the unstable multiplier's rate.
    let rates: Vec<f64> = (1..gap.len())
        .filter(|&k| gap[k - 1] > 1e-9 * amplitude && gap[k] < 1e-4 * amplitude)
        .map(|k| gap[k] / gap[k - 1])
        .collect();
    eprintln!("growth per period {rates:?} against {}", mu.re);
    assert!(rates.len() >= 3, "{gap:?}");
    for r in &rates {
        assert!((r - mu.re).abs() < 5e-3 * mu.re, "{r} against {}", mu.re);
    }
}
