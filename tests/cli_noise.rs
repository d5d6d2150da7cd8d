//! `dec noise` end to end: a small quiet-stance study (JSON and CSV agree, the prediction
//! sits beside the Monte Carlo), a seed that changes the result, a delayed model (and the refusal of a delay below dt), and
//! exit 2 naming the field for every bad input.

mod support;

use std::path::PathBuf;

use support::{dec, stderr, stdout};

fn scenario(dir: &tempfile::TempDir, noise: &str) -> PathBuf {
    let path = dir.path().join("scenario.json");
    let text = format!(
        r#"{{"x0": [0, 0, 0, 0], "input": {{"kind": "zero"}}, "dt": 0.002, "t_end": 4.0, "noise": {noise}}}"#
    );
    std::fs::write(&path, text).unwrap();
    path
}

const NOISE: &str = r#"{"vestibular": {"sd": 0.0124, "correlation_time": 0.1}, "seed": 3}"#;

fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let out = dec(args);
    (out.status.code(), stdout(&out), stderr(&out))
}

fn small<'a>(path: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "noise",
        "--scenario",
        path,
        "--runs",
        "4",
        "--psd-segment",
        "1",
        "--dead-band",
        "0,0.0028",
    ];
    args.extend_from_slice(extra);
    args
}

#[test]
fn quiet_stance_study_reports_statistics_and_predictions() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(&dir, NOISE);
    let path = path.to_str().unwrap();
    let (code, out, err) = run(&small(path, &[]));
    assert_eq!(code, Some(0), "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(report["runs"], 4);
    assert_eq!(report["noise"]["seed"], 3);
    let results = report["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    assert_eq!(results[0]["prediction"]["method"], "exact_lyapunov");
    assert_eq!(
        results[1]["prediction"]["method"],
        "statistical_linearisation"
    );
    for r in results {
        let rms = &r["rms_sway"];
        let (low, mean, high) = (
            rms["low"].as_f64().unwrap(),
            rms["mean"].as_f64().unwrap(),
            rms["high"].as_f64().unwrap(),
        );
        assert!(low <= mean && mean <= high && mean > 0.0);
        assert_eq!(
            r["psd"]["mean"].as_array().unwrap().len(),
            report["frequencies"].as_array().unwrap().len()
        );
    }
    // The describing gain at theta = 0.0028 for sd 0.0124: erfc(0.0028 / (0.0124 sqrt 2)).
    let k = results[1]["prediction"]["describing_gain"]
        .as_f64()
        .unwrap();
    assert!((k - 0.821_352).abs() < 1e-6, "{k}");
    // CSV carries the same numbers.
    let (code, csv, err) = run(&small(path, &["--format", "csv"]));
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].starts_with("dead_band,rms_sway,"));
    let first: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(
        first[1].parse::<f64>().unwrap(),
        results[0]["rms_sway"]["mean"].as_f64().unwrap()
    );
    // Another seed, another result.
    let (code, other, err) = run(&small(path, &["--seed", "4"]));
    assert_eq!(code, Some(0), "{err}");
    let other: serde_json::Value = serde_json::from_str(&other).unwrap();
    assert_ne!(
        other["results"][0]["rms_sway"]["mean"],
        results[0]["rms_sway"]["mean"]
    );
}

#[test]
fn bad_input_exits_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str], &str); 6] = [
        (
            r#"{"vestibular": {"sd": -0.01, "correlation_time": 0.1}}"#,
            &[],
            "noise.vestibular.sd",
        ),
        (
            r#"{"vestibular": {"sd": 0.01, "correlation_time": -1}}"#,
            &[],
            "noise.vestibular.correlation_time",
        ),
        (
            r#"{"motor": {"sd": 1, "correlation_time": 0}}"#,
            &[],
            "noise.motor.correlation_time",
        ),
        (
            r#"{"vestibular": {"sd": 0.01, "correlation_time": 0.1}, "seed": 1.5}"#,
            &[],
            "noise.seed",
        ),
        (NOISE, &["--runs", "0"], "runs"),
        (NOISE, &["--seed", "2.5"], "--seed"),
    ];
    for (noise, extra, field) in cases {
        let path = scenario(&dir, noise);
        let mut args = vec!["noise", "--scenario", path.to_str().unwrap(), "--runs", "2"];
        args.extend_from_slice(extra);
        let (code, out, err) = run(&args);
        assert_eq!(code, Some(2), "{noise} {extra:?}: {err}");
        assert!(out.is_empty());
        assert!(err.contains(field), "{noise} {extra:?}: {err}");
    }
    let path = scenario(&dir, NOISE);
    let (code, _, err) = run(&[
        "noise",
        "--scenario",
        path.to_str().unwrap(),
        "--dead-band",
        "0,-1",
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("dead_band[1]"), "{err}");
    // A scenario without noise; dec simulate runs one with noise (one noisy run).
    let plain = dir.path().join("plain.json");
    std::fs::write(&plain, r#"{"x0": [0, 0, 0, 0], "input": {"kind": "zero"}}"#).unwrap();
    let (code, _, err) = run(&["noise", "--scenario", plain.to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(err.contains("noise"), "{err}");
    let (code, out, err) = run(&[
        "simulate",
        "--scenario",
        path.to_str().unwrap(),
        "--t-end",
        "0.1",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.starts_with("t,u,")
            && out
                .lines()
                .next()
                .is_some_and(|h| h.ends_with(",motor_noise"))
    );
}

#[test]
fn feedback_delay_runs_and_one_below_the_step_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(&dir, NOISE);
    let mut params: serde_json::Value = serde_json::from_str(dec_model::HUMAN_PRESET_JSON).unwrap();
    params["controller"]["delay"] = serde_json::json!(0.05);
    let params_path = dir.path().join("delayed.json");
    std::fs::write(&params_path, params.to_string()).unwrap();
    let scenario_path = path.to_str().unwrap();
    let (code, out, err) = run(&small(
        scenario_path,
        &["--params", params_path.to_str().unwrap()],
    ));
    assert_eq!(code, Some(0), "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rms = report["results"][0]["rms_sway"]["mean"].as_f64().unwrap();
    assert!(rms.is_finite() && rms > 0.0, "{rms}");
    // The scenario's dt is 2 ms: a delay of 1 ms is below it.
    params["controller"]["delay"] = serde_json::json!(0.001);
    std::fs::write(&params_path, params.to_string()).unwrap();
    let (code, out, err) = run(&small(
        scenario_path,
        &["--params", params_path.to_str().unwrap()],
    ));
    assert_eq!(code, Some(2), "{err}");
    assert!(out.is_empty());
    assert!(err.contains("controller.delay"), "{err}");
}

/// A two-link chain file: the chain's study, per segment and for the COM angle, the CSV one
/// row per setting and output with the JSON's numbers, the library's report exactly (the
/// command adds only I/O), and its refusals.
#[test]
fn chain_study_reports_every_segment_and_the_com() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chain.json");
    std::fs::write(
        &path,
        format!(r#"{{"input": {{"kind": "zero"}}, "dt": 0.002, "t_end": 4.0, "noise": {NOISE}}}"#),
    )
    .unwrap();
    let path = path.to_str().unwrap();
    let chain = support::root().join("params/two-link.json");
    let chain = chain.to_str().unwrap();
    let args = |extra: &[&str]| -> Vec<String> {
        let mut a = vec![
            "noise",
            "--params",
            chain,
            "--scenario",
            path,
            "--runs",
            "3",
            "--psd-segment",
            "1",
            "--dead-band",
            "0,0.0028",
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect()
    };
    let run_args = |a: Vec<String>| run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, out, err) = run_args(args(&[]));
    assert_eq!(code, Some(0), "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mut rounded = report.clone();
    support::round_json(&mut rounded, 12, 1e-12);
    insta::assert_snapshot!(
        "noise_chain_two_link_json",
        serde_json::to_string_pretty(&rounded).unwrap()
    );
    assert_eq!(report["delays"], serde_json::json!([0.15, 0.15]));
    let results = report["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    assert_eq!(
        results[1]["dead_bands"],
        serde_json::json!([0.0028, 0.0028])
    );
    let outputs = results[0]["outputs"].as_object().unwrap();
    let mut keys: Vec<&String> = outputs.keys().collect();
    keys.sort();
    assert_eq!(keys, ["com", "legs", "trunk"]);
    assert!(out.find("\"legs\"").unwrap() < out.find("\"trunk\"").unwrap());
    assert!(out.find("\"trunk\"").unwrap() < out.find("\"com\"").unwrap());
    // With delays there is no prediction (as for the single link).
    assert!(outputs["legs"]["prediction"].is_null());

    // The library's report of the same study, serialised: the same text.
    let params = dec_model::chain::ChainParams::two_link();
    let scenario = dec_sim::chain_sim::ChainScenario {
        x0: Default::default(),
        input: dec_sim::Input::Zero {},
        t_end: 4.0,
        dt: 0.002,
    };
    let noise: dec_sim::noise::NoiseSpec = serde_json::from_str(NOISE).unwrap();
    let request = dec_sim::noise::NoiseRequest {
        runs: 3,
        dead_bands: Some(vec![0.0, 0.0028]),
        spectrum: dec_sim::noise::Spectrum {
            segment_duration: 1.0,
            max_frequency: 5.0,
        },
        ..Default::default()
    };
    let library = request
        .chain_study(&scenario, Some(&noise), &params)
        .unwrap()
        .run(&params)
        .unwrap();
    let mut text = serde_json::to_string_pretty(&library).unwrap();
    text.push('\n');
    assert_eq!(out, text);

    let (code, csv, err) = run_args(args(&["--format", "csv"]));
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("dead_band_ankle,dead_band_hip,output,rms_sway,"));
    assert_eq!(lines.len(), 1 + 2 * 3);
    let row: Vec<&str> = lines[5].split(',').collect();
    assert_eq!(&row[..3], ["0.0028", "0.0028", "trunk"]);
    let rms: f64 = row[3].parse().unwrap();
    let json_rms = results[1]["outputs"]["trunk"]["rms_sway"]["mean"]
        .as_f64()
        .unwrap();
    assert_eq!(rms, json_rms);

    // Refusals: exit 2, one line naming what is wrong, nothing on stdout.
    let bad = dir.path().join("bad.json");
    for (text, needle) in [
        (
            r#"{"input": {"kind": "zero"}, "noise": {"vestibular": {"sd": -1, "correlation_time": 0.1}}}"#,
            "noise.vestibular.sd",
        ),
        (r#"{"input": {"kind": "zero"}}"#, "\"noise\""),
        (
            r#"{"x0": {"phi": [0.1]}, "input": {"kind": "zero"}, "noise": {"seed": 1}}"#,
            "x0.phi",
        ),
        (
            r#"{"input": {"kind": "zero"}, "noise": {"vestibular": {"sd": 1, "correlation_tim": 0.1}}}"#,
            "noise.vestibular",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let bad = bad.to_str().unwrap();
        let (code, out, err) = run(&["noise", "--params", chain, "--scenario", bad, "--runs", "2"]);
        assert_eq!(code, Some(2), "{text}: {err}");
        assert!(out.is_empty());
        assert!(err.contains(needle), "{text}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
    let plot = dir.path().join("psd.svg");
    let (code, _, err) = run_args(args(&["--plot", plot.to_str().unwrap()]));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--plot"), "{err}");
}
