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
