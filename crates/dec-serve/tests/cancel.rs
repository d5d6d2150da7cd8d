//! Cancelling a running view: the chain chart stops within a few cells of its token being
//! cancelled, a cancelled token stops the single link's delayed chart and both responses,
//! and a token never cancelled changes nothing.

use dec_model::chain::ChainParams;
use dec_model::Params;
use dec_serve::{handle, handle_with_cancel, Cancel, Explorer, Reply, Request};

fn get<'a>(path: &'a str, query: &'a str) -> Request<'a> {
    Request {
        method: "GET",
        path,
        query,
        body: b"",
    }
}

fn chain() -> Explorer {
    Explorer::new_chain(ChainParams::two_link(), "the two-link preset")
}

fn single() -> Explorer {
    Explorer::new(Params::human(), "the human preset", None)
}

/// A 200 × 200 chain chart (40,000 cells, two regimes: 80,000 units of work) whose token
/// is cancelled from another thread once 20 units are done: 409, and fewer units done than
/// the whole chart's.
#[test]
fn a_cancelled_chain_chart_stops_early() {
    let explorer = chain();
    let token = Cancel::new();
    let watcher = {
        let token = token.clone();
        std::thread::spawn(move || {
            while token.units_done() < 20 {
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
            token.cancel();
        })
    };
    let reply = handle_with_cancel(&explorer, &get("/api/chart", "chart_n=200"), &token);
    watcher.join().unwrap();
    assert_eq!(
        reply.status,
        409,
        "{}",
        String::from_utf8_lossy(&reply.body)
    );
    assert!(String::from_utf8_lossy(&reply.body).contains("superseded"));
    let done = token.units_done();
    assert!((20..80_000).contains(&done), "{done} units done");
}

/// A token cancelled before the call stops every long view at its first unit.
#[test]
fn a_cancelled_token_stops_the_charts_and_responses() {
    for (explorer, path, query) in [
        (single(), "/api/chart", "delay=0.15&chart_n=50"),
        (single(), "/api/response", "t_end=10"),
        (chain(), "/api/chart", "chart_n=10"),
        (chain(), "/api/response", "t_end=2"),
        (chain(), "/download/response.csv", "t_end=2"),
    ] {
        let token = Cancel::new();
        token.cancel();
        let reply = handle_with_cancel(&explorer, &get(path, query), &token);
        assert_eq!(reply.status, 409, "{path}?{query}");
        assert_eq!(token.units_done(), 0, "{path}?{query}");
    }
}

/// A token never cancelled gives `handle`'s reply and counts the work: rows of the
/// delayed chart, cells of the chain chart per regime, rows of a response.
#[test]
fn a_live_token_changes_nothing_and_counts_the_work() {
    let cases: [(Explorer, &str, &str, u64); 3] = [
        (single(), "/api/chart", "delay=0.15&chart_n=30", 30),
        (chain(), "/api/chart", "chart_n=10", 200),
        (chain(), "/api/response", "t_end=1", 101),
    ];
    for (explorer, path, query, units) in cases {
        let token = Cancel::new();
        let with: Reply = handle_with_cancel(&explorer, &get(path, query), &token);
        let without = handle(&explorer, &get(path, query));
        assert_eq!(with, without, "{path}?{query}");
        assert_eq!(with.status, 200, "{path}?{query}");
        assert_eq!(token.units_done(), units, "{path}?{query}");
    }
}

/// The chain chart's counts are capped: at gains where every cell has hundreds of roots in
/// the right half-plane, a chart under a small cap takes no more pieces than the cap,
/// leaves the cells whose share ran out `undecided` with a message naming the cap, and
/// every cell it decides is `unstable` as the uncapped counts say (the full count of one
/// cell, through `dec stability`'s decision, below).
#[test]
fn the_chain_chart_is_capped_and_says_so() {
    let explorer = chain();
    let chain = explorer.chain.as_ref().unwrap();
    let query = "joint=hip&chart_n=10&kp_min=-1e5&kp_max=-5e4&kd_min=-1e4&kd_max=-5e3";
    let state = dec_serve::ChainState::from_query(query, &chain.joints()).unwrap();
    let token = Cancel::new();
    let cap = 40_000;
    let view = chain.chart_within(&state, &token, cap).unwrap();
    assert!(view.counting.pieces <= cap, "{:?}", view.counting);
    assert!(view.counting.options.verdict_only);
    assert_eq!(view.counting.options.max_pieces, Some(cap));
    let s = view.summary;
    assert_eq!(
        s.stable_points + s.locally_stable_points + s.locally_unstable_points,
        0
    );
    assert!(s.undecided_points > 0, "{s:?}");
    assert!(view.counting.capped_counts > 0);
    let message = view.message.expect("a message");
    assert!(
        message.contains(&format!("cap of {cap} certified pieces")),
        "{message}"
    );
    // The same cell counted in full by `dec stability`'s route is unstable in both regimes.
    let mut p = ChainParams::two_link();
    p.joints[1].controller.kp = -1e5;
    p.joints[1].controller.kd = -1e4;
    let cell = dec_model::chain::Chain::new(p).unwrap();
    for c in [0.0, 1.0] {
        let d = dec_stability::chain::decide_regime(&cell, c).unwrap();
        assert_eq!(d.verdict, dec_stability::chain::RegimeVerdict::Unstable);
        assert!(d.unstable_root_count.unwrap() > 100, "{d:?}");
        assert!(!d.count_is_lower_bound);
    }
    // Under the explorer's own cap the preset's default chart is whole.
    let state = dec_serve::ChainState::from_query("chart_n=10", &chain.joints()).unwrap();
    let view = chain.chart(&state, &Cancel::new()).unwrap();
    assert!(view.message.is_none());
    assert_eq!(view.counting.capped_counts, 0);
    assert_eq!(view.summary.undecided_points, 0);
}
