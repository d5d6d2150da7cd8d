//! The chain's period map from the command line (docs/multilink.md): `dec frf` of the
//! two-link preset (non-zero hip dead band) by the period map, `dec sweep --params
//! chain.json`, and `dec limit-cycle` in the band of delays where the upright is unstable
//! but large motions are damped (the documented example, snapshotted), with the refusals.

mod support;

use support::{dec, round_json, stderr, stdout};

fn json(args: &[&str]) -> serde_json::Value {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    serde_json::from_str(&stdout(&out)).expect("stdout is one JSON object")
}

fn bad(args: &[&str]) -> String {
    let out = dec(args);
    assert_eq!(out.status.code(), Some(2), "stdout: {}", stdout(&out));
    assert!(stdout(&out).is_empty());
    let err = stderr(&out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

/// The preset's FRF goes by the period map: every segment and the COM, the orbit's
/// residual at rounding level, and the hip's band switching on the orbit. (A short PRTS,
/// Δ = 0.05 s, keeps the debug build's run short; the period map is checked against the
/// closed form and a long simulation in `crates/dec-sim/tests/chain_periodic.rs`.)
#[test]
fn frf_of_the_nonlinear_preset_by_the_period_map() {
    let r = json(&[
        "frf",
        "--params",
        "params/two-link.json",
        "--stimulus",
        "prts:prts80:0.05",
        "--peak-to-peak",
        "1deg",
    ]);
    assert_eq!(r["method"], "period_map");
    let a = &r["amplitudes"][0];
    let mut names: Vec<&String> = a["outputs"].as_object().expect("outputs").keys().collect();
    names.sort();
    assert_eq!(names, ["com", "legs", "trunk"]);
    assert!(
        a["orbit"]["residual"].as_f64().unwrap() < 1e-12,
        "{}",
        a["orbit"]
    );
    assert!(
        a["orbit"]["events_per_cycle"].as_u64().unwrap() > 0,
        "{}",
        a["orbit"]
    );
    assert!(!a["outputs"]["legs"]["bins"].as_array().unwrap().is_empty());
    // A chain in the band of delays where the upright is unstable has no orbit of the tilt.
    let message = bad(&[
        "frf",
        "--params",
        "params/two-link.json",
        "--delay",
        "0.16",
        "--stimulus",
        "prts:prts80:0.05",
    ]);
    assert!(message.contains("limit-cycle"), "{message}");
}

/// `dec sweep --params chain.json`: per amplitude each output's gain and fundamental, and
/// with `--plot` its figure (every output marked at each amplitude); the simulate method is
/// refused for a chain, naming the flag.
#[test]
fn sweep_of_a_chain() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plot = dir.path().join("sweep.svg");
    let r = json(&[
        "sweep",
        "--params",
        "params/two-link.json",
        "--frequency",
        "6",
        "--amplitudes",
        "0.001,0.01",
        "--plot",
        plot.to_str().expect("utf-8"),
    ]);
    let svg = std::fs::read_to_string(&plot).expect("the figure");
    for text in [
        "legs φ",
        "trunk φ",
        "whole-body COM ψ",
        "ω = 6 rad/s",
        "(rad)",
        "(deg)",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    // The legs' squares at both amplitudes in the gain and phase panels, and the swatch.
    assert_eq!(svg.matches("fill=\"#D55E00\"/>").count(), 5);
    assert_eq!(r["method"], "period_map");
    let points = r["points"].as_array().expect("points");
    assert_eq!(points.len(), 2);
    for p in points {
        for name in ["legs", "trunk", "com"] {
            let o = &p["outputs"][name];
            let (g, f) = (
                o["gain"].as_f64().unwrap(),
                o["fundamental_gain"].as_f64().unwrap(),
            );
            // A first harmonic is at most 4/π times the half range (the square wave's).
            assert!(
                f <= 4.0 / std::f64::consts::PI * g * (1.0 + 1e-9),
                "{name}: {f} > 4/π {g}"
            );
            assert!(f > 0.5 * g, "{name}: {f} against {g}");
        }
    }
    let csv = dec(&[
        "sweep",
        "--params",
        "params/two-link.json",
        "--frequency",
        "6",
        "--amplitudes",
        "0.01",
        "--format",
        "csv",
    ]);
    assert_eq!(csv.status.code(), Some(0), "{}", stderr(&csv));
    let text = stdout(&csv);
    assert_eq!(text.lines().count(), 4, "{text}");
    let m = bad(&[
        "sweep",
        "--params",
        "params/two-link.json",
        "--frequency",
        "6",
        "--amplitudes",
        "0.01",
        "--method",
        "simulate",
    ]);
    assert!(m.contains("--method"), "{m}");
}

/// The unstable cycle of a `locally_stable` chain (the preset with a softer hip, K_d = −10,
/// at τ = 0.1 s): the small lean returns to the upright, and the shooting from the
/// describing function's seed finds an unstable cycle (one multiplier outside the unit
/// circle, the trivial one named), period within 3 % of the prediction.
/// `crates/dec-sim/tests/chain_unstable_cycle.rs` checks it against bisected simulations.
#[test]
fn limit_cycle_finds_the_unstable_cycle_of_a_locally_stable_chain() {
    let r = json(&[
        "limit-cycle",
        "--params",
        "tests/fixtures/two-link-soft-hip.json",
    ]);
    assert!(r["cycle"].is_null());
    assert_eq!(r["no_cycle"]["reason"], "decays");
    let cycles = r["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 1, "{r}");
    let c = &cycles[0];
    assert_eq!(c["stability"], "unstable");
    assert_eq!(c["unstable_multipliers"], 1);
    assert_eq!(c["found_from"][0]["seed"], "describing_function");
    let trivial = c["floquet_multipliers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| m["trivial"] == true)
        .count();
    assert_eq!(trivial, 1);
    let period = c["period"].as_f64().unwrap();
    let predicted = c["prediction"]["period"].as_f64().unwrap();
    assert!(
        (period - predicted).abs() < 0.03 * period,
        "{period} {predicted}"
    );
    assert_eq!(r["seeds"][1]["cycle"], 0);
}

/// The documented example: the two-link preset at τ = 0.16 s (between the delay margins
/// 0.1557 s of the `inside` regime and 0.1651 s of the `outside`, `dec stability`) sways on
/// a stable limit cycle of about 1.07 s; the describing function predicts its period within
/// 0.5 %. At the preset's own τ = 0.15 s the sway decays: no cycle, with the reason.
#[test]
fn limit_cycle_of_the_two_link_preset() {
    let mut r = json(&[
        "limit-cycle",
        "--params",
        "params/two-link.json",
        "--delay",
        "0.16",
    ]);
    let cycle = &r["cycle"];
    assert_eq!(cycle["stable"], true);
    let period = cycle["period"].as_f64().unwrap();
    let predicted = r["describing_function"]["predictions"][0]["period"]
        .as_f64()
        .unwrap();
    assert!(
        (period - predicted).abs() < 5e-3 * period,
        "{period} {predicted}"
    );
    let trivial: Vec<&serde_json::Value> = cycle["floquet_multipliers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| m["trivial"] == true)
        .collect();
    assert_eq!(trivial.len(), 1);
    // Both the settling run and the prediction's seed reach the one cycle.
    assert_eq!(r["cycles"].as_array().unwrap().len(), 1);
    assert_eq!(r["cycles"][0]["found_from"].as_array().unwrap().len(), 2);
    round_json(&mut r, 6, 1e-9);
    insta::assert_json_snapshot!("limit_cycle_two_link_0_16", r);
    let r = json(&["limit-cycle", "--params", "params/two-link.json"]);
    assert!(r["cycle"].is_null());
    assert_eq!(r["no_cycle"]["reason"], "decays");
    let m = bad(&["limit-cycle", "--params", "params/adult.json"]);
    assert!(m.contains("not a chain"), "{m}");
    let m = bad(&[
        "limit-cycle",
        "--params",
        "params/two-link.json",
        "--settle",
        "0",
    ]);
    assert!(m.contains("--settle"), "{m}");
}
