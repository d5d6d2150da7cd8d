//! The verdict-only counts and the cost caps against the full, uncapped counts: a lower
//! bound never above the full count and the same verdict, a capped count `undecided` with
//! the cap named and never contradicting the uncapped verdict.

use dec_model::cancel::Cancel;
use dec_model::chain::{Chain, ChainParams};

use super::{
    decide, decide_with, scan_chain_region, scan_chain_region_with, ChainRegionOptions,
    ChainVerdict, DecideOptions, RegimeVerdict,
};
use crate::delay_system::{
    certified_count, certified_verdict_count, CountFailure, CountLimits, DelaySystem, PieceBudget,
};
use crate::GridAxis;

fn two_link_with_hip(kp: f64, kd: f64) -> Chain {
    let mut p = ChainParams::two_link();
    let hip = p.joint_index("hip").unwrap();
    p.joints[hip].controller.kp = kp;
    p.joints[hip].controller.kd = kd;
    Chain::new(p).unwrap()
}

/// At large gains the verdict-only count stops at a lower bound (marked so) with far fewer
/// pieces than the full count, which it never exceeds; at the preset's gains (R small, or
/// no root) it is the full count itself.
#[test]
fn verdict_count_is_a_lower_bound_of_the_full_count() {
    let mut lower_bounds = 0;
    for (kp, kd) in [
        (-42.0, -23.7),
        (-1e5, -1e3),
        (-1e5, -1e4),
        (-3e4, -2e3),
        (-1e4, 0.0),
    ] {
        for c in [0.0, 1.0] {
            let system = DelaySystem::of_chain(&two_link_with_hip(kp, kd), c).unwrap();
            let (deflated, _) = system.deflate();
            let full = certified_count(&deflated).unwrap();
            let quick = certified_verdict_count(&deflated, CountLimits::default()).unwrap();
            eprintln!(
                "kp {kp} kd {kd} c {c}: full {} in {} pieces, verdict {} (lower {}) in {}",
                full.unstable, full.pieces, quick.unstable, quick.lower_bound, quick.pieces
            );
            if quick.lower_bound {
                lower_bounds += 1;
                assert!(quick.unstable >= 1 && quick.unstable <= full.unstable);
            } else {
                assert_eq!(quick.unstable, full.unstable, "kp {kp} kd {kd} c {c}");
            }
        }
    }
    assert!(lower_bounds >= 4, "{lower_bounds}");
}

/// A count past its cap fails naming the cap, for its own cap and for a shared allowance.
#[test]
fn a_capped_count_names_its_cap() {
    let system = DelaySystem::of_chain(&two_link_with_hip(-1e5, -1e4), 1.0).unwrap();
    let (deflated, modes) = system.deflate();
    let own = CountLimits {
        max_pieces: 50,
        shared: None,
    };
    assert_eq!(
        crate::delay_system::certified_count_within(&deflated, own),
        Err(CountFailure::Budget { pieces: 50 })
    );
    let budget = PieceBudget::new(70);
    let shared = CountLimits {
        max_pieces: 1_000_000,
        shared: Some(&budget),
    };
    let d = decide_with(
        &deflated,
        &modes,
        DecideOptions {
            verdict_only: true,
            limits: shared,
        },
    );
    assert_eq!(d.verdict, RegimeVerdict::Undecided);
    assert!(d.capped);
    assert!(
        d.reason.contains("budget of 70 certified contour pieces"),
        "{}",
        d.reason
    );
    assert_eq!(budget.spent(), 70);
    // Uncapped, the same regime is decided.
    assert_eq!(decide(&deflated, &modes).verdict, RegimeVerdict::Unstable);
}

/// On a small grid reaching large gains: the verdict-only chart has every full chart's
/// verdict, its counts at most the full ones (equal where not marked a lower bound); a
/// chart under a cost cap is `undecided` (the cap named) or agrees with the uncapped one,
/// its pieces within the cap, and the same request gives the same chart.
#[test]
fn capped_and_verdict_only_charts_never_contradict_the_full_chart() {
    let chain = Chain::two_link();
    let axes = || {
        (
            GridAxis::new("kp", -3e4, 0.0, 4).unwrap(),
            GridAxis::new("kd", -3e3, 0.0, 3).unwrap(),
        )
    };
    let (kp, kd) = axes();
    let full = scan_chain_region(&chain, "hip", kp, kd).unwrap();
    assert_eq!(full.summary.undecided_points, 0, "{:?}", full.undecided);
    let quick_options = ChainRegionOptions {
        verdict_only: true,
        ..ChainRegionOptions::default()
    };
    let (kp, kd) = axes();
    let quick =
        scan_chain_region_with(&chain, "hip", kp, kd, &quick_options, &Cancel::never()).unwrap();
    assert_eq!(quick.verdict, full.verdict);
    assert!(quick.counting.pieces < full.counting.pieces);
    let mut marked = 0;
    for (counts, lower, truth) in [
        (
            &quick.inside_unstable_root_count,
            &quick.inside_count_is_lower_bound,
            &full.inside_unstable_root_count,
        ),
        (
            &quick.outside_unstable_root_count,
            &quick.outside_count_is_lower_bound,
            &full.outside_unstable_root_count,
        ),
    ] {
        for i in 0..counts.len() {
            let (q, t) = (counts[i].unwrap(), truth[i].unwrap());
            if lower[i] {
                marked += 1;
                assert!(q >= 1 && q <= t, "cell {i}: {q} vs {t}");
            } else {
                assert_eq!(q, t, "cell {i}");
            }
        }
    }
    assert!(marked > 0);
    assert!(full.inside_count_is_lower_bound.iter().all(|b| !b));
    let mut capped_somewhere = false;
    for max_pieces in [2_000u64, 20_000, 200_000] {
        let options = ChainRegionOptions {
            verdict_only: true,
            max_pieces: Some(max_pieces),
            ..ChainRegionOptions::default()
        };
        let run = || {
            let (kp, kd) = axes();
            scan_chain_region_with(&chain, "hip", kp, kd, &options, &Cancel::never()).unwrap()
        };
        let capped = run();
        assert_eq!(capped, run(), "not deterministic at {max_pieces}");
        assert!(capped.counting.pieces <= max_pieces, "{max_pieces}");
        for i in 0..capped.verdict.len() {
            if capped.verdict[i] == ChainVerdict::Undecided {
                capped_somewhere = true;
            } else {
                assert_eq!(
                    capped.verdict[i], full.verdict[i],
                    "cell {i} at {max_pieces}"
                );
            }
        }
        for cell in &capped.undecided {
            assert!(
                cell.reason
                    .contains("certified contour pieces allotted to this count")
                    || cell.reason.contains("the chart's cap of certified pieces"),
                "{}",
                cell.reason
            );
        }
        assert_eq!(
            capped.counting.capped_counts > 0,
            capped.summary.undecided_points > 0
        );
    }
    assert!(capped_somewhere);
}
