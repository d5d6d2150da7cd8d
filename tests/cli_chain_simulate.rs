//! `dec simulate --params chain.json --scenario S.json`: a chain run's output (snapshot),
//! one segment against the single link's `dec simulate` (a different model and code), the
//! JSON layout against the CSV, `--out`, and bad input.

mod support;

use std::path::PathBuf;

use support::{dec, root, stderr, stdout};

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dec-chain-simulate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn write(name: &str, text: &str) -> PathBuf {
    let path = temp_dir().join(name);
    std::fs::write(&path, text).expect("write");
    path
}

fn csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    (header, rows)
}

/// Every number to 12 significant digits (the snapshot holds what the run says, not the
/// last bits of a platform's libm).
fn rounded_csv(text: &str) -> String {
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap_or_default());
    for line in lines {
        let row: Vec<String> = line
            .split(',')
            .map(|v| {
                let v = v.parse::<f64>().expect("number");
                format!("{:.11e}", if v.abs() < 1e-13 { 0.0 } else { v })
            })
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

const SCENARIO: &str = r#"{"x0": {"phi": [0.005, -0.004], "phi_dot": [0.01, -0.02], "support_estimate": [0.001, 0.0]},
 "input": {"kind": "cosine", "amplitude": 0.03, "frequency": 3.0}, "t_end": 0.02, "dt": 0.002}"#;

#[test]
fn two_link_run_snapshot_and_json() {
    let scenario = write("two-link.json", SCENARIO);
    let s = scenario.to_str().expect("utf-8");
    let out = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        s,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    insta::assert_snapshot!("chain_simulate_two_link_csv", rounded_csv(&text));
    let (header, rows) = csv(&text);
    assert_eq!(rows.len(), 11);
    assert_eq!(header.len(), 2 + 3 * 2 + 1 + 2 * 2 + 1);
    // The joint angles are the differences of the in-space angles; the hip's torque over
    // the first τ = 0.15 s is the active torque of the history (x0) plus no passive part.
    for r in &rows {
        assert!((r[9] - (r[2] - r[8])).abs() < 1e-15);
        assert!((r[11] - (r[3] - r[2])).abs() < 1e-15);
        assert_eq!(r[12], rows[0][12]);
    }
    // Pinned by an independent route: classical RK4 (10 µs steps) of the chain's component
    // equations (`dec_model::chain::components`). Over these 20 ms every delayed torque
    // reads the history (x0 with u = 0, τ = 0.15 s), the hip's sensed rate stays above its
    // band and u above module 1's: one smooth piece.
    let params = dec_model::chain::ChainParams::two_link();
    let state = |x: &[f64], t: f64, u: f64| dec_model::chain::components::ChainState {
        angles: x[..2].to_vec(),
        rates: x[2..4].to_vec(),
        support_estimates: x[4..6].to_vec(),
        platform_tilt: t,
        tilt_speed: u,
    };
    let x0 = [0.005, -0.004, 0.01, -0.02, 0.001, 0.0];
    let history = state(&x0, 0.0, 0.0);
    let derivative = |t: f64, x: &[f64]| -> Vec<f64> {
        let now = state(x, 0.01 * (3.0 * t).sin(), 0.03 * (3.0 * t).cos());
        dec_model::chain::components::state_derivative_delayed(
            &params,
            &now,
            &[history.clone(), history.clone()],
            dec_model::chain::components::DeadBands::Nonlinear,
        )
    };
    let (mut t, mut x, h) = (0.0f64, x0.to_vec(), 1e-5);
    for (k, row) in rows.iter().enumerate() {
        while t < k as f64 * 0.002 - h / 2.0 {
            let add = |a: &[f64], b: &[f64], c: f64| -> Vec<f64> {
                a.iter().zip(b).map(|(p, q)| p + c * q).collect()
            };
            let k1 = derivative(t, &x);
            let k2 = derivative(t + h / 2.0, &add(&x, &k1, h / 2.0));
            let k3 = derivative(t + h / 2.0, &add(&x, &k2, h / 2.0));
            let k4 = derivative(t + h, &add(&x, &k3, h));
            for j in 0..6 {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            t += h;
        }
        for j in 0..6 {
            assert!(
                (row[2 + j] - x[j]).abs() < 1e-13,
                "t = {}: {} vs {}",
                row[0],
                row[2 + j],
                x[j]
            );
        }
        assert!((row[8] - 0.01 * (3.0 * row[0]).sin()).abs() < 1e-15);
    }
    let json = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        s,
        "--format",
        "json",
    ]);
    assert_eq!(json.status.code(), Some(0), "{}", stderr(&json));
    let value: serde_json::Value = serde_json::from_str(&stdout(&json)).expect("JSON");
    for (c, name) in header.iter().enumerate() {
        let column = value[name].as_array().expect("column");
        assert_eq!(column.len(), rows.len());
        for (v, r) in column.iter().zip(&rows) {
            assert_eq!(v.as_f64(), Some(r[c]), "{name}");
        }
    }
    // --out writes the same text atomically.
    let target = temp_dir().join("out.csv");
    let file = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        s,
        "--out",
        target.to_str().expect("utf-8"),
    ]);
    assert_eq!(file.status.code(), Some(0), "{}", stderr(&file));
    assert!(file.stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&target).expect("written"), text);
}

/// One segment: the chain's columns equal the single link's (`dec simulate` of the same
/// body, J_B = I_1 + m h²) within 1e-12, with the delay and without, through dead-band
/// crossings. The chain's torque column is the joint's whole torque acting on the body,
/// T(t) = T_a(t − τ) + T_p(t); the single link's `ankle_torque` is the active torque of the
/// signals at the row's instant, so without the delay T − T_p is that column.
#[test]
fn one_segment_matches_the_single_link_command() {
    let (m, h, own) = (77.68f64, 1.0105f64, 12.07f64);
    let chain = format!(
        r#"{{"gravity": 9.81, "delay": 0.15,
  "segments": [{{"name": "body", "mass": {m}, "length": 1.8, "com": {h}, "inertia": {own}}}],
  "joints": [{{"name": "ankle", "passive": {{"stiffness": 157.31, "damping": 39.32}},
    "gravity_compensation": {{"fraction": 0.8}}, "sensory": {{"leak_rate": 0.3, "dead_band": 0.0028}},
    "controller": {{"kp": -497.036, "kd": -373.805}}}}]}}"#
    );
    let single = format!(
        r#"{{"body": {{"mass": {m}, "com_height": {h}, "inertia": {}, "gravity": 9.81}},
  "passive": {{"stiffness": 157.31, "damping": 39.32}}, "gravity_compensation": {{"fraction": 0.8}},
  "sensory": {{"leak_rate": 0.3, "dead_band": 0.0028}},
  "controller": {{"kp": -497.036, "kd": -373.805, "delay": 0.15}}}}"#,
        own + m * h * h
    );
    let chain = write("one-segment.json", &chain);
    let single = write("single.json", &single);
    let input = r#""input": {"kind": "cosine", "amplitude": 0.05, "frequency": 2.0}, "t_end": 2.0"#;
    let (a, b, c, d) = (0.02, -0.01, 0.005, 0.003);
    let ours = write(
        "one-segment-scenario.json",
        &format!(
            r#"{{"x0": {{"phi": [{a}], "phi_dot": [{b}], "support_estimate": [{}], "alpha_fs": {d}}}, {input}}}"#,
            c - a + d
        ),
    );
    let theirs = write(
        "single-scenario.json",
        &format!(r#"{{"x0": [{a}, {b}, {c}, {d}], {input}}}"#),
    );
    let run = |params: &PathBuf, scenario: &PathBuf, delay: &str| {
        let out = dec(&[
            "simulate",
            "--params",
            params.to_str().expect("utf-8"),
            "--scenario",
            scenario.to_str().expect("utf-8"),
            "--delay",
            delay,
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        csv(&stdout(&out))
    };
    for delay in ["0.15", "0"] {
        let (names, ours) = run(&chain, &ours, delay);
        let (single_names, theirs) = run(&single, &theirs, delay);
        assert_eq!(names[2], "phi_body");
        assert_eq!(single_names[2], "alpha_bs");
        assert_eq!(ours.len(), theirs.len());
        let mut worst: f64 = 0.0;
        for (x, y) in ours.iter().zip(&theirs) {
            // t, u, φ = α_BS, φ′ = α̇_BS, α_FS, the ankle angle α_BF and torque.
            for (i, j) in [(0, 0), (1, 1), (2, 2), (3, 3), (5, 5), (6, 6)] {
                worst = worst.max((x[i] - y[j]).abs());
            }
            // σ̂ = α̂_BS − α_BF.
            worst = worst.max((x[4] - (y[4] - y[6])).abs());
            if delay == "0" {
                // Torques of some 100 N·m: 1e-12 of the state times gains of some 500.
                let passive = 157.31 * x[6] + 39.32 * (x[3] - x[1]);
                assert!(
                    (x[7] - passive - y[8]).abs() <= 1e-9,
                    "{} vs {}",
                    x[7],
                    y[8]
                );
            }
            assert!(
                (x[8] - x[2]).abs() < 1e-15,
                "the COM angle of one segment is its angle"
            );
        }
        assert!(worst <= 1e-12, "τ = {delay}: {worst:e}");
    }
}

#[test]
fn bad_input_names_the_field() {
    let cases = [
        (
            r#"{"x0": {"phi": [0.1]}, "input": {"kind": "zero"}}"#,
            "x0.phi",
        ),
        (
            r#"{"x0": {"phi": [0.1, "x"]}, "input": {"kind": "zero"}}"#,
            "x0.phi[1]",
        ),
        (
            r#"{"x0": {"angle": [0.1, 0.0]}, "input": {"kind": "zero"}}"#,
            "x0",
        ),
        (r#"{"x0": [0, 0, 0, 0], "input": {"kind": "zero"}}"#, "x0"),
        (r#"{"input": {"kind": "zero"}, "noise": {}}"#, "noise"),
        (r#"{"input": {"kind": "zero"}, "dt": -1}"#, "dt"),
    ];
    for (i, (text, field)) in cases.iter().enumerate() {
        let path = write(&format!("bad{i}.json"), text);
        let out = dec(&[
            "simulate",
            "--params",
            "params/two-link.json",
            "--scenario",
            path.to_str().expect("utf-8"),
        ]);
        assert_eq!(out.status.code(), Some(2), "{text}");
        assert!(out.stdout.is_empty());
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(field), "{text}: {err}");
    }
    let scenario = write("ok.json", SCENARIO);
    let out = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        scenario.to_str().expect("utf-8"),
        "--periodic-start",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(stderr(&out).contains("--periodic-start"));
    let _ = root();
}

/// `--plot`: the figure is written beside the unchanged CSV, titled with the input and
/// the chain file, every segment and joint named in its legend.
#[test]
fn plot_is_written_with_the_output() {
    let scenario = write("plot.json", SCENARIO);
    let figure = temp_dir().join("chain.svg");
    let s = scenario.to_str().expect("utf-8");
    let plain = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        s,
    ]);
    let out = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        s,
        "--plot",
        figure.to_str().expect("utf-8"),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(out.stdout, plain.stdout);
    let svg = std::fs::read_to_string(&figure).expect("written");
    for text in [
        "0.03 cos(3 t)",
        "two-link.json",
        "legs",
        "trunk",
        "ankle",
        "hip",
    ] {
        assert!(svg.contains(text), "{text}");
    }
    let bad = dec(&[
        "simulate",
        "--params",
        "params/two-link.json",
        "--scenario",
        s,
        "--plot",
        "x.gif",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(bad.stdout.is_empty());
}
